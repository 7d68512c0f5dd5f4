//! The regression suite: render every scene of a manifest in each precision it lists and compare
//! with each reference under the manifest's thresholds (Blender's and Mitsuba's render tests).
//!
//! ```toml
//! [[test]]
//! name       = "sphere_plane_point"
//! scene      = "scenes/sphere_plane_point.toml"   # relative to the manifest's folder
//! integrator = "direct"
//! spp        = 1
//! precisions = ["f32", "f64"]
//!
//!   [[test.check]]
//!   kind      = "pixels"                  # idiff-style thresholds (+ optional relMSE/FLIP caps)
//!   reference = "images/sphere_plane_point/mitsuba_direct.exr"
//!   fail = 2e-3
//!   failpercent = 0.5
//!   exclude_silhouettes = true            # needs `silhouettes` = an AOV image of the scene
//!   silhouettes = "images/sphere_plane_point/mitsuba_aov.exr"
//!   why = "…"                             # every threshold says why it is what it is
//! ```
//!
//! Check kinds: `pixels` (idiff `fail`/`failpercent`/`warn`/`warnpercent`, optional
//! `max_relmse`, `max_flip`), `aov` (geometric AOVs: mask mismatches, `t` ULP p99, normal angle
//! p99, shape/primitive disagreements), `ztest` (Mitsuba's per-pixel Z-test against a reference
//! mean and its per-sample variance). A reference path may contain `{precision}`; references under
//! `baselines/` are raycheck's own and are the only files `--bless` (re)writes, in the format
//! their extension names: `.exr` (f32) or `.npz` (f64, lossless).
//!
//! Precision of a comparison: the render's own (`f32` for an f32 render; `f64` for f64 and
//! `Mp` renders, whose values are correctly rounded to f64) unless the reference holds less: an
//! `.exr` or `.png` reference is f32, so the render is compared as its f32 rounding (exactly
//! what an EXR of the render would hold); an `.npz` reference is f64. Both images are rounded
//! to that precision before any metric, and the `aov` check's `t` ULPs are ULPs of it. A
//! baseline must have exactly the render's channels.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::image::{read_image, write_exr, write_image, write_npz, Image, Storage};
use crate::metrics::aov::{aov_metrics, silhouette_mask};
use crate::metrics::flip::{flip_ldr, DEFAULT_PPD};
use crate::metrics::heatmap::{write_heatmap, HeatmapScale};
use crate::metrics::idiff::{idiff, IdiffThresholds};
use crate::metrics::pixel::{abs_diff_map, pixel_metrics};
use crate::metrics::ztest::{mitsuba_z_test, z_test, ZTestOptions};
use crate::offset::OffsetStrategy;
use crate::real::Precision;
use crate::render::{render_loaded, IntegratorKind, RenderOptions};
use crate::scene::{load_scene, IntersectConfig, LoadedScene, Material};

/// The manifest file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// The tests, in order.
    #[serde(rename = "test")]
    pub tests: Vec<TestSpec>,
}

/// One `[[test]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TestSpec {
    /// Unique name.
    pub name: String,
    /// Scene file, relative to the manifest.
    pub scene: String,
    /// Integrator (`aov`, `direct`, `path`, `whitted`).
    pub integrator: String,
    /// Samples per pixel.
    #[serde(default = "one")]
    pub spp: u32,
    /// Path depth (Mitsuba's `max_depth`; −1 = unlimited). Default: the scene's, else 8.
    #[serde(default)]
    pub max_depth: Option<i64>,
    /// Seed.
    #[serde(default)]
    pub seed: u64,
    /// Offset strategy (default `error-bound`).
    #[serde(default)]
    pub offset: Option<String>,
    /// Precisions to render in.
    pub precisions: Vec<String>,
    /// Comparisons.
    #[serde(rename = "check")]
    pub checks: Vec<CheckSpec>,
    /// Why this test exists.
    #[serde(default)]
    pub why: Option<String>,
}

fn one() -> u32 {
    1
}

