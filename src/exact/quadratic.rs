//! Exact answers where a square root appears: spheres and clipped quadrics.
//!
//! Substituting the ray into the surface gives `a t² + b t + c = 0` with rational `a, b, c`. The
//! discriminant `Δ = b² − 4ac` is rational, so its sign is exact. A root `(−b ± √Δ)/2a` is kept
//! symbolically ([`QuadraticRoot`]): comparing it with a rational `q` reduces to comparing `±√Δ`
//! with the rational `X = 2aq + b`, which is decided by signs and by `Δ` vs `X²`, all exact.

use std::cmp::Ordering;

use rug::float::Round;
use rug::{Float, Rational};

use super::rational::{dot, sub, Q3};
use super::{ExactHit, ExactT, Feature};

/// The root `(−b + sign·√disc) / two_a` of a quadratic with rational coefficients.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadraticRoot {
    /// `2a` (non-zero).
    pub two_a: Rational,
    /// `b`.
    pub b: Rational,
    /// `Δ = b² − 4ac ≥ 0`, not the square of a rational (else the root is rational).
    pub disc: Rational,
    /// `+1` or `−1`: which root.
    pub sign: i8,
}

/// The exact square root of a rational when it is the square of a rational.
#[must_use]
pub fn rational_sqrt(q: &Rational) -> Option<Rational> {
    if *q < 0 {
        return None;
    }
    let (n, d) = (q.numer(), q.denom());
    if n.is_perfect_square() && d.is_perfect_square() {
        Some(Rational::from((n.clone().sqrt(), d.clone().sqrt())))
    } else {
        None
    }
}

impl QuadraticRoot {
    /// The root as a rational when `Δ` is the square of a rational (only for a hand-built root:
    /// [`roots`] returns such roots as [`ExactT::Rational`]). Such a root can sit exactly on a
    /// rounding tie, where refining an enclosure never decides, so it is rounded exactly instead.
    #[must_use]
    pub fn as_rational(&self) -> Option<Rational> {
        let s = rational_sqrt(&self.disc)?;
        let num = if self.sign > 0 {
            s - &self.b
        } else {
            -(s + &self.b)
        };
        Some(num / &self.two_a)
    }

    /// Exact comparison of the root with the rational `q`.
    #[must_use]
    pub fn cmp_rational(&self, q: &Rational) -> Ordering {
        // root − q = (sign·√Δ − X) / 2a with X = 2a·q + b.
        let x = Rational::from(&self.two_a * q) + &self.b;
        let x2 = Rational::from(&x * &x);
        // sign(s·√Δ − X):
        let s = if self.sign > 0 {
            // √Δ − X: positive when X < 0, else the sign of Δ − X².
            if x < 0 {
                Ordering::Greater
            } else {
                self.disc.cmp(&x2)
            }
        } else {
            // −√Δ − X = −(√Δ + X): negative when X > 0, else the sign of −(Δ − X²).
            if x > 0 {
                Ordering::Less
            } else {
                self.disc.cmp(&x2).reverse()
            }
        };
        if self.two_a < 0 {
            s.reverse()
        } else {
            s
        }
    }

    /// An enclosure `[lo, hi]` of the root at `prec` bits: `√Δ` rounded down and up, then the
    /// numerator and the division by `2a` each rounded outward.
    #[must_use]
    pub fn enclose(&self, prec: u32) -> (Float, Float) {
        let w = prec + 16;
        let mut sq_lo = Float::with_val_round(w, &self.disc, Round::Down).0;
        sq_lo.sqrt_round(Round::Down);
        let mut sq_hi = Float::with_val_round(w, &self.disc, Round::Up).0;
        sq_hi.sqrt_round(Round::Up);
        let minus_b = Rational::from(-&self.b);
        // Numerator −b + s·√Δ, as an interval.
        let (n_lo, n_hi) = if self.sign > 0 {
            (
                Float::with_val_round(w, &sq_lo + &minus_b, Round::Down).0,
                Float::with_val_round(w, &sq_hi + &minus_b, Round::Up).0,
            )
        } else {
            (
                Float::with_val_round(w, -sq_hi.clone() + &minus_b, Round::Down).0,
                Float::with_val_round(w, -sq_lo.clone() + &minus_b, Round::Up).0,
            )
        };
        let (lo_num, hi_num) = if self.two_a > 0 {
            (n_lo, n_hi)
        } else {
            (n_hi, n_lo)
        };
        let lo = Float::with_val_round(prec, &lo_num / &self.two_a, Round::Down).0;
        let hi = Float::with_val_round(prec, &hi_num / &self.two_a, Round::Up).0;
        (lo, hi)
    }
}

/// The two roots of `a t² + b t + c` (a ≠ 0) in increasing order, exactly; `None` when `Δ < 0`.
#[must_use]
pub fn roots(a: &Rational, b: &Rational, c: &Rational) -> Option<[ExactT; 2]> {
    let disc = Rational::from(b * b) - Rational::from(4) * a * c;
    if disc < 0 {
        return None;
    }
    let two_a = Rational::from(2) * a;
    let make = |sign: i8| match rational_sqrt(&disc) {
        Some(s) => {
            let num = if sign > 0 { s - b } else { -(s + b) };
            ExactT::Rational(num / &two_a)
        }
        None => ExactT::Quadratic(QuadraticRoot {
            two_a: two_a.clone(),
            b: b.clone(),
            disc: disc.clone(),
            sign,
        }),
    };
    // With 2a > 0 the minus root is the smaller one.
    if two_a > 0 {
        Some([make(-1), make(1)])
    } else {
        Some([make(1), make(-1)])
    }
}

