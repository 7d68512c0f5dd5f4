//! The checks of [`Real`]'s floating-point contracts: [`check_contract`] holds each type to the
//! one it claims ([`Real::ROUNDING`]), the fixed-precision binary contract of a correctly rounded
//! type or the stated bounds of a [`Rounding::Bounded`] one (double-double).

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rug::{Float, Rational};

use super::float::rational_to_f64;
use super::precisions::wide_rule_holds;
use super::{OpBounds, Real, Rounding};

/// Checks the floating-point contract `R` claims ([`Real::ROUNDING`]) on values chosen so that a
/// violation of each clause changes an answer: for [`Rounding::Correct`], binary with
/// `MANTISSA_BITS` bits, round to nearest with ties to even, `epsilon`/`unit_roundoff`/`ulp` as
/// documented, an exact `Wide`; for [`Rounding::Bounded`], the grid clauses, the stated error
/// bound of each operation measured against exact results over adversarial operands, canonical
/// results, IEEE special values and the outward rounding (see [`check_bounded`]).
///
/// # Errors
/// The first clause that fails, with the values involved.
pub fn check_contract<R: Real>() -> Result<(), String> {
    check_contract_as::<R>(R::MANTISSA_BITS)
}

/// [`check_contract`] against a claimed precision of `bits` bits instead of
/// `R::MANTISSA_BITS`: the tests call it with a wrong claim to show that the check fails then.
///
/// # Errors
/// The first clause that fails.
pub fn check_contract_as<R: Real>(bits: u32) -> Result<(), String> {
    match R::ROUNDING {
        Rounding::Correct => check_correct::<R>(bits),
        Rounding::Bounded(b) => check_bounded::<R>(bits, &b),
    }
}

/// `2^k` as an exact rational (`k` may be negative).
fn pow2(k: i64) -> Rational {
    if k >= 0 {
        Rational::from(1) << (k as u32)
    } else {
        Rational::from(1) >> (k.unsigned_abs() as u32)
    }
}

/// The exact value of a finite `x` (0 for NaN and ±∞, which the clauses never feed it).
fn q<R: Real>(x: &R) -> Rational {
    x.to_rational().unwrap_or_default()
}

/// The grid clauses both contracts share: `epsilon = next_up(1) − 1 = 2^(1−p)`, and `ulp` in a
/// few binades, both signs, and just below a power of two (where it halves).
fn check_grid<R: Real>(bits: u32) -> Result<(), String> {
    let p = i64::from(bits);
    let one = R::one();
    if q(&R::epsilon()) != pow2(1 - p) {
        return Err(format!("epsilon is {}, not 2^(1−p)", R::epsilon()));
    }
    // The gap above 1 is epsilon: p bits of significand, binary.
    if q(&(one.next_up() - &one)) != pow2(1 - p) {
        return Err("next_up(1) − 1 is not 2^(1−p)".into());
    }
    for k in [-40i64, -3, 0, 1, 7, 60] {
        let x = R::from_rational(&pow2(k));
        if q(&x.ulp()) != pow2(k + 1 - p) || q(&(-x.clone()).ulp()) != pow2(k + 1 - p) {
            return Err(format!("ulp(±2^{k}) is not 2^({k}+1−p)"));
        }
        if q(&x.next_down().ulp()) != pow2(k - p) {
            return Err(format!("ulp(next_down(2^{k})) is not 2^({k}−p)"));
        }
    }
    Ok(())
}

/// The `Wide` clauses both contracts share: at least `2p` bits, widening `1 + ε` exact, and its
/// square exact in `Wide`. Called after [`check_grid`], so `epsilon` is already `2^(1−p)`.
fn check_wide<R: Real>(bits: u32) -> Result<(), String> {
    let wide_bits = <R::Wide as Real>::MANTISSA_BITS;
    if !wide_rule_holds(bits, wide_bits) {
        return Err(format!("Wide has {wide_bits} bits, fewer than 2p"));
    }
    let a = R::one() + R::epsilon();
    let wa = a.to_wide();
    if wa.to_rational() != a.to_rational() || R::from_wide(&wa) != a {
        return Err("widening is not exact".into());
    }
    if (wa.clone() * &wa).to_rational() != Some(q(&a) * q(&a)) {
        return Err("(1 + ε)² is not exact in Wide".into());
    }
    Ok(())
}

