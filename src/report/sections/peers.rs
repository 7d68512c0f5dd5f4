//! The peers section: raycheck's speed next to Embree's and Mitsuba 3's on the same machine.
//!
//! The numbers come from a `--from` document of kind `peers` (made by `scripts/peers.sh`, which
//! runs `reference/peers.py` in the pinned Python environment):
//!
//! ```text
//! {"kind": "peers",
//!  "packages": {name: version},                 the Python packages used
//!  "commands": [str],                           how the numbers were made
//!  "embree_rays": [{"mesh", "triangles", "rays", "threads",
//!                   "embree_default_mrays", "embree_robust_mrays", "raycheck_f32_mrays"}],
//!  "embree_leaks": [{"mode", "rays", "misses"}],
//!  "precisions": [{"scene", "integrator", "width", "height", "threads",
//!                  "f64_s", "mp53_s", "mp256_s"}],        raycheck's MPFR renders against f64
//!  "memory": [{"mesh", "triangles", "width", "height", "threads",
//!              "f64_rss_mb", "mp256_rss_mb", "f64_build_s", "mp256_build_s"}],
//!  "mitsuba": [{"scene", "integrator", "spp", "threads",
//!               "scalar_rgb_s", "llvm_ad_rgb_s" (or null), "raycheck_s"}]}
//! ```
//!
//! Every array may be absent (not measured: older documents have no `precisions` or `memory`); when present every
//! field is checked, and an error names the file and the field (`mitsuba[2].raycheck_s`). Rates
//! are million rays per second, times are seconds, and every rate and time must be positive.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;
use serde_json::Value;

use super::{Context, ReportError, Section};
use crate::report::{Chart, ChartKind, Series, SeriesStyle, Table};

/// The command that makes a peers document, and the one that reads it.
pub const PRODUCE: [&str; 2] = [
    "scripts/peers.sh > peers.json",
    "raycheck report --from peers.json",
];

/// One Embree throughput measurement against raycheck's on the same mesh and rays.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EmbreeRays {
    /// Mesh name.
    pub mesh: String,
    /// Triangles.
    pub triangles: u64,
    /// Rays traced.
    pub rays: u64,
    /// Threads used (1: a per-core figure).
    pub threads: u64,
    /// Embree, default build flags: million rays per second.
    pub embree_default_mrays: f64,
    /// Embree with robust (watertight) traversal: million rays per second.
    pub embree_robust_mrays: f64,
    /// raycheck, f32 watertight: million rays per second.
    pub raycheck_f32_mrays: f64,
}

/// Rays from inside closed meshes that hit nothing, per intersector mode.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct EmbreeLeak {
    /// `default`, `robust`, `raycheck-watertight-f32`, …
    pub mode: String,
    /// Rays.
    pub rays: u64,
    /// Rays that hit nothing.
    pub misses: u64,
}

/// One Mitsuba 3 render against raycheck's of the same scene.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MitsubaRun {
    /// Scene name.
    pub scene: String,
    /// Integrator.
    pub integrator: String,
    /// Samples per pixel.
    pub spp: u64,
    /// Threads.
    pub threads: u64,
    /// Mitsuba `scalar_rgb`, seconds.
    pub scalar_rgb_s: f64,
    /// Mitsuba `llvm_ad_rgb`, seconds (`None` when that variant was not available).
    pub llvm_ad_rgb_s: Option<f64>,
    /// raycheck, seconds.
    pub raycheck_s: f64,
}

/// raycheck's software precisions against its `f64` on one scene (render time of the pixel loop).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct PrecisionRun {
    /// Scene file.
    pub scene: String,
    /// Integrator.
    pub integrator: String,
    /// Image width.
    pub width: u64,
    /// Image height.
    pub height: u64,
    /// Threads.
    pub threads: u64,
    /// `f64`, seconds.
    pub f64_s: f64,
    /// `mp:53`, seconds.
    pub mp53_s: f64,
    /// `mp:256`, seconds.
    pub mp256_s: f64,
}

