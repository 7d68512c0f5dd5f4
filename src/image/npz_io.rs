//! NumPy `.npz` reading and writing through the `ndarray-npy` crate: the lossless output.
//!
//! The layout (what `numpy.load` sees): one array per channel, named exactly as the channel
//! (`mask`, `t`, `P.X`, …, `R`, `G`, `B`, …), dtype float64 (`<f8`), C order, shape
//! `(height, width)`, row 0 the top row of the image — `d["t"][y, x]` is pixel `(x, y)`. The
//! archive is deflate-compressed (as `numpy.savez_compressed`), its arrays in channel order.
//!
//! Both directions check the values of the channels whose meaning is fixed
//! ([`validate_values`]), so a file raycheck writes is always one it reads back.

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use ndarray::{ArrayD, ArrayView2};
use ndarray_npy::{NpzReader, NpzWriter, ReadNpyError, ReadNpzError};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime};

use super::atomic::write_atomic;
use super::{Image, ImageError, Storage};

/// What the values of a channel with a fixed meaning must be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Domain {
    /// Exactly 0 (miss) or 1 (hit): `mask`.
    Indicator,
    /// An integer ≥ −1 (−1 = none): `shape`, `prim`.
    Index,
    /// Finite and ≥ 0: `t` (a miss is 0), variances `*.var`.
    NonNegative,
    /// Finite: `P.X`…, `N.X`….
    Finite,
    /// Not NaN (±∞ is a value a radiance sum can reach): `R`, `G`, `B`, `A`, `Y`.
    NotNan,
}

/// The domain of a conventional channel name (see [`crate::image`]); `None` for any other
/// name, whose values are not checked.
fn domain(name: &str) -> Option<Domain> {
    Some(match name {
        "mask" => Domain::Indicator,
        "shape" | "prim" => Domain::Index,
        "t" => Domain::NonNegative,
        "P.X" | "P.Y" | "P.Z" | "N.X" | "N.Y" | "N.Z" => Domain::Finite,
        "R" | "G" | "B" | "A" | "Y" => Domain::NotNan,
        _ if name.ends_with(".var") => Domain::NonNegative,
        _ => return None,
    })
}

/// Why `v` is outside `d`, or `None` when it is inside.
fn violation(d: Domain, v: f64) -> Option<&'static str> {
    let ok = match d {
        Domain::Indicator => v == 0.0 || v == 1.0,
        Domain::Index => v.is_finite() && v >= -1.0 && v.fract() == 0.0,
        Domain::NonNegative => v.is_finite() && v >= 0.0,
        Domain::Finite => v.is_finite(),
        Domain::NotNan => !v.is_nan(),
    };
    (!ok).then_some(match d {
        Domain::Indicator => "a mask value must be 0 or 1",
        Domain::Index => "an index must be an integer ≥ −1",
        Domain::NonNegative => "the value must be finite and ≥ 0",
        Domain::Finite => "the value must be finite",
        Domain::NotNan => "NaN is not allowed here",
    })
}

/// The channel groups that are only meaningful whole: a file with one member must have all.
const GROUPS: [[&str; 3]; 4] = [
    ["P.X", "P.Y", "P.Z"],
    ["N.X", "N.Y", "N.Z"],
    ["R", "G", "B"],
    ["R.var", "G.var", "B.var"],
];

/// Checks the values of every channel whose name has a fixed meaning — `mask` ∈ {0, 1};
/// `shape`, `prim` integers ≥ −1; `t` and `*.var` finite and ≥ 0; `P.*`, `N.*` finite;
/// `R G B A Y` not NaN — and that the groups `P.*`, `N.*`, `R G B`, `R.var G.var B.var` are
/// complete. Other channels may hold any value. `path` is the file the error names.
///
/// # Errors
/// [`ImageError::InvalidArray`] naming the channel, the first offending pixel `(x, y)` and
/// its value; [`ImageError::MissingChannel`] for an incomplete group.
pub fn validate_values(image: &Image, path: &Path) -> Result<(), ImageError> {
    for c in &image.channels {
        let Some(d) = domain(&c.name) else { continue };
        if let Some((i, v, why)) = c
            .data
            .iter()
            .enumerate()
            .find_map(|(i, &v)| violation(d, v).map(|why| (i, v, why)))
        {
            return Err(ImageError::InvalidArray {
                path: path.to_path_buf(),
                array: c.name.clone(),
                reason: format!(
                    "value {v} at pixel ({}, {}): {why}",
                    i % image.width,
                    i / image.width
                ),
            });
        }
    }
    for group in GROUPS {
        if group.iter().any(|n| image.channel(n).is_some()) {
            if let Some(missing) = group.iter().find(|n| image.channel(n).is_none()) {
                return Err(ImageError::MissingChannel {
                    path: path.to_path_buf(),
                    channel: (*missing).to_string(),
                    available: image.channel_names(),
                });
            }
        }
    }
    Ok(())
}