/// The fixed-precision binary contract (correct rounding at `bits` bits).
fn check_correct<R: Real>(bits: u32) -> Result<(), String> {
    let name = R::NAME;
    let fail = |what: &str| Err(format!("{name} (claimed {bits} bits): {what}"));
    let p = i64::from(bits);
    let one = R::one();
    check_grid::<R>(bits).or_else(|e| fail(&e))?;
    // Unit roundoff: 2^(−p), half of epsilon.
    if q(&R::unit_roundoff()) != pow2(-p) {
        return fail("unit_roundoff is not 2^(−p)");
    }
    // One rounding errs by at most half an ulp, so one step covers it.
    let x = R::lit(1.5);
    if x.down_one_rounding() != x.next_down() || x.up_one_rounding() != x.next_up() {
        return fail("down/up_one_rounding are not one step");
    }
    // Rounding to nearest, ties to even, in conversion: 1 + 2^−p is halfway between 1 and
    // 1 + 2^(1−p) and goes to the even 1; 1 + 3·2^−p is halfway between 1 + 2^(1−p) and
    // 1 + 2^(2−p) and goes to the even 1 + 2^(2−p); 1 + 2^−p + 2^(−2p) is above the tie.
    let tie_down = Rational::from(1) + pow2(-p);
    let tie_up = Rational::from(1) + pow2(-p) * 3u32;
    if q(&R::from_rational(&tie_down)) != 1 {
        return fail("from_rational(1 + 2^−p) is not 1 (ties to even)");
    }
    if q(&R::from_rational(&tie_up)) != Rational::from(1) + pow2(2 - p) {
        return fail("from_rational(1 + 3·2^−p) is not 1 + 2^(2−p) (ties to even)");
    }
    if q(&R::from_rational(&(tie_down.clone() + pow2(-2 * p)))) != Rational::from(1) + pow2(1 - p) {
        return fail("from_rational(1 + 2^−p + 2^−2p) is not 1 + 2^(1−p) (to nearest)");
    }
    // The same ties in arithmetic: 1 + u and (1 + ε) + u.
    let u = R::from_rational(&pow2(-p));
    let eps = R::from_rational(&pow2(1 - p));
    if one.clone() + &u != one {
        return fail("1 + u is not 1 (ties to even)");
    }
    if q(&(one.clone() + &eps + &u)) != Rational::from(1) + pow2(2 - p) {
        return fail("(1 + ε) + u is not 1 + 2ε (ties to even)");
    }
    // Division and square root correctly rounded: within half an ulp, checked exactly.
    let third = q(&(one.clone() / R::lit(3.0)));
    if (third.clone() - Rational::from((1, 3))).abs() * 2u32 > pow2(-1 - p) {
        return fail("1/3 is not correctly rounded");
    }
    let s = R::lit(2.0).sqrt();
    let (sq, half) = (q(&s), q(&s.ulp()) / 2u32);
    let (lo, hi) = (sq.clone() - &half, sq + &half);
    if !(lo.clone() * &lo <= 2 && hi.clone() * &hi >= 2) {
        return fail("sqrt(2) is not correctly rounded");
    }
    // mul_add rounds once: (1 + ε)(1 − ε) − 1 = −ε², exact.
    let fma = (one.clone() + &eps).mul_add(&(one.clone() - &eps), &-one.clone());
    if q(&fma) != -(pow2(1 - p) * pow2(1 - p)) {
        return fail("mul_add((1 + ε), (1 − ε), −1) is not −ε² (one rounding)");
    }
    check_wide::<R>(bits).or_else(|e| fail(&e))
}

