//! Ray–primitive intersectors, one primitive per file, every textbook formulation side by side.
//!
//! Every intersector is generic over [`Real`] and answers one question: the nearest hit of a ray
//! in the *open* interval `(t_min, t_max)`. It returns the hit's `t` (in units of the ray's
//! direction, which need not be normalised), the hit point, the unit geometric normal, the
//! barycentrics where the formulation has them, and a componentwise error bound on the hit point.
//!
//! ## What `p_error` promises
//! The box `[p − p_error, p + p_error]` contains a point of the exact surface (the shape as
//! represented in `R`). The offset strategies rely on exactly that: a spawned ray whose origin is
//! pushed out of the box along the normal starts strictly off the surface. How each formulation
//! gets its bound is named in its file: pbrt-v4's a-priori bounds where the formulation computes
//! the point in the way those bounds assume (re-projected sphere points, barycentric triangle
//! points, snapped box faces), otherwise an a-posteriori bound from evaluating the surface's
//! implicit function at the computed point in interval arithmetic.
//!
//! ## What [`HitBound`] promises (the exact hit point)
//! `p_error` is not a bound on the distance to the *exact hit point* `o + t_exact·d` (the point
//! where the exact ray meets the exact surface, the oracle's nearest hit in the query's range, or
//! for planar shapes the exact supporting-plane intersection): the error of `t` moves `p` along
//! the ray, mostly tangentially, and a box's point is snapped onto the face with `p_error = 0`.
//! That stronger promise is [`Shape::hit_bound`]'s, computed lazily (on request, from the shape,
//! the ray and the hit) so the intersectors' hot path, and every rendered pixel, is unchanged:
//! `[t − t_error, t + t_error]` contains `t_exact` and `[p − hit_error, p + hit_error]` contains
//! `o + t_exact·d`. It is an a-posteriori certificate, the same for every formulation of a shape:
//! an independent interval evaluation (outward-rounded, pbrt-v4's `Interval`) of the *exact*
//! hit's defining formula encloses `t_exact` (see each shape's `exact_t_enclosure`), and the
//! distance from the formulation's own `t` and `p` — however it computed them (Hesse's rounded
//! distance, Haines' re-projection, the box's snap, barycentric triangle points) — to that
//! enclosure is bounded, again in interval arithmetic. So a formulation's large error (the Hesse
//! plane far from the origin) is bounded honestly, not hidden. Where the enclosure is unbounded
//! (a denominator that may be zero, a quadric whose `t²` coefficient may vanish, a discriminant
//! certainly negative so that no exact hit exists, overflow) the bound is infinite: no claim.
//!
//! ## Invalid input
//! A ray with a NaN or infinite component, or a zero direction, never panics and never hits:
//! every intersector returns `None` for it (checked up front, so the answer does not depend on how
//! NaN happens to propagate through a formulation).

pub mod aabb;
pub mod certified;
pub mod disc;
mod formulation;
mod hit_bound;
pub mod plane;
pub mod quadric;
pub mod sphere;
pub mod triangle;

use crate::geometry::{Ray, Vec3};
use crate::real::{Interval, Real};

pub use aabb::{Aabb, BoxMethod};
pub use disc::{Disc, DiscMethod};
pub(crate) use formulation::method_enum;
pub use formulation::{Formulation, ShapeKind};
pub use hit_bound::HitBound;
pub use plane::{Plane, PlaneMethod};
pub use quadric::{Quadric, QuadricMethod};
pub use sphere::{Sphere, SphereMethod};
pub use triangle::{Triangle, TriangleMethod, WatertightBounds};

/// The nearest intersection of a ray with a primitive.
#[derive(Clone, Debug, PartialEq)]
pub struct Hit<R> {
    /// Ray parameter of the hit, in `(t_min, t_max)`.
    pub t: R,
    /// The hit point as the formulation computes it.
    pub p: Vec3<R>,
    /// Unit geometric normal. Spheres, quadrics and boxes: outward; planes and discs: the given
    /// normal; triangles: `(v1 − v0) × (v2 − v0)`, normalised.
    pub n: Vec3<R>,
    /// Barycentric weights of `v0, v1, v2` (triangles only).
    pub bary: Option<[R; 3]>,
    /// Componentwise bound: `[p − p_error, p + p_error]` holds a point of the exact surface.
    pub p_error: Vec3<R>,
}

/// A certain decision, or none (an enclosure that straddles a bound).
pub(crate) type Decided = Option<bool>;

