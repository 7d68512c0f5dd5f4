//! The speed section: BVH traversal and build against triangle count, render throughput per
//! scene × integrator × precision — all read from criterion's estimates (`cargo bench`), never
//! timed a second way.
//!
//! Inputs (criterion's folder, [`Context::criterion_dir`]):
//! - group [`TRACE_GROUP`] (`benches/bvh.rs`): function id = precision, parameter = the mesh's
//!   triangle count, throughput = rays per iteration, so mean ÷ elements = ns per ray;
//! - group [`BUILD_GROUP`] (`benches/bvh.rs`): the same ids, one `Bvh::build` per iteration;
//! - group [`RENDER_GROUP`] (`benches/render.rs`): function id `<scene>_<integrator>`,
//!   parameter = precision, throughput = camera samples per iteration.
//!
//! A traversal whose cost grows as the depth of a balanced tree follows `ns = a + b·log₂(n)`; the
//! section fits that law per precision ([`log2_fit`]) and draws the fit over the points. A fit
//! with r² below [`MIN_LOG_R2`] is reported as not logarithmic: the scaling is broken (a
//! degenerate tree, a linear scan) or the timings are too noisy to say.

use std::collections::BTreeMap;
use std::path::Path;

use super::{Context, ReportError};
use crate::options::IntegratorKind;
use crate::real::Precision;
use crate::report::criterion::{log2_fit, read_group, Estimate};
use crate::report::{Chart, ChartKind, Section, Series, SeriesStyle, Table};

/// Criterion group of the BVH traversal benchmarks.
pub const TRACE_GROUP: &str = "bvh_trace";
/// Criterion group of the BVH build benchmarks.
pub const BUILD_GROUP: &str = "bvh_build";
/// Criterion group of the render benchmarks.
pub const RENDER_GROUP: &str = "render";
/// The r² at or above which a log₂ fit counts as logarithmic scaling. At the bench's four sizes
/// (960 … 998 000 triangles) the log₂ fit of a linear law has r² 0.68, of `n·log n` 0.66 and of
/// `√n` 0.83; a true `50 + 10·log₂n` with independent uniform noise of ±5 % per point stays above
/// 0.95 in 99 % of draws (±10 %: above 0.87 in 95 %). So 0.9 rejects every polynomial growth and
/// accepts a logarithm measured to a few percent; noisier timings are reported as such.
pub const MIN_LOG_R2: f64 = 0.9;

/// Fewest triangle counts for a verdict on the fit: through two points any law fits (r² = 1).
pub const MIN_FIT_SIZES: usize = 3;

/// The command that measures the BVH groups.
pub const BVH_COMMAND: &str = "cargo bench --bench bvh";
/// The command that measures the traversal alone, at the report's sizes.
pub const TRACE_COMMAND: &str =
    "RAYCHECK_BVH_SIZES=1000,10000,100000,1000000 cargo bench --bench bvh -- trace";
/// The command that measures the render group.
pub const RENDER_COMMAND: &str = "cargo bench --bench render";

/// One precision's fit of ns per ray against triangles.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LogFit {
    /// The precision's name (`f32`, `mp53`).
    pub precision: String,
    /// The triangle counts measured.
    pub triangles: Vec<u64>,
    /// Intercept `a` (ns), `None` with fewer than two sizes.
    pub a: Option<f64>,
    /// Slope `b` (ns per doubling of the triangles).
    pub b: Option<f64>,
    /// Coefficient of determination of the fit.
    pub r2: Option<f64>,
}

impl LogFit {
    /// True when there are enough sizes ([`MIN_FIT_SIZES`]) for r² to say anything.
    #[must_use]
    pub fn is_judged(&self) -> bool {
        self.r2.is_some() && self.triangles.len() >= MIN_FIT_SIZES
    }

    /// True when the fit is judged and its r² reaches [`MIN_LOG_R2`].
    #[must_use]
    pub fn is_logarithmic(&self) -> bool {
        self.is_judged() && self.r2.is_some_and(|r| r >= MIN_LOG_R2)
    }

