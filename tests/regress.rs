//! The regression suite: the committed set passes, deliberately broken renders fail (each caught
//! by a check against Mitsuba or Embree, not only by raycheck's own baselines), and the Z-test's
//! false-failure rate on unbiased renders is measured; own baselines in `.npz` are compared in
//! the render's precision (f64 for f64 and Mp renders), EXR ones in f32.

use std::path::{Path, PathBuf};

use raycheck::image::{read_image, write_image, Image, Storage};
use raycheck::metrics::ztest::{mitsuba_z_test, z_test, ZTestOptions};
use raycheck::real::Precision;
use raycheck::regress::{
    global_z, max_abs_z, run, CheckResult, Perturbation, RunOptions, SceneEdit, Verdict,
};
use raycheck::render::{render_loaded, IntegratorKind, RenderOptions};
use raycheck::scene::{load_scene, IntersectConfig, LightSpec, LoadedScene, Material};

fn manifest() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/manifest.toml")
}

fn out_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("raycheck-regress-{name}-{}", std::process::id()))
}

fn run_filtered(filter: &str, perturbation: Option<Perturbation>, name: &str) -> Vec<CheckResult> {
    let opts = RunOptions {
        filter: Some(filter.into()),
        out_dir: Some(out_dir(name)),
        perturbation,
        ..RunOptions::default()
    };
    let r = run(&manifest(), &opts).expect("manifest runs");
    assert!(!r.is_empty(), "no test matched `{filter}`");
    r
}

/// The failures among checks against external references (Mitsuba, Embree): not raycheck's own
/// renders under `baselines/`, whatever their label (the Mp<256> baseline is own).
fn external_failures(results: &[CheckResult]) -> Vec<&CheckResult> {
    results
        .iter()
        .filter(|r| r.verdict == Verdict::Fail && !r.own)
        .collect()
}

#[test]
fn committed_set_passes_tiers_1_and_2() {
    // Tier 3 (path, about 20 s) is run by the test command through `raycheck regress`.
    for filter in ["_direct", "_aov", "_whitted"] {
        let results = run_filtered(filter, None, "pass");
        let failed: Vec<_> = results
            .iter()
            .filter(|r| r.verdict == Verdict::Fail)
            .collect();
        assert!(failed.is_empty(), "{failed:#?}");
    }
}

/// Runs each filter of the manifest with `perturbation` and asserts that an external check (one
/// against Mitsuba or Embree) fails on it; `what` names the breakage in messages.
fn assert_caught(filters: &[&str], perturbation: Perturbation, tag: &str, what: &str) {
    for filter in filters {
        let results = run_filtered(filter, Some(perturbation.clone()), tag);
        let ext = external_failures(&results);
        assert!(
            !ext.is_empty(),
            "{filter}: {what} passed every external check: {results:#?}"
        );
        println!(
            "{filter}: caught by {} external check(s), e.g. {}: {}",
            ext.len(),
            ext[0].label,
            ext[0].summary
        );
    }
}

/// A named scene edit as a perturbation.
fn edit(name: &str, f: impl Fn(&mut LoadedScene) + Send + Sync + 'static) -> Perturbation {
    Perturbation::Edit(SceneEdit {
        name: name.into(),
        edit: std::sync::Arc::new(f),
    })
}

/// The Whitted tier's perturbations: runs `filter` (one Whitted test) with `perturbation` and
/// asserts that the check against the generator's Mitsuba Whitted reference fails in every
/// precision the test renders (f32 and f64), not only an own baseline.
fn assert_whitted_caught(filter: &str, perturbation: Perturbation, what: &str) {
    let results = run_filtered(filter, Some(perturbation), "whitted");
    let mitsuba: Vec<_> = results
        .iter()
        .filter(|r| r.label == "mitsuba_whitted")
        .collect();
    assert!(
        mitsuba.len() >= 2,
        "{filter}: no Mitsuba Whitted check ran: {results:#?}"
    );
    for r in &mitsuba {
        assert_eq!(
            r.verdict,
            Verdict::Fail,
            "{filter} {}: {what} passed the Mitsuba Whitted check: {}",
            r.precision,
            r.summary
        );
        println!(
            "{filter} {}: {what}: caught by mitsuba_whitted: {}",
            r.precision, r.summary
        );
    }
}

/// The names of a scene's materials of one kind, read from the scene file.
fn materials_of(scene: &str, kind: fn(&Material) -> bool) -> Vec<String> {
    let s = load_scene(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("reference/scenes")
            .join(scene),
    )
    .unwrap();
    let names: Vec<String> = s
        .materials
        .iter()
        .filter(|(_, m)| kind(m))
        .map(|(n, _)| n.clone())
        .collect();
    assert!(!names.is_empty(), "{scene} has no such material");
    names
}

