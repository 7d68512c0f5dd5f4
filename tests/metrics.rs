//! Metrics on hand-checkable inputs, the Z-test's calibration, AOV metrics on crafted images,
//! idiff semantics, heatmaps, `raycheck compare`, and FLIP against NVIDIA's `flip-evaluator`.

use std::fs;
use std::path::{Path, PathBuf};

use clap::Parser;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use raycheck::cli::compare::{compare, format_report, run_compare_code, CompareArgs};
use raycheck::image::tonemap::tonemap_rgb8;
use raycheck::image::{
    read_png, srgb_decode, srgb_encode, write_exr, write_npz, write_png_bytes, Image, Storage,
};
use raycheck::metrics::aov::{
    angle_degrees, aov_metrics, silhouette_mask, ulp_distance, ulp_distance_f32, ulp_distance_f64,
};
use raycheck::metrics::flip::{flip_ldr, flip_srgb8, DEFAULT_PPD};
use raycheck::metrics::heatmap::{
    heatmap_rgb8, magma, write_heatmap, HeatmapScale, NON_FINITE_COLOUR,
};
use raycheck::metrics::idiff::{idiff, IdiffThresholds};
use raycheck::metrics::pixel::{mse, pixel_metrics, psnr, relmse, rmse, RELMSE_EPSILON};
use raycheck::metrics::ssim::{ssim, ssim_luma};
use raycheck::metrics::stats::quantile_nearest_rank;
use raycheck::metrics::ztest::{
    erfc, mitsuba_z_test, sidak_alpha, two_sided_p, z_test, ZTestOptions,
};
use raycheck::metrics::{MetricError, Side, Verdict};

// ---------------------------------------------------------------------------------------------
// Helpers

/// A fresh scratch folder.
fn scratch(name: &str) -> PathBuf {
    let base = std::env::var_os("CARGO_TARGET_TMPDIR")
        .map_or_else(std::env::temp_dir, PathBuf::from)
        .join("metrics")
        .join(name);
    let _ = fs::remove_dir_all(&base);
    fs::create_dir_all(&base).unwrap();
    base
}

/// The committed test data folder.
fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/metrics")
}

/// f32 values widened (exactly) to the f64 planes of an [`Image`].
fn wide(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| f64::from(x)).collect()
}

fn names(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| (*s).to_string()).collect()
}

/// An RGB image from a per-pixel function.
fn rgb_image(w: usize, h: usize, f: impl Fn(usize, usize) -> [f32; 3]) -> Image {
    let mut planes = [vec![], vec![], vec![]];
    for y in 0..h {
        for x in 0..w {
            let v = f(x, y);
            for c in 0..3 {
                planes[c].push(v[c]);
            }
        }
    }
    // The test images hold f32 values, as images read from EXR do.
    let mut img = Image::with_storage(w, h, Storage::F32);
    let [r, g, b] = planes;
    img.set_channel("R", wide(&r));
    img.set_channel("G", wide(&g));
    img.set_channel("B", wide(&b));
    img
}

/// Applies `f` to every value of every channel.
fn map_values(img: &Image, mut f: impl FnMut(f32) -> f32) -> Image {
    let mut out = img.clone();
    for c in &mut out.channels {
        for v in &mut c.data {
            // The images hold f32 values (exact in f64): the cast is exact.
            *v = f64::from(f(*v as f32));
        }
    }
    out
}

/// A smooth "diffuse render": albedo × cosine falloff, values in about [0.04, 0.8].
fn diffuse_render(w: usize, h: usize, albedo: [f32; 3]) -> Image {
    rgb_image(w, h, |x, y| {
        let u = (x as f32 + 0.5) / w as f32 - 0.5;
        let v = (y as f32 + 0.5) / h as f32 - 0.5;
        let cos = (1.0 - 2.0 * (u * u + v * v)).max(0.05);
        albedo.map(|a| a * cos)
    })
}