    /// The verdict cell: "logarithmic", "NOT logarithmic (r² … < …)" or why there is none.
    #[must_use]
    pub fn verdict(&self) -> String {
        match self.r2 {
            None => "one size: no fit".to_string(),
            Some(_) if !self.is_judged() => format!(
                "{} sizes: too few to judge (a line through two points has r² = 1)",
                self.triangles.len()
            ),
            Some(_) if self.is_logarithmic() => "logarithmic".to_string(),
            Some(r) => format!("NOT logarithmic (r² {r:.3} < {MIN_LOG_R2})"),
        }
    }
}

/// A number with `digits` significant digits, without an exponent for everyday magnitudes.
fn sig(x: f64, digits: i32) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let mag = libm::log10(x.abs()).floor() as i32;
    if !(-4..9).contains(&mag) {
        return format!("{x:.*e}", (digits - 1).max(0) as usize);
    }
    format!("{x:.*}", (digits - 1 - mag).max(0) as usize)
}

/// Sort key of a precision name: its place in the one list ([`Precision::ALL`]), unknown names
/// after, alphabetically.
fn precision_key(name: &str) -> (usize, String) {
    let place = Precision::parse(name)
        .ok()
        .and_then(|p| Precision::ALL.iter().position(|&q| q == p))
        .unwrap_or(usize::MAX);
    (place, name.to_string())
}

/// Sort key of an integrator name: its place in [`IntegratorKind::ALL`], unknown names after.
fn integrator_key(name: &str) -> (usize, String) {
    let place = name
        .parse::<IntegratorKind>()
        .ok()
        .and_then(|k| IntegratorKind::ALL.iter().position(|&q| q == k))
        .unwrap_or(usize::MAX);
    (place, name.to_string())
}

/// An input error about a field of the estimate's `benchmark.json`.
fn bad_field(e: &Estimate, message: String) -> ReportError {
    ReportError::Input {
        path: e.file.with_file_name("benchmark.json"),
        message,
    }
}

/// One precision's BVH benchmarks: its name and (triangles, estimate) by triangles.
type PerPrecision<'a> = (String, Vec<(u64, &'a Estimate)>);

/// The BVH benchmarks of one group per precision, the precisions in the one list's order.
fn by_precision(estimates: &[Estimate]) -> Result<Vec<PerPrecision<'_>>, ReportError> {
    let mut map: BTreeMap<(usize, String), Vec<(u64, &Estimate)>> = BTreeMap::new();
    for e in estimates {
        let n = e
            .parameter
            .as_deref()
            .and_then(|p| p.parse::<u64>().ok())
            .ok_or_else(|| {
                bad_field(
                    e,
                    format!(
                        "field `value_str`: expected the triangle count, got {:?}",
                        e.parameter
                    ),
                )
            })?;
        map.entry(precision_key(&e.function))
            .or_default()
            .push((n, e));
    }
    Ok(map
        .into_iter()
        .map(|((_, p), mut v)| {
            v.sort_by_key(|(n, _)| *n);
            (p, v)
        })
        .collect())
}

/// Per precision of the traversal group: the fit of mean ns per ray against triangles.
///
/// # Errors
/// A benchmark whose parameter is not a triangle count (naming its `benchmark.json`).
pub fn trace_fits(trace: &[Estimate]) -> Result<Vec<LogFit>, ReportError> {
    Ok(by_precision(trace)?
        .into_iter()
        .map(|(precision, v)| {
            let pts: Vec<(f64, f64)> = v
                .iter()
                .map(|(n, e)| (*n as f64, e.mean_ns_per_element()))
                .collect();
            let fit = log2_fit(&pts);
            LogFit {
                precision,
                triangles: v.iter().map(|(n, _)| *n).collect(),
                a: fit.map(|f| f.0),
                b: fit.map(|f| f.1),
                r2: fit.map(|f| f.2),
            }
        })
        .collect())
}

