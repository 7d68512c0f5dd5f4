//! [`DoubleDouble`]: ≈106-bit arithmetic from pairs of `f64` (double-word arithmetic).
//!
//! A value is an unevaluated sum `hi + lo` of two doubles kept **canonical**: `hi = RN(hi + lo)`
//! (so `|lo| ≤ ulp(hi)/2`, and the pair of a value is unique), with `lo = 0` for ±0, ±∞ and NaN.
//! The operations are the accurate algorithms of Joldes, Muller & Popescu, "Tight and rigorous
//! error bounds for basic building blocks of double-word arithmetic" (ACM TOMS 44(2), 2017; JMP
//! below) and, for the square root, of Lefèvre, Louvet, Muller, Picot & Rideau, "Accurate
//! calculation of Euclidean norms using double-word arithmetic" (ACM TOMS 49(1), 2023), built on
//! the error-free transformations TwoSum, Fast2Sum and TwoProd (with the FMA).
//!
//! # Its floating-point contract (not the fixed-precision one)
//! Double-double is not a binary format of fixed precision: `1 + 2⁻²⁰⁰` is a value, and its
//! operations are not correctly rounded. What it claims instead, [`Real::ROUNDING`] =
//! [`Rounding::Bounded`] with the bounds of [`DD_BOUNDS`] (in units of `u² = 2⁻¹⁰⁶`, `u = 2⁻⁵³`),
//! away from overflow and from `|x| < 2⁻⁹⁶⁹` (where `lo` goes subnormal and bits are lost):
//! - `+`, `−`: relative error ≤ 3u² (JMP Algorithm 6, `3u² + 13u³`); `×`: ≤ 7u²/(1 − u)²
//!   (Algorithm 10, the cross terms summed in `f64`; proved at `mul_dw`); `÷`: ≤ 9.8u²
//!   (Algorithm 18, with FMA, whose product is Algorithm 12's); `√`: ≤ 25/8·u² (Lefèvre et al.);
//! - an operand that is a plain `f64` (`lo = 0`: a literal, a coordinate read from a scene) takes
//!   a cheaper path: for `+`/`−` the algorithm that gives exactly Algorithm 6's bits (Algorithm 4,
//!   DW + FP; TwoSum for two of them), for `×` DW × FP (Algorithm 9, with FMA, ≤ 2u²) or TwoProd
//!   (exact) — each within the bounds above;
//! - `+` and `×` commute bit for bit and are odd (`(−x)·y = −(x·y)`), as in IEEE arithmetic (the
//!   watertight triangle's shared edges need it; `mul_dw` says why `×` has it);
//! - [`mul_add`](Real::mul_add)`(a, b, c)` is **not** fused: the product then the sum, so its error
//!   is bounded by `7.01u²·|a·b| + 3.01u²·|a·b + c|` (the product's `7u²/(1 − u)²` plus the
//!   sum's error on it, `21u⁴`), not relative to `|a·b + c|`;
//! - [`dot3`](Real::dot3)`(a₀, b₀, a₁, b₁, a₂, b₂)` and [`mul_sub_mul`](Real::mul_sub_mul)`(a,
//!   b, c, d)` are **fused** kernels (the leading parts' products summed error-free, every error
//!   term in `f64`, one final TwoSum; `dot3_dw`, `mul_sub_mul_dw`), with absolute errors
//!   `≤ 22u²·Σ|aᵢ·bᵢ|` and `≤ 16u²·(|a·b| + |c·d|)`: within `γ(3)` and `γ(2)` of the
//!   `unit_roundoff` below, as the plain expressions' analyses assume, but not relative to the
//!   result when the products cancel. Both commute within each product, `mul_sub_mul` is odd
//!   under swapping its two products (`a·b − c·d = −(c·d − a·b)` exactly, as in IEEE
//!   arithmetic; the watertight triangle's edge functions need it), and NaN, ±∞ and overflow
//!   come out as the `f64` expression on the leading parts gives them (an exact zero as `+0`
//!   unless that expression is a zero);
//! - [`unit_roundoff`](Real::unit_roundoff) is `2⁻¹⁰² = 16u²`, at least every relative bound
//!   above, so a pbrt-style `γ(n)` built on it bounds `n` chained operations soundly;
//! - the **106-bit grid**: [`MANTISSA_BITS`](Real::MANTISSA_BITS) is 106, [`ulp`](Real::ulp)`(x)`
//!   is `2^(e−105)` for `2^e ≤ |x| < 2^(e+1)` (floored at `2⁻¹⁰⁷⁴`), every point of that grid is
//!   a value, and [`next_up`](Real::next_up) / [`next_down`](Real::next_down) /
//!   [`step_ulps`](Real::step_ulps) walk the grid: `next_up(x)` is the least grid point above `x`
//!   (for `x` on the grid, `x + ulp(x)`), so [`epsilon`](Real::epsilon) is `2⁻¹⁰⁵`. One operation
//!   may err by up to 16 grid steps, so outward rounding after an operation uses
//!   [`down_one_rounding`](Real::down_one_rounding) / [`up_one_rounding`](Real::up_one_rounding),
//!   not one step;
//! - [`lit`](Real::lit) is exact; [`from_rational`](Real::from_rational) gives the nearest value
//!   (`hi = RN(q)`, `lo = RN(q − hi)`, renormalized); [`to_rational`](Real::to_rational) is exact;
//! - [`Wide`](Real::Wide) is a 256-bit MPFR type (≥ 2·106); widening is exact for values whose
//!   bits span at most 256 places (every grid point, every pair whose `lo` is within 150 bits of
//!   `hi`), otherwise rounded to nearest;
//! - NaN and ±∞ behave as in `f64` (the IEEE operation on the `hi` parts decides them), and so do
//!   signed zeros.
//!
//! [`check_contract`](super::precisions::check_contract) measures each bound against exact
//! results over adversarial operands.
//!
//! # Why not the `twofloat` crate
//! `twofloat` 0.8.4, measured against exact rationals and MPFR over 2·10⁶ adversarial operand
//! pairs: `+` 2.25u², `×` 3.46u², but `÷` up to `2⁵³·u²` (its DW/DW division computes
//! `1 − yh·th` without the FMA that JMP's Algorithm 18 needs, so a quotient near ±1 is only
//! `f64`-accurate) and `√` 8.1u² with no proven bound; and its infinities break `Real`'s
//! order: `−∞ < 1` is false, `+∞ == −∞`, and `∞·2`, `∞ + 1`, `1/0` are NaN.

