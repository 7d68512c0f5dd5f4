//! The checks behind every fuzz target, shared with `tests/fuzz_regressions.rs`.
//!
//! This file is compiled twice: into the fuzz crate (as `raycheck_fuzz::common`, through
//! `fuzz/src/lib.rs`) and into the main crate's test `tests/fuzz_regressions.rs` (through
//! `#[path]`). A corpus file or a crash input therefore goes through exactly the same decoding and
//! the same checks under `cargo test` as under libFuzzer. That is why it uses only crates the main
//! crate already depends on (`raycheck`, `rug`, `toml`) and not `arbitrary`: the case types decode
//! themselves from bytes ([`Bytes`]), and the fuzz crate implements `arbitrary::Arbitrary` for them
//! by handing the input to that same decoder.
//!
//! ## Input format
//! A case is a mode byte, then the case's fields in order. Every number is 9 bytes: a selector
//! byte and 8 payload bytes (little-endian, missing bytes read as 0). The selector picks how the
//! payload becomes an `f64` ([`number`]): raw bits (NaN, ±∞, subnormals, anything), small
//! integers, short dyadics or log-uniform magnitudes. The mode ([`Bytes::new`]) restricts three
//! cases in four to the finite, moderate selectors, so that the fuzzer reaches real hits and exact
//! edge cases, not only NaNs. [`encode`] writes a value back as raw bits, for seeds.
//!
//! ## Precisions
//! Each case is built in every `full` rung of raycheck's precision list (`f32`, `f64`, `Mp<53>`,
//! `Mp<256>`; each value correctly rounded, then validated by the primitive's own constructor,
//! which may reject it),
//! and every formulation of the family runs on it.

#![allow(dead_code)]

use std::cmp::Ordering;
use std::path::Path;

use raycheck::geometry::{Ray, Vec3};
use raycheck::oracle::{exact_hit, Feature};
use raycheck::real::Real;
use raycheck::shapes::{
    cast_real, Aabb, BoxMethod, Disc, Formulation, Hit, Plane, Quadric, Shape, ShapeKind, Sphere,
    Triangle, TriangleMethod,
};
use rug::Rational;

// ---------------------------------------------------------------------------------------------
// Decoding
// ---------------------------------------------------------------------------------------------

/// A cursor over the fuzz input; reads past the end give zeros (as `arbitrary` does), so every
/// input, even an empty one, decodes to a case.
pub struct Bytes<'a> {
    data: &'a [u8],
    /// Every number of the case in a sane range (see [`Bytes::new`]).
    sane: bool,
}

impl<'a> Bytes<'a> {
    /// Reads a case from the start of `data`. Its first byte is the case's *mode*: when its low
    /// two bits are not both 0 (three inputs in four), every number of the case is drawn from
    /// the finite, moderately sized selectors 2–6 of [`number`], so the fuzzer spends most of its
    /// time on cases that can hit and that the watertight check can judge; mode 0 lets every
    /// number be anything (raw bits included), and is what [`encode`] writes.
    #[must_use]
    pub fn new(data: &'a [u8]) -> Self {
        let mut b = Bytes { data, sane: false };
        b.sane = b.u8() & 3 != 0;
        b
    }

    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    /// The next 8 bytes as a little-endian `u64`, zero-padded.
    pub fn u64(&mut self) -> u64 {
        let mut buf = [0u8; 8];
        let n = self.data.len().min(8);
        buf[..n].copy_from_slice(&self.data[..n]);
        self.data = &self.data[n..];
        u64::from_le_bytes(buf)
    }

    /// One number: a selector byte and 8 payload bytes, mapped by [`number`].
    pub fn num(&mut self) -> f64 {
        let sel = self.u8();
        let bits = self.u64();
        number(if self.sane { 2 + sel % 5 } else { sel }, bits)
    }

    /// Three numbers.
    pub fn vec3(&mut self) -> [f64; 3] {
        [self.num(), self.num(), self.num()]
    }
}

/// Maps a selector and a payload to an `f64`:
/// - `0`: the raw bits (any `f64`: NaN, ±∞, ±0, subnormals, huge values);
/// - `1`: the low 32 bits as a raw `f32` (its extremes and subnormals, exactly);
/// - `2`: a small integer in `[−8, 8]` (exact coordinates: rays through vertices and edges);
/// - `3`: a short dyadic `m / 2^k`, `|m| < 2^15`, `k < 40` (exact, few significant bits);
/// - `4`, `5`: `±(1 + f)·2^e` with `|e| ≤ 8` (the unit-scale scenes everybody renders);
/// - `6`: the same with `|e| ≤ 64` (pbrt's `10^U(−8,8)` and beyond: far from the origin, tiny
///   features);
/// - `7`: the same with `|e| ≤ 1000` (the whole `f64` range, overflowing `f32`).
#[must_use]
pub fn number(sel: u8, bits: u64) -> f64 {
    // A log-uniform magnitude: the top bit is the sign, the next 16 bits pick the exponent and the
    // low 52 bits the fraction.
    let logu = |emax: i64| {
        let sign = if bits >> 63 == 1 { -1.0 } else { 1.0 };
        let e = ((bits >> 47) & 0xffff) as i64 % (2 * emax + 1) - emax;
        let frac = f64::from_bits(0x3ff0_0000_0000_0000 | (bits & ((1 << 52) - 1)));
        sign * frac * 2f64.powi(e as i32)
    };
    match sel % 8 {
        0 => f64::from_bits(bits),
        1 => f64::from(f32::from_bits(bits as u32)),
        2 => (bits % 17) as f64 - 8.0,
        3 => {
            let m = f64::from((bits & 0xffff) as u16 as i16 >> 1);
            m / 2f64.powi(((bits >> 16) % 40) as i32)
        }
        4 | 5 => logu(8),
        6 => logu(64),
        _ => logu(1000),
    }
}

/// The 9-byte encoding of `x` that decodes back to exactly `x` in a mode-0 case (selector 0, raw
/// bits): how seeds are written.
#[must_use]
pub fn encode(x: f64) -> [u8; 9] {
    let mut out = [0u8; 9];
    out[1..].copy_from_slice(&x.to_bits().to_le_bytes());
    out
}

/// The mode byte of an encoded case: every number as its raw bits.
pub const MODE_EXACT: u8 = 0;

/// Appends the encodings of `xs` to `out`.
pub fn encode_all(out: &mut Vec<u8>, xs: &[f64]) {
    for &x in xs {
        out.extend_from_slice(&encode(x));
    }
}

// ---------------------------------------------------------------------------------------------
// Rays and cases
// ---------------------------------------------------------------------------------------------