/// Standard normal by Box–Muller.
fn normal(rng: &mut SmallRng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

// ---------------------------------------------------------------------------------------------
// Pixel metrics

#[test]
fn identical_images_have_zero_error_infinite_psnr_and_ssim_one() {
    let img = diffuse_render(32, 24, [0.8, 0.5, 0.2]);
    let ch = names(&["R", "G", "B"]);
    let m = pixel_metrics(&img, &img, &ch, RELMSE_EPSILON, 1.0).unwrap();
    assert_eq!(m.mse, 0.0);
    assert_eq!(m.rmse, 0.0);
    assert_eq!(m.relmse, 0.0);
    assert_eq!(m.max_abs_error, 0.0);
    assert_eq!(m.psnr_db, f64::INFINITY);
    assert_eq!(ssim_luma(&img, &img, 0.0).unwrap(), 1.0);
    let flip = flip_ldr(&img, &img, 0.0, DEFAULT_PPD).unwrap();
    assert_eq!(flip.mean, 0.0);
    assert_eq!(flip.max, 0.0);
    let r = idiff(&img, &img, &ch, IdiffThresholds::default()).unwrap();
    assert_eq!(r.verdict, Verdict::Pass);
    assert_eq!((r.fail_pixels, r.warn_pixels, r.max_error), (0, 0, 0.0));
}

#[test]
fn constant_offset_has_known_mse_and_psnr() {
    // b = 0.5 everywhere, a = b + 0.1: MSE = 0.01, RMSE = 0.1, PSNR(peak 1) = 20 dB,
    // relMSE = 0.01 / (0.25 + 0.01) = 0.0384615….
    let b = rgb_image(8, 8, |_, _| [0.5; 3]);
    let a = rgb_image(8, 8, |_, _| [0.6; 3]);
    let ch = names(&["R", "G", "B"]);
    let m = pixel_metrics(&a, &b, &ch, 1e-2, 1.0).unwrap();
    // 0.6f32 − 0.5f32 = 0.100000024: the tolerance covers f32 input rounding only.
    assert!((m.mse - 0.01).abs() < 1e-8, "{}", m.mse);
    assert!((m.rmse - 0.1).abs() < 1e-7, "{}", m.rmse);
    assert!((m.psnr_db - 20.0).abs() < 1e-5, "{}", m.psnr_db);
    assert!((m.relmse - 0.01 / 0.26).abs() < 1e-7, "{}", m.relmse);
    // PSNR for another peak: 10·log10(4 / 0.01) = 26.0206 dB.
    assert!((psnr(0.01, 2.0) - 26.020_599_913).abs() < 1e-8);
    assert!((m.max_abs_error - 0.1).abs() < 1e-7);
}

#[test]
fn slice_metrics_hand_values() {
    let a = [1.0f64, 2.0, 4.0];
    let b = [1.0f64, 1.0, 2.0];
    assert_eq!(mse(&a, &b), 5.0 / 3.0); // (0 + 1 + 4)/3
    assert_eq!(rmse(&a, &b), (5.0f64 / 3.0).sqrt());
    // relMSE with ε = 0: (0/1 + 1/1 + 4/4)/3 = 2/3.
    assert!((relmse(&a, &b, 0.0) - 2.0 / 3.0).abs() < 1e-15);
    assert!(mse(&[f64::NAN], &[0.0]).is_nan());
}

#[test]
fn relmse_threshold_flags_a_five_percent_albedo_change_but_not_noise() {
    let (w, h) = (64, 64);
    let reference = diffuse_render(w, h, [0.7, 0.5, 0.3]);
    // Unbiased noise of 1 % relative standard deviation (a converged-ish render).
    let mut rng = SmallRng::seed_from_u64(5);
    let noisy = map_values(&reference, |v| v * (1.0 + 0.01 * normal(&mut rng) as f32));
    // The same scene with every albedo 5 % higher.
    let brighter = diffuse_render(w, h, [0.7 * 1.05, 0.5 * 1.05, 0.3 * 1.05]);
    let ch = names(&["R", "G", "B"]);
    let noise = pixel_metrics(&noisy, &reference, &ch, RELMSE_EPSILON, 1.0).unwrap();
    let bias = pixel_metrics(&brighter, &reference, &ch, RELMSE_EPSILON, 1.0).unwrap();
    // relMSE of a relative error r is r²·b²/(b²+ε) ≤ r²: noise ≤ 1e-4, a 5 % change ≈ 2.5e-3·b²/(b²+ε).
    const LIMIT: f64 = 5e-4;
    assert!(noise.relmse < LIMIT / 2.0, "noise relMSE {}", noise.relmse);
    assert!(
        bias.relmse > 2.0 * LIMIT,
        "5 % albedo relMSE {}",
        bias.relmse
    );
}

// ---------------------------------------------------------------------------------------------
// SSIM

#[test]
fn ssim_hand_values() {
    // 1×1 images: the window is one pixel, σ = 0, SSIM = (2ab + C1)/(a² + b² + C1) = 0.8 for
    // a = 0.5, b = 0.25, C1 = 1e-4 (rounded: (0.25 + 1e-4)/(0.3125 + 1e-4)).
    let s = ssim(&[0.5], &[0.25], 1, 1, 1.0);
    assert!((s - 0.2501 / 0.3126).abs() < 1e-12, "{s}");
    // Constant 16×16 images: same formula in every window.
    let a = vec![0.6f32; 256];
    let b = vec![0.3f32; 256];
    let s = ssim(&a, &b, 16, 16, 1.0);
    let (x, y) = (0.6f32 as f64, 0.3f32 as f64);
    let want = (2.0 * x * y + 1e-4) / (x * x + y * y + 1e-4);
    assert!((s - want).abs() < 1e-9, "{s} vs {want}");
}

#[test]
fn ssim_drops_with_noise_and_is_symmetric() {
    let (w, h) = (48, 40);
    let mut rng = SmallRng::seed_from_u64(9);
    let texture: Vec<f32> = (0..w * h)
        .map(|i| 0.5 + 0.4 * ((i % w) as f32 * 0.7).sin() * ((i / w) as f32 * 0.45).cos())
        .collect();
    let little: Vec<f32> = texture
        .iter()
        .map(|v| v + 0.01 * normal(&mut rng) as f32)
        .collect();
    let lots: Vec<f32> = texture
        .iter()
        .map(|v| v + 0.1 * normal(&mut rng) as f32)
        .collect();
    let s_little = ssim(&little, &texture, w, h, 1.0);
    let s_lots = ssim(&lots, &texture, w, h, 1.0);
    assert!(s_little > 0.99 && s_little < 1.0, "{s_little}");
    assert!(s_lots < 0.95, "{s_lots} vs {s_little}");
    assert!((ssim(&texture, &lots, w, h, 1.0) - s_lots).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Z-test

#[test]
fn erfc_and_p_values_match_tables() {
    // Reference values of erfc (as tabulated in Abramowitz & Stegun 7.1; digits from C's
    // `erfc`), on both sides of the series / continued-fraction switch at 2.
    let table = [
        (0.0, 1.0),
        (0.1, 0.887_537_083_981_715_2),
        (0.5, 0.479_500_122_186_953_5),
        (1.0, 0.157_299_207_050_285_13),
        (1.999, 0.004_698_443_348_629_488),
        (2.0, 0.004_677_734_981_047_265),
        (3.0, 2.209_049_699_858_543_8e-5),
        (4.0, 1.541_725_790_028_002e-8),
        (5.0, 1.537_459_794_428_035_1e-12),
        (6.0, 2.151_973_671_249_891_6e-17),
        (-1.0, 1.842_700_792_949_715),
    ];
    for (x, want) in table {
        let got = erfc(x);
        assert!(
            ((got - want) / want).abs() < 1e-12,
            "erfc({x}) = {got:e}, want {want:e}"
        );
    }
    // Two-sided p of z = 1.959964 is 0.05; of z = 0 is 1.
    assert!((two_sided_p(1.959_963_984_540_054) - 0.05).abs() < 1e-12);
    assert!((two_sided_p(-1.959_963_984_540_054) - 0.05).abs() < 1e-12);
    assert_eq!(two_sided_p(0.0), 1.0);
    assert_eq!(two_sided_p(f64::NAN), 0.0);
}

#[test]
fn sidak_alpha_is_the_per_test_level() {
    // 1 − (1 − 0.01)^(1/n): n = 1 → 0.01; n = 4096 → 2.4537e-6.
    assert!((sidak_alpha(0.01, 1) - 0.01).abs() < 1e-17);
    let a = sidak_alpha(0.01, 4096);
    assert!(
        (a - (1.0 - 0.99f64.powf(1.0 / 4096.0))).abs() < 1e-15,
        "{a}"
    );
    assert!((1.0 - a).powi(4096) - 0.99 < 1e-12);
}

/// Mitsuba-like Monte Carlo setting: a per-pixel mean μ, per-sample σ = 0.5 μ, test rendered
/// with Mitsuba's budget of 2e6 samples over the image, reference at 32000 spp.
struct McSetting {
    w: usize,
    h: usize,
    mu: Vec<f32>,
    test_spp: f64,
    ref_spp: f64,
}

impl McSetting {
    fn new(w: usize, h: usize) -> Self {
        let mut rng = SmallRng::seed_from_u64(17);
        McSetting {
            w,
            h,
            mu: (0..3 * w * h).map(|_| 0.05 + rng.random::<f32>()).collect(),
            test_spp: (2_000_000 / (w * h)) as f64,
            ref_spp: 32_000.0,
        }
    }

    fn sigma(&self, i: usize) -> f64 {
        0.5 * f64::from(self.mu[i])
    }

    /// An image of pixel means drawn from N(bias·μ, σ²/spp), and its variance-of-mean image.
    fn render(&self, rng: &mut SmallRng, spp: f64, bias: f64) -> (Image, Image) {
        let n = self.w * self.h;
        let mut img = Image::new(self.w, self.h);
        let mut var = Image::new(self.w, self.h);
        for (c, name) in ["R", "G", "B"].iter().enumerate() {
            let mut mean = Vec::with_capacity(n);
            let mut v = Vec::with_capacity(n);
            for i in 0..n {
                let k = c * n + i;
                let sd = self.sigma(k) / spp.sqrt();
                mean.push(bias * f64::from(self.mu[k]) + sd * normal(rng));
                v.push(sd * sd);
            }
            img.set_channel(name, mean);
            var.set_channel(name, v);
        }
        (img, var)
    }
}

#[test]
fn z_test_false_failure_rate_on_unbiased_noise() {
    let setting = McSetting::new(32, 32);
    let ch = names(&["R", "G", "B"]);
    let mut rng = SmallRng::seed_from_u64(2024);
    const TRIALS: usize = 1000;
    let mut verdict_failures = 0usize;
    let mut any_rejection = 0usize;
    let (mut below_05, mut below_50, mut total) = (0usize, 0usize, 0usize);
    for _ in 0..TRIALS {
        let (img, var_img) = setting.render(&mut rng, setting.test_spp, 1.0);
        let (reference, var_ref) = setting.render(&mut rng, setting.ref_spp, 1.0);
        let r = z_test(
            &img,
            Some(&var_img),
            &reference,
            Some(&var_ref),
            &ch,
            ZTestOptions::default(),
        )
        .unwrap();
        if !r.passed {
            verdict_failures += 1;
        }
        if r.passed_tests < r.tests {
            any_rejection += 1;
        }
        for plane in &r.p_values {
            for &p in plane {
                below_05 += usize::from(p < 0.05);
                below_50 += usize::from(p < 0.5);
                total += 1;
            }
        }
    }
    // p-values of a correct test are uniform: P(p < 0.05) = 0.05, P(p < 0.5) = 0.5 (3.1e6
    // values: standard errors 1.2e-4 and 2.8e-4).
    let f05 = below_05 as f64 / total as f64;
    let f50 = below_50 as f64 / total as f64;
    assert!((f05 - 0.05).abs() < 1.5e-3, "P(p < 0.05) = {f05}");
    assert!((f50 - 0.5).abs() < 3e-3, "P(p < 0.5) = {f50}");
    // Šidák over N pixels with 3 channels: P(some test rejects) = 1 − 0.99³ = 2.97 %
    // (binomial standard error over 1000 trials: 0.54 %).
    let rate_any = any_rejection as f64 / TRIALS as f64;
    assert!(
        (rate_any - 0.0297).abs() < 0.018,
        "P(any rejection) = {rate_any}"
    );
    // The verdict needs 0.25 % of the tests to fail: unbiased noise never gets there.
    println!(
        "Z-test on unbiased noise: {verdict_failures}/{TRIALS} verdict failures, \
         {any_rejection}/{TRIALS} trials with a rejected test, P(p<0.05) = {f05:.5}"
    );
    assert_eq!(verdict_failures, 0, "false verdict failures");
}

#[test]
fn z_test_fails_a_five_percent_bias() {
    let setting = McSetting::new(32, 32);
    let ch = names(&["R", "G", "B"]);
    let mut rng = SmallRng::seed_from_u64(7);
    for trial in 0..20 {
        let (img, var_img) = setting.render(&mut rng, setting.test_spp, 1.05);
        let (reference, var_ref) = setting.render(&mut rng, setting.ref_spp, 1.0);
        let r = z_test(
            &img,
            Some(&var_img),
            &reference,
            Some(&var_ref),
            &ch,
            ZTestOptions::default(),
        )
        .unwrap();
        assert!(
            !r.passed,
            "trial {trial}: +5 % bias passed ({} of tests)",
            r.pass_fraction
        );
        assert!(r.pass_fraction < 0.9, "trial {trial}: {}", r.pass_fraction);
    }
}

#[test]
fn mitsuba_z_test_reproduces_test_renders_statistic() {
    // One pixel, one channel: img 0.6, ref 0.5, per-sample variance 0.25, spp 100:
    // z = |0.6 − 0.5|·√(100/0.25) = 2, p = erfc(2/√2) = 0.0455003.
    let mut img = Image::new(1, 1);
    img.set_channel("R", vec![0.6]);
    let mut reference = Image::new(1, 1);
    reference.set_channel("R", vec![0.5]);
    let mut var = Image::new(1, 1);
    var.set_channel("R", vec![0.25]);
    let ch = names(&["R"]);
    let r = mitsuba_z_test(&img, 100, &reference, &var, &ch).unwrap();
    // (The tolerance covers the f32 inputs: 0.6f32 − 0.5 = 0.10000002.)
    assert!((r.z[0][0] - 2.0).abs() < 1e-6, "{}", r.z[0][0]);
    assert!((r.p_values[0][0] - 0.045_500_263_896_358_4).abs() < 1e-6);
    // One pixel: α_px = 0.01, p > α: pass.
    assert!(r.passed);
    // Mitsuba floors the per-sample variance at 1e-4: zero variance is not infinite z.
    var.set_channel("R", vec![0.0]);
    let r = mitsuba_z_test(&img, 100, &reference, &var, &ch).unwrap();
    let z_floor = (0.6f32 as f64 - 0.5) / (1e-4f32 as f64 / 100.0).sqrt();
    assert!(
        (r.z[0][0] - z_floor).abs() < 1e-6 * z_floor,
        "{}",
        r.z[0][0]
    );
    assert!(!r.passed);
}

#[test]
fn z_test_input_errors() {
    let img = rgb_image(2, 2, |_, _| [0.5; 3]);
    let ch = names(&["R", "G", "B"]);
    let e = z_test(&img, None, &img, None, &ch, ZTestOptions::default()).unwrap_err();
    assert!(matches!(e, MetricError::Invalid(_)));
    let mut var = Image::new(2, 2);
    var.set_channel("R", vec![0.0; 4]);
    let e = z_test(&img, Some(&var), &img, None, &ch, ZTestOptions::default()).unwrap_err();
    assert!(
        matches!(&e, MetricError::MissingChannel { side: Side::VarianceA, channel, .. } if channel == "G"),
        "{e:?}"
    );
    // Zero variance: equal values pass, different values fail.
    let mut zero = rgb_image(2, 2, |_, _| [0.0; 3]);
    let r = z_test(&img, Some(&zero), &img, None, &ch, ZTestOptions::default()).unwrap();
    assert!(r.passed && r.max_abs_z == 0.0);
    zero.channels[0].data[0] = -1e-9; // rounding in m2 − m1² counts as 0
    let other = rgb_image(2, 2, |x, _| [0.5 + x as f32; 3]);
    let r = z_test(
        &other,
        Some(&zero),
        &img,
        None,
        &ch,
        ZTestOptions::default(),
    )
    .unwrap();
    assert!(!r.passed && r.max_abs_z.is_infinite());
}

// ---------------------------------------------------------------------------------------------
// AOV metrics

/// An 8×8 AOV image: a square of shape 0 (prim = column) on a background miss, normal +z,
/// t = 2 + x/8.
fn aov_image() -> Image {
    let (w, h) = (8, 8);
    let mut mask = vec![0.0; w * h];
    let mut t = vec![f32::INFINITY; w * h];
    let (nx, ny, mut nz) = (vec![0.0; w * h], vec![0.0; w * h], vec![0.0; w * h]);
    let mut shape = vec![-1.0; w * h];
    let mut prim = vec![-1.0; w * h];
    for y in 2..6 {
        for x in 2..6 {
            let i = y * w + x;
            mask[i] = 1.0;
            t[i] = 2.0 + x as f32 / 8.0;
            nz[i] = 1.0;
            shape[i] = 0.0;
            prim[i] = x as f32;
        }
    }
    // f32 values, as an AOV EXR holds: `t` is compared in f32 ULPs.
    let mut img = Image::with_storage(w, h, Storage::F32);
    for (name, data) in [
        ("mask", mask),
        ("t", t),
        ("N.X", nx),
        ("N.Y", ny),
        ("N.Z", nz),
        ("shape", shape),
        ("prim", prim),
    ] {
        img.set_channel(name, wide(&data));
    }
    img
}

fn set(img: &mut Image, channel: &str, i: usize, v: f32) {
    let c = img.channels.iter_mut().find(|c| c.name == channel).unwrap();
    c.data[i] = f64::from(v);
}

#[test]
fn aov_identical_images_agree_exactly() {
    let img = aov_image();
    let m = aov_metrics(&img, &img, None).unwrap();
    assert_eq!(m.pixels_compared, 64);
    assert_eq!(m.mask_mismatches, 0);
    assert_eq!(m.hit_in_both, 16);
    assert_eq!(m.t_ulp.as_ref().unwrap().max, 0.0);
    assert_eq!(m.normal_degrees.as_ref().unwrap().max, 0.0);
    assert_eq!((m.shape_mismatches, m.prim_mismatches), (Some(0), Some(0)));
}

#[test]
fn aov_crafted_errors_are_measured() {
    let reference = aov_image();
    let mut test = reference.clone();
    // Pixel (3, 3): t off by 2 ulp.
    let i_t = 3 * 8 + 3;
    // The image holds f32 values: the cast is exact.
    let t0 = reference.channel("t").unwrap()[i_t] as f32;
    set(&mut test, "t", i_t, f32::from_bits(t0.to_bits() + 2));
    // Pixel (4, 4): the normal rotated by 1° about x.
    let i_n = 4 * 8 + 4;
    let r = 1.0f32.to_radians();
    set(&mut test, "N.Y", i_n, -r.sin());
    set(&mut test, "N.Z", i_n, r.cos());
    // Pixel (0, 0): a false hit (mask flipped) — a background pixel, not a silhouette.
    set(&mut test, "mask", 0, 1.0);
    // Pixel (4, 3): another primitive of the same shape.
    set(&mut test, "prim", 3 * 8 + 4, 99.0);
    let m = aov_metrics(&test, &reference, None).unwrap();
    assert_eq!(m.mask_mismatches, 1);
    assert!((m.mask_mismatch_fraction - 1.0 / 64.0).abs() < 1e-15);
    assert_eq!(m.hit_in_both, 16);
    let t = m.t_ulp.as_ref().unwrap();
    assert_eq!((t.max, t.median, t.count), (2.0, 0.0, 16));
    let rel = m.t_relative.as_ref().unwrap();
    let want_rel = (f64::from(f32::from_bits(t0.to_bits() + 2)) - f64::from(t0)) / f64::from(t0);
    assert!(
        (rel.max - want_rel).abs() < 1e-18,
        "{} vs {want_rel}",
        rel.max
    );
    let n = m.normal_degrees.as_ref().unwrap();
    assert!((n.max - 1.0).abs() < 1e-5, "normal error {}°", n.max);
    assert_eq!(n.median, 0.0);
    assert_eq!(m.prim_mismatches, Some(1));
    assert_eq!(m.shape_mismatches, Some(0));
}

#[test]
fn silhouette_exclusion_skips_boundary_pixels_only() {
    let reference = aov_image();
    let sil = silhouette_mask(&reference).unwrap();
    // The square 2..6 × 2..6: its 12 edge pixels and the 16 background pixels touching it.
    assert_eq!(sil.iter().filter(|&&s| s).count(), 12 + 16);
    assert!(sil[2 * 8 + 2] && sil[2 * 8 + 1] && !sil[3 * 8 + 3] && !sil[0]);
    // Small cases in every direction: a lone hit marks itself and its 4 neighbours, not the
    // diagonals; a hit in the corner marks the corner and its 2 neighbours.
    let grid = |w: usize, h: usize, mask: &[f32], shape: Option<&[f32]>| {
        let mut img = Image::new(w, h);
        img.set_channel("mask", wide(mask));
        if let Some(s) = shape {
            img.set_channel("shape", wide(s));
        }
        silhouette_mask(&img).unwrap()
    };
    let centre = grid(3, 3, &[0., 0., 0., 0., 1., 0., 0., 0., 0.], None);
    assert_eq!(
        centre,
        [false, true, false, true, true, true, false, true, false]
    );
    let corner = grid(3, 3, &[1., 0., 0., 0., 0., 0., 0., 0., 0.], None);
    assert_eq!(
        corner,
        [true, true, false, true, false, false, false, false, false]
    );
    let far = grid(3, 3, &[0., 0., 0., 0., 0., 0., 0., 0., 1.], None);
    assert_eq!(
        far,
        [false, false, false, false, false, true, false, true, true]
    );
    // Two shapes side by side, both hit: the shape boundary is a silhouette too.
    let shapes = grid(4, 1, &[1.; 4], Some(&[0., 0., 1., 1.]));
    assert_eq!(shapes, [false, true, true, false]);
    // A mismatch on the silhouette disappears when silhouettes are excluded; one inside stays.
    let mut test = reference.clone();
    set(&mut test, "mask", 2 * 8 + 1, 1.0); // silhouette (left of the square)
    set(&mut test, "mask", 7 * 8 + 7, 1.0); // far corner
    let all = aov_metrics(&test, &reference, None).unwrap();
    let inner = aov_metrics(&test, &reference, Some(&sil)).unwrap();
    assert_eq!(all.mask_mismatches, 2);
    assert_eq!(inner.mask_mismatches, 1);
    assert_eq!(inner.pixels_excluded, 28);
}

#[test]
fn ulp_and_angle_helpers() {
    assert_eq!(ulp_distance_f32(1.0, 1.0), 0.0);
    assert_eq!(
        ulp_distance_f32(1.0, f32::from_bits(1.0f32.to_bits() + 3)),
        3.0
    );
    assert_eq!(ulp_distance_f32(0.0, -0.0), 0.0);
    // Across zero: the smallest subnormals on either side are 2 apart.
    assert_eq!(ulp_distance_f32(f32::from_bits(1), -f32::from_bits(1)), 2.0);
    assert_eq!(ulp_distance_f32(f32::NAN, 1.0), f64::INFINITY);
    // f64 distances, and the storage-driven one: f32 rounds first (1 + 2^-40 is 1 in f32).
    assert_eq!(ulp_distance_f64(1.0, 1.0 + 4.0 * f64::EPSILON), 4.0);
    assert_eq!(ulp_distance_f64(f64::from_bits(1), -f64::from_bits(1)), 2.0);
    assert_eq!(ulp_distance_f64(-0.0, 0.0), 0.0);
    assert_eq!(ulp_distance_f64(f64::NAN, 1.0), f64::INFINITY);
    let x = 1.0 + 2f64.powi(-40);
    assert_eq!(ulp_distance(1.0, x, Storage::F32), 0.0);
    assert_eq!(ulp_distance(1.0, x, Storage::F64), 2f64.powi(12));
    assert!((angle_degrees([1.0, 0.0, 0.0], [0.0, 2.0, 0.0]) - 90.0).abs() < 1e-12);
    assert!((angle_degrees([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]) - 180.0).abs() < 1e-12);
    // Tiny angles stay accurate (acos of the dot product would give 0): atan(1e-6).
    let a = angle_degrees([1.0, 0.0, 0.0], [1.0, 1e-6, 0.0]);
    let want = 1e-6f64.atan().to_degrees();
    assert!((a - want).abs() < 1e-15 * want.max(1.0), "{a} vs {want}");
    assert!(angle_degrees([0.0; 3], [1.0, 0.0, 0.0]).is_nan());
    let sorted = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(quantile_nearest_rank(&sorted, 0.5), Some(2.0));
    assert_eq!(quantile_nearest_rank(&sorted, 0.99), Some(4.0));
    assert_eq!(quantile_nearest_rank(&sorted, 0.0), Some(1.0));
}

// ---------------------------------------------------------------------------------------------
// idiff

#[test]
fn idiff_semantics_follow_oiio() {
    // 10 pixels; pixel k differs by k·0.01 in G only.
    let b = rgb_image(10, 1, |_, _| [0.5; 3]);
    let a = rgb_image(10, 1, |x, _| [0.5, 0.5 + 0.01 * x as f32, 0.5]);
    let ch = names(&["R", "G", "B"]);
    let t = |fail, failpercent, warn, warnpercent| IdiffThresholds {
        fail,
        failpercent,
        warn,
        warnpercent,
        ..IdiffThresholds::default()
    };
    // Defaults (1e-6): 9 pixels fail → FAIL.
    let r = idiff(&a, &b, &ch, IdiffThresholds::default()).unwrap();
    assert_eq!(
        (r.verdict, r.fail_pixels, r.warn_pixels),
        (Verdict::Fail, 9, 9)
    );
    let at = r.max_at.as_ref().unwrap();
    assert_eq!((at.x, at.y, at.channel.as_str()), (9, 0, "G"));
    // Errors above 0.045: pixels 5..9 = 5 of 10 = 50 %. "More than P %" fails: 50 % allowed passes.
    assert_eq!(
        idiff(&a, &b, &ch, t(0.045, 50.0, 1.0, 0.0))
            .unwrap()
            .verdict,
        Verdict::Pass
    );
    assert_eq!(
        idiff(&a, &b, &ch, t(0.045, 49.0, 1.0, 0.0))
            .unwrap()
            .verdict,
        Verdict::Fail
    );
    // Within the fail limits but above warn → WARN.
    // Errors above 0.015: pixels 2..9 = 80 %: more than 70 % warns, 80 % allowed does not.
    assert_eq!(
        idiff(&a, &b, &ch, t(0.045, 50.0, 0.015, 70.0))
            .unwrap()
            .verdict,
        Verdict::Warn
    );
    assert_eq!(
        idiff(&a, &b, &ch, t(0.045, 50.0, 0.015, 80.0))
            .unwrap()
            .verdict,
        Verdict::Pass
    );
    // hardfail: any error above it fails whatever the percentages.
    let hard = IdiffThresholds {
        hardfail: 0.085,
        ..t(0.045, 100.0, 1.0, 100.0)
    };
    assert_eq!(idiff(&a, &b, &ch, hard).unwrap().verdict, Verdict::Fail);
    // Mean error over all 30 values: Σ k·0.01 / 30 = 0.45/30; RMS √(Σ (0.01k)²/30).
    let r = idiff(&a, &b, &ch, IdiffThresholds::default()).unwrap();
    assert!(
        (r.mean_error - 0.45 / 30.0).abs() < 1e-7,
        "{}",
        r.mean_error
    );
    let rms = ((0..10).map(|k| (0.01 * k as f64).powi(2)).sum::<f64>() / 30.0).sqrt();
    assert!((r.rms_error - rms).abs() < 1e-7);
    assert!((r.psnr_db - 20.0 * (1.0 / rms).log10()).abs() < 1e-4);
}

#[test]
fn idiff_non_finite_values() {
    let mut b = rgb_image(2, 1, |_, _| [0.5; 3]);
    let mut a = b.clone();
    let ch = names(&["R", "G", "B"]);
    // NaN vs NaN and ∞ vs ∞ match.
    for img in [&mut a, &mut b] {
        img.channels[0].data[0] = f64::NAN;
        img.channels[1].data[0] = f64::INFINITY;
    }
    assert_eq!(
        idiff(&a, &b, &ch, IdiffThresholds::default())
            .unwrap()
            .verdict,
        Verdict::Pass
    );
    // A NaN against a number fails even with generous thresholds.
    a.channels[2].data[1] = f64::NAN;
    let lax = IdiffThresholds {
        fail: 1e9,
        warn: 1e9,
        ..IdiffThresholds::default()
    };
    let r = idiff(&a, &b, &ch, lax).unwrap();
    assert_eq!((r.verdict, r.fail_pixels), (Verdict::Fail, 1));
    assert_eq!(r.max_error, f64::INFINITY);
}

// ---------------------------------------------------------------------------------------------
// Heatmaps

#[test]
fn heatmap_colours_and_file() {
    let lut = magma();
    assert_eq!(lut.len(), 256);
    // magma runs dark to light.
    let luma =
        |c: [u8; 3]| 0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2]);
    assert!(luma(lut[0]) < 5.0 && luma(lut[255]) > 200.0);
    assert!(lut.windows(16).all(|w| luma(w[15]) > luma(w[0])));
    let scale = HeatmapScale { min: 0.0, max: 2.0 };
    let px = heatmap_rgb8(&[0.0, 2.0, 5.0, -1.0, f32::NAN, 1.0], scale);
    assert_eq!(&px[0..3], &lut[0]);
    assert_eq!(&px[3..6], &lut[255]);
    assert_eq!(&px[6..9], &lut[255]); // clamped
    assert_eq!(&px[9..12], &lut[0]); // clamped
    assert_eq!(&px[12..15], &NON_FINITE_COLOUR);
    assert_eq!(&px[15..18], &lut[128]); // round(0.5·255) = 128
    assert_eq!(HeatmapScale::auto(&[0.5, f32::INFINITY, 3.0]).max, 3.0);

    let dir = scratch("heatmap");
    let path = dir.join("heat.png");
    let values: Vec<f32> = (0..6 * 4).map(|i| i as f32).collect();
    write_heatmap(&path, &values, 6, 4, HeatmapScale::auto(&values)).unwrap();
    let img = image::open(&path).unwrap().into_rgb8();
    assert_eq!(img.dimensions(), (6, 4));
    assert_eq!(img.get_pixel(0, 0).0, lut[0]);
    assert_eq!(img.get_pixel(5, 3).0, lut[255]);
    assert!(write_heatmap(dir.join("bad.png"), &values, 5, 4, scale).is_err());
}

// ---------------------------------------------------------------------------------------------
// `raycheck compare`

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: CompareArgs,
}

