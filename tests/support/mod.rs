//! Shared test support: per-precision instantiation, seeded random queries, comparison helpers,
//! and the proptest strategies of the precision property suites ([`strategies`]).
//!
//! Each numerical test is written once as a generic `fn name<R: Real>()` and instantiated for
//! every precision by [`per_precision!`]. Every random choice is seeded; `PROPTEST_CASES=N`
//! scales the property suites (see [`strategies::cases`] and [`strategies::scaled`]).

#![allow(dead_code)]

pub mod strategies;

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

/// `part / whole` as a percentage with enough digits to show rare events (`0`, `1.2e-3 %`, `12.5 %`).
pub fn percent(part: u64, whole: u64) -> String {
    if whole == 0 {
        return "—".into();
    }
    if part == 0 {
        return "0".into();
    }
    let p = 100.0 * part as f64 / whole as f64;
    if p >= 0.1 {
        format!("{p:.2} %")
    } else {
        format!("{p:.1e} %")
    }
}

/// A Markdown table from a header and rows (all cells already formatted).
pub fn markdown(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        s += &format!("| {} |\n", r.join(" | "));
    }
    s
}

/// The watertight triangle test's error bounds for `ray`, mirrored step by step from
/// `shapes::triangle` (pbrt-v4's bounds after Woop et al.).
pub struct WatertightBounds<R> {
    /// `t` as the test computes it.
    pub t: R,
    /// The conservative bound: the test rejects a hit with `t ≤ δt`.
    pub delta_t: R,
    /// `4·δE/|det|`: a bound on the error of each barycentric weight `eᵢ/det` (each edge
    /// function is off by at most `δE`, their sum `det` by `3δE`, and `bᵢ ≤ 1` inside).
    pub bary_error: R,
}

/// The watertight triangle test's conservative bound `δt` on its computed `t` for `ray`, mirrored
/// step by step from `shapes::triangle` (pbrt-v4's bound after Woop et al.): the test rejects a
/// hit with `t ≤ δt`. Returns `(t, δt)` as computed in `R`, or `None` when `det` is zero.
/// The suites use it to tell a leak of the edge logic (a bug) from a rejection by the conservative
/// `t` test (a documented trade-off), and `tests/bounds.rs` checks the test never rejects a hit
/// whose exact `t` clearly exceeds this bound.
pub fn watertight_delta_t<R: Real>(
    tri: &raycheck::shapes::Triangle<R>,
    ray: &Ray<R>,
) -> Option<(R, R)> {
    watertight_bounds(tri, ray).map(|b| (b.t, b.delta_t))
}

/// All of [`WatertightBounds`] for `ray` (see [`watertight_delta_t`]).
pub fn watertight_bounds<R: Real>(
    tri: &raycheck::shapes::Triangle<R>,
    ray: &Ray<R>,
) -> Option<WatertightBounds<R>> {
    use raycheck::geometry::Vec3;
    // Permute so that the dominant direction axis is z (winding kept for d_z < 0).
    let kz = ray.d.max_abs_axis();
    let mut kx = (kz + 1) % 3;
    let mut ky = (kx + 1) % 3;
    if ray.d[kz] < R::zero() {
        std::mem::swap(&mut kx, &mut ky);
    }
    let d = ray.d.permute(kx, ky, kz);
    // Shear constants.
    let sz = R::one() / &d.z;
    let sx = d.x.clone() * &sz;
    let sy = d.y.clone() * &sz;
    // Translate, permute, shear.
    let a = (&tri.v[0] - &ray.o).permute(kx, ky, kz);
    let b = (&tri.v[1] - &ray.o).permute(kx, ky, kz);
    let c = (&tri.v[2] - &ray.o).permute(kx, ky, kz);
    let shear = |p: &Vec3<R>| {
        (
            p.x.clone() - sx.clone() * &p.z,
            p.y.clone() - sy.clone() * &p.z,
        )
    };
    let (ax, ay) = shear(&a);
    let (bx, by) = shear(&b);
    let (cx, cy) = shear(&c);
    // Edge functions, with the wide fallback at exact zeros.
    let mut u = cx.clone() * &by - cy.clone() * &bx;
    let mut v = ax.clone() * &cy - ay.clone() * &cx;
    let mut w = bx.clone() * &ay - by.clone() * &ax;
    if u.is_zero() || v.is_zero() || w.is_zero() {
        let ew = |x1: &R, y1: &R, x2: &R, y2: &R| {
            R::from_wide(&(x1.to_wide() * &y1.to_wide() - x2.to_wide() * &y2.to_wide()))
        };
        u = ew(&cx, &by, &cy, &bx);
        v = ew(&ax, &cy, &ay, &cx);
        w = ew(&bx, &ay, &by, &ax);
    }
    let det = u.clone() + &v + &w;
    if det.is_zero() {
        return None;
    }
    let az = sz.clone() * &a.z;
    let bz = sz.clone() * &b.z;
    let cz = sz * &c.z;
    let tt = u.clone() * &az + v.clone() * &bz + w.clone() * &cz;
    let inv_det = R::one() / &det;
    let t = tt * &inv_det;
    // The bound, term by term as in the library.
    let max_abs3 = |x: &R, y: &R, z: &R| x.abs().max_of(y.abs()).max_of(z.abs());
    let max_zt = max_abs3(&az, &bz, &cz);
    let max_xt = max_abs3(&ax, &bx, &cx);
    let max_yt = max_abs3(&ay, &by, &cy);
    let delta_z = R::gamma(3) * &max_zt;
    let delta_x = R::gamma(5) * (max_xt.clone() + &max_zt);
    let delta_y = R::gamma(5) * (max_yt.clone() + &max_zt);
    let delta_e =
        R::lit(2.0) * (R::gamma(2) * &max_xt * &max_yt + delta_y * &max_xt + delta_x * &max_yt);
    let max_e = max_abs3(&u, &v, &w);
    let delta_t = R::lit(3.0)
        * (R::gamma(3) * &max_e * &max_zt + delta_e.clone() * &max_zt + delta_z * &max_e)
        * inv_det.abs();
    let bary_error = R::lit(4.0) * delta_e * inv_det.abs();
    Some(WatertightBounds {
        t,
        delta_t,
        bary_error,
    })
}
