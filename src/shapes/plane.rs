//! Plane: Hesse normal form (lecture slide 46) and point-normal form.
//!
//! The represented plane is `{x : n·(x − p₀) = 0}` for the unit normal `n` as rounded in `R` and
//! the given point `p₀`, exactly (this is what the oracle answers for). The two formulations
//! differ in how they get the distance along the ray:
//!
//! - **Hesse** precomputes `dist = n·p₀` (rounded once) and solves `t = (dist − n·o)/(n·d)`.
//!   Far from the origin `dist` and `n·o` are both large and nearly equal, so their difference
//!   cancels: each carries an absolute error of about `u·|p₀|`, and the plane moves by that much
//!   (at 10⁸ in `f32`, by several units).
//! - **Point-normal** forms `p₀ − o` first, a difference of nearby points that is (nearly) exact,
//!   and solves `t = n·(p₀ − o)/(n·d)`: the error is relative to the distance from the ray origin
//!   to the plane, not to the distance from the world origin.
//!
//! Both report the same a-posteriori bound on the hit point, against the represented plane.

use crate::geometry::{Ray, Vec3};
use crate::real::precomputed::Slot;
use crate::real::tracked::underflow_term;
use crate::real::{PrecomputedSlot, Real, Tracked};

use crate::real::Interval;

use super::{
    in_range, interval_dot_of_points, interval_vec, plane_residual_bound, plane_t_enclosure, Hit,
    ShapeError,
};

/// The plane `n·(x − point) = 0` with `n` a unit normal as rounded in `R`.
///
/// Read the fields freely; to move a plane, build a new one ([`Plane::new`],
/// [`Plane::from_parts`]): the values it keeps are derived from them.
#[derive(Clone, Debug)]
pub struct Plane<R: Real> {
    /// Unit normal (rounded to `R`; the represented plane uses this exact value).
    pub normal: Vec3<R>,
    /// A point on the plane (exact: the represented plane passes through it).
    pub point: Vec3<R>,
    /// `n·point` rounded to `R`: the Hesse form's distance from the origin (a cached value of the
    /// Hesse formulation, not part of the plane's definition).
    pub dist: R,
    /// What every hit's bound needs from `normal` and `point` alone, made once when `R` keeps
    /// precomputed values ([`Real::Precomputed`]); otherwise made at each hit by the same code.
    bound: Slot<R, PlaneBound<R>>,
}

/// Equal normal, point and Hesse distance (the kept values are derived from the first two).
impl<R: Real> PartialEq for Plane<R> {
    fn eq(&self, other: &Self) -> bool {
        self.normal == other.normal && self.point == other.point && self.dist == other.dist
    }
}

/// The parts of a hit's a-posteriori bound ([`super::plane_residual_bound`]) that depend on the
/// plane alone: `n·q` and `|n|²` of the exact normal `n` and point `q`, enclosed.
#[derive(Clone, Debug)]
pub(crate) struct PlaneBound<R: Real> {
    /// `n·q` enclosed: the represented plane is `n·x = n·q`.
    dist: Interval<R>,
    /// `|n|²` enclosed.
    nn: Interval<R>,
}

impl<R: Real> PlaneBound<R> {
    /// The enclosures of the plane through `q` with normal `n`: the code each hit ran before
    /// they were kept, so kept or made they are the same bits.
    pub(crate) fn of(n: &Vec3<R>, q: &Vec3<R>) -> Self {
        let ni = interval_vec(n);
        PlaneBound {
            dist: interval_dot_of_points(n, q),
            nn: &(&ni[0].sqr() + &ni[1].sqr()) + &ni[2].sqr(),
        }
    }
}

// The names (command line, tables) are clap `ValueEnum`'s: the variant in kebab case.
super::method_enum! {
/// How to intersect a plane.
pub enum PlaneMethod {
    /// `t = (dist − n·o)/(n·d)` with the precomputed `dist = n·p₀` (slide 46).
    Hesse,
    /// `t = n·(p₀ − o)/(n·d)`: accurate far from the origin (the default).
    PointNormal,
}
}

impl<R: Real> Plane<R> {
    /// The plane through `point` with normal `normal` (normalised here).
    ///
    /// # Errors
    /// [`ShapeError`] for non-finite input or a zero normal.
    pub fn new(point: &Vec3<R>, normal: &Vec3<R>) -> Result<Self, ShapeError> {
        if !point.is_finite() {
            return Err(ShapeError::NotFinite { field: "point" });
        }
        if !normal.is_finite() {
            return Err(ShapeError::NotFinite { field: "normal" });
        }
        if normal.is_zero() {
            return Err(ShapeError::ZeroVector { field: "normal" });
        }
        let normal = super::unit_normal(normal);
        if !normal.is_finite() {
            // |n|² under- or overflowed.
            return Err(ShapeError::ZeroVector { field: "normal" });
        }
        Ok(Self::from_parts(point.clone(), normal))
    }

