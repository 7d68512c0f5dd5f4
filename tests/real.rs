//! The scalar trait: constants, rounding, conversions, stepping — once per precision.

#[macro_use]
mod support;

use proptest::prelude::*;
use raycheck::real::float::{rational_to_f32, rational_to_f64};
use raycheck::real::mp::wide_bits;
use raycheck::real::precisions::{check_contract, check_contract_as, wide_rule_holds};
use raycheck::real::{difference_of_products, DoubleDouble, Mp, Precision, Real, Rounding};
use rug::Rational;

fn constants<R: Real>() {
    let one = R::one();
    let eps = R::epsilon();
    // ε is the gap above 1, and for a correctly rounded type u = ε/2 vanishes next to 1 (ties
    // to even); a bounded type's u is its error bound, at least ε/2.
    assert!(one.clone() + &eps > one);
    match R::ROUNDING {
        Rounding::Correct => assert_eq!(one.clone() + &R::unit_roundoff(), one),
        Rounding::Bounded(_) => assert!(R::unit_roundoff() >= eps.clone() * R::lit(0.5)),
    }
    assert_eq!(
        eps.to_rational().unwrap(),
        Rational::from(1) >> (R::MANTISSA_BITS - 1)
    );
    // γ(n) ≥ n·u and grows with n.
    for n in [1u32, 2, 3, 5, 7] {
        let nu = R::lit(f64::from(n)) * R::unit_roundoff();
        assert!(R::gamma(n) >= nu, "gamma({n})");
        assert!(R::gamma(n + 1) > R::gamma(n));
    }
    assert_eq!(R::lit(0.5) + R::lit(0.25), R::lit(0.75));
}

fn stepping<R: Real>() {
    for x in [1.0, -1.0, 3.5, 1e-3, -7e5, 0.75] {
        let v = R::lit(x);
        assert!(v.next_up() > v && v.next_down() < v);
        assert_eq!(v.next_up().next_down(), v);
        assert_eq!(v.step_ulps(5), (0..5).fold(v.clone(), |a, _| a.next_up()));
        assert_eq!(
            v.step_ulps(-3),
            (0..3).fold(v.clone(), |a, _| a.next_down())
        );
        // ulp is the gap to the next value away from zero.
        let away = if v.is_sign_negative() {
            v.next_down()
        } else {
            v.next_up()
        };
        assert_eq!((away - &v).abs(), v.ulp());
    }
    // Across a binade boundary, ulp halves below the power of two.
    let two = R::lit(2.0);
    assert_eq!(two.ulp(), two.next_down().ulp() * R::lit(2.0));
    zero_steps::<R>();
}

/// A step from zero gives the least positive (negative) value of the type, one step back
/// returns to zero, and the value is one the exact oracle can take: its rational has at most a
/// few tens of thousands of bits (MPFR's own `nextabove(0)`, `2^(−2³⁰)`, has a billion; see
/// `step_from_zero_reaches_the_exact_quadric_solve`).
fn zero_steps<R: Real>() {
    let (zero, up, down) = (R::zero(), R::zero().next_up(), R::zero().next_down());
    assert!(up > zero && down < zero, "{}", R::NAME);
    assert_eq!(up.next_down(), zero, "{}", R::NAME);
    assert_eq!(down.next_up(), zero, "{}", R::NAME);
    assert_eq!(down, -up.clone(), "{}", R::NAME);
    assert_eq!(zero.ulp(), up, "{}", R::NAME);
    assert_eq!(zero.step_ulps(3).step_ulps(-3), zero, "{}", R::NAME);
    assert_eq!(zero.clone().into_up_one_rounding(), zero.up_one_rounding());
    assert!(zero.up_one_rounding() > zero && zero.down_one_rounding() < zero);
    let bits = up.to_rational().unwrap().denom().significant_bits();
    assert!(
        bits <= 1 << 15,
        "{}: a step from zero has a {bits}-bit denominator",
        R::NAME
    );
    // Just above the least step the walk is the type's own: no value is skipped or repeated.
    let second = up.next_up();
    assert!(second > up && second.next_down() == up, "{}", R::NAME);
}

fn conversions<R: Real>() {
    for x in [0.1, -2.5, 1e10, 3.0e-7, 123456.789] {
        let v = R::lit(x);
        let q = v.to_rational().unwrap();
        assert_eq!(R::from_rational(&q), v, "rational round trip of {x}");
        assert_eq!(R::from_wide(&v.to_wide()), v, "wide round trip of {x}");
        assert_eq!(v.to_wide().to_rational().unwrap(), q, "widening is exact");
    }
    assert!(R::infinity().to_rational().is_none());
    assert!((R::zero() / R::zero()).is_nan());
    // 1/3 rounds to nearest.
    let third = R::from_rational(&Rational::from((1, 3)));
    let err = (third.to_rational().unwrap() - Rational::from((1, 3))).abs();
    assert!(err <= Rational::from(1) >> (R::MANTISSA_BITS + 1));
}