/// The largest errors measured over adversarial operands ([`measure_bounded`]), in units of
/// `2^unit_exp`: relative errors for `+ − × ÷ √`, and for `mul_add` the error over
/// `|a·b|·mul_add_product + |a·b + c|·mul_add_sum` (at most 1 when its bound holds).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measured {
    /// `+` and `−`.
    pub add: f64,
    /// `×`.
    pub mul: f64,
    /// `÷`.
    pub div: f64,
    /// `√`.
    pub sqrt: f64,
    /// `mul_add`, as a fraction of its bound.
    pub mul_add: f64,
    /// [`Real::dot3`]: absolute error per unit of `Σ|aᵢ·bᵢ|`.
    pub dot3: f64,
    /// [`Real::mul_sub_mul`]: absolute error per unit of `|a·b| + |c·d|`.
    pub mul_sub_mul: f64,
    /// The first operand set where a fused kernel broke a symmetry (its factors swapped, or
    /// the difference's products), with the operands; reported after the error bounds.
    pub asymmetry: Option<String>,
}

/// A random operand: a 53-bit leading part `±m·2^e` (a power of two one time in four) and a
/// trailing part chosen to sit where the algorithms are fragile: zero, at or just below half an
/// ulp of the leading part, a random 53-bit value below that, or far below it.
fn operand(rng: &mut SmallRng) -> Rational {
    let e: i64 = rng.random_range(-40..40);
    let m = if rng.random_range(0..4) == 0 {
        Rational::from(1u64 << 52)
    } else {
        Rational::from(rng.random_range((1u64 << 52)..(1u64 << 53)))
    };
    let hi = m * pow2(e - 52);
    // Half an ulp of hi, 2^(e−53).
    let half = pow2(e - 53);
    let sign = |r: &mut SmallRng| if r.random::<bool>() { 1 } else { -1 };
    let lo = match rng.random_range(0..6) {
        0 => Rational::new(),
        1 => half.clone() * sign(rng),
        2 => (half.clone() - pow2(e - 106)) * sign(rng),
        3 => Rational::from(rng.random_range(0..(1u64 << 53))) * pow2(e - 106) * sign(rng),
        4 => pow2(e - 53 - rng.random_range(1..200)) * sign(rng),
        _ => Rational::from(rng.random_range(0..(1u64 << 53))) * pow2(e - 160) * sign(rng),
    };
    (hi + lo) * sign(rng)
}

/// A second operand that is, one time in two, close to `±a` or to `±a·2^k` (so sums cancel and
/// quotients sit near ±1), otherwise independent.
fn partner(rng: &mut SmallRng, a: &Rational) -> Rational {
    match rng.random_range(0..4) {
        0 | 1 => operand(rng),
        2 => {
            let k = rng.random_range(1..120);
            -a.clone() + a.clone() * pow2(-k) * Rational::from(rng.random_range(1..1000u32))
        }
        _ => a.clone() * (Rational::from(1) + pow2(-rng.random_range(40..110))),
    }
}

/// `|got − exact| / (|scale|·2^unit_exp)`, rounded to `f64` (0 for a zero scale and no error).
fn in_units(got: &Rational, exact: &Rational, scale: &Rational, unit_exp: i32) -> f64 {
    let err = Rational::from(got - exact).abs();
    if *scale == 0 {
        return if err == 0 { 0.0 } else { f64::INFINITY };
    }
    rational_to_f64(&(err / scale.clone().abs() / pow2(unit_exp.into())))
}

