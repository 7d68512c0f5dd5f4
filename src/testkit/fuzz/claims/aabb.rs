//! The box claim (plain and robust slabs alike): the exact slab distances with `γ(3)` bounds,
//! and the entry face's normal where no other slab comes close.

use rug::{Float, Rational};

use super::super::bounds::{eta, gam, in_est_window, overflow_limit, t_ok, unit, SLACK};
use super::{high, on_ray_hit, range_claim, Claim, NormalClaim};
use crate::geometry::{Ray, Vec3};
use crate::oracle::ExactT;
use crate::real::Real;
use crate::shapes::Aabb;

/// The claim for a box formulation (plain and robust slabs alike).
///
/// An axis with `dᵢ = 0` is decided exactly (its slab distances are ±∞ or NaN, see
/// `shapes::aabb`), matching the closed box of the oracle. Every other slab distance
/// `(bᵢ − oᵢ)·fl(1/dᵢ)` rounds three times: within `γ(3)` of the exact `(bᵢ − oᵢ)/dᵢ`; so the
/// computed entry `max tᵢ⁰` is within `E_near = γ(3)·max|tᵢ⁰|` of the exact entry, the exit
/// within `E_far` likewise. Overlap is claimed when exit − entry exceeds `E_near + E_far`; no
/// overlap when entry − exit exceeds that plus the robust widening `3γ(3)·(|exit| + E_far)`. The
/// reported `t` (entry, else exit) is claimed when it is clear of the range ends by its own
/// bound, and the normal (axis and sign) when no other slab's distance comes within twice the
/// bound of the chosen one (not at an edge or a corner).
pub(crate) fn box_claim<R: Real>(
    bx: &Aabb<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    let (o, d) = crate::oracle::exact_ray(ray)?;
    let lo = bx.min.to_rational()?;
    let hi = bx.max.to_rational()?;
    let (u, eta) = (unit::<R>(), eta::<R>());
    let limit = overflow_limit::<R>();
    let g3 = gam(3.0, u);
    // (t at entry plane, t at exit plane, axis, entry plane is max) per axis with dᵢ ≠ 0.
    let mut slabs = Vec::new();
    for i in 0..3 {
        if d[i] == 0 {
            if o[i] < lo[i] || o[i] > hi[i] {
                return Some(Claim::Miss);
            }
            continue;
        }
        if !in_est_window::<R>(d[i].to_f64().abs()) {
            return None;
        }
        let t0 = Rational::from(&lo[i] - &o[i]) / &d[i];
        let t1 = Rational::from(&hi[i] - &o[i]) / &d[i];
        let neg = d[i] < 0;
        let (near, far) = if neg { (t1, t0) } else { (t0, t1) };
        if !(near.to_f64().abs() <= limit / 16.0 && far.to_f64().abs() <= limit / 16.0) {
            return None;
        }
        slabs.push((near, far, i, neg));
    }
    let e_near = slabs
        .iter()
        .map(|s| g3 * s.0.to_f64().abs())
        .fold(0.0, f64::max)
        * SLACK
        + 4.0 * eta;
    let e_far = slabs
        .iter()
        .map(|s| g3 * s.1.to_f64().abs())
        .fold(0.0, f64::max)
        * SLACK
        + 4.0 * eta;
    let ni = (0..slabs.len()).max_by(|&a, &b| slabs[a].0.cmp(&slabs[b].0))?;
    let fi = (0..slabs.len()).min_by(|&a, &b| slabs[a].1.cmp(&slabs[b].1))?;
    let near = slabs[ni].0.clone();
    let far = slabs[fi].1.clone();
    let gap = Rational::from(&far - &near).to_f64();
    if -gap > (e_near + e_far + 3.0 * g3 * (far.to_f64().abs() + e_far)) * SLACK {
        return Some(Claim::Miss);
    }
    if gap <= (e_near + e_far) * SLACK {
        return None;
    }
    let near_t = ExactT::Rational(near.clone());
    let far_t = ExactT::Rational(far.clone());
    // Rationals: `exact_minus` needs no high-precision value for them.
    let none = Float::new(2);
    let (t, tol, pick, entering) = if range_claim(&near_t, &none, t_min, t_max, e_near)? {
        (near_t, e_near, ni, true)
    } else if range_claim(&far_t, &none, t_min, t_max, e_far)? {
        (far_t, e_far, fi, false)
    } else {
        return Some(Claim::Miss);
    };
    let tq = match &t {
        ExactT::Rational(q) => q.clone(),
        ExactT::Quadratic(_) => unreachable!("box distances are rational"),
    };
    if !t_ok::<R>(tq.to_f64()) {
        return None;
    }
    // The normal when the chosen slab is the only one within twice the bound.
    let isolated = slabs.iter().enumerate().all(|(j, s)| {
        j == pick || {
            let other = if entering { &s.0 } else { &s.1 };
            Rational::from(&tq - other).to_f64().abs() > 2.0 * tol
        }
    });
    let normal = if isolated {
        let (_, _, axis, neg) = slabs[pick];
        let on_max = entering == neg;
        let mut n = Vec3::<R>::zero();
        let s = if on_max { R::one() } else { -R::one() };
        match axis {
            0 => n.x = s,
            1 => n.y = s,
            _ => n.z = s,
        }
        NormalClaim::Exact(n)
    } else {
        NormalClaim::Free
    };
    // Near an edge or a corner the formulation may snap the point onto the other face, whose
    // distance is within 2·tol of the chosen one: the point's bound then allows 3·tol.
    let p_t_tol = if isolated { tol } else { 3.0 * tol };
    let t_f = high::<R>(&t);
    Some(Claim::Hit(on_ray_hit(ray, t, t_f, tol, p_t_tol, normal)))
}