use std::fmt;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use rug::{Float, Rational};

use super::float::rational_to_f64;
use super::{OpBounds, Real, Rounding, Wider};

/// The bounds [`DoubleDouble`] claims, in units of `u² = 2⁻¹⁰⁶` (see the [module docs](self)).
pub const DD_BOUNDS: OpBounds = OpBounds {
    unit_exp: -106,
    add: 3.01,
    mul: 7.01,
    div: 9.8,
    sqrt: 3.125,
    mul_add_product: 7.01,
    mul_add_sum: 3.01,
    dot3: 22.0,
    mul_sub_mul: 16.0,
};

/// A double-double number `hi + lo`, canonical (`hi = RN(hi + lo)`); see the [module docs](self).
#[derive(Clone, Copy, PartialEq)]
pub struct DoubleDouble {
    /// The leading part: the value rounded to nearest `f64`.
    hi: f64,
    /// The trailing part: `value − hi`, exactly.
    lo: f64,
}

/// `(s, e)` with `s = RN(a + b)` and `s + e = a + b` exactly (Knuth's TwoSum, any magnitudes).
#[inline(always)]
#[must_use]
pub fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    // What each operand lost in s, recovered separately (no ordering precondition).
    (s, (a - (s - bb)) + (b - bb))
}

/// `(s, e)` with `s = RN(a + b)` and `s + e = a + b` exactly **provided the exponent of `a` is at
/// least that of `b`** (Dekker's Fast2Sum, JMP Algorithm 1); wrong otherwise.
#[inline(always)]
#[must_use]
pub fn fast_two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    // s − a is exact under the precondition, so b − (s − a) is the rounding error.
    (s, b - (s - a))
}

/// `(p, e)` with `p = RN(a·b)` and `p + e = a·b` exactly (the FMA recovers the product's error).
#[inline(always)]
#[must_use]
pub fn two_prod(a: f64, b: f64) -> (f64, f64) {
    two_prod_with::<Libm>(a, b)
}

/// How a kernel computes `RN(a·b + c)`, the one correctly rounded FMA: every implementation gives
/// the same bits, so a kernel's result does not depend on which one ran.
trait Fma {
    /// `RN(a·b + c)`, correctly rounded.
    fn fma(a: f64, b: f64, c: f64) -> f64;
}

/// `f64::mul_add`: the FMA instruction when the build enables it, else a call into libm's
/// correctly rounded `fma`.
struct Libm;

impl Fma for Libm {
    #[inline(always)]
    fn fma(a: f64, b: f64, c: f64) -> f64 {
        a.mul_add(b, c)
    }
}

/// The FMA instruction written inline, for a build without `target-feature=+fma` (the default
/// x86-64 target), where `f64::mul_add` is a call into libm. Inline assembly needs no
/// `#[target_feature]` on the function around it, so a kernel built on it inlines into the
/// generic (non-FMA) intersector code: no call per operation, no registers spilled around one.
/// (A `#[target_feature(enable = "fma")]` kernel cannot be inlined there.) Only
/// [`with_fma!`] uses it, and only after checking that the CPU has FMA.
#[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
struct Hardware;

#[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
impl Fma for Hardware {
    #[inline(always)]
    fn fma(a: f64, b: f64, c: f64) -> f64 {
        let mut r = a;
        // SAFETY: the instruction reads and writes registers only; with_fma! reaches this
        // only when the CPU has FMA. VEX.128 clears the upper lanes, so it mixes freely with the
        // surrounding SSE2 code (no AVX transition penalty).
        unsafe {
            std::arch::asm!(
                "vfmadd213sd {r}, {b}, {c}",
                r = inout(xmm_reg) r,
                b = in(xmm_reg) b,
                c = in(xmm_reg) c,
                options(pure, nomem, nostack, preserves_flags),
            );
        }
        r
    }
}

/// [`two_prod`] with the FMA `F`.
#[inline(always)]
fn two_prod_with<F: Fma>(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, F::fma(a, b, -p))
}

/// DW + FP (JMP Algorithm 4, relative error ≤ 2u²).
#[inline(always)]
fn add_fp(xh: f64, xl: f64, y: f64) -> (f64, f64) {
    let (sh, sl) = two_sum(xh, y);
    fast_two_sum(sh, xl + sl)
}

/// DW + DW, the accurate one (JMP Algorithm 6, ≤ 3u² + 13u³): the high and low parts are
/// summed error-free separately, so cancellation of the high parts loses nothing.
#[inline(always)]
fn add_dw(xh: f64, xl: f64, yh: f64, yl: f64) -> (f64, f64) {
    let (sh, sl) = two_sum(xh, yh);
    let (th, tl) = two_sum(xl, yl);
    let (vh, vl) = fast_two_sum(sh, sl + th);
    fast_two_sum(vh, tl + vl)
}

/// DW × FP (JMP Algorithm 9, with FMA, ≤ 2u²).
#[inline(always)]
fn mul_fp<F: Fma>(xh: f64, xl: f64, y: f64) -> (f64, f64) {
    let (ch, cl1) = two_prod_with::<F>(xh, y);
    fast_two_sum(ch, F::fma(xl, y, cl1))
}

/// DW × DW (JMP Algorithm 12, with FMA, ≤ 5u²; division's product, which its 9.8u² bound
/// assumes) for the operands in the order given: the exact
/// product of the high parts plus the cross terms (each about u·|x·y|) accumulated by two FMAs,
/// `xh·yl` first; `xl·yl` (u²·|x·y|) rounded. Not symmetric: swapping `x` and `y` swaps which
/// cross term the inner FMA takes, and may change the last bit of `lo`.
#[inline(always)]
fn mul_dw_ordered<F: Fma>(xh: f64, xl: f64, yh: f64, yl: f64) -> (f64, f64) {
    let (ch, cl1) = two_prod_with::<F>(xh, yh);
    let tl1 = F::fma(xh, yl, xl * yl);
    let cl2 = F::fma(xl, yh, tl1);
    fast_two_sum(ch, cl1 + cl2)
}

