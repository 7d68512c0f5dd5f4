//! The checks behind every fuzz target, shared by the fuzz crate (`fuzz/`, libFuzzer) and the
//! main crate's test `tests/fuzz_regressions.rs`: a corpus file or a crash input goes through
//! exactly the same decoding and the same checks under `cargo test` as under libFuzzer. It uses
//! only crates the main crate already depends on (`rug`, `toml`), not `arbitrary`: the case
//! types decode themselves from bytes ([`Bytes`]), and the fuzz crate implements
//! `arbitrary::Arbitrary` for them (through a wrapper) by handing the input to that same decoder.
//!
//! ## Layout
//! - [`decode`]: the byte format (selectors, modes, raw-bits encoding for seeds);
//! - [`cases`]: the six intersector case types and their rays;
//! - this module: one entry point per target ([`check_sphere`] … [`check_box`], the parsers'
//!   [`check_scene`] and [`check_obj`]), [`check_all`] (every formulation of a family on one
//!   query) and [`check_bytes`] (dispatch by target name);
//! - [`sanity`]: the checks every hit must pass ([`check_hit`]);
//! - [`claims`] and [`judge`]: every formulation against the exact answer;
//! - [`watertight`]: the watertight triangle against the exact answer, near edges and across a
//!   shared edge;
//! - [`bounds`]: the magnitude windows and rounding constants the claims are built from;
//! - [`inputs`]: the scene and OBJ parsers.
//!
//! ## Precisions
//! Each case is built in `f32`, `f64` and `Mp<64>` (see `each_precision!` for why these and not
//! the precision list's rungs; each value correctly rounded, then validated by the primitive's
//! own constructor, which may reject it), and every formulation of the family runs on it. The
//! bounds are evaluated in `f64`, with the underflow quantum [`bounds::eta`] (`f64`'s own for
//! MPFR types) and the relative errors formed as `γ(n)` times ratios of magnitudes; that is not
//! yet enough for `Mp<256>` (a sphere bound term still underflows), nor for `Mp<1024>`, whose unit
//! roundoff `2⁻¹⁰²⁴` is itself below `f64`'s normal range.

pub mod bounds;
pub mod cases;
pub mod claims;
pub mod decode;
pub mod inputs;
pub mod judge;
pub mod sanity;
pub mod watertight;

use std::path::Path;

use crate::geometry::{Ray, Vec3};
use crate::real::Real;
use crate::shapes::{
    cast_real, Aabb, Disc, Formulation, Plane, Quadric, Shape, ShapeKind, Sphere, Triangle,
    TriangleMethod,
};

pub use bounds::{est_window, normal_window, overflow_limit};
pub use cases::{BoxCase, DiscCase, PlaneCase, QuadricCase, RayCase, SphereCase, TriangleCase};
pub use claims::{exact_claim, Claim, HitClaim, NormalClaim};
pub use decode::{encode, encode_all, number, Bytes, MODE_EXACT};
pub use inputs::{check_obj, check_scene, may_name_mesh};
pub use judge::{judge, judge_exact, Claims, SKIP_EXACT_JUDGEMENT};
pub use sanity::check_hit;
pub use watertight::{
    check_watertight, check_watertight_pair, judge_watertight_edges, judge_watertight_pair,
    neighbour, watertight_claim, watertight_edge_claim, watertight_exact_edges,
};

use bounds::{add, in_window, max_abs, mul, sub};
use sanity::check_robust_slabs_superset;

