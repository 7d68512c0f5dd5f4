//! Exact arithmetic on the queries' numbers: exact ray parameters ([`ExactT`]: a rational or a
//! quadratic irrational, correctly rounded on demand), the exact solvers for each family on
//! rational inputs ([`rational`]: triangles, planes, discs, boxes; [`quadratic`]: spheres and
//! quadrics), and ULP errors against exact values.
//!
//! This layer knows numbers and vectors, not shapes: [`crate::oracle`] maps a [`crate::shapes`]
//! shape onto these solvers, and the certified quadric calls [`quadric_hit`] for the cases its
//! float filter cannot decide, so neither of the two imports the other back.

pub mod quadratic;
pub mod rational;

use std::cmp::Ordering;

use rug::float::Round;
use rug::{Float, Rational};

use crate::geometry::{Ray, Vec3};
use crate::real::Real;

pub use quadratic::QuadraticRoot;
use rational::Q3;

/// An exact ray parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum ExactT {
    /// A rational value (planes, triangles, boxes; quadrics whose discriminant is a square).
    Rational(Rational),
    /// A quadratic irrational `(−b ± √Δ) / 2a`.
    Quadratic(QuadraticRoot),
}

impl ExactT {
    /// Exact comparison with a rational.
    #[must_use]
    pub fn cmp_rational(&self, q: &Rational) -> Ordering {
        match self {
            ExactT::Rational(t) => t.cmp(q),
            ExactT::Quadratic(r) => r.cmp_rational(q),
        }
    }

    /// An enclosure `[lo, hi]` of the value with `prec`-bit MPFR endpoints (directed rounding).
    #[must_use]
    pub fn enclose(&self, prec: u32) -> (Float, Float) {
        match self {
            ExactT::Rational(t) => (
                Float::with_val_round(prec, t, Round::Down).0,
                Float::with_val_round(prec, t, Round::Up).0,
            ),
            ExactT::Quadratic(r) => r.enclose(prec),
        }
    }

    /// The value correctly rounded to nearest (ties to even) at `prec` bits.
    ///
    /// # Panics
    /// When the rounding cannot be decided (see [`ExactT::round`]).
    #[must_use]
    pub fn to_float(&self, prec: u32) -> Float {
        // Rounding to nearest at `prec` bits is monotone, as rounding to `R` is: the same
        // refinement as `round` decides it.
        self.round_with(prec, |q| Float::with_val(prec, q))
    }

    /// The value correctly rounded (to nearest, ties to even) to `R`.
    ///
    /// For a rational this is one rounding. For a quadratic irrational the enclosure is refined
    /// until both endpoints round to the same `R` value; rounding is monotone, so the exact value
    /// rounds there too. An irrational is never a rounding boundary (those are dyadic), so the
    /// refinement terminates; a root given as [`ExactT::Quadratic`] whose discriminant is a
    /// perfect square is rational and is rounded exactly.
    ///
    /// # Panics
    /// When an enclosure is not finite (beyond MPFR's exponent range) or the refinement has not
    /// decided at 2²⁰ bits: the oracle then cannot decide, and says so with the query rather than
    /// return a guess.
    #[must_use]
    pub fn round<R: Real>(&self) -> R {
        self.round_with(R::MANTISSA_BITS, |q| R::from_rational(q))
    }

    /// Correct rounding by a monotone rounding `f` of rationals to a `bits`-bit format (Ziv's
    /// strategy for the irrational case).
    fn round_with<T: PartialEq + std::fmt::Debug>(
        &self,
        bits: u32,
        f: impl Fn(&Rational) -> T,
    ) -> T {
        let r = match self {
            ExactT::Rational(t) => return f(t),
            ExactT::Quadratic(r) => r,
        };
        if let Some(q) = r.as_rational() {
            return f(&q);
        }
        // Start 32 bits above the target: the endpoints then round alike unless the root lies
        // within about 2⁻³² ulp of a rounding boundary.
        let mut prec = bits + 32;
        loop {
            let (lo, hi) = r.enclose(prec);
            let (Some(lo), Some(hi)) = (lo.to_rational(), hi.to_rational()) else {
                panic!(
                    "oracle: the {prec}-bit enclosure of the root {r:?} is not finite \
                     ({lo} .. {hi}); its rounding to {bits} bits cannot be decided"
                );
            };
            let (a, b) = (f(&lo), f(&hi));
            if a == b {
                return a;
            }
            prec *= 2;
            assert!(
                prec < 1 << 20,
                "oracle: rounding of the root {r:?} to {bits} bits not decided at {prec} bits \
                 (enclosure rounds to {a:?} .. {b:?})"
            );
        }
    }

