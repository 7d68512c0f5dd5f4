//! [`Mp<BITS>`]: an MPFR float (`rug::Float`) whose precision is part of its type.
//!
//! With the precision in the type, `lit`, `epsilon` and friends need no context value, and two
//! `Mp` of different precisions cannot be mixed by accident. Every operation rounds to nearest
//! (ties to even) at `BITS` bits, exactly like IEEE hardware does at 24 or 53 bits; MPFR's exponent
//! range is far wider, so `Mp<24>` and `f32` agree bit for bit only away from overflow and subnormals.
//! A step from zero is the one place where `Mp` sets its own floor instead of MPFR's
//! (`next_up(0)` is `2^(−16382 − (BITS − 1))`, see `least_step_exp`).
//!
//! [`Real`] is implemented for every width (one generic impl); the harness and the CLI offer the
//! widths of [`precision_list!`](crate::precision_list) ([`Precision::MP_WIDTHS`]). The fallback
//! type [`Real::Wide`] of `Mp<BITS>` is [`Wider<Mp<BITS>>`](Wider), an MPFR float of
//! [`wide_bits`]`(BITS)` bits whose own `Wide` is again a `Wider`: the chain never ends, so every
//! type in it obeys the Wide rule (the former hand-written list ended in `Mp<2048> → Mp<2048>`,
//! which broke it), and the compiler builds only the links the code uses.
//!
//! [`Precision::MP_WIDTHS`]: super::Precision::MP_WIDTHS

use std::cell::RefCell;
use std::cmp::Ordering;
use std::fmt;
use std::marker::PhantomData;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use rug::float::{Round, Special};
use rug::ops::SubFrom;
use rug::{Assign, Float, Rational};

use super::{BvhScalar, Real};

/// The MPFR widths offered by the harness and by `--precision mp:BITS` (generated from
/// [`precision_list!`](crate::precision_list)).
pub const MP_WIDTHS: &[u32] = super::Precision::MP_WIDTHS;

/// The significand bits of the fallback type of a `bits`-bit type: at least `2·bits` (so a
/// product of two values is exact), rounded up to the ladder 53, 113, 128, 256, 512, … (IEEE
/// double and quad, then powers of two). The ladder keeps `Mp<24>` falling back to 53 bits as
/// `f32` falls back to `f64`, and `Mp<53>` to 113 bits as `f64` does, so that each MPFR twin
/// reproduces its hardware type bit for bit, fallback included.
#[must_use]
pub const fn wide_bits(bits: u32) -> u32 {
    let need = 2 * bits;
    if need <= 53 {
        53
    } else if need <= 113 {
        113
    } else {
        need.next_power_of_two()
    }
}

/// The exponent of the least positive value a step from zero gives, for a `prec`-bit value:
/// `2^(−16382 − (prec − 1))`, the least subnormal of an IEEE binary format with `prec` bits of
/// significand and the exponent range of binary128 and x87 extended (`emin = −16382`).
///
/// Why a floor: MPFR's own exponent range reaches down to about `2^(−2³⁰)`, so `mpfr_nextabove(0)`
/// is a value whose exact rational has a billion bits, which no exact oracle can take (a shadow
/// ray offset from a hit point with a zero coordinate once carried one into the exact quadric
/// solve, which then refused it). A step from zero is only ever a bound just above (below) zero,
/// and any positive (negative) value is one: MPFR never rounds a non-zero result to zero inside
/// its range, so a computed zero is exact, and the floor keeps a step's rational within about
/// 18 000 bits at the widths in use (`Mp<1024>`: a denominator of 2^17405; its 2048-bit fallback:
/// 2^18429), which the exact oracle takes in stride. Values below the floor that arithmetic
/// itself makes (products of tiny values) keep MPFR's native steps.
const fn least_step_exp(prec: u32) -> i32 {
    -16382 - (prec as i32 - 1)
}

/// `+2^least_step_exp(prec)` (or its negation), the value a step from zero gives.
fn least_step(prec: u32, negative: bool) -> Float {
    let mut f = Float::with_val(prec, if negative { -1 } else { 1 });
    f <<= least_step_exp(prec);
    f
}

