//! General quadric `Ax² + By² + Cz² + Dxy + Exz + Fyz + Gx + Hy + Iz + J = 0`, clipped to a box.
//!
//! The represented surface is `{x : Q(x − origin) = 0}` with the coefficients `[A..J]` about a
//! local `origin` (zero unless the scene gives one), clipped to the closed box `bounds` (in world
//! coordinates). Two formulations, side by side:
//!
//! - **world** (`quadric/clipped`, the textbook one): the coefficients expanded about the world
//!   origin (rounded once, at construction), the ray substituted as it is. Far from the origin
//!   the expanded `G, H, I, J` are huge and the substitution `Q(o)` cancels: the surface is lost
//!   (at 10⁸ in `f64`, errors of 10¹⁴ ulp).
//! - **object** (`quadric/object`, the default): the ray origin is translated into the local
//!   frame, `o − origin`, and substituted into the local coefficients: the error is relative to
//!   the quadric's own size.
//!
//! Both make the same two *certified* decisions, so neither claims what it cannot prove:
//!
//! - **Which root, and is it inside the clip box.** Each computed root is bracketed: the exact
//!   `f(t) = Q(o + t·d − origin)` is enclosed in interval arithmetic at `t ∓ h` and must change
//!   sign there, which proves exactly one exact root in the bracket. The range test and the clip
//!   test are then made on the bracket and on the enclosure of the points `o + [t−h, t+h]·d`:
//!   decided when the enclosure is inside or outside, **undecided when it straddles a bound**
//!   (a clip face tangent to the surface, a hit exactly on the clip edge). Undecided queries
//!   are answered by the exact oracle (`oracle::quadratic`), whose root is then rounded to `R`.
//!   (Clipping the rounded point instead rejected hits whose exact point lies on a tangent clip
//!   face: the holes of issue 10.) Roots that cannot be bracketed apart (a ray tangent to the
//!   surface, a double or linear root, or roots too inaccurate to bracket — the world formulation
//!   far from the origin, whose error is the point of measuring it) keep the computed roots and
//!   accept one when its error box meets the clip box.
//! - **The hit-point bound.** The box `[p − e, p + e]` is built along the gradient,
//!   `e = λ·|∇Q|` componentwise, and accepted only when `Q` enclosed at `p` and at two opposite
//!   corners of the box shows a certain sign change: the corners are joined by a segment inside
//!   the box, so the box contains a point of the exact surface (intermediate value theorem). `λ`
//!   starts at twice the first-order distance `|Q(p)|/|∇Q|²` and grows 16-fold until the sign
//!   change is proven; if it never is, the bound is infinite — no claim — rather than a guess.

use std::cmp::Ordering;

use crate::geometry::{Ray, Vec3};
use crate::real::{error_free, Interval, Real};

use super::{hull, in_open_range, in_range, Aabb, Decided, ExactRoots, Hit, ShapeError};

/// The part of the quadric surface inside `bounds` (bounds inclusive).
#[derive(Clone, Debug, PartialEq)]
pub struct Quadric<R> {
    /// `[A, B, C, D, E, F, G, H, I, J]` about [`Self::origin`] (exact: the represented surface).
    pub coef: [R; 10],
    /// The local origin the coefficients are written about.
    pub origin: Vec3<R>,
    /// The clipping box (world coordinates).
    pub bounds: Aabb<R>,
    /// The coefficients expanded about the world origin, rounded in `R`: what the world-space
    /// formulation uses (equal to `coef` when the origin is zero). Not part of the surface.
    pub world_coef: [R; 10],
}

// The names (command line, tables) are clap `ValueEnum`'s: the variant in kebab case.
super::method_enum! {
/// How to intersect a quadric.
pub enum QuadricMethod {
    /// World-space coefficients, the ray as it is (the textbook substitution); named `clipped`.
    #[value(name = "clipped")]
    World,
    /// Object-space: the ray translated to the local origin (the default).
    Object,
}
}

impl<R: Real> Quadric<R> {
    /// A clipped quadric about the world origin; coefficients must be finite and not all of
    /// `A..I` zero.
    ///
    /// # Errors
    /// [`ShapeError`] naming the bad field.
    pub fn new(coef: [R; 10], bounds: Aabb<R>) -> Result<Self, ShapeError> {
        Self::with_origin(coef, Vec3::new(R::zero(), R::zero(), R::zero()), bounds)
    }

    /// A clipped quadric whose coefficients are written about `origin`: the surface is
    /// `Q(x − origin) = 0`.
    ///
    /// # Errors
    /// [`ShapeError`] naming the bad field.
    pub fn with_origin(
        coef: [R; 10],
        origin: Vec3<R>,
        bounds: Aabb<R>,
    ) -> Result<Self, ShapeError> {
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
        if !origin.is_finite() {
            return Err(ShapeError::NotFinite { field: "origin" });
        }
        let q = Self::from_parts(coef, origin, bounds);
        if q.world_coef.iter().any(|c| !c.is_finite()) {
            return Err(ShapeError::NotFinite {
                field: "coefficients (expanded about the world origin)",
            });
        }
        Ok(q)
    }

    /// The quadric from its parts, unchecked; the world-space coefficients are expanded here.
    /// For casts between precisions.
    #[must_use]
    pub fn from_parts(coef: [R; 10], origin: Vec3<R>, bounds: Aabb<R>) -> Self {
        let world_coef = expand_about_world_origin(&coef, &origin);
        Quadric {
            coef,
            origin,
            bounds,
            world_coef,
        }
    }

    /// `Q(p − origin)` at the world point `p`, evaluated term by term in `R`.
    #[must_use]
    pub fn eval(&self, p: &Vec3<R>) -> R {
        eval_with(&self.coef, &(p - &self.origin))
    }

    /// `∇Q` at the world point `p` (not normalised), evaluated in the local frame.
    #[must_use]
    pub fn gradient(&self, p: &Vec3<R>) -> Vec3<R> {
        gradient_with(&self.coef, &(p - &self.origin))
    }

