//! Random numbers and emitter sampling (in `f64`: sample positions are inputs to the geometry,
//! not part of it).

use glam::DVec3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::real::Real;
use crate::scene::{Geometry, Scene};

/// The generator for sample `s` of pixel `(x, y)`: a pure function of its inputs, so renders are
/// deterministic whatever the thread count.
#[must_use]
pub fn pixel_rng(seed: u64, x: u32, y: u32, s: u32) -> SmallRng {
    // SplitMix64-style mixing of the coordinates into one seed.
    let mut z = seed
        ^ (u64::from(x) << 40)
        ^ (u64::from(y) << 16)
        ^ u64::from(s).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    SmallRng::seed_from_u64(z ^ (z >> 31))
}

/// A point on an emitter.
#[derive(Clone, Copy, Debug)]
pub struct EmitterSample {
    /// The point.
    pub p: DVec3,
    /// Unit normal there (the emitting side).
    pub n: DVec3,
    /// Probability density per unit area (1/area for uniform sampling).
    pub pdf_area: f64,
}

/// An orthonormal basis `(t, b)` perpendicular to the unit vector `n` (Duff et al. 2017).
#[must_use]
pub fn basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// Samples a point uniformly by area on shape `shape` of the scene (spheres, discs, triangle
/// meshes; the loader accepts only those as emitters).
///
/// # Panics
/// When the shape is of another kind (prevented by validation).
#[must_use]
pub fn sample_emitter<R: Real>(
    scene: &Scene<R>,
    shape: usize,
    rng: &mut impl Rng,
) -> EmitterSample {
    let (u1, u2): (f64, f64) = (rng.random(), rng.random());
    match &scene.spec.shapes[shape].geometry {
        Geometry::Sphere { center, radius } => {
            let z = 1.0 - 2.0 * u1;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = std::f64::consts::TAU * u2;
            let n = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            EmitterSample {
                p: DVec3::from_array(*center) + n * *radius,
                n,
                pdf_area: 1.0 / (4.0 * std::f64::consts::PI * radius * radius),
            }
        }
        Geometry::Disc {
            center,
            normal,
            radius,
        } => {
            let n = DVec3::from_array(*normal).normalize();
            let (t, b) = basis(n);
            let r = radius * u1.sqrt();
            let phi = std::f64::consts::TAU * u2;
            EmitterSample {
                p: DVec3::from_array(*center) + t * (r * phi.cos()) + b * (r * phi.sin()),
                n,
                pdf_area: 1.0 / (std::f64::consts::PI * radius * radius),
            }
        }
        Geometry::Triangles(tris) => {
            // Pick a triangle with probability proportional to its area, then a uniform point.
            let areas: Vec<f64> = tris.iter().map(|t| tri_cross(t).length() * 0.5).collect();
            let total: f64 = areas.iter().sum();
            let mut pick = rng.random::<f64>() * total;
            let mut k = 0;
            while k + 1 < areas.len() && pick >= areas[k] {
                pick -= areas[k];
                k += 1;
            }
            let [a, b, c] = tris[k].map(DVec3::from_array);
            let su = u1.sqrt();
            let (b0, b1) = (1.0 - su, u2 * su);
            EmitterSample {
                p: a * b0 + b * b1 + c * (1.0 - b0 - b1),
                n: tri_cross(&tris[k]).normalize(),
                pdf_area: 1.0 / total,
            }
        }
        g => panic!("shape {shape} ({g:?}) cannot be sampled as an emitter"),
    }
}

fn tri_cross(t: &[[f64; 3]; 3]) -> DVec3 {
    let [a, b, c] = t.map(DVec3::from_array);
    (b - a).cross(c - a)
}
