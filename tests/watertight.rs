//! Watertightness: rays that must hit a closed surface do, for the watertight triangle test (Woop,
//! Benthin & Wald 2013) in every precision, `f32` included; the other triangle formulations' leak
//! rates are measured on the same rays and printed (`cargo test --release --test watertight --
//! --nocapture`), and the suite shows them leaking — evidence that it can fail, as Mitsuba 3's
//! `test10_embree_robust_flag` shows Embree's fast mode missing where its robust mode does not.
//!
//! What "must hit" means, exactly:
//! - **closed meshes**: a ray from a point strictly inside a closed, consistently oriented mesh
//!   (as rounded to the precision under test) crosses the surface; "inside" is decided exactly
//!   (`testkit::mesh::inside_exact`: strictly on the inner side of every face plane, so the winding
//!   number is ≥ 1). The rays aim at random directions, *exactly* at vertices, *exactly* at
//!   representable points of shared edges, and at edge points at grazing angles.
//! - **a triangle pair**: a ray through a representable point of the shared edge that crosses from
//!   one side of the pair to the other (both triangles' exact normals on the same side of the
//!   ray direction) meets the closed union of the two triangles; the oracle confirms it. In scope
//!   when both triangles are resolved by the test's rounded projection (`pair_certified`): a lone
//!   pair has no neighbour to catch a ray that rounding moves past an outer edge.
//!
//! **The conservative `t` test.** The watertight formulation follows pbrt-v4 in rejecting a hit
//! whose `t` it cannot prove positive (`t ≤ δt`, the bound of Woop et al.'s error analysis). For a
//! ray that grazes a face it leaves through, `δt` grows like `u/θ` relative to `t` (`θ` the angle
//! between ray and face, `u` the unit roundoff); in `f32` it exceeds `t` at angles up to ~10⁻³ for
//! thin triangles, and a grazed face that won the edge tie would then be rejected although its
//! edge test accepted it: a leak. The library therefore certifies such a hit again in
//! `Real::Wide` (`u` smaller by 2²⁹ from `f32` to `f64`, by 2⁶⁰ from `f64` to `Mp<113>`). The
//! "never leaks" properties cover every ray whose exit faces (the faces through the exact exit
//! point, found by the oracle) have an exact `t` above twice the bound in `R`, or a positive
//! computed `t` and an exact one above twice the *wide* bound — in practice nearly all of them
//! (the `t not certified` column counts the others, and
//! `watertight_f32_hits_a_grazed_edge_through_the_wide_certification` pins the case that leaked
//! before the second certification existed).
//!
//! The rays the properties and tables drop as out of scope (by the library's own `δt` and
//! barycentric bounds) are counted: `WATERTIGHT_MINIMA` sets a minimum in-scope fraction per
//! table column and property, half the measured one.
//!
//! Both are checked for a brute-force loop over the triangles and through the scene
//! (`Scene::closest`, which goes through `accel::Bvh` and its conservative traversal: a leak
//! there that the brute-force loop does not show is a traversal bug).

#[macro_use]
mod support;

use proptest::prelude::*;
use raycheck::geometry::{Ray, Vec3};
use raycheck::mesh::{self, rotate};
use raycheck::oracle::rational::{cross, dot, sub};
use raycheck::oracle::{exact_hit, ExactT, Feature};
use raycheck::probe::experiments::mesh_hit;
use raycheck::real::Real;
use raycheck::scene::{IntersectConfig, Scene};
use raycheck::shapes::{Shape, Triangle, TriangleMethod};
use raycheck::testkit::aims::{inside_ray, random_edge_point, ray_through, Aim};
use raycheck::testkit::mesh::{self as closed, inside_by_construction, inside_exact, ClosedMesh};
use raycheck::testkit::strategies::{self as st, mesh_case, pair_spec, MeshSpec, PairSpec};
use support::{
    assert_scope, markdown, percent, watertight_delta_t, watertight_delta_t_wide, ScopeCount,
    ScopeMin,
};

/// Every triangle formulation, in table order.
const METHODS: [TriangleMethod; 4] = [
    TriangleMethod::PlaneBased,
    TriangleMethod::EdgeBased,
    TriangleMethod::MollerTrumbore,
    TriangleMethod::Watertight,
];

fn method_name(m: TriangleMethod) -> &'static str {
    raycheck::shapes::Formulation::Triangle(m).name()
}

/// Closed meshes of size `10^U(−3, 3)`, translated by up to `10⁸`.
fn meshes() -> impl Strategy<Value = (MeshSpec, Aim, u64)> + Clone {
    mesh_case(-3.0, 3.0, 8.0)
}

/// The sine of the angle between `ray` and the plane of `t`, from exact values.
fn sine_to_plane<R: Real>(t: &Triangle<R>, ray: &Ray<R>) -> f64 {
    let v = t.v.clone().map(|x| x.to_rational().expect("finite vertex"));
    let n = cross(&sub(&v[1], &v[0]), &sub(&v[2], &v[0]));
    let d = ray.d.to_rational().expect("finite direction");
    let nd = dot(&n, &d).to_f64().abs();
    let nn = dot(&n, &n).to_f64().sqrt();
    let dd = dot(&d, &d).to_f64().sqrt();
    nd / (nn * dd)
}

