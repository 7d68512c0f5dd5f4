//! General quadric `Ax² + By² + Cz² + Dxy + Exz + Fyz + Gx + Hy + Iz + J = 0`, clipped to a box.

use crate::geometry::{Ray, Vec3};
use crate::real::Real;

use super::{in_range, interval_vec, Aabb, Hit, ShapeError};

/// The part of the quadric surface inside `bounds` (bounds inclusive).
#[derive(Clone, Debug, PartialEq)]
pub struct Quadric<R> {
    /// `[A, B, C, D, E, F, G, H, I, J]`.
    pub coef: [R; 10],
    /// The clipping box.
    pub bounds: Aabb<R>,
}

impl<R: Real> Quadric<R> {
    /// A clipped quadric; coefficients must be finite and not all of `A..I` zero.
    ///
    /// # Errors
    /// [`ShapeError`] naming the bad field.
    pub fn new(coef: [R; 10], bounds: Aabb<R>) -> Result<Self, ShapeError> {
        if coef.iter().any(|c| !c.is_finite()) {
            return Err(ShapeError::NotFinite {
                field: "coefficients",
            });
        }
        if coef[..9].iter().all(Real::is_zero) {
            return Err(ShapeError::ZeroVector {
                field: "coefficients",
            });
        }
        Ok(Quadric { coef, bounds })
    }

    /// `Q(p)`, evaluated term by term.
    #[must_use]
    pub fn eval(&self, p: &Vec3<R>) -> R {
        let [a, b, c, d, e, f, g, h, i, j] = &self.coef;
        let (x, y, z) = (&p.x, &p.y, &p.z);
        a.clone() * x * x
            + b.clone() * y * y
            + c.clone() * z * z
            + d.clone() * x * y
            + e.clone() * x * z
            + f.clone() * y * z
            + g.clone() * x
            + h.clone() * y
            + i.clone() * z
            + j
    }

    /// `∇Q(p)` (not normalised).
    #[must_use]
    pub fn gradient(&self, p: &Vec3<R>) -> Vec3<R> {
        let [a, b, c, d, e, f, g, h, i, _] = &self.coef;
        let two = R::lit(2.0);
        let (x, y, z) = (&p.x, &p.y, &p.z);
        Vec3::new(
            two.clone() * a * x + d.clone() * y + e.clone() * z + g,
            two.clone() * b * y + d.clone() * x + f.clone() * z + h,
            two * c * z + e.clone() * x + f.clone() * y + i,
        )
    }

    /// The nearest hit in `(t_min, t_max)` whose point lies in the bounds.
    ///
    /// Substituting `o + t·d` gives `a t² + b t + c = 0`; the roots are taken in the stable form
    /// `q = −(b + sign(b)√Δ)/2`, `t = q/a, c/q`, nearer first, and the first one inside the box
    /// wins. A linear case (`a = 0`) has the single root `−c/b`. The normal is `∇Q/|∇Q|`: it
    /// points towards `Q > 0`, so a quadric written with `Q < 0` inside has outward normals.
    #[must_use]
    pub fn intersect(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        if !ray.is_valid() {
            return None;
        }
        let [ca, cb, cc, cd, ce, cf, cg, ch, ci, _] = &self.coef;
        let (o, d) = (&ray.o, &ray.d);
        let two = R::lit(2.0);
        // Quadratic coefficient: the quadratic form evaluated at d.
        let a = ca.clone() * &d.x * &d.x
            + cb.clone() * &d.y * &d.y
            + cc.clone() * &d.z * &d.z
            + cd.clone() * &d.x * &d.y
            + ce.clone() * &d.x * &d.z
            + cf.clone() * &d.y * &d.z;
        // Linear coefficient: ∇Q(o)·d.
        let b = two.clone() * ca * &o.x * &d.x
            + two.clone() * cb * &o.y * &d.y
            + two * cc * &o.z * &d.z
            + cd.clone() * (o.x.clone() * &d.y + o.y.clone() * &d.x)
            + ce.clone() * (o.x.clone() * &d.z + o.z.clone() * &d.x)
            + cf.clone() * (o.y.clone() * &d.z + o.z.clone() * &d.y)
            + cg.clone() * &d.x
            + ch.clone() * &d.y
            + ci.clone() * &d.z;
        // Constant coefficient: Q(o).
        let c = self.eval(o);
        let (t0, t1) = if a.is_zero() {
            if b.is_zero() {
                return None;
            }
            let t = -c / b;
            (t.clone(), t)
        } else {
            let disc = b.sqr() - R::lit(4.0) * &a * &c;
            if disc < R::zero() {
                return None;
            }
            let sq = disc.sqrt();
            let q = if b.is_sign_negative() {
                (sq - &b) * R::lit(0.5)
            } else {
                -(b + &sq) * R::lit(0.5)
            };
            if q.is_zero() {
                (R::zero(), R::zero())
            } else {
                let r0 = q.clone() / &a;
                let r1 = c / &q;
                if r0 <= r1 {
                    (r0, r1)
                } else {
                    (r1, r0)
                }
            }
        };
        for t in [t0, t1] {
            if !in_range(&t, t_min, t_max) {
                continue;
            }
            let p = ray.at(&t);
            if !self.bounds.contains(&p) {
                continue;
            }
            let grad = self.gradient(&p);
            let n = super::unit_normal(&grad);
            if !n.is_finite() {
                // A singular point of the surface (the apex of a cone): no normal; skip it.
                continue;
            }
            let p_error = self.residual_bound(&p, &grad);
            return Some(Hit {
                t,
                p,
                n,
                bary: None,
                p_error,
            });
        }
        None
    }

    /// A-posteriori, first-order bound: `|Q(p)|` enclosed in interval arithmetic, divided by
    /// `|∇Q(p)|`, is the distance to the surface to first order (exact for planes, an estimate
    /// where the surface curves within that distance).
    fn residual_bound(&self, p: &Vec3<R>, grad: &Vec3<R>) -> Vec3<R> {
        let [x, y, z] = interval_vec(p);
        let k = self.coef.clone().map(crate::real::Interval::point);
        let q = &(&(&(&(&(&(&(&(&(&(&k[0] * &x) * &x) + &(&(&k[1] * &y) * &y))
            + &(&(&k[2] * &z) * &z))
            + &(&(&k[3] * &x) * &y))
            + &(&(&k[4] * &x) * &z))
            + &(&(&k[5] * &y) * &z))
            + &(&k[6] * &x))
            + &(&k[7] * &y))
            + &(&k[8] * &z))
            + &k[9];
        let g = grad.length();
        let dist = (q.max_abs() / g).next_up();
        Vec3::new(dist.clone(), dist.clone(), dist)
    }
}