/// The smallest interval holding both `a` and `b`.
#[must_use]
pub(crate) fn hull<R: Real>(a: &Interval<R>, b: &Interval<R>) -> Interval<R> {
    Interval {
        lo: a.lo.clone().min_of(b.lo.clone()),
        hi: a.hi.clone().max_of(b.hi.clone()),
    }
}

/// `Some(true)` when all of `[lo, hi]` lies in the open `(t_min, t_max)`, `Some(false)` when
/// none of it does, `None` when it straddles an end.
#[must_use]
pub(crate) fn in_open_range<R: Real>(lo: &R, hi: &R, t_min: &R, t_max: &R) -> Decided {
    if *lo > *t_min && *hi < *t_max {
        Some(true)
    } else if *hi <= *t_min || *lo >= *t_max {
        Some(false)
    } else {
        None
    }
}

/// An enclosure of the exact nearest hit among candidate roots: `roots` are enclosures of the
/// exact candidates *in increasing order of their exact values* (the caller proves the order),
/// each with the certain-or-not decision of any further test it must pass (a clip box; `Some
/// (true)` when there is none). The exact hit is the first candidate that lies in the open
/// `(t_min, t_max)` and passes its test. Candidates certainly failing are skipped; the first one
/// certainly passing ends the search (every later exact root is larger); an undecided one is
/// kept *and* the search goes on, so the result is the hull of every root the exact hit can be.
/// `None` when every candidate certainly fails (no exact hit exists).
#[must_use]
pub(crate) fn nearest_exact_root<'a, R: Real>(
    roots: impl IntoIterator<Item = &'a (Interval<R>, Decided)>,
    t_min: &R,
    t_max: &R,
) -> Option<Interval<R>> {
    let mut acc: Option<Interval<R>> = None;
    for (r, test) in roots {
        if r.is_nan() {
            return Some(Interval::entire());
        }
        let range = in_open_range(&r.lo, &r.hi, t_min, t_max);
        let counts = match (range, *test) {
            (Some(false), _) | (_, Some(false)) => Some(false),
            (Some(true), Some(true)) => Some(true),
            _ => None,
        };
        if counts == Some(false) {
            continue;
        }
        acc = Some(match &acc {
            Some(a) => hull(a, r),
            None => r.clone(),
        });
        if counts == Some(true) {
            break;
        }
    }
    acc
}

/// Enclosures of the candidate exact roots of a shape's hit equation (sphere, box, quadric), as
/// [`nearest_exact_root`] and [`decide_nearest_root`] take them.
pub(crate) enum ExactRoots<R: Real> {
    /// Certainly no exact root (a discriminant certainly negative, an empty slab): no exact hit.
    None,
    /// No enclosure can be given (a `t²` coefficient that may vanish): nothing is claimed.
    NoClaim,
    /// The candidates in increasing exact order, each with its further test, and whether the
    /// exact roots certainly exist (`Some(true)`: a discriminant certainly positive, a slab
    /// overlap certainly non-empty; `None`: they may not, so the enclosures say nothing about
    /// a hit's existence, only about where it would be).
    Some {
        /// The candidates, as [`nearest_exact_root`] takes them (at most two: a fixed array, no
        /// allocation, as this is on the certified path of every query).
        roots: [Option<(Interval<R>, Decided)>; 2],
        /// Whether the exact roots certainly exist.
        exist: Decided,
    },
}

impl<R: Real> ExactRoots<R> {
    /// Two candidates `r0 ≤ r1` (in exact order), each a hit wherever it lies in range (no
    /// further test): a sphere's roots, a box's entry and exit.
    #[must_use]
    pub(crate) fn ascending(r0: Interval<R>, r1: Interval<R>, exist: Decided) -> Self {
        ExactRoots::Some {
            roots: [Some((r0, Some(true))), Some((r1, Some(true)))],
            exist,
        }
    }

    /// The enclosure of the exact nearest hit ([`nearest_exact_root`]); `None` for no hit or
    /// no claim.
    #[must_use]
    pub(crate) fn enclosure(&self, t_min: &R, t_max: &R) -> Option<Interval<R>> {
        match self {
            ExactRoots::Some { roots, .. } => {
                nearest_exact_root(roots.iter().flatten(), t_min, t_max)
            }
            ExactRoots::None | ExactRoots::NoClaim => None,
        }
    }

