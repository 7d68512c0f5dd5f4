//! [`Mp<BITS>`]: an MPFR float (`rug::Float`) whose precision is part of its type.
//!
//! With the precision in the type, `lit`, `epsilon` and friends need no context value, and two
//! `Mp` of different precisions cannot be mixed by accident. Every operation rounds to nearest
//! (ties to even) at `BITS` bits, exactly like IEEE hardware does at 24 or 53 bits; MPFR's exponent
//! range is far wider, so `Mp<24>` and `f32` agree bit for bit only away from overflow and subnormals.
//!
//! [`Real`] is implemented for a fixed list of widths through one macro: the widths the harness and
//! the CLI offer ([`MP_WIDTHS`]) plus the wider ones they fall back to.

use std::cmp::Ordering;
use std::fmt;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use rug::float::Special;
use rug::{Float, Rational};

use super::Real;

/// The MPFR widths offered by the harness and by `--precision mp:BITS`.
pub const MP_WIDTHS: [u32; 6] = [24, 53, 64, 113, 256, 1024];

/// A `rug::Float` of exactly `BITS` bits of significand.
#[derive(Clone, PartialEq, PartialOrd)]
pub struct Mp<const BITS: u32>(pub Float);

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

// The arithmetic operators: each rounds once, to nearest, at BITS bits (the left operand already
// has BITS bits of precision and rug's in-place operators keep it).
macro_rules! mp_binop {
    ($tr:ident, $m:ident, $tra:ident, $ma:ident) => {
        impl<const BITS: u32> $tr for Mp<BITS> {
            type Output = Self;
            #[inline]
            fn $m(mut self, rhs: Self) -> Self {
                self.0.$ma(&rhs.0);
                self
            }
        }
        impl<'a, const BITS: u32> $tr<&'a Mp<BITS>> for Mp<BITS> {
            type Output = Self;
            #[inline]
            fn $m(mut self, rhs: &'a Self) -> Self {
                self.0.$ma(&rhs.0);
                self
            }
        }
        impl<const BITS: u32> $tra for Mp<BITS> {
            #[inline]
            fn $ma(&mut self, rhs: Self) {
                self.0.$ma(&rhs.0);
            }
        }
        impl<'a, const BITS: u32> $tra<&'a Mp<BITS>> for Mp<BITS> {
            #[inline]
            fn $ma(&mut self, rhs: &'a Self) {
                self.0.$ma(&rhs.0);
            }
        }
    };
}
mp_binop!(Add, add, AddAssign, add_assign);
mp_binop!(Sub, sub, SubAssign, sub_assign);
mp_binop!(Mul, mul, MulAssign, mul_assign);
mp_binop!(Div, div, DivAssign, div_assign);

impl<const BITS: u32> Neg for Mp<BITS> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Mp(-self.0)
    }
}

macro_rules! impl_real_for_mp {
    ($($bits:literal => $wide:literal),* $(,)?) => {$(
        impl Real for Mp<$bits> {
            const NAME: &'static str = concat!("mp", stringify!($bits));
            const MANTISSA_BITS: u32 = $bits;
            type Wide = Mp<$wide>;

            fn lit(x: f64) -> Self {
                Mp(Float::with_val($bits, x))
            }
            fn to_f64(&self) -> f64 {
                self.0.to_f64()
            }
            fn to_rational(&self) -> Option<Rational> {
                self.0.to_rational()
            }
            fn from_rational(q: &Rational) -> Self {
                Mp(Float::with_val($bits, q))
            }
            fn to_wide(&self) -> Self::Wide {
                Mp(Float::with_val($wide, &self.0))
            }
            fn from_wide(w: &Self::Wide) -> Self {
                Mp(Float::with_val($bits, &w.0))
            }
            fn sqrt(&self) -> Self {
                Mp(self.0.clone().sqrt())
            }
            fn abs(&self) -> Self {
                Mp(self.0.clone().abs())
            }
            fn mul_add(&self, a: &Self, b: &Self) -> Self {
                Mp(self.0.clone().mul_add(&a.0, &b.0))
            }
            fn next_up(&self) -> Self {
                let mut f = self.0.clone();
                f.next_up();
                Mp(f)
            }
            fn next_down(&self) -> Self {
                let mut f = self.0.clone();
                f.next_down();
                Mp(f)
            }
            fn ulp(&self) -> Self {
                if !self.0.is_finite() {
                    return Mp(Float::with_val($bits, Special::Nan));
                }
                match self.0.get_exp() {
                    // x = m·2^e with 1/2 ≤ |m| < 1, so one unit of the last of BITS places is
                    // 2^(e − BITS).
                    Some(e) => {
                        let mut u = Float::with_val($bits, 1);
                        u <<= e - $bits as i32;
                        Mp(u)
                    }
                    None => Self::zero().next_up(),
                }
            }
            fn step_ulps(&self, k: i64) -> Self {
                // One representable value at a time: the integer offsets we use are a few hundred
                // steps, and stepping is exact across binade boundaries, as the IEEE bit walk is.
                let mut f = self.0.clone();
                if k >= 0 {
                    for _ in 0..k {
                        f.next_up();
                    }
                } else {
                    for _ in 0..k.unsigned_abs() {
                        f.next_down();
                    }
                }
                Mp(f)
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
                Mp(Float::with_val($bits, Special::Infinity))
            }
            fn max_finite() -> Self {
                // MPFR has no largest value worth using; 2^(2^20) is far above anything a scene
                // holds and still exact.
                let mut f = Float::with_val($bits, 1);
                f <<= 1 << 20;
                Mp(f)
            }
        }
    )*};
}

impl_real_for_mp!(
    24 => 53,
    53 => 113,
    64 => 128,
    113 => 256,
    128 => 256,
    256 => 512,
    512 => 1024,
    1024 => 2048,
    2048 => 2048,
);
