//! The extremes: grazing angles down to 10⁻⁷ rad, near-tangent sphere rays, a sphere of radius 10⁶
//! used as a ground, triangles of edge 10⁻⁶, slivers of aspect 10⁶, coordinates near the largest
//! and smallest normal floats, subnormals, direction components exactly zero, NaN and ∞.
//!
//! Two properties, every formulation × precision:
//!
//! 1. **No panic anywhere** — intersectors, the oracle, the offsets and the scene — on any input,
//!    valid or not (each call is wrapped so a panic names its inputs).
//! 2. **Hit/miss agrees with the oracle whenever the oracle's margin exceeds the formulation's
//!    error bound.** Per shape, a *margin* the oracle computes exactly (rationals, then rounded to
//!    `f64` — it is a dimensionless ratio, so rounding it is harmless) says how far the exact
//!    query is from flipping its answer; per formulation, a conservative a-priori *bound*, a few
//!    `γ(n)` times a condition number built from the input magnitudes, says how far rounding can
//!    move the formulation's decision. Where margin > bound the formulation has no excuse.
//!
//! ## Margins and bounds
//! All magnitudes are max-norms (`|x|∞`); `γ(n) = n·u/(1 − n·u)` of the precision under test;
//! `C = 16` absorbs the constants of the max-norm estimates (a 3-term dot product of max-norm
//! bounded vectors is ≤ 3·|a|∞|b|∞, a cross product's components ≤ 2·|a|∞|b|∞, …).
//!
//! - **Triangle** `v₀v₁v₂`, ray `o + t·d`: exact barycentrics `bᵢ` of the ray–plane point and
//!   exact `t`, from Cramer's rule with `det = e₁·(d × e₂)`. Margin: `min bᵢ` for a hit, `−min bᵢ`
//!   for a miss through an edge; and `t·|d| / L` for the sign of `t`, where `L` is the largest
//!   of `|vᵢ − o|`, `|vᵢ − v₀|`. Condition number `κ = |d|·L² / |det|` (`det` is a sum of
//!   products of that size; every formulation first forms differences of the exact inputs, each
//!   rounded once relative to itself, so the coordinates' own magnitude does not enter). Bounds: edge-based and Möller–Trumbore `C·γ(8)·κ`,
//!   watertight `C·γ(10)·κ` (the shear adds roundings), each times `(1 + max|bⱼ|)` for the
//!   barycentrics; plane-based `3·C·γ(10)·κ²` — it computes `t` first and projects `o + t·d`, so
//!   its barycentrics inherit `t`'s error divided once more by `|det|` (the projection), and
//!   grazing rays hurt it quadratically. The `t` sign bound is `3·C·γ(10)·κ` for all.
//! - **Sphere** `|x − c| = r`: `f = o − c`, `a = d·d`, `b = 2d·f`, `c' = f·f − r²`,
//!   `Δ = b² − 4ac'`. Margin: `|Δ| / (b² + 4|a c'|)`, the discriminant relative to its terms.
//!   Condition number `κ = |d|²(|f|² + r²) / (b² + 4|a c'|)` (each term's rounding error is
//!   `γ(k)` relative to `|d|²|f|²` or `|d|²r²`; `f`'s own rounding is relative, `o − c` being one
//!   subtraction). Bound `C·γ(10)·κ` for all three formulations (Haines' cancellation-free
//!   discriminant is more accurate; the bound is still valid). The roots must also be clearly
//!   non-zero: `|t|·|d| / (|f| + r)` against `√(C·γ(10)·κ) + C·γ(10)·κ` (a square root turns
//!   an error `ε` of `Δ` into `√ε`).
//! - **Plane** `n·x = dist`: margins `|dist − n·o| / (|dist| + Σ|nᵢoᵢ|)` and
//!   `|n·d| / Σ|nᵢdᵢ|`; bound `C·γ(4)` each.
//! - **Disc**: the plane's margins, and `|r² − |p* − c|²| / (r² + |p* − c|²)` at the exact hit
//!   point `p*`; bound `C·γ(8)·(1 + |t d|·(1/m_num + 1/m_den)/ρ + (|o| + |c|)/ρ)` with
//!   `ρ = r + |p* − c|`: the computed point moves with `t`'s relative error and the rounding of
//!   the coordinates.
//! - **Box**: exact slab distances; hit iff `near ≤ far` and `far > 0`. Margin:
//!   `min(far − near, far) / S` with `S = maxᵢ (|boundᵢ| + |oᵢ|) / |dᵢ|` over the non-zero
//!   direction components (zero components follow the same exact rule in both); bound `C·γ(3)`.
//! - **Quadric**: `Δ` relative to its terms as for the sphere, with `κ` from the sums of the
//!   absolute monomials of `a`, `b`, `c`; and each candidate root's point clear of the clipping
//!   planes by more than the point's error. Bound `C·γ(16)·κ`.
//!
//! Overflow and underflow void the bounds (they assume every rounding is relative): in `f32` and
//! `f64` a query is checked only when its largest intermediate magnitude stays below `MAX/2¹⁰` and
//! its deciding quantity (`det`, the discriminant's terms) above `2¹⁰·MIN_POSITIVE/u`. MPFR's
//! exponent range is never reached here.
//!
//! The table (`cargo test --release --test extremes -- --nocapture`) gives per category and
//! formulation how many queries were checked and how many had too small a margin; a minimum
//! checked fraction per family and formulation and precision (`HIT_MISS_MINIMA`, half the
//! measured) keeps a margin or bound that voids every query from passing vacuously.

#[macro_use]
mod support;

use std::panic::{catch_unwind, AssertUnwindSafe};

use rand::Rng;
use raycheck::geometry::{Ray, Vec3};
use raycheck::mesh::rotate;
use raycheck::offset::OffsetStrategy;
use raycheck::oracle::quadratic::quadric_coefficients;
use raycheck::oracle::rational::{self, Q3};
use raycheck::oracle::{exact_hit, ExactT};
use raycheck::real::Real;
use raycheck::scene::{IntersectConfig, Scene};
use raycheck::shapes::{
    Aabb, Disc, Formulation, Plane, Shape, ShapeKind, Sphere, SphereMethod, Triangle,
    TriangleMethod,
};
use raycheck::testkit::mesh::random_rotation;
use raycheck::testkit::queries::random_unit;
use raycheck::testkit::strategies::{self as st, ellipsoid};
use rug::Rational;
use support::{assert_scope, markdown, percent, ScopeCount, ScopeMin};

/// The constant of the max-norm estimates.
const C: f64 = 16.0;

