//! A ray of a software precision rounded to the hardware float its scene's BVH is in
//! ([`crate::real::BvhScalar`]), with what the rounding may have moved it ([`RoundedRay`]).
//!
//! The primitive tests run in the precision `R`; the BVH only has to be *conservative*: every
//! primitive whose box the exact `R` ray meets within the query's interval must be visited.
//! The boxes are rounded outward from `R`, so they contain the `R` boxes; what is left is the
//! ray, whose origin and direction need not be representable in the BVH's float `T`.

use crate::geometry::{Ray, Vec3};
use crate::real::Real;
use crate::shapes::Aabb;

/// A hardware float a BVH may be built in for a wider precision: `f32` or `f64`.
pub trait BvhFloat: Real + Copy {
    /// The smallest positive normal value.
    const MIN_NORMAL: Self;
    /// The largest value of `Self` at or below `x`.
    fn below<R: Real>(x: &R) -> Self;
    /// The smallest value of `Self` at or above `x`.
    fn above<R: Real>(x: &R) -> Self;
}

impl BvhFloat for f64 {
    const MIN_NORMAL: f64 = f64::MIN_POSITIVE;
    #[inline]
    fn below<R: Real>(x: &R) -> f64 {
        x.to_f64_down()
    }
    #[inline]
    fn above<R: Real>(x: &R) -> f64 {
        x.to_f64_up()
    }
}

impl BvhFloat for f32 {
    const MIN_NORMAL: f32 = f32::MIN_POSITIVE;
    // Directed roundings compose: rounding down to f64 and then down to f32 is rounding down to
    // f32, the f32 values being f64 values.
    #[inline]
    fn below<R: Real>(x: &R) -> f32 {
        let v = x.to_f64_down();
        let y = v as f32;
        if f64::from(y) > v {
            y.next_down()
        } else {
            y
        }
    }
    #[inline]
    fn above<R: Real>(x: &R) -> f32 {
        let v = x.to_f64_up();
        let y = v as f32;
        if f64::from(y) < v {
            y.next_up()
        } else {
            y
        }
    }
}

/// The box `b` of precision `R` rounded outward to the BVH's float `T`: each lower corner
/// coordinate rounded down, each upper one up, so the result contains `b` (the boxes a software
/// precision's BVH is built over).
#[must_use]
pub fn rounded_outward<R: Real, T: BvhFloat>(b: &Aabb<R>) -> Aabb<T> {
    Aabb {
        min: b.min.map(T::below),
        max: b.max.map(T::above),
    }
}

/// How a [`RoundedRay`] is traversed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RoundedKind {
    /// The ray is exactly representable in `T`: the BVH's own robust traversal, unchanged (so
    /// `Mp<53>` visits what `f64` visits, in the same order).
    Exact,
    /// Rounded: slab distances widened by the per-axis slack and the larger relative margin.
    Widened,
    /// The ray does not fit `T` (a component beyond its range, or a direction that rounds to
    /// zero): every primitive is a candidate.
    Everything,
}

/// A ray of precision `R` rounded to the BVH's float `T`, for a conservative traversal.
///
/// Per axis `a`, the origin `o` lies in `[o↓, o↑]` and the direction `d` in `[d↓, d↑]` (the
/// directed roundings to `T`); the rounded ray is `(o↓, d↓)`. Its slab distance
/// `t̃ = fl((b − o↓)·fl(1/d↓))` then relates to the exact `t = (b − o)/d` by
///
/// `|t − t̃| ≤ γ(6)·|t̃| + (o↑ − o↓)·|fl(1/d↓)|·(1 + 4u)`:
///
/// - `γ(3)` for the three roundings of the slab arithmetic (Ize 2013, as the native test);
/// - `2u (1 + 2u)` for the direction: `d↑ − d↓` is at most one ulp, `≤ 2u·|d↓|` when `d↓` is
///   normal, so `d↓/d` is within that of 1;
/// - the absolute term for the origin: `|o − o↓| ≤ o↑ − o↓`, divided by `|d|`.
///
/// The traversal subtracts the slack `= 2·fl((o↑ − o↓)·|fl(1/d↓)|)` from each near and adds
/// it to each far slab distance (twice the bound: the product's and the sum's roundings are
/// inside the factor 2), and widens exits and the query interval by `2γ(8)` instead of `2γ(3)`
/// (`γ(6)`, one more rounding for the slack's sum, one for the margin's product; every term
/// rounded up). An axis where the direction rounds to a subnormal or zero gets an infinite
/// slack: it prunes nothing.
#[derive(Clone, Debug)]
pub struct RoundedRay<T> {
    pub(crate) ray: Ray<T>,
    /// Per axis, what the origin's rounding can move a slab distance (0 where exact).
    pub(crate) slack: Vec3<T>,
    pub(crate) kind: RoundedKind,
}

impl<T: BvhFloat> RoundedRay<T> {
    /// `ray` rounded to `T`; `None` when `ray` itself is invalid (a NaN/∞ component or a zero
    /// direction: [`Ray::is_valid`]), a query that misses everything.
    #[must_use]
    pub fn new<R: Real>(ray: &Ray<R>) -> Option<Self> {
        if !ray.is_valid() {
            return None;
        }
        let mut o = [T::zero(); 3];
        let mut d = [T::zero(); 3];
        let mut slack = [T::zero(); 3];
        let mut exact = true;
        let mut fits = true;
        for a in 0..3 {
            let (o_lo, o_hi) = (T::below(&ray.o[a]), T::above(&ray.o[a]));
            let (d_lo, d_hi) = (T::below(&ray.d[a]), T::above(&ray.d[a]));
            o[a] = o_lo;
            d[a] = d_lo;
            let (o_exact, d_exact) = (o_lo == o_hi, d_lo == d_hi);
            exact &= o_exact && d_exact;
            fits &= o_lo.is_finite() && o_hi.is_finite() && d_lo.is_finite() && d_hi.is_finite();
            // A rounded direction must be normal for its relative error to be ≤ 2u; else this
            // axis prunes nothing.
            let normal = |x: T| x.abs() >= T::MIN_NORMAL;
            slack[a] = if !(d_exact || normal(d_lo) && normal(d_hi)) {
                T::infinity()
            } else if o_exact {
                T::zero()
            } else {
                // The origin's error over the direction; ∞ for d↓ = 0 (then d is exactly 0 and
                // the ray parallel to the slab: whether it is inside depends on the lost bits).
                let inv = (T::one() / d_lo).abs();
                T::lit(2.0) * ((o_hi - o_lo) * inv)
            };
        }
        let ray_t = Ray::new(Vec3::new(o[0], o[1], o[2]), Vec3::new(d[0], d[1], d[2]));
        let kind = if !fits || !ray_t.is_valid() {
            RoundedKind::Everything
        } else if exact {
            RoundedKind::Exact
        } else {
            RoundedKind::Widened
        };
        Some(RoundedRay {
            ray: ray_t,
            slack: Vec3::new(slack[0], slack[1], slack[2]),
            kind,
        })
    }

    /// **Deliberately not conservative, for tests only**: the rounded ray traversed as if it
    /// were the exact one (no slack, the native margins), the naive port of a wide ray to a
    /// float BVH. The tests show it dropping boxes that the exact ray meets.
    #[doc(hidden)]
    #[must_use]
    pub fn as_exact_test_only(mut self) -> Self {
        if self.kind == RoundedKind::Widened {
            self.kind = RoundedKind::Exact;
        }
        self
    }
}
