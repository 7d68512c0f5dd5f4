//! Geometric AOV agreement (design.md §6, tier 1): hit mask, hit distance `t` in ULP of the
//! comparison's precision (the coarser [`Storage`] of the two images: `f32` when either came
//! from EXR, `f64` for two f64 images such as a render and an `.npz` baseline), normal angle,
//! shape and primitive ids.
//!
//! Channels: `mask` (> 0.5 is a hit), `t`, `N.X N.Y N.Z`, `shape`, `prim` (see
//! [`crate::image`]). Each group is compared when both images have it. Hits are read from `mask`;
//! without it, from `shape ≥ 0`; without that, from a finite `t > 0`.
//!
//! Silhouettes — pixels whose 4-neighbourhood crosses a mask or shape boundary in the reference
//! — are where the tiers do not expect exact agreement (a pixel centre within rounding of an
//! edge); [`silhouette_mask`] finds them so they can be excluded.

use serde::Serialize;

use super::stats::Distribution;
use super::{check_size, MetricError, Side};
use crate::image::{Image, Storage};

/// The hit mask of an AOV image (see the module docs for the channel precedence), or `None`
/// when it has none of `mask`, `shape`, `t`.
#[must_use]
pub fn hit_mask(image: &Image) -> Option<Vec<bool>> {
    if let Some(m) = image.channel("mask") {
        Some(m.iter().map(|&v| v > 0.5).collect())
    } else if let Some(s) = image.channel("shape") {
        Some(s.iter().map(|&v| v >= 0.0).collect())
    } else {
        image
            .channel("t")
            .map(|t| t.iter().map(|&v| v.is_finite() && v > 0.0).collect())
    }
}

/// Whether `image` has any of the geometric AOV channels (`mask`, `t`, `N.X`, `shape`, `prim`).
#[must_use]
pub fn has_aov_channels(image: &Image) -> bool {
    ["mask", "t", "N.X", "shape", "prim"]
        .iter()
        .any(|c| image.channel(c).is_some())
}

/// Silhouette pixels of a reference AOV image: `true` where a 4-neighbour (left, right, up,
/// down, inside the image) differs in hit/miss or, when the image has `shape`, in shape id.
///
/// # Errors
/// [`MetricError::MissingChannel`] (for `mask`) when the image has no hit information.
pub fn silhouette_mask(reference: &Image) -> Result<Vec<bool>, MetricError> {
    let hit = hit_mask(reference).ok_or_else(|| MetricError::MissingChannel {
        side: Side::B,
        channel: "mask".into(),
        available: reference.channel_names(),
    })?;
    let shape = reference.channel("shape");
    let (w, h) = (reference.width, reference.height);
    let key = |i: usize| (hit[i], shape.map(|s| s[i].to_bits()));
    let mut out = vec![false; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let k = key(i);
            let differs = (x > 0 && key(i - 1) != k)
                || (x + 1 < w && key(i + 1) != k)
                || (y > 0 && key(i - w) != k)
                || (y + 1 < h && key(i + w) != k);
            out[i] = differs;
        }
    }
    Ok(out)
}

/// Distance in units in the last place between two `f32`s: the number of representable floats
/// between them, counting across zero (`+0` and `−0` are 0 apart). Infinite when either is NaN.
#[must_use]
pub fn ulp_distance_f32(a: f32, b: f32) -> f64 {
    if a.is_nan() || b.is_nan() {
        return f64::INFINITY;
    }
    // Map the sign-magnitude bit pattern to a monotone integer line: ordered(x) < ordered(y)
    // iff x < y, with ±0 both at 0.
    fn ordered(x: f32) -> i64 {
        let bits = i64::from(x.to_bits() & 0x7fff_ffff);
        if x.is_sign_negative() {
            -bits
        } else {
            bits
        }
    }
    #[allow(clippy::cast_precision_loss)]
    let d = (ordered(a) - ordered(b)).unsigned_abs() as f64;
    d
}

/// Distance in units in the last place between two `f64`s, as [`ulp_distance_f32`] (the
/// count may exceed 2^53 only for values of opposite sign far apart; it is then rounded).
#[must_use]
pub fn ulp_distance_f64(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        return f64::INFINITY;
    }
    // The same monotone integer line as for f32, in i128 so the difference cannot overflow.
    fn ordered(x: f64) -> i128 {
        let bits = i128::from(x.to_bits() & 0x7fff_ffff_ffff_ffff);
        if x.is_sign_negative() {
            -bits
        } else {
            bits
        }
    }
    #[allow(clippy::cast_precision_loss)]
    let d = (ordered(a) - ordered(b)).unsigned_abs() as f64;
    d
}