/// The ray part of every intersector case.
#[derive(Clone, Debug, PartialEq)]
pub struct RayCase {
    /// Bit 0: aim the ray at a point of the primitive (`d = target − o`, the target built from
    /// `aim` by the family); bit 1: normalise `d` (in `f64`); bits 2–3: the `t` range —
    /// `0`: `(0, ∞)`, `1`: `(t_min, t_max)` as decoded, `2`: `(−∞, ∞)`, `3`: `(t_min, ∞)`.
    pub flags: u8,
    /// Origin.
    pub o: [f64; 3],
    /// Direction (used when not aiming).
    pub d: [f64; 3],
    /// Parameters of the aimed-at point (family-specific, see each `target`).
    pub aim: [f64; 3],
    /// Lower bound of the open `t` interval (when the flags say so).
    pub t_min: f64,
    /// Upper bound (when the flags say so).
    pub t_max: f64,
}

impl RayCase {
    /// Reads a ray case.
    pub fn decode(b: &mut Bytes<'_>) -> Self {
        RayCase {
            flags: b.u8(),
            o: b.vec3(),
            d: b.vec3(),
            aim: b.vec3(),
            t_min: b.num(),
            t_max: b.num(),
        }
    }

    /// Appends its encoding.
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.push(self.flags);
        encode_all(out, &self.o);
        encode_all(out, &self.d);
        encode_all(out, &self.aim);
        encode_all(out, &[self.t_min, self.t_max]);
    }

    /// The `f64` ray and `t` range; `target` is the aimed-at point when bit 0 is set.
    #[must_use]
    pub fn build(&self, target: Option<[f64; 3]>) -> (Ray<f64>, f64, f64) {
        let d = match target {
            Some(p) if self.flags & 1 == 1 => sub(p, self.o),
            _ => self.d,
        };
        let d = if self.flags & 2 == 2 {
            let l = dot(d, d).sqrt();
            [d[0] / l, d[1] / l, d[2] / l]
        } else {
            d
        };
        let (t_min, t_max) = match (self.flags >> 2) & 3 {
            0 => (0.0, f64::INFINITY),
            1 => (self.t_min, self.t_max),
            2 => (f64::NEG_INFINITY, f64::INFINITY),
            _ => (self.t_min, f64::INFINITY),
        };
        (Ray::from_f64(self.o, d), t_min, t_max)
    }
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn mul(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

/// A sphere case.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereCase {
    /// Centre.
    pub center: [f64; 3],
    /// Radius.
    pub radius: f64,
    /// The ray; aiming targets `center + radius·aim/|aim|` (on the sphere).
    pub ray: RayCase,
}

/// A plane case.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneCase {
    /// A point of the plane.
    pub point: [f64; 3],
    /// Normal (any length).
    pub normal: [f64; 3],
    /// The ray; aiming targets `point + aim` projected onto the plane.
    pub ray: RayCase,
}

/// A disc case.
#[derive(Clone, Debug, PartialEq)]
pub struct DiscCase {
    /// Centre.
    pub center: [f64; 3],
    /// Normal (any length).
    pub normal: [f64; 3],
    /// Radius.
    pub radius: f64,
    /// The ray; aiming targets `center + aim` projected onto the disc's plane (in or out).
    pub ray: RayCase,
}

/// A triangle case.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleCase {
    /// Bit 0: `v[1]` and `v[2]` are edge vectors from `v[0]` (a small triangle far away).
    pub flags: u8,
    /// The vertices (or `v0` and two edge vectors).
    pub v: [[f64; 3]; 3],
    /// The ray; aiming targets `v0 + aim₀·(v1 − v0) + aim₁·(v2 − v0)`.
    pub ray: RayCase,
}

/// A clipped-quadric case.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadricCase {
    /// Bit 0: the coefficients describe a centred quadric (see [`QuadricCase::coefficients`]);
    /// bit 1: the bounds are `center ± |max|` (a box around the centre).
    pub flags: u8,
    /// Ten numbers.
    pub coef: [f64; 10],
    /// Clip box lower corner.
    pub min: [f64; 3],
    /// Clip box upper corner.
    pub max: [f64; 3],
    /// The ray; aiming targets `aim` itself.
    pub ray: RayCase,
}

/// A box case.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxCase {
    /// Bit 0: sort each axis so that `min ≤ max` (otherwise the constructor may reject it).
    pub flags: u8,
    /// Lower corner.
    pub min: [f64; 3],
    /// Upper corner.
    pub max: [f64; 3],
    /// The ray; aiming targets `min + aim ⊙ (max − min)` (in the box for `aim ∈ [0, 1]³`).
    pub ray: RayCase,
}

impl SphereCase {
    /// Decodes a case from fuzz bytes.
    #[must_use]
    pub fn decode(data: &[u8]) -> Self {
        let b = &mut Bytes::new(data);
        SphereCase {
            center: b.vec3(),
            radius: b.num(),
            ray: RayCase::decode(b),
        }
    }
    /// The bytes that decode to this case.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut out = vec![MODE_EXACT];
        encode_all(&mut out, &self.center);
        encode_all(&mut out, &[self.radius]);
        self.ray.encode(&mut out);
        out
    }
    fn target(&self) -> [f64; 3] {
        let l = dot(self.ray.aim, self.ray.aim).sqrt();
        add(self.center, scale(self.ray.aim, self.radius / l))
    }
}

impl PlaneCase {
    /// Decodes a case from fuzz bytes.
    #[must_use]
    pub fn decode(data: &[u8]) -> Self {
        let b = &mut Bytes::new(data);
        PlaneCase {
            point: b.vec3(),
            normal: b.vec3(),
            ray: RayCase::decode(b),
        }
    }
    /// The bytes that decode to this case.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut out = vec![MODE_EXACT];
        encode_all(&mut out, &self.point);
        encode_all(&mut out, &self.normal);
        self.ray.encode(&mut out);
        out
    }
    fn target(&self) -> [f64; 3] {
        let n = self.normal;
        let a = self.ray.aim;
        add(self.point, sub(a, scale(n, dot(a, n) / dot(n, n))))
    }
}

impl DiscCase {
    /// Decodes a case from fuzz bytes.
    #[must_use]
    pub fn decode(data: &[u8]) -> Self {
        let b = &mut Bytes::new(data);
        DiscCase {
            center: b.vec3(),
            normal: b.vec3(),
            radius: b.num(),
            ray: RayCase::decode(b),
        }
    }
    /// The bytes that decode to this case.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut out = vec![MODE_EXACT];
        encode_all(&mut out, &self.center);
        encode_all(&mut out, &self.normal);
        encode_all(&mut out, &[self.radius]);
        self.ray.encode(&mut out);
        out
    }
    fn target(&self) -> [f64; 3] {
        let n = self.normal;
        let a = self.ray.aim;
        add(self.center, sub(a, scale(n, dot(a, n) / dot(n, n))))
    }
}

