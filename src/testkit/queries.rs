//! The one seeded query generator: every random primitive-and-ray the probe, the ULP table and
//! the tests draw comes from here.
//!
//! A *query* is a primitive and a ray in `f64` (as a scene file gives them). A [`Family`] says
//! what kind of query (a unit-size primitive of a [`ShapeKind`] at a magnitude, or a hard
//! [`TriangleCase`]), and query `i` of a family under a seed is drawn from its own generator,
//! seeded by the one rule [`query_seed`], so a sequence is the same whatever the thread count and
//! whichever front end asks for it.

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
    10f64.powf(rng.random_range(lo..hi))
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
    /// [`triangle_case_query`]: a hard triangle case (at the case's own distance).
    Case(TriangleCase),
}

impl Family {
    /// The kind of primitive the family draws.
    #[must_use]
    pub fn kind(self) -> ShapeKind {
        match self {
            Family::Random { kind, .. } => kind,
            Family::Case(_) => ShapeKind::Triangle,
        }
    }

    /// The name in tables: `random` or the case's name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Family::Random { .. } => "random",
            Family::Case(c) => c.name(),
        }
    }

    /// Distance of the primitives from the origin.
    #[must_use]
    pub fn distance(self) -> f64 {
        match self {
            Family::Random { magnitude, .. } => magnitude,
            Family::Case(c) => c.distance(),
        }
    }

    /// The family's tag in [`query_seed`]: the shape kind's index for random queries (so the
    /// same seed draws the same primitives at every magnitude, shifted), `0x10 +` the case's
    /// index for triangle cases (apart from every kind).
    fn tag(self) -> u64 {
        match self {
            Family::Random { kind, .. } => kind as u64,
            Family::Case(c) => 0x10 + c as u64,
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
        let target =
            &eye_on_plane + &(&u.scale(&(dist * phi.cos())) + &w.scale(&(dist * phi.sin())));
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
            (Shape::Quadric(quadric), target)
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
