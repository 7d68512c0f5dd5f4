//! The probe table: every intersector × precision × offset strategy measured at one magnitude, the
//! library side of `raycheck probe`.
//!
//! For each formulation and precision, [`probe`] draws `rays` random queries whose primitives sit
//! at distance `magnitude` from the origin ([`Family::Random`], unit-size primitives) and
//! measures, through the one survey engine ([`survey_range`]) and against the exact oracle:
//!
//! - the ULP error of `t` on common hits (median, p99, max) and the false hit/miss counts;
//! - **bound violations**: hits whose error box `[p − p_error, p + p_error]` contains no point of
//!   the exact surface (decided exactly; for quadrics, whose bound is first-order, a measured
//!   estimate — see [`super::experiments::BoxVerdict::NoSignChange`]);
//! - **point violations**: hits whose exact-hit-point bound ([`crate::shapes::Shape::hit_bound`],
//!   `[p − hit_error, p + hit_error]`) does not contain the exact hit point `o + t_exact·d`
//!   (decided exactly, [`super::experiments::error_box_contains_exact_hit`]); every formulation
//!   claims this bound, so any violation is a broken guarantee;
//! - the time per intersection test (a sequential pass, so it is a per-core figure);
//! - per offset strategy, the **re-hit rate**: from each hit, [`REHIT_DIRECTIONS`] rays into the
//!   outgoing hemisphere (half unbounded, half shadow rays to points), any second hit on the same
//!   primitive counting (see [`super::experiments::depart`] for when none is possible);
//! - for triangle formulations, the **leak rate**: rays from strictly inside random closed unit
//!   meshes at that distance (random, vertex, edge and grazing aims, a quarter each), any that
//!   hits no triangle counting.
//!
//! Each query is generated from its own seed (the kit's one rule,
//! [`crate::testkit::queries::query_seed`]), so the table is the same whatever the thread count,
//! and a part of the query indices can run on its own: [`probe_part`] (behind
//! `raycheck probe --partition I/N`, see [`super::shard`]) measures one contiguous part and keeps
//! its ULP errors as a mergeable histogram instead of the sorted samples [`probe`] reads its exact
//! quantiles from.

use std::ops::Range;
use std::time::Instant;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::Serialize;

use crate::geometry::Ray;
use crate::offset::OffsetStrategy;
use crate::real::{Precision, Real};
use crate::shapes::{Formulation, Shape, ShapeKind, TriangleMethod};
use crate::testkit::queries::{query, random_unit, Family};
use crate::testkit::survey::{fmt_ulps, survey_range, Cell, Extra, Run};
use crate::with_real;

use super::histogram::UlpHistogram;
use super::shard::Partition;

use super::experiments::{
    depart, error_box_contains_exact_hit, error_box_meets_surface, mesh_hit, respawn, BoxVerdict,
    PointVerdict, Respawn,
};
use crate::testkit::aims::{self, Aim};
use crate::testkit::mesh::{self, ClosedMesh};

/// Spawned rays per hit for the re-hit rate (half unbounded, half shadow rays).
pub const REHIT_DIRECTIONS: usize = 4;

/// What to measure.
#[derive(Clone, Debug)]
pub struct ProbeConfig {
    /// Queries per formulation and precision (and mesh rays per triangle formulation).
    pub rays: u64,
    /// Seed of every random choice.
    pub seed: u64,
    /// Distance of the primitives (and meshes) from the origin.
    pub magnitude: f64,
    /// Only rows whose key `formulation/precision/offset` contains this.
    pub filter: Option<String>,
    /// Precisions to run.
    pub precisions: Vec<Precision>,
}

