//! Known-answer cases for every formulation, written once and run in every precision.

#[macro_use]
mod support;

use raycheck::geometry::{Ray, Vec3};
use raycheck::real::Real;
use raycheck::shapes::{
    Aabb, BoxMethod, Disc, Formulation, Plane, Quadric, Shape, Sphere, SphereMethod, Triangle,
    TriangleMethod,
};
use support::close_ulps;

fn v<R: Real>(x: f64, y: f64, z: f64) -> Vec3<R> {
    Vec3::from_f64([x, y, z])
}
fn ray<R: Real>(o: [f64; 3], d: [f64; 3]) -> Ray<R> {
    Ray::from_f64(o, d)
}

/// Asserts that every formulation of the shape's kind gives `expected` (a `t` and a normal) or a
/// miss, within a few ulps.
fn check<R: Real>(
    shape: &Shape<R>,
    r: &Ray<R>,
    t_range: (f64, f64),
    expected: Option<(f64, [f64; 3])>,
    what: &str,
) {
    let (t_min, t_max) = (R::lit(t_range.0), R::lit(t_range.1));
    for f in Formulation::ALL
        .into_iter()
        .filter(|f| f.kind() == shape.kind())
    {
        let hit = shape.intersect(f, r, &t_min, &t_max);
        match (&hit, expected) {
            (None, None) => {}
            (Some(h), Some((t, n))) => {
                assert!(
                    close_ulps(&h.t, &R::lit(t), 4.0),
                    "{what}, {f} in {}: t = {:?}, expected {t}",
                    R::NAME,
                    h.t
                );
                let nn = v::<R>(n[0], n[1], n[2]);
                for i in 0..3 {
                    assert!(
                        (h.n[i].clone() - &nn[i]).abs() <= R::lit(1e-6),
                        "{what}, {f} in {}: normal {:?}, expected {n:?}",
                        R::NAME,
                        h.n
                    );
                }
                // The hit point lies on the ray at t (to rounding) and within its bound of itself.
                let p = r.at(&h.t);
                for i in 0..3 {
                    assert!(
                        (p[i].clone() - &h.p[i]).abs() <= R::lit(1e-5),
                        "{what}, {f}: point {:?} vs ray point {:?}",
                        h.p,
                        p
                    );
                    assert!(h.p_error[i] >= R::zero(), "{what}, {f}: negative bound");
                }
            }
            _ => panic!(
                "{what}, {f} in {}: got {hit:?}, expected {expected:?}",
                R::NAME
            ),
        }
    }
}

const ALL_T: (f64, f64) = (0.0, f64::INFINITY);

fn sphere_cases<R: Real>() {
    let s = Shape::Sphere(Sphere::new(v(0.0, 0.0, 0.0), R::lit(1.0)).unwrap());
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
        ALL_T,
        Some((4.0, [0.0, 0.0, -1.0])),
        "front",
    );
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 2.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, -1.0])),
        "unnormalised d",
    );
    check(
        &s,
        &ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((1.0, [1.0, 0.0, 0.0])),
        "from inside",
    );
    check(
        &s,
        &ray([0.0, 0.0, 5.0], [0.0, 0.0, 1.0]),
        ALL_T,
        None,
        "behind",
    );
    check(
        &s,
        &ray([0.0, 2.0, -5.0], [0.0, 0.0, 1.0]),
        ALL_T,
        None,
        "beside",
    );
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
        (0.0, 3.0),
        None,
        "t_max before the sphere",
    );
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
        (4.5, 10.0),
        Some((6.0, [0.0, 0.0, 1.0])),
        "t_min past the near root",
    );
    check(
        &s,
        &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]),
        (4.0, 10.0),
        Some((6.0, [0.0, 0.0, 1.0])),
        "open interval excludes t_min",
    );
    let off = Shape::Sphere(Sphere::new(v(10.0, -3.0, 2.5), R::lit(0.5)).unwrap());
    check(
        &off,
        &ray([10.0, -3.0, 10.0], [0.0, 0.0, -0.5]),
        ALL_T,
        Some((14.0, [0.0, 0.0, 1.0])),
        "offset sphere",
    );
    for m in [
        SphereMethod::Algebraic,
        SphereMethod::Geometric,
        SphereMethod::Haines,
    ] {
        assert!(Formulation::ALL.contains(&Formulation::Sphere(m)));
    }
}

