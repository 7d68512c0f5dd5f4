//! PNG reading and writing through the `image` crate (8-bit sRGB).

use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder, ImageFormat, ImageReader};

use super::atomic::write_atomic;
use super::tonemap::{display_value, exposure_scale, srgb_decode, to_srgb8};
use super::{Image, ImageError, Storage};

/// Writes the display view of `image` as an 8-bit PNG: each linear value is scaled by
/// `2^exposure_stops`, clamped to `[0, 1]`, sRGB-encoded and rounded
/// (see [`super::tonemap`]).
///
/// Colour comes from the `R`, `G`, `B` channels; an image without them but with exactly one
/// channel (or a `Y` channel) is written as grey. Other channels (alpha, AOVs) are not written.
/// The write is atomic (temporary file + rename).
///
/// # Errors
/// [`ImageError::MissingChannel`] when there is neither `R G B` nor a single grey channel;
/// [`ImageError::InvalidImage`] for an empty or inconsistent image; [`ImageError::Io`] or
/// [`ImageError::Png`] when writing fails.
pub fn write_png(
    path: impl AsRef<Path>,
    image: &Image,
    exposure_stops: f32,
) -> Result<(), ImageError> {
    let path = path.as_ref();
    image.validate(path)?;
    let scale = exposure_scale(exposure_stops);
    if let Some(rgb) = image.rgb() {
        let mut bytes = Vec::with_capacity(3 * image.pixel_count());
        for i in 0..image.pixel_count() {
            for plane in rgb {
                bytes.push(to_srgb8(display_value(plane[i]), scale));
            }
        }
        write_png_bytes(
            path,
            image.width,
            image.height,
            &bytes,
            ExtendedColorType::Rgb8,
        )
    } else if let Some(grey) = image.grey() {
        let bytes: Vec<u8> = grey
            .iter()
            .map(|&v| to_srgb8(display_value(v), scale))
            .collect();
        write_png_bytes(
            path,
            image.width,
            image.height,
            &bytes,
            ExtendedColorType::L8,
        )
    } else {
        Err(ImageError::MissingChannel {
            path: path.to_path_buf(),
            channel: "R".into(),
            available: image.channel_names(),
        })
    }
}

/// Writes already-encoded 8-bit samples (`Rgb8`: `RGBRGB…`, or `L8`) as a PNG, atomically.
///
/// # Errors
/// [`ImageError::InvalidImage`] when `bytes` has the wrong length or the size is zero;
/// [`ImageError::Io`]/[`ImageError::Png`] when writing fails.
pub fn write_png_bytes(
    path: &Path,
    width: usize,
    height: usize,
    bytes: &[u8],
    color: ExtendedColorType,
) -> Result<(), ImageError> {
    let channels = match color {
        ExtendedColorType::L8 => 1,
        ExtendedColorType::Rgb8 => 3,
        ExtendedColorType::Rgba8 => 4,
        other => {
            return Err(ImageError::InvalidImage {
                path: path.to_path_buf(),
                reason: format!("unsupported PNG colour type {other:?}"),
            })
        }
    };
    let invalid = |reason: String| ImageError::InvalidImage {
        path: path.to_path_buf(),
        reason,
    };
    if width == 0 || height == 0 {
        return Err(invalid(format!("empty image ({width}×{height})")));
    }
    if bytes.len() != channels * width * height {
        return Err(invalid(format!(
            "{} bytes for a {width}×{height} image with {channels} channels",
            bytes.len()
        )));
    }
    let w = u32::try_from(width).map_err(|_| invalid(format!("width {width} too large")))?;
    let h = u32::try_from(height).map_err(|_| invalid(format!("height {height} too large")))?;
    write_atomic(path, |out| {
        PngEncoder::new(out)
            .write_image(bytes, w, h, color)
            .map_err(|e| ImageError::Png {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
    })
}

/// Reads a PNG (8 or 16 bit; grey, grey+alpha, RGB or RGBA) as a linear image: colour samples
/// are sRGB-decoded (the inverse of [`write_png`] at exposure 0, exact for 8-bit codes), alpha
/// is kept linear.
///
/// Channels: `R G B` (plus `A`) for colour, `Y` (plus `A`) for grey.
///
/// # Errors
/// [`ImageError::Io`] when the file cannot be opened; [`ImageError::Png`] when it is not a
/// readable PNG.
pub fn read_png(path: impl AsRef<Path>) -> Result<Image, ImageError> {
    let path = path.as_ref();
    let file = File::open(path).map_err(|source| ImageError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let png_err = |e: image::ImageError| ImageError::Png {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let decoded = ImageReader::with_format(BufReader::new(file), ImageFormat::Png)
        .decode()
        .map_err(png_err)?;
    let (width, height) = (decoded.width() as usize, decoded.height() as usize);
    let has_alpha = decoded.color().has_alpha();
    let is_grey = !decoded.color().has_color();
    // Work in 16 bit per sample: exact for both 8- and 16-bit files.
    let (names, samples, n): (&[&str], Vec<u16>, usize) = match (is_grey, has_alpha) {
        (true, false) => (&["Y"], decoded.to_luma16().into_raw(), 1),
        (true, true) => (&["Y", "A"], decoded.to_luma_alpha16().into_raw(), 2),
        (false, false) => (&["R", "G", "B"], decoded.to_rgb16().into_raw(), 3),
        (false, true) => (&["R", "G", "B", "A"], decoded.to_rgba16().into_raw(), 4),
    };
    // The decoded values are computed in f32 (as they always were): f32 storage.
    let mut image = Image::with_storage(width, height, Storage::F32);
    for (c, name) in names.iter().enumerate() {
        let plane: Vec<f64> = samples
            .iter()
            .skip(c)
            .step_by(n)
            .map(|&s| {
                let e = f32::from(s) / 65535.0;
                f64::from(if *name == "A" { e } else { srgb_decode(e) })
            })
            .collect();
        image.set_channel(name, plane);
    }
    Ok(image)
}
