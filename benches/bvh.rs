//! BVH build time and primary-ray throughput against triangle count.
//!
//! Meshes are generated in code ([`standard_mesh`]: a closed bumpy sphere of ~1k, 10k, 100k and
//! 1M triangles); rays are 256×256 pinhole primary rays ([`standard_rays`]), closest hit with the
//! watertight triangle test, single thread. Precisions: `f32`, `f64` and `adaptive` (the certified
//! triangle test and exact closest-hit order; its ratio to `f32` is a column of the table) at every
//! size, `Mp<53>`
//! on the 1k mesh only (64×64 rays). After criterion's own report a table of ns/ray per size is
//! printed (median over criterion's samples), to show the roughly logarithmic growth.
//!
//! Criterion writes `target/criterion/bvh_build/<precision>/<triangles>/new/estimates.json`
//! (throughput: the triangles) and `target/criterion/bvh_trace/<precision>/<triangles>/…`
//! (throughput: the rays), the parameter being the mesh's actual triangle count (960, 9 800,
//! 99 224 and 998 000 for the sizes 1k…1M asked), so the report's scaling section
//! (`report::sections::scaling`) reads ns per ray and build time against triangles from them
//! without a second timing. Criterion
//! runs the sizes one after the other, so on a shared machine a change of load between them
//! shows up as a change of speed; `examples/bvh_scaling.rs` interleaves the sizes and is the
//! load-robust version of the table (it also prints box and triangle tests per ray, which do
//! not depend on load at all).
//!
//! ```text
//! cargo bench --bench bvh                                  # everything (~5 min)
//! RAYCHECK_BVH_SIZES=1000,10000 cargo bench --bench bvh    # a subset of sizes
//! cargo bench --bench bvh -- trace                         # only the traversal benchmarks
//! ```

use std::collections::BTreeMap;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, Throughput};
use raycheck::accel::scaling::{standard_mesh, standard_rays, MeshScene};
use raycheck::accel::{triangle_bounds, BuildOptions, Bvh, TraversalCounters};
use raycheck::geometry::Ray;
use raycheck::real::{Adaptive, Mp, Real};

/// Per-iteration times recorded by the traversal benchmarks: (precision, triangles) → ns/ray.
static NS_PER_RAY: Mutex<BTreeMap<(String, usize), Vec<f64>>> = Mutex::new(BTreeMap::new());

fn sizes() -> Vec<usize> {
    match std::env::var("RAYCHECK_BVH_SIZES") {
        Ok(s) => s
            .split(',')
            .map(|x| x.trim().parse().expect("RAYCHECK_BVH_SIZES: integers"))
            .collect(),
        Err(_) => vec![1_000, 10_000, 100_000, 1_000_000],
    }
}

/// Build time of `Bvh::build` alone (boxes precomputed).
fn bench_build<R: Real>(c: &mut Criterion, n: usize) {
    let mesh = standard_mesh(n);
    let bounds: Vec<_> = mesh.triangles::<R>().iter().map(triangle_bounds).collect();
    let options = BuildOptions::default();
    let mut g = c.benchmark_group("bvh_build");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(if n >= 1_000_000 { 40 } else { 5 }));
    g.throughput(Throughput::Elements(mesh.triangle_count() as u64));
    g.bench_function(BenchmarkId::new(R::NAME, mesh.triangle_count()), |b| {
        b.iter(|| Bvh::build(std::hint::black_box(&bounds), &options));
    });
    g.finish();
}

/// Primary-ray throughput: one iteration traces every ray once.
fn bench_trace<R: Real>(c: &mut Criterion, n: usize, res: usize) {
    let mesh = standard_mesh(n);
    let scene = MeshScene::<R>::new(&mesh, &BuildOptions::default());
    let rays: Vec<Ray<R>> = standard_rays(res, res);
    let key = (R::NAME.to_string(), mesh.triangle_count());
    let mut g = c.benchmark_group("bvh_trace");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(if R::NAME.starts_with("mp") {
        8
    } else {
        5
    }));
    g.throughput(Throughput::Elements(rays.len() as u64));
    g.bench_function(BenchmarkId::new(R::NAME, mesh.triangle_count()), |b| {
        b.iter_custom(|iters| {
            let mut counters = TraversalCounters::default();
            let start = Instant::now();
            for _ in 0..iters {
                std::hint::black_box(scene.trace(&rays, &mut counters));
            }
            let elapsed = start.elapsed();
            let ns = elapsed.as_secs_f64() * 1e9 / (iters as f64 * rays.len() as f64);
            NS_PER_RAY
                .lock()
                .unwrap()
                .entry(key.clone())
                .or_default()
                .push(ns);
            elapsed
        });
    });
    g.finish();
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The ns/ray table: one row per size, one column per precision.
fn print_table() {
    let mut table = NS_PER_RAY.lock().unwrap();
    if table.is_empty() {
        return;
    }
    let precisions = ["f32", "f64", "adaptive", "mp53"];
    let mut rows: BTreeMap<usize, BTreeMap<&str, f64>> = BTreeMap::new();
    for ((p, n), v) in table.iter_mut() {
        if let Some(&name) = precisions.iter().find(|&&q| q == p.as_str()) {
            rows.entry(*n).or_default().insert(name, median(v));
        }
    }
    println!();
    println!("ns per primary ray (median of criterion's samples; single thread, watertight):");
    println!("| triangles | f32 | f64 | adaptive | adaptive ÷ f32 | mp53 | f32 ÷ log2(tris) |");
    println!("|---:|---:|---:|---:|---:|---:|---:|");
    for (n, cols) in &rows {
        let cell = |p: &str| cols.get(p).map_or("—".to_string(), |x| format!("{x:.0}"));
        let per_log = cols.get("f32").map_or("—".to_string(), |x| {
            format!("{:.1}", x / libm::log2(*n as f64))
        });
        let ratio = match (cols.get("adaptive"), cols.get("f32")) {
            (Some(a), Some(f)) => format!("{:.2}", a / f),
            _ => "—".to_string(),
        };
        println!(
            "| {n} | {} | {} | {} | {ratio} | {} | {per_log} |",
            cell("f32"),
            cell("f64"),
            cell("adaptive"),
            cell("mp53")
        );
    }
}

fn main() {
    // MPFR allocates as it does in the CLI (through the per-thread block cache).
    raycheck::real::mp_alloc::install();
    let mut c = Criterion::default().configure_from_args();
    let sizes = sizes();
    for &n in &sizes {
        bench_build::<f32>(&mut c, n);
        bench_build::<f64>(&mut c, n);
    }
    for &n in &sizes {
        bench_trace::<f32>(&mut c, n, 256);
        bench_trace::<f64>(&mut c, n, 256);
        bench_trace::<Adaptive>(&mut c, n, 256);
    }
    // MPFR: the smallest mesh only, fewer rays (every operation allocates).
    if let Some(&n) = sizes.iter().min() {
        bench_build::<Mp<53>>(&mut c, n);
        bench_trace::<Mp<53>>(&mut c, n, 64);
    }
    c.final_summary();
    print_table();
}
