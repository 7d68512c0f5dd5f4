//! raycheck's pinhole camera produces Mitsuba 3's rays.
//!
//! `reference/camera/mitsuba_rays.json` holds, for several camera set-ups, the origins and unit
//! directions that Mitsuba 3's `perspective` sensor (`fov_axis = "x"`, `look_at`) generated at pixel
//! centres, written by the reference generator (`reference/generate.py`); no Mitsuba is needed here.
//! Mitsuba computes in `f32`, so directions agree to a few 1e-7.

use raycheck::real::{Mp, Real};
use raycheck::scene::{Camera, CameraSpec};
use serde_json::Value;

fn arr3(v: &Value) -> [f64; 3] {
    let a = v.as_array().expect("array");
    [
        a[0].as_f64().unwrap(),
        a[1].as_f64().unwrap(),
        a[2].as_f64().unwrap(),
    ]
}

fn check<R: Real>(tolerance: f64) -> usize {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/reference/camera/mitsuba_rays.json"
    );
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let json: Value = serde_json::from_str(&text).unwrap();
    let mut n = 0;
    for setup in json["setups"].as_array().unwrap() {
        let c = &setup["camera"];
        let spec = CameraSpec {
            origin: arr3(&c["origin"]),
            target: arr3(&c["target"]),
            up: arr3(&c["up"]),
            fov: c["fov"].as_f64().unwrap(),
            width: c["width"].as_u64().unwrap() as u32,
            height: c["height"].as_u64().unwrap() as u32,
        };
        let cam = Camera::<R>::new(&spec);
        for r in setup["rays"].as_array().unwrap() {
            let film = arr3(&serde_json::json!([r["film"][0], r["film"][1], 0.0]));
            let ray = cam.ray(
                film[0] * f64::from(spec.width),
                film[1] * f64::from(spec.height),
            );
            let want = arr3(&r["direction"]);
            let got = ray.d.to_f64();
            let err = (0..3).map(|i| (got[i] - want[i]).abs()).fold(0.0, f64::max);
            assert!(
                err < tolerance,
                "{} pixel {}: raycheck {got:?}, Mitsuba {want:?} (error {err:e})",
                setup["name"],
                r["pixel"]
            );
            // Mitsuba stores the origin in f32.
            let o = arr3(&r["origin"]);
            for (got, want) in ray.o.to_f64().iter().zip(o) {
                assert!((got - want).abs() <= 1e-6 * want.abs().max(1.0));
            }
            n += 1;
        }
    }
    n
}

#[test]
fn camera_matches_mitsuba_f64() {
    assert!(check::<f64>(1e-6) >= 15);
}

#[test]
fn camera_matches_mitsuba_f32() {
    assert!(check::<f32>(2e-6) >= 15);
}

#[test]
fn camera_matches_mitsuba_mp113() {
    assert!(check::<Mp<113>>(1e-6) >= 15);
}

/// A deliberately wrong convention (fov across the height) is caught: the test can fail.
#[test]
fn wrong_fov_axis_is_detected() {
    let spec = CameraSpec {
        origin: [0.0, 1.0, 5.0],
        target: [0.0, 0.5, 0.0],
        up: [0.0, 1.0, 0.0],
        fov: 40.0,
        width: 128,
        height: 96,
    };
    let right = Camera::<f64>::new(&spec).pixel_center_ray(0, 0).d.to_f64();
    let wrong_spec = CameraSpec {
        fov: 2.0
            * ((20f64.to_radians().tan()) * 128.0 / 96.0)
                .atan()
                .to_degrees(),
        ..spec
    };
    let wrong = Camera::<f64>::new(&wrong_spec)
        .pixel_center_ray(0, 0)
        .d
        .to_f64();
    assert!((right[0] - wrong[0]).abs() > 1e-3);
}

/// A camera whose public `width`/`height` change after it is built gives the rays of a camera
/// built at the new size, bit for bit (its per-ray constants are rounded for the size it was
/// built with and must not go stale), in f32 and in MPFR.
fn resized_camera_is_a_new_camera<R: Real>() {
    let spec = |width, height| CameraSpec {
        origin: [0.3, 1.1, 4.7],
        target: [0.0, 0.4, 0.0],
        up: [0.0, 1.0, 0.0],
        fov: 37.0,
        width,
        height,
    };
    let mut cam = Camera::<R>::new(&spec(40, 30));
    cam.width = 97;
    cam.height = 61;
    let fresh = Camera::<R>::new(&spec(97, 61));
    for (x, y) in [(0, 0), (96, 60), (13, 47), (50, 2)] {
        let (a, b) = (cam.pixel_center_ray(x, y), fresh.pixel_center_ray(x, y));
        assert!(a.d == b.d && a.o == b.o, "{} ({x}, {y})", R::NAME);
    }
}

#[test]
fn resized_camera_is_a_new_camera_f32_mp53() {
    resized_camera_is_a_new_camera::<f32>();
    resized_camera_is_a_new_camera::<Mp<53>>();
}
