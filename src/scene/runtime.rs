//! The scene in a precision `R`: flat primitives, the BVH over the bounded ones, and queries;
//! the materials by shape and the lights in `R`, so integrators never read the file description.

use std::ops::Range;

use glam::DVec3;
use rayon::prelude::*;

use crate::geometry::{Ray, Vec3};
use crate::real::Real;
use crate::shapes::certified::Query;
use crate::shapes::{
    Aabb, BoxMethod, Disc, DiscMethod, Formulation, Hit, Plane, PlaneMethod, Quadric,
    QuadricMethod, Shape, Sphere, SphereMethod, Triangle, TriangleMethod,
};

use super::accel::SceneBvh;
use super::light::build_lights;
use super::{AreaLight, Camera, Geometry, Light, LoadedScene, Material, WhittedDefects};
use crate::accel::LowerIndexTies;

/// Index of a primitive in [`Scene::prims`].
pub type PrimId = u32;

/// Which formulation each primitive kind is intersected with. Ordered field by field, each in
/// its formulation list's order (a fixed order for ties, as `raycheck advise` breaks them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct IntersectConfig {
    /// Sphere formulation.
    pub sphere: SphereMethod,
    /// Triangle formulation.
    pub triangle: TriangleMethod,
    /// Plane formulation.
    pub plane: PlaneMethod,
    /// Disc formulation.
    pub disc: DiscMethod,
    /// Quadric formulation.
    pub quadric: QuadricMethod,
    /// Box formulation (boxes as primitives; the BVH always uses robust slabs).
    pub boxes: BoxMethod,
}

impl IntersectConfig {
    /// This configuration with formulation `f` for its kind of primitive.
    #[must_use]
    pub fn with(mut self, f: Formulation) -> Self {
        match f {
            Formulation::Sphere(m) => self.sphere = m,
            Formulation::Plane(m) => self.plane = m,
            Formulation::Disc(m) => self.disc = m,
            Formulation::Triangle(m) => self.triangle = m,
            Formulation::Quadric(m) => self.quadric = m,
            Formulation::Box(m) => self.boxes = m,
        }
        self
    }

    /// The default configuration with a scene's `[render] formulations` applied.
    #[must_use]
    pub fn for_scene(spec: &LoadedScene) -> Self {
        spec.render
            .formulations
            .iter()
            .fold(IntersectConfig::default(), |c, &f| c.with(f))
    }
}

impl Default for IntersectConfig {
    /// The sound, accurate choice per primitive: Haines spheres, watertight triangles (with the
    /// accurate plane `t`), point-normal planes and discs (accurate far from the origin),
    /// object-space quadrics (certified clip and bound), robust slabs.
    fn default() -> Self {
        IntersectConfig {
            sphere: SphereMethod::Haines,
            triangle: TriangleMethod::Watertight,
            plane: PlaneMethod::PointNormal,
            disc: DiscMethod::PointNormal,
            quadric: QuadricMethod::Object,
            boxes: BoxMethod::RobustSlabs,
        }
    }
}

/// One primitive and where it comes from.
#[derive(Clone, Debug)]
pub struct Prim<R: Real> {
    /// The primitive.
    pub shape: Shape<R>,
    /// Index of its `[[shapes]]` entry.
    pub shape_index: u32,
    /// Index within that entry (the triangle index of a mesh; 0 otherwise).
    pub prim_index: u32,
}

/// A scene hit: the primitive's hit and which primitive it was.
#[derive(Clone, Debug)]
pub struct SceneHit<R> {
    /// The hit.
    pub hit: Hit<R>,
    /// Flat primitive index.
    pub prim: PrimId,
}