/// One row: a formulation in a precision with an offset strategy.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ProbeRow {
    /// `formulation/precision/offset`, what `--filter` matches.
    pub key: String,
    /// Formulation name.
    pub formulation: String,
    /// Precision name.
    pub precision: String,
    /// Offset strategy.
    pub offset: String,
    /// Queries run.
    pub queries: u64,
    /// Common hits (both the formulation and the oracle hit).
    pub hits: u64,
    /// Formulation hits where the oracle does not.
    pub false_hits: u64,
    /// Oracle hits the formulation misses.
    pub false_misses: u64,
    /// Median |ULP error| of `t` over common hits.
    pub ulp_median: Option<f64>,
    /// 99th percentile.
    pub ulp_p99: Option<f64>,
    /// Maximum.
    pub ulp_max: Option<f64>,
    /// Hits whose error box misses the exact surface.
    pub bound_violations: u64,
    /// Hits whose bound was checked.
    pub bounds_checked: u64,
    /// Hits whose exact-hit-point bound (`Shape::hit_bound`) misses the exact hit point.
    pub point_violations: u64,
    /// Hits whose exact-hit-point bound was checked (finite, with an exact hit).
    pub points_checked: u64,
    /// Mean nanoseconds per intersection test.
    pub ns_per_test: f64,
    /// Spawned rays for the re-hit rate.
    pub spawned: u64,
    /// Spawned rays that hit their primitive again.
    pub rehits: u64,
    /// Mesh rays from inside (triangle formulations only).
    pub leak_rays: Option<u64>,
    /// Mesh rays that hit nothing.
    pub leaks: Option<u64>,
}

impl ProbeRow {
    /// Re-hit rate (NaN without spawned rays).
    #[must_use]
    pub fn rehit_rate(&self) -> f64 {
        self.rehits as f64 / self.spawned as f64
    }
    /// Leak rate, for triangle formulations.
    #[must_use]
    pub fn leak_rate(&self) -> Option<f64> {
        Some(self.leaks? as f64 / self.leak_rays? as f64)
    }
    /// True when a guarantee the library documents is broken in this row: a bound violation on
    /// a formulation whose bound is not documented as first-order (every one but the quadric),
    /// or any exact-hit-point violation (every formulation claims that bound).
    #[must_use]
    pub fn broken(&self) -> bool {
        (self.bound_violations > 0 && !self.formulation.starts_with("quadric"))
            || self.point_violations > 0
    }
}

/// What the probe measures beyond the survey's [`Cell`], per (formulation, precision): the bound
/// checks and, per offset strategy, the re-hits.
struct Acc {
    bound_violations: u64,
    bounds_checked: u64,
    point_violations: u64,
    points_checked: u64,
    spawned: Vec<u64>,
    rehits: Vec<u64>,
}

/// The probe's [`Extra`]: bound checks and re-hits on each run of the survey.
struct ProbeExtra;

impl Extra for ProbeExtra {
    type Acc = Acc;

    fn empty(&self) -> Acc {
        Acc {
            bound_violations: 0,
            bounds_checked: 0,
            point_violations: 0,
            points_checked: 0,
            spawned: vec![0; OffsetStrategy::ALL.len()],
            rehits: vec![0; OffsetStrategy::ALL.len()],
        }
    }

    fn merge(&self, into: &mut Acc, o: Acc) {
        into.bound_violations += o.bound_violations;
        into.bounds_checked += o.bounds_checked;
        into.point_violations += o.point_violations;
        into.points_checked += o.points_checked;
        for i in 0..into.spawned.len() {
            into.spawned[i] += o.spawned[i];
            into.rehits[i] += o.rehits[i];
        }
    }

    fn measure<R: Real>(&self, run: &Run<'_, R>, acc: &mut Acc) {
        let (shape, ray, f) = (run.shape, run.ray, run.formulation);
        if let Some(h) = run.hit {
            match error_box_meets_surface(shape, &h.p, &h.p_error) {
                BoxVerdict::Meets => acc.bounds_checked += 1,
                BoxVerdict::Misses | BoxVerdict::NoSignChange => {
                    acc.bounds_checked += 1;
                    acc.bound_violations += 1;
                }
                BoxVerdict::Infinite => {}
            }
            // The exact hit point against the lazily computed exact-hit-point bound.
            let (t_min, t_max) = (R::zero(), R::infinity());
            let hb = shape.hit_bound(ray, &t_min, &t_max, h);
            match error_box_contains_exact_hit(shape, ray, &t_min, &t_max, &h.p, &hb.hit_error) {
                PointVerdict::Contains => acc.points_checked += 1,
                PointVerdict::Excludes => {
                    acc.points_checked += 1;
                    acc.point_violations += 1;
                }
                PointVerdict::NoExactHit | PointVerdict::Infinite => {}
            }
        }
        // Re-hits: from the hit, a few directions per strategy (the same for all strategies),
        // drawn from the query's own seed.
        if let Some(dep) = depart(shape, f, ray) {
            let mut rng = SmallRng::seed_from_u64(run.seed ^ 0x5EED);
            let dirs: Vec<([f64; 3], Option<f64>)> = (0..REHIT_DIRECTIONS)
                .map(|k| {
                    let w = random_unit(&mut rng);
                    let to = (k % 2 == 1).then(|| libm::pow(10.0, rng.random_range(-2.0..2.0)));
                    (w, to)
                })
                .collect();
            for (si, s) in OffsetStrategy::ALL.into_iter().enumerate() {
                for &(w, to) in &dirs {
                    match respawn(shape, f, &dep, w, s, to) {
                        Respawn::Excluded => {}
                        Respawn::Clean => acc.spawned[si] += 1,
                        Respawn::Rehit { .. } => {
                            acc.spawned[si] += 1;
                            acc.rehits[si] += 1;
                        }
                    }
                }
            }
        }
    }
}