#[test]
fn glass_ior_minus_two_percent_is_caught_per_material() {
    let glasses = materials_of("whitted_glass.toml", |m| {
        matches!(m, Material::Glass { .. })
    });
    assert!(glasses.len() >= 3, "{glasses:?}");
    for name in glasses {
        let target = name.clone();
        let p = edit(&format!("ior of {name} -2 %"), move |s| {
            for (n, m) in &mut s.materials {
                if let Material::Glass { ior } = m {
                    if *n == target {
                        *ior *= 0.98;
                    }
                }
            }
        });
        assert_whitted_caught("whitted_glass_whitted", p, &format!("IOR of `{name}` −2 %"));
    }
}

#[test]
fn constant_fresnel_is_caught() {
    let p = edit("Fresnel = F(0°)", |s| {
        s.render.whitted_defects.fresnel_constant = true;
    });
    assert_whitted_caught(
        "whitted_glass_whitted",
        p,
        "Fresnel replaced by its normal-incidence value",
    );
}

#[test]
fn disabled_shadow_rays_are_caught() {
    for filter in ["whitted_glass_whitted", "whitted_mirror_whitted"] {
        let p = edit("no shadow rays", |s| {
            s.render.whitted_defects.no_shadows = true
        });
        assert_whitted_caught(filter, p, "shadow rays disabled");
    }
}

#[test]
fn mirror_reflectance_minus_five_percent_is_caught_per_material() {
    for name in materials_of("whitted_mirror.toml", |m| {
        matches!(m, Material::Mirror { .. })
    }) {
        let target = name.clone();
        let p = edit(&format!("reflectance of {name} -5 %"), move |s| {
            for (n, m) in &mut s.materials {
                if let Material::Mirror { reflectance } = m {
                    if *n == target {
                        *reflectance = reflectance.map(|r| r * 0.95);
                    }
                }
            }
        });
        assert_whitted_caught(
            "whitted_mirror_whitted",
            p,
            &format!("reflectance of `{name}` −5 %"),
        );
    }
}

#[test]
fn light_times_1_03_is_caught_per_light() {
    for (filter, scene) in [
        ("whitted_glass_whitted", "whitted_glass.toml"),
        ("whitted_mirror_whitted", "whitted_mirror.toml"),
    ] {
        let n = load_scene(
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("reference/scenes")
                .join(scene),
        )
        .unwrap()
        .lights
        .len();
        assert!(n >= 2, "{scene}: {n} lights");
        for j in 0..n {
            let p = edit(&format!("light {j} x1.03"), move |s| {
                match &mut s.lights[j] {
                    LightSpec::Point { intensity: c, .. }
                    | LightSpec::Directional { irradiance: c, .. }
                    | LightSpec::Area { radiance: c, .. } => *c = c.map(|v| v * 1.03),
                }
            });
            assert_whitted_caught(filter, p, &format!("light {j} ×1.03"));
        }
    }
}

#[test]
fn half_pixel_camera_shift_is_caught() {
    assert_caught(
        &[
            "sphere_plane_point_direct",
            "sphere_plane_point_aov",
            "mesh_aov",
        ],
        Perturbation::CameraShiftPixels(0.5),
        "shift",
        "a half-pixel shift",
    );
}

#[test]
fn five_percent_albedo_change_is_caught() {
    assert_caught(
        &["sphere_plane_point_direct", "cornell_box_path"],
        Perturbation::AlbedoScale(1.05),
        "albedo",
        "+5 % albedo",
    );
}

#[test]
fn one_missing_triangle_is_caught() {
    // Remove the triangle seen at the centre pixel of the mesh scene (shape 0 is the torus).
    let aov = read_image(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/images/mesh/mitsuba_aov.exr"),
    )
    .unwrap();
    let centre = (aov.height / 2) * aov.width + aov.width / 2;
    assert_eq!(
        aov.channel("shape").unwrap()[centre],
        0.0,
        "the centre pixel should see the torus"
    );
    let index = aov.channel("prim").unwrap()[centre] as usize;
    let results = run_filtered(
        "mesh_aov",
        Some(Perturbation::DropTriangle { shape: 0, index }),
        "triangle",
    );
    let ext = external_failures(&results);
    let labels: Vec<&str> = ext.iter().map(|r| r.label.as_str()).collect();
    assert!(
        labels.contains(&"mitsuba_aov") && labels.contains(&"embree"),
        "{results:#?}"
    );
    println!("triangle {index} removed: caught by {labels:?}");
}