/// Peak memory and scene build time of `f64` and `mp:256` on one large mesh.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct MemoryRun {
    /// Mesh name.
    pub mesh: String,
    /// Triangles.
    pub triangles: u64,
    /// Image width.
    pub width: u64,
    /// Image height.
    pub height: u64,
    /// Threads.
    pub threads: u64,
    /// `f64` peak resident memory, MB.
    pub f64_rss_mb: f64,
    /// `mp:256` peak resident memory, MB.
    pub mp256_rss_mb: f64,
    /// `f64` scene build (primitives and BVH), seconds.
    pub f64_build_s: f64,
    /// `mp:256` scene build, seconds.
    pub mp256_build_s: f64,
}

/// A checked peers document.
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
pub struct Peers {
    /// Python package → version.
    pub packages: BTreeMap<String, String>,
    /// The commands that made it.
    pub commands: Vec<String>,
    /// Embree throughput rows.
    pub embree_rays: Vec<EmbreeRays>,
    /// Embree leak rows.
    pub embree_leaks: Vec<EmbreeLeak>,
    /// Mitsuba timing rows.
    pub mitsuba: Vec<MitsubaRun>,
    /// MPFR-against-f64 timing rows.
    pub precisions: Vec<PrecisionRun>,
    /// Memory rows.
    pub memory: Vec<MemoryRun>,
    /// Top-level arrays absent from the document.
    pub absent: Vec<String>,
}

/// Reads fields of one JSON object, every error naming the file and the field's full path.
struct Fields<'a> {
    path: &'a Path,
    at: String,
    v: &'a Value,
}

impl<'a> Fields<'a> {
    fn err(&self, key: &str, what: &str) -> ReportError {
        let field = if self.at.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.at)
        };
        ReportError::Input {
            path: self.path.to_path_buf(),
            message: format!("field `{field}`: {what}"),
        }
    }
    fn get(&self, key: &str) -> Result<&'a Value, ReportError> {
        self.v.get(key).ok_or_else(|| self.err(key, "missing"))
    }
    fn string(&self, key: &str) -> Result<String, ReportError> {
        self.get(key)?
            .as_str()
            .map(str::to_string)
            .ok_or_else(|| self.err(key, "expected a string"))
    }
    fn count(&self, key: &str) -> Result<u64, ReportError> {
        self.get(key)?
            .as_u64()
            .ok_or_else(|| self.err(key, "expected a non-negative integer"))
    }
    fn positive(&self, key: &str) -> Result<f64, ReportError> {
        let v = self.get(key)?;
        match v.as_f64() {
            Some(x) if x.is_finite() && x > 0.0 => Ok(x),
            Some(x) => Err(self.err(key, &format!("must be positive, got {x}"))),
            None => Err(self.err(key, "expected a number")),
        }
    }
    fn positive_or_null(&self, key: &str) -> Result<Option<f64>, ReportError> {
        match self.get(key)? {
            Value::Null => Ok(None),
            _ => self.positive(key).map(Some),
        }
    }
    /// The elements of array `key` as field readers (`key[i]`); `None` when absent.
    fn array(&self, key: &str) -> Result<Option<Vec<Fields<'a>>>, ReportError> {
        let Some(v) = self.v.get(key) else {
            return Ok(None);
        };
        let a = v
            .as_array()
            .ok_or_else(|| self.err(key, "expected an array"))?;
        let mut out = Vec::new();
        for (i, e) in a.iter().enumerate() {
            let f = Fields {
                path: self.path,
                at: format!("{key}[{i}]"),
                v: e,
            };
            if !e.is_object() {
                return Err(self.err(&format!("{key}[{i}]"), "expected an object"));
            }
            out.push(f);
        }
        Ok(Some(out))
    }
}