fn args(list: &[&str]) -> CompareArgs {
    Cli::try_parse_from(std::iter::once("compare").chain(list.iter().copied()))
        .unwrap()
        .args
}

#[test]
fn compare_exit_codes_and_outputs() {
    let dir = scratch("compare");
    let p = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let reference = diffuse_render(24, 16, [0.7, 0.5, 0.3]);
    let brighter = map_values(&reference, |v| v * 1.05);
    write_exr(p("ref.exr"), &reference).unwrap();
    write_exr(p("same.exr"), &reference).unwrap();
    write_exr(p("brighter.exr"), &brighter).unwrap();
    let mut small = Image::new(8, 8);
    small.set_channel("R", vec![0.0; 64]);
    write_exr(p("small.exr"), &small).unwrap();
    let mut aov_only = Image::new(24, 16);
    aov_only.set_channel("t", vec![1.0; 24 * 16]);
    write_exr(p("aov.exr"), &aov_only).unwrap();

    // Identical: PASS, exit 0, every colour metric present, heatmap and JSON written.
    let a = args(&[
        &p("same.exr"),
        &p("ref.exr"),
        "--heatmap",
        &p("heat.png"),
        "--json",
        &p("r.json"),
    ]);
    assert_eq!(run_compare_code(&a), 0);
    let report = compare(&a).unwrap();
    assert_eq!(report.verdict, Verdict::Pass);
    assert!(report.pixel.is_some() && report.ssim.is_some() && report.flip.is_some());
    assert!(report.ztest.is_none() && report.aov.is_none());
    let json: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(p("r.json")).unwrap()).unwrap();
    assert_eq!(json["verdict"], "Pass");
    assert_eq!(json["pixel"]["mse"], 0.0);
    assert!(Path::new(&p("heat.png")).exists());

    // 5 % brighter: idiff FAILs at its defaults → exit 1; PASS with loose thresholds; the
    // relMSE limit catches it again.
    assert_eq!(
        run_compare_code(&args(&[&p("brighter.exr"), &p("ref.exr")])),
        1
    );
    let loose = [
        &p("brighter.exr") as &str,
        &p("ref.exr"),
        "--fail",
        "0.05",
        "--warn",
        "0.01",
    ];
    assert_eq!(run_compare_code(&args(&loose)), 0);
    assert_eq!(compare(&args(&loose)).unwrap().verdict, Verdict::Warn);
    let mut with_limit = loose.to_vec();
    with_limit.extend(["--max-relmse", "5e-4"]);
    assert_eq!(run_compare_code(&args(&with_limit)), 1);

    // Bad input → exit 2 with a message naming the file (and channel).
    assert_eq!(
        run_compare_code(&args(&[&p("missing.exr"), &p("ref.exr")])),
        2
    );
    let e = compare(&args(&[&p("missing.exr"), &p("ref.exr")])).unwrap_err();
    assert!(e.to_string().contains("missing.exr"), "{e}");
    let e = compare(&args(&[&p("small.exr"), &p("ref.exr")])).unwrap_err();
    assert!(
        e.to_string().contains("small.exr") && e.to_string().contains("8×8"),
        "{e}"
    );
    assert_eq!(
        run_compare_code(&args(&[&p("small.exr"), &p("ref.exr")])),
        2
    );
    let e = compare(&args(&[&p("aov.exr"), &p("ref.exr")])).unwrap_err();
    assert!(
        e.to_string().contains("aov.exr") && e.to_string().contains("`R`"),
        "{e}"
    );
    let e = compare(&args(&[&p("same.exr"), &p("ref.exr"), "--metric", "ztest"])).unwrap_err();
    assert!(e.to_string().contains("variance"), "{e}");
    let e = compare(&args(&[
        &p("same.exr"),
        &p("ref.exr"),
        "--variance-a",
        &p("small.exr"),
    ]))
    .unwrap_err();
    assert!(e.to_string().contains("small.exr"), "{e}");
}

