//! Phong and Blinn–Phong against closed forms: a sphere under one point light, rendered by
//! raycheck's `whitted` at the pixel centres, against the radiance computed here per pixel from
//! the camera model and the analytic ray–sphere hit in f64 — nothing of the renderer is reused
//! (not its camera, intersector, BRDF or normalisation). One test body, instantiated per precision.

use std::f64::consts::PI;
use std::path::Path;

use raycheck::real::Precision;
use raycheck::render::{render_loaded, IntegratorKind, RenderOptions};
use raycheck::scene::{parse_scene, IntersectConfig};

const W: u32 = 64;
const H: u32 = 48;
const CENTER: [f64; 3] = [0.25, 0.5, -0.5];
const RADIUS: f64 = 1.0;
const LIGHT: [f64; 3] = [2.0, 3.0, 2.5];
const INTENSITY: [f64; 3] = [20.0, 16.0, 12.0];
const ALBEDO: [f64; 3] = [0.5, 0.3, 0.2];
const SPECULAR: [f64; 3] = [0.4, 0.4, 0.4];
const EYE: [f64; 3] = [0.0, 1.0, 4.0];
const TARGET: [f64; 3] = [0.25, 0.5, -0.5];
const UP: [f64; 3] = [0.0, 1.0, 0.0];
const FOV: f64 = 40.0;

/// Which lobe the closed form uses.
#[derive(Clone, Copy, Debug)]
enum Lobe {
    /// `ks·(n+2)/(2π)·max(0, r·wo)ⁿ`, r the mirror direction of wi.
    Phong,
    /// `ks·(n+2)(n+4)/(8π(2^(−n/2)+n))·max(0, n·h)ⁿ`, h the half vector.
    BlinnPhong,
}

fn scene_text(material: &str, exponent: f64, specular_scale: f64) -> String {
    let v = |a: [f64; 3]| format!("[{:?}, {:?}, {:?}]", a[0], a[1], a[2]);
    format!(
        "[camera]\norigin = {}\ntarget = {}\nup = {}\nfov = {FOV:?}\nwidth = {W}\nheight = {H}\n\n\
         [materials.m]\ntype = \"{material}\"\nalbedo = {}\nspecular = {}\nexponent = {exponent:?}\n\n\
         [[shapes]]\ntype = \"sphere\"\ncenter = {}\nradius = {RADIUS:?}\nmaterial = \"m\"\n\n\
         [[lights]]\ntype = \"point\"\nposition = {}\nintensity = {}\n",
        v(EYE),
        v(TARGET),
        v(UP),
        v(ALBEDO),
        v(SPECULAR.map(|k| k * specular_scale)),
        v(CENTER),
        v(LIGHT),
        v(INTENSITY)
    )
}

// Small f64 vector helpers, so the closed form shares no code with the renderer.
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn mul(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    mul(a, 1.0 / dot(a, a).sqrt())
}

/// The closed-form radiance at pixel (x, y), or `None` where the pixel is within `margin`
/// (relative to the radius) of the silhouette, where hit/miss may legitimately differ.
fn closed_form(lobe: Lobe, exponent: f64, x: u32, y: u32, margin: f64) -> Option<[f64; 3]> {
    // Step 1: the pinhole ray through the pixel centre (fov across the width, row 0 at the top).
    let f = unit(sub(TARGET, EYE));
    let r = unit(cross(f, UP));
    let u = cross(r, f);
    let t = (FOV.to_radians() / 2.0).tan();
    let sx = (2.0 * (f64::from(x) + 0.5) / f64::from(W) - 1.0) * t;
    let sy = (1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(H)) * t * f64::from(H) / f64::from(W);
    let d = unit(add(add(f, mul(r, sx)), mul(u, sy)));
    // Step 2: the ray–sphere hit: |o + t d − c|² = R², the near root; the squared distance of
    // the ray from the centre decides the silhouette margin.
    let oc = sub(EYE, CENTER);
    let b = dot(oc, d);
    let dist2 = dot(oc, oc) - b * b;
    let r2 = RADIUS * RADIUS;
    if (dist2 - r2).abs() < margin * r2 {
        return None;
    }
    if dist2 > r2 {
        return Some([0.0; 3]);
    }
    let th = -b - (r2 - dist2).sqrt();
    let p = add(EYE, mul(d, th));
    let n = unit(sub(p, CENTER));
    // Step 3: the point light: unit direction, inverse-square falloff, cosine (a convex sphere
    // alone cannot shadow a point that faces the light).
    let to = sub(LIGHT, p);
    let dl2 = dot(to, to);
    let wi = mul(to, 1.0 / dl2.sqrt());
    let cos = dot(n, wi);
    if cos <= 0.0 {
        return Some([0.0; 3]);
    }
    let wo = mul(d, -1.0);
    // Step 4: the lobe and its normalisation, written out here from the documented formulas.
    let lobe_value = match lobe {
        Lobe::Phong => {
            let refl = sub(mul(n, 2.0 * dot(wi, n)), wi);
            (exponent + 2.0) / (2.0 * PI) * dot(refl, wo).max(0.0).powf(exponent)
        }
        Lobe::BlinnPhong => {
            let h = unit(add(wi, wo));
            let k = (exponent + 2.0) * (exponent + 4.0)
                / (8.0 * PI * (2f64.powf(-exponent / 2.0) + exponent));
            k * dot(n, h).max(0.0).powf(exponent)
        }
    };
    let mut out = [0.0; 3];
    for c in 0..3 {
        let brdf = ALBEDO[c] / PI + SPECULAR[c] * lobe_value;
        out[c] = brdf * INTENSITY[c] * cos / dl2;
    }
    Some(out)
}

