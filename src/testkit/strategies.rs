//! Seeded proptest strategies shared by the precision property suites, and the runner that makes
//! them reproducible.
//!
//! - Magnitudes are drawn log-uniformly, `10^U(lo, hi)` (pbrt-v4's `pExp`), so every decade from
//!   `10⁻⁸` to `10⁸` is as likely as any other.
//! - Every runner has a fixed seed derived from the test's name ([`runner`]): CI sees the same cases
//!   on every run, and a failure names its minimal (shrunk) input in the panic message.
//! - `RAYCHECK_TEST_SEED=S` mixes `S` into every seed ([`name_seed`]): the soak runs'
//!   random cases (scripts/soak.sh); a failure's panic names the seed that reproduces it.
//! - `PROPTEST_CASES=N` runs every property with `N` cases and scales every measurement loop by
//!   `N / 64` ([`cases`], [`scaled`]); without it the defaults keep each suite to a few minutes on
//!   two cores.

use std::fmt::Debug;

use super::aims::Aim;
use super::mesh::{self, ClosedMesh, MeshKind};
use crate::geometry::{Ray, Vec3};
use crate::mesh::{rotate, rotation_from_quaternion, Rotation};
use crate::shapes::{Aabb, Disc, Plane, Quadric, Shape, ShapeKind, Sphere, Triangle};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngAlgorithm, RngSeed, TestCaseError, TestError, TestRunner};
use rand::rngs::SmallRng;
use rand::SeedableRng;

pub use crate::mesh::f64x3::{cross, norm};

/// The reference case count that [`scaled`] measures `PROPTEST_CASES` against.
pub const REFERENCE_CASES: u32 = 64;

/// `PROPTEST_CASES` if set (and a positive integer), else `default`.
pub fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse::<u32>().ok())
        .filter(|&n| n > 0)
        .unwrap_or(default)
}

/// A measurement loop's count `n`, scaled by `PROPTEST_CASES / 64` when that is set (at least 1).
pub fn scaled(n: u64) -> u64 {
    match std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse::<u64>().ok())
    {
        Some(c) if c > 0 => (n * c / u64::from(REFERENCE_CASES)).max(1),
        _ => n,
    }
}

/// `RAYCHECK_TEST_SEED` if set (a u64): the soak runs' random seed (scripts/soak.sh), mixed
/// into every [`name_seed`] so each seeded suite sees new cases. Unset (CI), every seed is fixed.
///
/// # Panics
/// When the variable is set but is not a u64 (a soak run must not silently fall back to CI's
/// fixed seeds).
pub fn soak_seed() -> Option<u64> {
    let s = std::env::var("RAYCHECK_TEST_SEED").ok()?;
    Some(
        s.trim().parse().unwrap_or_else(|_| {
            panic!("RAYCHECK_TEST_SEED={s}: expected an unsigned 64-bit integer")
        }),
    )
}

/// A stable 64-bit hash of a name (FNV-1a), for per-test seeds; with `RAYCHECK_TEST_SEED` set,
/// the hash is mixed with that seed (through SplitMix64's finaliser, so nearby seeds give
/// unrelated streams).
pub fn name_seed(name: &str) -> u64 {
    let h = name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    match soak_seed() {
        None => h,
        Some(s) => {
            // SplitMix64's output function of s + golden-ratio increment.
            let mut z = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            h ^ z ^ (z >> 31)
        }
    }
}

/// The fixed configuration: `cases(default_cases)` cases, ChaCha seeded from `name`, no failure
/// persistence files (the seed already makes every run identical), bounded shrinking (MPFR cases
/// are slow to shrink).
pub fn config(name: &str, default_cases: u32) -> Config {
    Config {
        cases: cases(default_cases),
        failure_persistence: None,
        rng_algorithm: RngAlgorithm::ChaCha,
        rng_seed: RngSeed::Fixed(name_seed(name)),
        max_shrink_iters: 512,
        max_global_rejects: 1 << 20,
        max_local_rejects: 1 << 20,
        ..Config::default()
    }
}