/// True when the conservative `t` test provably accepts `tri` for `ray`: the exact `t` exceeds
/// twice the bound `δt` in `R`, or the `t` computed in `R` is positive (so that a hit it cannot
/// certify goes to the second certification) and the exact `t` exceeds twice the bound in
/// `R::Wide`.
fn t_certified<R: Real>(tri: &Triangle<R>, ray: &Ray<R>, exact_t: &rug::Rational) -> bool {
    let te = exact_t.to_f64();
    match watertight_delta_t(tri, ray) {
        Some((_, dt)) if te > 2.0 * dt.to_f64() => true,
        Some((t, _)) if t > R::zero() => {
            watertight_delta_t_wide(tri, ray).is_some_and(|(_, dtw)| te > 2.0 * dtw.to_f64())
        }
        _ => false,
    }
}

/// True when every face through which `ray` exactly first leaves (several at an edge or a
/// vertex; found by the oracle over all faces) passes the conservative `t` test with a margin
/// ([`t_certified`]): the rays the "never leaks" properties are about.
fn exit_certified<R: Real>(tris: &[Triangle<R>], ray: &Ray<R>) -> bool {
    let hits: Vec<(rug::Rational, &Triangle<R>)> = tris
        .iter()
        .filter_map(|t| {
            let e = exact_hit(&Shape::Triangle(t.clone()), ray, &R::zero(), &R::infinity())?;
            let ExactT::Rational(q) = e.t else {
                unreachable!("triangle t is rational")
            };
            Some((q, t))
        })
        .collect();
    let Some(t_exit) = hits.iter().map(|(q, _)| q).min().cloned() else {
        return false;
    };
    hits.iter()
        .filter(|(q, _)| *q == t_exit)
        .all(|(q, t)| t_certified(t, ray, q))
}

/// Builds the case in `R`: the mesh, its triangles, and the aimed ray. `None` (a rejected case)
/// when a face degenerates in `R` or no exactly aimed inside ray was found.
fn mesh_ray<R: Real>(
    spec: &MeshSpec,
    aim: Aim,
    seed: u64,
) -> Option<(ClosedMesh, Vec<Triangle<R>>, Ray<R>)> {
    let m = spec.build();
    let (tris, _) = m.mesh.nondegenerate_triangles::<R>();
    if tris.len() != m.mesh.triangles.len() {
        return None;
    }
    let verts = m.mesh.vertices_in::<R>();
    let ray = inside_ray(&m, &verts, aim, &mut st::rng(seed))?;
    Some((m, tris, ray))
}

/// The watertight formulation never leaks out of a closed mesh, whatever the aim (brute force
/// over the mesh's triangles).
fn watertight_never_leaks_from_inside_a_closed_mesh<R: Real>() {
    let name = "watertight_never_leaks_from_inside_a_closed_mesh";
    let scope = ScopeTally::default();
    st::check(name, 192, &meshes(), |(spec, aim, seed)| {
        let Some((_, tris, ray)) = mesh_ray::<R>(&spec, aim, seed) else {
            return Err(TestCaseError::reject("no exact inside ray"));
        };
        if !scope.keep(exit_certified(&tris, &ray)) {
            return Err(TestCaseError::reject("exit t not certifiable"));
        }
        prop_assert!(
            mesh_hit(&tris, TriangleMethod::Watertight, &ray),
            "{}: the watertight test leaks: ray {ray:?} from inside misses all {} triangles",
            R::NAME,
            tris.len()
        );
        Ok(())
    });
    let rows = [scope.count("never leaks, brute force", "exit t certified")];
    assert_scope(name, R::NAME, &rows, WATERTIGHT_MINIMA);
}

/// The same through the scene: `Scene::closest` over the mesh finds a hit.
fn watertight_scene_closest_never_leaks<R: Real>() {
    let name = "watertight_scene_closest_never_leaks";
    let scope = ScopeTally::default();
    st::check(name, 96, &meshes(), |(spec, aim, seed)| {
        let Some((m, tris, ray)) = mesh_ray::<R>(&spec, aim, seed) else {
            return Err(TestCaseError::reject("no exact inside ray"));
        };
        if !scope.keep(exit_certified(&tris, &ray)) {
            return Err(TestCaseError::reject("exit t not certifiable"));
        }
        let scene = Scene::<R>::build(&m.scene(), IntersectConfig::default());
        prop_assert_eq!(scene.prims.len(), tris.len());
        let hit = scene.closest(&ray, &R::zero(), &R::infinity(), None);
        prop_assert!(
            hit.is_some(),
            "{}: Scene::closest leaks: ray {ray:?} from inside",
            R::NAME
        );
        Ok(())
    });
    let rows = [scope.count("never leaks, scene", "exit t certified")];
    assert_scope(name, R::NAME, &rows, WATERTIGHT_MINIMA);
}

/// Leak counts per formulation and column: the first `in_scope` columns hold rays in scope of
/// the properties (by aim or direction), the last one the rays whose exit `t` the conservative
/// test cannot certify ([`exit_certified`], [`pair_certified`]).
struct LeakTable {
    in_scope: usize,
    rays: [[u64; 5]; 4],
    leaks: [[u64; 5]; 4],
}

