//! Known-answer cases for every formulation, written once and run in every precision.

#[macro_use]
mod support;

use raycheck::geometry::{Ray, Vec3};
use raycheck::real::Real;
use raycheck::shapes::{
    Aabb, BoxMethod, Disc, Formulation, Plane, Quadric, Shape, Sphere, SphereMethod, Triangle,
    TriangleMethod,
};
use support::close_ulps;

fn v<R: Real>(x: f64, y: f64, z: f64) -> Vec3<R> {
    Vec3::from_f64([x, y, z])
}
fn ray<R: Real>(o: [f64; 3], d: [f64; 3]) -> Ray<R> {
    Ray::from_f64(o, d)
}

/// Asserts that every formulation of the shape's kind gives `expected` (a `t` and a normal) or a
/// miss, within a few ulps.
fn check<R: Real>(
    shape: &Shape<R>,
    r: &Ray<R>,
    t_range: (f64, f64),
    expected: Option<(f64, [f64; 3])>,
    what: &str,
) {
    let (t_min, t_max) = (R::lit(t_range.0), R::lit(t_range.1));
    for f in Formulation::ALL
        .into_iter()
        .filter(|f| f.kind() == shape.kind())
    {
        let hit = shape.intersect(f, r, &t_min, &t_max);
        match (&hit, expected) {
            (None, None) => {}
            (Some(h), Some((t, n))) => {
                assert!(
                    close_ulps(&h.t, &R::lit(t), 4.0),
                    "{what}, {f} in {}: t = {:?}, expected {t}",
                    R::NAME,
                    h.t
                );
                let nn = v::<R>(n[0], n[1], n[2]);
                for i in 0..3 {
                    assert!(
                        (h.n[i].clone() - &nn[i]).abs() <= R::lit(1e-6),
                        "{what}, {f} in {}: normal {:?}, expected {n:?}",
                        R::NAME,
                        h.n
                    );
                }
                // The hit point lies on the ray at t (to rounding) and within its bound of itself.
                let p = r.at(&h.t);
                for i in 0..3 {
                    assert!(
                        (p[i].clone() - &h.p[i]).abs() <= R::lit(1e-5),
                        "{what}, {f}: point {:?} vs ray point {:?}",
                        h.p,
                        p
                    );
                    assert!(h.p_error[i] >= R::zero(), "{what}, {f}: negative bound");
                }
            }
            _ => panic!(
                "{what}, {f} in {}: got {hit:?}, expected {expected:?}",
                R::NAME
            ),
        }
    }
}

const ALL_T: (f64, f64) = (0.0, f64::INFINITY);

fn sphere_cases<R: Real>() {
    let s = Shape::Sphere(Sphere::new(v(0.0, 0.0, 0.0), R::lit(1.0)).unwrap());
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
        ALL_T,
        Some((4.0, [0.0, 0.0, -1.0])),
        "front",
    );
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 2.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, -1.0])),
        "unnormalised d",
    );
    check(
        &s,
        &ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((1.0, [1.0, 0.0, 0.0])),
        "from inside",
    );
    check(
        &s,
        &ray([0.0, 0.0, 5.0], [0.0, 0.0, 1.0]),
        ALL_T,
        None,
        "behind",
    );
    check(
        &s,
        &ray([0.0, 2.0, -5.0], [0.0, 0.0, 1.0]),
        ALL_T,
        None,
        "beside",
    );
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
        (0.0, 3.0),
        None,
        "t_max before the sphere",
    );
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
        (4.5, 10.0),
        Some((6.0, [0.0, 0.0, 1.0])),
        "t_min past the near root",
    );
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
        (4.0, 10.0),
        Some((6.0, [0.0, 0.0, 1.0])),
        "open interval excludes t_min",
    );
    let off = Shape::Sphere(Sphere::new(v(10.0, -3.0, 2.5), R::lit(0.5)).unwrap());
    check(
        &off,
        &ray([10.0, -3.0, 10.0], [0.0, 0.0, -0.5]),
        ALL_T,
        Some((14.0, [0.0, 0.0, 1.0])),
        "offset sphere",
    );
    for m in [
        SphereMethod::Algebraic,
        SphereMethod::Geometric,
        SphereMethod::Haines,
    ] {
        assert!(Formulation::ALL.contains(&Formulation::Sphere(m)));
    }
}