/// Measures the errors of `R`'s operations against exact results (rationals; √ against a
/// 2048-bit MPFR root) over `n` seeded adversarial operand sets, and checks that every result is
/// canonical — its `to_f64` is its value rounded to nearest, and `from_rational` of its exact
/// value gives it back.
///
/// # Errors
/// A result that is NaN for finite operands, or not canonical, with the operands.
pub fn measure_bounded<R: Real>(n: usize, seed: u64, unit_exp: i32) -> Result<Measured, String> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut m = Measured::default();
    let canonical = |x: &R, what: &str| -> Result<Rational, String> {
        let v = x
            .to_rational()
            .ok_or_else(|| format!("{what} is not finite: {x:?}"))?;
        if x.to_f64() != rational_to_f64(&v) || R::from_rational(&v) != *x {
            return Err(format!("{what} is not canonical: {x:?}"));
        }
        Ok(v)
    };
    for _ in 0..n {
        let qa = operand(&mut rng);
        let qb = partner(&mut rng, &qa);
        let qc = match rng.random_range(0..3) {
            0 => operand(&mut rng),
            _ => -(qa.clone() * &qb) * (Rational::from(1) + pow2(-rng.random_range(1..110))),
        };
        let (a, b, c) = (
            R::from_rational(&qa),
            R::from_rational(&qb),
            R::from_rational(&qc),
        );
        let (qa, qb, qc) = (q(&a), q(&b), q(&c));
        if qb == 0 {
            // A partner that cancelled a exactly: nothing to divide by.
            continue;
        }
        let ops = format!("a = {a:?}, b = {b:?}");
        let sum = canonical(&(a.clone() + &b), &format!("a + b ({ops})"))?;
        let exact = Rational::from(&qa + &qb);
        m.add = m.add.max(in_units(&sum, &exact, &exact, unit_exp));
        let diff = canonical(&(a.clone() - &b), &format!("a − b ({ops})"))?;
        let exact = Rational::from(&qa - &qb);
        m.add = m.add.max(in_units(&diff, &exact, &exact, unit_exp));
        let prod = canonical(&(a.clone() * &b), &format!("a · b ({ops})"))?;
        let ab = Rational::from(&qa * &qb);
        m.mul = m.mul.max(in_units(&prod, &ab, &ab, unit_exp));
        let quot = canonical(&(a.clone() / &b), &format!("a / b ({ops})"))?;
        let exact = Rational::from(&qa / &qb);
        m.div = m.div.max(in_units(&quot, &exact, &exact, unit_exp));
        let root = canonical(&a.abs().sqrt(), &format!("√|a| ({ops})"))?;
        let exact = Float::with_val(2048, qa.clone().abs()).sqrt();
        let exact = exact.to_rational().unwrap_or_default();
        m.sqrt = m.sqrt.max(in_units(&root, &exact, &exact, unit_exp));
        let fma = canonical(&a.mul_add(&b, &c), &format!("mul_add ({ops}, c = {c:?})"))?;
        let exact = Rational::from(&ab + &qc);
        let (pb, sb) = match R::ROUNDING {
            Rounding::Bounded(bd) => (bd.mul_add_product, bd.mul_add_sum),
            Rounding::Correct => (0.0, 0.5),
        };
        let scale = ab.clone().abs() * Rational::from_f64(pb).unwrap_or_default()
            + exact.clone().abs() * Rational::from_f64(sb).unwrap_or_default();
        m.mul_add = m.mul_add.max(in_units(&fma, &exact, &scale, unit_exp));
        fused(&mut rng, &mut m, unit_exp, &canonical)?;
    }
    Ok(m)
}

/// `R`'s value nearest `q·(1 + δ)`, `δ` of either sign between `2⁻¹²⁰` and `2⁻¹`, or exactly
/// `q` one time in four: a factor whose product nearly cancels another.
fn near<R: Real>(rng: &mut SmallRng, q: &Rational) -> R {
    if rng.random_range(0..4) == 0 {
        return R::from_rational(q);
    }
    let k = rng.random_range(1..120);
    let d = pow2(-k) * Rational::from(rng.random_range(-1000..=1000i32)) / 1000u32;
    R::from_rational(&(q.clone() * (Rational::from(1) + d)))
}