    /// Exact comparison of two exact parameters (two hits on one ray: which is closer).
    ///
    /// Rationals compare directly, a root with a rational by [`QuadraticRoot::cmp_rational`].
    /// Two roots `x = p₁ + q₁√Δ₁` and `y = p₂ + q₂√Δ₂` (`p = −b/2a`, `q = ±1/2a`): the sign of
    /// `x − y = A + B√Δ₁ + C√Δ₂` with `A = p₁ − p₂`, `B = q₁`, `C = −q₂` is decided by squaring
    /// (`sign_of_root_sum`): `u = A + B√Δ₁` and `v = C√Δ₂` have known signs; when they differ,
    /// `sign(u + v) = sign(u)·sign(u² − v²)` and `u² − v² = (A² + B²Δ₁ − C²Δ₂) + 2AB√Δ₁` is
    /// again of the one-root form. No enclosure, no precision to choose: exact.
    #[must_use]
    pub fn cmp_exact(&self, other: &ExactT) -> Ordering {
        match (self, other) {
            (ExactT::Rational(a), ExactT::Rational(b)) => a.cmp(b),
            (ExactT::Quadratic(r), ExactT::Rational(q)) => r.cmp_rational(q),
            (ExactT::Rational(q), ExactT::Quadratic(r)) => r.cmp_rational(q).reverse(),
            (ExactT::Quadratic(x), ExactT::Quadratic(y)) => {
                let parts = |r: &QuadraticRoot| {
                    let p = -Rational::from(&r.b / &r.two_a);
                    let q = Rational::from(i32::from(r.sign)) / &r.two_a;
                    (p, q)
                };
                let (p1, q1) = parts(x);
                let (p2, q2) = parts(y);
                let a = p1 - p2;
                let u = sign_of_root_sum(&a, &q1, &x.disc);
                let v = sign_of(&q2).reverse();
                match (u, v) {
                    (s, Ordering::Equal) | (Ordering::Equal, s) => s,
                    (s, t) if s == t => s,
                    (s, _) => {
                        // u² − v² = A² + B²Δ₁ − C²Δ₂ + 2AB√Δ₁ (C² = q₂²).
                        let q1sq = Rational::from(&q1 * &q1);
                        let q2sq = Rational::from(&q2 * &q2);
                        let rest = Rational::from(&a * &a) + q1sq * &x.disc - q2sq * &y.disc;
                        let cross = Rational::from(2) * &a * &q1;
                        let diff = sign_of_root_sum(&rest, &cross, &x.disc);
                        if s == Ordering::Greater {
                            diff
                        } else {
                            diff.reverse()
                        }
                    }
                }
            }
        }
    }

    /// True when the value lies in the open interval `(t_min, t_max)`.
    #[must_use]
    pub fn in_open_range(&self, t_min: &Rational, t_max: &Rational) -> bool {
        self.cmp_rational(t_min) == Ordering::Greater && self.cmp_rational(t_max) == Ordering::Less
    }
}

/// The sign of a rational, as an ordering against 0.
fn sign_of(q: &Rational) -> Ordering {
    q.cmp0()
}

/// The sign of `a + b·√d` (`d ≥ 0`), exactly: the signs of the two terms when they agree (or one
/// vanishes), else the sign of the larger square, `a²` against `b²d`.
fn sign_of_root_sum(a: &Rational, b: &Rational, d: &Rational) -> Ordering {
    let sa = sign_of(a);
    let sb = if *d == 0 { Ordering::Equal } else { sign_of(b) };
    match (sa, sb) {
        (s, Ordering::Equal) | (Ordering::Equal, s) => s,
        (s, t) if s == t => s,
        (s, t) => {
            let a2 = Rational::from(a * a);
            let b2d = Rational::from(b * b) * d;
            match a2.cmp(&b2d) {
                Ordering::Greater => s,
                Ordering::Less => t,
                Ordering::Equal => Ordering::Equal,
            }
        }
    }
}

/// Where on the primitive the exact hit lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Feature {
    /// Strictly inside the surface patch.
    Interior,
    /// Exactly on the triangle edge opposite vertex `i` (barycentric `bᵢ = 0`, the others > 0).
    Edge(u8),
    /// Exactly on vertex `i` of a triangle.
    Vertex(u8),
    /// Exactly on the boundary of a disc, a box face or a quadric's clipping box.
    Boundary,
}

