//! The disc claim: the plane part's `t` ([`super::plane`]), then the rim test on the computed
//! point.

use rug::Rational;

use super::super::bounds::{abs3, dot, eta, f3, gam, overflow_limit, unit, SLACK};
use super::plane::{plane_part, PlanePart};
use super::{on_ray_hit, Claim, NormalClaim};
use crate::geometry::Ray;
use crate::oracle::rational::{dot as qdot, point_at, sub as qsub};
use crate::real::Real;
use crate::shapes::Disc;

/// The claim for a disc formulation: `t` as for the plane, then the inside test
/// `|p − c|² ≤ r²` on the computed point. With `δᵢ` the bound on `pᵢ − cᵢ` (the point's bound plus
/// the rounding of the difference), the computed squared distance is within
/// `E = Σ(2|pcᵢ|δᵢ + δᵢ²) + γ(3)·Σ(|pcᵢ| + δᵢ)²` of the exact one and `r²` within `u·r²`; the
/// decision is claimed when `|r² − |p − c|²|` exceeds twice their sum.
pub(crate) fn disc_claim<R: Real>(
    dc: &Disc<R>,
    hesse: bool,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    // The supporting plane's part, shared with the plane claim.
    let (t, te, t_f, tol) = match plane_part(&dc.normal, &dc.center, hesse, ray, t_min, t_max)? {
        PlanePart::Miss => return Some(Claim::Miss),
        PlanePart::InRange { t, te, t_f, tol } => (t, te, t_f, tol),
    };
    // The hit it would be, whose point bound the rim test needs.
    let hit = on_ray_hit(
        ray,
        te,
        t_f,
        tol,
        tol,
        NormalClaim::Exact(dc.normal.clone()),
    );
    let p_tol = hit.p_tol;
    let (u, eta) = (unit::<R>(), eta::<R>());
    let (o, d) = crate::oracle::exact_ray(ray)?;
    let c = dc.center.to_rational()?;
    let r = dc.radius.to_rational()?;
    let pc = qsub(&point_at(&o, &d, &t), &c);
    let gap = (Rational::from(&r * &r) - qdot(&pc, &pc)).to_f64();
    let pcf = abs3(f3(&pc));
    let delta: [f64; 3] = std::array::from_fn(|i| p_tol[i] + u * (pcf[i] + p_tol[i]));
    let spread: [f64; 3] = std::array::from_fn(|i| pcf[i] + delta[i]);
    let rf = r.to_f64();
    let e = (0..3)
        .map(|i| 2.0 * pcf[i] * delta[i] + delta[i] * delta[i])
        .sum::<f64>()
        + gam(3.0, u) * dot(spread, spread)
        + u * rf * rf
        + 4.0 * eta;
    let limit = overflow_limit::<R>();
    if !(dot(spread, spread) <= limit / 16.0 && rf * rf <= limit / 16.0) {
        return None;
    }
    let margin = 2.0 * e * SLACK;
    if !margin.is_finite() {
        // A point bound that is infinite (its f64 products underflow) decides nothing; and
        // 0·∞ must not turn into a NaN margin that every comparison fails
        // (`exact_disc_claim_with_an_unbounded_point_is_no_claim`).
        return None;
    }
    if gap < -margin {
        return Some(Claim::Miss);
    }
    if gap <= margin {
        return None;
    }
    Some(Claim::Hit(hit))
}