/// A runner with [`config`].
pub fn runner(name: &str, default_cases: u32) -> TestRunner {
    TestRunner::new(config(name, default_cases))
}

/// Runs the property `test` on `cases(default_cases)` values of `strategy` with the fixed seed of
/// `name`; on failure panics with the reason and the minimal failing input. Generic suites pass
/// the same name in every precision, so every precision sees the same cases.
pub fn check<S>(
    name: &str,
    default_cases: u32,
    strategy: &S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) where
    S: Strategy,
    S::Value: Debug,
{
    let mut r = runner(name, default_cases);
    match r.run(strategy, test) {
        Ok(()) => {}
        Err(TestError::Fail(reason, input)) => {
            panic!(
                "{name}: property failed: {reason}\nminimal failing input: {input:#?}\n(seed: {})",
                soak_seed().map_or("fixed".into(), |s| format!("RAYCHECK_TEST_SEED={s}"))
            )
        }
        Err(TestError::Abort(reason)) => panic!("{name}: aborted: {reason}"),
    }
}

/// One value of `strategy` from `runner` (for measurement loops, which draw from the same
/// strategies as the properties but count instead of asserting).
pub fn draw<S: Strategy>(runner: &mut TestRunner, strategy: &S) -> S::Value {
    strategy
        .new_tree(runner)
        .expect("strategy rejected too many values")
        .current()
}

/// A seeded `SmallRng` for the parts of a case that are generated procedurally from a seed.
pub fn rng(seed: u64) -> SmallRng {
    SmallRng::seed_from_u64(seed)
}

/// `10^U(lo, hi)`: pbrt-v4's `pExp`.
pub fn pexp(lo: f64, hi: f64) -> impl Strategy<Value = f64> + Clone {
    (lo..hi).prop_map(|e| libm::pow(10.0, e))
}

/// `±10^U(lo, hi)`, either sign.
pub fn signed_pexp(lo: f64, hi: f64) -> impl Strategy<Value = f64> + Clone {
    (pexp(lo, hi), any::<bool>()).prop_map(|(x, neg)| if neg { -x } else { x })
}

/// A point whose coordinates are each `±10^U(lo, hi)`.
pub fn pexp_point(lo: f64, hi: f64) -> impl Strategy<Value = [f64; 3]> + Clone {
    [
        signed_pexp(lo, hi),
        signed_pexp(lo, hi),
        signed_pexp(lo, hi),
    ]
}

/// A uniformly random unit vector (from `z ∈ U(−1, 1)` and an azimuth: no rejection).
pub fn unit_vector() -> impl Strategy<Value = [f64; 3]> + Clone {
    (-1.0f64..=1.0, 0.0f64..std::f64::consts::TAU).prop_map(|(z, phi)| {
        let s = (1.0 - z * z).max(0.0).sqrt();
        [s * libm::cos(phi), s * libm::sin(phi), z]
    })
}

/// A uniformly random rotation: a uniform unit quaternion by Shoemake's method (three uniforms,
/// no rejection, so long measurement loops never run out of proptest's reject budget).
pub fn rotation() -> impl Strategy<Value = Rotation> + Clone {
    (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0).prop_map(|(u1, u2, u3)| {
        let tau = std::f64::consts::TAU;
        let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
        rotation_from_quaternion([
            a * libm::sin(tau * u2),
            a * libm::cos(tau * u2),
            b * libm::sin(tau * u3),
            b * libm::cos(tau * u3),
        ])
    })
}

/// A translation up to `10^max_exp` in a random direction: length `10^U(−8, max_exp)`, or none.
pub fn translation(max_exp: f64) -> impl Strategy<Value = [f64; 3]> + Clone {
    prop_oneof![
        1 => Just([0.0; 3]),
        7 => (unit_vector(), pexp(-8.0, max_exp)).prop_map(|(u, l)| u.map(|c| c * l)),
    ]
}

