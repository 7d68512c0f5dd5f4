//! The precision advisor behind `raycheck advise SCENE`: the cheapest configuration —
//! precision × formulation of each primitive kind present × offset strategy — that renders the
//! scene with the ground truth's geometry, measured, not predicted.
//!
//! ## The search (how the candidate space is pruned)
//! The full product (every rung of [`Precision::ALL`] × every formulation of every kind present
//! × every offset) is large and mostly redundant, because each property is local: a mask or `t`
//! error belongs to the primitive it happens on, a leak to a mesh, a self-hit to the offset. So,
//! per precision:
//! 1. **base**: the scene's own formulations and offset;
//! 2. **formulations**: each other formulation of each kind present, one kind at a time, the
//!    others at the base's (none on a certified rung, which ignores formulations);
//! 3. **offsets**: each other strategy of [`OffsetStrategy::ALL`] with the base's formulations
//!    (only when the integrator spawns shadow or secondary rays; else the offset is unused);
//! 4. **composed**: per kind the cheapest formulation with no geometric failure on shapes of
//!    that kind, with the cheapest offset without self-hits (costs within [`COST_MARGIN`] equal,
//!    the fixed order of [`preference`] deciding among equals) — measured like the others (so
//!    the composition is checked, not assumed).
//!
//! The rungs are explored in increasing cost of their base; once a candidate has passed, rungs
//! whose base costs more than [`EXPLORE_FACTOR`] times it are not explored (listed as skipped;
//! explored after all if no passing candidate survives verification).
//! Leak counts depend only on precision and triangle formulation and are counted once each.
//!
//! ## The choice
//! The cheapest measured candidate (time per ray) with no failing property ([`Property`]) whose
//! verification passes, costs within [`COST_MARGIN`] of each other counting as equal and the
//! narrower precision, then a fixed order of formulations and offsets, deciding among equals
//! ([`preference`]): the caller's `verify` renders it through the same path as the printed
//! `raycheck render` command (the command line parsed back) on a grid twice as fine, and
//! re-checks every property; a failed verification moves on to the next candidate.

pub mod leaks;
pub mod measure;

use std::collections::BTreeMap;

use serde::Serialize;

pub use measure::{
    fmt_ulps, ground_truth, ground_truth_config, ground_truth_precision, measure, Candidate,
    Finding, Metrics, Property, Truth,
};

use crate::offset::OffsetStrategy;
use crate::options::{IntegratorKind, RenderOptions};
use crate::real::Precision;
use crate::scene::{Geometry, IntersectConfig, LoadedScene};
use crate::shapes::{Formulation, ShapeKind, TriangleMethod};
use leaks::{closed_meshes, ClosedShape, LeakCount};

/// The tolerance on `t` when none is given: 4 ULPs of the candidate's precision.
pub const DEFAULT_TOLERANCE_ULPS: f64 = 4.0;

/// Inside origins per closed mesh (each casts up to 7 rays).
pub const LEAK_ORIGINS: usize = 64;

/// Errors of the advisor.
#[derive(Debug, thiserror::Error)]
pub enum AdviseError {
    /// The single-thread pool of the timing renders could not be built.
    #[error("--threads: cannot build a pool of {threads} thread(s): {message}")]
    Pool {
        /// Threads asked for.
        threads: usize,
        /// Why not.
        message: String,
    },
}

/// How to advise.
#[derive(Clone, Debug)]
pub struct Settings {
    /// `t` tolerance in ULPs of each candidate's precision.
    pub tolerance_ulps: f64,
    /// Render options of every candidate's timing render (the offset is the candidate's).
    pub options: RenderOptions,
    /// Threads of the timing renders (time per ray is measured on these).
    pub threads: usize,
}

/// Which step of the search made a candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Stage {
    /// The scene's own formulations and offset.
    Base,
    /// One kind's formulation varied.
    Formulation,
    /// The offset varied.
    Offset,
    /// The per-kind winners put together.
    Composed,
}