#[test]
fn compare_runs_the_z_test_with_variance_images() {
    let dir = scratch("compare_z");
    let p = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let setting = McSetting::new(16, 16);
    let mut rng = SmallRng::seed_from_u64(3);
    let (img, var_img) = setting.render(&mut rng, setting.test_spp, 1.0);
    let (reference, var_ref) = setting.render(&mut rng, setting.ref_spp, 1.0);
    let (biased, _) = setting.render(&mut rng, setting.test_spp, 1.05);
    write_exr(p("img.exr"), &img).unwrap();
    write_exr(p("img_var.exr"), &var_img).unwrap();
    write_exr(p("ref.exr"), &reference).unwrap();
    write_exr(p("ref_var.exr"), &var_ref).unwrap();
    write_exr(p("biased.exr"), &biased).unwrap();
    let z = |a: &str| {
        args(&[
            &p(a),
            &p("ref.exr"),
            "--metric",
            "ztest,relmse,flip",
            "--variance-a",
            &p("img_var.exr"),
            "--variance-b",
            &p("ref_var.exr"),
            "--heatmap",
            &p("z.png"),
        ])
    };
    let report = compare(&z("img.exr")).unwrap();
    assert!(report.ztest.as_ref().unwrap().passed);
    assert!(report.idiff.is_none(), "idiff was not asked for");
    assert_eq!(
        report.heatmap.as_ref().unwrap().source,
        raycheck::cli::compare::HeatmapSource::Z
    );
    assert_eq!(run_compare_code(&z("img.exr")), 0);
    assert_eq!(run_compare_code(&z("biased.exr")), 1);
}