/// Distance in ULPs of `storage`: [`ulp_distance_f32`] of the values rounded to f32, or
/// [`ulp_distance_f64`].
#[must_use]
pub fn ulp_distance(a: f64, b: f64, storage: Storage) -> f64 {
    match storage {
        // Step: round to nearest f32 (a no-op for values already f32, as an EXR's are).
        #[allow(clippy::cast_possible_truncation)]
        Storage::F32 => ulp_distance_f32(a as f32, b as f32),
        Storage::F64 => ulp_distance_f64(a, b),
    }
}

/// Angle between two vectors in degrees, `atan2(|a × b|, a · b)` (accurate for tiny angles,
/// unlike `acos` of the dot product; no normalisation needed). NaN when either is zero or
/// non-finite.
#[must_use]
pub fn angle_degrees(a: [f64; 3], b: [f64; 3]) -> f64 {
    let cross = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let sin = (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
    let cos = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let zero = |v: [f64; 3]| v.iter().all(|&c| c == 0.0);
    if zero(a) || zero(b) || !sin.is_finite() || !cos.is_finite() {
        return f64::NAN;
    }
    libm::atan2(sin, cos).to_degrees()
}

/// Geometric agreement of a test AOV image with a reference.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AovMetrics {
    /// Pixels compared (all pixels minus the excluded ones).
    pub pixels_compared: usize,
    /// Pixels excluded by the caller's mask (e.g. silhouettes).
    pub pixels_excluded: usize,
    /// Compared pixels where one image hits and the other misses.
    pub mask_mismatches: usize,
    /// `mask_mismatches / pixels_compared`.
    pub mask_mismatch_fraction: f64,
    /// Compared pixels that hit in both.
    pub hit_in_both: usize,
    /// The precision of the comparison and unit of `t_ulp`: the coarser storage of the two.
    pub storage: Storage,
    /// `t` error in ULP of `storage` ([`ulp_distance`]) over pixels hit in both.
    pub t_ulp: Option<Distribution>,
    /// `|t_a − t_b| / |t_b|` over pixels hit in both.
    pub t_relative: Option<Distribution>,
    /// Normal angle error in degrees ([`angle_degrees`]) over pixels hit in both (NaN angles,
    /// from zero or non-finite normals, are counted in `normal_invalid` instead).
    pub normal_degrees: Option<Distribution>,
    /// Pixels hit in both whose normal angle is undefined.
    pub normal_invalid: usize,
    /// Pixels hit in both with different `shape` ids.
    pub shape_mismatches: Option<usize>,
    /// Pixels hit in both, on the same shape, with different `prim` ids.
    pub prim_mismatches: Option<usize>,
}