/// The outcome of a verification: the choice rendered through the command's path and
/// re-checked.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verification {
    /// Every property held.
    pub passed: bool,
    /// The verification grid.
    pub width: u32,
    /// The verification grid.
    pub height: u32,
    /// The command line as it was parsed and run (with its grid and timing flags).
    pub argv: Vec<String>,
    /// What it measured.
    pub metrics: Metrics,
    /// Why it could not run, when it could not (then `passed` is false).
    pub error: Option<String>,
}

/// One measured candidate.
#[derive(Clone, Debug)]
pub struct Row {
    /// The configuration.
    pub candidate: Candidate,
    /// The step that made it.
    pub stage: Stage,
    /// What it measured.
    pub metrics: Metrics,
    /// The verification, when it was the best passing candidate at some point.
    pub verification: Option<Verification>,
}

/// The advice.
#[derive(Clone, Debug)]
pub struct Advice {
    /// The primitive kinds present whose formulation is chosen (boxes excluded: `render` has no
    /// flag for them).
    pub kinds: Vec<ShapeKind>,
    /// The tolerance used.
    pub tolerance_ulps: f64,
    /// The measurement grid.
    pub width: u32,
    /// The measurement grid.
    pub height: u32,
    /// Every measured candidate, cheapest first.
    pub rows: Vec<Row>,
    /// Rungs not explored beyond their base (already costlier than the choice).
    pub skipped: Vec<Precision>,
    /// Index into `rows` of the choice.
    pub choice: Option<usize>,
    /// Closed meshes whose leaks were counted (`[[shapes]]` indices).
    pub closed_meshes: Vec<usize>,
    /// True when the integrator spawned shadow or secondary rays (offsets were varied).
    pub offsets_varied: bool,
}

/// The kinds present in the scene whose formulation `render` can choose, in
/// [`ShapeKind::ALL`]'s order.
#[must_use]
pub fn kinds_present(loaded: &LoadedScene) -> Vec<ShapeKind> {
    let kind = |g: &Geometry| match g {
        Geometry::Sphere { .. } => ShapeKind::Sphere,
        Geometry::Plane { .. } => ShapeKind::Plane,
        Geometry::Disc { .. } => ShapeKind::Disc,
        Geometry::Triangles(_) => ShapeKind::Triangle,
        Geometry::Box { .. } => ShapeKind::Box,
        Geometry::Quadric { .. } => ShapeKind::Quadric,
    };
    ShapeKind::ALL
        .into_iter()
        .filter(|k| *k != ShapeKind::Box)
        .filter(|k| loaded.shapes.iter().any(|s| kind(&s.geometry) == *k))
        .collect()
}

/// The kind of the `[[shapes]]` entry `i`.
fn shape_kind(loaded: &LoadedScene, i: usize) -> Option<ShapeKind> {
    loaded.shapes.get(i).map(|s| match s.geometry {
        Geometry::Sphere { .. } => ShapeKind::Sphere,
        Geometry::Plane { .. } => ShapeKind::Plane,
        Geometry::Disc { .. } => ShapeKind::Disc,
        Geometry::Triangles(_) => ShapeKind::Triangle,
        Geometry::Box { .. } => ShapeKind::Box,
        Geometry::Quadric { .. } => ShapeKind::Quadric,
    })
}

/// The formulation `config` uses for `kind`.
#[must_use]
pub fn formulation_of(config: &IntersectConfig, kind: ShapeKind) -> Formulation {
    match kind {
        ShapeKind::Sphere => Formulation::Sphere(config.sphere),
        ShapeKind::Plane => Formulation::Plane(config.plane),
        ShapeKind::Disc => Formulation::Disc(config.disc),
        ShapeKind::Triangle => Formulation::Triangle(config.triangle),
        ShapeKind::Quadric => Formulation::Quadric(config.quadric),
        ShapeKind::Box => Formulation::Box(config.boxes),
    }
}

