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
        // 1/dᵢ by `recip` (the same quotient; MPFR divides its integer 1, no one made).
        let inv_d = ray.d.map(R::recip);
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
    /// order for `nearest_exact_root`: entry if in range, else exit (a ray from inside).
    #[must_use]
    pub fn exact_t_enclosure(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Interval<R>> {
        self.exact_roots(ray).enclosure(t_min, t_max)
    }

    /// The enclosures behind [`Self::exact_t_enclosure`] (its documentation): entry and exit,
    /// which certainly exist (the closed slabs certainly overlap) when `t_near < t_far` certainly.
    pub(crate) fn exact_roots(&self, ray: &Ray<R>) -> ExactRoots<R> {
        let pt = |x: &R| Interval::point(x.clone());
        let slab = |b: &R, o: &R, d: &R| &(&pt(b) - &pt(o)) / &pt(d);
        let hulls = self.fold_slabs(
            ray,
            (
                Interval::point(-R::infinity()),
                Interval::point(R::infinity()),
            ),
            |(near, far): (Interval<R>, Interval<R>), _, near_b, far_b, o, d| {
                let (t0, t1) = (slab(near_b, o, d), slab(far_b, o, d));
                (
                    Interval {
                        lo: near.lo.max_of(t0.lo),
                        hi: near.hi.max_of(t0.hi),
                    },
                    Interval {
                        lo: far.lo.min_of(t1.lo),
                        hi: far.hi.min_of(t1.hi),
                    },
                )
            },
        );
        match hulls {
            Some((near, far)) => slab_roots(near, far),
            None => ExactRoots::None,
        }
    }

    /// The static filter of the certified intersector ([`crate::shapes::certified`]): the slabs
    /// of [`Self::exact_roots`] computed plainly, with a forward bound instead of interval
    /// division. Each slab is `t̂ = fl(fl(b − o)/d)` — two roundings, `t̂ = T(1 + δ₁)(1 + δ₂)`, so
    /// `|t̂ − T| ≤ γ(2)·|T| ≈ 2u·|t̂|` — or, given `inv_d` ([`reciprocal_direction`], a
    /// reciprocal per ray instead of a division per slab), `t̂ = fl(fl(b − o)·fl(1/d))`: three
    /// roundings, `|t̂ − T| ≤ γ(3)·|T| ≤ ½γ(6)·|t̂| ≈ 3u·|t̂|` (the reciprocal is normal, so its
    /// rounding is relative). Either way plus `η/2` for a result that underflows. A slab is
    /// enclosed as `[fl(t̂ − e), fl(t̂ + e)]` with `e = fl(6u·|t̂|) + η`: the units of `u·|t̂|`
    /// beyond the error cover the rounding of `e` and of the endpoints (no outward step), so its
    /// ends lie beyond `A(t̂) = t̂ − c·|t̂| − η/2` and `B(t̂) = t̂ + c·|t̂| + η/2` with `c = ½γ(6)`,
    /// both strictly increasing.
    ///
    /// Only two slabs get a bound: the largest near `t̂ₖ` and the smallest far one. Why that is
    /// enough for the exact `t_near = maxᵢ Tᵢ`: every `Tᵢ ≤ B(t̂ᵢ) ≤ B(t̂ₖ) ≤ hiₖ` (B increasing,
    /// `t̂ᵢ ≤ t̂ₖ`), and `t_near ≥ Tₖ ≥ loₖ`; `t_far` alike with A. The bound stays per slab,
    /// relative to its own `t̂`: a shadow ray leaving a face has a near slab at `t ≈ 0` whose sign
    /// must be certain, which one bound scaled by the box's far slab would not give. An axis with
    /// `d = 0` is decided exactly, as there. `weak` drops the bounds (test-only variant).
    #[inline(always)]
    pub(crate) fn static_roots(
        &self,
        ray: &Ray<R>,
        inv_d: Option<&Vec3<R>>,
        weak: bool,
    ) -> ExactRoots<R> {
        // The plain slab distances: the largest near one and the smallest far one. Finite
        // inputs give no NaN; a quotient overflowed to ±∞ either reaches the finiteness test
        // below or lies beyond every finite slab on its side, where it changes neither the max
        // nor the min (and its exact slab, beyond R's range, does not either).
        let fold = |(near, far): (R, R), t0: R, t1: R| {
            (
                if t0 > near { t0 } else { near },
                if t1 < far { t1 } else { far },
            )
        };
        let start = (-R::infinity(), R::infinity());
        let hulls = match inv_d {
            Some(inv) => self.fold_slabs(ray, start, |acc, axis, near_b, far_b, o, _| {
                let r = &inv[axis];
                fold(acc, (near_b.clone() - o) * r, (far_b.clone() - o) * r)
            }),
            None => self.fold_slabs(ray, start, |acc, _, near_b, far_b, o, d| {
                fold(acc, (near_b.clone() - o) / d, (far_b.clone() - o) / d)
            }),
        };
        let Some((near, far)) = hulls else {
            return ExactRoots::None;
        };
        let enclose = |t: R| {
            if weak {
                return Interval::point(t);
            }
            let e = R::lit(6.0) * R::unit_roundoff() * t.abs() + R::zero().next_up();
            Interval {
                lo: t.clone() - &e,
                hi: t + e,
            }
        };
        let (near, far) = (enclose(near), enclose(far));
        // A quotient that overflowed decides nothing; an infinite end left from the start is
        // an axis not constraining.
        let finite = |x: &R| x.is_finite();
        if near.hi.is_nan() || far.lo.is_nan() || !finite(&near.hi) || !finite(&far.lo) {
            return ExactRoots::NoClaim;
        }
        slab_roots(near, far)
    }

    /// The slab loop of [`Self::exact_roots`] and [`Self::static_roots`]: `step(acc, axis,
    /// near_b, far_b, o, d)` folds the near and far planes of each axis with `d ≠ 0` (by the
    /// sign of `d`) into `acc`; an axis with `d = 0` constrains nothing when `o` lies in the
    /// closed slab and rules every hit out otherwise (`None`), as the oracle decides. The three
    /// axes are written out by field, not looped over by index: with a runtime axis every
    /// `v[axis]` is a match and the loop is not unrolled (a quarter of the certified box
    /// filter's instructions went to that); inlined, `axis` is a constant at each step.
    #[inline(always)]
    fn fold_slabs<A>(
        &self,
        ray: &Ray<R>,
        acc: A,
        step: impl Fn(A, usize, &R, &R, &R, &R) -> A,
    ) -> Option<A> {
        let axis = |acc: A, axis: usize, min: &R, max: &R, o: &R, d: &R| {
            if d.is_zero() {
                if *o < *min || *o > *max {
                    return None;
                }
                return Some(acc);
            }
            Some(if d.is_sign_negative() {
                step(acc, axis, max, min, o, d)
            } else {
                step(acc, axis, min, max, o, d)
            })
        };
        let (o, d, lo, hi) = (&ray.o, &ray.d, &self.min, &self.max);
        let acc = axis(acc, 0, &lo.x, &hi.x, &o.x, &d.x)?;
        let acc = axis(acc, 1, &lo.y, &hi.y, &o.y, &d.y)?;
        axis(acc, 2, &lo.z, &hi.z, &o.z, &d.z)
    }
}

