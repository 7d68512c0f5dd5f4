//! Float images with named channels, and their EXR/PNG I/O.
//!
//! Channels are planar, row-major, row 0 at the top, linear values. Conventional names:
//! colour `R`, `G`, `B`; geometric AOVs `mask` (1 hit, 0 miss), `t`, `P.X`/`P.Y`/`P.Z` (position),
//! `N.X`/`N.Y`/`N.Z` (geometric normal), `shape` (shape index in scene order, −1 for a miss),
//! `prim` (primitive index within the shape, −1 for a miss).
//!
//! I/O: [`write_exr`]/[`read_exr`] (linear f32, any channel names, bit-exact round trip),
//! [`write_png`]/[`read_png`] (8-bit sRGB), [`write_atomic`] (every write goes to a temporary
//! file in the destination's folder and is renamed into place). Tonemapping: [`tonemap`].

mod atomic;
mod exr_io;
mod png_io;
pub mod tonemap;

use std::path::{Path, PathBuf};

pub use atomic::write_atomic;
pub use exr_io::{read_exr, write_exr};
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
    /// The file's extension names no format this crate reads or writes.
    #[error("{}: unsupported image format (expected .exr or .png)", path.display())]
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

/// Reads an `.exr` or `.png` file (chosen by the extension, case-insensitively).
///
/// # Errors
/// [`ImageError::UnsupportedFormat`] for another extension, else as [`read_exr`]/[`read_png`].
pub fn read_image(path: impl AsRef<Path>) -> Result<Image, ImageError> {
    let path = path.as_ref();
    match extension(path).as_deref() {
        Some("exr") => read_exr(path),
        Some("png") => read_png(path),
        _ => Err(ImageError::UnsupportedFormat {
            path: path.to_path_buf(),
        }),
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
}

/// One named channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Name (`R`, `t`, `N.X`, …).
    pub name: String,
    /// `width · height` values.
    pub data: Vec<f32>,
}

impl Image {
    /// An image with no channels.
    #[must_use]
    pub fn new(width: usize, height: usize) -> Self {
        Image {
            width,
            height,
            channels: Vec::new(),
        }
    }

    /// Adds (or replaces) a channel.
    ///
    /// # Panics
    /// When `data.len() != width · height`.
    pub fn set_channel(&mut self, name: &str, data: Vec<f32>) {
        assert_eq!(
            data.len(),
            self.width * self.height,
            "channel {name}: {} values for a {}×{} image",
            data.len(),
            self.width,
            self.height
        );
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
    pub fn channel(&self, name: &str) -> Option<&[f32]> {
        self.channels
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.data.as_slice())
    }

    /// The `R`, `G`, `B` channels, if all three are present.
    #[must_use]
    pub fn rgb(&self) -> Option<[&[f32]; 3]> {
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
    pub fn grey(&self) -> Option<&[f32]> {
        let only = match self.channels.as_slice() {
            [only] => Some(only.data.as_slice()),
            _ => None,
        };
        self.channel("Y").or(only)
    }

    /// The three display planes: `R G B`, or the [`grey`](Self::grey) plane three times.
    #[must_use]
    pub fn display_planes(&self) -> Option<[&[f32]; 3]> {
        self.rgb().or_else(|| self.grey().map(|g| [g, g, g]))
    }

    /// The channel called `name`, or an error naming `path` and the channels present.
    ///
    /// # Errors
    /// [`ImageError::MissingChannel`] when there is no such channel.
    pub fn require_channel(&self, path: &Path, name: &str) -> Result<&[f32], ImageError> {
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
}
