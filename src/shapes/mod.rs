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
pub mod disc;
pub mod plane;
pub mod quadric;
pub mod sphere;
pub mod triangle;

use std::fmt;
use std::str::FromStr;

use crate::geometry::{Ray, Vec3};
use crate::real::{Interval, Real};

pub use aabb::{Aabb, BoxMethod};
pub use disc::{Disc, DiscMethod};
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

/// A certified bound on a hit's distance to the exact hit point (module documentation, "What
/// `HitBound` promises"); from [`Shape::hit_bound`]. Infinite components claim nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct HitBound<R: Real> {
    /// An enclosure of the exact hit's parameter `t_exact` (`(−∞, ∞)` when none is certified).
    pub t_exact: Interval<R>,
    /// `|t − t_exact| ≤ t_error` for the hit's `t`.
    pub t_error: R,
    /// Componentwise: `[p − hit_error, p + hit_error]` contains `o + t_exact·d`.
    pub hit_error: Vec3<R>,
}

impl<R: Real> HitBound<R> {
    /// The bound that claims nothing (every component infinite).
    #[must_use]
    pub fn none() -> Self {
        HitBound {
            t_exact: Interval::entire(),
            t_error: R::infinity(),
            hit_error: Vec3::new(R::infinity(), R::infinity(), R::infinity()),
        }
    }

