//! The seed's pinhole camera (slide 41), generic over the precision.
//!
//! `d = f + sx·r + sy·u`, normalised, where `f` is the unit view direction, `r = f × up`
//! (normalised) points to the image's right, `u = r × f` up; for a pixel position `(px, py)` in
//! pixel units (pixel centres at `x + 0.5`), `sx = (2·px/w − 1)·tan(fov/2)` and
//! `sy = (1 − 2·py/h)·tan(fov/2)·h/w`: the field of view spans the image width and row 0 is the
//! top. This is the convention of Mitsuba 3's `perspective` sensor with `fov_axis = "x"` and
//! `look_at(origin, target, up)` (checked numerically against rays Mitsuba produced, in
//! `tests/camera.rs`).

use crate::geometry::{Ray, Vec3};
use crate::real::Real;

use super::CameraSpec;

/// A pinhole camera in precision `R`.
#[derive(Clone, Debug)]
pub struct Camera<R> {
    /// Eye position.
    pub origin: Vec3<R>,
    /// Unit view direction.
    pub forward: Vec3<R>,
    /// Unit vector to the image's right.
    pub right: Vec3<R>,
    /// Unit vector to the image's top.
    pub up: Vec3<R>,
    /// `tan(fov/2)`, rounded from `f64` (the one transcendental step, done once per render).
    pub tan_half_fov: R,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The per-ray constants `2` and `1` in `R`, rounded once by [`Camera::new`] rather than per
    /// ray (the same `R::lit` values: for MPFR, two values fewer per ray). `w` and `h` are
    /// rounded per ray from the public `width` and `height`, which a caller may change.
    consts: [R; 2],
}

impl<R: Real> Camera<R> {
    /// The camera of a validated spec; the basis is computed in `R` from the rounded inputs.
    #[must_use]
    pub fn new(spec: &CameraSpec) -> Self {
        let origin = Vec3::<R>::from_f64(spec.origin);
        let target = Vec3::<R>::from_f64(spec.target);
        let up = Vec3::<R>::from_f64(spec.up);
        let forward = (&target - &origin).normalize();
        let right = forward.cross(&up).normalize();
        let up = right.cross(&forward);
        let tan_half_fov = R::lit(libm::tan(spec.fov.to_radians() * 0.5));
        Camera {
            origin,
            forward,
            right,
            up,
            tan_half_fov,
            width: spec.width,
            height: spec.height,
            consts: [R::lit(2.0), R::one()],
        }
    }

    /// The ray through film position `(px, py)` in pixel units (`(x + 0.5, y + 0.5)` is the
    /// centre of pixel `(x, y)`), with a unit direction, so `t` is a distance.
    #[must_use]
    pub fn ray(&self, px: f64, py: f64) -> Ray<R> {
        let [two, one] = &self.consts;
        let (w, h) = (
            &R::lit(f64::from(self.width)),
            &R::lit(f64::from(self.height)),
        );
        // sx = (2·px/w − 1)·tan, sy = (1 − 2·py/h)·tan·h/w, left to right as written (the
        // in-place steps are the same roundings: `sub_from` is `1 − q`).
        let sx = (R::mul_of(two, &R::lit(px)) / w - one) * &self.tan_half_fov;
        let sy = (R::mul_of(two, &R::lit(py)) / h).sub_from(one) * &self.tan_half_fov * h / w;
        // d = (f + r·sx) + u·sy: each product rounded, then the sums left to right, made in
        // d's own components (`add_scaled`, then `add_product_assign` with one scratch value).
        let mut d = self.forward.add_scaled(&self.right, &sx);
        let mut scratch = R::zero();
        d.x.add_product_assign(&self.up.x, &sy, &mut scratch);
        d.y.add_product_assign(&self.up.y, &sy, &mut scratch);
        d.z.add_product_assign(&self.up.z, &sy, &mut scratch);
        Ray::new(self.origin.clone(), d.into_normalized())
    }

    /// The ray through the centre of pixel `(x, y)`.
    #[must_use]
    pub fn pixel_center_ray(&self, x: u32, y: u32) -> Ray<R> {
        self.ray(f64::from(x) + 0.5, f64::from(y) + 0.5)
    }
}