/// The `render` flag of a kind (`sphere` for `--sphere`).
#[must_use]
pub fn kind_flag(kind: ShapeKind) -> String {
    format!("{kind:?}").to_lowercase()
}

/// The method name of a formulation (`haines` for `sphere/haines`).
#[must_use]
pub fn method_name(f: Formulation) -> String {
    let name = f.name();
    name.split_once('/').map_or(name, |(_, m)| m).to_string()
}

/// The flags of a candidate, in command-line order: `precision`, one per kind present (none
/// for a certified precision, which ignores them), `offset`, and `integrator` when given.
#[must_use]
pub fn choice_flags(
    cand: &Candidate,
    kinds: &[ShapeKind],
    integrator: Option<IntegratorKind>,
) -> Vec<(String, String)> {
    let mut out = vec![("precision".to_string(), cand.precision.name())];
    if let Some(i) = integrator {
        out.push(("integrator".into(), i.to_string()));
    }
    let kinds = if cand.precision.certified() {
        &[]
    } else {
        kinds
    };
    for &k in kinds {
        out.push((kind_flag(k), method_name(formulation_of(&cand.config, k))));
    }
    out.push(("offset".into(), cand.offset.to_string()));
    out
}

/// The argument vector of `raycheck render SCENE --flag value …` for a candidate.
#[must_use]
pub fn command_argv(scene: &str, flags: &[(String, String)]) -> Vec<String> {
    let mut argv = vec!["raycheck".to_string(), "render".into(), scene.to_string()];
    for (f, v) in flags {
        argv.push(format!("--{f}"));
        argv.push(v.clone());
    }
    argv
}