/// A ray's [`reciprocal_direction`], computed when a box first asks for it (a ray that meets no
/// box pays nothing) and then shared by all its candidates.
pub(crate) struct Reciprocals<R: Real>(std::cell::OnceCell<Option<Vec3<R>>>);

impl<R: Real> Reciprocals<R> {
    /// Not yet computed.
    pub(crate) fn new() -> Self {
        Reciprocals(std::cell::OnceCell::new())
    }

    /// The reciprocals of `d` (the same direction at every call).
    #[inline]
    pub(crate) fn of(&self, d: &Vec3<R>) -> Option<&Vec3<R>> {
        // Not `get_or_init`, whose first call goes through a cold, out-of-line path: here the
        // first call is the common one (a lone query, a ray meeting one box).
        if self.0.get().is_none() {
            let _ = self.0.set(reciprocal_direction(d));
        }
        self.0.get().and_then(Option::as_ref)
    }
}

/// `1/d` per component, for [`Aabb::static_roots`]: `Some` when every reciprocal of a non-zero
/// component is finite and normal (at least `η/ε`, the smallest normal magnitude), so that its
/// rounding error is relative, as that bound assumes. A zero component's `∞` is never used
/// (its axis is decided exactly). Always `Some` for an `f32` direction widened to `f64`, whose
/// reciprocals lie within `(2⁻¹²⁸, 2¹⁴⁹]`.
fn reciprocal_direction<R: Real>(d: &Vec3<R>) -> Option<Vec3<R>> {
    let min_normal = R::zero().next_up() / R::epsilon();
    let inv = d.map(|c| R::one() / c);
    let normal = |c: &R, r: &R| c.is_zero() || (r.is_finite() && r.abs() >= min_normal);
    (normal(&d.x, &inv.x) && normal(&d.y, &inv.y) && normal(&d.z, &inv.z)).then_some(inv)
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
