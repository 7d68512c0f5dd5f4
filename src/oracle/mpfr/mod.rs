//! The oracle's second path: every query answered again in MPFR interval arithmetic, by other
//! formulas, with exact ties.
//!
//! Where [`super::rational`] and [`super::quadratic`] compute exactly in `rug::Rational`, this
//! module evaluates each decision as the sign of a polynomial in the inputs, enclosed with MPFR's
//! *directed* rounding ([`Iv`]: lower endpoint rounded down, upper rounded up). An operation whose
//! result is representable at the working precision is therefore exact and its enclosure a single
//! point, so a decision that is an exact tie — a ray through a triangle's edge or vertex, a box
//! corner, a disc's rim, a sphere or quadric tangent, a root on a clipping plane — shows up as the
//! point `[0, 0]` once the precision holds the polynomial exactly, and is decided as "equal". Every
//! other decision is decided once its enclosure excludes zero. What neither happens at the given
//! precision is reported as [`Undecided`], naming the decision, so the caller can retry wider;
//! nothing is ever guessed.
//!
//! The formulas differ from the rational path's on purpose, so the two are independent checks:
//! triangles by signed volumes (Plücker-style triple products) instead of Cramer's rule; spheres
//! with the half-`b` quadratic and the discriminant `|d|²r² − |d × f|²` (Lagrange's identity,
//! Haines et al.) instead of `b² − 4ac`; quadrics through their symmetric matrix instead of the
//! expanded coefficients, and clipping by the hit point's coordinates instead of slab parameters;
//! boxes as the nearest in-range face-plane crossing that lies in the closed box instead of the slab
//! intersection; discs by `|N(p − c)|² ≤ r²N²` without dividing. The test-suite
//! (`tests/oracle.rs`) checks every answer of the two paths against each other.

mod interval;
mod shapes;

use std::cmp::Ordering;

use rug::Float;

use super::Feature;
use crate::geometry::Ray;
use crate::real::Real;
use crate::shapes::Shape;
use interval::{Ctx, V};
use shapes::{aabb, disc, plane, quadric, sphere, triangle};

/// A closed interval `[lo, hi]` of MPFR floats with directed rounding: a point when exact.
#[derive(Clone, Debug, PartialEq)]
pub struct Iv {
    /// Lower bound (rounded down).
    pub lo: Float,
    /// Upper bound (rounded up).
    pub hi: Float,
}

/// A decision the enclosures at this precision could not make.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Undecided {
    /// Which decision.
    pub what: &'static str,
    /// The working precision in bits.
    pub prec: u32,
}

/// The second path's answer.
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    /// No hit in the open range (also for invalid rays and non-finite shapes, as the rational
    /// path answers).
    Miss,
    /// A hit, its `t` enclosed, and where on the primitive it lies.
    Hit {
        /// Enclosure of the exact `t`.
        t: Iv,
        /// The feature, decided exactly.
        feature: Feature,
    },
}

/// Answers the query for `shape` and `ray` (values of `R`, taken exactly) in MPFR intervals at
/// `prec` bits: the nearest hit in the open range `(t_min, t_max)`, with the same conventions as
/// [`super::exact_hit`] (closed primitives; a ray in a triangle's or plane's plane, or on a
/// quadric's line of zeros, has no isolated hit; invalid rays and non-finite shapes miss).
///
/// # Errors
/// [`Undecided`] naming the first decision the enclosures at `prec` bits could not make; a wider
/// `prec` decides it (ties are decided exactly once `prec` holds their polynomials exactly).
pub fn enclose<R: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    prec: u32,
) -> Result<Answer, Undecided> {
    let cx = Ctx { prec };
    if !ray.is_valid() {
        return Ok(Answer::Miss);
    }
    let (Some(o), Some(d)) = (cx.input3(&ray.o), cx.input3(&ray.d)) else {
        return Ok(Answer::Miss);
    };
    let (t_min, t_max) = (cx.bound(t_min), cx.bound(t_max));
    let answer = match shape {
        Shape::Triangle(tri) => {
            let v: Option<Vec<V>> = tri.v.iter().map(|v| cx.input3(v)).collect();
            let Some(v) = v else { return Ok(Answer::Miss) };
            triangle(&cx, &v, &o, &d, &t_min, &t_max)
        }
        Shape::Plane(pl) => {
            let (Some(n), Some(p0)) = (cx.input3(&pl.normal), cx.input3(&pl.point)) else {
                return Ok(Answer::Miss);
            };
            plane(&cx, &n, &p0, &o, &d, &t_min, &t_max)
        }
        Shape::Disc(dc) => {
            let (Some(n), Some(c), Some(r)) = (
                cx.input3(&dc.normal),
                cx.input3(&dc.center),
                cx.input(&dc.radius),
            ) else {
                return Ok(Answer::Miss);
            };
            disc(&cx, &n, &c, &r, &o, &d, &t_min, &t_max)
        }
        Shape::Sphere(sp) => {
            let (Some(c), Some(r)) = (cx.input3(&sp.center), cx.input(&sp.radius)) else {
                return Ok(Answer::Miss);
            };
            sphere(&cx, &c, &r, &o, &d, &t_min, &t_max)
        }
        Shape::Quadric(q) => {
            let k: Option<Vec<Iv>> = q.coef.iter().map(|c| cx.input(c)).collect();
            let (Some(k), Some(origin), Some(min), Some(max)) = (
                k,
                cx.input3(&q.origin),
                cx.input3(&q.bounds.min),
                cx.input3(&q.bounds.max),
            ) else {
                return Ok(Answer::Miss);
            };
            // Everything in the quadric's local frame (`t` is unchanged by the translation).
            let o = cx.sub3(&o, &origin);
            let min = cx.sub3(&min, &origin);
            let max = cx.sub3(&max, &origin);
            quadric(&cx, &k, &min, &max, &o, &d, &t_min, &t_max)
        }
        Shape::Box(b) => {
            let (Some(min), Some(max)) = (cx.input3(&b.min), cx.input3(&b.max)) else {
                return Ok(Answer::Miss);
            };
            aabb(&cx, &min, &max, &o, &d, &t_min, &t_max)
        }
    }?;
    Ok(answer)
}

/// The exact check the rational path's `t` must pass against an enclosure: `lo ≤ t ≤ hi`.
#[must_use]
pub fn encloses(t: &Iv, exact: &super::ExactT) -> bool {
    let (Some(lo), Some(hi)) = (t.lo.to_rational(), t.hi.to_rational()) else {
        // An infinite endpoint bounds nothing on its side.
        return match (t.lo.to_rational(), t.hi.to_rational()) {
            (Some(lo), None) => exact.cmp_rational(&lo) != Ordering::Less,
            (None, Some(hi)) => exact.cmp_rational(&hi) != Ordering::Greater,
            _ => !t.lo.is_nan() && !t.hi.is_nan(),
        };
    };
    exact.cmp_rational(&lo) != Ordering::Less && exact.cmp_rational(&hi) != Ordering::Greater
}