fn f(x: &Rational) -> f64 {
    x.to_f64()
}
fn qabs(x: &Rational) -> Rational {
    x.clone().abs()
}
fn qmax3(v: &Q3) -> Rational {
    let mut m = qabs(&v[0]);
    for x in &v[1..] {
        let a = qabs(x);
        if a > m {
            m = a;
        }
    }
    m
}
fn qmax(a: Rational, b: Rational) -> Rational {
    if a > b {
        a
    } else {
        b
    }
}

/// `γ(n)` of `R`, as `f64`.
fn gamma<R: Real>(n: u32) -> f64 {
    R::gamma(n).to_f64()
}

/// The magnitudes between which `R`'s roundings are relative: `(2¹⁰·MIN_POSITIVE/u, MAX/2¹⁰)`;
/// MPFR's exponent range is far beyond anything here.
fn safe_range<R: Real>() -> (f64, f64) {
    let u = R::unit_roundoff().to_f64();
    match R::NAME {
        "f32" => (
            1024.0 * f64::from(f32::MIN_POSITIVE) / u,
            f64::from(f32::MAX) / 1024.0,
        ),
        "f64" => (1024.0 * f64::MIN_POSITIVE / u, f64::MAX / 1024.0),
        _ => (0.0, f64::INFINITY),
    }
}

/// True when the exact magnitudes `small` (the deciding quantity) and `large` (the largest
/// intermediate) keep `R`'s roundings relative (always, for MPFR).
fn in_range<R: Real>(small: &Rational, large: &Rational) -> bool {
    if R::NAME.starts_with("mp") {
        return *small != 0;
    }
    let (lo, hi) = safe_range::<R>();
    let (s, l) = (f(&qabs(small)), f(&qabs(large)));
    s > lo && l < hi && s.is_finite() && l.is_finite()
}

/// The oracle's verdict on a query, with the margin and the formulation's bound.
#[derive(Clone, Copy, Debug)]
enum Verdict {
    /// The margin exceeds the bound: the formulation must say `hit`.
    Decided { hit: bool, margin: f64, bound: f64 },
    /// Too close to call for this formulation, or outside the bounds' assumptions.
    Undecided,
}

/// Decides the query exactly and returns the verdict for formulation `form` in `R`.
fn verdict<R: Real>(shape: &Shape<R>, form: Formulation, ray: &Ray<R>) -> Verdict {
    let (Some(o), Some(d)) = (ray.o.to_rational(), ray.d.to_rational()) else {
        return Verdict::Undecided;
    };
    if !ray.is_valid() {
        return Verdict::Undecided;
    }
    let dmax = qmax3(&d);
    match shape {
        Shape::Triangle(t) => triangle_verdict::<R>(t, form, &o, &d, &dmax),
        Shape::Sphere(s) => {
            let (c, r) = (
                s.center.to_rational().unwrap(),
                s.radius.to_rational().unwrap(),
            );
            let ff = rational::sub(&o, &c);
            let a = rational::dot(&d, &d);
            let b = Rational::from(2) * rational::dot(&d, &ff);
            let c2 = rational::dot(&ff, &ff) - Rational::from(&r * &r);
            let scale = &a * (rational::dot(&ff, &ff) + Rational::from(&r * &r));
            let large = qmax(scale.clone(), qmax3(&o).square());
            quadratic_verdict::<R>(
                &a,
                &b,
                &c2,
                &scale,
                &large,
                10,
                |_| Some(true),
                shape,
                ray,
                &dmax,
                qmax3(&ff) + &r,
            )
        }
        Shape::Quadric(qd) => {
            let k: Vec<Rational> = qd.coef.iter().map(|x| x.to_rational().unwrap()).collect();
            let k: [Rational; 10] = k.try_into().unwrap();
            // The coefficients are about the quadric's origin: substitute the translated ray.
            let ol = rational::sub(&o, &qd.origin.to_rational().unwrap());
            let (a, b, c2) = quadric_coefficients(&k, &ol, &d);
            // Sums of the absolute monomials: the same coefficients with |k|, |o|, |d|.
            let ka: [Rational; 10] = std::array::from_fn(|i| qabs(&k[i]));
            let oa: Q3 = std::array::from_fn(|i| qabs(&ol[i]));
            let da: Q3 = std::array::from_fn(|i| qabs(&d[i]));
            let (sa, sb, sc) = quadric_coefficients(&ka, &oa, &da);
            let scale = qmax(Rational::from(&sb * &sb), Rational::from(4) * &sa * &sc);
            let large = qmax(scale.clone(), qmax(sc.clone(), sa.clone()));
            let (mn, mx) = (
                qd.bounds.min.to_rational().unwrap(),
                qd.bounds.max.to_rational().unwrap(),
            );
            let pmag = qmax3(&o) + qmax(qmax3(&mn), qmax3(&mx));
            // A candidate root's point must be clear of every clipping plane.
            let clip = move |t: &ExactT| clip_clear(t, &o, &d, &mn, &mx);
            quadratic_verdict::<R>(
                &a, &b, &c2, &scale, &large, 16, clip, shape, ray, &dmax, pmag,
            )
        }
        Shape::Plane(p) => {
            let n = p.normal.to_rational().unwrap();
            // The represented plane n·(x − p₀) = 0.
            let dist = rational::dot(&n, &p.point.to_rational().unwrap());
            let num = &dist - rational::dot(&n, &o);
            let den = rational::dot(&n, &d);
            let sn = qabs(&dist) + abs_dot(&n, &o);
            let sd = abs_dot(&n, &d);
            if num == 0 || den == 0 || !in_range::<R>(&den, &qmax(sn.clone(), sd.clone())) {
                return Verdict::Undecided;
            }
            let (mn, md) = (f(&(qabs(&num) / sn)), f(&(qabs(&den) / sd)));
            let margin = mn.min(md);
            let bound = C * gamma::<R>(4);
            let hit = (num > 0) == (den > 0);
            decide(hit, margin, bound)
        }
        Shape::Disc(dc) => {
            let n = dc.normal.to_rational().unwrap();
            let c = dc.center.to_rational().unwrap();
            let r = dc.radius.to_rational().unwrap();
            let num = rational::dot(&n, &rational::sub(&c, &o));
            let den = rational::dot(&n, &d);
            let sn = abs_dot(&n, &c) + abs_dot(&n, &o);
            let sd = abs_dot(&n, &d);
            if num == 0 || den == 0 || !in_range::<R>(&den, &qmax(sn.clone(), sd.clone())) {
                return Verdict::Undecided;
            }
            let (mn, md) = (f(&(qabs(&num) / sn)), f(&(qabs(&den) / sd)));
            let t = Rational::from(&num / &den);
            if t <= 0 {
                // Behind the origin: decided by the plane's margins alone.
                return decide(false, mn.min(md), C * gamma::<R>(4));
            }
            let p = rational::point_at(&o, &d, &t);
            let pc = rational::sub(&p, &c);
            let d2 = rational::dot(&pc, &pc);
            let r2 = Rational::from(&r * &r);
            let mr = f(&(qabs(&Rational::from(&r2 - &d2)) / (Rational::from(&r2 + &d2))));
            let rho = f(&r) + f(&d2).sqrt();
            let td = f(&t) * f(&dmax);
            let mags = f(&qmax3(&o)) + f(&qmax3(&c));
            let bound_r = C * gamma::<R>(8) * (1.0 + td * (1.0 / mn + 1.0 / md) / rho + mags / rho);
            let hit = d2 <= r2;
            let plane_bound = C * gamma::<R>(4);
            if mn.min(md) <= plane_bound {
                return Verdict::Undecided;
            }
            decide(hit, mr, bound_r)
        }
        Shape::Box(b) => box_verdict::<R>(b, &o, &d),
    }
}