/// The next value above `f`: MPFR's `nextabove`, except that a zero steps to the floor
/// `+2^least_step_exp` and the negated floor steps back to (negative) zero, as IEEE's least
/// subnormal does, so that `next_down(next_up(0)) == 0`.
fn step_up(f: &mut Float) {
    let prec = f.prec();
    if f.is_zero() {
        *f = least_step(prec, false);
    } else if is_least_step(f, true) {
        *f = Float::with_val(prec, Special::NegZero);
    } else {
        f.next_up();
    }
}

/// The next value below `f`: the mirror of [`step_up`].
fn step_down(f: &mut Float) {
    let prec = f.prec();
    if f.is_zero() {
        *f = least_step(prec, true);
    } else if is_least_step(f, false) {
        *f = Float::with_val(prec, Special::Zero);
    } else {
        f.next_down();
    }
}

/// Whether `f` is the floor value `±2^least_step_exp` of its precision (the sign by `negative`);
/// the exponent test first, so that only values in the floor's binade build the floor to compare.
fn is_least_step(f: &Float, negative: bool) -> bool {
    // MPFR's exponent: f = m·2^e with 1/2 ≤ |m| < 1, so 2^k has e = k + 1.
    f.get_exp() == Some(least_step_exp(f.prec()) + 1)
        && f.is_sign_negative() == negative
        && *f == least_step(f.prec(), negative)
}

/// [`Real::gamma`] at `prec` bits: the default formula's value with two MPFR values instead of
/// about ten. n·u = n·2^−p (exact: a shift) and 1 − n·u = (2^p − n)·2^−p (exact for n ≤ 2^(p−1),
/// so for every n the bounds use) are what the default computes exactly, and the quotient is its
/// one rounding (`gamma_is_the_formula` checks it). 1 − n·u is a one minus n·u (mpfr_set_ui and
/// mpfr_sub: exact either way, and cheaper than mpfr_ui_sub's temporary).
fn gamma_value(prec: u32, n: u32) -> Float {
    let mut nu = Float::with_val(prec, n);
    nu >>= prec;
    let mut den = Float::with_val(prec, 1u32);
    den -= &nu;
    nu /= &den;
    nu
}

/// The most `(precision, n)` pairs [`cached_gamma`] keeps per thread (the bounds name a handful
/// of `n` at one or two precisions; beyond this it computes without keeping).
const GAMMA_CACHE_LEN: usize = 32;

thread_local! {
    /// The γ(n) values this thread has computed, by precision and `n`.
    static GAMMAS: RefCell<Vec<(u32, u32, Float)>> = const { RefCell::new(Vec::new()) };
}

/// [`gamma_value`]`(prec, n)`, from this thread's cache when it has been computed before.
fn cached_gamma(prec: u32, n: u32) -> Float {
    let cached = GAMMAS.try_with(|cache| {
        let mut cache = cache.borrow_mut();
        if let Some((_, _, g)) = cache.iter().find(|(p, m, _)| *p == prec && *m == n) {
            return g.clone();
        }
        let g = gamma_value(prec, n);
        if cache.len() < GAMMA_CACHE_LEN {
            cache.push((prec, n, g.clone()));
        }
        g
    });
    // `try_with` fails only while the thread is being torn down.
    cached.unwrap_or_else(|_| gamma_value(prec, n))
}

