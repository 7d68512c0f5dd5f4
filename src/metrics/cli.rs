//! The `raycheck compare` front end: load two images (EXR, NPZ or PNG), compute the metrics that
//! apply, print a table, optionally write a heatmap and a JSON report, and turn the verdict into
//! an exit code (0 PASS/WARN, 1 FAIL, 2 bad input).
//!
//! The comparison runs at the coarser precision of the two inputs: two `.npz` files in f64;
//! as soon as one is an `.exr` or `.png` (f32), both are rounded to f32 first.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;

use super::aov::{has_aov_channels, silhouette_mask, t_ulp_map, AovMetrics};
use super::engine::{compute, Metrics, Pair, PixelParams, Request, ZVariance};
use super::flip::{flip_ldr, FlipResult, DEFAULT_PPD};
use super::heatmap::{write_heatmap, HeatmapScale};
use super::idiff::{IdiffResult, IdiffThresholds};
use super::pixel::{abs_diff_map, PixelMetrics, DEFAULT_PEAK, RELMSE_EPSILON};
use super::stats::Distribution;
use super::ztest::{ZTestOptions, ZTestResult};
use super::{default_channels, paired_channels, MetricError, Side, Verdict};
use crate::image::{read_image, write_atomic, Image, ImageError, Storage};

/// A metric `raycheck compare` can compute.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
pub enum MetricName {
    /// Every metric that applies to the inputs (the default).
    All,
    /// Mean squared error.
    Mse,
    /// Root mean squared error.
    Rmse,
    /// Relative MSE, `(a − b)²/(b² + ε)`.
    Relmse,
    /// Peak signal-to-noise ratio.
    Psnr,
    /// SSIM on display luma.
    Ssim,
    /// LDR-FLIP.
    Flip,
    /// Per-pixel Z-test (needs a variance image).
    Ztest,
    /// Geometric AOV metrics.
    Aov,
    /// idiff-style thresholds and verdict.
    Idiff,
}

/// What the heatmap shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
pub enum HeatmapSource {
    /// Per-pixel largest absolute difference over the compared channels.
    Abs,
    /// Per-pixel FLIP error (scale fixed to [0, 1] unless `--heatmap-max`).
    Flip,
    /// Per-pixel largest |z| of the Z-test.
    Z,
    /// Per-pixel `t` error in ULP (mask disagreements are non-finite, shown cyan).
    TUlp,
}

