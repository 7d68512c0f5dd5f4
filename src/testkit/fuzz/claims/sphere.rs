//! The sphere claim (one bound for the algebraic, geometric and Haines formulations), and the
//! bound on Haines's re-projected point.

use rug::{Float, Rational};

use super::super::bounds::{
    diff_prec, est_ok, est_window, eta, f3, gam, in_est_window, max_abs, min_normal, norm,
    overflow_limit, pow2, t_ok, unit, SLACK,
};
use super::{high, on_ray_hit, range_claim, Claim, HitClaim, NormalClaim};
use crate::geometry::Ray;
use crate::oracle::rational::{dot as qdot, sub as qsub};
use crate::real::Real;
use crate::shapes::{Sphere, SphereMethod};

/// The claim for a sphere formulation (one bound for all three: the weakest formulation's).
///
/// With `f = o − c`, `L = |f|`, `r`, the exact distance from tangency is
/// `Δ = r² − h² = ((d·f)² − |d|²(|f|² − r²))/|d|²` (`h` the distance from the centre to the
/// line). Each formulation's discriminant, in these units, is off by less than
/// `K·u·(L² + r²)`: the algebraic `b² − 4ac` by `16u(2L² + r²)` (its inputs `a`, `b`, `c` are
/// off by `γ(3)a`, `γ(4)|b|`, `γ(6)(L² + r²)`), the geometric `r² − (|l|² − t_ca²·|d|²)` by
/// `28u·L² + u·r²`, Haines's `r − |l|` by `24u(L + r)`, i.e. `48u(L + r)²` in `Δ`. The decision
/// is claimed when `|Δ| > 256u(L² + r²)`, twice the worst of them. The roots then move by less
/// than `(9u(L + r) + 32u(L² + r²)/√Δ)/|d|` (first order: the error of the sum `−b ± √disc` and of
/// `√disc`, divided by `2a`); the claim allows `(32u(L + r) + 128u(L² + r²)/√Δ)/|d|` and only
/// when that is below half the distance between the roots, so the far root is always outside it.
/// Every exact root must be clear of both range ends by it (the choice of root is then exact).
pub(crate) fn sphere_claim<R: Real>(
    s: &Sphere<R>,
    m: SphereMethod,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    let (o, d) = crate::oracle::exact_ray(ray)?;
    let c = s.center.to_rational()?;
    let r = s.radius.to_rational()?;
    let (u, eta) = (unit::<R>(), eta::<R>());
    let f = qsub(&o, &c);
    let a = qdot(&d, &d);
    let bp = qdot(&d, &f);
    let cp = qdot(&f, &f) - Rational::from(&r * &r);
    let disc = Rational::from(&bp * &bp) - Rational::from(&a * &cp);
    let (ff, df, of, cf) = (f3(&f), f3(&d), ray.o.to_f64(), s.center.to_f64());
    let (l, rf, dn) = (norm(ff), r.to_f64(), norm(df));
    let (_, hi) = est_window::<R>();
    let limit = overflow_limit::<R>();
    let windows = in_est_window::<R>(max_abs(df))
        && in_est_window::<R>(max_abs(ff).max(rf))
        && in_est_window::<R>(rf)
        && max_abs(of) <= hi
        && max_abs(cf) <= hi
        && (dn * (l + rf)).powi(2) <= limit / 64.0
        // The geometric formulation squares the root's scale, (r² − d²)/|d|²: t² in range.
        && ((l + rf) / dn).powi(2) <= limit / 64.0
        && u * ((l + rf) / dn).powi(2) >= min_normal::<R>() * pow2(R::MANTISSA_BITS as i32)
        // The algebraic discriminant's scale |d|²(L + r)² far above underflow (an f32 sphere of
        // radius 7·10⁻¹⁵ seen along |d| = 4·10⁻⁹ has b² − 4ac ≈ 10⁻⁴⁵, subnormal:
        // `exact_sphere_claim_needs_the_discriminant_above_underflow`).
        && u * (dn * (l + rf)).powi(2) >= pow2(20) * min_normal::<R>();
    if !windows {
        return None;
    }
    let mag2 = l * l + rf * rf;
    let delta = Rational::from(&disc / &a).to_f64();
    if !(est_ok(mag2) && delta.is_finite()) {
        return None;
    }
    let k_dec = 256.0 * u * mag2 + 64.0 * eta;
    if delta < -k_dec {
        return Some(Claim::Miss);
    }
    if delta <= k_dec {
        return None;
    }
    let sq = delta.sqrt();
    if !est_ok(sq) {
        return None;
    }
    let tol = ((32.0 * u * (l + rf) + 128.0 * u * mag2 / sq) / dn + 8.0 * eta) * SLACK;
    if tol >= 0.5 * sq / dn {
        return None;
    }
    let b = Rational::from(2) * &bp;
    let roots = crate::oracle::quadratic::roots(&a, &b, &cp)?;
    let mut chosen = None;
    for t in roots {
        let t_f = high::<R>(&t);
        if range_claim(&t, &t_f, t_min, t_max, tol)? {
            chosen = Some((t, t_f));
            break;
        }
    }
    let Some((t, t_f)) = chosen else {
        return Some(Claim::Miss);
    };
    let tf = t_f.to_f64().abs();
    if !t_ok::<R>(tf) {
        return None;
    }
    let mut hit = on_ray_hit(ray, t, t_f, tol, tol, NormalClaim::Free);
    let on_ray = hit.on_ray_tol;
    // The exact normal (p − c)/r, from p − c = f + t·d taken at high precision.
    let prec = diff_prec::<R>();
    let n_e: [Float; 3] = std::array::from_fn(|i| {
        let x = Float::with_val(prec, &hit.t_f * &d[i]);
        Float::with_val(prec, x + &f[i]) / &r
    });
    let n_tol = (2.0 * 3f64.sqrt() * max_abs(on_ray) / rf + 32.0 * u) * SLACK;
    if n_tol < 0.25 {
        hit.normal = NormalClaim::Near(n_e, n_tol);
    }
    set_point_tol(&mut hit, s, m == SphereMethod::Haines);
    Some(Claim::Hit(hit))
}

