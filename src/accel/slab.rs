//! The traversal's per-ray slab test ([`RayCtx`]): the reciprocal direction once per ray, and the
//! robust margins that keep every box the exact ray meets (the module documentation of
//! [`super`], "The traversal").

#[cfg(target_arch = "x86_64")]
mod sse2;

use super::bvh::{BoxTest, Node};
use crate::geometry::{Ray, Vec3};
use crate::real::Real;
use crate::shapes::Aabb;

/// Per-ray constants of the slab test, computed once per query.
pub(super) struct RayCtx<R> {
    o: Vec3<R>,
    /// `1/d`, `±∞` for `±0` components.
    inv_d: Vec3<R>,
    /// Sign bits of `inv_d`: which slab plane is the near one, per axis.
    neg: [bool; 3],
    /// `1 + 2γ(n)` (`n` = 3; 8 for a rounded ray: [`RayCtx::with_margin`]).
    s_up: R,
    /// `1 − 2γ(n)`.
    s_down: R,
    inf: R,
    mode: BoxTest,
    /// Per axis, the absolute widening of the slab distances of a rounded ray
    /// ([`super::RoundedRay`]); used only by the `SLACK` instantiation of [`RayCtx::enter`].
    slack: Vec3<R>,
    /// The same constants in SSE2 lanes, for [`RayCtx::enter_pair`] in `f32` and `f64`
    /// (unused for other precisions).
    #[cfg(target_arch = "x86_64")]
    wide: sse2::Wide,
}

impl<R: Real> RayCtx<R> {
    /// The test of a ray of the BVH's own precision: the relative margins `2γ(3)`, for the slab
    /// arithmetic's three roundings (Ize 2013).
    pub(super) fn new(ray: &Ray<R>, mode: BoxTest) -> Self {
        RayCtx::with_margin(ray, mode, 3)
    }

    /// The test with the relative margins `2γ(n)`, `n` the roundings they must cover (3 for a ray
    /// of the BVH's own precision; 8 for a rounded one, [`RayCtx::for_rounded`]), and no slack.
    #[inline]
    pub(super) fn with_margin(ray: &Ray<R>, mode: BoxTest, n: u32) -> Self {
        // The reciprocal direction, once per ray: the slab test then multiplies, never divides.
        let inv_d = ray.d.map(|c| R::one() / c);
        let neg = [
            inv_d.x.is_sign_negative(),
            inv_d.y.is_sign_negative(),
            inv_d.z.is_sign_negative(),
        ];
        // Ize's factor, from γ(n) (never a decimal literal, see `robust_far_scale`).
        let two_gn = R::lit(2.0) * R::gamma(n);
        RayCtx {
            o: ray.o.clone(),
            inv_d,
            neg,
            s_up: R::one() + &two_gn,
            s_down: R::one() - two_gn,
            inf: R::infinity(),
            mode,
            slack: Vec3::new(R::zero(), R::zero(), R::zero()),
            #[cfg(target_arch = "x86_64")]
            wide: sse2::Wide::default(),
        }
        .with_wide()
    }