/// The traversal chart (points and fits) and its two tables.
fn trace_part(trace: &[Estimate], s: &mut Section) -> Result<Vec<LogFit>, ReportError> {
    let groups = by_precision(trace)?;
    let fits = trace_fits(trace)?;
    let mut series = Vec::new();
    for ((p, v), fit) in groups.iter().zip(&fits) {
        series.push(Series {
            name: format!("{p} (criterion mean)"),
            style: SeriesStyle::Points,
            points: v
                .iter()
                .map(|(n, e)| [*n as f64, e.mean_ns_per_element()])
                .collect(),
            labels: v
                .iter()
                .map(|(n, e)| {
                    format!(
                        "{p}, {n} triangles: {} ns/ray",
                        sig(e.mean_ns_per_element(), 3)
                    )
                })
                .collect(),
        });
        if let (Some(a), Some(b)) = (fit.a, fit.b) {
            // The fit evaluated at the measured sizes: a straight line on the log-x axis.
            series.push(Series {
                name: format!(
                    "{p} fit: {} + {}·log₂n (r² {:.3})",
                    sig(a, 3),
                    sig(b, 3),
                    fit.r2.unwrap_or(f64::NAN)
                ),
                style: SeriesStyle::Front,
                points: v
                    .iter()
                    .map(|(n, _)| [*n as f64, a + b * libm::log2(*n as f64)])
                    .collect(),
                labels: Vec::new(),
            });
        }
    }
    s.charts.push(Chart {
        title: "BVH traversal: ns per primary ray against triangles".into(),
        kind: ChartKind::Xy,
        x_label: "triangles".into(),
        y_label: "ns per ray".into(),
        x_log: true,
        y_log: false,
        series,
        caption: format!(
            "Closest hit, watertight triangles, one thread; points: criterion's mean per ray; \
             lines: the least-squares fit ns = a + b·log₂(n) per precision (logarithmic when r² ≥ {MIN_LOG_R2})."
        ),
    });
    s.tables.push(Table {
        caption: "Fit of ns per ray = a + b·log₂(triangles), per precision".into(),
        header: [
            "precision",
            "sizes",
            "a (ns)",
            "b (ns per doubling)",
            "r²",
            "verdict",
        ]
        .map(String::from)
        .to_vec(),
        rows: fits
            .iter()
            .map(|f| {
                let opt = |x: Option<f64>, d: i32| x.map_or("—".to_string(), |x| sig(x, d));
                vec![
                    f.precision.clone(),
                    f.triangles.len().to_string(),
                    opt(f.a, 3),
                    opt(f.b, 3),
                    f.r2.map_or("—".to_string(), |r| format!("{r:.3}")),
                    f.verdict(),
                ]
            })
            .collect(),
    });
    s.tables.push(size_table(
        "ns per primary ray (criterion's mean, 95 % interval)",
        &groups,
        |e| {
            let k = e.elements.unwrap_or(1).max(1) as f64;
            format!(
                "{} [{}, {}]",
                sig(e.mean_ns_per_element(), 3),
                sig(e.mean_ci_ns[0] / k, 3),
                sig(e.mean_ci_ns[1] / k, 3)
            )
        },
    ));
    Ok(fits)
}

