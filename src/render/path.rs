//! Mitsuba 3's `direct` and `path` integrators, re-implemented on raycheck's generic geometry.
//!
//! The semantics follow Mitsuba's `path` (and `direct`, which behaves as `path` with
//! `max_depth = 2` and no Russian roulette):
//! - `max_depth` counts path vertices: 1 shows emitters seen directly, 2 adds direct light,
//!   unlimited by default (Mitsuba's −1);
//! - at every vertex with a smooth BSDF, next-event estimation: each point/directional light
//!   deterministically (a delta light cannot be hit, so it needs no MIS), plus one area light
//!   chosen uniformly and one point sampled uniformly by area on it, weighted by the power
//!   heuristic against BSDF sampling; emitters hit by BSDF-sampled rays get the complementary
//!   weight (weight 1 after a delta lobe);
//! - Russian roulette once the depth exceeds 5: continue with `q = min(max(throughput)·η², 0.95)`;
//! - one-sided emitters and one-sided diffuse/mirror BSDFs, the dielectric's `η_ti²` radiance
//!   scaling — see [`super::bsdf`].
//!
//! Geometry in the render's precision `R`: the sampled directions (mirror, Snell refraction and
//! total internal reflection, the cosine-weighted frame), spawn points, shadow targets and emitter
//! sample points, and the side tests that decide whether a ray is cast. Random numbers, BSDF
//! values, densities, MIS weights and radiance sums are `f64`.
//!
//! Pixel sampling: with one sample per pixel the ray goes through the exact pixel centre (so scenes
//! lit only by delta lights render deterministically); with more, positions are uniform in the
//! pixel (Mitsuba's `independent` sampler with a `box` filter). The integrator also returns the
//! per-pixel variance of the mean, for Mitsuba-style Z-tests.

use glam::DVec3;
use rand::Rng;

use crate::geometry::{Ray, Vec3};
use crate::offset::{OffsetStrategy, Spawn};
use crate::real::Real;
use crate::scene::{Geometry, LightSpec, Scene, SceneHit};

use super::bsdf::{eval, is_smooth, sample};
use super::sampling::{pixel_rng, sample_emitter};
use super::whitted::{emitted, light_direction, unit_and_r2, visible};
use super::{Counters, Integrator, RenderOptions};

/// Mitsuba's default `rr_depth`.
pub const RR_DEPTH: u32 = 5;

/// The `path` (or, with `direct = true`, the `direct`) integrator.
pub struct PathTracer {
    max_depth: u32,
    offset: OffsetStrategy,
    spp: u32,
    seed: u64,
    direct: bool,
}

impl PathTracer {
    /// `path` with the given options (`max_depth = u32::MAX` is unlimited).
    #[must_use]
    pub fn path(o: &RenderOptions) -> Self {
        PathTracer {
            max_depth: o.max_depth,
            offset: o.offset,
            spp: o.spp.max(1),
            seed: o.seed,
            direct: false,
        }
    }
    /// `direct`: `path` with `max_depth = 2` and no Russian roulette.
    #[must_use]
    pub fn direct(o: &RenderOptions) -> Self {
        PathTracer {
            max_depth: 2,
            direct: true,
            ..Self::path(o)
        }
    }
}

fn dv<R: Real>(v: &Vec3<R>) -> DVec3 {
    DVec3::new(v.x.to_f64(), v.y.to_f64(), v.z.to_f64())
}

/// Power heuristic (β = 2), 0 when not finite (as Mitsuba's `mis_weight`).
fn mis(a: f64, b: f64) -> f64 {
    let (a2, b2) = (a * a, b * b);
    let w = a2 / (a2 + b2);
    if w.is_finite() {
        w
    } else {
        0.0
    }
}

/// Total area of an emitter shape (spheres, discs, triangle meshes).
fn emitter_area(g: &Geometry) -> f64 {
    match g {
        Geometry::Sphere { radius, .. } => 4.0 * std::f64::consts::PI * radius * radius,
        Geometry::Disc { radius, .. } => std::f64::consts::PI * radius * radius,
        Geometry::Triangles(t) => t
            .iter()
            .map(|[a, b, c]| {
                let (a, b, c) = (
                    DVec3::from_array(*a),
                    DVec3::from_array(*b),
                    DVec3::from_array(*c),
                );
                (b - a).cross(c - a).length() * 0.5
            })
            .sum(),
        _ => 0.0,
    }
}