impl TriangleCase {
    /// Decodes a case from fuzz bytes.
    #[must_use]
    pub fn decode(data: &[u8]) -> Self {
        let b = &mut Bytes::new(data);
        TriangleCase {
            flags: b.u8(),
            v: [b.vec3(), b.vec3(), b.vec3()],
            ray: RayCase::decode(b),
        }
    }
    /// The bytes that decode to this case.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut out = vec![MODE_EXACT, self.flags];
        for v in &self.v {
            encode_all(&mut out, v);
        }
        self.ray.encode(&mut out);
        out
    }
    /// The three vertices in `f64`.
    #[must_use]
    pub fn vertices(&self) -> [[f64; 3]; 3] {
        let [v0, v1, v2] = self.v;
        if self.flags & 1 == 1 {
            [v0, add(v0, v1), add(v0, v2)]
        } else {
            [v0, v1, v2]
        }
    }
    fn target(&self) -> [f64; 3] {
        let [v0, v1, v2] = self.vertices();
        let [b1, b2, _] = self.ray.aim;
        add(v0, add(scale(sub(v1, v0), b1), scale(sub(v2, v0), b2)))
    }
}

impl QuadricCase {
    /// Decodes a case from fuzz bytes.
    #[must_use]
    pub fn decode(data: &[u8]) -> Self {
        let b = &mut Bytes::new(data);
        let flags = b.u8();
        let coef = std::array::from_fn(|_| b.num());
        QuadricCase {
            flags,
            coef,
            min: b.vec3(),
            max: b.vec3(),
            ray: RayCase::decode(b),
        }
    }
    /// The bytes that decode to this case.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut out = vec![MODE_EXACT, self.flags];
        encode_all(&mut out, &self.coef);
        encode_all(&mut out, &self.min);
        encode_all(&mut out, &self.max);
        self.ray.encode(&mut out);
        out
    }
    /// The coefficients `A..J`. With bit 0 of the flags the ten numbers are read as
    /// `[a, b, c, dxy, exz, fyz, cx, cy, cz, k]` of `a(x−cx)² + b(y−cy)² + c(z−cz)² +
    /// dxy(x−cx)(y−cy) + exz(x−cx)(z−cz) + fyz(y−cy)(z−cz) − k` and expanded (in `f64`): ellipsoids,
    /// cylinders, cones and hyperboloids anywhere, which the fuzzer then hits.
    #[must_use]
    pub fn coefficients(&self) -> [f64; 10] {
        if self.flags & 1 == 0 {
            return self.coef;
        }
        let [a, b, c, d, e, f, cx, cy, cz, k] = self.coef;
        [
            a,
            b,
            c,
            d,
            e,
            f,
            -2.0 * a * cx - d * cy - e * cz,
            -2.0 * b * cy - d * cx - f * cz,
            -2.0 * c * cz - e * cx - f * cy,
            a * cx * cx + b * cy * cy + c * cz * cz + d * cx * cy + e * cx * cz + f * cy * cz - k,
        ]
    }
    /// The clip box corners.
    #[must_use]
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        if self.flags & 2 == 0 {
            return (self.min, self.max);
        }
        let c = [self.coef[6], self.coef[7], self.coef[8]];
        let h = self.max.map(f64::abs);
        (sub(c, h), add(c, h))
    }
}

impl BoxCase {
    /// Decodes a case from fuzz bytes.
    #[must_use]
    pub fn decode(data: &[u8]) -> Self {
        let b = &mut Bytes::new(data);
        BoxCase {
            flags: b.u8(),
            min: b.vec3(),
            max: b.vec3(),
            ray: RayCase::decode(b),
        }
    }
    /// The bytes that decode to this case.
    #[must_use]
    pub fn encode(&self) -> Vec<u8> {
        let mut out = vec![MODE_EXACT, self.flags];
        encode_all(&mut out, &self.min);
        encode_all(&mut out, &self.max);
        self.ray.encode(&mut out);
        out
    }
    /// The corners, sorted per axis when bit 0 of the flags is set.
    #[must_use]
    pub fn corners(&self) -> ([f64; 3], [f64; 3]) {
        if self.flags & 1 == 0 {
            return (self.min, self.max);
        }
        let lo = std::array::from_fn(|i| self.min[i].min(self.max[i]));
        let hi = std::array::from_fn(|i| self.min[i].max(self.max[i]));
        (lo, hi)
    }
}

// ---------------------------------------------------------------------------------------------
// Entry points: one per target
// ---------------------------------------------------------------------------------------------

/// Runs `f::<R>()` for each precision under test: the `full` rungs of raycheck's one list
/// (`f32`, `f64`, `Mp<53>`, `Mp<256>`; the decoded values correctly rounded to each).
macro_rules! each_precision {
    ($f:ident ( $($arg:expr),* )) => {
        raycheck::each_precision_call!($f($($arg),*))
    };
}

/// The `sphere` target.
pub fn check_sphere(c: &SphereCase) {
    fn run<R: Real>(c: &SphereCase) {
        let Ok(s) = Sphere::new(v3::<R>(c.center), r::<R>(c.radius)) else {
            return;
        };
        check_all(&Shape::Sphere(s), &c.ray, Some(c.target()), true);
    }
    each_precision!(run(c));
}

/// The `plane` target.
pub fn check_plane(c: &PlaneCase) {
    fn run<R: Real>(c: &PlaneCase) {
        let Ok(p) = Plane::new(&v3::<R>(c.point), &v3::<R>(c.normal)) else {
            return;
        };
        let given = normal_given_ok::<R>(c.normal);
        check_all(&Shape::Plane(p), &c.ray, Some(c.target()), given);
    }
    each_precision!(run(c));
}

/// The `disc` target.
pub fn check_disc(c: &DiscCase) {
    fn run<R: Real>(c: &DiscCase) {
        let Ok(d) = Disc::new(v3::<R>(c.center), &v3::<R>(c.normal), r::<R>(c.radius)) else {
            return;
        };
        let given = normal_given_ok::<R>(c.normal);
        check_all(&Shape::Disc(d), &c.ray, Some(c.target()), given);
    }
    each_precision!(run(c));
}

/// The `triangle` target.
pub fn check_triangle(c: &TriangleCase) {
    fn run<R: Real>(c: &TriangleCase) {
        let [v0, v1, v2] = c.vertices();
        let Ok(t) = Triangle::new(v3::<R>(v0), v3::<R>(v1), v3::<R>(v2)) else {
            return;
        };
        check_all(&Shape::Triangle(t), &c.ray, Some(c.target()), true);
    }
    each_precision!(run(c));
}

/// The `quadric` target.
pub fn check_quadric(c: &QuadricCase) {
    fn run<R: Real>(c: &QuadricCase) {
        let (min, max) = c.bounds();
        let Ok(bounds) = Aabb::new(v3::<R>(min), v3::<R>(max)) else {
            return;
        };
        let Ok(q) = Quadric::new(c.coefficients().map(r::<R>), bounds) else {
            return;
        };
        check_all(&Shape::Quadric(q), &c.ray, Some(c.ray.aim), true);
    }
    each_precision!(run(c));
}

/// The `box` target.
pub fn check_box(c: &BoxCase) {
    fn run<R: Real>(c: &BoxCase) {
        let (min, max) = c.corners();
        let Ok(b) = Aabb::new(v3::<R>(min), v3::<R>(max)) else {
            return;
        };
        let target = add(min, mul(c.ray.aim, sub(max, min)));
        check_all(&Shape::Box(b), &c.ray, Some(target), true);
    }
    each_precision!(run(c));
}

