//! Bit-for-bit check of genericity: IEEE `+ − × ÷ √` and FMA are correctly rounded, and so is
//! MPFR, so every formulation run in `Mp<24>` must reproduce its `f32` result exactly, and `Mp<53>`
//! its `f64` result — every field of the hit, including the error bound and the barycentrics.
//! Any difference shows a code path that is not truly the same generic code (a literal rounded
//! differently, a hardware-only shortcut, a fallback that maps differently).

#[macro_use]
mod support;

use raycheck::geometry::Ray;
use raycheck::real::{Mp, Precision, Real};
use raycheck::shapes::{aabb::robust_far_scale, Formulation, Shape, ShapeKind, Triangle};
use support::{hit_bits, query};

/// Queries per shape kind and distance.
const QUERIES: u64 = 3000;

fn compare<Hw: Real, Sw: Real>(shape: &Shape<f64>, ray: &Ray<f64>, context: &str) -> usize {
    // The hardware type's representation of the query, given exactly to the software type.
    let shape_hw: Shape<Hw> = shape.cast();
    let ray_hw: Ray<Hw> = ray.cast();
    let shape_sw: Shape<Sw> = shape_hw.cast();
    let ray_sw: Ray<Sw> = ray_hw.cast();
    let mut hits = 0;
    for f in Formulation::ALL
        .into_iter()
        .filter(|f| f.kind() == shape.kind())
    {
        for (t_min, t_max) in [(0.0, f64::INFINITY), (1.5, 4.0)] {
            let a = shape_hw.intersect(f, &ray_hw, &Hw::lit(t_min), &Hw::lit(t_max));
            let b = shape_sw.intersect(f, &ray_sw, &Sw::lit(t_min), &Sw::lit(t_max));
            let (ba, bb) = (a.as_ref().map(hit_bits), b.as_ref().map(hit_bits));
            assert_eq!(
                ba,
                bb,
                "{f}: {} and {} differ ({context}, t in ({t_min}, {t_max}))\n shape {shape_hw:?}\n ray {ray_hw:?}\n {}: {a:?}\n {}: {b:?}",
                Hw::NAME,
                Sw::NAME,
                Hw::NAME,
                Sw::NAME
            );
            hits += usize::from(a.is_some());
        }
    }
    hits
}

fn sweep<Hw: Real, Sw: Real>() {
    let mut hits = 0;
    for kind in ShapeKind::ALL {
        for distance in [1.0, 1e3, 1e5] {
            for i in 0..QUERIES {
                let (shape, ray) = query(kind, distance, 7, i);
                hits += compare::<Hw, Sw>(&shape, &ray, &format!("distance {distance}, query {i}"));
            }
        }
    }
    // The comparison is only meaningful if most queries hit.
    assert!(
        hits > (ShapeKind::ALL.len() as u64 * 3 * QUERIES) as usize,
        "too few hits: {hits}"
    );
}

#[test]
fn mp24_reproduces_f32_bit_for_bit() {
    sweep::<f32, Mp<24>>();
}

#[test]
fn mp53_reproduces_f64_bit_for_bit() {
    sweep::<f64, Mp<53>>();
}

/// What a triangle keeps from its vertices ([`Real::Precomputed`]: the unit normal, the
/// error-free normal of the accurate `t`) changes no bit of any hit: every triangle formulation
/// on a triangle that keeps them and on the same triangle made without them, every field of the
/// hit. (For the types that keep nothing both sides make them at the hit: the check holds
/// trivially there and is run for the list's sake.)
fn precomputed_normals_change_nothing<R: Real>() {
    let mut hits = 0;
    for distance in [1.0, 1e3, 1e5] {
        for i in 0..QUERIES {
            let (shape, ray) = query(ShapeKind::Triangle, distance, 11, i);
            let Shape::Triangle(tri) = shape.cast::<R>() else {
                unreachable!("a triangle query")
            };
            let bare = Triangle::without_precomputed(tri.v.clone());
            let ray: Ray<R> = ray.cast();
            for f in Formulation::ALL
                .into_iter()
                .filter(|f| f.kind() == ShapeKind::Triangle)
            {
                let (t_min, t_max) = (R::zero(), R::infinity());
                let kept = Shape::Triangle(tri.clone()).intersect(f, &ray, &t_min, &t_max);
                let made = Shape::Triangle(bare.clone()).intersect(f, &ray, &t_min, &t_max);
                assert_eq!(
                    kept.as_ref().map(hit_bits),
                    made.as_ref().map(hit_bits),
                    "{f} in {}: distance {distance}, query {i}\n kept: {kept:?}\n made: {made:?}",
                    R::NAME
                );
                hits += usize::from(kept.is_some());
            }
        }
    }
    assert!(hits > QUERIES as usize, "too few hits: {hits}");
}

#[test]
fn precomputed_normals_change_nothing_per_precision() {
    for &p in Precision::ALL {
        raycheck::with_real!(p, R => precomputed_normals_change_nothing::<R>());
    }
}

/// The fallback of the watertight test maps alike: `f32 → f64` and `Mp<24> → Mp<53>`, `f64 →
/// Mp<113>` and `Mp<53> → Mp<113>`.
#[test]
fn wide_types_map_alike() {
    const {
        assert!(<f32 as Real>::Wide::MANTISSA_BITS == <Mp<24> as Real>::Wide::MANTISSA_BITS);
        assert!(<f64 as Real>::Wide::MANTISSA_BITS == <Mp<53> as Real>::Wide::MANTISSA_BITS);
    }
    assert_eq!(<<f32 as Real>::Wide as Real>::NAME, "f64");
    assert_eq!(<<Mp<24> as Real>::Wide as Real>::NAME, "mp53");
    assert_eq!(<<f64 as Real>::Wide as Real>::NAME, "mp113");
    // Wide enough that a product of two values is exact, for every rung of the list and the
    // next link of its chain (the compile-time check covers the same; this reads the list).
    for &p in Precision::ALL {
        let (bits, wide, wide2) = raycheck::with_real!(p, R => (
            R::MANTISSA_BITS,
            <<R as Real>::Wide as Real>::MANTISSA_BITS,
            <<<R as Real>::Wide as Real>::Wide as Real>::MANTISSA_BITS,
        ));
        assert!(
            wide >= 2 * bits && wide2 >= 2 * wide,
            "{p}: {bits} → {wide} → {wide2}"
        );
    }
}

