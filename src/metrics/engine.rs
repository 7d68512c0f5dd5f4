//! The comparison engine: the metrics of a pair of images, computed by one set of functions
//! that `raycheck compare` prints and `raycheck regress` judges against a manifest's caps.
//!
//! A front end says which metrics it wants in a [`Request`] (with their parameters), and
//! [`compute`] returns them in [`Metrics`]; which caps apply stays with the front end (idiff
//! carries its own thresholds, being idiff's), and every front end turns a metric and its cap
//! into a verdict with the same functions ([`over_cap`], [`cap_verdict`], [`ztest_verdict`],
//! [`worst`]).

use serde::Serialize;

use super::aov::{aov_metrics, AovMetrics};
use super::flip::{flip_ldr, FlipResult};
use super::idiff::{idiff, IdiffResult, IdiffThresholds};
use super::pixel::{pixel_metrics, PixelMetrics};
use super::ssim::ssim_luma;
use super::ztest::{mitsuba_z_test, z_test, ZTestOptions, ZTestResult};
use super::{MetricError, Verdict};
use crate::image::{Image, Storage};

/// The two images of a comparison, both rounded to the coarser of their precisions (an f32
/// reference sees the test image's f32 rounding, as its EXR would hold it).
#[derive(Clone, Debug)]
pub struct Pair {
    /// Image under test.
    pub a: Image,
    /// Reference.
    pub b: Image,
    /// The precision both were rounded to.
    pub storage: Storage,
}

impl Pair {
    /// Rounds `a` and `b` to the coarser of `a_storage` (what `a`'s values are meaningful to)
    /// and `b`'s storage.
    #[must_use]
    pub fn new(a: &Image, a_storage: Storage, b: &Image) -> Pair {
        // Step: compare at the coarser precision; values finer than it would only measure
        // rounding noise of the finer side.
        let storage = a_storage.coarser(b.storage);
        Pair {
            a: a.rounded_to(storage),
            b: b.rounded_to(storage),
            storage,
        }
    }

    /// [`Pair::new`] with `a` meaningful to its own storage.
    #[must_use]
    pub fn of(a: &Image, b: &Image) -> Pair {
        Pair::new(a, a.storage, b)
    }
}

/// How the Z-test's variances are given.
#[derive(Clone, Copy, Debug)]
pub enum ZVariance<'a> {
    /// Mitsuba's exact test: `var_b` is the reference's per-sample variance, `a` was rendered
    /// with `spp` samples.
    Mitsuba {
        /// Samples per pixel of `a`.
        spp: u32,
        /// The reference's per-sample variance.
        var_b: &'a Image,
    },
    /// The two-sided test on variances of the pixel means (either side may be absent).
    TwoSided {
        /// Variance of `a`'s means.
        var_a: Option<&'a Image>,
        /// Variance of `b`'s means.
        var_b: Option<&'a Image>,
        /// Test options.
        options: ZTestOptions,
    },
}

/// The pixel metrics' parameters.
#[derive(Clone, Copy, Debug)]
pub struct PixelParams {
    /// ε of relMSE.
    pub relmse_epsilon: f64,
    /// PSNR peak.
    pub peak: f64,
}

/// The metrics a front end wants, with their parameters.
#[derive(Clone, Debug, Default)]
pub struct Request<'a> {
    /// Channels of the pixel metrics, idiff, the Z-test and the global z.
    pub channels: Vec<String>,
    /// MSE, RMSE, relMSE, PSNR.
    pub pixel: Option<PixelParams>,
    /// SSIM on display luma, at this exposure (stops).
    pub ssim: Option<f32>,
    /// LDR-FLIP, at (exposure in stops, pixels per degree).
    pub flip: Option<(f32, f32)>,
    /// The Z-test.
    pub ztest: Option<ZVariance<'a>>,
    /// The per-channel z of the image-wide mean difference (needs a two-sided Z-test with both
    /// variances).
    pub global_z: bool,
    /// Geometric AOV metrics, skipping the masked pixels.
    pub aov: Option<Option<&'a [bool]>>,
    /// idiff, with its thresholds.
    pub idiff: Option<IdiffThresholds>,
}

/// The metrics [`compute`] returns: each `Some` exactly when requested.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Metrics {
    /// Pixel metrics.
    pub pixel: Option<PixelMetrics>,
    /// SSIM.
    pub ssim: Option<f64>,
    /// FLIP.
    pub flip: Option<FlipResult>,
    /// Global z per channel.
    pub global_z: Option<Vec<(String, f64)>>,
    /// Z-test.
    pub ztest: Option<ZTestResult>,
    /// AOV metrics.
    pub aov: Option<AovMetrics>,
    /// idiff.
    pub idiff: Option<IdiffResult>,
}

