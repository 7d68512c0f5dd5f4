//! Shared test support: per-precision instantiation, seeded random queries, comparison helpers.
//! The proptest strategies of the precision property suites are the test kit's
//! (`raycheck::testkit::strategies`).
//!
//! Each numerical test is written once as a generic `fn name<R: Real>()` and instantiated for
//! every precision by [`per_precision!`]. Every random choice is seeded; `PROPTEST_CASES=N`
//! scales the property suites (see `strategies::cases` and `strategies::scaled`).

#![allow(dead_code)]

use raycheck::geometry::Ray;
use raycheck::real::Real;
use raycheck::shapes::{Hit, Shape, ShapeKind};
use raycheck::testkit::strategies;

/// Instantiates generic test functions `fn t<R: Real>()` for the precisions of raycheck's one
/// list (`raycheck::precision_list!`): one module per precision, one `#[test]` per function.
/// `per_precision!(a, b)` runs in the list's `full` rungs (f32, f64, mp53, mp256);
/// `per_precision!(a; light: b)` runs `b` in every rung (see `raycheck::real::precisions`).
#[macro_export]
macro_rules! per_precision {
    ($($t:tt)*) => {
        raycheck::per_precision_tests!($($t)*);
    };
}

/// The `i`-th query of a seeded sequence: a random primitive of `kind` at a random point
/// `distance` from the origin, and a ray aimed at it (about 80 % hit); the kit's one generator
/// (`raycheck::testkit::queries::query`, seeded by its one rule).
pub fn query(kind: ShapeKind, distance: f64, seed: u64, i: u64) -> (Shape<f64>, Ray<f64>) {
    // A soak run (RAYCHECK_TEST_SEED) moves the sequence too; `name_seed` mixes its seed in.
    let seed = match strategies::soak_seed() {
        Some(_) => seed ^ strategies::name_seed("query"),
        None => seed,
    };
    raycheck::testkit::queries::query(kind, distance, seed, i)
}

/// The bit patterns of an `f32`/`f64`-convertible real, for exact comparisons (NaN-safe,
/// distinguishes −0 from +0).
pub fn bits<R: Real>(x: &R) -> u64 {
    x.to_f64().to_bits()
}

/// A hit flattened to the `f64` bit patterns of all its fields.
pub fn hit_bits<R: Real>(h: &Hit<R>) -> Vec<u64> {
    let mut v = vec![bits(&h.t)];
    for p in [&h.p, &h.n, &h.p_error] {
        v.extend([bits(&p.x), bits(&p.y), bits(&p.z)]);
    }
    if let Some(b) = &h.bary {
        v.extend(b.iter().map(bits));
    }
    v
}

/// `|a − b| ≤ k` ulps of `b`, computed in `R`.
pub fn close_ulps<R: Real>(a: &R, b: &R, k: f64) -> bool {
    (a.clone() - b).abs() <= R::lit(k) * b.ulp()
}

/// `part / whole` as a percentage with enough digits to show rare events (`0`, `1.2e-3 %`, `12.5 %`).
pub fn percent(part: u64, whole: u64) -> String {
    if whole == 0 {
        return "—".into();
    }
    if part == 0 {
        return "0".into();
    }
    let p = 100.0 * part as f64 / whole as f64;
    if p >= 0.1 {
        format!("{p:.2} %")
    } else {
        format!("{p:.1e} %")
    }
}

/// A Markdown table from a header and rows (all cells already formatted).
pub fn markdown(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        s += &format!("| {} |\n", r.join(" | "));
    }
    s
}

pub use raycheck::shapes::WatertightBounds;

/// The watertight triangle test's bound `δt` on its computed `t` for `ray`, as the library
/// computes it (`Triangle::watertight_bounds`, pbrt-v4's bound after Woop et al.): a hit with
/// `t ≤ δt` is not certified in `R` and is certified again in `R::Wide`. Returns `(t, δt)`, or
/// `None` when `det` is zero. `tests/bounds.rs` checks that the bound holds against the oracle.
pub fn watertight_delta_t<R: Real>(
    tri: &raycheck::shapes::Triangle<R>,
    ray: &Ray<R>,
) -> Option<(R, R)> {
    tri.watertight_bounds(ray).map(|b| (b.t, b.delta_t))
}

/// The same bound from the second certification, in `R::Wide` on the exactly widened inputs.
pub fn watertight_delta_t_wide<R: Real>(
    tri: &raycheck::shapes::Triangle<R>,
    ray: &Ray<R>,
) -> Option<(R::Wide, R::Wide)> {
    tri.watertight_bounds_wide(ray).map(|b| (b.t, b.delta_t))
}

/// All of [`WatertightBounds`] for `ray` (see [`watertight_delta_t`]).
pub fn watertight_bounds<R: Real>(
    tri: &raycheck::shapes::Triangle<R>,
    ray: &Ray<R>,
) -> Option<WatertightBounds<R>> {
    tri.watertight_bounds(ray)
}