/// Arguments of `raycheck compare`.
#[derive(clap::Args, Clone, Debug)]
pub struct CompareArgs {
    /// Image under test (`.exr`, `.npz` or `.png`).
    pub a: PathBuf,
    /// Reference image (`.exr`, `.npz` or `.png`).
    pub b: PathBuf,
    /// Metrics, comma-separated (default: all that apply to the inputs).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub metric: Vec<MetricName>,
    /// Channels for the pixel metrics, idiff and the Z-test (default: R,G,B when both images
    /// have them, else every channel of the reference).
    #[arg(long, value_delimiter = ',')]
    pub channels: Vec<String>,
    /// Write an error heatmap (magma colour map) to this PNG.
    #[arg(long, value_name = "OUT.png")]
    pub heatmap: Option<PathBuf>,
    /// What the heatmap shows (default: z if the Z-test ran, else flip, else t-ulp for AOVs,
    /// else abs).
    #[arg(long, value_enum)]
    pub heatmap_of: Option<HeatmapSource>,
    /// Value at the top of the heatmap's colour scale (default: the largest finite value; 1 for
    /// FLIP).
    #[arg(long)]
    pub heatmap_max: Option<f32>,
    /// Variance of `a`'s pixel means (EXR, same channels): per-sample variance / spp.
    #[arg(long, value_name = "VAR.exr")]
    pub variance_a: Option<PathBuf>,
    /// Variance of `b`'s pixel means (EXR, same channels): per-sample variance / spp.
    #[arg(long, value_name = "VAR.exr")]
    pub variance_b: Option<PathBuf>,
    /// Mitsuba's exact Z-test: `--variance-b` holds the reference's per-sample variance (a
    /// `moment` film, as Mitsuba's `_var.exr`) and `a` was rendered with this many spp.
    #[arg(long, value_name = "SPP")]
    pub mitsuba_spp: Option<u32>,
    /// idiff: per-channel absolute difference above which a pixel fails.
    #[arg(long, default_value_t = 1e-6)]
    pub fail: f64,
    /// idiff: percentage of failing pixels allowed.
    #[arg(long, default_value_t = 0.0)]
    pub failpercent: f64,
    /// idiff: any difference above this fails (default: ∞).
    #[arg(long)]
    pub hardfail: Option<f64>,
    /// idiff: per-channel absolute difference above which a pixel warns.
    #[arg(long, default_value_t = 1e-6)]
    pub warn: f64,
    /// idiff: percentage of warning pixels allowed.
    #[arg(long, default_value_t = 0.0)]
    pub warnpercent: f64,
    /// idiff: any difference above this warns (default: ∞).
    #[arg(long)]
    pub hardwarn: Option<f64>,
    /// Fail when relMSE exceeds this.
    #[arg(long)]
    pub max_relmse: Option<f64>,
    /// ε of relMSE.
    #[arg(long, default_value_t = RELMSE_EPSILON)]
    pub relmse_epsilon: f64,
    /// PSNR peak value.
    #[arg(long, default_value_t = DEFAULT_PEAK)]
    pub peak: f64,
    /// Exposure in stops applied before tonemapping (FLIP, SSIM).
    #[arg(long, default_value_t = 0.0)]
    pub exposure: f32,
    /// FLIP observer: pixels per degree.
    #[arg(long, default_value_t = DEFAULT_PPD)]
    pub ppd: f32,
    /// AOV metrics: skip silhouette pixels of the reference.
    #[arg(long)]
    pub exclude_silhouettes: bool,
    /// Write the report as JSON to this file.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
}

/// One thresholded check and its outcome.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// Which check (`idiff`, `ztest`, `relmse`).
    pub name: String,
    /// Its verdict.
    pub verdict: Verdict,
    /// One line on why.
    pub detail: String,
}

/// The heatmap that was written.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeatmapInfo {
    /// The PNG.
    pub path: PathBuf,
    /// What it shows.
    pub source: HeatmapSource,
    /// Its colour scale.
    pub scale: HeatmapScale,
}

/// Everything `raycheck compare` computed.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CompareReport {
    /// Image under test.
    pub a: PathBuf,
    /// Reference image.
    pub b: PathBuf,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// The precision the comparison ran at: the coarser of the two inputs'.
    pub storage: Storage,
    /// Channels of the pixel metrics, idiff and the Z-test.
    pub channels: Vec<String>,
    /// MSE, RMSE, relMSE, PSNR, mean/max absolute error.
    pub pixel: Option<PixelMetrics>,
    /// SSIM on display luma.
    pub ssim: Option<f64>,
    /// LDR-FLIP.
    pub flip: Option<FlipResult>,
    /// Z-test.
    pub ztest: Option<ZTestResult>,
    /// Geometric AOV metrics.
    pub aov: Option<AovMetrics>,
    /// idiff.
    pub idiff: Option<IdiffResult>,
    /// The thresholded checks.
    pub checks: Vec<Check>,
    /// The worst verdict of the checks (PASS when there are none).
    pub verdict: Verdict,
    /// The heatmap, when one was written.
    pub heatmap: Option<HeatmapInfo>,
}

/// Bad input: the message names the file and, where it applies, the channel.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

impl From<ImageError> for InputError {
    fn from(e: ImageError) -> Self {
        InputError(e.to_string())
    }
}

/// The loaded inputs.
struct Inputs {
    /// `a` and `b`, rounded to the coarser of their precisions.
    pair: Pair,
    var_a: Option<Image>,
    var_b: Option<Image>,
}

