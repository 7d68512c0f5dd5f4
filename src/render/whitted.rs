//! The seed's recursive ray tracer (slide 20: Trace / Shade / ShadowTrace).
//!
//! Shade = emitted radiance (area lights seen directly) + ambient·albedo (when the scene asks for
//! it) + for each light the unoccluded BRDF·cosθ contribution — point lights `I·cosθ/r²`,
//! directional lights `E·cosθ`, area lights by `samples` shadow rays to uniform points on the
//! emitter — + mirror reflection, + Fresnel-weighted reflection and Snell refraction for glass, to
//! `max_depth` bounces. BRDFs follow Mitsuba 3's radiometry ([`super::bsdf::brdf`]): diffuse
//! `albedo/π`; Phong adds a normalised lobe `specular·(n+2)/(2π)·cosⁿα` around the mirror
//! direction, Blinn–Phong `specular·(n+2)(n+4)/(8π(2^(−n/2)+n))·(n̂·ĥ)ⁿ` around the normal.
//! Glass carries no `η²` radiance scaling (on closed dielectrics with camera and lights outside
//! the factors cancel on every path that reaches a light).
//!
//! Every ray it casts is made in the render's precision `R`: reflected and refracted directions
//! (Snell and total internal reflection in `R`, [`crate::geometry::optics`]), spawn points, shadow
//! targets and emitter sample points; the side tests that decide whether a ray is cast are `R`
//! comparisons. Only the random numbers, the Fresnel weight and the radiance sums are `f64`.

use glam::DVec3;
use rand::Rng;

use crate::geometry::{reflect, refract, Ray, Refraction, Vec3};
use crate::offset::{OffsetStrategy, Spawn};
use crate::real::Real;
use crate::scene::{LightSpec, Material, Scene, SceneHit};
use crate::shapes::Shape;

use super::bsdf::brdf;
use super::sampling::{pixel_rng, sample_emitter};
use super::{Counters, Integrator, RenderOptions};

/// The Whitted integrator.
pub struct Whitted {
    max_depth: u32,
    offset: OffsetStrategy,
    spp: u32,
    seed: u64,
}

impl Whitted {
    /// From the render options.
    #[must_use]
    pub fn new(o: &RenderOptions) -> Self {
        Whitted {
            max_depth: o.max_depth,
            offset: o.offset,
            spp: o.spp.max(1),
            seed: o.seed,
        }
    }
}

fn dv<R: Real>(v: &Vec3<R>) -> DVec3 {
    DVec3::new(v.x.to_f64(), v.y.to_f64(), v.z.to_f64())
}

/// The unit direction and squared length of a segment made in `R`, for radiometry (`f64`).
pub(crate) fn unit_and_r2<R: Real>(to: &Vec3<R>) -> (DVec3, f64) {
    let to = dv(to);
    let r2 = to.length_squared();
    (to / r2.sqrt(), r2)
}

/// The unit direction towards a directional light (against its direction of travel), in `R`.
pub(crate) fn light_direction<R: Real>(direction: &[f64; 3]) -> Vec3<R> {
    (-Vec3::<R>::from_f64(*direction)).normalize()
}

/// The radiance an area light on `shape` emits, if it is one.
pub(crate) fn emitted<R: Real>(scene: &Scene<R>, shape: u32) -> Option<DVec3> {
    scene.spec.lights.iter().find_map(|l| match l {
        LightSpec::Area {
            shape: s, radiance, ..
        } if *s == shape as usize => Some(DVec3::from_array(*radiance)),
        _ => None,
    })
}

/// Casts a shadow ray from the hit `from`, counting it and whether it hit its own primitive
/// spuriously; true when the target is visible.
///
/// A hit on the primitive the ray starts on is counted as self-intersection ("acne") only where
/// exact geometry rules every such hit out: a ray leaving a plane, disc or triangle cannot meet it
/// again, nor can a ray leaving a sphere or box outwards (they are convex). Rays into a sphere or
/// box and rays leaving a quadric (possibly non-convex: the inside of an open cylinder shadows
/// itself) may legitimately hit their own primitive and are not counted.
pub(crate) fn visible<R: Real>(
    scene: &Scene<R>,
    sp: &Spawn<R>,
    from: &SceneHit<R>,
    counters: &Counters,
) -> bool {
    let own = &scene.prims[from.prim as usize].shape;
    let must_miss_itself = match own {
        Shape::Plane(_) | Shape::Disc(_) | Shape::Triangle(_) => true,
        Shape::Sphere(_) | Shape::Box(_) => from.hit.n.dot(&sp.ray.d) > R::zero(),
        Shape::Quadric(_) => false,
    };
    let self_hit = must_miss_itself
        && sp.skip.is_none()
        && scene
            .intersect_prim(from.prim, &sp.ray, &sp.t_min, &sp.t_max)
            .is_some();
    counters.shadow(self_hit);
    !scene.occluded(&sp.ray, &sp.t_min, &sp.t_max, sp.skip)
}

