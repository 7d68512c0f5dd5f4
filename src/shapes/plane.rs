//! Plane in Hesse normal form (lecture slide 46).

use crate::geometry::{Ray, Vec3};
use crate::real::{Interval, Real};

use super::{in_range, plane_residual_bound, Hit, ShapeError};

/// The plane `n·x = dist` with `n` a unit normal as rounded in `R` (Hesse normal form).
#[derive(Clone, Debug, PartialEq)]
pub struct Plane<R> {
    /// Unit normal (rounded to `R`; the represented plane uses this exact value).
    pub normal: Vec3<R>,
    /// Signed distance from the origin, `n·point` rounded to `R`.
    pub dist: R,
}

impl<R: Real> Plane<R> {
    /// The plane through `point` with normal `normal` (normalised here).
    ///
    /// # Errors
    /// [`ShapeError`] for non-finite input or a zero normal.
    pub fn new(point: &Vec3<R>, normal: &Vec3<R>) -> Result<Self, ShapeError> {
        if !point.is_finite() {
            return Err(ShapeError::NotFinite { field: "point" });
        }
        if !normal.is_finite() {
            return Err(ShapeError::NotFinite { field: "normal" });
        }
        if normal.is_zero() {
            return Err(ShapeError::ZeroVector { field: "normal" });
        }
        let normal = super::unit_normal(normal);
        if !normal.is_finite() {
            // |n|² under- or overflowed.
            return Err(ShapeError::ZeroVector { field: "normal" });
        }
        let dist = normal.dot(point);
        Ok(Plane { normal, dist })
    }

    /// The nearest hit in `(t_min, t_max)`: `t = (dist − n·o) / (n·d)`. A ray parallel to the
    /// plane (`n·d = 0`), including one lying in it, has no isolated hit and returns `None`.
    #[must_use]
    pub fn intersect(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        if !ray.is_valid() {
            return None;
        }
        let nd = self.normal.dot(&ray.d);
        if nd.is_zero() {
            return None;
        }
        let t = (self.dist.clone() - self.normal.dot(&ray.o)) / nd;
        if !in_range(&t, t_min, t_max) {
            return None;
        }
        let p = ray.at(&t);
        let p_error = plane_residual_bound(&p, &self.normal, &Interval::point(self.dist.clone()));
        Some(Hit {
            t,
            p,
            n: self.normal.clone(),
            bary: None,
            p_error,
        })
    }
}