/// Renders `scene` with `spp` and seed, returning the image and its variance-of-mean image.
fn path_render(scene: &str, spp: u32, seed: u64) -> (Image, Image) {
    let loaded = load_scene(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("reference/scenes")
            .join(scene),
    )
    .unwrap();
    let opts = RenderOptions {
        integrator: IntegratorKind::Path,
        spp,
        max_depth: loaded.render.max_depth.unwrap_or(8),
        seed,
        ..RenderOptions::default()
    };
    let img = render_loaded(&loaded, Precision::F32, IntersectConfig::default(), &opts)
        .output
        .image;
    let mut var = Image::new(img.width, img.height);
    for c in ["R", "G", "B"] {
        var.set_channel(c, img.channel(&format!("{c}.var")).unwrap().to_vec());
    }
    (img, var)
}

/// False failures of the Z-tests on unbiased renders: raycheck's Cornell box at 256 spp with
/// eight seeds against Mitsuba's 16384-spp reference. Measured rates are printed; the verdict
/// must never fail, and the fraction of failing (pixel, channel) tests must stay far below the
/// 0.25 % the verdict allows.
#[test]
fn z_test_false_failure_rate_on_unbiased_renders() {
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/images/cornell_box");
    let reference = read_image(base.join("mitsuba_path.exr")).unwrap();
    let var_ref = read_image(base.join("mitsuba_path_var.exr")).unwrap();
    let sample_var = read_image(base.join("mitsuba_path_sample_var.exr")).unwrap();
    let rgb: Vec<String> = ["R", "G", "B"].iter().map(|s| (*s).to_string()).collect();
    let spp = 256;
    let seeds = 8u64;
    let (mut failed_two, mut failed_mitsuba) = (0, 0);
    let (mut frac_two, mut frac_mitsuba) = (0.0, 0.0);
    let mut max_global = 0f64;
    for seed in 100..100 + seeds {
        let (img, var) = path_render("cornell_box.toml", spp, seed);
        let opts = ZTestOptions {
            variance_floor: 1e-4 / f64::from(spp),
            ..ZTestOptions::default()
        };
        let two = z_test(&img, Some(&var), &reference, Some(&var_ref), &rgb, opts).unwrap();
        let mit = mitsuba_z_test(&img, spp, &reference, &sample_var, &rgb).unwrap();
        failed_two += usize::from(!two.passed);
        failed_mitsuba += usize::from(!mit.passed);
        frac_two += (1.0 - two.pass_fraction) / seeds as f64;
        frac_mitsuba += (1.0 - mit.pass_fraction) / seeds as f64;
        max_global = max_global.max(max_abs_z(
            &global_z(&img, &var, &reference, &var_ref, &rgb).unwrap(),
        ));
    }
    println!(
        "cornell_box, {seeds} unbiased renders at {spp} spp: two-sided test failed {failed_two}/{seeds} verdicts, \
         {:.4} % of tests on average; Mitsuba's statistic failed {failed_mitsuba}/{seeds}, {:.4} % of tests; max |global z| {max_global:.2}",
        100.0 * frac_two,
        100.0 * frac_mitsuba
    );
    assert_eq!(failed_two, 0);
    assert!(frac_two < 0.05e-2, "{frac_two}");
    assert!(max_global < 4.0, "{max_global}");
}

// ---------------------------------------------------------------------------------------------
// Own baselines in .npz: compared in the render's precision

/// A small manifest in a fresh folder: one AOV test of a sphere on a plane in f32, f64 and
/// Mp<113>, with a bit-exact own baseline in the format `ext` names.
fn npz_manifest(name: &str, ext: &str) -> PathBuf {
    let dir = out_dir(name).join("manifest");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("scenes")).unwrap();
    std::fs::write(
        dir.join("scenes/tiny.toml"),
        r#"
[camera]
origin = [0.0, 3.0, 5.0]
target = [0.0, 0.4, 0.0]
up     = [0.0, 1.0, 0.0]
fov    = 40
width  = 24
height = 18

[materials.white]
type   = "diffuse"
albedo = [0.7, 0.7, 0.7]

[[shapes]]
type     = "sphere"
center   = [0.0, 0.75, 0.0]
radius   = 0.75
material = "white"

[[shapes]]
type     = "plane"
point    = [0.0, 0.0, 0.0]
normal   = [0.0, 1.0, 0.0]
material = "white"
"#,
    )
    .unwrap();
    let manifest = dir.join("manifest.toml");
    std::fs::write(
        &manifest,
        format!(
            r#"
[[test]]
name = "tiny_aov"
scene = "scenes/tiny.toml"
integrator = "aov"
precisions = ["f32", "f64", "mp:113"]

  [[test.check]]
  kind = "aov"
  reference = "baselines/tiny_aov_{{precision}}.{ext}"
  max_mask_mismatch = 0.0
  max_t_ulp_p99 = 0.0
  max_normal_deg_p99 = 0.0
  max_id_mismatch = 0.0
  why = "bit-identical geometry"
"#
        ),
    )
    .unwrap();
    manifest
}

