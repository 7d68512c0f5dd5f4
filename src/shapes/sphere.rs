//! Sphere: the algebraic, geometric and Haines et al. formulations.

use crate::geometry::{Ray, Vec3};
use crate::real::tracked::underflow_term;
use crate::real::{Interval, Real, Tracked};

use super::{interval_dot, interval_vec, nearest_root, ExactRoots, Hit, ShapeError};

/// A sphere `|x − center| = radius`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sphere<R> {
    /// Centre.
    pub center: Vec3<R>,
    /// Radius (> 0).
    pub radius: R,
}

// The names (command line, tables) are clap `ValueEnum`'s: the variant in kebab case.
super::method_enum! {
/// How to intersect a sphere.
pub enum SphereMethod {
    /// The quadratic formula on `|o + t·d − c|² = r²` (lecture slide 43).
    Algebraic,
    /// Project the centre onto the ray and solve in the plane of ray and centre (slide 44).
    Geometric,
    /// Haines et al., RTG ch. 7: cancellation-free discriminant `r² − |f − (f·d̂)d̂|²`, the stable
    /// root `q`, and the hit point re-projected onto the sphere (as pbrt-v4 and Mitsuba 3 do).
    Haines,
}
}

impl<R: Real> Sphere<R> {
    /// A sphere; the centre must be finite and the radius finite and positive.
    ///
    /// # Errors
    /// [`ShapeError`] naming the bad field.
    pub fn new(center: Vec3<R>, radius: R) -> Result<Self, ShapeError> {
        if !center.is_finite() {
            return Err(ShapeError::NotFinite { field: "center" });
        }
        if !radius.is_finite() {
            return Err(ShapeError::NotFinite { field: "radius" });
        }
        if radius <= R::zero() {
            return Err(ShapeError::NotPositive { field: "radius" });
        }
        Ok(Sphere { center, radius })
    }

    /// The nearest hit in `(t_min, t_max)` with formulation `m`; `None` for invalid rays.
    #[must_use]
    pub fn intersect(&self, m: SphereMethod, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        if R::CERTIFIED {
            return super::certified::intersect(
                &super::Shape::Sphere(self.clone()),
                ray,
                t_min,
                t_max,
            );
        }
        if !ray.is_valid() {
            return None;
        }
        match m {
            SphereMethod::Algebraic => self.intersect_algebraic(ray, t_min, t_max),
            SphereMethod::Geometric => self.intersect_geometric(ray, t_min, t_max),
            SphereMethod::Haines => self.intersect_haines(ray, t_min, t_max),
        }
    }

    /// Slide 43: `a t² + b t + c = 0` with `a = d·d`, `b = 2 d·(o − c)`, `c = |o − c|² − r²`, and
    /// the textbook roots `(−b ± √(b² − 4ac)) / 2a`. Both known weaknesses are kept on purpose:
    /// `b² − 4ac` cancels for grazing rays and `−b + √…` cancels for the far root.
    fn intersect_algebraic(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        let oc = &ray.o - &self.center;
        let a = ray.d.length_squared();
        let b = R::lit(2.0) * ray.d.dot(&oc);
        let c = oc.length_squared() - self.radius.sqr();
        // The discriminant, as written on the slide.
        let disc = b.sqr() - R::lit(4.0) * &a * &c;
        if disc.lt_zero() {
            return None;
        }
        let sq = disc.sqrt();
        let two_a = R::lit(2.0) * &a;
        let t0 = (-b.clone() - &sq) / &two_a;
        let t1 = (-b + &sq) / &two_a;
        let t = nearest_root(t0, t1, t_min, t_max)?;
        Some(self.hit_on_ray(ray, t))
    }

    /// Slide 44: `L = c − o`, `t_ca = L·d / d·d` (the foot of the perpendicular from the centre),
    /// `d² = |L|² − t_ca²·(d·d)` (squared distance from centre to the line), miss when `d² > r²`,
    /// otherwise `t_hc = √((r² − d²) / d·d)` and the roots `t_ca ∓ t_hc`.
    fn intersect_geometric(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        let l = &self.center - &ray.o;
        let dd = ray.d.length_squared();
        let tca = l.dot(&ray.d) / &dd;
        let d2 = l.length_squared() - tca.sqr() * &dd;
        let r2 = self.radius.sqr();
        if d2 > r2 {
            return None;
        }
        let thc = ((r2 - d2) / &dd).sqrt();
        let t0 = tca.clone() - &thc;
        let t1 = tca + &thc;
        let t = nearest_root(t0, t1, t_min, t_max)?;
        Some(self.hit_on_ray(ray, t))
    }