#[test]
fn compare_reports_aov_metrics() {
    let dir = scratch("compare_aov");
    let p = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let reference = aov_image();
    let mut test = reference.clone();
    set(&mut test, "mask", 7 * 8 + 7, 1.0);
    write_exr(p("ref.exr"), &reference).unwrap();
    write_exr(p("test.exr"), &test).unwrap();
    let a = args(&[
        &p("test.exr"),
        &p("ref.exr"),
        "--exclude-silhouettes",
        "--heatmap",
        &p("t.png"),
    ]);
    let report = compare(&a).unwrap();
    let aov = report.aov.as_ref().unwrap();
    assert_eq!((aov.mask_mismatches, aov.pixels_excluded), (1, 28));
    assert!(report.flip.is_none(), "AOV images have no colour");
    // idiff on every channel of the reference flags the flipped mask.
    assert_eq!(report.verdict, Verdict::Fail);
}

// ---------------------------------------------------------------------------------------------
// FLIP: committed inputs and the cross-check against NVIDIA's flip-evaluator

const FLIP_W: usize = 96;
const FLIP_H: usize = 64;

/// Deterministic 64-bit LCG (Knuth's MMIX constants); returns the top 32 bits.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 32) as u32
    }
}

/// The FLIP test inputs (`name`, interleaved sRGB8): a colour gradient with a disc and a bar
/// (the reference), and variations of it.
fn flip_inputs() -> Vec<(&'static str, Vec<u8>)> {
    let (w, h) = (FLIP_W, FLIP_H);
    let mut reference = Vec::with_capacity(3 * w * h);
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f64, y as f64);
            let mut c = [
                255.0 * fx / (w - 1) as f64,
                255.0 * fy / (h - 1) as f64,
                128.0
                    + 100.0
                        * (fx * std::f64::consts::TAU / 24.0).sin()
                        * (fy * std::f64::consts::TAU / 16.0).cos(),
            ];
            if (fx - 60.0).powi(2) + (fy - 30.0).powi(2) < 14.0 * 14.0 {
                c = [230.0, 40.0, 40.0];
            }
            if (20..23).contains(&x) {
                c = [250.0, 250.0, 250.0];
            }
            reference.extend(c.map(|v| v.round().clamp(0.0, 255.0) as u8));
        }
    }
    let at = |img: &[u8], x: usize, y: usize, c: usize| img[3 * (y * w + x) + c];
    let mut rng = Lcg(1);
    let noisy: Vec<u8> = reference
        .iter()
        .map(|&v| (i32::from(v) + (rng.next() % 33) as i32 - 16).clamp(0, 255) as u8)
        .collect();
    let mut shifted = Vec::with_capacity(reference.len());
    let mut blurred = Vec::with_capacity(reference.len());
    for y in 0..h {
        for x in 0..w {
            for c in 0..3 {
                shifted.push(at(&reference, x.saturating_sub(2), y, c));
                let mut sum = 0u32;
                for dy in 0..3 {
                    for dx in 0..3 {
                        let xx = (x + dx).saturating_sub(1).min(w - 1);
                        let yy = (y + dy).saturating_sub(1).min(h - 1);
                        sum += u32::from(at(&reference, xx, yy, c));
                    }
                }
                blurred.push(((sum + 4) / 9) as u8);
            }
        }
    }
    // One stop darker: halve the linear value.
    let darker: Vec<u8> = reference
        .iter()
        .map(|&v| {
            let lin = srgb_decode(f32::from(v) / 255.0) * 0.5;
            (srgb_encode(lin) * 255.0).round() as u8
        })
        .collect();
    vec![
        ("flip_reference.png", reference),
        ("flip_noisy.png", noisy),
        ("flip_shifted.png", shifted),
        ("flip_blurred.png", blurred),
        ("flip_darker.png", darker),
    ]
}

