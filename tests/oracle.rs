//! The oracle checked against itself and against the widest intersectors.

#[macro_use]
mod support;

use std::cmp::Ordering;

use raycheck::geometry::Ray;
use raycheck::oracle::mpfr::{enclose, Decision};
use raycheck::oracle::{exact_hit, ulp_error, ulp_error_q, ExactT, QuadraticRoot};
use raycheck::real::{Mp, Real};
use raycheck::shapes::{Formulation, Shape};
use rug::{Float, Rational};
use support::{query, KINDS};

/// Rational path vs MPFR-interval path, on the same queries: every decided decision agrees with
/// the exact one, and every enclosure of a hit's `t` contains the exact `t`.
fn rational_and_mpfr_paths_agree<R: Real>() {
    let mut decided = 0;
    for kind in KINDS {
        for distance in [1.0, 1e5] {
            for i in 0..300 {
                let (shape, ray) = query(kind, distance, 11, i);
                let (shape, ray): (Shape<R>, Ray<R>) = (shape.cast(), ray.cast());
                let exact = exact_hit(&shape, &ray, &R::zero(), &R::infinity());
                let Some(enc) = enclose::<R, Mp<1024>>(&shape, &ray, &R::zero(), &R::infinity())
                else {
                    continue;
                };
                match (enc.hit, &exact) {
                    (Decision::Undecided, _) => {}
                    (Decision::True, Some(e)) => {
                        decided += 1;
                        let (lo, hi) = e.t.enclose(2048);
                        assert!(
                            enc.t.lo.0 <= hi && lo <= enc.t.hi.0,
                            "{kind:?}: MPFR enclosure {:?} misses exact t {:?}",
                            enc.t,
                            e.t
                        );
                    }
                    (Decision::False, None) => decided += 1,
                    (d, e) => panic!("{kind:?} query {i}: MPFR path says {d:?}, exact {e:?}"),
                }
            }
        }
    }
    assert!(decided > 1000, "too few decided queries: {decided}");
}

/// `Mp<256>` agrees with the oracle to better than one ulp of `f64`, hit for hit, for every
/// formulation (on the `f64` representation of random queries).
fn mp256_agrees_with_oracle_to_f64_ulp<R: Real>() {
    // R is only used for the query's representation: f64 inputs, run in Mp<256>.
    let mut hits = 0;
    for kind in KINDS {
        for distance in [1.0, 1e3, 1e5] {
            for i in 0..300 {
                let (shape, ray) = query(kind, distance, 13, i);
                let shape: Shape<R> = shape.cast();
                let ray: Ray<R> = ray.cast();
                let exact = exact_hit(&shape, &ray, &R::zero(), &R::infinity());
                let s256: Shape<Mp<256>> = shape.cast();
                let r256: Ray<Mp<256>> = ray.cast();
                for f in Formulation::ALL.into_iter().filter(|f| f.kind() == kind) {
                    let h = s256.intersect(f, &r256, &Mp::zero(), &Mp::infinity());
                    match (&h, &exact) {
                        (None, None) => {}
                        (Some(h), Some(e)) => {
                            hits += 1;
                            let err = ulp_error_q(53, &h.t.to_rational().unwrap(), &e.t);
                            assert!(err.abs() < 1.0, "{f} at {distance}: {err} ulp of f64");
                        }
                        _ => {
                            panic!("{f} at {distance}, query {i}: Mp<256> {h:?}, oracle {exact:?}")
                        }
                    }
                }
            }
        }
    }
    assert!(hits > 5000, "too few hits: {hits}");
}

