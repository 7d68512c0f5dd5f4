//! Float images with named channels, and their EXR/PNG/NPZ I/O.
//!
//! Channels are planar, row-major, row 0 at the top, linear `f64` values (a render keeps its
//! precision here; each format stores what it can, see [`Storage`]). Conventional names:
//! colour `R`, `G`, `B`; geometric AOVs `mask` (1 hit, 0 miss), `t`, `P.X`/`P.Y`/`P.Z` (position),
//! `N.X`/`N.Y`/`N.Z` (geometric normal), `shape` (shape index in scene order, −1 for a miss),
//! `prim` (primitive index within the shape, −1 for a miss).
//!
//! I/O: [`write_exr`]/[`read_exr`] (linear f32, any channel names, bit-exact round trip of f32
//! values), [`write_npz`]/[`read_npz`] (NumPy `.npz`, one float64 array per channel: lossless),
//! [`write_png`]/[`read_png`] (8-bit sRGB), [`write_image`]/[`read_image`] (by extension),
//! [`write_atomic`] (every write goes to a temporary file in the destination's folder and is
//! renamed into place). Tonemapping: [`tonemap`].

mod atomic;
mod exr_io;
mod npz_io;
mod png_io;
pub mod tonemap;

use std::path::{Path, PathBuf};

pub use atomic::write_atomic;
pub use exr_io::{read_exr, write_exr};
pub use npz_io::{read_npz, validate_values, write_npz};
pub use png_io::{read_png, write_png, write_png_bytes};
pub use tonemap::{exposure_scale, srgb_decode, srgb_encode};

/// What went wrong reading or writing an image file; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImageError {
    /// The file could not be opened, created, written or renamed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The OpenEXR reader or writer failed (not an EXR, truncated, deep data, …).
    #[error("{}: OpenEXR: {message}", path.display())]
    Exr {
        /// The file.
        path: PathBuf,
        /// The decoder's or encoder's message.
        message: String,
    },
    /// The PNG reader or writer failed.
    #[error("{}: PNG: {message}", path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// The decoder's or encoder's message.
        message: String,
    },
    /// A channel that is needed is not in the image.
    #[error("{}: no channel `{channel}` (the image has: {})", path.display(), list_or_none(available))]
    MissingChannel {
        /// The file.
        path: PathBuf,
        /// The missing channel.
        channel: String,
        /// The channels the image does have.
        available: Vec<String>,
    },
    /// The image does not have the size it must have (e.g. the size of the image it goes with).
    #[error("{}: {}×{} pixels, expected {}×{}", path.display(), found.0, found.1, expected.0, expected.1)]
    SizeMismatch {
        /// The file.
        path: PathBuf,
        /// The size required, `(width, height)`.
        expected: (usize, usize),
        /// The size found, `(width, height)`.
        found: (usize, usize),
    },
    /// The image's content is unusable (empty, inconsistent channel lengths, bad names, …).
    #[error("{}: {reason}", path.display())]
    InvalidImage {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The NumPy `.npz` reader or writer failed (not a zip archive, a bad `.npy` header, …).
    #[error("{}: NPZ: {message}", path.display())]
    Npz {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// One array of an `.npz` file, or one channel about to be written as one, is unusable:
    /// wrong dtype or shape, or a value outside its channel's domain (see [`validate_values`]).
    #[error("{}: array `{array}`: {reason}", path.display())]
    InvalidArray {
        /// The file.
        path: PathBuf,
        /// The array (= channel) name.
        array: String,
        /// What is wrong.
        reason: String,
    },
    /// The image has a channel that is not expected (e.g. a baseline the render no longer
    /// produces that channel for).
    #[error("{}: unexpected channel `{channel}` (expected exactly: {})", path.display(), list_or_none(expected))]
    ExtraChannel {
        /// The file.
        path: PathBuf,
        /// The extra channel.
        channel: String,
        /// The channels expected.
        expected: Vec<String>,
    },
    /// The file's extension names no format this crate reads or writes.
    #[error("{}: unsupported image format (expected .exr, .npz or .png)", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
    },
}

/// `a, b, c`, or `(none)` for an empty list.
fn list_or_none(names: &[String]) -> String {
    if names.is_empty() {
        "(none)".into()
    } else {
        names.join(", ")
    }
}

