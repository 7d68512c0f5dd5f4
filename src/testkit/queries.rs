//! The one seeded query generator: every random primitive-and-ray the probe, the ULP table and
//! the tests draw comes from here.
//!
//! A *query* is a primitive and a ray in `f64` (as a scene file gives them). A [`Family`] says
//! what kind of query (a unit-size primitive of a [`ShapeKind`] at a magnitude, a ray meeting one
//! at a chosen grazing angle, or a hard [`TriangleCase`]), and query `i` of a family under a seed
//! is drawn from its own generator,
//! seeded by the one rule [`query_seed`], so a sequence is the same whatever the thread count and
//! whichever front end asks for it.

use glam::DVec3;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::geometry::{Ray, Vec3};
use crate::shapes::{Aabb, Disc, Plane, Quadric, Shape, ShapeKind, Sphere, Triangle};

/// A uniformly random unit vector (rejection sampling in the unit ball, then normalised).
pub fn random_unit(rng: &mut impl Rng) -> [f64; 3] {
    loop {
        let v = [
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        ];
        let l2: f64 = v.iter().map(|x| x * x).sum();
        // Rejected near the centre too, where normalising would magnify the draw's rounding.
        if l2 > 1e-6 && l2 <= 1.0 {
            let l = l2.sqrt();
            return [v[0] / l, v[1] / l, v[2] / l];
        }
    }
}

/// A uniformly random point in the unit ball (rejection sampling in the cube).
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

/// A log-uniform magnitude `10^U(lo, hi)` (pbrt's `10^U(−8, 8)` style).
pub fn log_uniform(rng: &mut impl Rng, lo: f64, hi: f64) -> f64 {
    libm::pow(10.0, rng.random_range(lo..hi))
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

/// A family of queries: what [`Family::query`] draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Family {
    /// [`random_query`]: a unit-size primitive of `kind` at a random point `magnitude` from the
    /// origin (about 80 % hit).
    Random {
        /// The primitive.
        kind: ShapeKind,
        /// Distance of the primitive from the origin.
        magnitude: f64,
    },
    /// [`grazing_query`]: a unit-size primitive of `kind` at a random point
    /// [`GRAZING_DISTANCE`] from the origin, and a ray that meets it at a chosen point under the
    /// angle `angle` (radians, in `(0, π/2]`) between the ray and the surface's tangent plane
    /// there (every query hits, in exact arithmetic on the `f64` values).
    Grazing {
        /// The primitive.
        kind: ShapeKind,
        /// Angle between the ray and the tangent plane at the aimed point, in radians.
        angle: f64,
    },
    /// [`triangle_case_query`]: a hard triangle case (at the case's own distance).
    Case(TriangleCase),
}

/// Distance from the origin of the primitives of [`Family::Grazing`] (that of the `10⁰` column of
/// the random family, so the two compare).
pub const GRAZING_DISTANCE: f64 = 1.0;

impl Family {
    /// The kind of primitive the family draws.
    #[must_use]
    pub fn kind(self) -> ShapeKind {
        match self {
            Family::Random { kind, .. } | Family::Grazing { kind, .. } => kind,
            Family::Case(_) => ShapeKind::Triangle,
        }
    }

    /// The name in tables: `random`, `grazing` or the case's name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Family::Random { .. } => "random",
            Family::Grazing { .. } => "grazing",
            Family::Case(c) => c.name(),
        }
    }

    /// Distance of the primitives from the origin.
    #[must_use]
    pub fn distance(self) -> f64 {
        match self {
            Family::Random { magnitude, .. } => magnitude,
            Family::Grazing { .. } => GRAZING_DISTANCE,
            Family::Case(c) => c.distance(),
        }
    }

    /// The family's tag in [`query_seed`]: the shape kind's index for random queries (so the
    /// same seed draws the same primitives at every magnitude, shifted), `0x10 +` the case's
    /// index for triangle cases (apart from every kind), `0x20 +` the kind's index for grazing
    /// queries (the same primitives and aimed points at every angle).
    fn tag(self) -> u64 {
        match self {
            Family::Random { kind, .. } => kind as u64,
            Family::Case(c) => 0x10 + c as u64,
            Family::Grazing { kind, .. } => 0x20 + kind as u64,
        }
    }

    /// Query `i` of the family under `seed`, drawn from a generator seeded by [`query_seed`].
    #[must_use]
    pub fn query(self, seed: u64, i: u64) -> (Shape<f64>, Ray<f64>) {
        let mut rng = SmallRng::seed_from_u64(query_seed(seed, self, i));
        match self {
            Family::Random { kind, magnitude } => {
                // The primitive sits at a random point at distance `magnitude`.
                let dir = random_unit(&mut rng);
                random_query(kind, dir.map(|c| c * magnitude), &mut rng)
            }
            Family::Grazing { kind, angle } => {
                let dir = random_unit(&mut rng);
                grazing_query(kind, dir.map(|c| c * GRAZING_DISTANCE), angle, &mut rng)
            }
            Family::Case(case) => triangle_case_query(case, &mut rng),
        }
    }
}