/// An argument vector as one shell line (words quoted where the shell would split them).
#[must_use]
pub fn shell_line(argv: &[String]) -> String {
    argv.iter()
        .map(|a| {
            let plain = !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-_./:=+,@".contains(c));
            if plain {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', r"'\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The reasons a row fails, one line per finding: property, shape, count, pixels, detail.
#[must_use]
pub fn reasons(m: &Metrics) -> Vec<String> {
    m.findings
        .iter()
        .map(|f| {
            let shape = match (&f.shape, &f.shape_type) {
                (Some(s), Some(t)) => format!("on shapes[{s}] ({t})"),
                (Some(s), None) => format!("on shapes[{s}]"),
                _ => "beyond the camera rays' hits".into(),
            };
            let other = f
                .other_shape
                .map(|o| format!(" (hit shapes[{o}] instead)"))
                .unwrap_or_default();
            let pixels = if f.pixels.is_empty() {
                String::new()
            } else {
                let p: Vec<String> = f
                    .pixels
                    .iter()
                    .map(|[x, y]| format!("({x}, {y})"))
                    .collect();
                format!(" at pixels {}", p.join(" "))
            };
            let detail = if f.detail.is_empty() {
                String::new()
            } else {
                format!("; {}", f.detail)
            };
            format!(
                "{} {shape}{other}: {}{pixels}{detail}",
                f.property.name(),
                f.count
            )
        })
        .collect()
}

/// True when `m` has no geometric failure on a shape of `kind` (for composing per kind).
fn clean_for_kind(loaded: &LoadedScene, m: &Metrics, kind: ShapeKind) -> bool {
    let on_kind = |s: Option<usize>| s.and_then(|s| shape_kind(loaded, s)) == Some(kind);
    !m.findings
        .iter()
        .any(|f| f.property.is_geometric() && (on_kind(f.shape) || on_kind(f.other_shape)))
}

/// True when `m` has no self-hit.
fn clean_offset(m: &Metrics) -> bool {
    !m.findings.iter().any(|f| !f.property.is_geometric())
}

/// Two costs closer than this fraction are treated as equal (single-thread timings of one small
/// render vary by about this much on a shared machine); among equals the narrower precision is
/// preferred.
pub const COST_MARGIN: f64 = 0.25;

/// A rung is explored beyond its base unless the base costs more than this many times the best
/// passing candidate so far: a rung's formulations and offsets change its cost by less than
/// that (Möller–Trumbore against watertight triangles, the largest spread seen, is about 1.5×),
/// while the next rung up the ladder (`dd`, MPFR) costs 10× or more.
pub const EXPLORE_FACTOR: f64 = 2.0;

/// The passing rows in order of preference: repeatedly the `preferred` of the remaining rows,
/// listed cheapest first — among the rows within [`COST_MARGIN`] of the cheapest, the one of
/// fewest significand bits, then a plain rung before a certified one of the same bits (what
/// passes without certification does not need it), then the first in a fixed order —
/// formulations, then offset, each in its list's order ([`IntersectConfig`]'s order,
/// [`OffsetStrategy::rank`]) — and of rows equal in all that (an `epsilon:E` and the default
/// epsilon, two rungs of the same bits) the cheaper. Why not the cheapest among those: costs
/// within the margin are equal as far as the timing can tell, so picking the cheapest would let
/// timing noise (another load, another machine) change the advice from run to run.
#[must_use]
pub fn preference(rows: &[Row]) -> Vec<usize> {
    let mut left: Vec<usize> = (0..rows.len())
        .filter(|&i| rows[i].metrics.passes())
        .collect();
    let ns = |i: usize| rows[i].metrics.ns_per_ray;
    // Cheapest first (a stable sort: equal costs in row order), so that `preferred` gives equal
    // tie keys to the cheaper.
    left.sort_by(|&a, &b| ns(a).total_cmp(&ns(b)));
    let mut out = Vec::with_capacity(left.len());
    while !left.is_empty() {
        // No row within the margin (a NaN or negative cost, which a timing does not give):
        // the cheapest.
        let k = preferred(rows, &left).unwrap_or(0);
        out.push(left.remove(k));
    }
    out
}

/// The place in `among` (indices of `rows`) of the preferred row: among those within
/// [`COST_MARGIN`] of the cheapest of `among` (by `f64::total_cmp`), the least by the tie key
/// `(bits, certified, config, offset rank)` ([`preference`] says why these), and of rows with
/// equal keys the first in `among`. That last rule is the callers' to set by their order:
/// [`preference`] lists `among` cheapest first, so equal keys go to the cheaper; stage 4 of the
/// search lists the base first, so the base's own `epsilon:E` wins over the default epsilon of
/// the same rank whichever is cheaper. `None` when no row lies within the margin: `among` empty,
/// or its cheapest cost NaN or negative.
fn preferred(rows: &[Row], among: &[usize]) -> Option<usize> {
    let ns = |i: usize| rows[i].metrics.ns_per_ray;
    let fastest = among.iter().map(|&i| ns(i)).min_by(f64::total_cmp)?;
    let limit = fastest * (1.0 + COST_MARGIN);
    among
        .iter()
        .enumerate()
        .filter(|&(_, &i)| ns(i) <= limit)
        .min_by_key(|&(_, &i)| {
            let c = &rows[i].candidate;
            let p = c.precision;
            (p.bits(), p.certified(), c.config, c.offset.rank())
        })
        .map(|(k, _)| k)
}

/// Verifies the passing rows in order of preference until one holds; returns its index.
fn verify_in_order(
    rows: &mut [Row],
    verify: &mut dyn FnMut(&Candidate) -> Result<Verification, String>,
) -> Option<usize> {
    // Configurations whose verification failed on a geometric property: their other offsets
    // would fail the same way (the geometry does not depend on the offset).
    let mut failed: Vec<(Precision, IntersectConfig)> = Vec::new();
    for i in preference(rows) {
        let key = (rows[i].candidate.precision, rows[i].candidate.config);
        if rows[i].verification.is_some() || failed.contains(&key) {
            // Verified before and failed (a passing one would have ended the search).
            continue;
        }
        let v = verify(&rows[i].candidate);
        let passed = v.as_ref().is_ok_and(|v| v.passed);
        rows[i].verification = Some(v.unwrap_or_else(|message| Verification {
            passed: false,
            width: 0,
            height: 0,
            argv: Vec::new(),
            metrics: Metrics::default(),
            error: Some(message),
        }));
        if passed {
            return Some(i);
        }
        let geometric = rows[i]
            .verification
            .as_ref()
            .is_some_and(|v| v.metrics.findings.iter().any(|f| f.property.is_geometric()));
        if geometric {
            failed.push(key);
        }
    }
    None
}

/// The advisor's state while searching.
struct Search<'a> {
    loaded: &'a LoadedScene,
    settings: &'a Settings,
    truth: Truth,
    meshes: Vec<ClosedShape>,
    leaks: Vec<((Precision, TriangleMethod), LeakCount)>,
    pool: rayon::ThreadPool,
    rows: Vec<Row>,
}

impl Search<'_> {
    /// Measures `cand` (once: a configuration already measured is not measured again) and
    /// returns its row index.
    fn measure(&mut self, cand: Candidate, stage: Stage) -> usize {
        if let Some(i) = self.rows.iter().position(|r| r.candidate == cand) {
            return i;
        }
        let key = (cand.precision, cand.config.triangle);
        let known = self
            .leaks
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, l)| l.clone());
        let (metrics, leaks) = measure(
            self.loaded,
            &cand,
            &self.settings.options,
            &self.truth,
            &self.meshes,
            known.clone(),
            self.settings.tolerance_ulps,
            &self.pool,
        );
        if known.is_none() {
            self.leaks.push((key, leaks));
        }
        self.rows.push(Row {
            candidate: cand,
            stage,
            metrics,
            verification: None,
        });
        self.rows.len() - 1
    }

    /// Stages 2–4 for one precision, from its base row.
    fn explore(&mut self, base: usize, kinds: &[ShapeKind], vary_offsets: bool) {
        let b = self.rows[base].candidate;
        // A certified rung answers with its own intersector whatever formulation is asked for
        // (`Real::CERTIFIED`): varying them would only measure the same geometry again, and
        // let timing noise pick a formulation flag that does nothing.
        let kinds = if b.precision.certified() { &[] } else { kinds };
        let mut per_kind: Vec<(ShapeKind, Vec<usize>)> = Vec::new();
        for &k in kinds {
            let mut rows = vec![base];
            for f in Formulation::ALL.into_iter().filter(|f| f.kind() == k) {
                let cand = Candidate {
                    config: b.config.with(f),
                    ..b
                };
                rows.push(self.measure(cand, Stage::Formulation));
            }
            per_kind.push((k, rows));
        }
        let mut offsets = vec![base];
        if vary_offsets {
            for o in OffsetStrategy::ALL {
                offsets.push(self.measure(Candidate { offset: o, ..b }, Stage::Offset));
            }
        }
        // Stage 4: the cheapest clean formulation per kind and the cheapest clean offset, costs
        // within COST_MARGIN counting as equal and the fixed order deciding among equals (the
        // rule of `preference`, so that timing noise does not change what is composed). Every
        // row here is of the base's precision, so of the tie key only the formulations and the
        // offset differ. Unlike `preference`, equal keys go to the first listed, not to the
        // cheaper: the base, listed first, keeps its own `epsilon:E` over the default epsilon
        // of `OffsetStrategy::ALL` (the same rank) whichever of the two is cheaper.
        let cheapest = |rows: &[usize], ok: &dyn Fn(&Metrics) -> bool| -> Option<usize> {
            let clean: Vec<usize> = rows
                .iter()
                .copied()
                .filter(|&i| ok(&self.rows[i].metrics))
                .collect();
            preferred(&self.rows, &clean).map(|k| clean[k])
        };
        let mut config = b.config;
        for (k, rows) in &per_kind {
            let Some(i) = cheapest(rows, &|m| clean_for_kind(self.loaded, m, *k)) else {
                return;
            };
            config = config.with(formulation_of(&self.rows[i].candidate.config, *k));
        }
        let Some(o) = cheapest(&offsets, &clean_offset) else {
            return;
        };
        let cand = Candidate {
            precision: b.precision,
            config,
            offset: self.rows[o].candidate.offset,
        };
        self.measure(cand, Stage::Composed);
    }
}

