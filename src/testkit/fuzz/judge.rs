//! Judging a formulation's answer against its exact claim ([`judge`]: `exact-hit-miss`,
//! `exact-t`, `exact-point`, `exact-normal`), per query for every formulation of a family at
//! once ([`Claims`]) or for one ([`judge_exact`]), with `exact-claim-agrees-with-oracle` on
//! every claim.

use rug::Float;

use super::bounds::{diff_prec, norm, within};
use super::claims::{exact_claim, exact_minus, reproject_tol, Claim, NormalClaim};
use crate::geometry::Ray;
use crate::oracle::{exact_hit, ExactHit};
use crate::real::Real;
use crate::shapes::{Formulation, Hit, Shape, SphereMethod};

/// Set by the ignored test `exact_judgement_cost` (`tests/fuzz_regressions.rs`) to measure what
/// the exact judgement costs; never set by the fuzz targets.
pub static SKIP_EXACT_JUDGEMENT: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Judges a formulation's answer `hit` against `claim` (see [`exact_claim`]); `Err` names the
/// failed check: `exact-hit-miss`, `exact-t` (the nearest exact root within the bound),
/// `exact-point`, `exact-normal`.
///
/// # Errors
/// A message describing the first disagreement.
pub fn judge<R: Real>(claim: &Claim<R>, ray: &Ray<R>, hit: Option<&Hit<R>>) -> Result<(), String> {
    let c = match (claim, hit) {
        (Claim::Miss, None) => return Ok(()),
        (Claim::Miss, Some(h)) => {
            return Err(format!(
                "check `exact-hit-miss` failed: the exact answer is a clear miss, the formulation hit at t = {:?}",
                h.t
            ))
        }
        (Claim::Hit(c), None) => {
            return Err(format!(
                "check `exact-hit-miss` failed: the exact answer is a clear hit at t ≈ {:e}, the formulation missed",
                c.t.to_float(64).to_f64()
            ))
        }
        (Claim::Hit(c), Some(_)) => c,
    };
    let h = hit.expect("matched above");
    let prec = diff_prec::<R>();
    let Some(tq) = h.t.to_rational() else {
        return Err(format!("check `exact-t` failed: t = {:?}", h.t));
    };
    let err = -exact_minus(&c.t, &c.t_f, &tq);
    if !within(err.abs(), c.t_tol) {
        return Err(format!(
            "check `exact-t` failed: t = {:?} is {err:e} from the exact nearest root {:e} (bound {:e}, {:.1} ulp off)",
            h.t,
            c.t.to_float(64).to_f64(),
            c.t_tol,
            crate::oracle::ulp_error(&h.t, &c.t)
        ));
    }
    let te = &c.t_f;
    let (o, d) = crate::oracle::exact_ray(ray).ok_or("invalid ray")?;
    for i in 0..3 {
        let Some(pi) = h.p[i].to_rational() else {
            return Err(format!("check `exact-point` failed: p = {:?}", h.p));
        };
        let pe = Float::with_val(prec, Float::with_val(prec, te * &d[i]) + &o[i]);
        let diff = Float::with_val(prec, &pe - &pi).to_f64();
        if !within(diff.abs(), c.p_tol[i]) {
            return Err(format!(
                "check `exact-point` failed: p[{i}] = {:?} is {diff:e} from o + t·d at the exact t (bound {:e})",
                h.p[i], c.p_tol[i]
            ));
        }
    }
    match &c.normal {
        NormalClaim::Exact(n) if h.n != *n => Err(format!(
            "check `exact-normal` failed: n = {:?}, expected exactly {n:?}",
            h.n
        )),
        NormalClaim::Near(n, tol) => {
            let diff: Option<Vec<f64>> = (0..3)
                .map(|i| {
                    let q = h.n[i].to_rational()?;
                    Some(Float::with_val(prec, &n[i] - &q).to_f64())
                })
                .collect();
            let dist = diff.map_or(f64::NAN, |v| norm([v[0], v[1], v[2]]));
            let n: Vec<f64> = n.iter().map(Float::to_f64).collect();
            if dist <= *tol {
                Ok(())
            } else {
                Err(format!(
                    "check `exact-normal` failed: n = {:?} is {dist:e} from the exact {n:?} (bound {tol:e})",
                    h.n
                ))
            }
        }
        _ => Ok(()),
    }
}