/// How to build one closed mesh: which kind, its generator's parameters and seed, and the
/// similarity transform that places it. Printing it is enough to rebuild the mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshSpec {
    /// The kind.
    pub kind: MeshKind,
    /// Longitude segments (spheres).
    pub segments: u32,
    /// Radial jitter (spheres).
    pub jitter: f64,
    /// Number of hull points (convex polyhedra).
    pub points: usize,
    /// Seed of the generator's random numbers.
    pub seed: u64,
    /// Rotation.
    pub rotation: Rotation,
    /// Uniform scale.
    pub scale: f64,
    /// Translation.
    pub translation: [f64; 3],
}

impl MeshSpec {
    /// Builds the mesh (deterministic).
    pub fn build(&self) -> ClosedMesh {
        let mut r = rng(self.seed);
        let base = match self.kind {
            MeshKind::Sphere => mesh::uv_sphere(self.segments, 1.0, self.jitter, &mut r),
            MeshKind::Cube => mesh::cube(),
            MeshKind::Tetrahedron => mesh::tetrahedron(&mut r),
            MeshKind::Convex => mesh::random_convex(self.points, &mut r),
        };
        base.transformed(&self.rotation, self.scale, self.translation)
    }
}

/// A closed mesh: a jittered sphere (3–16 segments, jitter ≤ 0.3), the cube, a random
/// tetrahedron or a random convex polyhedron (5–12 hull points), scaled by `10^U(scale_lo,
/// scale_hi)`, randomly rotated and translated by up to `10^max_translation_exp`.
pub fn mesh_spec(
    scale_lo: f64,
    scale_hi: f64,
    max_translation_exp: f64,
) -> impl Strategy<Value = MeshSpec> + Clone {
    let kind = prop_oneof![
        Just(MeshKind::Sphere),
        Just(MeshKind::Cube),
        Just(MeshKind::Tetrahedron),
        Just(MeshKind::Convex),
    ];
    (
        kind,
        3u32..=16,
        0.0f64..0.3,
        5usize..=12,
        any::<u64>(),
        rotation(),
        pexp(scale_lo, scale_hi),
        translation(max_translation_exp),
    )
        .prop_map(
            |(kind, segments, jitter, points, seed, rotation, scale, translation)| MeshSpec {
                kind,
                segments,
                jitter,
                points,
                seed,
                rotation,
                scale,
                translation,
            },
        )
}

/// How a ray leaves the inside of a mesh: its aim and the seed that picks the origin and target.
pub fn aim() -> impl Strategy<Value = Aim> + Clone {
    prop_oneof![
        Just(Aim::Random),
        Just(Aim::Vertex),
        Just(Aim::Edge),
        Just(Aim::Grazing),
    ]
}

/// A mesh and an aimed ray from inside it: `(mesh, aim, ray seed)`; the ray itself is built in the
/// precision under test by [`super::aims::inside_ray`] from the seed.
pub fn mesh_case(
    scale_lo: f64,
    scale_hi: f64,
    max_translation_exp: f64,
) -> impl Strategy<Value = (MeshSpec, Aim, u64)> + Clone {
    (
        mesh_spec(scale_lo, scale_hi, max_translation_exp),
        aim(),
        any::<u64>(),
    )
}

/// A point of a primitive to aim the first ray at, as barycentric-style parameters in `[0, 1]`.
fn aim_params() -> impl Strategy<Value = [f64; 3]> + Clone {
    [0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0]
}