    /// The nearest hit in `(t_min, t_max)` whose point lies in the bounds, with formulation `m`.
    ///
    /// Substituting `o + t·d` gives `a t² + b t + c = 0`; the roots are taken in the stable form
    /// `q = −(b + sign(b)√Δ)/2`, `t = q/a, c/q`, nearer first; which one is the hit is decided
    /// as the module documentation says (certified, or exactly). The normal is `∇Q/|∇Q|`: it
    /// points towards `Q > 0`, so a quadric written with `Q < 0` inside has outward normals.
    #[must_use]
    pub fn intersect(
        &self,
        m: QuadricMethod,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
    ) -> Option<Hit<R>> {
        if R::CERTIFIED {
            return super::certified::intersect(
                &super::Shape::Quadric(Box::new(self.clone())),
                ray,
                t_min,
                t_max,
            );
        }
        if !ray.is_valid() {
            return None;
        }
        // The formulation's own frame: world coefficients and the ray as it is, or local
        // coefficients and the ray origin translated into the local frame.
        let (k, o) = match m {
            QuadricMethod::World => (&self.world_coef, ray.o.clone()),
            QuadricMethod::Object => (&self.coef, &ray.o - &self.origin),
        };
        let d = &ray.d;
        let (a, b, c) = ray_coefficients(k, &o, d);
        let (t0, t1) = if a.is_zero() {
            // Linear along the ray as computed: the single root −c/b.
            if b.is_zero() {
                return None;
            }
            let t = -c / b;
            (t.clone(), t)
        } else {
            // Discriminant and the stable pair of roots.
            let disc = b.sqr() - R::lit(4.0) * &a * &c;
            if disc.lt_zero() {
                return None;
            }
            let sq = disc.sqrt();
            let q = if b.is_sign_negative() {
                (sq - &b) * R::lit(0.5)
            } else {
                -(b + &sq) * R::lit(0.5)
            };
            // An overflowed discriminant or q (|4a|, |4ac| or b² beyond the type's range: huge
            // coefficients or directions) makes the computed roots meaningless: q = ±∞ gives
            // c/q = 0, a false root at the ray's origin. The exact answer decides instead.
            if !q.is_finite() {
                return self.exact_hit(m, ray, t_min, t_max);
            }
            if q.is_zero() {
                (R::zero(), R::zero())
            } else {
                let (r0, r1) = (q.clone() / &a, c / &q);
                if r0 <= r1 {
                    (r0, r1)
                } else {
                    (r1, r0)
                }
            }
        };
        // Certified path: bracket both roots (one exact root in each, and distinct), then take
        // the first whose bracket is certainly in range and whose points are certainly in the
        // clip box; a straddled bound goes to the exact answer.
        let brackets = self.brackets(&t0, &t1, ray);
        if let Some(brackets) = brackets {
            for (t, (lo, hi)) in [t0, t1].into_iter().zip(brackets) {
                let accept = match in_open_range(&lo, &hi, t_min, t_max) {
                    Some(true) => self.points_in_bounds(ray, &lo, &hi),
                    other => other,
                };
                match accept {
                    Some(false) => continue,
                    Some(true) => match self.make_hit(m, ray, t) {
                        Some(h) => return Some(h),
                        None => continue,
                    },
                    None => return self.exact_hit(m, ray, t_min, t_max),
                }
            }
            return None;
        }
        // Uncertified path (a ray tangent to the surface, a double or linear root, or roots too
        // inaccurate to bracket — the world formulation far from the origin): the computed roots
        // in order, each kept when its error box meets the clip box (so an ulp of rounding
        // across a tangent clip face does not punch a hole).
        for t in [t0, t1] {
            if !in_range(&t, t_min, t_max) {
                continue;
            }
            let Some(h) = self.make_hit(m, ray, t) else {
                continue;
            };
            if self.error_box_meets_bounds(&h.p, &h.p_error) {
                return Some(h);
            }
        }
        None
    }

    /// Whether the box `[p − e, p + e]` meets the closed clip box (for an infinite `e`, whether
    /// `p` itself lies in it: an unbounded box would accept everything).
    fn error_box_meets_bounds(&self, p: &Vec3<R>, e: &Vec3<R>) -> bool {
        if !e.is_finite() {
            return self.bounds.contains(p);
        }
        (0..3).all(|i| {
            let lo = (p[i].clone() - &e[i]).down_one_rounding();
            let hi = (p[i].clone() + &e[i]).up_one_rounding();
            lo <= self.bounds.max[i] && hi >= self.bounds.min[i]
        })
    }

    /// The hit record at `t`: the point on the ray, the normal in the formulation's frame, the
    /// certified bound. `None` at a singular point (the apex of a cone: no normal).
    fn make_hit(&self, m: QuadricMethod, ray: &Ray<R>, t: R) -> Option<Hit<R>> {
        let p = ray.at(&t);
        let grad_local = self.gradient(&p);
        let grad = match m {
            QuadricMethod::World => gradient_with(&self.world_coef, &p),
            QuadricMethod::Object => grad_local.clone(),
        };
        let n = super::unit_normal(&grad);
        if !n.is_finite() {
            return None;
        }
        let p_error = self.certified_bound(&p, &grad_local);
        Some(Hit {
            t,
            p,
            n,
            bary: None,
            p_error,
        })
    }

    /// The undecided case: the oracle's exact nearest hit, its `t` rounded to `R` (dropped in the
    /// rare case that rounding carries it out of the open range).
    fn exact_hit(&self, m: QuadricMethod, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        let exact = crate::exact::quadric_hit(
            &self.coef,
            &self.origin,
            &self.bounds.min,
            &self.bounds.max,
            ray,
            t_min,
            t_max,
        )?;
        let t: R = exact.t.round();
        if !in_range(&t, t_min, t_max) {
            return None;
        }
        self.make_hit(m, ray, t)
    }