    /// The plane through `point` with the given unit normal, taken as it is (no normalisation);
    /// `dist` is rounded from them. For casts between precisions and test fixtures.
    #[must_use]
    pub fn from_parts(point: Vec3<R>, normal: Vec3<R>) -> Self {
        let dist = normal.dot(&point);
        let bound = Slot::<R, PlaneBound<R>>::filled(|| PlaneBound::of(&normal, &point));
        Plane {
            normal,
            point,
            dist,
            bound,
        }
    }

    /// The nearest hit in `(t_min, t_max)` with formulation `m`. A ray parallel to the plane
    /// (`n·d = 0`), including one lying in it, has no isolated hit and returns `None`.
    #[must_use]
    pub fn intersect(&self, m: PlaneMethod, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        if R::CERTIFIED {
            return super::certified::intersect(
                &super::Shape::Plane(self.clone()),
                ray,
                t_min,
                t_max,
            );
        }
        intersect_plane(
            &self.normal,
            &self.point,
            (|| self.dist.clone(), self.bound.get()),
            m,
            ray,
            (t_min, t_max),
            |_| false,
        )
    }

    /// An enclosure of the exact parameter at which `ray` meets the represented plane
    /// `n·(x − p₀) = 0`: `n·(p₀ − o) / n·d` in interval arithmetic from the exact `n`, `p₀`, `o`,
    /// `d` (`plane_t_enclosure`). The same for both formulations: it encloses the exact
    /// `t`, not either formulation's rounding of it, so Hesse's cancellation far from the origin
    /// shows as the distance from its `t` to this enclosure (honestly large), not as a wider box.
    #[must_use]
    pub fn exact_t_enclosure(&self, ray: &Ray<R>) -> Interval<R> {
        exact_plane_t(&self.normal, &self.point, ray)
    }
}

/// The plane `n·(x − q) = 0` through `q` with unit normal `n` hit by `ray` with formulation `m`,
/// the one intersector of planes and of discs (their supporting plane): `hesse_dist` gives the
/// Hesse form's rounded `n·q` (a plane's cached `dist`, a disc's `n·c` rounded the same way)
/// and `kept` the hit bound's enclosures of `n` and `q` when the primitive keeps them (else
/// they are made per hit); `reject` decides on the hit point whether the hit is dropped (a
/// disc's rim test; a plane drops none).
/// A ray parallel to the plane (`n·d = 0`), including one lying in it, has no isolated hit.
#[must_use]
pub(crate) fn intersect_plane<R: Real>(
    n: &Vec3<R>,
    q: &Vec3<R>,
    (hesse_dist, kept): (impl FnOnce() -> R, Option<&PlaneBound<R>>),
    m: PlaneMethod,
    ray: &Ray<R>,
    (t_min, t_max): (&R, &R),
    reject: impl FnOnce(&Vec3<R>) -> bool,
) -> Option<Hit<R>> {
    if !ray.is_valid() {
        return None;
    }
    let nd = n.dot(&ray.d);
    if nd.is_zero() {
        return None;
    }
    // The signed distance from the ray origin to the plane, times |n| = 1.
    let num = match m {
        // The Hesse distance n·q is rounded on its own, then the large n·o is subtracted.
        PlaneMethod::Hesse => hesse_dist() - n.dot(&ray.o),
        PlaneMethod::PointNormal => n.dot(&(q - &ray.o)),
    };
    let t = num / nd;
    if !in_range(&t, t_min, t_max) {
        return None;
    }
    let p = ray.at(&t);
    if reject(&p) {
        return None;
    }
    // The bound is against the represented plane n·x = n·q, with n·q enclosed (not the rounded
    // Hesse distance, which is that formulation's approximation of it).
    let made;
    let b = match kept {
        Some(b) => b,
        None => {
            made = PlaneBound::of(n, q);
            &made
        }
    };
    let p_error = plane_residual_bound(&p, n, &b.dist, &b.nn);
    Some(Hit {
        t,
        p,
        n: n.clone(),
        bary: None,
        p_error,
    })
}

/// An enclosure of the exact parameter at which `ray` meets the plane `n·(x − q) = 0` (a plane's
/// or a disc's supporting plane): [`super::plane_t_enclosure`] from the exact `n`.
#[must_use]
pub(crate) fn exact_plane_t<R: Real>(n: &Vec3<R>, q: &Vec3<R>, ray: &Ray<R>) -> Interval<R> {
    plane_t_enclosure(&interval_vec(n), q, ray)
}

