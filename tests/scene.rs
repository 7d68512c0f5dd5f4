//! The scene format: every example parses; every kind of bad input gives a clear error naming the
//! file, line and field (and, through the CLI, exit code 2 with no output file); degenerate
//! triangles are skipped with a counted warning.

use std::path::{Path, PathBuf};
use std::process::Command;

use raycheck::scene::{load_scene, parse_scene, Geometry, SceneError};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("raycheck-scene-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

const CAMERA: &str = r#"
[camera]
origin = [0.0, 1.0, 5.0]
target = [0.0, 0.5, 0.0]
up     = [0.0, 1.0, 0.0]
fov    = 40
width  = 32
height = 24

[materials.white]
type   = "diffuse"
albedo = [0.8, 0.8, 0.8]
"#;

fn with_camera(rest: &str) -> String {
    format!("{CAMERA}\n{rest}")
}

fn parse(text: &str) -> Result<raycheck::scene::LoadedScene, SceneError> {
    parse_scene(text, Path::new("test.toml"))
}

/// The error message must name the file, a line and the field.
fn assert_error(text: &str, field: &str, line: usize) {
    let e = parse(text).expect_err("must be rejected");
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("test.toml:{line}:")),
        "wrong line in `{msg}`"
    );
    assert!(msg.contains(field), "`{msg}` does not name `{field}`");
}

#[test]
fn example_scenes_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            let s = load_scene(&p).unwrap_or_else(|e| panic!("{e}"));
            assert!(s.warnings.is_empty(), "{}: {:?}", p.display(), s.warnings);
            n += 1;
        }
    }
    assert!(n >= 4, "expected the example scenes, found {n}");
}

#[test]
fn malformed_toml_names_the_line() {
    let text = with_camera("[[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0\n");
    let e = parse(&text).unwrap_err();
    assert!(matches!(e, SceneError::Syntax { .. }), "{e}");
    assert!(e.to_string().starts_with("test.toml:"), "{e}");
}

#[test]
fn unknown_field_is_an_error() {
    let text = with_camera(
        "[[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nradius_typo = 2.0\nmaterial = \"white\"\n",
    );
    let e = parse(&text).unwrap_err().to_string();
    assert!(e.contains("radius_typo"), "{e}");
    // And in the camera table.
    let text = CAMERA.replace("fov    = 40", "fov    = 40\nzoom = 2");
    let e = parse(&text).unwrap_err().to_string();
    assert!(e.contains("zoom"), "{e}");
}

#[test]
fn unknown_material() {
    let text = with_camera(
        "[[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"gold\"\n",
    );
    assert_error(&text, "shapes[0].material", 14);
    assert!(parse(&text).unwrap_err().to_string().contains("gold"));
}