/// DW × DW, symmetric (JMP Algorithm 10, "DWTimesDW1"): the exact product of the high parts
/// (TwoProd), the two cross terms each rounded and summed in `f64`, `t = RN(RN(xh·yl) +
/// RN(xl·yh))`, added to TwoProd's error, then Fast2Sum. 9 operations (one FMA), against about
/// 18 for Algorithm 12 computed in both operand orders.
///
/// **Symmetric and odd by construction**: IEEE `×` and `+` commute, so swapping `x` and `y` gives
/// `RN(RN(yh·xl) + RN(yl·xh))`, the same `t`, and every step is a correctly rounded operation
/// or TwoProd, which a negation of either operand negates. So `x·y` and `y·x` have the same bits
/// and `(−x)·y = −(x·y)` (as values: an exactly cancelling `t` is `+0` either way), as in IEEE
/// arithmetic — what the watertight triangle's shared edges need.
///
/// **Error bound: `|z − x·y| ≤ 7u²/(1 − u)²·|x·y|`** (`u = 2⁻⁵³`; JMP's Theorem 5 states
/// `7u²/(1 + u)²` for it; the proof here is self-contained). Write `xh = Mx·2^ex`, `yh = My·2^ey`
/// with `1 ≤ Mx, My < 2`, `m = Mx·My ∈ [1, 4)`, and count in units of `2^(ex+ey)`, so that
/// `xh·yh = m`. Canonical operands have `|xl| ≤ ulp(xh)/2 = u·2^ex`, likewise `yl`, so
/// `|xh·yl| ≤ u·Mx < 2u`, `|xl·yh| ≤ u·My < 2u`, `|xl·yl| ≤ u²`, and
/// `|x·y| ≥ |xh·yh|·(1 − u)² = m(1 − u)²` (`|xl| ≤ u·|xh|`). The error is the sum of
/// - the two rounded cross terms `a = RN(xh·yl)`, `b = RN(xl·yh)`: each below `2u`, so in a
///   binade at most `[u, 2u)`, half an ulp `≤ u²` each: `2u²`;
/// - `t = RN(a + b)`: `|a + b| ≤ 4u`, half an ulp `≤ 2u²` (`4u` itself is exact);
/// - the dropped `xl·yl`: `≤ u²`;
/// - `cl3 = RN(cl1 + t)`, `cl1` TwoProd's error, `|cl1| ≤ ulp(ch)/2`:
///   - if `m ≥ 9/7`: `|cl1| ≤ 2u` (`ch ≤ 4`), `|cl1 + t| ≤ 6u`, half an ulp `≤ 4u²`; the total
///     is `≤ 9u² ≤ 7u²·m`;
///   - if `m < 9/7`: `ch = RN(m) < 2`, so `|cl1| ≤ u`; and `Mx + My ≤ 1 + m` (as
///     `(Mx − 1)(My − 1) ≥ 0`), so `|a + b| ≤ u(1 + m)(1 + u) < 3u` and
///     `|cl1 + t| < u + 3u(1 + u) < 4u`: half an ulp `≤ 2u²`; the total is `≤ 7u² ≤ 7u²·m`;
/// - the final Fast2Sum is exact: `|ch| ≥ 1` and `|cl3| ≤ 6u`, so its precondition holds.
///
/// Dividing by `|x·y| ≥ m(1 − u)²` gives the bound (away from underflow, where the cross terms'
/// roundings are no longer relative). The contract claims [`DD_BOUNDS`]`.mul = 7.01`.
#[inline(always)]
fn mul_dw<F: Fma>(xh: f64, xl: f64, yh: f64, yl: f64) -> (f64, f64) {
    let (ch, cl1) = two_prod_with::<F>(xh, yh);
    let t = xh * yl + xl * yh;
    fast_two_sum(ch, cl1 + t)
}

/// DW ÷ DW (JMP Algorithm 18, with FMA, ≤ 9.8u²): the reciprocal of `y` to double-word accuracy
/// by one Newton step from `1/yh` (the residual `1 − yh·th` is exact by FMA), then a product.
#[inline(always)]
fn div_dw<F: Fma>(xh: f64, xl: f64, yh: f64, yl: f64) -> (f64, f64) {
    let th = 1.0 / yh;
    let rh = F::fma(-yh, th, 1.0);
    let rl = -(yl * th);
    let (eh, el) = fast_two_sum(rh, rl);
    let (dh, dl) = mul_fp::<F>(eh, el, th);
    let (mh, ml) = add_fp(dh, dl, th);
    // In the algorithm's order, x then the reciprocal (a quotient need not commute).
    mul_dw_ordered::<F>(xh, xl, mh, ml)
}

/// √DW for `xh > 0` (SQRTDWtoDW of Lefèvre et al. 2023, ≤ 25/8·u²): `sh = RN(√xh)`, then one
/// Newton correction from the residual `x − sh²` (its high part exact by FMA).
#[inline(always)]
fn sqrt_dw<F: Fma>(xh: f64, xl: f64) -> (f64, f64) {
    let sh = xh.sqrt();
    let rho1 = F::fma(-sh, sh, xh);
    let rho2 = xl + rho1;
    fast_two_sum(sh, rho2 / (2.0 * sh))
}

/// `x + y` by the cheapest of the algorithms above that gives Algorithm 6's bits: an operand
/// whose `lo` is zero (a plain `f64`: a literal, a scene's coordinate) makes Algorithm 6 compute
/// exactly what Algorithm 4 (DW + FP) does, and two of them exactly what TwoSum does (its
/// `(s, e)` is then already canonical), with 10 and 6 flops instead of 20. Symmetric in `x` and
/// `y`, as Algorithm 6 is (its TwoSums are exact).
#[inline(always)]
fn add_any(xh: f64, xl: f64, yh: f64, yl: f64) -> (f64, f64) {
    if yl == 0.0 {
        if xl == 0.0 {
            two_sum(xh, yh)
        } else {
            add_fp(xh, xl, yh)
        }
    } else if xl == 0.0 {
        add_fp(yh, yl, xh)
    } else {
        add_dw(xh, xl, yh, yl)
    }
}

/// `x · y`: an operand whose `lo` is zero takes DW × FP (Algorithm 9, ≤ 2u², 6 flops instead of
/// [`mul_dw`]'s 9), two of them TwoProd (exact; the Fast2Sum keeps the
/// pair canonical where the product's error underflows). The `f64` is always the `y` of
/// Algorithm 9, so the choice, like [`mul_dw`] itself, is symmetric in `x` and `y` and
/// unchanged by negating either.
#[inline(always)]
fn mul_any<F: Fma>(xh: f64, xl: f64, yh: f64, yl: f64) -> (f64, f64) {
    if yl == 0.0 {
        if xl == 0.0 {
            let (ch, cl) = two_prod_with::<F>(xh, yh);
            fast_two_sum(ch, cl)
        } else {
            mul_fp::<F>(xh, xl, yh)
        }
    } else if xl == 0.0 {
        mul_fp::<F>(yh, yl, xh)
    } else {
        mul_dw::<F>(xh, xl, yh, yl)
    }
}