/// `"mp"` and the decimal digits of `bits` in a fixed buffer, and the used length: a trait
/// constant cannot call `format!`, so [`Real::NAME`] of a generic width is built here.
const fn mp_name_bytes(bits: u32) -> ([u8; 12], usize) {
    let mut buf = [0u8; 12];
    buf[0] = b'm';
    buf[1] = b'p';
    // Digits least significant first, then copied in reading order.
    let mut digits = [0u8; 10];
    let (mut n, mut k) = (bits, 0);
    loop {
        digits[k] = b'0' + (n % 10) as u8;
        k += 1;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    let mut i = 0;
    while i < k {
        buf[2 + i] = digits[k - 1 - i];
        i += 1;
    }
    (buf, 2 + k)
}

/// The name in a buffer of [`mp_name_bytes`] as a string.
const fn name_str(b: &'static ([u8; 12], usize)) -> &'static str {
    match std::str::from_utf8(b.0.split_at(b.1).0) {
        Ok(s) => s,
        Err(_) => panic!("mp names are ASCII"),
    }
}

/// A `rug::Float` of exactly `BITS` bits of significand.
#[derive(Clone, PartialEq, PartialOrd)]
pub struct Mp<const BITS: u32>(pub Float);

/// The fallback type of `T`: a `rug::Float` of exactly [`wide_bits`]`(T::MANTISSA_BITS)` bits
/// (see the [module docs](self)). Only [`Real::Wide`] names it.
pub struct Wider<T>(pub Float, PhantomData<fn() -> T>);

impl<T> Clone for Wider<T> {
    fn clone(&self) -> Self {
        Wider(self.0.clone(), PhantomData)
    }
}

impl<T> PartialEq for Wider<T> {
    fn eq(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}

impl<T> PartialOrd for Wider<T> {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        self.0.partial_cmp(&other.0)
    }
}

impl<const BITS: u32> Mp<BITS> {
    /// [`Real::NAME`]'s characters.
    const NAME_BYTES: ([u8; 12], usize) = mp_name_bytes(BITS);
}

impl<T: Real> Wider<T> {
    /// The significand bits.
    const BITS: u32 = wide_bits(T::MANTISSA_BITS);
    /// [`Real::NAME`]'s characters.
    const NAME_BYTES: ([u8; 12], usize) = mp_name_bytes(Self::BITS);
    /// Wraps a float already rounded to [`Self::BITS`].
    fn wrap(f: Float) -> Self {
        Wider(f, PhantomData)
    }
}

impl<const BITS: u32> Mp<BITS> {
    /// `x` rounded to nearest at `BITS` bits.
    #[must_use]
    pub fn from_f64(x: f64) -> Self {
        Mp(Float::with_val(BITS, x))
    }

    /// Compares with an exact rational (`None` for NaN).
    #[must_use]
    pub fn cmp_rational(&self, q: &Rational) -> Option<Ordering> {
        self.0.partial_cmp(q)
    }
}

impl<const BITS: u32> fmt::Debug for Mp<BITS> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Mp<{BITS}>({})", self.0)
    }
}

impl<const BITS: u32> fmt::Display for Mp<BITS> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

impl<T: Real> fmt::Debug for Wider<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Wider<{}>({})", T::NAME, self.0)
    }
}

impl<T> fmt::Display for Wider<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

// The arithmetic operators: each rounds once, to nearest, at the type's precision (the left
// operand already has it and rug's in-place operators keep it). One macro for `Mp` and `Wider`:
// `[$($g)*]` are the impl's generic parameters.
macro_rules! mp_binop {
    ([$($g:tt)*] $ty:ty; $tr:ident, $m:ident, $tra:ident, $ma:ident) => {
        impl<$($g)*> $tr for $ty {
            type Output = Self;
            #[inline]
            fn $m(mut self, rhs: Self) -> Self {
                self.0.$ma(&rhs.0);
                self
            }
        }
        impl<'a, $($g)*> $tr<&'a $ty> for $ty {
            type Output = Self;
            #[inline]
            fn $m(mut self, rhs: &'a Self) -> Self {
                self.0.$ma(&rhs.0);
                self
            }
        }
        impl<$($g)*> $tra for $ty {
            #[inline]
            fn $ma(&mut self, rhs: Self) {
                self.0.$ma(&rhs.0);
            }
        }
        impl<'a, $($g)*> $tra<&'a $ty> for $ty {
            #[inline]
            fn $ma(&mut self, rhs: &'a Self) {
                self.0.$ma(&rhs.0);
            }
        }
    };
}

/// The four operators and negation for one MPFR type.
macro_rules! mp_ops {
    ([$($g:tt)*] $ty:ty) => {
        mp_binop!([$($g)*] $ty; Add, add, AddAssign, add_assign);
        mp_binop!([$($g)*] $ty; Sub, sub, SubAssign, sub_assign);
        mp_binop!([$($g)*] $ty; Mul, mul, MulAssign, mul_assign);
        mp_binop!([$($g)*] $ty; Div, div, DivAssign, div_assign);
        impl<$($g)*> Neg for $ty {
            type Output = Self;
            #[inline]
            fn neg(mut self) -> Self {
                self.0 = -self.0;
                self
            }
        }
    };
}
mp_ops!([const BITS: u32] Mp<BITS>);
mp_ops!([T] Wider<T>);