/// Checks and reads a peers document.
///
/// # Errors
/// [`ReportError::Input`] naming `path` and the first bad field.
pub fn parse(path: &Path, doc: &Value) -> Result<Peers, ReportError> {
    let top = Fields {
        path,
        at: String::new(),
        v: doc,
    };
    let mut p = Peers::default();
    let packages = top
        .get("packages")?
        .as_object()
        .ok_or_else(|| top.err("packages", "expected an object of name → version"))?;
    for (k, v) in packages {
        let v = v
            .as_str()
            .ok_or_else(|| top.err(&format!("packages.{k}"), "expected a version string"))?;
        p.packages.insert(k.clone(), v.to_string());
    }
    if let Some(c) = top.v.get("commands") {
        let a = c
            .as_array()
            .ok_or_else(|| top.err("commands", "expected an array of strings"))?;
        for (i, s) in a.iter().enumerate() {
            let s = s
                .as_str()
                .ok_or_else(|| top.err(&format!("commands[{i}]"), "expected a string"))?;
            p.commands.push(s.to_string());
        }
    }
    match top.array("embree_rays")? {
        None => p.absent.push("embree_rays".into()),
        Some(rows) => {
            for f in rows {
                // Fields read in the schema's order, so the first bad one is named.
                let (mesh, triangles, rays) =
                    (f.string("mesh")?, f.count("triangles")?, f.count("rays")?);
                let threads = f.count("threads")?;
                if threads == 0 {
                    return Err(f.err("threads", "must be at least 1"));
                }
                p.embree_rays.push(EmbreeRays {
                    mesh,
                    triangles,
                    rays,
                    threads,
                    embree_default_mrays: f.positive("embree_default_mrays")?,
                    embree_robust_mrays: f.positive("embree_robust_mrays")?,
                    raycheck_f32_mrays: f.positive("raycheck_f32_mrays")?,
                });
            }
        }
    }
    match top.array("embree_leaks")? {
        None => p.absent.push("embree_leaks".into()),
        Some(rows) => {
            for f in rows {
                let mode = f.string("mode")?;
                if mode.is_empty() {
                    return Err(f.err("mode", "empty"));
                }
                let (rays, misses) = (f.count("rays")?, f.count("misses")?);
                if misses > rays {
                    return Err(f.err("misses", &format!("{misses} misses of {rays} rays")));
                }
                p.embree_leaks.push(EmbreeLeak { mode, rays, misses });
            }
        }
    }
    match top.array("mitsuba")? {
        None => p.absent.push("mitsuba".into()),
        Some(rows) => {
            for f in rows {
                p.mitsuba.push(MitsubaRun {
                    scene: f.string("scene")?,
                    integrator: f.string("integrator")?,
                    spp: f.count("spp")?,
                    threads: f.count("threads")?,
                    scalar_rgb_s: f.positive("scalar_rgb_s")?,
                    llvm_ad_rgb_s: f.positive_or_null("llvm_ad_rgb_s")?,
                    raycheck_s: f.positive("raycheck_s")?,
                });
            }
        }
    }
    match top.array("precisions")? {
        None => p.absent.push("precisions".into()),
        Some(rows) => {
            for f in rows {
                p.precisions.push(PrecisionRun {
                    scene: f.string("scene")?,
                    integrator: f.string("integrator")?,
                    width: f.count("width")?,
                    height: f.count("height")?,
                    threads: f.count("threads")?,
                    f64_s: f.positive("f64_s")?,
                    mp53_s: f.positive("mp53_s")?,
                    mp256_s: f.positive("mp256_s")?,
                });
            }
        }
    }
    match top.array("memory")? {
        None => p.absent.push("memory".into()),
        Some(rows) => {
            for f in rows {
                p.memory.push(MemoryRun {
                    mesh: f.string("mesh")?,
                    triangles: f.count("triangles")?,
                    width: f.count("width")?,
                    height: f.count("height")?,
                    threads: f.count("threads")?,
                    f64_rss_mb: f.positive("f64_rss_mb")?,
                    mp256_rss_mb: f.positive("mp256_rss_mb")?,
                    f64_build_s: f.positive("f64_build_s")?,
                    mp256_build_s: f.positive("mp256_build_s")?,
                });
            }
        }
    }
    Ok(p)
}

/// The [`super::Validator`] of kind `peers`.
///
/// # Errors
/// As [`parse`].
pub fn validate(path: &Path, doc: &Value) -> Result<(), ReportError> {
    parse(path, doc).map(|_| ())
}

fn ratio(x: f64) -> String {
    format!("{x:.3}")
}

fn series(name: &str, style: SeriesStyle, pts: Vec<([f64; 2], String)>) -> Series {
    Series {
        name: name.into(),
        style,
        points: pts.iter().map(|p| p.0).collect(),
        labels: pts.into_iter().map(|p| p.1).collect(),
    }
}