/// Advises on `loaded` (its camera already sized for the measurement): see the
/// [module docs](self). `verify` renders a candidate through the command line's path and
/// re-checks it (`Err` when it cannot run: the candidate counts as not verified).
///
/// # Errors
/// [`AdviseError::Pool`] when the timing renders' pool cannot be built.
pub fn advise(
    loaded: &LoadedScene,
    settings: &Settings,
    verify: &mut dyn FnMut(&Candidate) -> Result<Verification, String>,
) -> Result<Advice, AdviseError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .build()
        .map_err(|e| AdviseError::Pool {
            threads: settings.threads,
            message: e.to_string(),
        })?;
    let kinds = kinds_present(loaded);
    let closed = closed_meshes(loaded, LEAK_ORIGINS);
    let mut s = Search {
        loaded,
        settings,
        truth: ground_truth(loaded),
        meshes: closed,
        leaks: Vec::new(),
        pool,
        rows: Vec::new(),
    };
    // Stage 1: every rung's base, then the rungs in increasing base cost.
    let base_config = IntersectConfig::for_scene(loaded);
    let mut bases: Vec<usize> = Precision::ALL
        .iter()
        .map(|&p| {
            s.measure(
                Candidate {
                    precision: p,
                    config: base_config,
                    offset: settings.options.offset,
                },
                Stage::Base,
            )
        })
        .collect();
    bases.sort_by(|&a, &b| {
        s.rows[a]
            .metrics
            .ns_per_ray
            .total_cmp(&s.rows[b].metrics.ns_per_ray)
    });
    let offsets_varied = s
        .rows
        .iter()
        .any(|r| r.metrics.shadow_rays + r.metrics.secondary_rays > 0);
    // Explore the rungs cheapest base first; a rung whose base costs more than
    // EXPLORE_FACTOR times the best passing candidate is left for later.
    let mut skipped: Vec<usize> = Vec::new();
    for &base in &bases {
        let best = preference(&s.rows)
            .first()
            .map(|&i| s.rows[i].metrics.ns_per_ray);
        if best.is_some_and(|c| s.rows[base].metrics.ns_per_ray > c * EXPLORE_FACTOR) {
            skipped.push(base);
            continue;
        }
        s.explore(base, &kinds, offsets_varied);
    }
    // Verify in order of preference; the first that holds is the choice. If none holds, the
    // skipped rungs are explored after all and their candidates verified.
    let mut best = verify_in_order(&mut s.rows, verify);
    if best.is_none() && !skipped.is_empty() {
        for &base in &skipped {
            s.explore(base, &kinds, offsets_varied);
        }
        skipped.clear();
        best = verify_in_order(&mut s.rows, verify);
    }
    let skipped: Vec<Precision> = skipped
        .iter()
        .map(|&b| s.rows[b].candidate.precision)
        .collect();
    // Cheapest first; the choice's index follows its row.
    let chosen = best.map(|i| s.rows[i].candidate);
    let mut rows = s.rows;
    rows.sort_by(|a, b| a.metrics.ns_per_ray.total_cmp(&b.metrics.ns_per_ray));
    let choice = chosen.and_then(|c| rows.iter().position(|r| r.candidate == c));
    Ok(Advice {
        kinds,
        tolerance_ulps: settings.tolerance_ulps,
        width: loaded.camera.width,
        height: loaded.camera.height,
        rows,
        skipped,
        choice,
        closed_meshes: s.meshes.iter().map(|m| m.shape).collect(),
        offsets_varied,
    })
}

