//! LDR-FLIP (Andersson et al., "FLIP: A Difference Evaluator for Alternating Images", HPG 2020)
//! through the `nv-flip` crate, bindings to NVIDIA's reference C++ implementation.
//!
//! Inputs are display-referred: linear images are tonemapped to 8-bit sRGB
//! ([`crate::image::tonemap`]) exactly as [`crate::image::write_png`] stores them, so FLIP of two
//! EXRs equals FLIP of their PNGs. The statistics are those the FLIP tool prints: mean, weighted
//! median and weighted quartiles (percentiles of the error histogram weighted by error value,
//! which the paper recommends over plain percentiles), min, max; plus a 100-bin histogram.

use serde::Serialize;

use super::{check_size, display_planes, MetricError, Side};
use crate::image::tonemap::tonemap_rgb8;
use crate::image::Image;

/// The FLIP paper's default observer: 67 pixels per degree of visual angle (a 0.7 m wide 4K
/// display seen from 0.7 m).
pub const DEFAULT_PPD: f32 = 67.0;

/// Number of histogram bins over `[0, 1]`, as the FLIP tool's pooling uses.
pub const HISTOGRAM_BINS: usize = 100;

/// A histogram of FLIP values over `[0, 1]` in [`HISTOGRAM_BINS`] equal bins.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlipHistogram {
    /// Width of one bin (`1 / bins`); bin `k` holds errors in `[k·w, (k+1)·w)`, the last bin
    /// includes 1.
    pub bin_width: f64,
    /// Pixels per bin.
    pub counts: Vec<u64>,
    /// Sum of the error values per bin (the "weighted histogram" of the FLIP tool's plots).
    pub weighted: Vec<f64>,
}

/// LDR-FLIP of a test image against a reference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlipResult {
    /// Pixels per degree used.
    pub ppd: f32,
    /// Mean FLIP error (the single number the paper recommends).
    pub mean: f64,
    /// Weighted median (50th weighted percentile).
    pub weighted_median: f64,
    /// First weighted quartile.
    pub weighted_q1: f64,
    /// Third weighted quartile.
    pub weighted_q3: f64,
    /// Smallest per-pixel error.
    pub min: f64,
    /// Largest per-pixel error.
    pub max: f64,
    /// Error histogram.
    pub histogram: FlipHistogram,
    /// Width of the error map.
    pub width: usize,
    /// Height of the error map.
    pub height: usize,
    /// Per-pixel FLIP error in `[0, 1]`, row-major, row 0 at the top.
    #[serde(skip)]
    pub error_map: Vec<f32>,
}

/// LDR-FLIP of interleaved 8-bit sRGB `test` against `reference` (`RGBRGB…`, row 0 first),
/// at `ppd` pixels per degree.
///
/// # Panics
/// When a buffer does not hold `3 · width · height` bytes, the image is empty, or a dimension
/// exceeds `u32`.
#[must_use]
pub fn flip_srgb8(
    reference: &[u8],
    test: &[u8],
    width: usize,
    height: usize,
    ppd: f32,
) -> FlipResult {
    let n = width * height;
    assert!(n > 0, "flip_srgb8: empty image");
    assert!(
        reference.len() == 3 * n && test.len() == 3 * n,
        "flip_srgb8: {} and {} bytes for a {width}×{height} RGB image",
        reference.len(),
        test.len()
    );
    let w = u32::try_from(width).expect("flip_srgb8: width exceeds u32");
    let h = u32::try_from(height).expect("flip_srgb8: height exceeds u32");
    let r = nv_flip::FlipImageRgb8::with_data(w, h, reference);
    let t = nv_flip::FlipImageRgb8::with_data(w, h, test);
    let map = nv_flip::flip(r, t, ppd);
    // The tool's pooled statistics, computed by the reference implementation's own pool.
    let mut pool = nv_flip::FlipPool::from_image(&map);
    let error_map = map.to_vec();
    let mut counts = vec![0u64; HISTOGRAM_BINS];
    let mut weighted = vec![0.0f64; HISTOGRAM_BINS];
    for &e in &error_map {
        // Bin k = ⌊e · bins⌋, clamped so that e = 1 falls in the last bin.
        #[allow(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            clippy::cast_precision_loss
        )]
        let k = ((f64::from(e) * HISTOGRAM_BINS as f64) as usize).min(HISTOGRAM_BINS - 1);
        counts[k] += 1;
        weighted[k] += f64::from(e);
    }
    #[allow(clippy::cast_precision_loss)]
    let mean = error_map.iter().map(|&e| f64::from(e)).sum::<f64>() / n as f64;
    FlipResult {
        ppd,
        mean,
        weighted_median: f64::from(pool.get_percentile(0.5, true)),
        weighted_q1: f64::from(pool.get_percentile(0.25, true)),
        weighted_q3: f64::from(pool.get_percentile(0.75, true)),
        // From the map itself: the pool's extremes start at FLT_MIN, not 0.
        min: error_map
            .iter()
            .copied()
            .fold(f32::INFINITY, f32::min)
            .into(),
        max: error_map.iter().copied().fold(0.0f32, f32::max).into(),
        histogram: FlipHistogram {
            #[allow(clippy::cast_precision_loss)]
            bin_width: 1.0 / HISTOGRAM_BINS as f64,
            counts,
            weighted,
        },
        width,
        height,
        error_map,
    }
}

/// LDR-FLIP of linear `test` against linear `reference`: both tonemapped at `exposure_stops`
/// to 8-bit sRGB (clamp, sRGB encode, round; grey images replicated to RGB), then
/// [`flip_srgb8`] at `ppd` (use [`DEFAULT_PPD`]).
///
/// The mean is accumulated in `f64` over the `f32` error map.
///
/// # Errors
/// [`MetricError`] for a size mismatch, an empty image, or an image with neither `R G B` nor a
/// grey channel.
pub fn flip_ldr(
    reference: &Image,
    test: &Image,
    exposure_stops: f32,
    ppd: f32,
) -> Result<FlipResult, MetricError> {
    check_size(reference, test, Side::A)?;
    if reference.pixel_count() == 0 {
        return Err(MetricError::Invalid("the images are empty".into()));
    }
    let r = tonemap_rgb8(display_planes(reference, Side::B)?, exposure_stops);
    let t = tonemap_rgb8(display_planes(test, Side::A)?, exposure_stops);
    Ok(flip_srgb8(&r, &t, reference.width, reference.height, ppd))
}
