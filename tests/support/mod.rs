//! Shared test support: per-precision instantiation, seeded random queries, comparison helpers.
//!
//! Each numerical test is written once as a generic `fn name<R: Real>()` and instantiated for
//! every precision by [`per_precision!`].

#![allow(dead_code)]

use rand::rngs::SmallRng;
use rand::SeedableRng;
use raycheck::geometry::Ray;
use raycheck::probe::{random_query, random_unit};
use raycheck::real::Real;
use raycheck::shapes::{Hit, Shape, ShapeKind};

/// Instantiates generic test functions `fn t<R: Real>()` for `f32`, `f64`, `Mp<53>`, `Mp<256>`:
/// one module per precision, one `#[test]` per function.
#[macro_export]
macro_rules! per_precision {
    ($($test:ident),* $(,)?) => {
        mod f32 { $( #[test] fn $test() { super::$test::<f32>() } )* }
        mod f64 { $( #[test] fn $test() { super::$test::<f64>() } )* }
        mod mp53 { $( #[test] fn $test() { super::$test::<raycheck::real::Mp<53>>() } )* }
        mod mp256 { $( #[test] fn $test() { super::$test::<raycheck::real::Mp<256>>() } )* }
    };
}

/// Every shape kind.
pub const KINDS: [ShapeKind; 6] = [
    ShapeKind::Sphere,
    ShapeKind::Plane,
    ShapeKind::Disc,
    ShapeKind::Triangle,
    ShapeKind::Quadric,
    ShapeKind::Box,
];

/// The `i`-th query of a seeded sequence: a random primitive of `kind` at a random point
/// `distance` from the origin, and a ray aimed at it (about 80 % hit).
pub fn query(kind: ShapeKind, distance: f64, seed: u64, i: u64) -> (Shape<f64>, Ray<f64>) {
    let mut rng = SmallRng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ i);
    let dir = random_unit(&mut rng);
    random_query(
        kind,
        [dir[0] * distance, dir[1] * distance, dir[2] * distance],
        &mut rng,
    )
}

/// The bit patterns of an `f32`/`f64`-convertible real, for exact comparisons (NaN-safe,
/// distinguishes −0 from +0).
pub fn bits<R: Real>(x: &R) -> u64 {
    x.to_f64().to_bits()
}

/// A hit flattened to the `f64` bit patterns of all its fields.
pub fn hit_bits<R: Real>(h: &Hit<R>) -> Vec<u64> {
    let mut v = vec![bits(&h.t)];
    for p in [&h.p, &h.n, &h.p_error] {
        v.extend([bits(&p.x), bits(&p.y), bits(&p.z)]);
    }
    if let Some(b) = &h.bary {
        v.extend(b.iter().map(bits));
    }
    v
}

/// `|a − b| ≤ k` ulps of `b`, computed in `R`.
pub fn close_ulps<R: Real>(a: &R, b: &R, k: f64) -> bool {
    (a.clone() - b).abs() <= R::lit(k) * b.ulp()
}