    /// The enclosure of the local point `o + s·d − origin` at the point `s` of `R`, at which
    /// [`Self::eval_interval_signs`] encloses the exact `f(s) = Q(o + s·d − origin)`.
    fn f_box(&self, ray: &Ray<R>, s: &R) -> [Interval<R>; 3] {
        // d·s by `Interval::product_of`: the point intervals' product bit for bit, one product
        // instead of four (this runs twice per bracket step, up to six steps per root).
        // Written out per axis (through `array::from_fn` each component was a call: measured
        // 502.3 against 492.0 M instructions on slide19_path, f32, 96×72, 8 spp).
        #[inline(always)]
        fn component<R: Real>(o: &R, d: &R, s: &R, origin: &R) -> Interval<R> {
            let o = Interval::point(o.clone());
            &(&o + &Interval::product_of(d, s)) - &Interval::point(origin.clone())
        }
        let (o, d, c) = (&ray.o, &ray.d, &self.origin);
        [
            component(&o.x, &d.x, s, &c.x),
            component(&o.y, &d.y, s, &c.y),
            component(&o.z, &d.z, s, &c.z),
        ]
    }

    /// Both computed roots `t0 ≤ t1` bracketed apart (`bracket` of each, the brackets
    /// disjoint, `t0 < t1`), or `None`.
    ///
    /// Each bracket is a function of its root alone, so the order they are made in changes
    /// nothing: nothing is made for equal roots, and the root nearer the ray's origin is
    /// bracketed first, whose bracket fails most often (a ray spawned from the surface has a
    /// root within rounding of 0, where a few ulps of `t` move no coordinate), so that then the
    /// other is not made (`tests::bracket_pairs_are_the_definition`).
    fn brackets(&self, t0: &R, t1: &R, ray: &Ray<R>) -> Option<[(R, R); 2]> {
        // Unequal roots in order (false for NaN).
        if t0.partial_cmp(t1) != Some(Ordering::Less) {
            return None;
        }
        let near_first = t0.abs() <= t1.abs();
        let (first, second) = if near_first { (t0, t1) } else { (t1, t0) };
        let bf = self.bracket(first, ray)?;
        let bs = self.bracket(second, ray)?;
        let (b0, b1) = if near_first { (bf, bs) } else { (bs, bf) };
        (b0.1 < b1.0).then_some([b0, b1])
    }

    /// `[lo, hi]` around the computed root `t` across which the exact `f` certainly changes sign
    /// (so an exact root lies inside; a quadratic has at most two, and the odd sign change leaves
    /// exactly one). The half-width starts at 4 ulps of `t` and grows 16-fold from step to
    /// step, six steps (to 2²² ulps); `None` when no sign change is proven (a ray tangent to
    /// the surface, two roots closer than the bracket, or a computed root too far off).
    fn bracket(&self, t: &R, ray: &Ray<R>) -> Option<(R, R)> {
        if !t.is_finite() {
            return None;
        }
        let mut h = R::lit(4.0) * t.ulp();
        for step in 0..6 {
            // f is enclosed at exactly these two values, however they rounded: no outward
            // rounding is needed (and `next_up(0)` in MPFR is 2^(−2³⁰), a huge rational).
            let lo = t.clone() - &h;
            let hi = t.clone() + &h;
            let (xl, xh) = (self.f_box(ray, &lo), self.f_box(ray, &hi));
            let apart = boxes_apart(&xl, &xh);
            if step == 0 && !apart && self.no_later_step_apart(t, &h, 5, ray) {
                return None;
            }
            // Point boxes that share a point cannot show a sign change, so they are not
            // evaluated: each enclosure of f holds the exact Q at every point of its box, and
            // at a shared point that value would be both > 0 and < 0. (Equal boxes, where the
            // step moved no coordinate of the rounded point, are the common case: a ray spawned
            // from the surface has a root within rounding of 0.) A NaN end fails its axis's
            // comparisons; its box's enclosure of f would be the entire line, which shows no
            // sign, so such a step fails either way.
            // The change is `fl > 0 > fh` or `fl < 0 < fh`: an enclosure at `lo` that holds zero
            // (the usual failed step: the step is still within the rounding of the point)
            // decides it false, and the end at `hi` is then not evaluated.
            let change = apart && {
                let fl = self.eval_interval_signs(&xl);
                let (pos, neg) = (fl.lo.gt_zero(), fl.hi.lt_zero());
                (pos || neg) && {
                    let fh = self.eval_interval_signs(&xh);
                    (pos && fh.hi.lt_zero()) || (neg && fh.lo.gt_zero())
                }
            };
            if change {
                return Some((lo, hi));
            }
            h *= R::lit(16.0);
        }
        None
    }

