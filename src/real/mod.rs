//! The scalar abstraction: every intersector, camera and integrator is generic over [`Real`].
//!
//! Four families implement it: `f32` and `f64` (hardware IEEE 754, [`float`]),
//! [`Mp<BITS>`](mp::Mp), an MPFR number whose precision is part of the type, and
//! [`DoubleDouble`] (pairs of `f64`, [`dd`]), which is not correctly rounded and states its own
//! contract ([`Rounding::Bounded`]). IEEE `+ − × ÷ √` and
//! the fused multiply-add are correctly rounded, and so is MPFR: `Mp<24>` therefore reproduces `f32`
//! bit for bit and `Mp<53>` reproduces `f64` (away from overflow and subnormals, where the exponent
//! ranges differ). The test-suite checks exactly that, so any path that is not truly the same generic
//! code shows up as a difference.
//!
//! [`Interval<R>`](interval::Interval) gives outward-rounded enclosures on top of any `Real`.

pub mod adaptive;
pub mod contract;
pub mod dd;
pub mod float;
pub mod interval;
pub mod mp;
pub mod mp_alloc;
pub mod precisions;
pub mod precomputed;
pub mod tracked;

use std::fmt::{Debug, Display};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use rug::Rational;

pub use adaptive::Adaptive;
pub use dd::DoubleDouble;
pub use interval::Interval;
pub use mp::{Mp, Wider};
pub use precisions::Precision;
pub use precomputed::{NotKept, PrecomputedSlot};
pub use tracked::Tracked;

