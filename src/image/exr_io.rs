//! OpenEXR reading and writing through the `exr` crate.

use std::path::Path;

use exr::prelude::traits::*;
use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Image as ExrImage, Layer,
    LayerAttributes, SmallVec, Text,
};

use super::atomic::write_atomic;
use super::{Image, ImageError, Storage};

/// Name of the custom header attribute in which [`write_exr`] records the channel order (EXR
/// itself stores channels sorted by name).
const ORDER_ATTRIBUTE: &str = "raycheck.channelOrder";

/// Writes `image` as a single-part scan-line OpenEXR file, every channel as linear 32-bit float
/// under its own name, ZIP-compressed (lossless for f32 values: the read-back is bit-exact).
/// Each `f64` value is rounded to the nearest `f32` (ties to even) on the way out; use
/// [`super::write_npz`] to keep full precision.
///
/// The write is atomic: a temporary file in the same folder is renamed onto `path` only once it
/// is complete, so an interrupted or failed write never leaves a broken file.
///
/// # Errors
/// [`ImageError::InvalidImage`] for an empty image, a channel whose length is not
/// `width · height`, an empty, duplicated or non-Latin-1 channel name;
/// [`ImageError::Io`]/[`ImageError::Exr`] when the file cannot be written.
pub fn write_exr(path: impl AsRef<Path>, image: &Image) -> Result<(), ImageError> {
    let path = path.as_ref();
    image.validate(path)?;
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for c in &image.channels {
        let name = Text::new_or_none(&c.name).ok_or_else(|| ImageError::InvalidImage {
            path: path.to_path_buf(),
            reason: format!("channel name `{}` is not Latin-1 text", c.name),
        })?;
        // Step: round each value to nearest f32 (ties to even; ±∞ beyond the f32 range).
        #[allow(clippy::cast_possible_truncation)]
        let samples: Vec<f32> = c.data.iter().map(|&v| v as f32).collect();
        list.push(AnyChannel::new(name, FlatSamples::F32(samples)));
    }
    let mut attributes = LayerAttributes::default();
    let order: Vec<Text> = image
        .channels
        .iter()
        .filter_map(|c| Text::new_or_none(&c.name))
        .collect();
    attributes.other.insert(
        Text::from(ORDER_ATTRIBUTE),
        AttributeValue::TextVector(order),
    );
    let layer = Layer::new(
        (image.width, image.height),
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(list),
    );
    let exr_image = ExrImage::from_layer(layer);
    write_atomic(path, |w| {
        exr_image
            .write()
            .to_buffered(w)
            .map_err(|e| ImageError::Exr {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
    })
}

/// Reads every channel of an OpenEXR file (any names; half, float and uint samples, all
/// converted exactly to `f64`; the image's storage is [`Storage::F32`]), as written by Mitsuba 3's `mi.Bitmap.write` (RGB, RGBA, multi-channel
/// AOV films) or by [`write_exr`].
///
/// Channel order: the order recorded by [`write_exr`] when present; otherwise `R`, `G`, `B`, `A`
/// first (when present), then the rest in file order (EXR sorts by name). A multi-part file is
/// read whole when all its parts have the same size; channels of a named part are prefixed
/// `part.`. The data window's offset is ignored: row 0 is the data window's top row. Only the
/// largest resolution level of a mip-mapped file is read.
///
/// # Errors
/// [`ImageError::Exr`] when the file is missing, unreadable, deep, or not OpenEXR;
/// [`ImageError::InvalidImage`] when its parts differ in size or repeat a channel name.
pub fn read_exr(path: impl AsRef<Path>) -> Result<Image, ImageError> {
    let path = path.as_ref();
    if let Err(source) = std::fs::metadata(path) {
        return Err(ImageError::Io {
            path: path.to_path_buf(),
            source,
        });
    }
    let exr_image = exr::prelude::read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_file(path)
        .map_err(|e| ImageError::Exr {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    let layers = &exr_image.layer_data;
    let first = layers.first().ok_or_else(|| ImageError::InvalidImage {
        path: path.to_path_buf(),
        reason: "the file has no image part".into(),
    })?;
    let (width, height) = (first.size.0, first.size.1);
    let mut image = Image::with_storage(width, height, Storage::F32);
    let prefix_parts = layers.len() > 1;
    let mut recorded_order: Option<Vec<String>> = None;
    for layer in layers {
        if (layer.size.0, layer.size.1) != (width, height) {
            return Err(ImageError::InvalidImage {
                path: path.to_path_buf(),
                reason: format!(
                    "parts differ in size ({}×{} and {}×{}); only equal-size parts are supported",
                    width, height, layer.size.0, layer.size.1
                ),
            });
        }
        let prefix = match (&layer.attributes.layer_name, prefix_parts) {
            (Some(name), true) => format!("{name}."),
            _ => String::new(),
        };
        if !prefix_parts {
            if let Some(AttributeValue::TextVector(order)) =
                layer.attributes.other.get(&Text::from(ORDER_ATTRIBUTE))
            {
                recorded_order = Some(order.iter().map(ToString::to_string).collect());
            }
        }
        for channel in &layer.channel_data.list {
            let name = format!("{prefix}{}", channel.name);
            let data: Vec<f64> = match &channel.sample_data {
                FlatSamples::F16(v) => v.iter().map(|x| f64::from(x.to_f32())).collect(),
                FlatSamples::F32(v) => v.iter().map(|&x| f64::from(x)).collect(),
                // Ids below 2^24 (object and primitive indices in practice) are exact in the
                // image's f32 storage; larger ones are rounded to f32 by `set_channel`.
                FlatSamples::U32(v) => v.iter().map(|&x| f64::from(x)).collect(),
            };
            if data.len() != width * height {
                return Err(ImageError::InvalidImage {
                    path: path.to_path_buf(),
                    reason: format!(
                        "channel `{name}` has {} samples for a {width}×{height} image \
                         (subsampled channels are not supported)",
                        data.len()
                    ),
                });
            }
            if image.channel(&name).is_some() {
                return Err(ImageError::InvalidImage {
                    path: path.to_path_buf(),
                    reason: format!("channel `{name}` appears twice"),
                });
            }
            image.set_channel(&name, data);
        }
    }
    reorder_channels(&mut image, recorded_order.as_deref());
    Ok(image)
}

/// Puts channels in the recorded order when it names exactly the channels present; otherwise
/// `R`, `G`, `B`, `A` first, the rest in their current order.
fn reorder_channels(image: &mut Image, recorded: Option<&[String]>) {
    if let Some(order) = recorded {
        let mut names: Vec<&str> = order.iter().map(String::as_str).collect();
        names.sort_unstable();
        let mut present: Vec<&str> = image.channels.iter().map(|c| c.name.as_str()).collect();
        present.sort_unstable();
        if names == present {
            let rank = |n: &str| order.iter().position(|o| o == n).unwrap_or(usize::MAX);
            image.channels.sort_by_key(|c| rank(&c.name));
            return;
        }
    }
    let rank = |n: &str| match n {
        "R" => 0,
        "G" => 1,
        "B" => 2,
        "A" => 3,
        _ => 4,
    };
    // A stable sort keeps the file order among the other channels.
    image.channels.sort_by_key(|c| rank(&c.name));
}