/// One `[[test.check]]`.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    /// `pixels`, `aov` or `ztest`.
    pub kind: String,
    /// Reference image (relative to the manifest; may contain `{precision}`).
    pub reference: String,
    /// Only these precisions (default: all of the test's).
    #[serde(default)]
    pub precisions: Option<Vec<String>>,
    /// For a fixed-path baseline shared by several precisions (e.g. an MPFR render other
    /// precisions are compared with): the one precision whose render `--bless` writes it from.
    #[serde(default)]
    pub bless_from: Option<String>,
    /// Why the thresholds are what they are.
    #[serde(default)]
    pub why: Option<String>,
    /// An AOV image whose silhouettes to exclude (pixels whose 4-neighbourhood changes hit/shape).
    #[serde(default)]
    pub silhouettes: Option<String>,
    // ---- pixels ----
    /// idiff `-fail`.
    #[serde(default)]
    pub fail: Option<f64>,
    /// idiff `-failpercent`.
    #[serde(default)]
    pub failpercent: Option<f64>,
    /// idiff `-warn`.
    #[serde(default)]
    pub warn: Option<f64>,
    /// idiff `-warnpercent`.
    #[serde(default)]
    pub warnpercent: Option<f64>,
    /// Largest accepted relMSE.
    #[serde(default)]
    pub max_relmse: Option<f64>,
    /// Largest accepted mean LDR-FLIP.
    #[serde(default)]
    pub max_flip: Option<f64>,
    // ---- aov ----
    /// Largest accepted fraction of mask mismatches.
    #[serde(default)]
    pub max_mask_mismatch: Option<f64>,
    /// Largest accepted p99 of the `t` error in f32 ULPs (pixels hit in both).
    #[serde(default)]
    pub max_t_ulp_p99: Option<f64>,
    /// Largest accepted p99 normal angle error, degrees.
    #[serde(default)]
    pub max_normal_deg_p99: Option<f64>,
    /// Largest accepted `t` error of any single pixel, in ULPs of the comparison's precision
    /// (a p99 cap lets 1 % of the hits be arbitrarily wrong). Forced to 0 for a bit-identical
    /// own baseline.
    #[serde(default)]
    pub max_t_ulp: Option<f64>,
    /// Largest accepted normal angle error of any single pixel, degrees. Forced to 0 for a
    /// bit-identical own baseline.
    #[serde(default)]
    pub max_normal_deg: Option<f64>,
    /// Largest accepted fraction of shape/primitive-id disagreements among common hits.
    #[serde(default)]
    pub max_id_mismatch: Option<f64>,
    // ---- ztest ----
    /// The reference's per-sample variance image (Mitsuba's `_var`): Mitsuba's own test, which
    /// takes the render's variance to be the reference's per-sample variance over the render's spp.
    #[serde(default)]
    pub sample_variance: Option<String>,
    /// The variance of the reference's mean: the two-sided test `z = (a − b)/√(Var a + Var b)`,
    /// with `Var a` the render's own variance of its mean (its `R.var G.var B.var` channels) —
    /// robust where per-pixel noise is heavy-tailed (caustics), where the reference's per-sample
    /// variance underestimates the render's spread.
    #[serde(default)]
    pub variance: Option<String>,
    /// With `variance`: the largest accepted |z| of the whole image's mean difference, per
    /// channel, `Σ(a_c − b_c) / √Σ(Var a_c + Var b_c)` over every pixel ([`global_z`]). Per-pixel tests at a few
    /// hundred spp cannot see a small uniform bias (a 5 % albedo change); summed over thousands
    /// of pixels it stands out by tens of standard deviations.
    #[serde(default)]
    pub max_global_z: Option<f64>,
}

/// PASS / WARN / FAIL.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Verdict {
    /// Within every threshold.
    Pass,
    /// Over a warning threshold.
    Warn,
    /// Over a failure threshold, or the comparison could not run.
    Fail,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Verdict::Pass => "PASS",
            Verdict::Warn => "WARN",
            Verdict::Fail => "FAIL",
        })
    }
}

/// The outcome of one check on one render.
#[derive(Clone, Debug, Serialize)]
pub struct CheckResult {
    /// Test name.
    pub test: String,
    /// Precision rendered.
    pub precision: String,
    /// Check kind.
    pub kind: String,
    /// Reference file.
    pub reference: String,
    /// Short name of the reference for the table (`mitsuba_aov`, `embree`, `baseline`, …).
    pub label: String,
    /// Whether the reference is raycheck's own (a file under `baselines/`, whatever its label):
    /// own references only guard against change; every other reference (Mitsuba, Embree, a
    /// closed form) is external and decides correctness.
    pub own: bool,
    /// Verdict.
    pub verdict: Verdict,
    /// One line of the metric values that decided it.
    pub summary: String,
    /// All metric values, for the JSON report.
    pub metrics: serde_json::Value,
    /// Render wall time, seconds.
    pub render_seconds: f64,
}

/// A deliberate defect, for proving the suite catches it (used by the tests).
#[derive(Clone, Debug, PartialEq)]
pub enum Perturbation {
    /// Turn the camera so the image moves by this many pixels to the right.
    CameraShiftPixels(f64),
    /// Scale every diffuse albedo by this factor (clamped to 1).
    AlbedoScale(f64),
    /// Remove triangle `index` of shape `shape`.
    DropTriangle {
        /// Shape index.
        shape: usize,
        /// Triangle index within it.
        index: usize,
    },
    /// Any other edit of the loaded scene (materials, lights, the integrators' test-only defect
    /// switches), named for messages.
    Edit(SceneEdit),
}

