//! The sanity checks every reported hit must pass whatever the exact answer ([`check_hit`]:
//! invalid rays miss, `t` strictly in range, finite point, unit normal, sane `p_error` and
//! barycentrics), each exempt only where `R`'s exponent range is the limit; and the
//! cross-formulation check `robust-slabs-superset`.

use rug::Rational;

use super::bounds::{in_window, max_abs, overflow_limit, pow2, scale, sub};
use crate::geometry::{Ray, Vec3};
use crate::oracle::rational::{cross as qcross, dot as qdot, sub as qsub, Q3};
use crate::real::Real;
use crate::shapes::{Aabb, BoxMethod, Formulation, Hit, Quadric, Shape, Triangle, TriangleMethod};

/// Prints everything needed to reproduce a failure of check `check`, then panics (libFuzzer
/// records the input).
#[allow(clippy::too_many_arguments)]
pub(crate) fn report<R: Real>(
    check: &str,
    shape: &Shape<R>,
    f: Formulation,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: Option<&Hit<R>>,
    msg: &str,
) -> ! {
    panic!(
        "check `{check}` failed for {f} in {}: {msg}\n  shape: {shape:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})\n  hit: {hit:?}",
        R::NAME
    )
}

/// True when none of the products the triangle formulations form can over- or underflow in `R`:
/// with `A = max|vᵢ − o|`, `E = max|vᵢ − vⱼ|`, `D = max|d|` (componentwise), each of `A`, `E`,
/// `D` lies in [`normal_window`] and the cubic terms (`(o − v)·(d × e)`, `d·((vᵢ − o) × (vⱼ −
/// o))`, `e·(e × d)`) stay below `max/16`; and the Möller–Trumbore determinant `e₁·(d × e₂)`,
/// exactly, is at least `16/max` (its reciprocal is finite). Outside, a non-finite point or
/// barycentric is the type's limit.
pub(crate) fn triangle_products_ok<R: Real>(tri: &Triangle<R>, ray: &Ray<R>) -> bool {
    let limit = overflow_limit::<R>();
    let o = ray.o.to_f64();
    let v: Vec<[f64; 3]> = tri.v.iter().map(Vec3::to_f64).collect();
    let a = v.iter().map(|p| max_abs(sub(*p, o))).fold(0.0, f64::max);
    let e = [(0, 1), (1, 2), (2, 0)]
        .iter()
        .map(|&(i, j)| max_abs(sub(v[i], v[j])))
        .fold(0.0, f64::max);
    let d = max_abs(ray.d.to_f64());
    let cubic = (a * a * d).max(a * d * e).max(e * e * d);
    let (Some(q), Some(dq)) = (
        tri.v
            .iter()
            .map(Vec3::to_rational)
            .collect::<Option<Vec<Q3>>>(),
        ray.d.to_rational(),
    ) else {
        return false;
    };
    let e1 = qsub(&q[1], &q[0]);
    let e2 = qsub(&q[2], &q[0]);
    let det = qdot(&e1, &qcross(&dq, &e2)).to_f64().abs();
    in_window::<R>(a)
        && in_window::<R>(e)
        && in_window::<R>(d)
        && cubic <= limit / 16.0
        && det >= 16.0 / limit
}

