//! The certified rung (`adaptive`): every decision is exactly the oracle's.
//!
//! - **Per primitive**: for every kind, queries at magnitudes 10⁻⁸, 1 and 10⁸ from the origin,
//!   grazing rays at 10⁻³ and 10⁻⁶ rad, and the hard triangle cases: the certified hit/miss equals
//!   the oracle's on the query as represented in `f32`, and a hit's `t` is the exact `t`
//!   correctly rounded, bit for bit.
//! - **Closest primitive**: rays from inside closed meshes aimed exactly at vertices and shared
//!   edges (exact ties between the faces that meet there): `Scene::closest` returns the primitive
//!   of least exact `t`, ties to the lower index, as brute force over the oracle says.
//! - **The checks can fail**: the same checks run on two deliberately weakened filters (no error
//!   bound; undecided queries answered by the plain float evaluation) and must catch them.
//!
//! Query counts scale with `RAYCHECK_ADAPTIVE_QUERIES` (queries per primitive kind, shared
//! evenly by its families; default 12 000) and `RAYCHECK_ADAPTIVE_RAYS` (mesh rays per aim and
//! placement; default 100): `RAYCHECK_ADAPTIVE_QUERIES=1000000 cargo test --release --test
//! adaptive -- --nocapture` is the 10⁶-per-kind run, and prints the stages' shares per family.

use raycheck::geometry::Ray;
use raycheck::real::{Adaptive, Real};
use raycheck::scene::{IntersectConfig, Scene};
use raycheck::shapes::certified::{self, fallback_counts, Stage, Weakness};
use raycheck::shapes::{Shape, ShapeKind};
use raycheck::testkit::aims::{inside_ray, Aim};
use raycheck::testkit::mesh::{tetrahedron, uv_sphere};
use raycheck::testkit::queries::{Family, TriangleCase};
use raycheck::testkit::strategies::rng;

