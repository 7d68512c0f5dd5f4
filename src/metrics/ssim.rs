//! Structural similarity (SSIM), Wang, Bovik, Sheikh & Simoncelli, IEEE TIP 13(4), 2004.
//!
//! Written from the paper's definition: local statistics under a normalised 11×11 circular-
//! symmetric Gaussian window (σ = 1.5 px), `K₁ = 0.01`, `K₂ = 0.03`, `C₁ = (K₁L)²`,
//! `C₂ = (K₂L)²` for dynamic range `L`, and the mean of the SSIM map over the window positions
//! that lie wholly inside the image (the paper's MATLAB code's `'valid'` filtering).

use super::{check_size, display_planes, MetricError, Side};
use crate::image::tonemap::tonemap_rgb8;
use crate::image::Image;

/// `K₁` of Wang et al. 2004.
pub const SSIM_K1: f64 = 0.01;
/// `K₂` of Wang et al. 2004.
pub const SSIM_K2: f64 = 0.03;
/// Standard deviation of the Gaussian window, in pixels.
pub const SSIM_SIGMA: f64 = 1.5;
/// Half-width of the window: 5, i.e. 11×11.
pub const SSIM_RADIUS: usize = 5;

/// The normalised 1-D Gaussian `wₖ ∝ exp(−k²/(2σ²))`, `k = −r..=r`.
fn gaussian_kernel(radius: usize, sigma: f64) -> Vec<f64> {
    #[allow(clippy::cast_precision_loss, clippy::cast_possible_wrap)]
    let w: Vec<f64> = (0..=2 * radius)
        .map(|i| {
            let k = i as f64 - radius as f64;
            libm::exp(-k * k / (2.0 * sigma * sigma))
        })
        .collect();
    let s: f64 = w.iter().sum();
    w.into_iter().map(|x| x / s).collect()
}

/// Separable 'valid' convolution: output `(w − 2r) × (h − 2r)`.
fn filter_valid(src: &[f64], w: usize, h: usize, kernel: &[f64]) -> Vec<f64> {
    let taps = kernel.len();
    let (ow, oh) = (w + 1 - taps, h + 1 - taps);
    let mut horizontal = vec![0.0; ow * h];
    for y in 0..h {
        let row = &src[y * w..(y + 1) * w];
        for x in 0..ow {
            horizontal[y * ow + x] = kernel
                .iter()
                .zip(&row[x..x + taps])
                .map(|(k, v)| k * v)
                .sum();
        }
    }
    let mut out = vec![0.0; ow * oh];
    for y in 0..oh {
        for x in 0..ow {
            out[y * ow + x] = kernel
                .iter()
                .enumerate()
                .map(|(k, kv)| kv * horizontal[(y + k) * ow + x])
                .sum();
        }
    }
    out
}

/// Mean SSIM of one channel, `a` against `b`, both `width × height`, for dynamic range
/// `dynamic_range` (`L`; 1 for values in `[0, 1]`, 255 for 8-bit codes):
///
/// `SSIM(x, y) = (2μₓμᵧ + C₁)(2σₓᵧ + C₂) / ((μₓ² + μᵧ² + C₁)(σₓ² + σᵧ² + C₂))`,
/// with μ, σ², σₓᵧ the Gaussian-weighted local means, variances and covariance, averaged over
/// the window positions wholly inside the image. Identical inputs give exactly 1. For images
/// smaller than 11 pixels in a dimension the window shrinks to the largest odd size that fits
/// (σ stays 1.5), so a 1×1 image compares single values.
///
/// # Panics
/// When `a` or `b` does not hold `width · height` values, or the image is empty.
#[must_use]
pub fn ssim(a: &[f32], b: &[f32], width: usize, height: usize, dynamic_range: f64) -> f64 {
    let n = width * height;
    assert!(n > 0, "ssim: empty image");
    assert!(
        a.len() == n && b.len() == n,
        "ssim: {} and {} values for a {width}×{height} image",
        a.len(),
        b.len()
    );
    let radius = SSIM_RADIUS.min((width.min(height) - 1) / 2);
    let kernel = gaussian_kernel(radius, SSIM_SIGMA);
    let x: Vec<f64> = a.iter().map(|&v| f64::from(v)).collect();
    let y: Vec<f64> = b.iter().map(|&v| f64::from(v)).collect();
    let xx: Vec<f64> = x.iter().map(|v| v * v).collect();
    let yy: Vec<f64> = y.iter().map(|v| v * v).collect();
    let xy: Vec<f64> = x.iter().zip(&y).map(|(p, q)| p * q).collect();
    let [mu_x, mu_y, e_xx, e_yy, e_xy] =
        [&x, &y, &xx, &yy, &xy].map(|s| filter_valid(s, width, height, &kernel));
    let c1 = (SSIM_K1 * dynamic_range).powi(2);
    let c2 = (SSIM_K2 * dynamic_range).powi(2);
    let mut sum = 0.0;
    for i in 0..mu_x.len() {
        let (mx, my) = (mu_x[i], mu_y[i]);
        // Local (co)variances E[xy] − E[x]E[y].
        let sxx = e_xx[i] - mx * mx;
        let syy = e_yy[i] - my * my;
        let sxy = e_xy[i] - mx * my;
        sum += ((2.0 * mx * my + c1) * (2.0 * sxy + c2))
            / ((mx * mx + my * my + c1) * (sxx + syy + c2));
    }
    #[allow(clippy::cast_precision_loss)]
    let count = mu_x.len() as f64;
    sum / count
}

/// Rec. 709 luma weights applied to sRGB-encoded values: `Y' = 0.2126 R' + 0.7152 G' + 0.0722 B'`.
const LUMA: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// SSIM on luma of the display view: both images tonemapped at `exposure_stops` to 8-bit sRGB
/// (as [`crate::image::write_png`] would store them), luma `Y' = 0.2126 R' + 0.7152 G' +
/// 0.0722 B'` of the codes divided by 255, then [`ssim`] with `L = 1`. Grey images (one channel
/// or `Y`) use their single plane. This is the display-referred SSIM the paper defines (it was
/// designed for 8-bit grey images), not SSIM of linear radiance.
///
/// # Errors
/// [`MetricError`] for a size mismatch or an image with neither `R G B` nor a grey channel.
pub fn ssim_luma(a: &Image, b: &Image, exposure_stops: f32) -> Result<f64, MetricError> {
    check_size(b, a, Side::A)?;
    let la = display_luma(a, Side::A, exposure_stops)?;
    let lb = display_luma(b, Side::B, exposure_stops)?;
    if la.is_empty() {
        return Err(MetricError::Invalid("the images are empty".into()));
    }
    Ok(ssim(&la, &lb, a.width, a.height, 1.0))
}

/// The display luma plane of `image`, in `[0, 1]`.
fn display_luma(image: &Image, side: Side, stops: f32) -> Result<Vec<f32>, MetricError> {
    let planes = display_planes(image, side)?;
    let rgb8 = tonemap_rgb8(planes, stops);
    #[allow(clippy::cast_possible_truncation)]
    let luma = rgb8
        .chunks_exact(3)
        .map(|p| {
            let y: f64 = p.iter().zip(LUMA).map(|(&c, w)| f64::from(c) * w).sum();
            (y / 255.0) as f32
        })
        .collect();
    Ok(luma)
}
