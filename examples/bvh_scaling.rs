//! Prints how BVH build time and time per primary ray grow with triangle count: a closed bumpy
//! sphere of ~1k, 10k, 100k and 1M triangles, 256×256 pinhole rays, closest hit with the watertight
//! triangle test, single thread, in `f32` and `f64` (and `Mp<53>` on the smallest mesh).
//!
//! ```text
//! cargo run --release --example bvh_scaling -- [--sizes 1000,10000,100000,1000000] \
//!     [--res 256] [--repeats 5] [--leaf 4] [--bins 16] [--traversal-cost 1] [--no-mp]
//! ```
//! Time per ray should grow roughly like log(triangles): the `ns/ray ÷ log2(tris)` column stays
//! about flat, as do box tests per ray over log2.

use clap::Parser;
use raycheck::accel::scaling::{
    measure, measure_interleaved, standard_mesh, standard_rays, ScalingRow,
};
use raycheck::accel::BuildOptions;
use raycheck::real::Mp;

/// BVH build time and time per primary ray against triangle count.
#[derive(Parser)]
#[command(name = "bvh_scaling")]
struct Args {
    /// Approximate triangle counts of the bumpy spheres, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1000,10000,100000,1000000"
    )]
    sizes: Vec<usize>,
    /// Image side in pixels (res × res pinhole rays).
    #[arg(long, default_value_t = 256)]
    res: usize,
    /// Timing repeats (the median is reported).
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// Largest leaf of the BVH build.
    #[arg(long)]
    leaf: Option<usize>,
    /// SAH bins of the BVH build.
    #[arg(long)]
    bins: Option<usize>,
    /// SAH traversal cost relative to one primitive test.
    #[arg(long)]
    traversal_cost: Option<f64>,
    /// Skip the `Mp<53>` row.
    #[arg(long)]
    no_mp: bool,
}

fn main() {
    let args = Args::parse();
    let (sizes, res, repeats, mp) = (args.sizes, args.res, args.repeats, !args.no_mp);
    let mut options = BuildOptions::default();
    if let Some(v) = args.leaf {
        options.max_leaf_size = v;
    }
    if let Some(v) = args.bins {
        options.bins = v;
    }
    if let Some(v) = args.traversal_cost {
        options.traversal_cost = v;
    }
    let rays32 = standard_rays::<f32>(res, res);
    let rays64 = standard_rays::<f64>(res, res);
    println!(
        "BVH scaling: {res}×{res} pinhole rays, closest hit, watertight triangles, 1 thread, \
         leaf ≤ {}, {} bins",
        options.max_leaf_size, options.bins
    );
    println!();
    println!(
        "| triangles | build ms f32 | build ms f64 | ns/ray f32 | ns/ray f64 | ns/ray f32 ÷ log2 \
         | box tests/ray | tri tests/ray | hit % | nodes | depth | SAH |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    // All sizes are traced in interleaved rounds (best round kept), so a change of machine load
    // during the run does not masquerade as a change with size.
    let meshes: Vec<_> = sizes.iter().map(|&n| standard_mesh(n)).collect();
    let rows32: Vec<ScalingRow> = measure_interleaved(&meshes, &options, &rays32, repeats);
    let rows64: Vec<ScalingRow> = measure_interleaved(&meshes, &options, &rays64, repeats);
    let ns = |r: &ScalingRow| r.per_ray.as_secs_f64() * 1e9;
    for (a, b) in rows32.iter().zip(&rows64) {
        println!(
            "| {} | {:.1} | {:.1} | {:.0} | {:.0} | {:.1} | {:.1} | {:.1} | {:.1} | {} | {} | {:.1} |",
            a.triangles,
            a.build.as_secs_f64() * 1e3,
            b.build.as_secs_f64() * 1e3,
            ns(a),
            ns(b),
            ns(a) / libm::log2(a.triangles as f64),
            a.box_tests_per_ray,
            a.primitive_tests_per_ray,
            a.hit_rate * 100.0,
            a.nodes,
            a.depth,
            a.sah_cost,
        );
    }
    if mp {
        // MPFR on the smallest mesh only, with fewer rays (each operation allocates).
        let n = sizes.iter().copied().min().unwrap_or(1000);
        let mesh = standard_mesh(n);
        let r = res.min(64);
        let rays = standard_rays::<Mp<53>>(r, r);
        let m = measure(&mesh, &options, &rays, 1);
        println!();
        println!(
            "mp53: {} triangles, build {:.1} ms, {:.0} ns/ray ({r}×{r} rays), {:.1} box tests/ray",
            m.triangles,
            m.build.as_secs_f64() * 1e3,
            m.per_ray.as_secs_f64() * 1e9,
            m.box_tests_per_ray
        );
    }
}
