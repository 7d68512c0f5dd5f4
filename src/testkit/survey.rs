//! The one survey engine: a [`Family`] of queries (random, grazing or hard-case), each run by
//! every chosen formulation in every chosen precision and compared with the exact oracle. The probe table (`raycheck probe`) and
//! the ULP table (`examples/ulp_table.rs`) are two front ends of it.
//!
//! Each precision runs a query as it represents it: the `f64` query cast to `R` (`f32` and
//! `Mp<24>` round it to 24 bits, `f64` and every wider MPFR width take it exactly), and the oracle
//! answers for that very representation. The oracle is the costly part, so one query's answers
//! are shared by the representations that hold the same values (checked per query, not assumed
//! per type: see `OracleCache`); what is measured is the same as asking the oracle every time.

use rayon::prelude::*;

use crate::geometry::Ray;
use crate::oracle::{exact_hit, ulp_error, ExactHit};
use crate::real::{Precision, Real};
use crate::shapes::{Formulation, Hit, Shape};
use crate::with_real;

use super::queries::{query_seed, Family};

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

impl Outcome {
    /// The outcome of a formulation's `hit` against the oracle's `exact` answer.
    #[must_use]
    pub fn of<R: Real>(hit: Option<&Hit<R>>, exact: Option<&ExactHit>) -> Outcome {
        match (hit, exact) {
            (None, None) => Outcome::BothMiss,
            (Some(_), None) => Outcome::FalseHit,
            (None, Some(_)) => Outcome::FalseMiss,
            (Some(h), Some(o)) => Outcome::Hit(ulp_error(&h.t, &o.t)),
        }
    }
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
    Outcome::of(hit.as_ref(), oracle)
}

/// The statistics of one (formulation, precision) cell.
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
    /// |ULP error| of every common hit (sorted once the survey is done).
    pub abs_ulps: Vec<f64>,
}

impl Cell {
    /// Counts one outcome.
    pub fn push(&mut self, o: Outcome) {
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
    /// Adds another cell's counts (the ULP errors unsorted).
    pub fn merge(&mut self, o: Cell) {
        self.queries += o.queries;
        self.hits += o.hits;
        self.false_hits += o.false_hits;
        self.false_misses += o.false_misses;
        self.abs_ulps.extend(o.abs_ulps);
    }
    /// The `q`-quantile of |ULP error| (the nearest rank), `None` without common hits.
    #[must_use]
    pub fn quantile_opt(&self, q: f64) -> Option<f64> {
        if self.abs_ulps.is_empty() {
            return None;
        }
        let i = ((self.abs_ulps.len() - 1) as f64 * q).round() as usize;
        Some(self.abs_ulps[i])
    }
    /// The `q`-quantile of |ULP error| (NaN when there were no common hits).
    #[must_use]
    pub fn quantile(&self, q: f64) -> f64 {
        self.quantile_opt(q).unwrap_or(f64::NAN)
    }
    /// The largest |ULP error| (NaN when there were no common hits).
    #[must_use]
    pub fn max(&self) -> f64 {
        self.abs_ulps.last().copied().unwrap_or(f64::NAN)
    }
}

/// One formulation's run on one query, as [`Extra::measure`] sees it.
pub struct Run<'a, R: Real> {
    /// The formulation.
    pub formulation: Formulation,
    /// The query as represented in `R`.
    pub shape: &'a Shape<R>,
    /// Its ray, in `R`.
    pub ray: &'a Ray<R>,
    /// The formulation's hit in `(0, ∞)`.
    pub hit: Option<&'a Hit<R>>,
    /// The oracle's answer for this representation.
    pub exact: Option<&'a ExactHit>,
    /// The query's seed ([`query_seed`]), for measurements that draw random numbers of their own.
    pub seed: u64,
}