/// A table with one row per triangle count and one column per precision.
fn size_table(
    caption: &str,
    groups: &[PerPrecision<'_>],
    cell: impl Fn(&Estimate) -> String,
) -> Table {
    let mut rows: BTreeMap<u64, Vec<String>> = BTreeMap::new();
    for (i, (_, v)) in groups.iter().enumerate() {
        for (n, e) in v {
            rows.entry(*n)
                .or_insert_with(|| vec!["—".to_string(); groups.len()])[i] = cell(e);
        }
    }
    let mut header = vec!["triangles".to_string()];
    header.extend(groups.iter().map(|(p, _)| p.clone()));
    Table {
        caption: caption.into(),
        header,
        rows: rows
            .into_iter()
            .map(|(n, cells)| std::iter::once(n.to_string()).chain(cells).collect())
            .collect(),
    }
}

/// The build-time chart and table.
fn build_part(build: &[Estimate], s: &mut Section) -> Result<(), ReportError> {
    let groups = by_precision(build)?;
    s.charts.push(Chart {
        title: "BVH build time against triangles".into(),
        kind: ChartKind::Xy,
        x_label: "triangles".into(),
        y_label: "build time (ms)".into(),
        x_log: true,
        y_log: true,
        series: groups
            .iter()
            .map(|(p, v)| Series {
                name: p.clone(),
                style: SeriesStyle::Line,
                points: v
                    .iter()
                    .map(|(n, e)| [*n as f64, e.mean_ns / 1e6])
                    .collect(),
                labels: v
                    .iter()
                    .map(|(n, e)| format!("{p}, {n} triangles: {} ms", sig(e.mean_ns / 1e6, 3)))
                    .collect(),
            })
            .collect(),
        caption: "SAH build (`Bvh::build`, boxes precomputed), one thread, criterion's mean; \
                  n·log n growth is a line of slope slightly above 1 on these axes."
            .into(),
    });
    s.tables.push(size_table(
        "BVH build: ms per build (ns per triangle)",
        &groups,
        |e| {
            format!(
                "{} ({})",
                sig(e.mean_ns / 1e6, 3),
                sig(e.mean_ns_per_element(), 3)
            )
        },
    ));
    Ok(())
}

/// One render case: (scene, integrator) → precision → estimate.
type Cases<'a> = BTreeMap<(String, (usize, String)), BTreeMap<(usize, String), &'a Estimate>>;

/// Million camera samples per second of a render estimate.
fn msamples_per_s(e: &Estimate) -> f64 {
    // elements per ns × 10⁹ ns/s ÷ 10⁶ = elements × 10³ / ns.
    e.elements.unwrap_or(1) as f64 * 1e3 / e.mean_ns
}

/// The render throughput chart and table.
fn render_part(render: &[Estimate], s: &mut Section) -> Result<(), ReportError> {
    let mut cases: Cases = BTreeMap::new();
    for e in render {
        let (scene, integrator) = e.function.rsplit_once('_').ok_or_else(|| {
            bad_field(
                e,
                format!(
                    "field `function_id`: expected <scene>_<integrator>, got {:?}",
                    e.function
                ),
            )
        })?;
        let p = e.parameter.as_deref().ok_or_else(|| {
            bad_field(
                e,
                "field `value_str`: missing (expected the precision)".into(),
            )
        })?;
        cases
            .entry((scene.to_string(), integrator_key(integrator)))
            .or_default()
            .insert(precision_key(p), e);
    }
    let mut precisions: Vec<(usize, String)> =
        cases.values().flat_map(|m| m.keys().cloned()).collect();
    precisions.sort();
    precisions.dedup();
    let series = precisions
        .iter()
        .map(|pk| {
            let mut points = Vec::new();
            let mut labels = Vec::new();
            for (i, ((scene, (_, integ)), m)) in cases.iter().enumerate() {
                if let Some(e) = m.get(pk) {
                    let v = msamples_per_s(e);
                    points.push([(i + 1) as f64, v]);
                    labels.push(format!(
                        "{scene} {integ}, {}: {} Msamples/s",
                        pk.1,
                        sig(v, 3)
                    ));
                }
            }
            Series {
                name: pk.1.clone(),
                style: SeriesStyle::Points,
                points,
                labels,
            }
        })
        .collect();
    s.charts.push(Chart {
        title: "Render throughput per scene × integrator, per precision".into(),
        kind: ChartKind::Xy,
        x_label: "case (scene × integrator, numbered as in the table)".into(),
        y_label: "Msamples/s".into(),
        x_log: false,
        y_log: true,
        series,
        caption: "Camera samples per second on one thread (criterion's mean; MPFR renders use \
                  a smaller image, which leaves the per-sample time comparable)."
            .into(),
    });
    let mut header = ["#", "scene", "integrator", "samples/iteration"]
        .map(String::from)
        .to_vec();
    header.extend(precisions.iter().map(|p| format!("{} (Msamples/s)", p.1)));
    let rows = cases
        .iter()
        .enumerate()
        .map(|(i, ((scene, (_, integ)), m))| {
            let samples: Vec<String> = {
                let mut v: Vec<String> = m
                    .values()
                    .filter_map(|e| e.elements.map(|n| n.to_string()))
                    .collect();
                v.dedup();
                v
            };
            let mut row = vec![
                (i + 1).to_string(),
                scene.clone(),
                integ.clone(),
                samples.join(" / "),
            ];
            row.extend(precisions.iter().map(|p| {
                m.get(p)
                    .map_or("—".to_string(), |e| sig(msamples_per_s(e), 3))
            }));
            row
        })
        .collect();
    s.tables.push(Table {
        caption: "Render throughput: million camera samples per second (one thread); the \
                  samples per iteration are f32/f64's, then MPFR's (a smaller image)"
            .into(),
        header,
        rows,
    });
    Ok(())
}

/// The file list sentence of a group: where it was read, or which command produces it.
fn source_text(dir: &Path, group: &str, n: usize, command: &str) -> String {
    if n == 0 {
        format!(
            "No criterion estimates under {}: `{command}` produces them.",
            dir.join(group).display()
        )
    } else {
        format!(
            "{n} benchmarks read from {} (`{command}`).",
            dir.join(group).display()
        )
    }
}

/// Builds the section from criterion's folder; without estimates it says which command makes
/// them.
///
/// # Errors
/// A malformed criterion file, or a benchmark whose ids are not what the benches write, naming
/// the file and the field.
pub fn build(ctx: &Context) -> Result<Section, ReportError> {
    let dir = &ctx.criterion_dir;
    let trace = read_group(dir, TRACE_GROUP)?;
    let build = read_group(dir, BUILD_GROUP)?;
    let render = read_group(dir, RENDER_GROUP)?;
    let mut s = Section {
        id: "scaling".into(),
        title: "Speed: BVH scaling and render throughput".into(),
        text: vec![
            "Criterion's own estimates (the mean of its samples, with its 95 % interval), read \
             back rather than timed again; they carry the load of the machine that ran \
             `cargo bench`, so compare precisions within one run."
                .into(),
            source_text(dir, TRACE_GROUP, trace.len(), TRACE_COMMAND),
            source_text(dir, BUILD_GROUP, build.len(), BVH_COMMAND),
            source_text(dir, RENDER_GROUP, render.len(), RENDER_COMMAND),
        ],
        commands: vec![
            BVH_COMMAND.into(),
            TRACE_COMMAND.into(),
            RENDER_COMMAND.into(),
            "RAYCHECK_BENCH_PRECISIONS=f32,f64 cargo bench --bench render".into(),
        ],
        ..Section::default()
    };
    let mut fits = Vec::new();
    if !trace.is_empty() {
        fits = trace_part(&trace, &mut s)?;
        let names = |keep: fn(&LogFit) -> bool| -> Vec<&str> {
            fits.iter()
                .filter(|f| keep(f))
                .map(|f| f.precision.as_str())
                .collect()
        };
        let broken = names(|f| f.is_judged() && !f.is_logarithmic());
        let judged = names(LogFit::is_judged);
        s.text.push(if !broken.is_empty() {
            format!(
                "NOT logarithmic (r² < {MIN_LOG_R2}): {}. Either the tree degenerates or the \
                 timings are too noisy; examples/bvh_scaling.rs interleaves the sizes and \
                 counts box tests per ray, which no load disturbs.",
                broken.join(", ")
            )
        } else if judged.is_empty() {
            format!(
                "Fewer than {MIN_FIT_SIZES} sizes per precision: too few to judge the scaling \
                 (`{TRACE_COMMAND}` measures four)."
            )
        } else {
            format!(
                "{} fit ns = a + b·log₂(n) with r² ≥ {MIN_LOG_R2} over {MIN_FIT_SIZES} sizes or \
                 more: the traversal scales logarithmically.",
                judged.join(", ")
            )
        });
    }
    if !build.is_empty() {
        build_part(&build, &mut s)?;
    }
    if !render.is_empty() {
        render_part(&render, &mut s)?;
    }
    s.data = serde_json::json!({
        "fits": fits,
        "min_log_r2": MIN_LOG_R2,
        "bvh_trace": trace,
        "bvh_build": build,
        "render": render,
    });
    Ok(s)
}

#[cfg(test)]
mod tests;
