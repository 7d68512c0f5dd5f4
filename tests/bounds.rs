//! Soundness of every error bound the library computes, checked against exact answers:
//!
//! 1. every `Interval<R>` operation contains the exact result (pbrt-v4's `FloatInterval` tests:
//!    adversarial values, two thirds of the sample points at the exact endpoints);
//! 2. every intersector's hit-point bound: the box `[p − p_error, p + p_error]` contains a point
//!    of the exact surface, decided exactly (`probe::experiments::error_box_meets_surface`), for
//!    every formulation that claims a bound (a quadric's is certified by a proven sign change;
//!    an infinite bound claims nothing). Whether it contains the exact hit point `o + t_exact·d`
//!    is decided exactly too (`error_box_contains_exact_hit`) and printed; the library promises
//!    it for no formulation, so it is asserted for none and the finding is pinned
//!    (`POINT_CONTAINED`). Broken intersectors show both checks firing (a zero bound; the hit of
//!    a neighbouring ray), and a minimum in-scope fraction per query family and formulation
//!    (`BOUND_MINIMA`) catches a variant whose bounds all claim nothing;
//! 3. the watertight triangle's conservative `t` test never rejects a true hit whose exact `t`
//!    exceeds its bound `δt` by a factor 2 (and a barycentric margin), and never accepts a hit
//!    whose exact `t` is not positive.
//!
//! Tables print with `cargo test --release --test bounds -- --nocapture`.

#[macro_use]
mod support;

use std::cmp::Ordering;

use rand::Rng;
use raycheck::geometry::{Ray, Vec3};
use raycheck::oracle::rational;
use raycheck::oracle::{exact_hit, ExactT};
use raycheck::probe::experiments::{
    error_box_contains_exact_hit, error_box_meets_surface, exact_hit_parameter, BoxVerdict,
    PointVerdict,
};
use raycheck::real::{Interval, Real};
use raycheck::shapes::{Formulation, Hit, HitBound, Shape, ShapeKind, Triangle, TriangleMethod};
use raycheck::testkit::queries::random_unit;
use raycheck::testkit::strategies::{self as st, extreme_query};
use rug::Rational;
use support::{assert_scope, markdown, percent, query, watertight_bounds, ScopeCount, ScopeMin};

// ---------------------------------------------------------------------------------------------
// 1. Interval arithmetic
// ---------------------------------------------------------------------------------------------

/// A random value of `R` for interval endpoints: mostly `±10^U(−8, 8)`, sometimes 0, ±1, a
/// power of two, a tiny or a huge value (`10^±30`), so endpoints hit the cases where rounding
/// and signs matter.
fn value<R: Real>(rng: &mut impl Rng) -> R {
    let sign = if rng.random_bool(0.5) { -1.0 } else { 1.0 };
    let x = match rng.random_range(0..16) {
        0 => 0.0,
        1 => 1.0,
        2 => 2f64.powi(rng.random_range(-30..30)),
        3 => 10f64.powf(rng.random_range(-30.0..-8.0)),
        4 => 10f64.powf(rng.random_range(8.0..30.0)),
        _ => 10f64.powf(rng.random_range(-8.0..8.0)),
    };
    R::lit(sign * x)
}

/// True for the MPFR types (their exponent range, and their speed, differ from IEEE's).
fn is_mpfr<R: Real>() -> bool {
    R::NAME.starts_with("mp")
}

/// A random interval: two random values, or a point interval (1 in 8), or a value and its
/// neighbour (1 in 8).
fn interval<R: Real>(rng: &mut impl Rng) -> Interval<R> {
    let a = value::<R>(rng);
    match rng.random_range(0..8) {
        0 => Interval::point(a),
        // The next value up; from 0 in MPFR that is 2^(−2³⁰), whose exact rational is too large
        // to compute with, so there take f64's least subnormal instead.
        1 if a.is_zero() && is_mpfr::<R>() => Interval::new(a, R::lit(5e-324)),
        1 => Interval::new(a.clone(), a.next_up()),
        _ => Interval::new(a, value::<R>(rng)),
    }
}

/// An exact point of `[lo, hi]`: `lo` or `hi` (a third of the time each, as pbrt-v4's tests),
/// otherwise `lo + (hi − lo)·k/2²⁰`.
fn point<R: Real>(i: &Interval<R>, rng: &mut impl Rng) -> Rational {
    let lo = i.lo.to_rational().expect("finite");
    let hi = i.hi.to_rational().expect("finite");
    match rng.random_range(0..3) {
        0 => lo,
        1 => hi,
        _ => {
            let k = Rational::from((rng.random_range(0..=(1u32 << 20)), 1u32 << 20));
            Rational::from(&hi - &lo) * k + lo
        }
    }
}

/// Tally of one operation.
#[derive(Default, Clone)]
struct OpCount {
    trials: u64,
    skipped: u64,
}

/// Every interval operation contains the exact result of the operation on exact points of its
/// operands, over `1e6` trials (scaled by `PROPTEST_CASES/64`) per precision, spread over the
/// operations. The first counterexample is printed with its operands.
fn interval_operations_contain_the_exact_result<R: Real>() {
    let ops = [
        "add",
        "sub",
        "mul",
        "div",
        "neg",
        "sqr",
        "sqrt",
        "abs",
        "with_error",
    ];
    let mut counts = vec![OpCount::default(); ops.len()];
    // MPFR operations are slower; a quarter of the trials keeps the suite within minutes.
    let trials = st::scaled(if is_mpfr::<R>() { 250_000 } else { 1_000_000 });
    let mut rng = st::rng(st::name_seed("interval_operations"));
    for _ in 0..trials {
        let oi = rng.random_range(0..ops.len());
        let (a, b) = (interval::<R>(&mut rng), interval::<R>(&mut rng));
        let (x, y) = (point(&a, &mut rng), point(&b, &mut rng));
        let (result, exact): (Interval<R>, Option<Rational>) = match ops[oi] {
            "add" => (&a + &b, Some(Rational::from(&x + &y))),
            "sub" => (&a - &b, Some(Rational::from(&x - &y))),
            "mul" => (&a * &b, Some(Rational::from(&x * &y))),
            "div" => {
                if b.contains_zero() {
                    counts[oi].skipped += 1;
                    continue;
                }
                (&a / &b, Some(Rational::from(&x / &y)))
            }
            "neg" => (-a.clone(), Some(-x.clone())),
            "sqr" => (a.sqr(), Some(Rational::from(&x * &x))),
            "abs" => (a.abs(), Some(x.clone().abs())),
            "with_error" => {
                // [v − e, v + e] contains every point within e of v.
                let e = b.hi.abs();
                let eq = e.to_rational().unwrap();
                let s =
                    Rational::from((rng.random_range(-(1i64 << 20)..=(1i64 << 20)), 1i64 << 20));
                let v = a.lo.clone();
                let q = v.to_rational().unwrap() + eq * s;
                (Interval::with_error(&v, &e), Some(q))
            }
            "sqrt" => {
                // √x for x ≥ 0: [L, H] contains √x iff L² ≤ x ≤ H² (L ≥ 0).
                let a = a.abs();
                let x = point(&a, &mut rng);
                let r = a.sqrt();
                let (l, h) = (r.lo.to_rational().unwrap(), r.hi.to_rational().unwrap());
                let ok = l >= 0 && Rational::from(&l * &l) <= x && x <= Rational::from(&h * &h);
                assert!(ok, "{}: sqrt({a:?}) = {r:?} misses √{x}", R::NAME);
                counts[oi].trials += 1;
                continue;
            }
            _ => unreachable!(),
        };
        let exact = exact.unwrap();
        assert!(
            result.contains_rational(&exact),
            "{}: {}({a:?}, {b:?}) = {result:?} does not contain the exact {} at x = {x}, y = {y}",
            R::NAME,
            ops[oi],
            exact.to_f64()
        );
        counts[oi].trials += 1;
    }
    let rows: Vec<Vec<String>> = ops
        .iter()
        .zip(&counts)
        .map(|(o, c)| vec![o.to_string(), c.trials.to_string(), c.skipped.to_string()])
        .collect();
    println!(
        "interval soundness, {}: every result contains the exact value\n{}",
        R::NAME,
        markdown(&["operation", "trials", "skipped (divisor ∋ 0)"], &rows)
    );
    assert!(counts.iter().all(|c| c.trials > 0));
}

/// Regression (found by `interval_operations_contain_the_exact_result`): `[0, 2⁻¹⁴⁹] /
/// [−556736.6, −17586.6]` in f32. The quotient of the non-zero endpoint underflows to −0, and the
/// division's underflow check only looked at numerators that exclude zero, so the result was the
/// exact point [−0, −0], missing the tiny negative exact quotients. Fixed in
/// `real::interval` (the check is per endpoint now).
fn interval_division_underflow_from_a_numerator_containing_zero<R: Real>() {
    let tiny = if R::MANTISSA_BITS == 24 {
        R::lit(1e-45)
    } else {
        R::lit(5e-324)
    };
    let num = Interval::new(R::zero(), tiny);
    let den = Interval::new(R::lit(-556_736.6), R::lit(-17_586.557));
    let q = &num / &den;
    let exact = num.hi.to_rational().unwrap() / den.hi.to_rational().unwrap();
    assert!(
        q.contains_rational(&exact),
        "{}: {q:?} misses {exact}",
        R::NAME
    );
}

