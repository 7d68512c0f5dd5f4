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
    /// Secondary (reflection, refraction, bounce) rays whose first hit is the primitive they
    /// start on where exact geometry rules that out (the rule of [`super::shadow::visible`]).
    pub secondary_self_hits: AtomicU64,
}

impl Counters {
    fn add(c: &AtomicU64, n: u64) {
        c.fetch_add(n, Ordering::Relaxed);
    }
    /// Adds every count of `other` (a tile's own counters) to these.
    pub fn absorb(&self, other: &Counters) {
        for (mine, theirs) in [
            (&self.primary, &other.primary),
            (&self.secondary, &other.secondary),
            (&self.shadow, &other.shadow),
            (&self.shadow_self_hits, &other.shadow_self_hits),
            (&self.secondary_self_hits, &other.secondary_self_hits),
        ] {
            Self::add(mine, theirs.load(Ordering::Relaxed));
        }
    }
    /// Counts a camera ray.
    pub fn primary(&self) {
        Self::add(&self.primary, 1);
    }
    /// Counts a secondary ray.
    pub fn secondary(&self) {
        Self::add(&self.secondary, 1);
    }
    /// Records a secondary ray's first hit: a self-hit when it is `origin`, the primitive the
    /// ray must miss ([`super::shadow::secondary_origin`]; `None` when it may hit itself).
    pub fn secondary_first_hit(&self, origin: Option<u32>, first: Option<u32>) {
        if origin.is_some() && origin == first {
            Self::add(&self.secondary_self_hits, 1);
        }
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
    /// Secondary rays whose first hit was their own primitive where that is impossible.
    pub secondary_self_hits: u64,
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
    /// Fraction of secondary rays whose first hit was their own primitive (0 when none).
    #[must_use]
    pub fn secondary_self_hit_fraction(&self) -> f64 {
        if self.secondary_rays == 0 {
            0.0
        } else {
            self.secondary_self_hits as f64 / self.secondary_rays as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first hit on the origin counts; another primitive, a miss, or an origin that may hit
    /// itself (`None`) does not.
    #[test]
    fn secondary_first_hit_counts_only_forbidden_self_hits() {
        let c = Counters::default();
        c.secondary_first_hit(Some(3), Some(3));
        c.secondary_first_hit(Some(3), Some(4));
        c.secondary_first_hit(Some(3), None);
        c.secondary_first_hit(None, Some(3));
        c.secondary_first_hit(None, None);
        assert_eq!(c.secondary_self_hits.load(Ordering::Relaxed), 1);
    }
}
