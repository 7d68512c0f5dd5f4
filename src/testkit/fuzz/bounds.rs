//! The magnitude windows and rounding constants every claim is built from: where `R`'s exponent
//! range makes a bound mean what it says ([`normal_window`], [`est_window`]), the unit roundoff,
//! the underflow quantum `η`, Higham's `γ(n)`, and the `f64` helpers the bounds are evaluated
//! with.
//!
//! The bounds are evaluated in `f64` from exact values; `SLACK` absorbs that evaluation. For
//! MPFR types (unbounded exponent) every magnitude is first narrowed to [`est_window`], so that
//! an `f64` estimate neither over- nor underflows.

use crate::oracle::rational::Q3;
use crate::real::Real;

/// The exponent window of `R` as `f64` magnitudes `(lo, hi)`: a vector whose largest component
/// magnitude lies in `[lo, hi]` can be squared, summed and normalised without overflow or
/// underflow spoiling the result (`lo = √(min normal)·2^(BITS/2 + 4)`, `hi = √max / 2`). `(0, ∞)`
/// for MPFR types, whose exponent range no fuzz input can leave.
#[must_use]
pub fn normal_window<R: Real>() -> (f64, f64) {
    let max = R::max_finite().to_f64();
    if !max.is_finite() {
        return (0.0, f64::INFINITY);
    }
    let emax = libm::log2(max).ceil() as i32; // 128 for f32, 1024 for f64
    let lo = 2f64.powi((2 - emax) / 2 + (R::MANTISSA_BITS / 2) as i32 + 4);
    let hi = 2f64.powi(emax / 2 - 1);
    (lo, hi)
}

/// The largest finite value of `R` as an `f64` (`∞` for MPFR types: no fuzz input overflows
/// them).
#[must_use]
pub fn overflow_limit<R: Real>() -> f64 {
    R::max_finite().to_f64()
}

pub(crate) fn max_abs(v: [f64; 3]) -> f64 {
    v[0].abs().max(v[1].abs()).max(v[2].abs())
}

/// True when a vector with largest component magnitude `m` can be normalised accurately in `R`
/// (never the zero vector).
pub(crate) fn in_window<R: Real>(m: f64) -> bool {
    let (lo, hi) = normal_window::<R>();
    m > 0.0 && m >= lo && m <= hi
}

/// [`normal_window`] of `R` intersected with that of `f64`: the magnitudes whose `f64`
/// estimates (products of a few of them included) neither underflow nor overflow in `f64`, so
/// that a bound evaluated in `f64` from them means what it says. Only MPFR types, whose own
/// window is unbounded, are narrowed by it (a margin `4096·u·Z·κ` of an `Mp<64>` triangle at
/// 10⁻³¹⁰ underflowed to 0 in `f64`, and claimed a hit that the formulation's conservative test
/// rightly refused: `watertight_margin_underflow_in_f64_is_no_claim`).
#[must_use]
pub fn est_window<R: Real>() -> (f64, f64) {
    let (lo, hi) = normal_window::<R>();
    let (lo64, hi64) = normal_window::<f64>();
    (lo.max(lo64), hi.min(hi64))
}

/// True when `m` lies in [`est_window`] (and is not 0).
pub(crate) fn in_est_window<R: Real>(m: f64) -> bool {
    let (lo, hi) = est_window::<R>();
    m > 0.0 && m >= lo && m <= hi
}

/// True when the exact `|t|` (as `f64`) can be claimed about: far from underflow in `f64` and in
/// `R` (an f32 quadric root at −7·10⁻³⁹, subnormal, came out as 0:
/// `exact_claim_needs_t_above_underflow`), and below `R`'s overflow range.
pub(crate) fn t_ok<R: Real>(tf: f64) -> bool {
    est_ok(tf)
        && tf >= pow2(R::MANTISSA_BITS as i32) * min_normal::<R>()
        && within(tf, overflow_limit::<R>() / 16.0)
}

/// True when an `f64` estimate that a bound divides by is finite and far from `f64`'s underflow
/// (its relative error is then `f64`'s own, which `SLACK` covers).
pub(crate) fn est_ok(x: f64) -> bool {
    x.is_finite() && x.abs() >= pow2(-900)
}

pub(crate) fn pow2(e: i32) -> f64 {
    2f64.powi(e)
}

/// `x ≤ bound`, false when either is NaN: every bound test is written this way round, so that
/// a NaN makes no claim and fails no answer silently.
pub(crate) fn within(x: f64, bound: f64) -> bool {
    x <= bound
}

/// Relative slack on every bound evaluated in `f64` (its own rounding is ~10⁻¹⁶).
pub(crate) const SLACK: f64 = 1.0 + 1.0 / 1024.0;

/// Higham's `γ(n)` for unit roundoff `u`.
pub(crate) fn gam(n: f64, u: f64) -> f64 {
    n * u / (1.0 - n * u)
}

/// The unit roundoff `u = 2^−BITS` of `R`.
pub(crate) fn unit<R: Real>() -> f64 {
    pow2(-(R::MANTISSA_BITS as i32))
}

/// The absolute error one underflowing operation can add to a bound, as an `f64`: the least
/// positive (subnormal) value of `R` for the hardware types; for MPFR types, whose exponent
/// range no fuzz input leaves, that of `f64`, in which every bound is evaluated.
///
/// For `f32` and `f64` the type's own quantum is at least `f64`'s, so it also covers the
/// underflow of the `f64` evaluation. For MPFR it used to be 0, and that evaluation was left
/// uncovered: in `Mp<256>` (`u = 2⁻²⁵⁶`) a term `u·x` with `x` below `2⁻⁸¹⁸` underflows in
/// `f64`, and a plane's t bound came out as `u·|t|` alone (0.55 ulp) against the formulation's
/// 0.7 ulp. With `f64`'s quantum per operation the bound holds whatever `R`'s unit roundoff;
/// for `Mp<64>` it adds at most 2⁻¹⁰⁷⁰ to bounds of at least 2⁻⁹⁶⁴.
pub(crate) fn eta<R: Real>() -> f64 {
    if overflow_limit::<R>().is_finite() {
        R::zero().next_up().to_f64()
    } else {
        f64::from_bits(1)
    }
}

/// The smallest normal value of `R` as an `f64` (0 for MPFR types).
pub(crate) fn min_normal<R: Real>() -> f64 {
    let max = overflow_limit::<R>();
    if !max.is_finite() {
        return 0.0;
    }
    pow2(2 - libm::log2(max).ceil() as i32)
}

/// The working precision for differences of exact values (far below any bound of `R`).
pub(crate) fn diff_prec<R: Real>() -> u32 {
    2 * R::MANTISSA_BITS + 128
}

pub(crate) fn f3(q: &Q3) -> [f64; 3] {
    [q[0].to_f64(), q[1].to_f64(), q[2].to_f64()]
}

pub(crate) fn abs3(v: [f64; 3]) -> [f64; 3] {
    v.map(f64::abs)
}

pub(crate) fn norm(v: [f64; 3]) -> f64 {
    dot(v, v).sqrt()
}

/// `a − b`.
pub(crate) fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// `a + b`.
pub(crate) fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
/// `a·s`.
pub(crate) fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
/// `a·b`.
pub(crate) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// `a ⊙ b` (componentwise).
pub(crate) fn mul(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}