impl LeakTable {
    fn new(in_scope: usize) -> Self {
        LeakTable {
            in_scope,
            rays: [[0; 5]; 4],
            leaks: [[0; 5]; 4],
        }
    }
    fn in_scope_leaks(&self, mi: usize) -> u64 {
        self.leaks[mi][..self.in_scope].iter().sum()
    }
    fn render(&self, title: &str, columns: &[&str]) -> String {
        let mut header = vec!["formulation"];
        header.extend(columns);
        header.push("all in scope");
        let rows: Vec<Vec<String>> = METHODS
            .iter()
            .enumerate()
            .map(|(mi, m)| {
                let mut r = vec![method_name(*m).to_string()];
                for ci in 0..columns.len() {
                    r.push(format!(
                        "{} ({}/{})",
                        percent(self.leaks[mi][ci], self.rays[mi][ci]),
                        self.leaks[mi][ci],
                        self.rays[mi][ci]
                    ));
                }
                let n = self.rays[mi][..self.in_scope].iter().sum();
                r.push(percent(self.in_scope_leaks(mi), n));
                r
            })
            .collect();
        format!("{title}\n{}", markdown(&header, &rows))
    }
}

/// Measures every formulation's leak rate through `Scene::closest` on the cases of the property
/// above, prints the table, and asserts: the watertight formulation leaks nowhere in scope (exit
/// exit `t` certified), and in `f32`, where rounding is coarsest, at least one other formulation
/// leaks somewhere — the suite generates cases that separate the formulations.
fn leak_rates_through_the_scene<R: Real>() {
    let (table, scope, first_leak, done) = leak_table::<R>(st::scaled(600), &exit_certified::<R>);
    let columns = ["random", "vertex", "edge", "grazing", "t not certified"];
    println!(
        "{}",
        table.render(
            &format!(
                "leak rate from inside closed meshes through Scene::closest, {} ({done} rays)",
                R::NAME,
            ),
            &columns
        )
    );
    for (mi, m) in METHODS.iter().enumerate() {
        if let Some(case) = &first_leak[mi] {
            println!(
                "first in-scope {} leak in {}: {case}",
                method_name(*m),
                R::NAME
            );
        }
    }
    assert_eq!(
        table.in_scope_leaks(3),
        0,
        "{}: the watertight formulation leaked: {:?}",
        R::NAME,
        first_leak[3]
    );
    if R::NAME == "f32" {
        let others: u64 = (0..3).map(|mi| table.in_scope_leaks(mi)).sum();
        assert!(
            others > 0,
            "no non-watertight formulation leaked in f32: the cases do not separate the formulations"
        );
    }
    assert_scope("leak rates", R::NAME, &scope, WATERTIGHT_MINIMA);
}

/// A scope filter of the leak table: which rays the "never leaks" assertions cover.
type ExitFilter<'a, R> = &'a dyn Fn(&[Triangle<R>], &Ray<R>) -> bool;

/// The leak table over `n` rays with scope filter `certified` ([`exit_certified`], or a broken
/// variant): the table, the in-scope counts per aim, the first in-scope leak per formulation and
/// the number of rays.
fn leak_table<R: Real>(
    n: u64,
    certified: ExitFilter<'_, R>,
) -> (LeakTable, Vec<ScopeCount>, Vec<Option<String>>, u64) {
    let mut runner = st::runner("leak_rates", 0);
    let strategy = meshes();
    let mut table = LeakTable::new(4);
    let mut first_leak: Vec<Option<String>> = vec![None; 4];
    let mut per_aim = [(0u64, 0u64); 4];
    let mut done = 0;
    while done < n {
        let (spec, aim, seed) = st::draw(&mut runner, &strategy);
        let Some((m, tris, ray)) = mesh_ray::<R>(&spec, aim, seed) else {
            continue;
        };
        done += 1;
        let in_scope = certified(&tris, &ray);
        let ai = Aim::ALL.iter().position(|a| *a == aim).unwrap();
        per_aim[ai].0 += 1;
        per_aim[ai].1 += u64::from(in_scope);
        let ci = if in_scope { ai } else { 4 };
        for (mi, &method) in METHODS.iter().enumerate() {
            let config = IntersectConfig {
                triangle: method,
                ..IntersectConfig::default()
            };
            let scene = Scene::<R>::build(&m.scene(), config);
            table.rays[mi][ci] += 1;
            if scene
                .closest(&ray, &R::zero(), &R::infinity(), None)
                .is_none()
            {
                table.leaks[mi][ci] += 1;
                if in_scope {
                    first_leak[mi].get_or_insert_with(|| format!("{spec:?}, ray {ray:?}"));
                }
            }
        }
    }
    let scope = ["random", "vertex", "edge", "grazing"]
        .iter()
        .zip(per_aim)
        .map(|(c, (total, in_scope))| ScopeCount {
            family: "leak rates".into(),
            column: (*c).into(),
            total,
            in_scope,
        })
        .collect();
    (table, scope, first_leak, done)
}