/// One adversarial operand set for the fused kernels, measured into `m`: `a·b − c·d` with
/// `c·d` close to `a·b` (or not), and `a₀b₀ + a₁b₁ + a₂b₂` with the last product close to
/// minus the first two; each also with its factors swapped (the same bits) and, for the
/// difference, its products swapped (exactly the negation).
fn fused<R: Real>(
    rng: &mut SmallRng,
    m: &mut Measured,
    unit_exp: i32,
    canonical: &impl Fn(&R, &str) -> Result<Rational, String>,
) -> Result<(), String> {
    let pick = |rng: &mut SmallRng| R::from_rational(&operand(rng));
    let (a, b) = (pick(rng), pick(rng));
    let (qa, qb) = (q(&a), q(&b));
    // c·d ≈ a·b: c near a and d near b, or c independent and d near a·b/c.
    let (c, d) = if rng.random::<bool>() {
        (near::<R>(rng, &qa), near::<R>(rng, &qb))
    } else {
        let c = pick(rng);
        let qc = q(&c);
        if qc == 0 {
            return Ok(());
        }
        let d = if rng.random_range(0..4) == 0 {
            pick(rng)
        } else {
            near::<R>(rng, &(qa.clone() * &qb / &qc))
        };
        (c, d)
    };
    let (qc, qd) = (q(&c), q(&d));
    let ops = format!("a = {a:?}, b = {b:?}, c = {c:?}, d = {d:?}");
    let z = R::mul_sub_mul(&a, &b, &c, &d);
    let got = canonical(&z, &format!("a·b − c·d ({ops})"))?;
    let (ab, cd) = (Rational::from(&qa * &qb), Rational::from(&qc * &qd));
    let scale = ab.clone().abs() + cd.clone().abs();
    m.mul_sub_mul = m
        .mul_sub_mul
        .max(in_units(&got, &Rational::from(&ab - &cd), &scale, unit_exp));
    let asymmetric = if R::mul_sub_mul(&b, &a, &d, &c) != z {
        Some(format!(
            "a·b − c·d changes with its factors swapped ({ops})"
        ))
    } else if R::mul_sub_mul(&c, &d, &a, &b) != -z {
        Some(format!("c·d − a·b is not −(a·b − c·d) ({ops})"))
    } else {
        None
    };
    if m.asymmetry.is_none() {
        m.asymmetry = asymmetric;
    }
    // The dot product: a·b + c·d + e·f with e·f ≈ −(a·b + c·d).
    let e = pick(rng);
    let qe = q(&e);
    if qe == 0 {
        return Ok(());
    }
    let f = near::<R>(rng, &(-(Rational::from(&ab + &cd)) / &qe));
    let qf = q(&f);
    let z = R::dot3(&a, &b, &c, &d, &e, &f);
    let got = canonical(&z, &format!("dot3 ({ops}, e = {e:?}, f = {f:?})"))?;
    let ef = Rational::from(&qe * &qf);
    let exact = Rational::from(&ab + &cd) + &ef;
    let scale = scale + ef.abs();
    m.dot3 = m.dot3.max(in_units(&got, &exact, &scale, unit_exp));
    if R::dot3(&b, &a, &d, &c, &f, &e) != z && m.asymmetry.is_none() {
        m.asymmetry = Some(format!(
            "dot3 changes with its factors swapped ({ops}, e = {e:?}, f = {f:?})"
        ));
    }
    Ok(())
}

