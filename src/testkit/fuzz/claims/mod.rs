//! Every formulation against the exact answer: what the oracle certifies a formulation of a
//! sphere, plane, disc, quadric or box *must* report ([`exact_claim`]), one file per family.
//!
//! The claim derives from the exact answer (the oracle's rational algebra, `crate::oracle`)
//! what the formulation must report wherever a margin certifies it: its own rounding error,
//! bounded a priori from the magnitudes it works with, cannot move the decision across.
//! [`judge`](super::judge::judge) then compares the formulation's hit with that claim: hit/miss
//! equal, `t` the nearest exact root within the bound, the hit point within the bound of
//! `o + t·d`, the normal the exact one. Where no margin certifies the answer (tangent rays, hits
//! within the error of a range end, a box edge, magnitudes outside `R`'s range) there is no
//! claim, and only the sanity checks of [`check_hit`](super::sanity::check_hit) apply.
//!
//! The bounds are Higham's (`γ(n) = n·u/(1 − n·u)`, `u = 2^−BITS`) on the formulation's own
//! sequence of operations, evaluated in `f64` from exact values; `SLACK` absorbs that
//! evaluation. Underflow adds at most `η` (the least subnormal of `R`, 0 for MPFR) per
//! operation, which the bounds add explicitly; overflow is excluded by the magnitude windows.

mod aabb;
mod disc;
mod plane;
mod quadric;
mod sphere;

use std::cmp::Ordering;

use rug::{Float, Rational};

use super::bounds::{diff_prec, eta, pow2, unit, SLACK};
use crate::geometry::{Ray, Vec3};
use crate::oracle::ExactT;
use crate::real::Real;
use crate::shapes::{DiscMethod, Formulation, PlaneMethod, Shape, ShapeKind};

pub(crate) use sphere::reproject_tol;

/// `x − q` for an exact `x`, rounded to `f64`: exactly for a rational `x`, otherwise from
/// `xf`, its value at high precision ([`high`]; computed once per root, since each costs an
/// MPFR square root).
pub(crate) fn exact_minus(x: &ExactT, xf: &Float, q: &Rational) -> f64 {
    match x {
        ExactT::Rational(t) => Rational::from(t - q).to_f64(),
        ExactT::Quadratic(_) => Float::with_val(xf.prec(), xf - q).to_f64(),
    }
}

/// `x` at [`diff_prec`] bits (far below any bound of `R`), accurate to about that many bits.
///
/// Not `ExactT::to_float`: for a quadratic root that encloses `−b ± √Δ` at a fixed working
/// precision, and when the two terms cancel the enclosure is far wider than an ulp (a quadric
/// root of 10⁵ read as −10⁹¹: `exact_root_is_refined_under_cancellation`). Here the enclosure is
/// refined, doubling the precision, until it is `2^−(prec − 8)` tight relative to its value.
pub(crate) fn high<R: Real>(x: &ExactT) -> Float {
    let prec = diff_prec::<R>();
    match x {
        ExactT::Rational(q) => Float::with_val(prec, q),
        ExactT::Quadratic(r) => {
            let mut p = prec;
            loop {
                let (lo, hi) = r.enclose(p);
                let width = Float::with_val(prec, &hi - &lo);
                let tight = width.is_zero() || {
                    let mut rel = Float::with_val(prec, lo.abs_ref()) >> (prec - 8);
                    rel -= &width;
                    rel.is_sign_positive()
                };
                if tight || p >= 1 << 18 {
                    return Float::with_val(prec, &lo);
                }
                p *= 2;
            }
        }
    }
}

/// Where the exact `x` lies relative to the bound `b` of `R`, with margin `tol`: `Greater` when
/// `x > b + tol`, `Less` when `x < b − tol`, `None` within the margin or for a NaN bound.
pub(crate) fn side<R: Real>(x: &ExactT, xf: &Float, b: &R, tol: f64) -> Option<Ordering> {
    match b.to_rational() {
        Some(q) => {
            let diff = exact_minus(x, xf, &q);
            if diff > tol {
                Some(Ordering::Greater)
            } else if diff < -tol {
                Some(Ordering::Less)
            } else {
                None
            }
        }
        None if b.is_nan() => None,
        None if b.is_sign_negative() => Some(Ordering::Greater),
        None => Some(Ordering::Less),
    }
}

/// `Some(true)` when the exact `x` is in `(t_min, t_max)` by the margin `tol`, `Some(false)` when
/// it is outside by `tol` (or a bound is NaN: every formulation's open-range test then fails),
/// `None` in between.
pub(crate) fn range_claim<R: Real>(
    x: &ExactT,
    xf: &Float,
    t_min: &R,
    t_max: &R,
    tol: f64,
) -> Option<bool> {
    if t_min.is_nan() || t_max.is_nan() {
        return Some(false);
    }
    match (side(x, xf, t_min, tol), side(x, xf, t_max, tol)) {
        (Some(Ordering::Greater), Some(Ordering::Less)) => Some(true),
        (Some(Ordering::Less), _) | (_, Some(Ordering::Greater)) => Some(false),
        _ => None,
    }
}

