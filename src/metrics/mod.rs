//! Image metrics: MSE, RMSE, relMSE, PSNR, SSIM, FLIP, Z-test, geometric AOV metrics, idiff-style thresholds.
//!
//! Every metric is a pure function of images or channel slices; its doc comment states the
//! formula. Conventions: `a` is the image under test, `b` the reference (where the formula is
//! asymmetric, as relMSE and FLIP are); images are linear, planar, row 0 at the top.
//!
//! - [`pixel`]: MSE, RMSE, relMSE, PSNR, mean/max absolute error.
//! - [`ssim`]: SSIM (Wang et al. 2004, 11×11 Gaussian window, σ = 1.5).
//! - [`flip`]: LDR-FLIP through NVIDIA's reference implementation (`nv-flip`).
//! - [`ztest`]: Mitsuba 3's per-pixel Z-test with Šidák correction.
//! - [`aov`]: geometric AOV agreement (mask, `t` in ULP, normal angle, ids).
//! - [`idiff`]: OpenImageIO `idiff`'s fail/warn thresholds and verdict.
//! - [`heatmap`]: error maps as PNGs with the magma colour map.
//! - the `raycheck compare` front end is [`crate::cli::compare`].

pub mod aov;
pub mod engine;
pub mod flip;
pub mod heatmap;
pub mod idiff;
pub mod pixel;
pub mod ssim;
pub mod stats;
pub mod ztest;

use std::fmt;

use serde::Serialize;

use crate::image::Image;

/// One channel of the test image and the same channel of the reference.
pub type ChannelPair<'a> = (&'a [f64], &'a [f64]);

/// Which input of a comparison an error is about (the CLI turns it into a file name).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Side {
    /// The image under test.
    A,
    /// The reference image.
    B,
    /// The variance image of `a`.
    VarianceA,
    /// The variance image of `b`.
    VarianceB,
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::A => "image a",
            Side::B => "image b",
            Side::VarianceA => "variance of a",
            Side::VarianceB => "variance of b",
        })
    }
}

/// Why a metric could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricError {
    /// An input lacks a channel the metric needs.
    #[error("{side} has no channel `{channel}` (it has: {})", if available.is_empty() { "(none)".to_string() } else { available.join(", ") })]
    MissingChannel {
        /// The input.
        side: Side,
        /// The channel needed.
        channel: String,
        /// The channels it has.
        available: Vec<String>,
    },
    /// Two inputs differ in size.
    #[error("{side} is {}×{} but image b is {}×{}", found.0, found.1, expected.0, expected.1)]
    SizeMismatch {
        /// The input whose size is wrong.
        side: Side,
        /// The reference size `(width, height)`.
        expected: (usize, usize),
        /// Its size `(width, height)`.
        found: (usize, usize),
    },
    /// The inputs are unusable for this metric (empty image, no channels to compare, …).
    #[error("{0}")]
    Invalid(String),
}

/// The outcome of a thresholded comparison, ordered from best to worst.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Verdict {
    /// Within all thresholds.
    Pass,
    /// Within the failure thresholds but not the warning ones.
    Warn,
    /// Outside a failure threshold.
    Fail,
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Verdict::Pass => "PASS",
            Verdict::Warn => "WARN",
            Verdict::Fail => "FAIL",
        })
    }
}

/// Checks that `other` has the size of `reference` (image b).
///
/// # Errors
/// [`MetricError::SizeMismatch`] naming `side`.
pub fn check_size(reference: &Image, other: &Image, side: Side) -> Result<(), MetricError> {
    if (reference.width, reference.height) == (other.width, other.height) {
        Ok(())
    } else {
        Err(MetricError::SizeMismatch {
            side,
            expected: (reference.width, reference.height),
            found: (other.width, other.height),
        })
    }
}

/// The channel `name` of `image`, or an error naming `side`.
///
/// # Errors
/// [`MetricError::MissingChannel`].
pub fn require<'a>(image: &'a Image, side: Side, name: &str) -> Result<&'a [f64], MetricError> {
    image
        .channel(name)
        .ok_or_else(|| MetricError::MissingChannel {
            side,
            channel: name.to_string(),
            available: image.channel_names(),
        })
}

/// The channels `names` of `a` and `b`, pairwise, after checking that the sizes agree.
///
/// # Errors
/// [`MetricError::SizeMismatch`], [`MetricError::MissingChannel`], or
/// [`MetricError::Invalid`] for an empty list or an empty image.
pub fn paired_channels<'a>(
    a: &'a Image,
    b: &'a Image,
    names: &[String],
) -> Result<Vec<ChannelPair<'a>>, MetricError> {
    check_size(b, a, Side::A)?;
    if names.is_empty() {
        return Err(MetricError::Invalid("no channels to compare".into()));
    }
    if b.pixel_count() == 0 {
        return Err(MetricError::Invalid("the images are empty".into()));
    }
    names
        .iter()
        .map(|n| Ok((require(a, Side::A, n)?, require(b, Side::B, n)?)))
        .collect()
}

/// The channels a pixel metric compares by default: `R G B` when both images have them, else
/// every channel of `b` (the reference), which `a` must then have too.
#[must_use]
pub fn default_channels(a: &Image, b: &Image) -> Vec<String> {
    let rgb = ["R", "G", "B"];
    if rgb
        .iter()
        .all(|c| a.channel(c).is_some() && b.channel(c).is_some())
    {
        rgb.iter().map(|c| (*c).to_string()).collect()
    } else {
        b.channel_names()
    }
}

/// The display planes of `image` (`R G B`, or a grey plane three times), or an error naming
/// `side`.
///
/// # Errors
/// [`MetricError::MissingChannel`] (for `R`) when the image has neither.
pub fn display_planes(image: &Image, side: Side) -> Result<[&[f64]; 3], MetricError> {
    image
        .display_planes()
        .ok_or_else(|| MetricError::MissingChannel {
            side,
            channel: "R".into(),
            available: image.channel_names(),
        })
}