/// The sphere claim of one formulation from another's: the same `t` and normal, and the point's
/// bound of the on-ray formulations or of Haines's re-projection (see [`sphere_claim`]).
pub(crate) fn reproject_tol<R: Real>(c: &Claim<R>, s: &Sphere<R>, haines: bool) -> Claim<R> {
    let Claim::Hit(h) = c else {
        return Claim::Miss;
    };
    let mut h = h.clone();
    set_point_tol(&mut h, s, haines);
    Claim::Hit(h)
}

/// Sets the point's bound of a sphere hit claim: the on-ray bound, or for Haines's
/// re-projection [`haines_point_tol`] of it.
fn set_point_tol<R: Real>(h: &mut HitClaim<R>, s: &Sphere<R>, haines: bool) {
    h.p_tol = if haines {
        haines_point_tol::<R>(&h.on_ray_tol, s)
    } else {
        h.on_ray_tol
    };
}

/// The bound on Haines's re-projected point, from the on-ray point's bound: the point on the
/// ray moves by at most its distance to the sphere (≤ the Euclidean length of its bound), then
/// rounds (pbrt-v4's `γ(5)·|p − c|` and `γ(1)·|p|`).
pub(crate) fn haines_point_tol<R: Real>(on_ray: &[f64; 3], s: &Sphere<R>) -> [f64; 3] {
    let (u, eta) = (unit::<R>(), eta::<R>());
    let rf = s.radius.to_f64();
    let cf = s.center.to_f64();
    let e = 3f64.sqrt() * max_abs(*on_ray);
    std::array::from_fn(|i| {
        (2.0 * e + gam(5.0, u) * rf + gam(2.0, u) * (cf[i].abs() + rf) + 4.0 * eta) * SLACK
    })
}
