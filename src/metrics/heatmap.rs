//! Error heatmaps: a per-pixel error map written as a PNG through a perceptual colour map.
//!
//! The colour map is magma (Smith & van der Walt's matplotlib map), the 256-entry table that
//! NVIDIA's FLIP tool uses, taken from the `nv-flip` crate so heatmaps match FLIP's own error
//! images. The image has no legend: the caller states the scale (value at black, value at the
//! top of the map) in its output; [`HeatmapScale`] is returned for that.

use std::path::Path;

use image::ExtendedColorType;
use serde::Serialize;

use crate::image::{write_png_bytes, ImageError};

/// Colour of non-finite values (NaN, ±∞): pure cyan, which magma never produces.
pub const NON_FINITE_COLOUR: [u8; 3] = [0, 255, 255];

/// The linear value range mapped onto the colour map: `min` → first entry (black),
/// `max` → last entry (pale yellow); values outside are clamped.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct HeatmapScale {
    /// Value shown as the first colour.
    pub min: f32,
    /// Value shown as the last colour.
    pub max: f32,
}

impl HeatmapScale {
    /// `[0, largest finite value]` of `values` (`[0, 1]` when that is 0 or there is none).
    #[must_use]
    pub fn auto(values: &[f32]) -> Self {
        let max = values
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0f32, f32::max);
        HeatmapScale {
            min: 0.0,
            max: if max > 0.0 { max } else { 1.0 },
        }
    }
}

/// The 256 entries of the magma colour map, sRGB 8-bit, dark to light.
#[must_use]
pub fn magma() -> Vec<[u8; 3]> {
    nv_flip::magma_lut()
        .to_vec()
        .chunks_exact(3)
        .map(|c| [c[0], c[1], c[2]])
        .collect()
}

/// Interleaved sRGB 8-bit colours of `values` under `scale`: index
/// `round(255 · clamp((v − min)/(max − min), 0, 1))` into [`magma`]; non-finite values get
/// [`NON_FINITE_COLOUR`]. A degenerate scale (`max ≤ min`) maps everything finite to black.
#[must_use]
pub fn heatmap_rgb8(values: &[f32], scale: HeatmapScale) -> Vec<u8> {
    let lut = magma();
    let span = scale.max - scale.min;
    let mut out = Vec::with_capacity(3 * values.len());
    for &v in values {
        let c = if !v.is_finite() {
            NON_FINITE_COLOUR
        } else if span <= 0.0 {
            lut[0]
        } else {
            let u = ((v - scale.min) / span).clamp(0.0, 1.0);
            // In [0, 255] after the clamp.
            #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
            let k = (u * 255.0).round() as usize;
            lut[k]
        };
        out.extend_from_slice(&c);
    }
    out
}

/// Writes `values` (`width × height`, row 0 at the top) as a magma heatmap PNG under `scale`,
/// atomically.
///
/// # Errors
/// [`ImageError::InvalidImage`] when `values` is not `width · height` long or the size is zero;
/// [`ImageError::Io`]/[`ImageError::Png`] when writing fails.
pub fn write_heatmap(
    path: impl AsRef<Path>,
    values: &[f32],
    width: usize,
    height: usize,
    scale: HeatmapScale,
) -> Result<(), ImageError> {
    let path = path.as_ref();
    if values.len() != width * height {
        return Err(ImageError::InvalidImage {
            path: path.to_path_buf(),
            reason: format!("{} values for a {width}×{height} heatmap", values.len()),
        });
    }
    write_png_bytes(
        path,
        width,
        height,
        &heatmap_rgb8(values, scale),
        ExtendedColorType::Rgb8,
    )
}
