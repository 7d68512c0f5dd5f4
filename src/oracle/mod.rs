//! The ground-truth oracle: the same queries as the intersectors, answered exactly.
//!
//! Every input float is a dyadic rational, so for triangles, planes, discs and boxes the hit/miss
//! decision, "exactly on an edge or vertex" and `t` itself are computed **exactly** with
//! `rug::Rational` ([`rational`]). For spheres and quadrics `t` is a root of a quadratic with
//! rational coefficients: the sign of the discriminant, the choice of root and every comparison of
//! the root with a rational (`t_min`, `t_max`, clipping planes) are decided exactly by algebra on
//! the rationals, and the root's value is enclosed in MPFR with directed rounding, refined until its
//! rounding to the type under test is proven ([`ExactT::round`], Ziv's strategy) ([`quadratic`]).
//!
//! The oracle answers for the shape *as represented* in the type under test: a sphere of `f32`
//! centre and radius, a plane of `f32` normal and distance. Any difference between an intersector
//! and the oracle is then the intersector's own error.
//!
//! [`mpfr`] evaluates the same formulas a second way, in `Interval<Mp<P>>`, so the two paths can be
//! checked against each other.

pub mod mpfr;
pub mod quadratic;
pub mod rational;

use std::cmp::Ordering;

use rug::float::Round;
use rug::{Float, Rational};

use crate::geometry::Ray;
use crate::real::Real;
use crate::shapes::Shape;

pub use quadratic::QuadraticRoot;

/// An exact ray parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum ExactT {
    /// A rational value (planes, triangles, boxes; quadrics whose discriminant is a square).
    Rational(Rational),
    /// A quadratic irrational `(−b ± √Δ) / 2a`.
    Quadratic(QuadraticRoot),
}

impl ExactT {
    /// Exact comparison with a rational.
    #[must_use]
    pub fn cmp_rational(&self, q: &Rational) -> Ordering {
        match self {
            ExactT::Rational(t) => t.cmp(q),
            ExactT::Quadratic(r) => r.cmp_rational(q),
        }
    }

    /// An enclosure `[lo, hi]` of the value with `prec`-bit MPFR endpoints (directed rounding).
    #[must_use]
    pub fn enclose(&self, prec: u32) -> (Float, Float) {
        match self {
            ExactT::Rational(t) => (
                Float::with_val_round(prec, t, Round::Down).0,
                Float::with_val_round(prec, t, Round::Up).0,
            ),
            ExactT::Quadratic(r) => r.enclose(prec),
        }
    }

    /// The value rounded to nearest at `prec` bits (correct for rationals; for quadratic roots
    /// within one ulp at `prec`, which callers use only for error *measurements*).
    #[must_use]
    pub fn to_float(&self, prec: u32) -> Float {
        match self {
            ExactT::Rational(t) => Float::with_val(prec, t),
            ExactT::Quadratic(r) => r.enclose(prec + 8).0,
        }
    }

    /// The value correctly rounded (to nearest, ties to even) to `R`.
    ///
    /// For a rational this is one rounding. For a quadratic irrational the enclosure is refined
    /// until both endpoints round to the same `R` value; rounding is monotone, so the exact value
    /// rounds there too. An irrational is never a rounding boundary (those are dyadic), so the
    /// refinement terminates.
    #[must_use]
    pub fn round<R: Real>(&self) -> R {
        match self {
            ExactT::Rational(t) => R::from_rational(t),
            ExactT::Quadratic(r) => {
                let mut prec = R::MANTISSA_BITS + 32;
                loop {
                    let (lo, hi) = r.enclose(prec);
                    let (Some(lo), Some(hi)) = (lo.to_rational(), hi.to_rational()) else {
                        return R::lit(r.enclose(prec).0.to_f64());
                    };
                    let (a, b) = (R::from_rational(&lo), R::from_rational(&hi));
                    if a == b {
                        return a;
                    }
                    prec *= 2;
                    assert!(
                        prec < 1 << 20,
                        "oracle: rounding did not converge for {r:?}"
                    );
                }
            }
        }
    }

    /// True when the value lies in the open interval `(t_min, t_max)`.
    #[must_use]
    pub fn in_open_range(&self, t_min: &Rational, t_max: &Rational) -> bool {
        self.cmp_rational(t_min) == Ordering::Greater && self.cmp_rational(t_max) == Ordering::Less
    }
}

/// Where on the primitive the exact hit lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Feature {
    /// Strictly inside the surface patch.
    Interior,
    /// Exactly on the triangle edge opposite vertex `i` (barycentric `bᵢ = 0`, the others > 0).
    Edge(u8),
    /// Exactly on vertex `i` of a triangle.
    Vertex(u8),
    /// Exactly on the boundary of a disc, a box face or a quadric's clipping box.
    Boundary,
}

/// The oracle's answer for a hit.
#[derive(Clone, Debug, PartialEq)]
pub struct ExactHit {
    /// The exact ray parameter.
    pub t: ExactT,
    /// Where the hit lies.
    pub feature: Feature,
    /// Exact barycentrics (triangles only).
    pub bary: Option<[Rational; 3]>,
}