fn embree_part(p: &Peers, s: &mut Section) {
    if p.embree_rays.is_empty() {
        return;
    }
    let mut rows = p.embree_rays.clone();
    rows.sort_by_key(|r| r.triangles);
    let pts = |f: &dyn Fn(&EmbreeRays) -> f64| -> Vec<([f64; 2], String)> {
        rows.iter()
            .map(|r| ([r.triangles as f64, f(r)], r.mesh.clone()))
            .collect()
    };
    s.charts.push(Chart {
        title: "raycheck f32 rays per second ÷ Embree's".into(),
        kind: ChartKind::Xy,
        x_label: "triangles".into(),
        y_label: "throughput ratio (raycheck / Embree)".into(),
        x_log: true,
        y_log: true,
        series: vec![
            series(
                "÷ Embree robust",
                SeriesStyle::Line,
                pts(&|r| r.raycheck_f32_mrays / r.embree_robust_mrays),
            ),
            series(
                "÷ Embree default",
                SeriesStyle::Line,
                pts(&|r| r.raycheck_f32_mrays / r.embree_default_mrays),
            ),
        ],
        caption: "Below 1, raycheck traces fewer rays per second than Embree; the same rays on the same mesh, single thread where the table says threads = 1.".into(),
    });
    s.tables.push(Table {
        caption: "Ray throughput, million rays per second (ratio = raycheck ÷ Embree)".into(),
        header: [
            "mesh",
            "triangles",
            "rays",
            "threads",
            "Embree default",
            "Embree robust",
            "raycheck f32",
            "ratio vs robust",
            "ratio vs default",
        ]
        .map(String::from)
        .to_vec(),
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    r.mesh.clone(),
                    r.triangles.to_string(),
                    r.rays.to_string(),
                    r.threads.to_string(),
                    format!("{:.2}", r.embree_default_mrays),
                    format!("{:.2}", r.embree_robust_mrays),
                    format!("{:.2}", r.raycheck_f32_mrays),
                    ratio(r.raycheck_f32_mrays / r.embree_robust_mrays),
                    ratio(r.raycheck_f32_mrays / r.embree_default_mrays),
                ]
            })
            .collect(),
    });
}

fn leak_part(p: &Peers, s: &mut Section) {
    if p.embree_leaks.is_empty() {
        return;
    }
    s.tables.push(Table {
        caption: "Rays from inside closed meshes that hit nothing (a leak: 0 for a watertight intersector)".into(),
        header: ["mode", "rays", "misses", "miss rate"].map(String::from).to_vec(),
        rows: p
            .embree_leaks
            .iter()
            .map(|l| {
                let rate = if l.rays == 0 {
                    "—".into()
                } else {
                    format!("{:.4} %", 100.0 * l.misses as f64 / l.rays as f64)
                };
                vec![l.mode.clone(), l.rays.to_string(), l.misses.to_string(), rate]
            })
            .collect(),
    });
}

fn mitsuba_part(p: &Peers, s: &mut Section) {
    if p.mitsuba.is_empty() {
        return;
    }
    let label = |m: &MitsubaRun| format!("{} {} {} spp", m.scene, m.integrator, m.spp);
    let scalar: Vec<([f64; 2], String)> = p
        .mitsuba
        .iter()
        .map(|m| ([m.scalar_rgb_s, m.raycheck_s / m.scalar_rgb_s], label(m)))
        .collect();
    let llvm: Vec<([f64; 2], String)> = p
        .mitsuba
        .iter()
        .filter_map(|m| {
            Some((
                [m.llvm_ad_rgb_s?, m.raycheck_s / m.llvm_ad_rgb_s?],
                label(m),
            ))
        })
        .collect();
    s.charts.push(Chart {
        title: "raycheck render time ÷ Mitsuba 3's".into(),
        kind: ChartKind::Xy,
        x_label: "Mitsuba time (s)".into(),
        y_label: "time ratio (raycheck / Mitsuba)".into(),
        x_log: true,
        y_log: true,
        series: vec![
            series("÷ scalar_rgb", SeriesStyle::Points, scalar),
            series("÷ llvm_ad_rgb", SeriesStyle::Points, llvm),
        ],
        caption: "Above 1, raycheck takes longer than that Mitsuba variant for the same scene, integrator and samples.".into(),
    });
    let opt = |x: Option<f64>| x.map_or("—".into(), |v| format!("{v:.3}"));
    s.tables.push(Table {
        caption: "Render times, seconds (ratio = raycheck ÷ Mitsuba; — where llvm_ad_rgb was not available)".into(),
        header: [
            "scene",
            "integrator",
            "spp",
            "threads",
            "Mitsuba scalar_rgb",
            "Mitsuba llvm_ad_rgb",
            "raycheck",
            "ratio vs scalar",
            "ratio vs llvm",
        ]
        .map(String::from)
        .to_vec(),
        rows: p
            .mitsuba
            .iter()
            .map(|m| {
                vec![
                    m.scene.clone(),
                    m.integrator.clone(),
                    m.spp.to_string(),
                    m.threads.to_string(),
                    format!("{:.3}", m.scalar_rgb_s),
                    opt(m.llvm_ad_rgb_s),
                    format!("{:.3}", m.raycheck_s),
                    ratio(m.raycheck_s / m.scalar_rgb_s),
                    opt(m.llvm_ad_rgb_s.map(|l| m.raycheck_s / l)),
                ]
            })
            .collect(),
    });
}

