//! The fuzz targets' checks under `cargo test`, without cargo-fuzz: every committed corpus file
//! (`fuzz/corpus/<target>/*`) goes through exactly the checks of its target
//! (`raycheck::testkit::fuzz`), and every crash the fuzzer ever found has a
//! named test with its minimal input.
//!
//! The seed corpora are written by the ignored test `write_seed_corpora` from the cases listed
//! here (`cargo test --release --test fuzz_regressions -- --ignored write_seed_corpora`), so each
//! seed is readable as source.

use raycheck::testkit::fuzz;

use std::path::{Path, PathBuf};

use fuzz::{
    check_box, check_bytes, check_obj, check_quadric, check_scene, check_triangle, BoxCase,
    DiscCase, PlaneCase, QuadricCase, RayCase, SphereCase, TriangleCase, TARGETS,
};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// An empty folder for the scene checks (no scene may read a file).
fn scratch() -> PathBuf {
    let d = std::env::temp_dir().join(format!("raycheck-fuzz-regressions-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("create scratch folder");
    d
}

/// A ray case from `o` along `d` over `(0, ∞)` (flags 0: no aiming, no normalising).
fn ray(o: [f64; 3], d: [f64; 3]) -> RayCase {
    RayCase {
        flags: 0,
        o,
        d,
        aim: [0.0; 3],
        t_min: 0.0,
        t_max: f64::INFINITY,
    }
}

/// A ray case from `o` aimed at the family's target point built from `aim` (flags bit 0).
fn aimed(o: [f64; 3], aim: [f64; 3]) -> RayCase {
    RayCase {
        flags: 1,
        aim,
        ..ray(o, [0.0; 3])
    }
}

/// The seed inputs of every target: `(target, file name, bytes)`.
fn seeds() -> Vec<(&'static str, &'static str, Vec<u8>)> {
    let far = 1e5;
    let mut s = vec![
        // Spheres: head-on from outside, from inside, grazing, far from the origin, tiny.
        (
            "sphere",
            "unit-head-on",
            SphereCase {
                center: [0.0; 3],
                radius: 1.0,
                ray: ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
            }
            .encode(),
        ),
        (
            "sphere",
            "from-inside",
            SphereCase {
                center: [0.5, 0.25, 0.0],
                radius: 2.0,
                ray: ray([0.5, 0.25, 0.0], [1.0, 2.0, 3.0]),
            }
            .encode(),
        ),
        (
            "sphere",
            "grazing",
            SphereCase {
                center: [0.0; 3],
                radius: 1.0,
                ray: ray([1.0, -5.0, 0.0], [0.0, 1.0, 0.0]),
            }
            .encode(),
        ),
        (
            "sphere",
            "far-aimed",
            SphereCase {
                center: [99998.9, 100000.7, 99999.7],
                radius: 0.7,
                ray: aimed([far, far + 1.6, far + 5.5], [0.3, 0.4, 1.0]),
            }
            .encode(),
        ),
        (
            "sphere",
            "tiny-aimed",
            SphereCase {
                center: [1.0, 2.0, 3.0],
                radius: 1e-9,
                ray: aimed([0.0; 3], [-1.0, -2.0, -3.0]),
            }
            .encode(),
        ),
        // Planes: straight down, oblique far away.
        (
            "plane",
            "floor",
            PlaneCase {
                point: [0.0; 3],
                normal: [0.0, 1.0, 0.0],
                ray: ray([0.0, 1.0, 5.0], [0.0, -0.2, -1.0]),
            }
            .encode(),
        ),
        (
            "plane",
            "far-oblique",
            PlaneCase {
                point: [far; 3],
                normal: [1.0, 2.0, 3.0],
                ray: aimed([far + 3.0, far - 1.0, far + 7.0], [0.5, 0.5, 0.0]),
            }
            .encode(),
        ),
        // Discs: through the middle, just inside the rim.
        (
            "disc",
            "middle",
            DiscCase {
                center: [0.0, 1.99, 0.0],
                normal: [0.0, -1.0, 0.0],
                radius: 0.3,
                ray: ray([0.0, 1.0, 0.0], [0.1, 1.0, 0.0]),
            }
            .encode(),
        ),
        (
            "disc",
            "near-rim",
            DiscCase {
                center: [1.0, 2.0, 3.0],
                normal: [1.0, 1.0, 1.0],
                radius: 1.0,
                ray: aimed([5.0, 5.0, 5.0], [0.7, -0.7, 0.0]),
            }
            .encode(),
        ),
        // Triangles: interior, exactly on an edge, exactly on a vertex, small and far away.
        (
            "triangle",
            "interior",
            TriangleCase {
                flags: 0,
                v: [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                ray: aimed([0.2, 0.3, 2.0], [0.25, 0.25, 0.0]),
            }
            .encode(),
        ),
        (
            "triangle",
            "on-edge",
            TriangleCase {
                flags: 0,
                v: [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                ray: ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]),
            }
            .encode(),
        ),
        (
            "triangle",
            "on-vertex",
            TriangleCase {
                flags: 0,
                v: [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [0.0, 1.0, 0.0]],
                ray: ray([0.0, 1.0, -3.0], [0.0, 0.0, 1.0]),
            }
            .encode(),
        ),
        (
            "triangle",
            "far-small",
            TriangleCase {
                flags: 1,
                v: [[far, far, far], [1e-3, 0.0, 0.0], [0.0, 1e-3, 1e-4]],
                ray: aimed([far - 1.0, far - 2.0, far + 3.0], [0.3, 0.3, 0.0]),
            }
            .encode(),
        ),
        // Quadrics: a sphere, the far-from-origin scene's cylinder, a centred cone (flags 0b11).
        (
            "quadric",
            "sphere",
            QuadricCase {
                flags: 0,
                coef: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0],
                min: [-2.0; 3],
                max: [2.0; 3],
                ray: ray([0.0, 0.0, -5.0], [0.01, 0.02, 1.0]),
            }
            .encode(),
        ),
        (
            "quadric",
            "far-cylinder",
            QuadricCase {
                flags: 0,
                coef: [
                    1.0,
                    0.0,
                    1.0,
                    0.0,
                    0.0,
                    0.0,
                    -199999.8,
                    0.0,
                    -199996.8,
                    19999660002.4475,
                ],
                min: [99999.55, 100000.0, 99998.05],
                max: [100000.25, 100001.3, 99998.75],
                ray: aimed([far, far + 1.6, far + 5.5], [99999.9, 100000.5, 99998.4]),
            }
            .encode(),
        ),
        (
            "quadric",
            "centred-cone",
            QuadricCase {
                flags: 3,
                coef: [1.0, 1.0, -0.25, 0.0, 0.0, 0.0, 3.0, -2.0, 1.0, 0.0],
                min: [0.0; 3],
                max: [2.0, 2.0, 2.0],
                ray: aimed([3.0, -2.0, 6.0], [3.5, -2.0, 2.0]),
            }
            .encode(),
        ),
        // Boxes: from outside, from inside, along a face plane (the IEEE ±0 / NaN slab case).
        (
            "box",
            "outside",
            BoxCase {
                flags: 0,
                min: [-1.0; 3],
                max: [1.0; 3],
                ray: aimed([3.0, 4.0, 5.0], [0.5, 0.5, 0.5]),
            }
            .encode(),
        ),
        (
            "box",
            "inside",
            BoxCase {
                flags: 0,
                min: [100000.9, 100000.0, 99999.0],
                max: [100001.7, 100000.8, 99999.8],
                ray: ray([100001.0, 100000.5, 99999.5], [1.0, -1.0, 0.5]),
            }
            .encode(),
        ),
        (
            "box",
            "in-face-plane",
            BoxCase {
                flags: 0,
                min: [0.0; 3],
                max: [1.0; 3],
                ray: ray([-1.0, 0.0, 0.5], [1.0, 0.0, 0.0]),
            }
            .encode(),
        ),
        // OBJ: a quad (fan-triangulated), with negative indices, normals and texture coordinates.
        (
            "obj",
            "quad",
            b"# a unit quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -3 -1\n"
                .to_vec(),
        ),
    ];
    // Scenes: the examples without meshes (a mesh would make the parser read a file), and the
    // far-from-origin example with its mesh shape (the last one) and every mention of it cut.
    for name in ["cornell", "slide19"] {
        let text = std::fs::read(repo().join("scenes").join(format!("{name}.toml")))
            .expect("example scene");
        s.push(("scene", name, text));
    }
    let far_text =
        std::fs::read_to_string(repo().join("scenes/far_from_origin.toml")).expect("example scene");
    let mut kept = Vec::new();
    let mut in_mesh = false;
    for line in far_text.lines() {
        if line.starts_with("[[") {
            in_mesh = line.contains("mesh");
        }
        if in_mesh {
            continue;
        }
        match line.find('#') {
            Some(i) if line.to_ascii_lowercase().contains("mesh") => kept.push(&line[..i]),
            _ => kept.push(line),
        }
    }
    s.push((
        "scene",
        "far_from_origin-no-mesh",
        kept.join("\n").into_bytes(),
    ));
    s
}

/// Writes the seeds into `fuzz/corpus/<target>/seed-<name>` (run explicitly; see the module docs).
#[test]
#[ignore = "writes the committed seed corpora; run explicitly"]
fn write_seed_corpora() {
    for (target, name, bytes) in seeds() {
        let dir = repo().join("fuzz/corpus").join(target);
        std::fs::create_dir_all(&dir).expect("corpus folder");
        std::fs::write(dir.join(format!("seed-{name}")), bytes).expect("write seed");
    }
}

/// Every seed, straight from the list (also when the corpus folders are missing).
#[test]
fn seeds_pass_the_fuzz_checks() {
    let dir = scratch();
    for (target, name, bytes) in seeds() {
        eprintln!("{target}/{name}");
        check_bytes(target, &bytes, &dir);
        // The scene seeds must get past the mesh guard and parse, or they would test nothing.
        if target == "scene" {
            let text = std::str::from_utf8(&bytes).expect("UTF-8 seed");
            assert!(!fuzz::may_name_mesh(text), "{name} mentions a mesh");
            raycheck::scene::parse_scene(text, &dir.join("seed.toml")).expect(name);
        }
    }
}

/// Every committed corpus file of every target, through that target's checks.
#[test]
fn corpus_files_pass_the_fuzz_checks() {
    let dir = scratch();
    let mut count = 0;
    for target in TARGETS {
        let folder = repo().join("fuzz/corpus").join(target);
        let Ok(entries) = std::fs::read_dir(&folder) else {
            panic!("missing corpus folder {}", folder.display());
        };
        let mut files: Vec<PathBuf> = entries
            .map(|e| e.expect("corpus entry").path())
            .filter(|p| p.is_file())
            .collect();
        files.sort();
        assert!(!files.is_empty(), "empty corpus {}", folder.display());
        for f in files {
            eprintln!("{}", f.display());
            check_bytes(target, &std::fs::read(&f).expect("read corpus file"), &dir);
            count += 1;
        }
    }
    assert!(count >= TARGETS.len());
}

/// The decoder reads past the end as zeros, so every input (even an empty one) is a case.
#[test]
fn empty_inputs_decode_and_pass() {
    let dir = scratch();
    for target in TARGETS {
        check_bytes(target, &[], &dir);
    }
}

/// A seed encodes its values exactly (selector 0, raw bits), NaN payloads and −0 included.
#[test]
fn encoding_round_trips() {
    let c = BoxCase {
        flags: 5,
        min: [-0.0, f64::NAN, f64::MIN_POSITIVE / 4.0],
        max: [f64::INFINITY, 1e300, -3.5],
        ray: ray([1.0, 2.0, 3.0], [0.0, -0.0, 1e-320]),
    };
    let back = BoxCase::decode(&c.encode());
    assert_eq!(
        format!("{:?}", back.min.map(f64::to_bits)),
        format!("{:?}", c.min.map(f64::to_bits))
    );
    assert_eq!(back.max, c.max);
    assert_eq!(back.ray.d.map(f64::to_bits), c.ray.d.map(f64::to_bits));
}

/// The watertight check is not vacuous: on the seeds that hit the interior, the exact answer has
/// a large margin in every precision, so `check_watertight` really compares (and on a clear miss
/// beside the triangle, too).
#[test]
fn watertight_claims_on_clear_cases() {
    use raycheck::shapes::Triangle;
    use raycheck::{Ray, Real, Vec3};
    fn claim<R: Real>(v: [[f64; 3]; 3], o: [f64; 3], d: [f64; 3]) -> Option<bool> {
        let t = Triangle::new(
            Vec3::<f64>::from_f64(v[0]).cast::<R>(),
            Vec3::<f64>::from_f64(v[1]).cast(),
            Vec3::<f64>::from_f64(v[2]).cast(),
        )
        .ok()?;
        let r = Ray::<f64>::from_f64(o, d).cast::<R>();
        fuzz::watertight_claim(&t, &r, &R::zero(), &R::infinity())
    }
    let unit = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
    let far = [
        [1e5, 1e5, 1e5],
        [1e5 + 1e-3, 1e5, 1e5],
        [1e5, 1e5 + 1e-3, 1e5 + 1e-4],
    ];
    let aim_far = [1e5 + 3e-4, 1e5 + 3e-4, 1e5 + 3e-5];
    let o_far = [1e5 - 1.0, 1e5 - 2.0, 1e5 + 3.0];
    let d_far = [
        aim_far[0] - o_far[0],
        aim_far[1] - o_far[1],
        aim_far[2] - o_far[2],
    ];
    assert_eq!(
        claim::<f64>(unit, [0.2, 0.3, 2.0], [0.05, -0.05, -2.0]),
        Some(true)
    );
    assert_eq!(
        claim::<f32>(unit, [0.2, 0.3, 2.0], [0.05, -0.05, -2.0]),
        Some(true)
    );
    assert_eq!(
        claim::<raycheck::Mp<64>>(unit, [0.2, 0.3, 2.0], [0.05, -0.05, -2.0]),
        Some(true)
    );
    assert_eq!(claim::<f64>(far, o_far, d_far), Some(true));
    // In f32 the 10⁻³ triangle at 10⁵ collapses (spacing 2⁻⁷ there): the constructor rejects it.
    assert_eq!(claim::<f32>(far, o_far, d_far), None);
    assert_eq!(
        claim::<f64>(unit, [2.0, 2.0, 1.0], [0.0, 0.0, -1.0]),
        Some(false)
    );
    // Behind the origin: a clear miss by t.
    assert_eq!(
        claim::<f64>(unit, [0.25, 0.25, -1.0], [0.0, 0.0, -1.0]),
        Some(false)
    );
}

/// The scene target's file guard: anything that could spell `mesh` is skipped.
#[test]
fn scene_guard_refuses_meshes_and_escapes() {
    assert!(fuzz::may_name_mesh("type = \"mesh\""));
    assert!(fuzz::may_name_mesh("type = \"MESH\""));
    assert!(fuzz::may_name_mesh("type = \"\\u006desh\""));
    assert!(!fuzz::may_name_mesh("type = \"sphere\""));
    // And the example that has a mesh is indeed refused before parsing.
    let text = std::fs::read_to_string(repo().join("scenes/mesh.toml")).expect("mesh scene");
    assert!(fuzz::may_name_mesh(&text));
    check_scene(&text, Path::new("/nonexistent"));
}

/// The OBJ checks accept a plain triangle.
#[test]
fn obj_triangle_passes() {
    check_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
}

// ---------------------------------------------------------------------------------------------
// Crashes found by the fuzzer, one test each, minimal input inline
// ---------------------------------------------------------------------------------------------

/// Found by the `sphere` seed `tiny-aimed` (then by the fuzzer in many variants): a sphere of
/// radius 1e-9 at (1, 2, 3), hit by the ray from the origin along (1, 2, 3). In `f32` the two roots
/// `1 ± 2.7·10⁻¹⁰` both round to `t = 1`, so `o + t·d` is exactly the centre and Haines's
/// re-projection `c + (p − c)·r/|p − c|` is `0/0`: the hit has `t` in range but a NaN point,
/// normal and bound. A precision limit (the sphere is smaller than `R`'s spacing at the hit), so
/// the checks exempt it — and check what is still true: `t` is in range, the point is non-finite
/// only where `o + t·d` equals the centre, and the formulations that leave `p` on the ray give a
/// finite point.
#[test]
fn haines_sphere_below_resolution_gives_nan_point() {
    use raycheck::shapes::SphereMethod;
    use raycheck::{Ray, Shape, Vec3};
    let case = SphereCase {
        center: [1.0, 2.0, 3.0],
        radius: 1e-9,
        ray: ray([0.0; 3], [1.0, 2.0, 3.0]),
    };
    fuzz::check_sphere(&case);
    let s = Shape::Sphere(
        raycheck::shapes::Sphere::new(Vec3::<f32>::from_f64(case.center), 1e-9f32).unwrap(),
    );
    let r = Ray::<f32>::from_f64(case.ray.o, case.ray.d);
    let (t_min, t_max) = (0.0f32, f32::INFINITY);
    for m in [
        SphereMethod::Algebraic,
        SphereMethod::Geometric,
        SphereMethod::Haines,
    ] {
        let h = s
            .intersect(raycheck::Formulation::Sphere(m), &r, &t_min, &t_max)
            .expect("the ray passes through the centre");
        assert!(h.t > t_min && h.t < t_max);
        if m == SphereMethod::Haines {
            assert!(h.p.is_finite() || r.at(&h.t) == Vec3::from_f64(case.center));
        } else {
            assert!(h.p.is_finite(), "{m:?}: {h:?}");
        }
    }
}

/// Found by the `box` target (f32, a point box at the origin, origin `2.3e-41`): the robust slabs
/// scaled `t_far` by `1 + 2γ(3)` also when it is negative, which *lowers* it, so for a box behind
/// the origin (`t_min < 0`) whose entry and exit coincide, the plain slabs hit and the robust slabs
/// — meant to be the conservative ones — missed. Minimal input: the zero-thickness wall `x = −1`,
/// the ray from the origin along `+x`, `t` over `(−∞, ∞)`: both must hit at `t = −1`. Fixed in
/// `src/shapes/aabb.rs` (a negative `t_far` is scaled by `1 − 2γ(3)`, as the BVH already did).
#[test]
fn robust_slabs_keep_a_flat_box_behind_the_origin() {
    use raycheck::shapes::{Aabb, BoxMethod};
    use raycheck::{Formulation, Ray, Shape, Vec3};
    fn run<R: raycheck::Real>() {
        let b = Shape::Box(
            Aabb::new(
                Vec3::<R>::from_f64([-1.0, -1.0, -1.0]),
                Vec3::from_f64([-1.0, 1.0, 1.0]),
            )
            .unwrap(),
        );
        let r = Ray::<R>::from_f64([0.0; 3], [1.0, 0.0, 0.0]);
        let (lo, hi) = (-R::infinity(), R::infinity());
        for m in [BoxMethod::Slabs, BoxMethod::RobustSlabs] {
            let h = b.intersect(Formulation::Box(m), &r, &lo, &hi);
            assert_eq!(h.map(|h| h.t.to_f64()), Some(-1.0), "{} {m:?}", R::NAME);
        }
    }
    run::<f32>();
    run::<f64>();
    run::<raycheck::Mp<64>>();
    let case = BoxCase {
        flags: 2 << 2,
        min: [-1.0, -1.0, -1.0],
        max: [-1.0, 1.0, 1.0],
        ray: ray([0.0; 3], [1.0, 0.0, 0.0]),
    };
    check_box(&case);
}

/// Found by the `obj` target (with overflow checks on): a face referencing a texture coordinate
/// (or normal) index out of range, `f 1/1/1 2/1/1 3/-3 -1`, passed the pre-pass (which checked
/// only vertex indices) and made `tobj` compute `index * 2` on a wrapped-around relative index:
/// "attempt to multiply with overflow", a panic in debug and test builds. Fixed in
/// `src/scene/obj.rs`: the pre-pass checks `vt` and `vn` indices like vertex indices (and
/// `i64::MIN` no longer overflows its negation). Each must now be a located error.
#[test]
fn obj_out_of_range_texcoord_or_normal_index_is_an_error() {
    let head = "v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvn 0 0 1\n";
    for face in [
        "f 1/1/1 2/1/1 3/-3 -1",
        "f 1/2 2/1 3/1",
        "f 1//2 2//1 3//1",
        "f 1//-2 2//1 3//1",
        "f 1/0 2 3",
        "f -9223372036854775808 2 3",
        "f 1/-9223372036854775808 2 3",
    ] {
        let text = format!("{head}{face}\n");
        let e = raycheck::scene::obj::parse_obj(&text, Path::new("t.obj"))
            .expect_err(face)
            .to_string();
        assert!(
            e.contains("t.obj:6:") && e.contains("out of range"),
            "{face}: {e}"
        );
        check_obj(&text);
    }
    // In-range references of every form still load.
    let text = format!("{head}f 1/1/1 2//1 3/1 \nf -3/-1/-1 -2 -1\n");
    let mesh = raycheck::scene::obj::parse_obj(&text, Path::new("t.obj")).expect("valid");
    assert_eq!(mesh.triangles.len(), 2);
}

/// Found by the `obj` target in a CI run (`crash-b8e818ea…`, kept as
/// `fuzz/corpus/obj/regression-polyline-texcoord`): tobj parses `l` (polyline) elements exactly as
/// faces, and `l 1/-41` resolved the relative texture-coordinate index to a wrapped-around `usize`
/// whose `index * 2` overflowed — a panic in debug and fuzz builds. The pre-pass skipped `l`
/// lines. Fixed in `src/scene/obj.rs`: `l` references get the face checks, and polylines are
/// blanked before tobj sees them (it would turn `l 1 2 3` into a triangle).
#[test]
fn obj_polyline_with_out_of_range_index_is_an_error() {
    let head = "v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nf 1 2 3\n";
    for (element, what) in [
        ("l 1/-41 2", "out of range"),
        ("l\x0c\x0c 1/-41 / -3 -1", "out of range"),
        ("l 9 1", "out of range"),
        ("l 1", "at least 2"),
    ] {
        let text = format!("{head}{element}\n");
        let e = raycheck::scene::obj::parse_obj(&text, Path::new("t.obj"))
            .expect_err(element)
            .to_string();
        assert!(
            e.contains("t.obj:6:") && e.contains(what),
            "{element:?}: {e}"
        );
        check_obj(&text);
    }
    // A valid polyline is accepted and contributes no triangle.
    let mesh = raycheck::scene::obj::parse_obj(&format!("{head}l 1 2 3\n"), Path::new("t.obj"))
        .expect("valid");
    assert_eq!(mesh.triangles.len(), 1);
    // The fuzzer's input itself, byte for byte.
    let raw = std::fs::read(repo().join("fuzz/corpus/obj/regression-polyline-texcoord")).unwrap();
    check_obj(&String::from_utf8_lossy(&raw));
}

/// Found by the `triangle` target (f64): coordinates near `3·10²³¹` make Möller–Trumbore's
/// products `(o − v₀)·(d × e₂)` overflow, so it reports a hit with NaN barycentrics and a NaN
/// point. Outside the range where `R` can form those products (`triangle_products_ok` in the
/// checks), so a limit of the type, not a bug; the checks assert only what still holds (`t` in
/// range).
#[test]
fn triangle_products_overflowing_f64_are_exempt() {
    check_triangle(&TriangleCase {
        flags: 0,
        v: [
            [0.0, 0.0, -1.0],
            [-1.0, 0.0, 0.0],
            [3.64556100977825e-304, 9.332636185032189e-302, 0.0],
        ],
        ray: ray(
            [0.0, -3.1050365547505755e231, -1.3349918974505688e95],
            [
                -9.332636185032189e-302,
                3.1050365547505755e231,
                1.3349918974505688e95,
            ],
        ),
    });
}

/// Found by the `plane` and `disc` targets (f64): a finite `t` near `10³⁰⁸` times a direction
/// component of `10¹⁰` overflows, so the hit point has an infinite component and its bound a NaN.
/// A limit of the type (the exact point is beyond `f64`); the checks exempt the bound of a
/// non-finite point.
#[test]
fn plane_hit_point_beyond_f64_is_exempt() {
    let case = PlaneCase {
        point: [1e298, 0.0, 0.0],
        normal: [1.0, 0.0, 0.0],
        ray: ray([0.0; 3], [1e-10, 1e10, 0.0]),
    };
    fuzz::check_plane(&case);
    use raycheck::{Formulation, Ray, Shape, Vec3};
    let p = Shape::Plane(
        raycheck::shapes::Plane::new(
            &Vec3::<f64>::from_f64(case.point),
            &Vec3::from_f64([1.0, 0.0, 0.0]),
        )
        .unwrap(),
    );
    let r = Ray::<f64>::from_f64(case.ray.o, case.ray.d);
    let h = p
        .intersect(
            Formulation::Plane(raycheck::shapes::PlaneMethod::Hesse),
            &r,
            &0.0,
            &f64::INFINITY,
        )
        .expect("t = 1e308 is finite");
    assert!(h.t.is_finite() && h.p.y.is_infinite());
}

/// Found by the `plane` target (f32) and the `disc` target (f64): a normal so short that its
/// squared length is subnormal in `R` (here `(0, 0, 10⁻²¹)` in `f32`: `|n|² ≈ 10⁻⁴²`) passes
/// the constructors' finiteness check after normalising, but the normalised normal is off unit
/// length (it was `|n|² − 1 ≈ −5·10⁻⁴`: the subnormal square keeps few bits). Fixed: the
/// constructors now divide such a normal by its largest component before normalising
/// (`shapes::unit_normal`; in-range normals take the unchanged plain path).
#[test]
fn plane_normal_too_small_to_square_is_prescaled() {
    use raycheck::shapes::Plane;
    use raycheck::Vec3;
    let case = PlaneCase {
        point: [0.0, 0.0, 4.0],
        normal: [0.0, 0.0, 1e-21],
        ray: ray([1.0, 2.0, 0.0], [0.0, 0.0, 1.0]),
    };
    fuzz::check_plane(&case);
    if let Ok(p) = Plane::new(
        &Vec3::<f32>::from_f64(case.point),
        &Vec3::from_f64(case.normal),
    ) {
        // The constructor pre-scales normals whose squared length leaves the normal range, so
        // the stored normal is unit (it was 1 − 5e-4 before that fix).
        assert!(
            p.normal.z == 1.0 && p.normal.x == 0.0 && p.normal.y == 0.0,
            "{p:?}"
        );
    }
}

/// Found by the `triangle` target (f64): a triangle hit at `t ≈ 2·10⁶²³` (a huge origin over a
/// subnormal direction component). The oracle used to stand `2^2000` in for `t_max = ∞` and so
/// reported a miss; it now uses a bound derived from the inputs' bit sizes that no hit can reach.
#[test]
fn oracle_infinite_t_max_admits_huge_t() {
    use raycheck::oracle::exact_hit;
    use raycheck::shapes::Triangle;
    use raycheck::{Ray, Shape, Vec3};
    let tri = Shape::Triangle(
        Triangle::new(
            Vec3::<f64>::from_f64([0.0, 0.0, 0.0]),
            Vec3::from_f64([1.0, 0.0, 0.0]),
            Vec3::from_f64([0.0, 1.0, 0.0]),
        )
        .unwrap(),
    );
    let r = Ray::<f64>::from_f64([0.25, 0.25, 1e300], [0.0, 0.0, -5e-324]);
    assert!(exact_hit(&tri, &r, &0.0, &f64::INFINITY).is_some());
}

/// Found by the `triangle` target (f64): vertices `(4.2·10⁻¹⁴⁰, 1.35·10¹⁷, 0)`, `(0, 1, 0)`,
/// `(0, 1.4·10⁻³¹², 3.9·10⁻²⁶⁵)`. Exactly, the face normal is about `(−5·10⁻²⁴⁸, 0, 4·10⁻¹⁴⁰)`
/// (fine to normalise), but `v1 − v0` rounds `1 − 1.35·10¹⁷` to `−1.35·10¹⁷`, so the computed
/// cross product is `(−5·10⁻²⁴⁸, 0, 0)`, whose square underflows: the constructor accepts the
/// triangle (its normal is non-zero) and every hit's `n` is `(−∞, NaN, NaN)`. A limit of `f64`
/// for such a sliver; the checks skip `normal-unit` when the computed face normal is outside
/// `normal_window` and still check `t` (and the point, which is finite).
#[test]
fn triangle_normal_of_rounded_edges_underflows() {
    let case = TriangleCase {
        flags: 0,
        v: [
            [4.1986725672294305e-140, 1.350376200769372e17, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 1.35409856411e-312, 3.876776390666547e-265],
        ],
        ray: RayCase {
            flags: 2 << 2,
            ..ray(
                [-2.714263627468746e30, 0.0, 0.0],
                [2.714263627468746e30, 1.350376200769372e17, 0.0],
            )
        },
    };
    check_triangle(&case);
}

/// Found by the `quadric` target (f64): coefficients up to `10²⁷²` and a hit at `|p| ≈ 10²⁵⁷`
/// make `∇Q(p)` overflow, so the normal `∇Q/|∇Q|` is the zero vector (which the formulation's
/// `is_finite` test for singular points lets through) and the bound `|Q(p)|/|∇Q(p)|` is `∞/∞`,
/// NaN. A limit of `f64`; the checks skip `normal-unit` and `p-error-sane` for quadric hits whose
/// gradient is outside `normal_window`, and still check `t` and the point.
#[test]
fn quadric_gradient_overflow_gives_nan_bound() {
    check_quadric(&QuadricCase {
        flags: 0,
        coef: [
            1.0,
            2.040001e-317,
            0.0,
            0.0,
            3.2593855349227e-311,
            0.0,
            1.890851254427691e185,
            9.88006591796875e-5,
            -4.868709522009783e-33,
            -1.0569192463532903e272,
        ],
        min: [
            -1.0988526247621837e272,
            -1.0937017530776991e272,
            -1.0995129929261033e272,
        ],
        max: [
            1.3824172084878715e306,
            -5.237424931763692e151,
            2.2260887253804215e74,
        ],
        ray: ray(
            [
                256.0102456922489,
                2.2260887253803894e74,
                5.3184707045317644e-225,
            ],
            [-1.1500451117396607e-72, -1.0, -2.3891548633682403e-299],
        ),
    });
}

/// Found by the `quadric` target (f32) in a 150 s run (`crash-9c675e95…`, kept as
/// `fuzz/corpus/quadric/regression-normal-underflow`): coefficients near 1.6·10⁻²³ hit at
/// x ≈ −8·10¹⁸, where the gradient's terms cancel to ≈ 3·10⁻²¹, whose squared length underflows
/// in `f32`: `∇Q/|∇Q|` came out as (0, −1.000032, 0). Fixed in `src/shapes/quadric.rs` (and the
/// same pattern in `sphere.rs` and `triangle.rs`): normals go through `shapes::unit_normal`, which
/// pre-scales a vector whose squared length leaves the normal range.
#[test]
fn quadric_normal_with_underflowing_gradient_is_unit() {
    use raycheck::geometry::{Ray, Vec3};
    use raycheck::shapes::{Aabb, Quadric, QuadricMethod};
    let q = Quadric::<f32>::from_parts(
        [
            -1.588_186_7e-23,
            -1.588_186_7e-23,
            -1.588_186_7e-23,
            -0.0,
            -1.588_186_7e-23,
            -1.588_186_7e-23,
            -0.000_254_745_45,
            -2.941_695_4e-21,
            -0.000_127_372_72,
            -1.021_530_5e15,
        ],
        Vec3::new(0.0, 0.0, 0.0),
        Aabb {
            min: Vec3::new(-8.020_01e18, -123.482_35, -123.482_35),
            max: Vec3::new(-8.020_01e18, 0.0, 0.0),
        },
    );
    let ray = Ray::new(
        Vec3::new(-26_491.482, -1.588_186_7e-23, -1.588_196_8e-23),
        Vec3::new(-1.0, 0.0, 0.0),
    );
    let h = q
        .intersect(QuadricMethod::World, &ray, &0.0, &f32::INFINITY)
        .expect("the fuzzer's hit");
    let n = h.n.to_f64();
    let len2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    assert!((len2 - 1.0).abs() < 1e-6, "|n|² = {len2}: {h:?}");
    let raw =
        std::fs::read(repo().join("fuzz/corpus/quadric/regression-normal-underflow")).unwrap();
    check_bytes("quadric", &raw, &scratch());
}

/// Found by the `quadric` target (f32) in a fresh-clone CI run (`crash-57e12367…`, kept as
/// `fuzz/corpus/quadric/regression-discriminant-overflow`): `−5.5·10¹⁸x² + 5.4·10⁻²⁰y² +
/// 1.6·10⁻²³ = 0` and a ray from (0, 1, −0) along (−5.1·10⁹, −62.7, −5.5·10¹⁷). The exact roots
/// are ±1.94·10⁻²⁹, but in f32 `4a` overflows (a ≈ −1.44·10³⁸), so the discriminant and q are
/// +∞ and the roots came out as −∞ and c/q = 0: a hit at the ray's origin, 1.9·10⁻²⁹ from the
/// nearest exact root. Fixed in `Quadric::intersect`: a non-finite q goes to the exact answer.
#[test]
fn quadric_discriminant_overflow_takes_the_exact_root() {
    use raycheck::geometry::{Ray, Vec3};
    use raycheck::shapes::{Aabb, Quadric, QuadricMethod};
    let q = Quadric::<f32>::from_parts(
        [
            -5.534_023e18,
            5.422_163e-20,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            1.588_186_7e-23,
        ],
        Vec3::new(0.0, 0.0, 0.0),
        Aabb {
            min: Vec3::new(-6.600_021e-8, -61.741_177, -26_214.4),
            max: Vec3::new(6.600_021e-8, 61.741_177, 26_214.4),
        },
    );
    let ray = Ray::new(
        Vec3::new(0.0, 1.0, -0.0),
        Vec3::new(-5_105_807_000.0, -62.741_177, -5.512_008e17),
    );
    for m in [QuadricMethod::World, QuadricMethod::Object] {
        let h = q
            .intersect(m, &ray, &f32::NEG_INFINITY, &f32::INFINITY)
            .expect("the exact root is in range and in the box");
        let rel =
            (f64::from(h.t) + 1.938_942_927_663_668_7e-29).abs() / 1.938_942_927_663_668_7e-29;
        assert!(
            rel < 1e-6,
            "{m:?}: t = {} (the exact nearest root is −1.94e-29)",
            h.t
        );
    }
    let raw =
        std::fs::read(repo().join("fuzz/corpus/quadric/regression-discriminant-overflow")).unwrap();
    check_bytes("quadric", &raw, &scratch());
}

/// Found by the `triangle` target (Mp<64>) in a CI run (`crash-c7d01444…`, kept as
/// `fuzz/corpus/triangle/regression-mp-magnitude-overflow`): a ray from `o` ≈ 8·10³⁴ aimed at a
/// vertex ≈ 3.9·10²⁰² with another vertex at 1.4·10²⁷⁷. `v₀ − o` rounds `o` away, so the
/// watertight test sees the ray through the vertex exactly and reports a vertex hit; exactly it
/// misses. The check's claim that the miss had a margin was the bug: its f64 magnitude estimates
/// overflowed (|det| ≈ 10³¹², |a|² ≈ 10⁵⁵⁴), which made the condition estimate 0, and Mp's
/// overflow limit let that through. Fixed in `raycheck::testkit::fuzz::watertight`: a non-finite estimate
/// makes no claim. The library's answer is the algorithm's, rounding included.
#[test]
fn watertight_claim_skips_magnitudes_beyond_f64() {
    use fuzz::watertight_claim;
    use raycheck::geometry::{Ray, Vec3};
    use raycheck::real::{Mp, Real};
    use raycheck::shapes::{Triangle, TriangleMethod};
    let raw = std::fs::read(repo().join("fuzz/corpus/triangle/regression-mp-magnitude-overflow"))
        .unwrap();
    check_bytes("triangle", &raw, &scratch());
    // The same query in Mp<64>, by hand: hit at the vertex in the algorithm, miss exactly.
    let v = |a: [f64; 3]| Vec3::<Mp<64>>::from_f64(a);
    let tri = Triangle::new(
        v([
            3.919_106_648_525_875e202,
            3.919_106_648_525_93e202,
            3.919_106_677_725_55e202,
        ]),
        v([
            1.395_799_261_506_68e-309,
            1.411_178_216_845_310_7e277,
            8.095_910_474_655_488_5e34,
        ]),
        v([
            8.160_814_185_387_174e34,
            1.592_156_862_745_098,
            8.095_910_474_655_488_5e34,
        ]),
    )
    .unwrap();
    let ray = Ray::new(
        v([
            8.095_910_474_655_488_5e34,
            8.095_910_474_655_488_5e34,
            5.385_423_68e-315,
        ]),
        v([
            3.919_106_648_525_875e202,
            3.919_106_648_525_93e202,
            3.919_106_677_725_55e202,
        ]),
    );
    let inf = <Mp<64> as Real>::infinity();
    assert!(tri
        .intersect(TriangleMethod::Watertight, &ray, &-inf.clone(), &inf)
        .is_some());
    assert!(watertight_claim(&tri, &ray, &-inf.clone(), &inf).is_none());
}

/// Found by the `triangle` target (f32) in a CI run (`crash-5a49335d…`, kept as
/// `fuzz/corpus/triangle/regression-t-underflow`): a triangle through z ≈ 0 with one vertex at
/// z = −9·10⁻⁴⁴ (subnormal), a ray from the origin along −z with |d| = 1.8·10¹¹. The exact `t` is
/// ≈ 10⁻⁵⁵, below anything `f32` represents: `T = Σ eᵢ·zᵢ` underflows and the test reports `t = 0`,
/// outside `(0, ∞)` — a miss. The check claimed a hit with a margin; it now makes no claim when the
/// sheared depths or `t` fall below the type's window (`normal_window`).
#[test]
fn watertight_claim_skips_t_below_the_window() {
    let raw = std::fs::read(repo().join("fuzz/corpus/triangle/regression-t-underflow")).unwrap();
    check_bytes("triangle", &raw, &scratch());
}

/// Runs the committed corpus file `fuzz/corpus/<target>/<name>` through its target's checks.
fn corpus_case(target: &str, name: &str) {
    let raw = std::fs::read(repo().join("fuzz/corpus").join(target).join(name)).unwrap();
    check_bytes(target, &raw, &scratch());
}

/// Found by the `sphere` target once it judged against the exact answer (`Mp<64>`, kept as
/// `regression-mp-normal-rounded-to-f64`): a correct algebraic hit whose normal is within
/// `1.4·10⁻¹⁶` of the exact one, compared with the exact normal *rounded to f64* — whose own
/// rounding is `1.1·10⁻¹⁶` per component. The exact normal is now kept in MPFR and the distance
/// taken there.
#[test]
fn exact_normal_is_compared_at_high_precision() {
    corpus_case("sphere", "regression-mp-normal-rounded-to-f64");
}

/// Found by the `plane` target (`Mp<64>`, `regression-mp-subnormal-f64-estimates`): a plane
/// through a point at 5·10⁻³¹⁵ and a ray along 4·10⁻³¹⁷ — exact in `Mp<64>`, but subnormal as
/// the `f64` estimates the bound is evaluated from, which then lost most of their bits and gave
/// a bound of 0.5 ulp for a correct 0.7-ulp answer. Claims now need every magnitude in
/// `est_window` (R's window intersected with f64's) and every divisor of a bound far from f64's
/// underflow.
#[test]
fn exact_plane_bound_skips_subnormal_f64_estimates() {
    corpus_case("plane", "regression-mp-subnormal-f64-estimates");
}

/// The same for the `disc` target (`regression-mp-subnormal-f64-products`): coordinates near
/// 10⁻³⁰⁷, whose products with a 10⁻¹⁰ normal component are subnormal in `f64`.
#[test]
fn exact_disc_bound_skips_subnormal_f64_products() {
    corpus_case("disc", "regression-mp-subnormal-f64-products");
}

/// Found by the `quadric` target (`Mp<64>`, `regression-mp-coefficients-beyond-f64-window`):
/// coefficients from 10⁻³⁸ to 10²⁷⁵ and a ray along 7·10⁻⁴²; the claim of a clear miss was
/// evaluated from `f64` estimates of products far outside `f64`'s comfortable range, and the
/// world formulation hit at `t = 1.5·10¹⁹⁰`. Such magnitudes are now outside `est_window`: no
/// claim. (Not diagnosed further: which of the two, estimate or formulation, was wrong there.)
#[test]
fn exact_quadric_claim_skips_coefficients_beyond_the_f64_window() {
    corpus_case("quadric", "regression-mp-coefficients-beyond-f64-window");
}

/// Found by the `triangle` target's exact edge judgement (`Mp<64>`,
/// `regression-mp-margin-underflows-in-f64`): a sliver triangle (two vertices 2·10⁻³⁰⁷ apart) in
/// the plane x = 0, a ray from x = 3.5·10⁻³¹⁰ through the sliver's vertex. The edge decision is
/// "inside", and `watertight_claim`'s `t` margin `10⁻³·t + 4096·u·Z·(1 + κ)` should have been
/// ≈ 2·10⁻¹⁹ ≫ t (κ = A²/|det| ≈ 10³⁰⁶), but `4096·u·Z` underflowed to 0 in `f64` first, so
/// the margin read 10⁻³·t and claimed a hit that the formulation's conservative `t > δt` test
/// rightly refuses. The magnitudes are now required in `est_window`.
#[test]
fn watertight_margin_underflowing_in_f64_is_no_claim() {
    corpus_case("triangle", "regression-mp-margin-underflows-in-f64");
}

/// Found by the `sphere` target (f32, `regression-f32-root-squared-overflows`): a sphere of
/// radius 4.8·10¹⁸ around the origin's neighbourhood, `|d| = 0.25`: the exact `t ≈ 1.9·10¹⁹` is an
/// `f32`, but the geometric formulation forms `t_hc² = (r² − d²)/|d|² ≈ 3.6·10³⁸`, beyond
/// `f32::MAX`, and misses. A precision limit, not a wrong root: the sphere claim now needs
/// `((L + r)/|d|)²` in range.
#[test]
fn exact_sphere_claim_needs_the_squared_root_in_range() {
    corpus_case("sphere", "regression-f32-root-squared-overflows");
}

/// Found by the `sphere` target (f32, `regression-f32-discriminant-underflows`): a sphere of
/// radius 7·10⁻¹⁵ (the bottom of f32's window) seen along `|d| = 4.5·10⁻⁹`: the algebraic
/// `b² − 4ac ≈ 4·10⁻⁴⁵` is subnormal in f32 and the root 3·10⁵ ulp off. The sphere claim now needs
/// `u·|d|²(L + r)²` far above the smallest normal.
#[test]
fn exact_sphere_claim_needs_the_discriminant_above_underflow() {
    corpus_case("sphere", "regression-f32-discriminant-underflows");
}

/// Found by the `disc` target (`Mp<64>`, `regression-mp-unbounded-point`): a disc of radius
/// 7·10⁻³⁰³ and a ray whose point bound is infinite in z (its f64 products underflow); the inside
/// margin came out as `0·∞ = NaN`, failed both comparisons and fell through to a claimed hit 5
/// units from the centre. An infinite margin is now no claim.
#[test]
fn exact_disc_claim_with_an_unbounded_point_is_no_claim() {
    corpus_case("disc", "regression-mp-unbounded-point");
}

/// Found by the CI fuzz run of the `plane` target (f32, `regression-f32-t-beyond-range`): a plane
/// 2·10¹⁴ away seen along `|d| = 6·10⁻¹⁴`: the exact `t ≈ 7·10⁴⁶` is beyond `f32`'s range (so the
/// formulation's `t` is ∞, a miss), while `t·d`, which the claim bounded, is small. The claim now
/// needs `t` itself in range.
#[test]
fn exact_plane_claim_needs_t_in_range() {
    corpus_case("plane", "regression-f32-t-beyond-range");
}

/// Found after a CI fuzz run of the `plane` target (`Mp<64>`, `regression-mp-normal-below-f64`,
/// rebuilt from the CI log's partial dump): a normal (1, 1.3·10⁻³⁴⁷, 4.3·10⁻³⁴¹), exact in `Mp<64>`,
/// and a ray from y = −1.8·10¹⁴⁹ along (2·10⁻³⁰⁶, 8·10¹²⁴, 9·10¹⁵). The 10⁻³⁴⁷·10¹⁴⁹ term dominates
/// both `n·o` and `n·d`, but the bound's magnitude sums were formed from `f64` estimates in which
/// that normal component is 0: a bound of 1.2·10⁵ (one ulp) for a correct hesse `t` 1.4·10⁵ off.
/// The sums are now exact rationals.
#[test]
fn exact_plane_bound_keeps_terms_below_f64() {
    corpus_case("plane", "regression-mp-normal-below-f64");
}

/// Found by the CI fuzz run of the `quadric` target (`Mp<64>`,
/// `regression-mp-root-under-cancellation`): coefficients up to 10¹⁴⁸ and a root at 1.05·10⁵ whose
/// `−b + √Δ` cancels by some 90 orders of magnitude. `ExactT::to_float` encloses the root at a fixed
/// working precision and returned −1.4·10⁹¹ for it, so a correct `t` looked 10⁻¹² off; the judge
/// now refines the enclosure until it is tight.
#[test]
fn exact_root_is_refined_under_cancellation() {
    corpus_case("quadric", "regression-mp-root-under-cancellation");
}

/// Found by the CI fuzz run of the `triangle` target (f64, `regression-watertight-subnormal-det`),
/// by the old `point-finite` check: a triangle almost in the plane x = 0 (x coordinates of 10⁻³¹²
/// to 10⁻²⁵⁵) and a ray in the plane z = 0. The watertight formulation's sheared `det` is
/// subnormal, `1/det = ∞`, and it reports a hit (t = 2.59, in range) with barycentrics `[∞, NaN,
/// NaN]` and a NaN point, while the exact Möller–Trumbore determinant that
/// `triangle_products_ok` exempts by is not that small. Exempted as a limit of the type (a
/// formulation issue for `src/shapes/triangle.rs`, reported to the lead: rejecting a hit whose
/// `1/det` overflows would be the fix).
#[test]
fn watertight_det_below_reciprocal_range_gives_nan_point() {
    corpus_case("triangle", "regression-watertight-subnormal-det");
}

/// Found by the CI fuzz run of the `quadric` target (f32,
/// `regression-f32-coefficient-underflows`): the point-quadric `x² + y² + z² = 0` and a ray passing
/// 10⁻²³ from it: exactly no real root, but `c = |o|² ≈ 5·10⁻⁴⁶` underflows to 0 in f32, the
/// formulation sees a double root at t = 0 and hits (through its uncertified path). The claim
/// now needs each of the scales of `a`, `b`, `c` far above underflow, not only the
/// discriminant's.
#[test]
fn exact_quadric_claim_needs_each_coefficient_above_underflow() {
    corpus_case("quadric", "regression-f32-coefficient-underflows");
}

/// Found by the CI fuzz run of the `plane` target (f32, `regression-f32-bound-at-overflow`), by the
/// old `p-error-sane` check: a plane through y = −f32::MAX, hit at that point: the a-posteriori
/// bound's interval residual overflows (∞ − ∞) and a component is NaN. The point's magnitudes
/// reach the overflow range (`p_big`), where the bound is now not checked, as `point-finite`
/// already was not.
#[test]
fn plane_bound_at_the_overflow_limit_is_exempt() {
    corpus_case("plane", "regression-f32-bound-at-overflow");
}

/// Found by the CI fuzz run of the `quadric` target (f32, `regression-f32-t-subnormal`): an exact
/// root at t = −6.8·10⁻³⁹, subnormal in f32, which the world formulation reports as 0 (an f32 has
/// no bits left there). Claims now need `|t|` far above R's underflow.
#[test]
fn exact_claim_needs_t_above_underflow() {
    corpus_case("quadric", "regression-f32-t-subnormal");
}

/// Found by the CI fuzz run of the `quadric` target (f32, `regression-f32-product-underflows`):
/// the term `E·oₓ·o_z` with `E = oₓ = 1.6·10⁻²³` and `o_z = 8·10¹⁸`: `E·oₓ` underflows (subnormal
/// in f32), and multiplying by `o_z` turns its error of η into 10⁻²⁶ in `c`, so the root
/// (2·10⁻²¹) is 10³ ulp off — the world formulation's true error, which the bound (relative to
/// the terms' sizes) did not cover. Claims now need every partial product above underflow.
#[test]
fn exact_quadric_claim_needs_products_above_underflow() {
    corpus_case("quadric", "regression-f32-product-underflows");
}

/// Found by the `plane` target (`Mp<64>`, `regression-mp-t-below-f64`): a correct hit at
/// `t = 1.6·10⁻³²⁸`, below `f64`'s range, so the point's bound evaluated in `f64` read 0. Claims
/// now need `t`'s estimate in `f64`'s normal range, and a point bound whose `f64` products
/// underflow is infinite.
#[test]
fn exact_point_bound_skips_t_below_f64() {
    corpus_case("plane", "regression-mp-t-below-f64");
}

/// Found by the `quadric` target (f64, `regression-uncertified-root-clipped`): a root clearly in
/// range whose exact point lies 1.1·10⁻¹³ outside a clip face, with coordinates up to 10¹⁹. The
/// world formulation cannot bracket its roots there and keeps a root whose *error box*
/// (±5·10¹⁰) meets the clip box, as documented (`shapes::quadric`, uncertified path). The claim
/// said "clear miss"; a root in range that the exact answer clips away is now no claim.
#[test]
fn quadric_uncertified_root_outside_the_clip_box_is_no_claim() {
    corpus_case("quadric", "regression-uncertified-root-clipped");
}

/// Found by the pair judgement of the `triangle` target (f64,
/// `regression-f64-products-underflow`): a triangle with coordinates of 10⁻¹²⁵ and below, the ray
/// inside it by its exact edge decision, `t` clear by `watertight_claim`'s margin — but
/// `T = Σ eᵢ·zᵢ ≈ 10⁻³⁷⁵` underflows to 0 in `f64`, so the formulation misses (as does its
/// neighbour). The margin conditions now require `|det|` and `u·|det|·Z` well above the smallest
/// normal.
#[test]
fn watertight_claim_skips_underflowing_products() {
    corpus_case("triangle", "regression-f64-products-underflow");
}

// ---------------------------------------------------------------------------------------------
// The exact judgements catch deliberately broken intersectors
// ---------------------------------------------------------------------------------------------

mod exact_judge {
    use super::fuzz::{
        exact_claim, judge, judge_exact, judge_watertight_edges, judge_watertight_pair, neighbour,
        watertight_claim, watertight_edge_claim, Claim,
    };
    use raycheck::shapes::{
        Aabb, BoxMethod, Disc, DiscMethod, Formulation, Hit, Plane, PlaneMethod, Quadric,
        QuadricMethod, Shape, Sphere, SphereMethod, Triangle, TriangleMethod,
    };
    use raycheck::{Ray, Real, Vec3};

    fn v<R: Real>(x: [f64; 3]) -> Vec3<R> {
        Vec3::<f64>::from_f64(x).cast()
    }

    fn ray<R: Real>(o: [f64; 3], d: [f64; 3]) -> Ray<R> {
        Ray::<f64>::from_f64(o, d).cast()
    }

    /// Runs formulation `f`, requires a claimed hit that the real answer passes, and returns it
    /// (so that each broken variant below is judged where a claim is made).
    fn claimed_hit<R: Real>(shape: &Shape<R>, f: Formulation, r: &Ray<R>) -> Hit<R> {
        let (t_min, t_max) = (R::zero(), R::infinity());
        let claim = exact_claim(shape, f, r, &t_min, &t_max).expect("a claim");
        assert!(matches!(claim, Claim::Hit(_)), "{f}: {claim:?}");
        let h = shape
            .intersect(f, r, &t_min, &t_max)
            .expect("the formulation hits");
        judge_exact(shape, f, r, &t_min, &t_max, Some(&h)).expect("the real answer passes");
        h
    }

    /// Judges `hit` for `f` and returns the error message (panics when it passes).
    fn rejected<R: Real>(
        shape: &Shape<R>,
        f: Formulation,
        r: &Ray<R>,
        hit: Option<&Hit<R>>,
    ) -> String {
        let (t_min, t_max) = (R::zero(), R::infinity());
        let claim = exact_claim(shape, f, r, &t_min, &t_max).expect("a claim");
        judge(&claim, r, hit).expect_err("the broken variant must be rejected")
    }

    /// The hit moved to `t` along the ray (point and all), as a broken intersector reports it.
    fn moved<R: Real>(h: &Hit<R>, r: &Ray<R>, t: R) -> Hit<R> {
        Hit {
            p: r.at(&t),
            t,
            ..h.clone()
        }
    }

    /// A sphere that returns its far root (t = 6 instead of 4), every formulation.
    fn sphere_far_root<R: Real>() {
        let s = Shape::Sphere(Sphere::new(v::<R>([0.0; 3]), R::one()).unwrap());
        let r = ray::<R>([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        for m in [
            SphereMethod::Algebraic,
            SphereMethod::Geometric,
            SphereMethod::Haines,
        ] {
            let f = Formulation::Sphere(m);
            let h = claimed_hit(&s, f, &r);
            let far = moved(&h, &r, R::lit(6.0));
            assert!(rejected(&s, f, &r, Some(&far)).contains("`exact-t`"), "{f}");
            // The right t with the point moved off by 10⁻³, and the normal flipped inwards.
            let mut off = h.clone();
            off.p.x = off.p.x.clone() + R::lit(1e-3);
            assert!(
                rejected(&s, f, &r, Some(&off)).contains("`exact-point`"),
                "{f}"
            );
            let inward = Hit {
                n: -&h.n,
                ..h.clone()
            };
            assert!(
                rejected(&s, f, &r, Some(&inward)).contains("`exact-normal`"),
                "{f}"
            );
            // A sphere that misses where the ray clearly passes through it.
            assert!(
                rejected(&s, f, &r, None).contains("`exact-hit-miss`"),
                "{f}"
            );
        }
    }

    /// A plane whose t is 10 ulp off (both formulations).
    fn plane_t_off_by_10_ulp<R: Real>() {
        let s =
            Shape::Plane(Plane::new(&v::<R>([0.5, 0.0, -0.25]), &v::<R>([0.0, 1.0, 0.0])).unwrap());
        let r = ray::<R>([0.3, 4.0, 0.2], [0.0, -1.0, 0.0]);
        for m in [PlaneMethod::Hesse, PlaneMethod::PointNormal] {
            let f = Formulation::Plane(m);
            let h = claimed_hit(&s, f, &r);
            let off = moved(&h, &r, h.t.step_ulps(10));
            assert!(rejected(&s, f, &r, Some(&off)).contains("`exact-t`"), "{f}");
            let off = moved(&h, &r, h.t.step_ulps(-10));
            assert!(rejected(&s, f, &r, Some(&off)).contains("`exact-t`"), "{f}");
        }
    }

    /// A disc without its rim test: it reports the supporting plane's hit 1.5 radii from the
    /// centre, where the exact answer is a clear miss; and one that misses in its middle.
    fn disc_without_rim<R: Real>() {
        let c = [1.0, 2.0, 3.0];
        let n = [0.0, 0.0, 1.0];
        let s = Shape::Disc(Disc::new(v::<R>(c), &v::<R>(n), R::lit(0.5)).unwrap());
        let wide = Shape::Disc(Disc::new(v::<R>(c), &v::<R>(n), R::lit(2.0)).unwrap());
        let outside = ray::<R>([1.75, 2.0, 5.0], [0.0, 0.0, -1.0]);
        let middle = ray::<R>([1.125, 2.0, 5.0], [0.0, 0.0, -1.0]);
        for m in [DiscMethod::Hesse, DiscMethod::PointNormal] {
            let f = Formulation::Disc(m);
            let (t_min, t_max) = (R::zero(), R::infinity());
            let claim = exact_claim(&s, f, &outside, &t_min, &t_max).expect("a claim");
            assert!(matches!(claim, Claim::Miss), "{f}: {claim:?}");
            let plane_hit = wide
                .intersect(f, &outside, &t_min, &t_max)
                .expect("the wide disc hits");
            assert!(rejected(&s, f, &outside, Some(&plane_hit)).contains("`exact-hit-miss`"));
            claimed_hit(&s, f, &middle);
            assert!(rejected(&s, f, &middle, None).contains("`exact-hit-miss`"));
        }
    }

    /// A box that misses on its −x face, and one that reports the +x face's normal there.
    fn box_missing_a_face<R: Real>() {
        let s = Shape::Box(Aabb::new(v::<R>([-1.0; 3]), v::<R>([1.0; 3])).unwrap());
        let r = ray::<R>([-5.0, 0.2, 0.3], [1.0, 0.0, 0.0]);
        for m in [BoxMethod::Slabs, BoxMethod::RobustSlabs] {
            let f = Formulation::Box(m);
            let h = claimed_hit(&s, f, &r);
            assert!(
                rejected(&s, f, &r, None).contains("`exact-hit-miss`"),
                "{f}"
            );
            let wrong = Hit {
                n: -&h.n,
                ..h.clone()
            };
            assert!(
                rejected(&s, f, &r, Some(&wrong)).contains("`exact-normal`"),
                "{f}"
            );
            // The exit face instead of the entry face.
            let exit = moved(&h, &r, R::lit(6.0));
            assert!(
                rejected(&s, f, &r, Some(&exit)).contains("`exact-t`"),
                "{f}"
            );
        }
    }

    /// A quadric (the unit sphere) that returns its far root, both formulations.
    fn quadric_far_root<R: Real>() {
        let coef = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0].map(R::lit);
        let bounds = Aabb::new(v::<R>([-2.0; 3]), v::<R>([2.0; 3])).unwrap();
        let s = Shape::from(Quadric::new(coef, bounds).unwrap());
        let r = ray::<R>([0.25, 0.0, -5.0], [0.0, 0.0, 1.0]);
        for m in [QuadricMethod::World, QuadricMethod::Object] {
            let f = Formulation::Quadric(m);
            let h = claimed_hit(&s, f, &r);
            let far = moved(&h, &r, h.t.clone() + R::lit(2.0) * R::lit(0.9375f64.sqrt()));
            assert!(rejected(&s, f, &r, Some(&far)).contains("`exact-t`"), "{f}");
            assert!(
                rejected(&s, f, &r, None).contains("`exact-hit-miss`"),
                "{f}"
            );
        }
    }

    /// Near an edge, where [`watertight_claim`]'s barycentric margin makes no claim, the exact
    /// edge functions of the sheared coordinates decide: a variant that hits just outside the
    /// edge (an epsilon test) or misses just inside it is rejected.
    fn watertight_near_edge<R: Real>() {
        let tri = Triangle::new(
            v::<R>([0.0, 0.0, 0.0]),
            v::<R>([1.0, 0.0, 0.0]),
            v::<R>([0.0, 1.0, 0.0]),
        )
        .unwrap();
        let (t_min, t_max) = (R::zero(), R::infinity());
        let eps = 2f64.powi(-20);
        let f = TriangleMethod::Watertight;
        for (y, inside) in [(-eps, false), (eps, true)] {
            let r = ray::<R>([0.5, y, 1.0], [0.0, 0.0, -1.0]);
            assert_eq!(
                watertight_claim(&tri, &r, &t_min, &t_max),
                None,
                "no margin near the edge"
            );
            assert_eq!(
                watertight_edge_claim(&tri, &r, &t_min, &t_max),
                Some(inside)
            );
            let real = tri.intersect(f, &r, &t_min, &t_max).is_some();
            assert_eq!(real, inside);
            judge_watertight_edges(&tri, &r, &t_min, &t_max, real).expect("the real answer passes");
            let err =
                judge_watertight_edges(&tri, &r, &t_min, &t_max, !inside).expect_err("broken");
            assert!(err.contains("`watertight-exact-edges`"), "{err}");
        }
    }

    /// A ray exactly through the edge two triangles share: a variant that misses both (the leak
    /// the watertight test exists to prevent) is rejected; the real formulation hits.
    fn watertight_shared_edge<R: Real>() {
        let a = Triangle::new(
            v::<R>([0.0, 0.0, 0.0]),
            v::<R>([1.0, 0.0, 0.0]),
            v::<R>([0.0, 1.0, 0.0]),
        )
        .unwrap();
        // The neighbour across the hypotenuse (opposite v0).
        let b = neighbour(&a, 0).expect("a neighbour");
        let (t_min, t_max) = (R::zero(), R::infinity());
        let f = TriangleMethod::Watertight;
        // Through the point (0.375, 0.625) of the hypotenuse, obliquely.
        let r = ray::<R>([0.125, 0.375, 2.0], [0.125, 0.125, -1.0]);
        let (ha, hb) = (
            a.intersect(f, &r, &t_min, &t_max).is_some(),
            b.intersect(f, &r, &t_min, &t_max).is_some(),
        );
        assert!(ha || hb);
        judge_watertight_pair(&a, &b, &r, &t_min, &t_max, ha, hb).expect("the real answer passes");
        let err =
            judge_watertight_pair(&a, &b, &r, &t_min, &t_max, false, false).expect_err("leak");
        assert!(err.contains("`watertight-no-leak`"), "{err}");
    }

    // Every full rung of the one precision list, as the fuzz targets run them.
    raycheck::per_precision_tests!(
        sphere_far_root,
        plane_t_off_by_10_ulp,
        disc_without_rim,
        box_missing_a_face,
        quadric_far_root,
        watertight_near_edge,
        watertight_shared_edge,
    );
}

/// Runs one fuzz input through its target's checks, for reproducing an artifact without
/// cargo-fuzz: `RAYCHECK_FUZZ_CASE=triangle:fuzz/artifacts/triangle/crash-… cargo test --release
/// --test fuzz_regressions -- --ignored reproduce_fuzz_case --nocapture`.
#[test]
#[ignore = "reads the input named by RAYCHECK_FUZZ_CASE"]
fn reproduce_fuzz_case() {
    let spec = std::env::var("RAYCHECK_FUZZ_CASE").expect("RAYCHECK_FUZZ_CASE=target:path");
    let (target, path) = spec.split_once(':').expect("target:path");
    let data = std::fs::read(repo().join(path)).expect("read the input");
    check_bytes(target, &data, &scratch());
}

/// The cost of the exact judgement, per target: every input of the grown scratch corpus
/// (`fuzz/target/corpus/<target>`, left by `scripts/fuzz.sh SECONDS`) or, without one, 20000
/// pseudo-random inputs, through the target's checks with and without the judgement
/// (`fuzz::SKIP_EXACT_JUDGEMENT`). The ratio is what `scripts/fuzz.sh` divides the `--ci`
/// execution counts by. Run: `cargo test --release --test fuzz_regressions -- --ignored
/// exact_judgement_cost --nocapture`.
#[test]
#[ignore = "a measurement; prints the cost ratio of the exact judgement per target"]
fn exact_judgement_cost() {
    use std::sync::atomic::Ordering::Relaxed;
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let dir = scratch();
    for target in ["sphere", "plane", "disc", "triangle", "quadric", "box"] {
        let corpus = repo().join("fuzz/target/corpus").join(target);
        let mut inputs: Vec<Vec<u8>> = std::fs::read_dir(&corpus)
            .map(|rd| {
                rd.filter_map(|e| std::fs::read(e.ok()?.path()).ok())
                    .collect()
            })
            .unwrap_or_default();
        let source = if inputs.is_empty() {
            inputs = (0..20000)
                .map(|_| (0..200).map(|_| (next() & 0xff) as u8).collect())
                .collect();
            "random inputs"
        } else {
            "corpus inputs"
        };
        let mut secs = [0.0; 2];
        for (k, skip) in [true, false].into_iter().enumerate() {
            fuzz::SKIP_EXACT_JUDGEMENT.store(skip, Relaxed);
            let t0 = std::time::Instant::now();
            for _ in 0..10 {
                for i in &inputs {
                    check_bytes(target, i, &dir);
                }
            }
            secs[k] = t0.elapsed().as_secs_f64() / 10.0;
        }
        fuzz::SKIP_EXACT_JUDGEMENT.store(false, Relaxed);
        eprintln!(
            "{target}: {} {source}: {:.1} µs per input with the judgement, {:.1} µs without, ratio {:.2}",
            inputs.len(),
            secs[1] / inputs.len() as f64 * 1e6,
            secs[0] / inputs.len() as f64 * 1e6,
            secs[1] / secs[0]
        );
    }
}
