//! Mitsuba 3's per-pixel Z-test of a Monte Carlo image against a reference, with the Šidák
//! correction over pixels (`src/render/tests/test_renders.py`, functions `z_test` and
//! `test_render`; read for the definition, not copied).
//!
//! Mitsuba's statistic, per pixel and channel: `z = |img − ref| · √(spp / max(var_ref, 1e-4))`
//! where `var_ref` is the reference's *per-sample* variance (its `moment` integrator's
//! `m₂ − m₁²`, rendered at 32000 spp) and `spp` the test image's samples per pixel; so
//! `max(var_ref, 1e-4) / spp` stands for the variance of the test pixel's mean, and the
//! reference's own variance (`var_ref / 32000`) is neglected. Then `p = 2(1 − Φ(z))`, the
//! significance `α = 0.01` is Šidák-corrected over the `N` pixels,
//! `α_px = 1 − (1 − α)^(1/N)`, a (pixel, channel) test passes when `p > α_px`, and the image
//! passes when the passing tests, divided by the channel count, number at least `0.9975 · N`.
//!
//! [`z_test`] generalises the variance term to `Var[a] + Var[b]` where each variance image holds
//! the **variance of the pixel's mean estimator**, `s²/n` (per-sample variance over that
//! image's samples per pixel), in the same channels as the image; [`mitsuba_z_test`] reproduces
//! Mitsuba's exact statistic from a per-sample variance image and the test's spp.

use serde::Serialize;

use super::{check_size, require, MetricError, Side};
use crate::image::Image;

/// Mitsuba's significance level: 0.01 for the whole image.
pub const DEFAULT_SIGNIFICANCE: f64 = 0.01;
/// Mitsuba's pass criterion: at least 99.75 % of the tests pass.
pub const DEFAULT_MIN_PASS_FRACTION: f64 = 0.9975;
/// Mitsuba's floor on the reference's per-sample variance (`np.maximum(reference_var, 1e-4)`).
pub const MITSUBA_PER_SAMPLE_VARIANCE_FLOOR: f64 = 1e-4;

/// The complementary error function `erfc(x) = 1 − erf(x)`: `libm`'s port of musl's `erfc`
/// (error below 1 ulp over the whole range, no cancellation in the tail where p-values live).
#[must_use]
pub fn erfc(x: f64) -> f64 {
    libm::erfc(x)
}

/// The two-sided p-value of a standard-normal statistic: `p = 2(1 − Φ(|z|)) = erfc(|z|/√2)`.
/// NaN gives 0 (a NaN pixel always fails).
#[must_use]
pub fn two_sided_p(z: f64) -> f64 {
    if z.is_nan() {
        0.0
    } else {
        erfc(z.abs() / std::f64::consts::SQRT_2)
    }
}

/// The Šidák-corrected per-test level for `n` independent tests at family level `alpha`:
/// `α₁ = 1 − (1 − α)^(1/n)`, computed as `−expm1(ln(1 − α)/n)` to keep its digits.
#[must_use]
pub fn sidak_alpha(alpha: f64, n: usize) -> f64 {
    #[allow(clippy::cast_precision_loss)]
    let n = n.max(1) as f64;
    -libm::expm1(libm::log1p(-alpha) / n)
}

/// The z statistic of one value: `z = (a − b) / √max(var_a + var_b, floor)`; negative
/// variances (rounding in `m₂ − m₁²`) count as 0. With zero total variance, `z = 0` when
/// `a = b` and `±∞` otherwise; non-finite inputs give NaN.
#[must_use]
pub fn z_score(a: f64, b: f64, var_a: f64, var_b: f64, floor: f64) -> f64 {
    let d = a - b;
    let v = (var_a.max(0.0) + var_b.max(0.0)).max(floor);
    if !d.is_finite() || v.is_nan() || v.is_infinite() {
        f64::NAN
    } else if v == 0.0 {
        if d == 0.0 {
            0.0
        } else {
            d.signum() * f64::INFINITY
        }
    } else {
        d / v.sqrt()
    }
}

/// Settings of [`z_test`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ZTestOptions {
    /// Family significance `α` before the Šidák correction (Mitsuba: 0.01).
    pub significance: f64,
    /// Fraction of (pixel, channel) tests that must pass (Mitsuba: 0.9975).
    pub min_pass_fraction: f64,
    /// Floor on `Var[a] + Var[b]` (variance-of-mean units); 0 by default. Mitsuba's floor is
    /// `1e-4 / spp` in these units (see [`mitsuba_z_test`]).
    pub variance_floor: f64,
}

