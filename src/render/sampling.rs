//! Random numbers (`f64`, one generator per pixel sample) and the sampling frames built from
//! them in the render's precision `R` (used by BSDF and emitter sampling alike).

use rand::rngs::SmallRng;
use rand::SeedableRng;

use crate::geometry::Vec3;
use crate::real::Real;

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
pub(crate) fn unit_circle(u: f64) -> (f64, f64) {
    let phi = std::f64::consts::TAU * u;
    // One argument reduction for both: `libm::sincos` runs `sin`'s and `cos`'s own kernels on
    // the one reduced argument, so the pair is `(libm::cos(φ), libm::sin(φ))` bit for bit
    // (tests/portable_math.rs, `sincos_is_sin_and_cos`).
    let (s, c) = libm::sincos(phi);
    (c, s)
}