fn run_manifest(manifest: &Path, bless: bool, name: &str) -> Vec<CheckResult> {
    let opts = RunOptions {
        bless,
        out_dir: Some(out_dir(name).join("out")),
        ..RunOptions::default()
    };
    run(manifest, &opts).expect("manifest runs")
}

/// Adds one f64 ulp to every hit pixel's `t` of a baseline (a change f32 cannot hold).
fn nudge_t(path: &Path) {
    let mut img = read_image(path).unwrap();
    let mask = img.channel("mask").unwrap().to_vec();
    let t: Vec<f64> = img
        .channel("t")
        .unwrap()
        .iter()
        .zip(&mask)
        .map(|(&t, &m)| if m > 0.5 { t.next_up() } else { t })
        .collect();
    img.set_channel("t", t);
    write_image(path, &img).unwrap();
}

#[test]
fn npz_baselines_are_blessed_and_compared_in_the_renders_precision() {
    let manifest = npz_manifest("npz_baseline", "npz");
    let base = manifest.parent().unwrap().join("baselines");
    let blessed = run_manifest(&manifest, true, "npz_baseline");
    assert_eq!(blessed.len(), 3);
    for p in ["f32", "f64", "mp113"] {
        let path = base.join(format!("tiny_aov_{p}.npz"));
        assert_eq!(read_image(&path).unwrap().storage, Storage::F64, "{p}");
    }
    let results = run_manifest(&manifest, false, "npz_baseline");
    let storage = |r: &CheckResult| r.metrics["storage"].as_str().unwrap().to_string();
    for r in &results {
        assert_eq!(r.verdict, Verdict::Pass, "{r:#?}");
        let want = if r.precision == "f32" { "F32" } else { "F64" };
        assert_eq!(storage(r), want, "{}: comparison precision", r.precision);
    }
    // One f64 ulp on every hit depth: the f64 and Mp comparisons see it, the f32 one cannot.
    for p in ["f32", "f64", "mp113"] {
        nudge_t(&base.join(format!("tiny_aov_{p}.npz")));
    }
    let results = run_manifest(&manifest, false, "npz_nudged");
    let verdicts: Vec<(String, Verdict)> = results
        .iter()
        .map(|r| (r.precision.clone(), r.verdict))
        .collect();
    assert_eq!(
        verdicts,
        [
            ("f32".into(), Verdict::Pass),
            ("f64".into(), Verdict::Fail),
            ("mp113".into(), Verdict::Fail)
        ],
        "{results:#?}"
    );
    assert!(
        results[1].summary.contains("t ulp p50 1.0"),
        "{}",
        results[1].summary
    );
    // The failure images of an f64 comparison come in .npz too.
    let fail_dir = out_dir("npz_nudged").join("out/tiny_aov/f64");
    assert!(fail_dir.join("check0_img.npz").exists() && fail_dir.join("check0_ref.npz").exists());
}

#[test]
fn exr_baselines_stay_f32_comparisons() {
    let manifest = npz_manifest("exr_baseline", "exr");
    let base = manifest.parent().unwrap().join("baselines");
    run_manifest(&manifest, true, "exr_baseline");
    for p in ["f32", "f64", "mp113"] {
        let path = base.join(format!("tiny_aov_{p}.exr"));
        assert_eq!(read_image(&path).unwrap().storage, Storage::F32, "{p}");
    }
    // The same nudge is below f32 resolution: nothing to see in an EXR baseline.
    for p in ["f32", "f64", "mp113"] {
        nudge_t(&base.join(format!("tiny_aov_{p}.exr")));
    }
    for r in run_manifest(&manifest, false, "exr_nudged") {
        assert_eq!(r.verdict, Verdict::Pass, "{r:#?}");
        assert_eq!(r.metrics["storage"], "F32");
    }
}

