//! NaN, infinities and zero vectors never panic and give the documented answer: no hit.

#[macro_use]
mod support;

use raycheck::geometry::{Ray, Vec3};
use raycheck::oracle::exact_hit;
use raycheck::real::Real;
use raycheck::shapes::{
    Aabb, Disc, Formulation, Plane, Shape, ShapeError, ShapeKind, Sphere, Triangle,
};
use support::query;

fn bad_values<R: Real>() -> Vec<R> {
    vec![R::zero() / R::zero(), R::infinity(), -R::infinity()]
}

/// Every formulation on rays with a NaN/∞ component or a zero direction: `None`, and the
/// oracle agrees.
fn invalid_rays_never_hit<R: Real>() {
    for kind in ShapeKind::ALL {
        let (shape, ray) = query(kind, 1.0, 3, 0);
        let shape: Shape<R> = shape.cast();
        let ray: Ray<R> = ray.cast();
        let mut rays = vec![Ray::new(ray.o.clone(), Vec3::zero())];
        for bad in bad_values::<R>() {
            for i in 0..3 {
                let mut o = ray.o.clone();
                let mut d = ray.d.clone();
                match i {
                    0 => o.x = bad.clone(),
                    1 => d.y = bad.clone(),
                    _ => {
                        o.z = bad.clone();
                        d.z = bad.clone();
                    }
                }
                rays.push(Ray::new(o, d));
            }
        }
        for r in &rays {
            assert!(exact_hit(&shape, r, &R::zero(), &R::infinity()).is_none());
            for f in Formulation::ALL.into_iter().filter(|f| f.kind() == kind) {
                assert_eq!(
                    shape.intersect(f, r, &R::zero(), &R::infinity()),
                    None,
                    "{f} on {r:?}"
                );
            }
        }
    }
}

/// A NaN `t_min` or `t_max` admits no `t`: no hit, no panic.
fn nan_range_never_hits<R: Real>() {
    let nan = R::zero() / R::zero();
    for kind in ShapeKind::ALL {
        let (shape, ray) = query(kind, 1.0, 3, 1);
        let shape: Shape<R> = shape.cast();
        let ray: Ray<R> = ray.cast();
        for f in Formulation::ALL.into_iter().filter(|f| f.kind() == kind) {
            assert_eq!(shape.intersect(f, &ray, &nan, &R::infinity()), None, "{f}");
            assert_eq!(shape.intersect(f, &ray, &R::zero(), &nan), None, "{f}");
        }
    }
}

/// Constructors reject bad parameters with an error naming the field.
fn constructors_reject_bad_input<R: Real>() {
    let nan = R::zero() / R::zero();
    let zero = Vec3::<R>::zero();
    let p = Vec3::<R>::from_f64([1.0, 2.0, 3.0]);
    assert_eq!(
        Sphere::new(p.clone(), R::zero()).unwrap_err(),
        ShapeError::NotPositive { field: "radius" }
    );
    assert_eq!(
        Sphere::new(p.clone(), nan.clone()).unwrap_err(),
        ShapeError::NotFinite { field: "radius" }
    );
    assert_eq!(
        Plane::new(&p, &zero).unwrap_err(),
        ShapeError::ZeroVector { field: "normal" }
    );
    assert!(matches!(
        Disc::new(p.clone(), &Vec3::from_f64([0.0, 0.0, 1.0]), -R::one()),
        Err(ShapeError::NotPositive { .. })
    ));
    assert_eq!(
        Triangle::new(p.clone(), p.clone(), Vec3::from_f64([0.0, 0.0, 0.0])).unwrap_err(),
        ShapeError::Degenerate
    );
    assert_eq!(
        Triangle::new(
            Vec3::<R>::from_f64([0.0, 0.0, 0.0]),
            Vec3::from_f64([1.0, 1.0, 1.0]),
            Vec3::from_f64([2.0, 2.0, 2.0])
        )
        .unwrap_err(),
        ShapeError::Degenerate,
        "collinear"
    );
    assert_eq!(
        Aabb::new(
            Vec3::<R>::from_f64([0.0, 1.0, 0.0]),
            Vec3::from_f64([1.0, 0.0, 1.0])
        )
        .unwrap_err(),
        ShapeError::InvertedBox { axis: 1 }
    );
    let mut bad = p.clone();
    bad.y = R::infinity();
    assert!(matches!(
        Sphere::new(bad, R::one()),
        Err(ShapeError::NotFinite { field: "center" })
    ));
}

per_precision!(
    invalid_rays_never_hit,
    nan_range_never_hits,
    constructors_reject_bad_input
);