/// Runs `f::<R>()` for each precision under test: `f32`, `f64` and `Mp<64>`, the decoded values
/// correctly rounded to each.
macro_rules! each_precision {
    // Named, not the precision list's `full` rungs (`crate::each_precision_call!`): the judge's
    // bounds are evaluated in f64, and in Mp<256> they fall below the formulations' real
    // last-place errors where a bound term underflows in f64. Making the underflow quantum f64's
    // for MPFR types ([`bounds::eta`]) mended plane/hesse (0.7 ulp against a 0.55-ulp bound), but a
    // fresh-clone fuzz run then found sphere/geometric in Mp<256> 9.4e-184 from the exact root
    // 1.18e-125 against a bound of 3.3e-201: a nearly tangent ray, whose error is the cancellation
    // in r² − d², with the bound term u·|L|² ≈ 2⁻²⁵⁶·1.4e-250 underflowing in f64. Back to the
    // list once the bounds are computed in the type itself.
    ($f:ident ( $($arg:expr),* )) => {{
        $f::<f64>($($arg),*);
        $f::<f32>($($arg),*);
        $f::<$crate::real::Mp<64>>($($arg),*);
    }};
}

/// The `sphere` target.
pub fn check_sphere(c: &SphereCase) {
    fn run<R: Real>(c: &SphereCase) {
        let Ok(s) = Sphere::new(v3::<R>(c.center), r::<R>(c.radius)) else {
            return;
        };
        check_all(&Shape::Sphere(s), &c.ray, Some(c.target()), true);
    }
    each_precision!(run(c));
}

/// The `plane` target.
pub fn check_plane(c: &PlaneCase) {
    fn run<R: Real>(c: &PlaneCase) {
        let Ok(p) = Plane::new(&v3::<R>(c.point), &v3::<R>(c.normal)) else {
            return;
        };
        let given = normal_given_ok::<R>(c.normal);
        check_all(&Shape::Plane(p), &c.ray, Some(c.target()), given);
    }
    each_precision!(run(c));
}

/// The `disc` target.
pub fn check_disc(c: &DiscCase) {
    fn run<R: Real>(c: &DiscCase) {
        let Ok(d) = Disc::new(v3::<R>(c.center), &v3::<R>(c.normal), r::<R>(c.radius)) else {
            return;
        };
        let given = normal_given_ok::<R>(c.normal);
        check_all(&Shape::Disc(d), &c.ray, Some(c.target()), given);
    }
    each_precision!(run(c));
}

/// The `triangle` target.
pub fn check_triangle(c: &TriangleCase) {
    fn run<R: Real>(c: &TriangleCase) {
        let [v0, v1, v2] = c.vertices();
        let Ok(t) = Triangle::new(v3::<R>(v0), v3::<R>(v1), v3::<R>(v2)) else {
            return;
        };
        check_all(&Shape::Triangle(t), &c.ray, Some(c.target()), true);
    }
    each_precision!(run(c));
}

/// The `quadric` target.
pub fn check_quadric(c: &QuadricCase) {
    fn run<R: Real>(c: &QuadricCase) {
        let (min, max) = c.bounds();
        let Ok(bounds) = Aabb::new(v3::<R>(min), v3::<R>(max)) else {
            return;
        };
        let Ok(q) = Quadric::new(c.coefficients().map(r::<R>), bounds) else {
            return;
        };
        check_all(&Shape::Quadric(Box::new(q)), &c.ray, Some(c.ray.aim), true);
    }
    each_precision!(run(c));
}

/// The `box` target.
pub fn check_box(c: &BoxCase) {
    fn run<R: Real>(c: &BoxCase) {
        let (min, max) = c.corners();
        let Ok(b) = Aabb::new(v3::<R>(min), v3::<R>(max)) else {
            return;
        };
        let target = add(min, mul(c.ray.aim, sub(max, min)));
        check_all(&Shape::Box(b), &c.ray, Some(target), true);
    }
    each_precision!(run(c));
}

/// True when the normal `n` as given, rounded to `R`, lies in [`normal_window`], so that the
/// constructor's normalisation is accurate.
pub(crate) fn normal_given_ok<R: Real>(n: [f64; 3]) -> bool {
    in_window::<R>(max_abs(v3::<R>(n).to_f64()))
}