/// One product `x·y` of a fused kernel as `(p, g)`: `p = RN(xh·yh)` and `g` its error terms,
/// TwoProd's (exact) plus the cross terms rounded as in [`mul_dw`], `g = RN(e + RN(RN(xh·yl) +
/// RN(xl·yh)))`; `xl·yl` is dropped. Swapping `x` and `y` gives the same bits, negating either
/// negates both (IEEE `+` and `×` commute and are odd). With `Q = |xh·yh|`: `|e| ≤ uQ`, the
/// cross terms' sum is below `2uQ(1 + u)²` and errs by at most `u²Q(4 + 2u)` (two products
/// within `u²Q` each, their sum within `u·2uQ(1 + u)`), `xl·yl` by `u²Q`, and `g`'s rounding by
/// `u·|e + t| ≤ 3u²Q(1 + u)²`.
#[inline(always)]
fn product_terms<F: Fma>(xh: f64, xl: f64, yh: f64, yl: f64) -> (f64, f64) {
    let (p, e) = two_prod_with::<F>(xh, yh);
    (p, e + (xh * yl + xl * yh))
}

/// The fused dot product `x₀·y₀ + x₁·y₁ + x₂·y₂` of double-words ([`Real::dot3`]): the high
/// parts' products summed error-free (TwoProd, then two TwoSums, so cancellation among them
/// loses nothing), every error term ([`product_terms`]' `gᵢ`, the TwoSums' residuals `r₁, r₂`)
/// summed in `f64` as `((g₀ + g₁) + g₂) + (r₁ + r₂)`, then one TwoSum (the result canonical).
/// About 40 flops, against about 67 for three [`mul_dw`] and two [`add_dw`].
///
/// **Error bound: `|z − Σxᵢyᵢ| ≤ 22u²·Σ|xᵢ·yᵢ|`** (first order `21u²`). With `Qᵢ = |xhᵢ·yhᵢ|`,
/// `Q = ΣQᵢ ≤ Σ|xᵢ·yᵢ|/(1 − u)²` and `s + r₁ + r₂ = Σ RN(xhᵢ·yhᵢ)` exactly, the error is
/// - per product ([`product_terms`]), the cross terms and the dropped `xl·yl`: `5u²Q`, and
///   `gᵢ`'s rounding: `3u²Q`;
/// - `g₀ + g₁`, then `+ g₂` (sums below `3uQ`): `3u²Q` each;
/// - `r₁ + r₂` (`|r₁| ≤ u(Q₀ + Q₁)(1 + u)²`, `|r₂| ≤ u·|s| ≤ uQ(1 + u)³`, so the sum is below
///   `2uQ(1 + u)³`): `2u²Q`;
/// - the last sum (below `5uQ`): `5u²Q`; the final TwoSum is exact.
///
/// So `21u²Q` times factors `(1 + u)^k`, `k ≤ 6`, and with `1/(1 − u)²` still below
/// `21u²(1 + 10u) < 22u²` per unit of `Σ|xᵢ·yᵢ|` (away from underflow) — within `γ(3)` of
/// [`unit_roundoff`](Real::unit_roundoff) `= 16u²`, i.e. `48u²`. Symmetric in the two factors of
/// each product and odd (one factor of every product negated negates it). Not symmetric under
/// reordering the products (nor is the plain `f64` sum): [`Vec3::dot`](crate::geometry::Vec3::dot)
/// always takes them `x, y, z`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn dot3_dw<F: Fma>(
    x0h: f64,
    x0l: f64,
    y0h: f64,
    y0l: f64,
    x1h: f64,
    x1l: f64,
    y1h: f64,
    y1l: f64,
    x2h: f64,
    x2l: f64,
    y2h: f64,
    y2l: f64,
) -> (f64, f64) {
    let (p0, g0) = product_terms::<F>(x0h, x0l, y0h, y0l);
    let (p1, g1) = product_terms::<F>(x1h, x1l, y1h, y1l);
    let (p2, g2) = product_terms::<F>(x2h, x2l, y2h, y2l);
    let (s1, r1) = two_sum(p0, p1);
    let (s, r2) = two_sum(s1, p2);
    two_sum(s, ((g0 + g1) + g2) + (r1 + r2))
}

/// The fused difference of products `x·y − z·w` of double-words ([`Real::mul_sub_mul`]): the
/// high parts' products subtracted error-free (TwoProd twice, one TwoSum), the error terms
/// summed in `f64` as `(g₀ − g₁) + r`, then one TwoSum. About 25 flops, against about 38 for two
/// [`mul_dw`] and an [`add_dw`].
///
/// **Error bound: `|z − (x·y − z·w)| ≤ 16u²·(|x·y| + |z·w|)`** (first order `15u²`): with
/// `Q = Q₀ + Q₁` as in [`dot3_dw`], the cross terms and dropped `xl·yl` `5u²Q`, the `gᵢ`
/// `3u²Q`, `g₀ − g₁` (below `3uQ`) `3u²Q`, the last sum (below `4uQ`, as `|r| ≤ uQ(1 + u)²`)
/// `4u²Q`; the TwoSums are exact. Within `γ(2) = 32u²`.
///
/// **Odd under swapping the products**: `z·w − x·y` takes `TwoSum(p₁, −p₀)`, which is exactly
/// `−TwoSum(p₀, −p₁)` (its sum is a correctly rounded `p₀ − p₁` negated, its residual the exact
/// rest), then `(g₁ − g₀) + (−r) = −((g₀ − g₁) + r)` and the final TwoSum of negated operands:
/// the result is exactly `−(x·y − z·w)`, as `fl(a·b − c·d) = −fl(c·d − a·b)` in IEEE
/// arithmetic. Swapping the factors of either product changes no bit ([`product_terms`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn mul_sub_mul_dw<F: Fma>(
    xh: f64,
    xl: f64,
    yh: f64,
    yl: f64,
    zh: f64,
    zl: f64,
    wh: f64,
    wl: f64,
) -> (f64, f64) {
    let (p0, g0) = product_terms::<F>(xh, xl, yh, yl);
    let (p1, g1) = product_terms::<F>(zh, zl, wh, wl);
    let (s, r) = two_sum(p0, -p1);
    two_sum(s, (g0 - g1) + r)
}

