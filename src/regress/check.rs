//! Judging one render against one check: the comparison engine
//! ([`crate::metrics::engine`]) computes the metrics, this module holds them to the manifest's
//! caps and writes the table's one-line summary.

use std::path::Path;
use std::time::Duration;

use super::manifest::{AovCheck, Check, CheckKind, PixelsCheck, ZtestCheck, ZtestVariance};
use super::{render_storage, CheckResult, Verdict};
use crate::image::{read_image, Image};
use crate::metrics::aov::silhouette_mask;
use crate::metrics::engine::{
    compute, masked_copy, max_abs_z, over_cap, render_variance, ztest_verdict, Pair, PixelParams,
    Request, ZVariance,
};
use crate::metrics::flip::DEFAULT_PPD;
use crate::metrics::idiff::IdiffThresholds;
use crate::metrics::ztest::ZTestOptions;
use crate::real::Precision;

/// The relMSE parameters every check uses (ε = 1e-2, peak 1).
const PIXEL: PixelParams = PixelParams {
    relmse_epsilon: 1e-2,
    peak: 1.0,
};

fn rgb() -> Vec<String> {
    ["R", "G", "B"].iter().map(|s| (*s).to_string()).collect()
}

/// Whether `c` compares a render in `precision` with raycheck's own render in the same
/// precision (a baseline under `baselines/` blessed from this precision): then the two must be
/// bit-identical.
fn is_bit_identical_baseline(c: &Check, precision: Precision) -> bool {
    c.is_baseline() && c.bless_from.is_none_or(|src| src == precision)
}

/// What a judged check gives: its verdict, its summary line and its metrics for the JSON.
type Judged = (Verdict, String, serde_json::Value);

/// Runs one check of a rendered image (rendered in `precision`, meaningful to its
/// [`render_storage`]) against its reference.
pub(super) fn check(
    c: &Check,
    base: &Path,
    img: &Image,
    precision: Precision,
    ref_path: &Path,
    spp: u32,
    render_time: Duration,
) -> CheckResult {
    let (verdict, summary, metrics) = match judge(c, base, img, precision, ref_path, spp) {
        Ok(j) => j,
        Err(summary) => (Verdict::Fail, summary, serde_json::Value::Null),
    };
    CheckResult {
        test: String::new(),
        precision: String::new(),
        kind: c.kind_name().into(),
        reference: String::new(),
        label: String::new(),
        own: false,
        verdict,
        summary,
        metrics,
        render_seconds: render_time.as_secs_f64(),
    }
}

/// [`check`]'s work; `Err` is a comparison that could not run (a FAIL with that summary).
fn judge(
    c: &Check,
    base: &Path,
    img: &Image,
    precision: Precision,
    ref_path: &Path,
    spp: u32,
) -> Result<Judged, String> {
    let reference = read_image(ref_path).map_err(|e| format!("cannot read reference: {e}"))?;
    if c.is_baseline() {
        // A baseline is a render: a channel missing or left over means it is stale.
        reference
            .expect_channels(ref_path, &img.channel_names())
            .map_err(|e| format!("baseline does not match the render: {e}"))?;
    }
    // Step: compare at the coarser of the render's and the reference's precision (an f32
    // reference sees the render's f32 rounding, as its EXR would hold it).
    let pair = Pair::new(img, render_storage(precision), &reference);
    let silhouettes = |s: &Option<String>| -> Result<Option<Vec<bool>>, String> {
        s.as_ref()
            .map(|s| {
                read_image(base.join(s))
                    .map_err(|e| e.to_string())
                    .and_then(|a| silhouette_mask(&a).map_err(|e| e.to_string()))
                    .map_err(|e| format!("silhouettes: {e}"))
            })
            .transpose()
    };
    match &c.kind {
        CheckKind::Pixels(p) => pixels(p, pair, silhouettes(&p.silhouettes)?.as_deref()),
        CheckKind::Aov(a) => {
            let identical = is_bit_identical_baseline(c, precision);
            aov(
                a,
                &pair,
                silhouettes(&a.silhouettes)?.as_deref(),
                identical,
                ref_path,
            )
        }
        CheckKind::Ztest(z) => ztest(z, base, &pair, spp),
    }
}