/// Writes `image` as a NumPy `.npz` archive: every channel a float64 array of shape
/// `(height, width)` under the channel's name (see the module docs), values bit for bit.
///
/// The bytes depend only on the image (every entry carries the zip epoch 1980-01-01 as its
/// time), so rewriting an unchanged image gives an identical file. The write is atomic: a
/// temporary file in the same folder is renamed onto `path` only once complete.
///
/// # Errors
/// [`ImageError::InvalidImage`] for an empty or inconsistent image (as [`Image::validate`]);
/// the errors of [`validate_values`]; [`ImageError::Io`]/[`ImageError::Npz`] when writing
/// fails.
pub fn write_npz(path: impl AsRef<Path>, image: &Image) -> Result<(), ImageError> {
    let path = path.as_ref();
    image.validate(path)?;
    validate_values(image, path)?;
    let npz_err = |e: &dyn std::fmt::Display| ImageError::Npz {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    write_atomic(path, |w| {
        let mut npz = NpzWriter::new(w);
        for c in &image.channels {
            let view = ArrayView2::from_shape((image.height, image.width), &c.data)
                .map_err(|e| npz_err(&e))?;
            // Zip64 only where an entry needs it (≥ 4 GiB), so small files stay plain zip.
            let bytes = 8 * c.data.len() as u64;
            let options = SimpleFileOptions::default()
                .compression_method(CompressionMethod::Deflated)
                .last_modified_time(DateTime::default())
                .large_file(bytes >= u64::from(u32::MAX));
            npz.add_array_with_options(c.name.clone(), &view, options)
                .map_err(|e| npz_err(&e))?;
        }
        npz.finish().map_err(|e| npz_err(&e))?;
        Ok(())
    })
}

/// Reads a NumPy `.npz` archive as an image of [`Storage::F64`]: every array must be float64
/// (either byte order), two-dimensional and of one common shape `(height, width)`, C or
/// Fortran order (read in logical order either way); names must be non-empty and unique. The
/// channels keep the archive's order, and their values are checked as by
/// [`validate_values`].
///
/// # Errors
/// [`ImageError::Io`] when the file cannot be opened; [`ImageError::Npz`] when it is not a
/// zip archive, holds no array, or an entry's `.npy` data is unreadable;
/// [`ImageError::InvalidArray`] naming the array for a wrong dtype, a wrong number of
/// dimensions, a shape that differs from the first array's, an empty or repeated name, or a
/// value outside its channel's domain; [`ImageError::MissingChannel`] for an incomplete group.
pub fn read_npz(path: impl AsRef<Path>) -> Result<Image, ImageError> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let npz_err = |message: String| ImageError::Npz {
        path: path.to_path_buf(),
        message,
    };
    let mut npz =
        NpzReader::new(BufReader::new(file)).map_err(|e| npz_err(format!("not an .npz: {e}")))?;
    let names = npz.names().map_err(|e| npz_err(e.to_string()))?;
    if names.is_empty() {
        return Err(npz_err("the archive holds no array".into()));
    }
    let bad = |array: &str, reason: String| ImageError::InvalidArray {
        path: path.to_path_buf(),
        array: array.to_string(),
        reason,
    };
    let mut image: Option<Image> = None;
    for (index, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(bad(name, "empty array name".into()));
        }
        if names[..index].contains(name) {
            return Err(bad(name, "the name appears twice".into()));
        }
        let array: ArrayD<f64> = npz.by_index(index).map_err(|e| match e {
            ReadNpzError::Npy(ReadNpyError::WrongDescriptor(d)) => {
                bad(name, format!("dtype {d}, expected float64 ('<f8')"))
            }
            other => bad(name, other.to_string()),
        })?;
        let shape = array.shape().to_vec();
        let [height, width] = shape[..] else {
            return Err(bad(
                name,
                format!("shape {shape:?}, expected 2-D (height, width)"),
            ));
        };
        let img = image.get_or_insert_with(|| Image::with_storage(width, height, Storage::F64));
        if (img.height, img.width) != (height, width) {
            return Err(bad(
                name,
                format!(
                    "shape [{height}, {width}], but the first array `{}` has [{}, {}]",
                    names[0], img.height, img.width
                ),
            ));
        }
        if width == 0 || height == 0 {
            return Err(bad(name, format!("empty shape [{height}, {width}]")));
        }
        // `iter` walks the logical (row-major) order whatever the memory order.
        img.set_channel(name, array.iter().copied().collect());
    }
    let image = image.expect("at least one array");
    validate_values(&image, path)?;
    Ok(image)
}