/// The static filter's plane hit ([`static_plane_hit`]): the ray origin's offset `w = q − o`,
/// numerator `n·w` and denominator `n·d` with their forward error bounds ([`Tracked`]), from
/// which [`Self::t`] encloses the exact `t = n·w / n·d` and [`Self::out_of_range`] decides a
/// miss without dividing.
pub(crate) struct StaticPlaneHit<R: Real> {
    /// `q − o`, per component.
    pub w: [Tracked<R>; 3],
    /// `n·(q − o)`.
    pub num: Tracked<R>,
    /// `n·d`.
    pub den: Tracked<R>,
    /// Whether the bounds are dropped (the test-only weak variant).
    weak: bool,
}

impl<R: Real> StaticPlaneHit<R> {
    /// The enclosure of the exact `t` (entire when the sign of `n·d` is in doubt: the ray may be
    /// parallel, and only the interval filter or the exact stage can say).
    pub(crate) fn t(&self) -> Interval<R> {
        if self.den.sign(self.weak) == 0 {
            Interval::entire()
        } else {
            &self.num.interval(self.weak) / &self.den.interval(self.weak)
        }
    }

    /// True when the exact `t = N/D` certainly lies outside the open `(t_min, t_max)` — at or
    /// beyond `t_max`, or at or before `t_min` — decided by products instead of the quotient's
    /// four divisions. Why: a shadow ray aimed at a planar light ends just before it, and a
    /// candidate behind the closest hit so far lies beyond the narrowed `t_max`, so most plane
    /// and disc queries of a render are such misses. With the enclosures `N ∈ [n₀, n₁]` and
    /// `D ∈ [d₀, d₁]`, `D` of certain sign and made positive (both negated otherwise): every
    /// `N/D ≥ t_max ≥ 0` when `n₀ ≥ t_max·d₁`, every `N/D ≤ t_min` when `n₁ ≤ t_min·d` with
    /// `d = d₀` for `t_min ≥ 0` and `d₁` below; each product is rounded to nearest and then
    /// stepped one ulp outward (`next_up`/`next_down`), which holds the exact product (an
    /// overflow to ∞ decides nothing). `false` when in doubt.
    pub(crate) fn out_of_range(&self, t_min: &R, t_max: &R) -> bool {
        let sign = self.den.sign(self.weak);
        if sign == 0 {
            return false;
        }
        let (n, d) = (self.num.interval(self.weak), self.den.interval(self.weak));
        let (n0, n1, d0, d1) = if sign > 0 {
            (n.lo, n.hi, d.lo, d.hi)
        } else {
            (-n.hi, -n.lo, -d.hi, -d.lo)
        };
        let zero = R::zero();
        let beyond = *t_max >= zero && n0 >= (t_max.clone() * &d1).next_up();
        let before = {
            let dw = if *t_min >= zero { d0 } else { d1 };
            n1 <= (t_min.clone() * &dw).next_down()
        };
        beyond || before
    }
}

/// The plane `n·(x − q) = 0` hit by `ray`, for the certified intersector's static filter (a
/// plane's, and a disc's supporting plane): the quantities of [`exact_plane_t`] in plain `R`
/// with [`Tracked`] bounds instead of intervals; `weak` drops the bounds (test-only variant).
pub(crate) fn static_plane_hit<R: Real>(
    n: &Vec3<R>,
    q: &Vec3<R>,
    ray: &Ray<R>,
    lam: &R,
    weak: bool,
) -> StaticPlaneHit<R> {
    let nt: [Tracked<R>; 3] = std::array::from_fn(|i| Tracked::exact(&n[i]));
    let d: [Tracked<R>; 3] = std::array::from_fn(|i| Tracked::exact(&ray.d[i]));
    let w: [Tracked<R>; 3] = std::array::from_fn(|i| Tracked::diff(&q[i], &ray.o[i]));
    let num = Tracked::dot(&nt, &w, lam);
    let den = Tracked::dot(&nt, &d, lam);
    StaticPlaneHit { w, num, den, weak }
}

/// The static filter of the certified intersector ([`crate::shapes::certified`]) for the plane
/// through `point` with normal `normal`: [`static_plane_hit`] with the plane's underflow term;
/// its [`StaticPlaneHit::t`] encloses the exact `t` (entire when the ray may be parallel);
/// `weak` drops the bounds (test-only variant). A free function of the plane's two exact parts,
/// so that the certified intersector can evaluate it on widened parts without building a plane.
pub(crate) fn static_plane<R: Real>(
    normal: &Vec3<R>,
    point: &Vec3<R>,
    ray: &Ray<R>,
    weak: bool,
) -> StaticPlaneHit<R> {
    static_plane_hit(normal, point, ray, &underflow_term::<R>(), weak)
}