/// What the normal of a claimed hit must be.
#[derive(Clone, Debug)]
pub enum NormalClaim<R> {
    /// Exactly this vector (planes and discs: the stored normal; boxes: `±eᵢ`).
    Exact(Vec3<R>),
    /// Within Euclidean distance `.1` of the unit vector `.0` (spheres; high precision, so that
    /// rounding it to `f64` does not eat `Mp<64>`'s bound).
    Near([Float; 3], f64),
    /// No claim (quadrics; box hits near an edge or a corner).
    Free,
}

/// A claimed hit: the exact nearest root and the bounds the formulation's answer must meet.
#[derive(Clone, Debug)]
pub struct HitClaim<R> {
    /// The exact `t` of the nearest hit in range.
    pub t: ExactT,
    /// `t` at high precision ([`high`]).
    pub t_f: Float,
    /// Bound on `|t − t_exact|` for the formulation's `t`.
    pub t_tol: f64,
    /// Componentwise bound on `|p − (o + t_exact·d)|` for the formulation's point.
    pub p_tol: [f64; 3],
    /// The bound for the point `o + t·d` as rounded on the ray (equal to `p_tol` except for a
    /// re-projected sphere point).
    pub on_ray_tol: [f64; 3],
    /// The normal.
    pub normal: NormalClaim<R>,
}

/// What the exact answer certifies for one formulation on one query.
// A claim lives for one query (a handful per fuzz input): its size does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Claim<R> {
    /// It must miss.
    Miss,
    /// It must hit, as described.
    Hit(HitClaim<R>),
}

/// The componentwise bound on the point `o + t·d` as `Ray::at` rounds it (`fl(o + fl(d·t))`:
/// `u·|t·d|` and `u·|p|`, with `|t| ≤ |t_exact| + t_tol`), plus `t_tol·|d|` from the error of `t`.
///
/// A component whose `f64` products fall below `2^−1000` (where `f64` itself loses bits: an
/// `Mp<64>` hit at `t = 1.6·10⁻³²⁸`) gets an infinite bound: no claim on it.
pub(crate) fn ray_point_tol(
    o: [f64; 3],
    d: [f64; 3],
    t_abs: f64,
    t_tol: f64,
    u: f64,
    eta: f64,
) -> [f64; 3] {
    let tiny = pow2(-1000);
    std::array::from_fn(|i| {
        let td = (t_abs + t_tol) * d[i].abs();
        let e = t_tol * d[i].abs();
        if d[i] != 0.0 && (td < tiny || (t_tol > 0.0 && e < tiny)) {
            return f64::INFINITY;
        }
        (e + 2.0 * u * (o[i].abs() + 2.0 * td) + 2.0 * eta) * SLACK
    })
}

/// What the exact answer certifies for formulation `f` of `shape` on this query (see the module
/// docs); `None` for no claim, and always for triangles (judged by
/// [`check_watertight`](super::watertight::check_watertight) and
/// [`judge_watertight_edges`](super::watertight::judge_watertight_edges)).
#[must_use]
pub fn exact_claim<R: Real>(
    shape: &Shape<R>,
    f: Formulation,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    if !ray.is_valid() {
        // `invalid-ray-misses` covers these.
        return None;
    }
    if f.kind() != shape.kind() || shape.kind() == ShapeKind::Triangle {
        return None;
    }
    if t_min.is_nan() || t_max.is_nan() {
        // Nothing is inside a range with a NaN end: every formulation's open-range test fails.
        return Some(Claim::Miss);
    }
    match (shape, f) {
        (Shape::Plane(p), Formulation::Plane(m)) => {
            plane::plane_claim(p, m == PlaneMethod::Hesse, ray, t_min, t_max)
        }
        (Shape::Disc(d), Formulation::Disc(m)) => {
            disc::disc_claim(d, m == DiscMethod::Hesse, ray, t_min, t_max)
        }
        (Shape::Sphere(s), Formulation::Sphere(m)) => sphere::sphere_claim(s, m, ray, t_min, t_max),
        (Shape::Quadric(q), Formulation::Quadric(m)) => {
            quadric::quadric_claim(q, m, ray, t_min, t_max)
        }
        (Shape::Box(b), Formulation::Box(_)) => aabb::box_claim(b, ray, t_min, t_max),
        _ => None,
    }
}

/// The claimed hit at the exact `t` (`t_f` its high-precision value, [`high`]) with the bound
/// `t_tol` on the formulation's `t` and the point on the ray `o + t·d` ([`ray_point_tol`] with
/// `p_t_tol`, the `t` error the point may carry): the one shape every family's "claim from an
/// exact enclosure" ends in. A family whose point is not on the ray (Haines's re-projected
/// sphere point) replaces `p_tol` afterwards; `on_ray_tol` keeps the on-ray bound.
pub(crate) fn on_ray_hit<R: Real>(
    ray: &Ray<R>,
    t: ExactT,
    t_f: Float,
    t_tol: f64,
    p_t_tol: f64,
    normal: NormalClaim<R>,
) -> HitClaim<R> {
    let p_tol = ray_point_tol(
        ray.o.to_f64(),
        ray.d.to_f64(),
        t_f.to_f64().abs(),
        p_t_tol,
        unit::<R>(),
        eta::<R>(),
    );
    HitClaim {
        t,
        t_f,
        t_tol,
        p_tol,
        on_ray_tol: p_tol,
        normal,
    }
}