/// Endpoint regressions pbrt-v4's interval tests single out: products and quotients whose
/// result is exactly representable keep it, and a product that underflows is widened, never
/// collapsed to an exact zero.
fn interval_edge_cases<R: Real>() {
    let one = Interval::point(R::one());
    let three = Interval::point(R::lit(3.0));
    // 1/3 is not representable: the enclosure must straddle it strictly.
    let q = &one / &three;
    let third = Rational::from((1, 3));
    assert!(
        q.contains_rational(&third) && q.lo < q.hi,
        "{}: {q:?}",
        R::NAME
    );
    // Exact operations may keep point results or widen, but must contain them.
    let s = &three + &three;
    assert!(s.contains(&R::lit(6.0)));
    // Underflow (f32/f64 only; MPFR's exponent range is far wider): the product of two tiny
    // values must not be the exact point 0.
    if R::MANTISSA_BITS <= 53 {
        let tiny = Interval::point(R::lit(if R::MANTISSA_BITS == 24 {
            1e-30
        } else {
            1e-200
        }));
        let p = &tiny * &tiny;
        let exact = tiny.lo.to_rational().unwrap().square();
        assert!(p.contains_rational(&exact), "{}: {p:?}", R::NAME);
    }
    // Division by an interval containing zero is the whole line.
    let z = Interval::new(-R::one(), R::one());
    let d = &one / &z;
    assert!(!d.lo.is_finite() && !d.hi.is_finite());
}

/// The interval product by its definition: the hull of the four endpoint products in the order
/// lo·lo, lo·hi, hi·lo, hi·hi (the first of equal extremes kept), each endpoint stepped one
/// rounding outward except an exact zero, every endpoint stepped when a product underflowed,
/// the entire line for a NaN product. `order` permutes the four products, for the weak variant.
fn four_product_hull<R: Real>(a: &Interval<R>, b: &Interval<R>, order: [usize; 4]) -> Interval<R> {
    let f = [
        (&a.lo, &b.lo),
        (&a.lo, &b.hi),
        (&a.hi, &b.lo),
        (&a.hi, &b.hi),
    ];
    let f = order.map(|i| f[i]);
    let p = f.map(|(x, y)| x.clone() * y);
    if p.iter().any(Real::is_nan) {
        return Interval::new(-R::infinity(), R::infinity());
    }
    let under = f
        .iter()
        .zip(&p)
        .any(|((x, y), p)| p.is_zero() && !x.is_zero() && !y.is_zero());
    let (mut lo, mut hi) = (p[0].clone(), p[0].clone());
    for x in &p[1..] {
        if *x < lo {
            lo = x.clone();
        }
        if *x > hi {
            hi = x.clone();
        }
    }
    let step_lo = under || !lo.is_zero();
    let step_hi = under || !hi.is_zero();
    Interval {
        lo: if step_lo { lo.down_one_rounding() } else { lo },
        hi: if step_hi { hi.up_one_rounding() } else { hi },
    }
}

/// An interval with endpoints at the edges of the hardware floats' range (±0, ±∞, the largest
/// finite value, the least normal, a subnormal, NaN) or random: what makes products overflow,
/// underflow, or `0·∞`.
fn edge_interval<R: Real>(rng: &mut impl Rng) -> Interval<R> {
    Interval::new(edge_value::<R>(rng), edge_value::<R>(rng))
}

/// One endpoint of [`edge_interval`]: at an edge of the range 2 times in 3, else random.
fn edge_value<R: Real>(rng: &mut impl Rng) -> R {
    let single = R::MANTISSA_BITS <= 24;
    let sign = if rng.random_bool(0.5) { -1.0 } else { 1.0 };
    let (max, min_normal, subnormal) = if single {
        (f64::from(f32::MAX), f64::from(f32::MIN_POSITIVE), 1e-40)
    } else {
        (f64::MAX, f64::MIN_POSITIVE, 1e-310)
    };
    match rng.random_range(0..9) {
        0 => R::lit(sign * 0.0),
        1 => R::lit(sign * f64::INFINITY),
        2 => R::lit(sign * max),
        3 => R::lit(sign * min_normal),
        4 => R::lit(sign * subnormal),
        5 => R::lit(f64::NAN),
        _ => value::<R>(rng),
    }
}

/// The same value and the same sign bit (tells `−0` from `+0`).
fn same_bits<R: Real>(x: &R, y: &R) -> bool {
    (x == y && x.is_sign_negative() == y.is_sign_negative()) || (x.is_nan() && y.is_nan())
}

/// `Interval`'s product computes one or two endpoint products when a factor is a single value
/// (`lo = hi`), four otherwise (for the types with costly operations, MPFR and double-double);
/// hardware floats always take four, in SSE2 lanes on x86-64 when no product is zero or NaN
/// (`sse2` in `src/real/interval.rs`). It must equal the four-product hull bit for bit, signs of
/// zeros included, also for the point `[−0, +0]`. Factors: a point (half of them, zeros of both
/// signs among them) against a random interval, in both orders, two points, two random
/// intervals, and two intervals with endpoints at the edges of the range (±0, ±∞, the largest
/// finite value, the least normal, a subnormal, NaN: overflow, underflow, `0·∞`). The weak variant, the
/// four products taken with lo·hi before lo·lo, differs on some of these factors (the sign of a
/// zero endpoint), so the comparison can tell a hull that keeps another of equal extremes.
fn interval_product_of_a_single_value_is_the_four_product_hull<R: Real>() {
    let mut rng = st::rng(st::name_seed("interval_product_point"));
    let trials = st::scaled(if is_mpfr::<R>() { 20_000 } else { 100_000 });
    let (mut points, mut weak_differs) = (0u64, 0u64);
    for i in 0..trials {
        let point_factor = |rng: &mut rand::rngs::SmallRng| match rng.random_range(0..8) {
            0 => Interval::new(-R::zero(), R::zero()),
            _ => Interval::point(value::<R>(rng)),
        };
        let (a, b) = match i % 5 {
            0 => (point_factor(&mut rng), interval::<R>(&mut rng)),
            1 => (interval::<R>(&mut rng), point_factor(&mut rng)),
            2 => (point_factor(&mut rng), point_factor(&mut rng)),
            3 => (interval::<R>(&mut rng), interval::<R>(&mut rng)),
            _ => (edge_interval::<R>(&mut rng), edge_interval::<R>(&mut rng)),
        };
        points += u64::from(a.lo == a.hi || b.lo == b.hi);
        let got = &a * &b;
        let want = four_product_hull(&a, &b, [0, 1, 2, 3]);
        assert!(
            same_bits(&got.lo, &want.lo) && same_bits(&got.hi, &want.hi),
            "{}: {a:?} * {b:?} = {got:?}, the four-product hull is {want:?}",
            R::NAME
        );
        let weak = four_product_hull(&a, &b, [1, 0, 2, 3]);
        weak_differs +=
            u64::from(!(same_bits(&weak.lo, &want.lo) && same_bits(&weak.hi, &want.hi)));
    }
    assert!(points * 2 > trials, "{}: too few point factors", R::NAME);
    assert!(
        weak_differs > 0,
        "{}: the comparison never told the weak variant's hull apart",
        R::NAME
    );
}

/// `Interval::product_of(x, y)`, the enclosure of the product of two values that the plane and
/// disc hit bounds use, is the product of the two point intervals bit for bit (signs of zeros
/// included), and so the four-product hull of `[x, x]·[y, y]`: values from the random mix and
/// from the edges of the range (±0, ±∞, the largest finite value, the least normal, a
/// subnormal, NaN: overflow, underflow, `0·∞`); and `Interval::scaled(x, v)`, a value times an
/// interval (the quadric's terms), is the four-product hull of `[x, x]·v`. The weak variant,
/// the rounded product not stepped outward, differs (so the comparison can fail).
fn interval_product_of_two_values_is_the_point_product<R: Real>() {
    let mut rng = st::rng(st::name_seed("interval_product_of_values"));
    let trials = st::scaled(if is_mpfr::<R>() { 20_000 } else { 100_000 });
    let mut weak_differs = 0u64;
    for i in 0..trials {
        let pick = |rng: &mut rand::rngs::SmallRng| {
            if i % 2 == 0 {
                value::<R>(rng)
            } else {
                edge_value::<R>(rng)
            }
        };
        let (x, y) = (pick(&mut rng), pick(&mut rng));
        let (px, py) = (Interval::point(x.clone()), Interval::point(y.clone()));
        let got = Interval::product_of(&x, &y);
        for (want, what) in [
            (&px * &py, "the point product"),
            (
                four_product_hull(&px, &py, [0, 1, 2, 3]),
                "the four-product hull",
            ),
        ] {
            assert!(
                same_bits(&got.lo, &want.lo) && same_bits(&got.hi, &want.hi),
                "{}: product_of({x:?}, {y:?}) = {got:?}, {what} is {want:?}",
                R::NAME
            );
        }
        let plain = x.clone() * &y;
        weak_differs += u64::from(!(same_bits(&plain, &got.lo) && same_bits(&plain, &got.hi)));
        // `Interval::scaled(k, v)`, a value times an interval (the quadric's coefficients), is
        // the point interval's product bit for bit: random intervals and edge intervals.
        let v = if i % 2 == 0 {
            interval::<R>(&mut rng)
        } else {
            edge_interval::<R>(&mut rng)
        };
        let got = Interval::scaled(&x, &v);
        let want = four_product_hull(&px, &v, [0, 1, 2, 3]);
        assert!(
            same_bits(&got.lo, &want.lo) && same_bits(&got.hi, &want.hi),
            "{}: scaled({x:?}, {v:?}) = {got:?}, the four-product hull is {want:?}",
            R::NAME
        );
    }
    assert!(
        weak_differs > 0,
        "{}: the comparison never told the unstepped product apart",
        R::NAME
    );
}