#[test]
fn bad_values_name_their_field() {
    let sphere = |r: &str| {
        with_camera(&format!(
            "[[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = {r}\nmaterial = \"white\"\n"
        ))
    };
    assert_error(&sphere("-1.0"), "shapes[0].radius", 14);
    assert_error(&sphere("0.0"), "shapes[0].radius", 14);
    assert_error(&sphere("nan"), "shapes[0].radius", 14);
    assert_error(&sphere("inf"), "shapes[0].radius", 14);
    assert_error(&sphere("1e300"), "shapes[0].radius", 14);
    let plane = with_camera(
        "[[shapes]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 0.0]\nmaterial = \"white\"\n",
    );
    assert_error(&plane, "shapes[0].normal", 14);
    let up = CAMERA.replace("up     = [0.0, 1.0, 0.0]", "up     = [0.0, 0.0, 0.0]");
    assert_error(&up, "camera.up", 2);
    let parallel = CAMERA.replace("up     = [0.0, 1.0, 0.0]", "up     = [0.0, -0.5, -5.0]");
    assert_error(&parallel, "camera.up", 2);
    let zero = CAMERA.replace("width  = 32", "width  = 0");
    assert_error(&zero, "camera.width", 2);
    let huge = CAMERA.replace("height = 24", "height = 16385");
    assert_error(&huge, "camera.height", 2);
    let fov = CAMERA.replace("fov    = 40", "fov    = 180");
    assert_error(&fov, "camera.fov", 2);
    let albedo = CAMERA.replace("albedo = [0.8, 0.8, 0.8]", "albedo = [0.8, 1.8, 0.8]");
    assert_error(&albedo, "materials.white.albedo", 10);
    let light = with_camera(
        "[[shapes]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"white\"\n\n[[lights]]\ntype = \"area\"\nshape = 0\nradiance = 1.0\n",
    );
    assert_error(&light, "lights[0].shape", 20);
    let light = light.replace("shape = 0", "shape = 7");
    assert_error(&light, "lights[0].shape", 20);
    let render = with_camera("[render]\nprecision = \"mp:100\"\n");
    assert_error(&render, "render.precision", 14);
    let render = with_camera("[render]\noffset = \"sideways\"\n");
    assert_error(&render, "render.offset", 14);
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn mesh_scene(dir: &Path, obj: &str) -> PathBuf {
    write(dir, "m.obj", obj);
    write(
        dir,
        "scene.toml",
        &with_camera("[[shapes]]\ntype = \"mesh\"\nfile = \"m.obj\"\nmaterial = \"white\"\n"),
    )
}

#[test]
fn obj_problems_name_the_obj_file_and_line() {
    let dir = tmpdir("obj");
    // Missing file.
    let p = write(
        &dir,
        "missing.toml",
        &with_camera("[[shapes]]\ntype = \"mesh\"\nfile = \"nope.obj\"\nmaterial = \"white\"\n"),
    );
    let e = load_scene(&p).unwrap_err().to_string();
    assert!(
        e.contains("nope.obj") && e.contains("shapes[0].file"),
        "{e}"
    );
    // NaN coordinate: OBJ line 2.
    let p = mesh_scene(&dir, "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
    let e = load_scene(&p).unwrap_err().to_string();
    assert!(e.contains("m.obj:2:") && e.contains("non-finite"), "{e}");
    // Out-of-range index: OBJ line 4.
    let p = mesh_scene(&dir, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    let e = load_scene(&p).unwrap_err().to_string();
    assert!(e.contains("m.obj:4:") && e.contains("out of range"), "{e}");
    // Garbage.
    let p = mesh_scene(&dir, "v 0 0 zero\n");
    let e = load_scene(&p).unwrap_err().to_string();
    assert!(e.contains("m.obj:1:"), "{e}");
    // No faces.
    let p = mesh_scene(&dir, "v 0 0 0\n");
    assert!(load_scene(&p).unwrap_err().to_string().contains("no faces"));
}

#[test]
fn degenerate_triangles_are_skipped_with_a_count() {
    let dir = tmpdir("degenerate");
    let p = mesh_scene(
        &dir,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\nf 1 1 3\n",
    );
    let s = load_scene(&p).unwrap();
    let Geometry::Triangles(t) = &s.shapes[0].geometry else {
        panic!()
    };
    assert_eq!(t.len(), 1);
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert!(
        s.warnings[0].contains("skipped 2 degenerate triangle(s) of 3"),
        "{:?}",
        s.warnings
    );
}

fn raycheck() -> Command {
    Command::new(env!("CARGO_BIN_EXE_raycheck"))
}

#[test]
fn cli_bad_input_exits_2_without_output() {
    let dir = tmpdir("cli");
    let out = dir.join("out.exr");
    let bad = write(
        &dir,
        "bad.toml",
        &with_camera("[[shapes]]\ntype = \"cone\"\n"),
    );
    let r = raycheck()
        .args(["render", bad.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("bad.toml:") && err.contains("cone"), "{err}");
    assert!(!out.exists());
    // Absurd resolution on the command line.
    let good = write(&dir, "good.toml", CAMERA);
    let r = raycheck()
        .args([
            "render",
            good.to_str().unwrap(),
            "--width",
            "20000",
            "-o",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("--width"));
    assert!(!out.exists());
    // Missing scene file.
    let r = raycheck()
        .args(["render", "/nonexistent/scene.toml"])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("/nonexistent/scene.toml"));
    // Unknown precision (clap rejects it: usage error, exit 2).
    let r = raycheck()
        .args(["render", good.to_str().unwrap(), "--precision", "mp:100"])
        .output()
        .unwrap();
    assert_eq!(r.status.code(), Some(2));
    // The message lists the widths of the one precision list.
    let widths: Vec<String> = raycheck::real::Precision::MP_WIDTHS
        .iter()
        .map(u32::to_string)
        .collect();
    assert!(String::from_utf8_lossy(&r.stderr).contains(&widths.join(", ")));
}

#[test]
fn cli_renders_and_writes_atomically() {
    let dir = tmpdir("cli-ok");
    let good = write(
        &dir,
        "good.toml",
        &with_camera("[[shapes]]\ntype = \"sphere\"\ncenter = [0.0, 0.5, 0.0]\nradius = 0.5\nmaterial = \"white\"\n\n[[lights]]\ntype = \"point\"\nposition = [2.0, 3.0, 2.0]\nintensity = 10.0\n"),
    );
    let out = dir.join("img.exr");
    let r = raycheck()
        .args([
            "render",
            good.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--threads",
            "1",
        ])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert!(
        stdout.contains("32×24 f64 whitted") && stdout.contains("Mrays/s"),
        "{stdout}"
    );
    assert!(out.exists() && dir.join("img.png").exists());
    // No temporary files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// Every example scene renders in f32, f64 and mp:64 (at a reduced resolution), with every
/// integrator that applies to it, and the images are finite.
#[test]
fn every_example_scene_renders_in_f32_f64_mp64() {
    use raycheck::real::Precision;
    use raycheck::render::{render_loaded, IntegratorKind, RenderOptions};
    use raycheck::scene::IntersectConfig;
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for name in ["slide19", "cornell", "mesh", "far_from_origin"] {
        let mut s = load_scene(&dir.join(format!("{name}.toml"))).unwrap();
        s.camera.width = 24;
        s.camera.height = 18;
        for p in [Precision::F32, Precision::F64, Precision::Mp(64)] {
            for integrator in [
                IntegratorKind::Whitted,
                IntegratorKind::Aov,
                IntegratorKind::Path,
            ] {
                let o = RenderOptions {
                    integrator,
                    spp: 2,
                    max_depth: 4,
                    ..RenderOptions::default()
                };
                let job = render_loaded(&s, p, IntersectConfig::default(), &o);
                let img = &job.output.image;
                assert_eq!((img.width, img.height), (24, 18));
                for c in &img.channels {
                    assert!(
                        c.data.iter().all(|v| v.is_finite()),
                        "{name} {p} {integrator}: {} not finite",
                        c.name
                    );
                }
                assert!(job.output.stats.primary_rays >= 24 * 18);
            }
        }
    }
}

/// `Triangle::degenerate_from_f64` (the scene build's f64 shortcut for a precision that holds
/// every f64 product) gives `Triangle::new`'s answer in that precision whenever it answers, on
/// triangles made to be exactly degenerate, nearly degenerate, tiny (products underflowing in
/// f64) and of mixed magnitudes (inexact f64 edges); it declines for the other precisions.
#[test]
fn degenerate_from_f64_agrees_with_triangle_new_in_mp() {
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};
    use raycheck::geometry::Vec3;
    use raycheck::real::{DoubleDouble, Mp, Real};
    use raycheck::shapes::triangle::Triangle;

    fn in_r<R: Real>(t: &[[f64; 3]; 3]) -> bool {
        Triangle::new(
            Vec3::<R>::from_f64(t[0]),
            Vec3::<R>::from_f64(t[1]),
            Vec3::<R>::from_f64(t[2]),
        )
        .is_err()
    }
    fn check<R: Real>(t: &[[f64; 3]; 3], decided: &mut [usize; 2]) {
        if let Some(d) = Triangle::<R>::degenerate_from_f64(t) {
            assert_eq!(d, in_r::<R>(t), "{} {t:?}", R::NAME);
            decided[usize::from(d)] += 1;
        }
    }
    let mut rng = SmallRng::seed_from_u64(0x7e1a);
    let coord = |rng: &mut SmallRng| -> f64 {
        match rng.random_range(0..8) {
            0 => 0.0,
            1 => f64::from(rng.random_range(-4i32..=4)) * 0.25,
            2 => rng.random_range(-1.0..1.0),
            3 => rng.random_range(-1.0..1.0) * 1e-160,
            4 => rng.random_range(-1.0..1.0) * 1e30,
            5 => rng.random_range(-1.0..1.0) * 1e-310,
            6 => 0.1 * f64::from(rng.random_range(-3i32..=3)),
            _ => rng.random_range(-1.0..1.0) * 1e-8,
        }
    };
    let mut decided = [0usize; 2];
    for i in 0..40_000 {
        let a: [f64; 3] = std::array::from_fn(|_| coord(&mut rng));
        let b: [f64; 3] = std::array::from_fn(|_| coord(&mut rng));
        let c: [f64; 3] = match i % 4 {
            // On the line through a and b (exactly when the f64 steps are exact).
            0 => {
                let k = f64::from(rng.random_range(-3i32..=3)) * 0.5;
                std::array::from_fn(|j| a[j] + k * (b[j] - a[j]))
            }
            // A repeated vertex.
            1 => a,
            // Near the line: one coordinate stepped by an ulp.
            2 => {
                let mut c: [f64; 3] = std::array::from_fn(|j| 2.0 * b[j] - a[j]);
                let j = rng.random_range(0..3);
                c[j] = c[j].next_up();
                c
            }
            _ => std::array::from_fn(|_| coord(&mut rng)),
        };
        for t in [[a, b, c], [c, a, b], [b, c, a]] {
            check::<Mp<256>>(&t, &mut decided);
            check::<Mp<128>>(&t, &mut decided);
            assert_eq!(Triangle::<f64>::degenerate_from_f64(&t), None);
            assert_eq!(Triangle::<Mp<53>>::degenerate_from_f64(&t), None);
            assert_eq!(Triangle::<DoubleDouble>::degenerate_from_f64(&t), None);
        }
    }
    // Both answers are given many times (the shortcut is exercised, not always declining).
    assert!(decided[0] > 2_000 && decided[1] > 2_000, "{decided:?}");
}

/// Twelve coplanar right triangles in the plane z = 0, legs 2¹¹, 2¹⁰, …, 1 along the axes from
/// the origin, in that order in the file: their normals' lengths are powers of two, so all report
/// exactly the same `t` for the rays below (checked). The closest hit must be the first in the
/// file whatever the BVH visits first, in every precision's query (the native BVH of `f32`/`f64`,
/// the rounded one of MPFR). The BVH puts the small triangles (low box centroids) in its first
/// subtrees and, every entry being equal, tests them first: under the rule before ("the first
/// tested wins") the answer was one of the last in the file.
#[test]
fn ties_between_coplanar_triangles_go_to_the_first_in_file() {
    use raycheck::geometry::Ray;
    use raycheck::real::{Mp, Real};
    use raycheck::scene::{IntersectConfig, Scene};
    use raycheck::shapes::Formulation;

    fn check<R: Real>(loaded: &raycheck::scene::LoadedScene) {
        let config = IntersectConfig::default();
        let scene = Scene::<R>::build(loaded, config);
        let method = Formulation::Triangle(config.triangle);
        let mut decided = 0;
        for i in 0..64 {
            let (x, y) = (
                0.05 + 0.0125 * f64::from(i % 8),
                0.05 + 0.0125 * f64::from(i / 8),
            );
            let d = [
                0.0625 * f64::from(1 + i % 3),
                0.03125 * f64::from(i % 5),
                -1.0,
            ];
            let ray = Ray::<R>::from_f64([x, y, 1.0], d);
            let (t_min, t_max) = (R::zero(), R::infinity());
            let alone: Vec<R> = scene
                .prims
                .iter()
                .map(|p| {
                    let h = p.shape.intersect(method, &ray, &t_min, &t_max);
                    h.unwrap_or_else(|| panic!("[{}] ray {i} misses a triangle", R::NAME))
                        .t
                })
                .collect();
            if alone.iter().any(|t| *t != alone[0]) {
                continue;
            }
            decided += 1;
            let h = scene.closest(&ray, &t_min, &t_max, None).expect("a hit");
            assert_eq!(
                h.prim,
                0,
                "[{}] ray {i}: the tie went to a later triangle",
                R::NAME
            );
        }
        assert!(decided >= 32, "[{}] only {decided} rays tie", R::NAME);
    }

    let shapes: String = (0..12)
        .map(|k| {
            let leg = f64::from(1u32 << (11 - k));
            format!(
                "[[shapes]]\ntype = \"triangle\"\nvertices = [[0.0, 0.0, 0.0], [{leg:.1}, 0.0, 0.0], [0.0, {leg:.1}, 0.0]]\nmaterial = \"white\"\n"
            )
        })
        .collect();
    let loaded = parse(&with_camera(&shapes)).expect("scene");
    check::<f32>(&loaded);
    check::<f64>(&loaded);
    check::<Mp<53>>(&loaded);
    check::<Mp<256>>(&loaded);
}