fn decide(hit: bool, margin: f64, bound: f64) -> Verdict {
    if margin.is_finite() && bound.is_finite() && margin > bound {
        Verdict::Decided { hit, margin, bound }
    } else {
        Verdict::Undecided
    }
}

/// `Σ|aᵢ bᵢ|`.
fn abs_dot(a: &Q3, b: &Q3) -> Rational {
    (0..3).fold(Rational::new(), |s, i| {
        s + Rational::from(&a[i] * &b[i]).abs()
    })
}

fn triangle_verdict<R: Real>(
    tri: &Triangle<R>,
    form: Formulation,
    o: &Q3,
    d: &Q3,
    dmax: &Rational,
) -> Verdict {
    let v: Vec<Q3> = tri.v.iter().map(|x| x.to_rational().unwrap()).collect();
    let e1 = rational::sub(&v[1], &v[0]);
    let e2 = rational::sub(&v[2], &v[0]);
    let p = rational::cross(d, &e2);
    let det = rational::dot(&e1, &p);
    if det == 0 {
        return Verdict::Undecided;
    }
    let s = rational::sub(o, &v[0]);
    let u = Rational::from(&rational::dot(&s, &p) / &det);
    let qv = rational::cross(&s, &e1);
    let w = Rational::from(&rational::dot(d, &qv) / &det);
    let t = Rational::from(&rational::dot(&e2, &qv) / &det);
    let b = [Rational::from(1) - &u - &w, u, w];
    // L: the largest difference the formulations form (vᵢ − o, vᵢ − v₀). Every formulation
    // starts by subtracting, and a difference of exact inputs rounds once, relative to itself:
    // the coordinates' magnitude does not enter.
    let mut l = Rational::new();
    for x in &v {
        l = qmax(l, qmax3(&rational::sub(x, o)));
    }
    l = qmax(l, qmax(qmax3(&e1), qmax3(&e2)));
    let lm = l;
    let a = Rational::from(dmax * &lm) * &lm;
    if !in_range::<R>(&det, &Rational::from(&a * &lm)) {
        return Verdict::Undecided;
    }
    let kappa = f(&(qabs(&a) / qabs(&det)));
    let bmax = b.iter().map(|x| f(x).abs()).fold(0.0, f64::max);
    let bary_bound = match form {
        Formulation::Triangle(TriangleMethod::PlaneBased) => {
            3.0 * C * gamma::<R>(10) * kappa * kappa
        }
        Formulation::Triangle(TriangleMethod::Watertight) => C * gamma::<R>(10) * kappa,
        _ => C * gamma::<R>(8) * kappa,
    } * (1.0 + bmax);
    let t_bound = 3.0 * C * gamma::<R>(10) * kappa;
    let t_margin = f(&(Rational::from(&t * dmax).abs() / &lm));
    let bmin = b.iter().map(f).fold(f64::INFINITY, f64::min);
    if bmin < 0.0 {
        // A miss through an edge, whatever t is.
        return decide(false, -bmin, bary_bound);
    }
    if t_margin <= t_bound {
        return Verdict::Undecided;
    }
    decide(t > 0, bmin, bary_bound)
}

/// The verdict for a quadratic `a t² + b t + c` with `scale` the size of its discriminant's
/// terms, `large` the largest intermediate magnitude, `n` the γ index of the bound; `clip` says
/// whether a root's point is clear of clipping (always true for spheres), `pmag` is the scale
/// roots are measured against (times `|d|`).
#[allow(clippy::too_many_arguments)]
fn quadratic_verdict<R: Real>(
    a: &Rational,
    b: &Rational,
    c: &Rational,
    scale: &Rational,
    large: &Rational,
    n: u32,
    clip: impl Fn(&ExactT) -> Option<bool>,
    shape: &Shape<R>,
    ray: &Ray<R>,
    dmax: &Rational,
    pmag: Rational,
) -> Verdict {
    if *a == 0 || *scale == 0 || !in_range::<R>(scale, large) {
        return Verdict::Undecided;
    }
    let disc = Rational::from(b * b) - Rational::from(4) * a * c;
    let terms = Rational::from(b * b) + Rational::from(4) * Rational::from(a * c).abs();
    let margin = f(&(qabs(&disc) / &terms));
    let kappa = f(&(scale.clone() / &terms));
    let bound = C * gamma::<R>(n) * kappa;
    let clear = margin > bound;
    if !clear {
        return Verdict::Undecided;
    }
    if disc < 0 {
        return decide(false, margin, bound);
    }
    // Real roots: each must be clearly non-zero and clearly in or out of the clipping box.
    let root_bound = (C * gamma::<R>(n) * kappa).sqrt() + C * gamma::<R>(n) * kappa;
    let exact = exact_hit(shape, ray, &R::zero(), &R::infinity());
    let roots = raycheck::oracle::quadratic::roots(a, b, c).expect("Δ ≥ 0 here");
    for r in &roots {
        let tv = r.to_float(64).to_f64();
        let m = tv.abs() * f(dmax) / f(&pmag);
        let clear = m > root_bound;
        if !clear {
            return Verdict::Undecided;
        }
        if r.cmp_rational(&Rational::new()) == std::cmp::Ordering::Greater && clip(r).is_none() {
            return Verdict::Undecided;
        }
    }
    decide(
        exact.is_some(),
        margin.min(root_bound * 2.0),
        bound.min(root_bound),
    )
}

