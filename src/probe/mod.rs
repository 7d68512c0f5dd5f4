//! Precision experiments: random queries, and each formulation's error against the oracle.
//!
//! A *query* is a primitive and a ray in `f64` (as a scene file gives them). Each precision runs
//! the query as it represents it: `f32` rounds the primitive and the ray to `f32` (and the oracle
//! answers for that rounded query), while `f64` and every MPFR width take the `f64` values exactly.
//! The error of a formulation is then the difference between what it computes and the oracle's
//! exact answer for the very same inputs.

pub mod experiments;
pub mod survey;
pub mod table;

use rand::Rng;

use crate::geometry::{Ray, Vec3};
use crate::shapes::{Aabb, Disc, Plane, Quadric, Shape, ShapeKind, Sphere, Triangle};

/// A uniformly random unit vector.
pub fn random_unit(rng: &mut impl Rng) -> [f64; 3] {
    loop {
        let v = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ];
        let l2: f64 = v.iter().map(|x| x * x).sum();
        if l2 > 1e-6 && l2 <= 1.0 {
            let l = l2.sqrt();
            return [v[0] / l, v[1] / l, v[2] / l];
        }
    }
}

/// A uniformly random point in the unit ball.
pub fn random_in_ball(rng: &mut impl Rng) -> [f64; 3] {
    loop {
        let v: [f64; 3] = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ];
        if v.iter().map(|x| x * x).sum::<f64>() <= 1.0 {
            return v;
        }
    }
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The hard triangle cases of the survey and the suites (issue 10): where the watertight test's
/// sheared `T/det` cancels and a `t` from the supporting plane does not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TriangleCase {
    /// Triangles 10²–10⁴ units across near the origin, rays from 1–10 units above them.
    Large,
    /// Large floors and walls (normal along a coordinate axis) seen from 10⁻³–10⁻¹ above at
    /// grazing angles (a floor seen from eye level).
    Grazed,
    /// Grazed large floors and walls 10⁵ from the origin.
    Far,
}

impl TriangleCase {
    /// Every case, in table order.
    pub const ALL: [TriangleCase; 3] =
        [TriangleCase::Large, TriangleCase::Grazed, TriangleCase::Far];

    /// The name in tables.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            TriangleCase::Large => "large",
            TriangleCase::Grazed => "grazed",
            TriangleCase::Far => "far",
        }
    }

    /// Distance of the triangles from the origin.
    #[must_use]
    pub fn distance(self) -> f64 {
        match self {
            TriangleCase::Large | TriangleCase::Grazed => 0.0,
            TriangleCase::Far => 1e5,
        }
    }
}

/// A query of the [`TriangleCase`] `case`: a triangle of size `L = 10^U(2, 4)` in a random plane
/// (`Large`) or an axis plane (the grazed cases), and a ray from a point at height `h` above a
/// point near its centre (`h = 10^U(0, 1)` for `Large`, `10^U(−3, −1)` otherwise) aimed at a point
/// of the plane `10^U(−3, −0.5)·L` away (a few per cent outside the triangle).
pub fn triangle_case_query(case: TriangleCase, rng: &mut impl Rng) -> (Shape<f64>, Ray<f64>) {
    let centre = scale(random_unit(rng), case.distance());
    loop {
        let size = 10f64.powf(rng.random_range(2.0..4.0));
        // The plane: any orientation for `Large`; a floor or wall (normal along a coordinate
        // axis, any rotation within the plane) for the grazed cases, as scenes have them — a
        // tilted plane seen at 10⁻⁷ radians is ill-conditioned for every formulation.
        let n = match case {
            TriangleCase::Large => random_unit(rng),
            _ => {
                let mut n = [0.0; 3];
                n[rng.random_range(0..3)] = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                n
            }
        };
        // An orthonormal frame (u, w) of the plane.
        let mut u = cross(n, random_unit(rng));
        let lu = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        if lu < 1e-3 {
            continue;
        }
        u = scale(u, 1.0 / lu);
        let w = cross(n, u);
        let at = |a: f64, b: f64| add(centre, add(scale(u, a * size), scale(w, b * size)));
        let v = [at(-0.5, -0.4), at(0.6, -0.5), at(0.0, 0.6)];
        let Ok(tri) = Triangle::new(
            Vec3::from_f64(v[0]),
            Vec3::from_f64(v[1]),
            Vec3::from_f64(v[2]),
        ) else {
            continue;
        };
        let h = match case {
            TriangleCase::Large => 10f64.powf(rng.random_range(0.0..1.0)),
            _ => 10f64.powf(rng.random_range(-3.0..-1.0)),
        };
        // The eye above a point near the centre; the target on the plane at 10^U(−3, −0.5)·L
        // from the point below the eye, mostly inside the triangle: hits much nearer than the
        // far vertices, where a t summed from the vertices' depths cancels.
        let eye_on_plane = at(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1));
        let eye = add(eye_on_plane, scale(n, h));
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let dist = size * 10f64.powf(rng.random_range(-3.0..-0.5));
        let target = add(
            eye_on_plane,
            add(scale(u, dist * phi.cos()), scale(w, dist * phi.sin())),
        );
        let d = sub(target, eye);
        if d.iter().all(|c| *c == 0.0) {
            continue;
        }
        break (Shape::Triangle(tri), Ray::from_f64(eye, d));
    }
}

