//! BSDFs with Mitsuba 3's semantics, for the `direct` and `path` integrators (in `f64`).
//!
//! Directions are unit vectors pointing *away* from the surface: `wo` towards the viewer, `wi`
//! towards the light. `n` is the primitive's geometric normal as stored (outward for closed
//! shapes, the given normal for planes and discs, the winding normal for triangles). As in
//! Mitsuba, `diffuse`, `phong` and `mirror` are one-sided: seen from the back (`n·wo ≤ 0`) they
//! reflect nothing. `glass` is two-sided.

use std::f64::consts::{FRAC_1_PI, TAU};

use glam::DVec3;
use rand::Rng;

use super::sampling::basis;
use super::whitted::fresnel_dielectric;
use crate::scene::Material;

/// A sampled scattering direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Incident direction (away from the surface).
    pub wi: DVec3,
    /// `f·|cos θi| / pdf` (Mitsuba's sample weight).
    pub weight: DVec3,
    /// Solid-angle density (for delta lobes the discrete lobe probability).
    pub pdf: f64,
    /// A Dirac lobe (mirror, glass): no MIS with light sampling.
    pub delta: bool,
    /// Relative IOR crossed (1 for reflection), for Russian roulette.
    pub eta: f64,
}

/// True for materials with a non-delta lobe (light sampling applies).
#[must_use]
pub fn is_smooth(m: &Material) -> bool {
    matches!(m, Material::Diffuse { .. } | Material::Phong { .. })
}

/// `f(wo, wi)·cos θi` and the solid-angle pdf of sampling `wi` (smooth materials; 0 otherwise).
#[must_use]
pub fn eval(m: &Material, n: DVec3, wo: DVec3, wi: DVec3) -> (DVec3, f64) {
    let (co, ci) = (n.dot(wo), n.dot(wi));
    if co <= 0.0 || ci <= 0.0 {
        return (DVec3::ZERO, 0.0);
    }
    match m {
        Material::Diffuse { albedo } => {
            (DVec3::from_array(*albedo) * FRAC_1_PI * ci, ci * FRAC_1_PI)
        }
        Material::Phong {
            albedo,
            specular,
            exponent,
        } => {
            let r = 2.0 * wi.dot(n) * n - wi;
            let c = r.dot(wo).max(0.0);
            let f = DVec3::from_array(*albedo) * FRAC_1_PI
                + DVec3::from_array(*specular) * (exponent + 2.0) / TAU * c.powf(*exponent);
            (f * ci, ci * FRAC_1_PI)
        }
        Material::Mirror { .. } | Material::Glass { .. } => (DVec3::ZERO, 0.0),
    }
}

/// Samples `wi` for `wo`: cosine-weighted for diffuse and Phong, the mirror direction, or the
/// Fresnel-chosen reflection/refraction of glass (Mitsuba's `dielectric`: the lobe is picked with
/// probability F, weight 1; refraction in radiance mode scales by `η_ti²`). `None` when nothing
/// scatters (back side of a one-sided material).
#[must_use]
pub fn sample(m: &Material, n: DVec3, wo: DVec3, rng: &mut impl Rng) -> Option<BsdfSample> {
    let co = n.dot(wo);
    match m {
        Material::Diffuse { .. } | Material::Phong { .. } => {
            if co <= 0.0 {
                return None;
            }
            // Cosine-weighted hemisphere around n (Malley: uniform disc, lifted).
            let (u1, u2): (f64, f64) = (rng.random(), rng.random());
            let r = u1.sqrt();
            let phi = TAU * u2;
            let (t, b) = basis(n);
            let z = (1.0 - u1).max(0.0).sqrt();
            let wi = (t * (r * phi.cos()) + b * (r * phi.sin()) + n * z).normalize();
            let (f, pdf) = eval(m, n, wo, wi);
            if pdf <= 0.0 {
                return None;
            }
            Some(BsdfSample {
                wi,
                weight: f / pdf,
                pdf,
                delta: false,
                eta: 1.0,
            })
        }
        Material::Mirror { reflectance } => {
            if co <= 0.0 {
                return None;
            }
            Some(BsdfSample {
                wi: (2.0 * co * n - wo).normalize(),
                weight: DVec3::from_array(*reflectance),
                pdf: 1.0,
                delta: true,
                eta: 1.0,
            })
        }
        Material::Glass { ior } => {
            // Entering when wo is on the normal's side: η_it = ior; leaving: 1/ior.
            let (eta_it, nn, ci) = if co >= 0.0 {
                (*ior, n, co)
            } else {
                (1.0 / ior, -n, -co)
            };
            let (f, cos_t) = fresnel_dielectric(ci, 1.0, eta_it);
            if rng.random::<f64>() <= f {
                Some(BsdfSample {
                    wi: (2.0 * ci * nn - wo).normalize(),
                    weight: DVec3::ONE,
                    pdf: f,
                    delta: true,
                    eta: 1.0,
                })
            } else {
                let eta_ti = 1.0 / eta_it;
                // Snell: wi = −η_ti·wo + (η_ti·cos_i − cos_t)·n.
                let wi = (-eta_ti * wo + (eta_ti * ci - cos_t) * nn).normalize();
                Some(BsdfSample {
                    wi,
                    weight: DVec3::splat(eta_ti * eta_ti),
                    pdf: 1.0 - f,
                    delta: true,
                    eta: eta_it,
                })
            }
        }
    }
}