fn plane_cases<R: Real>() {
    let p = Shape::Plane(Plane::new(&v::<R>(0.0, 1.0, 0.0), &v(0.0, 2.0, 0.0)).unwrap());
    check(
        &p,
        &ray([0.0, 3.0, 0.0], [1.0, -1.0, 0.0]),
        ALL_T,
        Some((2.0, [0.0, 1.0, 0.0])),
        "oblique",
    );
    check(
        &p,
        &ray([0.0, -3.0, 0.0], [0.0, 1.0, 0.0]),
        ALL_T,
        Some((4.0, [0.0, 1.0, 0.0])),
        "from below",
    );
    check(
        &p,
        &ray([0.0, 3.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "parallel",
    );
    check(
        &p,
        &ray([0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "in the plane",
    );
    check(
        &p,
        &ray([0.0, 3.0, 0.0], [0.0, 1.0, 0.0]),
        ALL_T,
        None,
        "away",
    );
}

fn disc_cases<R: Real>() {
    let d = Shape::Disc(Disc::new(v(0.0, 0.0, 0.0), &v(0.0, 0.0, 1.0), R::lit(1.0)).unwrap());
    check(
        &d,
        &ray([0.5, 0.0, 2.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "inside",
    );
    check(
        &d,
        &ray([1.0, 0.0, 2.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "on the rim",
    );
    check(
        &d,
        &ray([1.5, 0.0, 2.0], [0.0, 0.0, -1.0]),
        ALL_T,
        None,
        "outside the rim",
    );
    check(
        &d,
        &ray([0.0, 0.0, 2.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "parallel",
    );
}

fn triangle_cases<R: Real>() {
    let t = Shape::Triangle(
        Triangle::new(v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)).unwrap(),
    );
    check(
        &t,
        &ray([0.25, 0.25, 1.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((1.0, [0.0, 0.0, 1.0])),
        "interior",
    );
    check(
        &t,
        &ray([0.25, 0.25, -2.0], [0.0, 0.0, 1.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "back side",
    );
    check(
        &t,
        &ray([0.75, 0.75, 1.0], [0.0, 0.0, -1.0]),
        ALL_T,
        None,
        "outside the hypotenuse",
    );
    check(
        &t,
        &ray([0.25, 0.25, 1.0], [0.0, 0.0, 1.0]),
        ALL_T,
        None,
        "behind",
    );
    check(
        &t,
        &ray([0.25, 0.25, 1.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "parallel",
    );
    check(
        &t,
        &ray([0.5, 0.5, 1.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((1.0, [0.0, 0.0, 1.0])),
        "on the hypotenuse",
    );
    check(
        &t,
        &ray([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((1.0, [0.0, 0.0, 1.0])),
        "on a vertex",
    );
    // Barycentrics of the interior case: (0.5, 0.25, 0.25).
    let r = ray::<R>([0.25, 0.25, 1.0], [0.0, 0.0, -1.0]);
    for m in [
        TriangleMethod::PlaneBased,
        TriangleMethod::EdgeBased,
        TriangleMethod::MollerTrumbore,
        TriangleMethod::Watertight,
    ] {
        let h = t
            .intersect(Formulation::Triangle(m), &r, &R::zero(), &R::infinity())
            .unwrap();
        let b = h.bary.unwrap();
        for (bi, want) in b.iter().zip([0.5, 0.25, 0.25]) {
            assert!(close_ulps(bi, &R::lit(want), 4.0), "{m:?}: bary {b:?}");
        }
    }
}

fn quadric_cases<R: Real>() {
    let bounds =
        |min: [f64; 3], max: [f64; 3]| Aabb::new(Vec3::from_f64(min), Vec3::from_f64(max)).unwrap();
    let k = |c: [f64; 10]| c.map(R::lit);
    // Cylinder x² + z² = 1 along y, clipped to |y| ≤ 1.
    let cyl = Shape::Quadric(
        Quadric::new(
            k([1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]),
            bounds([-2.0, -1.0, -2.0], [2.0, 1.0, 2.0]),
        )
        .unwrap(),
    );
    check(
        &cyl,
        &ray([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "cylinder front",
    );
    check(
        &cyl,
        &ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((1.0, [1.0, 0.0, 0.0])),
        "cylinder from inside",
    );
    check(
        &cyl,
        &ray([-3.0, 2.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "above the clip box",
    );
    check(
        &cyl,
        &ray([0.0, 5.0, 0.0], [0.0, -1.0, 0.0]),
        ALL_T,
        None,
        "down the axis",
    );
    // Unit sphere as a quadric, clipped to x ≥ 0: the near root is clipped, the far one wins.
    let half = Shape::Quadric(
        Quadric::new(
            k([1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]),
            bounds([0.0, -2.0, -2.0], [2.0, 2.0, 2.0]),
        )
        .unwrap(),
    );
    check(
        &half,
        &ray([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((4.0, [1.0, 0.0, 0.0])),
        "clipped near root",
    );
    // A plane as a degenerate quadric (a = 0 along every ray): z − 1 = 0.
    let plane = Shape::Quadric(
        Quadric::new(
            k([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, -1.0]),
            bounds([-5.0, -5.0, -5.0], [5.0, 5.0, 5.0]),
        )
        .unwrap(),
    );
    check(
        &plane,
        &ray([0.0, 0.0, 3.0], [0.0, 0.0, -1.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "linear quadric",
    );
}

fn box_cases<R: Real>() {
    let b = Shape::Box(Aabb::new(v::<R>(-1.0, -1.0, -1.0), v(1.0, 1.0, 1.0)).unwrap());
    check(
        &b,
        &ray([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "front face",
    );
    check(
        &b,
        &ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((1.0, [1.0, 0.0, 0.0])),
        "from inside",
    );
    check(
        &b,
        &ray([0.0, 0.0, 5.0], [0.0, 0.0, -2.0]),
        ALL_T,
        Some((2.0, [0.0, 0.0, 1.0])),
        "top, unnormalised",
    );
    check(
        &b,
        &ray([-3.0, 2.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "beside",
    );
    check(
        &b,
        &ray([-3.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        ALL_T,
        None,
        "away",
    );
    // IEEE zero components with the origin exactly on a slab plane: inside, for +0 and −0 alike.
    check(
        &b,
        &ray([-3.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "on the y = max plane, d_y = +0",
    );
    check(
        &b,
        &ray([-3.0, 1.0, 0.0], [1.0, -0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "on the y = max plane, d_y = −0",
    );
    check(
        &b,
        &ray([-3.0, -1.0, -1.0], [1.0, -0.0, 0.0]),
        ALL_T,
        Some((2.0, [-1.0, 0.0, 0.0])),
        "along an edge",
    );
    for m in [BoxMethod::Slabs, BoxMethod::RobustSlabs] {
        assert!(Formulation::ALL.contains(&Formulation::Box(m)));
    }
}

per_precision!(
    sphere_cases,
    plane_cases,
    disc_cases,
    triangle_cases,
    quadric_cases,
    box_cases
);