#[test]
fn a_baseline_with_other_channels_than_the_render_fails_naming_them() {
    let manifest = npz_manifest("npz_channels", "npz");
    let base = manifest.parent().unwrap().join("baselines");
    run_manifest(&manifest, true, "npz_channels");
    // f32: a channel missing; f64: a channel the render does not produce.
    let path = base.join("tiny_aov_f32.npz");
    let mut img = read_image(&path).unwrap();
    img.channels.retain(|c| c.name != "prim");
    write_image(&path, &img).unwrap();
    let path = base.join("tiny_aov_f64.npz");
    let mut img = read_image(&path).unwrap();
    img.set_channel("extra", vec![0.0; img.pixel_count()]);
    write_image(&path, &img).unwrap();
    let results = run_manifest(&manifest, false, "npz_channels_run");
    assert_eq!(results[0].verdict, Verdict::Fail);
    assert!(
        results[0].summary.contains("tiny_aov_f32.npz") && results[0].summary.contains("`prim`"),
        "{}",
        results[0].summary
    );
    assert_eq!(results[1].verdict, Verdict::Fail);
    assert!(
        results[1].summary.contains("unexpected channel `extra`"),
        "{}",
        results[1].summary
    );
    assert_eq!(results[2].verdict, Verdict::Pass);
}

// ---------------------------------------------------------------------------------------------
// Single-pixel corruptions: the max caps, invalid normals and missing channels

/// A manifest in a fresh folder rendering the tiny scene in f64 with two AOV checks: an
/// "external" reference under `images/` (an f64 render written by the test, with p99 and max
/// caps like the Mitsuba checks') and an own baseline under `baselines/` (bit-identical). Returns
/// the manifest and the two reference paths.
fn corruption_manifest(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let tiny = npz_manifest(name, "npz");
    let dir = tiny.parent().unwrap().to_path_buf();
    let manifest = dir.join("corrupt.toml");
    std::fs::write(
        &manifest,
        r#"
[[test]]
name = "tiny_aov"
scene = "scenes/tiny.toml"
integrator = "aov"
precisions = ["f64"]

  [[test.check]]
  kind = "aov"
  reference = "images/tiny/external_aov.npz"
  max_mask_mismatch = 0.0
  max_t_ulp_p99 = 64.0
  max_normal_deg_p99 = 0.01
  max_t_ulp = 64.0
  max_normal_deg = 0.01
  max_id_mismatch = 0.0
  why = "an external reference's caps"

  [[test.check]]
  kind = "aov"
  reference = "baselines/tiny_aov_f64.npz"
  why = "own baseline: bit-identical, every cap forced to 0"
"#,
    )
    .unwrap();
    let scene = load_scene(&dir.join("scenes/tiny.toml")).unwrap();
    let opts = RenderOptions {
        integrator: IntegratorKind::Aov,
        ..RenderOptions::default()
    };
    let img = render_loaded(&scene, Precision::F64, IntersectConfig::default(), &opts)
        .output
        .image;
    let external = dir.join("images/tiny/external_aov.npz");
    std::fs::create_dir_all(external.parent().unwrap()).unwrap();
    write_image(&external, &img).unwrap();
    let own = dir.join("baselines/tiny_aov_f64.npz");
    std::fs::create_dir_all(own.parent().unwrap()).unwrap();
    write_image(&own, &img).unwrap();
    (manifest, external, own)
}

/// Applies `edit` to the image at `path` and writes it back.
fn corrupt(path: &Path, edit: impl Fn(&mut Image)) {
    let mut img = read_image(path).unwrap();
    edit(&mut img);
    write_image(path, &img).unwrap();
}

/// The index of a pixel near the image centre that is a hit (the sphere).
fn hit_pixel(img: &Image) -> usize {
    let mask = img.channel("mask").unwrap();
    let i = (img.height / 2) * img.width + img.width / 2;
    assert!(mask[i] > 0.5, "the centre pixel should hit the sphere");
    i
}

/// `t` of pixel `i` moved by `ulps` f64 ulps.
fn shift_t(img: &mut Image, i: usize, ulps: u32) {
    let mut t = img.channel("t").unwrap().to_vec();
    for _ in 0..ulps {
        t[i] = t[i].next_up();
    }
    img.set_channel("t", t);
}

/// Makes pixel `i`'s normal the zero vector (an invalid normal that `.npz` still stores).
fn zero_normal(img: &mut Image, i: usize) {
    for c in ["N.X", "N.Y", "N.Z"] {
        let mut n = img.channel(c).unwrap().to_vec();
        n[i] = 0.0;
        img.set_channel(c, n);
    }
}

