//! The scalar abstraction: every intersector, camera and integrator is generic over [`Real`].
//!
//! Three families implement it: `f32` and `f64` (hardware IEEE 754, [`float`]) and
//! [`Mp<BITS>`](mp::Mp), an MPFR number whose precision is part of the type. IEEE `+ − × ÷ √` and
//! the fused multiply-add are correctly rounded, and so is MPFR: `Mp<24>` therefore reproduces `f32`
//! bit for bit and `Mp<53>` reproduces `f64` (away from overflow and subnormals, where the exponent
//! ranges differ). The test-suite checks exactly that, so any path that is not truly the same generic
//! code shows up as a difference.
//!
//! [`Interval<R>`](interval::Interval) gives outward-rounded enclosures on top of any `Real`.

pub mod float;
pub mod interval;
pub mod mp;

use std::fmt::{Debug, Display};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use rug::Rational;

pub use interval::Interval;
pub use mp::Mp;

/// A real-number type the whole pipeline can run in.
///
/// Not `Copy`: MPFR values own heap memory, so generic code clones explicitly (a no-op for floats).
/// Constants go through [`Real::lit`], never a bare float literal, so that a constant is rounded to
/// the type under test exactly as the hardware would round it.
pub trait Real:
    Clone
    + PartialOrd
    + PartialEq
    + Debug
    + Display
    + Send
    + Sync
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + for<'a> Add<&'a Self, Output = Self>
    + for<'a> Sub<&'a Self, Output = Self>
    + for<'a> Mul<&'a Self, Output = Self>
    + for<'a> Div<&'a Self, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + for<'a> AddAssign<&'a Self>
    + for<'a> SubAssign<&'a Self>
    + for<'a> MulAssign<&'a Self>
    + for<'a> DivAssign<&'a Self>
{
    /// Short name used in tables and on the command line (`f32`, `f64`, `mp256`).
    const NAME: &'static str;
    /// Significand precision in bits, including the implicit leading bit (24 for `f32`).
    const MANTISSA_BITS: u32;

    /// The type a formulation falls back to when a float decision is exactly ambiguous (the
    /// watertight triangle's edge functions): wide enough that the product of two values of
    /// `Self` is exact in it (at least `2·BITS` bits). `f32 → f64`, `f64 → Mp<113>`,
    /// `Mp<24> → Mp<53>`, `Mp<53> → Mp<113>`, so that `f32` and `Mp<24>` fall back alike.
    type Wide: Real;

    /// `x` rounded to nearest (ties to even) in `Self`: the one way to write a constant.
    #[must_use]
    fn lit(x: f64) -> Self;
    /// Exact value as `f64` when representable, otherwise rounded to nearest.
    #[must_use]
    fn to_f64(&self) -> f64;
    /// Exact value as an `f32` when representable, otherwise rounded to nearest.
    #[must_use]
    fn to_f32(&self) -> f32 {
        // One rounding only when the value is already an f64; for wider types go through the
        // exact rational to avoid a double rounding.
        match self.to_rational() {
            Some(q) => float::rational_to_f32(&q),
            None => self.to_f64() as f32,
        }
    }
    /// The exact value as a rational, or `None` for NaN and ±∞.
    #[must_use]
    fn to_rational(&self) -> Option<Rational>;
    /// The rational `q` correctly rounded (to nearest, ties to even) to `Self`.
    #[must_use]
    fn from_rational(q: &Rational) -> Self;
    /// Exact widening to [`Real::Wide`].
    #[must_use]
    fn to_wide(&self) -> Self::Wide;
    /// Rounding (to nearest) from [`Real::Wide`] back to `Self`.
    #[must_use]
    fn from_wide(w: &Self::Wide) -> Self;

    /// Square root, correctly rounded.
    #[must_use]
    fn sqrt(&self) -> Self;
    /// Absolute value (exact).
    #[must_use]
    fn abs(&self) -> Self;
    /// `self · a + b` with a single rounding.
    #[must_use]
    fn mul_add(&self, a: &Self, b: &Self) -> Self;
    /// The next representable value towards +∞ (the smallest positive value from ±0).
    #[must_use]
    fn next_up(&self) -> Self;
    /// The next representable value towards −∞.
    #[must_use]
    fn next_down(&self) -> Self;
    /// Unit in the last place of `self` (the gap to the next value away from zero; for 0 the
    /// smallest positive value). NaN for NaN and ±∞.
    #[must_use]
    fn ulp(&self) -> Self;
    /// Moves `self` by `k` representable values (towards +∞ for `k > 0`), as adding `k` to the
    /// integer bit pattern of an IEEE float of the same sign does (Wächter & Binder's integer
    /// offset). Saturates at ±∞ for `f32`/`f64`.
    #[must_use]
    fn step_ulps(&self, k: i64) -> Self;

    /// True for values that are neither NaN nor ±∞.
    #[must_use]
    fn is_finite(&self) -> bool;
    /// True for NaN.
    #[must_use]
    fn is_nan(&self) -> bool;
    /// True when the sign bit is set (also for −0 and NaN with the sign bit).
    #[must_use]
    fn is_sign_negative(&self) -> bool;

    /// +∞.
    #[must_use]
    fn infinity() -> Self;
    /// The largest finite value (for `Mp`, a large power of two standing in for it).
    #[must_use]
    fn max_finite() -> Self;

    /// Zero.
    #[must_use]
    fn zero() -> Self {
        Self::lit(0.0)
    }
    /// One.
    #[must_use]
    fn one() -> Self {
        Self::lit(1.0)
    }
    /// Machine epsilon `2^(1−BITS)`, the gap from 1 to the next value.
    #[must_use]
    fn epsilon() -> Self {
        Self::one().next_up() - Self::one()
    }
    /// Unit roundoff `u = 2^−BITS` (pbrt-v4's `MachineEpsilon`, half the machine epsilon).
    #[must_use]
    fn unit_roundoff() -> Self {
        Self::epsilon() * Self::lit(0.5)
    }
    /// Higham's `γ(n) = n·u / (1 − n·u)`: a bound on the relative error of `n` chained roundings
    /// (as pbrt-v4's `gamma`). Computed in `Self`, as pbrt-v4 computes it in `Float`; every bound
    /// built on it carries enough slack (pbrt's 1+2γ style constants) to absorb that rounding.
    #[must_use]
    fn gamma(n: u32) -> Self {
        let nu = Self::lit(f64::from(n)) * Self::unit_roundoff();
        nu.clone() / (Self::one() - nu)
    }
    /// The smaller of two values; `other` when `self` is NaN (as `f32::min`).
    #[must_use]
    fn min_of(self, other: Self) -> Self {
        if self < other || other.is_nan() {
            self
        } else {
            other
        }
    }
    /// The larger of two values; `other` when `self` is NaN (as `f32::max`).
    #[must_use]
    fn max_of(self, other: Self) -> Self {
        if self > other || other.is_nan() {
            self
        } else {
            other
        }
    }
    /// `self²`.
    #[must_use]
    fn sqr(&self) -> Self {
        self.clone() * self
    }
    /// True for `±0`.
    #[must_use]
    fn is_zero(&self) -> bool {
        *self == Self::zero()
    }
}