/// Turns a metric error into a message that names the files.
fn describe(err: &MetricError, args: &CompareArgs) -> InputError {
    let file = |side: Side| -> String {
        let p = match side {
            Side::A => Some(&args.a),
            Side::B => Some(&args.b),
            Side::VarianceA => args.variance_a.as_ref(),
            Side::VarianceB => args.variance_b.as_ref(),
        };
        p.map_or_else(|| side.to_string(), |p| p.display().to_string())
    };
    InputError(match err {
        MetricError::MissingChannel {
            side,
            channel,
            available,
        } => format!(
            "{}: no channel `{channel}` (it has: {})",
            file(*side),
            if available.is_empty() {
                "(none)".to_string()
            } else {
                available.join(", ")
            }
        ),
        MetricError::SizeMismatch {
            side,
            expected,
            found,
        } => format!(
            "{}: {}×{} pixels, but the reference {} is {}×{}",
            file(*side),
            found.0,
            found.1,
            args.b.display(),
            expected.0,
            expected.1
        ),
        MetricError::Invalid(m) => m.clone(),
    })
}

/// Loads the inputs named by `args`, `a` and `b` rounded to the coarser of their precisions.
fn load(args: &CompareArgs) -> Result<Inputs, InputError> {
    let a = read_image(&args.a)?;
    let b = read_image(&args.b)?;
    let var = |p: &Option<PathBuf>| -> Result<Option<Image>, InputError> {
        p.as_ref().map(read_image).transpose().map_err(Into::into)
    };
    Ok(Inputs {
        pair: Pair::of(&a, &b),
        var_a: var(&args.variance_a)?,
        var_b: var(&args.variance_b)?,
    })
}