/// `Some(inside)` when the point `o + t·d` of the exact root `t` is clearly inside or outside
/// the box (relative distance to every clipping plane above 10⁻⁶; the quadric's points carry the
/// root's error); `None` when too close.
fn clip_clear(t: &ExactT, o: &Q3, d: &Q3, mn: &Q3, mx: &Q3) -> Option<bool> {
    let tv = t.to_float(128).to_f64();
    let mut inside = true;
    for i in 0..3 {
        let p = f(&o[i]) + tv * f(&d[i]);
        let scale = f(&o[i]).abs() + (tv * f(&d[i])).abs() + f(&mn[i]).abs().max(f(&mx[i]).abs());
        for bnd in [f(&mn[i]), f(&mx[i])] {
            if (p - bnd).abs() <= 1e-6 * scale {
                return None;
            }
        }
        inside &= f(&mn[i]) < p && p < f(&mx[i]);
    }
    Some(inside)
}

fn box_verdict<R: Real>(b: &Aabb<R>, o: &Q3, d: &Q3) -> Verdict {
    let (mn, mx) = (b.min.to_rational().unwrap(), b.max.to_rational().unwrap());
    let mut near: Option<Rational> = None;
    let mut far: Option<Rational> = None;
    let mut s = 0.0f64;
    for i in 0..3 {
        if d[i] == 0 {
            if o[i] < mn[i] || o[i] > mx[i] {
                // Outside a slab it never leaves: an exact miss, the same rule in both.
                return decide(false, 1.0, 0.0);
            }
            continue;
        }
        let mut t0 = Rational::from(&mn[i] - &o[i]) / &d[i];
        let mut t1 = Rational::from(&mx[i] - &o[i]) / &d[i];
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let si = (f(&mn[i]).abs().max(f(&mx[i]).abs()) + f(&o[i]).abs()) / f(&d[i]).abs();
        s = s.max(si);
        if near.as_ref().is_none_or(|n| t0 > *n) {
            near = Some(t0);
        }
        if far.as_ref().is_none_or(|x| t1 < *x) {
            far = Some(t1);
        }
    }
    let (Some(near), Some(far)) = (near, far) else {
        return Verdict::Undecided;
    };
    if !(s.is_finite() && s > 0.0) {
        return Verdict::Undecided;
    }
    let gap = f(&Rational::from(&far - &near));
    let margin = gap.abs().min(f(&far).abs()) / s;
    let hit = near <= far && far > 0;
    let (lo, hi) = safe_range::<R>();
    if !(margin * s > lo && s < hi) {
        return Verdict::Undecided;
    }
    decide(hit, margin, C * gamma::<R>(3))
}

// ---------------------------------------------------------------------------------------------
// The extreme queries
// ---------------------------------------------------------------------------------------------

/// A named family of extreme queries, in `f64` (cast to the precision under test).
struct Family {
    name: &'static str,
    queries: Vec<(Shape<f64>, Ray<f64>)>,
}

fn tri(v: [[f64; 3]; 3]) -> Option<Shape<f64>> {
    Triangle::new(
        Vec3::from_f64(v[0]),
        Vec3::from_f64(v[1]),
        Vec3::from_f64(v[2]),
    )
    .ok()
    .map(Shape::Triangle)
}

