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
//!   silhouettes = "images/sphere_plane_point/mitsuba_aov.exr"  # excluded: an AOV image's edges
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
use std::time::Instant;

use serde::Serialize;

use crate::image::{read_image, write_exr, write_image, write_npz, Image, Storage};
use crate::metrics::heatmap::{write_heatmap, HeatmapScale};
use crate::metrics::pixel::abs_diff_map;
use crate::real::Precision;
use crate::render::{render_loaded, RenderOptions};
use crate::scene::{load_scene, IntersectConfig, LoadedScene, Material};

mod check;
mod manifest;

pub use crate::metrics::engine::{global_z, max_abs_z};
use manifest::resolve_path;
pub use manifest::{
    load_manifest, AovCheck, Check, CheckKind, Manifest, PixelsCheck, TestSpec, ZtestCheck,
    ZtestVariance,
};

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

impl From<crate::metrics::Verdict> for Verdict {
    fn from(v: crate::metrics::Verdict) -> Self {
        match v {
            crate::metrics::Verdict::Pass => Verdict::Pass,
            crate::metrics::Verdict::Warn => Verdict::Warn,
            crate::metrics::Verdict::Fail => Verdict::Fail,
        }
    }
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
                let pixel_angle = 2.0 * libm::tan(c.fov.to_radians() * 0.5) / f64::from(c.width);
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

/// Runs the suite; returns every check's result (the caller prints and decides the exit code).
///
/// # Errors
/// [`RegressError`] for a bad manifest or scene; comparison problems (a missing reference, a
/// size mismatch) are FAIL verdicts, not errors.
pub fn run(manifest_path: &Path, opts: &RunOptions) -> Result<Vec<CheckResult>, RegressError> {
    run_observed(manifest_path, opts, &|_| true, &mut |_| {})
}

/// One check as [`run_observed`] shows it to its observer, right after it was decided: the
/// render and the reference file it was compared with (for error pictures).
pub struct Observed<'a> {
    /// The test.
    pub test: &'a TestSpec,
    /// The precision rendered.
    pub precision: Precision,
    /// Index of the check in the test.
    pub check: usize,
    /// The render.
    pub render: &'a Image,
    /// The reference file, `{precision}` resolved.
    pub reference: &'a Path,
    /// The check's outcome (also in the returned list).
    pub result: &'a CheckResult,
}

/// [`run`] over the tests `select` keeps (after [`RunOptions::filter`] and
/// [`RunOptions::partition`]), calling `observe` after every check that was compared (not on
/// `--bless` writes).
///
/// # Errors
/// As [`run`].
pub fn run_observed(
    manifest_path: &Path,
    opts: &RunOptions,
    select: &dyn Fn(&TestSpec) -> bool,
    observe: &mut dyn FnMut(Observed<'_>),
) -> Result<Vec<CheckResult>, RegressError> {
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
        if !select(t) {
            continue;
        }
        let mut scene = load_scene(&base.join(&t.scene)).map_err(|e| RegressError::Scene {
            test: t.name.clone(),
            message: e.to_string(),
        })?;
        if let Some(p) = &opts.perturbation {
            p.apply(&mut scene);
        }
        // Step: the one resolution of render options (the test's settings over the scene's
        // `[render]` over the defaults), shared with `raycheck render`.
        let options = RenderOptions::resolve(&t.settings(), &scene.render.settings(), false)
            .map_err(|e| RegressError::Manifest {
                file: manifest_path.to_path_buf(),
                message: format!("test `{}`: {e}", t.name),
            })?;
        for &precision in &t.precisions {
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
                    if !only.contains(&precision) {
                        continue;
                    }
                }
                let ref_path = resolve_path(base, &c.reference, precision);
                let is_baseline = c.is_baseline();
                let blesses_here = c.bless_from.is_none_or(|src| src == precision);
                if opts.bless && is_baseline && blesses_here {
                    // Written after the run, and only if no external check failed.
                    to_bless.push((ref_path.clone(), job.output.image.clone()));
                    results.push(CheckResult {
                        test: t.name.clone(),
                        precision: precision.name(),
                        kind: c.kind_name().into(),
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
                let mut r = check::check(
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
                observe(Observed {
                    test: t,
                    precision,
                    check: ci,
                    render: &job.output.image,
                    reference: &ref_path,
                    result: &r,
                });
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
fn reference_label(c: &Check) -> String {
    if c.is_baseline() {
        return match c.bless_from {
            Some(p) => format!("{} baseline", p.name().replace(':', "")),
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