/// A named edit of a loaded scene, for [`Perturbation::Edit`].
#[derive(Clone)]
pub struct SceneEdit {
    /// What the edit does, for messages.
    pub name: String,
    /// The edit.
    pub edit: std::sync::Arc<dyn Fn(&mut LoadedScene) + Send + Sync>,
}

impl std::fmt::Debug for SceneEdit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SceneEdit({})", self.name)
    }
}

impl PartialEq for SceneEdit {
    fn eq(&self, other: &Self) -> bool {
        std::sync::Arc::ptr_eq(&self.edit, &other.edit)
    }
}

impl Perturbation {
    /// Applies the defect to a loaded scene.
    pub fn apply(&self, s: &mut LoadedScene) {
        match self {
            Perturbation::CameraShiftPixels(px) => {
                // Rotate the view about the up axis by px pixels' worth of angle, keeping the
                // distance to the target: the image content moves left by px pixels, i.e. the
                // camera looks px pixels further right.
                let c = &mut s.camera;
                let o = glam::DVec3::from_array(c.origin);
                let t = glam::DVec3::from_array(c.target);
                let up = glam::DVec3::from_array(c.up).normalize();
                let f = (t - o).normalize();
                let right = f.cross(up).normalize();
                let pixel_angle = 2.0 * (c.fov.to_radians() * 0.5).tan() / f64::from(c.width);
                let nt = o + (f + right * pixel_angle * px).normalize() * (t - o).length();
                c.target = nt.to_array();
            }
            Perturbation::AlbedoScale(k) => {
                for (_, m) in &mut s.materials {
                    if let Material::Diffuse { albedo } = m {
                        *albedo = albedo.map(|a| (a * k).min(1.0));
                    }
                }
            }
            Perturbation::DropTriangle { shape, index } => {
                if let Some(crate::scene::ShapeSpec {
                    geometry: crate::scene::Geometry::Triangles(t),
                    ..
                }) = s.shapes.get_mut(*shape)
                {
                    if *index < t.len() {
                        t.remove(*index);
                    }
                }
            }
            Perturbation::Edit(e) => (e.edit)(s),
        }
    }
}

/// How to run the suite.
#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Only tests whose name contains this.
    pub filter: Option<String>,
    /// Run the `i`-th of `n` partitions (0-based `i`), by test index modulo `n`.
    pub partition: Option<(usize, usize)>,
    /// Write raycheck's own baselines instead of checking them.
    pub bless: bool,
    /// Where failing images and the JSON summary go (default `reports/regress`).
    pub out_dir: Option<PathBuf>,
    /// A deliberate defect applied to every scene (tests only).
    pub perturbation: Option<Perturbation>,
}

