//! The `raycheck` command line (thin: parsing and printing; the work lives in the library).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};

use raycheck::geometry::{Ray, Vec3};
use raycheck::offset::OffsetStrategy;
use raycheck::options::RenderSettings;
use raycheck::oracle::{exact_hit, ulp_error};
use raycheck::real::{Precision, Real};
use raycheck::render::{render_loaded, IntegratorKind, JobResult, RenderOptions};
use raycheck::scene::{load_scene, parse_scene, IntersectConfig, LoadedScene};
use raycheck::shapes::{
    DiscMethod, Formulation, PlaneMethod, QuadricMethod, Shape, ShapeKind, Sphere, SphereMethod,
    TriangleMethod,
};
use raycheck::with_real;

/// `println!` that ignores a closed stdout (`raycheck … | head -1`) instead of panicking.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}

/// The scene embedded in the binary: the lecture's slide-19 scene.
const DEFAULT_SCENE: &str = include_str!("../scenes/slide19.toml");
const DEFAULT_SCENE_NAME: &str = "<embedded default: scenes/slide19.toml>";

#[derive(Parser)]
#[command(name = "raycheck", version, about = "A ray tracer built to be checked")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the embedded default when SCENE is omitted).
    Render(RenderArgs),
    /// Compare two images (EXR or PNG): pixel metrics, FLIP, Z-test, AOV metrics, idiff-style
    /// thresholds; exit 0 on PASS/WARN, 1 on FAIL, 2 on bad input.
    Compare(raycheck::metrics::cli::CompareArgs),
    /// Precision experiments at a chosen size: leak rate, re-hit rate, ULP error of t, bound
    /// violations and ns per test, per intersector × precision × offset.
    Probe(raycheck::probe::cli::ProbeArgs),
    /// Run the regression suite of a manifest: render each scene in each listed precision,
    /// compare with each reference, print PASS/WARN/FAIL; exit 1 when anything fails.
    Regress(RegressArgs),
    /// The precision demo: one grazing ray against a far sphere in every precision (t, exact t,
    /// ULP error), then the default scene rendered and checked: f32 against MPFR AOVs and the
    /// self-intersection rate of each offset strategy.
    Demo {
        /// Distance of the sphere from the origin.
        #[arg(long, default_value_t = 1e5)]
        distance: f64,
        /// Precisions of the single-ray table (f32, f64, mp:BITS).
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "f32,f64,mp:64,mp:113,mp:256"
        )]
        precisions: Vec<Precision>,
        /// Where to write the demo images.
        #[arg(long, default_value = "reports/demo")]
        out_dir: PathBuf,
    },
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (TOML); omitted: the embedded default scene.
    scene: Option<PathBuf>,
    /// Output image: `.exr` (linear f32, all channels), `.npz` (NumPy, one float64 array per
    /// channel: the render's full precision) or `.png` (sRGB colour); default
    /// `<scene>_<integrator>_<precision>.exr`; a PNG preview goes beside colour EXR/NPZ renders.
    #[arg(short, long)]
    output: Option<PathBuf>,
    // Help generated from the precision list: "Precision: f32, f64 or mp:BITS (BITS one of …)."
    #[arg(long, help = format!("Precision: {}", Precision::CHOICES))]
    precision: Option<Precision>,
    /// Integrator: whitted, aov, direct or path.
    #[arg(long)]
    integrator: Option<IntegratorKind>,
    /// Offset strategy for secondary rays: none, epsilon[:E], scaled, error-bound, int-offset,
    /// skip-self.
    #[arg(long)]
    offset: Option<OffsetStrategy>,
    /// Samples per pixel (1 = exact pixel centres).
    #[arg(long)]
    spp: Option<u32>,
    /// Maximum depth: Whitted bounces (default 8); path vertices as Mitsuba's `max_depth`
    /// (default −1 = unlimited; 2 = direct light only).
    #[arg(long, allow_negative_numbers = true)]
    max_depth: Option<i64>,
    /// aov only: the AOVs of the hit after exactly K specular interactions (mirror reflection,
    /// glass refraction, reflection under total internal reflection); mask 0 where the chain
    /// escapes or meets a non-specular surface first. Default 0 (the camera ray's hit).
    #[arg(long, value_name = "K")]
    bounces: Option<u32>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Override the image width.
    #[arg(long)]
    width: Option<u32>,
    /// Override the image height.
    #[arg(long)]
    height: Option<u32>,
    /// Seed of the per-pixel random numbers.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    // The formulation helps name the methods from their enums (clap `ValueEnum` names).
    #[arg(long, value_parser = parse_sphere, help = method_help(ShapeKind::Sphere,
        "(default: the scene's `[render] formulations`, else haines)"))]
    sphere: Option<SphereMethod>,
    #[arg(long, value_parser = parse_triangle, help = method_help(ShapeKind::Triangle,
        "(default: the scene's, else watertight)"))]
    triangle: Option<TriangleMethod>,
    #[arg(long, value_parser = parse_plane, help = method_help(ShapeKind::Plane,
        "(default: the scene's, else point-normal)"))]
    plane: Option<PlaneMethod>,
    #[arg(long, value_parser = parse_disc, help = method_help(ShapeKind::Disc,
        "(default: the scene's, else point-normal)"))]
    disc: Option<DiscMethod>,
    /// Quadric formulation: clipped (world-space coefficients), object (the ray translated to
    /// the quadric's origin) (default: the scene's, else object).
    #[arg(long, value_parser = parse_quadric)]
    quadric: Option<QuadricMethod>,
}