/// A real-number type the whole pipeline can run in.
///
/// Not `Copy`: MPFR values own heap memory, so generic code clones explicitly (a no-op for floats).
/// Constants go through [`Real::lit`], never a bare float literal, so that a constant is rounded to
/// the type under test exactly as the hardware would round it.
///
/// # The floating-point contract
/// An implementation is a **binary floating-point type of fixed precision** `p =
/// MANTISSA_BITS`: its finite non-zero values are `±m·2^e` with an integer `2^(p−1) ≤ m < 2^p`
/// (normal numbers; IEEE subnormals below the normal range are allowed), the same `p` for every
/// value, plus ±0, ±∞ and NaN. The error analysis of the crate (pbrt-v4's `γ(n)`, the oracle's
/// [`ulp_error_q`](crate::oracle::ulp_error_q), the integer offsets) rests on that, so:
/// - `+ − × ÷`, [`sqrt`](Real::sqrt), [`mul_add`](Real::mul_add) (one rounding),
///   [`lit`](Real::lit) and [`from_rational`](Real::from_rational) are **correctly rounded to
///   nearest, ties to even**, in the normal range;
/// - [`epsilon`](Real::epsilon) is `2^(1−p)`, the gap from 1 to the next value, and
///   [`unit_roundoff`](Real::unit_roundoff) is `u = 2^(−p)`, so one rounding has relative error
///   at most `u`;
/// - [`ulp`](Real::ulp)`(x)` is the gap from `x` to its neighbour away from zero: `2^(e−p+1)` for
///   `2^e ≤ |x| < 2^(e+1)` in the normal range; [`next_up`](Real::next_up),
///   [`next_down`](Real::next_down) and [`step_ulps`](Real::step_ulps) walk those neighbours;
/// - [`Wide`](Real::Wide) is again such a type with at least `2p` bits, and widening to it is
///   exact.
///
/// A type that is not binary (decimal), not of fixed precision (double-double's ≈106 bits
/// vary with the exponent gap of its parts) or not round-to-nearest must not claim this
/// contract as it stands: it states its own through [`Real::ROUNDING`] =
/// [`Rounding::Bounded`] (a proven relative error bound per operation, at most `unit_roundoff`)
/// and documents its `ulp` grid, as [`DoubleDouble`] does. The contract is checked:
/// [`precisions::check_contract`] tests the one a type claims on values chosen to expose each
/// clause (run for every precision of the list by `tests/real.rs`), and
/// [`precisions::check_wide_chain`] checks the Wide rule at compile time for every rung of
/// [`precision_list!`](crate::precision_list).
///
/// Code that rounds a bound outward after one operation uses [`Real::down_one_rounding`] /
/// [`Real::up_one_rounding`] (one `next_down`/`next_up` for a correctly rounded type, more for
/// one whose operations may err by more than half an ulp).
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
    /// Significand precision in bits, including the implicit leading bit (24 for `f32`); for a
    /// [`Rounding::Bounded`] type, the precision of the grid its `ulp` and `next_up` walk.
    const MANTISSA_BITS: u32;
    /// The rounding contract the type claims (and [`precisions::check_contract`] holds it to).
    const ROUNDING: Rounding = Rounding::Correct;
    /// True for the certified rung ([`Adaptive`]): [`Shape::intersect`](crate::shapes::Shape::intersect)
    /// then answers with the certified intersector (decisions exactly the oracle's, `t` correctly
    /// rounded) whatever formulation is asked for, and the scene orders hits exactly.
    const CERTIFIED: bool = false;

    /// The scalar the scene's BVH is built and traversed in ([`BvhScalar`]): the type itself for
    /// hardware floats, the narrowest hardware float that holds the type's values otherwise, so
    /// that software arithmetic is spent on primitive tests only.
    const BVH_SCALAR: BvhScalar = BvhScalar::F64;

    /// True when every finite `f64`, and every product of two finite `f64` values, is a value of
    /// the type (so [`Real::lit`] of an `f64` is exact, and so is the product of two such values):
    /// at least 106 bits of significand, correctly rounded, and an exponent range reaching
    /// below `2^−2148`. MPFR's `Mp<BITS>` for `BITS ≥ 106` (its exponent range reaches about
    /// `2^(−2³⁰)`). The scene build uses it to decide in `f64` what such a type would compute
    /// exactly (a triangle's degeneracy, its box: [`crate::shapes::Triangle::degenerate_from_f64`]).
    const EXACT_F64_PRODUCTS: bool = false;

    /// The type a formulation falls back to when a float decision is exactly ambiguous (the
    /// watertight triangle's edge functions): wide enough that the product of two values of
    /// `Self` is exact in it (at least `2·BITS` bits). `f32 → f64`, `f64 → Wider<f64>` (113
    /// bits), `Mp<BITS> → Wider<Mp<BITS>>` with [`mp::wide_bits`] bits (`Mp<24>` → 53, `Mp<53>`
    /// → 113), so that `f32` and `Mp<24>` fall back alike, and `f64` and `Mp<53>`.
    type Wide: Real;

    /// Where a primitive keeps a value of type `T` that it derives once from its own
    /// ([`precomputed`]): [`Option`] for the hardware floats (kept, made at construction),
    /// [`NotKept`] for software arithmetic (made where it is needed, by the same code).
    type Precomputed<T: Clone + std::fmt::Debug + Send + Sync + 'static>: PrecomputedSlot<T>;

    /// `x` rounded to nearest (ties to even) in `Self`: the one way to write a constant.
    #[must_use]
    fn lit(x: f64) -> Self;
    /// Exact value as `f64` when representable, otherwise rounded to nearest.
    #[must_use]
    fn to_f64(&self) -> f64;
    /// The largest `f64` at or below `self` (exact when representable; `−∞` below the range,
    /// NaN for NaN). By default the nearest `f64`, stepped down when it lies above `self` (which
    /// needs [`Real::lit`] exact on it: true for every type with at least `f64`'s range or at most
    /// its precision, the nearest `f64` of such a value having no more bits than the value).
    #[must_use]
    fn to_f64_down(&self) -> f64 {
        let y = self.to_f64();
        match Self::lit(y).partial_cmp(self) {
            Some(std::cmp::Ordering::Greater) => y.next_down(),
            _ => y,
        }
    }
    /// The smallest `f64` at or above `self`: the mirror of [`Real::to_f64_down`].
    #[must_use]
    fn to_f64_up(&self) -> f64 {
        let y = self.to_f64();
        match Self::lit(y).partial_cmp(self) {
            Some(std::cmp::Ordering::Less) => y.next_up(),
            _ => y,
        }
    }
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

    /// Square root, correctly rounded (for a [`Rounding::Bounded`] type, within its bound).
    #[must_use]
    fn sqrt(&self) -> Self;
    /// Absolute value (exact).
    #[must_use]
    fn abs(&self) -> Self;
    /// `self · a + b` with a single rounding (a [`Rounding::Bounded`] type states its own bound:
    /// double-double's is not fused).
    #[must_use]
    fn mul_add(&self, a: &Self, b: &Self) -> Self;
    /// `a + b` from two borrowed values (the plain `a.clone() + b`).
    ///
    /// Why these four exist: generic code cannot write `&a + &b` (the trait bounds cannot name
    /// operators on references), and `a.clone() + b` makes an MPFR value a copy of `a` and then
    /// adds into it. A type whose values own memory overrides them to make the result in one
    /// step (one correctly rounded operation into a fresh value: the same bits, no copy). For a
    /// `Copy` float the default is the operator itself.
    #[must_use]
    #[inline(always)]
    fn add_of(a: &Self, b: &Self) -> Self {
        a.clone() + b
    }
    /// `a − b` from two borrowed values (see [`Real::add_of`]).
    #[must_use]
    #[inline(always)]
    fn sub_of(a: &Self, b: &Self) -> Self {
        a.clone() - b
    }
    /// `a · b` from two borrowed values (see [`Real::add_of`]).
    #[must_use]
    #[inline(always)]
    fn mul_of(a: &Self, b: &Self) -> Self {
        a.clone() * b
    }
    /// `a / b` from two borrowed values (see [`Real::add_of`]).
    #[must_use]
    #[inline(always)]
    fn div_of(a: &Self, b: &Self) -> Self {
        a.clone() / b
    }
    /// `1/self`, correctly rounded (the plain `Self::one() / self`); MPFR divides its integer 1
    /// without making a one.
    #[must_use]
    #[inline(always)]
    fn recip(&self) -> Self {
        Self::one() / self
    }
    /// `a − self` for a `self` the caller no longer needs (the plain `a.clone() − self`): a type
    /// whose values own memory computes it into `self`'s (no new value, no copy).
    #[must_use]
    #[inline(always)]
    fn sub_from(self, a: &Self) -> Self {
        a.clone() - self
    }
    /// `a + self` for a `self` the caller no longer needs (see [`Real::sub_from`]; the operands
    /// stay in this order for a type whose sum might not commute bit for bit).
    #[must_use]
    #[inline(always)]
    fn add_to(self, a: &Self) -> Self {
        a.clone() + self
    }
    /// `a · self` for a `self` the caller no longer needs (the plain `a.clone() · self`): a type
    /// whose values own memory computes it into `self`'s (see [`Real::add_to`]).
    #[must_use]
    #[inline(always)]
    fn mul_to(self, a: &Self) -> Self {
        a.clone() * self
    }
    /// `self + |y|` for a `self` the caller no longer needs (the plain `self + y.abs()`, one
    /// rounding): a type whose values own memory adds or subtracts `y` by its sign bit instead
    /// of making `|y|`.
    #[must_use]
    #[inline(always)]
    fn add_abs(self, y: &Self) -> Self {
        self + y.abs()
    }
    /// `self ← self − a·b`, two roundings (the product, then the difference): the plain
    /// `Self::mul_of(a, b).sub_from(self)`, not a fused operation. `scratch` is any value of the
    /// type, overwritten: a type whose values own memory rounds the product into it (at its
    /// precision, which is the type's) and subtracts it in place, so no value is made; one
    /// scratch serves a whole sequence of such steps. The default ignores it.
    #[inline(always)]
    fn sub_product_assign(&mut self, a: &Self, b: &Self, scratch: &mut Self) {
        let _ = scratch;
        *self = Self::mul_of(a, b).sub_from(self);
    }
    /// `self ← self + a·b`, two roundings: the plain `self + Self::mul_of(a, b)` (operands in this
    /// order; see [`Real::sub_product_assign`] for `scratch`).
    #[inline(always)]
    fn add_product_assign(&mut self, a: &Self, b: &Self, scratch: &mut Self) {
        let _ = scratch;
        *self = Self::mul_of(a, b).add_to(self);
    }
    /// [`Real::mul_sub_mul`] (`a·b − c·d`) with a scratch value for the second product (see
    /// [`Real::sub_product_assign`]): by default `mul_sub_mul` itself, so a type with its own
    /// kernel (double-double) keeps it; MPFR rounds `c·d` into `scratch` and makes one value.
    #[must_use]
    #[inline(always)]
    fn mul_sub_mul_with(a: &Self, b: &Self, c: &Self, d: &Self, scratch: &mut Self) -> Self {
        let _ = scratch;
        Self::mul_sub_mul(a, b, c, d)
    }
    /// `a·b − p` rounded once, for `p = fl(a·b)`: the product's rounding error that
    /// [`two_product`] recovers. By default the fused `a.mul_add(b, −p)`; a type may compute
    /// it another way that gives the same bits (`f32`: exactly in `f64`, no FMA needed).
    #[must_use]
    #[inline]
    fn product_error(a: &Self, b: &Self, p: &Self) -> Self {
        a.mul_add(b, &-p.clone())
    }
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

    /// A value at or below every real whose result of one operation (`+ − × ÷ √`) can have
    /// come out as `self`: [`Real::next_down`] for a correctly rounded type (its error is at most
    /// half an ulp), further down for a [`Rounding::Bounded`] one (at least `unit_roundoff·|x|`).
    #[must_use]
    fn down_one_rounding(&self) -> Self {
        self.next_down()
    }
    /// The mirror of [`Real::down_one_rounding`]: at or above every such real.
    #[must_use]
    fn up_one_rounding(&self) -> Self {
        self.next_up()
    }
    /// [`Real::down_one_rounding`] of a value the caller no longer needs: the same result, but a
    /// type whose values own memory (MPFR) steps this one in place instead of copying it.
    #[must_use]
    #[inline(always)]
    fn into_down_one_rounding(self) -> Self {
        self.down_one_rounding()
    }
    /// [`Real::up_one_rounding`] of a value the caller no longer needs (see
    /// [`Real::into_down_one_rounding`]).
    #[must_use]
    #[inline(always)]
    fn into_up_one_rounding(self) -> Self {
        self.up_one_rounding()
    }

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
    /// Machine epsilon `2^(1−BITS)`, the gap from 1 to the next value (see the contract).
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
    #[inline]
    fn min_of(self, other: Self) -> Self {
        if self < other || other.is_nan() {
            self
        } else {
            other
        }
    }
    /// The larger of two values; `other` when `self` is NaN (as `f32::max`).
    #[must_use]
    #[inline]
    fn max_of(self, other: Self) -> Self {
        if self > other || other.is_nan() {
            self
        } else {
            other
        }
    }
    /// The dot product of length 3, `a₀·b₀ + a₁·b₁ + a₂·b₂` ([`Vec3::dot`](crate::geometry::Vec3::dot)).
    ///
    /// The default is exactly the plain expression, `(a₀·b₀ + a₁·b₁) + a₂·b₂` left to right (five
    /// correctly rounded operations), so every type that keeps it computes what it always did
    /// (`Mp<53>` ≡ `f64` still holds bit for bit). A type may override it with a fused kernel
    /// whose absolute error is at most `γ(3)·Σ|aᵢ·bᵢ|` in its own
    /// [`unit_roundoff`](Real::unit_roundoff) (what the plain expression's error analysis, and
    /// so the pbrt-style bounds built on it, assume), that gives the same bits when the two
    /// factors of a product are swapped, negates exactly when one factor of every product is
    /// negated, and treats NaN, ±∞ and overflow as the plain expression does. Double-double does
    /// ([`dd`]'s contract).
    #[must_use]
    #[inline(always)]
    fn dot3(a0: &Self, b0: &Self, a1: &Self, b1: &Self, a2: &Self, b2: &Self) -> Self {
        Self::mul_of(a0, b0) + Self::mul_of(a1, b1) + Self::mul_of(a2, b2)
    }
    /// The difference of two products `a·b − c·d` (a component of
    /// [`Vec3::cross_naive`](crate::geometry::Vec3::cross_naive), a 2D edge function).
    ///
    /// The default is exactly the plain expression (three correctly rounded operations), which
    /// is odd under swapping its two products: `fl(a·b − c·d) = −fl(c·d − a·b)`. An override
    /// (double-double's fused kernel) must keep that, give the same bits when the factors of a
    /// product are swapped, err by at most `γ(2)·(|a·b| + |c·d|)` in its own
    /// [`unit_roundoff`](Real::unit_roundoff), and treat NaN, ±∞ and overflow as the plain
    /// expression does. Not Kahan's FMA-compensated [`difference_of_products`].
    #[must_use]
    #[inline(always)]
    fn mul_sub_mul(a: &Self, b: &Self, c: &Self, d: &Self) -> Self {
        Self::mul_of(a, b) - Self::mul_of(c, d)
    }
    /// `self²`.
    #[must_use]
    #[inline(always)]
    fn sqr(&self) -> Self {
        Self::mul_of(self, self)
    }
    /// `|self| ≥ |other|` (false when either is NaN), which a type whose values own memory
    /// (MPFR) answers without making the two absolute values.
    #[must_use]
    #[inline(always)]
    fn abs_ge(&self, other: &Self) -> bool {
        self.abs() >= other.abs()
    }
    /// `|self| > |other|` (false when either is NaN; see [`Real::abs_ge`]).
    #[must_use]
    #[inline(always)]
    fn abs_gt(&self, other: &Self) -> bool {
        self.abs() > other.abs()
    }
    /// True when one arithmetic operation costs far more than a branch (software arithmetic:
    /// MPFR, double-double), so that branches which skip operations pay off; for hardware floats
    /// they cost more than the operations they skip.
    const COSTLY_OPS: bool = false;

    /// True for `±0`.
    #[must_use]
    #[inline]
    fn is_zero(&self) -> bool {
        *self == Self::zero()
    }
    /// `self` compared with zero (`None` for NaN): `self.partial_cmp(&Self::zero())`, which a
    /// type whose values own memory (MPFR) answers without making a zero.
    #[must_use]
    #[inline(always)]
    fn cmp_zero(&self) -> Option<std::cmp::Ordering> {
        self.partial_cmp(&Self::zero())
    }
    /// `self > 0` (false for NaN), by [`Real::cmp_zero`].
    #[must_use]
    #[inline(always)]
    fn gt_zero(&self) -> bool {
        self.cmp_zero() == Some(std::cmp::Ordering::Greater)
    }
    /// `self < 0` (false for NaN), by [`Real::cmp_zero`].
    #[must_use]
    #[inline(always)]
    fn lt_zero(&self) -> bool {
        self.cmp_zero() == Some(std::cmp::Ordering::Less)
    }
}

