//! Float images with named channels, and their EXR/PNG I/O.
//!
//! Channels are planar, row-major, row 0 at the top, linear values. Conventional names:
//! colour `R`, `G`, `B`; geometric AOVs `mask` (1 hit, 0 miss), `t`, `P.X`/`P.Y`/`P.Z` (position),
//! `N.X`/`N.Y`/`N.Z` (geometric normal), `shape` (shape index in scene order, −1 for a miss),
//! `prim` (primitive index within the shape, −1 for a miss).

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