/// Every family, for precision `R` (the largest and smallest normal floats are `R`'s).
fn families<R: Real>(n: u64) -> Vec<Family> {
    let mut rng = st::rng(st::name_seed("extremes"));
    let mut out = Vec::new();
    let max = R::max_finite().to_f64().min(f64::MAX);
    let min_normal = match R::NAME {
        "f32" => f64::from(f32::MIN_POSITIVE),
        _ => f64::MIN_POSITIVE,
    };

    // Grazing: a unit triangle, a plane and a disc, rays at 10^−k rad to their plane aimed at a
    // random point in or near them.
    let mut g = Vec::new();
    for i in 0..n {
        let rot = random_rotation(&mut rng);
        let k = 1.0 + 6.0 * (i as f64 / n as f64);
        let theta = 10f64.powf(-k);
        let c = random_unit(&mut rng).map(|x| x * 10f64.powf(rng.random_range(0.0..3.0)));
        let place = |p: [f64; 3]| -> [f64; 3] {
            let r = rotate(&rot, p);
            std::array::from_fn(|j| c[j] + r[j])
        };
        let aim = [
            rng.random_range(-0.5..1.5),
            rng.random_range(-0.5..1.5),
            0.0,
        ];
        let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let dir_local = [
            phi.cos() * theta.cos(),
            phi.sin() * theta.cos(),
            -theta.sin(),
        ];
        let dir = rotate(&rot, dir_local);
        let target = place(aim);
        let dist = rng.random_range(1.0..10.0);
        let o: [f64; 3] = std::array::from_fn(|j| target[j] - dir[j] * dist);
        let ray = Ray::from_f64(o, dir);
        if let Some(t) = tri([
            place([0.0, 0.0, 0.0]),
            place([1.0, 0.0, 0.0]),
            place([0.0, 1.0, 0.0]),
        ]) {
            g.push((t, ray.clone()));
        }
        let normal = rotate(&rot, [0.0, 0.0, 1.0]);
        if let Ok(p) = Plane::new(&Vec3::from_f64(c), &Vec3::from_f64(normal)) {
            g.push((Shape::Plane(p), ray.clone()));
        }
        if let Ok(dsc) = Disc::new(
            Vec3::from_f64(place([0.5, 0.5, 0.0])),
            &Vec3::from_f64(normal),
            0.7,
        ) {
            g.push((Shape::Disc(dsc), ray));
        }
    }
    out.push(Family {
        name: "grazing 1e-1..1e-7 rad",
        queries: g,
    });

    // Near-tangent sphere rays: impact parameter r·(1 ∓ 10^−k).
    let mut s = Vec::new();
    for i in 0..n {
        let r = 10f64.powf(rng.random_range(-2.0..3.0));
        let c = random_unit(&mut rng).map(|x| x * 10f64.powf(rng.random_range(0.0..4.0)));
        let k = 1.0 + 14.0 * (i as f64 / n as f64);
        let side = if rng.random_bool(0.5) { -1.0 } else { 1.0 };
        let impact = r * (1.0 + side * 10f64.powf(-k));
        let dir = random_unit(&mut rng);
        let mut perp = random_unit(&mut rng);
        let dp: f64 = (0..3).map(|j| perp[j] * dir[j]).sum();
        perp = std::array::from_fn(|j| perp[j] - dp * dir[j]);
        let pl = (perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]).sqrt();
        let o: [f64; 3] = std::array::from_fn(|j| c[j] + perp[j] / pl * impact - dir[j] * 5.0 * r);
        if let Ok(sp) = Sphere::new(Vec3::from_f64(c), r) {
            s.push((Shape::Sphere(sp), Ray::from_f64(o, dir)));
        }
    }
    out.push(Family {
        name: "near-tangent sphere",
        queries: s,
    });

    // A sphere of radius 10⁶ as the ground: centre (0, −10⁶, 0), eyes 0.1–10 above it, rays
    // towards the horizon.
    let mut gr = Vec::new();
    let ground = Shape::Sphere(Sphere::new(Vec3::from_f64([0.0, -1e6, 0.0]), 1e6).unwrap());
    for _ in 0..n {
        let h = 10f64.powf(rng.random_range(-1.0..1.0));
        let o = [
            rng.random_range(-100.0..100.0),
            h,
            rng.random_range(-100.0..100.0),
        ];
        let down = -10f64.powf(rng.random_range(-6.0..-0.5))
            * if rng.random_bool(0.8) { 1.0 } else { -1.0 };
        let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        gr.push((
            ground.clone(),
            Ray::from_f64(o, [phi.cos(), down, phi.sin()]),
        ));
    }
    out.push(Family {
        name: "ground sphere r=1e6",
        queries: gr,
    });

    // Tiny triangles (edge 10⁻⁶) and slivers (aspect 10⁶), near and far from the origin.
    let mut tt = Vec::new();
    for i in 0..n {
        let rot = random_rotation(&mut rng);
        let c = random_unit(&mut rng).map(|x| x * [1.0, 1e3][(i % 2) as usize]);
        let (a, bb) = if i % 4 < 2 { (1e-6, 1e-6) } else { (1.0, 1e-6) };
        let place = |p: [f64; 3]| -> [f64; 3] {
            let r = rotate(&rot, p);
            std::array::from_fn(|j| c[j] + r[j])
        };
        let aim = place([
            rng.random_range(-0.2..1.2) * a,
            rng.random_range(-0.2..1.2) * bb,
            0.0,
        ]);
        let dir = random_unit(&mut rng);
        let o: [f64; 3] = std::array::from_fn(|j| aim[j] - dir[j] * 3.0);
        if let Some(t) = tri([
            place([0.0, 0.0, 0.0]),
            place([a, 0.0, 0.0]),
            place([0.0, bb, 0.0]),
        ]) {
            tt.push((t, Ray::from_f64(o, dir)));
        }
    }
    out.push(Family {
        name: "tiny triangles and slivers",
        queries: tt,
    });

    // Coordinates near the largest and the smallest normal float of R, and subnormals: boxes,
    // spheres and triangles scaled there, rays at them.
    let mut big = Vec::new();
    for (i, scale) in [
        max / 16.0,
        max / 1e6,
        min_normal * 4.0,
        min_normal * 1e6,
        min_normal / 64.0,
    ]
    .into_iter()
    .cycle()
    .take(n as usize)
    .enumerate()
    {
        let c = random_unit(&mut rng).map(|x| x * scale * 0.5);
        let r = scale * 0.25;
        let dir = random_unit(&mut rng);
        let o: [f64; 3] = std::array::from_fn(|j| c[j] - dir[j] * scale * 0.7);
        let ray = Ray::from_f64(o, dir);
        if let Ok(sp) = Sphere::new(Vec3::from_f64(c), r) {
            big.push((Shape::Sphere(sp), ray.clone()));
        }
        if let Ok(b) = Aabb::new(
            Vec3::from_f64(c.map(|x| x - r)),
            Vec3::from_f64(c.map(|x| x + r)),
        ) {
            big.push((Shape::Box(b), ray.clone()));
        }
        // Built without `Triangle::new`, whose cross product overflows near MAX in f64: the
        // triangle is valid in wider types, and invalid-in-R input must not panic either.
        let v: [[f64; 3]; 3] = [
            c,
            std::array::from_fn(|j| c[j] + if j == i % 3 { r } else { 0.0 }),
            std::array::from_fn(|j| c[j] + if j == (i + 1) % 3 { r } else { 0.0 }),
        ];
        big.push((
            Shape::Triangle(Triangle::from_vertices(v.map(Vec3::from_f64))),
            ray,
        ));
    }
    out.push(Family {
        name: "near MAX, MIN_POSITIVE, subnormal",
        queries: big,
    });

    // Direction components exactly zero: axis-aligned and axis-plane rays at boxes, triangles,
    // spheres, planes, discs and quadrics, origins on and off the slab planes.
    let mut z = Vec::new();
    let dirs = [
        [1.0, 0.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
        [0.0, -2.0, 3.0],
        [-0.0, 0.0, -1.0],
    ];
    for i in 0..n {
        let d = dirs[(i % 6) as usize];
        // Some origin coordinates exactly on a slab plane (integers), most not.
        let o: [f64; 3] = std::array::from_fn(|_| {
            let x: f64 = rng.random_range(-3.0..3.0);
            if rng.random_bool(0.3) {
                x.round()
            } else {
                x
            }
        });
        let o: [f64; 3] = std::array::from_fn(|j| o[j] - d[j] * 5.0);
        let ray = Ray::from_f64(o, d);
        z.push((
            Shape::Box(Aabb::new(Vec3::from_f64([-1.0; 3]), Vec3::from_f64([1.0; 3])).unwrap()),
            ray.clone(),
        ));
        if let Some(t) = tri([[-1.0, -1.0, 0.0], [2.0, -1.0, 0.5], [-1.0, 2.0, -0.5]]) {
            z.push((t, ray.clone()));
        }
        z.push((
            Shape::Sphere(Sphere::new(Vec3::from_f64([0.0; 3]), 1.0).unwrap()),
            ray.clone(),
        ));
        z.push((
            Shape::Plane(
                Plane::new(&Vec3::from_f64([0.0; 3]), &Vec3::from_f64([0.0, 0.0, 1.0])).unwrap(),
            ),
            ray.clone(),
        ));
        z.push((
            Shape::Disc(
                Disc::new(
                    Vec3::from_f64([0.0; 3]),
                    &Vec3::from_f64([1.0, 0.0, 0.0]),
                    1.5,
                )
                .unwrap(),
            ),
            ray.clone(),
        ));
        if let Some(qd) = ellipsoid([0.0; 3], 1.0, [1.0, 1.5, 0.75], [0.1, 0.0, -0.2]) {
            z.push((Shape::from(qd), ray));
        }
    }
    out.push(Family {
        name: "zero direction components",
        queries: z,
    });
    out
}

