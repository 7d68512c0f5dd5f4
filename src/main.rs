//! The `raycheck` command line (thin: parsing and printing; the work lives in the library).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use raycheck::geometry::{Ray, Vec3};
use raycheck::oracle::{exact_hit, ulp_error};
use raycheck::real::{Precision, Real};
use raycheck::shapes::{Formulation, Shape, Sphere};
use raycheck::with_real;

#[derive(Parser)]
#[command(name = "raycheck", version, about = "A ray tracer built to be checked")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The same ray against a sphere far from the origin, in every precision: each formulation's
    /// t, the exact t, and the error in ULPs.
    Demo {
        /// Distance of the sphere from the origin.
        #[arg(long, default_value_t = 1e5)]
        distance: f64,
        /// Precisions to run (f32, f64, mp:BITS).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "f32,f64,mp:64,mp:113,mp:256"
        )]
        precisions: Vec<Precision>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Demo {
            distance,
            precisions,
        } => demo(distance, &precisions),
    }
}

fn demo(distance: f64, precisions: &[Precision]) -> ExitCode {
    if !distance.is_finite() || distance.abs() > 1e30 {
        eprintln!("raycheck demo: --distance must be finite and at most 1e30, got {distance}");
        return ExitCode::from(2);
    }
    // A unit sphere `distance` away from a ray that starts at the origin and passes the centre at
    // 0.8 radii: the textbook discriminant b² − 4ac cancels badly (Haines et al., RTG ch. 7).
    let c = [distance, distance / 3.0, -distance / 7.0];
    let o = [0.0, 0.0, 0.0];
    let d = [c[0], c[1] + 0.8, c[2]];
    let shape = Shape::Sphere(Sphere::new(Vec3::from_f64(c), 1.0).expect("valid sphere"));
    let ray = Ray::from_f64(o, d);
    println!("sphere r = 1 at {c:?}; ray o = {o:?}, d = {d:?} (each rounded to the precision)");
    println!(
        "{:<18} {:<6} {:>26} {:>26} {:>12}",
        "formulation", "prec", "t", "exact t (rounded)", "error [ulp]"
    );
    for &p in precisions {
        with_real!(p, R => demo_rows::<R>(&shape, &ray));
    }
    ExitCode::SUCCESS
}

fn demo_rows<R: Real>(shape: &Shape<f64>, ray: &Ray<f64>) {
    let shape: Shape<R> = shape.cast();
    let ray: Ray<R> = ray.cast();
    let exact = exact_hit(&shape, &ray, &R::zero(), &R::infinity());
    for f in Formulation::ALL
        .into_iter()
        .filter(|f| f.kind() == shape.kind())
    {
        let hit = shape.intersect(f, &ray, &R::zero(), &R::infinity());
        let (t, exact_t, err) = match (&hit, &exact) {
            (Some(h), Some(e)) => (
                format!("{:.17e}", h.t.to_f64()),
                format!("{:.17e}", e.t.round::<R>().to_f64()),
                format!("{:.2}", ulp_error(&h.t, &e.t)),
            ),
            (Some(h), None) => (
                format!("{:.17e}", h.t.to_f64()),
                "miss".into(),
                "false hit".into(),
            ),
            (None, Some(e)) => (
                "miss".into(),
                format!("{:.17e}", e.t.round::<R>().to_f64()),
                "false miss".into(),
            ),
            (None, None) => ("miss".into(), "miss".into(), "-".into()),
        };
        println!(
            "{:<18} {:<6} {t:>26} {exact_t:>26} {err:>12}",
            f.name(),
            R::NAME
        );
    }
}
