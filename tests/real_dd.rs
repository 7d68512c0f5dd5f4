//! Double-double's own contract: its measured error bounds, its 106-bit grid, and the contract
//! check catching deliberately broken double-double arithmetic.

use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

use raycheck::real::contract::{check_bounded, measure_bounded};
use raycheck::real::dd::{fast_two_sum, two_prod, two_sum, DD_BOUNDS};
use raycheck::real::precisions::check_contract;
use raycheck::real::{DoubleDouble, Real, Rounding};
use rug::Rational;

type Dd = DoubleDouble;

/// The measured maxima over many adversarial operand sets stay within the claimed bounds
/// (`RAYCHECK_DD_SAMPLES` sets, 30 000 by default; printed with `--nocapture`).
#[test]
fn measured_errors_within_the_claimed_bounds() {
    let n = std::env::var("RAYCHECK_DD_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(30_000);
    let m = measure_bounded::<Dd>(n, 2017, DD_BOUNDS.unit_exp).unwrap();
    println!(
        "dd over {n} operand sets, max error in u² = 2⁻¹⁰⁶: + {:.3} (bound {}), × {:.3} ({}), ÷ {:.3} ({}), √ {:.3} ({}); mul_add {:.3} of its bound; dot3 {:.3} ({}), a·b − c·d {:.3} ({}) per unit of Σ|aᵢbᵢ|",
        m.add, DD_BOUNDS.add, m.mul, DD_BOUNDS.mul, m.div, DD_BOUNDS.div, m.sqrt, DD_BOUNDS.sqrt, m.mul_add,
        m.dot3, DD_BOUNDS.dot3, m.mul_sub_mul, DD_BOUNDS.mul_sub_mul
    );
    assert!(m.add <= DD_BOUNDS.add && m.mul <= DD_BOUNDS.mul && m.div <= DD_BOUNDS.div);
    assert!(m.sqrt <= DD_BOUNDS.sqrt && m.mul_add <= 1.0);
    assert!(m.dot3 <= DD_BOUNDS.dot3 && m.mul_sub_mul <= DD_BOUNDS.mul_sub_mul);
    // The operands are adversarial enough to come near the bounds (a vacuous sample would not).
    assert!(
        m.add > 1.0
            && m.mul > 1.0
            && m.div > 1.0
            && m.sqrt > 0.5
            && m.dot3 > 1.0
            && m.mul_sub_mul > 1.0,
        "{m:?}"
    );
}

/// The grid: lits are on it, `next_up` of an off-grid value is the next grid point, and a step
/// from a grid point is one ulp, exactly `hi + lo`.
#[test]
fn grid_stepping() {
    let one = Dd::one();
    let ulp = Rational::from(1) >> 105u32;
    assert_eq!(one.ulp().to_rational().unwrap(), ulp);
    // 1 + 2⁻²⁰⁰ is a value (off the grid): next_up is 1 + 2⁻¹⁰⁵, next_down is 1.
    let off = Dd::new(1.0, 2f64.powi(-200));
    assert_eq!(
        off.to_rational().unwrap(),
        Rational::from(1) + (Rational::from(1) >> 200u32)
    );
    assert_eq!(
        off.next_up().to_rational().unwrap(),
        Rational::from(1) + &ulp
    );
    assert_eq!(off.next_down(), one);
    // Below 1 the steps halve; across 0 they are f64's smallest.
    assert_eq!(
        one.next_down().to_rational().unwrap(),
        Rational::from(1) - (Rational::from(1) >> 106u32)
    );
    assert_eq!(Dd::zero().next_up().to_f64(), f64::from_bits(1));
    // Negative values mirror; a walk of k steps and back returns.
    let x = Dd::lit(-3.25);
    assert_eq!(x.step_ulps(300).step_ulps(-300), x);
    assert_eq!(x.next_up(), -(-x).next_down());
    // An off-grid negative value steps to grid points on both sides.
    let y = Dd::new(-1.0, -(2f64.powi(-200)));
    assert_eq!(y.next_up(), -one);
    assert!(y.next_down() < y && y.next_down() > -one - one.ulp() - one.ulp());
}

/// `ROUNDING` is what the docs say, and `unit_roundoff` covers every relative bound.
#[test]
fn the_claim() {
    assert_eq!(Dd::ROUNDING, Rounding::Bounded(DD_BOUNDS));
    assert_eq!(Dd::MANTISSA_BITS, 106);
    let u = Dd::unit_roundoff().to_f64();
    assert_eq!(u, 2f64.powi(-102));
    assert!(u >= DD_BOUNDS.max_relative() * 2f64.powi(DD_BOUNDS.unit_exp));
    assert_eq!(Dd::epsilon().to_f64(), 2f64.powi(-105));
    check_contract::<Dd>().unwrap();
    // Claimed against a 105-bit grid, the same type fails.
    assert!(check_bounded::<Dd>(105, &DD_BOUNDS).is_err());
}

/// A double-double whose `+`, `−` or `÷` is broken in one of the ways `K` names; everything else
/// is [`DoubleDouble`]'s.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd)]
struct Broken<const K: u8>(Dd);

/// `K = 0`: the accurate sum with Fast2Sum (no `|a| ≥ |b|` precondition) for the high parts.
const FAST_TWO_SUM_FIRST: u8 = 0;
/// `K = 1`: a sum that drops the low parts.
const DROPS_LO: u8 = 1;
/// `K = 2`: JMP's division with `1 − yh·th` rounded instead of fused (`twofloat`'s).
const DIV_WITHOUT_FMA: u8 = 2;
/// `K = 3`: fused `dot3` and `a·b − c·d` that sum the leading products in plain `f64`, dropping
/// the residuals the TwoSums keep (every error term of the products still there): about
/// `u·|s|` off where the products do not cancel, far beyond `22u²`/`16u²` of their magnitude.
const FUSED_DROPS_RESIDUAL: u8 = 3;
/// `K = 4`: nothing broken (the wrapper, with `Real`'s default `dot3` and `mul_sub_mul`).
const UNBROKEN: u8 = 4;

/// One product's `(RN(xh·yh), its error terms)`, as the fused kernels take it.
fn terms(x: Dd, y: Dd) -> (f64, f64) {
    let (p, e) = two_prod(x.hi(), y.hi());
    (p, e + (x.hi() * y.lo() + x.lo() * y.hi()))
}

impl<const K: u8> Broken<K> {
    fn sum(x: Dd, y: Dd) -> Dd {
        match K {
            FAST_TWO_SUM_FIRST => {
                let (sh, sl) = fast_two_sum(x.hi(), y.hi());
                let (th, tl) = two_sum(x.lo(), y.lo());
                let (vh, vl) = fast_two_sum(sh, sl + th);
                Dd::new(vh, tl + vl)
            }
            DROPS_LO => Dd::lit(x.hi() + y.hi()),
            _ => x + y,
        }
    }
    fn quotient(x: Dd, y: Dd) -> Dd {
        if K != DIV_WITHOUT_FMA || y.hi() == 0.0 {
            return x / y;
        }
        let th = 1.0 / y.hi();
        let rh = 1.0 - y.hi() * th;
        let (eh, el) = fast_two_sum(rh, -(y.lo() * th));
        let (ch, cl) = two_prod(eh, th);
        let d = Dd::new(ch, el.mul_add(th, cl));
        x * (d + Dd::lit(th))
    }
}

impl<const K: u8> Neg for Broken<K> {
    type Output = Self;
    fn neg(self) -> Self {
        Broken(-self.0)
    }
}

macro_rules! broken_op {
    ($tr:ident, $m:ident, $tra:ident, $ma:ident, |$x:ident, $y:ident| $e:expr) => {
        impl<const K: u8> $tr for Broken<K> {
            type Output = Self;
            fn $m(self, o: Self) -> Self {
                let ($x, $y) = (self.0, o.0);
                Broken($e)
            }
        }
        impl<'a, const K: u8> $tr<&'a Broken<K>> for Broken<K> {
            type Output = Self;
            fn $m(self, o: &'a Self) -> Self {
                self.$m(*o)
            }
        }
        impl<const K: u8> $tra for Broken<K> {
            fn $ma(&mut self, o: Self) {
                *self = self.$m(o);
            }
        }
        impl<'a, const K: u8> $tra<&'a Broken<K>> for Broken<K> {
            fn $ma(&mut self, o: &'a Self) {
                *self = self.$m(*o);
            }
        }
    };
}
broken_op!(Add, add, AddAssign, add_assign, |x, y| Self::sum(x, y));
broken_op!(Sub, sub, SubAssign, sub_assign, |x, y| Self::sum(x, -y));
broken_op!(Mul, mul, MulAssign, mul_assign, |x, y| x * y);
broken_op!(Div, div, DivAssign, div_assign, |x, y| Self::quotient(x, y));

impl<const K: u8> std::fmt::Display for Broken<K> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl<const K: u8> Real for Broken<K> {
    const NAME: &'static str = "dd-broken";
    const MANTISSA_BITS: u32 = 106;
    const ROUNDING: Rounding = Dd::ROUNDING;
    type Wide = <Dd as Real>::Wide;
    type Precomputed<T: Clone + std::fmt::Debug + Send + Sync + 'static> = raycheck::real::NotKept;
    fn lit(x: f64) -> Self {
        Broken(Dd::lit(x))
    }
    fn to_f64(&self) -> f64 {
        self.0.to_f64()
    }
    fn to_rational(&self) -> Option<Rational> {
        self.0.to_rational()
    }
    fn from_rational(q: &Rational) -> Self {
        Broken(Dd::from_rational(q))
    }
    fn to_wide(&self) -> Self::Wide {
        self.0.to_wide()
    }
    fn from_wide(w: &Self::Wide) -> Self {
        Broken(Dd::from_wide(w))
    }
    fn sqrt(&self) -> Self {
        Broken(self.0.sqrt())
    }
    fn abs(&self) -> Self {
        Broken(self.0.abs())
    }
    fn mul_add(&self, a: &Self, b: &Self) -> Self {
        Broken(Self::sum(self.0 * a.0, b.0))
    }
    fn next_up(&self) -> Self {
        Broken(self.0.next_up())
    }
    fn next_down(&self) -> Self {
        Broken(self.0.next_down())
    }
    fn ulp(&self) -> Self {
        Broken(self.0.ulp())
    }
    fn step_ulps(&self, k: i64) -> Self {
        Broken(self.0.step_ulps(k))
    }
    fn down_one_rounding(&self) -> Self {
        Broken(self.0.down_one_rounding())
    }
    fn up_one_rounding(&self) -> Self {
        Broken(self.0.up_one_rounding())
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
        Broken(Dd::infinity())
    }
    fn max_finite() -> Self {
        Broken(Dd::max_finite())
    }
    fn epsilon() -> Self {
        Broken(Dd::epsilon())
    }
    fn unit_roundoff() -> Self {
        Broken(Dd::unit_roundoff())
    }
    fn dot3(a0: &Self, b0: &Self, a1: &Self, b1: &Self, a2: &Self, b2: &Self) -> Self {
        if K != FUSED_DROPS_RESIDUAL {
            return *a0 * b0 + *a1 * b1 + *a2 * b2;
        }
        let ((p0, g0), (p1, g1), (p2, g2)) =
            (terms(a0.0, b0.0), terms(a1.0, b1.0), terms(a2.0, b2.0));
        Broken(Dd::new((p0 + p1) + p2, (g0 + g1) + g2))
    }
    fn mul_sub_mul(a: &Self, b: &Self, c: &Self, d: &Self) -> Self {
        if K != FUSED_DROPS_RESIDUAL {
            return *a * b - *c * d;
        }
        let ((p0, g0), (p1, g1)) = (terms(a.0, b.0), terms(c.0, d.0));
        Broken(Dd::new(p0 - p1, g0 - g1))
    }
}

/// The contract check is not vacuous: each broken variant fails it, naming the operation.
#[test]
fn contract_check_catches_broken_double_double() {
    // The wrapper itself, unbroken, passes; so do Real's default dot3 and mul_sub_mul (the
    // plain expressions) against the fused kernels' bounds.
    check_contract::<Broken<UNBROKEN>>().unwrap();
    for (err, what) in [
        (check_contract::<Broken<FAST_TWO_SUM_FIRST>>(), "+/−"),
        // Caught already by the grid clause, whose `next_up(1) − 1` is a broken subtraction.
        (check_contract::<Broken<DROPS_LO>>(), "next_up(1) − 1"),
        (check_contract::<Broken<DIV_WITHOUT_FMA>>(), "÷"),
        // dot3 is reported first; the difference is broken too (below).
        (check_contract::<Broken<FUSED_DROPS_RESIDUAL>>(), "dot3"),
    ] {
        let err = err.unwrap_err();
        println!("caught: {err}");
        assert!(err.contains(what), "{err}");
    }
    let m = measure_bounded::<Broken<FUSED_DROPS_RESIDUAL>>(4000, 1, DD_BOUNDS.unit_exp).unwrap();
    assert!(
        m.dot3 > DD_BOUNDS.dot3 && m.mul_sub_mul > DD_BOUNDS.mul_sub_mul,
        "{m:?}"
    );
}

/// `x·y` and `y·x` give the same bits, and `(−x)·y = −(x·y)`, as in IEEE arithmetic (the
/// watertight triangle's shared edges rely on it); so do sums. Before the product ordered its
/// operands, the watertight suite's crack and leak tests failed in dd (6 of 7, in the full tier)
/// and the probe measured a 1.2 % leak rate for `triangle/watertight`.
#[test]
fn products_and_sums_commute_bitwise() {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        // A random double in ±[1, 2)·2^(−8..8), a random lo below half its ulp.
        let m = 1.0 + (state >> 11) as f64 / (1u64 << 53) as f64;
        let hi = m * 2f64.powi((state % 17) as i32 - 8) * if state & 1 == 0 { 1.0 } else { -1.0 };
        Dd::new(
            hi,
            hi * 2f64.powi(-54) * ((state >> 20) % 1000) as f64 / 1000.0,
        )
    };
    for _ in 0..20_000 {
        let (x, y) = (next(), next());
        let bits = |z: Dd| (z.hi().to_bits(), z.lo().to_bits());
        assert_eq!(bits(x * y), bits(y * x), "{x:?} · {y:?}");
        assert_eq!(bits(-x * y), bits(-(x * y)), "−{x:?} · {y:?}");
        assert_eq!(bits(x + y), bits(y + x), "{x:?} + {y:?}");
        // The fused kernels: a·b − c·d is exactly −(c·d − a·b), and neither kernel sees the
        // order of a product's factors (the watertight edge functions use the difference).
        // The bits of hi, the value of lo (an exactly cancelled lo is +0 either way).
        let val = |z: Dd| (z.hi().to_bits(), z.lo());
        let (z, w) = (next(), next());
        let d = Dd::mul_sub_mul(&x, &y, &z, &w);
        assert_eq!(
            val(d),
            val(-Dd::mul_sub_mul(&z, &w, &x, &y)),
            "{x:?}·{y:?} − {z:?}·{w:?}"
        );
        assert_eq!(
            val(d),
            val(Dd::mul_sub_mul(&y, &x, &w, &z)),
            "{x:?}·{y:?} − {z:?}·{w:?}"
        );
        // Nearly cancelling: z·w close to x·y.
        let x2 = x + x * Dd::lit(2f64.powi(-60 - (x.lo().to_bits() % 40) as i32));
        let d = Dd::mul_sub_mul(&x, &y, &x2, &y);
        assert_ne!(d, Dd::zero());
        assert_eq!(
            val(d),
            val(-Dd::mul_sub_mul(&x2, &y, &x, &y)),
            "{x:?}, {x2:?}, {y:?}"
        );
        let (u, v) = (next(), next());
        assert_eq!(
            val(Dd::dot3(&x, &y, &z, &w, &u, &v)),
            val(Dd::dot3(&y, &x, &w, &z, &v, &u)),
            "dot3"
        );
        assert_eq!(
            val(Dd::dot3(&-x, &y, &-z, &w, &u, &-v)),
            val(-Dd::dot3(&x, &y, &z, &w, &u, &v)),
            "dot3 odd"
        );
    }
}
