//! Disc: the plane through the centre, then the distance to the centre (lecture slide 48).
//!
//! The represented disc is `{x : n·(x − c) = 0, |x − c| ≤ r}` exactly. As for the plane
//! ([`super::plane`]), two ways to get `t`: **Hesse** with the rounded `n·c` precomputed, which
//! cancels far from the origin, and **point-normal**, `n·(c − o)/(n·d)`, whose error is relative
//! to the distance from the ray origin (the default).

use crate::geometry::{Ray, Vec3};
use crate::real::Real;

use crate::real::Interval;

use super::{
    in_range, interval_dot, interval_vec, plane_residual_bound, plane_t_enclosure, Hit, ShapeError,
};

// The names (command line, tables) are clap `ValueEnum`'s: the variant in kebab case.
super::method_enum! {
/// How to intersect a disc.
pub enum DiscMethod {
    /// `t = (fl(n·c) − n·o)/(n·d)`: the supporting plane in Hesse form.
    Hesse,
    /// `t = n·(c − o)/(n·d)` (the default).
    PointNormal,
}
}

/// The disc `{x : n·(x − center) = 0, |x − center| ≤ radius}`.
#[derive(Clone, Debug, PartialEq)]
pub struct Disc<R> {
    /// Centre.
    pub center: Vec3<R>,
    /// Unit normal (rounded to `R`).
    pub normal: Vec3<R>,
    /// Radius (> 0).
    pub radius: R,
}

impl<R: Real> Disc<R> {
    /// A disc; the normal is normalised here.
    ///
    /// # Errors
    /// [`ShapeError`] for non-finite input, a zero normal or a non-positive radius.
    pub fn new(center: Vec3<R>, normal: &Vec3<R>, radius: R) -> Result<Self, ShapeError> {
        if !center.is_finite() {
            return Err(ShapeError::NotFinite { field: "center" });
        }
        if !normal.is_finite() {
            return Err(ShapeError::NotFinite { field: "normal" });
        }
        if !radius.is_finite() {
            return Err(ShapeError::NotFinite { field: "radius" });
        }
        if normal.is_zero() {
            return Err(ShapeError::ZeroVector { field: "normal" });
        }
        if radius <= R::zero() {
            return Err(ShapeError::NotPositive { field: "radius" });
        }
        let normal = super::unit_normal(normal);
        if !normal.is_finite() {
            return Err(ShapeError::ZeroVector { field: "normal" });
        }
        Ok(Disc {
            center,
            normal,
            radius,
        })
    }

    /// The nearest hit in `(t_min, t_max)` with formulation `m`: `t` from the supporting plane,
    /// then `|p − c|² ≤ r²`. Parallel rays (`n·d = 0`) return `None`, as for the plane.
    #[must_use]
    pub fn intersect(&self, m: DiscMethod, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        if !ray.is_valid() {
            return None;
        }
        let nd = self.normal.dot(&ray.d);
        if nd.is_zero() {
            return None;
        }
        let num = match m {
            // The Hesse distance n·c is rounded on its own, then the large n·o is subtracted.
            DiscMethod::Hesse => self.normal.dot(&self.center) - self.normal.dot(&ray.o),
            DiscMethod::PointNormal => self.normal.dot(&(&self.center - &ray.o)),
        };
        let t = num / nd;
        if !in_range(&t, t_min, t_max) {
            return None;
        }
        let p = ray.at(&t);
        // Inside test on the squared distance (no square root needed).
        if (&p - &self.center).length_squared() > self.radius.sqr() {
            return None;
        }
        // The exact plane is n·x = n·c; enclose n·c and bound the residual at p.
        let dist = interval_dot(&interval_vec(&self.normal), &interval_vec(&self.center));
        let p_error = plane_residual_bound(&p, &self.normal, &dist);
        Some(Hit {
            t,
            p,
            n: self.normal.clone(),
            bary: None,
            p_error,
        })
    }

    /// An enclosure of the exact parameter at which `ray` meets the disc's supporting plane
    /// `n·(x − c) = 0` ([`super::plane_t_enclosure`]); the exact hit point of a disc hit is that
    /// plane point (the rim test decides hit or miss, not where).
    #[must_use]
    pub fn exact_t_enclosure(&self, ray: &Ray<R>) -> Interval<R> {
        plane_t_enclosure(&interval_vec(&self.normal), &self.center, ray)
    }
}