/// Reads an `.exr`, `.npz` or `.png` file (chosen by the extension, case-insensitively).
///
/// # Errors
/// [`ImageError::UnsupportedFormat`] for another extension, else as
/// [`read_exr`]/[`read_npz`]/[`read_png`].
pub fn read_image(path: impl AsRef<Path>) -> Result<Image, ImageError> {
    let path = path.as_ref();
    match extension(path).as_deref() {
        Some("exr") => read_exr(path),
        Some("npz") => read_npz(path),
        Some("png") => read_png(path),
        _ => Err(ImageError::UnsupportedFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// Writes every channel of `image` as `.exr` (f32) or `.npz` (f64), chosen by the extension
/// (case-insensitively). PNG is not offered here: it holds a tonemapped view, not the channels
/// (see [`write_png`]).
///
/// # Errors
/// [`ImageError::UnsupportedFormat`] for another extension, else as [`write_exr`]/[`write_npz`].
pub fn write_image(path: impl AsRef<Path>, image: &Image) -> Result<(), ImageError> {
    let path = path.as_ref();
    match extension(path).as_deref() {
        Some("exr") => write_exr(path, image),
        Some("npz") => write_npz(path, image),
        _ => Err(ImageError::UnsupportedFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// The storage precision of the format `path` names by its extension: `.npz` holds f64,
/// `.exr` and `.png` at most f32; `None` for another extension.
#[must_use]
pub fn format_storage(path: &Path) -> Option<Storage> {
    match extension(path).as_deref() {
        Some("npz") => Some(Storage::F64),
        Some("exr" | "png") => Some(Storage::F32),
        _ => None,
    }
}

/// The floating-point type in which every sample of an image is exact: what its source could
/// hold. A render is [`Storage::F64`] (its values, MPFR ones correctly rounded); an image read
/// from EXR or PNG is [`Storage::F32`]; one read from NPZ is [`Storage::F64`]. Comparisons run
/// at the coarser storage of their two inputs ([`Image::rounded_to`]), so an f64 render is
/// compared with an f32 reference as its f32 rounding, and with an f64 one in full.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
pub enum Storage {
    /// IEEE single: every value is an `f32` (held exactly in the `f64` planes).
    F32,
    /// IEEE double.
    F64,
}

impl Storage {
    /// `f32` or `f64`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Storage::F32 => "f32",
            Storage::F64 => "f64",
        }
    }

    /// `v` rounded (to nearest, ties to even) to this storage and widened back exactly.
    #[must_use]
    pub fn round(self, v: f64) -> f64 {
        match self {
            // Step: `as f32` rounds to nearest-even (overflow to ±∞, NaN stays NaN); the
            // widening back to f64 is exact.
            #[allow(clippy::cast_possible_truncation)]
            Storage::F32 => f64::from(v as f32),
            Storage::F64 => v,
        }
    }

    /// The coarser of two storages (the precision a comparison of the two can use).
    #[must_use]
    pub fn coarser(self, other: Storage) -> Storage {
        self.min(other)
    }
}

/// The lower-case extension of `path`.
fn extension(path: &Path) -> Option<String> {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
}

/// A float image with named channels.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The channels, each `width · height` values, row-major, row 0 at the top.
    pub channels: Vec<Channel>,
    /// The type every value is exact in ([`Storage::F64`] for a new image).
    pub storage: Storage,
}

/// One named channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Name (`R`, `t`, `N.X`, …).
    pub name: String,
    /// `width · height` values.
    pub data: Vec<f64>,
}

impl Image {
    /// An image with no channels, of [`Storage::F64`].
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Self::with_storage(width, height, Storage::F64)
    }

    /// An image with no channels whose values will be rounded to `storage`.
    #[must_use]
    pub fn with_storage(width: usize, height: usize, storage: Storage) -> Self {
        Image {
            width,
            height,
            channels: Vec::new(),
            storage,
        }
    }

    /// A copy with every value rounded to `storage` (to nearest, ties to even), when that is
    /// coarser than the image's own; otherwise an unchanged copy (widening adds nothing).
    #[must_use]
    pub fn rounded_to(&self, storage: Storage) -> Image {
        let storage = self.storage.coarser(storage);
        let mut out = self.clone();
        if storage != self.storage {
            for c in &mut out.channels {
                for v in &mut c.data {
                    *v = storage.round(*v);
                }
            }
            out.storage = storage;
        }
        out
    }

    /// Adds (or replaces) a channel; its values are rounded to the image's [`Storage`] (a
    /// no-op for f64).
    ///
    /// # Panics
    /// When `data.len() != width · height`.
    pub fn set_channel(&mut self, name: &str, mut data: Vec<f64>) {
        assert_eq!(
            data.len(),
            self.width * self.height,
            "channel {name}: {} values for a {}×{} image",
            data.len(),
            self.width,
            self.height
        );
        if self.storage != Storage::F64 {
            for v in &mut data {
                *v = self.storage.round(*v);
            }
        }
        if let Some(c) = self.channels.iter_mut().find(|c| c.name == name) {
            c.data = data;
        } else {
            self.channels.push(Channel {
                name: name.to_string(),
                data,
            });
        }
    }

    /// The channel called `name`.
    #[must_use]
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.channels
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.data.as_slice())
    }

    /// The `R`, `G`, `B` channels, if all three are present.
    #[must_use]
    pub fn rgb(&self) -> Option<[&[f64]; 3]> {
        Some([self.channel("R")?, self.channel("G")?, self.channel("B")?])
    }
}