/// The seed of query `i` of `family` under `seed`: the one seeding rule of every query sequence.
/// The family's tag sits in the top byte; `i` is spread by the golden-ratio constant so that
/// neighbouring indices give unrelated generator states.
#[must_use]
pub fn query_seed(seed: u64, family: Family, i: u64) -> u64 {
    seed ^ (family.tag() << 56) ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// The `i`-th random query of `kind` at `magnitude` from the origin under `seed`
/// ([`Family::Random`]).
#[must_use]
pub fn query(kind: ShapeKind, magnitude: f64, seed: u64, i: u64) -> (Shape<f64>, Ray<f64>) {
    Family::Random { kind, magnitude }.query(seed, i)
}

/// `Vec3::from_f64`, short.
fn v3(a: [f64; 3]) -> Vec3<f64> {
    Vec3::from_f64(a)
}

/// A query of the [`TriangleCase`] `case`: a triangle of size `L = 10^U(2, 4)` in a random plane
/// (`Large`) or an axis plane (the grazed cases), and a ray from a point at height `h` above a
/// point near its centre (`h = 10^U(0, 1)` for `Large`, `10^U(−3, −1)` otherwise) aimed at a point
/// of the plane `10^U(−3, −0.5)·L` away (a few per cent outside the triangle).
pub fn triangle_case_query(case: TriangleCase, rng: &mut impl Rng) -> (Shape<f64>, Ray<f64>) {
    let centre = v3(random_unit(rng)).scale(&case.distance());
    loop {
        let size = log_uniform(rng, 2.0, 4.0);
        // The plane: any orientation for `Large`; a floor or wall (normal along a coordinate
        // axis, any rotation within the plane) for the grazed cases, as scenes have them — a
        // tilted plane seen at 10⁻⁷ radians is ill-conditioned for every formulation.
        let n = match case {
            TriangleCase::Large => v3(random_unit(rng)),
            _ => {
                let mut n = [0.0; 3];
                n[rng.random_range(0..3)] = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                v3(n)
            }
        };
        // An orthonormal frame (u, w) of the plane; the plain cross product (three roundings per
        // component) is enough for a frame, and the sequence was drawn with it.
        let u = n.cross_naive(&v3(random_unit(rng)));
        let lu = u.length();
        if lu < 1e-3 {
            continue;
        }
        let u = u.scale(&(1.0 / lu));
        let w = n.cross_naive(&u);
        let at = |a: f64, b: f64| &centre + &(&u.scale(&(a * size)) + &w.scale(&(b * size)));
        let Ok(tri) = Triangle::new(at(-0.5, -0.4), at(0.6, -0.5), at(0.0, 0.6)) else {
            continue;
        };
        let h = match case {
            TriangleCase::Large => log_uniform(rng, 0.0, 1.0),
            _ => log_uniform(rng, -3.0, -1.0),
        };
        // The eye above a point near the centre; the target on the plane at 10^U(−3, −0.5)·L
        // from the point below the eye, mostly inside the triangle: hits much nearer than the
        // far vertices, where a t summed from the vertices' depths cancels.
        let eye_on_plane = at(rng.random_range(-0.1..0.1), rng.random_range(-0.1..0.1));
        let eye = &eye_on_plane + &n.scale(&h);
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let dist = size * log_uniform(rng, -3.0, -0.5);
        let target = &eye_on_plane
            + &(&u.scale(&(dist * libm::cos(phi))) + &w.scale(&(dist * libm::sin(phi))));
        let d = &target - &eye;
        if d.is_zero() {
            continue;
        }
        break (Shape::Triangle(tri), Ray::new(eye, d));
    }
}

/// A random unit-scale primitive of `kind` centred near `offset`, and a ray from a random
/// direction aimed at a random point of it (or slightly beside it: about 10–20 % miss).
pub fn random_query(
    kind: ShapeKind,
    offset: [f64; 3],
    rng: &mut impl Rng,
) -> (Shape<f64>, Ray<f64>) {
    let center = &v3(offset) + &v3(random_in_ball(rng));
    let (shape, target) = match kind {
        ShapeKind::Sphere => {
            let r = rng.random_range(0.2..1.5);
            let target = &center + &v3(random_in_ball(rng)).scale(&(1.1 * r));
            let sphere = Sphere::new(center, r).expect("valid sphere");
            (Shape::Sphere(sphere), target)
        }
        ShapeKind::Plane => {
            let n = v3(random_unit(rng));
            let t1 = n.cross_naive(&v3(random_unit(rng)));
            let target = &center + &t1.scale(&rng.random_range(-3.0..3.0));
            let plane = Plane::new(&center, &n).expect("plane");
            (Shape::Plane(plane), target)
        }
        ShapeKind::Disc => {
            let n = v3(random_unit(rng));
            let r = rng.random_range(0.2..1.5);
            let t1 = n.cross_naive(&v3(random_unit(rng)));
            let l = t1.length();
            let target = &center + &t1.scale(&(1.1 * r * rng.random_range(0.0..1.0) / l));
            let disc = Disc::new(center, &n, r).expect("disc");
            (Shape::Disc(disc), target)
        }
        ShapeKind::Triangle => loop {
            let v: [Vec3<f64>; 3] = std::array::from_fn(|_| &center + &v3(random_in_ball(rng)));
            let Ok(tri) = Triangle::new(v[0].clone(), v[1].clone(), v[2].clone()) else {
                continue;
            };
            let b1: f64 = rng.random_range(-0.1..1.1);
            let b2 = rng.random_range(-0.1..1.1 - b1.max(0.0));
            let target = &v[0] + &(&(&v[1] - &v[0]).scale(&b1) + &(&v[2] - &v[0]).scale(&b2));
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
            let [d, e, f] = [
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
                rng.random_range(-0.3..0.3),
            ];
            let coef = [a[0], a[1], a[2], d, e, f, 0.0, 0.0, 0.0, -1.0];
            let half = v3([1.6; 3]);
            let bounds = Aabb::new(&center - &half, &center + &half).expect("box");
            let target = &center + &v3(random_in_ball(rng)).scale(&1.2);
            let quadric = Quadric::with_origin(coef, center, bounds).expect("quadric");
            (Shape::Quadric(Box::new(quadric)), target)
        }
        ShapeKind::Box => {
            let h = v3([
                rng.random_range(0.2..1.2),
                rng.random_range(0.2..1.2),
                rng.random_range(0.2..1.2),
            ]);
            let b = Aabb::new(&center - &h, &center + &h).expect("box");
            let j = random_in_ball(rng);
            let target = &center + &v3([1.2 * h.x * j[0], 1.2 * h.y * j[1], 1.2 * h.z * j[2]]);
            (Shape::Box(b), target)
        }
    };
    let dir = v3(random_unit(rng));
    let dist = rng.random_range(2.0..10.0);
    let origin = &target + &dir.scale(&dist);
    // Direction towards the target, of random length (formulations must not assume |d| = 1).
    let d = (&target - &origin).scale(&(rng.random_range(0.5..2.0) / dist));
    (shape, Ray::new(origin, d))
}

/// `glam::DVec3` from an array, short.
fn dv(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

/// The second-order part `xᵀAx` of the quadric coefficients `[A..J]` at `x`
/// (`A x² + B y² + C z² + D xy + E xz + F yz`).
fn quadratic_part(c: &[f64; 10], x: DVec3) -> f64 {
    c[0] * x.x * x.x
        + c[1] * x.y * x.y
        + c[2] * x.z * x.z
        + c[3] * x.x * x.y
        + c[4] * x.x * x.z
        + c[5] * x.y * x.z
}

/// A random unit vector orthogonal to the unit `n`: the cross product with a random direction,
/// normalised (redrawn when the two are nearly parallel, where normalising magnifies rounding).
fn random_tangent(n: DVec3, rng: &mut impl Rng) -> DVec3 {
    loop {
        let t = n.cross(dv(random_unit(rng)));
        if t.length() > 1e-3 {
            return t.normalize();
        }
    }
}

/// A unit-scale primitive of `kind` centred near `offset` (drawn as [`random_query`] draws it), a
/// point `p` of its surface away from its edges and the unit normal `n` there: what
/// [`grazing_query`] aims at. The tangent plane is the one at `p`: for spheres and quadrics at
/// the drawn point (a random direction from the centre, on the surface), for boxes that of a
/// random face (the point inside it, away from its edges), for planes, discs and triangles the
/// primitive's own plane.
fn grazing_target(
    kind: ShapeKind,
    offset: [f64; 3],
    rng: &mut impl Rng,
) -> (Shape<f64>, DVec3, DVec3) {
    let center = dv(offset) + dv(random_in_ball(rng));
    match kind {
        ShapeKind::Sphere => {
            let r = rng.random_range(0.2..1.5);
            let n = dv(random_unit(rng));
            let sphere = Sphere::new(Vec3::from_dvec3(center), r).expect("valid sphere");
            (Shape::Sphere(sphere), center + n * r, n)
        }
        ShapeKind::Plane => {
            let n = dv(random_unit(rng));
            let p = center + random_tangent(n, rng) * rng.random_range(-3.0..3.0);
            let plane = Plane::new(&Vec3::from_dvec3(center), &Vec3::from_dvec3(n)).expect("plane");
            (Shape::Plane(plane), p, n)
        }
        ShapeKind::Disc => {
            let n = dv(random_unit(rng));
            let r = rng.random_range(0.2..1.5);
            // Inside the disc, at most 0.9 of its radius from the centre.
            let p = center + random_tangent(n, rng) * (0.9 * r * rng.random_range(0.0..1.0));
            let disc = Disc::new(Vec3::from_dvec3(center), &Vec3::from_dvec3(n), r).expect("disc");
            (Shape::Disc(disc), p, n)
        }
        ShapeKind::Triangle => loop {
            let v: [DVec3; 3] = std::array::from_fn(|_| center + dv(random_in_ball(rng)));
            let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
            let n = e1.cross(e2);
            // Thin slivers (area below 1 % of the squared longest edge) are redrawn: their plane
            // is itself ill-conditioned, which is not what the family measures.
            if n.length() < 1e-2 * e1.length_squared().max(e2.length_squared()) {
                continue;
            }
            let vv = v.map(Vec3::from_dvec3);
            let Ok(tri) = Triangle::new(vv[0].clone(), vv[1].clone(), vv[2].clone()) else {
                continue;
            };
            // Barycentric weights at least 0.05 each: inside, away from the edges.
            let b1: f64 = rng.random_range(0.05..0.9);
            let b2 = rng.random_range(0.05..0.95 - b1);
            break (
                Shape::Triangle(tri),
                v[0] + e1 * b1 + e2 * b2,
                n.normalize(),
            );
        },
        ShapeKind::Quadric => loop {
            // The coefficients of `random_query`'s quadrics: Q(x) = q(x − c) − 1.
            let family = rng.random_range(0..3);
            let mut a: [f64; 3] = std::array::from_fn(|_| rng.random_range(0.5..2.0));
            match family {
                1 => a[1] = 0.0,
                2 => a[2] = -a[2],
                _ => {}
            }
            let cross: [f64; 3] = std::array::from_fn(|_| rng.random_range(-0.3..0.3));
            let coef = [
                a[0], a[1], a[2], cross[0], cross[1], cross[2], 0.0, 0.0, 0.0, -1.0,
            ];
            // The surface point along a random direction u from the centre: q(s·u) = 1 at
            // s = 1/√q(u), where q(u) > 0 (redrawn elsewhere, and where the point would leave
            // the clip box's inner 1.5 of its 1.6 half-width).
            let u = dv(random_unit(rng));
            let qu = quadratic_part(&coef, u);
            if qu < 0.05 {
                continue;
            }
            let p = center + u / qu.sqrt();
            if (p - center).abs().max_element() > 1.5 {
                continue;
            }
            let half = v3([1.6; 3]);
            let c3 = Vec3::from_dvec3(center);
            let bounds = Aabb::new(&c3 - &half, &c3 + &half).expect("box");
            let quadric = Quadric::with_origin(coef, c3, bounds).expect("quadric");
            let n = quadric
                .gradient(&Vec3::from_dvec3(p))
                .to_dvec3()
                .normalize();
            break (Shape::Quadric(Box::new(quadric)), p, n);
        },
        ShapeKind::Box => {
            let h = v3([
                rng.random_range(0.2..1.2),
                rng.random_range(0.2..1.2),
                rng.random_range(0.2..1.2),
            ]);
            let c3 = Vec3::from_dvec3(center);
            let b = Aabb::new(&c3 - &h, &c3 + &h).expect("box");
            let (lo, hi) = (b.min.to_dvec3(), b.max.to_dvec3());
            // A random face (axis, side); the point on it exactly (its coordinate is the bound's
            // own value), the other two coordinates within the inner 90 % of the face.
            let axis = rng.random_range(0..3);
            let upper = rng.random_bool(0.5);
            let mut p = DVec3::ZERO;
            let mut n = DVec3::ZERO;
            for k in 0..3 {
                if k == axis {
                    p[k] = if upper { hi[k] } else { lo[k] };
                    n[k] = if upper { 1.0 } else { -1.0 };
                } else {
                    let (m, r) = (0.5 * (lo[k] + hi[k]), 0.5 * (hi[k] - lo[k]));
                    p[k] = m + 0.9 * r * rng.random_range(-1.0..1.0);
                }
            }
            (Shape::Box(b), p, n)
        }
    }
}

/// A query of [`Family::Grazing`]: a primitive of `kind` near `offset` and a ray meeting it at a
/// point `p` of its surface (`grazing_target`) under `angle` (radians, `(0, π/2]`) to the
/// tangent plane there.
///
/// The unit direction is `d̂ = cos θ·τ − sin θ·n` (a random unit tangent `τ`, into the surface
/// against the normal `n`) and the origin `p − s·d̂` with `s = U(2, 10)`, on the outer side of the
/// tangent plane, so the segment up to `p` stays outside the convex primitives and their faces:
/// `p` is the first hit. For quadrics (the cylinders and hyperboloids are not convex), `τ` is
/// redrawn until `d̂ᵀA d̂ > 0`: then `Q(p + u·d̂) = −u·sin θ·|∇Q| + u²·d̂ᵀA d̂` is positive for
/// every `u < 0` (no crossing before `p`; the other root lies beyond it). The direction is given a
/// random length `U(0.5, 2)` (formulations must not assume `|d| = 1`).
pub fn grazing_query(
    kind: ShapeKind,
    offset: [f64; 3],
    angle: f64,
    rng: &mut impl Rng,
) -> (Shape<f64>, Ray<f64>) {
    let (sin, cos) = (libm::sin(angle), libm::cos(angle));
    let (shape, p, dir) = loop {
        let (shape, p, n) = grazing_target(kind, offset, rng);
        // The unit direction from a random tangent.
        let aim = |rng: &mut _| random_tangent(n, rng) * cos - n * sin;
        match &shape {
            // The quadric's condition for `p` to be the first crossing (see above); a target
            // where 64 tangents all fail (nearly flat in every direction) is redrawn.
            Shape::Quadric(q) => {
                if let Some(d) = (0..64)
                    .map(|_| aim(rng))
                    .find(|d| quadratic_part(&q.coef, *d) > 1e-3)
                {
                    break (shape, p, d);
                }
            }
            _ => {
                let d = aim(rng);
                break (shape, p, d);
            }
        }
    };
    let s = rng.random_range(2.0..10.0);
    let origin = p - dir * s;
    let d = dir * rng.random_range(0.5..2.0);
    (
        shape,
        Ray::new(Vec3::from_dvec3(origin), Vec3::from_dvec3(d)),
    )
}
