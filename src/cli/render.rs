//! `raycheck render`: one scene, one precision, one integrator; writes the image and prints a
//! one-line summary.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

use super::{load, run_with_threads, CliError, CliResult};
use crate::offset::OffsetStrategy;
use crate::options::RenderSettings;
use crate::real::Precision;
use crate::render::{render_loaded, IntegratorKind, JobResult, RenderOptions};
use crate::scene::{IntersectConfig, LoadedScene};
use crate::shapes::{
    DiscMethod, Formulation, PlaneMethod, QuadricMethod, ShapeKind, SphereMethod, TriangleMethod,
};

/// Arguments of `raycheck render`.
#[derive(Args, Clone, Debug)]
pub struct RenderArgs {
    /// Scene file (TOML); omitted: the embedded default scene.
    pub scene: Option<PathBuf>,
    /// Output image: `.exr` (linear f32, all channels), `.npz` (NumPy, one float64 array per
    /// channel: the render's full precision) or `.png` (sRGB colour); default
    /// `<scene>_<integrator>_<precision>.exr`; a PNG preview goes beside colour EXR/NPZ renders.
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    // Help generated from the precision list: "Precision: f32, f64 or mp:BITS (BITS one of …)."
    #[arg(long, help = format!("Precision: {}", Precision::CHOICES))]
    pub precision: Option<Precision>,
    // Help generated from the integrator list: "Integrator: whitted, aov, direct or path".
    #[arg(long, help = format!("Integrator: {}", IntegratorKind::choices()))]
    pub integrator: Option<IntegratorKind>,
    /// Offset strategy for secondary rays: none, epsilon (or epsilon:E, E the distance),
    /// scaled, error-bound, int-offset, skip-self.
    #[arg(long)]
    pub offset: Option<OffsetStrategy>,
    /// Samples per pixel (1 = exact pixel centres).
    #[arg(long)]
    pub spp: Option<u32>,
    /// Maximum depth: Whitted bounces (default 8); path vertices as Mitsuba's `max_depth`
    /// (default −1 = unlimited; 2 = direct light only).
    #[arg(long, allow_negative_numbers = true)]
    pub max_depth: Option<i64>,
    /// aov only: the AOVs of the hit after exactly K specular interactions (mirror reflection,
    /// glass refraction, reflection under total internal reflection); mask 0 where the chain
    /// escapes or meets a non-specular surface first. Default 0 (the camera ray's hit).
    #[arg(long, value_name = "K")]
    pub bounces: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Override the image width.
    #[arg(long)]
    pub width: Option<u32>,
    /// Override the image height.
    #[arg(long)]
    pub height: Option<u32>,
    /// Seed of the per-pixel random numbers.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    // The formulation helps name the methods from their enums (clap `ValueEnum` names).
    #[arg(long, value_parser = parse_sphere, help = method_help(ShapeKind::Sphere,
        "(default: the scene's `[render] formulations`, else haines)"))]
    pub sphere: Option<SphereMethod>,
    #[arg(long, value_parser = parse_triangle, help = method_help(ShapeKind::Triangle,
        "(default: the scene's, else watertight)"))]
    pub triangle: Option<TriangleMethod>,
    #[arg(long, value_parser = parse_plane, help = method_help(ShapeKind::Plane,
        "(default: the scene's, else point-normal)"))]
    pub plane: Option<PlaneMethod>,
    #[arg(long, value_parser = parse_disc, help = method_help(ShapeKind::Disc,
        "(default: the scene's, else point-normal)"))]
    pub disc: Option<DiscMethod>,
    /// Quadric formulation: clipped (world-space coefficients), object (the ray translated to
    /// the quadric's origin) (default: the scene's, else object).
    #[arg(long, value_parser = parse_quadric)]
    pub quadric: Option<QuadricMethod>,
}