/// The checks every reported hit must pass, each named in its failure message:
/// - `invalid-ray-misses`: a ray with a NaN/∞ component or a zero direction never hits (the
///   documented contract of every intersector, so callers need not pre-filter);
/// - `t-in-open-range`: `t_min < t < t_max` strictly (the same comparison the BVH and the offset
///   strategies rely on; NaN fails it);
/// - `point-finite`: the hit point is finite, unless its exact value `o + t·d`, the product
///   `t·d`, or (triangles) `Σ|vᵢ|` reaches `R`'s overflow range, or (spheres) `o + t·d − c` is
///   outside [`normal_window`] (Haines's re-projection divides by `|p − c|`, which is then 0 or
///   overflows): those are the type's limits, not bugs;
/// - `normal-unit`: the normal is finite with `| |n|² − 1 | ≤ 2^(7−BITS)`, unless the vector it
///   normalises (the face normal, `p − c`, `∇Q(p)`, a plane's or disc's given normal) has its
///   largest component outside [`normal_window`], where squaring it over- or underflows in `R`;
/// - `box-normal-axis`: a box normal is exactly `±eᵢ`;
/// - `p-error-sane`: for a finite point, `p_error` has no NaN and no negative component (`+∞` is
///   a valid bound); for quadrics only where `∇Q(p)` is in range (as for `normal-unit`);
/// - `bary-sane` (triangles): the barycentrics are finite, each `≥ −2^(4−BITS)`, and sum to 1
///   within `2^(5−BITS)`, unless the triangle's products leave `R`'s range (or, for the
///   watertight formulation, its own `det` has no finite reciprocal, as for `point-finite`).
pub fn check_hit<R: Real>(
    shape: &Shape<R>,
    f: Formulation,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: Option<&Hit<R>>,
    given_normal_ok: bool,
) {
    let Some(h) = hit else { return };
    // Every failure names its check and prints what reproduces it.
    let fail = |check: &str, msg: &str| report(check, shape, f, ray, t_min, t_max, Some(h), msg);
    if !ray.is_valid() {
        fail("invalid-ray-misses", "invalid ray reported a hit");
    }
    if !(h.t > *t_min && h.t < *t_max) {
        fail(
            "t-in-open-range",
            &format!("t = {:?} not strictly inside", h.t),
        );
    }
    let limit = overflow_limit::<R>();
    let t = h.t.to_f64();
    let o = ray.o.to_f64();
    let d = ray.d.to_f64();
    let td = scale(d, t);
    // Magnitudes of the hit point as o + t·d computes it (before any snapping or re-projection).
    let p_ray = [
        o[0].abs() + td[0].abs(),
        o[1].abs() + td[1].abs(),
        o[2].abs() + td[2].abs(),
    ];
    // o + t·d and o + t·d − c exactly as R computes them (the formulations' own intermediates).
    let p_ray_r = ray.at(&h.t);
    let mut p_big = max_abs(p_ray) >= limit / 8.0;
    // The watertight formulation's barycentrics are its edge functions times 1/det, with det
    // its own sheared sum: when that det is below 1/max (subnormal, while the exact
    // Möller–Trumbore determinant `triangle_products_ok` looks at is not), 1/det is ∞ and the
    // barycentrics and the point are ∞/NaN (`watertight_det_below_reciprocal_range_gives_nan_point`).
    // A limit of R (the formulation then has no finite barycentrics to give), not checked here.
    let wt_det_tiny = match (shape, f) {
        (Shape::Triangle(tri), Formulation::Triangle(TriangleMethod::Watertight)) => tri
            .watertight_bounds(ray)
            .is_some_and(|b| !(R::one() / &b.det).is_finite()),
        _ => false,
    };
    p_big |= wt_det_tiny;
    match shape {
        Shape::Triangle(tri) => {
            let s: [f64; 3] =
                std::array::from_fn(|i| tri.v.iter().map(|v| v.to_f64()[i].abs()).sum::<f64>());
            p_big |= max_abs(s) >= limit / 8.0 || !triangle_products_ok(tri, ray);
        }
        Shape::Sphere(s) => {
            // Haines re-projects c + (p − c)·r/|p − c|: when o + t·d rounds to (or next to) the
            // centre — a sphere smaller than the spacing of R at the hit — that is 0/0 and the
            // point is NaN. A precision limit, not a bug in the root finding (see
            // `tests/fuzz_regressions.rs`, `haines_sphere_below_resolution_gives_nan_point`).
            let local = (&p_ray_r - &s.center).to_f64();
            p_big |= !in_window::<R>(max_abs(local));
        }
        _ => {}
    }
    if !h.p.is_finite() && !p_big {
        fail(
            "point-finite",
            "non-finite point with every magnitude in range",
        );
    }
    // The vector each formulation normalises, in f64, and whether normalising it in R is exact
    // enough to promise a unit normal.
    let normal_ok = match shape {
        Shape::Triangle(tri) => face_normal_ok(tri),
        Shape::Sphere(s) => {
            let local = (&p_ray_r - &s.center).to_f64();
            // Haines re-projects: it normalises (p − c)·r/|p − c|, whose size is the radius.
            in_window::<R>(max_abs(local))
                && in_window::<R>(s.radius.to_f64())
                && in_window::<R>(max_abs((&h.p - &s.center).to_f64()))
        }
        Shape::Quadric(q) => {
            // ∇Q at the reported point, evaluated in f64 (exact enough to place it in R's range).
            let qf = Quadric::<f64>::from_parts(
                std::array::from_fn(|i| q.coef[i].to_f64()),
                Vec3::from_f64(q.origin.to_f64()),
                Aabb {
                    min: Vec3::from_f64(q.bounds.min.to_f64()),
                    max: Vec3::from_f64(q.bounds.max.to_f64()),
                },
            );
            let g = qf.gradient(&Vec3::from_f64(h.p.to_f64())).to_f64();
            let m = max_abs(g);
            m.is_finite() && in_window::<R>(m) && in_window::<R>(max_abs(h.p.to_f64()))
        }
        // The stored normal was normalised by the constructor, from the given one.
        Shape::Plane(_) | Shape::Disc(_) => given_normal_ok,
        // Box normals are exact.
        Shape::Box(_) => true,
    };
    if normal_ok {
        if let Some(err) = unit_error(&h.n) {
            if err > pow2(7 - R::MANTISSA_BITS as i32) {
                fail("normal-unit", &format!("| |n|² − 1 | = {err:e}"));
            }
        } else {
            fail("normal-unit", "non-finite normal");
        }
    }
    if let Shape::Box(_) = shape {
        let n = h.n.to_f64();
        let ones = n.iter().filter(|c| c.abs() == 1.0).count();
        let zeros = n.iter().filter(|c| **c == 0.0).count();
        if !(ones == 1 && zeros == 2) {
            fail("box-normal-axis", "normal is not ±eᵢ");
        }
    }
    // A non-finite point (legitimate, see above) has no meaningful bound; nor has a quadric hit
    // whose gradient leaves R's range (its certified bound then makes no claim; the first-order
    // bound it replaced was ∞/∞ there, see `quadric_gradient_overflow_gives_nan_bound` in
    // tests/fuzz_regressions.rs).
    // Nor where the point's magnitudes reach R's overflow range (`p_big`): the bound's interval
    // residual then overflows too, ∞ − ∞ (an f32 plane through y = −f32::MAX:
    // `plane_bound_at_the_overflow_limit_is_exempt`).
    let bound_applies =
        h.p.is_finite() && !p_big && (normal_ok || !matches!(shape, Shape::Quadric(_)));
    for e in [&h.p_error.x, &h.p_error.y, &h.p_error.z] {
        if bound_applies && (e.is_nan() || (e.is_sign_negative() && !e.is_zero())) {
            fail("p-error-sane", &format!("p_error component {e:?}"));
        }
    }
    if let (Shape::Triangle(tri), Some(b)) = (shape, &h.bary) {
        // Only where no product of the formulations can over- or underflow.
        if triangle_products_ok(tri, ray) && face_normal_ok(tri) && !wt_det_tiny {
            let bf: Vec<f64> = b.iter().map(Real::to_f64).collect();
            let tol = pow2(4 - R::MANTISSA_BITS as i32);
            // The sum exactly (an f64 sum would round away Mp<64>'s last bits).
            let sum_err = b
                .iter()
                .map(Real::to_rational)
                .sum::<Option<Rational>>()
                .map(|q| (q - 1u32).abs().to_f64());
            let sum = bf.iter().sum::<f64>();
            if bf.iter().any(|x| *x < -tol) || sum_err.is_none_or(|e| e > 2.0 * tol) {
                fail("bary-sane", &format!("barycentrics {bf:?} (sum {sum})"));
            }
        }
    }
}