/// AOV metrics of `test` against `reference` over the pixels not in `exclude` (`true` =
/// excluded; pass [`silhouette_mask`]`(reference)` to skip silhouettes). `t` is compared in
/// ULPs of the coarser [`Storage`] of the two images; to compare every value at that
/// precision, pass images rounded to it ([`Image::rounded_to`]).
///
/// # Errors
/// [`MetricError`] for a size mismatch, an exclusion mask of the wrong length, or an image
/// without hit information (`mask`, `shape` or `t`).
pub fn aov_metrics(
    test: &Image,
    reference: &Image,
    exclude: Option<&[bool]>,
) -> Result<AovMetrics, MetricError> {
    check_size(reference, test, Side::A)?;
    let n = reference.pixel_count();
    if let Some(e) = exclude {
        if e.len() != n {
            return Err(MetricError::Invalid(format!(
                "exclusion mask has {} entries for {n} pixels",
                e.len()
            )));
        }
    }
    let missing = |image: &Image, side| MetricError::MissingChannel {
        side,
        channel: "mask".into(),
        available: image.channel_names(),
    };
    let storage = test.storage.coarser(reference.storage);
    let hit_a = hit_mask(test).ok_or_else(|| missing(test, Side::A))?;
    let hit_b = hit_mask(reference).ok_or_else(|| missing(reference, Side::B))?;
    let both = |name: &str| Some((test.channel(name)?, reference.channel(name)?));
    let t = both("t");
    let normals = match (both("N.X"), both("N.Y"), both("N.Z")) {
        (Some(x), Some(y), Some(z)) => Some((x, y, z)),
        _ => None,
    };
    let shape = both("shape");
    let prim = both("prim");

    let mut compared = 0usize;
    let mut mask_mismatches = 0usize;
    let mut hit_in_both = 0usize;
    let mut t_ulp = Vec::new();
    let mut t_rel = Vec::new();
    let mut angles = Vec::new();
    let mut normal_invalid = 0usize;
    let mut shape_mismatches = 0usize;
    let mut prim_mismatches = 0usize;
    for i in 0..n {
        if exclude.is_some_and(|e| e[i]) {
            continue;
        }
        compared += 1;
        if hit_a[i] != hit_b[i] {
            mask_mismatches += 1;
            continue;
        }
        if !hit_b[i] {
            continue;
        }
        hit_in_both += 1;
        if let Some((ta, tb)) = t {
            t_ulp.push(ulp_distance(ta[i], tb[i], storage));
            t_rel.push(((ta[i] - tb[i]) / tb[i]).abs());
        }
        if let Some((x, y, z)) = normals {
            let angle = angle_degrees([x.0[i], y.0[i], z.0[i]], [x.1[i], y.1[i], z.1[i]]);
            if angle.is_nan() {
                normal_invalid += 1;
            } else {
                angles.push(angle);
            }
        }
        let same_shape = match shape {
            Some((sa, sb)) => {
                let same = sa[i] == sb[i];
                if !same {
                    shape_mismatches += 1;
                }
                same
            }
            None => true,
        };
        if let Some((pa, pb)) = prim {
            if same_shape && pa[i] != pb[i] {
                prim_mismatches += 1;
            }
        }
    }
    #[allow(clippy::cast_precision_loss)]
    let mask_mismatch_fraction = if compared == 0 {
        0.0
    } else {
        mask_mismatches as f64 / compared as f64
    };
    Ok(AovMetrics {
        pixels_compared: compared,
        pixels_excluded: n - compared,
        mask_mismatches,
        mask_mismatch_fraction,
        hit_in_both,
        storage,
        t_ulp: Distribution::of(t_ulp),
        t_relative: Distribution::of(t_rel),
        normal_degrees: Distribution::of(angles),
        normal_invalid,
        shape_mismatches: shape.map(|_| shape_mismatches),
        prim_mismatches: prim.map(|_| prim_mismatches),
    })
}

/// Per-pixel `t` error in ULP (of the coarser storage) for heatmaps: the ULP distance where both hit, 0 where both miss,
/// +∞ where the masks disagree. `None` when either image lacks `t` or hit information.
#[must_use]
pub fn t_ulp_map(test: &Image, reference: &Image) -> Option<Vec<f32>> {
    let (ta, tb) = (test.channel("t")?, reference.channel("t")?);
    let (ha, hb) = (hit_mask(test)?, hit_mask(reference)?);
    let storage = test.storage.coarser(reference.storage);
    if ta.len() != tb.len() {
        return None;
    }
    #[allow(clippy::cast_possible_truncation)]
    let map = (0..tb.len())
        .map(|i| match (ha[i], hb[i]) {
            (true, true) => ulp_distance(ta[i], tb[i], storage) as f32,
            (false, false) => 0.0,
            _ => f32::INFINITY,
        })
        .collect();
    Some(map)
}

/// The demo's summary of two AOV renders' agreement, from [`aov_metrics`] over every pixel:
/// pixels whose hit mask or shape id differ, and the largest relative `t` difference
/// `|t_a − t_b| / |t_b|` over pixels hit in both (0 when there are none).
///
/// # Errors
/// As [`aov_metrics`]: a size mismatch, or an image without hit information.
pub fn aov_diff(test: &Image, reference: &Image) -> Result<(usize, f64), MetricError> {
    let m = aov_metrics(test, reference, None)?;
    let mismatches = m.mask_mismatches + m.shape_mismatches.unwrap_or(0);
    let max_relative = m.t_relative.map_or(0.0, |d| d.max);
    Ok((mismatches, max_relative))
}