/// Builds the pair case in `R`: the two triangles, and a ray through a representable point of the
/// shared edge (exactly). `None` when a triangle degenerates or no exact edge point exists.
fn pair_ray<R: Real>(spec: &PairSpec) -> Option<(Triangle<R>, Triangle<R>, Ray<R>)> {
    let [a, b, c, d] = spec.vertices().map(Vec3::<R>::from_f64);
    let ta = Triangle::new(a.clone(), b.clone(), c).ok()?;
    let tb = Triangle::new(b.clone(), a.clone(), d).ok()?;
    let mut r = st::rng(spec.seed);
    let e = random_edge_point(&a, &b, 32, &mut r)?;
    // The direction, in the pair's local frame (edge along x, first apex towards +y): random, or
    // crossing the edge from −y to +y at the grazing angle θ above or below the plane.
    let dir_local = match spec.grazing {
        None => raycheck::testkit::queries::random_unit(&mut r),
        Some(theta) => {
            use rand::Rng;
            let s: f64 = r.random_range(-1.0..1.0);
            let l = (1.0 + s * s).sqrt();
            let up = if r.random_bool(0.5) { 1.0 } else { -1.0 };
            [s / l * theta.cos(), 1.0 / l * theta.cos(), up * theta.sin()]
        }
    };
    let dir = rotate(&spec.rotation, dir_local);
    let dist = spec.scale * 2.0;
    let ef = e.to_f64();
    let o = Vec3::<R>::from_f64(std::array::from_fn(|i| ef[i] - dir[i] * dist));
    let ray = ray_through(&o, &e)?;
    Some((ta, tb, ray))
}

/// True when the ray crosses the pair's surface at the shared edge rather than touching a fold:
/// its direction is on the same (non-zero) side of both triangles' exact normals.
fn crosses<R: Real>(ta: &Triangle<R>, tb: &Triangle<R>, ray: &Ray<R>) -> bool {
    let q = |t: &Triangle<R>| t.v.clone().map(|v| v.to_rational().unwrap());
    let side = |t: &Triangle<R>| {
        let v = q(t);
        let n = cross(&sub(&v[1], &v[0]), &sub(&v[2], &v[0]));
        dot(&n, &ray.d.to_rational().unwrap()).cmp0()
    };
    let (sa, sb) = (side(ta), side(tb));
    sa == sb && sa != std::cmp::Ordering::Equal
}

/// Both triangles of the pair pass the conservative `t` test with a margin (the ray hits both at
/// the shared edge, exactly at `t = 1`), and both are resolved in the test's rounded sheared
/// projection: each barycentric error bound is below half the exact barycentrics of the edge
/// point. (A sliver grazed at ~10⁻⁶ rad far from the origin projects, in `f32`, to a triangle
/// narrower than the rounding of its sheared coordinates: its outer edges then move across the
/// ray, and a lone pair has no neighbour there to catch it. The shared edge itself never cracks —
/// its edge function is exactly antisymmetric — which is what the property tests; a closed mesh
/// covers the outer edges too, and its tests have no such scope.)
fn pair_certified<R: Real>(ta: &Triangle<R>, tb: &Triangle<R>, ray: &Ray<R>) -> bool {
    let one = rug::Rational::from(1);
    let resolved = |t: &Triangle<R>| {
        let Some(b) = t.watertight_bounds(ray) else {
            return false;
        };
        let Some(e) = exact_hit(&Shape::Triangle(t.clone()), ray, &R::zero(), &R::infinity())
        else {
            return false;
        };
        let Some(exact) = e.bary else { return false };
        let smallest = exact
            .iter()
            .filter(|x| x.cmp0() == std::cmp::Ordering::Greater)
            .map(rug::Rational::to_f64)
            .fold(f64::INFINITY, f64::min);
        2.0 * b.bary_error.to_f64() < smallest
    };
    resolved(ta) && resolved(tb) && t_certified(ta, ray, &one) && t_certified(tb, ray, &one)
}

/// A ray through a representable point of the shared edge of two triangles (planar or folded,
/// any scale and place, random or grazing) that crosses the pair is hit by the watertight test on
/// at least one of them. The oracle first confirms the ray passes exactly through the shared edge
/// of both triangles.
fn watertight_pair_has_no_crack<R: Real>() {
    let name = "watertight_pair_has_no_crack";
    let scope = ScopeTally::default();
    st::check(name, 256, &pair_spec(-3.0, 3.0, 8.0), |spec| {
        let Some((ta, tb, ray)) = pair_ray::<R>(&spec) else {
            return Err(TestCaseError::reject("no exact edge ray"));
        };
        if !crosses(&ta, &tb, &ray) {
            return Err(TestCaseError::reject("touches a fold"));
        }
        if !scope.keep(pair_certified(&ta, &tb, &ray)) {
            return Err(TestCaseError::reject("t not certifiable"));
        }
        let (sa, sb) = (Shape::Triangle(ta.clone()), Shape::Triangle(tb.clone()));
        let (ea, eb) = (
            exact_hit(&sa, &ray, &R::zero(), &R::infinity()),
            exact_hit(&sb, &ray, &R::zero(), &R::infinity()),
        );
        // The oracle: the ray meets both triangles exactly on their shared edge.
        prop_assert!(
            matches!(ea.as_ref().map(|h| h.feature), Some(Feature::Edge(_)))
                && matches!(eb.as_ref().map(|h| h.feature), Some(Feature::Edge(_))),
            "oracle: not an edge hit: {ea:?} {eb:?} for ray {ray:?}"
        );
        let hits = mesh_hit(&[ta, tb], TriangleMethod::Watertight, &ray);
        prop_assert!(
            hits,
            "{}: crack between {sa:?} and {sb:?}: ray {ray:?}",
            R::NAME
        );
        Ok(())
    });
    let rows = [scope.count("no crack, pair", "t and projection certified")];
    assert_scope(name, R::NAME, &rows, WATERTIGHT_MINIMA);
}