#[test]
fn single_pixel_corruptions_are_caught() {
    let (manifest, external, own) = corruption_manifest("corrupt");
    let results = run_manifest(&manifest, false, "corrupt_clean");
    for r in &results {
        assert_eq!(r.verdict, Verdict::Pass, "uncorrupted: {r:#?}");
    }
    let pristine = (read_image(&external).unwrap(), read_image(&own).unwrap());
    let restore = || {
        write_image(&external, &pristine.0).unwrap();
        write_image(&own, &pristine.1).unwrap();
    };
    let i = hit_pixel(&pristine.0);
    let hits = pristine
        .0
        .channel("mask")
        .unwrap()
        .iter()
        .filter(|&&m| m > 0.5)
        .count();
    // One pixel is under 1 % of the hits: a p99 cap alone cannot see it.
    assert!(hits > 100, "{hits} hits");

    // (check index, corruption, what the summary must say)
    type Edit = Box<dyn Fn(&mut Image)>;
    let cases: Vec<(usize, &str, Edit, &str)> = vec![
        (
            0,
            "one pixel's t +1000 ulp (external)",
            Box::new(move |img: &mut Image| shift_t(img, i, 1000)),
            "max 1000.0",
        ),
        (
            1,
            "one pixel's t +1 ulp (own baseline)",
            Box::new(move |img: &mut Image| shift_t(img, i, 1)),
            "max 1.0",
        ),
        (
            0,
            "one normal zero (external)",
            Box::new(move |img: &mut Image| zero_normal(img, i)),
            "1 invalid normal",
        ),
        (
            1,
            "one normal zero (own baseline; .npz refuses a NaN normal)",
            Box::new(move |img: &mut Image| zero_normal(img, i)),
            "1 invalid normal",
        ),
        (
            0,
            "`t` channel removed (external)",
            Box::new(|img: &mut Image| img.channels.retain(|c| c.name != "t")),
            "has no `t` channel",
        ),
        (
            0,
            "normal channels removed (external; .npz holds N.X N.Y N.Z whole or not at all)",
            Box::new(|img: &mut Image| img.channels.retain(|c| !c.name.starts_with("N."))),
            "has no `N.X` channel",
        ),
        (
            1,
            "`prim` channel removed (own baseline)",
            Box::new(|img: &mut Image| img.channels.retain(|c| c.name != "prim")),
            "`prim`",
        ),
    ];
    for (k, what, edit, expect) in cases {
        restore();
        corrupt(if k == 0 { &external } else { &own }, edit);
        let results = run_manifest(&manifest, false, "corrupt_run");
        let r = &results[k];
        assert_eq!(r.verdict, Verdict::Fail, "{what} not caught: {r:#?}");
        assert!(r.summary.contains(expect), "{what}: {}", r.summary);
        // The other reference is untouched and still passes.
        assert_eq!(
            results[1 - k].verdict,
            Verdict::Pass,
            "{what}: {results:#?}"
        );
        if expect.starts_with("max") {
            // A single pixel leaves the p99 where it was: only the max cap catches it.
            let p99 = r.metrics["t_ulp"]["p99"].as_f64().unwrap();
            assert!(p99 <= 4.0, "{what}: p99 {p99}");
        }
        println!("{what}: caught: {}", r.summary);
    }
}

// ---------------------------------------------------------------------------------------------
// Own vs external references, and blessing

#[test]
fn references_are_own_by_location_not_by_label() {
    let (manifest, _, _) = corruption_manifest("own");
    let results = run_manifest(&manifest, false, "own_run");
    let own: Vec<bool> = results.iter().map(|r| r.own).collect();
    assert_eq!(own, [false, true], "{results:#?}");
    // The Mp<256> baseline of the committed manifest has its own label but is own all the same.
    let results = run_filtered("far_from_origin_aov", None, "own_mp");
    let mp: Vec<_> = results
        .iter()
        .filter(|r| r.label == "mp256 baseline")
        .collect();
    assert!(!mp.is_empty() && mp.iter().all(|r| r.own), "{mp:#?}");
    assert!(results
        .iter()
        .filter(|r| !r.reference.starts_with("baselines/"))
        .all(|r| !r.own));
}

#[test]
fn bless_refuses_while_an_external_check_fails() {
    let (manifest, external, own) = corruption_manifest("bless_refused");
    // Break the external reference at one pixel and make the own baseline stale, so that a
    // bless would change it.
    let i = hit_pixel(&read_image(&external).unwrap());
    corrupt(&external, |img| shift_t(img, i, 1000));
    corrupt(&own, |img| shift_t(img, i, 1));
    let before = std::fs::read(&own).unwrap();
    let opts = RunOptions {
        bless: true,
        out_dir: Some(out_dir("bless_refused").join("out")),
        ..RunOptions::default()
    };
    let err = run(&manifest, &opts).expect_err("bless must refuse");
    let msg = err.to_string();
    println!("{msg}");
    assert!(
        msg.contains("--bless refused")
            && msg.contains("tiny_aov [f64] aov vs external_aov")
            && msg.contains("images/tiny/external_aov.npz"),
        "{msg}"
    );
    assert_eq!(
        std::fs::read(&own).unwrap(),
        before,
        "the baseline was written"
    );
    // With the external reference repaired, the same bless goes through and rewrites it.
    corrupt(&external, |img| {
        let mut t = img.channel("t").unwrap().to_vec();
        for _ in 0..1000 {
            t[i] = t[i].next_down();
        }
        img.set_channel("t", t);
    });
    run(&manifest, &opts).expect("bless with every external check passing");
    assert_ne!(std::fs::read(&own).unwrap(), before);
    for r in run_manifest(&manifest, false, "bless_after") {
        assert_eq!(r.verdict, Verdict::Pass, "{r:#?}");
    }
}

