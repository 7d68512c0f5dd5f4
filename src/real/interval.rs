//! [`Interval<R>`]: an enclosure `[lo, hi]` of an exact real, kept sound by outward rounding.
//!
//! Each operation computes its endpoints rounded to nearest in `R` and then steps them one value
//! outward (pbrt-v4's `Interval` does the same with `NextFloatDown/Up`): the exact result of a
//! correctly rounded operation lies within half an ulp of the rounded one, so one step is always
//! enough. A type whose operations are not correctly rounded (double-double) steps past its
//! stated error bound instead ([`Real::down_one_rounding`], which is `next_down` for the others). This is the same generic code for every `R`, which keeps `Interval<f32>` and
//! `Interval<Mp<24>>` bit-identical as the rest of the crate is. The one exception is a
//! kernel, not a different rule: on x86-64 the `f32`/`f64` product takes its four endpoint
//! products in SSE2 lanes (`sse2`), bit for bit the generic hull (`tests/bounds.rs` compares
//! them, edge values included).

use std::fmt;
use std::ops::{Add, Div, Mul, Neg, Sub};

use rug::Rational;

use super::Real;

/// A closed interval `[lo, hi]` that contains the exact value of a computation.
#[derive(Clone, PartialEq)]
pub struct Interval<R: Real> {
    /// Lower bound.
    pub lo: R,
    /// Upper bound.
    pub hi: R,
}

impl<R: Real> fmt::Debug for Interval<R> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{:?}, {:?}]", self.lo, self.hi)
    }
}

/// Below the error of one operation ([`Real::down_one_rounding`]: the next value down for a
/// correctly rounded type), except for an exact zero. A sum, difference or quotient that rounds to
/// zero is exactly zero in IEEE arithmetic with gradual underflow (and always in MPFR), so it needs
/// no widening; products are handled in `Mul`, where underflow to zero is possible. Keeping exact
/// zeros exact also keeps `Interval<f32>` and `Interval<Mp<24>>` identical: their next values
/// after 0 differ (the exponent ranges differ).
// inline(always) here and on `point`, `sqr`, `+`, `−`: the a-posteriori bounds of the hit path
// run a few of these per hit, and out of line each moves its endpoints through memory (measured
// for double-double).
#[inline(always)]
fn down<R: Real>(x: R) -> R {
    if x.is_zero() {
        x
    } else {
        x.into_down_one_rounding()
    }
}
/// Above the error of one operation, except for an exact zero (see [`down`]).
#[inline(always)]
fn up<R: Real>(x: R) -> R {
    if x.is_zero() {
        x
    } else {
        x.into_up_one_rounding()
    }
}