/// The methods of [`Real`] for an MPFR type: `$prec` is its precision, `$wrap` makes a value
/// from a `Float` of that precision, `$wide_prec` and `$wide_wrap` the same for its `Wide`.
macro_rules! mp_real_methods {
    ($prec:expr, $wrap:expr, $wide_prec:expr, $wide_wrap:expr) => {
        fn lit(x: f64) -> Self {
            $wrap(Float::with_val($prec, x))
        }
        fn to_f64(&self) -> f64 {
            self.0.to_f64()
        }
        fn to_f64_down(&self) -> f64 {
            self.0.to_f64_round(Round::Down)
        }
        fn to_f64_up(&self) -> f64 {
            self.0.to_f64_round(Round::Up)
        }
        fn to_rational(&self) -> Option<Rational> {
            self.0.to_rational()
        }
        fn from_rational(q: &Rational) -> Self {
            $wrap(Float::with_val($prec, q))
        }
        fn to_wide(&self) -> Self::Wide {
            // Exact: the wide precision is at least twice this one (checked at compile time).
            $wide_wrap(Float::with_val($wide_prec, &self.0))
        }
        fn from_wide(w: &Self::Wide) -> Self {
            $wrap(Float::with_val($prec, &w.0))
        }
        // The operations on borrowed values make the result in one step: rug's incomplete
        // computation (`&a * &b`) assigned to a fresh value of the type's precision is one
        // `mpfr_init2` and one correctly rounded operation, where `a.clone() * b` copies `a`
        // first (the same rounding at the same precision, so the same bits).
        #[inline]
        fn add_of(a: &Self, b: &Self) -> Self {
            $wrap(Float::with_val($prec, &a.0 + &b.0))
        }
        #[inline]
        fn sub_of(a: &Self, b: &Self) -> Self {
            $wrap(Float::with_val($prec, &a.0 - &b.0))
        }
        #[inline]
        fn mul_of(a: &Self, b: &Self) -> Self {
            $wrap(Float::with_val($prec, &a.0 * &b.0))
        }
        #[inline]
        fn div_of(a: &Self, b: &Self) -> Self {
            $wrap(Float::with_val($prec, &a.0 / &b.0))
        }
        #[inline]
        fn recip(&self) -> Self {
            // `one() / x`, a one made by mpfr_set_ui and divided in place: 1/x correctly rounded
            // (signed zeros and ∞ alike). Not mpfr_ui_div, which builds its own temporary one
            // and costs more than the two steps (about 490 instructions against 230 at 53 bits).
            let mut r = Float::with_val($prec, 1u32);
            r /= &self.0;
            $wrap(r)
        }
        fn zero() -> Self {
            // +0, as `lit(0.0)`, set without converting a double (mpfr_set_zero).
            $wrap(Float::with_val($prec, Special::Zero))
        }
        fn one() -> Self {
            // 1, as `lit(1.0)`, from the integer (mpfr_set_ui, cheaper than mpfr_set_d).
            $wrap(Float::with_val($prec, 1u32))
        }
        fn gamma(n: u32) -> Self {
            // γ(n) is a constant of the precision, asked for several times per intersection
            // (each error bound names a few): computed once per thread and copied afterwards
            // (a copy costs a fifth of the computation). The value is `gamma_value`'s.
            $wrap(cached_gamma($prec, n))
        }
        #[inline]
        fn sub_from(mut self, a: &Self) -> Self {
            // mpfr_sub with the result in the right operand's memory.
            self.0.sub_from(&a.0);
            self
        }
        #[inline]
        fn add_to(mut self, a: &Self) -> Self {
            // MPFR's sum is the exact sum correctly rounded, the same for either order (signed
            // zeros included), so it is made in `self`'s memory.
            self.0 += &a.0;
            self
        }
        #[inline]
        fn mul_to(mut self, a: &Self) -> Self {
            // MPFR's product is the exact product correctly rounded, the same for either order
            // (signs included), so it is made in `self`'s memory.
            self.0 *= &a.0;
            self
        }
        #[inline]
        fn add_abs(mut self, y: &Self) -> Self {
            // x + |y| is x − y for a y with the sign bit set: the same exact sum, so the same
            // rounding (for y = −0, x − (−0) is x + (+0), MPFR's rule as IEEE's). NaN takes the
            // plain way, so that the NaN it gives is the plain expression's.
            if y.0.is_nan() {
                self.0 += &*y.0.as_abs();
            } else if y.0.is_sign_negative() {
                self.0 -= &y.0;
            } else {
                self.0 += &y.0;
            }
            self
        }
        #[inline]
        fn sub_product_assign(&mut self, a: &Self, b: &Self, scratch: &mut Self) {
            // The product rounded into the scratch (assign rounds at the target's precision,
            // the type's: every value of the type has it), then one mpfr_sub in place: the two
            // roundings of the plain expression, no value made.
            scratch.0.assign(&a.0 * &b.0);
            self.0 -= &scratch.0;
        }
        #[inline]
        fn add_product_assign(&mut self, a: &Self, b: &Self, scratch: &mut Self) {
            // As `sub_product_assign`; MPFR's sum commutes exactly (see `add_to`).
            scratch.0.assign(&a.0 * &b.0);
            self.0 += &scratch.0;
        }
        #[inline]
        fn mul_sub_mul_with(a: &Self, b: &Self, c: &Self, d: &Self, scratch: &mut Self) -> Self {
            // fl(fl(a·b) − fl(c·d)), the default's three roundings: a·b into the one new value,
            // c·d into the scratch.
            let mut r = Float::with_val($prec, &a.0 * &b.0);
            scratch.0.assign(&c.0 * &d.0);
            r -= &scratch.0;
            $wrap(r)
        }
        #[inline]
        fn dot3(a0: &Self, b0: &Self, a1: &Self, b1: &Self, a2: &Self, b2: &Self) -> Self {
            // The default's five roundings in its order, fl(fl(a₀·b₀ + a₁·b₁) + a₂·b₂), with two
            // values instead of three: the third product is rounded into the second's value
            // once that has been added.
            let mut r = Float::with_val($prec, &a0.0 * &b0.0);
            let mut p = Float::with_val($prec, &a1.0 * &b1.0);
            r += &p;
            p.assign(&a2.0 * &b2.0);
            r += &p;
            $wrap(r)
        }
        fn sqrt(&self) -> Self {
            $wrap(Float::with_val($prec, self.0.sqrt_ref()))
        }
        fn abs(&self) -> Self {
            $wrap(self.0.clone().abs())
        }
        fn mul_add(&self, a: &Self, b: &Self) -> Self {
            $wrap(Float::with_val($prec, self.0.mul_add_ref(&a.0, &b.0)))
        }
        fn product_error(a: &Self, b: &Self, p: &Self) -> Self {
            // mpfr_fms, a·b − p rounded once: MPFR computes it as the fma of a, b and −p (the
            // default's `mul_add(b, −p)`), with no negated copy of p.
            $wrap(Float::with_val($prec, a.0.mul_sub_ref(&b.0, &p.0)))
        }
        fn next_up(&self) -> Self {
            let mut f = self.0.clone();
            step_up(&mut f);
            $wrap(f)
        }
        fn next_down(&self) -> Self {
            let mut f = self.0.clone();
            step_down(&mut f);
            $wrap(f)
        }
        fn ulp(&self) -> Self {
            if !self.0.is_finite() {
                return $wrap(Float::with_val($prec, Special::Nan));
            }
            match self.0.get_exp() {
                // x = m·2^e with 1/2 ≤ |m| < 1, so one unit of the last of BITS places is
                // 2^(e − BITS).
                Some(e) => {
                    let mut u = Float::with_val($prec, 1);
                    u <<= e - $prec as i32;
                    $wrap(u)
                }
                None => $wrap(least_step($prec, false)),
            }
        }
        fn step_ulps(&self, k: i64) -> Self {
            // One representable value at a time: the integer offsets we use are a few hundred
            // steps, and stepping is exact across binade boundaries, as the IEEE bit walk is.
            let mut f = self.0.clone();
            if k >= 0 {
                for _ in 0..k {
                    step_up(&mut f);
                }
            } else {
                for _ in 0..k.unsigned_abs() {
                    step_down(&mut f);
                }
            }
            $wrap(f)
        }
        fn into_down_one_rounding(mut self) -> Self {
            // Correctly rounded: one step down, as `down_one_rounding` (`next_down`) takes.
            step_down(&mut self.0);
            self
        }
        fn into_up_one_rounding(mut self) -> Self {
            step_up(&mut self.0);
            self
        }
        fn is_zero(&self) -> bool {
            self.0.is_zero()
        }
        fn cmp_zero(&self) -> Option<Ordering> {
            self.0.cmp0()
        }
        fn abs_ge(&self, other: &Self) -> bool {
            matches!(
                self.0.cmp_abs(&other.0),
                Some(Ordering::Greater | Ordering::Equal)
            )
        }
        fn abs_gt(&self, other: &Self) -> bool {
            self.0.cmp_abs(&other.0) == Some(Ordering::Greater)
        }
        fn is_finite(&self) -> bool {
            self.0.is_finite()
        }
        fn is_nan(&self) -> bool {
            self.0.is_nan()
        }
        fn is_sign_negative(&self) -> bool {
            self.0.is_sign_negative()
        }
        fn infinity() -> Self {
            $wrap(Float::with_val($prec, Special::Infinity))
        }
        fn max_finite() -> Self {
            // MPFR has no largest value worth using; 2^(2^20) is far above anything a scene
            // holds and still exact.
            let mut f = Float::with_val($prec, 1);
            f <<= 1 << 20;
            $wrap(f)
        }
    };
}