/// Errors that stop the suite before any verdict (bad manifest, unreadable scene).
#[derive(Debug, thiserror::Error)]
pub enum RegressError {
    /// The manifest could not be read or parsed.
    #[error("{file}: {message}")]
    Manifest {
        /// The manifest.
        file: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A scene failed to load.
    #[error("test `{test}`: {message}")]
    Scene {
        /// Test name.
        test: String,
        /// The loader's message.
        message: String,
    },
    /// Writing an output failed.
    #[error("{0}")]
    Output(String),
    /// `--bless` wrote nothing because checks against external references failed in the same
    /// run: a baseline blessed from a render that Mitsuba or Embree disagrees with would
    /// certify the bug.
    #[error("--bless refused: {} check(s) against external references failed, so no baseline was written: {}", .0.len(), .0.join("; "))]
    BlessRefused(Vec<String>),
}

/// Loads and parses a manifest.
///
/// # Errors
/// [`RegressError::Manifest`] naming the file (and line, from the TOML parser).
pub fn load_manifest(path: &Path) -> Result<Manifest, RegressError> {
    let text = std::fs::read_to_string(path).map_err(|e| RegressError::Manifest {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let m: Manifest = toml::from_str(&text).map_err(|e| RegressError::Manifest {
        file: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut names = std::collections::HashSet::new();
    for t in &m.tests {
        if !names.insert(&t.name) {
            return Err(RegressError::Manifest {
                file: path.to_path_buf(),
                message: format!("duplicate test name `{}`", t.name),
            });
        }
        let bad = |m: String| RegressError::Manifest {
            file: path.to_path_buf(),
            message: format!("test `{}`: {m}", t.name),
        };
        t.integrator.parse::<IntegratorKind>().map_err(bad)?;
        for p in &t.precisions {
            Precision::parse(p).map_err(bad)?;
        }
        if let Some(o) = &t.offset {
            o.parse::<OffsetStrategy>().map_err(bad)?;
        }
        for c in &t.checks {
            if !["pixels", "aov", "ztest"].contains(&c.kind.as_str()) {
                return Err(bad(format!(
                    "unknown check kind `{}` (pixels, aov, ztest)",
                    c.kind
                )));
            }
            if c.kind == "ztest" && c.sample_variance.is_none() == c.variance.is_none() {
                return Err(bad(
                    "a ztest check needs exactly one of `sample_variance`, `variance`".into(),
                ));
            }
        }
    }
    Ok(m)
}

fn resolve(base: &Path, reference: &str, precision: Precision) -> PathBuf {
    base.join(reference.replace("{precision}", &precision.name()))
}

/// Runs the suite; returns every check's result (the caller prints and decides the exit code).
///
/// # Errors
/// [`RegressError`] for a bad manifest or scene; comparison problems (a missing reference, a
/// size mismatch) are FAIL verdicts, not errors.
pub fn run(manifest_path: &Path, opts: &RunOptions) -> Result<Vec<CheckResult>, RegressError> {
    let manifest = load_manifest(manifest_path)?;
    let base = manifest_path.parent().unwrap_or(Path::new("."));
    let out_dir = opts
        .out_dir
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports/regress"));
    let mut results = Vec::new();
    let mut to_bless: Vec<(PathBuf, Image)> = Vec::new();
    for (ti, t) in manifest.tests.iter().enumerate() {
        if let Some(f) = &opts.filter {
            if !t.name.contains(f.as_str()) {
                continue;
            }
        }
        if let Some((i, n)) = opts.partition {
            if ti % n != i {
                continue;
            }
        }
        let mut scene = load_scene(&base.join(&t.scene)).map_err(|e| RegressError::Scene {
            test: t.name.clone(),
            message: e.to_string(),
        })?;
        if let Some(p) = &opts.perturbation {
            p.apply(&mut scene);
        }
        let integrator: IntegratorKind = t.integrator.parse().expect("validated");
        let max_depth = match t.max_depth.or(scene.render.max_depth.map(i64::from)) {
            Some(-1) => u32::MAX,
            Some(d) => u32::try_from(d).unwrap_or(u32::MAX),
            None => 8,
        };
        let options = RenderOptions {
            integrator,
            spp: t.spp,
            max_depth,
            offset: t.offset.as_deref().map_or(OffsetStrategy::ErrorBound, |o| {
                o.parse().expect("validated")
            }),
            seed: t.seed,
            bounces: scene.render.bounces.unwrap_or(0),
            progress: false,
        };
        for p in &t.precisions {
            let precision = Precision::parse(p).expect("validated");
            let start = Instant::now();
            let job = render_loaded(
                &scene,
                precision,
                IntersectConfig::for_scene(&scene),
                &options,
            );
            let render_time = start.elapsed();
            for (ci, c) in t.checks.iter().enumerate() {
                if let Some(only) = &c.precisions {
                    if !only
                        .iter()
                        .any(|q| Precision::parse(q).ok() == Some(precision))
                    {
                        continue;
                    }
                }
                let ref_path = resolve(base, &c.reference, precision);
                let is_baseline = c.reference.starts_with("baselines/");
                let blesses_here = match &c.bless_from {
                    Some(src) => Precision::parse(src).ok() == Some(precision),
                    None => true,
                };
                if opts.bless && is_baseline && blesses_here {
                    // Written after the run, and only if no external check failed.
                    to_bless.push((ref_path.clone(), job.output.image.clone()));
                    results.push(CheckResult {
                        test: t.name.clone(),
                        precision: precision.name(),
                        kind: c.kind.clone(),
                        reference: c.reference.replace("{precision}", &precision.name()),
                        label: reference_label(c),
                        own: true,
                        verdict: Verdict::Pass,
                        summary: format!("blessed {}", ref_path.display()),
                        metrics: serde_json::Value::Null,
                        render_seconds: render_time.as_secs_f64(),
                    });
                    continue;
                }
                let mut r = check(
                    c,
                    base,
                    &job.output.image,
                    precision,
                    &ref_path,
                    t.spp,
                    render_time,
                );
                r.test = t.name.clone();
                r.precision = precision.name();
                r.reference = c.reference.replace("{precision}", &precision.name());
                r.label = reference_label(c);
                r.own = is_baseline;
                if r.verdict == Verdict::Fail {
                    let failure = Failure {
                        test: t,
                        precision,
                        check: ci,
                        storage: render_storage(precision),
                    };
                    write_failure(&out_dir, &failure, &job.output.image, &ref_path)?;
                }
                results.push(r);
            }
        }
    }
    if opts.bless {
        // Step: refuse to bless over a failing external check (named, so the message says
        // what to fix first); otherwise write every baseline of the run.
        let failing: Vec<String> = results
            .iter()
            .filter(|r| !r.own && r.verdict == Verdict::Fail)
            .map(|r| {
                format!(
                    "{} [{}] {} vs {} ({}): {}",
                    r.test, r.precision, r.kind, r.label, r.reference, r.summary
                )
            })
            .collect();
        if !failing.is_empty() {
            return Err(RegressError::BlessRefused(failing));
        }
        for (path, image) in &to_bless {
            if let Some(d) = path.parent() {
                std::fs::create_dir_all(d)
                    .map_err(|e| RegressError::Output(format!("{}: {e}", d.display())))?;
            }
            write_image(path, image).map_err(|e| RegressError::Output(e.to_string()))?;
        }
    }
    Ok(results)
}

fn channels(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| (*s).to_string()).collect()
}

/// The precision a render's values are meaningful to: f32 for an f32 render (its geometry is
/// f32; comparing its f64 radiance sums beyond f32 would only measure summation order), f64
/// for f64 and `Mp` renders.
#[must_use]
pub fn render_storage(precision: Precision) -> Storage {
    match precision {
        Precision::F32 => Storage::F32,
        _ => Storage::F64,
    }
}

/// Whether `c` compares a render in `precision` with raycheck's own render in the same
/// precision (a baseline under `baselines/` blessed from this precision): then the two must be
/// bit-identical.
fn is_bit_identical_baseline(c: &CheckSpec, precision: Precision) -> bool {
    c.reference.starts_with("baselines/")
        && c.bless_from
            .as_deref()
            .is_none_or(|src| Precision::parse(src).ok() == Some(precision))
}

/// Runs one check of a rendered image (rendered in `precision`, meaningful to its
/// [`render_storage`]) against its reference.
fn check(
    c: &CheckSpec,
    base: &Path,
    img: &Image,
    precision: Precision,
    ref_path: &Path,
    spp: u32,
    render_time: Duration,
) -> CheckResult {
    let render_storage = render_storage(precision);
    let fail = |summary: String| CheckResult {
        test: String::new(),
        precision: String::new(),
        kind: c.kind.clone(),
        reference: String::new(),
        label: String::new(),
        own: false,
        verdict: Verdict::Fail,
        summary,
        metrics: serde_json::Value::Null,
        render_seconds: render_time.as_secs_f64(),
    };
    let reference = match read_image(ref_path) {
        Ok(r) => r,
        Err(e) => return fail(format!("cannot read reference: {e}")),
    };
    if c.reference.starts_with("baselines/") {
        // A baseline is a render: a channel missing or left over means it is stale.
        if let Err(e) = reference.expect_channels(ref_path, &img.channel_names()) {
            return fail(format!("baseline does not match the render: {e}"));
        }
    }
    // Step: compare at the coarser of the render's and the reference's precision (an f32
    // reference sees the render's f32 rounding, as its EXR would hold it).
    let storage = render_storage.coarser(reference.storage);
    let (rounded, reference) = (img.rounded_to(storage), reference.rounded_to(storage));
    let img = &rounded;
    let exclude = match &c.silhouettes {
        Some(s) => match read_image(base.join(s))
            .map_err(|e| e.to_string())
            .and_then(|a| silhouette_mask(&a).map_err(|e| e.to_string()))
        {
            Ok(m) => Some(m),
            Err(e) => return fail(format!("silhouettes: {e}")),
        },
        None => None,
    };
    let mut verdict = Verdict::Pass;
    let mut worse = |v: Verdict| verdict = verdict.max(v);
    let (summary, metrics) = match c.kind.as_str() {
        "pixels" => {
            let ch = channels(&["R", "G", "B"]);
            // Excluded (silhouette) pixels are set equal to the reference before comparing.
            let img = match &exclude {
                Some(m) => masked_copy(img, &reference, m),
                None => img.clone(),
            };
            let th = IdiffThresholds {
                fail: c.fail.unwrap_or(1e-6),
                failpercent: c.failpercent.unwrap_or(0.0),
                warn: c.warn.unwrap_or(c.fail.unwrap_or(1e-6)),
                warnpercent: c.warnpercent.unwrap_or(c.failpercent.unwrap_or(0.0)),
                ..IdiffThresholds::default()
            };
            let id = match idiff(&img, &reference, &ch, th) {
                Ok(r) => r,
                Err(e) => return fail(e.to_string()),
            };
            worse(match id.verdict {
                crate::metrics::Verdict::Pass => Verdict::Pass,
                crate::metrics::Verdict::Warn => Verdict::Warn,
                crate::metrics::Verdict::Fail => Verdict::Fail,
            });
            let pm = pixel_metrics(&img, &reference, &ch, 1e-2, 1.0).ok();
            let mut s = format!(
                "idiff: {} px over fail ({:.3}%), {} over warn, max {:.3e}",
                id.fail_pixels, id.fail_percent, id.warn_pixels, id.max_error
            );
            if let (Some(cap), Some(pm)) = (c.max_relmse, &pm) {
                s += &format!("; relMSE {:.3e} (cap {cap:.1e})", pm.relmse);
                if pm.relmse > cap {
                    worse(Verdict::Fail);
                }
            }
            if let Some(cap) = c.max_flip {
                match flip_ldr(&reference, &img, 0.0, DEFAULT_PPD) {
                    Ok(f) => {
                        s += &format!("; FLIP {:.4} (cap {cap})", f.mean);
                        if f.mean > f64::from(cap as f32) {
                            worse(Verdict::Fail);
                        }
                    }
                    Err(e) => return fail(e.to_string()),
                }
            }
            (s, serde_json::json!({ "idiff": id, "pixel": pm }))
        }
        "aov" => {
            // Against a bit-identical own baseline every cap is 0, whatever the manifest says.
            let identical = is_bit_identical_baseline(c, precision);
            let cap = |v: Option<f64>| if identical { Some(0.0) } else { v };
            let (max_mask, t_p99, t_max) = (
                cap(c.max_mask_mismatch),
                cap(c.max_t_ulp_p99),
                cap(c.max_t_ulp),
            );
            let (n_p99, n_max, max_ids) = (
                cap(c.max_normal_deg_p99),
                cap(c.max_normal_deg),
                cap(c.max_id_mismatch),
            );
            // Step: every channel a cap reads must be in both images — a metric over a channel
            // one side lacks is silently skipped by `aov_metrics`, so a capped group that went
            // missing would pass.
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
                    ("the render", img, String::new()),
                    (
                        "the reference",
                        &reference,
                        format!(" {}", ref_path.display()),
                    ),
                ] {
                    if image.channel(name).is_none() {
                        return fail(format!(
                            "{side}{what} has no `{name}` channel, which this check's caps need (has {:?})",
                            image.channel_names()
                        ));
                    }
                }
            }
            let m = match aov_metrics(img, &reference, exclude.as_deref()) {
                Ok(m) => m,
                Err(e) => return fail(e.to_string()),
            };
            let over = |v: f64, cap: Option<f64>| cap.is_some_and(|cap| v > cap);
            let mut s = format!("mask mismatch {:.4}%", 100.0 * m.mask_mismatch_fraction);
            if over(m.mask_mismatch_fraction, max_mask) {
                worse(Verdict::Fail);
            }
            if let Some(d) = &m.t_ulp {
                s += &format!(
                    ", t ulp p50 {:.1} p99 {:.1} max {:.1}",
                    d.median, d.p99, d.max
                );
                if over(d.p99, t_p99) || over(d.max, t_max) {
                    worse(Verdict::Fail);
                }
            }
            if let Some(d) = &m.normal_degrees {
                s += &format!(", normal p99 {:.2e}° max {:.2e}°", d.p99, d.max);
                if over(d.p99, n_p99) || over(d.max, n_max) {
                    worse(Verdict::Fail);
                }
            }
            // A zero or non-finite normal on a pixel both images hit is never right.
            if m.normal_invalid > 0 {
                s += &format!(", {} invalid normal(s)", m.normal_invalid);
                worse(Verdict::Fail);
            }
            let ids = m.shape_mismatches.unwrap_or(0) + m.prim_mismatches.unwrap_or(0);
            let frac = if m.hit_in_both == 0 {
                0.0
            } else {
                ids as f64 / m.hit_in_both as f64
            };
            s += &format!(", id mismatch {:.4}%", 100.0 * frac);
            if over(frac, max_ids) {
                worse(Verdict::Fail);
            }
            (s, serde_json::to_value(&m).unwrap_or_default())
        }
        "ztest" => {
            let rgb = channels(&["R", "G", "B"]);
            let mut global: Option<Vec<(String, f64)>> = None;
            let z = if let Some(v) = &c.sample_variance {
                let var = match read_image(base.join(v)) {
                    Ok(v) => v,
                    Err(e) => return fail(format!("cannot read variance: {e}")),
                };
                mitsuba_z_test(img, spp, &reference, &var, &rgb)
            } else {
                let v = c.variance.as_deref().expect("validated");
                let var_ref = match read_image(base.join(v)) {
                    Ok(v) => v,
                    Err(e) => return fail(format!("cannot read variance: {e}")),
                };
                // The render's own variance of the mean, from its R.var G.var B.var channels.
                let mut var_img = Image::new(img.width, img.height);
                for ch in &rgb {
                    match img.channel(&format!("{ch}.var")) {
                        Some(d) => var_img.set_channel(ch, d.to_vec()),
                        None => {
                            return fail(format!(
                                "the render has no {ch}.var channel (use path/direct with spp > 1)"
                            ))
                        }
                    }
                }
                let opts = ZTestOptions {
                    // Mitsuba's per-sample floor 1e-4, in variance-of-the-mean units.
                    variance_floor: 1e-4 / f64::from(spp.max(1)),
                    ..ZTestOptions::default()
                };
                if let Some(cap) = c.max_global_z {
                    match global_z(img, &var_img, &reference, &var_ref, &rgb) {
                        Some(gz) => {
                            if max_abs_z(&gz) > cap {
                                worse(Verdict::Fail);
                            }
                            global = Some(gz);
                        }
                        None => return fail("global z: missing channels or zero variance".into()),
                    }
                }
                z_test(img, Some(&var_img), &reference, Some(&var_ref), &rgb, opts)
            };
            let z = match z {
                Ok(z) => z,
                Err(e) => return fail(e.to_string()),
            };
            if !z.passed {
                worse(Verdict::Fail);
            }
            let mut s = format!(
                "Z-test {:.3}% of tests pass (need 99.75%)",
                100.0 * z.pass_fraction
            );
            if let Some(gz) = &global {
                let per: Vec<String> = gz.iter().map(|(c, z)| format!("{c} {z:+.2}")).collect();
                s += &format!("; global z {}", per.join(" "));
            }
            if let Some(cap) = c.max_relmse {
                if let Ok(pm) = pixel_metrics(img, &reference, &rgb, 1e-2, 1.0) {
                    s += &format!("; relMSE {:.3e} (cap {cap:.1e})", pm.relmse);
                    if pm.relmse > cap {
                        worse(Verdict::Fail);
                    }
                }
            }
            let global_json: Option<serde_json::Map<String, serde_json::Value>> =
                global.map(|g| g.into_iter().map(|(c, z)| (c, z.into())).collect());
            (
                s,
                serde_json::json!({ "pass_fraction": z.pass_fraction, "pixel_pass_fraction": z.pixel_pass_fraction, "passed": z.passed, "global_z": global_json }),
            )
        }
        other => return fail(format!("unknown check kind {other}")),
    };
    CheckResult {
        test: String::new(),
        precision: String::new(),
        kind: c.kind.clone(),
        reference: String::new(),
        label: String::new(),
        own: false,
        verdict,
        summary,
        metrics,
        render_seconds: render_time.as_secs_f64(),
    }
}

/// The z-score of the image-wide mean difference, one per channel:
/// `z_c = Σ(a_c − b_c) / √Σ(Var a_c + Var b_c)` over all pixels, the variances being variances of
/// the pixel means (pixels are independent: each has its own random number generator).
///
/// One z per channel, and not one over all channels: a pixel's R, G and B come from the same
/// paths and are strongly correlated, so summing their variances (which assumes independence)
/// underestimates the variance of the summed difference — by up to 3× for a grey scene. That
/// made the old single statistic's spread 1.4–1.9 instead of 1 over seeds
/// (`reference/path_z_rates.py`); per channel the spread is 1 and a cap has a known
/// false-failure rate. `None` when a channel is missing or its variance sum is zero.
#[must_use]
pub fn global_z(
    a: &Image,
    var_a: &Image,
    b: &Image,
    var_b: &Image,
    channels: &[String],
) -> Option<Vec<(String, f64)>> {
    channels
        .iter()
        .map(|c| {
            let (xa, xb, va, vb) = (
                a.channel(c)?,
                b.channel(c)?,
                var_a.channel(c)?,
                var_b.channel(c)?,
            );
            let (mut d, mut v) = (0.0f64, 0.0f64);
            for i in 0..xa.len() {
                d += xa[i] - xb[i];
                v += va[i].max(0.0) + vb[i].max(0.0);
            }
            (v > 0.0).then(|| (c.clone(), d / v.sqrt()))
        })
        .collect()
}

/// The largest `|z|` of [`global_z`]'s per-channel values (the statistic a cap applies to).
#[must_use]
pub fn max_abs_z(z: &[(String, f64)]) -> f64 {
    z.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max)
}

/// `img` with the masked pixels replaced by the reference's values.
fn masked_copy(img: &Image, reference: &Image, mask: &[bool]) -> Image {
    let mut out = img.clone();
    for c in &mut out.channels {
        if let Some(r) = reference.channel(&c.name) {
            for (i, m) in mask.iter().enumerate() {
                if *m {
                    c.data[i] = r[i];
                }
            }
        }
    }
    out
}

/// Which check of which render failed.
struct Failure<'a> {
    test: &'a TestSpec,
    precision: Precision,
    check: usize,
    /// The render's precision ([`render_storage`]).
    storage: Storage,
}