#[derive(Args)]
struct RegressArgs {
    /// The manifest.
    #[arg(default_value = "reference/manifest.toml")]
    manifest: PathBuf,
    /// Run only partition `i/n` (1-based i), by test index.
    #[arg(long, value_parser = parse_partition)]
    partition: Option<(usize, usize)>,
    /// Run only tests whose name contains this.
    #[arg(long)]
    filter: Option<String>,
    /// (Re)write raycheck's own baselines (files under `baselines/`) instead of checking them;
    /// Mitsuba and Embree references are never written. Refused — nothing written, the failing
    /// checks named — when a check against an external reference fails in the same run.
    #[arg(long)]
    bless: bool,
    /// Where failure images and `summary.json` go.
    #[arg(long, default_value = "reports/regress")]
    out_dir: PathBuf,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

fn parse_partition(s: &str) -> Result<(usize, usize), String> {
    let err = || format!("--partition: expected i/n with 1 ≤ i ≤ n, got `{s}`");
    let (i, n) = s.split_once('/').ok_or_else(err)?;
    let (i, n): (usize, usize) = (i.parse().map_err(|_| err())?, n.parse().map_err(|_| err())?);
    if i == 0 || n == 0 || i > n {
        return Err(err());
    }
    Ok((i - 1, n))
}

fn cmd_regress(args: &RegressArgs) -> Result<ExitCode, String> {
    let opts = raycheck::regress::RunOptions {
        filter: args.filter.clone(),
        partition: args.partition,
        bless: args.bless,
        out_dir: Some(args.out_dir.clone()),
        perturbation: None,
    };
    let start = std::time::Instant::now();
    let results = run_with_threads(args.threads, || {
        raycheck::regress::run(&args.manifest, &opts)
    })?
    .map_err(|e| e.to_string())?;
    say!(
        "{}",
        raycheck::regress::table(&results).trim_end_matches('\n')
    );
    let summary = args.out_dir.join("summary.json");
    raycheck::regress::write_summary(&summary, &results).map_err(|e| e.to_string())?;
    say!(
        "wrote {} ({:.1} s)",
        summary.display(),
        start.elapsed().as_secs_f64()
    );
    if results.is_empty() {
        return Err("no test matched".into());
    }
    let failed = results
        .iter()
        .any(|r| r.verdict == raycheck::regress::Verdict::Fail);
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The help of a `--sphere`-style flag: "Sphere formulation: algebraic, geometric, haines
/// {tail}" (clap drops a doc help's final period; so does this), the names from the method enum.
fn method_help(kind: ShapeKind, tail: &str) -> String {
    let names = Formulation::method_names(kind).join(", ");
    let kind = format!("{kind:?}");
    format!("{kind} formulation: {names} {tail}")
}

/// A formulation of primitive `kind` given by its short name (`haines` for `sphere/haines`);
/// the error lists the names that kind has.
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => cmd_render(&args),
        Command::Compare(args) => return raycheck::metrics::cli::run_compare(&args),
        Command::Regress(args) => cmd_regress(&args),
        Command::Probe(args) => return raycheck::probe::cli::run_probe(&args),
        Command::Demo {
            distance,
            precisions,
            out_dir,
        } => cmd_demo(distance, &precisions, &out_dir),
    };
    match result {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("raycheck: error: {msg}");
            ExitCode::from(2)
        }
    }
}