/// The oracle's answer for a hit.
#[derive(Clone, Debug, PartialEq)]
pub struct ExactHit {
    /// The exact ray parameter.
    pub t: ExactT,
    /// Where the hit lies.
    pub feature: Feature,
    /// Exact barycentrics (triangles only).
    pub bary: Option<[Rational; 3]>,
}

/// A ray in exact rationals; `None` for invalid rays (non-finite or zero direction), for which
/// every intersector answers "no hit" and so does the oracle.
#[must_use]
pub fn exact_ray<R: Real>(ray: &Ray<R>) -> Option<([Rational; 3], [Rational; 3])> {
    if !ray.is_valid() {
        return None;
    }
    Some((ray.o.to_rational()?, ray.d.to_rational()?))
}

/// The open range `(t_min, t_max)` as rationals for a query whose inputs (shape parameters and
/// ray) are `inputs`, `o` and `d`: a finite end as it is, an infinite end replaced by a bound no
/// hit can reach (why it is unreachable is proven below), a NaN end admitting nothing.
#[must_use]
pub fn open_range<R: Real>(
    inputs: &[Rational],
    o: &Q3,
    d: &Q3,
    t_min: &R,
    t_max: &R,
) -> (Rational, Rational) {
    // An infinite end of the range becomes a bound no hit can reach. Every input is a dyadic
    // rational (a value of R) of at most E bits of numerator plus denominator, so all share a
    // power-of-two denominator L < 2^E, and L·x is an integer below 2^(2E) for every input x.
    // Scaling the equations by a power of L makes them integral: the triangle's, plane's, disc's
    // and box's t are an integer over a non-zero integer, the quadric's and sphere's t a root of an
    // integer quadratic (or −C/B), with every integer below 2^(6E+16) (products of at most three
    // scaled inputs and translated differences, a few dozen terms). Cauchy's bound puts every root
    // below 1 + 2^(6E+16) in magnitude; 2^(16E+64) is far above. Not a guess: a proven bound.
    let e = inputs
        .iter()
        .chain(o.iter())
        .chain(d.iter())
        .map(|q| u64::from(q.numer().significant_bits()) + u64::from(q.denom().significant_bits()))
        .max()
        .unwrap_or(1);
    let shift = u32::try_from(16 * e + 64).unwrap_or_else(|_| {
        panic!("oracle: inputs of {e} bits; the bound 2^(16·{e}+64) does not fit a shift")
    });
    let unreachable = Rational::from(rug::Integer::from(1) << shift);
    (
        rational_bound(t_min, false, &unreachable),
        rational_bound(t_max, true, &unreachable),
    )
}