/// Every formulation instantiates and runs in the rung: seeded queries of every kind, every hit
/// inside the interval with a finite point and error bound, and most queries hit (the queries
/// aim at the primitive). The smoke test that covers the rungs the heavy suites skip.
fn every_formulation_runs<R: Real>() {
    let mut hits = 0;
    let mut tried = 0;
    for kind in ShapeKind::ALL {
        for i in 0..40 {
            let (shape, ray) = query(kind, 10.0, 11, i);
            let (shape, ray): (Shape<R>, Ray<R>) = (shape.cast(), ray.cast());
            for f in Formulation::ALL.into_iter().filter(|f| f.kind() == kind) {
                tried += 1;
                let Some(h) = shape.intersect(f, &ray, &R::zero(), &R::infinity()) else {
                    continue;
                };
                hits += 1;
                assert!(
                    h.t > R::zero() && h.t.is_finite(),
                    "{f} {}: t = {:?}",
                    R::NAME,
                    h.t
                );
                assert!(
                    h.p.is_finite() && h.p_error.is_finite(),
                    "{f} {}: {h:?}",
                    R::NAME
                );
            }
        }
    }
    assert!(2 * hits > tried, "{}: only {hits} of {tried} hit", R::NAME);
}

per_precision!(; light: every_formulation_runs);

/// Rays that make the watertight edge functions exactly zero (through a vertex, along an axis
/// edge) exercise the wide fallback; it must agree across the pairs too.
#[test]
fn watertight_fallback_is_generic() {
    use raycheck::geometry::Vec3;
    use raycheck::shapes::{Triangle, TriangleMethod};
    let tri = Triangle::new(
        Vec3::from_f64([0.0, 0.0, 0.0]),
        Vec3::from_f64([1.0, 0.0, 0.0]),
        Vec3::from_f64([0.0, 1.0, 0.0]),
    )
    .unwrap();
    let shape = Shape::Triangle(tri);
    let mut n = 0;
    for o in [
        [0.0, 0.0, 1.0],
        [0.5, 0.0, 1.0],
        [0.5, 0.5, 1.0],
        [1.0 / 3.0, 0.1, 2.0],
        [0.3, 0.7, 1.0],
    ] {
        for d in [[0.0, 0.0, -1.0], [0.1, 0.2, -1.0], [1e-3, -1e-3, -3.0]] {
            let ray = Ray::from_f64(o, d);
            n += compare::<f32, Mp<24>>(&shape, &ray, "fallback");
            n += compare::<f64, Mp<53>>(&shape, &ray, "fallback");
        }
        let _ = Formulation::Triangle(TriangleMethod::Watertight);
    }
    assert!(n > 0);
}

/// The robust slab factor is computed generically and is > 1 in every precision. The decimal
/// constant of some watertight-paper ports, `1.0f + 2e-23f`, is exactly 1 in `f32` (and in `f64`,
/// and in `Mp<24>`: the bug is in the constant, not in the arithmetic, so the bit-for-bit sweep
/// cannot see it). This test can.
#[test]
fn robust_factor_is_not_one() {
    assert_eq!(
        1.0f32 + 2e-23f32,
        1.0f32,
        "the port bug: 2e-23 vanishes next to 1 in f32"
    );
    assert!(robust_far_scale::<f32>() > 1.0);
    assert!(robust_far_scale::<f64>() > 1.0);
    assert!(robust_far_scale::<Mp<24>>() > Mp::<24>::one());
    assert!(robust_far_scale::<Mp<256>>() > Mp::<256>::one());
    assert!(robust_far_scale::<Mp<1024>>() > Mp::<1024>::one());
    assert_eq!(
        robust_far_scale::<f32>().to_bits(),
        robust_far_scale::<Mp<24>>().to_f32().to_bits()
    );
}

/// The names of `names` that `text` does not mention in backticks (`` `triangle/watertight` ``).
fn unmentioned(text: &str, names: &[String]) -> Vec<String> {
    names
        .iter()
        .filter(|n| !text.contains(&format!("`{n}`")))
        .cloned()
        .collect()
}

/// The README and the scene-format doc copy the formulation names for readers; this keeps the
/// copies equal to the one source (the method enums), and fails on a copy that lacks one. (The
/// MPFR widths are not copied: the README points to the list and to `--help`.)
#[test]
fn docs_list_every_formulation() {
    let root = env!("CARGO_MANIFEST_DIR");
    let names: Vec<String> = Formulation::ALL
        .iter()
        .map(|f| f.name().to_string())
        .collect();
    for doc in ["README.md", "docs/scene-format.md"] {
        let text = std::fs::read_to_string(format!("{root}/{doc}")).unwrap();
        let text = text.split_whitespace().collect::<Vec<_>>().join(" ");
        assert_eq!(unmentioned(&text, &names), Vec::<String>::new(), "{doc}");
    }
    // The check itself: a copy without the two box formulations is caught.
    let broken = names[..names.len() - 2]
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<String>();
    assert_eq!(
        unmentioned(&broken, &names),
        names[names.len() - 2..].to_vec()
    );
}