/// Writes `img`, `ref`, `error` EXRs and a heatmap PNG for a failed check; when the comparison
/// ran in f64 (an f64 render against an f64 reference), also `img`, `ref`, `error` as `.npz`,
/// since the EXRs round away what was compared.
fn write_failure(
    out: &Path,
    f: &Failure<'_>,
    img: &Image,
    ref_path: &Path,
) -> Result<(), RegressError> {
    let dir = out.join(&f.test.name).join(f.precision.name());
    std::fs::create_dir_all(&dir)
        .map_err(|e| RegressError::Output(format!("{}: {e}", dir.display())))?;
    let stem = format!("check{}", f.check);
    let reference = read_image(ref_path).ok();
    let full = reference
        .as_ref()
        .is_some_and(|r| f.storage.coarser(r.storage) == Storage::F64);
    let w = |name: &str, i: &Image| {
        write_exr(dir.join(format!("{stem}_{name}.exr")), i)
            .map_err(|e| RegressError::Output(e.to_string()))?;
        if full {
            // Values outside a known channel's domain cannot go to .npz: the EXR still has them.
            if let Err(e) = write_npz(dir.join(format!("{stem}_{name}.npz")), i) {
                eprintln!("raycheck regress: {e}");
            }
        }
        Ok::<(), RegressError>(())
    };
    w("img", img)?;
    if let Some(reference) = reference {
        w("ref", &reference)?;
        if reference.width == img.width && reference.height == img.height {
            let names: Vec<String> = img
                .channels
                .iter()
                .filter(|c| reference.channel(&c.name).is_some())
                .map(|c| c.name.clone())
                .collect();
            let mut err = Image::new(img.width, img.height);
            for n in &names {
                let d = abs_diff_map(&[(
                    img.channel(n).unwrap_or(&[]),
                    reference.channel(n).unwrap_or(&[]),
                )]);
                err.set_channel(n, d);
            }
            w("error", &err)?;
            let pairs: Vec<(&[f64], &[f64])> = names
                .iter()
                .filter_map(|n| Some((img.channel(n)?, reference.channel(n)?)))
                .collect();
            // Step: the heatmap is a display: f32 is plenty.
            #[allow(clippy::cast_possible_truncation)]
            let all: Vec<f32> = abs_diff_map(&pairs).iter().map(|&v| v as f32).collect();
            write_heatmap(
                dir.join(format!("{stem}_heatmap.png")),
                &all,
                img.width,
                img.height,
                HeatmapScale::auto(&all),
            )
            .map_err(|e| RegressError::Output(e.to_string()))?;
        }
    }
    Ok(())
}