/// Renders the scene with `material` in `precision` and returns the largest error over the pixels
/// off the silhouette, relative to the channel's largest closed-form value in the image (near
/// the terminator the radiance goes to 0 while the error of the hit point's cosine does not, so
/// a per-pixel relative error would measure only how close a pixel centre falls to it), and
/// the number of pixels compared.
fn max_rel_error(material: &str, lobe: Lobe, exponent: f64, precision: Precision) -> (f64, usize) {
    max_rel_error_scaled(material, lobe, exponent, precision, 1.0)
}

/// [`max_rel_error`] with the scene's specular reflectance scaled by `specular_scale` (the
/// closed form keeps the unscaled one).
fn max_rel_error_scaled(
    material: &str,
    lobe: Lobe,
    exponent: f64,
    precision: Precision,
    specular_scale: f64,
) -> (f64, usize) {
    let text = scene_text(material, exponent, specular_scale);
    let scene = parse_scene(&text, Path::new("<shading test>")).unwrap();
    let opts = RenderOptions {
        integrator: IntegratorKind::Whitted,
        spp: 1,
        ..RenderOptions::default()
    };
    let img = render_loaded(&scene, precision, IntersectConfig::default(), &opts)
        .output
        .image;
    let ch: Vec<&[f64]> = ["R", "G", "B"]
        .iter()
        .map(|c| img.channel(c).unwrap())
        .collect();
    let mut pixels = Vec::new();
    let mut peak = [0f64; 3];
    for y in 0..H {
        for x in 0..W {
            if let Some(want) = closed_form(lobe, exponent, x, y, 1e-3) {
                for c in 0..3 {
                    peak[c] = peak[c].max(want[c]);
                }
                pixels.push(((y * W + x) as usize, x, y, want));
            }
        }
    }
    let mut worst = 0f64;
    for (i, x, y, want) in &pixels {
        for c in 0..3 {
            let got = ch[c][*i];
            let e = (got - want[c]).abs() / peak[c];
            assert!(
                e.is_finite(),
                "pixel ({x}, {y}) channel {c}: {got} vs {want:?}"
            );
            worst = worst.max(e);
        }
    }
    (worst, pixels.len())
}

/// The accepted error (relative to the peak) in `precision`: the hit point and normal carry a few
/// units of roundoff u, which the lobe's power n amplifies (d(cⁿ)/cⁿ = n·dc/c); the lobe itself is
/// evaluated in f64 (radiometry is f64 for every precision), so u is at least 2⁻⁵³; plus the f64
/// radiance sums and the f64 closed form (2⁻⁴⁴ covers both with room): (64 + 8n)·max(u, 2⁻⁵³) +
/// 2⁻⁴⁴. The image keeps f64 values, so nothing hides behind an f32 rounding. Measured: Mp<64>
/// 8.8e-14 at n = 200 (tolerance 1.9e-13).
fn tolerance(precision: Precision, exponent: f64) -> f64 {
    let u = 2f64.powi(-(precision.bits() as i32)).max(2f64.powi(-53));
    (64.0 + 8.0 * exponent) * u + 2f64.powi(-44)
}

fn check_closed_form(precision: Precision) {
    for (material, lobe) in [("phong", Lobe::Phong), ("blinn_phong", Lobe::BlinnPhong)] {
        for exponent in [1.0, 10.0, 50.0, 200.0] {
            let (e, n) = max_rel_error(material, lobe, exponent, precision);
            let tol = tolerance(precision, exponent);
            println!(
                "{} {material} n = {exponent}: max rel error {e:.3e} over {n} pixels (tolerance {tol:.3e})",
                precision.name()
            );
            assert!(n > 1000, "too few pixels compared: {n}");
            assert!(
                e <= tol,
                "{material} n = {exponent} in {}: {e:e} > {tol:e}",
                precision.name()
            );
        }
    }
}

macro_rules! closed_form_tests {
    ($($name:ident: $p:expr;)*) => {$(
        #[test]
        fn $name() {
            check_closed_form($p);
        }
    )*};
}