/// Rewrites the committed FLIP inputs (run with `--ignored` after changing [`flip_inputs`],
/// then rerun `reference/flip/run.sh`).
#[test]
#[ignore = "regenerates tests/data/metrics/flip_*.png"]
fn regenerate_flip_inputs() {
    fs::create_dir_all(data_dir()).unwrap();
    for (name, bytes) in flip_inputs() {
        write_png_bytes(
            &data_dir().join(name),
            FLIP_W,
            FLIP_H,
            &bytes,
            image::ExtendedColorType::Rgb8,
        )
        .unwrap();
    }
}

#[test]
fn committed_flip_inputs_match_their_generator() {
    for (name, bytes) in flip_inputs() {
        let path = data_dir().join(name);
        let committed = image::open(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (run regenerate_flip_inputs)", path.display()))
            .into_rgb8();
        assert_eq!(
            committed.dimensions(),
            (FLIP_W as u32, FLIP_H as u32),
            "{name}"
        );
        assert!(
            committed.as_raw() == &bytes,
            "{name} differs from its generator"
        );
        // Our PNG reader + tonemapper reproduce the codes exactly.
        let linear = read_png(&path).unwrap();
        assert_eq!(tonemap_rgb8(linear.rgb().unwrap(), 0.0), bytes, "{name}");
    }
}

#[test]
fn flip_matches_flip_evaluator() {
    let expected: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(data_dir().join("flip_expected.json")).unwrap())
            .unwrap();
    let ppd = expected["ppd"].as_f64().unwrap() as f32;
    let pairs = expected["pairs"].as_array().unwrap();
    assert!(pairs.len() >= 4, "expected at least 4 pairs");
    let load = |name: &str| {
        image::open(data_dir().join(name))
            .unwrap()
            .into_rgb8()
            .into_raw()
    };
    // Tolerances. Both sides run FLIP's C++ algorithm in f32 (nv-flip 0.1.2 wraps the code of
    // 2022, flip-evaluator 1.7 that of 2024) on the same 8-bit inputs, so the per-pixel maps
    // differ only through float evaluation order. Our mean sums that f32 map in f64, as
    // `mean_of_map_f64` does; the tool's own `mean` is accumulated in float and is off from
    // that by up to ~3e-7 on these 6144-pixel maps.
    const MAP_MEAN_TOL: f64 = 1e-6;
    const TOOL_MEAN_TOL: f64 = 2e-6;
    const POOLED_TOL: f64 = 2e-3; // weighted percentiles are read off a 100-bin histogram
    for pair in pairs {
        let (r, t) = (
            pair["reference"].as_str().unwrap(),
            pair["test"].as_str().unwrap(),
        );
        let ours = flip_srgb8(&load(r), &load(t), FLIP_W, FLIP_H, ppd);
        let theirs = |k: &str| pair[k].as_f64().unwrap();
        let d_map = (ours.mean - theirs("mean_of_map_f64")).abs();
        let d_tool = (ours.mean - theirs("mean")).abs();
        println!(
            "FLIP {t} vs {r}: ours mean {:.9} median {:.6} q1 {:.6} q3 {:.6} max {:.6}; \
             flip-evaluator mean {:.9} (f64 map mean {:.9}) median {:.6} q1 {:.6} q3 {:.6} \
             max {:.6}; |Δ| vs map mean {d_map:.2e}, vs tool mean {d_tool:.2e}",
            ours.mean,
            ours.weighted_median,
            ours.weighted_q1,
            ours.weighted_q3,
            ours.max,
            theirs("mean"),
            theirs("mean_of_map_f64"),
            theirs("weighted_median"),
            theirs("weighted_q1"),
            theirs("weighted_q3"),
            theirs("max"),
        );
        assert!(
            d_map <= MAP_MEAN_TOL,
            "{t}: mean {} vs map mean {}",
            ours.mean,
            theirs("mean_of_map_f64")
        );
        assert!(
            d_tool <= TOOL_MEAN_TOL,
            "{t}: mean {} vs tool mean {}",
            ours.mean,
            theirs("mean")
        );
        for (k, v) in [
            ("weighted_median", ours.weighted_median),
            ("weighted_q1", ours.weighted_q1),
            ("weighted_q3", ours.weighted_q3),
            ("min", ours.min),
            ("max", ours.max),
        ] {
            assert!(
                (v - theirs(k)).abs() <= POOLED_TOL,
                "{t}: {k} {v} vs {}",
                theirs(k)
            );
        }
        assert_eq!(
            ours.histogram.counts.iter().sum::<u64>(),
            (FLIP_W * FLIP_H) as u64
        );
    }
}

