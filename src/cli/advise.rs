//! `raycheck advise SCENE`: the cheapest precision × formulations × offset that renders the
//! scene with the ground truth's geometry, measured and verified (see [`crate::advise`] and
//! docs/advise.md).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Args, Parser};

use super::render::{resolve_options, RenderArgs};
use super::{load, CliError, CliResult};
use crate::advise::{
    advise, choice_flags, command_argv, fmt_ulps, ground_truth_precision, reasons, recheck,
    shell_line, Advice, Candidate, Metrics, Settings, Verification, DEFAULT_TOLERANCE_ULPS,
};
use crate::options::{IntegratorKind, RenderSettings};
use crate::real::Precision;
use crate::scene::{check_resolution, IntersectConfig, LoadedScene};
use crate::shapes::Formulation;

/// The measurement grid's width when `--size` is not given (the height keeps the scene's
/// aspect): small enough that advice on the example scenes takes well under a minute.
pub const DEFAULT_WIDTH: u32 = 32;

/// At most this many rows' reasons are printed (all are in the JSON).
const MAX_REASON_ROWS: usize = 20;

/// Arguments of `raycheck advise`.
#[derive(Args, Clone, Debug)]
pub struct AdviseArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Largest accepted `t` error (max and 99th percentile), in ULPs of each candidate's
    /// precision (default 4).
    #[arg(long, value_name = "ULPS", allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Also write the table, the choice and its command line as JSON to FILE (atomically).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// The measurement grid, e.g. `32x24` (default: 32 pixels wide, the scene's aspect); the
    /// verification renders twice as fine.
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Integrator of the timing renders and of the advised command (default: the scene's).
    #[arg(long)]
    pub integrator: Option<IntegratorKind>,
    /// Threads of the timing renders (time per ray is measured on them; default 1).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
}

/// Parses `WxH` (each in the scene's resolution range).
fn parse_size(s: &str) -> Result<(u32, u32), CliError> {
    let bad = |m: String| CliError::flag("--size", m);
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| bad(format!("`{s}` is not WxH (e.g. 32x24)")))?;
    let dim = |v: &str| -> Result<u32, CliError> {
        let n: u32 = v
            .trim()
            .parse()
            .map_err(|_| bad(format!("`{v}` in `{s}` is not a whole number")))?;
        check_resolution(n).map_err(bad)
    };
    Ok((dim(w)?, dim(h)?))
}

/// The default grid: [`DEFAULT_WIDTH`] (or the scene's width if smaller) wide, the scene's
/// aspect.
fn default_size(loaded: &LoadedScene) -> (u32, u32) {
    let (sw, sh) = (loaded.camera.width, loaded.camera.height);
    let w = DEFAULT_WIDTH.min(sw);
    // Step: the height that keeps the aspect, rounded to nearest, at least one pixel.
    let h = ((f64::from(w) * f64::from(sh) / f64::from(sw)).round() as u32).max(1);
    (w, h)
}

/// A parsed `raycheck render` command made ready to render exactly as `render::run` makes it:
/// the scene loaded and resized, the precision, formulations and options resolved.
fn prepare_render(args: &RenderArgs) -> Result<(LoadedScene, Candidate, Settings), CliError> {
    let mut loaded = load(args.scene.as_deref())?;
    for (name, v, slot) in [
        ("--width", args.width, &mut loaded.camera.width),
        ("--height", args.height, &mut loaded.camera.height),
    ] {
        if let Some(v) = v {
            *slot = check_resolution(v).map_err(|m| CliError::flag(name, m))?;
        }
    }
    let precision = args
        .precision
        .or(loaded.render.precision)
        .unwrap_or(Precision::F64);
    let front = RenderSettings {
        integrator: args.integrator,
        spp: args.spp,
        max_depth: args.max_depth,
        offset: args.offset,
        seed: Some(args.seed),
        bounces: args.bounces,
    };
    let options = resolve_options(&front, &loaded, false)?;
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
    let cand = Candidate {
        precision,
        config,
        offset: options.offset,
    };
    let settings = Settings {
        tolerance_ulps: DEFAULT_TOLERANCE_ULPS,
        options,
        threads: args.threads.unwrap_or(1),
    };
    Ok((loaded, cand, settings))
}

