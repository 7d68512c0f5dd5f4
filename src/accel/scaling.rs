//! BVH scaling measurements: a triangle-mesh scene traced with pinhole primary rays.
//!
//! Shared by `benches/bvh.rs` and `examples/bvh_scaling.rs` (and usable by a `bench` command):
//! the same mesh, camera and primitive test everywhere, so their numbers compare.

use std::time::{Duration, Instant};

use crate::geometry::Ray;
use crate::real::Real;
use crate::shapes::{Hit, Triangle, TriangleMethod};

use super::{triangle_bounds, BoxTest, BuildOptions, Bvh, IndexedMesh, TraversalCounters};

/// A triangle mesh with its BVH, triangles stored in leaf order (for locality).
#[derive(Clone, Debug)]
pub struct MeshScene<R: Real> {
    /// The triangles, in the BVH's leaf order (primitive id = index).
    pub triangles: Vec<Triangle<R>>,
    /// The BVH over them.
    pub bvh: Bvh<R>,
    /// Wall-clock time of [`Bvh::build`] alone (boxes computed beforehand, reordering after).
    pub build_time: Duration,
}

impl<R: Real> MeshScene<R> {
    /// Rounds the mesh to `R`, builds the BVH (timed), and reorders the triangles to leaf order.
    #[must_use]
    pub fn new(mesh: &IndexedMesh, options: &BuildOptions) -> Self {
        let triangles = mesh.triangles::<R>();
        let bounds: Vec<_> = triangles.iter().map(triangle_bounds).collect();
        let start = Instant::now();
        let mut bvh = Bvh::build(&bounds, options);
        let build_time = start.elapsed();
        let order = bvh.renumber_in_leaf_order();
        let triangles = order
            .iter()
            .map(|&i| triangles[i as usize].clone())
            .collect();
        MeshScene {
            triangles,
            bvh,
            build_time,
        }
    }

    /// The nearest watertight hit in `(0, ∞)`.
    #[must_use]
    pub fn closest(&self, ray: &Ray<R>, counters: &mut TraversalCounters) -> Option<(u32, Hit<R>)> {
        let t_min = R::zero();
        if R::CERTIFIED {
            return self.closest_certified(ray, &t_min);
        }
        self.bvh.closest_hit_with(
            BoxTest::Robust,
            counters,
            ray,
            &t_min,
            &R::infinity(),
            // The traversal has checked the ray (`Bvh::traverse_in`): the tests need not.
            |p, t_cur| {
                self.triangles[p as usize]
                    .intersect_valid_ray(TriangleMethod::Watertight, ray, &t_min, t_cur)
                    .map(|h| (h.t.clone(), h))
            },
        )
    }

    /// [`MeshScene::closest`] for a certified precision: the certified triangle test, the closest
    /// triangle decided exactly, ties to the lower index, as `Scene::closest` does
    /// ([`crate::shapes::certified::closer`]). Traversal counters are not kept on this path.
    fn closest_certified(&self, ray: &Ray<R>, t_min: &R) -> Option<(u32, Hit<R>)> {
        use crate::shapes::certified::{closer, hit_at, reach, Query};
        use crate::shapes::Shape;
        let t_max = R::infinity();
        // The best so far as (triangle, certified t); its hit record is built once, at the end.
        let mut best: Option<(u32, R)> = None;
        // The ray checked and widened once for all candidates.
        let query = Query::new(ray, t_min);
        let shape = |i: u32| Shape::Triangle(self.triangles[i as usize].clone());
        let exact = |i: u32| shape(i).exact_hit(ray, t_min, &t_max).map(|h| h.t);
        self.bvh.visit_candidates(ray, t_min, &t_max, |p, _| {
            let range = reach(best.as_ref().map(|b| &b.1), &t_max);
            let t = query.nearest_t(&shape(p), &range)?;
            let is_closer = match &best {
                None => true,
                Some((q, tb)) => closer((p, &t), (*q, tb), exact),
            };
            if !is_closer {
                return None;
            }
            best = Some((p, t));
            Some(reach(best.as_ref().map(|b| &b.1), &t_max))
        });
        let (p, t) = best?;
        Some((p, hit_at(&shape(p), ray, t)?))
    }

    /// Traces every ray (closest hit); returns the number of hits.
    pub fn trace(&self, rays: &[Ray<R>], counters: &mut TraversalCounters) -> usize {
        rays.iter()
            .filter(|r| self.closest(r, counters).is_some())
            .count()
    }
}