/// Re-checks a configuration on `loaded` (its camera sized for the verification) against a
/// fresh ground truth: every property measured again ([`measure()`]).
///
/// # Errors
/// [`AdviseError::Pool`] when the timing render's pool cannot be built.
pub fn recheck(
    loaded: &LoadedScene,
    cand: &Candidate,
    settings: &Settings,
) -> Result<Metrics, AdviseError> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .build()
        .map_err(|e| AdviseError::Pool {
            threads: settings.threads,
            message: e.to_string(),
        })?;
    let truth = ground_truth(loaded);
    let meshes = closed_meshes(loaded, LEAK_ORIGINS);
    let (m, _) = measure(
        loaded,
        cand,
        &settings.options,
        &truth,
        &meshes,
        None,
        settings.tolerance_ulps,
        &pool,
    );
    Ok(m)
}

/// The JSON form of the advice.
#[derive(Serialize)]
pub struct AdviceJson {
    /// The scene as given.
    pub scene: String,
    /// The tolerance, ULPs of each candidate's precision.
    pub tolerance_ulps: f64,
    /// The ground truth: precision and formulations.
    pub ground_truth: BTreeMap<String, String>,
    /// The measurement grid `[width, height]`.
    pub size: [u32; 2],
    /// Every measured candidate, cheapest first.
    pub candidates: Vec<CandidateJson>,
    /// Rungs not explored beyond their base.
    pub skipped: Vec<String>,
    /// The chosen flags (`precision`, each kind present, `offset`), or null.
    pub choice: Option<BTreeMap<String, String>>,
    /// The `raycheck render …` command line of the choice, or null.
    pub command: Option<String>,
}

