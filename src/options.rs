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
    /// Every integrator, in the order the command line lists them (the one list: the help of
    /// `--integrator` and the parse error are generated from it).
    pub const ALL: [IntegratorKind; 4] = [
        IntegratorKind::Whitted,
        IntegratorKind::Aov,
        IntegratorKind::Direct,
        IntegratorKind::Path,
    ];

    /// The names of [`IntegratorKind::ALL`] as a sentence: "whitted, aov, direct or path".
    #[must_use]
    pub fn choices() -> String {
        let names: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
        match names.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => names.join(""),
        }
    }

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
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown integrator `{s}`; expected {}",
                    IntegratorKind::choices()
                )
            })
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

/// Render settings as one source gives them (a front end's overrides, or a scene's `[render]`
/// table): every field optional, so [`RenderOptions::resolve`] can layer them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderSettings {
    /// Integrator.
    pub integrator: Option<IntegratorKind>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Maximum depth, as Mitsuba's `max_depth`: −1 = unlimited, else 0..=[`MAX_DEPTH`].
    pub max_depth: Option<i64>,
    /// Offset strategy.
    pub offset: Option<OffsetStrategy>,
    /// Seed.
    pub seed: Option<u64>,
    /// `aov` only: specular interactions before the reported hit.
    pub bounces: Option<u32>,
}

/// The largest finite `max_depth` a front end accepts.
pub const MAX_DEPTH: i64 = 1000;

/// The largest samples-per-pixel count a front end accepts.
pub const MAX_SPP: u32 = 1 << 20;

/// A setting [`RenderOptions::resolve`] rejects, naming it (`max_depth`, `spp`, `bounces`) so
/// each front end can say it its own way (`--max-depth` on the command line, the field in a
/// manifest).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SettingError {
    /// The setting, by its manifest/scene name.
    pub field: &'static str,
    /// What is wrong with its value.
    pub message: String,
}

impl RenderOptions {
    /// The default depth when neither the front end nor the scene gives one: Whitted bounces 8;
    /// `path` unlimited, as Mitsuba's `max_depth = -1` and the CLI's documentation.
    #[must_use]
    pub fn default_max_depth(integrator: IntegratorKind) -> u32 {
        match integrator {
            IntegratorKind::Path => u32::MAX,
            _ => 8,
        }
    }

    /// The one resolution of render options, used by every front end: each setting is the
    /// front end's (`front`: command line or manifest test) if given, else the scene's
    /// `[render]` default (`scene`), else the documented default (whitted, 1 spp,
    /// [`RenderOptions::default_max_depth`], `error-bound`, seed 0, 0 bounces).
    ///
    /// # Errors
    /// [`SettingError`] for a `max_depth` other than −1 or 0..=[`MAX_DEPTH`], an `spp` outside
    /// 1..=[`MAX_SPP`], or front-end `bounces` with another integrator than `aov`.
    pub fn resolve(
        front: &RenderSettings,
        scene: &RenderSettings,
        progress: bool,
    ) -> Result<RenderOptions, SettingError> {
        let integrator = front
            .integrator
            .or(scene.integrator)
            .unwrap_or(IntegratorKind::Whitted);
        // Step: −1 is Mitsuba's "unlimited"; stored as u32::MAX, which no path reaches. A front
        // end's value is range-checked; a scene's was checked by its loader (any u32).
        let max_depth = match (front.max_depth, scene.max_depth) {
            (Some(-1), _) | (None, Some(-1)) => u32::MAX,
            (Some(v), _) if (0..=MAX_DEPTH).contains(&v) => {
                u32::try_from(v).expect("0..=MAX_DEPTH fits u32")
            }
            (Some(v), _) => {
                return Err(SettingError {
                    field: "max_depth",
                    message: format!("must be -1 (unlimited) or 0..={MAX_DEPTH}, got {v}"),
                })
            }
            (None, Some(v)) => u32::try_from(v).unwrap_or(u32::MAX),
            (None, None) => Self::default_max_depth(integrator),
        };
        if front.bounces.is_some() && integrator != IntegratorKind::Aov {
            return Err(SettingError {
                field: "bounces",
                message: format!(
                    "only the aov integrator follows specular chains, got --integrator {integrator}"
                ),
            });
        }
        let spp = front.spp.or(scene.spp).unwrap_or(1);
        if spp == 0 || spp > MAX_SPP {
            return Err(SettingError {
                field: "spp",
                message: format!("must be in 1..={MAX_SPP}, got {spp}"),
            });
        }
        Ok(RenderOptions {
            integrator,
            spp,
            max_depth,
            offset: front
                .offset
                .or(scene.offset)
                .unwrap_or(OffsetStrategy::ErrorBound),
            seed: front.seed.or(scene.seed).unwrap_or(0),
            // The scene's `[render] bounces` applies to aov renders only (validated against its
            // own `integrator`); other integrators ignore it.
            bounces: front.bounces.or(scene.bounces).unwrap_or(0),
            progress,
        })
    }
}
