//! The BVH against brute force: closest-hit and any-hit over random primitive sets, the
//! conservativeness of the traversal on closed meshes (rays aimed exactly at shared vertices and
//! edges, at unit scale and at 1e5, oblique and axis-aligned), a deliberately non-conservative box
//! test that must be caught losing hits, and degenerate inputs. Each generic test runs in `f32`,
//! `f64` and `Mp<53>`.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use raycheck::accel::{
    sphere_bounds, triangle_bounds, BoxTest, BuildOptions, Bvh, TraversalCounters, MAX_DEPTH,
};
use raycheck::mesh::IndexedMesh;
use raycheck::shapes::{Aabb, Hit, Sphere, SphereMethod, Triangle, TriangleMethod};
use raycheck::testkit::queries::{random_in_ball, random_unit};
use raycheck::{Ray, Real, Vec3};

/// One `#[test]` per generic function and precision: the `full` rungs of raycheck's one list
/// (`f32`, `f64`, `Mp<53>`, `Mp<256>`).
macro_rules! per_precision {
    ($($t:tt)*) => {
        raycheck::per_precision_tests!($($t)*);
    };
}

per_precision!(
    closest_and_any_hit_match_brute_force,
    mesh_vertex_and_edge_rays_are_never_culled,
    plane_t_before_the_box_is_caught_being_culled,
    tightened_boxes_are_caught_losing_hits,
    flat_boxes_axis_aligned_triangles,
    identical_boxes,
    ties_go_to_the_lower_index,
    single_primitive,
    empty_bvh_never_calls_the_test,
    invalid_queries_miss,
    depth_is_bounded_on_pathological_input,
);

// ---------------------------------------------------------------------------------------------
// Support

/// Work is scaled down for MPFR (each operation allocates).
fn budget<R: Real>(n: usize) -> usize {
    if R::NAME.starts_with("mp") {
        n.div_ceil(6)
    } else {
        n
    }
}