    /// Whether the last of [`Self::bracket`]'s steps, `later` steps after the one of half-width
    /// `h` about `t`, has point boxes that share a point, in which case every step between has
    /// too, and all of them fail: `bracket` asks after a first step whose boxes share a point
    /// (a root within rounding of 0, where the six steps cost their point boxes for nothing)
    /// and then returns `None` at once. Not for 24 bits (`f32`, `mp:24`): there the last
    /// step's 2²² ulps of a `t` are `t/2` to `t`, so for such a root it often leaves the
    /// rounding of the point, and the check cost more than it saved (slide19_path `f32`:
    /// +0.9 % instructions; `f64` −3.1 %, `mp:53` on reference/scenes/quadric.toml −16 %).
    ///
    /// Why every step's: each end of each component of [`Self::f_box`]`(s)` is monotone in `s`
    /// away from `s = 0` (non-decreasing for `dᵢ > 0`, non-increasing for `dᵢ < 0`; for
    /// `dᵢ = 0` the same values at every finite `s`): the rounded product `dᵢ·s` is, and so are
    /// its outward steps (an underflowed product is `[−tiny, +tiny]` on either side of 0; only
    /// the exact zero at `s = 0` is `[0, 0]`), the rounded sum and difference, and `down`/`up`.
    /// The steps' ends `t ∓ hₖ` are nested, `t − h₅ ≤ t − hₖ ≤ t + hₖ ≤ t + h₅` (rounding is
    /// monotone), so on each axis with `dᵢ > 0`
    /// `X(t − hₖ).hi ≥ X(t − h₅).hi ≥ X(t + h₅).lo ≥ X(t + hₖ).lo` (the middle one is the
    /// last step sharing a point), and `X(t + hₖ).hi ≥ X(t − hₖ).hi ≥ X(t − hₖ).lo`; mirrored
    /// for `dᵢ < 0`; boxes that share a point on every axis share a point. Conditions: correct
    /// rounding (`error_free`: the monotonicity of each operation; not double-double), and no
    /// later end `t ∓ hₖ` exactly 0 (`|t| = hₖ`, possible only for a subnormal `t`), where the
    /// monotonicity does not hold.
    fn no_later_step_apart(&self, t: &R, h: &R, later: usize, ray: &Ray<R>) -> bool {
        if !error_free::<R>() || R::MANTISSA_BITS <= 24 || later == 0 {
            return false;
        }
        // The later half-widths as `bracket` makes them; none may be |t|.
        let abs_t = t.abs();
        let mut h = h.clone();
        for _ in 0..later {
            h *= R::lit(16.0);
            if h == abs_t {
                return false;
            }
        }
        let (lo, hi) = (t.clone() - &h, t.clone() + &h);
        !boxes_apart(&self.f_box(ray, &lo), &self.f_box(ray, &hi))
    }

    /// Whether every point `o + s·d`, `s ∈ [lo, hi]`, lies in the closed clip box (`Some(true)`),
    /// none does on some axis (`Some(false)`), or the enclosure straddles a face (`None`).
    fn points_in_bounds(&self, ray: &Ray<R>, lo: &R, hi: &R) -> Decided {
        let s = Interval::new(lo.clone(), hi.clone());
        let mut inside = true;
        for i in 0..3 {
            let o = Interval::point(ray.o[i].clone());
            let d = Interval::point(ray.d[i].clone());
            let x = &o + &(&d * &s);
            if x.hi < self.bounds.min[i] || x.lo > self.bounds.max[i] {
                return Some(false);
            }
            inside &= x.lo >= self.bounds.min[i] && x.hi <= self.bounds.max[i];
        }
        inside.then_some(true)
    }