/// The exact nearest hit of `ray` with the quadric `Q(x − origin) = 0` (coefficients `coef`)
/// clipped to the box `[min, max]`, in the open range `(t_min, t_max)`, for the values as
/// represented in `R`; `None` for a miss, an invalid ray or a non-finite input. Shared by the
/// oracle and the certified quadric's undecided case, which must agree with it exactly.
#[must_use]
pub fn quadric_hit<R: Real>(
    coef: &[R; 10],
    origin: &Vec3<R>,
    min: &Vec3<R>,
    max: &Vec3<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<ExactHit> {
    let (o, d) = exact_ray(ray)?;
    let mut inputs = Vec::with_capacity(19);
    for c in coef {
        inputs.push(c.to_rational()?);
    }
    for v in [origin, min, max] {
        inputs.extend(v.to_rational()?);
    }
    let (t_min, t_max) = open_range(&inputs, &o, &d, t_min, t_max);
    let q: [Rational; 10] = std::array::from_fn(|i| inputs[i].clone());
    // Everything translated exactly into the quadric's local frame (`t` is unchanged).
    let c = origin.to_rational()?;
    quadratic::quadric(
        &q,
        &rational::sub(&min.to_rational()?, &c),
        &rational::sub(&max.to_rational()?, &c),
        &rational::sub(&o, &c),
        &d,
        &t_min,
        &t_max,
    )
}

/// `t_min`/`t_max` as rationals; ±∞ become ∓/± `unreachable`, a magnitude no hit reaches; a NaN
/// bound admits nothing (the empty side of the interval).
fn rational_bound<R: Real>(t: &R, upper: bool, unreachable: &Rational) -> Rational {
    t.to_rational().unwrap_or_else(|| {
        let huge = unreachable.clone();
        if t.is_nan() {
            if upper {
                -huge
            } else {
                huge
            }
        } else if t.is_sign_negative() {
            -huge
        } else {
            huge
        }
    })
}

/// The signed error of `computed` against the exact value, in units in the last place of `R` at
/// the exact value: `(computed − exact) / ulp_R(exact)`, with `ulp_R(x) = 2^(⌊log₂|x|⌋ + 1 − BITS)`,
/// correctly rounded to `f64`. NaN for a non-finite `computed`.
#[must_use]
pub fn ulp_error<R: Real>(computed: &R, exact: &ExactT) -> f64 {
    match computed.to_rational() {
        Some(c) => ulp_error_q(R::MANTISSA_BITS, &c, exact),
        None => f64::NAN,
    }
}

/// [`ulp_error`] for an exact rational `computed`, in ULPs of a `bits`-bit significand: e.g. an
/// `Mp<256>` result measured in ULPs of `f64` (`bits = 53`). Correctly rounded to `f64`: the
/// exponent of the exact value is decided exactly (not read off an approximation, which can sit on
/// the other side of a power of two and halve or double the answer), and the quotient is rounded
/// once. An exact value of 0 gives `computed` in units of 2⁻¹⁰⁷⁴ (`f64`'s least).
///
/// # Panics
/// When the rounding cannot be decided (see [`ExactT::round`]).
#[must_use]
pub fn ulp_error_q(bits: u32, computed: &Rational, exact: &ExactT) -> f64 {
    let r = match exact {
        ExactT::Rational(x) => return ulp_error_rational(bits, computed, x),
        ExactT::Quadratic(r) => r,
    };
    if let Some(x) = r.as_rational() {
        return ulp_error_rational(bits, computed, &x);
    }
    // Ziv's strategy: an irrational root is neither 0 nor a power of two, so a fine enough
    // enclosure has both endpoints in the root's binade; there `(computed − x)/ulp` is monotone
    // in `x`, and the two endpoint errors, each exact then rounded once, agree once fine enough.
    let mut prec = 2 * bits + 64;
    loop {
        let (lo, hi) = r.enclose(prec);
        if let (Some(el), Some(eh)) = (lo.get_exp(), hi.get_exp()) {
            let same_binade = el == eh && lo.is_sign_negative() == hi.is_sign_negative();
            if same_binade {
                let (Some(lq), Some(hq)) = (lo.to_rational(), hi.to_rational()) else {
                    unreachable!("finite endpoints have exponents");
                };
                let (a, b) = (
                    scaled_error(bits, computed, &lq, el),
                    scaled_error(bits, computed, &hq, el),
                );
                if a.to_bits() == b.to_bits() {
                    return a;
                }
            }
        } else if !(lo.is_finite() && hi.is_finite()) {
            panic!("oracle: the {prec}-bit enclosure of {r:?} is not finite; ulp error undecided");
        }
        prec *= 2;
        assert!(
            prec < 1 << 20,
            "oracle: ulp error of {computed} against {r:?} not decided at {prec} bits"
        );
    }
}

/// `(computed − x) / 2^(e − bits)`, exact, rounded once to `f64`, where `e` is the MPFR exponent
/// of `x` (`2^(e−1) ≤ |x| < 2^e`, so `2^(e − bits)` is one ulp of a `bits`-bit significand).
fn scaled_error(bits: u32, computed: &Rational, x: &Rational, e: i32) -> f64 {
    let diff = Rational::from(computed - x);
    let shift = e - bits as i32;
    let scaled = if shift >= 0 {
        diff >> shift as u32
    } else {
        diff << shift.unsigned_abs()
    };
    crate::real::float::rational_to_f64(&scaled)
}

/// [`ulp_error_q`] against a rational exact value.
fn ulp_error_rational(bits: u32, computed: &Rational, x: &Rational) -> f64 {
    if *x == 0 {
        // Units of 2⁻¹⁰⁷⁴, exactly, then one rounding.
        return crate::real::float::rational_to_f64(&Rational::from(computed << 1074u32));
    }
    // Rounding |x| towards zero never crosses the power of two below it (powers of two are
    // representable), so this exponent is exactly ⌊log₂|x|⌋ + 1.
    let e = Float::with_val_round(64, x, Round::Zero)
        .0
        .get_exp()
        .expect("non-zero finite");
    scaled_error(bits, computed, x, e)
}
