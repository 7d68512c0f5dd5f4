//! Criterion's estimates, read back: the report shows the benchmarks' own figures
//! (`cargo bench`), never a second timing of the same thing.
//!
//! Criterion writes, per benchmark, `DIR/<group>/<function>/<parameter>/new/benchmark.json` (the
//! ids as given in the bench, before criterion sanitises them into directory names) and
//! `…/new/estimates.json` (bootstrap estimates in nanoseconds per iteration, with confidence
//! intervals). [`read_group`] walks one group and returns every benchmark found.

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::ReportError;

/// One benchmark's estimate.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Estimate {
    /// The group (`intersect`, `bvh_trace`, …).
    pub group: String,
    /// The function id as the bench gave it.
    pub function: String,
    /// The parameter (`value_str`), when the bench gave one.
    pub parameter: Option<String>,
    /// Mean time per iteration, ns.
    pub mean_ns: f64,
    /// Lower and upper bounds of the mean's confidence interval, ns.
    pub mean_ci_ns: [f64; 2],
    /// Median time per iteration, ns.
    pub median_ns: f64,
    /// Criterion's throughput declaration (elements per iteration), when given: divide by it for
    /// a per-element time.
    pub elements: Option<u64>,
    /// The `estimates.json` read.
    pub file: PathBuf,
}

impl Estimate {
    /// Mean ns per element (per test, per ray): the mean divided by the declared throughput, or
    /// the mean itself without one.
    #[must_use]
    pub fn mean_ns_per_element(&self) -> f64 {
        self.mean_ns / self.elements.unwrap_or(1).max(1) as f64
    }
}

fn read_json(path: &Path) -> Result<serde_json::Value, ReportError> {
    let text = std::fs::read_to_string(path).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| ReportError::Input {
        path: path.to_path_buf(),
        message: format!("not JSON: {e}"),
    })
}

fn field<'a>(
    v: &'a serde_json::Value,
    path: &Path,
    keys: &[&str],
) -> Result<&'a serde_json::Value, ReportError> {
    let mut cur = v;
    for k in keys {
        cur = cur.get(k).ok_or_else(|| ReportError::Input {
            path: path.to_path_buf(),
            message: format!("missing field `{}`", keys.join(".")),
        })?;
    }
    Ok(cur)
}

fn number(v: &serde_json::Value, path: &Path, keys: &[&str]) -> Result<f64, ReportError> {
    field(v, path, keys)?
        .as_f64()
        .ok_or_else(|| ReportError::Input {
            path: path.to_path_buf(),
            message: format!("field `{}` is not a number", keys.join(".")),
        })
}

/// Reads one benchmark from the folder holding its `benchmark.json` and `estimates.json`.
fn read_one(new_dir: &Path) -> Result<Estimate, ReportError> {
    let bpath = new_dir.join("benchmark.json");
    let epath = new_dir.join("estimates.json");
    let b = read_json(&bpath)?;
    let e = read_json(&epath)?;
    let text = |keys: &[&str]| -> Result<String, ReportError> {
        field(&b, &bpath, keys)?
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| ReportError::Input {
                path: bpath.clone(),
                message: format!("field `{}` is not a string", keys.join(".")),
            })
    };
    let elements = b
        .get("throughput")
        .and_then(|t| t.get("Elements").or_else(|| t.get("Bytes")))
        .and_then(serde_json::Value::as_u64);
    Ok(Estimate {
        group: text(&["group_id"])?,
        function: text(&["function_id"]).unwrap_or_default(),
        parameter: b
            .get("value_str")
            .and_then(|v| v.as_str())
            .map(str::to_string),
        mean_ns: number(&e, &epath, &["mean", "point_estimate"])?,
        mean_ci_ns: [
            number(&e, &epath, &["mean", "confidence_interval", "lower_bound"])?,
            number(&e, &epath, &["mean", "confidence_interval", "upper_bound"])?,
        ],
        median_ns: number(&e, &epath, &["median", "point_estimate"])?,
        elements,
        file: epath,
    })
}