    /// An enclosure of the exact nearest hit's parameter in `(t_min, t_max)` whose point lies in
    /// the clip box (for [`super::Shape::hit_bound`]), or `None` when no exact hit exists or none
    /// is certified.
    ///
    /// The exact `f(t) = Q(o + t·d − origin) = a t² + b t + c` with `a`, `b`, `c` enclosed term by
    /// term from the exact local coefficients and `o − origin` (one outward rounding per
    /// component): the object frame for both formulations, since it is the represented surface,
    /// not either formulation's rounding of it. Then:
    /// - `a = 0` exactly (the enclosure is the point 0: interval operations keep a zero exact only
    ///   when it is): one root `−c/b` (entire when `b` may be zero);
    /// - `a` may be zero but is not known to be: no claim (a root may be arbitrarily far);
    /// - otherwise the discriminant `b² − 4ac` enclosed; certainly negative: no exact root;
    ///   else the roots `q/a`, `c/q` with `q = −(b + sign(b)√Δ)/2` when the sign of `b` is
    ///   certain, `(−b ∓ √Δ)/2a` otherwise (exact identities, enclosed).
    ///
    /// Their exact order is proven by disjoint enclosures; overlapping ones are merged into
    /// their hull (the exact hit is one of them). Each candidate's clip test is decided on the
    /// enclosure of its points `o + T·d` (inside, outside, or undecided), and
    /// `nearest_exact_root` keeps every root the exact hit can be.
    #[must_use]
    pub fn exact_t_enclosure(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Interval<R>> {
        self.exact_roots(ray).enclosure(t_min, t_max)
    }

    /// The enclosures behind [`Self::exact_t_enclosure`] (its documentation), each root with its
    /// clip test; the roots certainly exist when the linear coefficient of the linear case, or
    /// the discriminant, is certainly non-zero (positive).
    pub(crate) fn exact_roots(&self, ray: &Ray<R>) -> ExactRoots<R> {
        let pt = |x: &R| Interval::point(x.clone());
        let k = self.coef.clone().map(Interval::point);
        let o: [Interval<R>; 3] = std::array::from_fn(|i| &pt(&ray.o[i]) - &pt(&self.origin[i]));
        let d: [Interval<R>; 3] = std::array::from_fn(|i| pt(&ray.d[i]));
        let two = pt(&R::lit(2.0));
        let m = |x: &Interval<R>, y: &Interval<R>| x * y;
        let a = &(&(&(&(&m(&k[0], &d[0].sqr()) + &m(&k[1], &d[1].sqr()))
            + &m(&k[2], &d[2].sqr()))
            + &m(&k[3], &m(&d[0], &d[1])))
            + &m(&k[4], &m(&d[0], &d[2])))
            + &m(&k[5], &m(&d[1], &d[2]));
        let cross = |i: usize, j: usize| &m(&o[i], &d[j]) + &m(&o[j], &d[i]);
        let b = &(&(&(&(&(&(&(&m(&two, &m(&k[0], &m(&o[0], &d[0])))
            + &m(&two, &m(&k[1], &m(&o[1], &d[1]))))
            + &m(&two, &m(&k[2], &m(&o[2], &d[2]))))
            + &m(&k[3], &cross(0, 1)))
            + &m(&k[4], &cross(0, 2)))
            + &m(&k[5], &cross(1, 2)))
            + &m(&k[6], &d[0]))
            + &m(&k[7], &d[1]))
            + &m(&k[8], &d[2]);
        let c = self.eval_interval(&o);
        let zero = R::zero();
        let mut exist = None;
        let roots: Vec<Interval<R>> = if a.lo.is_zero() && a.hi.is_zero() {
            exist = (!b.contains_zero()).then_some(true);
            vec![&(-c) / &b]
        } else if a.contains_zero() {
            return ExactRoots::NoClaim;
        } else {
            let disc = &b.sqr() - &m(&pt(&R::lit(4.0)), &m(&a, &c));
            if disc.hi < zero {
                return ExactRoots::None;
            }
            if disc.lo > zero {
                exist = Some(true);
            }
            let sq = disc.sqrt();
            let half = pt(&R::lit(0.5));
            let (r0, r1) = if b.lo > zero || b.hi < zero {
                let q = if b.lo > zero {
                    -m(&(&b + &sq), &half)
                } else {
                    m(&(&sq - &b), &half)
                };
                (&q / &a, &c / &q)
            } else {
                let two_a = m(&two, &a);
                (&(&(-b.clone()) - &sq) / &two_a, &(&sq - &b) / &two_a)
            };
            // Increasing exact order, proven by disjoint enclosures; else one merged candidate.
            if r0.hi < r1.lo {
                vec![r0, r1]
            } else if r1.hi < r0.lo {
                vec![r1, r0]
            } else {
                vec![hull(&r0, &r1)]
            }
        };
        // At most two roots (a quadratic's), each with its clip test.
        let mut candidates = [None, None];
        for (slot, t) in candidates.iter_mut().zip(roots) {
            let clip = self.points_in_bounds_enclosure(ray, &t);
            *slot = Some((t, clip));
        }
        ExactRoots::Some {
            roots: candidates,
            exist,
        }
    }

    /// [`Self::points_in_bounds`] for an enclosure `t` that may be unbounded (undecided then).
    fn points_in_bounds_enclosure(&self, ray: &Ray<R>, t: &Interval<R>) -> Decided {
        if t.is_nan() || !t.lo.is_finite() || !t.hi.is_finite() {
            return None;
        }
        self.points_in_bounds(ray, &t.lo, &t.hi)
    }

    /// [`Self::eval_interval`] for a caller that reads only the signs and magnitudes of the
    /// ends (the bracket's and the hit bound's sign-change tests): the terms of the zero
    /// coefficients are not computed. The ends are those of `eval_interval` except, possibly,
    /// the sign of a zero end.
    ///
    /// Why it is the same: a zero coefficient times a finite interval is an exact zero, and a
    /// sum with an exact zero is the other operand stepped outward by one value (`x + 0 = x`
    /// exactly, then the sum's outward step), unless that operand's end is zero too, which
    /// stays zero (of a sign that may differ). So each sum is kept, as a step, and only the
    /// products are skipped; with no zero coefficient this is `eval_interval`'s arithmetic.
    /// The products are finite when every end of `x` is at most 2⁶² in magnitude (a product of
    /// two is at most 2¹²⁴, below the least maximum of the types, `f32`'s 2¹²⁸); otherwise
    /// (overflow, ∞ or NaN, where `0·∞` is NaN) this is `eval_interval`. The sparse
    /// coefficients are the axis-aligned quadrics' (cylinders, cones, paraboloids: no cross
    /// terms), whose bracket costs most of a quadric's test.
    fn eval_interval_signs(&self, x: &[Interval<R>; 3]) -> Interval<R> {
        // 2⁶²; the test is written so that a NaN end fails.
        let limit = R::lit(4_611_686_018_427_387_904.0);
        if !x.iter().all(|v| v.lo.abs() <= limit && v.hi.abs() <= limit) {
            return self.eval_interval(x);
        }
        // `None` stands for an exact zero term (a zero coefficient).
        #[inline(always)]
        fn term<R: Real>(k: &R, v: impl FnOnce() -> Interval<R>) -> Option<Interval<R>> {
            (!k.is_zero()).then(|| Interval::scaled(k, &v()))
        }
        let k = |i: usize| &self.coef[i];
        let add = |a: Option<Interval<R>>, b: Option<Interval<R>>| match (a, b) {
            (Some(a), Some(b)) => Some(a + b),
            (Some(v), None) | (None, Some(v)) => Some(v.stepped_out()),
            (None, None) => None,
        };
        let [x, y, z] = x;
        let quad = add(
            add(term(k(0), || x.sqr()), term(k(1), || y.sqr())),
            term(k(2), || z.sqr()),
        );
        let mixed = add(
            add(term(k(3), || x * y), term(k(4), || x * z)),
            term(k(5), || y * z),
        );
        let lin = add(
            add(term(k(6), || x.clone()), term(k(7), || y.clone())),
            term(k(8), || z.clone()),
        );
        let constant = (!self.coef[9].is_zero()).then(|| Interval::point(self.coef[9].clone()));
        add(add(add(quad, mixed), lin), constant).unwrap_or_else(|| Interval::point(R::zero()))
    }

    /// `Q` over the local interval box `x`, term by term in interval arithmetic.
    fn eval_interval(&self, x: &[Interval<R>; 3]) -> Interval<R> {
        // Each coefficient is a value: `Interval::scaled` is its point interval's product, bit
        // for bit, with two products instead of four and no copy of the coefficient.
        let k = |i: usize, v: &Interval<R>| Interval::scaled(&self.coef[i], v);
        let [x, y, z] = x;
        let quad = &(&k(0, &x.sqr()) + &k(1, &y.sqr())) + &k(2, &z.sqr());
        let mixed = &(&k(3, &(x * y)) + &k(4, &(x * z))) + &k(5, &(y * z));
        let lin = &(&k(6, x) + &k(7, y)) + &k(8, z);
        &(&(&quad + &mixed) + &lin) + &Interval::point(self.coef[9].clone())
    }

    /// The enclosure of the exact `Q` at the exact world point `p + s∘e` (`s` a sign per axis).
    fn q_at_corner(&self, p: &Vec3<R>, e: &Vec3<R>, sign: &[Ordering; 3]) -> Interval<R> {
        let x: [Interval<R>; 3] = std::array::from_fn(|i| {
            let pi = Interval::point(p[i].clone());
            let ei = Interval::point(e[i].clone());
            let c = match sign[i] {
                Ordering::Greater => &pi + &ei,
                Ordering::Less => &pi - &ei,
                Ordering::Equal => pi,
            };
            &c - &Interval::point(self.origin[i].clone())
        });
        self.eval_interval_signs(&x)
    }

    /// The certified hit-point bound (module documentation): `e = λ·|g|` with `g ≈ ∇Q(p)`,
    /// accepted when a sign change of `Q` between `p` and a corner, or between two opposite
    /// corners, is proven; infinite (no claim) when it never is.
    fn certified_bound(&self, p: &Vec3<R>, g: &Vec3<R>) -> Vec3<R> {
        let none = Vec3::new(R::infinity(), R::infinity(), R::infinity());
        if !p.is_finite() || !g.is_finite() {
            return none;
        }
        let at_p = self.q_at_corner(
            p,
            &Vec3::new(R::zero(), R::zero(), R::zero()),
            &[Ordering::Equal; 3],
        );
        if at_p.lo.is_zero() && at_p.hi.is_zero() {
            // Q(p) = 0 exactly: p is on the surface.
            return Vec3::new(R::zero(), R::zero(), R::zero());
        }
        let gg = g.length_squared();
        if !gg.gt_zero() || !gg.is_finite() {
            return none;
        }
        // First-order distance along g, doubled: |Q(p)| / |g|² · g is the Newton step.
        let mut lam = R::lit(2.0) * at_p.max_abs() / &gg;
        let up: [Ordering; 3] = std::array::from_fn(|i| g[i].cmp_zero().unwrap_or(Ordering::Equal));
        let down = up.map(Ordering::reverse);
        // λ grows 16-fold up to 2⁸⁰ times its start: beyond that the computed point is not near
        // the surface in any useful sense.
        for _ in 0..20 {
            if !lam.gt_zero() || !lam.is_finite() {
                break;
            }
            // The corners checked are those of exactly this `e`, however it rounded, so the
            // proof holds for the box reported; no outward rounding is needed.
            let e = g.map(|gi| lam.clone() * gi.abs());
            if e.is_finite() {
                let pos = |i: &Interval<R>| i.lo.gt_zero();
                let neg = |i: &Interval<R>| i.hi.lt_zero();
                // The corner that can prove a sign change against Q(p) alone first: the one
                // against g when Q(p) is proven positive, along g when negative. When it does,
                // the other corner is not evaluated (one interval evaluation of Q saved);
                // otherwise both are, and the decision is the four-way test below, so `e` is
                // returned exactly when the four-way test on both corners holds.
                let at_p_neg = neg(&at_p);
                let first = self.q_at_corner(p, &e, if at_p_neg { &up } else { &down });
                if (pos(&at_p) && neg(&first)) || (at_p_neg && pos(&first)) {
                    return e;
                }
                let second = self.q_at_corner(p, &e, if at_p_neg { &down } else { &up });
                let (fp, fm) = if at_p_neg {
                    (first, second)
                } else {
                    (second, first)
                };
                let proven = (pos(&at_p) && neg(&fm))
                    || (neg(&at_p) && pos(&fp))
                    || (pos(&fp) && neg(&fm))
                    || (neg(&fp) && pos(&fm));
                if proven {
                    return e;
                }
            }
            lam *= R::lit(16.0);
        }
        none
    }
}

/// Whether two point boxes share no point (on some axis one lies wholly below the other). A
/// NaN end fails its axis's comparisons.
fn boxes_apart<R: Real>(a: &[Interval<R>; 3], b: &[Interval<R>; 3]) -> bool {
    (0..3).any(|i| a[i].hi < b[i].lo || b[i].hi < a[i].lo)
}

/// `Q(x)` for coefficients `k`, term by term.
fn eval_with<R: Real>(k: &[R; 10], p: &Vec3<R>) -> R {
    let [a, b, c, d, e, f, g, h, i, j] = k;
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

/// `∇Q(x)` for coefficients `k`.
fn gradient_with<R: Real>(k: &[R; 10], p: &Vec3<R>) -> Vec3<R> {
    let [a, b, c, d, e, f, g, h, i, _] = k;
    let two = R::lit(2.0);
    let (x, y, z) = (&p.x, &p.y, &p.z);
    Vec3::new(
        two.clone() * a * x + d.clone() * y + e.clone() * z + g,
        two.clone() * b * y + d.clone() * x + f.clone() * z + h,
        two * c * z + e.clone() * x + f.clone() * y + i,
    )
}

/// The coefficients `(a, b, c)` of `Q(o + t·d)`: the quadratic form at `d`, `∇Q(o)·d`, `Q(o)`.
fn ray_coefficients<R: Real>(k: &[R; 10], o: &Vec3<R>, d: &Vec3<R>) -> (R, R, R) {
    let [ca, cb, cc, cd, ce, cf, cg, ch, ci, _] = k;
    let two = R::lit(2.0);
    let a = ca.clone() * &d.x * &d.x
        + cb.clone() * &d.y * &d.y
        + cc.clone() * &d.z * &d.z
        + cd.clone() * &d.x * &d.y
        + ce.clone() * &d.x * &d.z
        + cf.clone() * &d.y * &d.z;
    let b = two.clone() * ca * &o.x * &d.x
        + two.clone() * cb * &o.y * &d.y
        + two * cc * &o.z * &d.z
        + cd.clone() * (o.x.clone() * &d.y + o.y.clone() * &d.x)
        + ce.clone() * (o.x.clone() * &d.z + o.z.clone() * &d.x)
        + cf.clone() * (o.y.clone() * &d.z + o.z.clone() * &d.y)
        + cg.clone() * &d.x
        + ch.clone() * &d.y
        + ci.clone() * &d.z;
    let c = eval_with(k, o);
    (a, b, c)
}

/// The coefficients of `Q(x − c)` expanded about the world origin (rounded in `R`; exact when
/// `c = 0`): the quadratic part is unchanged, the linear part is `∇Q(−c)`, the constant `Q(−c)`.
fn expand_about_world_origin<R: Real>(k: &[R; 10], c: &Vec3<R>) -> [R; 10] {
    let [a, b, cc, d, e, f, ..] = k;
    let neg_c = Vec3::new(-c.x.clone(), -c.y.clone(), -c.z.clone());
    let lin = gradient_with(k, &neg_c);
    [
        a.clone(),
        b.clone(),
        cc.clone(),
        d.clone(),
        e.clone(),
        f.clone(),
        lin.x,
        lin.y,
        lin.z,
        eval_with(k, &neg_c),
    ]
}

#[cfg(test)]
impl<R: Real> Quadric<R> {
    /// [`Self::bracket`] by its definition: both ends' enclosures at every step.
    fn bracket_by_definition(&self, t: &R, ray: &Ray<R>) -> Option<(R, R)> {
        if !t.is_finite() {
            return None;
        }
        let mut h = R::lit(4.0) * t.ulp();
        for _ in 0..6 {
            let lo = t.clone() - &h;
            let hi = t.clone() + &h;
            let fl = self.eval_interval(&self.f_box(ray, &lo));
            let fh = self.eval_interval(&self.f_box(ray, &hi));
            if (fl.lo.gt_zero() && fh.hi.lt_zero()) || (fl.hi.lt_zero() && fh.lo.gt_zero()) {
                return Some((lo, hi));
            }
            h *= R::lit(16.0);
        }
        None
    }

    /// [`Self::brackets`] by its definition: both brackets, in order.
    fn brackets_by_definition(&self, t0: &R, t1: &R, ray: &Ray<R>) -> Option<[(R, R); 2]> {
        match (
            self.bracket_by_definition(t0, ray),
            self.bracket_by_definition(t1, ray),
        ) {
            (Some(b0), Some(b1)) if t0 < t1 && b0.1 < b1.0 => Some([b0, b1]),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    use super::*;

    /// A value exact in every precision of the list (an `f32` times a power of two), zero half
    /// the time when `sparse`.
    fn value(rng: &mut SmallRng, sparse: bool) -> f64 {
        if sparse && rng.random_bool(0.5) {
            return 0.0;
        }
        let scale = 2f64.powi(rng.random_range(-30..=30));
        f64::from(rng.random::<f32>() - 0.5) * scale
    }

    /// `eval_interval_signs` gives `eval_interval`'s ends (equal as values: only the sign of a
    /// zero end may differ) on random sparse quadrics and random boxes: points, boxes that
    /// contain zero, exact zeros, tiny and huge ends, ends beyond its 2⁶² limit and infinite ones
    /// (where it is `eval_interval` itself). It fails, at every precision, for a variant that
    /// drops the outward step of a sum with a skipped term, and for one without the limit.
    fn sparse_eval_is_the_dense_one<R: Real>() {
        let mut rng = SmallRng::seed_from_u64(0x5eed_0a0d);
        let zero = Vec3::new(R::zero(), R::zero(), R::zero());
        let bounds = Aabb {
            min: zero.clone(),
            max: zero.clone(),
        };
        for case in 0..4000 {
            let coef: [R; 10] = std::array::from_fn(|_| R::lit(value(&mut rng, true)));
            let q = Quadric::from_parts(coef, zero.clone(), bounds.clone());
            let x: [Interval<R>; 3] = std::array::from_fn(|_| {
                let kind = rng.random_range(0..8);
                let a = match kind {
                    0 => 0.0,
                    // Beyond the 2⁶² limit (the dense evaluation; `f32` may overflow).
                    1 => value(&mut rng, false) * 2f64.powi(70),
                    _ => value(&mut rng, false),
                };
                let w = match kind {
                    0 | 2 => 0.0,
                    3 => a.abs() * 2.0,
                    _ => value(&mut rng, false).abs(),
                };
                let lo = R::lit(a);
                match kind {
                    // An infinite end (the dense products of a zero coefficient are NaN there,
                    // whose hull is the whole line).
                    6 => Interval::new(lo, R::infinity()),
                    7 => Interval::new(-R::infinity(), lo),
                    _ => {
                        let hi = lo.clone() + R::lit(w);
                        Interval::new(lo, hi)
                    }
                }
            });
            let (dense, sparse) = (q.eval_interval(&x), q.eval_interval_signs(&x));
            let same = |a: &R, b: &R| a == b || (a.is_nan() && b.is_nan());
            assert!(
                same(&dense.lo, &sparse.lo) && same(&dense.hi, &sparse.hi),
                "case {case}: {:?} over {x:?}: dense {dense:?}, sparse {sparse:?}",
                q.coef
            );
        }
    }

    /// The computed roots of `ray` on `q` in the object frame, `t0 ≤ t1` (the textbook formula:
    /// any estimate will do, these are the values the brackets are asked about).
    fn roots<R: Real>(q: &Quadric<R>, ray: &Ray<R>) -> Option<(R, R)> {
        let (a, b, c) = ray_coefficients(&q.coef, &(&ray.o - &q.origin), &ray.d);
        let disc = b.sqr() - R::lit(4.0) * &a * &c;
        if a.is_zero() || disc.lt_zero() {
            return None;
        }
        let sq = disc.sqrt();
        let two_a = R::lit(2.0) * &a;
        let (r0, r1) = ((-b.clone() - &sq) / &two_a, (sq - &b) / &two_a);
        Some(if r0 <= r1 { (r0, r1) } else { (r1, r0) })
    }

    /// A random quadric about a centre `distance` from the world origin (coefficients of
    /// `value`, the quadratic ones non-negative, so ellipsoids, cylinders and paraboloids, each
    /// zero half the time; the constant puts a point at distance ≈ 1 from the centre on the
    /// surface), and a ray from ≈ 4 units away aimed near that point. (Not the test kit's
    /// queries: `shapes` does not import `testkit`, `tests/module_graph.rs`.)
    fn random_query<R: Real>(rng: &mut SmallRng, distance: f64) -> (Quadric<R>, Ray<R>) {
        let unit = |rng: &mut SmallRng| -> [f64; 3] {
            loop {
                let v: [f64; 3] = std::array::from_fn(|_| rng.random::<f64>() * 2.0 - 1.0);
                let n = v.iter().map(|c| c * c).sum::<f64>().sqrt();
                if n > 0.1 && n <= 1.0 {
                    return v.map(|c| c / n);
                }
            }
        };
        let centre = unit(rng).map(|c| c * distance);
        let mut k = [0.0; 10];
        for (i, c) in k.iter_mut().enumerate().take(9) {
            *c = if i < 3 {
                value(rng, true).abs()
            } else {
                value(rng, true)
            };
        }
        if k[..3].iter().all(|&c| c == 0.0) {
            k[0] = 1.0;
        }
        let p = unit(rng);
        let q = |x: [f64; 3]| {
            k[0] * x[0] * x[0]
                + k[1] * x[1] * x[1]
                + k[2] * x[2] * x[2]
                + k[3] * x[0] * x[1]
                + k[4] * x[0] * x[2]
                + k[5] * x[1] * x[2]
                + k[6] * x[0]
                + k[7] * x[1]
                + k[8] * x[2]
        };
        k[9] = f64::from(-(q(p) as f32));
        let lit3 = |x: [f64; 3]| Vec3::new(R::lit(x[0]), R::lit(x[1]), R::lit(x[2]));
        let round = |x: f64| f64::from(x as f32);
        let world = |x: [f64; 3]| std::array::from_fn(|i| round(centre[i] + x[i]));
        let aim = unit(rng).map(|c| c * 0.05);
        let target = world(std::array::from_fn(|i| p[i] + aim[i]));
        let from = world(unit(rng).map(|c| c * 4.0));
        let d: [f64; 3] = std::array::from_fn(|i| round(target[i] - from[i]));
        let centre = centre.map(round);
        let bounds = Aabb {
            min: lit3(centre.map(|c| c - 2.0)),
            max: lit3(centre.map(|c| c + 2.0)),
        };
        let quadric = Quadric::from_parts(k.map(R::lit), lit3(centre), bounds);
        (quadric, Ray::new(lit3(from), lit3(d)))
    }

    /// `bracket` and `brackets` (which skip evaluations and order the two roots) give what
    /// their definitions give (every step's enclosures, both roots in turn) on random quadric
    /// queries at distances 1, 10 and 10³ ([`random_query`]): at the computed roots, at values a few ulps
    /// and a few per cent off, at equal roots, and for a ray spawned from each root's point
    /// (a root within rounding of 0, the case the skips are for). It fails when the skip of
    /// boxes that share a point looks at one coordinate instead of all three, when a step skips
    /// the end at `hi` also for an enclosure at `lo` that is negative, when the early end
    /// (`no_later_step_apart`) gives up without looking at the last step (in `f64`, `mp:53` and
    /// `mp:256`; `f32` does not take it), and when the pair drops the test that the brackets
    /// are disjoint.
    fn bracket_pairs_are_the_definition<R: Real>() {
        let mut rng = SmallRng::seed_from_u64(0xb7ac_4e75);
        let mut checked = [0usize; 2];
        for (i, distance) in (0..300u64).flat_map(|i| [(i, 1.0), (i, 10.0), (i, 1e3)]) {
            let (q, ray) = random_query::<R>(&mut rng, distance);
            let Some((t0, t1)) = roots(&q, &ray) else {
                continue;
            };
            let mut rays = vec![ray.clone()];
            for t in [&t0, &t1] {
                // From the root's point, onwards and back along the ray, and sideways.
                let p = ray.at(t);
                for d in [
                    ray.d.clone(),
                    -ray.d.clone(),
                    Vec3::new(ray.d.y.clone(), ray.d.z.clone(), ray.d.x.clone()),
                ] {
                    rays.push(Ray::new(p.clone(), d));
                }
            }
            for r in &rays {
                let Some((t0, t1)) = roots(&q, r) else {
                    continue;
                };
                let near = |t: &R, k: f64| t.clone() * R::lit(1.0 + k);
                let ts = [
                    t0.clone(),
                    t1.clone(),
                    t0.step_ulps(3),
                    t1.step_ulps(-40),
                    near(&t0, 0.03),
                    near(&t1, -0.01),
                ];
                for t in &ts {
                    let got = q.bracket(t, r);
                    assert!(
                        got == q.bracket_by_definition(t, r),
                        "query {i} at {distance}: t = {t:?}"
                    );
                    checked[0] += usize::from(got.is_some());
                }
                // Apart, equal, and a value or two apart (whose brackets overlap).
                let (t0_up, t1_down) = (t0.step_ulps(1), t1.step_ulps(-2));
                let pairs = [
                    (&t0, &t1),
                    (&t0, &t0),
                    (&ts[2], &t1),
                    (&t0, &ts[3]),
                    (&t0, &t0_up),
                    (&t1_down, &t1),
                ];
                for (a, b) in pairs {
                    let got = q.brackets(a, b, r);
                    assert!(
                        got == q.brackets_by_definition(a, b, r),
                        "query {i} at {distance}: roots {a:?}, {b:?}"
                    );
                    checked[1] += usize::from(got.is_some());
                }
            }
        }
        // Both kinds of answer were seen.
        assert!(
            checked[0] > 1000 && checked[1] > 500,
            "too few brackets: {checked:?}"
        );
    }

    crate::per_precision_tests!(
        sparse_eval_is_the_dense_one,
        bracket_pairs_are_the_definition
    );
}