/// The help of a `--sphere`-style flag: "Sphere formulation: algebraic, geometric, haines
/// {tail}" (clap drops a doc help's final period; so does this), the names from the method enum.
fn method_help(kind: ShapeKind, tail: &str) -> String {
    let names = Formulation::method_names(kind).join(", ");
    let kind = format!("{kind:?}");
    format!("{kind} formulation: {names} {tail}")
}

/// A formulation of primitive `kind` given by its short name (`haines` for `sphere/haines`);
/// the error lists the names that kind has. (`String` errors: clap's value-parser contract.)
fn parse_method<T>(kind: &str, s: &str, pick: fn(Formulation) -> Option<T>) -> Result<T, String> {
    format!("{kind}/{s}")
        .parse::<Formulation>()
        .ok()
        .and_then(pick)
        .ok_or_else(|| {
            let names: Vec<&str> = Formulation::ALL
                .iter()
                .filter(|f| pick(**f).is_some())
                .map(|f| &f.name()[kind.len() + 1..])
                .collect();
            format!(
                "unknown {kind} formulation `{s}`; expected one of: {}",
                names.join(", ")
            )
        })
}

fn parse_sphere(s: &str) -> Result<SphereMethod, String> {
    parse_method("sphere", s, |f| match f {
        Formulation::Sphere(m) => Some(m),
        _ => None,
    })
}

fn parse_triangle(s: &str) -> Result<TriangleMethod, String> {
    parse_method("triangle", s, |f| match f {
        Formulation::Triangle(m) => Some(m),
        _ => None,
    })
}

fn parse_plane(s: &str) -> Result<PlaneMethod, String> {
    parse_method("plane", s, |f| match f {
        Formulation::Plane(m) => Some(m),
        _ => None,
    })
}

fn parse_disc(s: &str) -> Result<DiscMethod, String> {
    parse_method("disc", s, |f| match f {
        Formulation::Disc(m) => Some(m),
        _ => None,
    })
}

fn parse_quadric(s: &str) -> Result<QuadricMethod, String> {
    parse_method("quadric", s, |f| match f {
        Formulation::Quadric(m) => Some(m),
        _ => None,
    })
}

/// The render options of a front end's settings over the scene's `[render]` defaults: the one
/// resolution ([`RenderOptions::resolve`]), its errors named as the flag.
///
/// # Errors
/// [`CliError::Flag`] naming the setting as its flag (`--max-depth`).
pub fn resolve_options(
    front: &RenderSettings,
    loaded: &LoadedScene,
    progress: bool,
) -> Result<RenderOptions, CliError> {
    RenderOptions::resolve(front, &loaded.render.settings(), progress)
        .map_err(|e| CliError::flag(format!("--{}", e.field.replace('_', "-")), e.message))
}