    /// The certain answer these enclosures give, if any ([`decide_nearest_root`]).
    #[must_use]
    #[inline]
    pub(crate) fn verdict(&self, t_min: &R, t_max: &R) -> Verdict<R> {
        match self {
            ExactRoots::None => Verdict::Miss,
            ExactRoots::NoClaim => Verdict::Undecided,
            ExactRoots::Some { roots, exist } => {
                match decide_nearest_root(roots.iter().flatten(), t_min, t_max) {
                    // A hit counts only when the exact roots certainly exist; a miss (every candidate
                    // certainly out) holds either way.
                    Verdict::Hit(_) if *exist != Some(true) => Verdict::Undecided,
                    v => v,
                }
            }
        }
    }
}

/// A certified answer to "does the exact ray hit the exact shape in `(t_min, t_max)`, and where".
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Verdict<R: Real> {
    /// Certainly no exact hit.
    Miss,
    /// Certainly an exact hit, its parameter in this enclosure.
    Hit(Interval<R>),
    /// The enclosures do not decide.
    Undecided,
}

impl<R: Real> Verdict<R> {
    /// Hit (`true`) or miss (`false`) when decided.
    #[inline]
    pub(crate) fn decision(&self) -> Option<bool> {
        match self {
            Verdict::Miss => Some(false),
            Verdict::Hit(_) => Some(true),
            Verdict::Undecided => None,
        }
    }
}

/// The certain decision among candidate roots (as for [`nearest_exact_root`]): the first
/// candidate not certainly failing decides — a hit if it certainly passes (range and test), no
/// decision if it may fail; a miss when every candidate certainly fails. Only valid when the exact
/// roots exist; [`ExactRoots::verdict`] checks that.
#[must_use]
#[inline]
pub(crate) fn decide_nearest_root<'a, R: Real>(
    roots: impl IntoIterator<Item = &'a (Interval<R>, Decided)>,
    t_min: &R,
    t_max: &R,
) -> Verdict<R> {
    for (r, test) in roots {
        if r.is_nan() {
            return Verdict::Undecided;
        }
        let range = in_open_range(&r.lo, &r.hi, t_min, t_max);
        match (range, *test) {
            (Some(false), _) | (_, Some(false)) => continue,
            (Some(true), Some(true)) => return Verdict::Hit(r.clone()),
            _ => return Verdict::Undecided,
        }
    }
    Verdict::Miss
}

/// The enclosure of the exact parameter `t = n·(q − o) / n·d` at which the ray meets the plane
/// through the point `q` with normal `n` (given as an enclosure): every quantity evaluated in
/// interval arithmetic from the exact inputs — `q − o` (one rounding each, outward), the two dot
/// products (three products, two sums), the quotient (entire when `n·d` may be zero: a ray that
/// may be parallel has no certified hit). The interval form of pbrt-v4's γ bounds on numerator and
/// denominator, and sound under underflow too (the interval operations widen it).
#[must_use]
pub(crate) fn plane_t_enclosure<R: Real>(
    n: &[Interval<R>; 3],
    q: &Vec3<R>,
    ray: &Ray<R>,
) -> Interval<R> {
    let w: [Interval<R>; 3] = std::array::from_fn(|i| {
        &Interval::point(q[i].clone()) - &Interval::point(ray.o[i].clone())
    });
    &interval_dot(n, &w) / &interval_dot(n, &interval_vec(&ray.d))
}

/// Errors when constructing a primitive from user data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// A coordinate, radius or coefficient is NaN or infinite.
    #[error("{field} is not finite")]
    NotFinite {
        /// The offending field.
        field: &'static str,
    },
    /// A normal or direction of zero length.
    #[error("{field} has zero length")]
    ZeroVector {
        /// The offending field.
        field: &'static str,
    },
    /// A radius that is zero or negative.
    #[error("{field} must be positive")]
    NotPositive {
        /// The offending field.
        field: &'static str,
    },
    /// A triangle whose vertices are collinear (zero area in `R`).
    #[error("degenerate triangle (zero area)")]
    Degenerate,
    /// A box with `min > max` on some axis.
    #[error("box min exceeds max on axis {axis}")]
    InvertedBox {
        /// 0, 1 or 2.
        axis: usize,
    },
}

/// Picks the nearer of two ordered roots `t0 ≤ t1` that lies in the open interval `(t_min, t_max)`.
#[must_use]
#[inline]
pub(crate) fn nearest_root<R: Real>(t0: R, t1: R, t_min: &R, t_max: &R) -> Option<R> {
    if t0 > *t_min && t0 < *t_max {
        Some(t0)
    } else if t1 > *t_min && t1 < *t_max {
        Some(t1)
    } else {
        None
    }
}