/// A ray in exact rationals; `None` for invalid rays (non-finite or zero direction), for which
/// every intersector answers "no hit" and so does the oracle.
#[must_use]
pub fn exact_ray<R: Real>(ray: &Ray<R>) -> Option<([Rational; 3], [Rational; 3])> {
    if !ray.is_valid() {
        return None;
    }
    Some((ray.o.to_rational()?, ray.d.to_rational()?))
}

/// The exact nearest hit of `ray` with `shape` in the open interval `(t_min, t_max)`, for the
/// shape's and ray's values as represented in `R`. `None` for a miss and for invalid rays.
#[must_use]
pub fn exact_hit<R: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<ExactHit> {
    let (o, d) = exact_ray(ray)?;
    let inputs = shape_rationals(shape)?;
    // An infinite end of the range becomes a bound no hit can reach: every t is a ratio of
    // polynomials of degree ≤ 9 in the inputs (a quadric's root), so |t| < 2^(16·E + 64) where E
    // bounds the bit sizes of every input's numerator plus denominator.
    let e = inputs
        .iter()
        .chain(o.iter())
        .chain(d.iter())
        .map(|q| u64::from(q.numer().significant_bits()) + u64::from(q.denom().significant_bits()))
        .max()
        .unwrap_or(1);
    let unreachable = Rational::from(rug::Integer::from(1) << (16 * e + 64) as u32);
    let t_min = rational_bound(t_min, false, &unreachable);
    let t_max = rational_bound(t_max, true, &unreachable);
    match shape {
        Shape::Triangle(tri) => {
            let v = [
                tri.v[0].to_rational()?,
                tri.v[1].to_rational()?,
                tri.v[2].to_rational()?,
            ];
            rational::triangle(&v, &o, &d, &t_min, &t_max)
        }
        // The represented plane is n·(x − p₀) = 0: its exact distance is n·p₀ (not the rounded
        // Hesse `dist`, which is one formulation's approximation of it).
        Shape::Plane(p) => rational::plane(
            &p.normal.to_rational()?,
            &rational::dot(&p.normal.to_rational()?, &p.point.to_rational()?),
            &o,
            &d,
            &t_min,
            &t_max,
        ),
        Shape::Disc(s) => rational::disc(
            &s.center.to_rational()?,
            &s.normal.to_rational()?,
            &s.radius.to_rational()?,
            &o,
            &d,
            &t_min,
            &t_max,
        ),
        Shape::Box(b) => rational::aabb(
            &b.min.to_rational()?,
            &b.max.to_rational()?,
            &o,
            &d,
            &t_min,
            &t_max,
        ),
        Shape::Sphere(s) => quadratic::sphere(
            &s.center.to_rational()?,
            &s.radius.to_rational()?,
            &o,
            &d,
            &t_min,
            &t_max,
        ),
        Shape::Quadric(q) => {
            let coef: Option<Vec<Rational>> = q.coef.iter().map(Real::to_rational).collect();
            let coef: [Rational; 10] = coef?.try_into().ok()?;
            // Everything translated exactly into the quadric's local frame (`t` is unchanged).
            let c = q.origin.to_rational()?;
            quadratic::quadric(
                &coef,
                &rational::sub(&q.bounds.min.to_rational()?, &c),
                &rational::sub(&q.bounds.max.to_rational()?, &c),
                &rational::sub(&o, &c),
                &d,
                &t_min,
                &t_max,
            )
        }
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

/// `t_min`/`t_max` as rationals; ±∞ become ∓/± `unreachable`, a magnitude no hit reaches; a NaN
/// bound admits nothing (the empty side of the interval).
fn rational_bound<R: Real>(t: &R, upper: bool, unreachable: &Rational) -> Rational {
    t.to_rational().unwrap_or_else(|| {
        let huge = unreachable.clone();
        if t.is_nan() {
            if upper {
                -huge
            } else {
                huge
            }
        } else if t.is_sign_negative() {
            -huge
        } else {
            huge
        }
    })
}

/// The signed error of `computed` against the exact value, in units in the last place of `R` at
/// the exact value: `(computed − exact) / ulp_R(exact)`, with `ulp_R(x) = 2^(⌊log₂|x|⌋ + 1 − BITS)`.
/// NaN for a non-finite `computed`.
#[must_use]
pub fn ulp_error<R: Real>(computed: &R, exact: &ExactT) -> f64 {
    match computed.to_rational() {
        Some(c) => ulp_error_q(R::MANTISSA_BITS, &c, exact),
        None => f64::NAN,
    }
}

/// [`ulp_error`] for an exact rational `computed`, in ULPs of a `bits`-bit significand: e.g. an
/// `Mp<256>` result measured in ULPs of `f64` (`bits = 53`).
#[must_use]
pub fn ulp_error_q(bits: u32, computed: &Rational, exact: &ExactT) -> f64 {
    let prec = 2 * bits + 64;
    let x = exact.to_float(prec.max(256));
    let Some(e) = x.get_exp() else {
        // The exact value is 0: report the computed value in units of 2^−1074 (f64's least).
        let mut tiny = Float::with_val(64, 1);
        tiny >>= 1074;
        return Float::with_val(64, computed / &tiny).to_f64();
    };
    // The difference is taken exactly, then rounded once.
    let xq = x.to_rational().expect("finite");
    let diff = Float::with_val(prec, Rational::from(computed - &xq));
    let mut ulp = Float::with_val(64, 1);
    ulp <<= e - bits as i32;
    Float::with_val(64, diff / ulp).to_f64()
}