/// True when the normal `n` as given, rounded to `R`, lies in [`normal_window`], so that the
/// constructor's normalisation is accurate.
fn normal_given_ok<R: Real>(n: [f64; 3]) -> bool {
    in_window::<R>(max_abs(v3::<R>(n).to_f64()))
}

/// `x` correctly rounded to `R`.
fn r<R: Real>(x: f64) -> R {
    cast_real::<f64, R>(&x)
}

/// `v` correctly rounded to `R`.
fn v3<R: Real>(v: [f64; 3]) -> Vec3<R> {
    Vec3::<f64>::from_f64(v).cast()
}

// ---------------------------------------------------------------------------------------------
// The intersector checks
// ---------------------------------------------------------------------------------------------

/// Builds the ray in `R` and runs every formulation of the shape's family through [`check_hit`];
/// then the cross-formulation checks ([`check_robust_slabs_superset`], [`check_watertight`]).
///
/// `given_normal_ok` says whether the normal a plane or disc was given (rounded to `R`) can be
/// normalised accurately in `R` ([`normal_window`]); when it cannot, the constructor's normalised
/// normal need not be unit (see `plane_normal_too_small_to_normalise_is_not_unit` in
/// `tests/fuzz_regressions.rs`) and `normal-unit` is not checked.
pub fn check_all<R: Real>(
    shape: &Shape<R>,
    rc: &RayCase,
    target: Option<[f64; 3]>,
    given_normal_ok: bool,
) {
    let (ray, t_min, t_max) = rc.build(target);
    let ray: Ray<R> = ray.cast();
    let (t_min, t_max): (R, R) = (r(t_min), r(t_max));
    let mut hits = Vec::new();
    for f in Formulation::ALL {
        if f.kind() != shape.kind() {
            continue;
        }
        let hit = shape.intersect(f, &ray, &t_min, &t_max);
        check_hit(
            shape,
            f,
            &ray,
            &t_min,
            &t_max,
            hit.as_ref(),
            given_normal_ok,
        );
        hits.push((f, hit));
    }
    if shape.kind() == ShapeKind::Box {
        check_robust_slabs_superset(shape, &ray, &t_min, &t_max, &hits);
    }
    if let Shape::Triangle(tri) = shape {
        let wt = hits
            .iter()
            .find(|(f, _)| *f == Formulation::Triangle(TriangleMethod::Watertight))
            .map(|(_, h)| h.is_some())
            .expect("watertight ran");
        check_watertight(tri, &ray, &t_min, &t_max, wt);
    }
}

/// Prints everything needed to reproduce a failure, then panics (libFuzzer records the input).
macro_rules! fail {
    ($check:expr, $shape:expr, $f:expr, $ray:expr, $t_min:expr, $t_max:expr, $hit:expr, $($msg:tt)*) => {
        panic!(
            "check `{}` failed for {} in {}: {}\n  shape: {:?}\n  ray: {:?}\n  t range: ({:?}, {:?})\n  hit: {:?}",
            $check, $f, R::NAME, format!($($msg)*), $shape, $ray, $t_min, $t_max, $hit
        )
    };
}

/// The exponent window of `R` as `f64` magnitudes `(lo, hi)`: a vector whose largest component
/// magnitude lies in `[lo, hi]` can be squared, summed and normalised without overflow or
/// underflow spoiling the result (`lo = √(min normal)·2^(BITS/2 + 4)`, `hi = √max / 2`). `(0, ∞)`
/// for MPFR types, whose exponent range no fuzz input can leave.
#[must_use]
pub fn normal_window<R: Real>() -> (f64, f64) {
    let max = R::max_finite().to_f64();
    if !max.is_finite() {
        return (0.0, f64::INFINITY);
    }
    let emax = max.log2().ceil() as i32; // 128 for f32, 1024 for f64
    let lo = 2f64.powi((2 - emax) / 2 + (R::MANTISSA_BITS / 2) as i32 + 4);
    let hi = 2f64.powi(emax / 2 - 1);
    (lo, hi)
}

/// The largest finite value of `R` as an `f64` (`∞` for MPFR types: no fuzz input overflows
/// them).
#[must_use]
pub fn overflow_limit<R: Real>() -> f64 {
    R::max_finite().to_f64()
}

fn max_abs(v: [f64; 3]) -> f64 {
    v[0].abs().max(v[1].abs()).max(v[2].abs())
}

/// True when a vector with largest component magnitude `m` can be normalised accurately in `R`
/// (never the zero vector).
fn in_window<R: Real>(m: f64) -> bool {
    let (lo, hi) = normal_window::<R>();
    m > 0.0 && m >= lo && m <= hi
}

/// True when none of the products the triangle formulations form can over- or underflow in `R`:
/// with `A = max|vᵢ − o|`, `E = max|vᵢ − vⱼ|`, `D = max|d|` (componentwise), each of `A`, `E`,
/// `D` lies in [`normal_window`] and the cubic terms (`(o − v)·(d × e)`, `d·((vᵢ − o) × (vⱼ −
/// o))`, `e·(e × d)`) stay below `max/16`; and the Möller–Trumbore determinant `e₁·(d × e₂)`,
/// exactly, is at least `16/max` (its reciprocal is finite). Outside, a non-finite point or
/// barycentric is the type's limit.
fn triangle_products_ok<R: Real>(tri: &Triangle<R>, ray: &Ray<R>) -> bool {
    let limit = overflow_limit::<R>();
    let o = ray.o.to_f64();
    let v: Vec<[f64; 3]> = tri.v.iter().map(Vec3::to_f64).collect();
    let a = v.iter().map(|p| max_abs(sub(*p, o))).fold(0.0, f64::max);
    let e = [(0, 1), (1, 2), (2, 0)]
        .iter()
        .map(|&(i, j)| max_abs(sub(v[i], v[j])))
        .fold(0.0, f64::max);
    let d = max_abs(ray.d.to_f64());
    let cubic = (a * a * d).max(a * d * e).max(e * e * d);
    let (Some(q), Some(dq)) = (
        tri.v
            .iter()
            .map(Vec3::to_rational)
            .collect::<Option<Vec<Q3>>>(),
        ray.d.to_rational(),
    ) else {
        return false;
    };
    let e1 = qsub(&q[1], &q[0]);
    let e2 = qsub(&q[2], &q[0]);
    let det = qdot(&e1, &qcross(&dq, &e2)).to_f64().abs();
    in_window::<R>(a)
        && in_window::<R>(e)
        && in_window::<R>(d)
        && cubic <= limit / 16.0
        && det >= 16.0 / limit
}