/// One candidate in the JSON.
#[derive(Serialize)]
pub struct CandidateJson {
    /// The flags (as `choice`).
    pub flags: BTreeMap<String, String>,
    /// The search step that made it.
    pub stage: Stage,
    /// True when every property held.
    pub passes: bool,
    /// True when it is the choice.
    pub chosen: bool,
    /// One line per failing property.
    pub reasons: Vec<String>,
    /// The measurements.
    pub metrics: Metrics,
    /// The verification, when one was run.
    pub verification: Option<Verification>,
}

impl Advice {
    /// The JSON form, with the scene as given and the integrator flag (if any).
    #[must_use]
    pub fn to_json(&self, scene: &str, integrator: Option<IntegratorKind>) -> AdviceJson {
        let flags = |c: &Candidate| -> BTreeMap<String, String> {
            choice_flags(c, &self.kinds, integrator)
                .into_iter()
                .collect()
        };
        let gt = Candidate {
            precision: ground_truth_precision(),
            config: ground_truth_config(),
            offset: OffsetStrategy::None,
        };
        let mut ground: BTreeMap<String, String> = flags(&gt);
        ground.remove("offset");
        ground.remove("integrator");
        ground.insert("integrator".into(), "aov".into());
        let chosen = self.choice.map(|i| &self.rows[i].candidate);
        AdviceJson {
            scene: scene.to_string(),
            tolerance_ulps: self.tolerance_ulps,
            ground_truth: ground,
            size: [self.width, self.height],
            candidates: self
                .rows
                .iter()
                .enumerate()
                .map(|(i, r)| CandidateJson {
                    flags: flags(&r.candidate),
                    stage: r.stage,
                    passes: r.metrics.passes(),
                    chosen: self.choice == Some(i),
                    reasons: reasons(&r.metrics),
                    metrics: r.metrics.clone(),
                    verification: r.verification.clone(),
                })
                .collect(),
            skipped: self.skipped.iter().map(|p| p.name()).collect(),
            choice: chosen.map(flags),
            command: chosen.map(|c| {
                shell_line(&command_argv(
                    scene,
                    &choice_flags(c, &self.kinds, integrator),
                ))
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::SphereMethod;

    fn row(precision: Precision, sphere: SphereMethod, ns_per_ray: f64) -> Row {
        Row {
            candidate: Candidate {
                precision,
                config: IntersectConfig {
                    sphere,
                    ..IntersectConfig::default()
                },
                offset: OffsetStrategy::ErrorBound,
            },
            stage: Stage::Formulation,
            metrics: Metrics {
                ns_per_ray,
                ..Metrics::default()
            },
            verification: None,
        }
    }

    /// A certified precision ignores formulations: its advised command names none.
    #[test]
    fn a_certified_choice_names_no_formulation() {
        use crate::shapes::SphereMethod::Haines;
        let kinds = [ShapeKind::Sphere, ShapeKind::Plane];
        let names = |p: Precision| -> Vec<String> {
            choice_flags(&row(p, Haines, 1.0).candidate, &kinds, None)
                .into_iter()
                .map(|(f, _)| f)
                .collect()
        };
        assert_eq!(names(Precision::Adaptive), ["precision", "offset"]);
        assert_eq!(
            names(Precision::F32),
            ["precision", "sphere", "plane", "offset"]
        );
    }

    /// Costs within the margin count as equal: which of two such candidates is measured
    /// cheaper must not change the preference (timing noise would change the advice), while
    /// fewer bits still win within the margin and a candidate beyond it comes later.
    #[test]
    fn timing_noise_within_the_margin_does_not_change_the_preference() {
        use SphereMethod::{Algebraic, Geometric, Haines};
        let order = |rows: &[Row]| -> Vec<(Precision, SphereMethod)> {
            preference(rows)
                .into_iter()
                .map(|i| (rows[i].candidate.precision, rows[i].candidate.config.sphere))
                .collect()
        };
        let a = [
            row(Precision::F32, Haines, 100.0),
            row(Precision::F32, Geometric, 110.0),
            row(Precision::F64, Algebraic, 95.0),
            row(Precision::F32, Algebraic, 300.0),
        ];
        let mut b = a.clone();
        b[0].metrics.ns_per_ray = 112.0;
        b[1].metrics.ns_per_ray = 99.0;
        let expected = vec![
            (Precision::F32, Geometric),
            (Precision::F32, Haines),
            (Precision::F64, Algebraic),
            (Precision::F32, Algebraic),
        ];
        assert_eq!(order(&a), expected);
        assert_eq!(order(&b), expected);
    }

    /// Of two rows equal in the tie key (an `epsilon:E` and the default epsilon), `preferred`
    /// takes the first listed — stage 4 lists the base first, so the base's own epsilon is
    /// composed — while `preference`, listing them cheapest first, puts the cheaper first.
    #[test]
    fn equal_tie_keys_go_to_the_first_listed_and_in_preference_to_the_cheaper() {
        let with = |offset: OffsetStrategy, ns: f64| Row {
            candidate: Candidate {
                offset,
                ..row(Precision::F32, SphereMethod::Haines, ns).candidate
            },
            ..row(Precision::F32, SphereMethod::Haines, ns)
        };
        let rows = [
            with(OffsetStrategy::Epsilon(1e-3), 110.0),
            with(OffsetStrategy::Epsilon(1e-4), 100.0),
            with(OffsetStrategy::Scaled, 90.0),
        ];
        // `preferred` answers a place in `among`; the row it names:
        let pick = |rows: &[Row], among: &[usize]| preferred(rows, among).map(|k| among[k]);
        assert_eq!(pick(&rows, &[0, 1, 2]), Some(0));
        assert_eq!(pick(&rows, &[1, 0, 2]), Some(1));
        assert_eq!(preference(&rows), [1, 0, 2]);
        // Beyond the margin of the cheapest, the fixed order no longer decides.
        let far = [
            with(OffsetStrategy::None, 200.0),
            with(OffsetStrategy::Scaled, 90.0),
        ];
        assert_eq!(pick(&far, &[0, 1]), Some(1));
        assert_eq!(pick(&far, &[]), None);
    }
}