/// The contract of a [`Rounding::Bounded`] type with the bounds `b` and a grid of `bits` bits:
/// the grid clauses of `check_grid`; `unit_roundoff` at least every relative bound; each
/// operation within its bound and every result canonical ([`measure_bounded`], 4000 operand
/// sets), the fused [`Real::dot3`] and [`Real::mul_sub_mul`] within theirs (at most `γ(3)`
/// and `γ(2)`), symmetric in each product's factors, `mul_sub_mul` odd under swapping its
/// products; `from_rational` within `2^unit_exp` relative and no grid neighbour of its result
/// closer; IEEE special values and signed zeros as `f64`; `down/up_one_rounding` beyond
/// `unit_roundoff`; and the Wide rule.
///
/// # Errors
/// The first clause that fails.
pub fn check_bounded<R: Real>(bits: u32, b: &OpBounds) -> Result<(), String> {
    let name = R::NAME;
    let fail = |what: &str| Err(format!("{name} (bounded, {bits}-bit grid): {what}"));
    check_grid::<R>(bits).or_else(|e| fail(&e))?;
    let unit = pow2(b.unit_exp.into());
    let u = q(&R::unit_roundoff());
    if u < Rational::from_f64(b.max_relative()).unwrap_or_default() * &unit {
        return fail("unit_roundoff is below an operation's relative bound");
    }
    // The fused kernels within γ(3) and γ(2), which the callers' error analyses assume.
    let within =
        |bound: f64, n: u32| Rational::from_f64(bound).unwrap_or_default() * &unit <= u.clone() * n;
    if !within(b.dot3, 3) || !within(b.mul_sub_mul, 2) {
        return fail("dot3 or mul_sub_mul bound beyond γ(3) or γ(2)");
    }
    // Every operation within its stated bound (a hair of slack for the f64 rounding of the ratio).
    let m = measure_bounded::<R>(4000, 0x0dd, b.unit_exp)
        .map_err(|e| format!("{name} (bounded, {bits}-bit grid): {e}"))?;
    let slack = 1.0 + 1e-12;
    for (what, got, bound) in [
        ("+/−", m.add, b.add),
        ("×", m.mul, b.mul),
        ("÷", m.div, b.div),
        ("√", m.sqrt, b.sqrt),
        ("mul_add (fraction of its bound)", m.mul_add, 1.0),
        ("dot3", m.dot3, b.dot3),
        ("a·b − c·d (mul_sub_mul)", m.mul_sub_mul, b.mul_sub_mul),
    ] {
        if got.is_nan() || got > bound * slack {
            return fail(&format!(
                "{what}: measured error {got} units, bound {bound}"
            ));
        }
    }
    if let Some(what) = &m.asymmetry {
        return fail(what);
    }
    // from_rational: nearest, within one unit.
    for x in [
        Rational::from((1, 3)),
        Rational::from((-2, 7)) * pow2(40),
        Rational::from((5, 3)) * pow2(-60),
    ] {
        let r = R::from_rational(&x);
        let d = |y: &R| (q(y) - &x).abs();
        if d(&r) > x.clone().abs() * &unit || d(&r.next_up()) < d(&r) || d(&r.next_down()) < d(&r) {
            return fail(&format!(
                "from_rational({x}) = {r:?} is not the nearest value"
            ));
        }
    }
    check_specials::<R>().or_else(|e| fail(&e))?;
    // Outward rounding: every v with |x − v| ≤ u·|v| lies in [down, up].
    let one = Rational::from(1);
    for x in [1.5, -1.5, 3.0e-7, -7.0e5, 1.0, 0.75] {
        let xr = R::lit(x);
        let (qx, dn, up) = (q(&xr), q(&xr.down_one_rounding()), q(&xr.up_one_rounding()));
        let (lo_scale, hi_scale) = if x > 0.0 {
            (Rational::from(&one + &u), Rational::from(&one - &u))
        } else {
            (Rational::from(&one - &u), Rational::from(&one + &u))
        };
        if dn * lo_scale > qx || up * hi_scale < qx {
            return fail(&format!(
                "down/up_one_rounding({x}) do not cover unit_roundoff"
            ));
        }
    }
    check_wide::<R>(bits).or_else(|e| fail(&e))
}

/// NaN, ±∞ and signed zeros as in `f64`.
fn check_specials<R: Real>() -> Result<(), String> {
    let (one, zero, inf) = (R::one(), R::zero(), R::infinity());
    let nz = -R::zero();
    let checks = [
        ("∞ + 1 = ∞", (inf.clone() + &one) == inf),
        ("−∞ < 1", -inf.clone() < one),
        ("+∞ ≠ −∞", inf != -inf.clone()),
        ("∞·2 = ∞", (inf.clone() * R::lit(2.0)) == inf),
        ("1/0 = ∞", (one.clone() / &zero) == inf),
        ("1/−0 = −∞", (one.clone() / &nz) == -inf.clone()),
        ("∞ − ∞ is NaN", (inf.clone() - &inf).is_nan()),
        ("0·∞ is NaN", (zero.clone() * &inf).is_nan()),
        ("√−1 is NaN", (-one.clone()).sqrt().is_nan()),
        (
            "√−0 = −0",
            nz.sqrt().is_zero() && nz.sqrt().is_sign_negative(),
        ),
        ("−1·0 = −0", (-one.clone() * &zero).is_sign_negative()),
        (
            "x − x = +0",
            !(R::lit(0.1) - R::lit(0.1)).is_sign_negative(),
        ),
        ("max·2 = ∞", (R::max_finite() * R::lit(2.0)) == inf),
        (
            "NaN ≠ NaN",
            (zero.clone() / &zero) != (zero.clone() / &zero),
        ),
        ("1/∞ = 0", (one.clone() / &inf).is_zero()),
    ];
    match checks.iter().find(|(_, ok)| !ok) {
        Some((what, _)) => Err(format!("special values: {what} fails")),
        None => Ok(()),
    }
}
