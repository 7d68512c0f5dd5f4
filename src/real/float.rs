//! [`Real`] for the hardware types `f32` and `f64`: one macro, two instantiations.

use rug::float::Round;
use rug::{Float, Rational};

use super::{BvhScalar, Real};
use crate::real::Wider;

/// `q` rounded to the nearest `f32` (ties to even), subnormals and overflow included.
///
/// `rug`'s own `Rational::to_f32` rounds towards zero, which is not what IEEE arithmetic does and
/// would bias every oracle comparison by up to one ulp; this rounds once at 24 bits with MPFR and
/// then re-rounds into IEEE single's subnormal range (MPFR's `subnormalize`, which accounts for the
/// first rounding so the result is still correctly rounded).
#[must_use]
pub fn rational_to_f32(q: &Rational) -> f32 {
    let (mut f, dir) = Float::with_val_round(24, q, Round::Nearest);
    f.subnormalize_ieee_round(dir, Round::Nearest);
    // Now exactly representable (or beyond the range, which to_f32 maps to ±∞/±MAX correctly).
    f.to_f32()
}

/// `q` rounded to the nearest `f64` (ties to even), subnormals and overflow included; see
/// [`rational_to_f32`].
#[must_use]
pub fn rational_to_f64(q: &Rational) -> f64 {
    let (mut f, dir) = Float::with_val_round(53, q, Round::Nearest);
    f.subnormalize_ieee_round(dir, Round::Nearest);
    f.to_f64()
}

/// `a·b − RN(a·b)` for `f32` operands, computed in `f64`: the same bits as the fused
/// `fma(a, b, −p)`, without an FMA (which, without `target-feature=+fma`, is a call to a
/// software `fmaf`). Why it is exact: `a·b` has at most 48 significant bits and its exponent is
/// within `f64`'s range (`2⁻²⁹⁸ … 2²⁵⁶`), so it is exact in `f64`; `p = RN₃₂(a·b)` lies on a grid
/// no finer than `a·b`'s last bit and within half an `f32` ulp of it, so `a·b − p` fits in 48
/// bits and is exact too; the one rounding left, to `f32`, is the FMA's own. (`p = ±∞` gives
/// `∓∞` both ways.)
#[inline]
fn f32_product_error(a: f32, b: f32, p: f32) -> f32 {
    (f64::from(a) * f64::from(b) - f64::from(p)) as f32
}

/// `a·b − p` by the FMA (`f64`: no wider hardware type to compute it in).
#[inline]
fn f64_product_error(a: f64, b: f64, p: f64) -> f64 {
    a.mul_add(b, -p)
}