/// The scene in precision `R`.
#[derive(Debug)]
pub struct Scene<R: Real> {
    /// Camera in `R`.
    pub camera: Camera<R>,
    /// Every primitive, shapes in file order, a mesh's triangles in file order.
    pub prims: Vec<Prim<R>>,
    /// For each `[[shapes]]` entry, its range in `prims` (empty if all its triangles were
    /// degenerate).
    pub shape_prims: Vec<Range<u32>>,
    /// Formulations in use.
    pub config: IntersectConfig,
    /// Primitives without bounds (planes), tested on every ray.
    unbounded: Vec<PrimId>,
    /// Bounded primitives, in BVH order of `bvh`'s primitive indices.
    bounded: Vec<PrimId>,
    /// The BVH over `bounded`, in `R`'s BVH scalar ([`Real::BVH_SCALAR`]).
    bvh: SceneBvh<R>,
    /// Warnings from building in `R` (triangles degenerate after rounding).
    pub warnings: Vec<String>,
    /// Materials in file order (indexed by [`super::ShapeSpec::material`]).
    pub materials: Vec<Material>,
    /// For each `[[shapes]]` entry, the index of its material in `materials`.
    pub shape_materials: Vec<usize>,
    /// Lights in file order, in `R`.
    pub lights: Vec<Light<R>>,
    /// Indices into `lights` of the area lights, in file order (what light sampling picks from).
    area_lights: Vec<usize>,
    /// For each `[[shapes]]` entry, the index into `lights` of the first area light on it.
    shape_emitter: Vec<Option<usize>>,
    /// Ambient light for Whitted renders.
    pub ambient: Option<DVec3>,
    /// Deliberate defects of the Whitted integrator (tests only).
    #[doc(hidden)]
    pub whitted_defects: WhittedDefects,
}