/// An f64 AOV image whose `t` values f32 cannot hold (1/3 + small multiples of 2^-40).
fn aov_image_f64() -> Image {
    let (w, h) = (8, 4);
    let mut img = Image::new(w, h);
    let n = w * h;
    img.set_channel("mask", vec![1.0; n]);
    img.set_channel(
        "t",
        (0..n)
            .map(|i| 1.0 / 3.0 + i as f64 * 2f64.powi(-40))
            .collect(),
    );
    for (name, v) in [("N.X", 0.0), ("N.Y", 0.0), ("N.Z", 1.0)] {
        img.set_channel(name, vec![v; n]);
    }
    img.set_channel("shape", vec![0.0; n]);
    img.set_channel("prim", vec![0.0; n]);
    img
}

#[test]
fn compare_reads_npz_and_runs_at_the_coarser_precision() {
    let dir = scratch("compare_npz");
    let p = |n: &str| dir.join(n).to_string_lossy().into_owned();
    let reference = aov_image_f64();
    // The test image: every t one f64 ulp up.
    let mut test = reference.clone();
    let t: Vec<f64> = test
        .channel("t")
        .unwrap()
        .iter()
        .map(|t| t.next_up())
        .collect();
    test.set_channel("t", t);
    write_npz(p("ref.npz"), &reference).unwrap();
    write_npz(p("test.npz"), &test).unwrap();
    write_exr(p("ref.exr"), &reference).unwrap();
    // Two .npz: compared in f64, the 1-ulp change is seen.
    let r = compare(&args(&[
        &p("test.npz"),
        &p("ref.npz"),
        "--metric",
        "aov,idiff",
        "--fail",
        "0",
    ]))
    .unwrap();
    assert_eq!(r.storage, Storage::F64);
    let aov = r.aov.as_ref().unwrap();
    assert_eq!(aov.storage, Storage::F64);
    assert_eq!(aov.t_ulp.as_ref().unwrap().max, 1.0);
    assert_eq!(
        r.verdict,
        Verdict::Fail,
        "idiff at fail 0 sees a 5.6e-17 difference"
    );
    assert!(format_report(&r, &[]).contains("t error [f64 ulp]"));
    // Against the EXR of the reference: compared in f32, where the two are the same image.
    let r = compare(&args(&[
        &p("test.npz"),
        &p("ref.exr"),
        "--metric",
        "aov,idiff",
        "--fail",
        "0",
    ]))
    .unwrap();
    assert_eq!(r.storage, Storage::F32);
    assert_eq!(r.aov.as_ref().unwrap().t_ulp.as_ref().unwrap().max, 0.0);
    assert_eq!(r.verdict, Verdict::Pass);
    // Exit codes: 1 for the f64 failure, 2 for a bad .npz naming the file and the array.
    assert_eq!(
        run_compare_code(&args(&[
            &p("test.npz"),
            &p("ref.npz"),
            "--metric",
            "idiff",
            "--fail",
            "0"
        ])),
        1
    );
    std::fs::write(p("bad.npz"), b"PK\x03\x04 not really").unwrap();
    let e = compare(&args(&[&p("bad.npz"), &p("ref.npz")]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.npz"), "{e}");
    assert_eq!(run_compare_code(&args(&[&p("bad.npz"), &p("ref.npz")])), 2);
}

// ---------------------------------------------------------------------------------------------
// The engine's one cap/verdict step, and the demo's AOV summary

/// `over_cap` is the cap test of `compare` and `regress`: over the cap fails, at the cap passes,
/// no cap never fails — and NaN fails every cap. The bare `v > cap` regress used before would
/// let an undefined metric pass: the broken variant is run through the same cases and caught.
#[test]
fn over_cap_fails_nan_and_values_over_the_cap() {
    use raycheck::metrics::engine::{cap_verdict, over_cap, worst};
    let cases = [
        (2.0, Some(1.0), true),
        (1.0, Some(1.0), false),
        (0.5, Some(1.0), false),
        (f64::INFINITY, Some(1.0), true),
        (f64::NAN, Some(1.0), true),
        (f64::NAN, None, false),
        (1e300, None, false),
    ];
    let agrees = |f: &dyn Fn(f64, Option<f64>) -> bool| {
        cases.iter().all(|&(v, cap, over)| f(v, cap) == over)
    };
    assert!(agrees(&over_cap));
    let broken = |v: f64, cap: Option<f64>| cap.is_some_and(|cap| v > cap);
    assert!(!agrees(&broken), "the NaN case must catch a bare `v > cap`");
    assert_eq!(cap_verdict(f64::NAN, 1.0), Verdict::Fail);
    assert_eq!(cap_verdict(1.0, 1.0), Verdict::Pass);
    assert_eq!(worst([]), Verdict::Pass);
    assert_eq!(
        worst([Verdict::Pass, Verdict::Warn, Verdict::Pass]),
        Verdict::Warn
    );
    assert_eq!(worst([Verdict::Fail, Verdict::Warn]), Verdict::Fail);
}

/// `aov_diff` (the demo's line) counts mask and shape disagreements and the largest relative
/// `t` difference over common hits; a perturbed copy is caught, an identical one is not.
#[test]
fn aov_diff_counts_mismatches_and_relative_t() {
    use raycheck::metrics::aov::aov_diff;
    let reference = aov_image_f64();
    assert_eq!(aov_diff(&reference, &reference).unwrap(), (0, 0.0));
    let mut test = reference.clone();
    let t0 = test.channel("t").unwrap()[0];
    let mut t = test.channel("t").unwrap().to_vec();
    t[0] = t0 * (1.0 + 1e-3);
    test.set_channel("t", t);
    let mut mask = test.channel("mask").unwrap().to_vec();
    mask[1] = 0.0;
    test.set_channel("mask", mask);
    let mut shape = test.channel("shape").unwrap().to_vec();
    shape[2] = 1.0;
    test.set_channel("shape", shape);
    let (mismatches, max_rel) = aov_diff(&test, &reference).unwrap();
    assert_eq!(mismatches, 2);
    assert!((max_rel - 1e-3).abs() < 1e-9, "{max_rel}");
    assert!(aov_diff(&Image::new(8, 4), &reference).is_err());
}

/// `--integrator`'s help and parse error list every integrator, from `IntegratorKind::ALL`,
/// and every listed name parses back to its integrator.
#[test]
fn integrator_choices_list_every_integrator() {
    use raycheck::render::IntegratorKind;
    assert_eq!(IntegratorKind::choices(), "whitted, aov, direct or path");
    for k in IntegratorKind::ALL {
        assert_eq!(k.name().parse::<IntegratorKind>(), Ok(k));
    }
    let e = "nope".parse::<IntegratorKind>().unwrap_err();
    assert!(e.contains(&IntegratorKind::choices()), "{e}");
}