fn plane_cases<R: Real>() {
    let p = Shape::Plane(Plane::new(&v::<R>(0.0, 1.0, 0.0), &v(0.0, 2.0, 0.0)).unwrap());
    check(
        &p,
        &ray([0.0, 3.0, 0.0], [1.0, -1.0, 0.0]),
        ALL_T,
        Some((2.0, [0.0, 1.0, 0.0])),
        "oblique",
    );
    check(
        &p,
        &ray([0.0, -3.0, 0.0], [0.0, 1.0, 0.0]),
        ALL_T,
        Some((4.0, [0.0, 1.0, 0.0])),
        "from below",
    );
    check(
        &p,
        &ray([0.0, 3.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "parallel",
    );
    check(
        &p,
        &ray([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "in the plane",
    );
    check(
        &p,
        &ray([0.0, 3.0, 0.0], [0.0, 1.0, 0.0]),
        ALL_T,
        None,
        "away",
    );
}

fn disc_cases<R: Real>() {
    let d = Shape::Disc(Disc::new(v(0.0, 0.0, 0.0), &v(0.0, 0.0, 1.0), R::lit(1.0)).unwrap());
    check(
        &d,
        &ray([0.5, 0.0, 2.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "inside",
    );
    check(
        &d,
        &ray([1.0, 0.0, 2.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "on the rim",
    );
    check(
        &d,
        &ray([1.5, 0.0, 2.0], [0.0, 0.0, -1.0]),
        ALL_T,
        None,
        "outside the rim",
    );
    check(
        &d,
        &ray([0.0, 0.0, 2.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "parallel",
    );
}

fn triangle_cases<R: Real>() {
    let t = Shape::Triangle(
        Triangle::new(v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)).unwrap(),
    );
    check(
        &t,
        &ray([0.25, 0.25, 1.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((1.0, [0.0, 0.0, 1.0])),
        "interior",
    );
    check(
        &t,
        &ray([0.25, 0.25, -2.0], [0.0, 0.0, 1.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "back side",
    );
    check(
        &t,
        &ray([0.75, 0.75, 1.0], [0.0, 0.0, -1.0]),
        ALL_T,
        None,
        "outside the hypotenuse",
    );
    check(
        &t,
        &ray([0.25, 0.25, 1.0], [0.0, 0.0, 1.0]),
        ALL_T,
        None,
        "behind",
    );
    check(
        &t,
        &ray([0.25, 0.25, 1.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "parallel",
    );
    check(
        &t,
        &ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((1.0, [0.0, 0.0, 1.0])),
        "on the hypotenuse",
    );
    check(
        &t,
        &ray([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((1.0, [0.0, 0.0, 1.0])),
        "on a vertex",
    );
    // Barycentrics of the interior case: (0.5, 0.25, 0.25).
    let r = ray::<R>([0.25, 0.25, 1.0], [0.0, 0.0, -1.0]);
    for m in [
        TriangleMethod::PlaneBased,
        TriangleMethod::EdgeBased,
        TriangleMethod::MollerTrumbore,
        TriangleMethod::Watertight,
    ] {
        let h = t
            .intersect(Formulation::Triangle(m), &r, &R::zero(), &R::infinity())
            .unwrap();
        let b = h.bary.unwrap();
        for (bi, want) in b.iter().zip([0.5, 0.25, 0.25]) {
            assert!(close_ulps(bi, &R::lit(want), 4.0), "{m:?}: bary {b:?}");
        }
    }
}

fn quadric_cases<R: Real>() {
    let bounds =
        |min: [f64; 3], max: [f64; 3]| Aabb::new(Vec3::from_f64(min), Vec3::from_f64(max)).unwrap();
    let k = |c: [f64; 10]| c.map(R::lit);
    // Cylinder x² + z² = 1 along y, clipped to |y| ≤ 1.
    let cyl = Shape::from(
        Quadric::new(
            k([1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]),
            bounds([-2.0, -1.0, -2.0], [2.0, 1.0, 2.0]),
        )
        .unwrap(),
    );
    check(
        &cyl,
        &ray([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "cylinder front",
    );
    check(
        &cyl,
        &ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((1.0, [1.0, 0.0, 0.0])),
        "cylinder from inside",
    );
    check(
        &cyl,
        &ray([-3.0, 2.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "above the clip box",
    );
    check(
        &cyl,
        &ray([0.0, 5.0, 0.0], [0.0, -1.0, 0.0]),
        ALL_T,
        None,
        "down the axis",
    );
    // Unit sphere as a quadric, clipped to x ≥ 0: the near root is clipped, the far one wins.
    let half = Shape::from(
        Quadric::new(
            k([1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]),
            bounds([0.0, -2.0, -2.0], [2.0, 2.0, 2.0]),
        )
        .unwrap(),
    );
    check(
        &half,
        &ray([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((4.0, [1.0, 0.0, 0.0])),
        "clipped near root",
    );
    // A plane as a degenerate quadric (a = 0 along every ray): z − 1 = 0.
    let plane = Shape::from(
        Quadric::new(
            k([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0]),
            bounds([-5.0, -5.0, -5.0], [5.0, 5.0, 5.0]),
        )
        .unwrap(),
    );
    check(
        &plane,
        &ray([0.0, 0.0, 3.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "linear quadric",
    );
}

fn box_cases<R: Real>() {
    let b = Shape::Box(Aabb::new(v::<R>(-1.0, -1.0, -1.0), v(1.0, 1.0, 1.0)).unwrap());
    check(
        &b,
        &ray([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "front face",
    );
    check(
        &b,
        &ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((1.0, [1.0, 0.0, 0.0])),
        "from inside",
    );
    check(
        &b,
        &ray([0.0, 0.0, 5.0], [0.0, 0.0, -2.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "top, unnormalised",
    );
    check(
        &b,
        &ray([-3.0, 2.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "beside",
    );
    check(
        &b,
        &ray([-3.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "away",
    );
    // IEEE zero components with the origin exactly on a slab plane: inside, for +0 and −0 alike.
    check(
        &b,
        &ray([-3.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "on the y = max plane, d_y = +0",
    );
    check(
        &b,
        &ray([-3.0, 1.0, 0.0], [1.0, -0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "on the y = max plane, d_y = −0",
    );
    check(
        &b,
        &ray([-3.0, -1.0, -1.0], [1.0, -0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "along an edge",
    );
    for m in [BoxMethod::Slabs, BoxMethod::RobustSlabs] {
        assert!(Formulation::ALL.contains(&Formulation::Box(m)));
    }
}

/// Issue 10: clip boxes tangent to a quadric. A cylinder `(x − cx)² + (z − cz)² = r²` along
/// `y`, about its own centre (`origin`), clipped by a box whose faces `x = cx ± r`, `z = cz ± r`
/// touch it along four lines (all exact in `R`); rays from every side aimed just beside those
/// lines. Every exact hit lies in the box (it holds the whole cylinder between its `y` faces), so
/// each formulation must hit the near wall, at the oracle's `t` within a few ulps — never the
/// back wall (what clipping the rounded point did when it fell outside the tangent face by an
/// ulp). The check can fail: the rounded points outside the box, which that old rule rejected,
/// are counted and must occur.
fn tangent_clip_boxes<R: Real>() {
    use raycheck::oracle::{exact_hit, ulp_error};
    let mut outside_rounded = 0u32;
    let mut hits = 0u32;
    for (i, &(cx, cz, r)) in [(-0.1, -1.6, 0.35), (3.0, 2.0, 0.75), (-20.0, 7.5, 1.5)]
        .iter()
        .enumerate()
    {
        let origin = v::<R>(cx, 0.0, cz);
        let coef = [1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -r * r].map(R::lit);
        let bounds = Aabb::new(v(cx - r, 0.0, cz - r), v(cx + r, 1.3, cz + r)).unwrap();
        let q = Shape::from(Quadric::with_origin(coef, origin, bounds.clone()).unwrap());
        // For each tangent line, rays from 5r outside, across a fan of offsets beside the line.
        for (side, (nx, nz)) in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)]
            .into_iter()
            .enumerate()
        {
            for k in 0..64 {
                let off = r * (f64::from(k) - 31.5) * 1e-3;
                let eye = [
                    cx + nx * 6.0 * r + nz * off * 40.0,
                    0.65,
                    cz + nz * 6.0 * r + nx * off * 40.0,
                ];
                let aim = [cx + nx * r + nz * off, 0.65 + off, cz + nz * r + nx * off];
                let ray = ray::<R>(eye, [aim[0] - eye[0], aim[1] - eye[1], aim[2] - eye[2]]);
                let exact = exact_hit(&q, &ray, &R::zero(), &R::infinity())
                    .expect("every ray aimed at the cylinder hits it inside the box");
                for f in Formulation::ALL
                    .into_iter()
                    .filter(|f| f.kind() == q.kind())
                {
                    let what = format!("cylinder {i}, side {side}, ray {k}, {f} in {}", R::NAME);
                    let h = q
                        .intersect(f, &ray, &R::zero(), &R::infinity())
                        .unwrap_or_else(|| panic!("{what}: missed"));
                    let err = ulp_error(&h.t, &exact.t);
                    assert!(
                        err.abs() <= 64.0,
                        "{what}: t {:?} is {err} ulp off the exact near hit",
                        h.t
                    );
                    hits += 1;
                    if !bounds.contains(&h.p) {
                        outside_rounded += 1;
                    }
                }
            }
        }
    }
    println!(
        "tangent clip boxes, {}: {hits} hits, {outside_rounded} with the rounded point outside the box",
        R::NAME
    );
    // In f32 (the default scene's case) some rounded near hits fall outside a tangent face: the
    // ones the old rule rejected. (f64 and wider round these rays inside.)
    if R::NAME == "f32" {
        assert!(
            outside_rounded > 0,
            "no rounded point fell outside a tangent face: the case is not exercised"
        );
    }
}

/// Issue 10, the embedded default scene: its `f32` AOVs at pixel centres agree with MPFR
/// (`mp:256`) on every pixel's mask and shape, and no `t` is off by more than 10⁻³ relative (the
/// tangent clip face once sent column 154 to the cylinder's back wall, 10 % off).
#[test]
fn default_scene_f32_aovs_match_mpfr() {
    use raycheck::real::Precision;
    use raycheck::render::{render_loaded, IntegratorKind, RenderOptions};
    use raycheck::scene::{load_scene, IntersectConfig};
    let scene = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/slide19.toml");
    let s = load_scene(&scene).unwrap();
    let o = RenderOptions {
        integrator: IntegratorKind::Aov,
        ..RenderOptions::default()
    };
    let got = render_loaded(&s, Precision::F32, IntersectConfig::default(), &o);
    let reference = render_loaded(&s, Precision::Mp(256), IntersectConfig::default(), &o);
    let ch = |j: &raycheck::render::JobResult, n: &str| j.output.image.channel(n).unwrap().to_vec();
    let (ma, mb) = (ch(&got, "mask"), ch(&reference, "mask"));
    let (sa, sb) = (ch(&got, "shape"), ch(&reference, "shape"));
    let (ta, tb) = (ch(&got, "t"), ch(&reference, "t"));
    let mut mismatches = 0;
    let mut max_rel = 0f64;
    for i in 0..ma.len() {
        if ma[i] != mb[i] || sa[i] != sb[i] {
            mismatches += 1;
        } else if mb[i] > 0.0 {
            max_rel = max_rel.max((ta[i] - tb[i]).abs() / tb[i]);
        }
    }
    println!(
        "default scene f32 vs mp256: {mismatches} mismatches, max relative t error {max_rel:.3e}"
    );
    assert_eq!(mismatches, 0);
    assert!(max_rel < 1e-3, "max relative t error {max_rel}");
}

per_precision!(
    sphere_cases,
    plane_cases,
    disc_cases,
    triangle_cases,
    quadric_cases,
    box_cases,
    tangent_clip_boxes
);

/// Formulations per scene (`[render] formulations`) and a quadric written about its own
/// `origin`: the scene's choice reaches the scene's configuration, kinds it does not name keep
/// the default, and a second choice for one kind or an unknown name is an error naming the file
/// and field.
#[test]
fn scene_chooses_formulations_and_quadric_origin() {
    use raycheck::scene::{parse_scene, Geometry, IntersectConfig};
    use raycheck::shapes::{PlaneMethod, QuadricMethod};
    let scene = |render: &str| {
        format!(
            "[camera]\norigin = [0.0, 1.0, 5.0]\ntarget = [0.0, 0.0, 0.0]\nup = [0.0, 1.0, 0.0]\n\
             fov = 40\nwidth = 8\nheight = 8\n[materials.w]\ntype = \"diffuse\"\nalbedo = 0.5\n\
             [[shapes]]\ntype = \"quadric\"\ncoefficients = [1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]\n\
             origin = [1e8, 0.0, 1e8]\nbounds = {{ min = [-1.0, 0.0, -1.0], max = [1.0, 1.0, 1.0] }}\n\
             material = \"w\"\n{render}"
        )
    };
    let path = std::path::Path::new("choose.toml");
    let s = parse_scene(
        &scene("[render]\nformulations = [\"plane/hesse\", \"quadric/clipped\"]\n"),
        path,
    )
    .unwrap();
    let c = IntersectConfig::for_scene(&s);
    assert_eq!(c.plane, PlaneMethod::Hesse);
    assert_eq!(c.quadric, QuadricMethod::World);
    assert_eq!(c.triangle, IntersectConfig::default().triangle);
    match &s.shapes[0].geometry {
        Geometry::Quadric { origin, .. } => assert_eq!(*origin, [1e8, 0.0, 1e8]),
        g => panic!("not a quadric: {g:?}"),
    }
    // Without a [render] table: the defaults, and the origin defaults to zero.
    let d = parse_scene(&scene("").replace("origin = [1e8, 0.0, 1e8]\n", ""), path).unwrap();
    assert_eq!(IntersectConfig::for_scene(&d), IntersectConfig::default());
    match &d.shapes[0].geometry {
        Geometry::Quadric { origin, .. } => assert_eq!(*origin, [0.0; 3]),
        g => panic!("not a quadric: {g:?}"),
    }
    for (bad, says) in [
        ("[\"plane/hesse\", \"plane/point-normal\"]", "both choose"),
        ("[\"plane/nope\"]", "unknown formulation"),
    ] {
        let e = parse_scene(&scene(&format!("[render]\nformulations = {bad}\n")), path)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("choose.toml") && e.contains("formulations") && e.contains(says),
            "{e}"
        );
    }
}