/// The cost of raycheck's MPFR precisions against its `f64` (issue targets: `mp:53` ≤ 20×,
/// `mp:256` ≤ 40× the time; `mp:256` ≤ 3× the peak memory and ≤ 2× the build).
fn precision_part(p: &Peers, s: &mut Section) {
    if !p.precisions.is_empty() {
        s.tables.push(Table {
            caption: "raycheck's MPFR renders against its f64, render time of the pixel loop in seconds (targets: mp:53 ≤ 20×, mp:256 ≤ 40× the f64 time)".into(),
            header: [
                "scene", "integrator", "size", "threads", "f64", "mp:53", "mp:256", "mp:53 ÷ f64",
                "mp:256 ÷ f64",
            ]
            .map(String::from)
            .to_vec(),
            rows: p
                .precisions
                .iter()
                .map(|r| {
                    vec![
                        r.scene.clone(),
                        r.integrator.clone(),
                        format!("{}×{}", r.width, r.height),
                        r.threads.to_string(),
                        format!("{:.3}", r.f64_s),
                        format!("{:.3}", r.mp53_s),
                        format!("{:.3}", r.mp256_s),
                        format!("{:.1}×", r.mp53_s / r.f64_s),
                        format!("{:.1}×", r.mp256_s / r.f64_s),
                    ]
                })
                .collect(),
        });
    }
    if !p.memory.is_empty() {
        s.tables.push(Table {
            caption: "Peak resident memory and scene build (primitives and BVH) of f64 and mp:256 on one large mesh (targets: mp:256 ≤ 3× the f64 peak, ≤ 2× its build)".into(),
            header: [
                "mesh", "triangles", "size", "threads", "f64 peak MB", "mp:256 peak MB",
                "peak ratio", "f64 build s", "mp:256 build s", "build ratio",
            ]
            .map(String::from)
            .to_vec(),
            rows: p
                .memory
                .iter()
                .map(|r| {
                    vec![
                        r.mesh.clone(),
                        r.triangles.to_string(),
                        format!("{}×{}", r.width, r.height),
                        r.threads.to_string(),
                        format!("{:.0}", r.f64_rss_mb),
                        format!("{:.0}", r.mp256_rss_mb),
                        format!("{:.2}×", r.mp256_rss_mb / r.f64_rss_mb),
                        format!("{:.3}", r.f64_build_s),
                        format!("{:.3}", r.mp256_build_s),
                        format!("{:.2}×", r.mp256_build_s / r.f64_build_s),
                    ]
                })
                .collect(),
        });
    }
}