/// What a scene's BVH is built and traversed in for a precision ([`Real::BVH_SCALAR`]).
///
/// A software type (MPFR, double-double) traversing a BVH of its own spends most of a render in
/// box tests and most of its memory in node boxes, although box tests only need to be
/// conservative. So such a scene builds one BVH in a hardware float over boxes rounded *outward*
/// from the precision's primitive boxes, and traverses it with the ray rounded to that float and
/// widened by what the rounding may have moved it ([`crate::accel::RoundedRay`]): no candidate is
/// ever dropped, and only the primitive tests run in the precision itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BvhScalar {
    /// A BVH in the type itself (`f32`, `f64`, [`Adaptive`]: hardware arithmetic already).
    Native,
    /// An `f32` BVH: for types whose values are `f32` values (`Mp<24>`), so that their
    /// traversal computes exactly what `f32`'s does and `Mp<24>` reproduces `f32` bit for bit.
    F32,
    /// An `f64` BVH (`Mp<53>` reproduces `f64` bit for bit; wider types round their rays).
    F64,
}

/// The rounding contract of a [`Real`] type ([`Real::ROUNDING`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rounding {
    /// The fixed-precision binary contract of [`Real`]: every operation correctly rounded to
    /// nearest, ties to even, `u = 2^−MANTISSA_BITS` (IEEE hardware, MPFR).
    Correct,
    /// Not correctly rounded: each operation's error is bounded as [`OpBounds`] states (and
    /// `unit_roundoff` is at least every relative bound), e.g. double-double.
    Bounded(OpBounds),
}