/// Invalid and adversarial inputs for the no-panic property: rays with NaN, ±∞, zero, subnormal
/// and huge components against a shape of every kind.
fn hostile_rays() -> Vec<Ray<f64>> {
    let vals = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        5e-324,
        1e-310,
        1e308,
        -1e308,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        3.4e38,
        1.2e-38,
    ];
    let mut out = Vec::new();
    let mut rng = st::rng(7);
    for _ in 0..400 {
        let pick = |rng: &mut rand::rngs::SmallRng| vals[rng.random_range(0..vals.len())];
        let o = [pick(&mut rng), pick(&mut rng), pick(&mut rng)];
        let d = [pick(&mut rng), pick(&mut rng), pick(&mut rng)];
        out.push(Ray::from_f64(o, d));
    }
    out
}

fn hostile_shapes() -> Vec<Shape<f64>> {
    let mut v = vec![
        Shape::Sphere(Sphere::new(Vec3::from_f64([0.0; 3]), 1.0).unwrap()),
        Shape::Sphere(Sphere::new(Vec3::from_f64([1e300, -1e300, 0.0]), 1e300).unwrap()),
        Shape::Sphere(Sphere::new(Vec3::from_f64([0.0; 3]), 5e-324).unwrap()),
        Shape::Plane(
            Plane::new(&Vec3::from_f64([0.0; 3]), &Vec3::from_f64([0.0, 1.0, 0.0])).unwrap(),
        ),
        Shape::Disc(
            Disc::new(
                Vec3::from_f64([1.0; 3]),
                &Vec3::from_f64([1.0, 1.0, 0.0]),
                2.0,
            )
            .unwrap(),
        ),
        Shape::Box(Aabb::new(Vec3::from_f64([-1.0; 3]), Vec3::from_f64([1.0; 3])).unwrap()),
        Shape::Box(Aabb::new(Vec3::from_f64([0.0; 3]), Vec3::from_f64([0.0; 3])).unwrap()),
        Shape::Box(Aabb::new(Vec3::from_f64([-1e308; 3]), Vec3::from_f64([1e308; 3])).unwrap()),
    ];
    if let Some(t) = tri([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]) {
        v.push(t);
    }
    if let Some(t) = tri([[1e300, 0.0, 0.0], [0.0, 1e300, 0.0], [0.0, 0.0, 1e300]]) {
        v.push(t);
    }
    if let Some(t) = tri([[5e-324, 0.0, 0.0], [0.0, 5e-324, 0.0], [0.0, 0.0, 1e-310]]) {
        v.push(t);
    }
    if let Some(qd) = ellipsoid([0.0; 3], 1.0, [1.0, 1.0, 1.0], [0.0; 3]) {
        v.push(Shape::from(qd));
    }
    v
}

/// Runs `f`; on a panic, fails naming `what` (the inputs).
fn no_panic<T>(what: impl Fn() -> String, f: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(e) => {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("panic on {}: {msg}", what())
        }
    }
}

/// Everything that takes a query, exercised once: every formulation, the oracle, every offset
/// strategy from any hit (`spawn` and `spawn_to`), and the scene (for shapes a scene can hold).
fn exercise<R: Real>(shape64: &Shape<f64>, ray64: &Ray<f64>) -> Vec<Option<bool>> {
    let shape: Shape<R> = shape64.cast();
    let ray: Ray<R> = ray64.cast();
    let what = || format!("{} {shape64:?}, ray {ray64:?}", R::NAME);
    let mut hits = Vec::new();
    for form in Formulation::ALL
        .into_iter()
        .filter(|x| x.kind() == shape.kind())
    {
        let hit = no_panic(what, || {
            shape.intersect(form, &ray, &R::zero(), &R::infinity())
        });
        if let Some(h) = &hit {
            for s in OffsetStrategy::ALL {
                no_panic(what, || {
                    let sp = s.spawn(h, 0, &ray.d);
                    let _ = shape.intersect(form, &sp.ray, &sp.t_min, &sp.t_max);
                    let sp = s.spawn_to(h, 0, &ray.o);
                    let _ = shape.intersect(form, &sp.ray, &sp.t_min, &sp.t_max);
                });
            }
        }
        hits.push(hit.map(|_| true));
    }
    no_panic(what, || exact_hit(&shape, &ray, &R::zero(), &R::infinity()));
    hits
}

/// No panic anywhere on hostile inputs (NaN, ±∞, zero and subnormal components, huge shapes),
/// nor on the extreme families; invalid rays never hit.
fn nothing_panics_on_hostile_input<R: Real>() {
    for shape in hostile_shapes() {
        for ray in hostile_rays() {
            let hits = exercise::<R>(&shape, &ray);
            let r: Ray<R> = ray.cast();
            if !r.is_valid() {
                assert!(
                    hits.iter().all(Option::is_none),
                    "{}: invalid ray {ray:?} hit {shape:?}",
                    R::NAME
                );
            }
        }
    }
    // The scene path: a mesh and a sphere scene, hostile rays through Scene::closest/occluded.
    let mut spec = raycheck::testkit::mesh::triangles_scene(vec![[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
    ]]);
    spec.shapes.push(raycheck::scene::ShapeSpec {
        type_name: "sphere",
        material: 0,
        geometry: raycheck::scene::Geometry::Sphere {
            center: [0.0, 0.0, -3.0],
            radius: 1.0,
        },
    });
    let scene = Scene::<R>::build(&spec, IntersectConfig::default());
    for ray in hostile_rays() {
        let r: Ray<R> = ray.cast();
        no_panic(
            || format!("{} scene, ray {ray:?}", R::NAME),
            || {
                let _ = scene.closest(&r, &R::zero(), &R::infinity(), None);
                let _ = scene.occluded(&r, &R::zero(), &R::infinity(), None);
            },
        );
    }
    for fam in families::<R>(st::scaled(60)) {
        for (s, r) in &fam.queries {
            let _ = exercise::<R>(s, r);
        }
    }
}

/// A verdict function: the oracle's [`verdict`], or a broken variant of it.
type VerdictFn<'a, R> = &'a dyn Fn(&Shape<R>, Formulation, &Ray<R>) -> Verdict;