/// Verifies `cand`: its `raycheck render` command line (with a grid of `size` and one sample
/// per pixel appended), parsed back by the command-line parser, prepared as `render` prepares
/// it, then every property re-checked on that grid against a fresh ground truth.
fn verify(
    argv: Vec<String>,
    cand: &Candidate,
    size: (u32, u32),
    tolerance: f64,
) -> Result<Verification, String> {
    let mut argv = argv;
    for (f, v) in [
        ("--width", size.0.to_string()),
        ("--height", size.1.to_string()),
        ("--spp", "1".into()),
        ("--threads", "1".into()),
    ] {
        argv.push(f.into());
        argv.push(v);
    }
    let cli = super::Cli::try_parse_from(&argv).map_err(|e| e.to_string())?;
    let super::Command::Render(args) = &cli.command else {
        return Err("the advised command is not `render`".into());
    };
    let (loaded, parsed, mut settings) = prepare_render(args).map_err(|e| e.to_string())?;
    if parsed != *cand {
        return Err(format!(
            "the command line parses to {parsed:?}, not the measured {cand:?}"
        ));
    }
    settings.tolerance_ulps = tolerance;
    let metrics = recheck(&loaded, &parsed, &settings).map_err(|e| e.to_string())?;
    Ok(Verification {
        passed: metrics.passes(),
        width: size.0,
        height: size.1,
        argv,
        metrics,
        error: None,
    })
}