    /// `self` with its SSE2 constants computed from the scalar ones (a no-op off x86_64).
    #[inline]
    fn with_wide(self) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let wide = sse2::Wide::of(&self);
            RayCtx { wide, ..self }
        }
        #[cfg(not(target_arch = "x86_64"))]
        self
    }

    /// The robust test of a ray rounded from a wider precision: its slab distances widened by
    /// the ray's per-axis slack, and the relative margins `2γ(8)` instead of `2γ(3)` (the
    /// bound is derived in [`super::RoundedRay`]).
    pub(super) fn for_rounded(ray: &super::RoundedRay<R>) -> Self {
        RayCtx {
            slack: ray.slack.clone(),
            ..RayCtx::with_margin(&ray.ray, BoxTest::Robust, 8)
        }
        .with_wide()
    }

    /// `x` moved up (towards +∞) by the relative margin (`2γ(3)`; `2γ(8)` for a rounded ray) in
    /// robust mode; `x` otherwise.
    #[inline]
    pub(super) fn raise(&self, x: &R) -> R {
        self.widen(x, true)
    }

    /// `x` moved down by the relative margin in robust mode; `x` otherwise.
    #[inline]
    pub(super) fn lower(&self, x: &R) -> R {
        self.widen(x, false)
    }

    /// `x` moved up (`up`) or down by the relative margin in robust mode; `x` otherwise.
    #[inline]
    fn widen(&self, x: &R, up: bool) -> R {
        match self.mode {
            // Multiplying by a factor > 1 raises a positive value but lowers a negative one: the
            // factor below 1 moves up exactly when `x` is negative.
            BoxTest::Robust if (*x < R::zero()) == up => x.clone() * &self.s_down,
            BoxTest::Robust => x.clone() * &self.s_up,
            BoxTest::Plain | BoxTest::TightenedTestOnly | BoxTest::ExitMarginOnly => x.clone(),
        }
    }

    /// The entry distance `max(t_near, t_lo)` when the ray's slab span meets the box within
    /// `[t_lo, t_hi]`, else `None`. With `SLACK` (a rounded ray, [`RayCtx::for_rounded`]) each
    /// near slab distance is lowered and each far one raised by the axis's slack.
    #[inline]
    pub(super) fn enter<const SLACK: bool>(&self, b: &Aabb<R>, t_lo: &R, t_hi: &R) -> Option<R> {
        self.enter_planes::<SLACK>(|a| (&b.min[a], &b.max[a]), t_lo, t_hi)
    }

    /// Both children's tests of an interior node: `[enter(box₀), enter(box₁)]`, bit for bit (the
    /// same decisions and entry distances), in SSE2 for `f32` and `f64` on x86_64.
    #[inline(always)]
    pub(super) fn enter_pair<const SLACK: bool>(
        &self,
        n: &Node<R>,
        t_lo: &R,
        t_hi: &R,
    ) -> [Option<R>; 2] {
        #[cfg(target_arch = "x86_64")]
        if let Some(pair) = sse2::enter_pair::<R, SLACK>(self, n, t_lo, t_hi) {
            return pair;
        }
        self.enter_pair_generic::<SLACK>(n, t_lo, t_hi)
    }

    /// [`RayCtx::enter_pair`] by definition: [`RayCtx::enter`]'s arithmetic on each child's box,
    /// read from the node's columns (every precision; the SSE2 test is checked against it).
    #[inline(always)]
    pub(super) fn enter_pair_generic<const SLACK: bool>(
        &self,
        n: &Node<R>,
        t_lo: &R,
        t_hi: &R,
    ) -> [Option<R>; 2] {
        let s = &n.slabs;
        [
            self.enter_planes::<SLACK>(|a| (&s[a][0], &s[a][2]), t_lo, t_hi),
            self.enter_planes::<SLACK>(|a| (&s[a][1], &s[a][3]), t_lo, t_hi),
        ]
    }

    /// [`RayCtx::enter`] of the box whose lower and upper planes on axis `a` are `planes(a)`.
    #[inline(always)]
    fn enter_planes<'b, const SLACK: bool>(
        &self,
        planes: impl Fn(usize) -> (&'b R, &'b R),
        t_lo: &R,
        t_hi: &R,
    ) -> Option<R>
    where
        R: 'b,
    {
        // Slab distances: for each axis the near plane (chosen by the sign bit of 1/d, so that ±0
        // behave alike) and the far plane, t = (plane − o)·(1/d): three roundings each.
        let mut t_near = t_lo.clone();
        let mut t_far = self.inf.clone();
        for axis in 0..3 {
            let (lo, hi) = planes(axis);
            let (near_b, far_b) = if self.neg[axis] { (hi, lo) } else { (lo, hi) };
            let mut t0 = (near_b.clone() - &self.o[axis]) * &self.inv_d[axis];
            let mut t1 = (far_b.clone() - &self.o[axis]) * &self.inv_d[axis];
            if SLACK {
                // What the origin's rounding may have moved the slab (an infinite slack makes
                // the axis prune nothing: −∞ and +∞, or NaN, which is ignored below).
                t0 -= &self.slack[axis];
                t1 += &self.slack[axis];
            }
            // Written so that NaN (origin on a slab plane, d_i = 0: 0·∞) fails and is ignored.
            if t0 > t_near {
                t_near = t0;
            }
            if t1 < t_far {
                t_far = t1;
            }
        }
        // The exit distance the overlap test uses. Robust: both slab distances carry a relative
        // error of at most γ(3), so widening the exit by 2γ(3) keeps every box that the exact ray
        // meets (Ize 2013). `raise` also handles a negative exit (box behind the origin, which
        // matters only for negative t_min), where scaling by 1 + 2γ(3) would tighten instead.
        let t_far = match self.mode {
            BoxTest::Robust => self.raise(&t_far),
            BoxTest::ExitMarginOnly => t_far * &self.s_up,
            BoxTest::Plain => t_far,
            BoxTest::TightenedTestOnly => t_far * &self.s_down,
        };
        // t_near already includes t_lo; t_hi is the (widened) closest distance so far.
        if t_near <= t_far && t_near <= *t_hi {
            Some(t_near)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::shapes::BoxMethod;

    /// The traversal's slab test computes exactly the distances of `Aabb::slabs`, and with
    /// `t_lo = −∞, t_hi = +∞` makes the same decision as `BoxMethod::RobustSlabs` (for exits at
    /// or beyond the origin, where both scale by `1 + 2γ(3)`).
    #[test]
    fn slab_test_matches_shapes_aabb() {
        let mut rng = SmallRng::seed_from_u64(7);
        let mut r = |s: f64| rng.random_range(-s..s);
        let (mut hits, mut negative) = (0, 0);
        for i in 0..20_000 {
            let lo = [r(2.0), r(2.0), r(2.0)];
            let ext = |x: f64| if i % 5 == 0 { 0.0 } else { x.abs() };
            let b = Aabb {
                min: Vec3::<f32>::from_f64(lo),
                max: Vec3::from_f64([
                    lo[0] + ext(r(1.0)),
                    lo[1] + ext(r(1.0)),
                    lo[2] + ext(r(1.0)),
                ]),
            };
            // Aim near the box's corner so about half the rays hit.
            let o = [r(4.0), r(4.0), r(4.0)];
            let mut d = [0.0; 3];
            for a in 0..3 {
                d[a] = lo[a] + r(0.5) - o[a];
            }
            if i % 7 == 0 {
                d[i % 3] = 0.0;
            }
            let ray = Ray::from_f64(o, d);
            let ctx = RayCtx::new(&ray, BoxTest::Robust);
            let mine = ctx.enter::<false>(&b, &f32::NEG_INFINITY, &f32::INFINITY);
            let theirs = b.slabs(&ray.o, &ctx.inv_d, BoxMethod::RobustSlabs);
            match (&mine, &theirs) {
                (Some(t), Some(s)) => {
                    assert_eq!(t.to_bits(), s.t_near.to_bits());
                    hits += 1;
                }
                (None, None) => {}
                // Only possible for a negative exit, where `raise` widens and slabs tightens.
                (Some(_), None) => {
                    let plain = b.slabs(&ray.o, &ctx.inv_d, BoxMethod::Slabs);
                    assert!(plain.is_none_or(|p| p.t_far < 0.0), "{b:?} {ray:?}");
                    negative += 1;
                }
                (None, Some(_)) => panic!("disagree on {b:?} {ray:?}: {mine:?} vs {theirs:?}"),
            }
        }
        assert!(hits > 1000, "{hits} hits");
        assert!(negative < 100, "{negative} negative exits");
    }

    /// The robust margin really is > 1 in every precision (the `1.0f + 2e-23f` trap).
    #[test]
    fn robust_margins_are_not_one() {
        let ray = Ray::<f32>::from_f64([0.0; 3], [1.0, 0.0, 0.0]);
        let c = RayCtx::new(&ray, BoxTest::Robust);
        assert!(c.s_up > 1.0 && c.s_down < 1.0);
        let ray = Ray::<f64>::from_f64([0.0; 3], [1.0, 0.0, 0.0]);
        let c = RayCtx::new(&ray, BoxTest::Robust);
        assert!(c.s_up > 1.0 && c.s_down < 1.0);
        assert!(c.raise(&-1.0) > -1.0 && c.lower(&-1.0) < -1.0);
        assert!(c.raise(&1.0) > 1.0 && c.lower(&1.0) < 1.0);
        assert_eq!(c.raise(&0.0), 0.0);
    }
}