/// The same pairs, every formulation: crack rates for random and grazing directions (in scope)
/// and for rays whose `t` is not certified on both triangles, printed; watertight asserted zero in
/// scope, and in `f32` at least one other formulation must crack.
fn pair_crack_rates<R: Real>() {
    let (table, scope, first, done) = pair_table::<R>(st::scaled(3000), &pair_certified::<R>);
    println!(
        "{}",
        table.render(
            &format!(
                "crack rate at an exact shared-edge point, {} ({done} rays)",
                R::NAME,
            ),
            &[
                "random direction",
                "grazing",
                "t or projection not certified"
            ]
        )
    );
    for (mi, m) in METHODS.iter().enumerate() {
        if let Some(c) = &first[mi] {
            println!(
                "first in-scope {} crack in {}: {c}",
                method_name(*m),
                R::NAME
            );
        }
    }
    assert_eq!(
        table.in_scope_leaks(3),
        0,
        "{}: watertight cracked: {:?}",
        R::NAME,
        first[3]
    );
    if R::NAME == "f32" {
        assert!(
            (0..3).map(|mi| table.in_scope_leaks(mi)).sum::<u64>() > 0,
            "no formulation cracked at an exact shared-edge point in f32"
        );
    }
    assert_scope("crack rates", R::NAME, &scope, WATERTIGHT_MINIMA);
}

/// A scope filter of the pair table ([`pair_certified`], or a broken variant).
type PairFilter<'a, R> = &'a dyn Fn(&Triangle<R>, &Triangle<R>, &Ray<R>) -> bool;

/// The crack table over `n` crossing rays with scope filter `certified`: the table, the in-scope
/// counts per direction kind, the first in-scope crack per formulation and the number of rays.
fn pair_table<R: Real>(
    n: u64,
    certified: PairFilter<'_, R>,
) -> (LeakTable, Vec<ScopeCount>, Vec<Option<String>>, u64) {
    let mut runner = st::runner("pair_crack_rates", 0);
    let strategy = pair_spec(-3.0, 3.0, 8.0);
    let mut table = LeakTable::new(2);
    let mut first: Vec<Option<String>> = vec![None; 4];
    let mut per_kind = [(0u64, 0u64); 2];
    let mut done = 0;
    while done < n {
        let spec = st::draw(&mut runner, &strategy);
        let Some((ta, tb, ray)) = pair_ray::<R>(&spec) else {
            continue;
        };
        if !crosses(&ta, &tb, &ray) {
            continue;
        }
        done += 1;
        let in_scope = certified(&ta, &tb, &ray);
        let ki = usize::from(spec.grazing.is_some());
        per_kind[ki].0 += 1;
        per_kind[ki].1 += u64::from(in_scope);
        let ci = match (in_scope, spec.grazing.is_some()) {
            (false, _) => 2,
            (true, false) => 0,
            (true, true) => 1,
        };
        let pair = [ta, tb];
        for (mi, &m) in METHODS.iter().enumerate() {
            table.rays[mi][ci] += 1;
            if !mesh_hit(&pair, m, &ray) {
                table.leaks[mi][ci] += 1;
                if in_scope {
                    first[mi].get_or_insert_with(|| format!("{spec:?}, ray {ray:?}"));
                }
            }
        }
    }
    let scope = ["random direction", "grazing"]
        .iter()
        .zip(per_kind)
        .map(|(c, (total, in_scope))| ScopeCount {
            family: "crack rates".into(),
            column: (*c).into(),
            total,
            in_scope,
        })
        .collect();
    (table, scope, first, done)
}

/// The broken variant (issue 11, 3c): scope filters that drop every ray. The leak and crack
/// tables then assert nothing (no ray in scope, so no in-scope leak); the minima report every
/// column. The properties' tallies go through the same check: a tally that kept nothing is
/// reported too.
fn watertight_minima_catch_a_filter_that_drops_everything<R: Real>() {
    let guarded = |family: &str| {
        WATERTIGHT_MINIMA
            .iter()
            .filter(|m| m.0 == family && support::minimum(m, R::NAME) > 0.0)
            .count()
    };
    let drop_exit = |_: &[Triangle<R>], _: &Ray<R>| false;
    let (table, scope, _, _) = leak_table::<R>(st::scaled(24), &drop_exit);
    assert_eq!(table.in_scope_leaks(3), 0);
    let short = support::scope_shortfalls(R::NAME, &scope, WATERTIGHT_MINIMA);
    // Rows of the other families are "missing" here; count this family's shortfalls only.
    let mine = short.iter().filter(|m| m.contains("leak rates /")).count();
    assert_eq!(mine, guarded("leak rates"), "{short:#?}");
    let drop_pair = |_: &Triangle<R>, _: &Triangle<R>, _: &Ray<R>| false;
    let (_, scope, _, _) = pair_table::<R>(st::scaled(24), &drop_pair);
    let short = support::scope_shortfalls(R::NAME, &scope, WATERTIGHT_MINIMA);
    let mine = short.iter().filter(|m| m.contains("crack rates /")).count();
    assert_eq!(mine, guarded("crack rates"), "{short:#?}");
    for (family, column) in [
        ("never leaks, brute force", "exit t certified"),
        ("never leaks, scene", "exit t certified"),
        ("no crack, pair", "t and projection certified"),
    ] {
        let tally = ScopeTally::default();
        for _ in 0..100 {
            tally.keep(false);
        }
        let short =
            support::scope_shortfalls(R::NAME, &[tally.count(family, column)], WATERTIGHT_MINIMA);
        let mine = short.iter().filter(|m| m.contains("in scope")).count();
        assert_eq!(mine, guarded(family), "{short:#?}");
    }
}