/// Runs the hit/miss comparison over the families of `n` queries with `judge`: returns the rows
/// printed (family, formulation, queries, checked, disagree), the in-scope counts per family and
/// formulation (checked = margin > bound), and the first disagreements.
fn hit_miss_table<R: Real>(
    n: u64,
    judge: VerdictFn<'_, R>,
) -> (Vec<Vec<String>>, Vec<ScopeCount>, Vec<String>) {
    let mut rows = Vec::new();
    let mut scope = Vec::new();
    let mut failures = Vec::new();
    for fam in families::<R>(n) {
        for form in Formulation::ALL {
            let mut n = 0u64;
            let mut checked = 0u64;
            let mut wrong = 0u64;
            for (s64, r64) in &fam.queries {
                if s64.kind() != form.kind() {
                    continue;
                }
                n += 1;
                let shape: Shape<R> = s64.cast();
                let ray: Ray<R> = r64.cast();
                let Verdict::Decided { hit, margin, bound } = judge(&shape, form, &ray) else {
                    continue;
                };
                checked += 1;
                let got = shape
                    .intersect(form, &ray, &R::zero(), &R::infinity())
                    .is_some();
                if got != hit {
                    wrong += 1;
                    if failures.len() < 8 {
                        failures.push(format!(
                            "{} {form} [{}]: says {got}, oracle {hit} (margin {margin:.3e} > bound {bound:.3e}): {s64:?}, ray {r64:?}",
                            R::NAME,
                            fam.name
                        ));
                    }
                }
            }
            if n > 0 {
                rows.push(vec![
                    fam.name.to_string(),
                    form.name().to_string(),
                    n.to_string(),
                    format!("{checked} ({})", percent(checked, n)),
                    wrong.to_string(),
                ]);
                scope.push(ScopeCount {
                    family: fam.name.into(),
                    column: form.name().into(),
                    total: n,
                    in_scope: checked,
                });
            }
        }
    }
    (rows, scope, failures)
}

/// Per family and formulation: queries, checked (margin > bound), disagreements; and enough
/// queries checked in every family and formulation ([`HIT_MISS_MINIMA`]).
fn hit_miss_agrees_where_the_margin_exceeds_the_bound<R: Real>() {
    let (rows, scope, failures) = hit_miss_table::<R>(st::scaled(1200), &verdict::<R>);
    println!(
        "hit/miss against the oracle where margin > bound, {}\n{}",
        R::NAME,
        markdown(
            &["family", "formulation", "queries", "checked", "disagree"],
            &rows
        )
    );
    assert!(
        failures.is_empty(),
        "disagreements with a clear margin:\n{}",
        failures.join("\n")
    );
    assert_scope("extremes hit/miss", R::NAME, &scope, HIT_MISS_MINIMA);
}