/// Runs the comparison `args` describes (loading, metrics, heatmap, JSON) without printing.
///
/// # Errors
/// [`InputError`] for bad input: a missing or unreadable file, a size mismatch, a missing
/// channel, a metric asked for that does not apply, or an output that cannot be written.
pub fn compare(args: &CompareArgs) -> Result<CompareReport, InputError> {
    let inputs = load(args)?;
    let pair = &inputs.pair;
    let (a, b) = (&pair.a, &pair.b);
    let err = |e: MetricError| describe(&e, args);
    super::check_size(b, a, Side::A).map_err(err)?;

    let explicit: Vec<MetricName> = args
        .metric
        .iter()
        .copied()
        .filter(|m| *m != MetricName::All)
        .collect();
    let auto = explicit.is_empty();
    let wants = |m: MetricName| auto || explicit.contains(&m);
    let has_variance = inputs.var_a.is_some() || inputs.var_b.is_some();
    let displayable = a.display_planes().is_some() && b.display_planes().is_some();
    let aov_inputs = has_aov_channels(a) && has_aov_channels(b);
    if args.mitsuba_spp.is_some() && (inputs.var_b.is_none() || inputs.var_a.is_some()) {
        return Err(InputError(
            "--mitsuba-spp needs --variance-b (the reference's per-sample variance) and no \
             --variance-a"
                .into(),
        ));
    }

    let channels = if args.channels.is_empty() {
        default_channels(a, b)
    } else {
        args.channels.clone()
    };
    let pixel_wanted = [
        MetricName::Mse,
        MetricName::Rmse,
        MetricName::Relmse,
        MetricName::Psnr,
    ]
    .into_iter()
    .any(wants)
        || args.max_relmse.is_some();
    let needs_channels =
        pixel_wanted || wants(MetricName::Idiff) || (wants(MetricName::Ztest) && has_variance);
    if needs_channels {
        paired_channels(a, b, &channels).map_err(err)?;
    }

    // Step: say which metrics apply, then let the engine compute them (the same functions
    // `regress` judges).
    let colour = |m: MetricName| (auto && displayable) || explicit.contains(&m);
    let ztest = if (auto && has_variance) || explicit.contains(&MetricName::Ztest) {
        if !has_variance {
            return Err(InputError(
                "the Z-test needs --variance-a and/or --variance-b".into(),
            ));
        }
        Some(match (args.mitsuba_spp, inputs.var_b.as_ref()) {
            (Some(spp), Some(var_b)) => ZVariance::Mitsuba { spp, var_b },
            _ => ZVariance::TwoSided {
                var_a: inputs.var_a.as_ref(),
                var_b: inputs.var_b.as_ref(),
                options: ZTestOptions::default(),
            },
        })
    } else {
        None
    };
    let exclude = if args.exclude_silhouettes
        && ((auto && aov_inputs) || explicit.contains(&MetricName::Aov))
    {
        Some(silhouette_mask(b).map_err(err)?)
    } else {
        None
    };
    let request = Request {
        channels: channels.clone(),
        pixel: pixel_wanted.then_some(PixelParams {
            relmse_epsilon: args.relmse_epsilon,
            peak: args.peak,
        }),
        ssim: colour(MetricName::Ssim).then_some(args.exposure),
        flip: colour(MetricName::Flip).then_some((args.exposure, args.ppd)),
        ztest,
        global_z: false,
        aov: ((auto && aov_inputs) || explicit.contains(&MetricName::Aov))
            .then_some(exclude.as_deref()),
        idiff: wants(MetricName::Idiff).then_some(IdiffThresholds {
            fail: args.fail,
            failpercent: args.failpercent,
            hardfail: args.hardfail.unwrap_or(f64::INFINITY),
            warn: args.warn,
            warnpercent: args.warnpercent,
            hardwarn: args.hardwarn.unwrap_or(f64::INFINITY),
        }),
    };
    let Metrics {
        pixel,
        ssim,
        flip,
        ztest,
        aov,
        idiff: idiff_result,
        ..
    } = compute(pair, &request).map_err(err)?;

    // The thresholded checks; the verdict is the worst of them.
    let mut checks = Vec::new();
    if let Some(r) = &idiff_result {
        checks.push(Check {
            name: "idiff".into(),
            verdict: r.verdict,
            detail: format!(
                "{} pixels ({:.3}%) over fail {}, {} ({:.3}%) over warn {}, max error {}",
                r.fail_pixels,
                r.fail_percent,
                r.thresholds.fail,
                r.warn_pixels,
                r.warn_percent,
                r.thresholds.warn,
                sci(r.max_error)
            ),
        });
    }
    if let Some(z) = &ztest {
        checks.push(Check {
            name: "ztest".into(),
            verdict: if z.passed {
                Verdict::Pass
            } else {
                Verdict::Fail
            },
            detail: format!(
                "{:.4}% of tests pass (need {:.2}%), α per pixel {}, min p {}",
                100.0 * z.pass_fraction,
                100.0 * z.options.min_pass_fraction,
                sci(z.alpha_per_pixel),
                sci(z.min_p_value)
            ),
        });
    }
    if let (Some(limit), Some(p)) = (args.max_relmse, &pixel) {
        checks.push(Check {
            name: "relmse".into(),
            verdict: if p.relmse <= limit {
                Verdict::Pass
            } else {
                Verdict::Fail
            },
            detail: format!("relMSE {} vs limit {}", sci(p.relmse), sci(limit)),
        });
    }
    let verdict = checks
        .iter()
        .map(|c| c.verdict)
        .max()
        .unwrap_or(Verdict::Pass);

    let mut report = CompareReport {
        a: args.a.clone(),
        b: args.b.clone(),
        width: b.width,
        height: b.height,
        storage: pair.storage,
        channels: channels.clone(),
        pixel,
        ssim,
        flip,
        ztest,
        aov,
        idiff: idiff_result,
        checks,
        verdict,
        heatmap: None,
    };
    if let Some(path) = &args.heatmap {
        report.heatmap = Some(heatmap(path, args, &report, a, b, &channels)?);
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| InputError(format!("{}: JSON: {e}", path.display())))?;
        write_atomic(path, |w| {
            w.write_all(text.as_bytes())
                .and_then(|()| w.write_all(b"\n"))
                .map_err(|source| ImageError::Io {
                    path: path.clone(),
                    source,
                })
        })?;
    }
    Ok(report)
}