/// The oracle's rounding of a quadratic irrational is the correct rounding: compared with a
/// 4096-bit evaluation, whose rounding is the same unless the value sits within 2⁻⁴⁰⁰⁰ of a tie.
fn quadratic_root_rounds_correctly<R: Real>() {
    let mut n = 0;
    for i in 0..400 {
        let (shape, ray) = query(raycheck::shapes::ShapeKind::Sphere, 1.0, 17, i);
        let shape: Shape<R> = shape.cast();
        let ray: Ray<R> = ray.cast();
        let Some(e) = exact_hit(&shape, &ray, &R::zero(), &R::infinity()) else {
            continue;
        };
        let ExactT::Quadratic(_) = &e.t else { continue };
        let (lo, _) = e.t.enclose(4096);
        let reference = R::from_rational(&lo.to_rational().unwrap());
        assert_eq!(e.t.round::<R>(), reference);
        // The rounded value is within half an ulp.
        assert!(ulp_error(&e.t.round::<R>(), &e.t).abs() <= 0.5);
        n += 1;
    }
    assert!(n > 200);
}

per_precision!(
    rational_and_mpfr_paths_agree,
    mp256_agrees_with_oracle_to_f64_ulp,
    quadratic_root_rounds_correctly
);

/// Exact comparisons of a quadratic root with rationals, against known values: the roots of
/// t² − 2 = 0 are ±√2.
#[test]
fn quadratic_root_comparisons() {
    let plus = QuadraticRoot {
        two_a: Rational::from(2),
        b: Rational::from(0),
        disc: Rational::from(8),
        sign: 1,
    };
    let minus = QuadraticRoot {
        sign: -1,
        ..plus.clone()
    };
    let q = |n: i64, d: i64| Rational::from((n, d));
    assert_eq!(plus.cmp_rational(&q(141, 100)), Ordering::Greater);
    assert_eq!(plus.cmp_rational(&q(142, 100)), Ordering::Less);
    assert_eq!(minus.cmp_rational(&q(-141, 100)), Ordering::Less);
    assert_eq!(minus.cmp_rational(&q(-142, 100)), Ordering::Greater);
    assert_eq!(minus.cmp_rational(&q(0, 1)), Ordering::Less);
    // Negative leading coefficient flips the order: (−t² + 2 = 0) has the same roots.
    let neg = QuadraticRoot {
        two_a: Rational::from(-2),
        b: Rational::from(0),
        disc: Rational::from(8),
        sign: 1,
    };
    assert_eq!(neg.cmp_rational(&q(-141, 100)), Ordering::Less);
    let (lo, hi) = plus.enclose(200);
    let sqrt2 = Float::with_val(400, 2).sqrt();
    assert!(lo <= sqrt2 && sqrt2 <= hi);
    assert_eq!(
        ExactT::Quadratic(plus).round::<f64>(),
        std::f64::consts::SQRT_2
    );
}

/// A perfect-square discriminant gives a rational root, exactly: radius 5, the ray at x = 3
/// meets the sphere at z = −4.
#[test]
fn perfect_square_root_is_rational() {
    use raycheck::geometry::Vec3;
    use raycheck::shapes::Sphere;
    let s = Shape::Sphere(Sphere::new(Vec3::<f64>::from_f64([0.0, 0.0, 0.0]), 5.0).unwrap());
    let r = Ray::from_f64([3.0, 0.0, -10.0], [0.0, 0.0, 1.0]);
    let e = exact_hit(&s, &r, &0.0, &f64::INFINITY).unwrap();
    assert_eq!(e.t, ExactT::Rational(Rational::from(6)));
    // With a square-free discriminant (ray at x = 1: z = −√24) the root stays symbolic.
    let r = Ray::from_f64([1.0, 0.0, -10.0], [0.0, 0.0, 1.0]);
    let e = exact_hit(&s, &r, &0.0, &f64::INFINITY).unwrap();
    assert!(matches!(e.t, ExactT::Quadratic(_)));
    assert_eq!(e.t.round::<f64>(), 10.0 - 24f64.sqrt());
}

/// ULP errors: exact values give 0, one step gives 1.
#[test]
fn ulp_error_counts_steps() {
    let e = ExactT::Rational(Rational::from((3, 1)));
    assert_eq!(ulp_error(&3.0f64, &e), 0.0);
    assert_eq!(ulp_error(&3.0f64.next_up(), &e), 1.0);
    assert_eq!(ulp_error(&3.0f32.next_down(), &e), -1.0);
    assert!(ulp_error(&f64::NAN, &e).is_nan());
}