/// The checks every reported hit must pass, each named in its failure message:
/// - `invalid-ray-misses`: a ray with a NaN/∞ component or a zero direction never hits (the
///   documented contract of every intersector, so callers need not pre-filter);
/// - `t-in-open-range`: `t_min < t < t_max` strictly (the same comparison the BVH and the offset
///   strategies rely on; NaN fails it);
/// - `point-finite`: the hit point is finite, unless its exact value `o + t·d`, the product
///   `t·d`, or (triangles) `Σ|vᵢ|` reaches `R`'s overflow range, or (spheres) `o + t·d − c` is
///   outside [`normal_window`] (Haines's re-projection divides by `|p − c|`, which is then 0 or
///   overflows): those are the type's limits, not bugs;
/// - `normal-unit`: the normal is finite with `| |n|² − 1 | ≤ 2^(7−BITS)`, unless the vector it
///   normalises (the face normal, `p − c`, `∇Q(p)`, a plane's or disc's given normal) has its
///   largest component outside [`normal_window`], where squaring it over- or underflows in `R`;
/// - `box-normal-axis`: a box normal is exactly `±eᵢ`;
/// - `p-error-sane`: for a finite point, `p_error` has no NaN and no negative component (`+∞` is
///   a valid bound); for quadrics only where `∇Q(p)` is in range (as for `normal-unit`);
/// - `bary-sane` (triangles): the barycentrics are finite, each `≥ −2^(4−BITS)`, and sum to 1
///   within `2^(5−BITS)`, unless the triangle's products leave `R`'s range.
pub fn check_hit<R: Real>(
    shape: &Shape<R>,
    f: Formulation,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: Option<&Hit<R>>,
    given_normal_ok: bool,
) {
    let Some(h) = hit else { return };
    if !ray.is_valid() {
        fail!(
            "invalid-ray-misses",
            shape,
            f,
            ray,
            t_min,
            t_max,
            h,
            "invalid ray reported a hit"
        );
    }
    if !(h.t > *t_min && h.t < *t_max) {
        fail!(
            "t-in-open-range",
            shape,
            f,
            ray,
            t_min,
            t_max,
            h,
            "t = {:?} not strictly inside",
            h.t
        );
    }
    let limit = overflow_limit::<R>();
    let t = h.t.to_f64();
    let o = ray.o.to_f64();
    let d = ray.d.to_f64();
    let td = scale(d, t);
    // Magnitudes of the hit point as o + t·d computes it (before any snapping or re-projection).
    let p_ray = [
        o[0].abs() + td[0].abs(),
        o[1].abs() + td[1].abs(),
        o[2].abs() + td[2].abs(),
    ];
    // o + t·d and o + t·d − c exactly as R computes them (the formulations' own intermediates).
    let p_ray_r = ray.at(&h.t);
    let mut p_big = max_abs(p_ray) >= limit / 8.0;
    match shape {
        Shape::Triangle(tri) => {
            let s: [f64; 3] =
                std::array::from_fn(|i| tri.v.iter().map(|v| v.to_f64()[i].abs()).sum::<f64>());
            p_big |= max_abs(s) >= limit / 8.0 || !triangle_products_ok(tri, ray);
        }
        Shape::Sphere(s) => {
            // Haines re-projects c + (p − c)·r/|p − c|: when o + t·d rounds to (or next to) the
            // centre — a sphere smaller than the spacing of R at the hit — that is 0/0 and the
            // point is NaN. A precision limit, not a bug in the root finding (see
            // `tests/fuzz_regressions.rs`, `haines_sphere_below_resolution_gives_nan_point`).
            let local = (&p_ray_r - &s.center).to_f64();
            p_big |= !in_window::<R>(max_abs(local));
        }
        _ => {}
    }
    if !h.p.is_finite() && !p_big {
        fail!(
            "point-finite",
            shape,
            f,
            ray,
            t_min,
            t_max,
            h,
            "non-finite point with every magnitude in range"
        );
    }
    // The vector each formulation normalises, in f64, and whether normalising it in R is exact
    // enough to promise a unit normal.
    let normal_ok = match shape {
        Shape::Triangle(tri) => face_normal_ok(tri),
        Shape::Sphere(s) => {
            let local = (&p_ray_r - &s.center).to_f64();
            // Haines re-projects: it normalises (p − c)·r/|p − c|, whose size is the radius.
            in_window::<R>(max_abs(local))
                && in_window::<R>(s.radius.to_f64())
                && in_window::<R>(max_abs((&h.p - &s.center).to_f64()))
        }
        Shape::Quadric(q) => {
            // ∇Q at the reported point, evaluated in f64 (exact enough to place it in R's range).
            let qf = Quadric::<f64>::from_parts(
                std::array::from_fn(|i| q.coef[i].to_f64()),
                Vec3::from_f64(q.origin.to_f64()),
                Aabb {
                    min: Vec3::from_f64(q.bounds.min.to_f64()),
                    max: Vec3::from_f64(q.bounds.max.to_f64()),
                },
            );
            let g = qf.gradient(&Vec3::from_f64(h.p.to_f64())).to_f64();
            let m = max_abs(g);
            m.is_finite() && in_window::<R>(m) && in_window::<R>(max_abs(h.p.to_f64()))
        }
        // The stored normal was normalised by the constructor, from the given one.
        Shape::Plane(_) | Shape::Disc(_) => given_normal_ok,
        // Box normals are exact.
        Shape::Box(_) => true,
    };
    if normal_ok {
        if let Some(err) = unit_error(&h.n) {
            if err > pow2(7 - R::MANTISSA_BITS as i32) {
                fail!(
                    "normal-unit",
                    shape,
                    f,
                    ray,
                    t_min,
                    t_max,
                    h,
                    "| |n|² − 1 | = {err:e}"
                );
            }
        } else {
            fail!(
                "normal-unit",
                shape,
                f,
                ray,
                t_min,
                t_max,
                h,
                "non-finite normal"
            );
        }
    }
    if let Shape::Box(_) = shape {
        let n = h.n.to_f64();
        let ones = n.iter().filter(|c| c.abs() == 1.0).count();
        let zeros = n.iter().filter(|c| **c == 0.0).count();
        if !(ones == 1 && zeros == 2) {
            fail!(
                "box-normal-axis",
                shape,
                f,
                ray,
                t_min,
                t_max,
                h,
                "normal is not ±eᵢ"
            );
        }
    }
    // A non-finite point (legitimate, see above) has no meaningful bound; nor has a quadric hit
    // whose gradient leaves R's range (its certified bound then makes no claim; the first-order
    // bound it replaced was ∞/∞ there, see `quadric_gradient_overflow_gives_nan_bound` in
    // tests/fuzz_regressions.rs).
    let bound_applies = h.p.is_finite() && (normal_ok || !matches!(shape, Shape::Quadric(_)));
    for e in [&h.p_error.x, &h.p_error.y, &h.p_error.z] {
        if bound_applies && (e.is_nan() || (e.is_sign_negative() && !e.is_zero())) {
            fail!(
                "p-error-sane",
                shape,
                f,
                ray,
                t_min,
                t_max,
                h,
                "p_error component {e:?}"
            );
        }
    }
    if let (Shape::Triangle(tri), Some(b)) = (shape, &h.bary) {
        // Only where no product of the formulations can over- or underflow.
        if triangle_products_ok(tri, ray) && face_normal_ok(tri) {
            let bf: Vec<f64> = b.iter().map(Real::to_f64).collect();
            let tol = pow2(4 - R::MANTISSA_BITS as i32);
            // The sum exactly (an f64 sum would round away Mp<64>'s last bits).
            let sum_err = b
                .iter()
                .map(Real::to_rational)
                .sum::<Option<Rational>>()
                .map(|q| (q - 1u32).abs().to_f64());
            let sum = bf.iter().sum::<f64>();
            if bf.iter().any(|x| *x < -tol) || sum_err.is_none_or(|e| e > 2.0 * tol) {
                fail!(
                    "bary-sane",
                    shape,
                    f,
                    ray,
                    t_min,
                    t_max,
                    h,
                    "barycentrics {bf:?} (sum {sum})"
                );
            }
        }
    }
}

