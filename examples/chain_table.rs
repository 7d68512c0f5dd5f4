//! How the error of a specular chain grows with its length, per precision: the hit points after
//! K = 0..=max-k specular interactions (mirror reflections, glass refractions, total internal
//! reflections) of many camera rays, each chain traced in the precision under test and in
//! `Mp<1024>`, compared in `Mp<1024>`. Prints (and with `--out` writes) a Markdown table: per K and
//! precision the median, p99 and max relative hit-point error `|p − p_ref| / |p_ref|` over the
//! chains that kept the reference's topology, and the fraction that did not (reached K through
//! other primitives, escaped, or met a non-specular surface where the reference did not).
//!
//! ```text
//! cargo run --release --example chain_table -- [--scene scenes/specular_chains.toml] \
//!     [--rays 4096] [--seed 1] [--max-k 8] [--precisions f32,f64,mp:64,mp:113,mp:256] \
//!     [--offset error-bound] [--weak] [--out reports/specular-chains.md]
//! ```
//!
//! Film positions are drawn uniformly over the image from `--seed`, on a grid of 2⁻¹⁶ pixel so
//! that every precision (down to `f32`) starts from the same exact camera-ray inputs: what differs
//! between precisions is the program, not its input.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use clap::Parser;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use raycheck::geometry::optics::refract_cos_t_f64;
use raycheck::geometry::refract;
use raycheck::offset::OffsetStrategy;
use raycheck::real::{Mp, Precision, Real};
use raycheck::render::aov::{compare_chains, trace_chain_with, Chain, ChainDiff, RefractFn};
use raycheck::scene::{load_scene, IntersectConfig, LoadedScene, Scene};
use raycheck::with_real;

/// The reference precision.
type Ref = Mp<1024>;

#[derive(Parser)]
#[command(about = "Specular-chain error against Mp<1024>, per chain length and precision")]
struct Args {
    /// The scene (its camera gives the rays).
    #[arg(long, default_value = "scenes/specular_chains.toml")]
    scene: PathBuf,
    /// Number of camera rays (chains).
    #[arg(long, default_value_t = 4096)]
    rays: usize,
    /// Seed of the film positions.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Longest chain, in specular interactions.
    #[arg(long, default_value_t = 8)]
    max_k: u32,
    /// Precisions under test (each narrower than the 1024-bit reference).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "f32,f64,mp:64,mp:113,mp:256",
        value_parser = Precision::parse
    )]
    precisions: Vec<Precision>,
    /// Also measure each precision with the deliberately weak Snell step that computes `cos_t` in
    /// `f64` (rows marked `+f64 cos_t`): what the renderer did before.
    #[arg(long)]
    weak: bool,
    /// Offset strategy of the spawned segments.
    #[arg(long, default_value = "error-bound")]
    offset: OffsetStrategy,
    /// Also write the table into this Markdown file: between the lines `<!-- chain_table:begin -->`
    /// and `<!-- chain_table:end -->` when the file has them (the prose around it is kept),
    /// otherwise as the whole file.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One table row.
struct Row {
    k: usize,
    precision: String,
    bits: u32,
    /// Chains that reached K in the precision or in the reference.
    chains: usize,
    /// Of those, chains whose topology differs from the reference's.
    topology: usize,
    /// Sorted relative hit-point errors of the chains that kept the topology.
    errors: Vec<f64>,
}

impl Row {
    fn quantile(&self, q: f64) -> Option<f64> {
        if self.errors.is_empty() {
            return None;
        }
        // Nearest rank.
        let i = ((q * self.errors.len() as f64).ceil() as usize).clamp(1, self.errors.len()) - 1;
        Some(self.errors[i])
    }
}

/// The chains of the rays through `film` positions, in `R`.
fn chains<R: Real>(
    loaded: &LoadedScene,
    film: &[(f64, f64)],
    max_k: u32,
    offset: OffsetStrategy,
    step: RefractFn<R>,
) -> Vec<Chain<R>> {
    let scene = Scene::<R>::build(loaded, IntersectConfig::default());
    film.par_iter()
        .map(|&(x, y)| trace_chain_with(&scene, scene.camera.ray(x, y), max_k, offset, step, None))
        .collect()
}

/// The rows of precision `R` against the reference chains.
fn rows<R: Real>(
    loaded: &LoadedScene,
    film: &[(f64, f64)],
    args: &Args,
    reference: &[Chain<Ref>],
    weak: bool,
) -> Vec<Row> {
    let step: RefractFn<R> = if weak {
        refract_cos_t_f64::<R>
    } else {
        refract::<R>
    };
    let ours = chains::<R>(loaded, film, args.max_k, args.offset, step);
    (0..=args.max_k as usize)
        .map(|k| {
            let mut row = Row {
                k,
                precision: if weak {
                    format!("{} +f64 cos_t", R::NAME)
                } else {
                    R::NAME.to_string()
                },
                bits: R::MANTISSA_BITS,
                chains: 0,
                topology: 0,
                errors: Vec::new(),
            };
            for (a, b) in ours.iter().zip(reference) {
                match compare_chains(a, b, k) {
                    ChainDiff::NeitherReached => continue,
                    ChainDiff::Topology => row.topology += 1,
                    // The error is a magnitude far inside f64's range: f64 for the statistics.
                    ChainDiff::Same { p, .. } => row.errors.push(p.to_f64()),
                }
                row.chains += 1;
            }
            row.errors.sort_by(f64::total_cmp);
            row
        })
        .collect()
}

