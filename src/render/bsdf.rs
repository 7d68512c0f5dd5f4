//! The BSDFs of every integrator, with Mitsuba 3's semantics: diffuse, Phong and Blinn–Phong
//! values ([`brdf`], which `whitted` evaluates directly), their cosine-weighted sampling, the
//! mirror and the glass lobes with their Fresnel weight ([`fresnel_weight`]). BSDF values and
//! weights in `f64`, sampled directions in the render's precision.
//!
//! Directions are unit vectors pointing *away* from the surface: `wo` towards the viewer, `wi`
//! towards the light. `n` is the primitive's geometric normal as stored (outward for closed
//! shapes, the given normal for planes and discs, the winding normal for triangles). As in
//! Mitsuba, `diffuse`, `phong`, `blinn_phong` and `mirror` are one-sided: seen from the back (`n·wo ≤ 0`) they
//! reflect nothing. `glass` is two-sided.

use std::f64::consts::{FRAC_1_PI, PI, TAU};

use glam::DVec3;
use rand::Rng;

use super::sampling::{basis, unit_circle};
use crate::geometry::{reflect, refract, Refraction, Vec3};
use crate::real::Real;
use crate::scene::Material;

/// Unpolarised Fresnel reflectance of a smooth dielectric, from the cosines of the incidence and
/// transmission angles (`cos_i` from the medium of index `eta_i`, `cos_t` into `eta_t`):
/// `½(r_s² + r_p²)`. A weight (radiometry), so `f64`; the cosines come from the geometry in `R`.
#[must_use]
pub fn fresnel_reflectance(cos_i: f64, cos_t: f64, eta_i: f64, eta_t: f64) -> f64 {
    let rs = (eta_i * cos_i - eta_t * cos_t) / (eta_i * cos_i + eta_t * cos_t);
    let rp = (eta_t * cos_i - eta_i * cos_t) / (eta_t * cos_i + eta_i * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// The Fresnel weight of a refraction computed in `R`: 1 under total internal reflection (decided
/// in `R` by [`refract`]), else [`fresnel_reflectance`] of its cosines for the indices
/// `eta_i → eta_t` (only their ratio matters mathematically; callers pass them as they have them,
/// which fixes the rounding).
#[must_use]
pub fn fresnel_weight<R: Real>(r: &Refraction<R>, eta_i: f64, eta_t: f64) -> f64 {
    match r {
        Refraction::TotalInternal { .. } => 1.0,
        Refraction::Transmitted { cos_i, cos_t, .. } => {
            fresnel_reflectance(cos_i.to_f64(), cos_t.to_f64(), eta_i, eta_t)
        }
    }
}

/// The relative index `η = η_i/η_t` in `R` of a ray meeting glass of index `ior` (the ambient
/// index being 1): `1/ior` when entering, `ior` when leaving.
#[must_use]
pub fn relative_eta<R: Real>(ior: f64, entering: bool) -> R {
    if entering {
        R::one() / R::lit(ior)
    } else {
        R::lit(ior)
    }
}

/// A sampled scattering direction: the direction in the render's precision `R`, the weights in
/// `f64` (radiometry).
#[derive(Clone, Debug)]
pub struct BsdfSample<R> {
    /// Unit incident direction (away from the surface), computed in `R`.
    pub wi: Vec3<R>,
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
    matches!(
        m,
        Material::Diffuse { .. } | Material::Phong { .. } | Material::BlinnPhong { .. }
    )
}

/// The normalisation of the Phong lobe `cosⁿα`: `(n+2)/(2π)`, the factor that makes
/// `∫ k·cosⁿα·cosθi dωi = 1` over the hemisphere when the view is along the normal (there
/// α = θi, and `∫ cosⁿ⁺¹θ dω = 2π/(n+2)`).
#[must_use]
pub fn phong_normalisation(exponent: f64) -> f64 {
    (exponent + 2.0) / TAU
}

/// The normalisation of the Blinn–Phong lobe `(n̂·ĥ)ⁿ` by the same convention as
/// [`phong_normalisation`]: with the view along the normal, `n̂·ĥ = cos(θi/2)`, and
/// `∫ cosⁿ(θi/2)·cosθi dωi = 8π(2^(−n/2) + n) / ((n+2)(n+4))` (substitute φ = θi/2, u = cos φ),
/// so `k = (n+2)(n+4) / (8π(2^(−n/2) + n))`.
#[must_use]
pub fn blinn_phong_normalisation(exponent: f64) -> f64 {
    (exponent + 2.0) * (exponent + 4.0) / (8.0 * PI * (libm::exp2(-exponent / 2.0) + exponent))
}

/// The BRDF `f(wo, wi)` (no cosine) of a smooth material for unit `n`, `wo`, `wi` on the same
/// side (the callers' side tests decide that): diffuse `albedo/π`; Phong adds
/// `specular·(n+2)/(2π)·max(0, r·wo)ⁿ` with `r = 2(wi·n)n − wi` the mirror direction of `wi`;
/// Blinn–Phong adds `specular·(n+2)(n+4)/(8π(2^(−n/2)+n))·max(0, n·h)ⁿ` with
/// `h = (wi + wo)/|wi + wo|`. Zero for mirror and glass (delta lobes). Radiometry: `f64`.
#[must_use]
pub fn brdf(m: &Material, n: DVec3, wo: DVec3, wi: DVec3) -> DVec3 {
    match m {
        Material::Diffuse { albedo } => DVec3::from_array(*albedo) * FRAC_1_PI,
        Material::Phong {
            albedo,
            specular,
            exponent,
        } => {
            // The mirror direction of wi about n, and the lobe around it.
            let r = 2.0 * wi.dot(n) * n - wi;
            let c = r.dot(wo).max(0.0);
            DVec3::from_array(*albedo) * FRAC_1_PI
                + DVec3::from_array(*specular)
                    * phong_normalisation(*exponent)
                    * libm::pow(c, *exponent)
        }
        Material::BlinnPhong {
            albedo,
            specular,
            exponent,
        } => {
            // The half vector; wi + wo ≠ 0 when both are on the side of n.
            let h = (wi + wo).normalize_or_zero();
            let c = h.dot(n).max(0.0);
            DVec3::from_array(*albedo) * FRAC_1_PI
                + DVec3::from_array(*specular)
                    * blinn_phong_normalisation(*exponent)
                    * libm::pow(c, *exponent)
        }
        Material::Mirror { .. } | Material::Glass { .. } => DVec3::ZERO,
    }
}

/// `f(wo, wi)·cos θi` and the solid-angle pdf of sampling `wi` (smooth materials; 0 otherwise).
#[must_use]
pub fn eval(m: &Material, n: DVec3, wo: DVec3, wi: DVec3) -> (DVec3, f64) {
    let (co, ci) = (n.dot(wo), n.dot(wi));
    if co <= 0.0 || ci <= 0.0 {
        return (DVec3::ZERO, 0.0);
    }
    if is_smooth(m) {
        (brdf(m, n, wo, wi) * ci, ci * FRAC_1_PI)
    } else {
        (DVec3::ZERO, 0.0)
    }
}

/// Samples `wi` for `wo` at a surface with normal `n` (both unit, in `R`): cosine-weighted for
/// diffuse, Phong and Blinn–Phong, the mirror direction, or the Fresnel-chosen reflection/refraction of glass
/// (Mitsuba's `dielectric`: the lobe is picked with probability F, weight 1; refraction in radiance
/// mode scales by `η_ti²`). `None` when nothing scatters (back side of a one-sided material).
///
/// The side tests, the reflected and refracted directions (Snell, total internal reflection) and
/// the cosine-weighted direction's frame are computed in `R`; the random numbers, the local
/// coordinates of the cosine-weighted sample drawn from them, the Fresnel weight and the BSDF
/// values are `f64`.
#[must_use]
pub fn sample<R: Real>(
    m: &Material,
    n: &Vec3<R>,
    wo: &Vec3<R>,
    rng: &mut impl Rng,
) -> Option<BsdfSample<R>> {
    let co = n.dot(wo);
    match m {
        Material::Diffuse { .. } | Material::Phong { .. } | Material::BlinnPhong { .. } => {
            if co <= R::zero() {
                return None;
            }
            // Cosine-weighted hemisphere around n (Malley: uniform disc, lifted). The local
            // coordinates are random numbers; the frame and the world direction are in R.
            let (u1, u2): (f64, f64) = (rng.random(), rng.random());
            let r = u1.sqrt();
            let (c, s) = unit_circle(u2);
            let (t, b) = basis(n);
            let z = (1.0 - u1).max(0.0).sqrt();
            let wi = t
                .scale(&R::lit(r * c))
                .add_scaled(&b, &R::lit(r * s))
                .add_scaled(n, &R::lit(z))
                .normalize();
            let (f, pdf) = eval(m, n.to_dvec3(), wo.to_dvec3(), wi.to_dvec3());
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
            if co <= R::zero() {
                return None;
            }
            // The mirror direction of the incoming d = −wo: d − 2(d·n)n = 2(wo·n)n − wo.
            Some(BsdfSample {
                wi: reflect(&-wo, n).normalize(),
                weight: DVec3::from_array(*reflectance),
                pdf: 1.0,
                delta: true,
                eta: 1.0,
            })
        }
        Material::Glass { ior } => {
            // Entering when wo is on the normal's side: η_it = ior; leaving: 1/ior. `nn` faces
            // the side wo is on, so the incoming direction d = −wo meets it from the front.
            let entering = co >= R::zero();
            let (eta_it, nn) = if entering {
                (*ior, n.clone())
            } else {
                (1.0 / ior, -n)
            };
            // η = η_i/η_t of the incoming side over the far side, in R.
            let eta = relative_eta::<R>(*ior, entering);
            let d = -wo;
            let refr = refract(&d, &nn, &eta);
            let f = fresnel_weight(&refr, 1.0, eta_it);
            if rng.random::<f64>() <= f {
                Some(BsdfSample {
                    wi: reflect(&d, &nn).normalize(),
                    weight: DVec3::ONE,
                    pdf: f,
                    delta: true,
                    eta: 1.0,
                })
            } else {
                let Refraction::Transmitted { dir, .. } = refr else {
                    unreachable!("F = 1 under total internal reflection, so reflection was chosen")
                };
                let eta_ti = 1.0 / eta_it;
                Some(BsdfSample {
                    wi: dir,
                    weight: DVec3::splat(eta_ti * eta_ti),
                    pdf: 1.0 - f,
                    delta: true,
                    eta: eta_it,
                })
            }
        }
    }
}