/// Writes the heatmap the arguments ask for.
fn heatmap(
    path: &Path,
    args: &CompareArgs,
    report: &CompareReport,
    a: &Image,
    b: &Image,
    channels: &[String],
) -> Result<HeatmapInfo, InputError> {
    let source = args.heatmap_of.unwrap_or(if report.ztest.is_some() {
        HeatmapSource::Z
    } else if report.flip.is_some() {
        HeatmapSource::Flip
    } else if report.aov.is_some() && a.channel("t").is_some() && b.channel("t").is_some() {
        HeatmapSource::TUlp
    } else {
        HeatmapSource::Abs
    });
    let missing = |what: &str| {
        InputError(format!(
            "{}: a {what} heatmap needs the {what} metric (add it to --metric)",
            path.display()
        ))
    };
    let values: Vec<f32> = match source {
        HeatmapSource::Abs => {
            let pairs = paired_channels(a, b, channels).map_err(|e| describe(&e, args))?;
            // Step: the heatmap is a display: f32 is plenty.
            #[allow(clippy::cast_possible_truncation)]
            let map: Vec<f32> = abs_diff_map(&pairs).iter().map(|&v| v as f32).collect();
            map
        }
        HeatmapSource::Flip => match &report.flip {
            Some(f) => f.error_map.clone(),
            None => {
                flip_ldr(b, a, args.exposure, args.ppd)
                    .map_err(|e| describe(&e, args))?
                    .error_map
            }
        },
        HeatmapSource::Z => report
            .ztest
            .as_ref()
            .ok_or_else(|| missing("ztest"))?
            .pixel_max_abs_z(),
        HeatmapSource::TUlp => t_ulp_map(a, b).ok_or_else(|| {
            InputError(format!(
                "{}: a t-ulp heatmap needs `t` and hit information in both images",
                path.display()
            ))
        })?,
    };
    let mut scale = if source == HeatmapSource::Flip {
        HeatmapScale { min: 0.0, max: 1.0 }
    } else {
        HeatmapScale::auto(&values)
    };
    if let Some(max) = args.heatmap_max {
        scale.max = max;
    }
    write_heatmap(path, &values, b.width, b.height, scale)?;
    Ok(HeatmapInfo {
        path: path.to_path_buf(),
        source,
        scale,
    })
}

/// A number in compact scientific notation (`inf` for infinity).
fn sci(v: f64) -> String {
    if v.is_infinite() {
        if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.4e}")
    }
}

/// `median / p99 / max (n)` of a distribution.
fn dist(d: Option<&Distribution>) -> String {
    d.map_or_else(
        || "-".into(),
        |d| {
            format!(
                "median {}  p99 {}  max {}  (n = {})",
                sci(d.median),
                sci(d.p99),
                sci(d.max),
                d.count
            )
        },
    )
}