/// Counts a property's scope decisions (kept or rejected as out of scope).
#[derive(Default)]
struct ScopeTally {
    seen: std::cell::Cell<u64>,
    kept: std::cell::Cell<u64>,
}

impl ScopeTally {
    /// Records one decision and returns it.
    fn keep(&self, in_scope: bool) -> bool {
        self.seen.set(self.seen.get() + 1);
        self.kept.set(self.kept.get() + u64::from(in_scope));
        in_scope
    }
    /// The tally as a row of an in-scope table.
    fn count(&self, family: &str, column: &str) -> ScopeCount {
        ScopeCount {
            family: family.into(),
            column: column.into(),
            total: self.seen.get(),
            in_scope: self.kept.get(),
        }
    }
}

/// Minimum in-scope fractions of the watertight suites, per precision [f32, f64, mp53, mp256]:
/// half the measured fraction, rounded down to 3 decimals (measured with `cargo test --release
/// --test watertight -- --nocapture`, beside each row). The properties' rows count only the
/// scope decision (rays with an exact inside or edge ray that cross), not generation failures.
const WATERTIGHT_MINIMA: &[ScopeMin] = &[
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("leak rates", "random", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("leak rates", "vertex", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("leak rates", "edge", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("leak rates", "grazing", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 0.999, f64 1.000, mp53 1.000, mp256 1.000
    ("crack rates", "random direction", [0.499, 0.5, 0.5, 0.5]),
    // measured f32 0.744, f64 1.000, mp53 1.000, mp256 1.000
    ("crack rates", "grazing", [0.372, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    (
        "never leaks, brute force",
        "exit t certified",
        [0.5, 0.5, 0.5, 0.5],
    ),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    (
        "never leaks, scene",
        "exit t certified",
        [0.5, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.928, f64 1.000, mp53 1.000, mp256 1.000
    (
        "no crack, pair",
        "t and projection certified",
        [0.463, 0.5, 0.5, 0.5],
    ),
];

/// Quantiles (median, p99, max) of |ULP errors| (sorts `v`).
fn median_p99_max(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let q = |x: f64| v[((v.len() - 1) as f64 * x).round() as usize];
    (q(0.5), q(0.99), q(1.0))
}

/// Whether errors `x` (median, p99, max) are within 2× of `of`'s, each floored at half an ulp
/// (both can be exact): the accuracy check of the next test.
fn within_2x(x: (f64, f64, f64), of: (f64, f64, f64)) -> bool {
    x.0 <= 2.0 * of.0.max(0.5) && x.1 <= 2.0 * of.1.max(0.5) && x.2 <= 2.0 * of.2.max(0.5)
}

/// The largest |ulp error| of the watertight `t` on the hard triangle cases. Why 4: the
/// supporting plane's numerator and denominator each carry one final rounding (relative `u`)
/// plus second-order terms (`u²` times the cancellation, `|vₖ − o|/height` ≤ 10⁴ and
/// `1/cos θ` ≤ 10⁷ here: below `0.2u` in `f32`), the quotient one more, so `t` is within `3u`
/// relative, ≤ 3 ulp; raising `t` to the box's entry moves it at most to the entry's rounded
/// value, itself within `γ(3)` of a distance not above the exact `t`. One ulp of slack for the
/// second-order terms. Measured: 2.33 ulp at most in 20000 queries per case (f32 and f64).
const MAX_PLANE_T_ULPS: f64 = 4.0;

/// Issue 10: the watertight test's `t` on large, grazed and far triangles
/// (`testkit::queries::TriangleCase`) is within 2× of Möller–Trumbore's error — median, p99 and max —
/// against the exact oracle (floored at half an ulp: both can be exact). The watertight
/// *decision* is not involved (the leak and crack suites above cover it); the reported `t` comes
/// from the supporting plane, computed with error-free transformations, and is also held to an
/// absolute bound ([`MAX_PLANE_T_ULPS`]). The check can fail: the sheared `T/det` the test used
/// to report (`watertight_bounds(..).t`, the same decision's distance) is measured too and must
/// fail the 2× check on grazed and far triangles and the absolute bound on all three cases — the
/// regression this guards against.
fn watertight_t_as_accurate_as_moller_trumbore_on_hard_triangles<R: Real>() {
    use raycheck::oracle::ulp_error;
    use raycheck::testkit::queries::{triangle_case_query, TriangleCase};
    let n = st::scaled(400);
    let mut rows = Vec::new();
    for case in TriangleCase::ALL {
        let mut rng = st::rng(0x7A11 ^ case as u64);
        let (mut wt, mut mt, mut sheared) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..n {
            let (shape, ray) = triangle_case_query(case, &mut rng);
            let (shape, ray): (Shape<R>, Ray<R>) = (shape.cast(), ray.cast());
            let Shape::Triangle(tri) = &shape else {
                unreachable!()
            };
            let Some(exact) = exact_hit(&shape, &ray, &R::zero(), &R::infinity()) else {
                continue;
            };
            let hit = |m| tri.intersect(m, &ray, &R::zero(), &R::infinity());
            let (Some(w), Some(m)) = (
                hit(TriangleMethod::Watertight),
                hit(TriangleMethod::MollerTrumbore),
            ) else {
                continue;
            };
            wt.push(ulp_error(&w.t, &exact.t).abs());
            mt.push(ulp_error(&m.t, &exact.t).abs());
            if let Some(b) = tri.watertight_bounds(&ray) {
                sheared.push(ulp_error(&b.t, &exact.t).abs());
            }
        }
        assert!(
            wt.len() as u64 > n / 2,
            "{case:?}: only {} common hits of {n}",
            wt.len()
        );
        let (w, m, s) = (
            median_p99_max(&mut wt),
            median_p99_max(&mut mt),
            median_p99_max(&mut sheared),
        );
        let cell = |x: (f64, f64, f64)| format!("{:.3} / {:.3} / {:.3}", x.0, x.1, x.2);
        rows.push(vec![
            format!("{case:?}"),
            wt.len().to_string(),
            cell(w),
            cell(m),
            format!("{:.3e} / {:.3e} / {:.3e}", s.0, s.1, s.2),
        ]);
        assert!(
            within_2x(w, m),
            "{case:?} in {}: watertight t error (median, p99, max) {w:?} ulp exceeds 2× \
             Möller–Trumbore's {m:?}",
            R::NAME
        );
        assert!(
            w.2 <= MAX_PLANE_T_ULPS,
            "{case:?} in {}: watertight t error {} ulp exceeds {MAX_PLANE_T_ULPS}",
            R::NAME,
            w.2
        );
        // The weak variant is caught: by the 2× check where T/det cancels most (grazed and far
        // floors), by the absolute bound everywhere (T/det beats Möller–Trumbore on tilted large
        // triangles, but by hundreds of ulps, not a few).
        if matches!(case, TriangleCase::Grazed | TriangleCase::Far) {
            assert!(
                !within_2x(s, m),
                "{case:?} in {}: the sheared T/det ({s:?} ulp) should fail the check against {m:?}",
                R::NAME
            );
        }
        assert!(
            s.2 > MAX_PLANE_T_ULPS,
            "{case:?} in {}: the sheared T/det ({s:?} ulp) should fail the absolute bound",
            R::NAME
        );
    }
    println!(
        "t error on hard triangles, {} (|ulp|, median / p99 / max)\n{}",
        R::NAME,
        markdown(
            &[
                "case",
                "hits",
                "watertight",
                "Möller–Trumbore",
                "sheared T/det (old t)"
            ],
            &rows
        )
    );
}

per_precision!(
    watertight_never_leaks_from_inside_a_closed_mesh,
    watertight_scene_closest_never_leaks,
    leak_rates_through_the_scene,
    watertight_pair_has_no_crack,
    pair_crack_rates,
    watertight_minima_catch_a_filter_that_drops_everything,
    watertight_t_as_accurate_as_moller_trumbore_on_hard_triangles,
);

/// Embree's `WatertightTest` set-up (tests/verify.cpp): a sphere of radius 2 tessellated with 50
/// and 200 segments, centred at (148376, 1234, −223423), rays from `centre + U(−1, 1)³` in
/// directions `U(−1, 1)³`, through the scene. Embree fails the test when more than 2·10⁻⁵ of the
/// rays miss (robust mode only). Ours, watertight in `f32`: no miss at all. The origins are
/// inside by construction (at most √3 from the centre; the tessellation's faces are more than
/// 1.97 away and rounding to `f32` moves no vertex by more than 0.014), certified per origin by
/// `inside_by_construction`. (The exact face-plane test does not apply: at this distance the
/// `f32` grid, 1/64, folds the tiny pole triangles of the 200-segment sphere.) Exit angles are
/// large here (the origin is within √3 of the centre of a radius-2 sphere), so the conservative
/// `t` test never comes into play.
#[test]
fn embree_watertight_sphere_f32() {
    let centre = [148_376.0, 1234.0, -223_423.0];
    let mut report = String::new();
    for (segments, rays) in [(50u32, st::scaled(4000)), (200, st::scaled(400))] {
        let m = closed::uv_sphere(segments, 2.0, 0.0, &mut st::rng(0)).transformed(
            &mesh::IDENTITY,
            1.0,
            centre,
        );
        let mut r = st::rng(u64::from(segments));
        let ray_list: Vec<Ray<f32>> = (0..rays)
            .map(|_| {
                use rand::Rng;
                let mut u3 = || -> [f64; 3] { std::array::from_fn(|_| r.random_range(-1.0..1.0)) };
                let off = u3();
                let o = Vec3::<f32>::from_f64(std::array::from_fn(|i| centre[i] + off[i]));
                assert!(
                    inside_by_construction(&m, &o),
                    "origin {o:?} not certified inside"
                );
                Ray::new(o, Vec3::from_f64(u3()))
            })
            .collect();
        let mut rows = Vec::new();
        for m_ in METHODS {
            let config = IntersectConfig {
                triangle: m_,
                ..IntersectConfig::default()
            };
            let scene = Scene::<f32>::build(&m.scene(), config);
            let misses = ray_list
                .iter()
                .filter(|ray| scene.closest(ray, &0.0, &f32::INFINITY, None).is_none())
                .count() as u64;
            rows.push(vec![
                method_name(m_).to_string(),
                format!("{misses}/{rays}"),
                percent(misses, rays),
                if (misses as f64) / (rays as f64) > 2e-5 {
                    "fails".into()
                } else {
                    "passes".into()
                },
            ]);
            if m_ == TriangleMethod::Watertight {
                assert_eq!(
                    misses, 0,
                    "watertight f32 missed {misses} of {rays} rays ({segments} segments)"
                );
            }
        }
        report += &format!(
            "Embree WatertightTest, sphere r=2 at {centre:?}, {segments} segments ({} triangles), f32\n{}",
            m.mesh.triangles.len(),
            markdown(&["formulation", "misses", "rate", "Embree's 2e-5 criterion"], &rows)
        );
    }
    println!("{report}");
}

/// The meshes the generators make are closed and outward-oriented (every face normal points away
/// from the centre for the convex kinds), so "inside" means what the tests assume.
#[test]
fn generated_meshes_are_closed_and_outward() {
    let mut runner = st::runner("generated_meshes_are_closed_and_outward", 0);
    let strategy = st::mesh_spec(0.0, 0.1, 0.0);
    for _ in 0..200 {
        let spec = st::draw(&mut runner, &strategy);
        let m = spec.build();
        assert!(m.mesh.is_closed(), "not closed: {spec:?}");
        let verts = m.mesh.vertices_in::<f64>();
        assert!(
            inside_exact(&verts, &m.mesh.triangles, &Vec3::from_f64(m.center)),
            "centre not inside: {spec:?}"
        );
    }
}

/// Regression (found by `watertight_pair_has_no_crack`, minimal input from its shrinking): a ray
/// through the shared edge of a folded pair, grazing the first triangle at 2.9·10⁻⁷ rad and
/// crossing the second at a large angle. In `f32` the shared edge's function rounds so that the
/// *first* triangle wins the edge tie, and its conservative `t` bound in `f32` (δt ≈ 3·10³
/// against `t ≈ 1.1`) cannot certify it; the second triangle loses the tie (edge function
/// `+5.8·10⁻¹¹`, exact value 0). Before the second certification in `Real::Wide` existed,
/// neither reported a hit and the ray leaked; now the grazed triangle's `t` is certified in `f64`.
#[test]
fn watertight_f32_hits_a_grazed_edge_through_the_wide_certification() {
    fn case<R: Real>() -> (Triangle<R>, Triangle<R>, Ray<R>) {
        let v = |a: [f32; 3]| Vec3::<R>::from_f64(a.map(f64::from));
        let ta = Triangle::new(
            v([1.209_978_8, 0.0, 0.486_705_24]),
            v([1.193_414_2, 0.047_846_075, 0.506_485_94]),
            v([1.283_757_7, -0.018_560_085, 0.518_745]),
        )
        .unwrap();
        let tb = Triangle::new(
            v([1.193_414_2, 0.047_846_075, 0.506_485_94]),
            v([1.209_978_8, 0.0, 0.486_705_24]),
            v([1.214_981_4, 0.009_650_933, 0.467_550_58]),
        )
        .unwrap();
        let ray = Ray::new(
            v([1.130_473_7, -0.020_231_83, 0.427_333_1]),
            v([0.071_222_78, 0.044_154_868, 0.069_262_505]),
        );
        (ta, tb, ray)
    }
    fn check<R: Real>() {
        let (ta, tb, ray) = case::<R>();
        // The oracle: the ray passes exactly through the shared edge of both, crossing the pair.
        for t in [&ta, &tb] {
            let e = exact_hit(
                &Shape::Triangle(t.clone()),
                &ray,
                &R::zero(),
                &R::infinity(),
            )
            .unwrap();
            assert!(matches!(e.feature, Feature::Edge(_)), "{e:?}");
            assert_eq!(e.t, ExactT::Rational(1.into()));
        }
        assert!(crosses(&ta, &tb, &ray));
        assert!(sine_to_plane(&ta, &ray) < 1e-6);
        let one = rug::Rational::from(1);
        assert!(
            t_certified(&ta, &ray, &one) && t_certified(&tb, &ray, &one),
            "{}",
            R::NAME
        );
        assert!(
            mesh_hit(&[ta, tb], TriangleMethod::Watertight, &ray),
            "{}",
            R::NAME
        );
    }
    // In f32 the first certification fails on the grazed triangle: the case exercises the second.
    let (ta, _, ray) = case::<f32>();
    let (t, dt) = watertight_delta_t(&ta, &ray).unwrap();
    assert!(
        t <= dt,
        "f32 certifies t = {t:e} > δt = {dt:e} by itself now"
    );
    let (tw, dtw) = watertight_delta_t_wide(&ta, &ray).unwrap();
    assert!(
        tw > dtw * 2.0,
        "f64 no longer certifies t = {tw:e}, δt = {dtw:e}"
    );
    // Mp<24> takes the same path to Mp<53> and gets the same t, bit for bit (and Mp<53> that of
    // f64, through Mp<113>); every precision hits.
    fn t_of<R: Real>() -> f64 {
        let (ta, _, ray) = case::<R>();
        ta.intersect(TriangleMethod::Watertight, &ray, &R::zero(), &R::infinity())
            .expect("the grazed triangle is hit")
            .t
            .to_f64()
    }
    assert_eq!(
        t_of::<f32>().to_bits(),
        t_of::<raycheck::real::Mp<24>>().to_bits()
    );
    assert_eq!(
        t_of::<f64>().to_bits(),
        t_of::<raycheck::real::Mp<53>>().to_bits()
    );
    check::<f32>();
    check::<raycheck::real::Mp<24>>();
    check::<f64>();
    check::<raycheck::real::Mp<53>>();
    check::<raycheck::real::Mp<256>>();
}