/// Time budget of one (formulation, precision) timing: passes over the queries stop once it is
/// spent (at least one pass), so a slow MPFR width costs milliseconds, not seconds, while a
/// fast hardware formulation still runs its up to 50 passes.
const TIMING_BUDGET: std::time::Duration = std::time::Duration::from_millis(15);

/// Nanoseconds per intersection test of `f` in `R`, over up to 2000 of the queries of `range`
/// (its first ones), sequentially: up to `20000 / n` passes (1 to 50), stopping once
/// [`TIMING_BUDGET`] is spent. The figure is the median pass's time per test, so a pass slowed by
/// another process (the machine is often shared) does not move it.
fn time_per_test<R: Real>(f: Formulation, cfg: &ProbeConfig, range: &Range<u64>) -> f64 {
    let n = (range.end - range.start).min(2000);
    let queries: Vec<(Shape<R>, Ray<R>)> = (range.start..range.start + n)
        .map(|i| {
            let (s, r) = query(f.kind(), cfg.magnitude, cfg.seed, i);
            (s.cast(), r.cast())
        })
        .collect();
    let (t_min, t_max) = (R::zero(), R::infinity());
    let reps = (20_000 / n.max(1)).clamp(1, 50);
    let start = Instant::now();
    let mut hits = 0u64;
    let mut passes: Vec<f64> = Vec::new();
    while (passes.len() as u64) < reps {
        let pass = Instant::now();
        for (s, r) in &queries {
            hits += u64::from(std::hint::black_box(s.intersect(f, r, &t_min, &t_max)).is_some());
        }
        passes.push(pass.elapsed().as_nanos() as f64);
        if start.elapsed() >= TIMING_BUDGET {
            break;
        }
    }
    std::hint::black_box(hits);
    passes.sort_by(f64::total_cmp);
    passes[passes.len() / 2] / n.max(1) as f64
}

/// A random closed unit mesh at `magnitude` from the origin.
fn probe_mesh(magnitude: f64, rng: &mut SmallRng) -> ClosedMesh {
    let base = match rng.random_range(0..4) {
        0 => mesh::uv_sphere(
            rng.random_range(3..=16),
            1.0,
            rng.random_range(0.0..0.3),
            rng,
        ),
        1 => mesh::cube(),
        2 => mesh::tetrahedron(rng),
        _ => mesh::random_convex(rng.random_range(5..=12), rng),
    };
    let rot = mesh::random_rotation(rng);
    let t = random_unit(rng).map(|c| c * magnitude);
    base.transformed(&rot, 1.0, t)
}

/// Leak counts of triangle formulation `m` in `R` over the mesh rays of indices `range` (each
/// seeded by its index): `(rays, leaks)`.
fn leaks<R: Real>(m: TriangleMethod, cfg: &ProbeConfig, range: &Range<u64>) -> (u64, u64) {
    range
        .clone()
        .into_par_iter()
        .map(|i| {
            let mut rng = SmallRng::seed_from_u64(cfg.seed ^ 0x1EA4 ^ i.wrapping_mul(0x2545_F491));
            let m_ = probe_mesh(cfg.magnitude, &mut rng);
            let (tris, _) = m_.mesh.nondegenerate_triangles::<R>();
            if tris.len() != m_.mesh.triangles.len() {
                return (0, 0);
            }
            let verts = m_.mesh.vertices_in::<R>();
            let aim = Aim::ALL[(i % 4) as usize];
            match aims::inside_ray(&m_, &verts, aim, &mut rng) {
                Some(ray) => (1, u64::from(!mesh_hit(&tris, m, &ray))),
                None => (0, 0),
            }
        })
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
}