/// The exact ray–sphere hit: the nearer root of `|o + t·d − c|² = r²` in `(t_min, t_max)`.
#[must_use]
pub fn sphere(
    c: &Q3,
    r: &Rational,
    o: &Q3,
    d: &Q3,
    t_min: &Rational,
    t_max: &Rational,
) -> Option<ExactHit> {
    let f = sub(o, c);
    let a = dot(d, d);
    let b = Rational::from(2) * dot(d, &f);
    let cc = dot(&f, &f) - Rational::from(r * r);
    let [t0, t1] = roots(&a, &b, &cc)?;
    [t0, t1]
        .into_iter()
        .find(|t| t.in_open_range(t_min, t_max))
        .map(|t| ExactHit {
            t,
            feature: Feature::Interior,
            bary: None,
        })
}

/// The coefficients `(a, b, c)` of `Q(o + t·d)` for `Q = [A..J]`.
#[must_use]
pub fn quadric_coefficients(k: &[Rational; 10], o: &Q3, d: &Q3) -> (Rational, Rational, Rational) {
    let m = |x: &Rational, y: &Rational| Rational::from(x * y);
    let [a_, b_, c_, d_, e_, f_, g_, h_, i_, j_] = k;
    let (ox, oy, oz) = (&o[0], &o[1], &o[2]);
    let (dx, dy, dz) = (&d[0], &d[1], &d[2]);
    let a = m(a_, &m(dx, dx))
        + m(b_, &m(dy, dy))
        + m(c_, &m(dz, dz))
        + m(d_, &m(dx, dy))
        + m(e_, &m(dx, dz))
        + m(f_, &m(dy, dz));
    let two = Rational::from(2);
    let b = m(
        &two,
        &(m(a_, &m(ox, dx)) + m(b_, &m(oy, dy)) + m(c_, &m(oz, dz))),
    ) + m(d_, &(m(ox, dy) + m(oy, dx)))
        + m(e_, &(m(ox, dz) + m(oz, dx)))
        + m(f_, &(m(oy, dz) + m(oz, dy)))
        + m(g_, dx)
        + m(h_, dy)
        + m(i_, dz);
    let c = m(a_, &m(ox, ox))
        + m(b_, &m(oy, oy))
        + m(c_, &m(oz, oz))
        + m(d_, &m(ox, oy))
        + m(e_, &m(ox, oz))
        + m(f_, &m(oy, oz))
        + m(g_, ox)
        + m(h_, oy)
        + m(i_, oz)
        + j_;
    (a, b, c)
}

/// Whether the point `o + t·d` of an exact `t` lies in the closed box, and whether on its boundary.
/// Each coordinate test `min_i ≤ o_i + t·d_i ≤ max_i` is a comparison of `t` with a rational.
fn in_bounds(t: &ExactT, min: &Q3, max: &Q3, o: &Q3, d: &Q3) -> Option<bool> {
    let mut on_boundary = false;
    for i in 0..3 {
        if d[i] == 0 {
            if o[i] < min[i] || o[i] > max[i] {
                return None;
            }
            on_boundary |= o[i] == min[i] || o[i] == max[i];
            continue;
        }
        // t at the two planes, ordered along the ray.
        let mut lo = Rational::from(&min[i] - &o[i]) / &d[i];
        let mut hi = Rational::from(&max[i] - &o[i]) / &d[i];
        if lo > hi {
            std::mem::swap(&mut lo, &mut hi);
        }
        let cl = t.cmp_rational(&lo);
        let ch = t.cmp_rational(&hi);
        if cl == Ordering::Less || ch == Ordering::Greater {
            return None;
        }
        on_boundary |= cl == Ordering::Equal || ch == Ordering::Equal;
    }
    Some(on_boundary)
}

/// The exact ray–quadric hit: the nearest root in `(t_min, t_max)` whose point lies in the closed
/// clipping box. A quadric that degenerates to linear along the ray (`a = 0`) has the root `−c/b`.
#[must_use]
pub fn quadric(
    k: &[Rational; 10],
    min: &Q3,
    max: &Q3,
    o: &Q3,
    d: &Q3,
    t_min: &Rational,
    t_max: &Rational,
) -> Option<ExactHit> {
    let (a, b, c) = quadric_coefficients(k, o, d);
    let candidates: Vec<ExactT> = if a == 0 {
        if b == 0 {
            // Q is constant along the line: the whole line lies on the surface (c = 0) or off
            // it. Either way there is no isolated hit, the convention of a ray in a triangle's
            // plane; decided exactly, not a default.
            return None;
        }
        vec![ExactT::Rational(-c / b)]
    } else {
        roots(&a, &b, &c)?.to_vec()
    };
    for t in candidates {
        if !t.in_open_range(t_min, t_max) {
            continue;
        }
        if let Some(boundary) = in_bounds(&t, min, max, o, d) {
            return Some(ExactHit {
                t,
                feature: if boundary {
                    Feature::Boundary
                } else {
                    Feature::Interior
                },
                bary: None,
            });
        }
    }
    None
}