fn pow2(e: i32) -> f64 {
    2f64.powi(e)
}

/// `| |n|² − 1 |` computed exactly (rationals), `None` for a non-finite `n`.
fn unit_error<R: Real>(n: &Vec3<R>) -> Option<f64> {
    let q = n.to_rational()?;
    let mut s = Rational::from(&q[0] * &q[0]);
    s += Rational::from(&q[1] * &q[1]);
    s += Rational::from(&q[2] * &q[2]);
    s -= 1;
    Some(s.abs().to_f64())
}

/// True when the face normal can be normalised accurately in `R`: both the exact
/// `(v1 − v0) × (v2 − v0)` of the vertices as represented and the one `R` computes (from rounded
/// edge vectors, which can differ from it completely: `v1 − v0` may round away the only
/// difference between two long edges) lie in [`normal_window`]. See
/// `triangle_normal_of_rounded_edges_underflows` in `tests/fuzz_regressions.rs`.
fn face_normal_ok<R: Real>(tri: &Triangle<R>) -> bool {
    in_window::<R>(exact_cross(tri)) && in_window::<R>(max_abs(tri.unnormalised_normal().to_f64()))
}

/// Largest component magnitude of the exact face normal `(v1 − v0) × (v2 − v0)` of the triangle
/// as represented in `R`.
fn exact_cross<R: Real>(tri: &Triangle<R>) -> f64 {
    let v: Vec<[Rational; 3]> = tri
        .v
        .iter()
        .map(|p| p.to_rational().expect("constructor checked finiteness"))
        .collect();
    let e1 = qsub(&v[1], &v[0]);
    let e2 = qsub(&v[2], &v[0]);
    let c = qcross(&e1, &e2);
    c.iter().map(|x| x.to_f64().abs()).fold(0.0, f64::max)
}

type Q3 = [Rational; 3];

fn qsub(a: &Q3, b: &Q3) -> Q3 {
    std::array::from_fn(|i| Rational::from(&a[i] - &b[i]))
}

fn qdot(a: &Q3, b: &Q3) -> Rational {
    let mut s = Rational::from(&a[0] * &b[0]);
    s += Rational::from(&a[1] * &b[1]);
    s += Rational::from(&a[2] * &b[2]);
    s
}

fn qcross(a: &Q3, b: &Q3) -> Q3 {
    let c = |i: usize, j: usize| Rational::from(&a[i] * &b[j]) - Rational::from(&a[j] * &b[i]);
    [c(1, 2), c(2, 0), c(0, 1)]
}