impl Image {
    /// Number of pixels, `width · height`.
    #[must_use]
    pub fn pixel_count(&self) -> usize {
        self.width * self.height
    }

    /// The channel names, in order.
    #[must_use]
    pub fn channel_names(&self) -> Vec<String> {
        self.channels.iter().map(|c| c.name.clone()).collect()
    }

    /// The grey plane of an image without `R G B`: its `Y` channel, or its only channel.
    #[must_use]
    pub fn grey(&self) -> Option<&[f64]> {
        let only = match self.channels.as_slice() {
            [only] => Some(only.data.as_slice()),
            _ => None,
        };
        self.channel("Y").or(only)
    }

    /// The three display planes: `R G B`, or the [`grey`](Self::grey) plane three times.
    #[must_use]
    pub fn display_planes(&self) -> Option<[&[f64]; 3]> {
        self.rgb().or_else(|| self.grey().map(|g| [g, g, g]))
    }

    /// The channel called `name`, or an error naming `path` and the channels present.
    ///
    /// # Errors
    /// [`ImageError::MissingChannel`] when there is no such channel.
    pub fn require_channel(&self, path: &Path, name: &str) -> Result<&[f64], ImageError> {
        self.channel(name)
            .ok_or_else(|| ImageError::MissingChannel {
                path: path.to_path_buf(),
                channel: name.to_string(),
                available: self.channel_names(),
            })
    }

    /// Checks that the image is writable: non-empty, every channel `width · height` long, names
    /// non-empty and unique. `path` is the file the error will name.
    ///
    /// # Errors
    /// [`ImageError::InvalidImage`] saying what is wrong.
    pub fn validate(&self, path: &Path) -> Result<(), ImageError> {
        let invalid = |reason: String| ImageError::InvalidImage {
            path: path.to_path_buf(),
            reason,
        };
        if self.width == 0 || self.height == 0 {
            return Err(invalid(format!(
                "empty image ({}×{})",
                self.width, self.height
            )));
        }
        if self.channels.is_empty() {
            return Err(invalid("the image has no channels".into()));
        }
        for (i, c) in self.channels.iter().enumerate() {
            if c.name.is_empty() {
                return Err(invalid(format!("channel {i} has an empty name")));
            }
            if c.data.len() != self.pixel_count() {
                return Err(invalid(format!(
                    "channel `{}` has {} values for a {}×{} image",
                    c.name,
                    c.data.len(),
                    self.width,
                    self.height
                )));
            }
            if self.channels[..i].iter().any(|d| d.name == c.name) {
                return Err(invalid(format!("channel `{}` appears twice", c.name)));
            }
        }
        Ok(())
    }

    /// Checks that the image has exactly the channels `expected` (in any order): a baseline
    /// must hold what the render produces, no channel missing and none left over.
    ///
    /// # Errors
    /// [`ImageError::MissingChannel`] for the first expected channel absent,
    /// [`ImageError::ExtraChannel`] for the first channel not expected.
    pub fn expect_channels(&self, path: &Path, expected: &[String]) -> Result<(), ImageError> {
        if let Some(missing) = expected.iter().find(|n| self.channel(n).is_none()) {
            return Err(ImageError::MissingChannel {
                path: path.to_path_buf(),
                channel: missing.clone(),
                available: self.channel_names(),
            });
        }
        if let Some(extra) = self.channels.iter().find(|c| !expected.contains(&c.name)) {
            return Err(ImageError::ExtraChannel {
                path: path.to_path_buf(),
                channel: extra.name.clone(),
                expected: expected.to_vec(),
            });
        }
        Ok(())
    }
}