/// A `pixels` check: idiff, optional relMSE and FLIP caps.
fn pixels(p: &PixelsCheck, mut pair: Pair, exclude: Option<&[bool]>) -> Result<Judged, String> {
    // Excluded (silhouette) pixels are set equal to the reference before comparing.
    if let Some(m) = exclude {
        pair.a = masked_copy(&pair.a, &pair.b, m);
    }
    let fail = p.fail.unwrap_or(1e-6);
    let failpercent = p.failpercent.unwrap_or(0.0);
    let request = Request {
        channels: rgb(),
        pixel: Some(PIXEL),
        flip: p.max_flip.map(|_| (0.0, DEFAULT_PPD)),
        idiff: Some(IdiffThresholds {
            fail,
            failpercent,
            warn: p.warn.unwrap_or(fail),
            warnpercent: p.warnpercent.unwrap_or(failpercent),
            ..IdiffThresholds::default()
        }),
        ..Request::default()
    };
    let m = compute(&pair, &request).map_err(|e| e.to_string())?;
    let (id, pm) = (m.idiff.expect("requested"), m.pixel.expect("requested"));
    let mut verdict = Verdict::from(id.verdict);
    let mut s = format!(
        "idiff: {} px over fail ({:.3}%), {} over warn, max {:.3e}",
        id.fail_pixels, id.fail_percent, id.warn_pixels, id.max_error
    );
    if let Some(cap) = p.max_relmse {
        s += &format!("; relMSE {:.3e} (cap {cap:.1e})", pm.relmse);
        if over_cap(pm.relmse, Some(cap)) {
            verdict = Verdict::Fail;
        }
    }
    if let (Some(cap), Some(f)) = (p.max_flip, &m.flip) {
        s += &format!("; FLIP {:.4} (cap {cap})", f.mean);
        // Step: FLIP works in f32, so the cap is compared as its f32 value (a cap written as
        // FLIP's own printed mean must not fail by the f64 digits f32 cannot hold).
        if over_cap(f.mean, Some(f64::from(cap as f32))) {
            verdict = Verdict::Fail;
        }
    }
    Ok((verdict, s, serde_json::json!({ "idiff": id, "pixel": pm })))
}

/// An `aov` check: mask, `t`, normal and id caps (all 0 against a bit-identical own baseline).
fn aov(
    a: &AovCheck,
    pair: &Pair,
    exclude: Option<&[bool]>,
    identical: bool,
    ref_path: &Path,
) -> Result<Judged, String> {
    // Against a bit-identical own baseline every cap is 0, whatever the manifest says.
    let cap = |v: Option<f64>| if identical { Some(0.0) } else { v };
    let (max_mask, t_p99, t_max) = (
        cap(a.max_mask_mismatch),
        cap(a.max_t_ulp_p99),
        cap(a.max_t_ulp),
    );
    let (n_p99, n_max, max_ids) = (
        cap(a.max_normal_deg_p99),
        cap(a.max_normal_deg),
        cap(a.max_id_mismatch),
    );
    // Step: every channel a cap reads must be in both images — a metric over a channel one
    // side lacks is silently skipped by `aov_metrics`, so a capped group that went missing
    // would pass.
    let mut needed: Vec<&str> = Vec::new();
    if max_mask.is_some() {
        needed.push("mask");
    }
    if t_p99.is_some() || t_max.is_some() {
        needed.push("t");
    }
    if n_p99.is_some() || n_max.is_some() {
        needed.extend(["N.X", "N.Y", "N.Z"]);
    }
    if max_ids.is_some() {
        needed.extend(["shape", "prim"]);
    }
    for name in needed {
        for (side, image, what) in [
            ("the render", &pair.a, String::new()),
            ("the reference", &pair.b, format!(" {}", ref_path.display())),
        ] {
            if image.channel(name).is_none() {
                return Err(format!(
                    "{side}{what} has no `{name}` channel, which this check's caps need (has {:?})",
                    image.channel_names()
                ));
            }
        }
    }
    let request = Request {
        aov: Some(exclude),
        ..Request::default()
    };
    let m = compute(pair, &request)
        .map_err(|e| e.to_string())?
        .aov
        .expect("requested");
    let mut verdict = Verdict::Pass;
    let over = over_cap;
    let mut s = format!("mask mismatch {:.4}%", 100.0 * m.mask_mismatch_fraction);
    if over(m.mask_mismatch_fraction, max_mask) {
        verdict = Verdict::Fail;
    }
    if let Some(d) = &m.t_ulp {
        s += &format!(
            ", t ulp p50 {:.1} p99 {:.1} max {:.1}",
            d.median, d.p99, d.max
        );
        if over(d.p99, t_p99) || over(d.max, t_max) {
            verdict = Verdict::Fail;
        }
    }
    if let Some(d) = &m.normal_degrees {
        s += &format!(", normal p99 {:.2e}° max {:.2e}°", d.p99, d.max);
        if over(d.p99, n_p99) || over(d.max, n_max) {
            verdict = Verdict::Fail;
        }
    }
    // A zero or non-finite normal on a pixel both images hit is never right.
    if m.normal_invalid > 0 {
        s += &format!(", {} invalid normal(s)", m.normal_invalid);
        verdict = Verdict::Fail;
    }
    let ids = m.shape_mismatches.unwrap_or(0) + m.prim_mismatches.unwrap_or(0);
    // Step: the id-mismatch fraction is among common hits (0 when there are none).
    let frac = if m.hit_in_both == 0 {
        0.0
    } else {
        ids as f64 / m.hit_in_both as f64
    };
    s += &format!(", id mismatch {:.4}%", 100.0 * frac);
    if over(frac, max_ids) {
        verdict = Verdict::Fail;
    }
    Ok((verdict, s, serde_json::to_value(&m).unwrap_or_default()))
}

