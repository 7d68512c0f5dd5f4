//! The oracle checked against itself and against the widest intersectors.
//!
//! - The rational path (`oracle::exact_hit`) and the MPFR path (`oracle::mpfr::enclose`, other
//!   formulas, directed rounding, exact ties) answer every query of every kind — random, at
//!   magnitudes `10^±8`, and exact ties: edge and vertex aims, box corners and edges, disc rims,
//!   tangent rays on spheres and quadrics, roots on clipping planes, origins on the surface, `t`
//!   on the range's ends — and must agree on hit/miss, feature, `t` and its rounding to `R`. No
//!   query is skipped: an undecided MPFR answer is retried wider until decided (or the test fails).
//! - The oracle's rounding of quadratic roots is checked against bisection on the exact sign of
//!   the polynomial, a route that shares no code with the oracle's enclosures.
//! - Each check is run against deliberately broken oracles and must report them.

#[macro_use]
mod support;

use std::cmp::Ordering;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use raycheck::geometry::{Ray, Vec3};
use raycheck::oracle::mpfr::{enclose, encloses, Answer};
use raycheck::oracle::{
    exact_hit, ulp_error, ulp_error_q, ExactHit, ExactT, Feature, QuadraticRoot,
};
use raycheck::real::{Mp, Real};
use raycheck::shapes::{
    Aabb, Disc, Formulation, Plane, Quadric, Shape, ShapeKind, Sphere, Triangle,
};
use raycheck::testkit::strategies;
use rug::{Float, Rational};
use support::query;

// ---------------------------------------------------------------------------------------------
// Queries with exact ties. Every coordinate is s·(integer or quarter-integer) with |·| < 2²² and
// s a power of two, so it is exact in f32 and f64 alike, and so are the differences the
// constructions take (directions `target − origin`): the tie survives the cast to every `R`.
// ---------------------------------------------------------------------------------------------

/// A lattice `s·(base + g)`: `s = 2^exp`.
#[derive(Clone, Copy, Debug)]
struct Grid {
    s: f64,
    base: [f64; 3],
}

impl Grid {
    fn at(&self, g: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.s * (self.base[i] + g[i]))
    }
}

/// The lattices: feature sizes from 2⁻³⁷ (≈10⁻¹¹) to 2¹⁷·2¹⁰ (≈10⁸), at the origin and far from
/// it (2²⁰·2⁶ ≈ 7·10⁷).
fn grids(rng: &mut SmallRng) -> Vec<Grid> {
    let far = |rng: &mut SmallRng| -> [f64; 3] {
        std::array::from_fn(|_| f64::from(rng.random_range(-(1i32 << 20)..(1i32 << 20))))
    };
    vec![
        Grid {
            s: 2f64.powi(-37),
            base: [0.0; 3],
        },
        Grid {
            s: 2f64.powi(-20),
            base: [0.0; 3],
        },
        Grid {
            s: 1.0,
            base: [0.0; 3],
        },
        Grid {
            s: 1.0,
            base: far(rng),
        },
        Grid {
            s: 2f64.powi(6),
            base: far(rng),
        },
        Grid {
            s: 2f64.powi(17),
            base: [0.0; 3],
        },
    ]
}

