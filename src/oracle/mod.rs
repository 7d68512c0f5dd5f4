//! The ground-truth oracle: the same queries as the intersectors, answered exactly.
//!
//! Every input float is a dyadic rational, so for triangles, planes, discs and boxes the hit/miss
//! decision, "exactly on an edge or vertex" and `t` itself are computed **exactly** with
//! `rug::Rational` ([`rational`], in [`crate::exact`]). For spheres and quadrics `t` is a root of a quadratic with
//! rational coefficients: the sign of the discriminant, the choice of root and every comparison of
//! the root with a rational (`t_min`, `t_max`, clipping planes) are decided exactly by algebra on
//! the rationals, and the root's value is enclosed in MPFR with directed rounding, refined until its
//! rounding to the type under test is proven ([`ExactT::round`], Ziv's strategy) ([`quadratic`]).
//!
//! The oracle answers for the shape *as represented* in the type under test: a sphere of `f32`
//! centre and radius, a plane of `f32` normal and distance. Any difference between an intersector
//! and the oracle is then the intersector's own error.
//!
//! [`mpfr`] answers every query a second way — other formulas, MPFR with directed rounding, ties
//! decided exactly once the precision holds them, "undecided" otherwise — so the two paths can be
//! checked against each other (`tests/oracle.rs`).
//!
//! The oracle never guesses: where it cannot decide (an enclosure beyond MPFR's exponent range, a
//! refinement that does not converge) it panics with the query instead of returning a value.

pub mod mpfr;

pub use crate::exact::{
    exact_ray, quadratic, rational, ulp_error, ulp_error_q, ExactHit, ExactT, Feature,
    QuadraticRoot,
};

use rug::Rational;

use crate::exact::{open_range, quadric_hit};
use crate::geometry::Ray;
use crate::real::Real;
use crate::shapes::Shape;

/// The exact nearest hit of `ray` with `shape` in the open interval `(t_min, t_max)`, for the
/// shape's and ray's values as represented in `R`. `None` for a miss, for invalid rays, and for
/// a shape with a non-finite parameter (the constructors reject those; only a cast to a narrower
/// type can make one, and it describes no surface): conventions, decided up front, not defaults
/// taken where the oracle could not decide. Every other answer is exact; where the oracle cannot
/// decide (see [`ExactT::round`]) it panics with the query.
#[must_use]
pub fn exact_hit<R: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<ExactHit> {
    let (o, d) = exact_ray(ray)?;
    let inputs = shape_rationals(shape)?;
    let (q_min, q_max) = open_range(&inputs, &o, &d, t_min, t_max);
    match shape {
        Shape::Triangle(tri) => {
            let v = [
                tri.v[0].to_rational()?,
                tri.v[1].to_rational()?,
                tri.v[2].to_rational()?,
            ];
            rational::triangle(&v, &o, &d, &q_min, &q_max)
        }
        // The represented plane is n·(x − p₀) = 0: its exact distance is n·p₀ (not the rounded
        // Hesse `dist`, which is one formulation's approximation of it).
        Shape::Plane(p) => rational::plane(
            &p.normal.to_rational()?,
            &rational::dot(&p.normal.to_rational()?, &p.point.to_rational()?),
            &o,
            &d,
            &q_min,
            &q_max,
        ),
        Shape::Disc(s) => rational::disc(
            &s.center.to_rational()?,
            &s.normal.to_rational()?,
            &s.radius.to_rational()?,
            &o,
            &d,
            &q_min,
            &q_max,
        ),
        Shape::Box(b) => rational::aabb(
            &b.min.to_rational()?,
            &b.max.to_rational()?,
            &o,
            &d,
            &q_min,
            &q_max,
        ),
        Shape::Sphere(s) => quadratic::sphere(
            &s.center.to_rational()?,
            &s.radius.to_rational()?,
            &o,
            &d,
            &q_min,
            &q_max,
        ),
        // The same exact answer the certified quadric falls back on.
        Shape::Quadric(q) => quadric_hit(
            &q.coef,
            &q.origin,
            &q.bounds.min,
            &q.bounds.max,
            ray,
            t_min,
            t_max,
        ),
    }
}

/// Every input of a shape, as rationals (`None` when one is not finite).
fn shape_rationals<R: Real>(shape: &Shape<R>) -> Option<Vec<Rational>> {
    let v3 = |v: &crate::geometry::Vec3<R>| v.to_rational().map(|a| a.to_vec());
    let mut out = Vec::new();
    match shape {
        Shape::Triangle(t) => {
            for v in &t.v {
                out.extend(v3(v)?);
            }
        }
        Shape::Plane(p) => {
            out.extend(v3(&p.normal)?);
            out.extend(v3(&p.point)?);
        }
        Shape::Disc(s) => {
            out.extend(v3(&s.center)?);
            out.extend(v3(&s.normal)?);
            out.push(s.radius.to_rational()?);
        }
        Shape::Box(b) => {
            out.extend(v3(&b.min)?);
            out.extend(v3(&b.max)?);
        }
        Shape::Sphere(s) => {
            out.extend(v3(&s.center)?);
            out.push(s.radius.to_rational()?);
        }
        Shape::Quadric(q) => {
            for c in &q.coef {
                out.push(c.to_rational()?);
            }
            out.extend(v3(&q.origin)?);
            out.extend(v3(&q.bounds.min)?);
            out.extend(v3(&q.bounds.max)?);
        }
    }
    Some(out)
}