closed_form_tests! {
    phong_and_blinn_phong_match_the_closed_form_f32: Precision::F32;
    phong_and_blinn_phong_match_the_closed_form_f64: Precision::F64;
    phong_and_blinn_phong_match_the_closed_form_mp64: Precision::Mp(64);
}

/// The check can fail: each material's render is far from the other lobe's closed form, and
/// Blinn–Phong with the approximate (n+8)/(8π) normalisation or a specular 1 % high is far
/// outside the tolerance.
#[test]
fn the_closed_form_check_rejects_the_wrong_lobe() {
    for exponent in [10.0, 50.0] {
        let tol = tolerance(Precision::F64, exponent);
        let (e, _) = max_rel_error("phong", Lobe::BlinnPhong, exponent, Precision::F64);
        println!("phong render vs Blinn–Phong closed form, n = {exponent}: {e:.3e}");
        assert!(e > 1e3 * tol, "{e}");
        let (e, _) = max_rel_error("blinn_phong", Lobe::Phong, exponent, Precision::F64);
        println!("blinn_phong render vs Phong closed form, n = {exponent}: {e:.3e}");
        assert!(e > 1e3 * tol, "{e}");
    }
    // Blinn–Phong rendered with the common approximate normalisation (n+8)/(8π) instead of the
    // exact one (3 % high at n = 50) — the same as scaling its specular reflectance by
    // k_approx/k_blinn — and a specular 1 % high: both must fail against the correct closed
    // form, in f32 and f64.
    for precision in [Precision::F32, Precision::F64] {
        let n = 50.0;
        let k_blinn = (n + 2.0) * (n + 4.0) / (8.0 * PI * (2f64.powf(-n / 2.0) + n));
        let k_approx = (n + 8.0) / (8.0 * PI);
        let tol = tolerance(precision, n);
        for (what, scale) in [
            ("(n+8)/(8π) normalisation", k_approx / k_blinn),
            ("specular +1 %", 1.01),
        ] {
            let (e, _) = max_rel_error_scaled("blinn_phong", Lobe::BlinnPhong, n, precision, scale);
            println!(
                "{} blinn_phong with {what}, n = {n}: {e:.3e} (tolerance {tol:.3e})",
                precision.name()
            );
            assert!(e > 10.0 * tol, "{what}: {e}");
        }
    }
}

/// The normalisation convention itself: with the view along the normal, the lobe's
/// cosine-weighted hemispherical integral is 1 for both models (midpoint rule in θ).
#[test]
fn both_lobes_integrate_to_one_at_normal_incidence() {
    for n in [1.0, 10.0, 50.0, 200.0] {
        let steps = 200_000;
        let (mut phong, mut blinn) = (0.0, 0.0);
        for i in 0..steps {
            let th = (f64::from(i) + 0.5) / f64::from(steps) * PI / 2.0;
            let dw = 2.0 * PI * th.sin() * (PI / 2.0 / f64::from(steps));
            phong += (n + 2.0) / (2.0 * PI) * th.cos().powf(n) * th.cos() * dw;
            let k = (n + 2.0) * (n + 4.0) / (8.0 * PI * (2f64.powf(-n / 2.0) + n));
            blinn += k * (th / 2.0).cos().powf(n) * th.cos() * dw;
        }
        println!("n = {n}: Phong {phong:.9}, Blinn–Phong {blinn:.9}");
        assert!((phong - 1.0).abs() < 1e-6, "{phong}");
        assert!((blinn - 1.0).abs() < 1e-6, "{blinn}");
    }
}

/// Bad `blinn_phong` input is an error naming the file, line and field, never a panic.
#[test]
fn bad_blinn_phong_input_names_the_field() {
    let good = scene_text("blinn_phong", 10.0, 1.0);
    for (from, to, field) in [
        ("exponent = 10.0", "exponent = -1.0", "materials.m.exponent"),
        (
            "specular = [0.4, 0.4, 0.4]",
            "specular = [0.4, 1.5, 0.4]",
            "materials.m.specular",
        ),
        ("exponent = 10.0", "exponent = nan", "materials.m.exponent"),
    ] {
        assert!(good.contains(from), "{from}");
        let text = good.replace(from, to);
        let err = parse_scene(&text, Path::new("bad.toml"))
            .unwrap_err()
            .to_string();
        println!("{to}: {err}");
        assert!(err.contains("bad.toml") && err.contains(field), "{err}");
    }
    // A missing field is a syntax error naming the file and the field.
    let text = good.replace("exponent = 10.0\n", "");
    let err = parse_scene(&text, Path::new("bad.toml"))
        .unwrap_err()
        .to_string();
    println!("missing exponent: {err}");
    assert!(
        err.contains("bad.toml") && err.contains("exponent"),
        "{err}"
    );
}