impl<R: Real> Scene<R> {
    /// Builds the scene in `R`: primitives from the `f64` description rounded to `R`, the BVH.
    #[must_use]
    pub fn build(spec: &LoadedScene, config: IntersectConfig) -> Self {
        let v = |a: [f64; 3]| Vec3::<R>::from_f64(a);
        let mut prims = Vec::new();
        let mut shape_prims = Vec::new();
        let mut warnings = Vec::new();
        for (si, s) in spec.shapes.iter().enumerate() {
            let start = prims.len() as u32;
            let si = si as u32;
            let mut push = |shape: Shape<R>, prim_index: u32| {
                prims.push(Prim {
                    shape,
                    shape_index: si,
                    prim_index,
                });
            };
            // The f64 description was validated; what can still fail is rounding to R (a
            // triangle collapsing, a normal underflowing), reported as a warning.
            let mut fail = |what: String| {
                warnings.push(format!(
                    "{}: shapes[{si}] ({}): {what} in {}; skipped",
                    spec.file.display(),
                    s.type_name,
                    R::NAME
                ));
            };
            match &s.geometry {
                Geometry::Sphere { center, radius } => {
                    match Sphere::new(v(*center), R::lit(*radius)) {
                        Ok(sp) => push(Shape::Sphere(sp), 0),
                        Err(e) => fail(e.to_string()),
                    }
                }
                Geometry::Plane { point, normal } => match Plane::new(&v(*point), &v(*normal)) {
                    Ok(p) => push(Shape::Plane(p), 0),
                    Err(e) => fail(e.to_string()),
                },
                Geometry::Disc {
                    center,
                    normal,
                    radius,
                } => match Disc::new(v(*center), &v(*normal), R::lit(*radius)) {
                    Ok(d) => push(Shape::Disc(d), 0),
                    Err(e) => fail(e.to_string()),
                },
                Geometry::Triangles(tris) if R::EXACT_F64_PRODUCTS => {
                    // The vertices are the f64 values themselves in R. Which triangles are kept
                    // is decided first, in parallel, mostly in f64 (`degenerate_from_f64`: the
                    // same answer as `Triangle::new` in R, without the MPFR edges and cross
                    // product, the larger part of making an MPFR triangle); R decides where f64
                    // cannot. The kept ones are then made in parallel straight into `prims`
                    // (an indexed `par_extend` writes each in its place, in file order), each
                    // as `Triangle::new` would have returned it.
                    let kept: Vec<u32> = (0..tris.len() as u32)
                        .into_par_iter()
                        .filter(|&j| {
                            let t = &tris[j as usize];
                            match Triangle::<R>::degenerate_from_f64(t) {
                                Some(degenerate) => !degenerate,
                                None => Triangle::new(v(t[0]), v(t[1]), v(t[2])).is_ok(),
                            }
                        })
                        .collect();
                    prims.par_extend(kept.par_iter().map(|&j| {
                        let t = &tris[j as usize];
                        Prim {
                            shape: Shape::Triangle(Triangle::from_vertices([
                                v(t[0]),
                                v(t[1]),
                                v(t[2]),
                            ])),
                            shape_index: si,
                            prim_index: j,
                        }
                    }));
                    let degenerate = tris.len() - kept.len();
                    if degenerate > 0 {
                        fail(format!(
                            "{degenerate} triangle(s) of {} degenerate",
                            tris.len()
                        ));
                    }
                }
                Geometry::Triangles(tris) => {
                    // Rounded and checked in parallel (on the current rayon pool), a chunk at a
                    // time so that only one chunk is ever held twice; kept in file order.
                    const CHUNK: usize = 1 << 14;
                    let mut degenerate = 0;
                    for (c, chunk) in tris.chunks(CHUNK).enumerate() {
                        let built: Vec<Option<Triangle<R>>> = chunk
                            .par_iter()
                            .map(|t| Triangle::new(v(t[0]), v(t[1]), v(t[2])).ok())
                            .collect();
                        for (j, tri) in built.into_iter().enumerate() {
                            match tri {
                                Some(tri) => push(Shape::Triangle(tri), (c * CHUNK + j) as u32),
                                None => degenerate += 1,
                            }
                        }
                    }
                    if degenerate > 0 {
                        fail(format!(
                            "{degenerate} triangle(s) of {} degenerate",
                            tris.len()
                        ));
                    }
                }
                Geometry::Box { min, max } => match Aabb::new(v(*min), v(*max)) {
                    Ok(b) => push(Shape::Box(b), 0),
                    Err(e) => fail(e.to_string()),
                },
                Geometry::Quadric {
                    coefficients,
                    origin,
                    min,
                    max,
                } => {
                    let bounds = Aabb::new(v(*min), v(*max));
                    let quadric = |b| Quadric::with_origin(coefficients.map(R::lit), v(*origin), b);
                    match bounds.and_then(quadric) {
                        Ok(q) => push(Shape::Quadric(Box::new(q)), 0),
                        Err(e) => fail(e.to_string()),
                    }
                }
            }
            shape_prims.push(start..prims.len() as u32);
        }
        let (bounded, unbounded): (Vec<PrimId>, Vec<PrimId>) = (0..prims.len() as PrimId)
            .partition(|&i| !matches!(prims[i as usize].shape, Shape::Plane(_)));
        // A triangle's f64 vertices from the description, when they are its vertices in R
        // exactly (`Real::EXACT_F64_PRODUCTS`): its BVH box is rounded from them (see
        // `SceneBvh::build`).
        let f64_vertices = |p: &Prim<R>| -> Option<[[f64; 3]; 3]> {
            if !R::EXACT_F64_PRODUCTS {
                return None;
            }
            match (&p.shape, &spec.shapes[p.shape_index as usize].geometry) {
                (Shape::Triangle(_), Geometry::Triangles(tris)) => {
                    Some(tris[p.prim_index as usize])
                }
                _ => None,
            }
        };
        let bvh = SceneBvh::build(&prims, &bounded, f64_vertices);
        let lights = build_lights::<R>(spec);
        let area_lights: Vec<usize> = (0..lights.len())
            .filter(|&i| matches!(lights[i], Light::Area(_)))
            .collect();
        // The first area light on a shape is the one its emission comes from.
        let mut shape_emitter = vec![None; spec.shapes.len()];
        for &i in area_lights.iter().rev() {
            if let Light::Area(a) = &lights[i] {
                shape_emitter[a.shape] = Some(i);
            }
        }
        Scene {
            camera: Camera::new(&spec.camera),
            prims,
            shape_prims,
            config,
            unbounded,
            bounded,
            bvh,
            warnings,
            materials: spec.materials.iter().map(|(_, m)| m.clone()).collect(),
            shape_materials: spec.shapes.iter().map(|s| s.material).collect(),
            lights,
            area_lights,
            shape_emitter,
            ambient: spec.ambient.map(DVec3::from_array),
            whitted_defects: spec.render.whitted_defects,
        }
    }

    /// The material of primitive `prim`.
    #[must_use]
    pub fn material(&self, prim: PrimId) -> &Material {
        let shape = self.prims[prim as usize].shape_index as usize;
        &self.materials[self.shape_materials[shape]]
    }

