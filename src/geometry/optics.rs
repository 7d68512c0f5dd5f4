//! Specular directions in the precision `R`: mirror reflection and Snell refraction with total
//! internal reflection. Every step is a `Real` operation, so an `Mp<256>` chain of bounces stays a
//! 256-bit program (no detour through `f64`).

use super::Vec3;
use crate::real::Real;

/// Mirror reflection of `d` about the unit normal `n`: `d − 2(d·n)·n`.
///
/// Either orientation of `n` gives the same direction. The result has the length of `d` up to
/// rounding; callers that need a unit vector normalise it.
#[must_use]
pub fn reflect<R: Real>(d: &Vec3<R>, n: &Vec3<R>) -> Vec3<R> {
    let k = R::lit(2.0) * d.dot(n);
    d - &n.scale(&k)
}

/// What Snell's law gives at a smooth interface.
#[derive(Clone, Debug, PartialEq)]
pub enum Refraction<R> {
    /// The ray is transmitted.
    Transmitted {
        /// Unit refracted direction.
        dir: Vec3<R>,
        /// Cosine of the incidence angle, `−d·n` (in `[0, 1]` for a unit `d` and a facing `n`).
        cos_i: R,
        /// Cosine of the transmission angle, `√(1 − sin²θt)`.
        cos_t: R,
    },
    /// `sin²θt ≥ 1`: total internal reflection, nothing is transmitted.
    TotalInternal {
        /// Cosine of the incidence angle, `−d·n`.
        cos_i: R,
    },
}

/// Refraction of the unit direction `d` through an interface with unit normal `n` facing the
/// incoming side (`d·n ≤ 0`), where `eta = η_i/η_t` is the ratio of the indices of the medium the
/// ray comes from and the medium it enters.
///
/// Steps, all in `R`:
/// 1. `cos_i = −d·n`;
/// 2. `sin²θi = (1 − cos_i)(1 + cos_i)` — the factored form, because `1 − cos_i` is exact
///    (Sterbenz) for `cos_i ∈ [½, 1]`, where `1 − cos_i²` would lose the small `sin²θi` of
///    near-normal incidence to cancellation;
/// 3. `sin²θt = η²·sin²θi`; total internal reflection when `sin²θt ≥ 1`;
/// 4. `cos_t = √(1 − sin²θt)`;
/// 5. Snell: `t = η·d + (η·cos_i − cos_t)·n`, normalised (unit in exact arithmetic; the division
///    removes the few ulps the rounding of step 5 leaves).
///
/// Preconditions: `d` and `n` unit, `eta > 0` finite. A non-facing `n` (`cos_i < 0`) is not
/// rejected; the result is then the refraction of the mirrored incidence, meaningless but finite.
#[must_use]
pub fn refract<R: Real>(d: &Vec3<R>, n: &Vec3<R>, eta: &R) -> Refraction<R> {
    let cos_i = -d.dot(n);
    let sin2_i = (R::one() - &cos_i) * (R::one() + &cos_i);
    // Clamp: for |cos_i| a rounding above 1 the factored product is a tiny negative number.
    let sin2_i = sin2_i.max_of(R::zero());
    let sin2_t = eta.sqr() * sin2_i;
    if sin2_t >= R::one() {
        return Refraction::TotalInternal { cos_i };
    }
    let cos_t = (R::one() - sin2_t).sqrt();
    let k = eta.clone() * &cos_i - &cos_t;
    let dir = (&d.scale(eta) + &n.scale(&k)).normalize();
    Refraction::Transmitted { dir, cos_i, cos_t }
}

/// A deliberately weak [`refract`]: the same steps, except that `cos_t` is computed in `f64` and
/// rounded back to `R` — what raycheck's Whitted integrator did before secondary geometry was
/// computed in `R`. Not used for rendering: it exists so that the precision checks of specular
/// chains (`tests/chain.rs`, `examples/chain_table.rs`) can show that they catch such a leak.
#[must_use]
pub fn refract_cos_t_f64<R: Real>(d: &Vec3<R>, n: &Vec3<R>, eta: &R) -> Refraction<R> {
    match refract(d, n, eta) {
        Refraction::Transmitted { cos_i, .. } => {
            let (ci, e) = (cos_i.to_f64(), eta.to_f64());
            let cos_t = R::lit((1.0 - e * e * (1.0 - ci * ci)).sqrt());
            let k = eta.clone() * &cos_i - &cos_t;
            let dir = (&d.scale(eta) + &n.scale(&k)).normalize();
            Refraction::Transmitted { dir, cos_i, cos_t }
        }
        tir => tir,
    }
}
