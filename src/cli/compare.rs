//! `raycheck compare`: load two images (EXR, NPZ or PNG), have the comparison engine
//! ([`crate::metrics::engine`]) compute the metrics that apply, print a table
//! ([`super::compare_report`]), optionally write a heatmap and a JSON report, and turn the
//! verdict into an exit code (0 PASS/WARN, 1 FAIL, 2 bad input).
//!
//! The comparison runs at the coarser precision of the two inputs: two `.npz` files in f64;
//! as soon as one is an `.exr` or `.png` (f32), both are rounded to f32 first.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;

use super::compare_report::sci;
pub use super::compare_report::{format_report, Check, CompareReport, HeatmapInfo};
use super::{report_error, CliError};
use crate::image::{read_image, write_atomic, Image, ImageError};
use crate::metrics::aov::{has_aov_channels, silhouette_mask, t_ulp_map};
use crate::metrics::engine::{
    cap_verdict, compute, worst, ztest_verdict, Metrics, Pair, PixelParams, Request, ZVariance,
};
use crate::metrics::flip::{flip_ldr, DEFAULT_PPD};
use crate::metrics::heatmap::{write_heatmap, HeatmapScale};
use crate::metrics::idiff::IdiffThresholds;
use crate::metrics::pixel::{abs_diff_map, DEFAULT_PEAK, RELMSE_EPSILON};
use crate::metrics::ztest::ZTestOptions;
use crate::metrics::{default_channels, paired_channels, MetricError, Side, Verdict};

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

/// Bad input to `compare` (the message names the file and, where it applies, the channel):
/// the command line's one error type.
pub type InputError = CliError;

/// The loaded inputs.
struct Inputs {
    /// `a` and `b`, rounded to the coarser of their precisions.
    pair: Pair,
    var_a: Option<Image>,
    var_b: Option<Image>,
}

/// Turns a metric error into a message that names the files.
fn describe(err: &MetricError, args: &CompareArgs) -> CliError {
    let file = |side: Side| -> String {
        let p = match side {
            Side::A => Some(&args.a),
            Side::B => Some(&args.b),
            Side::VarianceA => args.variance_a.as_ref(),
            Side::VarianceB => args.variance_b.as_ref(),
        };
        p.map_or_else(|| side.to_string(), |p| p.display().to_string())
    };
    CliError::Input(match err {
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
fn load(args: &CompareArgs) -> Result<Inputs, CliError> {
    let a = read_image(&args.a)?;
    let b = read_image(&args.b)?;
    let var = |p: &Option<PathBuf>| -> Result<Option<Image>, CliError> {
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
pub fn compare(args: &CompareArgs) -> Result<CompareReport, CliError> {
    let inputs = load(args)?;
    let pair = &inputs.pair;
    let (a, b) = (&pair.a, &pair.b);
    let err = |e: MetricError| describe(&e, args);
    crate::metrics::check_size(b, a, Side::A).map_err(err)?;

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
        return Err(CliError::Input(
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
            return Err(CliError::Input(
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
            verdict: ztest_verdict(z),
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
            verdict: cap_verdict(p.relmse, limit),
            detail: format!("relMSE {} vs limit {}", sci(p.relmse), sci(limit)),
        });
    }
    let verdict = worst(checks.iter().map(|c| c.verdict));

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
            .map_err(|e| CliError::Input(format!("{}: JSON: {e}", path.display())))?;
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
) -> Result<HeatmapInfo, CliError> {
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
        CliError::Input(format!(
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
            CliError::Input(format!(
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

/// Runs the comparison, prints the table (through the stdout-safe `say!`) and gives the
/// verdict's exit status: 0 PASS/WARN, 1 FAIL.
fn verdict_status(args: &CompareArgs) -> Result<u8, CliError> {
    let report = compare(args)?;
    say!(
        "{}",
        format_report(&report, &args.metric).trim_end_matches('\n')
    );
    Ok(match report.verdict {
        Verdict::Pass | Verdict::Warn => 0,
        Verdict::Fail => 1,
    })
}

/// `raycheck compare`: prints the table; exit status 0 on PASS/WARN, 1 on FAIL.
///
/// # Errors
/// Bad input, as [`compare`].
pub fn run(args: &CompareArgs) -> Result<ExitCode, CliError> {
    verdict_status(args).map(ExitCode::from)
}

/// The exit status of `raycheck compare` as a number: 0 PASS/WARN, 1 FAIL, 2 bad input (the
/// error printed as every subcommand's, [`report_error`]).
#[must_use]
pub fn run_compare_code(args: &CompareArgs) -> u8 {
    verdict_status(args).unwrap_or_else(|e| {
        report_error(&e);
        2
    })
}
