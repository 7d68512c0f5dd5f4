//! The watertight triangle against the exact answer: [`watertight_claim`] (the oracle with a
//! margin the algorithm's rounding cannot cross, and `exact-sheared-agrees-with-oracle`), the
//! exact edge decision of its own sheared coordinates near edges ([`watertight_exact_edges`],
//! `watertight-exact-edges`) and two triangles sharing an edge (`watertight-no-leak`).

use std::cmp::Ordering;

use rug::Rational;

use super::bounds::{est_window, max_abs, min_normal, overflow_limit, pow2};
use crate::geometry::Ray;
use crate::oracle::rational::{sub as qsub, Q3};
use crate::oracle::{exact_hit, Feature};
use crate::real::Real;
use crate::shapes::{Shape, Triangle, TriangleMethod};

/// What the exact answer says with a margin large enough that the watertight algorithm, in `R`,
/// must agree: `Some(true)` must hit, `Some(false)` must miss, `None` no claim.
///
/// The exact quantities are the algorithm's own, in rationals: with `a = v − o` permuted so that
/// `z` is the dominant axis of `d`, the sheared coordinates `x = a_x − (d_x/d_z)·a_z`,
/// `y = a_y − (d_y/d_z)·a_z`, `z = a_z/d_z`, the 2D edge functions `eₖ`, their sum `det`, the
/// barycentrics `bₖ = eₖ/det` and `t = Σ eₖ·zₖ / det` (and `bₖ`, `t` must equal the oracle's
/// `exact_hit` answer: `exact-sheared-agrees-with-oracle`).
///
/// **The margin.** Rounding `v − o`, the shear and the products perturbs each edge function by at
/// most about `48·u·A²`, with `u = 2^−BITS` and `A` the largest `|vᵢ − o|` component (Woop et al.
/// §4; pbrt-v4's δe). Its sign, and so the inside/outside decision, is therefore right whenever
/// `|bₖ|·|det| > 48·u·A²`. We claim only with twenty times that and at least `10⁻³`:
/// `m = max(10⁻³, 1024·u·A²/|det|)`. The exact hit is *clearly inside* when every `bₖ ≥ m`, and
/// *clearly outside* when some `bₖ ≤ −m` (then another is `≥ (1 + m)/2`, so the computed signs
/// must differ). For `t` the error is about `(18 + 300·A²/|det|)·u·Z`, `Z = max |zₖ|` (pbrt-v4's
/// δt), and the algorithm deliberately rejects hits whose `t` is not provably above its own bound,
/// so a hit is claimed only when `t` clears `max(t_min, 0)` and `t_max` by
/// `M = 10⁻³·|t| + 4096·u·Z·(1 + (A² + A·Z)/|det|)`; the `A·Z` term is there because that bound
/// (δx = γ(5)·(max|x| + max|z|)) adds lengths to ray parameters, so it grows as `|d|` shrinks (see
/// `tests/fuzz_regressions.rs`). Clearly inside with `t` clearly outside the range by `M` is a
/// claimed miss.
///
/// No claim either when a magnitude leaves `R`'s exponent range (overflow or underflow in the
/// algorithm's intermediates): `A` and `|d|` must be in [`normal_window`], `A²·Z` and
/// `|det|·(|t_min| + |t_max|)` below `max/2^12` (finite bounds only).
#[must_use]
pub fn watertight_claim<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<bool> {
    let parts = watertight_parts(tri, ray, t_min, t_max)?;
    let (bf, m) = (&parts.b, parts.m);
    if bf.iter().any(|x| *x <= -m) && m < 0.25 {
        return Some(false);
    }
    if !bf.iter().all(|x| *x >= m) {
        return None;
    }
    parts.t_clear
}

/// The exact quantities behind [`watertight_claim`], where its magnitude conditions hold.
pub(crate) struct WatertightParts {
    /// The exact barycentrics `bₖ = eₖ/det`, in `f64`.
    b: Vec<f64>,
    /// The barycentric margin `m`.
    m: f64,
    /// `Some(true)` when the exact `t` is inside `(max(t_min, 0), t_max)` by the margin `M`,
    /// `Some(false)` when outside the range by `M` (or a bound is NaN), `None` in between.
    t_clear: Option<bool>,
}