/// Every benchmark of `group` under criterion's folder `dir`, sorted by (function, parameter).
/// An absent group gives an empty list (the benches were not run); a malformed file is an error
/// naming it and the field.
pub fn read_group(dir: &Path, group: &str) -> Result<Vec<Estimate>, ReportError> {
    let mut out = Vec::new();
    let root = dir.join(group);
    if !root.is_dir() {
        return Ok(out);
    }
    // benchmark.json sits at <group>/<function>[/<parameter>]/new/: walk two levels down.
    let mut stack = vec![(root, 0)];
    while let Some((d, depth)) = stack.pop() {
        let entries = std::fs::read_dir(&d).map_err(|source| ReportError::Io {
            path: d.clone(),
            source,
        })?;
        for entry in entries.flatten() {
            let p = entry.path();
            if !p.is_dir() || p.file_name().is_some_and(|n| n == "report") {
                continue;
            }
            if p.file_name().is_some_and(|n| n == "new") {
                if p.join("benchmark.json").is_file() {
                    out.push(read_one(&p)?);
                }
            } else if depth < 3 {
                stack.push((p, depth + 1));
            }
        }
    }
    out.retain(|e| e.group == group);
    out.sort_by(|a, b| (&a.function, &a.parameter).cmp(&(&b.function, &b.parameter)));
    Ok(out)
}

/// The least-squares fit `y = a + b·log₂(x)` over `(x, y)` points with `x > 0`: `(a, b, r²)`.
/// `None` with fewer than two distinct `x`.
#[must_use]
pub fn log2_fit(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && x.is_finite() && y.is_finite())
        .map(|&(x, y)| (libm::log2(x), y))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my) * (p.1 - my)).sum();
    if sxx == 0.0 {
        return None;
    }
    let b = sxy / sxx;
    let a = my - b * mx;
    let r2 = if syy == 0.0 {
        1.0
    } else {
        sxy * sxy / (sxx * syy)
    };
    Some((a, b, r2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_fit_recovers_a_logarithmic_law_and_rejects_a_linear_one() {
        let log_law: Vec<(f64, f64)> = [1e3, 1e4, 1e5, 1e6]
            .iter()
            .map(|&x: &f64| (x, 5.0 + 2.0 * libm::log2(x)))
            .collect();
        let (a, b, r2) = log2_fit(&log_law).unwrap();
        assert!((a - 5.0).abs() < 1e-9 && (b - 2.0).abs() < 1e-9 && (r2 - 1.0).abs() < 1e-12);
        // A linear growth fits a logarithm badly: r² well below 1.
        let linear: Vec<(f64, f64)> = [1e3, 1e4, 1e5, 1e6].iter().map(|&x| (x, x)).collect();
        assert!(log2_fit(&linear).unwrap().2 < 0.8);
        assert!(log2_fit(&[(1.0, 1.0)]).is_none());
    }

    #[test]
    fn reads_a_criterion_folder_and_names_a_malformed_file() {
        let dir = std::env::temp_dir().join(format!("raycheck-crit-{}", std::process::id()));
        let new = dir.join("g/f_x/f32/new");
        std::fs::create_dir_all(&new).unwrap();
        std::fs::write(
            new.join("benchmark.json"),
            r#"{"group_id":"g","function_id":"f/x","value_str":"f32","throughput":{"Elements":4}}"#,
        )
        .unwrap();
        std::fs::write(
            new.join("estimates.json"),
            r#"{"mean":{"point_estimate":40.0,"confidence_interval":{"lower_bound":39.0,"upper_bound":41.0}},"median":{"point_estimate":39.5}}"#,
        )
        .unwrap();
        let got = read_group(&dir, "g").unwrap();
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].function, "f/x");
        assert_eq!(got[0].parameter.as_deref(), Some("f32"));
        assert_eq!(got[0].mean_ns_per_element(), 10.0);
        assert!(read_group(&dir, "absent").unwrap().is_empty());
        std::fs::write(new.join("estimates.json"), r#"{"mean":{}}"#).unwrap();
        let e = read_group(&dir, "g").unwrap_err().to_string();
        assert!(
            e.contains("estimates.json") && e.contains("mean.point_estimate"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
