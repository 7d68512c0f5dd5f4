//! Integrators and the parallel tile renderer.
//!
//! Geometry — camera rays, intersections, hit points, normals, spawned rays — runs in the render's
//! precision `R`; radiometry (colours, BRDF values, light sums) is accumulated in `f64` for every
//! precision, since it is not what the precision study is about and `f64` keeps it out of the way.
//!
//! Determinism: every pixel's random numbers come from a generator seeded by (seed, pixel, sample),
//! so an image is the same whatever the thread count or tile order.

pub mod aov;
pub mod bsdf;
pub mod path;
pub mod sampling;
pub mod whitted;

use std::fmt;
use std::str::FromStr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::image::Image;
use crate::offset::OffsetStrategy;
use crate::real::Real;
use crate::scene::Scene;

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
    /// Samples per pixel (1 = the pixel centre exactly; more = stratified jitter).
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
    /// (self-intersection, "acne"; see `whitted::visible` for which cases count).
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

/// A rendered image and its statistics.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    /// Channels `R G B` (whitted) or the AOV channels, in f64 ([`crate::image::Storage::F64`]):
    /// each value exactly as the integrator produced it (geometry of an `Mp` render rounded
    /// once, to nearest, by `Real::to_f64`). Writing it as `.exr` rounds to f32; `.npz` keeps it.
    pub image: Image,
    /// Statistics.
    pub stats: RenderStats,
}

/// Per-pixel values an integrator produces: one value per output channel.
pub(crate) trait Integrator<R: Real>: Sync {
    /// Output channel names.
    fn channels(&self) -> Vec<&'static str>;
    /// The values of pixel `(x, y)`.
    fn pixel(&self, scene: &Scene<R>, x: u32, y: u32, counters: &Counters) -> Vec<f64>;
}

const TILE: u32 = 16;

/// A rendered tile: its corner and its pixels' channel values, row by row.
type TileResult = ((u32, u32), Vec<Vec<f64>>);

/// Renders `scene` with `options`, in parallel over 16×16 tiles (on the current rayon pool).
#[must_use]
pub fn render<R: Real>(scene: &Scene<R>, options: &RenderOptions) -> RenderOutput {
    match options.integrator {
        IntegratorKind::Whitted => run(scene, &whitted::Whitted::new(options), options),
        IntegratorKind::Aov => run(scene, &aov::Aov::new(options), options),
        IntegratorKind::Direct => run(scene, &path::PathTracer::direct(options), options),
        IntegratorKind::Path => run(scene, &path::PathTracer::path(options), options),
    }
}

fn run<R: Real, I: Integrator<R>>(
    scene: &Scene<R>,
    integ: &I,
    options: &RenderOptions,
) -> RenderOutput {
    let (w, h) = (scene.camera.width, scene.camera.height);
    let names = integ.channels();
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    let counters = Counters::default();
    let bar = if options.progress {
        let b = indicatif::ProgressBar::new(tiles.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} tiles {elapsed}<{eta}")
                .expect("valid template"),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let start = Instant::now();
    let results: Vec<TileResult> = tiles
        .par_iter()
        .map(|&(x0, y0)| {
            let mut px = Vec::new();
            for y in y0..(y0 + TILE).min(h) {
                for x in x0..(x0 + TILE).min(w) {
                    px.push(integ.pixel(scene, x, y, &counters));
                }
            }
            bar.inc(1);
            ((x0, y0), px)
        })
        .collect();
    let wall = start.elapsed();
    bar.finish_and_clear();
    let n = (w * h) as usize;
    let mut planes = vec![vec![0f64; n]; names.len()];
    for ((x0, y0), px) in results {
        let mut k = 0;
        for y in y0..(y0 + TILE).min(h) {
            for x in x0..(x0 + TILE).min(w) {
                let i = (y * w + x) as usize;
                for (c, v) in px[k].iter().enumerate() {
                    planes[c][i] = *v;
                }
                k += 1;
            }
        }
    }
    let mut image = Image::new(w as usize, h as usize);
    for (name, data) in names.iter().zip(planes) {
        image.set_channel(name, data);
    }
    RenderOutput {
        image,
        stats: RenderStats {
            primary_rays: counters.primary.load(Ordering::Relaxed),
            secondary_rays: counters.secondary.load(Ordering::Relaxed),
            shadow_rays: counters.shadow.load(Ordering::Relaxed),
            shadow_self_hits: counters.shadow_self_hits.load(Ordering::Relaxed),
            wall,
        },
    }
}

/// A finished render of a loaded scene, with what it cost.
#[derive(Clone, Debug)]
pub struct JobResult {
    /// The image and counters.
    pub output: RenderOutput,
    /// Time to build the scene in `R` (primitives and BVH).
    pub build: Duration,
    /// Warnings from building in `R`.
    pub warnings: Vec<String>,
    /// Primitives in the scene.
    pub primitives: usize,
}

/// Builds `loaded` in `precision` and renders it: the one place where a run-time precision picks
/// the compiled instantiation.
#[must_use]
pub fn render_loaded(
    loaded: &crate::scene::LoadedScene,
    precision: crate::real::Precision,
    config: crate::scene::IntersectConfig,
    options: &RenderOptions,
) -> JobResult {
    crate::with_real!(precision, R => {
        let start = Instant::now();
        let scene = Scene::<R>::build(loaded, config);
        let build = start.elapsed();
        let output = render(&scene, options);
        JobResult { output, build, warnings: scene.warnings.clone(), primitives: scene.prims.len() }
    })
}