fn difference_of_products_is_accurate<R: Real>() {
    // a·b − c·d with heavy cancellation: (1 + ε)(1 − ε) − 1 = −ε², exactly representable.
    let eps = R::epsilon();
    let a = R::one() + &eps;
    let b = R::one() - &eps;
    let got = difference_of_products(&a, &b, &R::one(), &R::one());
    match R::ROUNDING {
        Rounding::Correct => assert_eq!(got, -(eps.clone() * &eps)),
        // mul_add is not fused: the error is bounded by u·(|a·b| + |c·d|), not exact.
        Rounding::Bounded(_) => {
            assert!((got + eps.clone() * &eps).abs() <= R::lit(2.0) * R::unit_roundoff());
        }
    }
    // The naive form loses it entirely.
    assert!((a * &b - R::one()).is_zero() || R::MANTISSA_BITS > 1000);
}

/// `to_f64_down` / `to_f64_up` (what the outward-rounded BVH boxes and rounded rays are made
/// of): the `f64`s just below and above the value, equal exactly when it is an `f64`; checked
/// against the exact rational, on values with bits below the `f64` grid, huge and tiny ones.
fn directed_f64_conversions<R: Real>() {
    let tiny = R::lit(f64::MIN_POSITIVE) * R::lit(0.75);
    let mut values = vec![
        R::zero(),
        R::lit(-0.0),
        R::lit(1.0),
        R::lit(-3.5),
        tiny.clone(),
        -tiny,
    ];
    for x in [0.1, -2.5, 1e10, 3.0e-7, 1e300, -1e-300] {
        // x, and x moved by 2^-60 of itself: inexact in f64 for every type wider than it (Mp<64>
        // included).
        let v = R::lit(x);
        values.push(v.clone() + v.clone() * R::lit(2f64.powi(-60)));
        values.push(v);
    }
    // (1e300 is ∞ in f32: skipped there.)
    for v in values.into_iter().filter(Real::is_finite) {
        let (lo, hi) = (v.to_f64_down(), v.to_f64_up());
        let q = v.to_rational().unwrap();
        let (ql, qh) = (
            Rational::from_f64(lo).unwrap(),
            Rational::from_f64(hi).unwrap(),
        );
        assert!(ql <= q && q <= qh, "{v:?}: {lo:e} .. {hi:e}");
        if lo == hi {
            assert_eq!(ql, q, "{v:?}: equal bounds but not exact");
        } else {
            assert_eq!(
                lo.next_up(),
                hi,
                "{v:?}: {lo:e} and {hi:e} are not neighbours"
            );
        }
    }
    assert!(R::infinity().to_f64_down() == f64::INFINITY);
    assert!((-R::infinity()).to_f64_up() == f64::NEG_INFINITY);
    assert!((R::zero() / R::zero()).to_f64_down().is_nan());
}

/// The documented floating-point contract of `Real` holds.
fn contract<R: Real>() {
    check_contract::<R>().unwrap();
}

// Cheap: every rung of the precision list runs them (`light:`).
per_precision!(; light:
    constants,
    stepping,
    conversions,
    difference_of_products_is_accurate,
    directed_f64_conversions,
    contract,
);

/// The contract check is not vacuous: a type checked against a precision it does not have
/// (as a `Real` impl with a wrong `MANTISSA_BITS` would be) fails it, one bit off either way.
#[test]
fn contract_check_catches_a_wrong_precision() {
    assert!(check_contract_as::<f64>(53).is_ok());
    assert!(check_contract_as::<f64>(52).is_err());
    assert!(check_contract_as::<f64>(54).is_err());
    assert!(check_contract_as::<f32>(53).is_err());
    assert!(check_contract_as::<Mp<64>>(63).is_err());
    assert!(check_contract_as::<Mp<1024>>(1023).is_err());
}

/// The Wide rule the compile-time check applies to every rung rejects the old `2048 => 2048`
/// entry and any too-narrow fallback, and accepts the ladder `wide_bits` builds.
#[test]
fn wide_rule_rejects_a_too_narrow_fallback() {
    assert!(!wide_rule_holds(2048, 2048));
    assert!(!wide_rule_holds(53, 105));
    assert!(wide_rule_holds(53, 106));
    for bits in [24, 53, 64, 113, 128, 256, 1024, 2048, 4096] {
        assert!(wide_rule_holds(bits, wide_bits(bits)), "{bits}");
    }
    assert_eq!(wide_bits(24), 53);
    assert_eq!(wide_bits(53), 113);
    assert_eq!(wide_bits(1024), 2048);
    assert_eq!(wide_bits(2048), 4096);
    // The chain behind Mp<1024> doubles at every link.
    type W1 = <Mp<1024> as Real>::Wide;
    type W2 = <W1 as Real>::Wide;
    assert_eq!((W1::NAME, W2::NAME), ("mp2048", "mp4096"));
}