impl Default for ZTestOptions {
    fn default() -> Self {
        ZTestOptions {
            significance: DEFAULT_SIGNIFICANCE,
            min_pass_fraction: DEFAULT_MIN_PASS_FRACTION,
            variance_floor: 0.0,
        }
    }
}

/// Outcome of a Z-test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ZTestResult {
    /// Channels tested.
    pub channels: Vec<String>,
    /// Number of pixels `N`.
    pub pixels: usize,
    /// The settings used.
    pub options: ZTestOptions,
    /// Šidák-corrected per-test level `α_px = 1 − (1 − α)^(1/N)`.
    pub alpha_per_pixel: f64,
    /// Number of (pixel, channel) tests, `N · channels`.
    pub tests: usize,
    /// Tests with `p > α_px`.
    pub passed_tests: usize,
    /// `passed_tests / tests`: Mitsuba's criterion (`count_nonzero(success)/3 ≥ 0.9975·N`).
    pub pass_fraction: f64,
    /// Fraction of pixels whose every channel passes.
    pub pixel_pass_fraction: f64,
    /// Smallest p-value over all tests.
    pub min_p_value: f64,
    /// Largest |z| over all tests.
    pub max_abs_z: f64,
    /// `pass_fraction ≥ min_pass_fraction`.
    pub passed: bool,
    /// Per channel (same order as `channels`), the per-pixel z statistic (signed: `a > b` is
    /// positive).
    #[serde(skip)]
    pub z: Vec<Vec<f64>>,
    /// Per channel, the per-pixel p-value.
    #[serde(skip)]
    pub p_values: Vec<Vec<f64>>,
}

impl ZTestResult {
    /// Per pixel, the smallest p-value over the channels.
    #[must_use]
    pub fn pixel_min_p(&self) -> Vec<f64> {
        let mut out = vec![1.0f64; self.pixels];
        for plane in &self.p_values {
            for (o, &p) in out.iter_mut().zip(plane) {
                *o = o.min(p);
            }
        }
        out
    }

    /// Per pixel, the largest |z| over the channels (NaN where a value is NaN), for heatmaps.
    #[must_use]
    pub fn pixel_max_abs_z(&self) -> Vec<f32> {
        let mut out = vec![0.0f32; self.pixels];
        for plane in &self.z {
            for (o, &z) in out.iter_mut().zip(plane) {
                #[allow(clippy::cast_possible_truncation)]
                let z = z.abs() as f32;
                *o = if z.is_nan() || o.is_nan() {
                    f32::NAN
                } else {
                    o.max(z)
                };
            }
        }
        out
    }

    /// Per pixel, whether any channel's test failed.
    #[must_use]
    pub fn failed_pixels(&self) -> Vec<bool> {
        self.pixel_min_p()
            .into_iter()
            .map(|p| p <= self.alpha_per_pixel)
            .collect()
    }
}