/// Unpolarised Fresnel reflectance of a smooth dielectric, from the cosines of the incidence and
/// transmission angles (`cos_i` from the medium of index `eta_i`, `cos_t` into `eta_t`):
/// `½(r_s² + r_p²)`. A weight (radiometry), so `f64`; the cosines come from the geometry in `R`.
#[must_use]
pub(crate) fn fresnel_reflectance(cos_i: f64, cos_t: f64, eta_i: f64, eta_t: f64) -> f64 {
    let rs = (eta_i * cos_i - eta_t * cos_t) / (eta_i * cos_i + eta_t * cos_t);
    let rp = (eta_t * cos_i - eta_i * cos_t) / (eta_t * cos_i + eta_i * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The Fresnel weight of a refraction computed in `R`: 1 under total internal reflection (decided
/// in `R` by [`refract`]), else [`fresnel_reflectance`] of its cosines.
#[must_use]
pub(crate) fn fresnel_weight<R: Real>(r: &Refraction<R>, eta_i: f64, eta_t: f64) -> f64 {
    match r {
        Refraction::TotalInternal { .. } => 1.0,
        Refraction::Transmitted { cos_i, cos_t, .. } => {
            fresnel_reflectance(cos_i.to_f64(), cos_t.to_f64(), eta_i, eta_t)
        }
    }
}

impl Whitted {
    fn trace<R: Real>(
        &self,
        scene: &Scene<R>,
        sp: &Spawn<R>,
        depth: u32,
        rng: &mut impl Rng,
        counters: &Counters,
    ) -> DVec3 {
        let Some(sh) = scene.closest(&sp.ray, &sp.t_min, &sp.t_max, sp.skip) else {
            return DVec3::ZERO;
        };
        let (shape, _) = scene.origin_of(sh.prim);
        let d = &sp.ray.d;
        let front = sh.hit.n.dot(d) < R::zero();
        // The normal on the side the ray arrives from.
        let n = if front { sh.hit.n.clone() } else { -&sh.hit.n };
        let mut l = DVec3::ZERO;
        if front {
            if let Some(le) = emitted(scene, shape) {
                l += le;
            }
        }
        let material = &scene.spec.materials[scene.spec.shapes[shape as usize].material].1;
        match material {
            Material::Diffuse { albedo }
            | Material::Phong { albedo, .. }
            | Material::BlinnPhong { albedo, .. } => {
                l += self.direct(scene, &sh, &n, d, material, rng, counters);
                if let Some(a) = scene.spec.ambient {
                    l += DVec3::from_array(*albedo) * DVec3::from_array(a);
                }
            }
            Material::Mirror { reflectance } => {
                if depth < self.max_depth {
                    let r = reflect(d, &n).normalize();
                    let next = self.offset.spawn(&sh.hit, sh.prim, &r);
                    counters.secondary();
                    l += DVec3::from_array(*reflectance)
                        * self.trace(scene, &next, depth + 1, rng, counters);
                }
            }
            Material::Glass { ior } => {
                if depth < self.max_depth {
                    // Entering when the ray meets the outward normal's front side. Snell (and
                    // whether the ray is totally reflected) in R; only the Fresnel weight is f64.
                    let (eta_i, eta_t) = if front { (1.0, *ior) } else { (*ior, 1.0) };
                    let eta = R::lit(eta_i) / R::lit(eta_t);
                    let refr = refract(d, &n, &eta);
                    let f = if scene.spec.render.whitted_defects.fresnel_constant {
                        // Test-only defect: the normal-incidence reflectance at every angle.
                        match refr {
                            Refraction::TotalInternal { .. } => 1.0,
                            Refraction::Transmitted { .. } => {
                                ((eta_t - eta_i) / (eta_t + eta_i)).powi(2)
                            }
                        }
                    } else {
                        fresnel_weight(&refr, eta_i, eta_t)
                    };
                    let r = reflect(d, &n).normalize();
                    let next = self.offset.spawn(&sh.hit, sh.prim, &r);
                    counters.secondary();
                    l += f * self.trace(scene, &next, depth + 1, rng, counters);
                    if let Refraction::Transmitted { dir, .. } = refr {
                        let next = self.offset.spawn(&sh.hit, sh.prim, &dir);
                        counters.secondary();
                        l += (1.0 - f) * self.trace(scene, &next, depth + 1, rng, counters);
                    }
                }
            }
        }
        l
    }

    /// Direct light at a diffuse, Phong or Blinn–Phong point: every light, with shadow rays.
    #[allow(clippy::too_many_arguments)]
    fn direct<R: Real>(
        &self,
        scene: &Scene<R>,
        sh: &SceneHit<R>,
        n: &Vec3<R>,
        d: &Vec3<R>,
        material: &Material,
        rng: &mut impl Rng,
        counters: &Counters,
    ) -> DVec3 {
        let nd = dv(n);
        let wo = -dv(d);
        // BRDF for the unit light direction wi (f64: radiometry only).
        let brdf = |wi: DVec3| -> DVec3 { brdf(material, nd, wo, wi) };
        // Test-only defect: every light visible (the shadow ray is neither cast nor counted).
        let no_shadows = scene.spec.render.whitted_defects.no_shadows;
        let unoccluded = |sp: &Spawn<R>| no_shadows || visible(scene, sp, sh, counters);
        let mut l = DVec3::ZERO;
        for light in &scene.spec.lights {
            match light {
                LightSpec::Point {
                    position,
                    intensity,
                } => {
                    // The segment to the light and whether the light is above the surface are
                    // geometry (R); its length and cosine are radiometry (f64).
                    let target = Vec3::<R>::from_f64(*position);
                    let to = &target - &sh.hit.p;
                    if n.dot(&to) <= R::zero() {
                        continue;
                    }
                    let (wi, r2) = unit_and_r2(&to);
                    let cos = nd.dot(wi).max(0.0);
                    let sp = self.offset.spawn_to(&sh.hit, sh.prim, &target);
                    if unoccluded(&sp) {
                        l += brdf(wi) * DVec3::from_array(*intensity) * cos / r2;
                    }
                }
                LightSpec::Directional {
                    direction,
                    irradiance,
                } => {
                    let w = light_direction::<R>(direction);
                    if n.dot(&w) <= R::zero() {
                        continue;
                    }
                    let wi = dv(&w);
                    let cos = nd.dot(wi).max(0.0);
                    let sp = self.offset.spawn(&sh.hit, sh.prim, &w);
                    if unoccluded(&sp) {
                        l += brdf(wi) * DVec3::from_array(*irradiance) * cos;
                    }
                }
                LightSpec::Area {
                    shape,
                    radiance,
                    samples,
                } => {
                    if scene.origin_of(sh.prim).0 as usize == *shape {
                        continue;
                    }
                    let mut sum = DVec3::ZERO;
                    for _ in 0..*samples {
                        // Sample point, segment and both side tests in R.
                        let s = sample_emitter(scene, *shape, rng);
                        let to = &s.p - &sh.hit.p;
                        if n.dot(&to) <= R::zero() || s.n.dot(&to) >= R::zero() {
                            continue;
                        }
                        let (wi, r2) = unit_and_r2(&to);
                        let cos_s = nd.dot(wi).max(0.0);
                        let cos_l = (-dv(&s.n).dot(wi)).max(0.0);
                        let sp = self.offset.spawn_to(&sh.hit, sh.prim, &s.p);
                        if unoccluded(&sp) {
                            sum += brdf(wi) * cos_s * cos_l / (r2 * s.pdf_area);
                        }
                    }
                    l += DVec3::from_array(*radiance) * sum / f64::from(*samples);
                }
            }
        }
        l
    }
}

impl<R: Real> Integrator<R> for Whitted {
    fn channels(&self) -> Vec<&'static str> {
        vec!["R", "G", "B"]
    }

    fn pixel(&self, scene: &Scene<R>, x: u32, y: u32, counters: &Counters) -> Vec<f64> {
        let mut sum = DVec3::ZERO;
        for s in 0..self.spp {
            let mut rng = pixel_rng(self.seed, x, y, s);
            // One sample: the pixel centre exactly; more: uniform jitter within the pixel.
            let (jx, jy) = if self.spp == 1 {
                (0.5, 0.5)
            } else {
                (rng.random::<f64>(), rng.random::<f64>())
            };
            let ray: Ray<R> = scene.camera.ray(f64::from(x) + jx, f64::from(y) + jy);
            counters.primary();
            let sp = Spawn {
                ray,
                t_min: R::zero(),
                t_max: R::infinity(),
                skip: None,
            };
            sum += self.trace(scene, &sp, 0, &mut rng, counters);
        }
        let c = sum / f64::from(self.spp);
        vec![c.x, c.y, c.z]
    }
}