/// DW × DW + DW: the product, then the accurate sum (not fused; see the contract).
#[inline(always)]
fn mul_add_dw<F: Fma>(xh: f64, xl: f64, yh: f64, yl: f64, zh: f64, zl: f64) -> (f64, f64) {
    let (ph, pl) = mul_any::<F>(xh, xl, yh, yl);
    add_any(ph, pl, zh, zl)
}

/// Whether the CPU has FMA: 0 not yet asked, 1 no, 2 yes. std's `is_x86_feature_detected!`
/// caches too, but behind a pointer and two tests; this is one byte compared per operation.
#[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
static FMA_STATE: std::sync::atomic::AtomicU8 = std::sync::atomic::AtomicU8::new(0);

/// True when the CPU has FMA (asked once; a race only asks twice).
#[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
#[inline(always)]
fn has_fma() -> bool {
    use std::sync::atomic::Ordering::Relaxed;
    match FMA_STATE.load(Relaxed) {
        2 => true,
        1 => false,
        _ => {
            let has = std::arch::is_x86_feature_detected!("fma");
            FMA_STATE.store(if has { 2 } else { 1 }, Relaxed);
            has
        }
    }
}

/// `$name` runs the kernel `$kernel` with a correctly rounded FMA. Without
/// `target-feature=+fma` at build time (the default x86-64 target), `f64::mul_add` is a call
/// into libm per FMA; so when the CPU has FMA ([`has_fma`], one predictable branch per
/// operation) the kernel runs with the instruction inline ([`Hardware`]), and otherwise with
/// libm's correctly rounded `fma`, out of line (cold: it keeps the common path's code small).
/// Both give the same bits: an FMA is correctly rounded either way.
macro_rules! with_fma {
    ($name:ident, $kernel:ident, ($($a:ident),*)) => {
        // The fused kernels take every part of every operand (12 for dot3).
        #[allow(clippy::too_many_arguments)]
        #[inline(always)]
        fn $name($($a: f64),*) -> (f64, f64) {
            #[cfg(any(target_feature = "fma", not(target_arch = "x86_64")))]
            {
                $kernel::<Libm>($($a),*)
            }
            #[cfg(all(target_arch = "x86_64", not(target_feature = "fma")))]
            {
                #[allow(clippy::too_many_arguments)]
                #[cold]
                #[inline(never)]
                fn software($($a: f64),*) -> (f64, f64) {
                    $kernel::<Libm>($($a),*)
                }
                if has_fma() {
                    $kernel::<Hardware>($($a),*)
                } else {
                    software($($a),*)
                }
            }
        }
    };
}

with_fma!(mul_fast, mul_any, (xh, xl, yh, yl));
with_fma!(div_fast, div_dw, (xh, xl, yh, yl));
with_fma!(sqrt_fast, sqrt_dw, (xh, xl));
with_fma!(mul_add_fast, mul_add_dw, (xh, xl, yh, yl, zh, zl));
with_fma!(
    dot3_fast,
    dot3_dw,
    (x0h, x0l, y0h, y0l, x1h, x1l, y1h, y1l, x2h, x2l, y2h, y2l)
);
with_fma!(
    mul_sub_mul_fast,
    mul_sub_mul_dw,
    (xh, xl, yh, yl, zh, zl, wh, wl)
);

/// `2^k` as an `f64` for `−1074 ≤ k ≤ 1023` (subnormal below −1022).
#[inline]
fn pow2(k: i32) -> f64 {
    if k >= -1022 {
        f64::from_bits(((k + 1023) as u64) << 52)
    } else {
        f64::from_bits(1u64 << (k + 1074))
    }
}

/// `⌊log₂|x|⌋` for a finite non-zero `f64` (subnormals included).
#[inline]
fn exponent(x: f64) -> i32 {
    let bits = x.to_bits() & !(1u64 << 63);
    let biased = (bits >> 52) as i32;
    if biased == 0 {
        // Subnormal: the leading one of the 52-bit field.
        -1011 - bits.leading_zeros() as i32
    } else {
        biased - 1023
    }
}

impl DoubleDouble {
    /// The value `hi + lo` of any two doubles, renormalized (TwoSum); `(hi, 0)` when the sum is
    /// not finite.
    #[must_use]
    pub fn new(hi: f64, lo: f64) -> Self {
        let (h, l) = two_sum(hi, lo);
        Self::checked((h, l), || hi + lo)
    }

    /// The leading part, `RN(value)`.
    #[must_use]
    pub fn hi(&self) -> f64 {
        self.hi
    }

    /// The trailing part, `value − hi` exactly.
    #[must_use]
    pub fn lo(&self) -> f64 {
        self.lo
    }

    /// The result of an algorithm when its leading part is finite and non-zero; otherwise the
    /// IEEE operation on the leading parts (`ieee`), which decides ∞, NaN, overflow and the sign
    /// of an exact zero as `f64` does.
    #[inline(always)]
    fn checked((hi, lo): (f64, f64), ieee: impl FnOnce() -> f64) -> Self {
        // One unsigned comparison: |hi|'s bits minus one lie below those of f64::MAX exactly
        // when 0 < |hi| ≤ MAX (±0 wraps around to the top, ∞ and NaN lie above).
        let magnitude = hi.to_bits() & !(1u64 << 63);
        if magnitude.wrapping_sub(1) < f64::MAX.to_bits() {
            DoubleDouble { hi, lo }
        } else {
            DoubleDouble {
                hi: ieee(),
                lo: 0.0,
            }
        }
    }

    /// [`checked`](Self::checked) for a fused kernel, `ieee` the plain expression on the
    /// leading parts: ∞, NaN and overflow as that expression gives them. A zero result is the
    /// expression's zero when it is one (its sign as in `f64`), else `+0`: the low parts
    /// cancelled what the leading parts left, an exact zero of a sum of non-zero terms (as
    /// `x − x = +0`).
    #[inline(always)]
    fn checked_fused((hi, lo): (f64, f64), ieee: impl FnOnce() -> f64) -> Self {
        Self::checked((hi, lo), || {
            let f = ieee();
            if hi == 0.0 && f.is_finite() && f != 0.0 {
                0.0
            } else {
                f
            }
        })
    }

