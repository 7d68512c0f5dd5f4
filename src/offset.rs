//! Spawning secondary rays from a hit: the strategies that fight self-intersection ("acne").
//!
//! | strategy | what it does | source |
//! |---|---|---|
//! | `none` | start exactly at the hit point, `t_min = 0` | — |
//! | `epsilon[:E]` | `t_min = E` (default `1e-4`) along a unit direction | the classic fix |
//! | `scaled` | `t_min = RayEpsilon·(1 + max|pᵢ|)`, `RayEpsilon = 1500·u` (8.94e-5 in `f32`) | Mitsuba 3 before PR #1962 |
//! | `error-bound` | push the origin out of the hit point's error box along the normal, then one more ulp | pbrt-v4 `OffsetRayOrigin` |
//! | `int-offset` | move each coordinate by `256·nᵢ` representable values (by `nᵢ/65536` near the origin, `|pᵢ| < 1/32`) | Wächter & Binder, RTG ch. 6 |
//! | `skip-self` | no offset; the spawned ray ignores the primitive it starts on | Cycles |

use std::fmt;
use std::str::FromStr;

use crate::geometry::{Ray, Vec3};
use crate::real::Real;
use crate::shapes::Hit;

/// The fraction of a shadow ray's length kept clear at the far end, so a sample point on an
/// emitter's surface does not occlude itself (pbrt-v4's `ShadowEpsilon`).
pub const SHADOW_EPSILON: f64 = 1e-4;

/// How a secondary ray leaves a surface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OffsetStrategy {
    /// No offset at all.
    None,
    /// A fixed `t_min` (distance along a unit direction).
    Epsilon(f64),
    /// `t_min` relative to the hit point's magnitude (Mitsuba 3's old rule).
    Scaled,
    /// pbrt-v4's error-bound offset along the normal.
    ErrorBound,
    /// Wächter & Binder's integer-bit offset along the normal.
    IntOffset,
    /// Ignore the originating primitive (no offset).
    SkipSelf,
}

impl OffsetStrategy {
    /// The strategy's place in [`Self::ALL`] (an epsilon of any size in the epsilon's place): a
    /// fixed order, for ties. Derived from `ALL` — the position of the variant with the same
    /// [`std::mem::discriminant`] — so the order is written once; a linear scan of six entries,
    /// cheap enough for the sorts that call it.
    ///
    /// # Panics
    /// Only if `ALL` lacks a variant (a new strategy not added there); the unit test
    /// `rank_is_the_place_in_all` checks every entry.
    #[must_use]
    pub fn rank(self) -> usize {
        let variant = std::mem::discriminant(&self);
        Self::ALL
            .iter()
            .position(|s| std::mem::discriminant(s) == variant)
            .expect("OffsetStrategy::ALL holds every variant")
    }

    /// Every strategy (with the default epsilon), in table order.
    pub const ALL: [OffsetStrategy; 6] = [
        OffsetStrategy::None,
        OffsetStrategy::Epsilon(1e-4),
        OffsetStrategy::Scaled,
        OffsetStrategy::ErrorBound,
        OffsetStrategy::IntOffset,
        OffsetStrategy::SkipSelf,
    ];
}

impl fmt::Display for OffsetStrategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OffsetStrategy::None => f.write_str("none"),
            OffsetStrategy::Epsilon(e) if *e == 1e-4 => f.write_str("epsilon"),
            OffsetStrategy::Epsilon(e) => write!(f, "epsilon:{e}"),
            OffsetStrategy::Scaled => f.write_str("scaled"),
            OffsetStrategy::ErrorBound => f.write_str("error-bound"),
            OffsetStrategy::IntOffset => f.write_str("int-offset"),
            OffsetStrategy::SkipSelf => f.write_str("skip-self"),
        }
    }
}

impl FromStr for OffsetStrategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let expected = "expected none, epsilon[:E], scaled, error-bound, int-offset or skip-self";
        Ok(match s {
            "none" => OffsetStrategy::None,
            "epsilon" => OffsetStrategy::Epsilon(1e-4),
            "scaled" => OffsetStrategy::Scaled,
            "error-bound" => OffsetStrategy::ErrorBound,
            "int-offset" => OffsetStrategy::IntOffset,
            "skip-self" => OffsetStrategy::SkipSelf,
            _ => match s.strip_prefix("epsilon:").map(str::parse::<f64>) {
                Some(Ok(e)) if e.is_finite() && e >= 0.0 => OffsetStrategy::Epsilon(e),
                Some(_) => return Err(format!("bad epsilon in `{s}`: need a finite E ≥ 0")),
                None => return Err(format!("unknown offset strategy `{s}`; {expected}")),
            },
        })
    }
}

/// A spawned ray with its valid parameter range and, for `skip-self`, the primitive to ignore.
#[derive(Clone, Debug)]
pub struct Spawn<R> {
    /// The ray (origin possibly moved off the surface).
    pub ray: Ray<R>,
    /// Lower end of the open interval of valid hits.
    pub t_min: R,
    /// Upper end.
    pub t_max: R,
    /// Primitive (scene-flat index) the ray must ignore.
    pub skip: Option<u32>,
}