/// `raycheck render`.
///
/// # Errors
/// A scene that does not load, a flag out of range, an output that cannot be written.
pub fn run(args: &RenderArgs) -> CliResult {
    let mut loaded = load(args.scene.as_deref())?;
    let d = loaded.render.clone();
    for (name, v, slot) in [
        ("--width", args.width, &mut loaded.camera.width),
        ("--height", args.height, &mut loaded.camera.height),
    ] {
        if let Some(v) = v {
            *slot = crate::scene::check_resolution(v).map_err(|m| CliError::flag(name, m))?;
        }
    }
    let precision = args.precision.or(d.precision).unwrap_or(Precision::F64);
    if let Some(k) = args.bounces {
        crate::scene::check_bounces(k).map_err(|m| CliError::flag("--bounces", m))?;
    }
    // Step: the one resolution (command line over the scene's `[render]` over the defaults),
    // shared with `regress` and `demo`; its errors name the setting, here as the flag.
    let front = RenderSettings {
        integrator: args.integrator,
        spp: args.spp,
        max_depth: args.max_depth,
        offset: args.offset,
        seed: Some(args.seed),
        bounces: args.bounces,
    };
    let options = resolve_options(
        &front,
        &loaded,
        std::io::IsTerminal::is_terminal(&std::io::stderr()),
    )?;
    // Formulations: the command line over the scene's `[render] formulations` over the defaults.
    let cli = [
        args.sphere.map(Formulation::Sphere),
        args.triangle.map(Formulation::Triangle),
        args.plane.map(Formulation::Plane),
        args.disc.map(Formulation::Disc),
        args.quadric.map(Formulation::Quadric),
    ];
    let config = cli
        .into_iter()
        .flatten()
        .fold(IntersectConfig::for_scene(&loaded), IntersectConfig::with);
    let job = run_with_threads(args.threads, || {
        render_loaded(&loaded, precision, config, &options)
    })?;
    for w in &job.warnings {
        eprintln!("raycheck: warning: {w}");
    }
    let stem = args.scene.as_deref().and_then(Path::file_stem).map_or_else(
        || "default".to_string(),
        |s| s.to_string_lossy().into_owned(),
    );
    let out = args.output.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "{stem}_{}_{}.exr",
            options.integrator,
            precision.name()
        ))
    });
    let written = write_image(&out, &job, options.integrator)?;
    say!("{}", summary(&loaded, precision, &options, &job));
    if let Some(f) = &job.fallbacks {
        for line in f.summary() {
            say!("certified decisions, {line}");
        }
    }
    for w in written {
        say!("wrote {}", w.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes the image (EXR, NPZ or PNG by extension; a PNG preview beside a colour EXR/NPZ) and
/// returns the files written.
///
/// # Errors
/// An extension other than `.exr`, `.npz`, `.png`; a PNG of an AOV render; a write that fails.
pub fn write_image(
    out: &Path,
    job: &JobResult,
    integrator: IntegratorKind,
) -> Result<Vec<PathBuf>, CliError> {
    let img = &job.output.image;
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("");
    let mut written = Vec::new();
    match ext {
        "png" => {
            if img.rgb().is_none() {
                return Err(CliError::file(
                    out,
                    "PNG needs a colour render; write the AOVs as .exr or .npz",
                ));
            }
            crate::image::write_png(out, img, 0.0)?;
            written.push(out.to_path_buf());
        }
        "exr" | "npz" => {
            crate::image::write_image(out, img)?;
            written.push(out.to_path_buf());
            if integrator != IntegratorKind::Aov {
                let png = out.with_extension("png");
                crate::image::write_png(&png, img, 0.0)?;
                written.push(png);
            }
        }
        _ => return Err(CliError::file(out, "output must end in .exr, .npz or .png")),
    }
    Ok(written)
}

/// The one-line summary: resolution, precision, rays traced, rays/s, wall time.
#[must_use]
pub fn summary(
    loaded: &LoadedScene,
    precision: Precision,
    o: &RenderOptions,
    job: &JobResult,
) -> String {
    let s = &job.output.stats;
    let secs = s.wall.as_secs_f64();
    format!(
        "{}×{} {} {}{} spp={} offset={}: {} prims (build {:.1} ms); {} rays ({} primary, {} secondary, {} shadow; shadow self-hits {:.4}%), {:.3} Mrays/s, {:.3} s",
        loaded.camera.width,
        loaded.camera.height,
        precision,
        o.integrator,
        if o.integrator == IntegratorKind::Aov && o.bounces > 0 {
            format!(" bounces={}", o.bounces)
        } else {
            String::new()
        },
        o.spp,
        o.offset,
        job.primitives,
        job.build.as_secs_f64() * 1e3,
        s.rays(),
        s.primary_rays,
        s.secondary_rays,
        s.shadow_rays,
        100.0 * s.self_hit_fraction(),
        // Step: rays per second over a wall time floored at 1 ns (a 1-pixel render can take
        // "0 s"), so the rate stays finite.
        s.rays() as f64 / secs.max(1e-9) / 1e6,
        secs
    )
}