/// Proven error bounds of a [`Rounding::Bounded`] type, as multiples of `2^unit_exp`: the
/// relative error of `+`/`−`, `×`, `÷` and `√`, and `mul_add(a, b, c)`'s absolute error bound
/// `mul_add_product·|a·b| + mul_add_sum·|a·b + c|` (units `2^unit_exp` again), and the
/// absolute error bounds of the fused [`Real::dot3`] and [`Real::mul_sub_mul`] per unit of their
/// products' magnitudes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpBounds {
    /// The exponent of the unit the bounds are counted in (−106 for double-double: `u²`).
    pub unit_exp: i32,
    /// Relative error of `+` and `−`.
    pub add: f64,
    /// Relative error of `×`.
    pub mul: f64,
    /// Relative error of `÷`.
    pub div: f64,
    /// Relative error of `√`.
    pub sqrt: f64,
    /// `mul_add`'s error per unit of `|a·b|`.
    pub mul_add_product: f64,
    /// `mul_add`'s error per unit of `|a·b + c|`.
    pub mul_add_sum: f64,
    /// [`Real::dot3`]'s absolute error per unit of `Σ|aᵢ·bᵢ|` (at most `3·unit_roundoff`, so
    /// within `γ(3)`).
    pub dot3: f64,
    /// [`Real::mul_sub_mul`]'s absolute error per unit of `|a·b| + |c·d|` (at most
    /// `2·unit_roundoff`, so within `γ(2)`).
    pub mul_sub_mul: f64,
}

