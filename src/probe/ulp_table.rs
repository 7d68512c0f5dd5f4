//! The ULP table (`examples/ulp_table.rs`): for each formulation × precision, how `t` compares
//! with the oracle's, on random queries at a few distances and on the hard triangle cases. A
//! front end of the test kit's survey engine ([`crate::testkit::survey`]).

use crate::real::Precision;
use crate::shapes::{Formulation, ShapeKind};
use crate::testkit::queries::{Family, TriangleCase};
use crate::testkit::survey::{all_cells, fmt_ulps, survey_cells, Cell};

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

/// `rays` queries of `family`, every formulation of its kind in every precision, one row per
/// (formulation, precision).
fn family_rows(family: Family, precisions: &[Precision], rays: u64, seed: u64) -> Vec<Row> {
    let cells = all_cells(family, precisions);
    let out = survey_cells(family, &cells, rays, seed, &(), &|_| {});
    cells
        .into_iter()
        .zip(out)
        .map(|((formulation, precision), (cell, ()))| Row {
            formulation,
            precision,
            case: family.name(),
            scale: family.distance(),
            cell,
        })
        .collect()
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
        for &magnitude in scales {
            rows.extend(family_rows(
                Family::Random { kind, magnitude },
                precisions,
                rays,
                seed,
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
        .flat_map(|&case| family_rows(Family::Case(case), precisions, rays, seed))
        .collect()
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
