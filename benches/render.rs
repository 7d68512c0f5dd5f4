//! Render throughput: every example scene × every integrator × every precision of the one list.
//!
//! Each scene of `scenes/` is loaded once, its camera resized to a small image of the same aspect
//! ([`FLOAT_WIDTH`] pixels across for `f32`/`f64`, [`MP_WIDTH`] for MPFR, whose every operation
//! allocates), and built once per precision outside the timing (primitives and BVH). One
//! benchmark iteration renders the whole image on one thread with the scene's own settings
//! (offset, depth, `bounces`, formulations) except the integrator and the samples per pixel
//! ([`spp`]). Its `Throughput::Elements` is pixels × spp (camera samples; `aov` takes one sample
//! per pixel), so criterion's time per iteration divided by it is the time per sample, whatever
//! the resolution. After criterion's report a table of rays traced per sample (camera, secondary
//! and shadow rays, from the render's counters: independent of the machine's load) is printed.
//!
//! Criterion writes `target/criterion/render/<scene>_<integrator>/<precision>/new/estimates.json`
//! (group `render`, function id `<scene>_<integrator>`, parameter the precision's name); the
//! report's scaling section reads those rather than time the renders a second way.
//!
//! ```text
//! cargo bench --bench render                                    # everything (~15 min)
//! RAYCHECK_BENCH_PRECISIONS=f32,f64 cargo bench --bench render  # a subset of precisions (~3 min)
//! cargo bench --bench render -- cornell_                        # one scene
//! ```
//!
//! (The durations: ~3 s per benchmark for the hardware precisions — warm-up, 2 s of samples,
//! analysis — and 3–6 s for MPFR, whose path renders take about half a second each.)

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use raycheck::options::{IntegratorKind, RenderOptions, RenderSettings};
use raycheck::real::{Precision, Real};
use raycheck::render::render;
use raycheck::scene::{load_scene, IntersectConfig, LoadedScene, Scene};
use raycheck::with_real;

/// The example scenes, by file stem (in `scenes/`).
const SCENES: [&str; 6] = [
    "cornell",
    "far_from_origin",
    "grazing_floor",
    "mesh",
    "slide19",
    "specular_chains",
];

/// Image width for the hardware precisions (height from the scene's aspect).
const FLOAT_WIDTH: u32 = 64;
/// Image width for MPFR precisions: 16× fewer pixels keep a run to minutes; the per-sample time
/// is what is compared.
const MP_WIDTH: u32 = 16;

/// Rays per sample per (case, precision): (camera samples, rays traced), for the closing table.
static RAYS: Mutex<BTreeMap<(String, String), (u64, u64)>> = Mutex::new(BTreeMap::new());

/// The precisions to run: `RAYCHECK_BENCH_PRECISIONS` (comma-separated names) or all of the list.
fn precisions() -> Vec<Precision> {
    match std::env::var("RAYCHECK_BENCH_PRECISIONS") {
        Ok(s) => s
            .split(',')
            .map(|p| {
                Precision::parse(p.trim())
                    .unwrap_or_else(|e| panic!("RAYCHECK_BENCH_PRECISIONS: {e}"))
            })
            .collect(),
        Err(_) => Precision::ALL.to_vec(),
    }
}

/// Samples per pixel: one for the deterministic integrators (`aov` ignores the setting, `whitted`
/// at one sample traces the pixel centre), four for the Monte Carlo ones, so their per-sample
/// time includes the jittered camera sampling a real render pays for.
fn spp(integrator: IntegratorKind) -> u32 {
    match integrator {
        IntegratorKind::Aov | IntegratorKind::Whitted => 1,
        IntegratorKind::Direct | IntegratorKind::Path => 4,
    }
}

/// `scenes/<stem>.toml`, loaded, its camera resized to `width` pixels across at the same aspect
/// (at least one pixel high).
fn scene(stem: &str, width: u32) -> LoadedScene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(format!("{stem}.toml"));
    let mut loaded = load_scene(&path).unwrap_or_else(|e| panic!("{e}"));
    let (w, h) = (loaded.camera.width, loaded.camera.height);
    // Step: the height in proportion, rounded to nearest, in integers (no float rounding).
    loaded.camera.height =
        ((u64::from(h) * u64::from(width) + u64::from(w) / 2) / u64::from(w)).max(1) as u32;
    loaded.camera.width = width;
    loaded
}

/// One benchmark per scene × integrator in precision `R`, each on a one-thread pool.
fn bench_precision<R: Real>(c: &mut Criterion, pool: &rayon::ThreadPool) {
    let width = if R::NAME.starts_with("mp") {
        MP_WIDTH
    } else {
        FLOAT_WIDTH
    };
    let mut g = c.benchmark_group("render");
    // A render takes milliseconds (f32 aov) to about a second (MPFR path): few, short samples;
    // criterion's confidence interval says how well each figure is known.
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(300));
    g.measurement_time(Duration::from_secs(2));
    for stem in SCENES {
        let loaded = scene(stem, width);
        let built = Scene::<R>::build(&loaded, IntersectConfig::for_scene(&loaded));
        for integrator in [
            IntegratorKind::Aov,
            IntegratorKind::Direct,
            IntegratorKind::Whitted,
            IntegratorKind::Path,
        ] {
            // Step: the one resolution of options (integrator and spp given here, the rest the
            // scene's `[render]` table or the defaults), as `raycheck render` would.
            let front = RenderSettings {
                integrator: Some(integrator),
                spp: Some(spp(integrator)),
                seed: Some(0),
                ..RenderSettings::default()
            };
            let options = RenderOptions::resolve(&front, &loaded.render.settings(), false)
                .unwrap_or_else(|e| panic!("scenes/{stem}.toml: {e}"));
            let per_pixel = if integrator == IntegratorKind::Aov {
                1
            } else {
                u64::from(options.spp)
            };
            let samples =
                u64::from(loaded.camera.width) * u64::from(loaded.camera.height) * per_pixel;
            let case = format!("{stem}_{integrator}");
            let key = (case.clone(), R::NAME.to_string());
            g.throughput(Throughput::Elements(samples));
            g.bench_function(BenchmarkId::new(&case, R::NAME), |b| {
                // Rays per sample, from one untimed render of a selected benchmark (criterion
                // calls this closure for the warm-up and every sample: once is enough; the
                // counters do not depend on load).
                let mut rays = RAYS.lock().expect("ray table");
                if !rays.contains_key(&key) {
                    let stats = pool.install(|| render(&built, &options)).stats;
                    rays.insert(key.clone(), (samples, stats.rays()));
                }
                drop(rays);
                b.iter(|| pool.install(|| std::hint::black_box(render(&built, &options))));
            });
        }
    }
    g.finish();
}

fn main() {
    // MPFR allocates as it does in the CLI (through the per-thread block cache).
    raycheck::real::mp_alloc::install();
    let mut c = Criterion::default().configure_from_args();
    // Threads 1: the figure is per-core throughput, comparable across machines with different
    // core counts (and less disturbed by the other jobs of a shared machine).
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    for p in precisions() {
        with_real!(p, R => bench_precision::<R>(&mut c, &pool));
    }
    c.final_summary();
    let rays = RAYS.lock().expect("ray table");
    if !rays.is_empty() {
        println!("\nrays traced per camera sample (camera + secondary + shadow), one render:");
        for ((case, p), (samples, n)) in rays.iter() {
            println!(
                "  {case:<28} {p:<8} {:>8.2}  ({samples} samples)",
                *n as f64 / *samples as f64
            );
        }
    }
}