/// `t` if it lies in the open interval `(t_min, t_max)` (false for NaN).
#[must_use]
#[inline]
pub(crate) fn in_range<R: Real>(t: &R, t_min: &R, t_max: &R) -> bool {
    *t > *t_min && *t < *t_max
}

/// The point `p` as an interval vector (each component exact).
#[must_use]
#[inline]
pub(crate) fn interval_vec<R: Real>(p: &Vec3<R>) -> [Interval<R>; 3] {
    [
        Interval::point(p.x.clone()),
        Interval::point(p.y.clone()),
        Interval::point(p.z.clone()),
    ]
}

/// `a·b` for interval vectors.
#[must_use]
#[inline]
pub(crate) fn interval_dot<R: Real>(a: &[Interval<R>; 3], b: &[Interval<R>; 3]) -> Interval<R> {
    &(&(&a[0] * &b[0]) + &(&a[1] * &b[1])) + &(&a[2] * &b[2])
}

/// `a·b` of two exactly known vectors, enclosed: [`interval_dot`] of their point intervals, bit
/// for bit (each product by [`Interval::product_of`]: one product, not four).
#[must_use]
#[inline]
pub(crate) fn interval_dot_of_points<R: Real>(a: &Vec3<R>, b: &Vec3<R>) -> Interval<R> {
    let p = |i: usize| Interval::product_of(&a[i], &b[i]);
    &(&p(0) + &p(1)) + &p(2)
}

/// A-posteriori bound for a point `p` near the plane `n·x = dist` (`dist` and `nn = |n|²` given
/// as enclosures, [`plane::PlaneBound`]): encloses the residual `r = n·p − dist` in interval
/// arithmetic; the point `p − r·n/|n|²` lies exactly on the plane, so `|r|·|n_i| / |n|²` bounds
/// each component's distance to it.
#[must_use]
pub(crate) fn plane_residual_bound<R: Real>(
    p: &Vec3<R>,
    n: &Vec3<R>,
    dist: &Interval<R>,
    nn: &Interval<R>,
) -> Vec3<R> {
    let r = &interval_dot_of_points(p, n) - dist;
    // Only the quotient's upper end is used: `quotient_hi` is it, bit for bit, with one
    // division instead of four in the usual case.
    let s = r.abs().quotient_hi(nn);
    let bound = |c: &R| (s.clone() * c.abs()).up_one_rounding();
    n.map(bound)
}

/// `n / |n|`. When `|n|²` would leave the comfortable range of `R` (below 2⁻¹⁰⁰ or above 2¹⁰⁰:
/// underflow makes the squared length inexact, overflow makes it infinite), `n` is first divided
/// by its largest component; in-range normals take the plain path, so their results do not
/// change.
#[must_use]
#[inline]
pub(crate) fn unit_normal<R: Real>(n: &Vec3<R>) -> Vec3<R> {
    let nn = n.length_squared();
    let tiny = R::lit(2f64.powi(-100));
    let huge = R::lit(2f64.powi(100));
    if nn >= tiny && nn <= huge {
        return n.normalize();
    }
    let m = n.abs().max_component();
    n.div_scalar(&m).normalize()
}

/// The primitives, each in the representation its intersectors use.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape<R: Real> {
    /// A sphere.
    Sphere(Sphere<R>),
    /// An infinite plane.
    Plane(Plane<R>),
    /// A disc.
    Disc(Disc<R>),
    /// A triangle.
    Triangle(Triangle<R>),
    /// A quadric clipped to a box (boxed: its 29 numbers would otherwise set the size of every
    /// primitive, a mesh's triangles included: 936 instead of 296 bytes a shape in `Mp<256>`).
    Quadric(Box<Quadric<R>>),
    /// An axis-aligned box.
    Box(Aabb<R>),
}

impl<R: Real> From<Quadric<R>> for Shape<R> {
    fn from(q: Quadric<R>) -> Self {
        Shape::Quadric(Box::new(q))
    }
}

impl<R: Real> Shape<R> {
    /// The primitive's kind.
    #[must_use]
    pub fn kind(&self) -> ShapeKind {
        match self {
            Shape::Sphere(_) => ShapeKind::Sphere,
            Shape::Plane(_) => ShapeKind::Plane,
            Shape::Disc(_) => ShapeKind::Disc,
            Shape::Triangle(_) => ShapeKind::Triangle,
            Shape::Quadric(_) => ShapeKind::Quadric,
            Shape::Box(_) => ShapeKind::Box,
        }
    }