impl<R: Real> Interval<R> {
    /// The interval `[lo, hi]`; the endpoints are swapped if given in the wrong order.
    #[must_use]
    pub fn new(lo: R, hi: R) -> Self {
        if hi < lo {
            Interval { lo: hi, hi: lo }
        } else {
            Interval { lo, hi }
        }
    }
    /// The degenerate interval `[x, x]` of an exactly known value.
    #[must_use]
    #[inline(always)]
    pub fn point(x: R) -> Self {
        Interval {
            lo: x.clone(),
            hi: x,
        }
    }
    /// `[v − err, v + err]`, rounded outward.
    #[must_use]
    pub fn with_error(v: &R, err: &R) -> Self {
        let e = err.abs();
        Interval {
            lo: down(R::sub_of(v, &e)),
            hi: up(R::add_of(v, &e)),
        }
    }
    /// `(−∞, +∞)`: what an operation returns when it cannot bound its result (division by an
    /// interval holding 0, NaN inputs).
    #[must_use]
    pub fn entire() -> Self {
        Interval {
            lo: -R::infinity(),
            hi: R::infinity(),
        }
    }
    /// True when the interval holds NaN endpoints (never produced by the operations here).
    #[must_use]
    pub fn is_nan(&self) -> bool {
        self.lo.is_nan() || self.hi.is_nan()
    }
    /// The midpoint, rounded.
    #[must_use]
    pub fn midpoint(&self) -> R {
        (self.lo.clone() + &self.hi) * R::lit(0.5)
    }
    /// `hi − lo`, rounded up.
    #[must_use]
    pub fn width(&self) -> R {
        up(self.hi.clone() - &self.lo)
    }
    /// True when `x` lies in `[lo, hi]`.
    #[must_use]
    pub fn contains(&self, x: &R) -> bool {
        self.lo <= *x && *x <= self.hi
    }
    /// True when the exact rational `q` lies in `[lo, hi]`.
    #[must_use]
    pub fn contains_rational(&self, q: &Rational) -> bool {
        let ge_lo = match self.lo.to_rational() {
            Some(lo) => lo <= *q,
            None => self.lo.is_sign_negative() && !self.lo.is_nan(),
        };
        let le_hi = match self.hi.to_rational() {
            Some(hi) => *q <= hi,
            None => !self.hi.is_sign_negative() && !self.hi.is_nan(),
        };
        ge_lo && le_hi
    }
    /// True when 0 lies in `[lo, hi]`: the sign of the exact value is not decided.
    #[must_use]
    #[inline]
    pub fn contains_zero(&self) -> bool {
        use std::cmp::Ordering::{Equal, Greater, Less};
        matches!(self.lo.cmp_zero(), Some(Less | Equal))
            && matches!(self.hi.cmp_zero(), Some(Greater | Equal))
    }
    /// The enclosure of the exact product of two values, bit for bit
    /// `&Interval::point(a) * &Interval::point(b)`, with one product instead of the four
    /// endpoint products (the four are the same value, see the `Mul` impl; a hardware float's
    /// SSE2 kernel declines the zero products of a normal's zero components, and the
    /// four-product hull it then falls back to costs far more than the one product).
    #[must_use]
    #[inline(always)]
    pub fn product_of(a: &R, b: &R) -> Self {
        product_hull([(a, b)])
    }
    /// The enclosure of `k·x` for a value `k`: `&Interval::point(k) * x` bit for bit, with the
    /// two products `k·lo`, `k·hi` (the four endpoint products repeat them, see the `Mul` impl)
    /// and no point interval made (for MPFR no copy of `k`). A zero `k`, the zero coefficients
    /// of a quadric, would send a hardware float's product to the four-product hull.
    #[must_use]
    #[inline(always)]
    pub fn scaled(k: &R, x: &Interval<R>) -> Self {
        product_hull([(k, &x.lo), (k, &x.hi)])
    }
    /// The upper end of `self / o`, bit for bit `(self / o).hi`. For a dividend in `[0, ∞)` with
    /// a positive upper end and a positive, finite divisor (a bound over a squared length, as
    /// in `plane_residual_bound`), one quotient instead of four: the largest of the four is
    /// `hi / o.lo` (rounding is monotone) and, being non-zero, it is stepped up by one value
    /// whether or not another quotient underflowed, as the division does. A dividend that is
    /// exactly zero over such a divisor gives `lo / o.lo` (below). Every other case (NaN, one
    /// zero or an infinite end, a largest quotient that underflowed to zero) is the division's.
    #[must_use]
    #[inline]
    pub fn quotient_hi(&self, o: &Self) -> R {
        if self.lo >= R::zero()
            && self.hi.gt_zero()
            && self.hi.is_finite()
            && o.lo.gt_zero()
            && o.hi.is_finite()
        {
            let q = R::div_of(&self.hi, &o.lo);
            if !q.is_zero() {
                return q.into_up_one_rounding();
            }
        }
        // A dividend that is exactly zero over the same divisors (a hit point exactly on its
        // plane, as most floor hits of the reference scenes are: `o + t·d` rounds onto the
        // plane's coordinate, and a residual of exact products is exactly zero): the four
        // quotients are zeros, none underflowed, the first of the equal extremes is kept and a
        // zero is not stepped, so the division's upper end is `lo / o.lo`, a zero of `lo`'s sign.
        if self.lo.is_zero() && self.hi.is_zero() && o.lo.gt_zero() && o.hi.is_finite() {
            let q = R::div_of(&self.lo, &o.lo);
            if q.is_zero() {
                return q;
            }
        }
        (self / o).hi
    }
    /// The square, tighter than `self * self` when the interval straddles 0.
    #[must_use]
    #[inline(always)]
    pub fn sqr(&self) -> Self {
        let alo = self.lo.abs();
        let ahi = self.hi.abs();
        let (small, large) = if alo < ahi { (alo, ahi) } else { (ahi, alo) };
        // An underflowed square is the one way a non-zero value squares to zero.
        let l2 = large.sqr();
        let hi = if l2.is_zero() && !large.is_zero() {
            l2.next_up()
        } else {
            up(l2)
        };
        if self.contains_zero() {
            return Interval { lo: R::zero(), hi };
        }
        Interval {
            lo: down(small.sqr()).max_of(R::zero()),
            hi,
        }
    }
    /// The square root of the non-negative part (an interval entirely below 0 gives `[0, 0]`
    /// widened to its rounding; callers check signs first).
    #[must_use]
    pub fn sqrt(&self) -> Self {
        let lo = self.lo.clone().max_of(R::zero());
        let hi = self.hi.clone().max_of(R::zero());
        Interval {
            lo: down(lo.sqrt()).max_of(R::zero()),
            hi: up(hi.sqrt()),
        }
    }
    /// Absolute value.
    #[must_use]
    pub fn abs(&self) -> Self {
        if self.lo >= R::zero() {
            self.clone()
        } else if self.hi <= R::zero() {
            -self.clone()
        } else {
            Interval {
                lo: R::zero(),
                hi: (-self.lo.clone()).max_of(self.hi.clone()),
            }
        }
    }
    /// `self + [0, 0]` up to the sign of a zero end: each non-zero end stepped outward by one
    /// value (the sum's outward rounding of an exact sum), a zero end kept.
    #[must_use]
    #[inline(always)]
    pub fn stepped_out(self) -> Self {
        Interval {
            lo: down(self.lo),
            hi: up(self.hi),
        }
    }
    /// The larger absolute value of the endpoints: a bound on `|x|` for every `x` inside.
    #[must_use]
    #[inline]
    pub fn max_abs(&self) -> R {
        self.lo.abs().max_of(self.hi.abs())
    }
}