/// `| |n|² − 1 |` computed exactly (rationals), `None` for a non-finite `n`.
pub(crate) fn unit_error<R: Real>(n: &Vec3<R>) -> Option<f64> {
    let q = n.to_rational()?;
    let mut s = Rational::from(&q[0] * &q[0]);
    s += Rational::from(&q[1] * &q[1]);
    s += Rational::from(&q[2] * &q[2]);
    s -= 1;
    Some(s.abs().to_f64())
}

/// True when the face normal can be normalised accurately in `R`: both the exact
/// `(v1 − v0) × (v2 − v0)` of the vertices as represented and the one `R` computes (from rounded
/// edge vectors, which can differ from it completely: `v1 − v0` may round away the only
/// difference between two long edges) lie in [`normal_window`]. See
/// `triangle_normal_of_rounded_edges_underflows` in `tests/fuzz_regressions.rs`.
pub(crate) fn face_normal_ok<R: Real>(tri: &Triangle<R>) -> bool {
    in_window::<R>(exact_cross(tri)) && in_window::<R>(max_abs(tri.unnormalised_normal().to_f64()))
}

/// Largest component magnitude of the exact face normal `(v1 − v0) × (v2 − v0)` of the triangle
/// as represented in `R`.
pub(crate) fn exact_cross<R: Real>(tri: &Triangle<R>) -> f64 {
    let v: Vec<[Rational; 3]> = tri
        .v
        .iter()
        .map(|p| p.to_rational().expect("constructor checked finiteness"))
        .collect();
    let e1 = qsub(&v[1], &v[0]);
    let e2 = qsub(&v[2], &v[0]);
    let c = qcross(&e1, &e2);
    c.iter().map(|x| x.to_f64().abs()).fold(0.0, f64::max)
}

/// `robust-slabs-superset`: Ize's robust slabs only *widen* the overlap test (`t_far` scaled up),
/// and both formulations pick the same `t` from the same span, so whenever the plain slabs hit,
/// the robust slabs hit at exactly the same `t`. A violation means the widening lost a hit.
pub(crate) fn check_robust_slabs_superset<R: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hits: &[(Formulation, Option<Hit<R>>)],
) {
    let get = |m| {
        hits.iter()
            .find(|(f, _)| *f == Formulation::Box(m))
            .and_then(|(_, h)| h.as_ref())
    };
    if let Some(plain) = get(BoxMethod::Slabs) {
        let same = get(BoxMethod::RobustSlabs).is_some_and(|r| r.t == plain.t);
        if !same {
            report(
                "robust-slabs-superset",
                shape,
                Formulation::Box(BoxMethod::RobustSlabs),
                ray,
                t_min,
                t_max,
                get(BoxMethod::RobustSlabs),
                &format!("plain slabs hit at t = {:?}", plain.t),
            );
        }
    }
}