fn key(f: Formulation, p: Precision, s: OffsetStrategy) -> String {
    format!("{}/{}/{}", f.name(), p.name(), s)
}

fn wanted(cfg: &ProbeConfig, k: &str) -> bool {
    cfg.filter.as_ref().is_none_or(|s| k.contains(s.as_str()))
}

/// The (formulation, precision) pairs the filter keeps, in table order.
#[must_use]
pub fn selected(cfg: &ProbeConfig) -> Vec<(Formulation, Precision)> {
    let mut out = Vec::new();
    for f in Formulation::ALL {
        for &p in &cfg.precisions {
            if OffsetStrategy::ALL
                .iter()
                .any(|&s| wanted(cfg, &key(f, p, s)))
            {
                out.push((f, p));
            }
        }
    }
    out
}

/// The median, p99 and maximum |ULP error| a row shows.
type UlpSummary = [Option<f64>; 3];

/// The rows of `(f, p)` from its survey counts (`cell`; its samples are not read), the probe's
/// measurements and `ulp` (median, p99, max), with the timing and (for triangles) the leak counts
/// measured here over the query indices `range`.
fn rows_for<R: Real>(
    (f, p): (Formulation, Precision),
    cfg: &ProbeConfig,
    range: &Range<u64>,
    (cell, acc): (&Cell, &Acc),
    [ulp_median, ulp_p99, ulp_max]: UlpSummary,
) -> Vec<ProbeRow> {
    let ns = time_per_test::<R>(f, cfg, range);
    let (leak_rays, leak_count) = match f {
        Formulation::Triangle(m) => {
            let (n, l) = leaks::<R>(m, cfg, range);
            (Some(n), Some(l))
        }
        _ => (None, None),
    };
    OffsetStrategy::ALL
        .into_iter()
        .enumerate()
        .filter(|(_, s)| wanted(cfg, &key(f, p, *s)))
        .map(|(si, s)| ProbeRow {
            key: key(f, p, s),
            formulation: f.name().to_string(),
            precision: p.name(),
            offset: s.to_string(),
            queries: cell.queries,
            hits: cell.hits,
            false_hits: cell.false_hits,
            false_misses: cell.false_misses,
            ulp_median,
            ulp_p99,
            ulp_max,
            bound_violations: acc.bound_violations,
            bounds_checked: acc.bounds_checked,
            point_violations: acc.point_violations,
            points_checked: acc.points_checked,
            ns_per_test: ns,
            spawned: acc.spawned[si],
            rehits: acc.rehits[si],
            leak_rays,
            leaks: leak_count,
        })
        .collect()
}

/// Per pair of `pairs`, the survey's cell (ULP errors sorted) and the probe's counts over the
/// query indices `range`: one survey per shape kind over that kind's pairs (each query's oracle
/// answers shared between them), returned in the order of `pairs`.
fn survey_pairs(
    cfg: &ProbeConfig,
    pairs: &[(Formulation, Precision)],
    range: &Range<u64>,
    tick: &(dyn Fn(u64) + Sync),
) -> Vec<(Cell, Acc)> {
    let mut measured: Vec<Option<(Cell, Acc)>> = pairs.iter().map(|_| None).collect();
    for kind in ShapeKind::ALL {
        let idx: Vec<usize> = (0..pairs.len())
            .filter(|&j| pairs[j].0.kind() == kind)
            .collect();
        if idx.is_empty() {
            continue;
        }
        let cells: Vec<(Formulation, Precision)> = idx.iter().map(|&j| pairs[j]).collect();
        let family = Family::Random {
            kind,
            magnitude: cfg.magnitude,
        };
        let out = survey_range(family, &cells, range.clone(), cfg.seed, &ProbeExtra, tick);
        for (j, r) in idx.into_iter().zip(out) {
            measured[j] = Some(r);
        }
    }
    measured
        .into_iter()
        .map(|m| m.expect("every selected pair is of a listed kind"))
        .collect()
}