/// The area lights of the scene: `(shape index, radiance)`.
fn area_lights<R: Real>(scene: &Scene<R>) -> Vec<(usize, DVec3)> {
    scene
        .spec
        .lights
        .iter()
        .filter_map(|l| match l {
            LightSpec::Area {
                shape, radiance, ..
            } => Some((*shape, DVec3::from_array(*radiance))),
            _ => None,
        })
        .collect()
}

impl PathTracer {
    /// The solid-angle density with which light sampling from `p` would pick the point `q`
    /// (normal `nq`) on area light `shape`: selection `1/N` times `pdf_A·r²/|cos θ_l|`.
    fn light_pdf<R: Real>(
        scene: &Scene<R>,
        shape: usize,
        n_area: usize,
        p: DVec3,
        q: DVec3,
        nq: DVec3,
    ) -> f64 {
        let area = emitter_area(&scene.spec.shapes[shape].geometry);
        let to = q - p;
        let r2 = to.length_squared();
        let cos_l = nq.dot(-to / r2.sqrt()).abs();
        if area <= 0.0 || cos_l <= 0.0 {
            return 0.0;
        }
        r2 / (cos_l * area * n_area as f64)
    }

    /// One path from a camera ray; returns its radiance estimate.
    fn li<R: Real>(
        &self,
        scene: &Scene<R>,
        camera: Ray<R>,
        rng: &mut impl Rng,
        c: &Counters,
    ) -> DVec3 {
        let areas = area_lights(scene);
        let mut sp = Spawn {
            ray: camera,
            t_min: R::zero(),
            t_max: R::infinity(),
            skip: None,
        };
        let Some(mut sh) = scene.closest(&sp.ray, &sp.t_min, &sp.t_max, sp.skip) else {
            return DVec3::ZERO;
        };
        let mut result = DVec3::ZERO;
        let mut throughput = DVec3::ONE;
        let mut eta = 1.0;
        let mut depth = 1u32;
        // Directly visible emitter (front side only).
        result += self.emission(scene, &sh, &sp.ray.d).unwrap_or(DVec3::ZERO);
        while depth < self.max_depth {
            let shape = scene.origin_of(sh.prim).0 as usize;
            let material = &scene.spec.materials[scene.spec.shapes[shape].material].1;
            // The vertex's geometry in R; f64 copies for the radiometry.
            let wo_r = -sp.ray.d.normalize();
            let n = dv(&sh.hit.n);
            let wo = dv(&wo_r);
            let p = dv(&sh.hit.p);
            if is_smooth(material) {
                result += throughput * self.next_event(scene, &sh, material, n, wo, &areas, rng, c);
            }
            let Some(bs) = sample(material, &sh.hit.n, &wo_r, rng) else {
                break;
            };
            throughput *= bs.weight;
            if throughput.max_element() <= 0.0 {
                break;
            }
            eta *= bs.eta;
            sp = self.offset.spawn(&sh.hit, sh.prim, &bs.wi);
            c.secondary();
            let Some(next) = scene.closest(&sp.ray, &sp.t_min, &sp.t_max, sp.skip) else {
                break;
            };
            // Emitter hit by the BSDF-sampled ray: MIS against light sampling.
            if let Some(le) = self.emission(scene, &next, &sp.ray.d) {
                let next_shape = scene.origin_of(next.prim).0 as usize;
                let w_mis = if bs.delta {
                    1.0
                } else {
                    let q = dv(&next.hit.p);
                    let pdf_l =
                        Self::light_pdf(scene, next_shape, areas.len(), p, q, dv(&next.hit.n));
                    mis(bs.pdf, pdf_l)
                };
                result += throughput * le * w_mis;
            }
            sh = next;
            depth += 1;
            if depth >= self.max_depth {
                break;
            }
            if !self.direct && depth > RR_DEPTH {
                let q = (throughput.max_element() * eta * eta).min(0.95);
                if rng.random::<f64>() >= q {
                    break;
                }
                throughput /= q;
            }
        }
        result
    }

    /// The radiance the hit shape emits towards the ray's origin, if it is an area light seen
    /// from its front side.
    fn emission<R: Real>(&self, scene: &Scene<R>, sh: &SceneHit<R>, d: &Vec3<R>) -> Option<DVec3> {
        let (shape, _) = scene.origin_of(sh.prim);
        let le = emitted(scene, shape)?;
        (sh.hit.n.dot(d) < R::zero()).then_some(le)
    }

