//! Random numbers (`f64`) and emitter sampling: the random numbers are `f64`, the sample points
//! made from them are computed in the render's precision `R`.

use glam::DVec3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::geometry::Vec3;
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

/// An orthonormal basis `(t, b)` perpendicular to the unit vector `n` (Duff et al. 2017,
/// "Building an orthonormal basis, revisited"), in `R`: branch-free apart from the sign of `n.z`,
/// and without the catastrophic cancellation of Frisvad's version near `n.z = −1`.
#[must_use]
pub fn basis<R: Real>(n: &Vec3<R>) -> (Vec3<R>, Vec3<R>) {
    let sign = if n.z.is_sign_negative() {
        -R::one()
    } else {
        R::one()
    };
    let a = -R::one() / (sign.clone() + &n.z);
    let b = n.x.clone() * &n.y * &a;
    (
        Vec3::new(
            R::one() + sign.clone() * &n.x * &n.x * &a,
            sign.clone() * &b,
            -(sign.clone() * &n.x),
        ),
        Vec3::new(b, sign + n.y.clone() * &n.y * &a, -n.y.clone()),
    )
}

/// A uniformly random unit vector in the plane, `(cos φ, sin φ)` with `φ = 2π·u`: a random number
/// (the one transcendental step of sampling), so `f64`; callers make the geometry from it in `R`.
fn unit_circle(u: f64) -> (f64, f64) {
    let phi = std::f64::consts::TAU * u;
    (phi.cos(), phi.sin())
}

/// Samples a point uniformly by area on shape `shape` of the scene (spheres, discs, triangle
/// meshes; the loader accepts only those as emitters), in `R`.
///
/// The random numbers `u1, u2` (and the triangle pick) are `f64`, drawn in the same order for
/// every precision; the point is made from them in `R` out of the shape's parameters rounded to
/// `R` exactly as [`Scene::build`] rounds them, so it lies on the primitive the render intersects
/// (to `R`'s rounding, not `f64`'s). The density stays `f64` (radiometry).
///
/// # Panics
/// When the shape is of another kind (prevented by validation).
#[must_use]
pub fn sample_emitter<R: Real>(
    scene: &Scene<R>,
    shape: usize,
    rng: &mut impl Rng,
) -> EmitterSample<R> {
    let (u1, u2): (f64, f64) = (rng.random(), rng.random());
    match &scene.spec.shapes[shape].geometry {
        Geometry::Sphere { center, radius } => {
            // Uniform direction: z = 1 − 2·u1, radius √(1 − z²) around the z axis, then
            // normalised in R so that centre + radius·dir is on the sphere to R's rounding (the
            // f64 cosine and sine alone would leave it off by f64's).
            let z = R::one() - R::lit(2.0) * R::lit(u1);
            let r = (R::one() - z.sqr()).max_of(R::zero()).sqrt();
            let (c, s) = unit_circle(u2);
            let dir = Vec3::new(r.clone() * R::lit(c), r * R::lit(s), z).normalize();
            let radius_r = R::lit(*radius);
            EmitterSample {
                p: Vec3::from_f64(*center).add_scaled(&dir, &radius_r),
                n: dir,
                pdf_area: 1.0 / (4.0 * std::f64::consts::PI * radius * radius),
            }
        }
        Geometry::Disc {
            center,
            normal,
            radius,
        } => {
            // Uniform in the disc: polar radius radius·√u1 along a basis of the plane (in R, so
            // the point lies in the disc's plane to R's rounding).
            let n = Vec3::<R>::from_f64(*normal).normalize();
            let (t, b) = basis(&n);
            let r = R::lit(*radius) * R::lit(u1).sqrt();
            let (c, s) = unit_circle(u2);
            let p = Vec3::from_f64(*center)
                .add_scaled(&t, &(r.clone() * R::lit(c)))
                .add_scaled(&b, &(r * R::lit(s)));
            EmitterSample {
                p,
                n,
                pdf_area: 1.0 / (std::f64::consts::PI * radius * radius),
            }
        }
        Geometry::Triangles(tris) => {
            // Pick a triangle with probability proportional to its area (a random choice: f64
            // areas of the file's triangles), then a uniform point by the square-root warp of
            // barycentrics, combined in R.
            let areas: Vec<f64> = tris.iter().map(|t| tri_cross(t).length() * 0.5).collect();
            let total: f64 = areas.iter().sum();
            let mut pick = rng.random::<f64>() * total;
            let mut k = 0;
            while k + 1 < areas.len() && pick >= areas[k] {
                pick -= areas[k];
                k += 1;
            }
            let [a, b, c] = tris[k].map(Vec3::<R>::from_f64);
            let su = R::lit(u1).sqrt();
            let b0 = R::one() - &su;
            let b1 = R::lit(u2) * &su;
            let b2 = R::one() - &b0 - &b1;
            let p = &(&a.scale(&b0) + &b.scale(&b1)) + &c.scale(&b2);
            EmitterSample {
                p,
                n: (&b - &a).cross(&(&c - &a)).normalize(),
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
