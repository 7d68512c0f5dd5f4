//! What a render counts: rays by kind and spurious shadow-ray self-hits, summed over threads.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Counters gathered while rendering (summed over threads).
#[derive(Debug, Default)]
pub struct Counters {
    /// Camera rays.
    pub primary: AtomicU64,
    /// Reflection/refraction/bounce rays.
    pub secondary: AtomicU64,
    /// Shadow rays.
    pub shadow: AtomicU64,
    /// Shadow rays that hit the primitive they start on where exact geometry rules that out
    /// (self-intersection, "acne"; see [`super::shadow::visible`] for which cases count).
    pub shadow_self_hits: AtomicU64,
}

impl Counters {
    fn add(c: &AtomicU64, n: u64) {
        c.fetch_add(n, Ordering::Relaxed);
    }
    /// Counts a camera ray.
    pub fn primary(&self) {
        Self::add(&self.primary, 1);
    }
    /// Counts a secondary ray.
    pub fn secondary(&self) {
        Self::add(&self.secondary, 1);
    }
    /// Counts a shadow ray, and whether it hit its own primitive.
    pub fn shadow(&self, self_hit: bool) {
        Self::add(&self.shadow, 1);
        if self_hit {
            Self::add(&self.shadow_self_hits, 1);
        }
    }
}

/// What a render measured.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderStats {
    /// Camera rays.
    pub primary_rays: u64,
    /// Secondary rays.
    pub secondary_rays: u64,
    /// Shadow rays.
    pub shadow_rays: u64,
    /// Shadow rays hitting their own primitive.
    pub shadow_self_hits: u64,
    /// Wall time of the pixel loop (BVH build excluded).
    pub wall: Duration,
}

impl RenderStats {
    /// All rays traced.
    #[must_use]
    pub fn rays(&self) -> u64 {
        self.primary_rays + self.secondary_rays + self.shadow_rays
    }
    /// Fraction of shadow rays that hit their own primitive (0 when there were none).
    #[must_use]
    pub fn self_hit_fraction(&self) -> f64 {
        if self.shadow_rays == 0 {
            0.0
        } else {
            self.shadow_self_hits as f64 / self.shadow_rays as f64
        }
    }
}
