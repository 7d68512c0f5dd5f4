//! Tests of the scaling section on synthetic criterion folders, written as criterion writes them.

use super::*;
use std::path::PathBuf;

/// A fresh synthetic criterion folder (removed by the caller).
fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("raycheck-scaling-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Writes one benchmark as criterion does: `<group>/<function>/<parameter>/new/…`.
fn bench(dir: &Path, group: &str, function: &str, param: &str, elements: u64, mean: f64) {
    let new = dir.join(group).join(function).join(param).join("new");
    std::fs::create_dir_all(&new).unwrap();
    std::fs::write(
        new.join("benchmark.json"),
        format!(
            r#"{{"group_id":"{group}","function_id":"{function}","value_str":"{param}","throughput":{{"Elements":{elements}}}}}"#
        ),
    )
    .unwrap();
    std::fs::write(
        new.join("estimates.json"),
        format!(
            r#"{{"mean":{{"point_estimate":{mean},"confidence_interval":{{"lower_bound":{},"upper_bound":{}}}}},"median":{{"point_estimate":{mean}}}}}"#,
            0.99 * mean,
            1.01 * mean
        ),
    )
    .unwrap();
}

fn ctx(dir: &Path) -> Context {
    Context {
        quick: true,
        seed: 0,
        documents: Vec::new(),
        criterion_dir: dir.to_path_buf(),
        manifest: PathBuf::from("reference/manifest.toml"),
        out_dir: dir.to_path_buf(),
    }
}

const SIZES: [u64; 4] = [960, 9_800, 99_224, 998_000];
const RAYS: u64 = 65_536;

/// f32 and f64 follow `a + b·log₂n` ns per ray exactly, mp53 has one size; `f64_law` gives
/// f64's ns per ray at `n` (a logarithm, or the broken variant's linear growth).
fn write_trace(dir: &Path, f64_law: impl Fn(f64) -> f64) {
    for n in SIZES {
        let x = n as f64;
        let t = |ns: f64| ns * RAYS as f64;
        bench(
            dir,
            TRACE_GROUP,
            "f32",
            &n.to_string(),
            RAYS,
            t(20.0 + 6.0 * libm::log2(x)),
        );
        bench(dir, TRACE_GROUP, "f64", &n.to_string(), RAYS, t(f64_law(x)));
    }
    bench(dir, TRACE_GROUP, "mp53", "960", 4096, 4096.0 * 9000.0);
}

#[test]
fn fits_the_logarithm_and_fills_the_tables() {
    let dir = temp_dir("good");
    write_trace(&dir, |x| 25.0 + 8.0 * libm::log2(x));
    for (n, ms) in [(960u64, 0.2), (998_000, 400.0)] {
        bench(&dir, BUILD_GROUP, "f32", &n.to_string(), n, ms * 1e6);
    }
    bench(
        &dir,
        RENDER_GROUP,
        "cornell_path",
        "f32",
        16_384,
        16_384.0 * 1000.0,
    );
    bench(
        &dir,
        RENDER_GROUP,
        "cornell_path",
        "f64",
        16_384,
        16_384.0 * 2000.0,
    );
    bench(
        &dir,
        RENDER_GROUP,
        "far_from_origin_aov",
        "f64",
        3072,
        3072.0 * 500.0,
    );
    bench(&dir, RENDER_GROUP, "cornell_aov", "mp53", 256, 256.0 * 1e5);
    let s = build(&ctx(&dir)).unwrap();
    let _ = std::fs::remove_dir_all(&dir);

    // The fit recovers the laws written; mp53 (one size) has none.
    let fits = trace_fits(&read_back(&s, "bvh_trace")).unwrap();
    let f32_fit = &fits[0];
    assert_eq!(f32_fit.precision, "f32");
    assert_eq!(f32_fit.triangles, SIZES.to_vec());
    assert!((f32_fit.a.unwrap() - 20.0).abs() < 1e-6, "{f32_fit:?}");
    assert!((f32_fit.b.unwrap() - 6.0).abs() < 1e-6, "{f32_fit:?}");
    assert!(f32_fit.is_logarithmic());
    assert_eq!(fits[2].precision, "mp53");
    assert_eq!(fits[2].r2, None);

    // Charts: traversal (points + fit per fitted precision), build, render.
    assert_eq!(s.charts.len(), 3);
    // Two sizes: r² = 1 by construction, so no verdict.
    let two = LogFit {
        triangles: vec![960, 9800],
        ..f32_fit.clone()
    };
    assert!(!two.is_judged() && !two.is_logarithmic());
    assert!(two.verdict().starts_with("2 sizes: too few to judge"));
    let names: Vec<&str> = s.charts[0].series.iter().map(|x| x.name.as_str()).collect();
    assert_eq!(names.len(), 5, "{names:?}");
    assert!(
        names[1].starts_with("f32 fit: 20.0 + 6.00·log₂n"),
        "{names:?}"
    );
    assert_eq!(s.charts[0].series[1].style, SeriesStyle::Front);
    let fit_end = s.charts[0].series[1].points[3];
    assert!((fit_end[1] - (20.0 + 6.0 * libm::log2(998_000.0))).abs() < 1e-6);

    // The fit table, in the one list's order.
    let t = &s.tables[0];
    assert_eq!(t.rows[0][..4], ["f32", "4", "20.0", "6.00"]);
    assert_eq!(t.rows[0][4..], ["1.000", "logarithmic"]);
    assert_eq!(t.rows[1][0], "f64");
    assert_eq!(t.rows[2][1..], ["1", "—", "—", "—", "one size: no fit"]);
    // ns per ray per size: 20 + 6·log₂960 = 79.4; mp53 only at 960.
    let per_size = &s.tables[1];
    assert_eq!(per_size.header, ["triangles", "f32", "f64", "mp53"]);
    assert_eq!(per_size.rows[0][0], "960");
    assert!(
        per_size.rows[0][1].starts_with("79.4 ["),
        "{:?}",
        per_size.rows[0]
    );
    assert_eq!(per_size.rows[0][3], "9000 [8910, 9090]");
    assert_eq!(per_size.rows[3][3], "—");
    // Build: ms (ns per triangle).
    assert_eq!(s.tables[2].rows[1], ["998000", "400 (401)"]);
    // Render: cases sorted by scene then integrator list; Msamples/s = elements·10³/ns.
    let r = &s.tables[3];
    assert_eq!(
        r.header,
        [
            "#",
            "scene",
            "integrator",
            "samples/iteration",
            "f32 (Msamples/s)",
            "f64 (Msamples/s)",
            "mp53 (Msamples/s)"
        ]
    );
    assert_eq!(
        r.rows[0],
        ["1", "cornell", "aov", "256", "—", "—", "0.0100"]
    );
    assert_eq!(
        r.rows[1],
        ["2", "cornell", "path", "16384", "1.00", "0.500", "—"]
    );
    assert_eq!(
        r.rows[2],
        ["3", "far_from_origin", "aov", "3072", "—", "2.00", "—"]
    );
    let f64_series = &s.charts[2].series[1];
    assert_eq!(f64_series.points, vec![[2.0, 0.5], [3.0, 2.0]]);
    assert!(s
        .text
        .iter()
        .any(|t| t.starts_with("f32, f64 fit") && t.contains("scales logarithmically")));
}

/// The section's raw trace estimates, as `data.json` carries them.
fn read_back(s: &Section, key: &str) -> Vec<Estimate> {
    s.data[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| Estimate {
            group: v["group"].as_str().unwrap().into(),
            function: v["function"].as_str().unwrap().into(),
            parameter: v["parameter"].as_str().map(String::from),
            mean_ns: v["mean_ns"].as_f64().unwrap(),
            mean_ci_ns: [
                v["mean_ci_ns"][0].as_f64().unwrap(),
                v["mean_ci_ns"][1].as_f64().unwrap(),
            ],
            median_ns: v["median_ns"].as_f64().unwrap(),
            elements: v["elements"].as_u64(),
            file: PathBuf::from(v["file"].as_str().unwrap()),
        })
        .collect()
}

#[test]
fn a_linear_growth_is_reported_as_not_logarithmic() {
    // The broken variant: f64's ns per ray grows linearly with the triangles (a BVH that
    // degenerated into a list); the check must flag it and only it.
    let dir = temp_dir("linear");
    write_trace(&dir, |x| 30.0 + 0.01 * x);
    let s = build(&ctx(&dir)).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let t = &s.tables[0];
    assert_eq!(t.rows[0][5], "logarithmic");
    let r2: f64 = t.rows[1][4].parse().unwrap();
    assert!(r2 < 0.7, "{:?}", t.rows[1]);
    assert!(
        t.rows[1][5].starts_with("NOT logarithmic (r² 0.6"),
        "{:?}",
        t.rows[1]
    );
    assert!(s
        .text
        .iter()
        .any(|x| x.starts_with("NOT logarithmic") && x.contains("f64")));
    assert!(!s.text.iter().any(|x| x.contains("scales logarithmically")));
}

#[test]
fn without_estimates_it_names_the_commands_and_a_bad_id_names_the_file() {
    let dir = temp_dir("empty");
    let s = build(&ctx(&dir)).unwrap();
    assert!(s.charts.is_empty() && s.tables.is_empty());
    for cmd in [TRACE_COMMAND, BVH_COMMAND, RENDER_COMMAND] {
        assert!(
            s.text.iter().any(|t| t.contains(cmd)),
            "{cmd}: {:?}",
            s.text
        );
    }
    // A traversal benchmark whose parameter is not a triangle count.
    bench(&dir, TRACE_GROUP, "f32", "big", 1, 1.0);
    let e = build(&ctx(&dir)).unwrap_err().to_string();
    assert!(
        e.contains("benchmark.json") && e.contains("value_str"),
        "{e}"
    );
    // A render benchmark whose function id has no integrator.
    let _ = std::fs::remove_dir_all(dir.join(TRACE_GROUP));
    bench(&dir, RENDER_GROUP, "cornell", "f32", 1, 1.0);
    let e = build(&ctx(&dir)).unwrap_err().to_string();
    assert!(e.contains("function_id"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn significant_digits() {
    assert_eq!(sig(79.43, 3), "79.4");
    assert_eq!(sig(0.01, 3), "0.0100");
    assert_eq!(sig(9000.0, 3), "9000");
    assert_eq!(sig(1.5e-7, 2), "1.5e-7");
}