fn sci(x: Option<f64>) -> String {
    match x {
        None => "—".into(),
        Some(0.0) => "0".into(),
        Some(v) => format!("{v:.2e}"),
    }
}

/// `log2(x / u)` with `u = 2^−bits`: how many bits of the precision the error has eaten.
fn bits_lost(x: Option<f64>, bits: u32) -> String {
    match x {
        Some(v) if v > 0.0 => format!("{:.1}", v.log2() + f64::from(bits)),
        Some(_) => "0".into(),
        None => "—".into(),
    }
}

fn main() {
    let args = Args::parse();
    if let Some(p) = args.precisions.iter().find(|p| p.bits() >= 1024) {
        eprintln!("chain_table: --precisions: {p} is not narrower than the Mp<1024> reference");
        std::process::exit(2);
    }
    let loaded = load_scene(&args.scene).unwrap_or_else(|e| {
        eprintln!("chain_table: {e}");
        std::process::exit(2);
    });
    // Film positions on a 2^-16 pixel grid: exact in f32 (and so in every precision) for images
    // up to 256 = 2^8 pixels across (8 + 16 = 24 bits).
    let (w, h) = (loaded.camera.width, loaded.camera.height);
    if w.max(h) > 256 {
        eprintln!(
            "chain_table: warning: {w} × {h} pixels: film positions are not exact in f32 beyond 256"
        );
    }
    let grid = 65536.0;
    let mut rng = SmallRng::seed_from_u64(args.seed);
    let film: Vec<(f64, f64)> = (0..args.rays)
        .map(|_| {
            let x = (rng.random::<f64>() * f64::from(w) * grid).floor() / grid;
            let y = (rng.random::<f64>() * f64::from(h) * grid).floor() / grid;
            (x, y)
        })
        .collect();
    let start = Instant::now();
    let reference = chains::<Ref>(&loaded, &film, args.max_k, args.offset, refract::<Ref>);
    let ref_time = start.elapsed();
    let mut all = Vec::new();
    for &p in &args.precisions {
        all.push(with_real!(p, R => rows::<R>(&loaded, &film, &args, &reference, false)));
        if args.weak && p.bits() > 53 {
            all.push(with_real!(p, R => rows::<R>(&loaded, &film, &args, &reference, true)));
        }
    }
    let mut out = String::new();
    let cmd: Vec<String> = std::env::args().skip(1).collect();
    let _ = writeln!(
        out,
        "Scene `{}` ({} × {}), {} chains from film positions drawn with seed {} (2⁻¹⁶-pixel grid), \
         up to K = {}, offset `{}`; reference `Mp<1024>` ({:.1} s). Command: \
         `cargo run --release --example chain_table --{}{}`.\n",
        args.scene.display(),
        w,
        h,
        args.rays,
        args.seed,
        args.max_k,
        args.offset,
        ref_time.as_secs_f64(),
        if cmd.is_empty() { "" } else { " " },
        cmd.join(" ")
    );
    let _ = writeln!(
        out,
        "| K | precision | chains | topology differs | median rel. error | p99 | max | max in bits lost (log₂(max/u)) |"
    );
    let _ = writeln!(out, "|---:|---|---:|---:|---:|---:|---:|---:|");
    for k in 0..=args.max_k as usize {
        for rs in &all {
            let r = &rs[k];
            let frac = if r.chains == 0 {
                "—".to_string()
            } else {
                format!(
                    "{} ({:.2} %)",
                    r.topology,
                    100.0 * r.topology as f64 / r.chains as f64
                )
            };
            let _ = writeln!(
                out,
                "| {} | {} | {} | {frac} | {} | {} | {} | {} |",
                r.k,
                r.precision,
                r.chains,
                sci(r.quantile(0.5)),
                sci(r.quantile(0.99)),
                sci(r.errors.last().copied()),
                bits_lost(r.errors.last().copied(), r.bits),
            );
        }
    }
    print!("{out}");
    if let Some(path) = &args.out {
        let (begin, end) = ("<!-- chain_table:begin -->", "<!-- chain_table:end -->");
        let text = match std::fs::read_to_string(path) {
            Ok(old) => match (old.find(begin), old.find(end)) {
                (Some(b), Some(e)) if b < e => {
                    format!("{}{begin}\n{out}{}", &old[..b], &old[e..])
                }
                _ => out.clone(),
            },
            Err(_) => out.clone(),
        };
        std::fs::write(path, text).unwrap_or_else(|e| {
            eprintln!("chain_table: {}: {e}", path.display());
            std::process::exit(2);
        });
        eprintln!("wrote {}", path.display());
    }
}