/// Per-pixel Z-test of test image `a` against reference `b` over `channels`.
///
/// `var_a`, `var_b`: images with the same channels holding the **variance of each pixel's mean
/// estimator** (`s²/n`: the per-sample variance divided by that image's samples per pixel; for
/// a Mitsuba `moment` film, `(m₂ − m₁²)/spp`). Pass `None` for an image treated as exact (zero
/// variance); at least one must be given. Per value, `z = (a − b)/√max(Var[a] + Var[b], floor)`
/// ([`z_score`]), `p = erfc(|z|/√2)` ([`two_sided_p`]); with `α_px` = [`sidak_alpha`]`(α, N)`
/// over the `N` pixels, a test passes when `p > α_px`, and the image when at least
/// `min_pass_fraction` of the tests pass (Mitsuba's rule; the Šidák correction covers the
/// pixels, not the channels, as in Mitsuba, so with 3 channels about `3α` of unbiased images
/// have at least one failing test — far from the 0.25 % needed to fail).
///
/// # Errors
/// [`MetricError`] when no variance is given, a size differs, or a channel is missing.
pub fn z_test(
    a: &Image,
    var_a: Option<&Image>,
    b: &Image,
    var_b: Option<&Image>,
    channels: &[String],
    options: ZTestOptions,
) -> Result<ZTestResult, MetricError> {
    if var_a.is_none() && var_b.is_none() {
        return Err(MetricError::Invalid(
            "the Z-test needs a variance image for a, b or both".into(),
        ));
    }
    check_size(b, a, Side::A)?;
    if let Some(v) = var_a {
        check_size(b, v, Side::VarianceA)?;
    }
    if let Some(v) = var_b {
        check_size(b, v, Side::VarianceB)?;
    }
    if channels.is_empty() || b.pixel_count() == 0 {
        return Err(MetricError::Invalid(
            "no channels or no pixels to test".into(),
        ));
    }
    let n = b.pixel_count();
    let alpha_px = sidak_alpha(options.significance, n);
    let zeros = vec![0.0f64; n];
    let mut z = Vec::with_capacity(channels.len());
    let mut p_values = Vec::with_capacity(channels.len());
    let mut passed_tests = 0usize;
    let mut min_p = 1.0f64;
    let mut max_abs_z = 0.0f64;
    for name in channels {
        let ca = require(a, Side::A, name)?;
        let cb = require(b, Side::B, name)?;
        let va = match var_a {
            Some(v) => require(v, Side::VarianceA, name)?,
            None => &zeros,
        };
        let vb = match var_b {
            Some(v) => require(v, Side::VarianceB, name)?,
            None => &zeros,
        };
        let mut zc = Vec::with_capacity(n);
        let mut pc = Vec::with_capacity(n);
        for i in 0..n {
            let zi = z_score(ca[i], cb[i], va[i], vb[i], options.variance_floor);
            let pi = two_sided_p(zi);
            if pi > alpha_px {
                passed_tests += 1;
            }
            min_p = min_p.min(pi);
            max_abs_z = if zi.is_nan() {
                f64::NAN
            } else {
                max_abs_z.max(zi.abs())
            };
            zc.push(zi);
            pc.push(pi);
        }
        z.push(zc);
        p_values.push(pc);
    }
    let tests = n * channels.len();
    #[allow(clippy::cast_precision_loss)]
    let pass_fraction = passed_tests as f64 / tests as f64;
    let mut result = ZTestResult {
        channels: channels.to_vec(),
        pixels: n,
        options,
        alpha_per_pixel: alpha_px,
        tests,
        passed_tests,
        pass_fraction,
        pixel_pass_fraction: 0.0,
        min_p_value: min_p,
        max_abs_z,
        passed: pass_fraction >= options.min_pass_fraction,
        z,
        p_values,
    };
    let failed = result.failed_pixels().iter().filter(|&&f| f).count();
    #[allow(clippy::cast_precision_loss)]
    {
        result.pixel_pass_fraction = (n - failed) as f64 / n as f64;
    }
    Ok(result)
}

/// The variance of the mean from a per-sample variance image: every value becomes
/// `max(v, per_sample_floor) / spp` (Mitsuba floors at [`MITSUBA_PER_SAMPLE_VARIANCE_FLOOR`]).
///
/// # Panics
/// When `spp == 0`.
#[must_use]
pub fn variance_of_mean(per_sample: &Image, spp: u32, per_sample_floor: f64) -> Image {
    assert!(spp > 0, "variance_of_mean: spp must be positive");
    // Exact: every u32 is an f64.
    let n = f64::from(spp);
    let mut out = Image::new(per_sample.width, per_sample.height);
    for c in &per_sample.channels {
        out.set_channel(
            &c.name,
            c.data
                .iter()
                .map(|&v| v.max(per_sample_floor) / n)
                .collect(),
        );
    }
    out
}

/// Mitsuba 3's exact Z-test: `img` rendered at `spp` samples per pixel against `reference`,
/// whose per-sample variance (moment integrator, `m₂ − m₁²`) is `reference_variance`:
/// `z = |img − ref| · √(spp / max(var_ref, 1e-4))`, α = 0.01 Šidák-corrected over pixels,
/// pass when ≥ 99.75 % of the tests pass. (Mitsuba tests in XYZ; this tests the given
/// `channels`, e.g. `R G B`.)
///
/// # Errors
/// As [`z_test`]; `spp == 0` is [`MetricError::Invalid`].
pub fn mitsuba_z_test(
    img: &Image,
    spp: u32,
    reference: &Image,
    reference_variance: &Image,
    channels: &[String],
) -> Result<ZTestResult, MetricError> {
    if spp == 0 {
        return Err(MetricError::Invalid("spp must be positive".into()));
    }
    check_size(reference, reference_variance, Side::VarianceB)?;
    for name in channels {
        require(reference_variance, Side::VarianceB, name)?;
    }
    let var = variance_of_mean(reference_variance, spp, MITSUBA_PER_SAMPLE_VARIANCE_FLOOR);
    // The floor is already applied per sample; Var[img mean] stands in for the reference's.
    z_test(
        img,
        Some(&var),
        reference,
        None,
        channels,
        ZTestOptions::default(),
    )
}
