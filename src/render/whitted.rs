//! The seed's recursive ray tracer (slide 20: Trace / Shade / ShadowTrace).
//!
//! Shade = emitted radiance (area lights seen directly) + ambient·albedo (when the scene asks for
//! it) + for each light the unoccluded BRDF·cosθ contribution — point lights `I·cosθ/r²`,
//! directional lights `E·cosθ`, area lights by `samples` shadow rays to uniform points on the
//! emitter — + mirror reflection, + Fresnel-weighted reflection and Snell refraction for glass, to
//! `max_depth` bounces. BRDFs follow Mitsuba 3's radiometry: diffuse `albedo/π`; Phong adds a
//! normalised lobe `specular·(n+2)/(2π)·cosⁿα` around the mirror direction.

use glam::DVec3;
use rand::Rng;

use crate::geometry::{Ray, Vec3};
use crate::offset::{OffsetStrategy, Spawn};
use crate::real::Real;
use crate::scene::{LightSpec, Material, Scene, SceneHit};
use crate::shapes::Shape;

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

/// The radiance an area light on `shape` emits, if it is one.
pub(crate) fn emitted<R: Real>(scene: &Scene<R>, shape: u32) -> Option<DVec3> {
    scene.spec.lights.iter().find_map(|l| match l {
        LightSpec::Area {
            shape: s, radiance, ..
        } if *s == shape as usize => Some(DVec3::from_array(*radiance)),
        _ => None,
    })
}

/// Reflection of `d` about the unit normal `n`: `d − 2(d·n)n`.
pub(crate) fn reflect<R: Real>(d: &Vec3<R>, n: &Vec3<R>) -> Vec3<R> {
    let k = R::lit(2.0) * d.dot(n);
    d - &n.scale(&k)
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

/// Unpolarised Fresnel reflectance of a smooth dielectric for incidence cosine `cos_i` from a
/// medium of index `eta_i` into `eta_t`; 1 under total internal reflection. Returns `(F, cos_t)`.
pub(crate) fn fresnel_dielectric(cos_i: f64, eta_i: f64, eta_t: f64) -> (f64, f64) {
    let eta = eta_i / eta_t;
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return (1.0, 0.0);
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta_i * cos_i - eta_t * cos_t) / (eta_i * cos_i + eta_t * cos_t);
    let rp = (eta_t * cos_i - eta_i * cos_t) / (eta_t * cos_i + eta_i * cos_t);
    (0.5 * (rs * rs + rp * rp), cos_t)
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
            Material::Diffuse { albedo } => {
                let kd = DVec3::from_array(*albedo);
                l += self.direct(scene, &sh, &n, d, kd, None, rng, counters);
                if let Some(a) = scene.spec.ambient {
                    l += kd * DVec3::from_array(a);
                }
            }
            Material::Phong {
                albedo,
                specular,
                exponent,
            } => {
                let kd = DVec3::from_array(*albedo);
                let ks = DVec3::from_array(*specular);
                l += self.direct(scene, &sh, &n, d, kd, Some((ks, *exponent)), rng, counters);
                if let Some(a) = scene.spec.ambient {
                    l += kd * DVec3::from_array(a);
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
                    // Entering when the ray meets the outward normal's front side.
                    let (eta_i, eta_t) = if front { (1.0, *ior) } else { (*ior, 1.0) };
                    let cos_i = -d.dot(&n).to_f64();
                    let (f, cos_t) = fresnel_dielectric(cos_i, eta_i, eta_t);
                    let r = reflect(d, &n).normalize();
                    let next = self.offset.spawn(&sh.hit, sh.prim, &r);
                    counters.secondary();
                    l += f * self.trace(scene, &next, depth + 1, rng, counters);
                    if f < 1.0 {
                        // Snell: t = η·d + (η·cos_i − cos_t)·n with η = η_i/η_t.
                        let eta = R::lit(eta_i / eta_t);
                        let k = eta.clone() * R::lit(cos_i) - R::lit(cos_t);
                        let t = (&d.scale(&eta) + &n.scale(&k)).normalize();
                        let next = self.offset.spawn(&sh.hit, sh.prim, &t);
                        counters.secondary();
                        l += (1.0 - f) * self.trace(scene, &next, depth + 1, rng, counters);
                    }
                }
            }
        }
        l
    }

    /// Direct light at a diffuse or Phong point: every light, with shadow rays.
    #[allow(clippy::too_many_arguments)]
    fn direct<R: Real>(
        &self,
        scene: &Scene<R>,
        sh: &SceneHit<R>,
        n: &Vec3<R>,
        d: &Vec3<R>,
        kd: DVec3,
        phong: Option<(DVec3, f64)>,
        rng: &mut impl Rng,
        counters: &Counters,
    ) -> DVec3 {
        let nd = dv(n);
        let wo = -dv(d);
        // BRDF for the unit light direction wi (f64: radiometry only).
        let brdf = |wi: DVec3| -> DVec3 {
            let mut f = kd / std::f64::consts::PI;
            if let Some((ks, e)) = phong {
                let r = 2.0 * wi.dot(nd) * nd - wi;
                let c = r.dot(wo).max(0.0);
                f += ks * (e + 2.0) / std::f64::consts::TAU * c.powf(e);
            }
            f
        };
        let p = dv(&sh.hit.p);
        let mut l = DVec3::ZERO;
        for light in &scene.spec.lights {
            match light {
                LightSpec::Point {
                    position,
                    intensity,
                } => {
                    let to = DVec3::from_array(*position) - p;
                    let r2 = to.length_squared();
                    let wi = to / r2.sqrt();
                    let cos = nd.dot(wi);
                    if cos <= 0.0 {
                        continue;
                    }
                    let target = Vec3::<R>::from_f64(*position);
                    let sp = self.offset.spawn_to(&sh.hit, sh.prim, &target);
                    if visible(scene, &sp, sh, counters) {
                        l += brdf(wi) * DVec3::from_array(*intensity) * cos / r2;
                    }
                }
                LightSpec::Directional {
                    direction,
                    irradiance,
                } => {
                    let wi = -DVec3::from_array(*direction);
                    let cos = nd.dot(wi);
                    if cos <= 0.0 {
                        continue;
                    }
                    let w = Vec3::<R>::from_f64(wi.to_array());
                    let sp = self.offset.spawn(&sh.hit, sh.prim, &w);
                    if visible(scene, &sp, sh, counters) {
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
                        let s = sample_emitter(scene, *shape, rng);
                        let to = s.p - p;
                        let r2 = to.length_squared();
                        let wi = to / r2.sqrt();
                        let cos_s = nd.dot(wi);
                        let cos_l = -s.n.dot(wi);
                        if cos_s <= 0.0 || cos_l <= 0.0 {
                            continue;
                        }
                        let target = Vec3::<R>::from_f64(s.p.to_array());
                        let sp = self.offset.spawn_to(&sh.hit, sh.prim, &target);
                        if visible(scene, &sp, sh, counters) {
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