/// Every precision of the list parses from its name, maps to the type of that name through
/// `with_real!`, and other MPFR widths are rejected with an error listing the offered ones.
#[test]
fn precision_parsing() {
    assert_eq!(Precision::parse("f32"), Ok(Precision::F32));
    assert_eq!(Precision::parse("mp:256"), Ok(Precision::Mp(256)));
    assert_eq!(Precision::parse("mp1024"), Ok(Precision::Mp(1024)));
    // The widths design.md §3 requires are offered (the list may hold more).
    for w in [24, 53, 64, 113, 256, 1024] {
        assert!(
            Precision::MP_WIDTHS.contains(&w),
            "mp{w} is not in the list"
        );
    }
    // Any other width is rejected with an error listing the offered ones.
    let listed: Vec<String> = Precision::MP_WIDTHS.iter().map(u32::to_string).collect();
    let err = Precision::parse("mp:100").unwrap_err();
    assert!(err.contains(&listed.join(", ")), "{err}");
    assert!(err.contains(Precision::CHOICES), "{err}");
    assert!(
        Precision::CHOICES.starts_with("f32, f64, dd, adaptive or mp:BITS (BITS one of 24, 53, ")
    );
    assert_eq!(Precision::parse("dd"), Ok(Precision::Dd));
    assert_eq!(Precision::parse("adaptive"), Ok(Precision::Adaptive));
    assert!(Precision::parse("f16").is_err());
    assert!(Precision::parse("mp:0").is_err());
    assert_eq!(Precision::ALL.len(), 4 + Precision::MP_WIDTHS.len());
    for &p in Precision::ALL {
        assert_eq!(Precision::parse(&p.name()), Ok(p));
        assert_eq!(p.name().parse::<Precision>(), Ok(p));
        assert_eq!(raycheck::with_real!(p, R => R::NAME), p.name());
        assert_eq!(raycheck::with_real!(p, R => R::MANTISSA_BITS), p.bits());
    }
    for &w in Precision::MP_WIDTHS {
        let p = Precision::parse(&format!("mp:{w}")).unwrap();
        assert_eq!(p, Precision::Mp(w));
        assert_eq!(raycheck::with_real!(p, R => R::MANTISSA_BITS), w);
    }
}

#[test]
fn names() {
    assert_eq!(<f32 as Real>::NAME, "f32");
    assert_eq!(<Mp<113> as Real>::NAME, "mp113");
    assert_eq!(<DoubleDouble as Real>::NAME, "dd");
    assert_eq!(<<DoubleDouble as Real>::Wide as Real>::NAME, "mp256");
}

proptest! {
    /// IEEE division is correctly rounded, so it is an independent reference for rounding a
    /// rational: a/b as a rational, rounded, must equal the hardware quotient — subnormal results
    /// included (this caught rug's truncating `Rational::to_f64`).
    #[test]
    fn rational_rounding_matches_ieee_division(a in any::<f64>(), b in any::<f64>()) {
        prop_assume!(a.is_finite() && b.is_finite() && b != 0.0);
        let q = Rational::from_f64(a).unwrap() / Rational::from_f64(b).unwrap();
        let r = rational_to_f64(&q);
        // −0 and +0 both come out as the rational 0; compare values for zero results.
        if a / b == 0.0 {
            prop_assert_eq!(r, 0.0);
        } else {
            prop_assert_eq!(r.to_bits(), (a / b).to_bits(), "{} / {}", a, b);
        }
    }

    #[test]
    fn rational_rounding_matches_ieee_division_f32(a in any::<f32>(), b in any::<f32>()) {
        prop_assume!(a.is_finite() && b.is_finite() && b != 0.0);
        let q = Rational::from_f32(a).unwrap() / Rational::from_f32(b).unwrap();
        let r = rational_to_f32(&q);
        // −0 and +0 both come out as the rational 0; compare values for zero results.
        if a / b == 0.0 {
            prop_assert_eq!(r, 0.0);
        } else {
            prop_assert_eq!(r.to_bits(), (a / b).to_bits(), "{} / {}", a, b);
        }
    }

    /// Values in and below f64's subnormal range round to the nearest representable value.
    #[test]
    fn subnormal_rounding(m in 1u64..(1u64 << 60), e in 1030u32..1100) {
        let q = Rational::from(m) >> e;
        let r = rational_to_f64(&q);
        let dist = |x: f64| (Rational::from_f64(x).unwrap() - &q).abs();
        prop_assert!(
            dist(r) <= dist(r.next_up()) && dist(r) <= dist(r.next_down()),
            "{} is not the nearest f64 to {}·2^-{}", r, m, e
        );
    }
}