/// `a·b − c·d` with Kahan's FMA trick, accurate to within 1.5 ulp even when the two products
/// nearly cancel (pbrt-v4's `DifferenceOfProducts`). Used where a cross product or a 2D edge
/// function decides a sign.
#[must_use]
pub fn difference_of_products<R: Real>(a: &R, b: &R, c: &R, d: &R) -> R {
    // cd is the rounded product; the FMA recovers its rounding error exactly.
    let cd = c.clone() * d;
    let err = (-c.clone()).mul_add(d, &cd);
    let dop = a.mul_add(b, &-cd);
    dop + err
}

/// `(s, e)` with `s = fl(a + b)` and `e = (a + b) − s` exactly (Knuth's TwoSum: six operations,
/// no branch, any order of magnitudes). Exact when nothing overflows.
#[must_use]
pub fn two_sum<R: Real>(a: &R, b: &R) -> (R, R) {
    let s = a.clone() + b;
    // bb is the part of b that made it into s; the two differences recover what each lost.
    let bb = s.clone() - a;
    let e = (a.clone() - (s.clone() - &bb)) + (b.clone() - &bb);
    (s, e)
}

/// `(p, e)` with `p = fl(a·b)` and `e = a·b − p` exactly (the FMA recovers the product's
/// rounding error). Exact when nothing overflows or underflows.
#[must_use]
pub fn two_product<R: Real>(a: &R, b: &R) -> (R, R) {
    let p = a.clone() * b;
    let e = a.mul_add(b, &-p.clone());
    (p, e)
}