    /// The first area light on `[[shapes]]` entry `shape`, if it emits.
    #[must_use]
    pub fn emitter_of(&self, shape: u32) -> Option<&AreaLight<R>> {
        match self.shape_emitter.get(shape as usize).copied().flatten() {
            Some(i) => match &self.lights[i] {
                Light::Area(a) => Some(a),
                _ => None,
            },
            None => None,
        }
    }

    /// The radiance `[[shapes]]` entry `shape` emits (its first area light's), if any.
    #[must_use]
    pub fn emission(&self, shape: u32) -> Option<DVec3> {
        self.emitter_of(shape).map(|a| a.radiance)
    }

    /// The number of area lights.
    #[must_use]
    pub fn area_light_count(&self) -> usize {
        self.area_lights.len()
    }

    /// The `k`-th area light in file order.
    ///
    /// # Panics
    /// When `k >= self.area_light_count()`.
    #[must_use]
    pub fn area_light(&self, k: usize) -> &AreaLight<R> {
        match &self.lights[self.area_lights[k]] {
            Light::Area(a) => a,
            _ => unreachable!("area_lights indexes area lights only"),
        }
    }

    /// The formulation used for primitive `p`.
    #[must_use]
    pub fn formulation(&self, p: &Shape<R>) -> Formulation {
        match p {
            Shape::Sphere(_) => Formulation::Sphere(self.config.sphere),
            Shape::Plane(_) => Formulation::Plane(self.config.plane),
            Shape::Disc(_) => Formulation::Disc(self.config.disc),
            Shape::Triangle(_) => Formulation::Triangle(self.config.triangle),
            Shape::Quadric(_) => Formulation::Quadric(self.config.quadric),
            Shape::Box(_) => Formulation::Box(self.config.boxes),
        }
    }

    /// Intersects one primitive.
    #[must_use]
    pub fn intersect_prim(
        &self,
        prim: PrimId,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
    ) -> Option<Hit<R>> {
        let s = &self.prims[prim as usize].shape;
        s.intersect(self.formulation(s), ray, t_min, t_max)
    }

    /// [`Scene::intersect_prim`] inside the native BVH's traversal, which has checked the ray
    /// (`Bvh::traverse_in` returns for an invalid one): [`Shape::intersect_valid_ray`].
    #[inline]
    fn intersect_prim_in_traversal(
        &self,
        prim: PrimId,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
    ) -> Option<Hit<R>> {
        let s = &self.prims[prim as usize].shape;
        s.intersect_valid_ray(self.formulation(s), ray, t_min, t_max)
    }

    /// The nearest hit in `(t_min, t_max)`, ignoring primitive `skip`.
    #[must_use]
    pub fn closest(
        &self,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        skip: Option<PrimId>,
    ) -> Option<SceneHit<R>> {
        if R::CERTIFIED {
            return self.closest_certified(ray, t_min, t_max, skip);
        }
        let mut best: Option<SceneHit<R>> = None;
        let mut t_best = t_max.clone();
        for &p in &self.unbounded {
            if Some(p) == skip {
                continue;
            }
            if let Some(h) = self.intersect_prim(p, ray, t_min, &t_best) {
                t_best = h.t.clone();
                best = Some(SceneHit { hit: h, prim: p });
            }
        }
        // A hardware precision calls its own BVH's closest-hit query directly: through the
        // generic visitor below the compiler stops inlining the primitive test into the
        // traversal loop (measured +5 % instructions on an f32 Cornell render).
        if let SceneBvh::Native(bvh) = &self.bvh {
            let found = bvh.closest_hit(ray, t_min, &t_best, |i, t_far| {
                let p = self.bounded[i as usize];
                if Some(p) == skip {
                    return None;
                }
                self.intersect_prim_in_traversal(p, ray, t_min, t_far)
                    .map(|h| (h.t.clone(), (p, h)))
            });
            if let Some((_, (p, h))) = found {
                best = Some(SceneHit { hit: h, prim: p });
            }
            return best;
        }
        let start = t_best.clone();
        // Ties go to the lower BVH index, as in [`Bvh::closest_hit`].
        let mut ties = LowerIndexTies::default();
        self.bvh.visit(ray, t_min, &start, |i| {
            let p = self.bounded[i as usize];
            if Some(p) == skip {
                return None;
            }
            let h = self.intersect_prim(p, ray, t_min, &ties.far(i, &t_best))?;
            if !ties.take(i, &h.t, t_min, &t_best) {
                return None;
            }
            t_best = h.t.clone();
            best = Some(SceneHit { hit: h, prim: p });
            Some(t_best.clone())
        });
        best
    }

