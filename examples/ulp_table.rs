//! Prints the error table of the precision core: for each formulation × precision, the median,
//! p99 and max error of `t` in ULPs against the exact oracle, at unit scale and 1e5 from the
//! origin, plus the hit/miss disagreements; then the hard triangle cases (large, grazed and far
//! triangles: `probe::TriangleCase`) for every triangle formulation.
//!
//! ```text
//! cargo run --release --example ulp_table -- [--rays 100000] [--seed 1] \
//!     [--precisions f32,f64,mp:64,mp:113,mp:256] [--scales 1,1e5] [--triangle-cases-only]
//! ```

use std::time::Instant;

use raycheck::probe::survey::{markdown_table, survey, survey_triangle_cases};
use raycheck::real::Precision;
use raycheck::shapes::ShapeKind;

fn main() {
    let mut rays = 100_000u64;
    let mut seed = 1u64;
    let mut precisions = vec![
        Precision::F32,
        Precision::F64,
        Precision::Mp(64),
        Precision::Mp(113),
        Precision::Mp(256),
    ];
    let mut scales = vec![1.0, 1e5];
    let mut cases_only = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || {
            args.next()
                .unwrap_or_else(|| die(&format!("{a} needs a value")))
        };
        match a.as_str() {
            "--rays" => {
                rays = val()
                    .parse()
                    .unwrap_or_else(|_| die("--rays: not a number"))
            }
            "--seed" => {
                seed = val()
                    .parse()
                    .unwrap_or_else(|_| die("--seed: not a number"))
            }
            "--precisions" => {
                precisions = val()
                    .split(',')
                    .map(|p| Precision::parse(p).unwrap_or_else(|e| die(&e)))
                    .collect();
            }
            "--scales" => {
                scales = val()
                    .split(',')
                    .map(|s| s.parse().unwrap_or_else(|_| die("--scales: not a number")))
                    .collect();
            }
            "--triangle-cases-only" => cases_only = true,
            _ => die(&format!("unknown argument {a}")),
        }
    }
    let kinds = [
        ShapeKind::Sphere,
        ShapeKind::Plane,
        ShapeKind::Disc,
        ShapeKind::Triangle,
        ShapeKind::Quadric,
        ShapeKind::Box,
    ];
    let start = Instant::now();
    let mut rows = if cases_only {
        Vec::new()
    } else {
        survey(&kinds, &scales, &precisions, rays, seed)
    };
    rows.extend(survey_triangle_cases(&precisions, rays, seed));
    println!("{}", markdown_table(&rows));
    println!(
        "{rays} queries per shape kind and distance, seed {seed}, {:.1} s",
        start.elapsed().as_secs_f64()
    );
}

fn die(msg: &str) -> ! {
    eprintln!("ulp_table: {msg}");
    std::process::exit(2);
}