/// `Interval::quotient_hi(a, b)`, the upper end of `a / b` that the plane and disc hit bounds use
/// (a residual's absolute value over a squared length), is `(a / b).hi` bit for bit: dividends of
/// the random mix, their absolute values (the usual case, `[0, x]` and `[x, y]`, `x > 0`) and
/// edge intervals, over random, edge and positive divisors; and dividends that are exactly
/// zero, of either sign at each end. The weak variants, the largest quotient not stepped up and
/// an unsigned zero for a zero dividend, differ (so the comparison can fail).
fn interval_quotient_hi_is_the_quotients_upper_end<R: Real>() {
    let mut rng = st::rng(st::name_seed("interval_quotient_hi"));
    let trials = st::scaled(if is_mpfr::<R>() { 20_000 } else { 100_000 });
    let (mut weak_differs, mut usual) = (0u64, 0u64);
    for i in 0..trials {
        let a = match i % 3 {
            0 => interval::<R>(&mut rng).abs(),
            1 => interval::<R>(&mut rng),
            _ => edge_interval::<R>(&mut rng),
        };
        let b = match i % 4 {
            0 | 1 => interval::<R>(&mut rng).abs(),
            2 => interval::<R>(&mut rng),
            _ => edge_interval::<R>(&mut rng),
        };
        let got = a.quotient_hi(&b);
        let want = (&a / &b).hi;
        assert!(
            same_bits(&got, &want),
            "{}: quotient_hi({a:?}, {b:?}) = {got:?}, the division's upper end is {want:?}",
            R::NAME
        );
        if a.lo >= R::zero() && a.hi.gt_zero() && b.lo.gt_zero() && b.hi.is_finite() {
            usual += 1;
            let plain = a.hi.clone() / &b.lo;
            weak_differs += u64::from(!same_bits(&plain, &want));
        }
    }
    // Zero dividends, of both signs at each end (a residual that is exactly zero), over
    // positive divisors: the weak variant, an unsigned zero, differs for a negative `lo`.
    let mut zero_weak_differs = 0u64;
    let zeros = [R::zero(), -R::zero()];
    for i in 0..st::scaled(4_000) as usize {
        let a = Interval {
            lo: zeros[i % 2].clone(),
            hi: zeros[(i / 2) % 2].clone(),
        };
        let b = match i % 3 {
            0 => interval::<R>(&mut rng).abs(),
            1 => edge_interval::<R>(&mut rng).abs(),
            _ => interval::<R>(&mut rng),
        };
        let got = a.quotient_hi(&b);
        let want = (&a / &b).hi;
        assert!(
            same_bits(&got, &want),
            "{}: quotient_hi({a:?}, {b:?}) = {got:?}, the division's upper end is {want:?}",
            R::NAME
        );
        zero_weak_differs += u64::from(!same_bits(&R::zero(), &want));
    }
    assert!(
        zero_weak_differs > 0,
        "{}: the comparison never told an unsigned zero apart",
        R::NAME
    );
    assert!(usual * 10 > trials, "{}: only {usual} usual cases", R::NAME);
    assert!(
        weak_differs > 0,
        "{}: the comparison never told the unstepped quotient apart",
        R::NAME
    );
}

// ---------------------------------------------------------------------------------------------
// 2. Hit-point error bounds
// ---------------------------------------------------------------------------------------------

/// Per (query family, formulation): rays of the formulation's kind, hits in scope (a finite
/// bound and an exact hit point to compare with), violations of each check (the `p_error` box
/// misses the exact surface; it does not contain the exact hit point; the [`HitBound`] does not
/// contain the exact hit point or `t_exact`), and the first case of each.
#[derive(Default, Clone)]
struct BoundCount {
    rays: u64,
    hits: u64,
    in_scope: u64,
    violations: u64,
    point_violations: u64,
    hit_in_scope: u64,
    hit_violations: u64,
    first: Option<String>,
    first_point: Option<String>,
    first_hit: Option<String>,
}

/// An intersector under test: the library's (`Shape::intersect`) or a broken variant of it.
type Intersector<'a, R> = &'a dyn Fn(&Shape<R>, Formulation, &Ray<R>) -> Option<Hit<R>>;

/// The exact-hit-point bound under test: the library's (`Shape::hit_bound`) or a broken variant.
type Bounder<'a, R> = &'a dyn Fn(&Shape<R>, &Ray<R>, &Hit<R>) -> HitBound<R>;

/// The library's exact-hit-point bound, over the range `(0, ∞)` the bound checks query.
fn lib_bound<R: Real>(s: &Shape<R>, r: &Ray<R>, h: &Hit<R>) -> HitBound<R> {
    s.hit_bound(r, &R::zero(), &R::infinity(), h)
}

/// The query families of the bound checks.
const BOUND_FAMILIES: [&str; 7] = [
    "at 1", "at 1e3", "at 1e6", "at 1e8", "extreme", "at 1e-8", "grazing",
];

/// A grazing query: a query at distance 1, the library's hit of it (the default formulation of
/// the kind), and a new ray through that point at `10^U(−7, −1)` radians to the tangent plane,
/// dipping into the surface there, from `10^U(−1, 1)` before it. `None` when the query misses.
fn grazing_query(kind: ShapeKind, i: u64) -> Option<(Shape<f64>, Ray<f64>)> {
    use raycheck::shapes::{BoxMethod, DiscMethod, PlaneMethod, QuadricMethod, SphereMethod};
    let (shape, ray) = query(kind, 1.0, 37, i);
    let f = match kind {
        ShapeKind::Sphere => Formulation::Sphere(SphereMethod::Haines),
        ShapeKind::Plane => Formulation::Plane(PlaneMethod::PointNormal),
        ShapeKind::Disc => Formulation::Disc(DiscMethod::PointNormal),
        ShapeKind::Triangle => Formulation::Triangle(TriangleMethod::Watertight),
        ShapeKind::Quadric => Formulation::Quadric(QuadricMethod::Object),
        ShapeKind::Box => Formulation::Box(BoxMethod::RobustSlabs),
    };
    let h = shape.intersect(f, &ray, &0.0, &f64::INFINITY)?;
    let mut rng = st::rng(st::name_seed("grazing") ^ i);
    let (n, q) = (h.n.to_f64(), h.p.to_f64());
    let t = st::cross(n, random_unit(&mut rng));
    let l = st::norm(t);
    if l.is_nan() || l <= 1e-3 {
        return None;
    }
    let eps = 10f64.powf(rng.random_range(-7.0..-1.0));
    let d: [f64; 3] = std::array::from_fn(|k| t[k] / l - n[k] * eps);
    let back = 10f64.powf(rng.random_range(-1.0..1.0));
    let o: [f64; 3] = std::array::from_fn(|k| q[k] - d[k] * back);
    Some((shape, Ray::from_f64(o, d)))
}

/// Runs the bound checks on `n` queries per kind and family with `intersect` and `bound`: random
/// queries at distances 1, 10³, 10⁶, 10⁸ and 10⁻⁸ from the origin, pbrt-style extreme primitives
/// (coordinates `±10^U(−8, 8)`), including far quadrics written about their centres, and grazing
/// rays ([`grazing_query`]). Returns the counts per family (index into [`BOUND_FAMILIES`]) and
/// formulation (index into `Formulation::ALL`).
fn bound_counts<R: Real>(
    n: u64,
    intersect: Intersector<'_, R>,
    bound: Bounder<'_, R>,
) -> Vec<Vec<BoundCount>> {
    let mut counts =
        vec![vec![BoundCount::default(); Formulation::ALL.len()]; BOUND_FAMILIES.len()];
    let mut check = |fam: usize, shape: &Shape<f64>, ray: &Ray<f64>, what: &str| {
        let (s, r): (Shape<R>, Ray<R>) = (shape.cast(), ray.cast());
        for (fi, f) in Formulation::ALL.iter().enumerate() {
            if f.kind() != s.kind() {
                continue;
            }
            let c = &mut counts[fam][fi];
            c.rays += 1;
            let Some(h) = intersect(&s, *f, &r) else {
                continue;
            };
            c.hits += 1;
            // Check 3: the HitBound box contains the exact hit point, and its t interval t_exact.
            let hb = bound(&s, &r, &h);
            let point = error_box_contains_exact_hit(
                &s,
                &r,
                &R::zero(),
                &R::infinity(),
                &h.p,
                &hb.hit_error,
            );
            let t_ok = t_error_contains_exact_t(&s, &r, &h.t, &hb.t_error);
            if point != PointVerdict::Infinite && point != PointVerdict::NoExactHit {
                c.hit_in_scope += 1;
                if point == PointVerdict::Excludes || t_ok == Some(false) {
                    c.hit_violations += 1;
                    if c.first_hit.is_none() {
                        c.first_hit = Some(format!(
                            "{what}: {s:?}, ray {r:?}, hit {h:?}, bound {hb:?} ({point:?}, t {t_ok:?})"
                        ));
                    }
                }
            }
            // Check 1: the box meets the exact surface.
            let verdict = error_box_meets_surface(&s, &h.p, &h.p_error);
            let bad = match verdict {
                BoxVerdict::Meets => false,
                BoxVerdict::Misses => true,
                // A formulation's quadric bound claims a sign change between the box's corners
                // and centre; a certified rung's claims the exact hit point instead (check 2,
                // asserted for it), and its box — at least the rounding of `p` and the ulp of
                // `t` times `|d|` — can hold a whole small clipped patch, corners of one sign.
                BoxVerdict::NoSignChange => !R::CERTIFIED,
                // An infinite bound claims nothing false; a NaN one, or a non-finite point from
                // finite inputs, is not a bound.
                BoxVerdict::Infinite => {
                    !h.p.is_finite()
                        || h.p_error.x.is_nan()
                        || h.p_error.y.is_nan()
                        || h.p_error.z.is_nan()
                }
            };
            if bad {
                c.violations += 1;
                if c.first.is_none() {
                    c.first = Some(format!("{what}: {s:?}, ray {r:?}, hit {h:?}"));
                }
            }
            // Check 2: the p_error box contains the exact hit point o + t_exact·d (same range).
            let point =
                error_box_contains_exact_hit(&s, &r, &R::zero(), &R::infinity(), &h.p, &h.p_error);
            match point {
                PointVerdict::Contains => {}
                PointVerdict::Excludes => {
                    c.point_violations += 1;
                    if c.first_point.is_none() {
                        c.first_point = Some(format!("{what}: {s:?}, ray {r:?}, hit {h:?}"));
                    }
                }
                // Out of scope: no finite claim, or no exact hit to compare with.
                PointVerdict::NoExactHit | PointVerdict::Infinite => continue,
            }
            if verdict != BoxVerdict::Infinite {
                c.in_scope += 1;
            }
        }
    };
    for kind in ShapeKind::ALL {
        for (fam, distance) in [(0, 1.0), (1, 1e3), (2, 1e6), (3, 1e8), (5, 1e-8)] {
            for i in 0..n {
                let (shape, ray) = query(kind, distance, 23, i);
                check(fam, &shape, &ray, &format!("query {i} at {distance}"));
            }
        }
        let mut runner = st::runner(&format!("bounds/{kind:?}"), 0);
        let strategy = extreme_query(kind);
        for i in 0..n {
            let (shape, ray) = st::draw(&mut runner, &strategy);
            check(4, &shape, &ray, &format!("extreme {i}"));
        }
        for i in 0..n {
            if let Some((shape, ray)) = grazing_query(kind, i) {
                check(6, &shape, &ray, &format!("grazing {i}"));
            }
        }
    }
    counts
}