    /// The spacing of the 106-bit grid at the finite non-zero value `self`: `2^(e−105)` for
    /// `2^e ≤ |value| < 2^(e+1)`, at least `2⁻¹⁰⁷⁴`.
    fn grid(&self) -> f64 {
        let mut e = exponent(self.hi);
        // hi a power of two with lo of the other sign: the value lies in the binade below.
        if self.hi.to_bits() & ((1u64 << 52) - 1) == 0
            && self.lo != 0.0
            && (self.lo < 0.0) != (self.hi < 0.0)
        {
            e -= 1;
        }
        pow2((e - 105).max(-1074))
    }

    /// `⌊lo / g⌋·g`: `lo` rounded down to the grid `g` (exact: `g` is a power of two, `hi` a
    /// multiple of it). A negative `lo` whose quotient underflows still floors to `−g`.
    fn lo_floor(&self, g: f64) -> f64 {
        let f = (self.lo / g).floor();
        let f = if self.lo < 0.0 && f == 0.0 { -1.0 } else { f };
        f * g
    }

    /// The least grid point above a finite positive `self`.
    fn grid_up_positive(&self) -> Self {
        let g = self.grid();
        let (h, l) = fast_two_sum(self.hi, self.lo_floor(g) + g);
        Self::checked((h, l), || f64::INFINITY)
    }

    /// [`Real::down_one_rounding`] by the operators, for every value (its fast path covers
    /// the values whose scaling by 2⁻¹⁰¹ is exact).
    #[cold]
    #[inline(never)]
    fn down_one_rounding_general(&self) -> Self {
        if !self.hi.is_finite() || self.hi == 0.0 {
            return self.next_down();
        }
        // x − |x|·2⁻¹⁰¹: the exact value behind x is within u·|x|(1 + u) = 2⁻¹⁰²·|x|(1 + u) of
        // it, and the subtraction's own error (3u²·|x|) leaves the result below x(1 − 2⁻¹⁰²).
        let d = *self - self.abs() * Self::lit(pow2(-101));
        if self.hi.abs() < pow2(-968) {
            // lo is subnormal here: each operation may also err by a few units of 2⁻¹⁰⁷⁵.
            d - Self::lit(pow2(-1071))
        } else {
            d
        }
    }

    /// The greatest grid point below a finite positive `self`.
    fn grid_down_positive(&self) -> Self {
        let g = self.grid();
        let floor = self.lo_floor(g);
        let lo = if floor == self.lo {
            // On the grid: one step, half as long below a power of two.
            let power_of_two = self.lo == 0.0 && self.hi.to_bits() & ((1u64 << 52) - 1) == 0;
            let step = if power_of_two {
                (g * 0.5).max(pow2(-1074))
            } else {
                g
            };
            self.lo - step
        } else {
            floor
        };
        let (h, l) = fast_two_sum(self.hi, lo);
        Self::checked((h, l), || 0.0)
    }
}

impl Real for DoubleDouble {
    const NAME: &'static str = "dd";
    const MANTISSA_BITS: u32 = 106;
    const ROUNDING: Rounding = Rounding::Bounded(DD_BOUNDS);
    const COSTLY_OPS: bool = true;
    type Wide = Wider<DoubleDouble>;
    type Precomputed<T: Clone + std::fmt::Debug + Send + Sync + 'static> = super::NotKept;