/// The human-readable table of a report.
#[must_use]
pub fn format_report(report: &CompareReport, metrics: &[MetricName]) -> String {
    let explicit: Vec<MetricName> = metrics
        .iter()
        .copied()
        .filter(|m| *m != MetricName::All)
        .collect();
    let show = |m: MetricName| explicit.is_empty() || explicit.contains(&m);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "raycheck compare: {} (test) vs {} (reference), {}×{}, in {}, channels {}",
        report.a.display(),
        report.b.display(),
        report.width,
        report.height,
        report.storage.name(),
        report.channels.join(" ")
    );
    let mut row = |name: &str, value: String| {
        let _ = writeln!(s, "  {name:<24} {value}");
    };
    if let Some(p) = &report.pixel {
        if show(MetricName::Mse) {
            row("MSE", sci(p.mse));
        }
        if show(MetricName::Rmse) {
            row("RMSE", sci(p.rmse));
        }
        if show(MetricName::Relmse) {
            row(
                "relMSE",
                format!("{}  (ε = {})", sci(p.relmse), p.relmse_epsilon),
            );
        }
        if show(MetricName::Psnr) {
            let v = if p.psnr_db.is_infinite() {
                "inf".to_string()
            } else {
                format!("{:.3}", p.psnr_db)
            };
            row("PSNR [dB]", format!("{v}  (peak {})", p.peak));
        }
        if explicit.is_empty() {
            row("mean |a-b|", sci(p.mean_abs_error));
            row("max |a-b|", sci(p.max_abs_error));
        }
    }
    if let Some(v) = report.ssim {
        row("SSIM (display luma)", format!("{v:.6}"));
    }
    if let Some(f) = &report.flip {
        row(
            "FLIP (LDR)",
            format!(
                "mean {:.6}  weighted median {:.6}  q1 {:.6}  q3 {:.6}  min {:.6}  max {:.6}  (ppd {})",
                f.mean, f.weighted_median, f.weighted_q1, f.weighted_q3, f.min, f.max, f.ppd
            ),
        );
    }
    if let Some(z) = &report.ztest {
        row(
            "Z-test",
            format!(
                "{}  {:.4}% of tests pass, {:.4}% of pixels; α/pixel {}; min p {}; max |z| {:.3}",
                if z.passed { "pass" } else { "FAIL" },
                100.0 * z.pass_fraction,
                100.0 * z.pixel_pass_fraction,
                sci(z.alpha_per_pixel),
                sci(z.min_p_value),
                z.max_abs_z
            ),
        );
    }
    if let Some(g) = &report.aov {
        row(
            "mask mismatches",
            format!(
                "{} of {} ({:.4}%), {} excluded",
                g.mask_mismatches,
                g.pixels_compared,
                100.0 * g.mask_mismatch_fraction,
                g.pixels_excluded
            ),
        );
        row(
            &format!("t error [{} ulp]", g.storage.name()),
            dist(g.t_ulp.as_ref()),
        );
        row("t error [relative]", dist(g.t_relative.as_ref()));
        row("normal error [deg]", dist(g.normal_degrees.as_ref()));
        if let Some(m) = g.shape_mismatches {
            row("shape id mismatches", m.to_string());
        }
        if let Some(m) = g.prim_mismatches {
            row("prim id mismatches", m.to_string());
        }
    }
    if let Some(r) = &report.idiff {
        let psnr = if r.psnr_db.is_infinite() {
            "inf".to_string()
        } else {
            format!("{:.3}", r.psnr_db)
        };
        let at = r.max_at.as_ref().map_or(String::new(), |m| {
            format!(" @ ({}, {}, {})", m.x, m.y, m.channel)
        });
        row(
            "idiff",
            format!(
                "mean {}  RMS {}  PSNR {psnr}  max {}{at}",
                sci(r.mean_error),
                sci(r.rms_error),
                sci(r.max_error)
            ),
        );
    }
    for c in &report.checks {
        row(
            &format!("check {}", c.name),
            format!("{}  {}", c.verdict, c.detail),
        );
    }
    if let Some(h) = &report.heatmap {
        row(
            "heatmap",
            format!(
                "{} ({:?}; magma: {} = black … {} = pale yellow; cyan = non-finite)",
                h.path.display(),
                h.source,
                h.scale.min,
                h.scale.max
            ),
        );
    }
    let _ = writeln!(s, "verdict: {}", report.verdict);
    s
}

/// The exit code of a comparison: 0 PASS/WARN, 1 FAIL, 2 bad input; prints the table to stdout
/// and errors to stderr.
#[must_use]
pub fn run_compare_code(args: &CompareArgs) -> u8 {
    match compare(args) {
        Ok(report) => {
            // Ignore a closed stdout (`raycheck compare … | head -1`) instead of panicking.
            let _ = std::io::Write::write_all(
                &mut std::io::stdout(),
                format_report(&report, &args.metric).as_bytes(),
            );
            match report.verdict {
                Verdict::Pass | Verdict::Warn => 0,
                Verdict::Fail => 1,
            }
        }
        Err(e) => {
            eprintln!("raycheck compare: {e}");
            2
        }
    }
}

/// `raycheck compare`: see [`run_compare_code`] for the exit codes.
#[must_use]
pub fn run_compare(args: &CompareArgs) -> ExitCode {
    ExitCode::from(run_compare_code(args))
}
