//! Axis-aligned box: the slabs test (lecture slide 59), plain and robust (Ize, JCGT 2013).
//!
//! ## IEEE behaviour for zero direction components
//! With `d_i = ±0`, `1/d_i = ±∞` and the slab distances are `±∞` — or NaN, `0·∞`, when the origin
//! lies exactly on a slab plane. The near bound is chosen by the *sign bit* of `1/d_i` (Williams et
//! al. 2005), and every update is written `if t0 > t_near { t_near = t0 }`, which ignores NaN. The
//! outcome, the same for `+0` and `−0`: a ray parallel to a slab counts as inside it when its origin
//! is inside or *on* the slab's planes, and misses the box otherwise.

use crate::geometry::{Ray, Vec3};
use crate::real::{Interval, Real};

use super::{ExactRoots, Hit, ShapeError};

/// The box `[min, max]` (closed).
#[derive(Clone, Debug, PartialEq)]
pub struct Aabb<R> {
    /// Lower corner.
    pub min: Vec3<R>,
    /// Upper corner.
    pub max: Vec3<R>,
}

// The names (command line, tables) are clap `ValueEnum`'s: the variant in kebab case.
super::method_enum! {
/// How to intersect a box.
pub enum BoxMethod {
    /// The slabs test as on slide 59.
    Slabs,
    /// Ize's robust slabs: `t_far` scaled by `1 + 2·γ(3)` so rounding cannot open a gap between
    /// `t_near` and `t_far` (Ize 2013; Embree's `1 + 3·FLT_EPSILON`, pbrt-v4's `Bounds3::IntersectP`).
    RobustSlabs,
}
}

/// The factor `1 + 2·γ(3)` of the robust slab test, in `R`.
///
/// Computed from [`Real::gamma`], never from a decimal literal: ports of the watertight paper
/// wrote `1.0f + 2e-23f` for `1 + 2⁻²³`, which in `f32` is exactly `1.0` (2e-23 is far below half
/// an ulp of 1) and silently turns the widening off. The tests check this factor is `> 1`.
#[must_use]
pub fn robust_far_scale<R: Real>() -> R {
    R::one() + R::lit(2.0) * R::gamma(3)
}

/// The slab distances of a ray through a box: `t_near ≤ t_far` when they overlap.
#[derive(Clone, Debug, PartialEq)]
pub struct SlabSpan<R> {
    /// Entry distance (−∞ when the origin is inside every slab).
    pub t_near: R,
    /// Exit distance.
    pub t_far: R,
    /// The exit distance the overlap test used: `t_far` itself for [`BoxMethod::Slabs`],
    /// `t_far·(1 + 2γ(3))` for [`BoxMethod::RobustSlabs`] (`t_far·(1 − 2γ(3))` when `t_far < 0`:
    /// always moved up). Traversal compares this one with the ray's `t_min`.
    pub t_far_test: R,
    /// Axis of the entry plane (`None` when no slab constrained the entry).
    pub near_axis: Option<usize>,
    /// Axis of the exit plane.
    pub far_axis: Option<usize>,
}

impl<R: Real> Aabb<R> {
    /// A box; corners finite and `min ≤ max` componentwise.
    ///
    /// # Errors
    /// [`ShapeError::NotFinite`] or [`ShapeError::InvertedBox`].
    pub fn new(min: Vec3<R>, max: Vec3<R>) -> Result<Self, ShapeError> {
        if !min.is_finite() {
            return Err(ShapeError::NotFinite { field: "min" });
        }
        if !max.is_finite() {
            return Err(ShapeError::NotFinite { field: "max" });
        }
        for axis in 0..3 {
            if min[axis] > max[axis] {
                return Err(ShapeError::InvertedBox { axis });
            }
        }
        Ok(Aabb { min, max })
    }

    /// True when `p` lies in the closed box.
    #[must_use]
    pub fn contains(&self, p: &Vec3<R>) -> bool {
        (0..3).all(|i| self.min[i] <= p[i] && p[i] <= self.max[i])
    }