/// [`watertight_claim`]'s exact derivation (and its `exact-sheared-agrees-with-oracle` check);
/// `None` where a magnitude condition fails.
pub(crate) fn watertight_parts<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<WatertightParts> {
    if !ray.is_valid() {
        return None;
    }
    let o = ray.o.to_rational()?;
    let d = ray.d.to_rational()?;
    let v: Vec<Q3> = tri
        .v
        .iter()
        .map(|p| p.to_rational())
        .collect::<Option<_>>()?;
    // The dominant axis, as the algorithm picks it (exact comparisons of |d_i|).
    let kz = ray.d.max_abs_axis();
    let (kx, ky) = ((kz + 1) % 3, (kz + 2) % 3);
    let sx = Rational::from(&d[kx] / &d[kz]);
    let sy = Rational::from(&d[ky] / &d[kz]);
    let sheared: Vec<(Rational, Rational, Rational)> = v
        .iter()
        .map(|p| {
            let a = qsub(p, &o);
            let x = &a[kx] - Rational::from(&sx * &a[kz]);
            let y = &a[ky] - Rational::from(&sy * &a[kz]);
            let z = Rational::from(&a[kz] / &d[kz]);
            (x, y, z)
        })
        .collect();
    let e = |i: usize, j: usize| {
        // Edge function of the edge (i, j): twice the signed area of (0, vᵢ, vⱼ) in 2D.
        let (xi, yi, _) = &sheared[i];
        let (xj, yj, _) = &sheared[j];
        Rational::from(xi * yj) - Rational::from(yi * xj)
    };
    let es = [e(1, 2), e(2, 0), e(0, 1)];
    let det = Rational::from(&es[0] + &es[1]) + &es[2];
    if det == 0 {
        return None;
    }
    let b: [Rational; 3] = std::array::from_fn(|k| Rational::from(&es[k] / &det));
    let mut tt = Rational::new();
    for (k, (_, _, z)) in sheared.iter().enumerate() {
        tt += Rational::from(&es[k] * z);
    }
    let t = Rational::from(&tt / &det);

    // exact-sheared-agrees-with-oracle: an independent exact derivation must agree with the
    // oracle's rational Möller–Trumbore whenever the oracle reports a hit, and the oracle must
    // report one when this derivation says the hit is inside and in range.
    let shape = Shape::Triangle(tri.clone());
    let oracle = exact_hit(&shape, ray, t_min, t_max);
    let qmin = t_min.to_rational();
    let qmax = t_max.to_rational();
    let above_min = qmin
        .as_ref()
        .map_or(!t_min.is_nan() && t_min.is_sign_negative(), |m| t > *m);
    let below_max = qmax
        .as_ref()
        .map_or(!t_max.is_nan() && !t_max.is_sign_negative(), |m| t < *m);
    let inside_exact = b.iter().all(|x| *x >= 0) && above_min && below_max;
    // (The oracle once stood 2^2000 in for an infinite t_max and missed hits beyond it; see
    // `oracle_infinite_t_max_admits_huge_t` in tests/fuzz_regressions.rs.)
    match &oracle {
        Some(h) => {
            let ob = h.bary.as_ref().expect("triangle hits carry barycentrics");
            let ot = h.t.cmp_rational(&t);
            assert!(
                *ob == b && ot == Ordering::Equal,
                "check `exact-sheared-agrees-with-oracle` failed: oracle {h:?}, sheared b = {b:?}, t = {t}\n  triangle: {tri:?}\n  ray: {ray:?}"
            );
            let zeros = b.iter().filter(|x| **x == 0).count();
            let feature_ok = match h.feature {
                Feature::Interior => zeros == 0,
                Feature::Edge(_) => zeros == 1,
                Feature::Vertex(_) => zeros == 2,
                Feature::Boundary => false,
            };
            assert!(feature_ok, "check `exact-sheared-agrees-with-oracle` failed: feature {:?} for b = {b:?}", h.feature);
        }
        None => assert!(
            !inside_exact,
            "check `exact-sheared-agrees-with-oracle` failed: oracle misses, sheared b = {b:?}, t = {t} in range\n  triangle: {tri:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})"
        ),
    }

    // Magnitudes, in f64 (a generous threshold needs no exactness).
    let u = pow2(-(R::MANTISSA_BITS as i32));
    let a_mag = v
        .iter()
        .map(|p| {
            qsub(p, &o)
                .iter()
                .map(|c| c.to_f64().abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let z_mag = sheared
        .iter()
        .map(|(_, _, z)| z.to_f64().abs())
        .fold(0.0, f64::max);
    let det_f = det.to_f64().abs();
    let d_mag = max_abs(ray.d.to_f64());
    let limit = overflow_limit::<R>();
    let (lo, hi) = est_window::<R>();
    // The magnitudes are f64 estimates: for `Mp`, whose exponent range dwarfs f64's, they can
    // overflow to ∞ (then κ below would read 0 and claim a margin that is not there), so an
    // estimate that is not finite makes no claim.
    let finite = [a_mag, z_mag, det_f, a_mag * a_mag * z_mag]
        .iter()
        .all(|x| x.is_finite());
    // The sheared depths and `t` must stay in the window too: a depth below it makes `T = Σ eᵢ·zᵢ`
    // underflow in `R` (a triangle 10⁻⁵⁵ in front of the origin has `t` = 0 in f32, a miss that no
    // margin can be claimed against).
    let tf_abs = t.to_f64().abs();
    let depth_ok = (z_mag == 0.0 || z_mag >= lo) && (tf_abs == 0.0 || tf_abs >= lo);
    let range_ok = finite
        && depth_ok
        && a_mag >= lo
        && a_mag <= hi
        && d_mag >= lo
        && d_mag <= hi
        && det_f > 0.0
        // Nor may the products underflow: `T = Σ eᵢ·zᵢ` (≈ det·t) and the edge functions lose
        // up to η each there, which the margin covers only while η ≪ u·|det|·Z (an f64 triangle
        // at 10⁻¹²⁵ has T ≈ 10⁻³⁷⁵, i.e. 0: `watertight_claim_skips_underflowing_products`).
        && det_f >= 1024.0 * min_normal::<R>()
        && u * det_f * z_mag >= 1024.0 * min_normal::<R>()
        && a_mag * a_mag * z_mag <= limit / 4096.0
        && [t_min, t_max]
            .iter()
            .all(|x| !x.to_f64().is_finite() || det_f * x.to_f64().abs() <= limit / 4096.0);
    if !range_ok {
        return None;
    }
    let kappa = a_mag * a_mag / det_f;
    let m = (1024.0 * u * kappa).max(1e-3);
    let bf: Vec<f64> = b.iter().map(Rational::to_f64).collect();
    let tf = t.to_f64();
    let margin =
        1e-3 * tf.abs() + 4096.0 * u * z_mag * (1.0 + (a_mag * a_mag + a_mag * z_mag) / det_f);
    let lo_t = t_min.to_f64().max(0.0);
    let hi_t = t_max.to_f64();
    let t_clear = if t_min.is_nan() || t_max.is_nan() {
        // Nothing is inside a range with a NaN end.
        Some(false)
    } else if tf - lo_t > margin && hi_t - tf > margin {
        Some(true)
    } else if tf < t_min.to_f64() - margin || tf > hi_t + margin {
        Some(false)
    } else {
        None
    };
    Some(WatertightParts { b: bf, m, t_clear })
}

/// `watertight-agrees-with-oracle`: wherever [`watertight_claim`] claims an answer, the watertight
/// formulation gives it (a watertight intersector must not leak or invent hits away from edges).
pub fn check_watertight<R: Real>(tri: &Triangle<R>, ray: &Ray<R>, t_min: &R, t_max: &R, hit: bool) {
    if let Some(claim) = watertight_claim(tri, ray, t_min, t_max) {
        assert!(
            claim == hit,
            "check `watertight-agrees-with-oracle` failed in {}: exact answer with margin says {}, watertight says {}\n  triangle: {tri:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})",
            R::NAME,
            if claim { "hit" } else { "miss" },
            if hit { "hit" } else { "miss" },
        );
    }
}

/// The watertight test's edge decision, exactly: the sheared vertex coordinates are computed in
/// `R` exactly as the formulation computes them (translate, permute so that `z` is the dominant
/// axis of `d`, swapping `x` and `y` when `d_z < 0`, shear), and the three 2D edge functions of
/// those coordinates are then evaluated in rationals. Returns whether they share a sign (zero
/// counting as either, as the formulation counts it) and their magnitudes, or `None` when the
/// formulation's own values cannot follow the exact ones: a coordinate or an edge function
/// that is not finite in `R`, all three exactly 0, or a non-zero one below `R`'s smallest normal
/// (its wide fallback may round it to 0).
///
/// Why the formulation's decision is then exactly this one: `fl(fl(a·b) − fl(c·d))` is never of
/// the opposite sign to `a·b − c·d` (rounding is monotone), and when it is 0 all three are
/// recomputed in `R::Wide`, where the products are exact and the difference rounds once. The
/// float edge functions of this replica are compared with `Triangle::watertight_bounds` (which
/// reports the formulation's own) so that it cannot silently drift from the formulation.
#[must_use]
pub fn watertight_exact_edges<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
) -> Option<(bool, [f64; 3])> {
    if !ray.is_valid() {
        return None;
    }
    // The sheared coordinates, replicated from `src/shapes/triangle.rs` (the watertight setup:
    // permute, shear, translate) on purpose rather than called: the judge must not share code
    // with what it judges, or a mistake there would pass unseen. The replica's float edge
    // functions are asserted bit-equal to the formulation's own (`watertight_bounds`, below), so
    // it cannot silently drift from it either.
    let kz = ray.d.max_abs_axis();
    let mut kx = (kz + 1) % 3;
    let mut ky = (kx + 1) % 3;
    if ray.d[kz] < R::zero() {
        std::mem::swap(&mut kx, &mut ky);
    }
    let d = ray.d.permute(kx, ky, kz);
    let sz = R::one() / &d.z;
    let sx = d.x.clone() * &sz;
    let sy = d.y.clone() * &sz;
    let xy: Vec<(R, R)> = tri
        .v
        .iter()
        .map(|v| {
            let p = (v - &ray.o).permute(kx, ky, kz);
            (
                p.x.clone() - sx.clone() * &p.z,
                p.y.clone() - sy.clone() * &p.z,
            )
        })
        .collect();
    let [(ax, ay), (bx, by), (cx, cy)] = [xy[0].clone(), xy[1].clone(), xy[2].clone()];
    // The float edge functions, as the formulation computes them (with its wide fallback).
    let mut e = [
        cx.clone() * &by - cy.clone() * &bx,
        ax.clone() * &cy - ay.clone() * &cx,
        bx.clone() * &ay - by.clone() * &ax,
    ];
    if e.iter().any(Real::is_zero) {
        let ew = |x1: &R, y1: &R, x2: &R, y2: &R| {
            R::from_wide(&(x1.to_wide() * &y1.to_wide() - x2.to_wide() * &y2.to_wide()))
        };
        e = [
            ew(&cx, &by, &cy, &bx),
            ew(&ax, &cy, &ay, &cx),
            ew(&bx, &ay, &by, &ax),
        ];
    }
    if !e.iter().all(Real::is_finite) {
        return None;
    }
    if let Some(b) = tri.watertight_bounds(ray) {
        assert!(
            b.edge == e,
            "the exact-edge replica of the watertight shear is out of date: it computes {e:?}, the formulation {:?}",
            b.edge
        );
    }
    let q: Vec<(Rational, Rational)> = xy
        .iter()
        .map(|(x, y)| Some((x.to_rational()?, y.to_rational()?)))
        .collect::<Option<_>>()?;
    let ef = |i: usize, j: usize| {
        // xⱼ·yᵢ − yⱼ·xᵢ, the products in the formulation's order.
        Rational::from(&q[j].0 * &q[i].1) - Rational::from(&q[j].1 * &q[i].0)
    };
    // u = cx·by − cy·bx, v = ax·cy − ay·cx, w = bx·ay − by·ax.
    let exact = [ef(1, 2), ef(2, 0), ef(0, 1)];
    if exact.iter().all(|x| *x == 0) {
        return None;
    }
    let tiny = min_normal::<R>();
    if exact.iter().any(|x| *x != 0 && x.to_f64().abs() < tiny) {
        return None;
    }
    let neg = exact.iter().any(|x| *x < 0);
    let pos = exact.iter().any(|x| *x > 0);
    Some((!(neg && pos), exact.map(|x| x.to_f64().abs())))
}

/// What the watertight formulation must answer by its exact edge decision
/// ([`watertight_exact_edges`]): a miss when the edge functions of its own sheared coordinates
/// disagree in sign (at any distance from an edge), a hit when they agree and the exact `t` is
/// clear of the range by [`watertight_claim`]'s margin (with its magnitude conditions).
#[must_use]
pub fn watertight_edge_claim<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<bool> {
    let (inside, _) = watertight_exact_edges(tri, ray)?;
    if !inside {
        return Some(false);
    }
    watertight_parts(tri, ray, t_min, t_max)?.t_clear
}

/// `watertight-exact-edges`: the watertight formulation's hit/miss `hit` against
/// [`watertight_edge_claim`].
///
/// # Errors
/// The failure message.
pub fn judge_watertight_edges<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: bool,
) -> Result<(), String> {
    match watertight_edge_claim(tri, ray, t_min, t_max) {
        Some(claim) if claim != hit => Err(format!(
            "check `watertight-exact-edges` failed in {}: the exact edge functions of the sheared coordinates say {}, watertight says {}",
            R::NAME,
            if claim { "hit" } else { "miss" },
            if hit { "hit" } else { "miss" },
        )),
        _ => Ok(()),
    }
}

/// The neighbour of `tri` across the edge opposite vertex `k`: the shared edge's vertices in the
/// opposite order and the opposite vertex reflected through the edge's midpoint (rounded in
/// `R`), so that the two triangles wind alike and tile a parallelogram. `None` when the
/// reflected vertex is not finite or the neighbour is degenerate in `R`.
#[must_use]
pub fn neighbour<R: Real>(tri: &Triangle<R>, k: usize) -> Option<Triangle<R>> {
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let w = &(&tri.v[i] + &tri.v[j]) - &tri.v[k];
    Triangle::new(tri.v[j].clone(), tri.v[i].clone(), w).ok()
}

/// `watertight-no-leak`: for two triangles `a` and `b` sharing an edge, a ray that the exact
/// edge decision puts inside one of them, with its `t` clear of the range, hits at least one of
/// them (`hit_a`, `hit_b` are the watertight formulation's answers); and each answer agrees
/// with its own exact edge decision ([`judge_watertight_edges`]).
///
/// # Errors
/// The failure message.
pub fn judge_watertight_pair<R: Real>(
    a: &Triangle<R>,
    b: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit_a: bool,
    hit_b: bool,
) -> Result<(), String> {
    let must_a = watertight_edge_claim(a, ray, t_min, t_max) == Some(true);
    let must_b = watertight_edge_claim(b, ray, t_min, t_max) == Some(true);
    if (must_a || must_b) && !hit_a && !hit_b {
        return Err(format!(
            "check `watertight-no-leak` failed in {}: the exact edge decision puts the ray inside {} but neither triangle is hit\n  a: {a:?}\n  b: {b:?}",
            R::NAME,
            if must_a { "a" } else { "b" }
        ));
    }
    judge_watertight_edges(a, ray, t_min, t_max, hit_a)?;
    judge_watertight_edges(b, ray, t_min, t_max, hit_b)
}

/// `watertight-exact-edges` and `watertight-no-leak` ([`judge_watertight_pair`]) for the triangle
/// and its [`neighbour`] across the edge the ray passes nearest (the smallest exact edge function),
/// `hit` being the watertight formulation's answer for `tri`.
pub fn check_watertight_pair<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: bool,
) {
    let Some((_, mags)) = watertight_exact_edges(tri, ray) else {
        return;
    };
    let k = (0..3)
        .min_by(|&a, &b| mags[a].total_cmp(&mags[b]))
        .expect("three edges");
    let result = match neighbour(tri, k) {
        Some(nb) => {
            let hit_b = nb
                .intersect(TriangleMethod::Watertight, ray, t_min, t_max)
                .is_some();
            judge_watertight_pair(tri, &nb, ray, t_min, t_max, hit, hit_b)
        }
        None => judge_watertight_edges(tri, ray, t_min, t_max, hit),
    };
    if let Err(msg) = result {
        panic!("{msg}\n  triangle: {tri:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})");
    }
}
