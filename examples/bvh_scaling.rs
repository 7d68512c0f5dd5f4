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

use raycheck::accel::scaling::{
    measure, measure_interleaved, standard_mesh, standard_rays, ScalingRow,
};
use raycheck::accel::BuildOptions;
use raycheck::real::Mp;

fn main() {
    let mut sizes = vec![1_000usize, 10_000, 100_000, 1_000_000];
    let mut res = 256usize;
    let mut repeats = 5usize;
    let mut options = BuildOptions::default();
    let mut mp = true;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| panic!("{a} needs a value"));
        match a.as_str() {
            "--sizes" => {
                sizes = val()
                    .split(',')
                    .map(|s| s.trim().parse().expect("--sizes: integers"))
                    .collect();
            }
            "--res" => res = val().parse().expect("--res: integer"),
            "--repeats" => repeats = val().parse().expect("--repeats: integer"),
            "--leaf" => options.max_leaf_size = val().parse().expect("--leaf: integer"),
            "--bins" => options.bins = val().parse().expect("--bins: integer"),
            "--traversal-cost" => options.traversal_cost = val().parse().expect("a number"),
            "--no-mp" => mp = false,
            other => panic!("unknown argument {other}"),
        }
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
            ns(a) / (a.triangles as f64).log2(),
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