    /// The slab distances along the ray with the reciprocal direction `inv_d` precomputed
    /// (`1/d_i`, ±∞ for zero components); `None` when the slabs do not overlap (`t_near >
    /// t_far_test`).
    #[must_use]
    pub fn slabs(&self, o: &Vec3<R>, inv_d: &Vec3<R>, m: BoxMethod) -> Option<SlabSpan<R>> {
        let mut t_near = -R::infinity();
        let mut t_far = R::infinity();
        let mut near_axis = None;
        let mut far_axis = None;
        for axis in 0..3 {
            let inv = &inv_d[axis];
            // Near and far planes by the sign bit of 1/d (so −0 and +0 behave alike).
            let (near_b, far_b) = if inv.is_sign_negative() {
                (&self.max[axis], &self.min[axis])
            } else {
                (&self.min[axis], &self.max[axis])
            };
            let t0 = (near_b.clone() - &o[axis]) * inv;
            let t1 = (far_b.clone() - &o[axis]) * inv;
            // NaN (origin on the plane, d_i = 0) fails both comparisons and is ignored.
            if t0 > t_near {
                t_near = t0;
                near_axis = Some(axis);
            }
            if t1 < t_far {
                t_far = t1;
                far_axis = Some(axis);
            }
        }
        // Scaling the minimum equals the minimum of the scaled values: rounding is monotone.
        // A factor > 1 raises a positive t_far but lowers a negative one (a box behind the
        // origin, with t_min < 0), so a negative t_far is scaled by 1 − 2γ(3) instead: the
        // widening always moves t_far up (as the BVH's `raise` does).
        let t_far_test = match m {
            BoxMethod::Slabs => t_far.clone(),
            BoxMethod::RobustSlabs if t_far < R::zero() => {
                t_far.clone() * (R::one() - R::lit(2.0) * R::gamma(3))
            }
            BoxMethod::RobustSlabs => t_far.clone() * robust_far_scale::<R>(),
        };
        if t_near > t_far_test {
            return None;
        }
        Some(SlabSpan {
            t_near,
            t_far,
            t_far_test,
            near_axis,
            far_axis,
        })
    }

    /// The nearest hit in `(t_min, t_max)`: the entry point if it is in range, else the exit point
    /// (a ray starting inside). The hit point is `o + t·d` clamped into the box with the hit face's
    /// coordinate set exactly to the face: it then lies exactly on the box surface, so `p_error` is
    /// zero (as pbrt-v4 does for its disk by setting `z = height`).
    #[must_use]
    pub fn intersect(&self, m: BoxMethod, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        if R::CERTIFIED {
            return super::certified::intersect(
                &super::Shape::Box(self.clone()),
                ray,
                t_min,
                t_max,
            );
        }
        if !ray.is_valid() {
            return None;
        }
        let inv_d = ray.d.map(|c| R::one() / c);
        let span = self.slabs(&ray.o, &inv_d, m)?;
        let (t, axis, entering) = if span.t_near > *t_min && span.t_near < *t_max {
            (span.t_near, span.near_axis?, true)
        } else if span.t_far > *t_min && span.t_far < *t_max {
            (span.t_far, span.far_axis?, false)
        } else {
            return None;
        };
        let d_neg = ray.d[axis].is_sign_negative();
        // Entering through the face the ray faces; leaving through the opposite one.
        let on_max = entering == d_neg;
        let face = if on_max {
            self.max[axis].clone()
        } else {
            self.min[axis].clone()
        };
        let p = ray.at(&t).max(&self.min).min(&self.max);
        let p = match axis {
            0 => Vec3::new(face, p.y, p.z),
            1 => Vec3::new(p.x, face, p.z),
            _ => Vec3::new(p.x, p.y, face),
        };
        let sign = if on_max { R::one() } else { -R::one() };
        let mut n = Vec3::zero();
        match axis {
            0 => n.x = sign,
            1 => n.y = sign,
            _ => n.z = sign,
        }
        Some(Hit {
            t,
            p,
            n,
            bary: None,
            p_error: Vec3::zero(),
        })
    }