impl OpBounds {
    /// The largest relative bound (`+ − × ÷ √`), in units of `2^unit_exp`.
    #[must_use]
    pub fn max_relative(&self) -> f64 {
        self.add.max(self.mul).max(self.div).max(self.sqrt)
    }
}

/// `a·b − c·d` with Kahan's FMA trick, accurate to within 1.5 ulp even when the two products
/// nearly cancel (pbrt-v4's `DifferenceOfProducts`). Used where a cross product or a 2D edge
/// function decides a sign. For a [`Rounding::Bounded`] type (double-double), whose `mul_add`
/// is not fused, the trick's error term is exactly zero, so it is [`Real::mul_sub_mul`] there:
/// the type's own `a·b − c·d` (double-double's fused kernel; see [`error_free`]).
#[must_use]
#[inline(always)]
pub fn difference_of_products<R: Real>(a: &R, b: &R, c: &R, d: &R) -> R {
    if !error_free::<R>() {
        return R::mul_sub_mul(a, b, c, d);
    }
    // cd is the rounded product; the FMA recovers its rounding error exactly.
    let cd = R::mul_of(c, d);
    let err = (-c.clone()).mul_add(d, &cd);
    let dop = a.mul_add(b, &-cd);
    dop + err
}

/// Whether TwoSum and TwoProduct are error-free in `R`: true for a correctly rounded type
/// ([`Rounding::Correct`]: `f32`, `f64`, MPFR), false for a [`Rounding::Bounded`] one
/// (double-double). Why it matters: TwoSum's six operations recover `a + b − fl(a + b)` only
/// when `fl` rounds correctly, and TwoProduct needs a fused `mul_add`. In double-double the
/// residual they compute is itself off by about `u²·(|a| + |b|)`, as large as the error it is
/// meant to recover, so [`two_sum`] and [`two_product`] return a zero residual there instead,
/// and the compensated kernels built on them reduce to plain double-double arithmetic (the
/// 106-bit operations are the compensation).
#[must_use]
#[inline(always)]
pub const fn error_free<R: Real>() -> bool {
    matches!(R::ROUNDING, Rounding::Correct)
}