/// Loads the scene argument, or the embedded default.
fn load(scene: Option<&Path>) -> Result<LoadedScene, String> {
    let loaded = match scene {
        Some(p) => load_scene(p),
        None => parse_scene(DEFAULT_SCENE, Path::new(DEFAULT_SCENE_NAME)),
    }
    .map_err(|e| e.to_string())?;
    for w in &loaded.warnings {
        eprintln!("raycheck: warning: {w}");
    }
    Ok(loaded)
}

fn cmd_render(args: &RenderArgs) -> Result<ExitCode, String> {
    let mut loaded = load(args.scene.as_deref())?;
    let d = loaded.render.clone();
    for (name, v, slot) in [
        ("--width", args.width, &mut loaded.camera.width),
        ("--height", args.height, &mut loaded.camera.height),
    ] {
        if let Some(v) = v {
            *slot = raycheck::scene::check_resolution(v).map_err(|m| format!("{name}: {m}"))?;
        }
    }
    let precision = args.precision.or(d.precision).unwrap_or(Precision::F64);
    if let Some(k) = args.bounces {
        raycheck::scene::check_bounces(k).map_err(|m| format!("--bounces: {m}"))?;
    }
    // Step: the one resolution (command line over the scene's `[render]` over the defaults),
    // shared with `regress`; its errors name the setting, here as the flag.
    let front = RenderSettings {
        integrator: args.integrator,
        spp: args.spp,
        max_depth: args.max_depth,
        offset: args.offset,
        seed: Some(args.seed),
        bounces: args.bounces,
    };
    let options = RenderOptions::resolve(
        &front,
        &d.settings(),
        std::io::IsTerminal::is_terminal(&std::io::stderr()),
    )
    .map_err(|e| format!("--{}: {}", e.field.replace('_', "-"), e.message))?;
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
    for w in written {
        say!("wrote {}", w.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Runs `f` on a rayon pool of `threads` workers (default: all cores).
fn run_with_threads<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> T + Send,
) -> Result<T, String> {
    match threads {
        None => Ok(f()),
        Some(0) => Err("--threads: must be at least 1".into()),
        Some(n) => {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| format!("--threads: {e}"))?;
            Ok(pool.install(f))
        }
    }
}

/// Writes the image (EXR, NPZ or PNG by extension; a PNG preview beside a colour EXR/NPZ).
fn write_image(
    out: &Path,
    job: &JobResult,
    integrator: IntegratorKind,
) -> Result<Vec<PathBuf>, String> {
    let img = &job.output.image;
    let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("");
    let mut written = Vec::new();
    match ext {
        "png" => {
            if img.rgb().is_none() {
                return Err(format!(
                    "{}: PNG needs a colour render; write the AOVs as .exr or .npz",
                    out.display()
                ));
            }
            raycheck::image::write_png(out, img, 0.0).map_err(|e| e.to_string())?;
            written.push(out.to_path_buf());
        }
        "exr" | "npz" => {
            raycheck::image::write_image(out, img).map_err(|e| e.to_string())?;
            written.push(out.to_path_buf());
            if integrator != IntegratorKind::Aov {
                let png = out.with_extension("png");
                raycheck::image::write_png(&png, img, 0.0).map_err(|e| e.to_string())?;
                written.push(png);
            }
        }
        _ => {
            return Err(format!(
                "{}: output must end in .exr, .npz or .png",
                out.display()
            ))
        }
    }
    Ok(written)
}

/// The one-line summary: resolution, precision, rays traced, rays/s, wall time.
fn summary(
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
        s.rays() as f64 / secs.max(1e-9) / 1e6,
        secs
    )
}

