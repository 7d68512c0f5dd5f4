//! Per-pixel error metrics: MSE, RMSE, relMSE, PSNR, mean and max absolute error.
//!
//! All sums run in `f64`. For several channels, the mean is over every (pixel, channel) value.

use serde::Serialize;

use super::{paired_channels, MetricError};
use crate::image::Image;

/// The ε of [`relmse`] used by default: `1e-2`, as in the relMSE of Rousselle et al. and the
/// denoising literature, keeping near-black reference pixels from dominating.
pub const RELMSE_EPSILON: f64 = 1e-2;

/// The PSNR peak used by default: `1.0`, the white of a linear image in `[0, 1]`.
pub const DEFAULT_PEAK: f64 = 1.0;

/// Panics unless the slices have equal length (the metrics' common precondition).
fn same_len(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(
        a.len(),
        b.len(),
        "{what}: slices of {} and {} values",
        a.len(),
        b.len()
    );
}

/// Mean squared error, `MSE = (1/n) Σᵢ (aᵢ − bᵢ)²`; 0 for empty slices. A NaN anywhere makes
/// the result NaN.
///
/// # Panics
/// When `a.len() != b.len()`.
#[must_use]
pub fn mse(a: &[f64], b: &[f64]) -> f64 {
    same_len(a, b, "mse");
    if a.is_empty() {
        return 0.0;
    }
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| {
            let d = x - y;
            d * d
        })
        .sum();
    #[allow(clippy::cast_precision_loss)]
    let n = a.len() as f64;
    sum / n
}

/// Root mean squared error, `RMSE = √MSE`.
///
/// # Panics
/// When `a.len() != b.len()`.
#[must_use]
pub fn rmse(a: &[f64], b: &[f64]) -> f64 {
    mse(a, b).sqrt()
}

/// Relative MSE against the reference `b`: `relMSE = (1/n) Σᵢ (aᵢ − bᵢ)² / (bᵢ² + ε)`, the
/// Mitsuba/pbrt-style error that weighs dark and bright pixels alike; use
/// [`RELMSE_EPSILON`] (`1e-2`) for ε unless a study states otherwise.
///
/// # Panics
/// When `a.len() != b.len()`.
#[must_use]
pub fn relmse(a: &[f64], b: &[f64], epsilon: f64) -> f64 {
    same_len(a, b, "relmse");
    if a.is_empty() {
        return 0.0;
    }
    let sum: f64 = a
        .iter()
        .zip(b)
        .map(|(&x, &y)| (x - y) * (x - y) / (y * y + epsilon))
        .sum();
    #[allow(clippy::cast_precision_loss)]
    let n = a.len() as f64;
    sum / n
}

/// Peak signal-to-noise ratio in dB for a stated `peak`: `PSNR = 10·log₁₀(peak² / MSE)`;
/// `+∞` when `MSE = 0`.
#[must_use]
pub fn psnr(mse: f64, peak: f64) -> f64 {
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * libm::log10(peak * peak / mse)
    }
}

/// Mean absolute error, `(1/n) Σᵢ |aᵢ − bᵢ|`.
///
/// # Panics
/// When `a.len() != b.len()`.
#[must_use]
pub fn mean_abs_error(a: &[f64], b: &[f64]) -> f64 {
    same_len(a, b, "mean_abs_error");
    if a.is_empty() {
        return 0.0;
    }
    let sum: f64 = a.iter().zip(b).map(|(&x, &y)| (x - y).abs()).sum();
    #[allow(clippy::cast_precision_loss)]
    let n = a.len() as f64;
    sum / n
}

/// Largest absolute difference, `maxᵢ |aᵢ − bᵢ|` (NaN if any difference is NaN).
///
/// # Panics
/// When `a.len() != b.len()`.
#[must_use]
pub fn max_abs_error(a: &[f64], b: &[f64]) -> f64 {
    same_len(a, b, "max_abs_error");
    a.iter()
        .zip(b)
        .map(|(&x, &y)| (x - y).abs())
        .fold(0.0, |m: f64, d| {
            if d.is_nan() || m.is_nan() {
                f64::NAN
            } else {
                m.max(d)
            }
        })
}

/// Per-pixel absolute difference, the largest over `channels` pairs: `eᵢ = max_c |a_c,ᵢ − b_c,ᵢ|`
/// (for heatmaps).
///
/// # Panics
/// When the slices differ in length.
#[must_use]
pub fn abs_diff_map(pairs: &[(&[f64], &[f64])]) -> Vec<f64> {
    let n = pairs.first().map_or(0, |p| p.0.len());
    let mut out = vec![0.0f64; n];
    for (a, b) in pairs {
        same_len(a, b, "abs_diff_map");
        assert_eq!(a.len(), n, "abs_diff_map: channels of different lengths");
        for ((o, &x), &y) in out.iter_mut().zip(a.iter()).zip(b.iter()) {
            let d = (x - y).abs();
            *o = if d.is_nan() || o.is_nan() {
                f64::NAN
            } else {
                o.max(d)
            };
        }
    }
    out
}

/// The pixel metrics of one comparison, over a set of channels.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PixelMetrics {
    /// Channels compared.
    pub channels: Vec<String>,
    /// [`mse`] over all (pixel, channel) values.
    pub mse: f64,
    /// [`rmse`].
    pub rmse: f64,
    /// [`relmse`] with ε = [`relmse_epsilon`](Self::relmse_epsilon).
    pub relmse: f64,
    /// The ε used for relMSE.
    pub relmse_epsilon: f64,
    /// [`psnr`] for [`peak`](Self::peak), in dB (`+∞` for identical images, serialised as null).
    pub psnr_db: f64,
    /// The PSNR peak.
    pub peak: f64,
    /// [`mean_abs_error`].
    pub mean_abs_error: f64,
    /// [`max_abs_error`].
    pub max_abs_error: f64,
}

/// MSE, RMSE, relMSE (ε = `relmse_epsilon`), PSNR (for `peak`), mean and max absolute error of
/// test `a` against reference `b` over `channels`, each a mean over all (pixel, channel) values.
///
/// # Errors
/// [`MetricError`] when a channel is missing, the sizes differ, or `channels` is empty.
pub fn pixel_metrics(
    a: &Image,
    b: &Image,
    channels: &[String],
    relmse_epsilon: f64,
    peak: f64,
) -> Result<PixelMetrics, MetricError> {
    let pairs = paired_channels(a, b, channels)?;
    let av: Vec<f64> = pairs.iter().flat_map(|p| p.0.iter().copied()).collect();
    let bv: Vec<f64> = pairs.iter().flat_map(|p| p.1.iter().copied()).collect();
    let m = mse(&av, &bv);
    Ok(PixelMetrics {
        channels: channels.to_vec(),
        mse: m,
        rmse: m.sqrt(),
        relmse: relmse(&av, &bv, relmse_epsilon),
        relmse_epsilon,
        psnr_db: psnr(m, peak),
        peak,
        mean_abs_error: mean_abs_error(&av, &bv),
        max_abs_error: max_abs_error(&av, &bv),
    })
}
