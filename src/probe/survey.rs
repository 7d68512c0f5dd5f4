//! The error survey: for each formulation × precision, how `t` compares with the oracle's.

use rand::rngs::SmallRng;
use rand::SeedableRng;
use rayon::prelude::*;

use crate::geometry::Ray;
use crate::oracle::{exact_hit, ulp_error, ExactHit};
use crate::real::{Precision, Real};
use crate::shapes::{Formulation, Shape, ShapeKind};
use crate::with_real;

use super::{random_query, triangle_case_query, TriangleCase};

/// How one formulation's answer compares with the oracle's on one query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outcome {
    /// Both say "no hit".
    BothMiss,
    /// Both hit; the signed error of `t` in ULPs of the precision under test.
    Hit(f64),
    /// The formulation hits where the oracle says there is no hit.
    FalseHit,
    /// The formulation misses a hit the oracle finds.
    FalseMiss,
}

/// Runs formulation `f` in `R` on the query and compares with `oracle` (the exact answer for the
/// query as represented in `R`).
#[must_use]
pub fn outcome<R: Real>(
    f: Formulation,
    shape: &Shape<R>,
    ray: &Ray<R>,
    oracle: Option<&ExactHit>,
) -> Outcome {
    let hit = shape.intersect(f, ray, &R::zero(), &R::infinity());
    match (hit, oracle) {
        (None, None) => Outcome::BothMiss,
        (Some(_), None) => Outcome::FalseHit,
        (None, Some(_)) => Outcome::FalseMiss,
        (Some(h), Some(o)) => Outcome::Hit(ulp_error(&h.t, &o.t)),
    }
}

/// The statistics of one (formulation, precision, scale) cell.
#[derive(Clone, Debug, Default)]
pub struct Cell {
    /// Queries run.
    pub queries: u64,
    /// Queries where both hit.
    pub hits: u64,
    /// False hits.
    pub false_hits: u64,
    /// False misses.
    pub false_misses: u64,
    /// |ULP error| of every common hit, sorted.
    pub abs_ulps: Vec<f64>,
}

impl Cell {
    fn push(&mut self, o: Outcome) {
        self.queries += 1;
        match o {
            Outcome::BothMiss => {}
            Outcome::FalseHit => self.false_hits += 1,
            Outcome::FalseMiss => self.false_misses += 1,
            Outcome::Hit(e) => {
                self.hits += 1;
                self.abs_ulps.push(e.abs());
            }
        }
    }
    /// The `q`-quantile of |ULP error| (NaN when there were no common hits).
    #[must_use]
    pub fn quantile(&self, q: f64) -> f64 {
        if self.abs_ulps.is_empty() {
            return f64::NAN;
        }
        let i = ((self.abs_ulps.len() - 1) as f64 * q).round() as usize;
        self.abs_ulps[i]
    }
    /// The largest |ULP error|.
    #[must_use]
    pub fn max(&self) -> f64 {
        self.abs_ulps.last().copied().unwrap_or(f64::NAN)
    }
}

/// One row of the survey table.
#[derive(Clone, Debug)]
pub struct Row {
    /// Formulation.
    pub formulation: Formulation,
    /// Precision.
    pub precision: Precision,
    /// The query family: `random` (unit-size primitives) or a [`TriangleCase`] name.
    pub case: &'static str,
    /// Distance of the primitives from the origin.
    pub scale: f64,
    /// Statistics.
    pub cell: Cell,
}

/// The oracle's answers for one query, for the `f32` representation and the exact `f64` one.
struct Answers {
    shape32: Shape<f32>,
    ray32: Ray<f32>,
    exact32: Option<ExactHit>,
    exact64: Option<ExactHit>,
}

fn run_one<R: Real>(
    f: Formulation,
    shape: &Shape<f64>,
    ray: &Ray<f64>,
    oracle: Option<&ExactHit>,
) -> Outcome {
    outcome::<R>(f, &shape.cast::<R>(), &ray.cast::<R>(), oracle)
}

/// Runs the survey: for every shape kind in `kinds` and every `scale` (primitives at a random
/// point at that distance from the origin), `rays` random queries, each answered by the oracle and
/// by every formulation of that kind in every precision of `precisions`. Deterministic for a seed
/// whatever the thread count.
#[must_use]
pub fn survey(
    kinds: &[ShapeKind],
    scales: &[f64],
    precisions: &[Precision],
    rays: u64,
    seed: u64,
) -> Vec<Row> {
    let mut rows = Vec::new();
    for &kind in kinds {
        for (si, &scale) in scales.iter().enumerate() {
            let base = seed ^ ((kind as u64) << 56) ^ ((si as u64) << 48);
            rows.extend(survey_family(
                kind,
                "random",
                scale,
                precisions,
                rays,
                base,
                |rng| {
                    // The primitives sit at a random point at distance `scale`.
                    let dir = super::random_unit(rng);
                    let offset = [dir[0] * scale, dir[1] * scale, dir[2] * scale];
                    random_query(kind, offset, rng)
                },
            ));
        }
    }
    rows
}