impl<R: Real> Neg for Interval<R> {
    type Output = Self;
    fn neg(self) -> Self {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl<R: Real> Add for &Interval<R> {
    type Output = Interval<R>;
    #[inline(always)]
    fn add(self, o: Self) -> Interval<R> {
        Interval {
            lo: down(R::add_of(&self.lo, &o.lo)),
            hi: up(R::add_of(&self.hi, &o.hi)),
        }
    }
}

impl<R: Real> Sub for &Interval<R> {
    type Output = Interval<R>;
    #[inline(always)]
    fn sub(self, o: Self) -> Interval<R> {
        Interval {
            lo: down(R::sub_of(&self.lo, &o.hi)),
            hi: up(R::sub_of(&self.hi, &o.lo)),
        }
    }
}

impl<R: Real> Mul for &Interval<R> {
    type Output = Interval<R>;
    #[inline]
    fn mul(self, o: Self) -> Interval<R> {
        // The extremes of a product of intervals are among the four endpoint products, in the
        // order lo·lo, lo·hi, hi·lo, hi·hi. A factor that is a single value (lo = hi: the
        // coefficients and exact inputs most products here have) repeats two of them: the
        // repeat is the same value (the endpoints are equal values, and the operations are
        // functions of the values up to the sign of a zero), and the hull keeps the first of
        // equal extremes, so dropping the repeats gives the same interval, bit for bit, with one
        // or two products instead of four (an MPFR product allocates). A NaN endpoint is never
        // equal to itself, so it takes the four products and gives the entire line. Hardware
        // floats skip the repeat tests, whose branches and moves cost them more than they save
        // (measured: +8 % on an f32 path render of slide19_path): on x86-64 they take the SSE2
        // kernel, which declines only zero or NaN products, and otherwise the four-product hull.
        if !R::COSTLY_OPS {
            #[cfg(target_arch = "x86_64")]
            if let Some(hull) = sse2::product_hull(self, o) {
                return hull;
            }
            return four_product_hull(self, o);
        }
        match (self.lo == self.hi, o.lo == o.hi) {
            (true, true) => product_hull([(&self.lo, &o.lo)]),
            (true, false) => product_hull([(&self.lo, &o.lo), (&self.lo, &o.hi)]),
            (false, true) => product_hull([(&self.lo, &o.lo), (&self.hi, &o.lo)]),
            (false, false) => product_hull([
                (&self.lo, &o.lo),
                (&self.lo, &o.hi),
                (&self.hi, &o.lo),
                (&self.hi, &o.hi),
            ]),
        }
    }
}

/// The product by its definition (the four endpoint products, their hull copied out), for the
/// hardware floats: the same result as [`product_hull`] of the four pairs (and the case of it
/// that [`sse2::product_hull`] leaves: a zero or NaN product).
#[inline(never)]
fn four_product_hull<R: Real>(a: &Interval<R>, b: &Interval<R>) -> Interval<R> {
    let p = [
        a.lo.clone() * &b.lo,
        a.lo.clone() * &b.hi,
        a.hi.clone() * &b.lo,
        a.hi.clone() * &b.hi,
    ];
    if p.iter().any(Real::is_nan) {
        return Interval::entire();
    }
    // A product that rounded to zero from two non-zero factors underflowed.
    let underflow = |x: &R, y: &R, p: &R| p.is_zero() && !x.is_zero() && !y.is_zero();
    let underflowed = underflow(&a.lo, &b.lo, &p[0])
        || underflow(&a.lo, &b.hi, &p[1])
        || underflow(&a.hi, &b.lo, &p[2])
        || underflow(&a.hi, &b.hi, &p[3]);
    let (mut lo, mut hi) = (p[0].clone(), p[0].clone());
    for x in &p[1..] {
        if *x < lo {
            lo = x.clone();
        }
        if *x > hi {
            hi = x.clone();
        }
    }
    if underflowed {
        Interval {
            lo: lo.down_one_rounding(),
            hi: hi.up_one_rounding(),
        }
    } else {
        Interval {
            lo: down(lo),
            hi: up(hi),
        }
    }
}

/// The outward hull ([`outward_hull`]) of the products of the factor pairs, or the entire line
/// when one is NaN.
#[inline(always)]
fn product_hull<R: Real, const N: usize>(factors: [(&R, &R); N]) -> Interval<R> {
    let p = factors.map(|(x, y)| R::mul_of(x, y));
    if p.iter().any(Real::is_nan) {
        return Interval::entire();
    }
    // A product that rounded to zero from two non-zero factors underflowed.
    let underflowed = factors
        .iter()
        .zip(&p)
        .any(|((x, y), p)| p.is_zero() && !x.is_zero() && !y.is_zero());
    outward_hull(p, underflowed)
}

impl<R: Real> Div for &Interval<R> {
    type Output = Interval<R>;
    fn div(self, o: Self) -> Interval<R> {
        if o.contains_zero() || self.is_nan() || o.is_nan() {
            return Interval::entire();
        }
        let q = [
            R::div_of(&self.lo, &o.lo),
            R::div_of(&self.lo, &o.hi),
            R::div_of(&self.hi, &o.lo),
            R::div_of(&self.hi, &o.hi),
        ];
        if q.iter().any(Real::is_nan) {
            return Interval::entire();
        }
        // A non-zero numerator endpoint over a huge divisor that gave zero underflowed. Checked
        // per endpoint: a numerator interval that merely contains zero, such as [0, tiny], still
        // has a non-zero endpoint whose quotient can underflow.
        let nums = [&self.lo, &self.lo, &self.hi, &self.hi];
        let underflowed = q.iter().zip(nums).any(|(v, n)| v.is_zero() && !n.is_zero());
        outward_hull(q, underflowed)
    }
}

/// The smallest interval holding the rounded endpoint results, stepped outward: by one value
/// except at exact zeros (see [`down`]) — unless a result `underflowed` to zero, when every
/// endpoint is stepped. Of equal extremes the first is kept (it matters only for the sign of a
/// zero). The extremes are moved out of `v`, not copied.
#[inline(always)]
fn outward_hull<R: Real, const N: usize>(v: [R; N], underflowed: bool) -> Interval<R> {
    let (mut lo, mut hi) = (0, 0);
    for i in 1..N {
        if v[i] < v[lo] {
            lo = i;
        }
        if v[i] > v[hi] {
            hi = i;
        }
    }
    let mut v = v.map(Some);
    let (lo, hi) = match (v[lo].take(), v[hi].take()) {
        (Some(l), Some(h)) => (l, h),
        // One element is both extremes (all values equal).
        (Some(l), None) => (l.clone(), l),
        _ => unreachable!("the extremes are taken once each"),
    };
    if underflowed {
        Interval {
            lo: lo.into_down_one_rounding(),
            hi: hi.into_up_one_rounding(),
        }
    } else {
        Interval {
            lo: down(lo),
            hi: up(hi),
        }
    }
}

// A sum or difference of owned intervals is made in the left operand's endpoints (the same
// operations as the borrowed form; for MPFR no new values).
impl<R: Real> Add for Interval<R> {
    type Output = Interval<R>;
    #[inline(always)]
    fn add(self, o: Self) -> Interval<R> {
        Interval {
            lo: down(self.lo + &o.lo),
            hi: up(self.hi + &o.hi),
        }
    }
}

impl<R: Real> Sub for Interval<R> {
    type Output = Interval<R>;
    #[inline(always)]
    fn sub(self, o: Self) -> Interval<R> {
        Interval {
            lo: down(self.lo - &o.hi),
            hi: up(self.hi - &o.lo),
        }
    }
}

macro_rules! by_value {
    ($tr:ident, $m:ident) => {
        impl<R: Real> $tr for Interval<R> {
            type Output = Interval<R>;
            fn $m(self, o: Self) -> Interval<R> {
                (&self).$m(&o)
            }
        }
    };
}
by_value!(Mul, mul);
by_value!(Div, div);

/// The hardware floats' interval product with the four endpoint products in SSE2 vector
/// registers. SSE2 is part of the x86-64 baseline, so this needs no run-time CPU dispatch and
/// gives the same bits on every x86-64 machine; its lanes are IEEE operations, each the scalar
/// operation bit for bit (no fused multiply-add, no other rounding).
#[cfg(target_arch = "x86_64")]
mod sse2 {
    use std::any::Any;
    use std::arch::x86_64::{
        __m128, __m128d, _mm_cmpeq_pd, _mm_cmpeq_ps, _mm_cmpunord_pd, _mm_cmpunord_ps,
        _mm_cvtsd_f64, _mm_cvtss_f32, _mm_max_pd, _mm_max_ps, _mm_min_pd, _mm_min_ps,
        _mm_movemask_pd, _mm_movemask_ps, _mm_mul_pd, _mm_mul_ps, _mm_or_pd, _mm_or_ps,
        _mm_set1_pd, _mm_set_pd, _mm_set_ps, _mm_setzero_pd, _mm_setzero_ps, _mm_shuffle_ps,
        _mm_unpackhi_pd,
    };

    use super::Interval;
    use crate::real::Real;

    /// [`super::four_product_hull`] of `a` and `b` when `R` is `f32` or `f64` and no endpoint
    /// product is zero or NaN; `None` otherwise (the caller then takes the scalar hull).
    ///
    /// Why the restriction makes it the same result, bit for bit: the scalar hull keeps the
    /// first of equal extremes, and equal values have equal bits except `−0` and `+0`; with no
    /// zero product the least and the greatest product are single bit patterns, which any order
    /// of comparisons finds. No zero product also means no underflow to zero, and a non-zero
    /// endpoint is always stepped outward, so the steps are the scalar hull's. A NaN product
    /// (`0·∞`) gives the entire line, which the scalar hull decides. (Zeros are common, the
    /// zero coefficients of a quadric, but handling them here measured more mispredicted
    /// branches than the scalar call it saves.)
    #[inline(always)]
    pub(super) fn product_hull<R: Real>(a: &Interval<R>, b: &Interval<R>) -> Option<Interval<R>> {
        // The type test is on `TypeId`s known at compile time: each instantiation keeps one arm.
        let (a_any, b_any): (&dyn Any, &dyn Any) = (a, b);
        let mut out: Option<Interval<R>> = None;
        let slot: &mut dyn Any = &mut out;
        if let (Some(a), Some(b), Some(slot)) = (
            a_any.downcast_ref::<Interval<f32>>(),
            b_any.downcast_ref::<Interval<f32>>(),
            slot.downcast_mut::<Option<Interval<f32>>>(),
        ) {
            *slot = hull_f32(a, b);
        } else if let (Some(a), Some(b), Some(slot)) = (
            a_any.downcast_ref::<Interval<f64>>(),
            b_any.downcast_ref::<Interval<f64>>(),
            slot.downcast_mut::<Option<Interval<f64>>>(),
        ) {
            *slot = hull_f64(a, b);
        }
        out
    }

    /// The four products `lo·lo, lo·hi, hi·lo, hi·hi` in the lanes of one multiply, their least
    /// and greatest by two steps of lane-wise min and max, each stepped one value outward.
    #[inline(always)]
    fn hull_f32(a: &Interval<f32>, b: &Interval<f32>) -> Option<Interval<f32>> {
        // SAFETY: SSE and SSE2 are enabled on every x86-64 target (the architecture's
        // baseline); these intrinsics only compute on registers.
        unsafe {
            // `_mm_set_ps` takes the lanes from the highest down: lanes 0..3 are
            // (lo, lo, hi, hi) times (lo, hi, lo, hi).
            let x: __m128 = _mm_set_ps(a.hi, a.hi, a.lo, a.lo);
            let y: __m128 = _mm_set_ps(b.hi, b.lo, b.hi, b.lo);
            let p = _mm_mul_ps(x, y);
            // A zero or NaN product leaves it to the scalar hull (see `product_hull`).
            let special = _mm_or_ps(_mm_cmpeq_ps(p, _mm_setzero_ps()), _mm_cmpunord_ps(p, p));
            if _mm_movemask_ps(special) != 0 {
                return None;
            }
            // Lanes (2, 3, 0, 1), then (1, 0, 3, 2) of that: after both steps every lane holds
            // the least (greatest) of the four.
            let swap_halves = |v: __m128| _mm_shuffle_ps::<0b01_00_11_10>(v, v);
            let swap_pairs = |v: __m128| _mm_shuffle_ps::<0b10_11_00_01>(v, v);
            let (lo, hi) = (_mm_min_ps(p, swap_halves(p)), _mm_max_ps(p, swap_halves(p)));
            let (lo, hi) = (
                _mm_min_ps(lo, swap_pairs(lo)),
                _mm_max_ps(hi, swap_pairs(hi)),
            );
            Some(Interval {
                lo: _mm_cvtss_f32(lo).into_down_one_rounding(),
                hi: _mm_cvtss_f32(hi).into_up_one_rounding(),
            })
        }
    }

    /// [`hull_f32`] in two registers of two lanes: `a.lo·(lo, hi)` and `a.hi·(lo, hi)`.
    #[inline(always)]
    fn hull_f64(a: &Interval<f64>, b: &Interval<f64>) -> Option<Interval<f64>> {
        // SAFETY: as in `hull_f32`.
        unsafe {
            let y: __m128d = _mm_set_pd(b.hi, b.lo);
            let p01 = _mm_mul_pd(_mm_set1_pd(a.lo), y);
            let p23 = _mm_mul_pd(_mm_set1_pd(a.hi), y);
            let zero = _mm_setzero_pd();
            let special = _mm_or_pd(
                _mm_or_pd(_mm_cmpeq_pd(p01, zero), _mm_cmpunord_pd(p01, p01)),
                _mm_or_pd(_mm_cmpeq_pd(p23, zero), _mm_cmpunord_pd(p23, p23)),
            );
            if _mm_movemask_pd(special) != 0 {
                return None;
            }
            let (lo, hi) = (_mm_min_pd(p01, p23), _mm_max_pd(p01, p23));
            let (lo, hi) = (
                _mm_min_pd(lo, _mm_unpackhi_pd(lo, lo)),
                _mm_max_pd(hi, _mm_unpackhi_pd(hi, hi)),
            );
            Some(Interval {
                lo: _mm_cvtsd_f64(lo).into_down_one_rounding(),
                hi: _mm_cvtsd_f64(hi).into_up_one_rounding(),
            })
        }
    }
}