/// `x` correctly rounded to `R`.
pub(crate) fn r<R: Real>(x: f64) -> R {
    cast_real::<f64, R>(&x)
}

/// `v` correctly rounded to `R`.
pub(crate) fn v3<R: Real>(v: [f64; 3]) -> Vec3<R> {
    Vec3::<f64>::from_f64(v).cast()
}

/// Builds the ray in `R` and runs every formulation of the shape's family through [`check_hit`];
/// then the cross-formulation checks ([`check_robust_slabs_superset`], [`check_watertight`]).
///
/// `given_normal_ok` says whether the normal a plane or disc was given (rounded to `R`) can be
/// normalised accurately in `R` ([`normal_window`]); when it cannot, the constructor's normalised
/// normal need not be unit (see `plane_normal_too_small_to_normalise_is_not_unit` in
/// `tests/fuzz_regressions.rs`) and `normal-unit` is not checked.
pub fn check_all<R: Real>(
    shape: &Shape<R>,
    rc: &RayCase,
    target: Option<[f64; 3]>,
    given_normal_ok: bool,
) {
    let (ray, t_min, t_max) = rc.build(target);
    let ray: Ray<R> = ray.cast();
    let (t_min, t_max): (R, R) = (r(t_min), r(t_max));
    let mut hits = Vec::new();
    let skip = SKIP_EXACT_JUDGEMENT.load(std::sync::atomic::Ordering::Relaxed);
    let claims = if skip {
        Claims::none()
    } else {
        Claims::new(shape, &ray, &t_min, &t_max)
    };
    for f in Formulation::ALL {
        if f.kind() != shape.kind() {
            continue;
        }
        let hit = shape.intersect(f, &ray, &t_min, &t_max);
        check_hit(
            shape,
            f,
            &ray,
            &t_min,
            &t_max,
            hit.as_ref(),
            given_normal_ok,
        );
        if let Err(msg) = claims.judge(f, &ray, hit.as_ref()) {
            panic!(
                "{msg}\n  formulation: {f} in {}\n  shape: {shape:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})\n  hit: {hit:?}",
                R::NAME
            );
        }
        hits.push((f, hit));
    }
    if shape.kind() == ShapeKind::Box {
        check_robust_slabs_superset(shape, &ray, &t_min, &t_max, &hits);
    }
    if let Shape::Triangle(tri) = shape {
        let wt = hits
            .iter()
            .find(|(f, _)| *f == Formulation::Triangle(TriangleMethod::Watertight))
            .map(|(_, h)| h.is_some())
            .expect("watertight ran");
        check_watertight(tri, &ray, &t_min, &t_max, wt);
        if !skip {
            check_watertight_pair(tri, &ray, &t_min, &t_max, wt);
        }
    }
}

/// Every target name, in the order `scripts/fuzz.sh` runs them.
pub const TARGETS: [&str; 8] = [
    "sphere", "plane", "disc", "triangle", "quadric", "box", "scene", "obj",
];

/// Runs the checks of target `name` on the raw input bytes, exactly as the fuzz target does.
///
/// # Panics
/// When a check fails, or for an unknown target name.
pub fn check_bytes(name: &str, data: &[u8], scratch_dir: &Path) {
    match name {
        "sphere" => check_sphere(&SphereCase::decode(data)),
        "plane" => check_plane(&PlaneCase::decode(data)),
        "disc" => check_disc(&DiscCase::decode(data)),
        "triangle" => check_triangle(&TriangleCase::decode(data)),
        "quadric" => check_quadric(&QuadricCase::decode(data)),
        "box" => check_box(&BoxCase::decode(data)),
        "scene" => {
            if let Ok(text) = std::str::from_utf8(data) {
                check_scene(text, scratch_dir);
            }
        }
        "obj" => check_obj(&String::from_utf8_lossy(data)),
        other => panic!("unknown fuzz target `{other}`"),
    }
}