/// The claims of every formulation of a shape's family on one query, derived once (the oracle
/// consulted once): the fuzz targets run each query through every formulation, and the exact
/// arithmetic is the bulk of their cost. Spheres share one claim (only Haines's re-projected
/// point has its own bound) and the two box formulations another.
pub struct Claims<R: Real> {
    claims: Vec<(Formulation, Option<Claim<R>>)>,
}

impl<R: Real> Claims<R> {
    /// No claims (every formulation's answer passes): for measuring what the judgement costs.
    #[must_use]
    pub fn none() -> Self {
        Claims { claims: Vec::new() }
    }

    /// Derives the claims, and checks `exact-claim-agrees-with-oracle` on them.
    ///
    /// # Panics
    /// When a claim disagrees with the oracle's `exact_hit`.
    #[must_use]
    pub fn new(shape: &Shape<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> Self {
        let mut claims: Vec<(Formulation, Option<Claim<R>>)> = Vec::new();
        for f in Formulation::ALL {
            if f.kind() != shape.kind() {
                continue;
            }
            // Reuse the family's shared claim where there is one.
            let shared =
                match (shape, claims.first()) {
                    (Shape::Box(_), Some((_, c))) => Some(c.clone()),
                    (Shape::Sphere(s), Some((_, c))) => Some(c.as_ref().map(|c| {
                        reproject_tol(c, s, f == Formulation::Sphere(SphereMethod::Haines))
                    })),
                    _ => None,
                };
            let claim = match shared {
                Some(c) => c,
                None => exact_claim(shape, f, ray, t_min, t_max),
            };
            claims.push((f, claim));
        }
        if claims.iter().any(|(_, c)| c.is_some()) {
            let oracle = exact_hit(shape, ray, t_min, t_max);
            for (f, claim) in &claims {
                if let Some(claim) = claim {
                    assert_agrees_with_oracle(claim, oracle.as_ref(), shape, *f, ray, t_min, t_max);
                }
            }
        }
        Claims { claims }
    }

    /// [`judge`]s formulation `f`'s answer against its claim (`Ok` without one).
    ///
    /// # Errors
    /// The failed check's message.
    pub fn judge(&self, f: Formulation, ray: &Ray<R>, hit: Option<&Hit<R>>) -> Result<(), String> {
        match self.claims.iter().find(|(g, _)| *g == f) {
            Some((_, Some(claim))) => judge(claim, ray, hit),
            _ => Ok(()),
        }
    }
}

/// The exact judgement of one formulation on one query: [`exact_claim`], then [`judge`], and
/// `exact-claim-agrees-with-oracle`: a claimed hit is the oracle's `exact_hit` (same `t`), a
/// claimed miss is its miss.
///
/// # Errors
/// The failed check's message.
pub fn judge_exact<R: Real>(
    shape: &Shape<R>,
    f: Formulation,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: Option<&Hit<R>>,
) -> Result<(), String> {
    let Some(claim) = exact_claim(shape, f, ray, t_min, t_max) else {
        return Ok(());
    };
    let oracle = exact_hit(shape, ray, t_min, t_max);
    assert_agrees_with_oracle(&claim, oracle.as_ref(), shape, f, ray, t_min, t_max);
    judge(&claim, ray, hit)
}

/// `exact-claim-agrees-with-oracle`: a claimed hit is the oracle's `exact_hit` (same `t`), a
/// claimed miss is its miss.
///
/// # Panics
/// When they disagree, printing the query.
fn assert_agrees_with_oracle<R: Real>(
    claim: &Claim<R>,
    oracle: Option<&ExactHit>,
    shape: &Shape<R>,
    f: Formulation,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) {
    let agrees = match (claim, oracle) {
        (Claim::Miss, None) => true,
        (Claim::Hit(c), Some(h)) => c.t == h.t,
        _ => false,
    };
    assert!(
        agrees,
        "check `exact-claim-agrees-with-oracle` failed for {f} in {}: claim {claim:?}, oracle {oracle:?}\n  shape: {shape:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})",
        R::NAME
    );
}