/// A `ztest` check: Mitsuba's per-pixel Z-test or the two-sided one, optional global z and
/// relMSE caps.
fn ztest(z: &ZtestCheck, base: &Path, pair: &Pair, spp: u32) -> Result<Judged, String> {
    let read_var =
        |v: &str| read_image(base.join(v)).map_err(|e| format!("cannot read variance: {e}"));
    let (var_ref, var_img, max_global_z) = match &z.variance {
        ZtestVariance::Sample(v) => (read_var(v)?, None, None),
        ZtestVariance::Mean {
            variance,
            max_global_z,
        } => {
            let var_ref = read_var(variance)?;
            // The render's own variance of the mean, from its R.var G.var B.var channels.
            let var_img = render_variance(&pair.a, &rgb()).map_err(|ch| {
                format!("the render has no {ch} channel (use path/direct with spp > 1)")
            })?;
            (var_ref, Some(var_img), *max_global_z)
        }
    };
    let variance = match &var_img {
        None => ZVariance::Mitsuba {
            spp,
            var_b: &var_ref,
        },
        Some(var_img) => ZVariance::TwoSided {
            var_a: Some(var_img),
            var_b: Some(&var_ref),
            options: ZTestOptions {
                // Mitsuba's per-sample floor 1e-4, in variance-of-the-mean units.
                variance_floor: 1e-4 / f64::from(spp.max(1)),
                ..ZTestOptions::default()
            },
        },
    };
    let request = Request {
        channels: rgb(),
        ztest: Some(variance),
        global_z: max_global_z.is_some(),
        ..Request::default()
    };
    let m = compute(pair, &request).map_err(|e| e.to_string())?;
    let zr = m.ztest.expect("requested");
    let mut verdict = Verdict::from(ztest_verdict(&zr));
    if let (Some(cap), Some(gz)) = (max_global_z, &m.global_z) {
        if over_cap(max_abs_z(gz), Some(cap)) {
            verdict = Verdict::Fail;
        }
    }
    let mut s = format!(
        "Z-test {:.3}% of tests pass (need 99.75%)",
        100.0 * zr.pass_fraction
    );
    if let Some(gz) = &m.global_z {
        let per: Vec<String> = gz.iter().map(|(c, z)| format!("{c} {z:+.2}")).collect();
        s += &format!("; global z {}", per.join(" "));
    }
    if let Some(cap) = z.max_relmse {
        let pixel = Request {
            channels: rgb(),
            pixel: Some(PIXEL),
            ..Request::default()
        };
        // As before the engine: a relMSE that cannot be computed (it can only fail where the
        // Z-test above already ran on the same channels) adds nothing.
        if let Ok(Some(pm)) = compute(pair, &pixel).map(|m| m.pixel) {
            s += &format!("; relMSE {:.3e} (cap {cap:.1e})", pm.relmse);
            if over_cap(pm.relmse, Some(cap)) {
                verdict = Verdict::Fail;
            }
        }
    }
    let global_json: Option<serde_json::Map<String, serde_json::Value>> = m
        .global_z
        .map(|g| g.into_iter().map(|(c, z)| (c, z.into())).collect());
    Ok((
        verdict,
        s,
        serde_json::json!({ "pass_fraction": zr.pass_fraction, "pixel_pass_fraction": zr.pixel_pass_fraction, "passed": zr.passed, "global_z": global_json }),
    ))
}