/// Minimum fraction of queries checked (margin > bound) per family and formulation, per
/// precision [f32, f64, mp53, mp256]: half the measured fraction, rounded down to 3 decimals
/// (measured with `cargo test --release --test extremes -- --nocapture`, beside each row). A
/// margin or bound that voids every query (a scope filter that drops everything) fails them
/// (`hit_miss_minima_catch_a_verdict_that_decides_nothing`). Rows measured at 0 keep a minimum
/// of 0 — nothing there is decidable in that precision, so no minimum can be set: the tiny
/// triangles and slivers in f32 (edge 10⁻⁶: `κ·γ` exceeds every margin), the triangles near
/// MAX/MIN_POSITIVE in f32, f64 and mp53, and the spheres there in f32 and f64 (the bounds'
/// range assumptions fail by construction).
const HIT_MISS_MINIMA: &[ScopeMin] = &[
    // measured f32 0.534, f64 1.000, mp53 1.000, mp256 1.000
    (
        "grazing 1e-1..1e-7 rad",
        "plane/hesse",
        [0.267, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.534, f64 1.000, mp53 1.000, mp256 1.000
    (
        "grazing 1e-1..1e-7 rad",
        "plane/point-normal",
        [0.267, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.285, f64 1.000, mp53 1.000, mp256 1.000
    (
        "grazing 1e-1..1e-7 rad",
        "disc/hesse",
        [0.142, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.285, f64 1.000, mp53 1.000, mp256 1.000
    (
        "grazing 1e-1..1e-7 rad",
        "disc/point-normal",
        [0.142, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.012, f64 0.658, mp53 0.658, mp256 1.000
    (
        "grazing 1e-1..1e-7 rad",
        "triangle/plane-based",
        [0.005, 0.329, 0.329, 0.5],
    ),
    // measured f32 0.335, f64 1.000, mp53 1.000, mp256 1.000
    (
        "grazing 1e-1..1e-7 rad",
        "triangle/edge-based",
        [0.167, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.335, f64 1.000, mp53 1.000, mp256 1.000
    (
        "grazing 1e-1..1e-7 rad",
        "triangle/moller-trumbore",
        [0.167, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.318, f64 1.000, mp53 1.000, mp256 1.000
    (
        "grazing 1e-1..1e-7 rad",
        "triangle/watertight",
        [0.159, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.407, f64 0.902, mp53 0.902, mp256 1.000
    (
        "near-tangent sphere",
        "sphere/algebraic",
        [0.203, 0.45, 0.45, 0.5],
    ),
    // measured f32 0.407, f64 0.902, mp53 0.902, mp256 1.000
    (
        "near-tangent sphere",
        "sphere/geometric",
        [0.203, 0.45, 0.45, 0.5],
    ),
    // measured f32 0.407, f64 0.902, mp53 0.902, mp256 1.000
    (
        "near-tangent sphere",
        "sphere/haines",
        [0.203, 0.45, 0.45, 0.5],
    ),
    // measured f32 0.186, f64 0.942, mp53 0.942, mp256 1.000
    (
        "ground sphere r=1e6",
        "sphere/algebraic",
        [0.092, 0.47, 0.47, 0.5],
    ),
    // measured f32 0.186, f64 0.942, mp53 0.942, mp256 1.000
    (
        "ground sphere r=1e6",
        "sphere/geometric",
        [0.092, 0.47, 0.47, 0.5],
    ),
    // measured f32 0.186, f64 0.942, mp53 0.942, mp256 1.000
    (
        "ground sphere r=1e6",
        "sphere/haines",
        [0.092, 0.47, 0.47, 0.5],
    ),
    // measured f32 0.000, f64 0.000, mp53 0.000, mp256 1.000
    (
        "tiny triangles and slivers",
        "triangle/plane-based",
        [0.0, 0.0, 0.0, 0.5],
    ),
    // measured f32 0.000, f64 0.667, mp53 0.667, mp256 1.000
    (
        "tiny triangles and slivers",
        "triangle/edge-based",
        [0.0, 0.333, 0.333, 0.5],
    ),
    // measured f32 0.000, f64 0.667, mp53 0.667, mp256 1.000
    (
        "tiny triangles and slivers",
        "triangle/moller-trumbore",
        [0.0, 0.333, 0.333, 0.5],
    ),
    // measured f32 0.000, f64 0.638, mp53 0.638, mp256 1.000
    (
        "tiny triangles and slivers",
        "triangle/watertight",
        [0.0, 0.319, 0.319, 0.5],
    ),
    // measured f32 0.000, f64 0.000, mp53 1.000, mp256 1.000
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "sphere/algebraic",
        [0.0, 0.0, 0.5, 0.5],
    ),
    // measured f32 0.000, f64 0.000, mp53 1.000, mp256 1.000
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "sphere/geometric",
        [0.0, 0.0, 0.5, 0.5],
    ),
    // measured f32 0.000, f64 0.000, mp53 1.000, mp256 1.000
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "sphere/haines",
        [0.0, 0.0, 0.5, 0.5],
    ),
    // measured f32 0.000, f64 0.000, mp53 0.000, mp256 1.000
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "triangle/plane-based",
        [0.0, 0.0, 0.0, 0.5],
    ),
    // measured f32 0.000, f64 0.000, mp53 0.000, mp256 1.000
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "triangle/edge-based",
        [0.0, 0.0, 0.0, 0.5],
    ),
    // measured f32 0.000, f64 0.000, mp53 0.000, mp256 1.000
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "triangle/moller-trumbore",
        [0.0, 0.0, 0.0, 0.5],
    ),
    // measured f32 0.000, f64 0.000, mp53 0.000, mp256 1.000
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "triangle/watertight",
        [0.0, 0.0, 0.0, 0.5],
    ),
    // measured f32 0.200, f64 0.200, mp53 0.977, mp256 0.977
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "box/slabs",
        [0.1, 0.1, 0.488, 0.488],
    ),
    // measured f32 0.200, f64 0.200, mp53 0.977, mp256 0.977
    (
        "near MAX, MIN_POSITIVE, subnormal",
        "box/robust-slabs",
        [0.1, 0.1, 0.488, 0.488],
    ),
    // measured f32 0.991, f64 0.992, mp53 0.992, mp256 0.992
    (
        "zero direction components",
        "sphere/algebraic",
        [0.495, 0.495, 0.495, 0.495],
    ),
    // measured f32 0.991, f64 0.992, mp53 0.992, mp256 0.992
    (
        "zero direction components",
        "sphere/geometric",
        [0.495, 0.495, 0.495, 0.495],
    ),
    // measured f32 0.991, f64 0.992, mp53 0.992, mp256 0.992
    (
        "zero direction components",
        "sphere/haines",
        [0.495, 0.495, 0.495, 0.495],
    ),
    // measured f32 0.500, f64 0.500, mp53 0.500, mp256 0.500
    (
        "zero direction components",
        "plane/hesse",
        [0.25, 0.25, 0.25, 0.25],
    ),
    // measured f32 0.500, f64 0.500, mp53 0.500, mp256 0.500
    (
        "zero direction components",
        "plane/point-normal",
        [0.25, 0.25, 0.25, 0.25],
    ),
    // measured f32 0.333, f64 0.333, mp53 0.333, mp256 0.333
    (
        "zero direction components",
        "disc/hesse",
        [0.166, 0.166, 0.166, 0.166],
    ),
    // measured f32 0.333, f64 0.333, mp53 0.333, mp256 0.333
    (
        "zero direction components",
        "disc/point-normal",
        [0.166, 0.166, 0.166, 0.166],
    ),
    // measured f32 0.790, f64 0.808, mp53 0.808, mp256 0.808
    (
        "zero direction components",
        "triangle/plane-based",
        [0.395, 0.404, 0.404, 0.404],
    ),
    // measured f32 0.808, f64 0.808, mp53 0.808, mp256 0.808
    (
        "zero direction components",
        "triangle/edge-based",
        [0.404, 0.404, 0.404, 0.404],
    ),
    // measured f32 0.808, f64 0.808, mp53 0.808, mp256 0.808
    (
        "zero direction components",
        "triangle/moller-trumbore",
        [0.404, 0.404, 0.404, 0.404],
    ),
    // measured f32 0.808, f64 0.808, mp53 0.808, mp256 0.808
    (
        "zero direction components",
        "triangle/watertight",
        [0.404, 0.404, 0.404, 0.404],
    ),
    // measured f32 0.996, f64 0.998, mp53 0.998, mp256 0.998
    (
        "zero direction components",
        "quadric/clipped",
        [0.497, 0.499, 0.499, 0.499],
    ),
    // measured f32 0.996, f64 0.998, mp53 0.998, mp256 0.998
    (
        "zero direction components",
        "quadric/object",
        [0.497, 0.499, 0.499, 0.499],
    ),
    // measured f32 0.999, f64 0.999, mp53 0.999, mp256 0.999
    (
        "zero direction components",
        "box/slabs",
        [0.499, 0.499, 0.499, 0.499],
    ),
    // measured f32 0.999, f64 0.999, mp53 0.999, mp256 0.999
    (
        "zero direction components",
        "box/robust-slabs",
        [0.499, 0.499, 0.499, 0.499],
    ),
];

/// The broken variant (issue 11, 3c): a verdict that finds every margin too small. The suite would
/// then compare nothing and pass; the minima report every row that has a positive minimum.
fn hit_miss_minima_catch_a_verdict_that_decides_nothing<R: Real>() {
    let nothing = |_: &Shape<R>, _: Formulation, _: &Ray<R>| Verdict::Undecided;
    let (_, scope, failures) = hit_miss_table::<R>(st::scaled(60), &nothing);
    assert!(failures.is_empty());
    let guarded = HIT_MISS_MINIMA
        .iter()
        .filter(|m| support::minimum(m, R::NAME) > 0.0)
        .count();
    let short = support::scope_shortfalls(R::NAME, &scope, HIT_MISS_MINIMA);
    assert_eq!(short.len(), guarded, "{short:#?}");
    assert!(guarded > 0);
}

per_precision!(
    nothing_panics_on_hostile_input,
    hit_miss_agrees_where_the_margin_exceeds_the_bound,
    hit_miss_minima_catch_a_verdict_that_decides_nothing,
);

/// The margins are not vacuous: on well-conditioned unit-scale queries most are checked.
#[test]
fn margins_check_most_ordinary_queries() {
    let mut checked = 0;
    let mut total = 0;
    for kind in [
        ShapeKind::Triangle,
        ShapeKind::Sphere,
        ShapeKind::Plane,
        ShapeKind::Disc,
        ShapeKind::Box,
    ] {
        for i in 0..300 {
            let (s, r) = support::query(kind, 1.0, 41, i);
            for form in Formulation::ALL.into_iter().filter(|x| x.kind() == kind) {
                total += 1;
                if let Verdict::Decided { .. } = verdict::<f32>(&s.cast(), form, &r.cast()) {
                    checked += 1;
                }
            }
        }
    }
    assert!(
        checked * 10 > total * 8,
        "only {checked} of {total} checked in f32"
    );
    let _ = SphereMethod::Haines;
}