/// A short name for a check's reference: `mitsuba_path`, `embree`, `baseline`, `mp256 baseline`.
fn reference_label(c: &CheckSpec) -> String {
    if c.reference.starts_with("baselines/") {
        return match &c.bless_from {
            Some(p) => format!("{} baseline", p.replace(':', "")),
            None => "baseline".into(),
        };
    }
    Path::new(&c.reference)
        .file_stem()
        .map_or_else(|| c.reference.clone(), |s| s.to_string_lossy().into_owned())
}

/// The PASS/WARN/FAIL table.
#[must_use]
pub fn table(results: &[CheckResult]) -> String {
    let mut s = format!(
        "{:<26} {:<6} {:<22} {:<5} {:>7}  {}\n",
        "test", "prec", "check", "", "render", "metrics"
    );
    for r in results {
        s += &format!(
            "{:<26} {:<6} {:<22} {:<5} {:>6.2}s  {}\n",
            r.test,
            r.precision,
            format!("{} vs {}", r.kind, r.label),
            r.verdict,
            r.render_seconds,
            r.summary
        );
    }
    let fails = results
        .iter()
        .filter(|r| r.verdict == Verdict::Fail)
        .count();
    let warns = results
        .iter()
        .filter(|r| r.verdict == Verdict::Warn)
        .count();
    s += &format!(
        "{} checks: {} pass, {warns} warn, {fails} fail\n",
        results.len(),
        results.len() - fails - warns
    );
    s
}

/// Writes the JSON summary (through a temporary file and a rename).
///
/// # Errors
/// [`RegressError::Output`].
pub fn write_summary(path: &Path, results: &[CheckResult]) -> Result<(), RegressError> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)
            .map_err(|e| RegressError::Output(format!("{}: {e}", d.display())))?;
    }
    let text =
        serde_json::to_string_pretty(results).map_err(|e| RegressError::Output(e.to_string()))?;
    crate::image::write_atomic(path, |w| {
        use std::io::Write;
        w.write_all(text.as_bytes())
            .map_err(|e| crate::image::ImageError::Io {
                path: path.to_path_buf(),
                source: e,
            })
    })
    .map_err(|e| RegressError::Output(e.to_string()))
}