/// Builds the section from the first `peers` document, or says how to make one.
///
/// # Errors
/// A malformed peers document (already caught by [`validate`] before any measuring).
pub fn build(ctx: &Context) -> Result<Section, ReportError> {
    let mut s = Section {
        id: "peers".into(),
        title: "Peers: Embree and Mitsuba 3".into(),
        ..Section::default()
    };
    let docs: Vec<_> = ctx.documents_of("peers").collect();
    let Some((path, doc)) = docs.first() else {
        s.text.push(format!(
            "No peers document was given, so this section has no numbers. The peers' timings are measured by a script in the pinned Python environment: run `{}` then `{}` (with your other flags).",
            PRODUCE[0], PRODUCE[1]
        ));
        s.commands = PRODUCE.map(String::from).to_vec();
        s.data = Value::Null;
        return Ok(s);
    };
    let p = parse(path, doc)?;
    s.text.push(format!(
        "From {}: Embree's ray throughput next to raycheck's f32 watertight BVH on the same meshes and rays, rays from inside closed meshes that escape, Mitsuba 3 render times next to raycheck's for the same scenes, and what raycheck's MPFR precisions cost against its f64. Ratios are raycheck ÷ peer: for throughput below 1 means raycheck is slower, for time above 1 means raycheck is slower.",
        path.display()
    ));
    if docs.len() > 1 {
        let rest: Vec<String> = docs[1..]
            .iter()
            .map(|d| d.0.display().to_string())
            .collect();
        s.text.push(format!(
            "Other peers documents ignored: {}.",
            rest.join(", ")
        ));
    }
    if !p.absent.is_empty() {
        s.text.push(format!(
            "Not in the document (not measured): {}.",
            p.absent.join(", ")
        ));
    }
    embree_part(&p, &mut s);
    leak_part(&p, &mut s);
    mitsuba_part(&p, &mut s);
    precision_part(&p, &mut s);
    s.commands = PRODUCE.map(String::from).to_vec();
    s.commands.extend(p.commands.iter().cloned());
    s.data = serde_json::to_value(&p).unwrap_or(Value::Null);
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn doc() -> Value {
        json!({"kind":"peers","packages":{"mitsuba":"3.6.4","embree":"4.3"},"commands":["x"],
            "embree_rays":[{"mesh":"bunny","triangles":69451,"rays":100000,"threads":1,
                "embree_default_mrays":10.0,"embree_robust_mrays":8.0,"raycheck_f32_mrays":2.0}],
            "embree_leaks":[{"mode":"default","rays":1000,"misses":3}],
            "mitsuba":[{"scene":"cornell","integrator":"path","spp":16,"threads":1,
                "scalar_rgb_s":2.0,"llvm_ad_rgb_s":null,"raycheck_s":3.0}],
            "precisions":[{"scene":"mesh","integrator":"aov","width":64,"height":48,"threads":1,
                "f64_s":0.1,"mp53_s":1.3,"mp256_s":1.9}],
            "memory":[{"mesh":"blob","triangles":20480,"width":64,"height":64,"threads":2,
                "f64_rss_mb":20.0,"mp256_rss_mb":40.0,"f64_build_s":0.1,"mp256_build_s":0.2}]})
    }

    #[test]
    fn reads_a_peers_document() {
        let p = parse(Path::new("p.json"), &doc()).unwrap();
        assert_eq!(p.embree_rays[0].raycheck_f32_mrays, 2.0);
        assert_eq!(p.mitsuba[0].llvm_ad_rgb_s, None);
        assert_eq!(p.precisions[0].mp256_s, 1.9);
        assert_eq!(p.memory[0].triangles, 20480);
        assert!(p.absent.is_empty());
        // An older document without the precision rows still reads, and says they are absent.
        let mut d = doc();
        d.as_object_mut().unwrap().remove("precisions");
        let p = parse(Path::new("p.json"), &d).unwrap();
        assert_eq!(p.absent, ["precisions"]);
    }

    #[test]
    fn a_bad_field_is_named_with_its_file_and_path() {
        let cases: [(&str, Value, &str); 7] = [
            ("/embree_rays/0/rays", json!("many"), "embree_rays[0].rays"),
            ("/precisions/0/mp53_s", json!(-1.0), "precisions[0].mp53_s"),
            ("/memory/0/triangles", json!(1.5), "memory[0].triangles"),
            ("/mitsuba/0/raycheck_s", json!(0.0), "mitsuba[0].raycheck_s"),
            (
                "/embree_leaks/0/misses",
                json!(2000),
                "embree_leaks[0].misses",
            ),
            ("/packages/embree", json!(4), "packages.embree"),
            ("/mitsuba/0", json!(3), "mitsuba[0]`"),
        ];
        for (ptr, v, field) in cases {
            let mut d = doc();
            *d.pointer_mut(ptr).unwrap() = v;
            let e = parse(Path::new("dir/p.json"), &d).unwrap_err().to_string();
            assert!(
                e.starts_with("dir/p.json: ") && e.contains(field),
                "{ptr}: {e}"
            );
        }
        let mut d = doc();
        d.as_object_mut().unwrap().remove("packages");
        let e = parse(Path::new("p.json"), &d).unwrap_err().to_string();
        assert!(e.contains("`packages`: missing"), "{e}");
    }
}