/// Whether `[t − t_error, t + t_error]` contains the exact hit parameter of `ray` in `(0, ∞)`,
/// decided exactly; `None` when out of scope (an infinite bound, no exact hit).
fn t_error_contains_exact_t<R: Real>(s: &Shape<R>, r: &Ray<R>, t: &R, t_error: &R) -> Option<bool> {
    let (tq, eq) = (t.to_rational()?, t_error.to_rational()?);
    let exact = exact_hit_parameter(s, r, &R::zero(), &R::infinity())?;
    let lo = Rational::from(&tq - &eq);
    let hi = Rational::from(&tq + &eq);
    Some(exact.cmp_rational(&lo) != Ordering::Less && exact.cmp_rational(&hi) != Ordering::Greater)
}

/// The in-scope rows of [`bound_counts`]: per family and formulation, rays and hits in scope.
fn bound_scope(counts: &[Vec<BoundCount>]) -> Vec<ScopeCount> {
    let mut out = Vec::new();
    for (fam, row) in counts.iter().enumerate() {
        for (fi, c) in row.iter().enumerate() {
            if c.rays > 0 {
                out.push(ScopeCount {
                    family: BOUND_FAMILIES[fam].into(),
                    column: Formulation::ALL[fi].name().into(),
                    total: c.rays,
                    in_scope: c.in_scope,
                });
            }
        }
    }
    out
}

/// The in-scope rows of the [`HitBound`] check: per formulation over every family, rays and hits
/// whose exact-point bound is finite and that have an exact hit point to compare with.
fn hit_scope(counts: &[Vec<BoundCount>]) -> Vec<ScopeCount> {
    Formulation::ALL
        .iter()
        .enumerate()
        .map(|(fi, f)| ScopeCount {
            family: "hit bound".into(),
            column: f.name().into(),
            total: counts.iter().map(|r| r[fi].rays).sum(),
            in_scope: counts.iter().map(|r| r[fi].hit_in_scope).sum(),
        })
        .collect()
}