/// `(s, e)` with `s = fl(a + b)` and `e = (a + b) − s` exactly (Knuth's TwoSum: six operations,
/// no branch, any order of magnitudes). Exact when nothing overflows, for a correctly rounded
/// type; for a [`Rounding::Bounded`] one (double-double) `e` is 0 (see [`error_free`]).
#[must_use]
#[inline]
pub fn two_sum<R: Real>(a: &R, b: &R) -> (R, R) {
    let s = R::add_of(a, b);
    if !error_free::<R>() {
        return (s, R::zero());
    }
    // bb is the part of b that made it into s; the two differences recover what each lost.
    let bb = R::sub_of(&s, a);
    // a − (s − bb), then b − bb made in bb's own value (`sub_from`: the same rounding as
    // `sub_of(b, &bb)`, one MPFR value fewer).
    let ea = R::sub_of(&s, &bb).sub_from(a);
    let e = ea + bb.sub_from(b);
    (s, e)
}

/// `(p, e)` with `p = fl(a·b)` and `e = a·b − p` exactly (the FMA recovers the product's
/// rounding error). Exact when nothing overflows or underflows, for a correctly rounded type;
/// double-double's `mul_add` is not fused, so there `e` is 0 (returned without computing
/// `a·b − p = 0`; see [`error_free`]).
#[must_use]
#[inline]
pub fn two_product<R: Real>(a: &R, b: &R) -> (R, R) {
    let p = R::mul_of(a, b);
    if !error_free::<R>() {
        return (p, R::zero());
    }
    let e = R::product_error(a, b, &p);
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
