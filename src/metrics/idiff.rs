//! OpenImageIO `idiff`'s thresholds and verdict (documented in OIIO's `idiff.rst`; semantics of
//! `ImageBufAlgo::compare` and `idiff.cpp`, read for the definition, not copied).
//!
//! Per pixel, the error of each channel is `|a − b|`; a pixel counts once as a *warning* when
//! any channel's error exceeds `warn`, and once as a *failure* when any exceeds `fail`. Then:
//! - **FAIL** when more than `failpercent`% of the pixels fail, or the largest error exceeds
//!   `hardfail`;
//! - else **WARN** when more than `warnpercent`% of the pixels warn, or the largest error exceeds
//!   `hardwarn`;
//! - else **PASS**.
//!
//! Defaults as idiff: `fail = warn = 1e-6`, `failpercent = warnpercent = 0`,
//! `hardfail = hardwarn = ∞`. Reported as idiff does: mean error (over all pixel-channel values),
//! RMS error, PSNR `20·log₁₀(peak/RMS)` with `peak = max(1, largest value)`, max error and where.
//! Non-finite values: NaN matches NaN and an infinity matches the same infinity (no error);
//! any other non-finite pair makes the max error `+∞` and — unlike idiff, which only raises the
//! max error and relies on its finite `FLT_MAX` hardfail default — also counts the pixel as
//! failed and warned, so a NaN can never pass.

use serde::Serialize;

use super::{paired_channels, MetricError, Verdict};
use crate::image::Image;

/// idiff's thresholds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct IdiffThresholds {
    /// Per-channel absolute difference above which a pixel fails (`-fail`).
    pub fail: f64,
    /// Percentage (0–100) of failing pixels allowed (`-failpercent`).
    pub failpercent: f64,
    /// Any error above this fails outright (`-hardfail`).
    pub hardfail: f64,
    /// Per-channel absolute difference above which a pixel warns (`-warn`).
    pub warn: f64,
    /// Percentage (0–100) of warning pixels allowed (`-warnpercent`).
    pub warnpercent: f64,
    /// Any error above this warns (`-hardwarn`).
    pub hardwarn: f64,
}

impl Default for IdiffThresholds {
    fn default() -> Self {
        IdiffThresholds {
            fail: 1e-6,
            failpercent: 0.0,
            hardfail: f64::INFINITY,
            warn: 1e-6,
            warnpercent: 0.0,
            hardwarn: f64::INFINITY,
        }
    }
}

/// Where the largest error is.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MaxAt {
    /// Column.
    pub x: usize,
    /// Row (0 at the top).
    pub y: usize,
    /// Channel name.
    pub channel: String,
}

/// The result of an idiff-style comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IdiffResult {
    /// PASS, WARN or FAIL.
    pub verdict: Verdict,
    /// The thresholds used.
    pub thresholds: IdiffThresholds,
    /// Channels compared.
    pub channels: Vec<String>,
    /// Number of pixels.
    pub pixels: usize,
    /// Pixels with some channel's error above `warn`.
    pub warn_pixels: usize,
    /// Pixels with some channel's error above `fail`.
    pub fail_pixels: usize,
    /// `100 · warn_pixels / pixels`.
    pub warn_percent: f64,
    /// `100 · fail_pixels / pixels`.
    pub fail_percent: f64,
    /// `Σ|a − b| / (pixels · channels)`, the sum over the finite errors (as idiff).
    pub mean_error: f64,
    /// `√(Σ|a − b|² / (pixels · channels))`, likewise.
    pub rms_error: f64,
    /// `20·log₁₀(max(1, largest value)/RMS)` in dB (`+∞`, serialised as null, when RMS is 0).
    pub psnr_db: f64,
    /// Largest error.
    pub max_error: f64,
    /// Where the largest error is (`None` when the images agree exactly).
    pub max_at: Option<MaxAt>,
}

/// idiff's comparison of test `a` against reference `b` over `channels` (see the module docs).
///
/// # Errors
/// [`MetricError`] for a size mismatch, a missing channel, or no channels.
pub fn idiff(
    a: &Image,
    b: &Image,
    channels: &[String],
    thresholds: IdiffThresholds,
) -> Result<IdiffResult, MetricError> {
    let pairs = paired_channels(a, b, channels)?;
    let n = b.pixel_count();
    let mut warned = vec![false; n];
    let mut failed = vec![false; n];
    let (mut sum, mut sum2) = (0.0f64, 0.0f64);
    let mut max_value = 1.0f64;
    let mut max_error = 0.0f64;
    let mut max_at: Option<(usize, usize)> = None;
    for (c, (ca, cb)) in pairs.iter().enumerate() {
        for i in 0..n {
            let (x, y) = (ca[i], cb[i]);
            let f = if x.is_finite() && y.is_finite() {
                max_value = max_value.max(x).max(y);
                let f = (x - y).abs();
                sum += f;
                sum2 += f * f;
                f
            } else if (x.is_nan() && y.is_nan()) || x == y {
                // NaN matches NaN, an infinity the same infinity.
                continue;
            } else {
                f64::INFINITY
            };
            if f > max_error {
                max_error = f;
                max_at = Some((i, c));
            }
            if f > thresholds.warn {
                warned[i] = true;
            }
            if f > thresholds.fail {
                failed[i] = true;
            }
        }
    }
    let warn_pixels = warned.iter().filter(|&&w| w).count();
    let fail_pixels = failed.iter().filter(|&&f| f).count();
    #[allow(clippy::cast_precision_loss)]
    let (npix, nvals) = (n as f64, (n * pairs.len()) as f64);
    let mean_error = sum / nvals;
    let rms_error = (sum2 / nvals).sqrt();
    let psnr_db = if rms_error == 0.0 {
        f64::INFINITY
    } else {
        20.0 * libm::log10(max_value / rms_error)
    };
    #[allow(clippy::cast_precision_loss)]
    let (fail_count, warn_count) = (fail_pixels as f64, warn_pixels as f64);
    let verdict = if fail_count > thresholds.failpercent / 100.0 * npix
        || max_error > thresholds.hardfail
    {
        Verdict::Fail
    } else if warn_count > thresholds.warnpercent / 100.0 * npix || max_error > thresholds.hardwarn
    {
        Verdict::Warn
    } else {
        Verdict::Pass
    };
    let w = b.width;
    Ok(IdiffResult {
        verdict,
        thresholds,
        channels: channels.to_vec(),
        pixels: n,
        warn_pixels,
        fail_pixels,
        warn_percent: 100.0 * warn_count / npix,
        fail_percent: 100.0 * fail_count / npix,
        mean_error,
        rms_error,
        psnr_db,
        max_error,
        max_at: max_at.map(|(i, c)| MaxAt {
            x: i % w,
            y: i / w,
            channel: channels[c].clone(),
        }),
    })
}
