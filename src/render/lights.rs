//! The integrators' shared light steps: evaluating a delta light (point, directional) at a
//! shading point, sampling a point on an area light, and the density with which light sampling
//! picks a point (for MIS). The lights themselves — in `R`, with their areas computed once — are
//! the scene's ([`crate::scene::Light`]).
//!
//! Geometry in the render's precision `R`: the segment to the light, the side tests that decide
//! whether a shadow ray is cast, the sample points and normals. Directions, lengths and densities
//! handed to the BSDFs are `f64` (radiometry).

use glam::DVec3;
use rand::Rng;

use crate::geometry::Vec3;
use crate::offset::{OffsetStrategy, Spawn};
use crate::real::Real;
use crate::scene::{AreaLight, Emitter, Light, PrimId, Scene};
use crate::shapes::Hit;

use super::sampling::{basis, unit_circle};

/// The unit direction and squared length of a segment made in `R`, for radiometry (`f64`).
#[must_use]
pub fn unit_and_r2<R: Real>(to: &Vec3<R>) -> (DVec3, f64) {
    let to = to.to_dvec3();
    let r2 = to.length_squared();
    (to / r2.sqrt(), r2)
}

/// Where a shadow ray towards a delta light goes.
#[derive(Clone, Debug)]
enum Target<R> {
    /// To a point (point light): the ray ends there.
    Point(Vec3<R>),
    /// Along a unit direction (directional light): the ray is unbounded.
    Direction(Vec3<R>),
}

/// A delta light seen from a shading point: what the BSDF and the shadow ray need.
#[derive(Clone, Debug)]
pub struct DeltaSample<R> {
    /// Unit direction to the light (`f64`, for the BSDF).
    pub wi: DVec3,
    /// Squared distance to the light; 1 for a directional light (dividing by it is then exact).
    pub r2: f64,
    /// Intensity (point) or irradiance (directional).
    pub power: DVec3,
    target: Target<R>,
}

impl<R: Real> DeltaSample<R> {
    /// The shadow ray from the hit to the light, spawned with `offset`.
    #[must_use]
    pub fn shadow_ray(&self, offset: OffsetStrategy, hit: &Hit<R>, prim: PrimId) -> Spawn<R> {
        match &self.target {
            Target::Point(p) => offset.spawn_to(hit, prim, p),
            Target::Direction(w) => offset.spawn(hit, prim, w),
        }
    }
}

/// A point or directional light seen from `p`, if it is above the surface of normal `n` (the
/// side test in `R`); `None` for area lights and lights at or below the surface.
#[must_use]
pub fn delta_light<R: Real>(light: &Light<R>, p: &Vec3<R>, n: &Vec3<R>) -> Option<DeltaSample<R>> {
    match light {
        Light::Point {
            position,
            intensity,
        } => {
            // The segment to the light and whether the light is above the surface are geometry
            // (R); its length and direction are radiometry (f64).
            let to = position - p;
            if n.dot(&to) <= R::zero() {
                return None;
            }
            let (wi, r2) = unit_and_r2(&to);
            Some(DeltaSample {
                wi,
                r2,
                power: *intensity,
                target: Target::Point(position.clone()),
            })
        }
        Light::Directional {
            to_light,
            irradiance,
        } => {
            if n.dot(to_light) <= R::zero() {
                return None;
            }
            Some(DeltaSample {
                wi: to_light.to_dvec3(),
                r2: 1.0,
                power: *irradiance,
                target: Target::Direction(to_light.clone()),
            })
        }
        Light::Area(_) => None,
    }
}

/// A point on an emitter, in the render's precision.
#[derive(Clone, Debug)]
pub struct EmitterSample<R> {
    /// The point (on the emitter as represented in `R`, up to `R`'s rounding).
    pub p: Vec3<R>,
    /// Unit normal there (the emitting side).
    pub n: Vec3<R>,
    /// Probability density per unit area (1/area for uniform sampling; radiometry, `f64`).
    pub pdf_area: f64,
}