    /// Intersects with formulation `f`.
    ///
    /// # Panics
    /// When `f` is a formulation of another kind of primitive.
    #[must_use]
    pub fn intersect(&self, f: Formulation, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        self.dispatch::<false>(f, ray, t_min, t_max)
    }

    /// [`Shape::intersect`] for a ray the caller has checked ([`Ray::is_valid`]): a BVH
    /// traversal's primitive test (`Bvh::traverse_in` returns for an invalid ray). A triangle
    /// of a precision that is not certified skips the check it would repeat per primitive
    /// ([`Triangle::intersect_valid_ray`]); every other shape is [`Shape::intersect`].
    #[must_use]
    #[inline]
    pub(crate) fn intersect_valid_ray(
        &self,
        f: Formulation,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
    ) -> Option<Hit<R>> {
        self.dispatch::<true>(f, ray, t_min, t_max)
    }

    /// The one dispatch of both (`RAY_CHECKED`: [`Shape::intersect_valid_ray`]), so that the
    /// checked entry costs the other shapes no second match.
    #[inline(always)]
    fn dispatch<const RAY_CHECKED: bool>(
        &self,
        f: Formulation,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
    ) -> Option<Hit<R>> {
        match (self, f) {
            // A certified precision's answer is the shape's, whatever the formulation: each
            // primitive's own `intersect` gives it too, from a copy of itself as a `Shape` (for
            // a quadric an allocation per test); this one is the shape itself.
            (Shape::Sphere(_), Formulation::Sphere(_))
            | (Shape::Plane(_), Formulation::Plane(_))
            | (Shape::Disc(_), Formulation::Disc(_))
            | (Shape::Triangle(_), Formulation::Triangle(_))
            | (Shape::Quadric(_), Formulation::Quadric(_))
            | (Shape::Box(_), Formulation::Box(_))
                if R::CERTIFIED =>
            {
                certified::intersect(self, ray, t_min, t_max)
            }
            (Shape::Sphere(s), Formulation::Sphere(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Plane(s), Formulation::Plane(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Disc(s), Formulation::Disc(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Triangle(s), Formulation::Triangle(m)) if RAY_CHECKED => {
                s.intersect_valid_ray(m, ray, t_min, t_max)
            }
            (Shape::Triangle(s), Formulation::Triangle(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Quadric(s), Formulation::Quadric(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Box(s), Formulation::Box(m)) => s.intersect(m, ray, t_min, t_max),
            (s, f) => panic!("formulation {f} does not apply to a {:?}", s.kind()),
        }
    }

    /// Converts the shape's parameters to another `Real` type (correctly rounded).
    #[must_use]
    pub fn cast<S: Real>(&self) -> Shape<S> {
        match self {
            Shape::Sphere(s) => Shape::Sphere(Sphere {
                center: s.center.cast(),
                radius: cast_real(&s.radius),
            }),
            // The Hesse distance is rounded again from the cast point and normal (not cast from
            // `R`'s rounding), as `Plane::new` computes it.
            Shape::Plane(s) => Shape::Plane(Plane::from_parts(s.point.cast(), s.normal.cast())),
            Shape::Disc(s) => Shape::Disc(Disc {
                center: s.center.cast(),
                normal: s.normal.cast(),
                radius: cast_real(&s.radius),
            }),
            Shape::Triangle(s) => Shape::Triangle(Triangle::from_vertices([
                s.v[0].cast(),
                s.v[1].cast(),
                s.v[2].cast(),
            ])),
            Shape::Quadric(s) => Shape::Quadric(Box::new(Quadric::from_parts(
                std::array::from_fn(|i| cast_real(&s.coef[i])),
                s.origin.cast(),
                Aabb {
                    min: s.bounds.min.cast(),
                    max: s.bounds.max.cast(),
                },
            ))),
            Shape::Box(s) => Shape::Box(Aabb {
                min: s.min.cast(),
                max: s.max.cast(),
            }),
        }
    }
}

/// `x` in another `Real` type, correctly rounded (non-finite values go through `f64`).
#[must_use]
pub fn cast_real<R: Real, S: Real>(x: &R) -> S {
    match x.to_rational() {
        Some(q) => S::from_rational(&q),
        None => S::lit(x.to_f64()),
    }
}