/// The survey of the hard triangle cases ([`TriangleCase`]): large triangles, large triangles
/// grazed from just above, and large triangles far from the origin, `rays` queries each, every
/// triangle formulation in every precision. Where the watertight test's sheared `T/det` loses
/// `t` (issue 10) and the supporting plane does not.
#[must_use]
pub fn survey_triangle_cases(precisions: &[Precision], rays: u64, seed: u64) -> Vec<Row> {
    TriangleCase::ALL
        .iter()
        .enumerate()
        .flat_map(|(ci, &case)| {
            let base = seed ^ (0xA5 << 56) ^ ((ci as u64) << 48);
            survey_family(
                ShapeKind::Triangle,
                case.name(),
                case.distance(),
                precisions,
                rays,
                base,
                move |rng| triangle_case_query(case, rng),
            )
        })
        .collect()
}

/// `rays` queries drawn by `draw` (seeded by `base ^ i`), every formulation of `kind` in every
/// precision, one row per (formulation, precision).
fn survey_family(
    kind: ShapeKind,
    case: &'static str,
    scale: f64,
    precisions: &[Precision],
    rays: u64,
    base: u64,
    draw: impl Fn(&mut SmallRng) -> (Shape<f64>, Ray<f64>) + Sync,
) -> Vec<Row> {
    let formulations: Vec<Formulation> = Formulation::ALL
        .into_iter()
        .filter(|f| f.kind() == kind)
        .collect();
    let empty = || vec![Cell::default(); formulations.len() * precisions.len()];
    let cells = (0..rays)
        .into_par_iter()
        .fold(empty, |mut cells, i| {
            let mut rng = SmallRng::seed_from_u64(base ^ i);
            let (shape, ray) = draw(&mut rng);
            let shape32 = shape.cast::<f32>();
            let ray32 = ray.cast::<f32>();
            let answers = Answers {
                exact32: exact_hit(&shape32, &ray32, &0.0, &f32::INFINITY),
                exact64: exact_hit(&shape, &ray, &0.0, &f64::INFINITY),
                shape32,
                ray32,
            };
            for (fi, &f) in formulations.iter().enumerate() {
                for (pi, &p) in precisions.iter().enumerate() {
                    let o = match p {
                        Precision::F32 => outcome::<f32>(
                            f,
                            &answers.shape32,
                            &answers.ray32,
                            answers.exact32.as_ref(),
                        ),
                        Precision::Mp(24) => run_one::<crate::real::Mp<24>>(
                            f,
                            &answers.shape32.cast(),
                            &answers.ray32.cast(),
                            answers.exact32.as_ref(),
                        ),
                        p => with_real!(p, R => run_one::<R>(
                            f,
                            &shape,
                            &ray,
                            answers.exact64.as_ref()
                        )),
                    };
                    cells[fi * precisions.len() + pi].push(o);
                }
            }
            cells
        })
        .reduce(empty, |mut a, b| {
            for (x, y) in a.iter_mut().zip(b) {
                x.queries += y.queries;
                x.hits += y.hits;
                x.false_hits += y.false_hits;
                x.false_misses += y.false_misses;
                x.abs_ulps.extend(y.abs_ulps);
            }
            a
        });
    let mut rows = Vec::new();
    for (fi, &f) in formulations.iter().enumerate() {
        for (pi, &p) in precisions.iter().enumerate() {
            let mut cell = cells[fi * precisions.len() + pi].clone();
            cell.abs_ulps.sort_by(f64::total_cmp);
            rows.push(Row {
                formulation: f,
                precision: p,
                case,
                scale,
                cell,
            });
        }
    }
    rows
}

/// Formats a number of ULPs compactly (`0.31`, `12`, `3.1e5`).
#[must_use]
pub fn fmt_ulps(x: f64) -> String {
    if x.is_nan() {
        "—".into()
    } else if x == 0.0 {
        "0".into()
    } else if x < 10.0 {
        format!("{x:.2}")
    } else if x < 1e4 {
        format!("{x:.0}")
    } else {
        format!("{x:.1e}")
    }
}

/// The survey as a Markdown table.
#[must_use]
pub fn markdown_table(rows: &[Row]) -> String {
    let mut s = String::from(
        "| formulation | precision | case | distance | queries | common hits | false hits | false misses | median ulp | p99 ulp | max ulp |\n|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let c = &r.cell;
        s += &format!(
            "| {} | {} | {} | {:e} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.formulation,
            r.precision,
            r.case,
            r.scale,
            c.queries,
            c.hits,
            c.false_hits,
            c.false_misses,
            fmt_ulps(c.quantile(0.5)),
            fmt_ulps(c.quantile(0.99)),
            fmt_ulps(c.max()),
        );
    }
    s
}