    /// Haines et al. (RTG ch. 7), with pbrt-v4's factored form of the discriminant.
    fn intersect_haines(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Hit<R>> {
        let f = &ray.o - &self.center;
        let a = ray.d.length_squared();
        // Half of the usual b, negated: roots are (b' ± √Δ') / a with Δ' = b'² − a·c.
        let b_half = -f.dot(&ray.d);
        let c = f.length_squared() - self.radius.sqr();
        // l = f − (f·d / d·d)·d is the vector from the centre to the closest point of the line;
        // Δ' = a·(r² − |l|²) = a·(r − |l|)(r + |l|). Forming |l| first and factoring the
        // difference of squares avoids the cancellation of b'² − a·c for grazing rays.
        let l = f.add_scaled(&ray.d, &(b_half.clone() / &a));
        let l_len = l.length();
        let disc = a.clone() * ((self.radius.clone() - &l_len) * (self.radius.clone() + &l_len));
        if disc.lt_zero() {
            return None;
        }
        // The stable root: q = b' + sign(b')·√Δ' never cancels; the roots are q/a and c/q.
        let sq = disc.sqrt();
        let q = if b_half.is_sign_negative() {
            b_half - &sq
        } else {
            b_half + &sq
        };
        let (mut t0, mut t1) = if q.is_zero() {
            // b' = Δ' = 0: the origin is on the sphere and the ray grazes it there.
            (R::zero(), R::zero())
        } else {
            (c / &q, q.clone() / &a)
        };
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        let t = nearest_root(t0, t1, t_min, t_max)?;
        // Re-project the hit point onto the sphere: p ← c + (p − c)·r/|p − c|. The projected
        // point's error no longer grows with the error of t (pbrt-v4, Mitsuba 3).
        let p_ray = ray.at(&t);
        let local = &p_ray - &self.center;
        let len = local.length();
        if len.is_zero() || !len.is_finite() {
            // No radial direction to re-project along: the computed point is the centre itself
            // (a radius below the coordinates' ulp) or |p − c|² overflowed. Keep the point on the
            // ray with its a-posteriori bound instead of dividing by 0 or ∞ (which gave NaN).
            return Some(self.hit_on_ray(ray, t));
        }
        let local = local.scale(&(self.radius.clone() / len));
        let p = &self.center + &local;
        // pbrt-v4's bound for the re-projected point is γ(5)·|p_local|; adding the centre back
        // rounds once more, which γ(1)·|p| covers.
        let g5 = R::gamma(5);
        let g1 = R::gamma(1);
        let p_error = Vec3::new(
            g5.clone() * local.x.abs() + g1.clone() * p.x.abs(),
            g5.clone() * local.y.abs() + g1.clone() * p.y.abs(),
            g5 * local.z.abs() + g1 * p.z.abs(),
        );
        let n = super::unit_normal(&local);
        Some(Hit {
            t,
            p,
            n,
            bary: None,
            p_error,
        })
    }

    /// The hit at `t` with `p = o + t·d` left on the ray (no re-projection), its normal, and an
    /// a-posteriori error bound: the residual `|p − c|² − r²` enclosed in interval arithmetic,
    /// divided by `|p − c| + r ≥ r`, bounds the distance from `p` to the exact sphere (the radial
    /// projection of `p` is a sphere point at exactly that distance).
    fn hit_on_ray(&self, ray: &Ray<R>, t: R) -> Hit<R> {
        let p = ray.at(&t);
        let local = &p - &self.center;
        // At the centre itself the normal is undefined; face the incoming ray.
        let n = if local.is_zero() {
            super::unit_normal(&-&ray.d)
        } else {
            super::unit_normal(&local)
        };
        let pi = interval_vec(&p);
        let ci = interval_vec(&self.center);
        let d0 = &pi[0] - &ci[0];
        let d1 = &pi[1] - &ci[1];
        let d2 = &pi[2] - &ci[2];
        let r2 = Interval::point(self.radius.clone()).sqr();
        let residual = &(&(&d0.sqr() + &d1.sqr()) + &d2.sqr()) - &r2;
        let dist = (residual.max_abs() / &self.radius).up_one_rounding();
        Hit {
            t,
            p,
            n,
            bary: None,
            p_error: Vec3::new(dist.clone(), dist.clone(), dist),
        }
    }

    /// An enclosure of the exact nearest hit's parameter in `(t_min, t_max)` (for
    /// [`super::Shape::hit_bound`]), or `None` when no exact hit exists.
    ///
    /// pbrt-v4's interval sphere roots, from the exact inputs: `f = o − c`, `a = d·d`,
    /// `b' = −f·d`, `c' = |f|² − r²`, all enclosed. The discriminant `Δ' = b'² − a·c'` is enclosed
    /// in Haines' form `a·(r² − |l|²)` with `l = f + (b'/a)·d` (an exact identity: the interval
    /// of `l` is only `u·|f|` wide, so grazing rays far away keep a tight `Δ'`, where `b'² − a·c'`
    /// would be `u·|f|²` wide). `Δ'` certainly negative: the exact ray misses. Otherwise `√Δ'`
    /// of its non-negative part encloses the exact root, and the roots are `q/a` and `c'/q` with
    /// `q = b' + sign(b')·√Δ'` (no cancellation) when the sign of `b'` is certain, else
    /// `(b' ∓ √Δ')/a` directly; either way an exact identity, enclosed. With `a > 0` the smaller
    /// exact root is `(b' − √Δ')/a`, so the pair is in increasing order and
    /// `nearest_exact_root` picks the one the oracle reports.
    #[must_use]
    pub fn exact_t_enclosure(&self, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Interval<R>> {
        self.exact_roots(ray).enclosure(t_min, t_max)
    }

    /// The enclosures behind [`Self::exact_t_enclosure`] (its documentation): the two roots in
    /// increasing exact order, which certainly exist when `Δ'` is certainly positive.
    pub(crate) fn exact_roots(&self, ray: &Ray<R>) -> ExactRoots<R> {
        let pt = |x: &R| Interval::point(x.clone());
        let f: [Interval<R>; 3] = std::array::from_fn(|i| &pt(&ray.o[i]) - &pt(&self.center[i]));
        let d = interval_vec(&ray.d);
        let sumsq = |v: &[Interval<R>; 3]| &(&v[0].sqr() + &v[1].sqr()) + &v[2].sqr();
        let a = sumsq(&d);
        let b = -interval_dot(&f, &d);
        let r2 = pt(&self.radius).sqr();
        let c = &sumsq(&f) - &r2;
        // Haines' discriminant: the closest point of the line to the centre, l = f + (b'/a)·d.
        let s = &b / &a;
        let l: [Interval<R>; 3] = std::array::from_fn(|i| &f[i] + &(&s * &d[i]));
        let disc = &a * &(&r2 - &sumsq(&l));
        if disc.hi.lt_zero() {
            return ExactRoots::None;
        }
        let exist = disc.lo.gt_zero().then_some(true);
        ordered_roots(&a, &b, &c, &disc, exist)
    }

    /// The static filter of the certified intersector ([`crate::shapes::certified`]): the same
    /// quadratic `a·t² − 2b'·t + c' = 0` (`f = o − c₀`, `a = d·d`, `b' = −d·f`, `c' = f·f − r²`)
    /// and its discriminant `Δ' = b'² − a·c'` evaluated in plain `R` with the forward error
    /// bounds of [`Tracked`] — a handful of extra operations where the interval form of
    /// [`Self::exact_roots`] needs four products per product. `Δ'` certainly negative: no exact
    /// root; certainly positive: the roots exist and are enclosed from the four enclosures, as
    /// there; within its bound of zero (a tangent ray, or the cancellation of `b'² − a·c'` for a
    /// sphere small against its distance, which Haines' form avoids): no claim, and the interval
    /// filter decides. `weak` drops the bounds (the test-only variant).
    pub(crate) fn static_roots(&self, ray: &Ray<R>, weak: bool) -> ExactRoots<R> {
        let lam = underflow_term::<R>();
        let f: [Tracked<R>; 3] = std::array::from_fn(|i| Tracked::diff(&ray.o[i], &self.center[i]));
        let d: [Tracked<R>; 3] = std::array::from_fn(|i| Tracked::exact(&ray.d[i]));
        let a = Tracked::dot(&d, &d, &lam);
        let b = Tracked::dot(&d, &f, &lam).neg();
        let r = Tracked::exact(&self.radius);
        let c = Tracked::dot(&f, &f, &lam).sub(&r.mul(&r, &lam));
        let disc = b.mul(&b, &lam).sub(&a.mul(&c, &lam));
        match disc.sign(weak) {
            -1 => ExactRoots::None,
            1 => static_ordered_roots(&a, &b, &c, &disc, weak).unwrap_or_else(|| {
                ordered_roots(
                    &a.interval(weak),
                    &b.interval(weak),
                    &c.interval(weak),
                    &disc.interval(weak),
                    Some(true),
                )
            }),
            _ => ExactRoots::NoClaim,
        }
    }
}

/// The roots of [`ordered_roots`] from [`Tracked`] quantities by relative error bounds, with no
/// interval operation: `None` (the caller takes the interval form) unless every quantity is
/// known to a relative error `ρ = e/|x̂|` of at most `2⁻¹⁰` — in particular unless the signs of
/// `b'` and `c'` are certain, which a ray starting on the sphere (`c' ≈ 0`) does not give.
///
/// With `ρ` the relative bounds of `a`, `b'`, `c'`, `Δ'` (certainly positive): `√Δ'` has
/// `ρ ≤ ρ_Δ + u` (to first order; `|√(1 + θ) − 1| ≤ |θ|`); `q = b' + sign(b')·√Δ'` adds two
/// terms of one sign, `ρ ≤ (ρ_b·|b'| + ρ_√·√Δ')/(|b'| + √Δ') + u`; a quotient `x/y` has `ρ ≤ (ρ_x + ρ_y + u)/(1 −
/// ρ_y − u)`, taken as `(ρ_x + ρ_y + u)·(1 + 4(ρ_y + u))` (valid for `ρ_y + u ≤ ¼`). Each such
/// `ρ` is computed from positive terms in a dozen roundings, so it is raised by `1 + 32u`;
/// a root `r̂` is then enclosed by `[fl(r̂ − E), fl(r̂ + E)]` with `E = fl((ρ + 3u)·|r̂|) + η`,
/// the `3u` covering the rounding of `E` and of the endpoints (as [`Tracked::interval`]).
fn static_ordered_roots<R: Real>(
    a: &Tracked<R>,
    b: &Tracked<R>,
    c: &Tracked<R>,
    disc: &Tracked<R>,
    weak: bool,
) -> Option<ExactRoots<R>> {
    let u = R::unit_roundoff();
    let limit = R::lit(2f64.powi(-10));
    let rho = |x: &Tracked<R>| -> Option<R> {
        let r = x.bound(weak) / x.v.abs();
        (r.is_finite() && r <= limit).then_some(r)
    };
    let (ra, rb, rc, rd) = (rho(a)?, rho(b)?, rho(c)?, rho(disc)?);
    let quotient =
        |rx: &R, ry: &R| (rx.clone() + ry + &u) * (R::one() + R::lit(4.0) * (ry.clone() + &u));
    let sq = disc.v.sqrt();
    let r_sq = rd.clone() + &u;
    // The two terms' errors weighted by their sizes: √Δ' is much smaller than |b'| for a
    // grazing ray, and its larger relative error must not be charged to all of q.
    let (abs_b, abs_sq) = (b.v.abs(), sq.abs());
    let r_q = (rb.clone() * &abs_b + r_sq * &abs_sq) / (abs_b + abs_sq) + &u;
    let q = if b.v.is_sign_negative() {
        b.v.clone() - &sq
    } else {
        b.v.clone() + &sq
    };
    let raise = R::one() + R::lit(32.0) * u.clone();
    let enclose = |r: R, rho: R| -> Interval<R> {
        let e = (rho * &raise + R::lit(3.0) * u.clone()) * r.abs() + R::zero().next_up();
        let e = if weak { R::zero() } else { e };
        Interval {
            lo: r.clone() - &e,
            hi: r + e,
        }
    };
    let big = enclose(q.clone() / &a.v, quotient(&r_q, &ra));
    let small = enclose(c.v.clone() / &q, quotient(&rc, &r_q));
    if !big.lo.is_finite() || !big.hi.is_finite() || !small.lo.is_finite() || !small.hi.is_finite()
    {
        return None;
    }
    // q > 0: q/a is the larger root, c'/q the smaller; q < 0: the other way round.
    let (r0, r1) = if q.is_sign_negative() {
        (big, small)
    } else {
        (small, big)
    };
    Some(ExactRoots::ascending(r0, r1, Some(true)))
}

/// The two roots `(b' ± √Δ')/a` enclosed in increasing exact order from enclosures of `a > 0`,
/// `b'`, `c'` and `Δ'`, by the stable form (no cancellation between `b'` and `√Δ'`): `q = b' +
/// sign(b')·√Δ'`, roots `q/a` and `c'/q`; both differences when the sign of `b'` is in doubt.
fn ordered_roots<R: Real>(
    a: &Interval<R>,
    b: &Interval<R>,
    c: &Interval<R>,
    disc: &Interval<R>,
    exist: Option<bool>,
) -> ExactRoots<R> {
    let sq = disc.sqrt();
    let zero = R::zero();
    let (r0, r1) = if b.lo > zero {
        // q > 0: q/a is the larger root, c'/q = (b' − √Δ')/a the smaller.
        let q = b + &sq;
        (c / &q, &q / a)
    } else if b.hi < zero {
        // q < 0: q/a is the smaller root.
        let q = b - &sq;
        (&q / a, c / &q)
    } else {
        (&(b - &sq) / a, &(b + &sq) / a)
    };
    ExactRoots::ascending(r0, r1, exist)
}