/// Minimum in-scope fractions of the bound checks (of the rays of a family aimed at a primitive of
/// the formulation's kind, those whose hit has a finite bound and an exact hit point to compare
/// with), per precision [f32, f64, mp53, mp256]: half the measured fraction, rounded down to
/// 3 decimals (measured with `cargo test --release --test bounds -- --nocapture`, beside each
/// row). A bug that makes every hit claim nothing (an infinite bound) or that loses the exact
/// hit fails them (`bound_scope_minima_catch_a_variant_with_nothing_in_scope`). Where the
/// measured fraction is 0 (quadric/clipped at 10⁸ in f32: every hit there leaves the clipping
/// box's certified region), the minimum is 0 and only the other rows guard that column.
const BOUND_MINIMA: &[ScopeMin] = &[
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1", "sphere/algebraic", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1", "sphere/geometric", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1", "sphere/haines", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1", "plane/hesse", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1", "plane/point-normal", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 0.915, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1", "disc/hesse", [0.457, 0.457, 0.457, 0.457]),
    // measured f32 0.915, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1", "disc/point-normal", [0.457, 0.457, 0.457, 0.457]),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    ("at 1", "triangle/plane-based", [0.261, 0.261, 0.261, 0.261]),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    ("at 1", "triangle/edge-based", [0.261, 0.261, 0.261, 0.261]),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1",
        "triangle/moller-trumbore",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    ("at 1", "triangle/watertight", [0.261, 0.261, 0.261, 0.261]),
    // measured f32 0.799, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1", "quadric/clipped", [0.399, 0.399, 0.399, 0.399]),
    // measured f32 0.799, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1", "quadric/object", [0.399, 0.399, 0.399, 0.399]),
    // measured f32 0.993, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1", "box/slabs", [0.496, 0.496, 0.496, 0.496]),
    // measured f32 0.993, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1", "box/robust-slabs", [0.496, 0.496, 0.496, 0.496]),
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e3", "sphere/algebraic", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e3", "sphere/geometric", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e3", "sphere/haines", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1e3", "plane/hesse", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1e3", "plane/point-normal", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 0.915, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1e3", "disc/hesse", [0.457, 0.457, 0.457, 0.457]),
    // measured f32 0.915, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1e3", "disc/point-normal", [0.457, 0.457, 0.457, 0.457]),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e3",
        "triangle/plane-based",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e3",
        "triangle/edge-based",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e3",
        "triangle/moller-trumbore",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e3",
        "triangle/watertight",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.775, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1e3", "quadric/clipped", [0.387, 0.399, 0.399, 0.399]),
    // measured f32 0.799, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1e3", "quadric/object", [0.399, 0.399, 0.399, 0.399]),
    // measured f32 0.993, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1e3", "box/slabs", [0.496, 0.496, 0.496, 0.496]),
    // measured f32 0.993, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1e3", "box/robust-slabs", [0.496, 0.496, 0.496, 0.496]),
    // measured f32 0.911, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e6", "sphere/algebraic", [0.455, 0.458, 0.458, 0.458]),
    // measured f32 0.911, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e6", "sphere/geometric", [0.455, 0.458, 0.458, 0.458]),
    // measured f32 0.911, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e6", "sphere/haines", [0.455, 0.458, 0.458, 0.458]),
    // measured f32 0.998, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1e6", "plane/hesse", [0.498, 0.5, 0.5, 0.5]),
    // measured f32 0.999, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1e6", "plane/point-normal", [0.499, 0.5, 0.5, 0.5]),
    // measured f32 0.860, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1e6", "disc/hesse", [0.43, 0.457, 0.457, 0.457]),
    // measured f32 0.897, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1e6", "disc/point-normal", [0.448, 0.457, 0.457, 0.457]),
    // measured f32 0.479, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e6",
        "triangle/plane-based",
        [0.239, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.482, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e6",
        "triangle/edge-based",
        [0.241, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.482, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e6",
        "triangle/moller-trumbore",
        [0.241, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.482, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e6",
        "triangle/watertight",
        [0.241, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.083, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1e6", "quadric/clipped", [0.041, 0.399, 0.399, 0.399]),
    // measured f32 0.792, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1e6", "quadric/object", [0.396, 0.399, 0.399, 0.399]),
    // measured f32 0.994, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1e6", "box/slabs", [0.496, 0.496, 0.496, 0.496]),
    // measured f32 0.994, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1e6", "box/robust-slabs", [0.496, 0.496, 0.496, 0.496]),
    // measured f32 0.158, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e8", "sphere/algebraic", [0.078, 0.458, 0.458, 0.458]),
    // measured f32 0.158, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e8", "sphere/geometric", [0.078, 0.458, 0.458, 0.458]),
    // measured f32 0.158, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e8", "sphere/haines", [0.078, 0.458, 0.458, 0.458]),
    // measured f32 0.536, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1e8", "plane/hesse", [0.268, 0.5, 0.5, 0.5]),
    // measured f32 0.824, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1e8", "plane/point-normal", [0.411, 0.5, 0.5, 0.5]),
    // measured f32 0.115, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1e8", "disc/hesse", [0.057, 0.457, 0.457, 0.457]),
    // measured f32 0.273, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1e8", "disc/point-normal", [0.136, 0.457, 0.457, 0.457]),
    // measured f32 0.030, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e8",
        "triangle/plane-based",
        [0.015, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.019, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e8",
        "triangle/edge-based",
        [0.009, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.019, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e8",
        "triangle/moller-trumbore",
        [0.009, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.019, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e8",
        "triangle/watertight",
        [0.009, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.000, f64 0.486, mp53 0.486, mp256 0.799
    ("at 1e8", "quadric/clipped", [0.0, 0.243, 0.243, 0.399]),
    // measured f32 0.034, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1e8", "quadric/object", [0.016, 0.399, 0.399, 0.399]),
    // measured f32 0.089, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1e8", "box/slabs", [0.044, 0.496, 0.496, 0.496]),
    // measured f32 0.089, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1e8", "box/robust-slabs", [0.044, 0.496, 0.496, 0.496]),
    // measured f32 0.787, f64 0.935, mp53 0.935, mp256 1.000
    ("extreme", "sphere/algebraic", [0.393, 0.467, 0.467, 0.5]),
    // measured f32 0.780, f64 0.926, mp53 0.926, mp256 1.000
    ("extreme", "sphere/geometric", [0.39, 0.463, 0.463, 0.5]),
    // measured f32 0.870, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "sphere/haines", [0.435, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "plane/hesse", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "plane/point-normal", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 0.775, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "disc/hesse", [0.387, 0.5, 0.5, 0.5]),
    // measured f32 0.806, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "disc/point-normal", [0.403, 0.5, 0.5, 0.5]),
    // measured f32 0.964, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "triangle/plane-based", [0.481, 0.5, 0.5, 0.5]),
    // measured f32 0.984, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "triangle/edge-based", [0.491, 0.5, 0.5, 0.5]),
    // measured f32 0.978, f64 1.000, mp53 1.000, mp256 1.000
    (
        "extreme",
        "triangle/moller-trumbore",
        [0.488, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.981, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "triangle/watertight", [0.49, 0.5, 0.5, 0.5]),
    // measured f32 0.269, f64 0.738, mp53 0.738, mp256 0.856
    ("extreme", "quadric/clipped", [0.134, 0.368, 0.368, 0.428]),
    // measured f32 0.269, f64 0.738, mp53 0.738, mp256 0.856
    ("extreme", "quadric/object", [0.134, 0.368, 0.368, 0.428]),
    // measured f32 0.929, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "box/slabs", [0.464, 0.5, 0.5, 0.5]),
    // measured f32 0.931, f64 1.000, mp53 1.000, mp256 1.000
    ("extreme", "box/robust-slabs", [0.465, 0.5, 0.5, 0.5]),
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e-8", "sphere/algebraic", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e-8", "sphere/geometric", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 0.916, f64 0.916, mp53 0.916, mp256 0.916
    ("at 1e-8", "sphere/haines", [0.458, 0.458, 0.458, 0.458]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1e-8", "plane/hesse", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 1.000, f64 1.000, mp53 1.000, mp256 1.000
    ("at 1e-8", "plane/point-normal", [0.5, 0.5, 0.5, 0.5]),
    // measured f32 0.915, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1e-8", "disc/hesse", [0.457, 0.457, 0.457, 0.457]),
    // measured f32 0.915, f64 0.915, mp53 0.915, mp256 0.915
    ("at 1e-8", "disc/point-normal", [0.457, 0.457, 0.457, 0.457]),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e-8",
        "triangle/plane-based",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e-8",
        "triangle/edge-based",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e-8",
        "triangle/moller-trumbore",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.524, f64 0.524, mp53 0.524, mp256 0.524
    (
        "at 1e-8",
        "triangle/watertight",
        [0.261, 0.261, 0.261, 0.261],
    ),
    // measured f32 0.799, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1e-8", "quadric/clipped", [0.399, 0.399, 0.399, 0.399]),
    // measured f32 0.799, f64 0.799, mp53 0.799, mp256 0.799
    ("at 1e-8", "quadric/object", [0.399, 0.399, 0.399, 0.399]),
    // measured f32 0.993, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1e-8", "box/slabs", [0.496, 0.496, 0.496, 0.496]),
    // measured f32 0.993, f64 0.993, mp53 0.993, mp256 0.993
    ("at 1e-8", "box/robust-slabs", [0.496, 0.496, 0.496, 0.496]),
    // measured f32 0.647, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "sphere/algebraic", [0.323, 0.5, 0.5, 0.5]),
    // measured f32 0.631, f64 0.996, mp53 0.996, mp256 1.000
    ("grazing", "sphere/geometric", [0.315, 0.498, 0.498, 0.5]),
    // measured f32 0.713, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "sphere/haines", [0.356, 0.5, 0.5, 0.5]),
    // measured f32 0.986, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "plane/hesse", [0.493, 0.5, 0.5, 0.5]),
    // measured f32 0.989, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "plane/point-normal", [0.494, 0.5, 0.5, 0.5]),
    // measured f32 0.964, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "disc/hesse", [0.481, 0.5, 0.5, 0.5]),
    // measured f32 0.968, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "disc/point-normal", [0.483, 0.5, 0.5, 0.5]),
    // measured f32 0.916, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "triangle/plane-based", [0.457, 0.5, 0.5, 0.5]),
    // measured f32 0.925, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "triangle/edge-based", [0.462, 0.5, 0.5, 0.5]),
    // measured f32 0.927, f64 1.000, mp53 1.000, mp256 1.000
    (
        "grazing",
        "triangle/moller-trumbore",
        [0.463, 0.5, 0.5, 0.5],
    ),
    // measured f32 0.916, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "triangle/watertight", [0.457, 0.5, 0.5, 0.5]),
    // measured f32 0.607, f64 0.998, mp53 0.998, mp256 0.998
    ("grazing", "quadric/clipped", [0.303, 0.499, 0.499, 0.499]),
    // measured f32 0.647, f64 0.998, mp53 0.998, mp256 0.998
    ("grazing", "quadric/object", [0.323, 0.499, 0.499, 0.499]),
    // measured f32 0.991, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "box/slabs", [0.495, 0.5, 0.5, 0.5]),
    // measured f32 0.991, f64 1.000, mp53 1.000, mp256 1.000
    ("grazing", "box/robust-slabs", [0.495, 0.5, 0.5, 0.5]),
];

/// The formulations whose [`HitBound`] (`Shape::hit_bound`, the library's exact-hit-point
/// promise) is asserted to contain the exact hit point `o + t_exact·d`, and its `t_error` the
/// exact `t`: all of them. The bound is a certified interval enclosure of the exact hit, so every
/// formulation claims it wherever the enclosure is finite; the in-scope minima
/// ([`HIT_MINIMA`]) keep the claims from quietly turning infinite.
///
/// `p_error` promises less (a point of the exact *surface*, what the offsets need) and misses the
/// exact hit point on 20–60 % of the hits in f32 and f64 for the curved and planar kinds, 98–100 %
/// for boxes (the "p_error: exact point outside" column): the triangles' `γ(7)·Σ|bᵢvᵢ|` covers the
/// rounding of `Σ bᵢvᵢ`, the residual bounds measure the distance along the normal, and a box's
/// point is snapped onto the face with `p_error = 0`. That finding stays pinned
/// (`box_hit_error_box_meets_the_face_but_not_the_exact_hit_point`, and the f32/f64 assertion
/// in `hit_point_bounds_contain_the_surface`).
const POINT_CONTAINED: &[&str] = &[
    "sphere/algebraic",
    "sphere/geometric",
    "sphere/haines",
    "plane/hesse",
    "plane/point-normal",
    "disc/hesse",
    "disc/point-normal",
    "triangle/plane-based",
    "triangle/edge-based",
    "triangle/moller-trumbore",
    "triangle/watertight",
    "quadric/clipped",
    "quadric/object",
    "box/slabs",
    "box/robust-slabs",
];

/// Minimum in-scope fraction of the [`HitBound`] check per formulation (family "hit bound": of all
/// rays of the formulation's kind in every family of [`bound_counts`], the hits with a finite
/// bound and an exact hit point), per precision [f32, f64, mp53, mp256]: half the measured
/// fraction, rounded down to 3 decimals (measured with
/// `cargo test --release --test bounds -- --nocapture`, beside each row).
const HIT_MINIMA: &[ScopeMin] = &[
    // measured f32 0.751, f64 0.930, mp53 0.930, mp256 0.940
    (
        "hit bound",
        "sphere/algebraic",
        [0.375, 0.465, 0.465, 0.469],
    ),
    // measured f32 0.748, f64 0.929, mp53 0.929, mp256 0.940
    (
        "hit bound",
        "sphere/geometric",
        [0.373, 0.464, 0.464, 0.469],
    ),
    // measured f32 0.772, f64 0.940, mp53 0.940, mp256 0.940
    ("hit bound", "sphere/haines", [0.386, 0.469, 0.469, 0.469]),
    // measured f32 0.931, f64 1.000, mp53 1.000, mp256 1.000
    ("hit bound", "plane/hesse", [0.465, 0.5, 0.5, 0.5]),
    // measured f32 0.973, f64 1.000, mp53 1.000, mp256 1.000
    ("hit bound", "plane/point-normal", [0.486, 0.5, 0.5, 0.5]),
    // measured f32 0.777, f64 0.938, mp53 0.938, mp256 0.938
    ("hit bound", "disc/hesse", [0.388, 0.469, 0.469, 0.469]),
    // measured f32 0.810, f64 0.938, mp53 0.938, mp256 0.938
    (
        "hit bound",
        "disc/point-normal",
        [0.405, 0.469, 0.469, 0.469],
    ),
    // measured f32 0.541, f64 0.636, mp53 0.636, mp256 0.636
    (
        "hit bound",
        "triangle/plane-based",
        [0.27, 0.317, 0.317, 0.317],
    ),
    // measured f32 0.543, f64 0.636, mp53 0.636, mp256 0.636
    (
        "hit bound",
        "triangle/edge-based",
        [0.271, 0.317, 0.317, 0.317],
    ),
    // measured f32 0.543, f64 0.636, mp53 0.636, mp256 0.636
    (
        "hit bound",
        "triangle/moller-trumbore",
        [0.271, 0.317, 0.317, 0.317],
    ),
    // measured f32 0.542, f64 0.636, mp53 0.636, mp256 0.636
    (
        "hit bound",
        "triangle/watertight",
        [0.271, 0.317, 0.317, 0.317],
    ),
    // measured f32 0.480, f64 0.773, mp53 0.773, mp256 0.831
    ("hit bound", "quadric/clipped", [0.239, 0.386, 0.386, 0.415]),
    // measured f32 0.602, f64 0.818, mp53 0.818, mp256 0.831
    ("hit bound", "quadric/object", [0.301, 0.409, 0.409, 0.415]),
    // measured f32 0.854, f64 0.995, mp53 0.995, mp256 0.995
    ("hit bound", "box/slabs", [0.426, 0.497, 0.497, 0.497]),
    // measured f32 0.854, f64 0.995, mp53 0.995, mp256 0.995
    (
        "hit bound",
        "box/robust-slabs",
        [0.427, 0.497, 0.497, 0.497],
    ),
];

/// Every intersector's `p_error` box contains a point of the exact surface, decided exactly, for
/// the queries of [`bound_counts`]; the library's exact-hit-point bound ([`HitBound`]) contains
/// the exact hit point `o + t_exact·d` and its `t_error` interval `t_exact`, asserted for every
/// formulation in [`POINT_CONTAINED`]; whether the `p_error` box contains the exact hit point is
/// decided and printed, and its misses pinned; enough rays are in scope in every family and
/// formulation ([`BOUND_MINIMA`], [`HIT_MINIMA`]).
fn hit_point_bounds_contain_the_surface<R: Real>() {
    let lib =
        |s: &Shape<R>, f: Formulation, r: &Ray<R>| s.intersect(f, r, &R::zero(), &R::infinity());
    let counts = bound_counts::<R>(st::scaled(800), &lib, &lib_bound);
    let total =
        |fi: usize, g: fn(&BoundCount) -> u64| counts.iter().map(|r| g(&r[fi])).sum::<u64>();
    let rows: Vec<Vec<String>> = Formulation::ALL
        .iter()
        .enumerate()
        .map(|(fi, f)| {
            let hits = total(fi, |c| c.hits);
            let v = total(fi, |c| c.violations);
            let pv = total(fi, |c| c.point_violations);
            let hv = total(fi, |c| c.hit_violations);
            vec![
                f.name().to_string(),
                hits.to_string(),
                total(fi, |c| c.in_scope).to_string(),
                format!("{} ({v})", percent(v, hits)),
                format!("{} ({pv})", percent(pv, hits)),
                total(fi, |c| c.hit_in_scope).to_string(),
                format!("{} ({hv})", percent(hv, hits)),
            ]
        })
        .collect();
    println!(
        "hit-point bounds, {}: the p_error box meets the exact surface / contains the exact hit point; the hit bound contains the exact hit point and t\n{}",
        R::NAME,
        markdown(
            &[
                "formulation",
                "hits",
                "p_error in scope",
                "p_error: surface missed",
                "p_error: exact point outside",
                "hit bound in scope",
                "hit bound: exact point or t outside",
            ],
            &rows
        )
    );
    for (fi, f) in Formulation::ALL.iter().enumerate() {
        for (fam, row) in counts.iter().enumerate() {
            let c = &row[fi];
            for (what, first) in [
                ("surface", &c.first),
                ("exact point", &c.first_point),
                ("hit bound", &c.first_hit),
            ] {
                if let Some(first) = first {
                    println!(
                        "first {f} {what} violation in {} ({}): {first}",
                        R::NAME,
                        BOUND_FAMILIES[fam]
                    );
                }
            }
        }
    }
    // The minima are the formulations' hit rates; a certified rung answers for the exact
    // primitive instead (fewer hits at 1e8, where the rounded query misses), and is held to
    // more below: every hit's box holds the exact hit point.
    if !R::CERTIFIED {
        assert_scope(
            "hit-point bounds",
            R::NAME,
            &bound_scope(&counts),
            BOUND_MINIMA,
        );
        assert_scope(
            "exact-hit-point bounds",
            R::NAME,
            &hit_scope(&counts),
            HIT_MINIMA,
        );
    }
    for (fi, f) in Formulation::ALL.iter().enumerate() {
        let first = |g: fn(&BoundCount) -> &Option<String>| {
            counts
                .iter()
                .find_map(|r| g(&r[fi]).clone())
                .unwrap_or_default()
        };
        assert_eq!(
            total(fi, |c| c.violations),
            0,
            "{f} in {}: unsound hit-point bound: {}",
            R::NAME,
            first(|c| &c.first)
        );
        // The exact hit point: promised by the hit bound for every formulation listed; none
        // may fall outside.
        if POINT_CONTAINED.contains(&f.name()) {
            assert_eq!(
                total(fi, |c| c.hit_violations),
                0,
                "{f} in {}: the hit bound misses the exact hit point: {}",
                R::NAME,
                first(|c| &c.first_hit)
            );
        }
        // p_error promises only a surface point: its misses of the exact hit point are the
        // finding that motivated the hit bound, pinned in f32 and f64 (20–100 % of the hits).
        if R::CERTIFIED {
            assert_eq!(
                total(fi, |c| c.point_violations),
                0,
                "{f} in {}: a certified hit's p_error box misses the exact hit point: {}",
                R::NAME,
                first(|c| &c.first_point)
            );
        } else if R::MANTISSA_BITS <= 53 {
            assert!(
                total(fi, |c| c.point_violations) > 0,
                "{f} in {}: every p_error box contains the exact hit point now: p_error promises more than documented",
                R::NAME
            );
        }
        assert!(total(fi, |c| c.hits) > 0, "{f}: no hits to check");
    }
}

/// Regression (found by `hit_point_bounds_contain_the_surface` with `PROPTEST_CASES=640`): a
/// sphere of radius 0.01 at 5·10⁷ in f32 (ulp 4), hit at `t = 1` where `o + t·d` is *exactly* the
/// centre. Haines' re-projection divided by `|p − c| = 0` and returned a NaN point, normal and
/// bound. Fixed in `shapes::sphere` (fall back to the point on the ray with its a-posteriori
/// bound; face the ray where the normal is undefined).
#[test]
fn sphere_hit_at_its_own_centre_is_finite_and_bounded() {
    use raycheck::shapes::{Sphere, SphereMethod};
    let s = Shape::Sphere(
        Sphere::new(
            Vec3::new(1_036_865.06_f32, -48_022_816.0, -3_529_337.8),
            0.010_418_745,
        )
        .unwrap(),
    );
    let ray = Ray::new(
        Vec3::new(-0.003_971_387_f32, 10_615_080.0, -20_239.227),
        Vec3::new(1_036_865.06, -58_637_896.0, -3_509_098.5),
    );
    for m in [
        SphereMethod::Algebraic,
        SphereMethod::Geometric,
        SphereMethod::Haines,
    ] {
        let Some(h) = s.intersect(Formulation::Sphere(m), &ray, &0.0, &f32::INFINITY) else {
            continue;
        };
        assert!(
            h.p.is_finite() && h.n.is_finite() && h.p_error.is_finite(),
            "{m:?}: {h:?}"
        );
        assert_eq!(
            error_box_meets_surface(&s, &h.p, &h.p_error),
            BoxVerdict::Meets,
            "{m:?}: {h:?}"
        );
        // The exact ray passes the centre (where it is only after rounding) farther than r:
        // the oracle finds no hit, so there is no exact hit point to contain — a false hit,
        // which the bound need not cover (its box still meets the sphere, asserted above).
        assert_eq!(
            error_box_contains_exact_hit(&s, &ray, &0.0, &f32::INFINITY, &h.p, &h.p_error),
            PointVerdict::NoExactHit,
            "{m:?}: {h:?}"
        );
    }
}

/// What `POINT_CONTAINED` records, with its minimal input (query 0 at distance 1 of
/// `bound_counts`, in f32): a box hit is snapped onto the face, `p_error = 0`. The zero box
/// meets the face (the surface check passes, as it must: the offsets rely on exactly that), but
/// the exact hit point `o + t_exact·d` is not representable, so the box cannot contain it. The
/// day the library's boxes bound the distance to the exact hit point as well, this fails and
/// `POINT_CONTAINED` gains the box formulations.
#[test]
fn box_hit_error_box_meets_the_face_but_not_the_exact_hit_point() {
    use raycheck::shapes::{Aabb, BoxMethod};
    let b = Shape::Box(
        Aabb::new(
            Vec3::new(-1.306_816_3_f32, -0.242_967_92, 0.847_174_3),
            Vec3::new(1.023_807_5, 1.402_311_9, 1.760_140_1),
        )
        .unwrap(),
    );
    let ray = Ray::new(
        Vec3::new(-4.570_231_f32, -3.800_631_8, 2.925_837),
        Vec3::new(1.267_576_6, 1.189_391_3, -0.403_457_37),
    );
    for m in [BoxMethod::Slabs, BoxMethod::RobustSlabs] {
        let h = b
            .intersect(Formulation::Box(m), &ray, &0.0, &f32::INFINITY)
            .expect("the ray hits the box");
        assert_eq!(h.p_error, Vec3::zero(), "{m:?}");
        assert_eq!(
            error_box_meets_surface(&b, &h.p, &h.p_error),
            BoxVerdict::Meets
        );
        assert_eq!(
            error_box_contains_exact_hit(&b, &ray, &0.0, &f32::INFINITY, &h.p, &h.p_error),
            PointVerdict::Excludes,
            "{m:?}: {h:?}"
        );
        // Widened to the distance from p to the (rounded) exact point and a little more, the
        // same box contains it: the check decides containment, not representability.
        let exact = raycheck::oracle::exact_hit(&b, &ray, &0.0, &f32::INFINITY).unwrap();
        let te: f32 = exact.t.round();
        let q = ray.at(&te);
        let e = (&q - &h.p).abs().map(|x| x * 2.0 + 1e-6);
        assert_eq!(
            error_box_contains_exact_hit(&b, &ray, &0.0, &f32::INFINITY, &h.p, &e),
            PointVerdict::Contains,
            "{m:?}: {h:?}, e {e:?}"
        );
    }
}

/// What one check must report of a broken variant, on one formulation's hits.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Report {
    /// Not asserted for this variant.
    Unchecked,
    /// No violation at all (the check must not see this variant).
    Nothing,
    /// At least one violation.
    Some,
    /// Violations on more than half of the hits in the check's scope.
    Most,
}

/// The totals of one formulation's counts over every family: hits, the two scopes, and the
/// violations of the three checks (surface `p_error`, `p_error` box vs exact point, hit bound).
struct Totals {
    hits: u64,
    in_scope: u64,
    hit_in_scope: u64,
    checks: [u64; 3],
}

fn totals(counts: &[Vec<BoundCount>], fi: usize) -> Totals {
    let sum = |g: fn(&BoundCount) -> u64| counts.iter().map(|r| g(&r[fi])).sum::<u64>();
    Totals {
        hits: sum(|c| c.hits),
        in_scope: sum(|c| c.in_scope),
        hit_in_scope: sum(|c| c.hit_in_scope),
        checks: [
            sum(|c| c.violations),
            sum(|c| c.point_violations),
            sum(|c| c.hit_violations),
        ],
    }
}

/// The broken-variant table: for every formulation, asserts that the surface, exact-point and
/// hit-bound checks (in that order in `expect`'s row) report `variant` as the row says. The scope
/// of `Report::Most` is the hits in scope (`in_scope` for the two `p_error` checks,
/// `hit_in_scope` for the hit bound).
fn assert_variant_reported<R: Real>(
    variant: &str,
    counts: &[Vec<BoundCount>],
    expect: impl Fn(Formulation) -> [Report; 3],
) {
    const CHECKS: [&str; 3] = ["surface", "exact-point", "hit-bound"];
    for (fi, f) in Formulation::ALL.iter().enumerate() {
        let t = totals(counts, fi);
        let [v, pv, hv] = t.checks;
        println!(
            "{variant}, {f} in {}: {v} surface, {pv} exact-point and {hv} hit-bound violations of {} hits ({} in scope, {} in the hit bound's)",
            R::NAME,
            t.hits,
            t.in_scope,
            t.hit_in_scope
        );
        for (c, want) in expect(*f).into_iter().enumerate() {
            let (got, scope) = (
                t.checks[c],
                if c == 2 { t.hit_in_scope } else { t.in_scope },
            );
            let ok = match want {
                Report::Unchecked => true,
                Report::Nothing => got == 0,
                Report::Some => got > 0,
                Report::Most => 2 * got > scope,
            };
            assert!(
                ok,
                "{variant}, {f} in {}: the {} check should report {want:?}, reported {got} of {} hits ({scope} in scope)",
                R::NAME,
                CHECKS[c],
                t.hits
            );
        }
    }
}

/// The table helper fails when a check does not report as its row says: all-zero counts (no
/// violation anywhere) against each of `Some` and `Most`, and one violation against `Nothing`.
#[test]
fn variant_table_fails_when_a_variant_is_not_reported() {
    let mut counts = vec![vec![BoundCount::default(); Formulation::ALL.len()]; 1];
    for c in &mut counts[0] {
        (c.hits, c.in_scope, c.hit_in_scope) = (10, 10, 10);
    }
    let fails = |counts: &[Vec<BoundCount>], row: [Report; 3]| {
        std::panic::catch_unwind(|| assert_variant_reported::<f64>("test", counts, |_| row))
            .is_err()
    };
    assert!(!fails(&counts, [Report::Nothing; 3]));
    for want in [Report::Some, Report::Most] {
        for c in 0..3 {
            let mut row = [Report::Unchecked; 3];
            row[c] = want;
            assert!(fails(&counts, row), "{row:?} passed with no violation");
        }
    }
    counts[0][0].hit_violations = 1;
    assert!(fails(
        &counts,
        [Report::Unchecked, Report::Unchecked, Report::Nothing]
    ));
    assert!(!fails(
        &counts,
        [Report::Unchecked, Report::Unchecked, Report::Unchecked]
    ));
}

/// Broken variant 1 (issue 11, 3b): an intersector that reports `p_error = 0` on its (inexact)
/// hits, and a hit bound of zero (`hit_error = 0`, `t_error = 0`). The surface check reports the
/// zero `p_error` for every formulation whose hit point is not exactly on the surface (all but
/// the boxes, whose zero bound is right: the point is snapped onto the face), and the exact-point
/// checks report both zero boxes for every formulation.
fn zero_error_bound_is_reported<R: Real>() {
    let zero = |s: &Shape<R>, f: Formulation, r: &Ray<R>| {
        s.intersect(f, r, &R::zero(), &R::infinity()).map(|mut h| {
            h.p_error = Vec3::zero();
            h
        })
    };
    let zero_bound = |_: &Shape<R>, _: &Ray<R>, h: &Hit<R>| HitBound {
        t_exact: Interval::point(h.t.clone()),
        t_error: R::zero(),
        hit_error: Vec3::zero(),
    };
    let counts = bound_counts::<R>(st::scaled(60), &zero, &zero_bound);
    // The surface check: a box hit's zero bound is right (its point is snapped onto the face).
    assert_variant_reported::<R>("zero bound", &counts, |f| {
        let surface = if f.kind() == ShapeKind::Box {
            Report::Nothing
        } else {
            Report::Some
        };
        [surface, Report::Some, Report::Some]
    });
}

/// Broken variant 1b (issue 11, 3b): the library's hit bound halved (`hit_error/2`,
/// `t_error/2`), a bound too small by a factor 2, is reported on hits of every formulation in
/// every precision. (Measured: on 99–100 % of the hits in scope; the certificate is computed in
/// `R::Wide`, so it is within a rounding of the true distance. Computed in `R` itself, its own
/// outward roundings made it several ulps loose and the halved bound of `plane/point-normal`
/// still contained every exact point: 0 of 409 reported in f32.)
fn halved_hit_bound_is_reported<R: Real>() {
    let lib =
        |s: &Shape<R>, f: Formulation, r: &Ray<R>| s.intersect(f, r, &R::zero(), &R::infinity());
    let half = |s: &Shape<R>, r: &Ray<R>, h: &Hit<R>| {
        let mut b = lib_bound(s, r, h);
        let two = R::lit(2.0);
        b.t_error /= &two;
        b.hit_error = b.hit_error.map(|e| e.clone() / &two);
        b
    };
    let counts = bound_counts::<R>(st::scaled(60), &lib, &half);
    assert_variant_reported::<R>("halved hit bound", &counts, |_| {
        [Report::Unchecked, Report::Unchecked, Report::Some]
    });
}

/// Broken variant 2 (issue 11, 3b): an intersector that reports, for each ray, its own correct
/// hit of a neighbouring ray (direction turned by about 10⁻³ rad, as if from the next pixel):
/// its box meets the exact surface — a genuine hit with a sound bound — but not where *this* ray
/// meets it. The surface check cannot see it (asserted: no surface violation); the exact-point
/// check reports most hits (at 10⁸ in f32 the boxes are as large as the shift, so not all). The
/// library's hit bound, computed for *this* ray from the misplaced hit, is a-posteriori: it
/// bounds the misplaced point's true distance, so it still contains the exact hit point
/// (asserted: no hit-bound violation).
fn neighbouring_hit_is_reported<R: Real>() {
    let neighbour = |s: &Shape<R>, f: Formulation, r: &Ray<R>| {
        // d' = d + 2⁻¹⁰·|d|∞·(1, −1, 1): a fixed turn of ~10⁻³ rad, exact in every precision.
        let k = r.d.abs().max_component() * R::lit(2f64.powi(-10));
        let d = Vec3::new(r.d.x.clone() + &k, r.d.y.clone() - &k, r.d.z.clone() + &k);
        s.intersect(f, &Ray::new(r.o.clone(), d), &R::zero(), &R::infinity())
    };
    let counts = bound_counts::<R>(st::scaled(60), &neighbour, &lib_bound);
    // Surface: the neighbour's own bound is sound; exact point: most misplaced hits reported;
    // hit bound: a-posteriori, so it still contains the exact hit point of this ray.
    assert_variant_reported::<R>("neighbouring hit", &counts, |_| {
        [Report::Nothing, Report::Most, Report::Nothing]
    });
}

/// Broken variant 3 (issue 11, 3c): an intersector whose every bound is infinite claims nothing,
/// so the bound checks drop every hit as out of scope and would pass vacuously; the in-scope
/// minima report every row that has a positive minimum, for `p_error` and for the hit bound.
fn bound_scope_minima_catch_a_variant_with_nothing_in_scope<R: Real>() {
    let infinite = |s: &Shape<R>, f: Formulation, r: &Ray<R>| {
        s.intersect(f, r, &R::zero(), &R::infinity()).map(|mut h| {
            h.p_error = Vec3::new(R::infinity(), R::infinity(), R::infinity());
            h
        })
    };
    let none = |_: &Shape<R>, _: &Ray<R>, _: &Hit<R>| HitBound::none();
    let counts = bound_counts::<R>(st::scaled(20), &infinite, &none);
    let rows = bound_scope(&counts);
    assert!(rows.iter().all(|r| r.in_scope == 0));
    let guarded = BOUND_MINIMA
        .iter()
        .filter(|m| support::minimum(m, R::NAME) > 0.0)
        .count();
    let short = support::scope_shortfalls(R::NAME, &rows, BOUND_MINIMA);
    assert_eq!(short.len(), guarded, "{short:#?}");
    let hit_rows = hit_scope(&counts);
    assert!(hit_rows.iter().all(|r| r.in_scope == 0));
    let guarded = HIT_MINIMA
        .iter()
        .filter(|m| support::minimum(m, R::NAME) > 0.0)
        .count();
    assert_eq!(guarded, Formulation::ALL.len());
    let short = support::scope_shortfalls(R::NAME, &hit_rows, HIT_MINIMA);
    assert_eq!(short.len(), guarded, "{short:#?}");
    // The conservative t test's minimum, against a filter that lets no ray reach a check.
    let none = [ScopeCount {
        family: "conservative t".into(),
        column: "triangle/watertight".into(),
        total: 20_000,
        in_scope: 0,
    }];
    assert_eq!(
        support::scope_shortfalls(R::NAME, &none, CONSERVATIVE_T_MINIMA).len(),
        1
    );
}

// ---------------------------------------------------------------------------------------------
// 3. The watertight triangle's conservative t test
// ---------------------------------------------------------------------------------------------

/// The exact intersection of `ray` with the plane of `tri` and its barycentrics (any `t`).
fn exact_plane_hit<R: Real>(tri: &Triangle<R>, ray: &Ray<R>) -> Option<(Rational, [Rational; 3])> {
    let v = [
        tri.v[0].to_rational()?,
        tri.v[1].to_rational()?,
        tri.v[2].to_rational()?,
    ];
    let (o, d) = (ray.o.to_rational()?, ray.d.to_rational()?);
    // Cramer's rule as the oracle does, without the inside and range tests.
    let e1 = rational::sub(&v[1], &v[0]);
    let e2 = rational::sub(&v[2], &v[0]);
    let p = rational::cross(&d, &e2);
    let det = rational::dot(&e1, &p);
    if det == 0 {
        return None;
    }
    let s = rational::sub(&o, &v[0]);
    let u = rational::dot(&s, &p) / &det;
    let q = rational::cross(&s, &e1);
    let w = rational::dot(&d, &q) / &det;
    let t = rational::dot(&e2, &q) / &det;
    let b0 = Rational::from(1) - &u - &w;
    Some((t, [b0, u, w]))
}

/// The watertight test's conservative `t` check (a positive `t ≤ δt` → certify again in
/// `R::Wide`, reject when that fails too) never rejects a true hit whose exact barycentrics all
/// exceed twice their error bound and whose exact `t` exceeds `2·δt` in `R`, or — when the `t`
/// computed in `R` is positive — the smaller `2·δt` of `R::Wide`; and it never accepts a ray whose
/// exact `t` is ≤ 0 while the exact plane point is clearly inside. Rays start near random
/// triangles (`10^U(−12, 1)` of the triangle's size from a point of it, on either side), so exact
/// `t` spans both sides of `δt`.
fn conservative_t_test_rejects_only_uncertain_hits<R: Real>() {
    let mut rng = st::rng(st::name_seed("conservative_t"));
    let (mut in_scope, mut wide_scope, mut near, mut rejected_near, mut negatives) =
        (0u64, 0u64, 0u64, 0u64, 0u64);
    let n = st::scaled(20_000);
    for i in 0..n {
        let (shape, _) = query(
            ShapeKind::Triangle,
            [1.0, 1e3, 1e6][(i % 3) as usize],
            29,
            i,
        );
        let Shape::Triangle(t64) = &shape else {
            unreachable!()
        };
        // A point of the triangle (barycentrics in [0.05, 0.9]), a direction, a start at a
        // log-uniform distance before (or behind) it.
        let b1 = rng.random_range(0.05..0.9);
        let b2 = rng.random_range(0.05..(0.95 - b1));
        let v = t64.v.clone().map(|x| x.to_f64());
        let q: [f64; 3] =
            std::array::from_fn(|k| v[0][k] + b1 * (v[1][k] - v[0][k]) + b2 * (v[2][k] - v[0][k]));
        let size = (0..3)
            .map(|k| (v[1][k] - v[0][k]).abs())
            .fold(0.0, f64::max);
        let d = random_unit(&mut rng);
        let behind = rng.random_bool(0.2);
        let s = size * 10f64.powf(rng.random_range(-12.0..1.0)) * if behind { -1.0 } else { 1.0 };
        let o: [f64; 3] = std::array::from_fn(|k| q[k] - d[k] * s);
        let tri: Triangle<R> = match shape.cast::<R>() {
            Shape::Triangle(t) => t,
            _ => unreachable!(),
        };
        let ray: Ray<R> = Ray::new(Vec3::from_f64(o), Vec3::from_f64(d));
        let Some(bounds) = watertight_bounds(&tri, &ray) else {
            continue;
        };
        let Some((t_exact, b)) = exact_plane_hit(&tri, &ray) else {
            continue;
        };
        let margin = 2.0 * bounds.bary_error.to_f64();
        let clearly_inside = b.iter().all(|x| x.to_f64() > margin);
        if !clearly_inside {
            continue;
        }
        let hit = tri.intersect(TriangleMethod::Watertight, &ray, &R::zero(), &R::infinity());
        let te = t_exact.to_f64();
        let dt = bounds.delta_t.to_f64();
        if t_exact.cmp0() != Ordering::Greater {
            // Exact t ≤ 0: never a hit.
            negatives += 1;
            assert!(
                hit.is_none(),
                "{}: accepted exact t = {te:e} ≤ 0: {tri:?}, {ray:?}, hit {hit:?}",
                R::NAME
            );
        } else if te > 2.0 * dt {
            in_scope += 1;
            assert!(
                hit.is_some(),
                "{}: rejected a true hit, exact t = {te:e} > 2·δt = {:e}: {tri:?}, {ray:?}",
                R::NAME,
                2.0 * dt
            );
        } else if bounds.t > R::zero()
            && tri
                .watertight_bounds_wide(&ray)
                .is_some_and(|w| te > 2.0 * w.delta_t.to_f64())
        {
            wide_scope += 1;
            assert!(
                hit.is_some(),
                "{}: the wide certification rejected a true hit, exact t = {te:e}: {tri:?}, {ray:?}",
                R::NAME
            );
        } else {
            near += 1;
            rejected_near += u64::from(hit.is_none());
        }
    }
    println!(
        "conservative t test, {}: {in_scope} clear hits (t > 2δt) and {wide_scope} hits certified only in {} (t > 2δt_wide) all accepted; {negatives} rays with exact t ≤ 0 all rejected; {near} other hits (t ≤ 2δt_wide, or computed t ≤ 0), {} rejected",
        R::NAME,
        <R::Wide as Real>::NAME,
        percent(rejected_near, near)
    );
    // Rays reach a check (the clear, wide-certified and t ≤ 0 branches) unless the library's own
    // barycentric bound leaves them not clearly inside, or its t bound leaves them near.
    let scope = [ScopeCount {
        family: "conservative t".into(),
        column: "triangle/watertight".into(),
        total: n,
        in_scope: in_scope + wide_scope + negatives,
    }];
    assert_scope(
        "conservative t test",
        R::NAME,
        &scope,
        CONSERVATIVE_T_MINIMA,
    );
    assert!(in_scope > n / 4, "too few clear hits: {in_scope}");
    if R::MANTISSA_BITS <= 53 {
        // At 10⁻¹² of the triangle's size, f32 and f64 cannot certify some hits by themselves.
        assert!(wide_scope > 0, "no hit needed the wide certification");
    }
    assert!(negatives > 0, "no ray with t ≤ 0 was tried");
}

/// Minimum fraction of the conservative `t` test's rays that reach a check, per precision
/// [f32, f64, mp53, mp256]: half the measured (f32 0.949 = 18989/20000, f64 and mp53 1.000 =
/// 20000/20000, mp256 1.000), rounded down.
const CONSERVATIVE_T_MINIMA: &[ScopeMin] = &[(
    "conservative t",
    "triangle/watertight",
    [0.474, 0.5, 0.5, 0.5],
)];

/// A hit's `t` from the oracle must also be what the watertight test's own rounding cannot move
/// past zero: on the rays above whose exact `t` is within `δt`, the oracle still decides exactly
/// (a cross-check of the harness, not of the library).
#[test]
fn exact_plane_hit_agrees_with_the_oracle() {
    for i in 0..200 {
        let (shape, ray) = query(ShapeKind::Triangle, 1.0, 31, i);
        let Shape::Triangle(t) = &shape else {
            unreachable!()
        };
        let (te, b) = exact_plane_hit(t, &ray).unwrap();
        let inside = b.iter().all(|x| x.cmp0() != Ordering::Less) && te > 0;
        let o = exact_hit(&shape, &ray, &0.0, &f64::INFINITY);
        assert_eq!(inside, o.is_some(), "query {i}");
        if let Some(o) = o {
            assert_eq!(o.t, ExactT::Rational(te));
        }
    }
}

per_precision!(
    interval_operations_contain_the_exact_result,
    interval_edge_cases,
    interval_division_underflow_from_a_numerator_containing_zero,
    interval_product_of_a_single_value_is_the_four_product_hull,
    interval_product_of_two_values_is_the_point_product,
    interval_quotient_hi_is_the_quotients_upper_end,
    hit_point_bounds_contain_the_surface,
    zero_error_bound_is_reported,
    halved_hit_bound_is_reported,
    neighbouring_hit_is_reported,
    bound_scope_minima_catch_a_variant_with_nothing_in_scope,
    conservative_t_test_rejects_only_uncertain_hits,
);

/// `raycheck probe` end to end through its library entry point (the lead wires it into
/// `src/main.rs`): a small run prints the table, writes JSON atomically, and reports what the
/// suites assert — no bound violations, no re-hits for `skip-self` nor for the watertight test
/// with `error-bound`.
#[test]
fn probe_reports_the_table_and_writes_json() {
    use raycheck::cli::probe::{run_probe, ProbeArgs};
    use raycheck::real::Precision;
    let dir = std::env::temp_dir().join(format!("raycheck-probe-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("probe.json");
    let args = ProbeArgs {
        rays: 60,
        seed: 3,
        magnitude: 1e3,
        filter: Some("triangle".into()),
        precisions: vec![Precision::F32, Precision::F64],
        json: Some(json.clone()),
        partition: None,
        merge: vec![],
    };
    assert_eq!(run_probe(&args), std::process::ExitCode::SUCCESS);
    let text = std::fs::read_to_string(&json).unwrap();
    assert!(
        !dir.join("probe.json.tmp").exists(),
        "the temporary file was left behind"
    );
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let rows = v["rows"].as_array().unwrap();
    // 4 triangle formulations × 2 precisions × 6 offsets.
    assert_eq!(rows.len(), 48);
    for r in rows {
        let key = r["key"].as_str().unwrap();
        assert!(key.starts_with("triangle/"), "{key}");
        assert_eq!(r["bound_violations"], 0, "{key}");
        assert_eq!(r["point_violations"], 0, "{key}");
        assert!(r["points_checked"].as_u64().unwrap() > 0, "{key}");
        assert!(r["leak_rays"].as_u64().unwrap() > 0, "{key}");
        if key.ends_with("/skip-self")
            || key.contains("watertight") && key.ends_with("/error-bound")
        {
            assert_eq!(r["rehits"], 0, "{key}");
        }
    }
    // A filter that matches nothing, and a bad magnitude, are usage errors (exit status 2).
    let bad = ProbeArgs {
        filter: Some("no-such-row".into()),
        json: None,
        ..args.clone()
    };
    assert_eq!(run_probe(&bad), std::process::ExitCode::from(2));
    let bad = ProbeArgs {
        magnitude: f64::NAN,
        json: None,
        ..args
    };
    assert_eq!(run_probe(&bad), std::process::ExitCode::from(2));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The certified rung's hit records carry their own `p_error` (a static forward bound around
/// `o + t·d`, `certified::hit_point_error`), the same for every formulation: the same checks,
/// which a light rung does not get from `per_precision!`.
#[test]
fn hit_point_bounds_contain_the_surface_adaptive() {
    hit_point_bounds_contain_the_surface::<raycheck::real::Adaptive>();
}