fn cmd_demo(distance: f64, precisions: &[Precision], out_dir: &Path) -> Result<ExitCode, String> {
    if !distance.is_finite() || distance.abs() > 1e30 {
        return Err(format!(
            "--distance must be finite and at most 1e30, got {distance}"
        ));
    }
    // Part 1: a unit sphere `distance` away from a ray that starts at the origin and passes the
    // centre at 0.8 radii: the textbook discriminant b² − 4ac cancels badly (Haines et al.).
    let c = [distance, distance / 3.0, -distance / 7.0];
    let o = [0.0, 0.0, 0.0];
    let d = [c[0], c[1] + 0.8, c[2]];
    let shape = Shape::Sphere(Sphere::new(Vec3::from_f64(c), 1.0).expect("valid sphere"));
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
    for &p in precisions {
        with_real!(p, R => demo_rows::<R>(&shape, &ray));
    }
    // Part 2: the default scene, rendered and checked.
    let loaded = load(None)?;
    say!("\n== the default scene (slide 19) ==");
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let whitted = RenderOptions::default();
    let job = render_loaded(
        &loaded,
        Precision::F64,
        IntersectConfig::default(),
        &whitted,
    );
    say!("{}", summary(&loaded, Precision::F64, &whitted, &job));
    for w in write_image(
        &out_dir.join("slide19_whitted_f64.exr"),
        &job,
        IntegratorKind::Whitted,
    )? {
        say!("wrote {}", w.display());
    }
    // Geometric check: f32 and f64 AOVs against MPFR (113 bits) at the same pixel centres.
    let aov = RenderOptions {
        integrator: IntegratorKind::Aov,
        ..RenderOptions::default()
    };
    let reference = render_loaded(
        &loaded,
        Precision::Mp(113),
        IntersectConfig::default(),
        &aov,
    );
    for p in [Precision::F32, Precision::F64] {
        let got = render_loaded(&loaded, p, IntersectConfig::default(), &aov);
        let (mism, max_rel) = aov_diff(&got, &reference);
        say!("aov {p} vs mp113: {mism} mask/shape mismatches, max relative t error {max_rel:.2e}");
    }
    // Acne check: shadow rays hitting their own primitive, per offset strategy, in f32.
    for off in OffsetStrategy::ALL {
        let o = RenderOptions {
            offset: off,
            ..RenderOptions::default()
        };
        let job = render_loaded(&loaded, Precision::F32, IntersectConfig::default(), &o);
        say!(
            "f32 whitted offset={off:<12} shadow self-hits {:>8.4}% of {} shadow rays",
            100.0 * job.output.stats.self_hit_fraction(),
            job.output.stats.shadow_rays
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Mask/shape mismatches and the largest relative `t` difference between two AOV renders.
fn aov_diff(a: &JobResult, b: &JobResult) -> (usize, f64) {
    let (ia, ib) = (&a.output.image, &b.output.image);
    let ch = |img: &raycheck::image::Image, n: &str| img.channel(n).expect("aov channel").to_vec();
    let (ma, mb, sa, sb, ta, tb) = (
        ch(ia, "mask"),
        ch(ib, "mask"),
        ch(ia, "shape"),
        ch(ib, "shape"),
        ch(ia, "t"),
        ch(ib, "t"),
    );
    let mut mism = 0;
    let mut max_rel = 0f64;
    for i in 0..ma.len() {
        if ma[i] != mb[i] || sa[i] != sb[i] {
            mism += 1;
        } else if mb[i] > 0.0 {
            max_rel = max_rel.max((ta[i] - tb[i]).abs() / tb[i]);
        }
    }
    (mism, max_rel)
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
        say!(
            "{:<18} {:<6} {t:>26} {exact_t:>26} {err:>12}",
            f.name(),
            R::NAME
        );
    }
}