impl<const BITS: u32> Real for Mp<BITS> {
    const NAME: &'static str = name_str(&Self::NAME_BYTES);
    const MANTISSA_BITS: u32 = BITS;
    const COSTLY_OPS: bool = true;
    const BVH_SCALAR: BvhScalar = if BITS <= f32::MANTISSA_DIGITS {
        BvhScalar::F32
    } else {
        BvhScalar::F64
    };
    // A product of two 53-bit significands has at most 106 bits; MPFR's exponent range is far
    // wider than the 2^−2148 ... 2^2048 such products span.
    const EXACT_F64_PRODUCTS: bool = BITS >= 2 * f64::MANTISSA_DIGITS;
    type Wide = Wider<Self>;
    type Precomputed<T: Clone + std::fmt::Debug + Send + Sync + 'static> = super::NotKept;

    mp_real_methods!(BITS, Mp, Wider::<Self>::BITS, Wider::wrap);
}

impl<T: Real> Real for Wider<T> {
    const NAME: &'static str = name_str(&Self::NAME_BYTES);
    const MANTISSA_BITS: u32 = Self::BITS;
    const COSTLY_OPS: bool = true;
    type Wide = Wider<Self>;
    type Precomputed<V: Clone + std::fmt::Debug + Send + Sync + 'static> = super::NotKept;

