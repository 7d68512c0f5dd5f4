//! The parser targets: `scene` (any UTF-8 text into `parse_scene`: no panic, accepted values
//! valid, the scene builds and traces) and `obj` (any text into `parse_obj`: no panic, finite
//! triangles).

use std::path::Path;

use crate::real::Real;

/// True when a scene text may name a `mesh` (and so make the parser open a file): the word
/// appears literally, or a backslash could spell it through a TOML escape (`\u006d…`, a
/// line-ending backslash inside a multi-line string). Such inputs are skipped, so the fuzzer never
/// reads files.
#[must_use]
pub fn may_name_mesh(text: &str) -> bool {
    text.contains('\\') || text.to_ascii_lowercase().contains("mesh")
}

/// The `scene` target: `parse_scene` never panics, and a scene it accepts is usable:
/// - `scene-no-panic`: any UTF-8 text gives `Ok` or `Err`;
/// - `scene-values-valid`: every accepted coordinate is finite and within `MAX_COORDINATE`, every
///   radius positive, the resolution within `1..=MAX_RESOLUTION`, material and area-light indices
///   in range (what the validator promises the renderer);
/// - `scene-builds`: the scene builds in `f64` and `f32` (BVH included) and the camera's centre
///   and corner rays trace through `closest` and `occluded` without panicking, every hit in range.
///
/// Inputs that could name a mesh are skipped ([`may_name_mesh`]); `dir` is the folder the file
/// "lives" in (the fuzz target gives it an empty temporary folder as a second guard).
pub fn check_scene(text: &str, dir: &Path) {
    use crate::scene::{parse_scene, Geometry, LightSpec, MAX_COORDINATE, MAX_RESOLUTION};
    if may_name_mesh(text) {
        return;
    }
    let Ok(scene) = parse_scene(text, &dir.join("fuzz.toml")) else {
        return;
    };
    let fin = |x: f64| x.is_finite() && x.abs() <= MAX_COORDINATE;
    let fin3 = |v: &[f64; 3]| v.iter().all(|x| fin(*x));
    let cam = &scene.camera;
    assert!(
        fin3(&cam.origin) && fin3(&cam.target) && fin3(&cam.up),
        "check `scene-values-valid` failed: camera {cam:?}"
    );
    assert!(
        (1..=MAX_RESOLUTION).contains(&cam.width) && (1..=MAX_RESOLUTION).contains(&cam.height),
        "check `scene-values-valid` failed: resolution {}×{}",
        cam.width,
        cam.height
    );
    for s in &scene.shapes {
        assert!(
            s.material < scene.materials.len(),
            "check `scene-values-valid` failed: material index {} of {}",
            s.material,
            scene.materials.len()
        );
        let ok = match &s.geometry {
            Geometry::Sphere { center, radius } => fin3(center) && fin(*radius) && *radius > 0.0,
            Geometry::Plane { point, normal } => fin3(point) && fin3(normal),
            Geometry::Disc {
                center,
                normal,
                radius,
            } => fin3(center) && fin3(normal) && fin(*radius) && *radius > 0.0,
            Geometry::Triangles(ts) => ts.iter().all(|t| t.iter().all(fin3)),
            Geometry::Box { min, max } => fin3(min) && fin3(max),
            Geometry::Quadric {
                coefficients,
                origin,
                min,
                max,
            } => {
                coefficients.iter().all(|x| x.is_finite()) && fin3(origin) && fin3(min) && fin3(max)
            }
        };
        assert!(ok, "check `scene-values-valid` failed: shape {s:?}");
    }
    for l in &scene.lights {
        if let LightSpec::Area { shape, .. } = l {
            assert!(
                *shape < scene.shapes.len(),
                "check `scene-values-valid` failed: area light on shape {shape} of {}",
                scene.shapes.len()
            );
        }
    }
    trace_scene::<f64>(&scene);
    trace_scene::<f32>(&scene);
}

/// Builds the scene in `R` and traces the camera's centre and corner rays (`scene-builds`).
pub(crate) fn trace_scene<R: Real>(spec: &crate::scene::LoadedScene) {
    use crate::scene::{IntersectConfig, Scene};
    let scene = Scene::<R>::build(spec, IntersectConfig::default());
    let (w, h) = (spec.camera.width, spec.camera.height);
    let t_min = R::zero();
    let t_max = R::infinity();
    for (x, y) in [(w / 2, h / 2), (0, 0), (w - 1, h - 1)] {
        let ray = scene.camera.pixel_center_ray(x, y);
        if let Some(hit) = scene.closest(&ray, &t_min, &t_max, None) {
            assert!(
                hit.hit.t > t_min && hit.hit.t < t_max,
                "check `scene-builds` failed: scene hit t = {:?} out of range",
                hit.hit.t
            );
            assert!(
                (hit.prim as usize) < scene.prims.len(),
                "check `scene-builds` failed: prim {} of {}",
                hit.prim,
                scene.prims.len()
            );
        }
        let _ = scene.occluded(&ray, &t_min, &t_max, None);
    }
}

/// The `obj` target: `parse_obj` never panics (`obj-no-panic`), and every triangle it returns has
/// finite coordinates (`obj-finite`: the pre-pass promises to reject `nan`/`inf`, which `tobj`
/// would accept as floats).
pub fn check_obj(text: &str) {
    let Ok(mesh) = crate::scene::obj::parse_obj(text, Path::new("fuzz.obj")) else {
        return;
    };
    assert!(
        !mesh.triangles.is_empty(),
        "check `obj-finite` failed: Ok with no triangles"
    );
    for (i, t) in mesh.triangles.iter().enumerate() {
        assert!(
            t.iter().flatten().all(|x| x.is_finite()),
            "check `obj-finite` failed: triangle {i} = {t:?}"
        );
    }
}