/// Samples a point uniformly by area on an emitter, in `R`.
///
/// The random numbers `u1, u2` (and the triangle pick) are `f64`, drawn in the same order for
/// every precision; the point is made from them in `R` out of the emitter's parameters, rounded
/// to `R` as the scene's primitive is, so it lies on the primitive the render intersects (to
/// `R`'s rounding, not `f64`'s). The density stays `f64` (radiometry), from the precomputed area.
#[must_use]
pub fn sample_point<R: Real>(emitter: &Emitter<R>, rng: &mut impl Rng) -> EmitterSample<R> {
    let (u1, u2): (f64, f64) = (rng.random(), rng.random());
    match emitter {
        Emitter::Sphere {
            center,
            radius,
            area,
        } => {
            // Uniform direction: z = 1 − 2·u1, radius √(1 − z²) around the z axis, then
            // normalised in R so that centre + radius·dir is on the sphere to R's rounding (the
            // f64 cosine and sine alone would leave it off by f64's).
            let z = R::one() - R::lit(2.0) * R::lit(u1);
            let r = (R::one() - z.sqr()).max_of(R::zero()).sqrt();
            let (c, s) = unit_circle(u2);
            let dir = Vec3::new(r.clone() * R::lit(c), r * R::lit(s), z).normalize();
            EmitterSample {
                p: center.add_scaled(&dir, radius),
                n: dir,
                pdf_area: 1.0 / area,
            }
        }
        Emitter::Disc {
            center,
            normal,
            radius,
            area,
        } => {
            // Uniform in the disc: polar radius radius·√u1 along a basis of the plane (in R, so
            // the point lies in the disc's plane to R's rounding).
            let (t, b) = basis(normal);
            let r = radius.clone() * R::lit(u1).sqrt();
            let (c, s) = unit_circle(u2);
            let p = center
                .add_scaled(&t, &(r.clone() * R::lit(c)))
                .add_scaled(&b, &(r * R::lit(s)));
            EmitterSample {
                p,
                n: normal.clone(),
                pdf_area: 1.0 / area,
            }
        }
        Emitter::Triangles {
            vertices,
            normals,
            areas,
            area,
        } => {
            // Pick a triangle with probability proportional to its area (a random choice: the
            // f64 areas of the file's triangles), then a uniform point by the square-root warp
            // of barycentrics, combined in R.
            let mut pick = rng.random::<f64>() * area;
            let mut k = 0;
            while k + 1 < areas.len() && pick >= areas[k] {
                pick -= areas[k];
                k += 1;
            }
            let [a, b, c] = &vertices[k];
            let su = R::lit(u1).sqrt();
            let b0 = R::one() - &su;
            let b1 = R::lit(u2) * &su;
            let b2 = R::one() - &b0 - &b1;
            let p = &(&a.scale(&b0) + &b.scale(&b1)) + &c.scale(&b2);
            EmitterSample {
                p,
                n: normals[k].clone(),
                pdf_area: 1.0 / area,
            }
        }
    }
}

/// Samples a point uniformly by area on the emitter of `[[shapes]]` entry `shape` (its first
/// area light), in `R` (see [`sample_point`]).
///
/// # Panics
/// When no area light is on that shape.
#[must_use]
pub fn sample_emitter<R: Real>(
    scene: &Scene<R>,
    shape: usize,
    rng: &mut impl Rng,
) -> EmitterSample<R> {
    let light = u32::try_from(shape)
        .ok()
        .and_then(|s| scene.emitter_of(s))
        .unwrap_or_else(|| panic!("shape {shape} is not an area light"));
    sample_point(&light.emitter, rng)
}

/// A point sampled on an area light, seen from a shading point.
#[derive(Clone, Debug)]
pub struct AreaSample<R> {
    /// The point on the emitter, in `R` (the shadow ray's target).
    pub p: Vec3<R>,
    /// Unit direction to it (`f64`).
    pub wi: DVec3,
    /// Squared distance.
    pub r2: f64,
    /// Cosine at the emitter, `−n_l·wi` (`f64`; positive when the side tests passed, up to
    /// rounding).
    pub cos_l: f64,
    /// Density per unit area of the point.
    pub pdf_area: f64,
}

/// Samples a point on `light` (always drawing its random numbers) and keeps it if it faces the
/// shading point `p` of normal `n` and lies above that surface (both side tests in `R`).
#[must_use]
pub fn sample_area_light<R: Real>(
    light: &AreaLight<R>,
    p: &Vec3<R>,
    n: &Vec3<R>,
    rng: &mut impl Rng,
) -> Option<AreaSample<R>> {
    // Sample point, segment and both side tests in R.
    let s = sample_point(&light.emitter, rng);
    let to = &s.p - p;
    if n.dot(&to) <= R::zero() || s.n.dot(&to) >= R::zero() {
        return None;
    }
    let (wi, r2) = unit_and_r2(&to);
    let cos_l = -s.n.to_dvec3().dot(wi);
    Some(AreaSample {
        p: s.p,
        wi,
        r2,
        cos_l,
        pdf_area: s.pdf_area,
    })
}

/// The solid-angle density with which light sampling from `p` would pick the point `q` (normal
/// `nq`) on an emitter of total `area` among `n_lights` area lights: selection `1/N` times
/// `pdf_A·r²/|cos θ_l|` (0 for a zero area or a grazing point).
#[must_use]
pub fn area_light_pdf(area: f64, n_lights: usize, p: DVec3, q: DVec3, nq: DVec3) -> f64 {
    let to = q - p;
    let r2 = to.length_squared();
    let cos_l = nq.dot(-to / r2.sqrt()).abs();
    if area <= 0.0 || cos_l <= 0.0 {
        return 0.0;
    }
    r2 / (cos_l * area * n_lights as f64)
}