fn rng(seed: u64) -> SmallRng {
    SmallRng::seed_from_u64(seed)
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// A primitive of a test scene.
#[derive(Clone, Debug)]
enum Prim<R: Real> {
    Tri(Triangle<R>),
    Ball(Sphere<R>),
}

impl<R: Real> Prim<R> {
    fn bounds(&self) -> Aabb<R> {
        match self {
            Prim::Tri(t) => triangle_bounds(t),
            Prim::Ball(s) => sphere_bounds(s),
        }
    }

    /// The production intersectors: watertight triangles, Haines spheres.
    fn hit(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        match self {
            Prim::Tri(t) => t.intersect(TriangleMethod::Watertight, ray, t_min, t_max),
            Prim::Ball(s) => s.intersect(SphereMethod::Haines, ray, t_min, t_max),
        }
    }
}

fn bounds_of<R: Real>(prims: &[Prim<R>]) -> Vec<Aabb<R>> {
    prims.iter().map(Prim::bounds).collect()
}

fn build<R: Real>(prims: &[Prim<R>], leaf: usize) -> Bvh<R> {
    let bounds = bounds_of(prims);
    let bvh = Bvh::build(
        &bounds,
        &BuildOptions {
            max_leaf_size: leaf,
            ..BuildOptions::default()
        },
    );
    bvh.validate(&bounds).expect("BVH invariants");
    bvh
}

/// Brute force: every primitive tested alone over `(t_min, t_max)`; the least `t` and every
/// primitive that reports exactly it.
fn brute_closest<R: Real>(
    prims: &[Prim<R>],
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<(R, Vec<u32>)> {
    let ts: Vec<(u32, R)> = prims
        .iter()
        .enumerate()
        .filter_map(|(i, p)| p.hit(ray, t_min, t_max).map(|h| (i as u32, h.t)))
        .collect();
    let best = ts
        .iter()
        .map(|(_, t)| t.clone())
        .reduce(|a, b| if b < a { b } else { a })?;
    let who = ts
        .into_iter()
        .filter(|(_, t)| *t == best)
        .map(|(i, _)| i)
        .collect();
    Some((best, who))
}

/// The BVH's closest hit with a test that ignores `t_cur` (always tests over `(t_min, t_max)`;
/// the BVH's guard discards the farther ones): the answer is then the least `t` over the tested
/// primitives, independent of the order, so it equals brute force exactly iff no box culled an
/// argmin.
fn bvh_closest_order_free<R: Real>(
    bvh: &Bvh<R>,
    prims: &[Prim<R>],
    boxes: BoxTest,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<(u32, R)> {
    let mut c = TraversalCounters::default();
    bvh.closest_hit_with(boxes, &mut c, ray, t_min, t_max, |p, _t_cur| {
        prims[p as usize]
            .hit(ray, t_min, t_max)
            .map(|h| (h.t.clone(), h.t))
    })
}

/// The BVH's closest hit as a renderer calls it: the test clips to the current closest `t`.
fn bvh_closest<R: Real>(
    bvh: &Bvh<R>,
    prims: &[Prim<R>],
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<(u32, Hit<R>)> {
    let mut last = t_max.clone();
    bvh.closest_hit(ray, t_min, t_max, |p, t_cur| {
        // The interval only ever shrinks, up to the one value above its end that a primitive of
        // a lower index than the best so far is asked with (ties go to the lower index).
        assert!(*t_cur <= last.next_up(), "t_cur grew: {t_cur:?} > {last:?}");
        if *t_cur < last {
            last = t_cur.clone();
        }
        prims[p as usize]
            .hit(ray, t_min, t_cur)
            .map(|h| (h.t.clone(), h))
    })
}

/// Compares the BVH with brute force on one query: closest hit (order-free and as a renderer
/// calls it) and any hit. Returns whether brute force found a hit.
fn check_query<R: Real>(
    bvh: &Bvh<R>,
    prims: &[Prim<R>],
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    what: &str,
) -> bool {
    let brute = brute_closest(prims, ray, t_min, t_max);
    let ctx = || {
        format!(
            "{what} [{}]: ray {ray:?}, t in ({t_min:?}, {t_max:?})",
            R::NAME
        )
    };
    // Order-free closest hit: exactly the brute-force answer.
    let mine = bvh_closest_order_free(bvh, prims, BoxTest::Robust, ray, t_min, t_max);
    match (&brute, &mine) {
        (None, None) => {}
        (Some((t, who)), Some((p, tm))) => {
            assert_eq!(t, tm, "closest t differs: {}", ctx());
            // Ties go to the lower index, whatever the order (`who` is ascending).
            assert_eq!(
                *p,
                who[0],
                "prim {p} not the least argmin of {who:?}: {}",
                ctx()
            );
        }
        _ => panic!(
            "hit/miss differs: brute {brute:?} vs bvh {mine:?}: {}",
            ctx()
        ),
    }
    // As a renderer calls it: same hit/miss, and a hit whose t is the least up to the order in
    // which near-ties were tested (the primitive tests' pre-division range check makes a t equal
    // to within an ulp of t_cur order-dependent); it must be a genuine hit of that primitive.
    let real = bvh_closest(bvh, prims, ray, t_min, t_max);
    match (&brute, &real) {
        (None, None) => {}
        (Some((t, _)), Some((p, h))) => {
            let alone = prims[*p as usize]
                .hit(ray, t_min, t_max)
                .expect("genuine hit");
            assert!(alone.t == h.t, "hit not reproducible: {}", ctx());
            let tol = t.clone().abs().ulp() * R::lit(4.0);
            assert!(
                (h.t.clone() - t).abs() <= tol,
                "renderer-style closest t {:?} vs brute {t:?}: {}",
                h.t,
                ctx()
            );
        }
        _ => panic!("hit/miss differs (renderer-style): {}", ctx()),
    }
    // Any hit: a hit iff brute force has one, and a genuine one.
    let mut calls = 0;
    let any = bvh.any_hit(ray, t_min, t_max, |p, tm| {
        calls += 1;
        assert_eq!(tm, t_max);
        prims[p as usize].hit(ray, t_min, t_max).is_some()
    });
    assert_eq!(any.is_some(), brute.is_some(), "any-hit differs: {}", ctx());
    if let Some(p) = any {
        assert!(prims[p as usize].hit(ray, t_min, t_max).is_some());
    }
    brute.is_some()
}

/// The triangle (0,0,0), (1,0,0), (0,1,0) in the plane z = 0.
fn unit_triangle<R: Real>() -> Triangle<R> {
    Triangle::new(
        Vec3::<R>::from_f64([0.0, 0.0, 0.0]),
        Vec3::from_f64([1.0, 0.0, 0.0]),
        Vec3::from_f64([0.0, 1.0, 0.0]),
    )
    .expect("a non-degenerate triangle")
}

/// A random triangle of size ~`size` near `center` (non-degenerate in `R`).
fn random_triangle<R: Real>(rng: &mut SmallRng, center: [f64; 3], size: f64) -> Triangle<R> {
    loop {
        let v: [Vec3<R>; 3] =
            std::array::from_fn(|_| Vec3::from_f64(add(center, scale(random_in_ball(rng), size))));
        let [a, b, c] = v;
        if let Ok(t) = Triangle::new(a, b, c) {
            return t;
        }
    }
}

/// A random scene: `n` triangles and spheres of log-uniform sizes scattered in a box `extent`
/// around `offset`.
fn random_scene<R: Real>(rng: &mut SmallRng, n: usize, offset: [f64; 3]) -> Vec<Prim<R>> {
    let extent = (n as f64).cbrt() * 2.0;
    (0..n)
        .map(|_| {
            let c = add(offset, scale(random_in_ball(rng), extent));
            let size = 10f64.powf(rng.random_range(-2.0..0.3));
            if rng.random_bool(0.75) {
                Prim::Tri(random_triangle(rng, c, size))
            } else {
                Prim::Ball(Sphere::new(Vec3::from_f64(c), R::lit(size * 0.5)).expect("sphere"))
            }
        })
        .collect()
}

/// A ray towards a point of a random primitive (or at random), sometimes axis-aligned or with a
/// zero direction component.
fn random_ray<R: Real>(rng: &mut SmallRng, prims: &[Prim<R>], offset: [f64; 3]) -> Ray<R> {
    let extent = (prims.len() as f64).cbrt() * 2.0 + 2.0;
    let o = add(offset, scale(random_in_ball(rng), 2.0 * extent));
    let target = match &prims[rng.random_range(0..prims.len())] {
        Prim::Tri(t) => {
            let (b1, b2): (f64, f64) = (rng.random_range(0.0..1.0), rng.random_range(0.0..1.0));
            let (b1, b2) = if b1 + b2 > 1.0 {
                (1.0 - b1, 1.0 - b2)
            } else {
                (b1, b2)
            };
            let v = t.v.clone().map(|v| v.to_f64());
            std::array::from_fn(|a| v[0][a] + b1 * (v[1][a] - v[0][a]) + b2 * (v[2][a] - v[0][a]))
        }
        Prim::Ball(s) => add(
            s.center.to_f64(),
            scale(random_in_ball(rng), s.radius.to_f64()),
        ),
    };
    let mut d = std::array::from_fn(|a| target[a] - o[a]);
    match rng.random_range(0..10) {
        0 => {
            // Axis-aligned through the target.
            let k = rng.random_range(0..3);
            let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let mut o2 = target;
            o2[k] -= s * 2.0 * extent;
            let mut d2 = [0.0; 3];
            d2[k] = s;
            return Ray::from_f64(o2, d2);
        }
        1 => d[rng.random_range(0..3)] = 0.0,
        2 => d = random_unit(rng),
        _ => {}
    }
    Ray::from_f64(o, d)
}

// ---------------------------------------------------------------------------------------------
// Random scenes against brute force

/// Closest-hit and any-hit equal brute force over random triangle/sphere sets of many sizes, at
/// unit scale and 1e5 from the origin, with random `(t_min, t_max)`.
fn closest_and_any_hit_match_brute_force<R: Real>() {
    let mut r = rng(1);
    let mut hits = 0;
    let mut total = 0;
    for &(n, rays) in &[
        (1, 60),
        (2, 60),
        (3, 60),
        (8, 100),
        (33, 150),
        (200, 300),
        (600, 200),
    ] {
        for (k, offset) in [[0.0; 3], [1e5, -1e5, 0.5e5]].into_iter().enumerate() {
            let prims = random_scene::<R>(&mut r, n, offset);
            for leaf in [1, 4] {
                let bvh = build(&prims, leaf);
                for _ in 0..budget::<R>(rays) {
                    let ray = random_ray(&mut r, &prims, offset);
                    let (t_min, t_max) = match r.random_range(0..4) {
                        0 => (R::zero(), R::infinity()),
                        1 => (R::lit(r.random_range(0.0..2.0)), R::infinity()),
                        2 => (R::zero(), R::lit(r.random_range(0.5..1.5))),
                        _ => (
                            R::lit(r.random_range(0.0..0.5)),
                            R::lit(r.random_range(0.5..1.5)),
                        ),
                    };
                    let what = format!("n={n} leaf={leaf} offset#{k}");
                    hits += usize::from(check_query(&bvh, &prims, &ray, &t_min, &t_max, &what));
                    total += 1;
                }
            }
        }
    }
    // The rays are aimed, so the comparison covers hits, not just misses.
    assert!(hits * 4 > total, "only {hits} of {total} queries hit");
}

// ---------------------------------------------------------------------------------------------
// Closed meshes: rays aimed at shared vertices and edges

/// A closed mesh placement: the mesh, its primitives in `R`, a BVH over them.
struct MeshCase<R: Real> {
    name: String,
    mesh: IndexedMesh,
    prims: Vec<Prim<R>>,
    bvh: Bvh<R>,
    center: [f64; 3],
    size: f64,
}

fn mesh_cases<R: Real>() -> Vec<MeshCase<R>> {
    let mut out = Vec::new();
    for (place, center, size) in [
        ("unit", [0.1, 0.2, -0.3], 1.0),
        ("1e5", [1e5 + 0.3, -1e5 + 0.7, 0.5e5], 10.0),
    ] {
        for (kind, mesh) in [
            ("sphere", IndexedMesh::uv_sphere(center, size, 12, 24)),
            ("cube", IndexedMesh::cube(center, size, 4)),
        ] {
            let prims: Vec<Prim<R>> = mesh.triangles::<R>().into_iter().map(Prim::Tri).collect();
            // Leaves of one triangle put a box boundary at every shared edge.
            let bvh = build(&prims, 1);
            out.push(MeshCase {
                name: format!("{kind}@{place}"),
                mesh,
                prims,
                bvh,
                center,
                size,
            });
        }
    }
    out
}

/// The rays of one mesh: from random outside origins towards every vertex (exactly, in `R`) and
/// towards points on every edge (midpoint and a third, rounded in `R`), plus axis-aligned rays
/// through the same targets. Returned with a label.
fn aimed_rays<R: Real>(case: &MeshCase<R>, rng: &mut SmallRng) -> Vec<(Ray<R>, &'static str)> {
    let verts = case.mesh.vertices_in::<R>();
    let mut targets: Vec<(Vec3<R>, &'static str)> =
        verts.iter().map(|v| (v.clone(), "vertex")).collect();
    for [a, b] in case.mesh.edges() {
        let (a, b) = (&verts[a as usize], &verts[b as usize]);
        targets.push(((a + b).scale(&R::lit(0.5)), "edge-mid"));
        targets.push((a.add_scaled(&(b - a), &R::lit(1.0 / 3.0)), "edge-third"));
    }
    let stride = if R::NAME.starts_with("mp") { 5 } else { 1 };
    let mut rays = Vec::new();
    for (target, label) in targets.into_iter().step_by(stride) {
        // Oblique: from a random point 3–5 sizes from the centre, direction rounded in R.
        let o = Vec3::<R>::from_f64(add(
            case.center,
            scale(random_unit(rng), case.size * rng.random_range(3.0..5.0)),
        ));
        rays.push((Ray::new(o.clone(), &target - &o), label));
        // Axis-aligned through the target exactly: origin shifted along one axis only.
        let k = rng.random_range(0..3);
        let s = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let mut o = target.clone();
        let shift = R::lit(s * 4.0 * case.size);
        match k {
            0 => o.x += &shift,
            1 => o.y += &shift,
            _ => o.z += &shift,
        }
        let mut d = Vec3::<R>::zero();
        match k {
            0 => d.x = R::lit(-s),
            1 => d.y = R::lit(-s),
            _ => d.z = R::lit(-s),
        }
        rays.push((Ray::new(o, d), "axis-aligned"));
    }
    rays
}

/// Rays that graze the mesh at a vertex: from a point 3–5 sizes away in the plane through the
/// vertex perpendicular to its direction from the centre (the sphere's tangent plane there; at a
/// cube corner, a plane that touches the cube only at the corner), aimed at the vertex exactly
/// (the direction rounded in `R`). Most miss in exact arithmetic, passing a rounding error beside
/// every incident triangle; the edge tests accept some of them (false hits at the silhouette).
/// Towards every `stride`-th vertex.
fn silhouette_rays<R: Real>(case: &MeshCase<R>, rng: &mut SmallRng, stride: usize) -> Vec<Ray<R>> {
    case.mesh
        .vertices
        .iter()
        .step_by(stride)
        .map(|&v| {
            let radial = std::array::from_fn(|a| v[a] - case.center[a]);
            let tangent = loop {
                let t = cross(radial, random_unit(rng));
                let l = t.iter().map(|c| c * c).sum::<f64>().sqrt();
                if l > 1e-3 * case.size {
                    break scale(t, 1.0 / l);
                }
            };
            let o = Vec3::<R>::from_f64(add(
                v,
                scale(tangent, case.size * rng.random_range(3.0..5.0)),
            ));
            let target = Vec3::<R>::from_f64(v);
            Ray::new(o.clone(), &target - &o)
        })
        .collect()
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Conservativeness: on closed tessellated meshes (a sphere and a cube, whose leaf boxes are all
/// flat), at unit scale and at 1e5, every ray aimed exactly at a shared vertex or at an edge that
/// brute-force watertight hits is hit by the BVH too, at exactly the same `t`.
fn mesh_vertex_and_edge_rays_are_never_culled<R: Real>() {
    let mut r = rng(2);
    for case in mesh_cases::<R>() {
        let rays = aimed_rays(&case, &mut r);
        let mut brute_hits = 0;
        for (ray, label) in &rays {
            let what = format!("{} {label}", case.name);
            let hit = check_query(
                &case.bvh,
                &case.prims,
                ray,
                &R::zero(),
                &R::infinity(),
                &what,
            );
            brute_hits += usize::from(hit);
        }
        eprintln!(
            "[{}] {}: {brute_hits}/{} aimed rays hit (brute force = BVH)",
            R::NAME,
            case.name,
            rays.len()
        );
        // Rays aimed at the surface from outside: nearly all hit (some cube-corner rays only
        // graze), so the comparison is about hits.
        assert!(
            brute_hits * 10 > rays.len() * 9,
            "{}: too few hits",
            case.name
        );
        // Rays grazing the mesh at a vertex (silhouette): most miss exactly, some are false hits
        // of the edge tests, whose t must not lie before the triangle's box either.
        let stride = if R::NAME.starts_with("mp") { 5 } else { 1 };
        let rays = silhouette_rays(&case, &mut r, stride);
        let mut hits = 0;
        for ray in &rays {
            let what = format!("{} silhouette", case.name);
            hits += usize::from(check_query(
                &case.bvh,
                &case.prims,
                ray,
                &R::zero(),
                &R::infinity(),
                &what,
            ));
        }
        eprintln!(
            "[{}] {}: {hits}/{} silhouette rays hit (brute force = BVH)",
            R::NAME,
            case.name,
            rays.len()
        );
        assert!(hits > 0, "{}: no silhouette ray hit", case.name);
    }
}

/// The watertight hit's `t` as it was before it was raised to the triangle's box entry: the
/// test's decision with the supporting plane's `t` (about the vertex of largest weight). A
/// deliberately broken variant, for the next test.
fn plane_t_unraised<R: Real>(prim: &Prim<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<R> {
    let Prim::Tri(tri) = prim else {
        return prim.hit(ray, t_min, t_max).map(|h| h.t);
    };
    let h = tri.intersect(TriangleMethod::Watertight, ray, t_min, &R::infinity())?;
    let b = h.bary.expect("triangle barycentrics");
    let k = (0..3)
        .reduce(|k, i| if b[i].abs() > b[k].abs() { i } else { k })
        .expect("three weights");
    let t = tri
        .supporting_plane_t(ray, k)
        .filter(|t| t > t_min)
        .unwrap_or(h.t);
    (t < *t_max).then_some(t)
}

/// Why the watertight `t` is raised to its triangle's box entry: with the supporting plane's `t`
/// alone, rays aimed at the mesh vertices (those at the silhouette, where the edge tests accept a
/// ray that passes a rounding error beside every incident triangle) get a `t` where the ray meets
/// a grazed triangle's plane before its box. A BVH that found a neighbour first then culls that
/// box, and closest-hit differs from brute force over the same `t` values: the culling check of
/// [`mesh_vertex_and_edge_rays_are_never_culled`] catches the broken variant. The production `t`
/// never lies more than an ulp before its box's entry (asserted here for every hit of these
/// rays), which the robust traversal's interval margin covers.
fn plane_t_before_the_box_is_caught_being_culled<R: Real>() {
    let mut r = rng(4);
    let mut caught = 0;
    // The spheres (the catches are there), every vertex: Mp<53> sees the rays f64 sees.
    for case in mesh_cases::<R>() {
        if !case.name.starts_with("sphere") {
            continue;
        }
        for ray in silhouette_rays(&case, &mut r, 1) {
            let (t0, t1) = (R::zero(), R::infinity());
            let inv_d = ray.d.map(|c| R::one() / c);
            for p in &case.prims {
                if let Some(h) = p.hit(&ray, &t0, &t1) {
                    let entry = p
                        .bounds()
                        .slabs(&ray.o, &inv_d, raycheck::shapes::BoxMethod::RobustSlabs)
                        .map(|s| s.t_near);
                    // At most one ulp below the entry (what the triangle test promises).
                    let floor = |e: &R| {
                        if *e > R::zero() {
                            e.next_down()
                        } else {
                            e.clone()
                        }
                    };
                    assert!(
                        entry.as_ref().is_some_and(|e| floor(e) <= h.t),
                        "{}: t {:?} before the box entry {entry:?}: {ray:?}",
                        case.name,
                        h.t
                    );
                }
            }
            let brute = case
                .prims
                .iter()
                .filter_map(|p| plane_t_unraised(p, &ray, &t0, &t1))
                .reduce(|a, b| if b < a { b } else { a });
            let mut c = TraversalCounters::default();
            let bvh = case
                .bvh
                .closest_hit_with(BoxTest::Robust, &mut c, &ray, &t0, &t1, |p, _| {
                    plane_t_unraised(&case.prims[p as usize], &ray, &t0, &t1).map(|t| (t, ()))
                });
            let bvh_t = bvh.map(|(p, ())| {
                plane_t_unraised(&case.prims[p as usize], &ray, &t0, &t1).expect("a hit")
            });
            caught += usize::from(brute != bvh_t);
        }
    }
    eprintln!(
        "[{}] plane t without the box entry: {caught} silhouette rays where BVH ≠ brute force",
        R::NAME
    );
    // The culled rays are false hits of the edge test beside a silhouette vertex, which exist
    // only while the edge functions' rounding is comparable to the rays' aim: in f32, f64 and
    // Mp<53> (measured 5, 4, 4). In Mp<256> the edge test decides these rays exactly (measured
    // 0), so there is nothing for the traversal to cull and the demonstration does not apply.
    if R::MANTISSA_BITS <= 64 {
        assert!(caught > 0, "the unraised plane t was never culled");
    }
}

/// The conservativeness test can fail: with the exit distance shrunk by `1 − 2γ(3)`
/// ([`BoxTest::TightenedTestOnly`]) the same aimed rays lose hits that brute force finds (on the
/// cube every leaf box is flat, so nearly every hit is lost; on the sphere the losses are the
/// rays that graze a leaf box at a shared vertex). Prints, measured but not asserted, the losses
/// of Ize's exit margin alone ([`BoxTest::ExitMarginOnly`]) and of the textbook slab test
/// ([`BoxTest::Plain`]); [`BoxTest::Robust`] loses none (previous test).
fn tightened_boxes_are_caught_losing_hits<R: Real>() {
    let mut r = rng(2);
    for case in mesh_cases::<R>() {
        let rays = aimed_rays(&case, &mut r);
        let (mut hits, mut lost) = (0, [[0usize; 2]; 3]);
        let modes = [
            BoxTest::TightenedTestOnly,
            BoxTest::ExitMarginOnly,
            BoxTest::Plain,
        ];
        for (ray, _) in &rays {
            let (t0, t1) = (R::zero(), R::infinity());
            let Some((t, _)) = brute_closest(&case.prims, ray, &t0, &t1) else {
                continue;
            };
            hits += 1;
            for (m, lost) in modes.iter().zip(&mut lost) {
                // [0]: the hit is lost entirely; [1]: a farther primitive is returned instead.
                match bvh_closest_order_free(&case.bvh, &case.prims, *m, ray, &t0, &t1) {
                    None => lost[0] += 1,
                    Some((_, tb)) if tb != t => lost[1] += 1,
                    Some(_) => {}
                }
            }
        }
        eprintln!(
            "[{}] {}: of {hits} hits lost entirely / answered farther: tightened {:?}, \
             exit margin alone {:?}, plain slabs {:?}",
            R::NAME,
            case.name,
            lost[0],
            lost[1],
            lost[2]
        );
        let lost_tight = lost[0][0] + lost[0][1];
        if case.name.starts_with("cube") {
            // Flat leaf boxes: t_near == t_far, so any shrinking culls them.
            assert!(
                lost_tight * 2 > hits,
                "{}: tightened lost only {lost_tight}",
                case.name
            );
        } else {
            // Curved mesh: the losses are rays grazing a leaf box at a shared vertex.
            assert!(
                lost_tight > 0,
                "{}: tightened boxes lost nothing",
                case.name
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Degenerate inputs

/// Zero-thickness boxes: a grid of axis-aligned triangles in one plane (every box flat, the node
/// boxes flat too), hit by oblique rays, axis-aligned rays, and rays lying in the plane.
fn flat_boxes_axis_aligned_triangles<R: Real>() {
    let mut r = rng(3);
    for z in [0.25, 1e5 + 0.5] {
        let mut prims = Vec::new();
        for i in 0..12 {
            for j in 0..12 {
                let p = |di: usize, dj: usize| {
                    Vec3::<R>::from_f64([(i + di) as f64 * 0.3, (j + dj) as f64 * 0.3, z])
                };
                prims.push(Prim::Tri(Triangle::new(p(0, 0), p(1, 0), p(1, 1)).unwrap()));
                prims.push(Prim::Tri(Triangle::new(p(0, 0), p(1, 1), p(0, 1)).unwrap()));
            }
        }
        let bvh = build(&prims, 2);
        assert!(bvh.bounds().unwrap().min.z == bvh.bounds().unwrap().max.z);
        let mut hits = 0;
        let n = budget::<R>(400);
        for i in 0..n {
            // Targets: grid vertices and edge points, and random points of the grid.
            let (u, v) = if i % 2 == 0 {
                (
                    f64::from(r.random_range(0..25u8)) * 0.15,
                    f64::from(r.random_range(0..25u8)) * 0.15,
                )
            } else {
                (r.random_range(-0.2..3.8), r.random_range(-0.2..3.8))
            };
            let target = [u, v, z];
            let ray = match i % 4 {
                0 => Ray::from_f64(add(target, [0.0, 0.0, 2.0]), [0.0, 0.0, -1.0]),
                1 => Ray::from_f64(add(target, [0.0, 0.0, -2.0]), [0.0, 0.0, 1.0]),
                2 => {
                    let o = add(target, scale(random_unit(&mut r), 3.0));
                    Ray::from_f64(o, std::array::from_fn(|a| target[a] - o[a]))
                }
                // In the plane: the triangles have no isolated hit.
                _ => Ray::from_f64([u, -1.0, z], [r.random_range(-1.0..1.0), 1.0, 0.0]),
            };
            hits += usize::from(check_query(
                &bvh,
                &prims,
                &ray,
                &R::zero(),
                &R::infinity(),
                "flat",
            ));
        }
        assert!(hits * 3 > n, "only {hits} of {n} hit");
    }
}

/// All boxes identical (all centroids equal): the build splits lists in the middle, and the
/// queries still equal brute force.
fn identical_boxes<R: Real>() {
    let tri = unit_triangle::<R>();
    let prims: Vec<Prim<R>> = (0..100).map(|_| Prim::Tri(tri.clone())).collect();
    let bvh = build(&prims, 4);
    let s = bvh.stats();
    assert_eq!(s.primitives, 100);
    assert!(s.depth <= 6, "median splits: depth {}", s.depth);
    assert!(s.max_leaf_primitives <= 4);
    let hit = Ray::from_f64([0.25, 0.25, 1.0], [0.0, 0.0, -1.0]);
    let miss = Ray::from_f64([0.75, 0.75, 1.0], [0.0, 0.0, -1.0]);
    assert!(check_query(
        &bvh,
        &prims,
        &hit,
        &R::zero(),
        &R::infinity(),
        "identical"
    ));
    assert!(!check_query(
        &bvh,
        &prims,
        &miss,
        &R::zero(),
        &R::infinity(),
        "identical"
    ));
    // Many identical hits at one t: the closest-hit tests stop shrinking (equal t is not closer),
    // and the lowest index is returned (ties go to it).
    let (p, h) = bvh_closest(&bvh, &prims, &hit, &R::zero(), &R::infinity()).unwrap();
    assert!(p == 0 && h.t == R::one(), "prim {p} at {:?}", h.t);
}

/// Copies of one triangle, each copy's box larger the higher its index, one per leaf: the
/// traversal meets the higher indices first (their boxes start earlier along the ray), and every
/// copy reports the same `t`. The closest hit is still copy 0, in both call styles: ties go to
/// the lower index whatever the visiting order. (The rule it replaced, "the first tested wins",
/// answers with a higher copy here.)
fn ties_go_to_the_lower_index<R: Real>() {
    let tri = unit_triangle::<R>();
    let copies = 9;
    let prims: Vec<Prim<R>> = (0..copies).map(|_| Prim::Tri(tri.clone())).collect();
    let tight = triangle_bounds(&tri);
    let bounds: Vec<Aabb<R>> = (0..copies)
        .map(|i| {
            let grow = Vec3::<R>::from_f64([0.125 * i as f64; 3]);
            Aabb {
                min: &tight.min - &grow,
                max: &tight.max + &grow,
            }
        })
        .collect();
    let options = BuildOptions {
        max_leaf_size: 1,
        ..BuildOptions::default()
    };
    let bvh = Bvh::build(&bounds, &options);
    bvh.validate(&bounds).expect("BVH invariants");
    for (o, d) in [
        ([0.25, 0.25, 1.0], [0.0, 0.0, -1.0]),
        ([0.1, 0.2, -3.0], [0.05, 0.1, 1.0]),
        ([2.0, 2.0, 2.0], [-1.5, -1.6, -2.0]),
    ] {
        let ray = Ray::from_f64(o, d);
        let (t_min, t_max) = (R::zero(), R::infinity());
        // Which copy the traversal tests first (the weak rule's answer).
        let mut order = Vec::new();
        bvh.visit_candidates(&ray, &t_min, &t_max, |p, _| {
            order.push(p);
            None
        });
        // The case is one where order matters: the traversal meets a higher copy first.
        assert_ne!(
            order[0], 0,
            "copy 0 tested first for {ray:?}: the case proves nothing"
        );
        let (p, h) = bvh_closest(&bvh, &prims, &ray, &t_min, &t_max).expect("a hit");
        assert_eq!(
            p, 0,
            "renderer-style closest is copy {p} (order {order:?}) for {ray:?}"
        );
        let (q, tq) = bvh_closest_order_free(&bvh, &prims, BoxTest::Robust, &ray, &t_min, &t_max)
            .expect("a hit");
        assert_eq!(
            q, 0,
            "order-free closest is copy {q} (order {order:?}) for {ray:?}"
        );
        assert!(h.t == tq);
    }
}

/// One primitive: the BVH is one leaf and answers as the primitive does.
fn single_primitive<R: Real>() {
    let mut r = rng(4);
    let prims = vec![Prim::Ball(
        Sphere::new(Vec3::<R>::from_f64([0.5, -0.5, 2.0]), R::lit(0.75)).unwrap(),
    )];
    let bvh = build(&prims, 4);
    let s = bvh.stats();
    assert_eq!((s.nodes, s.leaves, s.depth), (1, 1, 0));
    for _ in 0..budget::<R>(200) {
        let ray = random_ray(&mut r, &prims, [0.0; 3]);
        check_query(&bvh, &prims, &ray, &R::zero(), &R::infinity(), "single");
    }
}

/// Zero primitives: every query misses and the test is never called.
fn empty_bvh_never_calls_the_test<R: Real>() {
    let bvh = Bvh::<R>::build(&[], &BuildOptions::default());
    assert!(bvh.is_empty() && bvh.bounds().is_none());
    assert_eq!(bvh.stats(), raycheck::accel::BvhStats::default());
    bvh.validate(&[]).unwrap();
    let ray = Ray::from_f64([0.0; 3], [0.0, 0.0, 1.0]);
    let closest: Option<(u32, ())> =
        bvh.closest_hit(&ray, &R::zero(), &R::infinity(), |_, _| panic!("called"));
    assert!(closest.is_none());
    assert!(bvh
        .any_hit(&ray, &R::zero(), &R::infinity(), |_, _| panic!("called"))
        .is_none());
}

/// Invalid rays (NaN, ∞, zero direction) and empty intervals miss without calling the test.
fn invalid_queries_miss<R: Real>() {
    let tri = Triangle::new(
        Vec3::<R>::from_f64([-1.0, -1.0, 0.0]),
        Vec3::from_f64([1.0, -1.0, 0.0]),
        Vec3::from_f64([0.0, 1.0, 0.0]),
    )
    .unwrap();
    let bvh = build(&[Prim::Tri(tri)], 4);
    let nan = f64::NAN;
    let inf = f64::INFINITY;
    let (z, i) = (R::zero(), R::infinity());
    let queries = [
        (
            Ray::from_f64([0.0, 0.0, 1.0], [nan, 0.0, -1.0]),
            z.clone(),
            i.clone(),
        ),
        (
            Ray::from_f64([nan, 0.0, 1.0], [0.0, 0.0, -1.0]),
            z.clone(),
            i.clone(),
        ),
        (
            Ray::from_f64([0.0, 0.0, inf], [0.0, 0.0, -1.0]),
            z.clone(),
            i.clone(),
        ),
        (
            Ray::from_f64([0.0, 0.0, 1.0], [0.0, 0.0, 0.0]),
            z.clone(),
            i.clone(),
        ),
        (
            Ray::from_f64([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]),
            R::one(),
            R::one(),
        ),
        (
            Ray::from_f64([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]),
            R::lit(2.0),
            R::one(),
        ),
        (
            Ray::from_f64([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]),
            R::lit(nan),
            i.clone(),
        ),
    ];
    for (ray, t0, t1) in &queries {
        let c: Option<(u32, ())> = bvh.closest_hit(ray, t0, t1, |_, _| panic!("called"));
        assert!(c.is_none());
        assert!(bvh.any_hit(ray, t0, t1, |_, _| panic!("called")).is_none());
    }
}

/// Primitives spaced geometrically along a line make SAH peel one off per level; the build's
/// depth guard keeps the tree within the traversal stack, and queries stay exact.
fn depth_is_bounded_on_pathological_input<R: Real>() {
    let n = 3000usize;
    let prims: Vec<Prim<R>> = (0..n)
        .map(|i| {
            let x = 1.02f64.powi(i as i32);
            Prim::Ball(Sphere::new(Vec3::from_f64([x, 0.0, 0.0]), R::lit(x * 0.001)).unwrap())
        })
        .collect();
    let bvh = build(&prims, 1);
    let s = bvh.stats();
    assert!(s.depth <= MAX_DEPTH, "depth {}", s.depth);
    assert!(
        s.depth > 32,
        "input not pathological enough: depth {}",
        s.depth
    );
    let mut r = rng(5);
    for _ in 0..budget::<R>(100) {
        let i = r.random_range(0..n);
        let x = 1.02f64.powi(i as i32);
        let ray = if r.random_bool(0.5) {
            Ray::from_f64([x, 1.0, 0.0], [0.0, -1.0, 0.0])
        } else {
            Ray::from_f64([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0])
        };
        check_query(&bvh, &prims, &ray, &R::zero(), &R::infinity(), "geometric");
    }
}

// ---------------------------------------------------------------------------------------------
// Traversal order and work (f32 only: these are about counts, not precision)

/// Front to back: along a row of 1000 spheres, a closest-hit query from either end tests only a
/// few primitives (the nearest leaves first, the rest culled), and an any-hit query stops at its
/// first true answer.
#[test]
fn front_to_back_tests_few_primitives() {
    let prims: Vec<Prim<f32>> = (0..1000)
        .map(|i| Prim::Ball(Sphere::new(Vec3::from_f64([f64::from(i), 0.0, 0.0]), 0.25).unwrap()))
        .collect();
    let bvh = build(&prims, 4);
    for (o, d, want) in [
        ([-5.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0u32),
        ([1005.0, 0.0, 0.0], [-1.0, 0.0, 0.0], 999),
    ] {
        let ray = Ray::from_f64(o, d);
        let mut c = TraversalCounters::default();
        let hit = bvh.closest_hit_with(
            BoxTest::Robust,
            &mut c,
            &ray,
            &0.0,
            &f32::INFINITY,
            |p, t| prims[p as usize].hit(&ray, &0.0, t).map(|h| (h.t, ())),
        );
        assert_eq!(hit.map(|h| h.0), Some(want));
        assert!(c.primitive_tests <= 8, "{c:?}");
        assert!(c.box_tests <= 4 * 12, "{c:?}");
        let mut calls = 0;
        let any = bvh.any_hit(&ray, &0.0, &f32::INFINITY, |_, _| {
            calls += 1;
            true
        });
        assert!(any.is_some());
        assert_eq!(calls, 1);
    }
}

/// Build statistics are consistent: a binary tree, leaves within the size limit, every primitive
/// in exactly one leaf (checked by `validate` in `build`), and a finite SAH cost.
#[test]
fn stats_are_consistent() {
    let mesh = IndexedMesh::bumpy_sphere_with_triangles([0.0; 3], 1.0, 10_000);
    let prims: Vec<Prim<f32>> = mesh.triangles().into_iter().map(Prim::Tri).collect();
    for leaf in [1, 4, 8] {
        let bvh = build(&prims, leaf);
        let s = bvh.stats();
        assert_eq!(s.primitives, prims.len());
        assert_eq!(s.nodes, 2 * s.leaves - 1);
        assert!(s.max_leaf_primitives <= leaf);
        assert!(s.depth <= MAX_DEPTH && s.depth >= 10);
        assert!(s.sah_cost.is_finite() && s.sah_cost > 1.0);
    }
}

/// Renumbering in leaf order keeps the answers (with the storage permuted accordingly).
#[test]
fn renumbering_in_leaf_order_keeps_answers() {
    let mut r = rng(6);
    let prims = random_scene::<f32>(&mut r, 300, [0.0; 3]);
    let mut bvh = build(&prims, 4);
    let before: Vec<_> = (0..200)
        .map(|_| random_ray(&mut r, &prims, [0.0; 3]))
        .collect();
    let answers: Vec<_> = before
        .iter()
        .map(|ray| bvh_closest(&bvh, &prims, ray, &0.0, &f32::INFINITY).map(|(p, h)| (p, h.t)))
        .collect();
    let perm = bvh.renumber_in_leaf_order();
    let permuted: Vec<Prim<f32>> = perm
        .iter()
        .map(|&old| prims[old as usize].clone())
        .collect();
    bvh.validate(&bounds_of(&permuted)).unwrap();
    for (ray, want) in before.iter().zip(answers) {
        let got = bvh_closest(&bvh, &permuted, ray, &0.0, &f32::INFINITY)
            .map(|(p, h)| (perm[p as usize], h.t));
        assert_eq!(got, want);
    }
}

/// Regression (found by the mesh test, minimised to the two triangles): a ray aimed at the
/// midpoint of a cube edge at 1e5 in `f32`. The watertight test's sheared `T/det` reported
/// t = 0.9999998 for triangle 136 and 0.99999994 for its neighbour 67, and 136's box has an
/// entry that rounds above 0.99999994 (its `T/det` was below its own box's entry). Without the
/// interval margin, the traversal finds 67 first and culls the box of 136, the nearer hit. The
/// triangle test now reports both at t = 1 (the supporting plane's t, at most an ulp before the
/// box's entry), so the two `T/det` values are fed through the test closure here: the traversal's
/// margin still has to cover a primitive whose `t` strays a few ulps before its box, and
/// [`BoxTest::ExitMarginOnly`] must still be caught losing the hit.
#[test]
fn exit_margin_alone_misses_a_closer_neighbour() {
    let v = |p: [f64; 3]| Vec3::<f32>::from_f64(p);
    let prims = vec![
        Prim::Tri(Triangle::from_vertices([
            v([99995.296875, -100009.296875, 49990.0]),
            v([100000.296875, -100009.296875, 49990.0]),
            v([100000.296875, -100009.296875, 49995.0]),
        ])),
        Prim::Tri(Triangle::from_vertices([
            v([99995.296875, -100009.296875, 49990.0]),
            v([100000.296875, -100004.296875, 49990.0]),
            v([100000.296875, -100009.296875, 49990.0]),
        ])),
    ];
    let f = |b: [u32; 3]| {
        Vec3::new(
            f32::from_bits(b[0]),
            f32::from_bits(b[1]),
            f32::from_bits(b[2]),
        )
    };
    let ray = Ray::new(
        f([1203976360, 3351467679, 1195594221]),
        f([1110568960, 1081901056, 3242119168]),
    );
    let bvh = build(&prims, 1);
    let (t0, t1) = (0.0f32, f32::INFINITY);
    // The sheared T/det of both, as the watertight test computes it (and used to report).
    let sheared = |p: usize| match &prims[p] {
        Prim::Tri(t) => t.watertight_bounds(&ray).expect("det ≠ 0").t,
        Prim::Ball(_) => unreachable!(),
    };
    assert_eq!((sheared(0), sheared(1)), (0.99999994, 0.9999998));
    // Triangle 1's box is entered after its T/det: the premise of the regression.
    let inv_d = ray.d.map(|c| 1.0 / c);
    let entry = prims[1]
        .bounds()
        .slabs(&ray.o, &inv_d, raycheck::shapes::BoxMethod::RobustSlabs)
        .expect("the ray meets the box")
        .t_near;
    assert!(entry > 0.99999994, "entry {entry}");
    let with_sheared_t = |boxes: BoxTest| {
        let mut c = TraversalCounters::default();
        bvh.closest_hit_with(boxes, &mut c, &ray, &t0, &t1, |p, _| {
            prims[p as usize]
                .hit(&ray, &t0, &t1)
                .map(|_| (sheared(p as usize), sheared(p as usize)))
        })
    };
    assert_eq!(with_sheared_t(BoxTest::Robust), Some((1, 0.9999998)));
    assert_eq!(
        with_sheared_t(BoxTest::ExitMarginOnly),
        Some((0, 0.99999994)),
        "the regression no longer reproduces"
    );
    // The production test: both at t = 1, and the BVH equals brute force in every mode.
    let (t, who) = brute_closest(&prims, &ray, &t0, &t1).unwrap();
    assert_eq!((t, who), (1.0, vec![0, 1]));
    for boxes in [BoxTest::Robust, BoxTest::ExitMarginOnly] {
        let got = bvh_closest_order_free(&bvh, &prims, boxes, &ray, &t0, &t1);
        assert_eq!(got.map(|g| g.1), Some(1.0), "{boxes:?}");
    }
    check_query(&bvh, &prims, &ray, &t0, &t1, "regression");
}
