//! [`Adaptive`]: the certified rung of the ladder — `f32` arithmetic, certified decisions.
//!
//! An `Adaptive` value is an `f32` (same bits, same correctly rounded arithmetic, same contract:
//! [`Rounding::Correct`](super::Rounding::Correct) with 24 bits), so every part of the pipeline
//! that only computes — the camera, the shading, the offsets' arithmetic, the BVH's boxes — runs
//! exactly as in `f32`. What differs is [`Real::CERTIFIED`]: for this type
//! [`Shape::intersect`](crate::shapes::Shape::intersect) ignores the formulation asked for and
//! answers with the certified intersector ([`crate::shapes::certified`]), whose every decision —
//! hit or miss, and (in [`Scene::closest`](crate::scene::Scene::closest)) which primitive is
//! closest — is exactly the oracle's, and whose `t` is the exact parameter correctly rounded to
//! `f32`. It pays for that with a float filter (a certified error bound on the plain `f32`
//! evaluation) and falls back to `f64` intervals and finally to exact rationals only when the
//! filter cannot decide; how often, per shape kind and stage, is counted
//! ([`crate::shapes::certified::FallbackCounts`]).

use std::fmt;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use rug::Rational;

use super::{BvhScalar, Real};

/// An `f32` whose intersections are certified (module documentation).
#[derive(Clone, Copy, Default, PartialEq, PartialOrd)]
pub struct Adaptive(pub f32);

impl Real for Adaptive {
    const NAME: &'static str = "adaptive";
    const MANTISSA_BITS: u32 = f32::MANTISSA_DIGITS;
    const CERTIFIED: bool = true;
    const BVH_SCALAR: BvhScalar = BvhScalar::Native;
    type Wide = f64;
    type Precomputed<T: Clone + std::fmt::Debug + Send + Sync + 'static> = Option<T>;

    #[inline]
    fn lit(x: f64) -> Self {
        Adaptive(<f32 as Real>::lit(x))
    }
    #[inline]
    fn to_f64(&self) -> f64 {
        f64::from(self.0)
    }
    #[inline]
    fn to_rational(&self) -> Option<Rational> {
        self.0.to_rational()
    }
    #[inline]
    fn from_rational(q: &Rational) -> Self {
        Adaptive(f32::from_rational(q))
    }
    #[inline]
    fn to_wide(&self) -> f64 {
        f64::from(self.0)
    }
    #[inline]
    fn from_wide(w: &f64) -> Self {
        Adaptive(f32::from_wide(w))
    }
    #[inline]
    fn sqrt(&self) -> Self {
        Adaptive(self.0.sqrt())
    }
    #[inline]
    fn abs(&self) -> Self {
        Adaptive(self.0.abs())
    }
    #[inline]
    fn mul_add(&self, a: &Self, b: &Self) -> Self {
        Adaptive(self.0.mul_add(a.0, b.0))
    }
    #[inline]
    fn product_error(a: &Self, b: &Self, p: &Self) -> Self {
        Adaptive(<f32 as Real>::product_error(&a.0, &b.0, &p.0))
    }
    #[inline]
    fn next_up(&self) -> Self {
        Adaptive(self.0.next_up())
    }
    #[inline]
    fn next_down(&self) -> Self {
        Adaptive(self.0.next_down())
    }
    #[inline]
    fn ulp(&self) -> Self {
        Adaptive(Real::ulp(&self.0))
    }
    #[inline]
    fn step_ulps(&self, k: i64) -> Self {
        Adaptive(self.0.step_ulps(k))
    }
    #[inline]
    fn is_finite(&self) -> bool {
        self.0.is_finite()
    }
    #[inline]
    fn is_nan(&self) -> bool {
        self.0.is_nan()
    }
    #[inline]
    fn is_sign_negative(&self) -> bool {
        self.0.is_sign_negative()
    }
    #[inline]
    fn infinity() -> Self {
        Adaptive(f32::INFINITY)
    }
    #[inline]
    fn max_finite() -> Self {
        Adaptive(f32::MAX)
    }
    #[inline]
    fn zero() -> Self {
        Adaptive(0.0)
    }
    #[inline]
    fn one() -> Self {
        Adaptive(1.0)
    }
    #[inline]
    fn epsilon() -> Self {
        Adaptive(f32::EPSILON)
    }
}

impl Neg for Adaptive {
    type Output = Adaptive;
    #[inline]
    fn neg(self) -> Adaptive {
        Adaptive(-self.0)
    }
}

/// The four operators by value and by reference, and their assigning forms: `f32`'s.
macro_rules! adaptive_binop {
    ($tr:ident $f:ident $tra:ident $fa:ident) => {
        impl $tr for Adaptive {
            type Output = Adaptive;
            #[inline]
            fn $f(self, rhs: Adaptive) -> Adaptive {
                Adaptive(self.0.$f(rhs.0))
            }
        }
        impl<'a> $tr<&'a Adaptive> for Adaptive {
            type Output = Adaptive;
            #[inline]
            fn $f(self, rhs: &'a Adaptive) -> Adaptive {
                Adaptive(self.0.$f(rhs.0))
            }
        }
        impl $tra for Adaptive {
            #[inline]
            fn $fa(&mut self, rhs: Adaptive) {
                self.0.$fa(rhs.0);
            }
        }
        impl<'a> $tra<&'a Adaptive> for Adaptive {
            #[inline]
            fn $fa(&mut self, rhs: &'a Adaptive) {
                self.0.$fa(rhs.0);
            }
        }
    };
}

adaptive_binop!(Add add AddAssign add_assign);
adaptive_binop!(Sub sub SubAssign sub_assign);
adaptive_binop!(Mul mul MulAssign mul_assign);
adaptive_binop!(Div div DivAssign div_assign);

impl fmt::Debug for Adaptive {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(&self.0, f)
    }
}

impl fmt::Display for Adaptive {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}