/// A random primitive of `kind` with coordinates `±10^U(−8, 8)` and sizes `10^U(−4, 4)` (pbrt-v4's
/// `Triangle.Reintersect` and `TestReintersectConvex` set-ups), and a ray to it from a random
/// origin with coordinates `±10^U(−8, 8)`, aimed at a random point of it. About half the rays
/// have a unit direction, half the unnormalised `target − origin`, as pbrt-v4 does.
pub fn extreme_query(kind: ShapeKind) -> BoxedStrategy<(Shape<f64>, Ray<f64>)> {
    let origin = pexp_point(-8.0, 8.0);
    let normalise = any::<bool>();
    let shape_and_target: BoxedStrategy<(Shape<f64>, [f64; 3])> = match kind {
        ShapeKind::Triangle => (
            [
                pexp_point(-8.0, 8.0),
                pexp_point(-8.0, 8.0),
                pexp_point(-8.0, 8.0),
            ],
            aim_params(),
        )
            .prop_filter_map("degenerate triangle", |(v, u)| {
                let t = Triangle::new(
                    Vec3::from_f64(v[0]),
                    Vec3::from_f64(v[1]),
                    Vec3::from_f64(v[2]),
                )
                .ok()?;
                // pbrt-v4 skips near-degenerate triangles (|e1 × e2|² < 1e-20).
                let n = t.unnormalised_normal().to_f64();
                if n[0] * n[0] + n[1] * n[1] + n[2] * n[2] < 1e-20 {
                    return None;
                }
                // A uniform point of the triangle.
                let (s, r) = (u[0].sqrt(), u[1]);
                let b = [1.0 - s, s * (1.0 - r), s * r];
                let p = std::array::from_fn(|i| b[0] * v[0][i] + b[1] * v[1][i] + b[2] * v[2][i]);
                Some((Shape::Triangle(t), p))
            })
            .boxed(),
        ShapeKind::Sphere => (
            pexp_point(-8.0, 8.0),
            pexp(-4.0, 4.0),
            unit_vector(),
            0.0f64..0.95,
        )
            .prop_map(|(c, r, u, k)| {
                let s = Sphere::new(Vec3::from_f64(c), r).expect("valid sphere");
                (
                    Shape::Sphere(s),
                    std::array::from_fn(|i| c[i] + u[i] * r * k),
                )
            })
            .boxed(),
        ShapeKind::Plane => (pexp_point(-8.0, 8.0), unit_vector())
            .prop_filter_map("plane", |(p, n)| {
                let pl = Plane::new(&Vec3::from_f64(p), &Vec3::from_f64(n)).ok()?;
                Some((Shape::Plane(pl), p))
            })
            .boxed(),
        ShapeKind::Disc => (
            pexp_point(-8.0, 8.0),
            unit_vector(),
            pexp(-4.0, 4.0),
            unit_vector(),
            0.0f64..0.95,
        )
            .prop_filter_map("disc", |(c, n, r, u, k)| {
                let d = Disc::new(Vec3::from_f64(c), &Vec3::from_f64(n), r).ok()?;
                // A point of the disc's plane within k·r of the centre.
                let un = cross(n, u);
                let l = norm(un);
                if l < 1e-3 {
                    return None;
                }
                let p = std::array::from_fn(|i| c[i] + un[i] / l * r * k);
                Some((Shape::Disc(d), p))
            })
            .boxed(),
        ShapeKind::Box => (
            pexp_point(-8.0, 8.0),
            [pexp(-4.0, 4.0), pexp(-4.0, 4.0), pexp(-4.0, 4.0)],
            aim_params(),
        )
            .prop_filter_map("box", |(lo, ext, u)| {
                let hi = std::array::from_fn(|i| lo[i] + ext[i]);
                let b = Aabb::new(Vec3::from_f64(lo), Vec3::from_f64(hi)).ok()?;
                let p = std::array::from_fn(|i| lo[i] + u[i] * ext[i]);
                Some((Shape::Box(b), p))
            })
            .boxed(),
        ShapeKind::Quadric => (
            pexp_point(-8.0, 8.0),
            pexp(-4.0, 4.0),
            [0.5f64..2.0, 0.5f64..2.0, 0.5f64..2.0],
            [-0.3f64..0.3, -0.3f64..0.3, -0.3f64..0.3],
        )
            .prop_filter_map("quadric", |(c, s, a, x)| {
                let q = ellipsoid(c, s, a, x)?;
                Some((Shape::Quadric(Box::new(q)), c))
            })
            .boxed(),
    };
    (shape_and_target, origin, normalise)
        .prop_filter_map("ray", |((shape, target), o, normalise)| {
            let mut d: [f64; 3] = std::array::from_fn(|i| target[i] - o[i]);
            let l = norm(d);
            if !(l > 0.0 && l.is_finite()) {
                return None;
            }
            if normalise {
                d = d.map(|c| c / l);
            }
            Some((shape, Ray::from_f64(o, d)))
        })
        .boxed()
}