/// The precisions whose in-scope fractions were measured, in the order of a [`ScopeMin`]'s columns.
/// Data, not a second precision list: a rung added to the one list (`src/real/precisions.rs`)
/// without a measured column is held to the weakest measured floor (see [`minimum`]).
pub const MEASURED: [&str; 4] = ["f32", "f64", "mp53", "mp256"];

/// The minimum of row `m` in precision `name`: its measured column, or — for a rung of the
/// precision list that was not measured — the least of the measured columns, a floor that every
/// measured precision met (still above 0 wherever the row is guarded, so a check that drops
/// everything is still caught). Measure the rung and add its column to tighten it.
pub fn minimum(m: &ScopeMin, name: &str) -> f64 {
    match MEASURED.iter().position(|p| *p == name) {
        Some(i) => m.2[i],
        None => m.2.iter().copied().fold(f64::INFINITY, f64::min),
    }
}

/// One row of an in-scope table: of `total` cases a suite drew for `(family, column)`, how many it
/// kept (`in_scope`) after dropping those outside its properties' scope.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScopeCount {
    /// The family of cases (a query distance, an extreme family, a shape kind, …).
    pub family: String,
    /// The column (a formulation, an aim, an offset, …).
    pub column: String,
    /// Cases drawn.
    pub total: u64,
    /// Cases in scope (checked).
    pub in_scope: u64,
}

/// The least in-scope fraction a suite accepts for `(family, column)`, per precision in the order
/// of [`MEASURED`]: `(family, column, [f32, f64, mp53, mp256])`. Each suite writes the measured
/// fractions beside its minima.
pub type ScopeMin = (&'static str, &'static str, [f64; 4]);

/// Every way `counts` falls short of `minima` in precision `name`: a row whose in-scope fraction is
/// below its minimum, a row with no minimum at all (so no new row escapes the check), and a
/// minimum with no row in a family that has rows (so a column that vanishes is noticed). Empty
/// when all is well.
pub fn scope_shortfalls(name: &str, counts: &[ScopeCount], minima: &[ScopeMin]) -> Vec<String> {
    let mut out = Vec::new();
    for c in counts {
        let Some(m) = minima.iter().find(|m| m.0 == c.family && m.1 == c.column) else {
            out.push(format!(
                "{name}: no minimum for {} / {}",
                c.family, c.column
            ));
            continue;
        };
        let frac = if c.total == 0 {
            0.0
        } else {
            c.in_scope as f64 / c.total as f64
        };
        if frac < minimum(m, name) {
            out.push(format!(
                "{name}: {} / {}: in scope {}/{} = {frac:.3} < minimum {}",
                c.family,
                c.column,
                c.in_scope,
                c.total,
                minimum(m, name)
            ));
        }
    }
    // Minima of the families present (a table may hold several suites' minima).
    for m in minima
        .iter()
        .filter(|m| counts.iter().any(|c| c.family == m.0))
    {
        if !counts.iter().any(|c| c.family == m.0 && c.column == m.1) {
            out.push(format!("{name}: no cases for {} / {}", m.0, m.1));
        }
    }
    out
}

/// The in-scope table as Markdown: fraction and counts per row, with the minimum of `name`.
pub fn scope_table(name: &str, counts: &[ScopeCount], minima: &[ScopeMin]) -> String {
    let rows: Vec<Vec<String>> = counts
        .iter()
        .map(|c| {
            let min = minima
                .iter()
                .find(|m| m.0 == c.family && m.1 == c.column)
                .map_or("—".into(), |m| format!("{}", minimum(m, name)));
            let frac = if c.total == 0 {
                "—".into()
            } else {
                format!("{:.3}", c.in_scope as f64 / c.total as f64)
            };
            vec![
                c.family.clone(),
                c.column.clone(),
                format!("{}/{}", c.in_scope, c.total),
                frac,
                min,
            ]
        })
        .collect();
    markdown(
        &["family", "column", "in scope", "fraction", "minimum"],
        &rows,
    )
}

/// Asserts that `counts` meet `minima` in precision `name`, after printing the table under
/// `title` (the measured fractions the minima were set from).
pub fn assert_scope(title: &str, name: &str, counts: &[ScopeCount], minima: &[ScopeMin]) {
    println!(
        "in-scope fractions, {title}, {name}\n{}",
        scope_table(name, counts, minima)
    );
    let short = scope_shortfalls(name, counts, minima);
    assert!(
        short.is_empty(),
        "{title}: too few cases in scope:\n{}",
        short.join("\n")
    );
}

/// Every `.rs` file below `dir`, in sorted order (the source-reading tests: module_graph.rs,
/// portable_math.rs).
pub fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("directory entry").path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a line: what stands before a `//` comment (doc comments included). A `//` inside a
/// string literal would cut a line short, which can only hide a match in a string, never invent
/// one.
pub fn code_of(line: &str) -> &str {
    line.split("//").next().unwrap_or("")
}
