//! Disc: the plane through the centre, then the distance to the centre (lecture slide 48).
//!
//! The represented disc is `{x : n·(x − c) = 0, |x − c| ≤ r}` exactly. As for the plane
//! ([`super::plane`]), two ways to get `t`: **Hesse** with the rounded `n·c` precomputed, which
//! cancels far from the origin, and **point-normal**, `n·(c − o)/(n·d)`, whose error is relative
//! to the distance from the ray origin (the default).

use crate::geometry::{Ray, Vec3};
use crate::real::tracked::underflow_term;
use crate::real::{Real, Tracked};

use crate::real::Interval;

use super::plane::{exact_plane_t, intersect_plane, static_plane_hit, PlaneMethod, StaticPlaneHit};
use super::{Decided, Hit, ShapeError};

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

    /// The nearest hit in `(t_min, t_max)` with formulation `m`: `t` from the supporting plane
    /// (`plane::intersect_plane`), then `|p − c|² ≤ r²`. Parallel rays (`n·d = 0`)
    /// return `None`, as for the plane.
    #[must_use]
    pub fn intersect(&self, m: DiscMethod, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        if R::CERTIFIED {
            return super::certified::intersect(
                &super::Shape::Disc(self.clone()),
                ray,
                t_min,
                t_max,
            );
        }
        // The disc's formulations are the supporting plane's, through the centre.
        let pm = match m {
            DiscMethod::Hesse => PlaneMethod::Hesse,
            DiscMethod::PointNormal => PlaneMethod::PointNormal,
        };
        intersect_plane(
            &self.normal,
            &self.center,
            // The Hesse distance n·c, rounded as a plane's cached `dist` is; a disc keeps no
            // bound's enclosures (a lamp's disc is hit far less often than a floor).
            (|| self.normal.dot(&self.center), None),
            pm,
            ray,
            (t_min, t_max),
            // Outside test on the squared distance (no square root needed).
            |p| (p - &self.center).length_squared() > self.radius.sqr(),
        )
    }

    /// An enclosure of the exact parameter at which `ray` meets the disc's supporting plane
    /// `n·(x − c) = 0` (`plane::exact_plane_t`); the exact hit point of a disc hit is that
    /// plane point (the rim test decides hit or miss, not where).
    #[must_use]
    pub fn exact_t_enclosure(&self, ray: &Ray<R>) -> Interval<R> {
        exact_plane_t(&self.normal, &self.center, ray)
    }

    /// The static filter of the certified intersector ([`crate::shapes::certified`]), first
    /// step: the supporting plane's hit ([`super::plane::static_plane_hit`]: `t = N/D`, `N =
    /// n·w`, `w = c − o`, `D = n·d`), whose enclosure of `t` may already rule a hit out of range
    /// before the rim is tested ([`Self::static_rim`]).
    pub(crate) fn static_plane(&self, ray: &Ray<R>, weak: bool) -> StaticPlaneHit<R> {
        static_plane_hit(
            &self.normal,
            &self.center,
            ray,
            &underflow_term::<R>(),
            weak,
        )
    }

    /// The static filter's second step: the closed rim test on the exact hit point of the plane
    /// hit `h` ([`Self::static_plane`]) without dividing by `D`: `o + t·d − c = (N·d − D·w)/D`,
    /// so the point lies in the closed disc iff `|N·d − D·w|² ≤ r²·D²`, a polynomial of the
    /// exact inputs whose sign [`Tracked`] bounds decide. `None` when in doubt (the exact point
    /// within the bound of the rim, or `D` possibly zero).
    pub(crate) fn static_rim(&self, h: &StaticPlaneHit<R>, ray: &Ray<R>, weak: bool) -> Decided {
        if h.den.sign(weak) == 0 {
            return None;
        }
        let lam = underflow_term::<R>();
        let g: [Tracked<R>; 3] = std::array::from_fn(|i| {
            h.num
                .mul(&Tracked::exact(&ray.d[i]), &lam)
                .sub(&h.den.mul(&h.w[i], &lam))
        });
        let r = Tracked::exact(&self.radius);
        let rim =
            Tracked::dot(&g, &g, &lam).sub(&r.mul(&r, &lam).mul(&h.den.mul(&h.den, &lam), &lam));
        match rim.sign(weak) {
            -1 => Some(true),
            1 => Some(false),
            _ => None,
        }
    }
}