/// `robust-slabs-superset`: Ize's robust slabs only *widen* the overlap test (`t_far` scaled up),
/// and both formulations pick the same `t` from the same span, so whenever the plain slabs hit,
/// the robust slabs hit at exactly the same `t`. A violation means the widening lost a hit.
fn check_robust_slabs_superset<R: Real>(
    shape: &Shape<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hits: &[(Formulation, Option<Hit<R>>)],
) {
    let get = |m| {
        hits.iter()
            .find(|(f, _)| *f == Formulation::Box(m))
            .and_then(|(_, h)| h.as_ref())
    };
    if let Some(plain) = get(BoxMethod::Slabs) {
        let same = get(BoxMethod::RobustSlabs).is_some_and(|r| r.t == plain.t);
        if !same {
            fail!(
                "robust-slabs-superset",
                shape,
                Formulation::Box(BoxMethod::RobustSlabs),
                ray,
                t_min,
                t_max,
                get(BoxMethod::RobustSlabs),
                "plain slabs hit at t = {:?}",
                plain.t
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The watertight triangle against the oracle
// ---------------------------------------------------------------------------------------------

/// What the exact answer says with a margin large enough that the watertight algorithm, in `R`,
/// must agree: `Some(true)` must hit, `Some(false)` must miss, `None` no claim.
///
/// The exact quantities are the algorithm's own, in rationals: with `a = v − o` permuted so that
/// `z` is the dominant axis of `d`, the sheared coordinates `x = a_x − (d_x/d_z)·a_z`,
/// `y = a_y − (d_y/d_z)·a_z`, `z = a_z/d_z`, the 2D edge functions `eₖ`, their sum `det`, the
/// barycentrics `bₖ = eₖ/det` and `t = Σ eₖ·zₖ / det` (and `bₖ`, `t` must equal the oracle's
/// `exact_hit` answer: `exact-sheared-agrees-with-oracle`).
///
/// **The margin.** Rounding `v − o`, the shear and the products perturbs each edge function by at
/// most about `48·u·A²`, with `u = 2^−BITS` and `A` the largest `|vᵢ − o|` component (Woop et al.
/// §4; pbrt-v4's δe). Its sign, and so the inside/outside decision, is therefore right whenever
/// `|bₖ|·|det| > 48·u·A²`. We claim only with twenty times that and at least `10⁻³`:
/// `m = max(10⁻³, 1024·u·A²/|det|)`. The exact hit is *clearly inside* when every `bₖ ≥ m`, and
/// *clearly outside* when some `bₖ ≤ −m` (then another is `≥ (1 + m)/2`, so the computed signs
/// must differ). For `t` the error is about `(18 + 300·A²/|det|)·u·Z`, `Z = max |zₖ|` (pbrt-v4's
/// δt), and the algorithm deliberately rejects hits whose `t` is not provably above its own bound,
/// so a hit is claimed only when `t` clears `max(t_min, 0)` and `t_max` by
/// `M = 10⁻³·|t| + 4096·u·Z·(1 + (A² + A·Z)/|det|)`; the `A·Z` term is there because that bound
/// (δx = γ(5)·(max|x| + max|z|)) adds lengths to ray parameters, so it grows as `|d|` shrinks (see
/// `tests/fuzz_regressions.rs`). Clearly inside with `t` clearly outside the range by `M` is a
/// claimed miss.
///
/// No claim either when a magnitude leaves `R`'s exponent range (overflow or underflow in the
/// algorithm's intermediates): `A` and `|d|` must be in [`normal_window`], `A²·Z` and
/// `|det|·(|t_min| + |t_max|)` below `max/2^12` (finite bounds only).
#[must_use]
pub fn watertight_claim<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<bool> {
    if !ray.is_valid() {
        return None;
    }
    let o = ray.o.to_rational()?;
    let d = ray.d.to_rational()?;
    let v: Vec<Q3> = tri
        .v
        .iter()
        .map(|p| p.to_rational())
        .collect::<Option<_>>()?;
    // The dominant axis, as the algorithm picks it (exact comparisons of |d_i|).
    let kz = ray.d.max_abs_axis();
    let (kx, ky) = ((kz + 1) % 3, (kz + 2) % 3);
    let sx = Rational::from(&d[kx] / &d[kz]);
    let sy = Rational::from(&d[ky] / &d[kz]);
    let sheared: Vec<(Rational, Rational, Rational)> = v
        .iter()
        .map(|p| {
            let a = qsub(p, &o);
            let x = &a[kx] - Rational::from(&sx * &a[kz]);
            let y = &a[ky] - Rational::from(&sy * &a[kz]);
            let z = Rational::from(&a[kz] / &d[kz]);
            (x, y, z)
        })
        .collect();
    let e = |i: usize, j: usize| {
        // Edge function of the edge (i, j): twice the signed area of (0, vᵢ, vⱼ) in 2D.
        let (xi, yi, _) = &sheared[i];
        let (xj, yj, _) = &sheared[j];
        Rational::from(xi * yj) - Rational::from(yi * xj)
    };
    let es = [e(1, 2), e(2, 0), e(0, 1)];
    let det = Rational::from(&es[0] + &es[1]) + &es[2];
    if det == 0 {
        return None;
    }
    let b: [Rational; 3] = std::array::from_fn(|k| Rational::from(&es[k] / &det));
    let mut tt = Rational::new();
    for (k, (_, _, z)) in sheared.iter().enumerate() {
        tt += Rational::from(&es[k] * z);
    }
    let t = Rational::from(&tt / &det);

    // exact-sheared-agrees-with-oracle: an independent exact derivation must agree with the
    // oracle's rational Möller–Trumbore whenever the oracle reports a hit, and the oracle must
    // report one when this derivation says the hit is inside and in range.
    let shape = Shape::Triangle(tri.clone());
    let oracle = exact_hit(&shape, ray, t_min, t_max);
    let qmin = t_min.to_rational();
    let qmax = t_max.to_rational();
    let above_min = qmin
        .as_ref()
        .map_or(!t_min.is_nan() && t_min.is_sign_negative(), |m| t > *m);
    let below_max = qmax
        .as_ref()
        .map_or(!t_max.is_nan() && !t_max.is_sign_negative(), |m| t < *m);
    let inside_exact = b.iter().all(|x| *x >= 0) && above_min && below_max;
    // (The oracle once stood 2^2000 in for an infinite t_max and missed hits beyond it; see
    // `oracle_infinite_t_max_admits_huge_t` in tests/fuzz_regressions.rs.)
    match &oracle {
        Some(h) => {
            let ob = h.bary.as_ref().expect("triangle hits carry barycentrics");
            let ot = h.t.cmp_rational(&t);
            assert!(
                *ob == b && ot == Ordering::Equal,
                "check `exact-sheared-agrees-with-oracle` failed: oracle {h:?}, sheared b = {b:?}, t = {t}\n  triangle: {tri:?}\n  ray: {ray:?}"
            );
            let zeros = b.iter().filter(|x| **x == 0).count();
            let feature_ok = match h.feature {
                Feature::Interior => zeros == 0,
                Feature::Edge(_) => zeros == 1,
                Feature::Vertex(_) => zeros == 2,
                Feature::Boundary => false,
            };
            assert!(feature_ok, "check `exact-sheared-agrees-with-oracle` failed: feature {:?} for b = {b:?}", h.feature);
        }
        None => assert!(
            !inside_exact,
            "check `exact-sheared-agrees-with-oracle` failed: oracle misses, sheared b = {b:?}, t = {t} in range\n  triangle: {tri:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})"
        ),
    }

    // Magnitudes, in f64 (a generous threshold needs no exactness).
    let u = pow2(-(R::MANTISSA_BITS as i32));
    let a_mag = v
        .iter()
        .map(|p| {
            qsub(p, &o)
                .iter()
                .map(|c| c.to_f64().abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    let z_mag = sheared
        .iter()
        .map(|(_, _, z)| z.to_f64().abs())
        .fold(0.0, f64::max);
    let det_f = det.to_f64().abs();
    let d_mag = max_abs(ray.d.to_f64());
    let limit = overflow_limit::<R>();
    let (lo, hi) = normal_window::<R>();
    // The magnitudes are f64 estimates: for `Mp`, whose exponent range dwarfs f64's, they can
    // overflow to ∞ (then κ below would read 0 and claim a margin that is not there), so an
    // estimate that is not finite makes no claim.
    let finite = [a_mag, z_mag, det_f, a_mag * a_mag * z_mag]
        .iter()
        .all(|x| x.is_finite());
    // The sheared depths and `t` must stay in the window too: a depth below it makes `T = Σ eᵢ·zᵢ`
    // underflow in `R` (a triangle 10⁻⁵⁵ in front of the origin has `t` = 0 in f32, a miss that no
    // margin can be claimed against).
    let tf_abs = t.to_f64().abs();
    let depth_ok = (z_mag == 0.0 || z_mag >= lo) && (tf_abs == 0.0 || tf_abs >= lo);
    let range_ok = finite
        && depth_ok
        && a_mag >= lo
        && a_mag <= hi
        && d_mag >= lo
        && d_mag <= hi
        && det_f > 0.0
        && a_mag * a_mag * z_mag <= limit / 4096.0
        && [t_min, t_max]
            .iter()
            .all(|x| !x.to_f64().is_finite() || det_f * x.to_f64().abs() <= limit / 4096.0);
    if !range_ok {
        return None;
    }
    let kappa = a_mag * a_mag / det_f;
    let m = (1024.0 * u * kappa).max(1e-3);
    let bf: Vec<f64> = b.iter().map(Rational::to_f64).collect();
    if bf.iter().any(|x| *x <= -m) && m < 0.25 {
        return Some(false);
    }
    if !bf.iter().all(|x| *x >= m) {
        return None;
    }
    let tf = t.to_f64();
    let margin =
        1e-3 * tf.abs() + 4096.0 * u * z_mag * (1.0 + (a_mag * a_mag + a_mag * z_mag) / det_f);
    let lo_t = t_min.to_f64().max(0.0);
    let hi_t = t_max.to_f64();
    if t_min.is_nan() || t_max.is_nan() {
        // Nothing is inside a range with a NaN end.
        return Some(false);
    }
    if tf - lo_t > margin && hi_t - tf > margin {
        return Some(true);
    }
    if tf < t_min.to_f64() - margin || tf > hi_t + margin {
        return Some(false);
    }
    None
}

/// `watertight-agrees-with-oracle`: wherever [`watertight_claim`] claims an answer, the watertight
/// formulation gives it (a watertight intersector must not leak or invent hits away from edges).
pub fn check_watertight<R: Real>(tri: &Triangle<R>, ray: &Ray<R>, t_min: &R, t_max: &R, hit: bool) {
    if let Some(claim) = watertight_claim(tri, ray, t_min, t_max) {
        assert!(
            claim == hit,
            "check `watertight-agrees-with-oracle` failed in {}: exact answer with margin says {}, watertight says {}\n  triangle: {tri:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})",
            R::NAME,
            if claim { "hit" } else { "miss" },
            if hit { "hit" } else { "miss" },
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Scene and OBJ
// ---------------------------------------------------------------------------------------------

/// True when a scene text may name a `mesh` (and so make the parser open a file): the word
/// appears literally, or a backslash could spell it through a TOML escape (`\u006d…`, a
/// line-ending backslash inside a multi-line string). Such inputs are skipped, so the fuzzer never
/// reads files.
#[must_use]
pub fn may_name_mesh(text: &str) -> bool {
    text.contains('\\') || text.to_ascii_lowercase().contains("mesh")
}

/// The `scene` target: `parse_scene` never panics, and a scene it accepts is usable:
/// - `scene-no-panic`: any UTF-8 text gives `Ok` or `Err`;
/// - `scene-values-valid`: every accepted coordinate is finite and within `MAX_COORDINATE`, every
///   radius positive, the resolution within `1..=MAX_RESOLUTION`, material and area-light indices
///   in range (what the validator promises the renderer);
/// - `scene-builds`: the scene builds in `f64` and `f32` (BVH included) and the camera's centre
///   and corner rays trace through `closest` and `occluded` without panicking, every hit in range.
///
/// Inputs that could name a mesh are skipped ([`may_name_mesh`]); `dir` is the folder the file
/// "lives" in (the fuzz target gives it an empty temporary folder as a second guard).
pub fn check_scene(text: &str, dir: &Path) {
    use raycheck::scene::{parse_scene, Geometry, LightSpec, MAX_COORDINATE, MAX_RESOLUTION};
    if may_name_mesh(text) {
        return;
    }
    let Ok(scene) = parse_scene(text, &dir.join("fuzz.toml")) else {
        return;
    };
    let fin = |x: f64| x.is_finite() && x.abs() <= MAX_COORDINATE;
    let fin3 = |v: &[f64; 3]| v.iter().all(|x| fin(*x));
    let cam = &scene.camera;
    assert!(
        fin3(&cam.origin) && fin3(&cam.target) && fin3(&cam.up),
        "check `scene-values-valid` failed: camera {cam:?}"
    );
    assert!(
        (1..=MAX_RESOLUTION).contains(&cam.width) && (1..=MAX_RESOLUTION).contains(&cam.height),
        "check `scene-values-valid` failed: resolution {}×{}",
        cam.width,
        cam.height
    );
    for s in &scene.shapes {
        assert!(
            s.material < scene.materials.len(),
            "check `scene-values-valid` failed: material index {} of {}",
            s.material,
            scene.materials.len()
        );
        let ok = match &s.geometry {
            Geometry::Sphere { center, radius } => fin3(center) && fin(*radius) && *radius > 0.0,
            Geometry::Plane { point, normal } => fin3(point) && fin3(normal),
            Geometry::Disc {
                center,
                normal,
                radius,
            } => fin3(center) && fin3(normal) && fin(*radius) && *radius > 0.0,
            Geometry::Triangles(ts) => ts.iter().all(|t| t.iter().all(fin3)),
            Geometry::Box { min, max } => fin3(min) && fin3(max),
            Geometry::Quadric {
                coefficients,
                origin,
                min,
                max,
            } => {
                coefficients.iter().all(|x| x.is_finite()) && fin3(origin) && fin3(min) && fin3(max)
            }
        };
        assert!(ok, "check `scene-values-valid` failed: shape {s:?}");
    }
    for l in &scene.lights {
        if let LightSpec::Area { shape, .. } = l {
            assert!(
                *shape < scene.shapes.len(),
                "check `scene-values-valid` failed: area light on shape {shape} of {}",
                scene.shapes.len()
            );
        }
    }
    trace_scene::<f64>(&scene);
    trace_scene::<f32>(&scene);
}

/// Builds the scene in `R` and traces the camera's centre and corner rays (`scene-builds`).
fn trace_scene<R: Real>(spec: &raycheck::scene::LoadedScene) {
    use raycheck::scene::{IntersectConfig, Scene};
    let scene = Scene::<R>::build(spec, IntersectConfig::default());
    let (w, h) = (spec.camera.width, spec.camera.height);
    let t_min = R::zero();
    let t_max = R::infinity();
    for (x, y) in [(w / 2, h / 2), (0, 0), (w - 1, h - 1)] {
        let ray = scene.camera.pixel_center_ray(x, y);
        if let Some(hit) = scene.closest(&ray, &t_min, &t_max, None) {
            assert!(
                hit.hit.t > t_min && hit.hit.t < t_max,
                "check `scene-builds` failed: scene hit t = {:?} out of range",
                hit.hit.t
            );
            assert!(
                (hit.prim as usize) < scene.prims.len(),
                "check `scene-builds` failed: prim {} of {}",
                hit.prim,
                scene.prims.len()
            );
        }
        let _ = scene.occluded(&ray, &t_min, &t_max, None);
    }
}

/// The `obj` target: `parse_obj` never panics (`obj-no-panic`), and every triangle it returns has
/// finite coordinates (`obj-finite`: the pre-pass promises to reject `nan`/`inf`, which `tobj`
/// would accept as floats).
pub fn check_obj(text: &str) {
    let Ok(mesh) = raycheck::scene::obj::parse_obj(text, Path::new("fuzz.obj")) else {
        return;
    };
    assert!(
        !mesh.triangles.is_empty(),
        "check `obj-finite` failed: Ok with no triangles"
    );
    for (i, t) in mesh.triangles.iter().enumerate() {
        assert!(
            t.iter().flatten().all(|x| x.is_finite()),
            "check `obj-finite` failed: triangle {i} = {t:?}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Dispatch by target name (for the corpus test)
// ---------------------------------------------------------------------------------------------

/// Every target name, in the order `scripts/fuzz.sh` runs them.
pub const TARGETS: [&str; 8] = [
    "sphere", "plane", "disc", "triangle", "quadric", "box", "scene", "obj",
];

/// Runs the checks of target `name` on the raw input bytes, exactly as the fuzz target does.
///
/// # Panics
/// When a check fails, or for an unknown target name.
pub fn check_bytes(name: &str, data: &[u8], scratch_dir: &Path) {
    match name {
        "sphere" => check_sphere(&SphereCase::decode(data)),
        "plane" => check_plane(&PlaneCase::decode(data)),
        "disc" => check_disc(&DiscCase::decode(data)),
        "triangle" => check_triangle(&TriangleCase::decode(data)),
        "quadric" => check_quadric(&QuadricCase::decode(data)),
        "box" => check_box(&BoxCase::decode(data)),
        "scene" => {
            if let Ok(text) = std::str::from_utf8(data) {
                check_scene(text, scratch_dir);
            }
        }
        "obj" => check_obj(&String::from_utf8_lossy(data)),
        other => panic!("unknown fuzz target `{other}`"),
    }
}