/// Computes the requested metrics of `pair`, in a fixed order (pixel, SSIM, FLIP, global z,
/// Z-test, AOV, idiff); the first error stops it.
///
/// # Errors
/// The first metric's [`MetricError`]: a missing channel, a size mismatch; for the global z,
/// [`MetricError::Invalid`] when it is not given both variances, or a channel is missing or
/// its variance sum is zero.
pub fn compute(pair: &Pair, req: &Request<'_>) -> Result<Metrics, MetricError> {
    let (a, b, ch) = (&pair.a, &pair.b, &req.channels);
    let mut m = Metrics::default();
    if let Some(p) = req.pixel {
        m.pixel = Some(pixel_metrics(a, b, ch, p.relmse_epsilon, p.peak)?);
    }
    if let Some(exposure) = req.ssim {
        m.ssim = Some(ssim_luma(a, b, exposure)?);
    }
    if let Some((exposure, ppd)) = req.flip {
        // FLIP's argument order is (reference, test).
        m.flip = Some(flip_ldr(b, a, exposure, ppd)?);
    }
    if req.global_z {
        let missing = || MetricError::Invalid("global z: missing channels or zero variance".into());
        let Some(ZVariance::TwoSided {
            var_a: Some(va),
            var_b: Some(vb),
            ..
        }) = req.ztest
        else {
            return Err(missing());
        };
        m.global_z = Some(global_z(a, va, b, vb, ch).ok_or_else(missing)?);
    }
    if let Some(v) = req.ztest {
        m.ztest = Some(match v {
            ZVariance::Mitsuba { spp, var_b } => mitsuba_z_test(a, spp, b, var_b, ch)?,
            ZVariance::TwoSided {
                var_a,
                var_b,
                options,
            } => z_test(a, var_a, b, var_b, ch, options)?,
        });
    }
    if let Some(exclude) = req.aov {
        m.aov = Some(aov_metrics(a, b, exclude)?);
    }
    if let Some(th) = req.idiff {
        m.idiff = Some(idiff(a, b, ch, th)?);
    }
    Ok(m)
}

/// The variance of a render's pixel means as an image with `channels` (`R` from `R.var`, …),
/// as the two-sided Z-test takes it.
///
/// # Errors
/// The first missing `{c}.var` channel, by name.
pub fn render_variance(img: &Image, channels: &[String]) -> Result<Image, String> {
    let mut var = Image::new(img.width, img.height);
    for c in channels {
        match img.channel(&format!("{c}.var")) {
            Some(d) => var.set_channel(c, d.to_vec()),
            None => return Err(format!("{c}.var")),
        }
    }
    Ok(var)
}

/// The z-score of the image-wide mean difference, one per channel:
/// `z_c = Σ(a_c − b_c) / √Σ(Var a_c + Var b_c)` over all pixels, the variances being variances of
/// the pixel means (pixels are independent: each has its own random number generator).
///
/// One z per channel, and not one over all channels: a pixel's R, G and B come from the same
/// paths and are strongly correlated, so summing their variances (which assumes independence)
/// underestimates the variance of the summed difference — by up to 3× for a grey scene. That
/// made the old single statistic's spread 1.4–1.9 instead of 1 over seeds
/// (`reference/path_z_rates.py`); per channel the spread is 1 and a cap has a known
/// false-failure rate. `None` when a channel is missing or its variance sum is zero.
#[must_use]
pub fn global_z(
    a: &Image,
    var_a: &Image,
    b: &Image,
    var_b: &Image,
    channels: &[String],
) -> Option<Vec<(String, f64)>> {
    channels
        .iter()
        .map(|c| {
            let (xa, xb, va, vb) = (
                a.channel(c)?,
                b.channel(c)?,
                var_a.channel(c)?,
                var_b.channel(c)?,
            );
            let (mut d, mut v) = (0.0f64, 0.0f64);
            for i in 0..xa.len() {
                d += xa[i] - xb[i];
                v += va[i].max(0.0) + vb[i].max(0.0);
            }
            (v > 0.0).then(|| (c.clone(), d / v.sqrt()))
        })
        .collect()
}

/// The largest `|z|` of [`global_z`]'s per-channel values (the statistic a cap applies to).
#[must_use]
pub fn max_abs_z(z: &[(String, f64)]) -> f64 {
    z.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max)
}

/// `img` with the masked pixels replaced by the reference's values (so a metric over the
/// whole image ignores them).
#[must_use]
pub fn masked_copy(img: &Image, reference: &Image, mask: &[bool]) -> Image {
    let mut out = img.clone();
    for c in &mut out.channels {
        if let Some(r) = reference.channel(&c.name) {
            for (i, m) in mask.iter().enumerate() {
                if *m {
                    c.data[i] = r[i];
                }
            }
        }
    }
    out
}

/// Whether `value` is over `cap` — the one cap test of `compare` and `regress`. No cap: never.
/// NaN is over every cap, so a metric that came out undefined never passes (a bare
/// `value > cap` would let it through).
#[must_use]
pub fn over_cap(value: f64, cap: Option<f64>) -> bool {
    cap.is_some_and(|cap| value.is_nan() || value > cap)
}

/// The verdict of `value` against `cap`: FAIL when [`over_cap`], else PASS.
#[must_use]
pub fn cap_verdict(value: f64, cap: f64) -> Verdict {
    if over_cap(value, Some(cap)) {
        Verdict::Fail
    } else {
        Verdict::Pass
    }
}

/// The Z-test's verdict: PASS when enough of its tests passed ([`ZTestResult::passed`]).
#[must_use]
pub fn ztest_verdict(z: &ZTestResult) -> Verdict {
    if z.passed {
        Verdict::Pass
    } else {
        Verdict::Fail
    }
}

/// The worst of `verdicts` (PASS when there are none): a comparison's overall verdict.
#[must_use]
pub fn worst(verdicts: impl IntoIterator<Item = Verdict>) -> Verdict {
    verdicts.into_iter().max().unwrap_or(Verdict::Pass)
}