/// pbrt-v4's `OffsetRayOrigin`: `d = |n|·p_error` is the extent of the error box along the normal;
/// moving by `d·n` (towards the side `w` leaves on) leaves the box, and one more representable
/// step away from the surface per component absorbs the rounding of that addition (past the
/// type's error bound, `up_one_rounding`, for one that errs by more than half an ulp).
#[must_use]
pub fn offset_error_bound<R: Real>(
    p: &Vec3<R>,
    p_error: &Vec3<R>,
    n: &Vec3<R>,
    w: &Vec3<R>,
) -> Vec3<R> {
    let d = n.abs().dot(p_error);
    let mut offset = n.scale(&d);
    if n.dot(w).lt_zero() {
        offset = -offset;
    }
    let po = p + &offset;
    let bump = |x: &R, o: &R| {
        if o.gt_zero() {
            x.up_one_rounding()
        } else if o.lt_zero() {
            x.down_one_rounding()
        } else {
            x.clone()
        }
    };
    Vec3::new(
        bump(&po.x, &offset.x),
        bump(&po.y, &offset.y),
        bump(&po.z, &offset.z),
    )
}

/// Wächter & Binder (RTG ch. 6): move each coordinate `int_scale·nᵢ` representable values along
/// the normal (oriented to `w`'s side), which scales the offset with the coordinate's magnitude as
/// rounding errors scale; near the origin (`|pᵢ| < 1/32`), where ulps get tiny, add
/// `nᵢ·float_scale` instead. Constants: origin 1/32, float_scale 1/65536, int_scale 256.
#[must_use]
pub fn offset_int<R: Real>(p: &Vec3<R>, n: &Vec3<R>, w: &Vec3<R>) -> Vec3<R> {
    let n = if n.dot(w).lt_zero() { -n } else { n.clone() };
    let origin = R::lit(1.0 / 32.0);
    let float_scale = R::lit(1.0 / 65536.0);
    let int_scale = R::lit(256.0);
    let one = |pi: &R, ni: &R| {
        if pi.abs() < origin {
            pi.clone() + float_scale.clone() * ni
        } else {
            // The C code converts int_scale·n to int (truncation towards zero).
            let k = (int_scale.clone() * ni).to_f64().trunc() as i64;
            pi.step_ulps(k)
        }
    };
    Vec3::new(one(&p.x, &n.x), one(&p.y, &n.y), one(&p.z, &n.z))
}

impl OffsetStrategy {
    /// `t_min` for a ray leaving `p` along a direction of length `dir_len`.
    fn t_min<R: Real>(&self, p: &Vec3<R>, dir_len: &R) -> R {
        match self {
            OffsetStrategy::Epsilon(e) => R::lit(*e) / dir_len,
            OffsetStrategy::Scaled => {
                let ray_epsilon = R::lit(1500.0) * R::unit_roundoff();
                let m = p.abs().max_component();
                ray_epsilon * (R::one() + m) / dir_len
            }
            _ => R::zero(),
        }
    }

    /// The origin a spawned ray starts from.
    fn origin<R: Real>(&self, hit: &Hit<R>, w: &Vec3<R>) -> Vec3<R> {
        match self {
            OffsetStrategy::ErrorBound => offset_error_bound(&hit.p, &hit.p_error, &hit.n, w),
            OffsetStrategy::IntOffset => offset_int(&hit.p, &hit.n, w),
            _ => hit.p.clone(),
        }
    }

    /// A ray leaving the hit (on primitive `prim`) along the unit direction `dir`, unbounded.
    #[must_use]
    pub fn spawn<R: Real>(&self, hit: &Hit<R>, prim: u32, dir: &Vec3<R>) -> Spawn<R> {
        let o = self.origin(hit, dir);
        let t_min = self.t_min(&hit.p, &R::one());
        Spawn {
            ray: Ray::new(o, dir.clone()),
            t_min,
            t_max: R::infinity(),
            skip: matches!(self, OffsetStrategy::SkipSelf).then_some(prim),
        }
    }

    /// A shadow ray from the hit towards `target`: direction `target − origin`, so the target sits
    /// at `t = 1`; valid hits lie in `(t_min, 1 − SHADOW_EPSILON)`.
    #[must_use]
    pub fn spawn_to<R: Real>(&self, hit: &Hit<R>, prim: u32, target: &Vec3<R>) -> Spawn<R> {
        let w = target - &hit.p;
        let o = self.origin(hit, &w);
        let d = target - &o;
        let t_min = self.t_min(&hit.p, &d.length());
        Spawn {
            ray: Ray::new(o, d),
            t_min,
            t_max: R::one() - R::lit(SHADOW_EPSILON),
            skip: matches!(self, OffsetStrategy::SkipSelf).then_some(prim),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `rank` is the place in `ALL`, and an epsilon of any size takes the epsilon's place.
    #[test]
    fn rank_is_the_place_in_all() {
        for (i, s) in OffsetStrategy::ALL.into_iter().enumerate() {
            assert_eq!(s.rank(), i, "{s}");
        }
        assert_eq!(OffsetStrategy::Epsilon(0.5).rank(), 1);
        assert_eq!(OffsetStrategy::Epsilon(0.0).rank(), 1);
    }
}