    /// [`Scene::closest`] for a certified precision ([`Real::CERTIFIED`]): which primitive is
    /// closest is decided exactly, ties by the lower primitive index
    /// ([`crate::shapes::certified::closer`]; candidates tested in
    /// [`crate::shapes::certified::reach`] of the best so far).
    fn closest_certified(
        &self,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        skip: Option<PrimId>,
    ) -> Option<SceneHit<R>> {
        use crate::shapes::certified::{closer, hit_at, reach};
        // The best so far as (primitive, certified t): the hit record is built once, for the
        // primitive kept, not for every candidate that was closer for a while.
        let mut best: Option<(PrimId, R)> = None;
        // The ray checked and widened once for all candidates.
        let query = Query::new(ray, t_min);
        let exact = |i: PrimId| {
            self.prims[i as usize]
                .shape
                .exact_hit(ray, t_min, t_max)
                .map(|h| h.t)
        };
        let consider = |p: PrimId, best: &mut Option<(PrimId, R)>| -> bool {
            if Some(p) == skip {
                return false;
            }
            let range = reach(best.as_ref().map(|b| &b.1), t_max);
            let Some(t) = query.nearest_t(&self.prims[p as usize].shape, &range) else {
                return false;
            };
            let is_closer = match best {
                None => true,
                Some((q, tb)) => closer((p, &t), (*q, tb), exact),
            };
            if is_closer {
                *best = Some((p, t));
            }
            is_closer
        };
        for &p in &self.unbounded {
            consider(p, &mut best);
        }
        let start = reach(best.as_ref().map(|b| &b.1), t_max);
        self.bvh.visit(ray, t_min, &start, |i| {
            let p = self.bounded[i as usize];
            consider(p, &mut best).then(|| reach(best.as_ref().map(|b| &b.1), t_max))
        });
        let (prim, t) = best?;
        let hit = hit_at(&self.prims[prim as usize].shape, ray, t)?;
        Some(SceneHit { hit, prim })
    }

    /// True when anything blocks the ray in `(t_min, t_max)` (ignoring `skip`); stops at the
    /// first occluder found.
    #[must_use]
    pub fn occluded(&self, ray: &Ray<R>, t_min: &R, t_max: &R, skip: Option<PrimId>) -> bool {
        // For a certified precision the ray is prepared once for all its candidates, and each
        // asks for the certified decision alone, with no `t` and no hit record
        // ([`crate::shapes::certified::hits`]).
        let query = R::CERTIFIED.then(|| Query::new(ray, t_min));
        // `in_traversal`: inside the native BVH's traversal, which has checked the ray.
        let blocks = |p: PrimId, in_traversal: bool| {
            Some(p) != skip
                && match &query {
                    Some(q) => q.hits(&self.prims[p as usize].shape, t_max),
                    None if in_traversal => self
                        .intersect_prim_in_traversal(p, ray, t_min, t_max)
                        .is_some(),
                    None => self.intersect_prim(p, ray, t_min, t_max).is_some(),
                }
        };
        for &p in &self.unbounded {
            if blocks(p, false) {
                return true;
            }
        }
        // Directly for a hardware precision, as in `closest`.
        if let SceneBvh::Native(bvh) = &self.bvh {
            return bvh
                .any_hit(ray, t_min, t_max, |i, _| {
                    blocks(self.bounded[i as usize], true)
                })
                .is_some();
        }
        self.bvh
            .any(ray, t_min, t_max, |i| {
                blocks(self.bounded[i as usize], false)
            })
            .is_some()
    }

    /// The `[[shapes]]` index and within-shape index of a primitive.
    #[must_use]
    pub fn origin_of(&self, prim: PrimId) -> (u32, u32) {
        let p = &self.prims[prim as usize];
        (p.shape_index, p.prim_index)
    }

    /// Number of primitives in the BVH (all but planes).
    #[must_use]
    pub fn bounded_count(&self) -> usize {
        self.bounded.len()
    }
}