/// Pinhole primary rays through the pixel centres `(x + 0.5, y + 0.5)` of a `width × height`
/// image (row 0 at the top), `fov_deg` across the width, as the scene format's camera; computed
/// in `f64`, rounded to `R`. Directions are not normalised.
#[must_use]
pub fn pinhole_rays<R: Real>(
    eye: [f64; 3],
    target: [f64; 3],
    up: [f64; 3],
    fov_deg: f64,
    width: usize,
    height: usize,
) -> Vec<Ray<R>> {
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let unit = |a: [f64; 3]| {
        let l = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let f = unit(sub(target, eye));
    let r = unit(cross(f, up));
    let u = cross(r, f);
    let half = libm::tan(fov_deg.to_radians() * 0.5);
    let aspect = height as f64 / width as f64;
    let mut rays = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let sx = (2.0 * (x as f64 + 0.5) / width as f64 - 1.0) * half;
            let sy = (1.0 - 2.0 * (y as f64 + 0.5) / height as f64) * half * aspect;
            let d = std::array::from_fn(|a| f[a] + sx * r[a] + sy * u[a]);
            rays.push(Ray::from_f64(eye, d));
        }
    }
    rays
}

/// The measurement's camera: 3 radii from the unit bumpy sphere, 45° field of view (the sphere
/// fills most of the image; the corners miss).
#[must_use]
pub fn standard_rays<R: Real>(width: usize, height: usize) -> Vec<Ray<R>> {
    pinhole_rays(
        [0.3, -3.0, 0.8],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        45.0,
        width,
        height,
    )
}

/// The measurement's mesh: the unit bumpy sphere with about `triangles` triangles.
#[must_use]
pub fn standard_mesh(triangles: usize) -> IndexedMesh {
    IndexedMesh::bumpy_sphere_with_triangles([0.0; 3], 1.0, triangles)
}

/// One row of the scaling table.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScalingRow {
    /// Triangles in the mesh.
    pub triangles: usize,
    /// BVH build time.
    pub build: Duration,
    /// Mean time per primary ray (best of the repeats).
    pub per_ray: Duration,
    /// Fraction of rays that hit.
    pub hit_rate: f64,
    /// Box tests per ray.
    pub box_tests_per_ray: f64,
    /// Primitive tests per ray.
    pub primitive_tests_per_ray: f64,
    /// Nodes of the BVH.
    pub nodes: usize,
    /// Depth of the BVH.
    pub depth: usize,
    /// SAH cost of the BVH.
    pub sah_cost: f64,
}

/// Builds a [`MeshScene`] in `R` over `mesh` and traces `rays` `repeats` times (single thread),
/// keeping the best time per ray.
#[must_use]
pub fn measure<R: Real>(
    mesh: &IndexedMesh,
    options: &BuildOptions,
    rays: &[Ray<R>],
    repeats: usize,
) -> ScalingRow {
    measure_interleaved(std::slice::from_ref(mesh), options, rays, repeats)
        .pop()
        .unwrap_or_default()
}

/// [`measure`] for several meshes, interleaved: all scenes are built first, then each of
/// `rounds` rounds traces every scene once, and each scene keeps its best round. On a shared
/// machine a change of load then affects all sizes alike instead of skewing the comparison.
#[must_use]
pub fn measure_interleaved<R: Real>(
    meshes: &[IndexedMesh],
    options: &BuildOptions,
    rays: &[Ray<R>],
    rounds: usize,
) -> Vec<ScalingRow> {
    let scenes: Vec<MeshScene<R>> = meshes.iter().map(|m| MeshScene::new(m, options)).collect();
    let n = rays.len().max(1) as f64;
    let mut rows: Vec<ScalingRow> = meshes
        .iter()
        .zip(&scenes)
        .map(|(mesh, scene)| {
            let stats = scene.bvh.stats();
            ScalingRow {
                triangles: mesh.triangle_count(),
                build: scene.build_time,
                per_ray: Duration::MAX,
                nodes: stats.nodes,
                depth: stats.depth,
                sah_cost: stats.sah_cost,
                ..ScalingRow::default()
            }
        })
        .collect();
    for _ in 0..rounds.max(1) {
        for (scene, row) in scenes.iter().zip(&mut rows) {
            let mut counters = TraversalCounters::default();
            let start = Instant::now();
            let hits = scene.trace(rays, &mut counters);
            row.per_ray = row.per_ray.min(start.elapsed().div_f64(n));
            row.hit_rate = hits as f64 / n;
            row.box_tests_per_ray = counters.box_tests as f64 / n;
            row.primitive_tests_per_ray = counters.primitive_tests as f64 / n;
        }
    }
    rows
}