/// A random unit-scale primitive of `kind` centred near `offset`, and a ray from a random
/// direction aimed at a random point of it (or slightly beside it: about 10–20 % miss).
pub fn random_query(
    kind: ShapeKind,
    offset: [f64; 3],
    rng: &mut impl Rng,
) -> (Shape<f64>, Ray<f64>) {
    let center = add(offset, random_in_ball(rng));
    let (shape, target) = match kind {
        ShapeKind::Sphere => {
            let r = rng.random_range(0.2..1.5);
            let target = add(center, scale(random_in_ball(rng), 1.1 * r));
            (
                Shape::Sphere(Sphere::new(Vec3::from_f64(center), r).expect("valid sphere")),
                target,
            )
        }
        ShapeKind::Plane => {
            let n = random_unit(rng);
            let t1 = cross(n, random_unit(rng));
            let target = add(center, scale(t1, rng.random_range(-3.0..3.0)));
            let plane = Plane::new(&Vec3::from_f64(center), &Vec3::from_f64(n)).expect("plane");
            (Shape::Plane(plane), target)
        }
        ShapeKind::Disc => {
            let n = random_unit(rng);
            let r = rng.random_range(0.2..1.5);
            let t1 = cross(n, random_unit(rng));
            let l = (t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]).sqrt();
            let target = add(center, scale(t1, 1.1 * r * rng.random_range(0.0..1.0) / l));
            let disc = Disc::new(Vec3::from_f64(center), &Vec3::from_f64(n), r).expect("disc");
            (Shape::Disc(disc), target)
        }
        ShapeKind::Triangle => loop {
            let v: [[f64; 3]; 3] = std::array::from_fn(|_| add(center, random_in_ball(rng)));
            let Ok(tri) = Triangle::new(
                Vec3::from_f64(v[0]),
                Vec3::from_f64(v[1]),
                Vec3::from_f64(v[2]),
            ) else {
                continue;
            };
            let b1: f64 = rng.random_range(-0.1..1.1);
            let b2 = rng.random_range(-0.1..1.1 - b1.max(0.0));
            let target = add(
                v[0],
                add(scale(sub(v[1], v[0]), b1), scale(sub(v[2], v[0]), b2)),
            );
            break (Shape::Triangle(tri), target);
        },
        ShapeKind::Quadric => {
            // An ellipsoid, elliptic cylinder or one-sheet hyperboloid with random small cross
            // terms, written about its centre: Q(x) = q(x − c) − 1 (the scene format's `origin`).
            // The world-space formulation expands it about the world origin itself.
            let family = rng.random_range(0..3);
            let mut a = [
                rng.random_range(0.5..2.0),
                rng.random_range(0.5..2.0),
                rng.random_range(0.5..2.0),
            ];
            match family {
                1 => a[1] = 0.0,
                2 => a[2] = -a[2],
                _ => {}
            }
            let cross_terms = [
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
            ];
            let [d, e, f] = cross_terms;
            let coef = [a[0], a[1], a[2], d, e, f, 0.0, 0.0, 0.0, -1.0];
            let half = 1.6;
            let bounds = Aabb::new(
                Vec3::from_f64(sub(center, [half; 3])),
                Vec3::from_f64(add(center, [half; 3])),
            )
            .expect("box");
            let target = add(center, scale(random_in_ball(rng), 1.2));
            (
                Shape::Quadric(
                    Quadric::with_origin(coef, Vec3::from_f64(center), bounds).expect("quadric"),
                ),
                target,
            )
        }
        ShapeKind::Box => {
            let h = [
                rng.random_range(0.2..1.2),
                rng.random_range(0.2..1.2),
                rng.random_range(0.2..1.2),
            ];
            let b = Aabb::new(
                Vec3::from_f64(sub(center, h)),
                Vec3::from_f64(add(center, h)),
            )
            .expect("box");
            let j = random_in_ball(rng);
            let target = add(
                center,
                [1.2 * h[0] * j[0], 1.2 * h[1] * j[1], 1.2 * h[2] * j[2]],
            );
            (Shape::Box(b), target)
        }
    };
    let dir = random_unit(rng);
    let dist = rng.random_range(2.0..10.0);
    let origin = add(target, scale(dir, dist));
    // Direction towards the target, of random length (formulations must not assume |d| = 1).
    let d = scale(sub(target, origin), rng.random_range(0.5..2.0) / dist);
    (shape, Ray::from_f64(origin, d))
}