/// Runs the probe: one row per formulation × precision × offset the filter keeps, the ULP
/// quantiles exact (nearest rank of the sorted samples). `tick` is called with the number of
/// queries done (for a progress bar).
#[must_use]
pub fn probe(cfg: &ProbeConfig, tick: &(dyn Fn(u64) + Sync)) -> Vec<ProbeRow> {
    let pairs = selected(cfg);
    let range = 0..cfg.rays;
    let measured = survey_pairs(cfg, &pairs, &range, tick);
    let mut rows = Vec::new();
    for ((f, p), (cell, acc)) in pairs.into_iter().zip(measured) {
        let ulp = [
            cell.quantile_opt(0.5),
            cell.quantile_opt(0.99),
            cell.abs_ulps.last().copied(),
        ];
        rows.extend(with_real!(p, R => rows_for::<R>((f, p), cfg, &range, (&cell, &acc), ulp)));
    }
    rows
}

/// Queries per survey pass of [`probe_part`]: the ULP errors are folded into histograms after
/// each pass, so a part's memory does not grow with its share of the queries.
const PASS: u64 = 1 << 20;

/// Runs part `part` of the probe (the query indices [`Partition::range`] of `cfg.rays`, and the
/// same indices of the leak rays): the rows over that part, each with the histogram of its |ULP
/// errors; the row's median and p99 are read off the histogram (see [`UlpHistogram::quantile`]
/// for the resolution), its maximum is exact. `tick` as for [`probe`].
#[must_use]
pub fn probe_part(
    cfg: &ProbeConfig,
    part: Partition,
    tick: &(dyn Fn(u64) + Sync),
) -> Vec<(ProbeRow, UlpHistogram)> {
    let pairs = selected(cfg);
    let range = part.range(cfg.rays);
    // Per pair: the counts (samples drained), the probe's counts, the histogram, the exact max.
    let mut totals: Vec<(Cell, Acc, UlpHistogram, Option<f64>)> = pairs
        .iter()
        .map(|_| {
            (
                Cell::default(),
                ProbeExtra.empty(),
                UlpHistogram::new(),
                None,
            )
        })
        .collect();
    let mut lo = range.start;
    while lo < range.end {
        let hi = lo.saturating_add(PASS).min(range.end);
        for (t, (mut cell, acc)) in
            totals
                .iter_mut()
                .zip(survey_pairs(cfg, &pairs, &(lo..hi), tick))
        {
            // Fold the pass's samples (sorted: the last is its maximum) into the histogram.
            for &x in &cell.abs_ulps {
                t.2.push(x);
            }
            // The larger in the survey's order (`total_cmp`: NaN above `+∞`).
            if let Some(&m) = cell.abs_ulps.last() {
                t.3 = Some(match t.3 {
                    Some(old) if old.total_cmp(&m).is_ge() => old,
                    _ => m,
                });
            }
            cell.abs_ulps = Vec::new();
            t.0.merge(cell);
            ProbeExtra.merge(&mut t.1, acc);
        }
        lo = hi;
    }
    let mut out = Vec::new();
    for ((f, p), (cell, acc, hist, max)) in pairs.into_iter().zip(totals) {
        let ulp = [hist.quantile(0.5, max), hist.quantile(0.99, max), max];
        let rows = with_real!(p, R => rows_for::<R>((f, p), cfg, &range, (&cell, &acc), ulp));
        out.extend(rows.into_iter().map(|r| (r, hist.clone())));
    }
    out
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("—".into(), fmt_ulps)
}

fn fmt_rate(part: u64, whole: u64) -> String {
    if whole == 0 {
        "—".into()
    } else if part == 0 {
        "0".into()
    } else {
        format!("{:.3} %", 100.0 * part as f64 / whole as f64)
    }
}

/// The rows as one Markdown table.
#[must_use]
pub fn markdown_table(rows: &[ProbeRow]) -> String {
    let mut s = String::from(
        "| intersector | precision | offset | leak rate | re-hit rate | median ulp | p99 ulp | max ulp | bound violations | point violations | ns/test |\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let leak = match (r.leaks, r.leak_rays) {
            (Some(l), Some(n)) => fmt_rate(l, n),
            _ => "—".into(),
        };
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {}/{} | {}/{} | {:.0} |\n",
            r.formulation,
            r.precision,
            r.offset,
            leak,
            fmt_rate(r.rehits, r.spawned),
            fmt_opt(r.ulp_median),
            fmt_opt(r.ulp_p99),
            fmt_opt(r.ulp_max),
            r.bound_violations,
            r.bounds_checked,
            r.point_violations,
            r.points_checked,
            r.ns_per_test
        );
    }
    s
}