/// What a front end measures per cell beyond the [`Cell`] (the probe's bound checks and re-hits);
/// `()` measures nothing more.
pub trait Extra: Sync {
    /// The per-cell accumulator.
    type Acc: Send;
    /// An empty accumulator.
    fn empty(&self) -> Self::Acc;
    /// Adds `other` into `into`.
    fn merge(&self, into: &mut Self::Acc, other: Self::Acc);
    /// Measures one run into `acc`.
    fn measure<R: Real>(&self, run: &Run<'_, R>, acc: &mut Self::Acc);
}

impl Extra for () {
    type Acc = ();
    fn empty(&self) {}
    fn merge(&self, _: &mut (), _: ()) {}
    fn measure<R: Real>(&self, _: &Run<'_, R>, _: &mut ()) {}
}

/// One query's oracle answers, by representation: the query as a precision represents it, read
/// back into `f64` (exact for every listed precision, whose values all come from `f64` values),
/// and the oracle's answer for it. A representation is reused only when casting its `f64` form
/// back into the precision gives the precision's own values bit for bit, so a shared answer is
/// always the answer for the very inputs the precision runs.
struct OracleCache(Vec<(Shape<f64>, Ray<f64>, Option<ExactHit>)>);

impl OracleCache {
    /// The oracle's answer for `shape` and `ray` in `R`, computed at most once per set of values.
    fn answer<R: Real>(&mut self, shape: &Shape<R>, ray: &Ray<R>) -> Option<ExactHit> {
        let (s64, r64) = (shape.cast::<f64>(), ray.cast::<f64>());
        // Round-trip check: the f64 form stands for R's values only if it casts back to them.
        let exact_in_f64 = s64.cast::<R>() == *shape && r64.cast::<R>() == *ray;
        if exact_in_f64 {
            if let Some((_, _, e)) = self.0.iter().find(|(s, r, _)| *s == s64 && *r == r64) {
                return e.clone();
            }
        }
        let e = exact_hit(shape, ray, &R::zero(), &R::infinity());
        if exact_in_f64 {
            self.0.push((s64, r64, e.clone()));
        }
        e
    }
}

/// Runs every `(formulation, precision)` of `cells` (all of `family`'s shape kind) on queries
/// `0..rays` of `family` under `seed` ([`Family::query`]), against the oracle; returns each
/// cell's statistics (ULP errors sorted) and `extra`'s accumulator, in the order of `cells`.
/// `tick` is called with the number of runs done (for a progress bar). Deterministic for a seed
/// whatever the thread count.
///
/// # Panics
/// When a formulation of `cells` is not of the family's shape kind.
pub fn survey_cells<E: Extra>(
    family: Family,
    cells: &[(Formulation, Precision)],
    rays: u64,
    seed: u64,
    extra: &E,
    tick: &(dyn Fn(u64) + Sync),
) -> Vec<(Cell, E::Acc)> {
    survey_range(family, cells, 0..rays, seed, extra, tick)
}

/// [`survey_cells`] on the query indices `range` only: each query is seeded by its own index
/// ([`query_seed`]), so the cells of disjoint ranges covering `0..rays` add up to those of
/// `0..rays` (counts exactly, ULP errors as a multiset) — how a probe shard runs its part.
///
/// # Panics
/// When a formulation of `cells` is not of the family's shape kind.
pub fn survey_range<E: Extra>(
    family: Family,
    cells: &[(Formulation, Precision)],
    range: std::ops::Range<u64>,
    seed: u64,
    extra: &E,
    tick: &(dyn Fn(u64) + Sync),
) -> Vec<(Cell, E::Acc)> {
    assert!(
        cells.iter().all(|(f, _)| f.kind() == family.kind()),
        "survey_cells: every formulation must be of the family's kind {:?}",
        family.kind()
    );
    let empty = || -> Vec<(Cell, E::Acc)> {
        cells
            .iter()
            .map(|_| (Cell::default(), extra.empty()))
            .collect()
    };
    let mut out = range
        .into_par_iter()
        .fold(empty, |mut acc, i| {
            let (shape, ray) = family.query(seed, i);
            let qseed = query_seed(seed, family, i);
            let mut oracle = OracleCache(Vec::new());
            // Per precision (in the order of first appearance), the query cast and the oracle
            // asked once; then every cell of that precision runs on them.
            for (j, &(_, p)) in cells.iter().enumerate() {
                if cells[..j].iter().any(|&(_, q)| q == p) {
                    continue;
                }
                with_real!(p, R => {
                    let (shape, ray) = (shape.cast::<R>(), ray.cast::<R>());
                    let exact = oracle.answer(&shape, &ray);
                    for (&(f, _), (cell, x)) in cells
                        .iter()
                        .zip(acc.iter_mut())
                        .filter(|((_, q), _)| *q == p)
                    {
                        let hit = shape.intersect(f, &ray, &R::zero(), &R::infinity());
                        cell.push(Outcome::of(hit.as_ref(), exact.as_ref()));
                        let run = Run {
                            formulation: f,
                            shape: &shape,
                            ray: &ray,
                            hit: hit.as_ref(),
                            exact: exact.as_ref(),
                            seed: qseed,
                        };
                        extra.measure(&run, x);
                    }
                });
            }
            tick(cells.len() as u64);
            acc
        })
        .reduce(empty, |mut a, b| {
            for ((ca, xa), (cb, xb)) in a.iter_mut().zip(b) {
                ca.merge(cb);
                extra.merge(xa, xb);
            }
            a
        });
    for (c, _) in &mut out {
        c.abs_ulps.sort_by(f64::total_cmp);
    }
    out
}

/// Every formulation of the family's kind × every precision of `precisions`, in that order.
#[must_use]
pub fn all_cells(family: Family, precisions: &[Precision]) -> Vec<(Formulation, Precision)> {
    Formulation::ALL
        .into_iter()
        .filter(|f| f.kind() == family.kind())
        .flat_map(|f| precisions.iter().map(move |&p| (f, p)))
        .collect()
}

/// Formats a number of ULPs compactly (`0.31`, `12`, `3.1e5`; `—` for NaN).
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::real::Mp;
    use crate::testkit::queries::TriangleCase;

