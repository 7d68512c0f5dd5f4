//! The report of `raycheck compare`: what it computed ([`CompareReport`]) and its
//! human-readable table ([`format_report`]).

use std::fmt::Write as _;
use std::path::PathBuf;

use serde::Serialize;

use super::compare::{HeatmapSource, MetricName};
use crate::image::Storage;
use crate::metrics::aov::AovMetrics;
use crate::metrics::flip::FlipResult;
use crate::metrics::heatmap::HeatmapScale;
use crate::metrics::idiff::IdiffResult;
use crate::metrics::pixel::PixelMetrics;
use crate::metrics::stats::Distribution;
use crate::metrics::ztest::ZTestResult;
use crate::metrics::Verdict;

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

/// A number in compact scientific notation (`inf` for infinity).
pub(super) fn sci(v: f64) -> String {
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