    #[inline]
    fn lit(x: f64) -> Self {
        DoubleDouble { hi: x, lo: 0.0 }
    }
    #[inline]
    fn to_f64(&self) -> f64 {
        // Canonical: hi is the value rounded to nearest.
        self.hi
    }
    fn to_rational(&self) -> Option<Rational> {
        Some(Rational::from_f64(self.hi)? + Rational::from_f64(self.lo)?)
    }
    fn from_rational(q: &Rational) -> Self {
        let hi = rational_to_f64(q);
        if !hi.is_finite() {
            return Self::lit(hi);
        }
        let lo = rational_to_f64(&(q.clone() - Rational::from_f64(hi).unwrap_or_default()));
        // lo can land on half an ulp of hi where hi is odd: renormalize (the value is kept).
        let (h, l) = fast_two_sum(hi, lo);
        Self::checked((h, l), || hi)
    }
    fn to_wide(&self) -> Self::Wide {
        match self.to_rational() {
            Some(q) => Self::Wide::from_rational(&q),
            None => Self::Wide::lit(self.hi),
        }
    }
    fn from_wide(w: &Self::Wide) -> Self {
        match w.to_rational() {
            Some(q) => Self::from_rational(&q),
            None => Self::lit(w.to_f64()),
        }
    }
    #[inline]
    fn sqrt(&self) -> Self {
        if self.hi > 0.0 && self.hi.is_finite() {
            let (h, l) = sqrt_fast(self.hi, self.lo);
            DoubleDouble { hi: h, lo: l }
        } else {
            // ±0, negative, ∞ and NaN as IEEE's sqrt treats them.
            Self::lit(self.hi.sqrt())
        }
    }
    #[inline]
    fn abs(&self) -> Self {
        // Branch-free: both parts take hi's sign bit off (a negation when hi is negative).
        let sign = self.hi.to_bits() & (1u64 << 63);
        DoubleDouble {
            hi: f64::from_bits(self.hi.to_bits() ^ sign),
            lo: f64::from_bits(self.lo.to_bits() ^ sign),
        }
    }
    #[inline]
    fn mul_add(&self, a: &Self, b: &Self) -> Self {
        // Not fused: the double-word product, then the double-word sum (see the contract).
        let r = mul_add_fast(self.hi, self.lo, a.hi, a.lo, b.hi, b.lo);
        let (x, y, z) = (self.hi, a.hi, b.hi);
        Self::checked(r, || {
            // An exact zero is +0 unless the product is zero (then IEEE's fma decides the sign).
            if r.0 == 0.0 && x * y != 0.0 {
                0.0
            } else {
                x.mul_add(y, z)
            }
        })
    }
    #[inline]
    fn dot3(a0: &Self, b0: &Self, a1: &Self, b1: &Self, a2: &Self, b2: &Self) -> Self {
        // The fused kernel (dot3_dw: within 22u²·Σ|aᵢ·bᵢ|), not five double-word operations.
        let r = dot3_fast(
            a0.hi, a0.lo, b0.hi, b0.lo, a1.hi, a1.lo, b1.hi, b1.lo, a2.hi, a2.lo, b2.hi, b2.lo,
        );
        Self::checked_fused(r, || a0.hi * b0.hi + a1.hi * b1.hi + a2.hi * b2.hi)
    }
    #[inline]
    fn mul_sub_mul(a: &Self, b: &Self, c: &Self, d: &Self) -> Self {
        // The fused kernel (mul_sub_mul_dw: within 16u²·(|a·b| + |c·d|), odd under swapping
        // the products), not three double-word operations.
        let r = mul_sub_mul_fast(a.hi, a.lo, b.hi, b.lo, c.hi, c.lo, d.hi, d.lo);
        Self::checked_fused(r, || a.hi * b.hi - c.hi * d.hi)
    }
    fn next_up(&self) -> Self {
        if self.hi.is_nan() || self.hi == f64::INFINITY {
            *self
        } else if self.hi == f64::NEG_INFINITY {
            -Self::max_finite()
        } else if self.hi == 0.0 {
            Self::lit(pow2(-1074))
        } else if self.hi > 0.0 {
            self.grid_up_positive()
        } else {
            -(-*self).grid_down_positive()
        }
    }
    fn next_down(&self) -> Self {
        -(-*self).next_up()
    }
    fn ulp(&self) -> Self {
        if !self.hi.is_finite() {
            Self::lit(f64::NAN)
        } else if self.hi == 0.0 {
            Self::lit(pow2(-1074))
        } else {
            Self::lit(self.grid())
        }
    }
    fn step_ulps(&self, k: i64) -> Self {
        // One grid point at a time (the integer offsets step a few hundred), saturating at ±∞.
        let mut x = *self;
        for _ in 0..k.unsigned_abs() {
            x = if k > 0 { x.next_up() } else { x.next_down() };
        }
        x
    }
    #[inline]
    fn down_one_rounding(&self) -> Self {
        // The general formula, x − |x|·2⁻¹⁰¹ by the operators (down_one_rounding_general), with
        // every step that is exact written out: one interval operation rounds both endpoints
        // outward, so this runs twice per interval operation. When |hi| and |lo| (unless 0)
        // are at least 2⁻⁹²¹, scaling by 2⁻¹⁰¹ stays normal, hence exact:
        // - the product |x|·2⁻¹⁰¹ is exactly (p, q) = (|hi|·2⁻¹⁰¹, ±lo·2⁻¹⁰¹), which is what
        //   the operator's DW × FP (or TwoProd) returns (its FMA residual is 0);
        // - in the subtraction (Algorithm 6), TwoSum(hi, −p) is exactly (hi, −p) and
        //   TwoSum(lo, −q) exactly (lo, −q): p and q are below 2⁻¹⁰⁰ of hi and lo, far under
        //   half an ulp, so neither sum rounds away from hi or lo. Its two Fast2Sums remain;
        // - with lo = ±0 the operator takes TwoSum(hi, −p) = (hi, −p), and the two Fast2Sums
        //   below give that same pair (q = ±0 drops out);
        // - the result is finite and non-zero (about hi), so no special case applies.
        // Identical bits to the general formula (a unit test compares them), about a third of
        // its flops and no FMA.
        const SAFE: f64 = f64::from_bits((1023 - 921) << 52); // 2⁻⁹²¹
        const SCALE: f64 = f64::from_bits((1023 - 101) << 52); // 2⁻¹⁰¹
        let a = self.abs();
        if a.hi >= SAFE && a.hi <= f64::MAX && (a.lo == 0.0 || a.lo.abs() >= SAFE) {
            let (p, q) = (a.hi * SCALE, a.lo * SCALE);
            let (vh, vl) = fast_two_sum(self.hi, self.lo - p);
            let (hi, lo) = fast_two_sum(vh, vl - q);
            DoubleDouble { hi, lo }
        } else {
            self.down_one_rounding_general()
        }
    }
    #[inline]
    fn up_one_rounding(&self) -> Self {
        -(-*self).down_one_rounding()
    }
    #[inline]
    fn is_finite(&self) -> bool {
        self.hi.is_finite()
    }
    #[inline]
    fn is_nan(&self) -> bool {
        self.hi.is_nan()
    }
    #[inline]
    fn is_sign_negative(&self) -> bool {
        self.hi.is_sign_negative()
    }
    #[inline]
    fn infinity() -> Self {
        Self::lit(f64::INFINITY)
    }
    #[inline]
    fn max_finite() -> Self {
        // The largest hi with lo = 0 (the largest value proper, MAX + (2⁹⁷⁰ − 2⁹¹⁷), is not worth
        // its overflows in intermediate steps).
        Self::lit(f64::MAX)
    }
    #[inline]
    fn zero() -> Self {
        Self::lit(0.0)
    }
    #[inline]
    fn one() -> Self {
        Self::lit(1.0)
    }
    #[inline]
    fn epsilon() -> Self {
        Self::lit(pow2(-105))
    }
    #[inline]
    fn unit_roundoff() -> Self {
        Self::lit(pow2(-102))
    }
    #[inline]
    fn gamma(n: u32) -> Self {
        // The bounds call γ(n) for a few small constant n, once per test or more, and in
        // double-double it is a division that the compiler cannot fold: look the small ones up
        // in a table of γ(0..32), filled once by the same formula (so the same bits).
        static TABLE: std::sync::OnceLock<[DoubleDouble; 33]> = std::sync::OnceLock::new();
        let table = TABLE.get_or_init(|| std::array::from_fn(|n| gamma_formula(n as u32)));
        match table.get(n as usize) {
            Some(g) => *g,
            None => gamma_formula(n),
        }
    }
}

/// Higham's `γ(n) = n·u / (1 − n·u)` by [`Real::gamma`]'s default formula.
fn gamma_formula(n: u32) -> DoubleDouble {
    let nu = DoubleDouble::lit(f64::from(n)) * DoubleDouble::unit_roundoff();
    nu / (DoubleDouble::one() - nu)
}