    /// The cache's answer for `R`'s representation of query `i` and the oracle's asked directly.
    fn cached_and_direct<R: Real>(
        cache: &mut OracleCache,
        shape: &Shape<f64>,
        ray: &Ray<f64>,
    ) -> (Option<ExactHit>, Option<ExactHit>) {
        let (s, r) = (shape.cast::<R>(), ray.cast::<R>());
        let direct = exact_hit(&s, &r, &R::zero(), &R::infinity());
        (cache.answer(&s, &r), direct)
    }

    /// The shared oracle answers are the answers for each precision's own inputs: on far
    /// triangles (where rounding to 24 bits moves the hit) every precision's cached answer equals
    /// the oracle asked directly, in the order the survey asks (f64 first, so a cache keyed on the
    /// query instead of the representation would hand `f32` the `f64` answer) — and that broken
    /// sharing is shown to differ on the same queries.
    #[test]
    fn shared_oracle_answers_are_each_representations_own() {
        let family = Family::Case(TriangleCase::Far);
        let mut broken_differs = 0;
        for i in 0..200 {
            let (shape, ray) = family.query(5, i);
            let mut cache = OracleCache(Vec::new());
            let (c64, d64) = cached_and_direct::<f64>(&mut cache, &shape, &ray);
            let (c113, d113) = cached_and_direct::<Mp<113>>(&mut cache, &shape, &ray);
            let (c32, d32) = cached_and_direct::<f32>(&mut cache, &shape, &ray);
            let (c24, d24) = cached_and_direct::<Mp<24>>(&mut cache, &shape, &ray);
            assert_eq!(c64, d64, "f64, query {i}");
            assert_eq!(c113, d113, "mp113, query {i}");
            assert_eq!(c32, d32, "f32, query {i}");
            assert_eq!(c24, d24, "mp24, query {i}");
            // Two representations, so two oracle calls, however many precisions.
            assert!(
                cache.0.len() <= 2,
                "query {i}: {} answers cached",
                cache.0.len()
            );
            // The broken variant: the f64 answer handed to f32.
            broken_differs += u32::from(d64 != d32);
        }
        assert!(
            broken_differs > 0,
            "sharing the f64 answer with f32 should be wrong on some far triangle"
        );
    }

    /// The engine's cells count every query once per cell, in the order of `cells`.
    #[test]
    fn survey_cells_counts_every_query_per_cell() {
        let family = Family::Random {
            kind: crate::shapes::ShapeKind::Sphere,
            magnitude: 1.0,
        };
        let cells = all_cells(family, &[Precision::F32, Precision::F64]);
        let out = survey_cells(family, &cells, 50, 3, &(), &|_| {});
        assert_eq!(out.len(), cells.len());
        for (c, ()) in &out {
            assert_eq!(c.queries, 50);
            assert!(c.hits + c.false_misses + c.false_hits <= 50);
            assert!(c.abs_ulps.windows(2).all(|w| w[0] <= w[1]), "sorted");
        }
    }

    /// The engine runs the grazing family like any other: every query is an oracle hit (so no
    /// false hit, and hits plus false misses are all queries) in `f64`, which represents the
    /// family's queries exactly, for every kind and down to 10⁻⁶ rad.
    #[test]
    fn survey_cells_runs_the_grazing_family() {
        for kind in crate::shapes::ShapeKind::ALL {
            for angle in [1e-6, 0.5] {
                let family = Family::Grazing { kind, angle };
                let cells = all_cells(family, &[Precision::F64]);
                for (c, ()) in survey_cells(family, &cells, 40, 2, &(), &|_| {}) {
                    assert_eq!(c.queries, 40);
                    assert_eq!(c.false_hits, 0, "{kind:?} at {angle}: {c:?}");
                    assert_eq!(c.hits + c.false_misses, 40, "{kind:?} at {angle}: {c:?}");
                }
            }
        }
    }
}