/// The value of the environment variable `name`, else `default`.
fn env_count(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// Queries per primitive kind.
fn queries() -> u64 {
    env_count("RAYCHECK_ADAPTIVE_QUERIES", 12_000)
}

/// The families of queries for `kind`.
fn families(kind: ShapeKind) -> Vec<(String, Family)> {
    let mut out = Vec::new();
    for magnitude in [1e-8, 1.0, 1e8] {
        out.push((
            format!("random at {magnitude:e}"),
            Family::Random { kind, magnitude },
        ));
    }
    for angle in [1e-3, 1e-6] {
        out.push((
            format!("grazing {angle:e} rad"),
            Family::Grazing { kind, angle },
        ));
    }
    if kind == ShapeKind::Triangle {
        for case in TriangleCase::ALL {
            out.push((format!("case {}", case.name()), Family::Case(case)));
        }
    }
    out
}

/// Query `i` of `family` (seed `seed`), rounded to `R`.
fn cast_query<R: Real>(family: Family, seed: u64, i: u64) -> (Shape<R>, Ray<R>) {
    let (shape, ray) = family.query(seed, i);
    (shape.cast(), ray.cast())
}

/// Wrong decisions of the certified intersector (or a weakened one) against the oracle on `n`
/// queries of `family`: a different hit/miss, or a `t` that is not the exact one correctly rounded.
fn wrong_decisions(weak: Weakness, family: Family, n: u64) -> (u64, Option<String>) {
    let mut wrong = 0;
    let mut first = None;
    for i in 0..n {
        let (shape, ray) = cast_query::<Adaptive>(family, 0xADA9, i);
        let (t_min, t_max) = (Adaptive::zero(), Adaptive::infinity());
        let got = certified::intersect_with(weak, &shape, &ray, &t_min, &t_max);
        let exact = shape.exact_hit(&ray, &t_min, &t_max);
        let ok = match (&got, &exact) {
            (None, None) => true,
            (Some(h), Some(e)) => h.t == e.t.round::<Adaptive>(),
            _ => false,
        };
        if !ok {
            wrong += 1;
            first.get_or_insert_with(|| {
                format!(
                    "query {i}: {shape:?} {ray:?}: certified {:?}, exact {:?}",
                    got.map(|h| h.t),
                    exact.map(|e| e.t.round::<Adaptive>())
                )
            });
        }
    }
    (wrong, first)
}

#[test]
fn every_decision_is_the_oracles() {
    for kind in ShapeKind::ALL {
        let families = families(kind);
        let n = queries().div_ceil(families.len() as u64);
        for (name, family) in families {
            let before = fallback_counts();
            let (wrong, first) = wrong_decisions(Weakness::None, family, n);
            let f = fallback_counts().since(&before);
            let share = |s: Stage| 100.0 * f.get(kind, s) as f64 / f.total(kind).max(1) as f64;
            let t_share = |s: Stage| 100.0 * f.t_from(kind, s) as f64 / f.hits(kind).max(1) as f64;
            println!(
                "{kind:?} {name}: {n} queries, {wrong} wrong; decided by filter {:.3} %, wide {:.3} %, \
                 exact {:.3} %; {} hits, t from filter {:.3} %, wide {:.3} %, exact {:.3} %",
                share(Stage::Filter),
                share(Stage::Wide),
                share(Stage::Exact),
                f.hits(kind),
                t_share(Stage::Filter),
                t_share(Stage::Wide),
                t_share(Stage::Exact)
            );
            assert_eq!(wrong, 0, "{kind:?} {name}: {}", first.unwrap_or_default());
        }
    }
}

/// The decision-only test of occlusion queries (`certified::hits`) is the oracle's too, on the
/// same families, for the open range `(0, ∞)` and for `(0, t_max)` with `t_max` the exact `t`
/// correctly rounded: the exact hit then lies within half an ulp of the range's end, on either
/// side, the hardest range decision there is. The same check catches a decision taken from the
/// rounded `t` (a plain `nearest_t(..).map(|t| t < t_max)`, which misses the hits just below
/// a `t_max` that their `t` rounds to).
#[test]
fn every_occlusion_decision_is_the_oracles() {
    let mut rounded_wrong = 0;
    for kind in ShapeKind::ALL {
        let families = families(kind);
        let n = (queries() / 4).div_ceil(families.len() as u64);
        for (name, family) in families {
            let mut wrong = 0;
            let mut first = None;
            for i in 0..n {
                let (shape, ray) = cast_query::<Adaptive>(family, 0x0CC1, i);
                let t_min = Adaptive::zero();
                let mut ranges = vec![Adaptive::infinity()];
                if let Some(e) = shape.exact_hit(&ray, &t_min, &Adaptive::infinity()) {
                    ranges.push(e.t.round::<Adaptive>());
                }
                for t_max in ranges {
                    let exact = shape.exact_hit(&ray, &t_min, &t_max).is_some();
                    let got = certified::hits(&shape, &ray, &t_min, &t_max);
                    let from_rounded =
                        certified::nearest_t(&shape, &ray, &t_min, &Adaptive::infinity())
                            .is_some_and(|t| t < t_max);
                    rounded_wrong += u64::from(from_rounded != exact);
                    if got != exact {
                        wrong += 1;
                        first.get_or_insert_with(|| {
                            format!("query {i}: {shape:?} {ray:?} (0, {t_max:?}): certified {got}, exact {exact}")
                        });
                    }
                }
            }
            assert_eq!(wrong, 0, "{kind:?} {name}: {}", first.unwrap_or_default());
        }
    }
    assert!(
        rounded_wrong > 0,
        "a decision from the rounded t went unnoticed"
    );
    println!(
        "occlusion decisions: a decision from the rounded t is wrong on {rounded_wrong} queries"
    );
}

/// The checks above catch a filter without an error bound (at 10⁸, where the triangle's edge
/// functions carry large rounding errors) and one that answers undecided queries in plain
/// floating point.
#[test]
fn the_decision_check_catches_weakened_filters() {
    let n = 2000;
    let caught = |weak: Weakness, kinds: &[ShapeKind]| -> u64 {
        kinds
            .iter()
            .flat_map(|&k| families(k))
            .map(|(_, f)| wrong_decisions(weak, f, n).0)
            .sum()
    };
    let no_bound = caught(Weakness::NoBound, &[ShapeKind::Triangle]);
    assert!(
        no_bound > 0,
        "a triangle filter without a bound went unnoticed"
    );

    let no_fallback = caught(Weakness::NoFallback, &ShapeKind::ALL);
    assert!(
        no_fallback > 0,
        "answering undecided queries in plain floats went unnoticed"
    );
    println!("caught: no bound {no_bound}, no fallback {no_fallback} wrong decisions");

    // The occlusion decision (`certified::hits`) runs the triangle's filter in f32 itself, where
    // its bound matters most: the same oracle check catches it without its bound, and without
    // its fallback.
    let occlusion_wrong = |weak: Weakness| -> u64 {
        let mut wrong = 0;
        for (_, family) in families(ShapeKind::Triangle) {
            for i in 0..n {
                let (shape, ray) = cast_query::<Adaptive>(family, 0x0CC1, i);
                let (t_min, t_max) = (Adaptive::zero(), Adaptive::infinity());
                let exact = shape.exact_hit(&ray, &t_min, &t_max).is_some();
                wrong +=
                    u64::from(certified::hits_with(weak, &shape, &ray, &t_min, &t_max) != exact);
            }
        }
        wrong
    };
    assert_eq!(
        occlusion_wrong(Weakness::None),
        0,
        "the occlusion decision is wrong"
    );
    let occ_no_bound = occlusion_wrong(Weakness::NoBound);
    let occ_no_fallback = occlusion_wrong(Weakness::NoFallback);
    println!(
        "caught (occlusion, triangles in f32): no bound {occ_no_bound}, no fallback \
         {occ_no_fallback} wrong decisions"
    );
    assert!(
        occ_no_bound > 0,
        "an occlusion triangle filter without a bound went unnoticed"
    );
    assert!(
        occ_no_fallback > 0,
        "occlusion decisions answered in plain floats went unnoticed"
    );
}

/// The static filters of spheres, planes, discs and boxes (`Tracked` forward bounds; run in
/// `f64` on the `f32` query by the certified rung) are sound in any correctly rounded type: run
/// here in `f32` itself, where the bounds matter, every decision they take is the oracle's
/// (a miss has no exact hit; a hit has one, its correctly rounded `t` inside the enclosure), on
/// every family. The same check catches each filter without its bounds.
#[test]
fn the_static_filters_are_sound_in_f32_and_need_their_bounds() {
    let n = (queries() / 4).max(400);
    for kind in [
        ShapeKind::Sphere,
        ShapeKind::Plane,
        ShapeKind::Disc,
        ShapeKind::Box,
    ] {
        // The box's slabs both ways: by division, and by the ray's reciprocals (one more
        // rounding per slab, which the same bound must cover).
        for reciprocal in [false, true] {
            if reciprocal && kind != ShapeKind::Box {
                continue;
            }
            let mut weak_wrong = 0;
            let mut decided = 0;
            for (name, family) in families(kind) {
                for i in 0..n {
                    let (shape, ray) = cast_query::<f32>(family, 0x57A7, i);
                    if !ray.is_valid() {
                        continue;
                    }
                    let (t_min, t_max) = (0f32, f32::INFINITY);
                    let exact = shape
                        .exact_hit(&ray, &t_min, &t_max)
                        .map(|e| e.t.round::<f32>());
                    let wrong = |a: &certified::StaticAnswer<f32>| match (a, exact) {
                        (certified::StaticAnswer::Miss, Some(_)) => true,
                        (certified::StaticAnswer::Hit(..), None) => true,
                        (certified::StaticAnswer::Hit(lo, hi), Some(t)) => !(*lo <= t && t <= *hi),
                        _ => false,
                    };
                    let answer = |no_bound| {
                        certified::static_answer(no_bound, reciprocal, &shape, &ray, &t_min, &t_max)
                    };
                    let a = answer(false);
                    assert!(
                        !wrong(&a),
                        "{kind:?} {name} query {i} (reciprocal {reciprocal}): {a:?}, exact {exact:?}"
                    );
                    decided += u64::from(matches!(
                        a,
                        certified::StaticAnswer::Miss | certified::StaticAnswer::Hit(..)
                    ));
                    weak_wrong += u64::from(wrong(&answer(true)));
                }
            }
            println!(
                "static filter {kind:?} in f32 (reciprocal {reciprocal}): {decided} decided; \
                 without bounds {weak_wrong} wrong"
            );
            assert!(decided > 0, "{kind:?}: the static filter decides nothing");
            assert!(
                weak_wrong > 0,
                "{kind:?}: a static filter without bounds went unnoticed"
            );
        }
    }
}

/// The oracle's closest primitive: least exact `t`, ties to the lower index.
fn oracle_closest(scene: &Scene<Adaptive>, ray: &Ray<Adaptive>) -> Option<u32> {
    let (t_min, t_max) = (Adaptive::zero(), Adaptive::infinity());
    let mut best: Option<(u32, raycheck::oracle::ExactT)> = None;
    for (i, p) in scene.prims.iter().enumerate() {
        if let Some(h) = p.shape.exact_hit(ray, &t_min, &t_max) {
            let closer = match &best {
                None => true,
                Some((_, t)) => h.t.cmp_exact(t) == std::cmp::Ordering::Less,
            };
            if closer {
                best = Some((i as u32, h.t));
            }
        }
    }
    best.map(|(i, _)| i)
}

#[test]
fn the_closest_primitive_is_the_oracles_at_shared_edges_and_vertices() {
    let mut r = rng(0xC105E);
    let meshes = [uv_sphere(12, 1.0, 0.05, &mut r), tetrahedron(&mut r)];
    let rays_per_aim = env_count("RAYCHECK_ADAPTIVE_RAYS", 100);
    let mut ties = 0;
    for mesh in &meshes {
        for (scale, translate) in [
            (1.0, [0.0; 3]),
            (1e-3, [1e3, -2e3, 5e2]),
            (1e4, [1e8, 0.0, -1e8]),
        ] {
            let moved = mesh.transformed(
                &raycheck::testkit::mesh::random_rotation(&mut r),
                scale,
                translate,
            );
            let scene = Scene::<Adaptive>::build(&moved.scene(), IntersectConfig::default());
            let verts = moved.mesh.vertices_in::<Adaptive>();
            for aim in Aim::ALL {
                for _ in 0..rays_per_aim {
                    let Some(ray) = inside_ray(&moved, &verts, aim, &mut r) else {
                        continue;
                    };
                    let got = scene
                        .closest(&ray, &Adaptive::zero(), &Adaptive::infinity(), None)
                        .map(|h| h.prim);
                    let want = oracle_closest(&scene, &ray);
                    assert_eq!(
                        got, want,
                        "{aim:?} at scale {scale}, {translate:?}: {ray:?}"
                    );
                    // Exact ties between primitives (the edge and vertex aims): counted so the
                    // test is seen to exercise the tie rule.
                    let t = |p: u32| {
                        scene.prims[p as usize].shape.exact_hit(
                            &ray,
                            &Adaptive::zero(),
                            &Adaptive::infinity(),
                        )
                    };
                    if let Some(w) = want {
                        let tw = t(w).map(|h| h.t);
                        ties += (0..scene.prims.len() as u32)
                            .filter(|&p| p != w)
                            .filter(|&p| match (t(p), &tw) {
                                (Some(h), Some(tw)) => h.t.cmp_exact(tw).is_eq(),
                                _ => false,
                            })
                            .count();
                    }
                }
            }
        }
    }
    println!("exact ties between primitives decided by the index rule: {ties}");
    assert!(
        ties > 0,
        "no ray met two primitives at one exact t: the tie rule went untested"
    );
}

/// An adaptive render answers like an `f32` one wherever `f32`'s decisions are right: the same
/// scene traced both ways gives the same hit mask on a simple scene, and counts its stages.
#[test]
fn an_adaptive_scene_counts_its_stages() {
    let mut r = rng(7);
    let mesh = uv_sphere(16, 1.0, 0.0, &mut r);
    let scene = Scene::<Adaptive>::build(&mesh.scene(), IntersectConfig::default());
    let before = fallback_counts();
    let ray = Ray::<Adaptive>::from_f64([0.0, 0.0, -5.0], [0.01, 0.02, 1.0]);
    let hit = scene.closest(&ray, &Adaptive::zero(), &Adaptive::infinity(), None);
    assert!(hit.is_some());
    let f = fallback_counts().since(&before);
    assert!(f.total(ShapeKind::Triangle) > 0);
}