/// The global z's spread on synthetic unbiased renders whose channels are perfectly correlated
/// (a grey scene: R = G = B per sample), as a path tracer's are: per channel it must be 1, so a
/// cap has the false-failure rate of a standard normal. The old statistic — one z over all
/// channels with their variances summed, which leaves out the channels' covariance — is run on
/// the same images as the broken variant, and its spread (√3) must be told apart.
#[test]
fn global_z_has_unit_spread_on_correlated_channels() {
    use rand::{rngs::SmallRng, Rng, SeedableRng};
    let (w, h, trials) = (32usize, 32usize, 400);
    let n = w * h;
    let rgb: Vec<String> = ["R", "G", "B"].iter().map(|s| (*s).to_string()).collect();
    let mut rng = SmallRng::seed_from_u64(7);
    let grey = |v: &[f64]| {
        let mut img = Image::new(w, h);
        for c in &rgb {
            img.set_channel(c, v.to_vec());
        }
        img
    };
    // Per pixel: true mean m, variance of the mean s²; the reference is exact (variance 0).
    let m: Vec<f64> = (0..n).map(|i| 0.2 + 0.6 * (i % 7) as f64 / 7.0).collect();
    let s2: Vec<f64> = (0..n).map(|i| 1e-4 * (1.0 + (i % 5) as f64)).collect();
    let reference = grey(&m);
    let zero_var = grey(&vec![0.0; n]);
    let var = grey(&s2);
    let (mut per_channel, mut summed) = (Vec::new(), Vec::new());
    for _ in 0..trials {
        // Box–Muller normal deviates, one per pixel, shared by the three channels.
        let a: Vec<f64> = (0..n)
            .map(|i| {
                let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
                m[i] + s2[i].sqrt() * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect();
        let img = grey(&a);
        let z = global_z(&img, &var, &reference, &zero_var, &rgb).unwrap();
        per_channel.push(z[0].1);
        // The broken variant: Σ over channels of the differences over √Σ of their variances.
        let d: f64 = a.iter().zip(&m).map(|(x, y)| 3.0 * (x - y)).sum();
        let v: f64 = 3.0 * s2.iter().sum::<f64>();
        summed.push(d / v.sqrt());
    }
    let sd = |z: &[f64]| {
        let mu = z.iter().sum::<f64>() / z.len() as f64;
        (z.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / (z.len() - 1) as f64).sqrt()
    };
    let (ok, old) = (sd(&per_channel), sd(&summed));
    println!("global z spread over {trials} synthetic renders: per channel {ok:.3}, old summed statistic {old:.3}");
    // With 400 trials the sample sd of a unit normal is within ±0.1 with probability > 0.999.
    assert!((0.9..1.1).contains(&ok), "per-channel z spread {ok}");
    assert!(
        old > 1.5,
        "the summed statistic's spread {old} should be ≈ √3"
    );
}

/// Writes a one-test manifest whose only check is `check` (TOML lines) into a fresh folder.
fn one_check_manifest(name: &str, test_fields: &str, check: &str) -> PathBuf {
    let dir = out_dir(name);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("manifest.toml");
    std::fs::write(
        &path,
        format!(
            "[[test]]\nname = \"typed_{name}\"\nscene = \"scenes/none.toml\"\nintegrator = \"aov\"\nprecisions = [\"f32\"]\n{test_fields}\n\n  [[test.check]]\n  reference = \"images/x.exr\"\n{check}\n"
        ),
    )
    .unwrap();
    path
}

/// The load error of a manifest, or a panic naming what loaded.
fn load_error(path: &Path) -> String {
    match raycheck::regress::load_manifest(path) {
        Ok(m) => panic!("{} loaded: {m:#?}", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_field_of_another_check_kind_is_a_load_error_naming_file_test_and_field() {
    // The broken manifest: an aov check (its `[[test.check]]` on line 8) carrying `max_flip` (a
    // pixels cap), which the old stringly-typed CheckSpec accepted and ignored.
    let bad = one_check_manifest(
        "aovflip",
        "",
        "  kind = \"aov\"\n  max_mask_mismatch = 0.0\n  max_flip = 0.1",
    );
    let e = load_error(&bad);
    for part in [
        &bad.display().to_string(),
        "typed_aovflip",
        "max_flip",
        "line 8",
        "aov check",
    ] {
        assert!(e.contains(part), "`{part}` not in: {e}");
    }
    // The same manifest without the stray field loads: the error above is the field's.
    let good = one_check_manifest("aovok", "", "  kind = \"aov\"\n  max_mask_mismatch = 0.0");
    let m = raycheck::regress::load_manifest(&good).expect("a well-formed aov check loads");
    assert!(matches!(
        m.tests[0].checks[0].kind,
        raycheck::regress::CheckKind::Aov(ref a) if a.max_mask_mismatch == Some(0.0)
    ));
    // Each kind rejects the others' fields, and a ztest its own contradictory ones.
    for (kind, check, needle) in [
        (
            "pixels",
            "  kind = \"pixels\"\n  max_t_ulp = 1.0",
            "max_t_ulp",
        ),
        (
            "ztest",
            "  kind = \"ztest\"\n  variance = \"v.exr\"\n  fail = 0.1",
            "fail",
        ),
        (
            "zboth",
            "  kind = \"ztest\"\n  variance = \"v.exr\"\n  sample_variance = \"s.exr\"",
            "exactly one",
        ),
        (
            "zglobal",
            "  kind = \"ztest\"\n  sample_variance = \"s.exr\"\n  max_global_z = 3.0",
            "max_global_z",
        ),
        ("kind", "  kind = \"pixel\"", "pixel"),
        ("prec", "  kind = \"aov\"\n  precisions = [\"f33\"]", "f33"),
    ] {
        let e = load_error(&one_check_manifest(kind, "", check));
        assert!(
            e.contains(needle) && e.contains(&format!("typed_{kind}")),
            "{kind}: {e}"
        );
    }
    // Test settings are resolved at load: a depth the render front end rejects is rejected here.
    let e = load_error(&one_check_manifest(
        "depth",
        "max_depth = -2",
        "  kind = \"aov\"",
    ));
    assert!(e.contains("max_depth") && e.contains("got -2"), "{e}");
    let e = load_error(&one_check_manifest("spp", "spp = 0", "  kind = \"aov\""));
    assert!(e.contains("spp") && e.contains("got 0"), "{e}");
}

#[test]
fn one_resolution_gives_path_renders_the_scenes_depth_else_unlimited() {
    use raycheck::options::{RenderSettings, MAX_DEPTH};
    let path = RenderSettings {
        integrator: Some(IntegratorKind::Path),
        ..RenderSettings::default()
    };
    let none = RenderSettings::default();
    let scene8 = RenderSettings {
        max_depth: Some(8),
        ..RenderSettings::default()
    };
    // No depth anywhere: unlimited for path (the CLI's documented default; regress used 8).
    let o = RenderOptions::resolve(&path, &none, false).unwrap();
    assert_eq!(o.max_depth, u32::MAX);
    // The scene's depth, unless the front end gives one.
    assert_eq!(
        RenderOptions::resolve(&path, &scene8, false)
            .unwrap()
            .max_depth,
        8
    );
    let front3 = RenderSettings {
        max_depth: Some(3),
        ..path.clone()
    };
    assert_eq!(
        RenderOptions::resolve(&front3, &scene8, false)
            .unwrap()
            .max_depth,
        3
    );
    // Whitted keeps 8 bounces by default.
    assert_eq!(
        RenderOptions::resolve(&none, &none, false)
            .unwrap()
            .max_depth,
        8
    );
    // Out-of-range front-end values are errors naming the setting.
    for bad in [-2, MAX_DEPTH + 1] {
        let s = RenderSettings {
            max_depth: Some(bad),
            ..path.clone()
        };
        assert_eq!(
            RenderOptions::resolve(&s, &none, false).unwrap_err().field,
            "max_depth"
        );
    }
    // The manifest's path tests all give their scenes' depth, so the fix changes no render of
    // the committed suite: every path test's scene has `[render] max_depth`.
    let loaded = raycheck::regress::load_manifest(&manifest()).unwrap();
    let base = manifest().parent().unwrap().to_path_buf();
    for t in loaded
        .tests
        .iter()
        .filter(|t| t.integrator == IntegratorKind::Path)
    {
        let scene = load_scene(&base.join(&t.scene)).unwrap();
        assert!(
            t.max_depth.is_some() || scene.render.max_depth.is_some(),
            "{}: no depth given",
            t.name
        );
    }
}