    /// An enclosure of the exact nearest hit's parameter in `(t_min, t_max)` (for
    /// [`super::Shape::hit_bound`]), or `None` when no exact hit exists.
    ///
    /// The exact slabs: per axis with `d_i ≠ 0`, `(b − o_i)/d_i` for the near and far planes,
    /// enclosed (one outward-rounded difference, one quotient by the exact `d_i`: the interval
    /// form of pbrt-v4's `γ(3)`-scaled slab distances, computed with the division itself so that
    /// an overflowing `1/d_i` cannot enter); an axis with `d_i = 0` constrains nothing when
    /// `o_i` lies in the closed slab and rules every hit out otherwise (as the oracle decides).
    /// The exact `t_near = max_i` and `t_far = min_i` are enclosed by the max and min of the
    /// endpoints (both are monotone). When an exact hit exists `t_near ≤ t_far`, in increasing
    /// order for [`super::nearest_exact_root`]: entry if in range, else exit (a ray from inside).
    #[must_use]
    pub fn exact_t_enclosure(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Interval<R>> {
        self.exact_roots(ray).enclosure(t_min, t_max)
    }

    /// The enclosures behind [`Self::exact_t_enclosure`] (its documentation): entry and exit,
    /// which certainly exist (the closed slabs certainly overlap) when `t_near < t_far` certainly.
    pub(crate) fn exact_roots(&self, ray: &Ray<R>) -> ExactRoots<R> {
        let pt = |x: &R| Interval::point(x.clone());
        match self.slab_hulls(ray, |b, o, d| &(&pt(b) - &pt(o)) / &pt(d)) {
            Some((near, far)) => slab_roots(near, far),
            None => ExactRoots::None,
        }
    }

    /// The static filter of the certified intersector ([`crate::shapes::certified`]): the slabs
    /// of [`Self::exact_roots`] computed plainly, `t̂ = fl(fl(b − o)/d)`, each with a forward
    /// bound instead of interval division: two roundings, `t̂ = T(1 + δ₁)(1 + δ₂)`, so `|t̂ − T|
    /// ≤ γ(2)·|T| ≤ γ(4)·|t̂|`, plus `η/2` for a quotient that underflows; each slab is enclosed
    /// as `[fl(t̂ − e), fl(t̂ + e)]` with `e = fl(6u·|t̂|) + η`, the two units of `u·|t̂|` beyond
    /// `4u` covering the rounding of `e` and of the endpoints (no outward step). The bound is per
    /// slab, relative to its own `t̂`: a shadow ray leaving a face has a near slab at `t ≈ 0`
    /// whose sign must be certain, which a bound scaled by the box's far slab would not give.
    /// The exact `t_near = maxᵢ` and `t_far = minᵢ` are enclosed by the max and min of the ends
    /// (both are monotone). An axis with `d = 0` is decided exactly, as there. `weak` drops the
    /// bounds (test-only variant).
    pub(crate) fn static_roots(&self, ray: &Ray<R>, weak: bool) -> ExactRoots<R> {
        let six_u = if weak {
            R::zero()
        } else {
            R::lit(6.0) * R::unit_roundoff()
        };
        let eta = if weak { R::zero() } else { R::zero().next_up() };
        let slab = |b: &R, o: &R, d: &R| {
            let t = (b.clone() - o) / d;
            let e = six_u.clone() * t.abs() + &eta;
            Interval {
                lo: t.clone() - &e,
                hi: t + e,
            }
        };
        let Some((near, far)) = self.slab_hulls(ray, slab) else {
            return ExactRoots::None;
        };
        // A quotient that overflowed (or a NaN, which finite inputs cannot give) decides
        // nothing; an infinite end left from the start is an axis not constraining.
        let finite = |x: &R| x.is_finite();
        if near.hi.is_nan() || far.lo.is_nan() || !finite(&near.hi) || !finite(&far.lo) {
            return ExactRoots::NoClaim;
        }
        slab_roots(near, far)
    }

    /// The slab loop of [`Self::exact_roots`] and [`Self::static_roots`]: with `slab(b, o, d)`
    /// an enclosure of the exact `(b − o)/d`, the enclosures of the exact `t_near = maxᵢ` of the
    /// near slabs and `t_far = minᵢ` of the far ones (both monotone, so the max and min of the
    /// ends); an axis with `d = 0` constrains nothing when `o` lies in the closed slab and rules
    /// every hit out otherwise (`None`), as the oracle decides.
    fn slab_hulls(
        &self,
        ray: &Ray<R>,
        slab: impl Fn(&R, &R, &R) -> Interval<R>,
    ) -> Option<(Interval<R>, Interval<R>)> {
        let mut near = Interval::point(-R::infinity());
        let mut far = Interval::point(R::infinity());
        for axis in 0..3 {
            let (o, d) = (&ray.o[axis], &ray.d[axis]);
            if d.is_zero() {
                if *o < self.min[axis] || *o > self.max[axis] {
                    return None;
                }
                continue;
            }
            let (near_b, far_b) = if d.is_sign_negative() {
                (&self.max[axis], &self.min[axis])
            } else {
                (&self.min[axis], &self.max[axis])
            };
            let t0 = slab(near_b, o, d);
            let t1 = slab(far_b, o, d);
            near = Interval {
                lo: near.lo.max_of(t0.lo),
                hi: near.hi.max_of(t0.hi),
            };
            far = Interval {
                lo: far.lo.min_of(t1.lo),
                hi: far.hi.min_of(t1.hi),
            };
        }
        Some((near, far))
    }
}

/// The entry and exit of a box from the enclosures of its exact `t_near` and `t_far`: an empty
/// overlap certain (exact `t_near > t_far`) is no exact hit; an overlap certain, both exist.
fn slab_roots<R: Real>(near: Interval<R>, far: Interval<R>) -> ExactRoots<R> {
    if near.lo > far.hi {
        return ExactRoots::None;
    }
    let exist = (near.hi <= far.lo).then_some(true);
    ExactRoots::ascending(near, far, exist)
}