    /// The bound of `hit` (on `ray`) given an enclosure `t_exact` of the exact hit's parameter.
    ///
    /// Both steps are interval evaluations, so nothing here is an estimate:
    /// - `t_error`: `[t, t] − T` encloses `t − x` for every `x ∈ T` (outward rounding), so its
    ///   larger absolute endpoint bounds `|t − t_exact|`;
    /// - `hit_error_i`: `X_i = o_i + T·d_i` encloses the exact `o_i + t_exact·d_i` (the products
    ///   and sums of the exact point, each rounded outward — this is where `|d|` and the rounding
    ///   of `p = o + t·d` are accounted for, with no γ constant to get wrong), and `[p_i, p_i] − X_i`
    ///   encloses `p_i − x` for every `x ∈ X_i`; its larger absolute endpoint `e_i` gives
    ///   `p_i − e_i ≤ x ≤ p_i + e_i` exactly. Any `p` works: on the ray, re-projected, snapped.
    #[must_use]
    pub fn from_enclosure(t_exact: Interval<R>, ray: &Ray<R>, hit: &Hit<R>) -> Self {
        if t_exact.is_nan() || !t_exact.lo.is_finite() || !t_exact.hi.is_finite() {
            return Self::none();
        }
        let not_nan = |x: R| if x.is_nan() { R::infinity() } else { x };
        let t_error = not_nan((&Interval::point(hit.t.clone()) - &t_exact).max_abs());
        let axis = |i: usize| {
            let o = Interval::point(ray.o[i].clone());
            let d = Interval::point(ray.d[i].clone());
            let x = &o + &(&t_exact * &d);
            not_nan((&Interval::point(hit.p[i].clone()) - &x).max_abs())
        };
        HitBound {
            t_exact: t_exact.clone(),
            t_error,
            hit_error: Vec3::new(axis(0), axis(1), axis(2)),
        }
    }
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

/// An enclosure of the exact nearest hit among candidate roots: `roots` are enclosures of the
/// exact candidates *in increasing order of their exact values* (the caller proves the order),
/// each with the certain-or-not decision of any further test it must pass (a clip box; `Some
/// (true)` when there is none). The exact hit is the first candidate that lies in the open
/// `(t_min, t_max)` and passes its test. Candidates certainly failing are skipped; the first one
/// certainly passing ends the search (every later exact root is larger); an undecided one is
/// kept *and* the search goes on, so the result is the hull of every root the exact hit can be.
/// `None` when every candidate certainly fails (no exact hit exists).
#[must_use]
pub(crate) fn nearest_exact_root<R: Real>(
    roots: &[(Interval<R>, Decided)],
    t_min: &R,
    t_max: &R,
) -> Option<Interval<R>> {
    let mut acc: Option<Interval<R>> = None;
    for (r, test) in roots {
        if r.is_nan() {
            return Some(Interval::entire());
        }
        let range = if r.lo > *t_min && r.hi < *t_max {
            Some(true)
        } else if r.hi <= *t_min || r.lo >= *t_max {
            Some(false)
        } else {
            None
        };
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
pub(crate) fn in_range<R: Real>(t: &R, t_min: &R, t_max: &R) -> bool {
    *t > *t_min && *t < *t_max
}

/// The point `p` as an interval vector (each component exact).
#[must_use]
pub(crate) fn interval_vec<R: Real>(p: &Vec3<R>) -> [Interval<R>; 3] {
    [
        Interval::point(p.x.clone()),
        Interval::point(p.y.clone()),
        Interval::point(p.z.clone()),
    ]
}

/// `a·b` for interval vectors.
#[must_use]
pub(crate) fn interval_dot<R: Real>(a: &[Interval<R>; 3], b: &[Interval<R>; 3]) -> Interval<R> {
    &(&(&a[0] * &b[0]) + &(&a[1] * &b[1])) + &(&a[2] * &b[2])
}

/// A-posteriori bound for a point `p` near the plane `n·x = dist` (`dist` given as an enclosure): encloses the residual
/// `r = n·p − dist` in interval arithmetic; the point `p − r·n/|n|²` lies exactly on the plane, so
/// `|r|·|n_i| / |n|²` bounds each component's distance to it.
#[must_use]
pub(crate) fn plane_residual_bound<R: Real>(
    p: &Vec3<R>,
    n: &Vec3<R>,
    dist: &Interval<R>,
) -> Vec3<R> {
    let ni = interval_vec(n);
    let r = &interval_dot(&interval_vec(p), &ni) - dist;
    let nn = &(&ni[0].sqr() + &ni[1].sqr()) + &ni[2].sqr();
    let scale = &r.abs() / &nn;
    let s = scale.hi;
    let bound = |c: &R| (s.clone() * c.abs()).next_up();
    n.map(bound)
}

/// `n / |n|`. When `|n|²` would leave the comfortable range of `R` (below 2⁻¹⁰⁰ or above 2¹⁰⁰:
/// underflow makes the squared length inexact, overflow makes it infinite), `n` is first divided
/// by its largest component; in-range normals take the plain path, so their results do not
/// change.
#[must_use]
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
    /// A quadric clipped to a box.
    Quadric(Quadric<R>),
    /// An axis-aligned box.
    Box(Aabb<R>),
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
        match (self, f) {
            (Shape::Sphere(s), Formulation::Sphere(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Plane(s), Formulation::Plane(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Disc(s), Formulation::Disc(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Triangle(s), Formulation::Triangle(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Quadric(s), Formulation::Quadric(m)) => s.intersect(m, ray, t_min, t_max),
            (Shape::Box(s), Formulation::Box(m)) => s.intersect(m, ray, t_min, t_max),
            (s, f) => panic!("formulation {f} does not apply to a {:?}", s.kind()),
        }
    }

    /// The certified bound on `hit`'s distance to the exact hit point of `ray` in `(t_min, t_max)`
    /// (module documentation, "What `HitBound` promises"), for the hit of any formulation of
    /// this shape. Lazy: computed here, never by the intersectors.
    ///
    /// The certificate is computed in `R::Wide` (an exact widening of the shape, the ray and the
    /// hit: `f32 → f64`, `f64 → Mp<113>`, …) and its bounds rounded *outward* back to `R`: the
    /// enclosure's own outward roundings are then far below an ulp of `R`, so the bound is close
    /// to the hit's true distance (within a rounding of `R`), not several ulps looser.
    #[must_use]
    pub fn hit_bound(&self, ray: &Ray<R>, t_min: &R, t_max: &R, hit: &Hit<R>) -> HitBound<R> {
        type W<R> = <R as Real>::Wide;
        let shape: Shape<W<R>> = self.cast();
        let wray: Ray<W<R>> = ray.cast();
        let whit = Hit {
            t: hit.t.to_wide(),
            p: hit.p.cast(),
            n: Vec3::zero(),
            bary: None,
            p_error: Vec3::zero(),
        };
        let b = shape.hit_bound_in(&wray, &t_min.to_wide(), &t_max.to_wide(), &whit);
        // Outward back to R: R::from_wide rounds to nearest, so step once where it went inward.
        let up = |w: &W<R>| {
            if w.is_nan() {
                return R::infinity();
            }
            let r = R::from_wide(w);
            if r.to_wide() < *w {
                r.next_up()
            } else {
                r
            }
        };
        let down = |w: &W<R>| {
            if w.is_nan() {
                return -R::infinity();
            }
            let r = R::from_wide(w);
            if r.to_wide() > *w {
                r.next_down()
            } else {
                r
            }
        };
        HitBound {
            t_exact: Interval::new(down(&b.t_exact.lo), up(&b.t_exact.hi)),
            t_error: up(&b.t_error),
            hit_error: Vec3::new(up(&b.hit_error.x), up(&b.hit_error.y), up(&b.hit_error.z)),
        }
    }

    /// [`Self::hit_bound`] evaluated in `R` itself.
    fn hit_bound_in(&self, ray: &Ray<R>, t_min: &R, t_max: &R, hit: &Hit<R>) -> HitBound<R> {
        let t_exact = match self {
            Shape::Sphere(s) => s.exact_t_enclosure(ray, t_min, t_max),
            Shape::Plane(s) => Some(s.exact_t_enclosure(ray)),
            Shape::Disc(s) => Some(s.exact_t_enclosure(ray)),
            Shape::Triangle(s) => Some(triangle_t_enclosure(s, ray)),
            Shape::Quadric(s) => s.exact_t_enclosure(ray, t_min, t_max),
            Shape::Box(s) => s.exact_t_enclosure(ray, t_min, t_max),
        };
        match t_exact {
            Some(t) if ray.is_valid() => HitBound::from_enclosure(t, ray, hit),
            _ => HitBound::none(),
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
            Shape::Triangle(s) => Shape::Triangle(Triangle {
                v: [s.v[0].cast(), s.v[1].cast(), s.v[2].cast()],
            }),
            Shape::Quadric(s) => Shape::Quadric(Quadric::from_parts(
                std::array::from_fn(|i| cast_real(&s.coef[i])),
                s.origin.cast(),
                Aabb {
                    min: s.bounds.min.cast(),
                    max: s.bounds.max.cast(),
                },
            )),
            Shape::Box(s) => Shape::Box(Aabb {
                min: s.min.cast(),
                max: s.max.cast(),
            }),
        }
    }
}

/// The enclosure of the exact parameter at which `ray` meets the supporting plane of `tri`:
/// [`plane_t_enclosure`] with `n = (v1 − v0) × (v2 − v0)` enclosed from the exact vertices (the
/// edges one outward rounding each, the cross product two products and a difference per
/// component). The exact hit point of a triangle hit is that plane point (whichever way the
/// formulation found `t`, so a new watertight `t` is covered unchanged). Lives here, not in
/// `triangle.rs`, so that file's formulations stay as they are.
#[must_use]
fn triangle_t_enclosure<R: Real>(tri: &Triangle<R>, ray: &Ray<R>) -> Interval<R> {
    let [v0, v1, v2] = &tri.v;
    let edge = |a: &Vec3<R>, b: &Vec3<R>| -> [Interval<R>; 3] {
        std::array::from_fn(|i| &Interval::point(a[i].clone()) - &Interval::point(b[i].clone()))
    };
    let (e1, e2) = (edge(v1, v0), edge(v2, v0));
    let n = [
        &(&e1[1] * &e2[2]) - &(&e1[2] * &e2[1]),
        &(&e1[2] * &e2[0]) - &(&e1[0] * &e2[2]),
        &(&e1[0] * &e2[1]) - &(&e1[1] * &e2[0]),
    ];
    plane_t_enclosure(&n, v0, ray)
}

/// `x` in another `Real` type, correctly rounded (non-finite values go through `f64`).
#[must_use]
pub fn cast_real<R: Real, S: Real>(x: &R) -> S {
    match x.to_rational() {
        Some(q) => S::from_rational(&q),
        None => S::lit(x.to_f64()),
    }
}

/// The kinds of primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ShapeKind {
    /// Sphere.
    Sphere,
    /// Plane.
    Plane,
    /// Disc.
    Disc,
    /// Triangle.
    Triangle,
    /// Clipped quadric.
    Quadric,
    /// Axis-aligned box.
    Box,
}

/// Declares a formulation enum of one primitive (in that primitive's file): the enum with the
/// usual derives plus clap's `ValueEnum`, whose names (kebab case, or `#[value(name = "…")]`)
/// are the only spelling of each method, and `ALL`, every variant in declaration order.
macro_rules! method_enum {
    (
        $(#[$meta:meta])*
        pub enum $E:ident { $( $(#[$vmeta:meta])* $V:ident, )+ }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, clap::ValueEnum)]
        pub enum $E { $( $(#[$vmeta])* $V, )+ }

        impl $E {
            /// Every variant, in declaration order.
            pub const ALL: [$E; [$(stringify!($V)),+].len()] = [$($E::$V),+];

            /// The method's name without the primitive (`watertight`), as clap parses it.
            #[must_use]
            pub fn method_name(self) -> String {
                clap::ValueEnum::to_possible_value(&self)
                    .map(|v| v.get_name().to_owned())
                    .unwrap_or_default()
            }
        }
    };
}
pub(crate) use method_enum;

/// The formulations of every primitive: one line per primitive, `Variant(MethodEnum) = "name"`.
/// From it come [`Formulation`], [`Formulation::ALL`] (each method enum's `ALL` in turn) and
/// the names `primitive/method` used by tables, parsing and error messages.
macro_rules! formulations {
    (
        $( $(#[$meta:meta])* $K:ident($M:ident) = $kind:literal, )+
    ) => {
        /// One intersection formulation of one primitive: the unit the harness measures.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Formulation {
            $( $(#[$meta])* $K($M), )+
        }

        impl Formulation {
            /// How many formulations there are.
            const COUNT: usize = 0 $( + $M::ALL.len() )+;

            /// Every formulation, in table order (primitive by primitive, each in the order of
            /// its method enum).
            pub const ALL: [Formulation; Self::COUNT] = {
                // A placeholder fill, overwritten entry by entry below (a const array needs an
                // initial value; `COUNT` guarantees every slot is written).
                let mut all = [Formulation::Sphere(SphereMethod::Algebraic); Self::COUNT];
                let mut i = 0;
                $(
                    let mut j = 0;
                    while j < $M::ALL.len() {
                        all[i] = Formulation::$K($M::ALL[j]);
                        i += 1;
                        j += 1;
                    }
                )+
                all
            };

            /// The kind of primitive this formulation intersects.
            #[must_use]
            pub fn kind(self) -> ShapeKind {
                match self {
                    $( Formulation::$K(_) => ShapeKind::$K, )+
                }
            }

            /// The primitive's part of the name (`triangle`).
            fn kind_name(self) -> &'static str {
                match self {
                    $( Formulation::$K(_) => $kind, )+
                }
            }

            /// The method's part of the name (`watertight`), from its clap `ValueEnum`.
            fn method_name(self) -> String {
                match self {
                    $( Formulation::$K(m) => m.method_name(), )+
                }
            }
        }
    };
}

formulations! {
    /// A sphere formulation.
    Sphere(SphereMethod) = "sphere",
    /// A plane formulation.
    Plane(PlaneMethod) = "plane",
    /// A disc formulation: plane, then distance to the centre.
    Disc(DiscMethod) = "disc",
    /// A triangle formulation.
    Triangle(TriangleMethod) = "triangle",
    /// A formulation of the quadric clipped to its box.
    Quadric(QuadricMethod) = "quadric",
    /// A box formulation.
    Box(BoxMethod) = "box",
}

impl Formulation {
    /// The name used in tables and on the command line, e.g. `triangle/watertight`.
    #[must_use]
    pub fn name(self) -> &'static str {
        // Built once from the kind names and the method enums' clap names, so that a name is
        // spelled in one place; indexed by the position in `ALL`.
        static NAMES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
        let names = NAMES.get_or_init(|| {
            Formulation::ALL
                .iter()
                .map(|f| format!("{}/{}", f.kind_name(), f.method_name()))
                .collect()
        });
        let i = Formulation::ALL
            .iter()
            .position(|f| *f == self)
            .expect("ALL holds every formulation");
        &names[i]
    }

    /// The names of every formulation of primitive `kind` without the primitive
    /// (`hesse, point-normal`), for help and error texts.
    #[must_use]
    pub fn method_names(kind: ShapeKind) -> Vec<String> {
        Formulation::ALL
            .iter()
            .filter(|f| f.kind() == kind)
            .map(|f| f.method_name())
            .collect()
    }
}

impl fmt::Display for Formulation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Formulation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Formulation::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = Formulation::ALL.iter().map(|f| f.name()).collect();
                format!(
                    "unknown formulation `{s}`; expected one of: {}",
                    names.join(", ")
                )
            })
    }
}