/// The ellipsoid `q(x − c) = s²` with the quadratic form of diagonal `a ∈ [0.5, 2]` and
/// off-diagonal terms `x ∈ [−0.3, 0.3]` (diagonally dominant, so positive definite: a convex
/// surface), clipped to the box `c ± 3s`, written as `[A..J]`.
pub fn ellipsoid(c: [f64; 3], s: f64, a: [f64; 3], x: [f64; 3]) -> Option<Quadric<f64>> {
    let [cx, cy, cz] = c;
    let [d, e, f] = x;
    let g = -2.0 * a[0] * cx - d * cy - e * cz;
    let h = -2.0 * a[1] * cy - d * cx - f * cz;
    let i = -2.0 * a[2] * cz - e * cx - f * cy;
    let j =
        a[0] * cx * cx + a[1] * cy * cy + a[2] * cz * cz + d * cx * cy + e * cx * cz + f * cy * cz
            - s * s;
    let coef = [a[0], a[1], a[2], d, e, f, g, h, i, j];
    let half = 3.0 * s;
    let bounds = Aabb::new(
        Vec3::from_f64(c.map(|v| v - half)),
        Vec3::from_f64(c.map(|v| v + half)),
    )
    .ok()?;
    Quadric::new(coef, bounds).ok()
}

/// Two triangles sharing the edge `(a, b)`, consistently oriented (the edge runs `a → b` in the
/// first and `b → a` in the second), planar or folded about the edge, placed by a random
/// similarity transform; with the parameters of a ray through a point of the shared edge.
#[derive(Clone, Debug, PartialEq)]
pub struct PairSpec {
    /// Local apex of the first triangle, `(u, v)` with `v > 0`, in the plane `z = 0`.
    pub apex_a: [f64; 2],
    /// Local apex of the second triangle, `(u, −v)` side, and its height `z` (0 = planar).
    pub apex_b: [f64; 3],
    /// Rotation.
    pub rotation: Rotation,
    /// Scale.
    pub scale: f64,
    /// Translation.
    pub translation: [f64; 3],
    /// Seed for the edge point and the ray origin.
    pub seed: u64,
    /// Angle between the ray and the pair's plane, radians: `None` for a random direction.
    pub grazing: Option<f64>,
}

impl PairSpec {
    /// The four vertices `a, b, c, d` in `f64` (first triangle `a, b, c`, second `b, a, d`).
    pub fn vertices(&self) -> [[f64; 3]; 4] {
        let local = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [self.apex_a[0], self.apex_a[1], 0.0],
            [self.apex_b[0], -self.apex_b[1], self.apex_b[2]],
        ];
        local.map(|p| {
            let r = rotate(&self.rotation, p.map(|c| c * self.scale));
            std::array::from_fn(|i| r[i] + self.translation[i])
        })
    }
}

/// A triangle pair sharing an edge (half planar, half folded by up to ±0.5 of the edge length),
/// scaled by `10^U(scale_lo, scale_hi)`, rotated, translated by up to `10^max_translation_exp`;
/// a third of the rays graze the pair at `10^U(−7, −1)` radians.
pub fn pair_spec(
    scale_lo: f64,
    scale_hi: f64,
    max_translation_exp: f64,
) -> impl Strategy<Value = PairSpec> + Clone {
    (
        [-0.5f64..1.5, 0.1f64..1.5],
        [-0.5f64..1.5, 0.1f64..1.5],
        prop_oneof![Just(0.0), -0.5f64..0.5],
        rotation(),
        pexp(scale_lo, scale_hi),
        translation(max_translation_exp),
        any::<u64>(),
        prop_oneof![2 => Just(None), 1 => pexp(-7.0, -1.0).prop_map(Some)],
    )
        .prop_map(
            |(a, b, h, rotation, scale, translation, seed, grazing)| PairSpec {
                apex_a: a,
                apex_b: [b[0], b[1], h],
                rotation,
                scale,
                translation,
                seed,
                grazing,
            },
        )
}
