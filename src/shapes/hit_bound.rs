//! The certified bound on a hit's distance to the exact hit point ([`HitBound`]; the module
//! documentation of [`super`], "What `HitBound` promises"), computed lazily from the shape, the
//! ray and the hit, never by the intersectors.

use super::{plane_t_enclosure, Hit, Shape, Triangle};
use crate::geometry::{Ray, Vec3};
use crate::real::{Interval, Real};

/// A certified bound on a hit's distance to the exact hit point (module documentation, "What
/// `HitBound` promises"); from [`Shape::hit_bound`]. Infinite components claim nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct HitBound<R: Real> {
    /// An enclosure of the exact hit's parameter `t_exact` (`(−∞, ∞)` when none is certified).
    pub t_exact: Interval<R>,
    /// `|t − t_exact| ≤ t_error` for the hit's `t`.
    pub t_error: R,
    /// Componentwise: `[p − hit_error, p + hit_error]` contains `o + t_exact·d`.
    pub hit_error: Vec3<R>,
}

impl<R: Real> HitBound<R> {
    /// The bound that claims nothing (every component infinite).
    #[must_use]
    pub fn none() -> Self {
        HitBound {
            t_exact: Interval::entire(),
            t_error: R::infinity(),
            hit_error: Vec3::new(R::infinity(), R::infinity(), R::infinity()),
        }
    }

    /// The bound of `hit` (on `ray`) given an enclosure `t_exact` of the exact hit's parameter.
    ///
    /// Both steps are interval evaluations, so nothing here is an estimate:
    /// - `t_error`: `[t, t] − T` encloses `t − x` for every `x ∈ T` (outward rounding), so its
    ///   larger absolute endpoint bounds `|t − t_exact|`;
    /// - `hit_error_i`: `X_i = o_i + T·d_i` encloses the exact `o_i + t_exact·d_i` (the products
    ///   and sums of the exact point, each rounded outward — this is where `|d|` and the rounding
    ///   of `p = o + t·d` are accounted for, with no γ constant to get wrong), and `[p_i, p_i] − X_i`
    ///   encloses `p_i − x` for every `x ∈ X_i`; its larger absolute endpoint `e_i` gives
    ///   `p_i − e_i ≤ x ≤ p_i + e_i` exactly. Any `p` works: on the ray, re-projected, snapped.
    #[must_use]
    pub fn from_enclosure(t_exact: Interval<R>, ray: &Ray<R>, hit: &Hit<R>) -> Self {
        if t_exact.is_nan() || !t_exact.lo.is_finite() || !t_exact.hi.is_finite() {
            return Self::none();
        }
        let not_nan = |x: R| if x.is_nan() { R::infinity() } else { x };
        let t_error = not_nan((&Interval::point(hit.t.clone()) - &t_exact).max_abs());
        let axis = |i: usize| {
            let o = Interval::point(ray.o[i].clone());
            let d = Interval::point(ray.d[i].clone());
            let x = &o + &(&t_exact * &d);
            not_nan((&Interval::point(hit.p[i].clone()) - &x).max_abs())
        };
        HitBound {
            t_exact: t_exact.clone(),
            t_error,
            hit_error: Vec3::new(axis(0), axis(1), axis(2)),
        }
    }
}

impl<R: Real> Shape<R> {
    /// The certified bound on `hit`'s distance to the exact hit point of `ray` in `(t_min, t_max)`
    /// (module documentation, "What `HitBound` promises"), for the hit of any formulation of
    /// this shape. Lazy: computed here, never by the intersectors.
    ///
    /// The certificate is computed in `R::Wide` (an exact widening of the shape, the ray and the
    /// hit: `f32 → f64`, `f64 → Mp<113>`, …) and its bounds rounded *outward* back to `R`: the
    /// enclosure's own outward roundings are then far below an ulp of `R`, so the bound is close
    /// to the hit's true distance (within a rounding of `R`), not several ulps looser.
    #[must_use]
    pub fn hit_bound(&self, ray: &Ray<R>, t_min: &R, t_max: &R, hit: &Hit<R>) -> HitBound<R> {
        type W<R> = <R as Real>::Wide;
        let shape: Shape<W<R>> = self.cast();
        let wray: Ray<W<R>> = ray.cast();
        let whit = Hit {
            t: hit.t.to_wide(),
            p: hit.p.cast(),
            n: Vec3::zero(),
            bary: None,
            p_error: Vec3::zero(),
        };
        let b = shape.hit_bound_in(&wray, &t_min.to_wide(), &t_max.to_wide(), &whit);
        // Outward back to R: R::from_wide rounds to nearest, so step once where it went inward.
        let up = |w: &W<R>| {
            if w.is_nan() {
                return R::infinity();
            }
            let r = R::from_wide(w);
            if r.to_wide() < *w {
                r.next_up()
            } else {
                r
            }
        };
        let down = |w: &W<R>| {
            if w.is_nan() {
                return -R::infinity();
            }
            let r = R::from_wide(w);
            if r.to_wide() > *w {
                r.next_down()
            } else {
                r
            }
        };
        HitBound {
            t_exact: Interval::new(down(&b.t_exact.lo), up(&b.t_exact.hi)),
            t_error: up(&b.t_error),
            hit_error: Vec3::new(up(&b.hit_error.x), up(&b.hit_error.y), up(&b.hit_error.z)),
        }
    }

    /// [`Self::hit_bound`] evaluated in `R` itself.
    fn hit_bound_in(&self, ray: &Ray<R>, t_min: &R, t_max: &R, hit: &Hit<R>) -> HitBound<R> {
        let t_exact = match self {
            Shape::Sphere(s) => s.exact_t_enclosure(ray, t_min, t_max),
            Shape::Plane(s) => Some(s.exact_t_enclosure(ray)),
            Shape::Disc(s) => Some(s.exact_t_enclosure(ray)),
            Shape::Triangle(s) => Some(triangle_t_enclosure(s, ray)),
            Shape::Quadric(s) => s.exact_t_enclosure(ray, t_min, t_max),
            Shape::Box(s) => s.exact_t_enclosure(ray, t_min, t_max),
        };
        match t_exact {
            Some(t) if ray.is_valid() => HitBound::from_enclosure(t, ray, hit),
            _ => HitBound::none(),
        }
    }
}

/// The enclosure of the exact parameter at which `ray` meets the supporting plane of `tri`:
/// [`plane_t_enclosure`] with `n = (v1 − v0) × (v2 − v0)` enclosed from the exact vertices (the
/// edges one outward rounding each, the cross product two products and a difference per
/// component). The exact hit point of a triangle hit is that plane point (whichever way the
/// formulation found `t`, so a new watertight `t` is covered unchanged). Lives here, not in
/// `triangle.rs`, so that file's formulations stay as they are.
#[must_use]
fn triangle_t_enclosure<R: Real>(tri: &Triangle<R>, ray: &Ray<R>) -> Interval<R> {
    let [v0, v1, v2] = &tri.v;
    let edge = |a: &Vec3<R>, b: &Vec3<R>| -> [Interval<R>; 3] {
        std::array::from_fn(|i| &Interval::point(a[i].clone()) - &Interval::point(b[i].clone()))
    };
    let (e1, e2) = (edge(v1, v0), edge(v2, v0));
    let n = [
        &(&e1[1] * &e2[2]) - &(&e1[2] * &e2[1]),
        &(&e1[2] * &e2[0]) - &(&e1[0] * &e2[2]),
        &(&e1[0] * &e2[1]) - &(&e1[1] * &e2[0]),
    ];
    plane_t_enclosure(&n, v0, ray)
}
