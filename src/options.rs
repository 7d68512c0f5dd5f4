//! Render options: which integrator, how many samples, which offset, and the test-only defects.
//!
//! They live outside `scene` and `render` so that both can name them without importing each
//! other: the scene file's `[render]` table parses into these types, and the integrators read
//! them (module graph: `options` depends only on `offset`).

use std::fmt;
use std::str::FromStr;

use crate::offset::OffsetStrategy;

/// The integrators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IntegratorKind {
    /// The seed's recursive ray tracer: shadow rays, diffuse + Phong + ambient, mirror and
    /// Fresnel-weighted refraction.
    Whitted,
    /// Geometric AOVs at pixel centres: mask, t, position, normal, shape and primitive index.
    Aov,
    /// Mitsuba 3's `direct`: emitters seen directly plus direct light with MIS.
    Direct,
    /// Mitsuba 3's `path`: unidirectional path tracing with NEE, MIS and Russian roulette.
    Path,
}

impl IntegratorKind {
    /// The command-line name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            IntegratorKind::Whitted => "whitted",
            IntegratorKind::Aov => "aov",
            IntegratorKind::Direct => "direct",
            IntegratorKind::Path => "path",
        }
    }
}

impl fmt::Display for IntegratorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for IntegratorKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "whitted" => Ok(IntegratorKind::Whitted),
            "aov" => Ok(IntegratorKind::Aov),
            "direct" => Ok(IntegratorKind::Direct),
            "path" => Ok(IntegratorKind::Path),
            _ => Err(format!(
                "unknown integrator `{s}`; expected whitted, aov, direct or path"
            )),
        }
    }
}

/// How to render.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// Integrator.
    pub integrator: IntegratorKind,
    /// Samples per pixel (1 = the pixel centre exactly; more = uniform jitter).
    pub spp: u32,
    /// Maximum depth. Whitted: reflection/refraction bounces. Path: path vertices, as Mitsuba's
    /// `max_depth` (1 = emitters seen directly, 2 = direct light; `u32::MAX` = unlimited).
    pub max_depth: u32,
    /// Offset strategy for every secondary ray.
    pub offset: OffsetStrategy,
    /// Seed of the per-pixel random numbers.
    pub seed: u64,
    /// `aov` only: report the hit after exactly this many specular interactions (mirror
    /// reflections, glass refractions or total internal reflections; 0 = the camera ray's hit).
    pub bounces: u32,
    /// Draw a progress bar (on a terminal).
    pub progress: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            integrator: IntegratorKind::Whitted,
            spp: 1,
            max_depth: 8,
            offset: OffsetStrategy::ErrorBound,
            seed: 0,
            bounces: 0,
            progress: false,
        }
    }
}

/// Deliberate defects of the Whitted integrator, so tests can show that the external checks catch
/// them (tests/regress.rs). Never set by a scene file or the CLI.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WhittedDefects {
    /// Glass: the Fresnel reflectance replaced by its value at normal incidence,
    /// `((η−1)/(η+1))²`, at every angle (total internal reflection still reflects everything).
    pub fresnel_constant: bool,
    /// No shadow rays: every light counts as visible.
    pub no_shadows: bool,
}