macro_rules! impl_real_for_ieee {
    ($t:ty, $bits_ty:ty, $name:literal, $wide:ty, $to_wide:expr, $from_wide:expr, $to_rat_f:ident,
     $product_error:ident) => {
        impl Real for $t {
            const NAME: &'static str = $name;
            const MANTISSA_BITS: u32 = <$t>::MANTISSA_DIGITS;
            const BVH_SCALAR: BvhScalar = BvhScalar::Native;
            type Wide = $wide;
            type Precomputed<T: Clone + std::fmt::Debug + Send + Sync + 'static> = Option<T>;

            #[inline]
            fn lit(x: f64) -> Self {
                x as $t
            }
            #[inline]
            fn to_f64(&self) -> f64 {
                f64::from(*self)
            }
            #[inline]
            fn to_rational(&self) -> Option<Rational> {
                Rational::from_f64(f64::from(*self))
            }
            #[inline]
            fn from_rational(q: &Rational) -> Self {
                $to_rat_f(q)
            }
            #[inline]
            fn to_wide(&self) -> Self::Wide {
                ($to_wide)(*self)
            }
            #[inline]
            fn from_wide(w: &Self::Wide) -> Self {
                ($from_wide)(w)
            }
            #[inline]
            fn sqrt(&self) -> Self {
                <$t>::sqrt(*self)
            }
            #[inline]
            fn abs(&self) -> Self {
                <$t>::abs(*self)
            }
            #[inline]
            fn mul_add(&self, a: &Self, b: &Self) -> Self {
                <$t>::mul_add(*self, *a, *b)
            }
            #[inline]
            fn product_error(a: &Self, b: &Self, p: &Self) -> Self {
                $product_error(*a, *b, *p)
            }
            #[inline]
            fn next_up(&self) -> Self {
                <$t>::next_up(*self)
            }
            #[inline]
            fn next_down(&self) -> Self {
                <$t>::next_down(*self)
            }
            #[inline]
            fn ulp(&self) -> Self {
                if !self.is_finite() {
                    return <$t>::NAN;
                }
                let a = <$t>::abs(*self);
                if a == <$t>::MAX {
                    // The gap below MAX: the next value up would be +∞.
                    return a - a.next_down();
                }
                a.next_up() - a
            }
            #[inline]
            fn step_ulps(&self, k: i64) -> Self {
                // Walk the ordered integer image of the float: for x ≥ 0 the bits grow with x,
                // for x < 0 they grow with |x|, so map to a monotone integer first.
                if self.is_nan() {
                    return *self;
                }
                let bits = self.to_bits() as $bits_ty as i128;
                let sign = 1i128 << (<$bits_ty>::BITS - 1);
                let ordered = if bits & sign != 0 {
                    -(bits & (sign - 1))
                } else {
                    bits
                };
                let max_ord = <$t>::INFINITY.to_bits() as i128;
                let moved = (ordered + i128::from(k)).clamp(-max_ord, max_ord);
                let out = if moved < 0 { (-moved) | sign } else { moved };
                <$t>::from_bits(out as $bits_ty)
            }
            #[inline]
            fn is_finite(&self) -> bool {
                <$t>::is_finite(*self)
            }
            #[inline]
            fn is_nan(&self) -> bool {
                <$t>::is_nan(*self)
            }
            #[inline]
            fn is_sign_negative(&self) -> bool {
                <$t>::is_sign_negative(*self)
            }
            #[inline]
            fn infinity() -> Self {
                <$t>::INFINITY
            }
            #[inline]
            fn max_finite() -> Self {
                <$t>::MAX
            }
            #[inline]
            fn zero() -> Self {
                0.0
            }
            #[inline]
            fn one() -> Self {
                1.0
            }
            #[inline]
            fn epsilon() -> Self {
                <$t>::EPSILON
            }
        }
    };
}

impl_real_for_ieee!(
    f32,
    u32,
    "f32",
    f64,
    f64::from,
    |w: &f64| *w as f32,
    rational_to_f32,
    f32_product_error
);
impl_real_for_ieee!(
    f64,
    u64,
    "f64",
    Wider<f64>,
    |x: f64| <Wider<f64> as Real>::lit(x), // exact: 113 ≥ 53 bits
    |w: &Wider<f64>| w.0.to_f64(),
    rational_to_f64,
    f64_product_error
);

#[cfg(test)]
mod tests {
    use super::*;

    /// `f32_product_error` gives the FMA's bits on every kind of operand (random bit patterns
    /// over the whole range: subnormal, overflowing and infinite products included), and a
    /// product error computed in `f32` without the FMA — 0 for every inexact product — differs
    /// from it, so the comparison can fail.
    #[test]
    fn the_f32_product_error_is_the_fmas() {
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            // xorshift64*: a fixed, seeded stream of operands.
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 32) as u32
        };
        let mut checked = 0u32;
        let mut weak_wrong = 0u32;
        for i in 0..2_000_000u32 {
            let (mut a, mut b) = (f32::from_bits(next()), f32::from_bits(next()));
            if i % 4 == 0 {
                // Operands near 1: products of ordinary magnitude, most of them inexact.
                a = 1.0 + a.abs().fract();
                b = 1.0 + b.abs().fract();
            }
            if a.is_nan() || b.is_nan() {
                continue;
            }
            let p = a * b;
            let fused = a.mul_add(b, -p);
            let ours = <f32 as Real>::product_error(&a, &b, &p);
            assert!(
                ours.to_bits() == fused.to_bits() || (ours.is_nan() && fused.is_nan()),
                "a = {a:e}, b = {b:e}: {ours:e} against the FMA's {fused:e}"
            );
            checked += 1;
            let weak = a * b - p;
            weak_wrong += u32::from(weak.to_bits() != fused.to_bits() && !fused.is_nan());
        }
        assert!(checked > 1_900_000);
        assert!(weak_wrong > 100_000, "the unfused variant went unnoticed");
    }
}