    /// Next-event estimation at a smooth vertex: every delta light, plus one MIS-weighted sample
    /// of one uniformly chosen area light.
    #[allow(clippy::too_many_arguments)]
    fn next_event<R: Real>(
        &self,
        scene: &Scene<R>,
        sh: &SceneHit<R>,
        material: &crate::scene::Material,
        n: DVec3,
        wo: DVec3,
        areas: &[(usize, DVec3)],
        rng: &mut impl Rng,
        c: &Counters,
    ) -> DVec3 {
        let mut l = DVec3::ZERO;
        for light in &scene.spec.lights {
            match light {
                LightSpec::Point {
                    position,
                    intensity,
                } => {
                    // Segment to the light and the side test in R (the one-sided BSDF is zero
                    // below the surface); its direction and length in f64 for the BSDF.
                    let target = Vec3::<R>::from_f64(*position);
                    let to = &target - &sh.hit.p;
                    if sh.hit.n.dot(&to) <= R::zero() {
                        continue;
                    }
                    let (wi, r2) = unit_and_r2(&to);
                    let (f, _) = eval(material, n, wo, wi);
                    if f.max_element() <= 0.0 {
                        continue;
                    }
                    let sp = self.offset.spawn_to(&sh.hit, sh.prim, &target);
                    if visible(scene, &sp, sh, c) {
                        l += f * DVec3::from_array(*intensity) / r2;
                    }
                }
                LightSpec::Directional {
                    direction,
                    irradiance,
                } => {
                    let w = light_direction::<R>(direction);
                    if sh.hit.n.dot(&w) <= R::zero() {
                        continue;
                    }
                    let (f, _) = eval(material, n, wo, dv(&w));
                    if f.max_element() <= 0.0 {
                        continue;
                    }
                    let sp = self.offset.spawn(&sh.hit, sh.prim, &w);
                    if visible(scene, &sp, sh, c) {
                        l += f * DVec3::from_array(*irradiance);
                    }
                }
                LightSpec::Area { .. } => {}
            }
        }
        if areas.is_empty() {
            return l;
        }
        let k = rng.random_range(0..areas.len());
        let (shape, le) = areas[k];
        // The sample point and the emitter-side test in R; densities and BSDF in f64.
        let s = sample_emitter(scene, shape, rng);
        let to = &s.p - &sh.hit.p;
        if s.n.dot(&to) >= R::zero() || sh.hit.n.dot(&to) <= R::zero() {
            return l;
        }
        let (wi, r2) = unit_and_r2(&to);
        let cos_l = -dv(&s.n).dot(wi);
        if cos_l <= 0.0 {
            return l;
        }
        let (f, pdf_b) = eval(material, n, wo, wi);
        if f.max_element() <= 0.0 {
            return l;
        }
        let pdf_l = r2 / (cos_l * areas.len() as f64) * s.pdf_area;
        let sp = self.offset.spawn_to(&sh.hit, sh.prim, &s.p);
        if visible(scene, &sp, sh, c) {
            l += f * le / pdf_l * mis(pdf_l, pdf_b);
        }
        l
    }
}

impl<R: Real> Integrator<R> for PathTracer {
    fn channels(&self) -> Vec<&'static str> {
        vec!["R", "G", "B", "R.var", "G.var", "B.var"]
    }

    fn pixel(&self, scene: &Scene<R>, x: u32, y: u32, counters: &Counters) -> Vec<f64> {
        let mut sum = DVec3::ZERO;
        let mut sum2 = DVec3::ZERO;
        for s in 0..self.spp {
            let mut rng = pixel_rng(self.seed, x, y, s);
            let (jx, jy) = if self.spp == 1 {
                (0.5, 0.5)
            } else {
                (rng.random::<f64>(), rng.random::<f64>())
            };
            let ray: Ray<R> = scene.camera.ray(f64::from(x) + jx, f64::from(y) + jy);
            counters.primary();
            let v = self.li(scene, ray, &mut rng, counters);
            sum += v;
            sum2 += v * v;
        }
        let n = f64::from(self.spp);
        let mean = sum / n;
        // Variance of the mean: the unbiased sample variance divided by n (0 for one sample).
        let var = if self.spp > 1 {
            ((sum2 - sum * mean) / (n - 1.0)).max(DVec3::ZERO) / n
        } else {
            DVec3::ZERO
        };
        vec![mean.x, mean.y, mean.z, var.x, var.y, var.z]
    }
}