    mp_real_methods!(Self::BITS, Self::wrap, Wider::<Self>::BITS, Wider::wrap);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`Real::gamma`]'s default formula, `n·u / (1 − n·u)` in the type.
    fn gamma_formula<R: Real>(n: u32) -> R {
        let nu = R::lit(f64::from(n)) * R::unit_roundoff();
        nu.clone() / (R::one() - nu)
    }

    fn check_gamma<R: Real>() {
        for n in (0..=64).chain([100, 1000, 1 << 16]) {
            let (g, f) = (R::gamma(n), gamma_formula::<R>(n));
            assert!(
                g == f && g.is_sign_negative() == f.is_sign_negative(),
                "{} γ({n})",
                R::NAME
            );
        }
    }

    #[test]
    fn gamma_is_the_formula() {
        check_gamma::<Mp<24>>();
        check_gamma::<Mp<53>>();
        check_gamma::<Mp<64>>();
        check_gamma::<Mp<256>>();
        check_gamma::<Wider<Mp<53>>>();
    }

    #[test]
    fn recip_is_one_over() {
        for x in [
            3.0,
            -7.0,
            0.1,
            1e-300,
            0.0,
            -0.0,
            f64::INFINITY,
            -f64::INFINITY,
        ] {
            let m = Mp::<53>::lit(x);
            let (r, d) = (m.recip(), Mp::<53>::one() / &m);
            assert!(
                r == d && r.is_sign_negative() == d.is_sign_negative(),
                "1/{x}"
            );
        }
        assert!(Mp::<53>::lit(f64::NAN).recip().is_nan());
    }
}
