//! `raycheck demo`: one grazing ray against a far sphere in every formulation and precision,
//! then the default scene rendered and checked (f32/f64 AOVs against MPFR, shadow self-hits per
//! offset strategy).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::render::{resolve_options, summary, write_image};
use super::{load, CliError, CliResult};
use crate::geometry::{Ray, Vec3};
use crate::metrics::aov::aov_diff;
use crate::offset::OffsetStrategy;
use crate::options::RenderSettings;
use crate::oracle::{exact_hit, ulp_error};
use crate::real::{Precision, Real};
use crate::render::{render_loaded, IntegratorKind};
use crate::scene::IntersectConfig;
use crate::shapes::{Formulation, Shape, Sphere};
use crate::with_real;

/// Arguments of `raycheck demo`.
#[derive(Args, Clone, Debug)]
pub struct DemoArgs {
    /// Distance of the sphere from the origin.
    #[arg(long, default_value_t = 1e5)]
    pub distance: f64,
    /// Precisions of the single-ray table (f32, f64, mp:BITS).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "f32,f64,mp:64,mp:113,mp:256"
    )]
    pub precisions: Vec<Precision>,
    /// Where to write the demo images.
    #[arg(long, default_value = "reports/demo")]
    pub out_dir: PathBuf,
}

/// `raycheck demo`.
///
/// # Errors
/// A distance that is not finite or over 1e30, an output directory or image that cannot be
/// written.
pub fn run(args: &DemoArgs) -> CliResult {
    let distance = args.distance;
    if !distance.is_finite() || distance.abs() > 1e30 {
        return Err(CliError::flag(
            "--distance",
            format!("must be finite and at most 1e30, got {distance}"),
        ));
    }
    // Part 1: a unit sphere `distance` away from a ray that starts at the origin and passes the
    // centre at 0.8 radii: the textbook discriminant b² − 4ac cancels badly (Haines et al.).
    let c = [distance, distance / 3.0, -distance / 7.0];
    let o = [0.0, 0.0, 0.0];
    let d = [c[0], c[1] + 0.8, c[2]];
    let sphere = Sphere::new(Vec3::from_f64(c), 1.0)
        .map_err(|e| CliError::flag("--distance", e.to_string()))?;
    let shape = Shape::Sphere(sphere);
    let ray = Ray::from_f64(o, d);
    say!("== one ray, every formulation and precision ==");
    say!("sphere r = 1 at {c:?}; ray o = {o:?}, d = {d:?} (each rounded to the precision)");
    say!(
        "{:<18} {:<6} {:>26} {:>26} {:>12}",
        "formulation",
        "prec",
        "t",
        "exact t (rounded)",
        "error [ulp]"
    );
    for &p in &args.precisions {
        with_real!(p, R => demo_rows::<R>(&shape, &ray));
    }
    // Part 2: the default scene, rendered and checked, its options from the one resolution
    // (`RenderOptions::resolve`, as render and regress), the demo giving only what it varies.
    let loaded = load(None)?;
    let options = |front: RenderSettings| resolve_options(&front, &loaded, false);
    let config = IntersectConfig::for_scene(&loaded);
    say!("\n== the default scene (slide 19) ==");
    std::fs::create_dir_all(&args.out_dir).map_err(|e| CliError::file(&args.out_dir, e))?;
    let whitted = options(RenderSettings {
        integrator: Some(IntegratorKind::Whitted),
        ..RenderSettings::default()
    })?;
    let job = render_loaded(&loaded, Precision::F64, config, &whitted);
    say!("{}", summary(&loaded, Precision::F64, &whitted, &job));
    let out = args.out_dir.join("slide19_whitted_f64.exr");
    for w in write_image(&out, &job, whitted.integrator)? {
        say!("wrote {}", w.display());
    }
    // Geometric check: f32 and f64 AOVs against MPFR (113 bits) at the same pixel centres.
    let aov = options(RenderSettings {
        integrator: Some(IntegratorKind::Aov),
        ..RenderSettings::default()
    })?;
    let reference = render_loaded(&loaded, Precision::Mp(113), config, &aov);
    for p in [Precision::F32, Precision::F64] {
        let got = render_loaded(&loaded, p, config, &aov);
        let (mism, max_rel) = aov_diff(&got.output.image, &reference.output.image)
            .map_err(|e| CliError::Input(format!("aov {p} vs mp113: {e}")))?;
        say!("aov {p} vs mp113: {mism} mask/shape mismatches, max relative t error {max_rel:.2e}");
    }
    // Acne check: shadow rays hitting their own primitive, per offset strategy, in f32.
    for off in OffsetStrategy::ALL {
        let o = options(RenderSettings {
            integrator: Some(IntegratorKind::Whitted),
            offset: Some(off),
            ..RenderSettings::default()
        })?;
        let job = render_loaded(&loaded, Precision::F32, config, &o);
        say!(
            "f32 whitted offset={off:<12} shadow self-hits {:>8.4}% of {} shadow rays",
            100.0 * job.output.stats.self_hit_fraction(),
            job.output.stats.shadow_rays
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The single-ray table's rows for precision `R`: every formulation of the shape, its `t`, the
/// exact `t` rounded to `R`, and the error in ULPs of `R`.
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
        say!(
            "{:<18} {:<6} {t:>26} {exact_t:>26} {err:>12}",
            f.name(),
            R::NAME
        );
    }
}
