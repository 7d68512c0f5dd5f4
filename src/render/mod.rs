//! Integrators and the parallel tile renderer.
//!
//! Module graph (no cycles): [`sampling`] (random numbers, frames) ← [`bsdf`] (every BSDF and
//! the Fresnel weight), [`lights`] (delta-light evaluation, emitter sampling, light densities);
//! [`shadow`] (visibility rays); `counters` ([`Counters`], [`RenderStats`]); `pixel` (the
//! `Integrator` trait every integrator implements for the tile loop here, and the one
//! camera-sample loop of the radiance integrators); the integrators [`whitted`], [`path`] (also
//! `direct`) and [`aov`] build on those. The options they read are [`crate::options`], shared
//! with the scene loader, which imports nothing from `render`.
//!
//! Geometry — camera rays, intersections, hit points, normals, spawned rays — runs in the render's
//! precision `R`; radiometry (colours, BRDF values, light sums) is accumulated in `f64` for every
//! precision, since it is not what the precision study is about and `f64` keeps it out of the way.
//!
//! Determinism: every pixel's random numbers come from a generator seeded by (seed, pixel, sample),
//! so an image is the same whatever the thread count or tile order.

pub mod aov;
pub mod bsdf;
pub mod chain_survey;
mod counters;
pub mod lights;
pub mod path;
mod pixel;
pub mod sampling;
pub mod shadow;
pub mod whitted;

use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::image::Image;
pub use crate::options::{IntegratorKind, RenderOptions};
use crate::real::Real;
use crate::scene::Scene;

pub use counters::{Counters, RenderStats};
use pixel::{Integrator, Pixels};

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

const TILE: u32 = 16;

/// A rendered tile: its corner and its pixels' channel values, row by row, each pixel's channels
/// contiguous (one buffer per tile).
type TileResult = ((u32, u32), Vec<f64>);

/// Renders `scene` with `options`, in parallel over 16×16 tiles (on the current rayon pool).
#[must_use]
pub fn render<R: Real>(scene: &Scene<R>, options: &RenderOptions) -> RenderOutput {
    match options.integrator {
        IntegratorKind::Whitted => {
            let integ = Pixels::new(whitted::Whitted::new(options), options, false);
            run(scene, &integ, options)
        }
        IntegratorKind::Aov => run(scene, &aov::Aov::new(options), options),
        IntegratorKind::Direct => {
            let integ = Pixels::new(path::PathTracer::direct(options), options, true);
            run(scene, &integ, options)
        }
        IntegratorKind::Path => {
            let integ = Pixels::new(path::PathTracer::path(options), options, true);
            run(scene, &integ, options)
        }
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
            let (x1, y1) = ((x0 + TILE).min(w), (y0 + TILE).min(h));
            let mut px = vec![0f64; ((x1 - x0) * (y1 - y0)) as usize * names.len()];
            let mut cells = px.chunks_exact_mut(names.len());
            // The tile counts into its own counters, added to the render's once at its end: the
            // render's are shared by the threads, and an atomic add per ray on that one cache
            // line makes the cores pass the line between them on every ray (not measurable on
            // the 2-vCPU machine of commit 019c6a3's message; a known limit with more cores).
            let tile_counters = Counters::default();
            for y in y0..y1 {
                for x in x0..x1 {
                    let out = cells.next().expect("one cell per pixel of the tile");
                    integ.pixel(scene, x, y, &tile_counters, out);
                }
            }
            counters.absorb(&tile_counters);
            bar.inc(1);
            ((x0, y0), px)
        })
        .collect();
    let wall = start.elapsed();
    bar.finish_and_clear();
    let n = (w * h) as usize;
    let mut planes = vec![vec![0f64; n]; names.len()];
    for ((x0, y0), px) in results {
        let mut cells = px.chunks_exact(names.len());
        for y in y0..(y0 + TILE).min(h) {
            for x in x0..(x0 + TILE).min(w) {
                let i = (y * w + x) as usize;
                let cell = cells.next().expect("one cell per pixel of the tile");
                for (c, v) in cell.iter().enumerate() {
                    planes[c][i] = *v;
                }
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
            secondary_self_hits: counters.secondary_self_hits.load(Ordering::Relaxed),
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
    /// For a certified precision ([`crate::real::Real::CERTIFIED`]): the intersection queries
    /// decided by each stage (filter, wide, exact) per primitive kind during the build and the
    /// render (counted process-wide: renders running at the same time add up).
    pub fallbacks: Option<crate::shapes::certified::FallbackCounts>,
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
        let before = crate::shapes::certified::fallback_counts();
        let start = Instant::now();
        let scene = Scene::<R>::build(loaded, config);
        let build = start.elapsed();
        let output = render(&scene, options);
        let fallbacks = <R as Real>::CERTIFIED
            .then(|| crate::shapes::certified::fallback_counts().since(&before));
        JobResult {
            output,
            build,
            warnings: scene.warnings.clone(),
            primitives: scene.prims.len(),
            fallbacks,
        }
    })
}