/// The exact rational value of `x`, panicking on NaN/∞ (for callers that checked finiteness).
///
/// # Panics
/// When `x` is NaN or infinite.
#[must_use]
pub fn exact<R: Real>(x: &R) -> Rational {
    x.to_rational()
        .unwrap_or_else(|| panic!("exact(): {} value {x:?} is not finite", R::NAME))
}

/// A precision the harness can run in: the value form of a [`Real`] type, for the command line
/// and for tables. Build one with [`Precision::parse`] or the constants; MPFR widths are limited to
/// [`mp::MP_WIDTHS`], so every value maps to a compiled instantiation (see [`with_real!`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Precision {
    /// IEEE single.
    F32,
    /// IEEE double.
    F64,
    /// MPFR with this many bits (one of [`mp::MP_WIDTHS`]).
    Mp(u32),
}

impl Precision {
    /// Parses `f32`, `f64` or `mp:BITS` (also `mpBITS`); `BITS` must be one of
    /// [`mp::MP_WIDTHS`].
    ///
    /// # Errors
    /// A message naming the accepted values.
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "f32" => return Ok(Precision::F32),
            "f64" => return Ok(Precision::F64),
            _ => {}
        }
        let bits = s
            .strip_prefix("mp:")
            .or_else(|| s.strip_prefix("mp"))
            .and_then(|b| b.parse::<u32>().ok());
        match bits {
            Some(b) if mp::MP_WIDTHS.contains(&b) => Ok(Precision::Mp(b)),
            _ => Err(format!(
                "unknown precision `{s}`; expected f32, f64 or mp:BITS with BITS one of {}",
                mp::MP_WIDTHS.map(|w| w.to_string()).join(", ")
            )),
        }
    }

    /// The name of the corresponding [`Real::NAME`] (`f32`, `f64`, `mp256`).
    #[must_use]
    pub fn name(self) -> String {
        match self {
            Precision::F32 => "f32".into(),
            Precision::F64 => "f64".into(),
            Precision::Mp(b) => format!("mp{b}"),
        }
    }

    /// Significand bits.
    #[must_use]
    pub fn bits(self) -> u32 {
        match self {
            Precision::F32 => 24,
            Precision::F64 => 53,
            Precision::Mp(b) => b,
        }
    }
}

impl std::fmt::Display for Precision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Precision::parse(s)
    }
}

/// Runs `$body` with the type alias `$R` bound to the [`Real`] type of the [`Precision`] `$p`:
/// the one place where a run-time precision becomes a compile-time type.
///
/// ```
/// use raycheck::{real::Precision, with_real, Real};
/// let p = Precision::parse("mp:113").unwrap();
/// let bits = with_real!(p, R => R::MANTISSA_BITS);
/// assert_eq!(bits, 113);
/// ```
#[macro_export]
macro_rules! with_real {
    ($p:expr, $R:ident => $body:expr) => {
        match $p {
            $crate::real::Precision::F32 => {
                type $R = f32;
                $body
            }
            $crate::real::Precision::F64 => {
                type $R = f64;
                $body
            }
            $crate::real::Precision::Mp(24) => {
                type $R = $crate::real::Mp<24>;
                $body
            }
            $crate::real::Precision::Mp(53) => {
                type $R = $crate::real::Mp<53>;
                $body
            }
            $crate::real::Precision::Mp(64) => {
                type $R = $crate::real::Mp<64>;
                $body
            }
            $crate::real::Precision::Mp(113) => {
                type $R = $crate::real::Mp<113>;
                $body
            }
            $crate::real::Precision::Mp(256) => {
                type $R = $crate::real::Mp<256>;
                $body
            }
            $crate::real::Precision::Mp(1024) => {
                type $R = $crate::real::Mp<1024>;
                $body
            }
            $crate::real::Precision::Mp(other) => {
                unreachable!("Precision::Mp({other}) is not a listed width")
            }
        }
    };
}