fn int3(rng: &mut SmallRng, m: i32) -> [f64; 3] {
    std::array::from_fn(|_| f64::from(rng.random_range(-m..=m)))
}
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| a[i] + b[i])
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| a[i] - b[i])
}
fn mul(k: f64, a: [f64; 3]) -> [f64; 3] {
    a.map(|x| k * x)
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn v3(a: [f64; 3]) -> Vec3<f64> {
    Vec3::from_f64(a)
}
fn ray(o: [f64; 3], target: [f64; 3]) -> Ray<f64> {
    Ray::from_f64(o, sub(target, o))
}

/// Integer vectors `u` with integer length `|u|` and integer vectors perpendicular to them:
/// Pythagorean triples and quadruples, so rims and tangent points are lattice points.
const PYTHAGORAS: [([f64; 3], f64, [[f64; 3]; 2]); 4] = [
    ([3.0, 4.0, 0.0], 5.0, [[0.0, 0.0, 1.0], [4.0, -3.0, 5.0]]),
    ([2.0, 1.0, -2.0], 3.0, [[1.0, 2.0, 2.0], [1.0, 0.0, 1.0]]),
    ([3.0, -6.0, 2.0], 7.0, [[2.0, 3.0, 6.0], [2.0, 1.0, 0.0]]),
    ([8.0, -4.0, 1.0], 9.0, [[1.0, 4.0, 8.0], [1.0, 2.0, 0.0]]),
];

/// One exact-tie query of `kind` on `grid`, with a label naming the tie.
fn tie_query(
    kind: ShapeKind,
    grid: &Grid,
    rng: &mut SmallRng,
) -> (&'static str, Shape<f64>, Ray<f64>) {
    let far_origin = |rng: &mut SmallRng| grid.at(int3(rng, 1 << 11));
    match kind {
        ShapeKind::Triangle => loop {
            let g: [[f64; 3]; 3] = std::array::from_fn(|_| int3(rng, 1 << 9));
            let v = g.map(|gi| grid.at(gi));
            let Ok(tri) = Triangle::new(v3(v[0]), v3(v[1]), v3(v[2])) else {
                continue;
            };
            let (a, b) = (rng.random_range(0..3usize), rng.random_range(1..3usize));
            let b = (a + b) % 3;
            let o = far_origin(rng);
            let (label, target) = match rng.random_range(0..4) {
                0 => ("triangle vertex", v[a]),
                1 => {
                    // A point of the triangle's plane: the ray lies in it (det = 0).
                    let k = [
                        f64::from(rng.random_range(-3..4)),
                        f64::from(rng.random_range(-3..4)),
                    ];
                    let p = grid.at(add(
                        g[0],
                        add(mul(k[0], sub(g[1], g[0])), mul(k[1], sub(g[2], g[0]))),
                    ));
                    let edge = grid.at(add(g[a], mul(0.5, sub(g[b], g[a]))));
                    return (
                        "ray in the triangle's plane",
                        Shape::Triangle(tri),
                        ray(p, edge),
                    );
                }
                _ => {
                    let j = f64::from(rng.random_range(1..4)) / 4.0;
                    ("triangle edge", grid.at(add(g[a], mul(j, sub(g[b], g[a])))))
                }
            };
            if o == target {
                continue;
            }
            break (label, Shape::Triangle(tri), ray(o, target));
        },
        ShapeKind::Box => {
            let lo = int3(rng, 1 << 9);
            let hi = add(
                lo,
                std::array::from_fn(|_| f64::from(rng.random_range(1..1 << 9))),
            );
            let b = Aabb::new(v3(grid.at(lo)), v3(grid.at(hi))).expect("box");
            let corner: [f64; 3] =
                std::array::from_fn(|i| if rng.random_bool(0.5) { lo[i] } else { hi[i] });
            let mid: [f64; 3] =
                std::array::from_fn(|i| f64::from(rng.random_range(lo[i] as i32..=hi[i] as i32)));
            let (label, o, target) = match rng.random_range(0..5) {
                0 => ("box corner", int3(rng, 1 << 11), corner),
                1 => {
                    // Two coordinates on the box's planes, the third anywhere between.
                    let k = rng.random_range(0..3);
                    let mut e = corner;
                    e[k] = mid[k];
                    ("box edge", int3(rng, 1 << 11), e)
                }
                2 => {
                    // Grazing a face: the direction has no component across it, the origin is on
                    // the face's plane.
                    let k = rng.random_range(0..3);
                    let mut o = int3(rng, 1 << 11);
                    o[k] = corner[k];
                    let mut t = mid;
                    t[k] = corner[k];
                    ("ray along a box face", o, t)
                }
                3 => ("origin inside the box", mid, int3(rng, 1 << 11)),
                _ => {
                    // The origin on a face: t = 0 is excluded, the exit is the answer.
                    let k = rng.random_range(0..3);
                    let mut o = mid;
                    o[k] = corner[k];
                    ("origin on a box face", o, int3(rng, 1 << 11))
                }
            };
            if o == target {
                return (
                    "box corner",
                    Shape::Box(b),
                    ray(grid.at(hi), grid.at(add(hi, [1.0; 3]))),
                );
            }
            (label, Shape::Box(b), ray(grid.at(o), grid.at(target)))
        }
        ShapeKind::Disc => {
            let (u, len, perp) = PYTHAGORAS[rng.random_range(0..4)];
            let m = f64::from(rng.random_range(1..32));
            let c = int3(rng, 1 << 9);
            // The normal is ⊥ u and not unit (the represented disc is n·(x − c) = 0).
            let n = perp[rng.random_range(0..2)];
            let disc = Disc {
                center: v3(grid.at(c)),
                normal: v3(n),
                radius: grid.s * m * len,
            };
            let rim = add(c, mul(m, u));
            let (label, target) = if rng.random_bool(0.7) {
                ("disc rim", rim)
            } else {
                ("disc centre", c)
            };
            let mut o = int3(rng, 1 << 11);
            if dot(sub(o, target), n) == 0.0 {
                o = add(o, n);
            }
            (label, Shape::Disc(disc), ray(grid.at(o), grid.at(target)))
        }
        ShapeKind::Plane => {
            let (_, _, perp) = PYTHAGORAS[rng.random_range(0..4)];
            let n = perp[rng.random_range(0..2)];
            let p = int3(rng, 1 << 9);
            let plane = Plane::from_parts(v3(grid.at(p)), v3(n));
            // In the plane: q with n·(q − p) = 0, from a vector ⊥ n.
            let w = cross(n, int3(rng, 4));
            let q = add(p, w);
            let (label, o, target) = match rng.random_range(0..3) {
                0 => ("ray in the plane", p, add(q, cross(n, [1.0, 0.0, 0.0]))),
                1 => ("origin on the plane", q, int3(rng, 1 << 11)),
                _ => ("plane", int3(rng, 1 << 11), q),
            };
            if o == target {
                return (
                    "plane",
                    Shape::Plane(plane),
                    ray(grid.at(add(p, n)), grid.at(p)),
                );
            }
            (label, Shape::Plane(plane), ray(grid.at(o), grid.at(target)))
        }
        ShapeKind::Sphere => {
            let (u, len, perp) = PYTHAGORAS[rng.random_range(0..4)];
            let m = f64::from(rng.random_range(1..32));
            let c = int3(rng, 1 << 9);
            let s = Sphere::new(v3(grid.at(c)), grid.s * m * len).expect("sphere");
            let p = add(c, mul(m, u));
            let d = mul(
                f64::from(rng.random_range(1..4)),
                perp[rng.random_range(0..2)],
            );
            let j = f64::from(rng.random_range(1..8));
            let (label, o, target) = match rng.random_range(0..4) {
                // Δ = 0 exactly: the tangent point is a double root.
                0 => ("sphere tangent", sub(p, mul(j, d)), p),
                // One lattice step inside the tangent: Δ > 0 tiny, two close irrational roots;
                // one step outside: Δ < 0, a near miss.
                1 => {
                    let step = mul(
                        if rng.random_bool(0.5) { -1.0 } else { 1.0 },
                        u.map(f64::signum),
                    );
                    let o = add(sub(p, mul(j, d)), step);
                    ("sphere grazing", o, add(o, d))
                }
                // Through a lattice point of the sphere: a perfect-square Δ, a rational root.
                2 => ("sphere lattice point", int3(rng, 1 << 11), p),
                // The origin on the sphere: the root t = 0 is excluded.
                _ => ("origin on the sphere", p, int3(rng, 1 << 11)),
            };
            if o == target {
                return (
                    "sphere tangent",
                    Shape::Sphere(s),
                    ray(grid.at(sub(p, d)), grid.at(p)),
                );
            }
            (label, Shape::Sphere(s), ray(grid.at(o), grid.at(target)))
        }
        ShapeKind::Quadric => loop {
            // Q(x) = q(X) + s·g·x + J in the local frame, X = x/s: integer quadratic part,
            // linear part g·s, and J = −s²(q(P) + g·P) puts the lattice point s·P on the surface.
            let k: [f64; 6] = std::array::from_fn(|i| {
                f64::from(if i < 3 {
                    rng.random_range(-4..=4)
                } else {
                    rng.random_range(-2..=2)
                })
            });
            let g = int3(rng, 4);
            let pp = int3(rng, 1 << 6);
            let q2 = |x: [f64; 3]| {
                k[0] * x[0] * x[0]
                    + k[1] * x[1] * x[1]
                    + k[2] * x[2] * x[2]
                    + k[3] * x[0] * x[1]
                    + k[4] * x[0] * x[2]
                    + k[5] * x[1] * x[2]
            };
            let s = grid.s;
            let j = -s * s * (q2(pp) + dot(g, pp));
            let coef = [
                k[0],
                k[1],
                k[2],
                k[3],
                k[4],
                k[5],
                s * g[0],
                s * g[1],
                s * g[2],
                j,
            ];
            // ∇ at s·P is s·grad (integers).
            let grad = [
                2.0 * k[0] * pp[0] + k[3] * pp[1] + k[4] * pp[2] + g[0],
                2.0 * k[1] * pp[1] + k[3] * pp[0] + k[5] * pp[2] + g[1],
                2.0 * k[2] * pp[2] + k[4] * pp[0] + k[5] * pp[1] + g[2],
            ];
            let origin = grid.at([0.0; 3]);
            let world = |x: [f64; 3]| grid.at(x);
            // A clipping box around P, sometimes with a face through P (a root on the boundary).
            let mut lo = sub(
                pp,
                std::array::from_fn(|_| f64::from(rng.random_range(1..64))),
            );
            let mut hi = add(
                pp,
                std::array::from_fn(|_| f64::from(rng.random_range(1..64))),
            );
            let clip = rng.random_bool(0.4);
            if clip {
                let a = rng.random_range(0..3);
                if rng.random_bool(0.5) {
                    lo[a] = pp[a];
                } else {
                    hi[a] = pp[a];
                }
            }
            let Ok(bounds) = Aabb::new(v3(world(lo)), v3(world(hi))) else {
                continue;
            };
            let Ok(quadric) = Quadric::with_origin(coef, v3(origin), bounds) else {
                continue;
            };
            let tangent = cross(grad, int3(rng, 3));
            let (label, d) = if rng.random_bool(0.6) && tangent != [0.0; 3] {
                ("quadric tangent", tangent)
            } else {
                ("quadric lattice point", int3(rng, 8))
            };
            if d == [0.0; 3] {
                continue;
            }
            let jj = f64::from(rng.random_range(1..8));
            let o = sub(pp, mul(jj, d));
            let label = if clip && label == "quadric lattice point" {
                "quadric root on a clipping plane"
            } else {
                label
            };
            break (
                label,
                Shape::from(quadric),
                Ray::from_f64(world(o), mul(s, d)),
            );
        },
    }
}

/// Every query the cross-check runs, in `f64` (exact in `f32` for the tie families): random
/// queries at 1, 10⁵ and 10⁸ from the origin, pbrt-style extreme queries (coordinates
/// `±10^U(−8, 8)`), and the tie families on every lattice.
fn all_queries() -> Vec<(&'static str, Shape<f64>, Ray<f64>)> {
    let mut out = Vec::new();
    for kind in ShapeKind::ALL {
        for distance in [1.0, 1e5, 1e8] {
            for i in 0..60 {
                let (s, r) = query(kind, distance, 11, i);
                out.push(("random", s, r));
            }
        }
        let mut runner = strategies::runner("oracle_extreme_queries", 64);
        let strategy = strategies::extreme_query(kind);
        for _ in 0..60 {
            let (s, r) = strategies::draw(&mut runner, &strategy);
            out.push(("extreme (10^±8)", s, r));
        }
        let mut rng = SmallRng::seed_from_u64(strategies::name_seed("oracle_ties") ^ kind as u64);
        for grid in grids(&mut rng) {
            for _ in 0..40 {
                out.push(tie_query(kind, &grid, &mut rng));
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------------
// The cross-check.
// ---------------------------------------------------------------------------------------------

/// Compares the rational path's answer `exact` (and the oracle's rounding `rounded` of its `t`)
/// with the MPFR path's answer: hit/miss, feature, `t` inside the enclosure (compared exactly),
/// and — when the enclosure's endpoints round to the same `R` — the rounding.
fn check_pair<R: Real>(
    exact: Option<&ExactHit>,
    rounded: Option<&R>,
    mpfr: &Answer,
) -> Result<(), String> {
    match (exact, mpfr) {
        (None, Answer::Miss) => Ok(()),
        (Some(e), Answer::Hit { t, feature }) => {
            if e.feature != *feature {
                return Err(format!(
                    "feature: rational {:?}, MPFR {feature:?}",
                    e.feature
                ));
            }
            if !encloses(t, &e.t) {
                return Err(format!(
                    "t: rational {:?} outside the MPFR enclosure {t:?}",
                    e.t
                ));
            }
            let (lo, hi) = (t.lo.to_rational(), t.hi.to_rational());
            if let (Some(lo), Some(hi), Some(r)) = (lo, hi, rounded) {
                let (a, b) = (R::from_rational(&lo), R::from_rational(&hi));
                if a == b && a != *r {
                    return Err(format!("rounding to {}: oracle {r:?}, MPFR {a:?}", R::NAME));
                }
            }
            Ok(())
        }
        (e, m) => Err(format!("rational {e:?}, MPFR {m:?}")),
    }
}

/// The MPFR answer at the least precision of the ladder `4·BITS + 64, ×2, …, 2¹⁴` at which every
/// decision is decided and a hit's enclosure rounds to one `R` value; the precision used.
fn mpfr_answer<R: Real>(shape: &Shape<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> (Answer, u32) {
    let mut prec = 4 * R::MANTISSA_BITS + 64;
    loop {
        let decided = match enclose(shape, ray, t_min, t_max, prec) {
            Ok(Answer::Hit { t, feature }) => {
                let rounds_alike = match (t.lo.to_rational(), t.hi.to_rational()) {
                    (Some(lo), Some(hi)) => R::from_rational(&lo) == R::from_rational(&hi),
                    _ => false,
                };
                rounds_alike.then_some(Answer::Hit { t, feature })
            }
            Ok(Answer::Miss) => Some(Answer::Miss),
            Err(_) => None,
        };
        if let Some(a) = decided {
            return (a, prec);
        }
        prec *= 2;
        assert!(
            prec <= 1 << 14,
            "MPFR path undecided at {} bits: {:?} for {shape:?}, {ray:?} in ({t_min:?}, {t_max:?})",
            prec / 2,
            enclose(shape, ray, t_min, t_max, prec / 2)
        );
    }
}

/// Rational path vs MPFR path on every query, ties included (see the module doc): no query is
/// skipped, every tie family is present and hit, and the range's ends are ties too (a rational
/// `t` exact in `R` is re-queried with `t_max = t`, and with `t_min = t`).
fn rational_and_mpfr_paths_agree<R: Real>() {
    let mut ties_hit = std::collections::BTreeMap::<&str, u32>::new();
    let (mut queries, mut wide) = (0u32, 0u32);
    for (label, shape, ray) in all_queries() {
        let (shape, ray): (Shape<R>, Ray<R>) = (shape.cast(), ray.cast());
        let mut ranges = vec![(R::zero(), R::infinity())];
        if let Some(e) = exact_hit(&shape, &ray, &R::zero(), &R::infinity()) {
            *ties_hit.entry(label).or_default() += 1;
            if let ExactT::Rational(t) = &e.t {
                let tr = R::from_rational(t);
                if tr.to_rational().as_ref() == Some(t) {
                    ranges.push((R::zero(), tr.clone()));
                    ranges.push((tr, R::infinity()));
                }
            }
        }
        for (t_min, t_max) in ranges {
            let exact = exact_hit(&shape, &ray, &t_min, &t_max);
            let rounded = exact.as_ref().map(|e| e.t.round::<R>());
            let (mpfr, prec) = mpfr_answer(&shape, &ray, &t_min, &t_max);
            queries += 1;
            if prec > 4 * R::MANTISSA_BITS + 64 {
                wide += 1;
            }
            if let Err(why) = check_pair(exact.as_ref(), rounded.as_ref(), &mpfr) {
                panic!(
                    "{label} ({}): {why}\nshape {shape:?}\nray {ray:?}\nrange ({t_min:?}, {t_max:?})",
                    R::NAME
                );
            }
        }
    }
    for label in [
        "triangle edge",
        "triangle vertex",
        "box corner",
        "box edge",
        "ray along a box face",
        "origin inside the box",
        "origin on a box face",
        "disc rim",
        "sphere tangent",
        "sphere grazing",
        "sphere lattice point",
        "origin on the sphere",
        "quadric tangent",
        "quadric root on a clipping plane",
    ] {
        assert!(
            ties_hit.get(label).copied().unwrap_or(0) >= 5,
            "{}: too few hits of the tie family `{label}`: {ties_hit:?}",
            R::NAME
        );
    }
    println!(
        "{}: {queries} queries, {wide} needed more than the first precision; hits {ties_hit:?}",
        R::NAME
    );
}

/// The cross-check reports broken oracles: a box's `t` one ulp off, an edge (and a box corner)
/// classified as interior, an edge hit dropped as a miss, a rounding one ulp off, a rounding
/// through `f64` (for types wider than `f64`).
fn cross_check_catches_broken_oracles<R: Real>() {
    let mut rng = SmallRng::seed_from_u64(7);
    let grid = Grid {
        s: 1.0,
        base: [0.0; 3],
    };
    let mut caught = [0u32; 5];
    let find = |kind, label: &str, rng: &mut SmallRng| loop {
        let (l, s, r) = tie_query(kind, &grid, rng);
        let (s, r): (Shape<R>, Ray<R>) = (s.cast(), r.cast());
        if l == label {
            if let Some(e) = exact_hit(&s, &r, &R::zero(), &R::infinity()) {
                if e.feature != Feature::Interior {
                    break (s, r, e);
                }
            }
        }
    };
    for _ in 0..10 {
        for (kind, label) in [
            (ShapeKind::Box, "box corner"),
            (ShapeKind::Triangle, "triangle edge"),
        ] {
            let (s, r, e) = find(kind, label, &mut rng);
            let (mpfr, _) = mpfr_answer(&s, &r, &R::zero(), &R::infinity());
            let good = e.t.round::<R>();
            check_pair(Some(&e), Some(&good), &mpfr).expect("the correct oracle passes");
            // t one ulp of R off.
            let off = ExactHit {
                t: ExactT::Rational(good.next_up().to_rational().unwrap()),
                ..e.clone()
            };
            caught[0] += u32::from(check_pair(Some(&off), Some(&good.next_up()), &mpfr).is_err());
            // The tie broken the wrong way: interior, or a miss.
            let interior = ExactHit {
                feature: Feature::Interior,
                ..e.clone()
            };
            caught[1] += u32::from(check_pair(Some(&interior), Some(&good), &mpfr).is_err());
            caught[2] += u32::from(check_pair::<R>(None, None, &mpfr).is_err());
            // A rounding one ulp off; a rounding through f64.
            caught[3] += u32::from(check_pair(Some(&e), Some(&good.next_down()), &mpfr).is_err());
            let via_f64 = R::lit(good.to_f64());
            if R::MANTISSA_BITS > 53 && via_f64 != good {
                caught[4] += u32::from(check_pair(Some(&e), Some(&via_f64), &mpfr).is_err());
            } else {
                caught[4] += 1;
            }
        }
    }
    assert_eq!(caught, [20; 5], "broken variants caught (of 20 each)");
}

// ---------------------------------------------------------------------------------------------
// Rounding of quadratic roots, by an independent route.
// ---------------------------------------------------------------------------------------------

/// The correct rounding of the root to `R` by bisection on the exact sign of
/// `p(t) = a t² + b t + c` (rationals only; no enclosure, no root comparison of the oracle's):
/// the roots are separated by the vertex `v = −b/2a` and bounded by Cauchy's `U = 2 + max(|b|,
/// |c|)/|a|`, so `(v, U)` brackets the larger root and `(−U, v)` the smaller, with `p` of opposite
/// signs at the ends. Bisect until both ends round to the same `R` (rounding is monotone).
fn bisect_round<R: Real>(r: &QuadraticRoot) -> R {
    let a = Rational::from(&r.two_a / 2u32);
    let c = (Rational::from(&r.b * &r.b) - &r.disc) / Rational::from(&r.two_a * 2u32);
    let p = |t: &Rational| -> Ordering {
        let v = Rational::from(&a * t) * t + Rational::from(&r.b * t) + &c;
        v.cmp0()
    };
    let v = Rational::from(-&r.b) / &r.two_a;
    let bound = Rational::from(2) + r.b.clone().abs().max(c.clone().abs()) / a.clone().abs();
    // The root with sign s is the larger one when s·sign(a) > 0.
    let larger = (r.sign > 0) == (a > 0);
    let (mut lo, mut hi) = if larger { (v, bound) } else { (-bound, v) };
    let (slo, shi) = (p(&lo), p(&hi));
    assert!(
        slo != Ordering::Equal && slo == shi.reverse(),
        "no bracket for {r:?}"
    );
    loop {
        let (rl, rh) = (R::from_rational(&lo), R::from_rational(&hi));
        if rl == rh {
            return rl;
        }
        let mid = Rational::from(&lo + &hi) / 2u32;
        match p(&mid) {
            Ordering::Equal => return R::from_rational(&mid),
            s if s == slo => lo = mid,
            _ => hi = mid,
        }
    }
}

/// `Ok` when `claimed` is the correct rounding of the root (by [`bisect_round`]).
fn check_root_rounding<R: Real>(r: &QuadraticRoot, claimed: &R) -> Result<(), String> {
    let truth: R = bisect_round(r);
    if truth == *claimed {
        Ok(())
    } else {
        Err(format!("{r:?}: claimed {claimed:?}, bisection {truth:?}"))
    }
}

/// Quadratic roots of every source: random spheres and quadrics at 1, 10⁵, 10⁸, extreme queries
/// (`10^±8`), and grazing rays (two close roots) on every lattice.
fn quadratic_roots<R: Real>() -> Vec<QuadraticRoot> {
    let mut roots = Vec::new();
    let mut push = |s: Shape<f64>, r: Ray<f64>| {
        let (s, r): (Shape<R>, Ray<R>) = (s.cast(), r.cast());
        if let Some(ExactHit {
            t: ExactT::Quadratic(q),
            ..
        }) = exact_hit(&s, &r, &R::zero(), &R::infinity())
        {
            roots.push(q);
        }
    };
    for kind in [ShapeKind::Sphere, ShapeKind::Quadric] {
        for distance in [1.0, 1e5, 1e8] {
            for i in 0..60 {
                let (s, r) = query(kind, distance, 17, i);
                push(s, r);
            }
        }
        let mut runner = strategies::runner("oracle_extreme_roots", 64);
        let strategy = strategies::extreme_query(kind);
        for _ in 0..60 {
            let (s, r) = strategies::draw(&mut runner, &strategy);
            push(s, r);
        }
    }
    let mut rng = SmallRng::seed_from_u64(strategies::name_seed("oracle_grazing_roots"));
    for grid in grids(&mut rng) {
        for _ in 0..80 {
            let (label, s, r) = tie_query(ShapeKind::Sphere, &grid, &mut rng);
            if label == "sphere grazing" {
                push(s, r);
            }
        }
    }
    roots
}

/// The oracle's rounding of every quadratic irrational equals the rounding found by bisection,
/// and lies within half an ulp (strictly: an irrational is never a tie).
fn quadratic_root_rounds_correctly<R: Real>() {
    let roots = quadratic_roots::<R>();
    assert!(
        roots.len() > 250,
        "too few irrational roots: {}",
        roots.len()
    );
    for r in &roots {
        let t = ExactT::Quadratic(r.clone());
        let rounded: R = t.round();
        check_root_rounding(r, &rounded).unwrap();
        let err = ulp_error(&rounded, &t);
        assert!(err.abs() < 0.5, "{r:?}: {err} ulp");
    }
}

/// The bisection check reports a rounding one ulp off either way and a rounding through `f64`
/// (for types wider than `f64`).
fn rounding_check_catches_broken_roundings<R: Real>() {
    let roots = quadratic_roots::<R>();
    let mut via_f64 = 0;
    for r in roots.iter().take(100) {
        let good: R = ExactT::Quadratic(r.clone()).round();
        assert!(check_root_rounding(r, &good.next_up()).is_err());
        assert!(check_root_rounding(r, &good.next_down()).is_err());
        if R::MANTISSA_BITS > 53 {
            let broken = R::lit(good.to_f64());
            assert!(broken == good || check_root_rounding(r, &broken).is_err());
            via_f64 += u32::from(broken != good);
        }
    }
    if R::MANTISSA_BITS > 53 {
        assert!(
            via_f64 > 90,
            "rounding through f64 changed only {via_f64} of 100"
        );
    }
}

/// `Mp<256>` agrees with the oracle to better than one ulp of `f64`, hit for hit, for every
/// formulation (on the `f64` representation of random queries).
fn mp256_agrees_with_oracle_to_f64_ulp<R: Real>() {
    // R is only used for the query's representation: f64 inputs, run in Mp<256>.
    let mut hits = 0;
    for kind in ShapeKind::ALL {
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

per_precision!(
    rational_and_mpfr_paths_agree,
    cross_check_catches_broken_oracles,
    quadratic_root_rounds_correctly,
    rounding_check_catches_broken_roundings,
    mp256_agrees_with_oracle_to_f64_ulp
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
        ExactT::Quadratic(plus.clone()).round::<f64>(),
        std::f64::consts::SQRT_2
    );
    assert_eq!(bisect_round::<f64>(&plus), std::f64::consts::SQRT_2);
    assert_eq!(bisect_round::<f64>(&neg), -std::f64::consts::SQRT_2);
}

/// A perfect-square discriminant gives a rational root, exactly: radius 5, the ray at x = 3
/// meets the sphere at z = −4.
#[test]
fn perfect_square_root_is_rational() {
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

/// Regression: a hand-built root with a perfect-square discriminant exactly on a rounding tie of
/// `f64` (1 + 2⁻⁵³, 1 + 3·2⁻⁵³) rounds to even. Refining an enclosure can never decide a tie: the
/// old `round` doubled its precision to 2²⁰ bits and panicked.
#[test]
fn rational_quadratic_root_on_a_tie_rounds_to_even() {
    let tie = |k: u32| {
        // (t − x)(t + x) = t² − x² with x = 1 + k·2⁻⁵³: Δ = 4x², the plus root is x.
        let x =
            Rational::from(1) + Rational::from(k) / Rational::from(rug::Integer::from(1) << 53u32);
        QuadraticRoot {
            two_a: Rational::from(2),
            b: Rational::from(0),
            disc: Rational::from(4) * Rational::from(&x * &x),
            sign: 1,
        }
    };
    assert_eq!(ExactT::Quadratic(tie(1)).round::<f64>(), 1.0);
    assert_eq!(
        ExactT::Quadratic(tie(3)).round::<f64>(),
        1.0 + 2f64.powi(-51)
    );
    assert_eq!(ExactT::Quadratic(tie(1)).to_float(53), 1.0);
}

/// Regression: the ulp error's exponent is the exact value's, decided exactly. The root
/// `(4 − s + √2)/2` with `s` = √2 truncated to 400 bits is 2 + δ (δ ≈ 2⁻⁴⁰¹), but the old code
/// took the exponent from a 264-bit lower bound below 2 and reported the error of
/// 2 − 2⁻⁵² as −1 ulp instead of −0.5.
#[test]
fn ulp_error_exponent_is_decided_exactly() {
    let mut s = Float::with_val(400, 2);
    s.sqrt_round(rug::float::Round::Down);
    let s = s.to_rational().unwrap();
    let root = QuadraticRoot {
        two_a: Rational::from(2),
        b: s - Rational::from(4),
        disc: Rational::from(2),
        sign: 1,
    };
    let t = ExactT::Quadratic(root);
    assert_eq!(t.cmp_rational(&Rational::from(2)), Ordering::Greater);
    assert_eq!(ulp_error(&(2.0f64 - 2f64.powi(-52)), &t), -0.5);
    // 2 itself is below the root by δ: a tiny negative error (the old estimate, from a lower
    // bound below 2, gave a positive one).
    let at_two = ulp_error(&2.0f64, &t);
    assert!(at_two < 0.0 && at_two > -1e-100, "{at_two}");
    assert_eq!(t.to_float(53), 2.0);
}

/// ULP errors: exact values give 0, one step gives 1.
#[test]
fn ulp_error_counts_steps() {
    let e = ExactT::Rational(Rational::from((3, 1)));
    assert_eq!(ulp_error(&3.0f64, &e), 0.0);
    assert_eq!(ulp_error(&3.0f64.next_up(), &e), 1.0);
    assert_eq!(ulp_error(&3.0f32.next_down(), &e), -1.0);
    assert!(ulp_error(&f64::NAN, &e).is_nan());
    // Against an exact zero: units of 2⁻¹⁰⁷⁴, one rounding.
    let zero = ExactT::Rational(Rational::from(0));
    assert_eq!(ulp_error(&(3.0 * 2f64.powi(-1074)), &zero), 3.0);
}

/// The MPFR path never guesses: below the precision that holds a tie's polynomials exactly it
/// reports the tie undecided (naming the decision), or — when the values happen to be exact even
/// there — decides it correctly; at the ladder's precision it decides every tie exactly.
/// Coordinates near 2²⁰ on a unit lattice: their differences need 13 bits, so 8 bits decide
/// little.
#[test]
fn mpfr_path_reports_undecided_ties() {
    let mut rng = SmallRng::seed_from_u64(3);
    let grid = Grid {
        s: 1.0,
        base: [1048575.0, -1048573.0, 1048571.0],
    };
    let (mut seen, mut undecided) = (0, 0);
    for kind in [
        ShapeKind::Triangle,
        ShapeKind::Box,
        ShapeKind::Sphere,
        ShapeKind::Quadric,
    ] {
        for _ in 0..50 {
            let (label, s, r) = tie_query(kind, &grid, &mut rng);
            let Some(e) = exact_hit(&s, &r, &0.0, &f64::INFINITY) else {
                continue;
            };
            if e.feature == Feature::Interior && !label.contains("tangent") {
                continue;
            }
            let rounded = e.t.round::<f64>();
            match enclose(&s, &r, &0.0, &f64::INFINITY, 8) {
                Err(u) => {
                    assert_eq!(u.prec, 8);
                    undecided += 1;
                }
                Ok(low) => check_pair(Some(&e), None::<&f64>, &low).unwrap(),
            }
            let (high, _) = mpfr_answer(&s, &r, &0.0, &f64::INFINITY);
            check_pair(Some(&e), Some(&rounded), &high).unwrap();
            seen += 1;
        }
    }
    assert!(seen > 40, "too few ties: {seen}");
    assert!(
        undecided * 10 > seen * 8,
        "only {undecided} of {seen} ties undecided at 8 bits"
    );
}

/// Regression (a panic at 37a516b): `raycheck render scenes/slide19.toml --integrator whitted
/// --precision mp:24 --spp 4 --width 80 --height 60` spawned a shadow ray whose origin had a
/// coordinate one step from zero, which was MPFR's own `nextabove(0)` = 2^(−2³⁰), and the exact
/// quadric solve (the certified quadric's undecided case) refused an input of a billion bits
/// ("inputs of 1073741872 bits"). Minimal: a ray from a point one step off zero in `x`, in
/// `Mp<24>`, solved exactly against the unit sphere as a quadric; the answer is the one the same
/// ray from `x = 0` has, to far below f64's resolution.
#[test]
fn step_from_zero_reaches_the_exact_quadric_solve() {
    type M = Mp<24>;
    let sphere = |c: f64| {
        let mut coef: [M; 10] = std::array::from_fn(|_| M::zero());
        coef[0] = M::one();
        coef[1] = M::one();
        coef[2] = M::one();
        coef[9] = M::lit(c);
        let bounds = Aabb::new(
            Vec3::new(M::lit(-2.0), M::lit(-2.0), M::lit(-2.0)),
            Vec3::new(M::lit(2.0), M::lit(2.0), M::lit(2.0)),
        )
        .unwrap();
        Shape::from(Quadric::new(coef, bounds).unwrap())
    };
    let s = sphere(-1.0);
    let d = Vec3::new(M::zero(), M::zero(), M::lit(-1.0));
    let from = |x: M| Ray::new(Vec3::new(x, M::lit(0.5), M::lit(3.0)), d.clone());
    let tiny = M::zero().next_up();
    let e = exact_hit(&s, &from(tiny), &M::zero(), &M::infinity()).expect("a hit");
    let e0 = exact_hit(&s, &from(M::zero()), &M::zero(), &M::infinity()).expect("a hit");
    assert_eq!(e.t.round::<f64>(), e0.t.round::<f64>());
    assert!((e.t.round::<f64>() - (3.0 - 0.75f64.sqrt())).abs() < 1e-15);
}