impl Neg for DoubleDouble {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        DoubleDouble {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

/// One binary operator on `DoubleDouble`, by value and by reference, and its assigning form:
/// `$f(xh, xl, yh, yl)` is the algorithm, `$ieee` the `f64` operator for the special cases.
macro_rules! dd_binop {
    ($tr:ident, $m:ident, $tra:ident, $ma:ident, $f:expr, $op:tt) => {
        impl $tr for DoubleDouble {
            type Output = Self;
            #[inline(always)]
            fn $m(self, y: Self) -> Self {
                let r = ($f)(self.hi, self.lo, y.hi, y.lo);
                Self::checked(r, || self.hi $op y.hi)
            }
        }
        impl<'a> $tr<&'a DoubleDouble> for DoubleDouble {
            type Output = Self;
            #[inline(always)]
            fn $m(self, y: &'a Self) -> Self {
                self.$m(*y)
            }
        }
        impl $tra for DoubleDouble {
            #[inline]
            fn $ma(&mut self, y: Self) {
                *self = (*self).$m(y);
            }
        }
        impl<'a> $tra<&'a DoubleDouble> for DoubleDouble {
            #[inline]
            fn $ma(&mut self, y: &'a Self) {
                *self = (*self).$m(*y);
            }
        }
    };
}

dd_binop!(Add, add, AddAssign, add_assign, add_any, +);
dd_binop!(Sub, sub, SubAssign, sub_assign, |xh, xl, yh: f64, yl: f64| add_any(xh, xl, -yh, -yl), -);
dd_binop!(Mul, mul, MulAssign, mul_assign, mul_fast, *);
dd_binop!(Div, div, DivAssign, div_assign, div_fast, /);

/// The order of the values: for canonical pairs, that of `hi`, then of `lo` (the derived
/// lexicographic order, written as the two comparisons it comes to). NaN is unordered.
impl PartialOrd for DoubleDouble {
    #[inline]
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        match self.hi.partial_cmp(&o.hi) {
            Some(std::cmp::Ordering::Equal) => self.lo.partial_cmp(&o.lo),
            c => c,
        }
    }
    #[inline]
    fn lt(&self, o: &Self) -> bool {
        self.hi < o.hi || (self.hi == o.hi && self.lo < o.lo)
    }
    #[inline]
    fn le(&self, o: &Self) -> bool {
        self.hi < o.hi || (self.hi == o.hi && self.lo <= o.lo)
    }
    #[inline]
    fn gt(&self, o: &Self) -> bool {
        o.lt(self)
    }
    #[inline]
    fn ge(&self, o: &Self) -> bool {
        o.le(self)
    }
}

impl fmt::Debug for DoubleDouble {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "dd({:?} + {:?})", self.hi, self.lo)
    }
}

impl fmt::Display for DoubleDouble {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.to_rational() {
            // At 113 bits (about 34 digits): enough to tell 106-bit neighbours apart.
            Some(q) => fmt::Display::fmt(&Float::with_val(113, q), f),
            None => fmt::Display::fmt(&self.hi, f),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};

    /// Canonical pairs around every boundary of `down_one_rounding`'s fast path: `hi` of any
    /// sign from subnormal to `MAX` (powers of two and the 2⁻⁹²¹ and 2⁻⁹⁶⁸ thresholds among
    /// them), `lo` zero of either sign, as large as canonical allows, or far smaller (down to
    /// subnormal), and ±0, ±∞, NaN.
    fn boundary_values() -> Vec<DoubleDouble> {
        let mut rng = SmallRng::seed_from_u64(0xDD_F457);
        let mut v = vec![
            DoubleDouble::lit(0.0),
            DoubleDouble::lit(-0.0),
            DoubleDouble::lit(f64::INFINITY),
            DoubleDouble::lit(f64::NEG_INFINITY),
            DoubleDouble::lit(f64::NAN),
            DoubleDouble::lit(f64::MAX),
            DoubleDouble::lit(f64::MIN_POSITIVE),
            DoubleDouble::lit(pow2(-1074)),
        ];
        for _ in 0..200_000 {
            let e = match rng.random_range(0..4) {
                0 => rng.random_range(-1074..=1023),
                1 => rng.random_range(-925..=-917),
                2 => rng.random_range(-972..=-964),
                _ => rng.random_range(-8..=8),
            };
            let m = if rng.random_bool(0.2) {
                1.0
            } else {
                rng.random_range(1.0..2.0)
            };
            let hi = m * pow2(e.max(-1022)) * if e < -1022 { pow2(e + 1022) } else { 1.0 };
            let gap = match rng.random_range(0..4) {
                0 => 0,
                1 => rng.random_range(53..=56),
                2 => rng.random_range(53..=120),
                _ => rng.random_range(53..=1100),
            };
            let lo = if gap == 0 {
                if rng.random_bool(0.5) {
                    0.0
                } else {
                    -0.0
                }
            } else {
                let l = hi * rng.random_range(0.5..1.0) * pow2(-gap.min(1074));
                if rng.random_bool(0.5) {
                    l
                } else {
                    -l
                }
            };
            let x = DoubleDouble::new(hi, lo);
            // new() gives +0 for a zero lo; keep −0 as the operations can produce it.
            let x = if lo == 0.0 {
                DoubleDouble { hi: x.hi, lo }
            } else {
                x
            };
            v.push(if rng.random_bool(0.5) { x } else { -x });
            // lo within 2⁻ᵏ of |hi|·2⁻¹⁰¹, positive: x − |x|·2⁻¹⁰¹ then cancels in lo, and the
            // last, tiniest term (lo·2⁻¹⁰¹) decides bits.
            let h = if rng.random_bool(0.5) { hi } else { -hi };
            let near = hi.abs()
                * pow2(-101)
                * (1.0 + rng.random_range(-1.0..1.0) * pow2(-rng.random_range(0..60)));
            v.push(DoubleDouble::new(h, near));
        }
        v
    }

    fn same(a: DoubleDouble, b: DoubleDouble) -> bool {
        a.hi.to_bits() == b.hi.to_bits() && a.lo.to_bits() == b.lo.to_bits()
    }

    /// The table of `gamma` holds the default formula's bits (`Real::gamma`'s, written out).
    #[test]
    fn gamma_table_is_the_formula() {
        for n in 0..40 {
            let nu = DoubleDouble::lit(f64::from(n)) * DoubleDouble::unit_roundoff();
            let formula = nu / (DoubleDouble::one() - nu);
            assert!(same(DoubleDouble::gamma(n), formula), "γ({n})");
        }
    }

    /// The fast path of `down_one_rounding` gives the general formula's bits.
    #[test]
    fn down_one_rounding_fast_path_is_the_general_formula() {
        for x in boundary_values() {
            let (fast, general) = (x.down_one_rounding(), x.down_one_rounding_general());
            assert!(
                same(fast, general) || (fast.hi.is_nan() && general.hi.is_nan()),
                "{x:?}: {fast:?} vs {general:?}"
            );
        }
    }
}