/// `raycheck advise`.
///
/// # Errors
/// A scene that does not load, a flag out of range, a JSON file that cannot be written.
pub fn run(args: &AdviseArgs) -> CliResult {
    let tolerance = args.tolerance.unwrap_or(DEFAULT_TOLERANCE_ULPS);
    if !tolerance.is_finite() || tolerance < 0.0 {
        return Err(CliError::flag(
            "--tolerance",
            format!("must be a finite number of ULPs ≥ 0, got {tolerance}"),
        ));
    }
    if args.threads == 0 {
        return Err(CliError::flag("--threads", "must be at least 1"));
    }
    if let Some(j) = &args.json {
        if j.is_dir() {
            return Err(CliError::file(j, "is a directory; --json needs a file"));
        }
    }
    let size = args.size.as_deref().map(parse_size).transpose()?;
    let mut loaded = load(Some(&args.scene))?;
    let (w, h) = size.unwrap_or_else(|| default_size(&loaded));
    loaded.camera.width = w;
    loaded.camera.height = h;
    let front = RenderSettings {
        integrator: args.integrator,
        spp: Some(1),
        seed: Some(0),
        ..RenderSettings::default()
    };
    let options = resolve_options(&front, &loaded, false)?;
    let settings = Settings {
        tolerance_ulps: tolerance,
        options,
        threads: args.threads,
    };
    let scene = args.scene.to_string_lossy().into_owned();
    let kinds = crate::advise::kinds_present(&loaded);
    let fine = (
        (2 * w).min(crate::scene::MAX_RESOLUTION),
        (2 * h).min(crate::scene::MAX_RESOLUTION),
    );
    let start = std::time::Instant::now();
    let mut check = |c: &Candidate| {
        let argv = command_argv(&scene, &choice_flags(c, &kinds, args.integrator));
        verify(argv, c, fine, tolerance)
    };
    let advice = advise(&loaded, &settings, &mut check)
        .map_err(|e| CliError::flag("--threads", e.to_string()))?;
    print_advice(
        &advice,
        &scene,
        args.integrator,
        start.elapsed().as_secs_f64(),
    );
    if let Some(path) = &args.json {
        write_json(path, &advice, &scene, args.integrator)?;
        say!("wrote {}", path.display());
    }
    Ok(if advice.choice.is_some() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Writes the JSON atomically (a temporary file renamed into place).
fn write_json(
    path: &Path,
    advice: &Advice,
    scene: &str,
    integrator: Option<IntegratorKind>,
) -> Result<(), CliError> {
    let json = serde_json::to_string_pretty(&advice.to_json(scene, integrator))
        .map_err(|e| CliError::file(path, e))?;
    crate::image::write_atomic(path, |w| {
        use std::io::Write as _;
        w.write_all(json.as_bytes())
            .and_then(|()| w.write_all(b"\n"))
            .map_err(|source| crate::image::ImageError::Io {
                path: path.to_path_buf(),
                source,
            })
    })?;
    Ok(())
}

/// A count and its rate (`0`, or `3 (0.12%)`).
fn rate(n: u64, of: u64) -> String {
    if n == 0 {
        "0".into()
    } else {
        format!("{n} ({:.2}%)", 100.0 * n as f64 / of.max(1) as f64)
    }
}

/// One table row's cells.
fn cells(advice: &Advice, i: usize) -> Vec<String> {
    let r = &advice.rows[i];
    let m: &Metrics = &r.metrics;
    let forms: Vec<String> = advice
        .kinds
        .iter()
        .map(|&k| {
            format!(
                "{}={}",
                crate::advise::kind_flag(k),
                crate::advise::method_name(crate::advise::formulation_of(&r.candidate.config, k))
            )
        })
        .collect();
    let verdict = if advice.choice == Some(i) {
        "CHOSEN".to_string()
    } else if m.passes() {
        match &r.verification {
            Some(v) if !v.passed => "pass; verify FAIL".into(),
            _ => "pass".into(),
        }
    } else {
        let mut props: Vec<&str> = m.findings.iter().map(|f| f.property.name()).collect();
        props.dedup();
        format!("FAIL: {}", props.join(", "))
    };
    vec![
        (i + 1).to_string(),
        r.candidate.precision.name(),
        forms.join(" "),
        r.candidate.offset.to_string(),
        format!("{:.1}", m.ns_per_ray),
        m.mask_mismatches.to_string(),
        m.shape_mismatches.to_string(),
        m.prim_mismatches.to_string(),
        fmt_ulps(m.t_max_ulps),
        fmt_ulps(m.t_p99_ulps),
        rate(m.shadow_self_hits, m.shadow_rays),
        rate(m.secondary_self_hits, m.secondary_rays),
        rate(m.leaks, m.leak_rays),
        verdict,
    ]
}

/// Prints the table, the reasons of the cheaper failures, the verification and the command.
fn print_advice(advice: &Advice, scene: &str, integrator: Option<IntegratorKind>, secs: f64) {
    say!(
        "advise {scene}: {}×{} pixel centres; ground truth {} aov (default formulations) + exact oracle t; tolerance {} ulp",
        advice.width,
        advice.height,
        ground_truth_precision(),
        fmt_ulps(advice.tolerance_ulps)
    );
    let meshes = if advice.closed_meshes.is_empty() {
        "none".to_string()
    } else {
        advice
            .closed_meshes
            .iter()
            .map(|s| format!("shapes[{s}]"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    say!(
        "closed meshes (leak rays): {meshes}; offsets {}",
        if advice.offsets_varied {
            "varied"
        } else {
            "not varied (the integrator spawns no shadow or secondary rays)"
        }
    );
    let header: Vec<String> = [
        "#",
        "precision",
        "formulations",
        "offset",
        "ns/ray",
        "mask",
        "shape",
        "prim",
        "t max",
        "t p99",
        "shadow self",
        "second. self",
        "leaks",
        "verdict",
    ]
    .map(String::from)
    .to_vec();
    let mut table = vec![header];
    table.extend((0..advice.rows.len()).map(|i| cells(advice, i)));
    let widths: Vec<usize> = (0..table[0].len())
        .map(|c| {
            table
                .iter()
                .map(|r| r[c].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    for row in &table {
        let line: Vec<String> = row
            .iter()
            .zip(&widths)
            .enumerate()
            .map(|(c, (v, w))| {
                let pad = w - v.chars().count();
                if c == row.len() - 1 {
                    v.clone()
                } else {
                    format!("{v}{}", " ".repeat(pad))
                }
            })
            .collect();
        say!("{}", line.join("  ").trim_end());
    }
    if !advice.skipped.is_empty() {
        let names: Vec<String> = advice.skipped.iter().map(|p| p.name()).collect();
        say!(
            "not explored beyond their base (base over {}× the choice's cost): {}",
            crate::advise::EXPLORE_FACTOR,
            names.join(", ")
        );
    }
    let cheaper = advice.choice.unwrap_or(advice.rows.len());
    if cheaper > 0 {
        say!(
            "why the {} failed:",
            if advice.choice.is_some() {
                "cheaper candidates"
            } else {
                "candidates"
            }
        );
    }
    for (i, r) in advice
        .rows
        .iter()
        .enumerate()
        .take(cheaper.min(MAX_REASON_ROWS))
    {
        let mut why = reasons(&r.metrics);
        if why.is_empty() && r.verification.is_none() {
            // Same precision and formulations as a row whose verification failed on geometry?
            let twin = advice.rows.iter().position(|o| {
                (o.candidate.precision, o.candidate.config)
                    == (r.candidate.precision, r.candidate.config)
                    && o.verification.as_ref().is_some_and(|v| {
                        !v.passed && v.metrics.findings.iter().any(|f| f.property.is_geometric())
                    })
            });
            why.push(match twin {
                Some(k) => format!(
                    "passes, but has the geometry of #{}, which failed verification",
                    k + 1
                ),
                None => {
                    let (p, q) = (
                        r.candidate.precision,
                        advice.choice.map(|c| advice.rows[c].candidate.precision),
                    );
                    let which = match q {
                        Some(q) if q.bits() < p.bits() => "which has fewer bits",
                        Some(q) if q.bits() == p.bits() && q.certified() != p.certified() => {
                            "which is the plain rung of the same bits"
                        }
                        _ => "which comes first in the fixed order of formulations and offsets",
                    };
                    format!("passes, but within the cost margin of the choice, {which}")
                }
            });
        }
        let mut lines: Vec<String> = why.iter().take(3).cloned().collect();
        if why.len() > 3 {
            lines.push(format!("(+{} more findings)", why.len() - 3));
        }
        if let Some(v) = r.verification.as_ref().filter(|v| !v.passed) {
            let vr = reasons(&v.metrics);
            let first = v.error.clone().or_else(|| vr.first().cloned());
            lines.push(format!(
                "passed at {}×{} but failed verification at {}×{}: {}",
                advice.width,
                advice.height,
                v.width,
                v.height,
                first.unwrap_or_default()
            ));
        }
        say!(
            "  #{} {}: {}",
            i + 1,
            r.candidate.precision,
            lines.join("; ")
        );
    }
    if cheaper > MAX_REASON_ROWS {
        say!(
            "  … and {} more (every candidate's reasons are in --json)",
            cheaper - MAX_REASON_ROWS
        );
    }
    if advice.choice.is_none() {
        // The least tolerance that would admit a candidate failing on t error alone.
        let near = advice
            .rows
            .iter()
            .enumerate()
            .filter(|(_, r)| {
                !r.metrics.findings.is_empty()
                    && r.metrics
                        .findings
                        .iter()
                        .all(|f| f.property == crate::advise::Property::TError)
                    && r.metrics.t_max_ulps.is_finite()
            })
            .min_by(|a, b| a.1.metrics.t_max_ulps.total_cmp(&b.1.metrics.t_max_ulps));
        if let Some((i, r)) = near {
            say!(
                "only t errors stop #{} ({}): --tolerance {} would admit it on this grid",
                i + 1,
                r.candidate.precision,
                fmt_ulps(r.metrics.t_max_ulps.ceil())
            );
        }
    }
    match advice.choice {
        Some(i) => {
            let r = &advice.rows[i];
            if let Some(v) = &r.verification {
                say!(
                    "verified: the command below, parsed back and rendered at {}×{}, passes every check again ({} rays, {:.1} ns/ray)",
                    v.width,
                    v.height,
                    v.metrics.rays,
                    v.metrics.ns_per_ray
                );
            }
            let flags = choice_flags(&r.candidate, &advice.kinds, integrator);
            say!("{}", shell_line(&command_argv(scene, &flags)));
        }
        None => say!("no candidate passes every check; nothing to advise"),
    }
    say!("advise took {secs:.1} s");
}
