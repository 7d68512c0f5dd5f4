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
//! Each case is built in `f32`, `f64` and `Mp<64>` (see `each_precision!` for why not the
//! precision list's rungs; each value correctly rounded, then validated by the primitive's own constructor,
//! which may reject it),
//! and every formulation of the family runs on it.

#![allow(dead_code)]

use std::cmp::Ordering;
use std::path::Path;

use raycheck::geometry::{Ray, Vec3};
use raycheck::oracle::{exact_hit, ExactT, Feature};
use raycheck::real::Real;
use raycheck::shapes::{
    cast_real, Aabb, BoxMethod, Disc, DiscMethod, Formulation, Hit, Plane, PlaneMethod, Quadric,
    QuadricMethod, Shape, ShapeKind, Sphere, SphereMethod, Triangle, TriangleMethod,
};
use rug::{Float, Rational};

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

/// Runs `f::<R>()` for each precision under test: `f64`, `f32`, `Mp<64>` (the decoded values
/// correctly rounded to each).
macro_rules! each_precision {
    // f32, f64 and Mp<64>: the precisions the exact judgement's bounds were derived and fuzzed
    // for. Not the precision list's `full` rungs (`each_precision_call!`): in Mp<256> the judge's
    // f64-estimated t bound is below the formulation's last-ulp error (plane/hesse, a subnormal
    // direction: 0.7 ulp off against a 0.55-ulp bound), a false claim of the judge, not of the
    // library. Back to the list once the judge's bounds are computed in the type itself.
    ($f:ident ( $($arg:expr),* )) => {{
        $f::<f64>($($arg),*);
        $f::<f32>($($arg),*);
        $f::<raycheck::real::Mp<64>>($($arg),*);
    }};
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
    let skip = SKIP_EXACT_JUDGEMENT.load(std::sync::atomic::Ordering::Relaxed);
    let claims = if skip {
        Claims { claims: Vec::new() }
    } else {
        Claims::new(shape, &ray, &t_min, &t_max)
    };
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
        if let Err(msg) = claims.judge(f, &ray, hit.as_ref()) {
            panic!(
                "{msg}\n  formulation: {f} in {}\n  shape: {shape:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})\n  hit: {hit:?}",
                R::NAME
            );
        }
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
        if !skip {
            check_watertight_pair(tri, &ray, &t_min, &t_max, wt);
        }
    }
}

/// `watertight-exact-edges` and `watertight-no-leak` ([`judge_watertight_pair`]) for the triangle
/// and its [`neighbour`] across the edge the ray passes nearest (the smallest exact edge function),
/// `hit` being the watertight formulation's answer for `tri`.
pub fn check_watertight_pair<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: bool,
) {
    let Some((_, mags)) = watertight_exact_edges(tri, ray) else {
        return;
    };
    let k = (0..3)
        .min_by(|&a, &b| mags[a].total_cmp(&mags[b]))
        .expect("three edges");
    let result = match neighbour(tri, k) {
        Some(nb) => {
            let hit_b = nb
                .intersect(TriangleMethod::Watertight, ray, t_min, t_max)
                .is_some();
            judge_watertight_pair(tri, &nb, ray, t_min, t_max, hit, hit_b)
        }
        None => judge_watertight_edges(tri, ray, t_min, t_max, hit),
    };
    if let Err(msg) = result {
        panic!("{msg}\n  triangle: {tri:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})");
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

/// [`normal_window`] of `R` intersected with that of `f64`: the magnitudes whose `f64`
/// estimates (products of a few of them included) neither underflow nor overflow in `f64`, so
/// that a bound evaluated in `f64` from them means what it says. Only MPFR types, whose own
/// window is unbounded, are narrowed by it (a margin `4096·u·Z·κ` of an `Mp<64>` triangle at
/// 10⁻³¹⁰ underflowed to 0 in `f64`, and claimed a hit that the formulation's conservative test
/// rightly refused: `watertight_margin_underflow_in_f64_is_no_claim`).
#[must_use]
pub fn est_window<R: Real>() -> (f64, f64) {
    let (lo, hi) = normal_window::<R>();
    let (lo64, hi64) = normal_window::<f64>();
    (lo.max(lo64), hi.min(hi64))
}

/// True when `m` lies in [`est_window`] (and is not 0).
fn in_est_window<R: Real>(m: f64) -> bool {
    let (lo, hi) = est_window::<R>();
    m > 0.0 && m >= lo && m <= hi
}

/// True when the exact `|t|` (as `f64`) can be claimed about: far from underflow in `f64` and in
/// `R` (an f32 quadric root at −7·10⁻³⁹, subnormal, came out as 0:
/// `exact_claim_needs_t_above_underflow`), and below `R`'s overflow range.
fn t_ok<R: Real>(tf: f64) -> bool {
    est_ok(tf)
        && tf >= pow2(R::MANTISSA_BITS as i32) * min_normal::<R>()
        && within(tf, overflow_limit::<R>() / 16.0)
}

/// True when an `f64` estimate that a bound divides by is finite and far from `f64`'s underflow
/// (its relative error is then `f64`'s own, which `SLACK` covers).
fn est_ok(x: f64) -> bool {
    x.is_finite() && x.abs() >= pow2(-900)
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
///   within `2^(5−BITS)`, unless the triangle's products leave `R`'s range (or, for the
///   watertight formulation, its own `det` has no finite reciprocal, as for `point-finite`).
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
    // The watertight formulation's barycentrics are its edge functions times 1/det, with det
    // its own sheared sum: when that det is below 1/max (subnormal, while the exact
    // Möller–Trumbore determinant `triangle_products_ok` looks at is not), 1/det is ∞ and the
    // barycentrics and the point are ∞/NaN (`watertight_det_below_reciprocal_range_gives_nan_point`).
    // A limit of R (the formulation then has no finite barycentrics to give), not checked here.
    let wt_det_tiny = match (shape, f) {
        (Shape::Triangle(tri), Formulation::Triangle(TriangleMethod::Watertight)) => tri
            .watertight_bounds(ray)
            .is_some_and(|b| !(R::one() / &b.det).is_finite()),
        _ => false,
    };
    p_big |= wt_det_tiny;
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
    // Nor where the point's magnitudes reach R's overflow range (`p_big`): the bound's interval
    // residual then overflows too, ∞ − ∞ (an f32 plane through y = −f32::MAX:
    // `plane_bound_at_the_overflow_limit_is_exempt`).
    let bound_applies =
        h.p.is_finite() && !p_big && (normal_ok || !matches!(shape, Shape::Quadric(_)));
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
        if triangle_products_ok(tri, ray) && face_normal_ok(tri) && !wt_det_tiny {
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
    let parts = watertight_parts(tri, ray, t_min, t_max)?;
    let (bf, m) = (&parts.b, parts.m);
    if bf.iter().any(|x| *x <= -m) && m < 0.25 {
        return Some(false);
    }
    if !bf.iter().all(|x| *x >= m) {
        return None;
    }
    parts.t_clear
}

/// The exact quantities behind [`watertight_claim`], where its magnitude conditions hold.
struct WatertightParts {
    /// The exact barycentrics `bₖ = eₖ/det`, in `f64`.
    b: Vec<f64>,
    /// The barycentric margin `m`.
    m: f64,
    /// `Some(true)` when the exact `t` is inside `(max(t_min, 0), t_max)` by the margin `M`,
    /// `Some(false)` when outside the range by `M` (or a bound is NaN), `None` in between.
    t_clear: Option<bool>,
}

/// [`watertight_claim`]'s exact derivation (and its `exact-sheared-agrees-with-oracle` check);
/// `None` where a magnitude condition fails.
fn watertight_parts<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<WatertightParts> {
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
    let (lo, hi) = est_window::<R>();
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
        // Nor may the products underflow: `T = Σ eᵢ·zᵢ` (≈ det·t) and the edge functions lose
        // up to η each there, which the margin covers only while η ≪ u·|det|·Z (an f64 triangle
        // at 10⁻¹²⁵ has T ≈ 10⁻³⁷⁵, i.e. 0: `watertight_claim_skips_underflowing_products`).
        && det_f >= 1024.0 * min_normal::<R>()
        && u * det_f * z_mag >= 1024.0 * min_normal::<R>()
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
    let tf = t.to_f64();
    let margin =
        1e-3 * tf.abs() + 4096.0 * u * z_mag * (1.0 + (a_mag * a_mag + a_mag * z_mag) / det_f);
    let lo_t = t_min.to_f64().max(0.0);
    let hi_t = t_max.to_f64();
    let t_clear = if t_min.is_nan() || t_max.is_nan() {
        // Nothing is inside a range with a NaN end.
        Some(false)
    } else if tf - lo_t > margin && hi_t - tf > margin {
        Some(true)
    } else if tf < t_min.to_f64() - margin || tf > hi_t + margin {
        Some(false)
    } else {
        None
    };
    Some(WatertightParts { b: bf, m, t_clear })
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
// Every formulation against the exact answer
// ---------------------------------------------------------------------------------------------
//
// For spheres, planes, discs, quadrics and boxes, [`exact_claim`] derives from the exact answer
// (the oracle's rational algebra, `raycheck::oracle`) what the formulation *must* report wherever
// a margin certifies it: its own rounding error, bounded a priori from the magnitudes it works
// with, cannot move the decision across. [`judge`] then compares the formulation's hit with that
// claim: hit/miss equal, `t` the nearest exact root within the bound, the hit point within the
// bound of `o + t·d`, the normal the exact one. Where no margin certifies the answer (tangent
// rays, hits within the error of a range end, a box edge, magnitudes outside `R`'s range) there
// is no claim, and only the sanity checks of [`check_hit`] apply.
//
// The bounds are Higham's (`γ(n) = n·u/(1 − n·u)`, `u = 2^−BITS`) on the formulation's own
// sequence of operations, evaluated in `f64` from exact values; `SLACK` absorbs that evaluation.
// Underflow adds at most `η` (the least subnormal of `R`, 0 for MPFR) per operation, which the
// bounds add explicitly; overflow is excluded by the magnitude windows.

/// `x ≤ bound`, false when either is NaN: every bound test is written this way round, so that
/// a NaN makes no claim and fails no answer silently.
fn within(x: f64, bound: f64) -> bool {
    x <= bound
}

/// Relative slack on every bound evaluated in `f64` (its own rounding is ~10⁻¹⁶).
const SLACK: f64 = 1.0 + 1.0 / 1024.0;

/// Higham's `γ(n)` for unit roundoff `u`.
fn gam(n: f64, u: f64) -> f64 {
    n * u / (1.0 - n * u)
}

/// The unit roundoff `u = 2^−BITS` of `R`.
fn unit<R: Real>() -> f64 {
    pow2(-(R::MANTISSA_BITS as i32))
}

/// The least positive (subnormal) value of `R` as an `f64`: the absolute error one underflowing
/// operation can add (0 for MPFR types, whose exponent range no fuzz input leaves).
fn eta<R: Real>() -> f64 {
    if overflow_limit::<R>().is_finite() {
        R::zero().next_up().to_f64()
    } else {
        0.0
    }
}

/// Set by the ignored test `exact_judgement_cost` (`tests/fuzz_regressions.rs`) to measure what
/// the exact judgement costs; never set by the fuzz targets.
pub static SKIP_EXACT_JUDGEMENT: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// The smallest normal value of `R` as an `f64` (0 for MPFR types).
fn min_normal<R: Real>() -> f64 {
    let max = overflow_limit::<R>();
    if !max.is_finite() {
        return 0.0;
    }
    pow2(2 - max.log2().ceil() as i32)
}

/// The working precision for differences of exact values (far below any bound of `R`).
fn diff_prec<R: Real>() -> u32 {
    2 * R::MANTISSA_BITS + 128
}

fn f3(q: &Q3) -> [f64; 3] {
    [q[0].to_f64(), q[1].to_f64(), q[2].to_f64()]
}

fn abs3(v: [f64; 3]) -> [f64; 3] {
    v.map(f64::abs)
}

fn norm(v: [f64; 3]) -> f64 {
    dot(v, v).sqrt()
}

/// `x − q` for an exact `x`, rounded to `f64`: exactly for a rational `x`, otherwise from
/// `xf`, its value at high precision ([`high`]; computed once per root, since each costs an
/// MPFR square root).
fn exact_minus(x: &ExactT, xf: &Float, q: &Rational) -> f64 {
    match x {
        ExactT::Rational(t) => Rational::from(t - q).to_f64(),
        ExactT::Quadratic(_) => Float::with_val(xf.prec(), xf - q).to_f64(),
    }
}

/// `x` at [`diff_prec`] bits (far below any bound of `R`), accurate to about that many bits.
///
/// Not `ExactT::to_float`: for a quadratic root that encloses `−b ± √Δ` at a fixed working
/// precision, and when the two terms cancel the enclosure is far wider than an ulp (a quadric
/// root of 10⁵ read as −10⁹¹: `exact_root_is_refined_under_cancellation`). Here the enclosure is
/// refined, doubling the precision, until it is `2^−(prec − 8)` tight relative to its value.
fn high<R: Real>(x: &ExactT) -> Float {
    let prec = diff_prec::<R>();
    match x {
        ExactT::Rational(q) => Float::with_val(prec, q),
        ExactT::Quadratic(r) => {
            let mut p = prec;
            loop {
                let (lo, hi) = r.enclose(p);
                let width = Float::with_val(prec, &hi - &lo);
                let tight = width.is_zero() || {
                    let mut rel = Float::with_val(prec, lo.abs_ref()) >> (prec - 8);
                    rel -= &width;
                    rel.is_sign_positive()
                };
                if tight || p >= 1 << 18 {
                    return Float::with_val(prec, &lo);
                }
                p *= 2;
            }
        }
    }
}

/// Where the exact `x` lies relative to the bound `b` of `R`, with margin `tol`: `Greater` when
/// `x > b + tol`, `Less` when `x < b − tol`, `None` within the margin or for a NaN bound.
fn side<R: Real>(x: &ExactT, xf: &Float, b: &R, tol: f64) -> Option<Ordering> {
    match b.to_rational() {
        Some(q) => {
            let diff = exact_minus(x, xf, &q);
            if diff > tol {
                Some(Ordering::Greater)
            } else if diff < -tol {
                Some(Ordering::Less)
            } else {
                None
            }
        }
        None if b.is_nan() => None,
        None if b.is_sign_negative() => Some(Ordering::Greater),
        None => Some(Ordering::Less),
    }
}

/// `Some(true)` when the exact `x` is in `(t_min, t_max)` by the margin `tol`, `Some(false)` when
/// it is outside by `tol` (or a bound is NaN: every formulation's open-range test then fails),
/// `None` in between.
fn range_claim<R: Real>(x: &ExactT, xf: &Float, t_min: &R, t_max: &R, tol: f64) -> Option<bool> {
    if t_min.is_nan() || t_max.is_nan() {
        return Some(false);
    }
    match (side(x, xf, t_min, tol), side(x, xf, t_max, tol)) {
        (Some(Ordering::Greater), Some(Ordering::Less)) => Some(true),
        (Some(Ordering::Less), _) | (_, Some(Ordering::Greater)) => Some(false),
        _ => None,
    }
}

/// What the normal of a claimed hit must be.
#[derive(Clone, Debug)]
pub enum NormalClaim<R> {
    /// Exactly this vector (planes and discs: the stored normal; boxes: `±eᵢ`).
    Exact(Vec3<R>),
    /// Within Euclidean distance `.1` of the unit vector `.0` (spheres; high precision, so that
    /// rounding it to `f64` does not eat `Mp<64>`'s bound).
    Near([Float; 3], f64),
    /// No claim (quadrics; box hits near an edge or a corner).
    Free,
}

/// A claimed hit: the exact nearest root and the bounds the formulation's answer must meet.
#[derive(Clone, Debug)]
pub struct HitClaim<R> {
    /// The exact `t` of the nearest hit in range.
    pub t: ExactT,
    /// `t` at high precision ([`high`]).
    pub t_f: Float,
    /// Bound on `|t − t_exact|` for the formulation's `t`.
    pub t_tol: f64,
    /// Componentwise bound on `|p − (o + t_exact·d)|` for the formulation's point.
    pub p_tol: [f64; 3],
    /// The bound for the point `o + t·d` as rounded on the ray (equal to `p_tol` except for a
    /// re-projected sphere point).
    pub on_ray_tol: [f64; 3],
    /// The normal.
    pub normal: NormalClaim<R>,
}

/// What the exact answer certifies for one formulation on one query.
// A claim lives for one query (a handful per fuzz input): its size does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Claim<R> {
    /// It must miss.
    Miss,
    /// It must hit, as described.
    Hit(HitClaim<R>),
}

/// The componentwise bound on the point `o + t·d` as `Ray::at` rounds it (`fl(o + fl(d·t))`:
/// `u·|t·d|` and `u·|p|`, with `|t| ≤ |t_exact| + t_tol`), plus `t_tol·|d|` from the error of `t`.
///
/// A component whose `f64` products fall below `2^−1000` (where `f64` itself loses bits: an
/// `Mp<64>` hit at `t = 1.6·10⁻³²⁸`) gets an infinite bound: no claim on it.
fn ray_point_tol(o: [f64; 3], d: [f64; 3], t_abs: f64, t_tol: f64, u: f64, eta: f64) -> [f64; 3] {
    let tiny = pow2(-1000);
    std::array::from_fn(|i| {
        let td = (t_abs + t_tol) * d[i].abs();
        let e = t_tol * d[i].abs();
        if d[i] != 0.0 && (td < tiny || (t_tol > 0.0 && e < tiny)) {
            return f64::INFINITY;
        }
        (e + 2.0 * u * (o[i].abs() + 2.0 * td) + 2.0 * eta) * SLACK
    })
}

/// What the exact answer certifies for formulation `f` of `shape` on this query (see the section
/// comment above); `None` for no claim, and always for triangles (judged by
/// [`check_watertight`] and [`judge_watertight_edges`]).
#[must_use]
pub fn exact_claim<R: Real>(
    shape: &Shape<R>,
    f: Formulation,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    if !ray.is_valid() {
        // `invalid-ray-misses` covers these.
        return None;
    }
    match (shape, f) {
        (Shape::Plane(p), Formulation::Plane(m)) => {
            plane_claim(p, m == PlaneMethod::Hesse, ray, t_min, t_max)
        }
        (Shape::Disc(d), Formulation::Disc(m)) => {
            disc_claim(d, m == DiscMethod::Hesse, ray, t_min, t_max)
        }
        (Shape::Sphere(s), Formulation::Sphere(m)) => sphere_claim(s, m, ray, t_min, t_max),
        (Shape::Quadric(q), Formulation::Quadric(m)) => quadric_claim(q, m, ray, t_min, t_max),
        (Shape::Box(b), Formulation::Box(_)) => box_claim(b, ray, t_min, t_max),
        _ => None,
    }
}

/// The exact `t = n·(p₀ − o)/(n·d)` of the plane `n·(x − p₀) = 0` and the bound on the `t` a plane
/// or disc formulation computes for it (`hesse`: `fl(n·p₀) − fl(n·o)`, else `n·fl(p₀ − o)`).
///
/// The numerator is off by at most `γ(4)·S` (Hesse: `S = Σ|nᵢ|(|p₀ᵢ| + |oᵢ|)`, the two rounded dot
/// products and their difference; point-normal: `S = Σ|nᵢ||p₀ᵢ − oᵢ|`, the rounded difference
/// and the dot product), `n·d` by `γ(3)·Σ|nᵢdᵢ|`, each plus `2η` of underflow: relative errors
/// `α`, `β` of the exact values, and the quotient rounds once more, so
/// `|t/t_exact − 1| ≤ (1 + α)(1 + u)/(1 − β) − 1`. No claim when `α` or `β` exceeds `1/8` (the
/// plane is nearly parallel to the ray or passes nearly through its origin) or a magnitude leaves
/// `R`'s range.
fn plane_t<R: Real>(
    n: &Vec3<R>,
    p0: &Vec3<R>,
    hesse: bool,
    ray: &Ray<R>,
) -> Option<(Rational, f64)> {
    let (o, d) = raycheck::oracle::exact_ray(ray)?;
    let nq = n.to_rational()?;
    let pq = p0.to_rational()?;
    let nd = qdot(&nq, &d);
    let num = qdot(&nq, &qsub(&pq, &o));
    if nd == 0 || num == 0 {
        return None;
    }
    let t = Rational::from(&num / &nd);
    let (u, eta) = (unit::<R>(), eta::<R>());
    let (nf, df, of, pf) = (abs3(f3(&nq)), abs3(f3(&d)), abs3(f3(&o)), abs3(f3(&pq)));
    let (_, hi) = est_window::<R>();
    let limit = overflow_limit::<R>();
    if !in_est_window::<R>(max_abs(df)) || max_abs(of) > hi || max_abs(pf) > hi {
        return None;
    }
    let s = if hesse {
        dot(nf, add(pf, of))
    } else {
        dot(nf, abs3(f3(&qsub(&pq, &o))))
    };
    if !(est_ok(num.to_f64()) && est_ok(nd.to_f64())) {
        return None;
    }
    let alpha = (gam(4.0, u) * s + 2.0 * eta) / num.to_f64().abs();
    let beta = (gam(3.0, u) * dot(nf, df) + 2.0 * eta) / nd.to_f64().abs();
    if !(alpha <= 0.125 && beta <= 0.125) {
        return None;
    }
    // (1 + α)(1 + u)/(1 − β) − 1, written so that f64 does not round a tiny `u` (Mp<64>'s 2⁻⁶⁴)
    // away.
    let rel = (alpha + u + alpha * u + beta) / (1.0 - beta);
    let tf = t.to_f64().abs();
    if !t_ok::<R>(tf) {
        return None;
    }
    let tol = rel * tf * SLACK + eta;
    // t itself, t·d and o + t·d stay finite (an f32 plane seen along |d| = 6·10⁻¹⁴ has
    // t ≈ 7·10⁴⁶ beyond f32's range while t·d is small: `exact_plane_claim_needs_t_in_range`).
    if !within(tf + tol, limit / 16.0)
        || !within((tf + tol) * max_abs(df) + max_abs(of), limit / 16.0)
    {
        return None;
    }
    Some((t, tol))
}

/// The claim for a plane formulation: the exact `t` clearly in range (a hit at it, the point on
/// the ray, the stored normal) or clearly outside (a miss).
fn plane_claim<R: Real>(
    p: &Plane<R>,
    hesse: bool,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    if t_min.is_nan() || t_max.is_nan() {
        return Some(Claim::Miss);
    }
    let (t, tol) = plane_t(&p.normal, &p.point, hesse, ray)?;
    let t = ExactT::Rational(t);
    let t_f = high::<R>(&t);
    if !range_claim(&t, &t_f, t_min, t_max, tol)? {
        return Some(Claim::Miss);
    }
    let tf = t_f.to_f64().abs();
    let p_tol = ray_point_tol(
        ray.o.to_f64(),
        ray.d.to_f64(),
        tf,
        tol,
        unit::<R>(),
        eta::<R>(),
    );
    Some(Claim::Hit(HitClaim {
        t,
        t_f,
        t_tol: tol,
        p_tol,
        on_ray_tol: p_tol,
        normal: NormalClaim::Exact(p.normal.clone()),
    }))
}

/// The claim for a disc formulation: `t` as for the plane, then the inside test
/// `|p − c|² ≤ r²` on the computed point. With `δᵢ` the bound on `pᵢ − cᵢ` (the point's bound plus
/// the rounding of the difference), the computed squared distance is within
/// `E = Σ(2|pcᵢ|δᵢ + δᵢ²) + γ(3)·Σ(|pcᵢ| + δᵢ)²` of the exact one and `r²` within `u·r²`; the
/// decision is claimed when `|r² − |p − c|²|` exceeds twice their sum.
fn disc_claim<R: Real>(
    dc: &Disc<R>,
    hesse: bool,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    if t_min.is_nan() || t_max.is_nan() {
        return Some(Claim::Miss);
    }
    let (t, tol) = plane_t(&dc.normal, &dc.center, hesse, ray)?;
    let te = ExactT::Rational(t.clone());
    let t_f = high::<R>(&te);
    if !range_claim(&te, &t_f, t_min, t_max, tol)? {
        return Some(Claim::Miss);
    }
    let (u, eta) = (unit::<R>(), eta::<R>());
    let (o, d) = raycheck::oracle::exact_ray(ray)?;
    let c = dc.center.to_rational()?;
    let r = dc.radius.to_rational()?;
    let pc = qsub(&raycheck::oracle::rational::point_at(&o, &d, &t), &c);
    let gap = (Rational::from(&r * &r) - qdot(&pc, &pc)).to_f64();
    let p_tol = ray_point_tol(
        ray.o.to_f64(),
        ray.d.to_f64(),
        t.to_f64().abs(),
        tol,
        u,
        eta,
    );
    let pcf = abs3(f3(&pc));
    let delta: [f64; 3] = std::array::from_fn(|i| p_tol[i] + u * (pcf[i] + p_tol[i]));
    let spread: [f64; 3] = std::array::from_fn(|i| pcf[i] + delta[i]);
    let rf = r.to_f64();
    let e = (0..3)
        .map(|i| 2.0 * pcf[i] * delta[i] + delta[i] * delta[i])
        .sum::<f64>()
        + gam(3.0, u) * dot(spread, spread)
        + u * rf * rf
        + 4.0 * eta;
    let limit = overflow_limit::<R>();
    if !(dot(spread, spread) <= limit / 16.0 && rf * rf <= limit / 16.0) {
        return None;
    }
    let margin = 2.0 * e * SLACK;
    if !margin.is_finite() {
        // A point bound that is infinite (its f64 products underflow) decides nothing; and
        // 0·∞ must not turn into a NaN margin that every comparison fails
        // (`exact_disc_claim_with_an_unbounded_point_is_no_claim`).
        return None;
    }
    if gap < -margin {
        return Some(Claim::Miss);
    }
    if gap <= margin {
        return None;
    }
    Some(Claim::Hit(HitClaim {
        t: te,
        t_f,
        t_tol: tol,
        p_tol,
        on_ray_tol: p_tol,
        normal: NormalClaim::Exact(dc.normal.clone()),
    }))
}

/// The claim for a sphere formulation (one bound for all three: the weakest formulation's).
///
/// With `f = o − c`, `L = |f|`, `r`, the exact distance from tangency is
/// `Δ = r² − h² = ((d·f)² − |d|²(|f|² − r²))/|d|²` (`h` the distance from the centre to the
/// line). Each formulation's discriminant, in these units, is off by less than
/// `K·u·(L² + r²)`: the algebraic `b² − 4ac` by `16u(2L² + r²)` (its inputs `a`, `b`, `c` are
/// off by `γ(3)a`, `γ(4)|b|`, `γ(6)(L² + r²)`), the geometric `r² − (|l|² − t_ca²·|d|²)` by
/// `28u·L² + u·r²`, Haines's `r − |l|` by `24u(L + r)`, i.e. `48u(L + r)²` in `Δ`. The decision
/// is claimed when `|Δ| > 256u(L² + r²)`, twice the worst of them. The roots then move by less
/// than `(9u(L + r) + 32u(L² + r²)/√Δ)/|d|` (first order: the error of the sum `−b ± √disc` and of
/// `√disc`, divided by `2a`); the claim allows `(32u(L + r) + 128u(L² + r²)/√Δ)/|d|` and only
/// when that is below half the distance between the roots, so the far root is always outside it.
/// Every exact root must be clear of both range ends by it (the choice of root is then exact).
fn sphere_claim<R: Real>(
    s: &Sphere<R>,
    m: SphereMethod,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    if t_min.is_nan() || t_max.is_nan() {
        return Some(Claim::Miss);
    }
    let (o, d) = raycheck::oracle::exact_ray(ray)?;
    let c = s.center.to_rational()?;
    let r = s.radius.to_rational()?;
    let (u, eta) = (unit::<R>(), eta::<R>());
    let f = qsub(&o, &c);
    let a = qdot(&d, &d);
    let bp = qdot(&d, &f);
    let cp = qdot(&f, &f) - Rational::from(&r * &r);
    let disc = Rational::from(&bp * &bp) - Rational::from(&a * &cp);
    let (ff, df, of, cf) = (f3(&f), f3(&d), ray.o.to_f64(), s.center.to_f64());
    let (l, rf, dn) = (norm(ff), r.to_f64(), norm(df));
    let (_, hi) = est_window::<R>();
    let limit = overflow_limit::<R>();
    let windows = in_est_window::<R>(max_abs(df))
        && in_est_window::<R>(max_abs(ff).max(rf))
        && in_est_window::<R>(rf)
        && max_abs(of) <= hi
        && max_abs(cf) <= hi
        && (dn * (l + rf)).powi(2) <= limit / 64.0
        // The geometric formulation squares the root's scale, (r² − d²)/|d|²: t² in range.
        && ((l + rf) / dn).powi(2) <= limit / 64.0
        && u * ((l + rf) / dn).powi(2) >= min_normal::<R>() * pow2(R::MANTISSA_BITS as i32)
        // The algebraic discriminant's scale |d|²(L + r)² far above underflow (an f32 sphere of
        // radius 7·10⁻¹⁵ seen along |d| = 4·10⁻⁹ has b² − 4ac ≈ 10⁻⁴⁵, subnormal:
        // `exact_sphere_claim_needs_the_discriminant_above_underflow`).
        && u * (dn * (l + rf)).powi(2) >= pow2(20) * min_normal::<R>();
    if !windows {
        return None;
    }
    let mag2 = l * l + rf * rf;
    let delta = Rational::from(&disc / &a).to_f64();
    if !(est_ok(mag2) && delta.is_finite()) {
        return None;
    }
    let k_dec = 256.0 * u * mag2 + 64.0 * eta;
    if delta < -k_dec {
        return Some(Claim::Miss);
    }
    if delta <= k_dec {
        return None;
    }
    let sq = delta.sqrt();
    if !est_ok(sq) {
        return None;
    }
    let tol = ((32.0 * u * (l + rf) + 128.0 * u * mag2 / sq) / dn + 8.0 * eta) * SLACK;
    if tol >= 0.5 * sq / dn {
        return None;
    }
    let b = Rational::from(2) * &bp;
    let roots = raycheck::oracle::quadratic::roots(&a, &b, &cp)?;
    let mut chosen = None;
    for t in roots {
        let t_f = high::<R>(&t);
        if range_claim(&t, &t_f, t_min, t_max, tol)? {
            chosen = Some((t, t_f));
            break;
        }
    }
    let Some((t, t_f)) = chosen else {
        return Some(Claim::Miss);
    };
    let tf = t_f.to_f64().abs();
    if !t_ok::<R>(tf) {
        return None;
    }
    let on_ray = ray_point_tol(of, df, tf, tol, u, eta);
    // The exact normal (p − c)/r, from p − c = f + t·d taken at high precision.
    let prec = diff_prec::<R>();
    let n_e: [Float; 3] = std::array::from_fn(|i| {
        let x = Float::with_val(prec, &t_f * &d[i]);
        Float::with_val(prec, x + &f[i]) / &r
    });
    let n_tol = (2.0 * 3f64.sqrt() * max_abs(on_ray) / rf + 32.0 * u) * SLACK;
    let normal = if n_tol < 0.25 {
        NormalClaim::Near(n_e, n_tol)
    } else {
        NormalClaim::Free
    };
    let p_tol = if m == SphereMethod::Haines {
        haines_point_tol::<R>(&on_ray, s)
    } else {
        on_ray
    };
    Some(Claim::Hit(HitClaim {
        t,
        t_f,
        t_tol: tol,
        p_tol,
        on_ray_tol: on_ray,
        normal,
    }))
}

/// `Σ|kⱼ|·monomialⱼ(x)` over the ten terms of `Q`, for non-negative `x`: the magnitude every
/// rounding in an evaluation of `Q` near `x` is relative to.
fn abs_poly(k: &[f64; 10], x: [f64; 3]) -> f64 {
    let [a, b, c, d, e, f, g, h, i, j] = k.map(f64::abs);
    a * x[0] * x[0]
        + b * x[1] * x[1]
        + c * x[2] * x[2]
        + d * x[0] * x[1]
        + e * x[0] * x[2]
        + f * x[1] * x[2]
        + g * x[0]
        + h * x[1]
        + i * x[2]
        + j
}

/// The claim for a quadric formulation.
///
/// Substituting the ray gives `g(t) = a t² + b t + c`. Every rounding of the formulation's
/// `a, b, c` (and, for the world formulation, of the expanded coefficients: their terms are
/// bounded by the local polynomial at `|x| + |origin|`) is relative to the magnitudes
/// `M_a = Σ|k||d|²`, `M_b`, `M_c = Σ|k|·|P|` (`P = |o − origin|`, or `|o| + |origin|` for the
/// world formulation), so `disc = b² − 4ac` is off by less than `16u(M_b² + 4M_aM_c)`; the
/// decision is claimed beyond four times that (`64u`). A root moves by
/// `|δg(t)| / |g′(t)|` with `|g′| = √disc` at either root and `|δg(t)| ≤ 16u·Σ|k|·X(t)`
/// (`X = P + |t||d|`): the claim allows four times that, only when it is below a quarter of the
/// roots' distance `√disc/|a|`, and clear of the range ends and of every clip face (by twice the
/// point's bound). No claim when `|a|` is within its own error of 0 (nearly linear along the ray)
/// or a magnitude leaves `R`'s range, nor when a root in range is clipped away (see the body).
/// No normal is claimed.
fn quadric_claim<R: Real>(
    q: &Quadric<R>,
    m: QuadricMethod,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<Claim<R>> {
    use raycheck::oracle::quadratic::{quadric_coefficients, roots};
    if t_min.is_nan() || t_max.is_nan() {
        return Some(Claim::Miss);
    }
    let (o, d) = raycheck::oracle::exact_ray(ray)?;
    let k: Vec<Rational> = q
        .coef
        .iter()
        .map(Real::to_rational)
        .collect::<Option<_>>()?;
    let k: [Rational; 10] = k.try_into().ok()?;
    let c = q.origin.to_rational()?;
    let ol = qsub(&o, &c);
    let (a, b, cc) = quadric_coefficients(&k, &ol, &d);
    let (u, eta) = (unit::<R>(), eta::<R>());
    let kf: [f64; 10] = std::array::from_fn(|i| k[i].to_f64());
    let df = abs3(f3(&d));
    let (of, cf) = (abs3(ray.o.to_f64()), abs3(q.origin.to_f64()));
    let pos = match m {
        QuadricMethod::Object => abs3(f3(&ol)),
        QuadricMethod::World => add(of, cf),
    };
    let [ka, kb, kc, kd, ke, kff, kg, kh, ki, _] = kf.map(f64::abs);
    let ma = abs_poly(&[ka, kb, kc, kd, ke, kff, 0.0, 0.0, 0.0, 0.0], df);
    let mb = 2.0 * (ka * pos[0] * df[0] + kb * pos[1] * df[1] + kc * pos[2] * df[2])
        + kd * (pos[0] * df[1] + pos[1] * df[0])
        + ke * (pos[0] * df[2] + pos[2] * df[0])
        + kff * (pos[1] * df[2] + pos[2] * df[1])
        + kg * df[0]
        + kh * df[1]
        + ki * df[2];
    let mc = abs_poly(&kf, pos);
    let (_, hi) = est_window::<R>();
    let limit = overflow_limit::<R>();
    let windows = in_est_window::<R>(max_abs(df))
        && max_abs(pos) <= hi
        && max_abs(of) <= hi
        && kf.iter().all(|x| x.abs() <= hi)
        && mb * mb <= limit / 1024.0
        && ma * mc <= limit / 1024.0;
    // The discriminant's scale far above underflow, as for spheres, and each of the scales of
    // a, b and c on its own (an f32 point-quadric x² + y² + z² = 0 with c ≈ 5·10⁻⁴⁶ computes
    // c = 0 and a double root: `exact_quadric_claim_needs_each_coefficient_above_underflow`).
    let floor = pow2(20) * min_normal::<R>();
    // No product of the substitution may underflow either: a coefficient times one or two
    // coordinates (of `o − origin` or `d`), or two coordinates. An underflowed partial product
    // is then multiplied by a large coordinate, and its error of η grows with it (an f32 term
    // E·oₓ·o_z = (1.6·10⁻²³·1.6·10⁻²³)·8·10¹⁸ moved a root by 10³ ulp:
    // `exact_quadric_claim_needs_products_above_underflow`).
    let kmin = kf
        .iter()
        .map(|k| k.abs())
        .filter(|k| *k != 0.0)
        .fold(f64::INFINITY, f64::min);
    let xmin = pos
        .iter()
        .chain(df.iter())
        .filter(|x| **x != 0.0)
        .fold(f64::INFINITY, |a, x| a.min(*x));
    let products_ok = [kmin, kmin * xmin, kmin * xmin * xmin, xmin * xmin]
        .iter()
        .all(|m| *m >= floor);
    if !windows
        || !products_ok
        || u * (mb * mb + 4.0 * ma * mc) < floor
        || [ma, mb, mc].iter().any(|m| *m != 0.0 && u * m < floor)
    {
        return None;
    }
    if a.to_f64().abs() <= 64.0 * u * ma + 64.0 * eta {
        return None;
    }
    let e_disc = 64.0 * u * (mb * mb + 4.0 * ma * mc) + 64.0 * eta;
    let disc = Rational::from(&b * &b) - Rational::from(4) * &a * &cc;
    let discf = disc.to_f64();
    if discf < -2.0 * e_disc {
        return Some(Claim::Miss);
    }
    if discf <= 2.0 * e_disc {
        return None;
    }
    let sqd = discf.sqrt();
    if !(est_ok(sqd) && est_ok(a.to_f64())) {
        return None;
    }
    let sep = sqd / a.to_f64().abs();
    let lo_b = q.bounds.min.to_rational()?;
    let hi_b = q.bounds.max.to_rational()?;
    let bf = add(abs3(q.bounds.min.to_f64()), abs3(q.bounds.max.to_f64()));
    let prec = diff_prec::<R>();
    for t in roots(&a, &b, &cc)? {
        let t_f = high::<R>(&t);
        let tf = t_f.to_f64().abs();
        if !t_ok::<R>(tf) {
            return None;
        }
        let x = add(pos, scale(df, tf));
        let tol = ((64.0 * u * abs_poly(&kf, x) + 64.0 * eta) / sqd + 8.0 * u * tf) * SLACK;
        if !within(4.0 * tol, sep) || !within(abs_poly(&kf, x), limit / 1024.0) {
            return None;
        }
        if !range_claim(&t, &t_f, t_min, t_max, tol)? {
            continue;
        }
        // The exact point against each clip face (world coordinates).
        let p_tol = ray_point_tol(of, df, tf, tol, u, eta);
        let tq = &t_f;
        let mut inside = true;
        for i in 0..3 {
            let p = Float::with_val(prec, Float::with_val(prec, tq * &d[i]) + &o[i]);
            let margin = 2.0 * (p_tol[i] + 4.0 * u * (cf[i] + bf[i])) * SLACK;
            let below = Float::with_val(prec, &p - &lo_b[i]).to_f64();
            let above = Float::with_val(prec, &hi_b[i] - &p).to_f64();
            if below < -margin || above < -margin {
                inside = false;
                break;
            }
            if below <= margin || above <= margin {
                return None;
            }
        }
        if !inside {
            // A root in range whose exact point is clearly clipped away. The certified path
            // rejects it too, but the uncertified one (roots it cannot bracket) keeps a root
            // whose *error box* meets the clip box, and that box can be large (an f64 world
            // quadric at 10¹⁹: `quadric_uncertified_root_outside_the_clip_box_is_no_claim`): no
            // claim, neither a miss nor a later root.
            return None;
        }
        return Some(Claim::Hit(HitClaim {
            t,
            t_f,
            t_tol: tol,
            p_tol,
            on_ray_tol: p_tol,
            normal: NormalClaim::Free,
        }));
    }
    Some(Claim::Miss)
}

/// The claim for a box formulation (plain and robust slabs alike).
///
/// An axis with `dᵢ = 0` is decided exactly (its slab distances are ±∞ or NaN, see
/// `shapes::aabb`), matching the closed box of the oracle. Every other slab distance
/// `(bᵢ − oᵢ)·fl(1/dᵢ)` rounds three times: within `γ(3)` of the exact `(bᵢ − oᵢ)/dᵢ`; so the
/// computed entry `max tᵢ⁰` is within `E_near = γ(3)·max|tᵢ⁰|` of the exact entry, the exit
/// within `E_far` likewise. Overlap is claimed when exit − entry exceeds `E_near + E_far`; no
/// overlap when entry − exit exceeds that plus the robust widening `3γ(3)·(|exit| + E_far)`. The
/// reported `t` (entry, else exit) is claimed when it is clear of the range ends by its own
/// bound, and the normal (axis and sign) when no other slab's distance comes within twice the
/// bound of the chosen one (not at an edge or a corner).
fn box_claim<R: Real>(bx: &Aabb<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> Option<Claim<R>> {
    if t_min.is_nan() || t_max.is_nan() {
        return Some(Claim::Miss);
    }
    let (o, d) = raycheck::oracle::exact_ray(ray)?;
    let lo = bx.min.to_rational()?;
    let hi = bx.max.to_rational()?;
    let (u, eta) = (unit::<R>(), eta::<R>());
    let limit = overflow_limit::<R>();
    let g3 = gam(3.0, u);
    // (t at entry plane, t at exit plane, axis, entry plane is max) per axis with dᵢ ≠ 0.
    let mut slabs = Vec::new();
    for i in 0..3 {
        if d[i] == 0 {
            if o[i] < lo[i] || o[i] > hi[i] {
                return Some(Claim::Miss);
            }
            continue;
        }
        if !in_est_window::<R>(d[i].to_f64().abs()) {
            return None;
        }
        let t0 = Rational::from(&lo[i] - &o[i]) / &d[i];
        let t1 = Rational::from(&hi[i] - &o[i]) / &d[i];
        let neg = d[i] < 0;
        let (near, far) = if neg { (t1, t0) } else { (t0, t1) };
        if !(near.to_f64().abs() <= limit / 16.0 && far.to_f64().abs() <= limit / 16.0) {
            return None;
        }
        slabs.push((near, far, i, neg));
    }
    let e_near = slabs
        .iter()
        .map(|s| g3 * s.0.to_f64().abs())
        .fold(0.0, f64::max)
        * SLACK
        + 4.0 * eta;
    let e_far = slabs
        .iter()
        .map(|s| g3 * s.1.to_f64().abs())
        .fold(0.0, f64::max)
        * SLACK
        + 4.0 * eta;
    let ni = (0..slabs.len()).max_by(|&a, &b| slabs[a].0.cmp(&slabs[b].0))?;
    let fi = (0..slabs.len()).min_by(|&a, &b| slabs[a].1.cmp(&slabs[b].1))?;
    let near = slabs[ni].0.clone();
    let far = slabs[fi].1.clone();
    let gap = Rational::from(&far - &near).to_f64();
    if -gap > (e_near + e_far + 3.0 * g3 * (far.to_f64().abs() + e_far)) * SLACK {
        return Some(Claim::Miss);
    }
    if gap <= (e_near + e_far) * SLACK {
        return None;
    }
    let near_t = ExactT::Rational(near.clone());
    let far_t = ExactT::Rational(far.clone());
    // Rationals: `exact_minus` needs no high-precision value for them.
    let none = Float::new(2);
    let (t, tol, pick, entering) = if range_claim(&near_t, &none, t_min, t_max, e_near)? {
        (near_t, e_near, ni, true)
    } else if range_claim(&far_t, &none, t_min, t_max, e_far)? {
        (far_t, e_far, fi, false)
    } else {
        return Some(Claim::Miss);
    };
    let tq = match &t {
        ExactT::Rational(q) => q.clone(),
        ExactT::Quadratic(_) => unreachable!("box distances are rational"),
    };
    if !t_ok::<R>(tq.to_f64()) {
        return None;
    }
    // The normal when the chosen slab is the only one within twice the bound.
    let isolated = slabs.iter().enumerate().all(|(j, s)| {
        j == pick || {
            let other = if entering { &s.0 } else { &s.1 };
            Rational::from(&tq - other).to_f64().abs() > 2.0 * tol
        }
    });
    let normal = if isolated {
        let (_, _, axis, neg) = slabs[pick];
        let on_max = entering == neg;
        let mut n = Vec3::<R>::zero();
        let s = if on_max { R::one() } else { -R::one() };
        match axis {
            0 => n.x = s,
            1 => n.y = s,
            _ => n.z = s,
        }
        NormalClaim::Exact(n)
    } else {
        NormalClaim::Free
    };
    // Near an edge or a corner the formulation may snap the point onto the other face, whose
    // distance is within 2·tol of the chosen one: the point's bound then allows 3·tol.
    let p_t_tol = if isolated { tol } else { 3.0 * tol };
    let p_tol = ray_point_tol(
        ray.o.to_f64(),
        ray.d.to_f64(),
        tq.to_f64().abs(),
        p_t_tol,
        u,
        eta,
    );
    let t_f = high::<R>(&t);
    Some(Claim::Hit(HitClaim {
        t,
        t_f,
        t_tol: tol,
        p_tol,
        on_ray_tol: p_tol,
        normal,
    }))
}

/// Judges a formulation's answer `hit` against `claim` (see [`exact_claim`]); `Err` names the
/// failed check: `exact-hit-miss`, `exact-t` (the nearest exact root within the bound),
/// `exact-point`, `exact-normal`.
///
/// # Errors
/// A message describing the first disagreement.
pub fn judge<R: Real>(claim: &Claim<R>, ray: &Ray<R>, hit: Option<&Hit<R>>) -> Result<(), String> {
    let c = match (claim, hit) {
        (Claim::Miss, None) => return Ok(()),
        (Claim::Miss, Some(h)) => {
            return Err(format!(
                "check `exact-hit-miss` failed: the exact answer is a clear miss, the formulation hit at t = {:?}",
                h.t
            ))
        }
        (Claim::Hit(c), None) => {
            return Err(format!(
                "check `exact-hit-miss` failed: the exact answer is a clear hit at t ≈ {:e}, the formulation missed",
                c.t.to_float(64).to_f64()
            ))
        }
        (Claim::Hit(c), Some(_)) => c,
    };
    let h = hit.expect("matched above");
    let prec = diff_prec::<R>();
    let Some(tq) = h.t.to_rational() else {
        return Err(format!("check `exact-t` failed: t = {:?}", h.t));
    };
    let err = -exact_minus(&c.t, &c.t_f, &tq);
    if !within(err.abs(), c.t_tol) {
        return Err(format!(
            "check `exact-t` failed: t = {:?} is {err:e} from the exact nearest root {:e} (bound {:e}, {:.1} ulp off)",
            h.t,
            c.t.to_float(64).to_f64(),
            c.t_tol,
            raycheck::oracle::ulp_error(&h.t, &c.t)
        ));
    }
    let te = &c.t_f;
    let (o, d) = raycheck::oracle::exact_ray(ray).ok_or("invalid ray")?;
    for i in 0..3 {
        let Some(pi) = h.p[i].to_rational() else {
            return Err(format!("check `exact-point` failed: p = {:?}", h.p));
        };
        let pe = Float::with_val(prec, Float::with_val(prec, te * &d[i]) + &o[i]);
        let diff = Float::with_val(prec, &pe - &pi).to_f64();
        if !within(diff.abs(), c.p_tol[i]) {
            return Err(format!(
                "check `exact-point` failed: p[{i}] = {:?} is {diff:e} from o + t·d at the exact t (bound {:e})",
                h.p[i], c.p_tol[i]
            ));
        }
    }
    match &c.normal {
        NormalClaim::Exact(n) if h.n != *n => Err(format!(
            "check `exact-normal` failed: n = {:?}, expected exactly {n:?}",
            h.n
        )),
        NormalClaim::Near(n, tol) => {
            let diff: Option<Vec<f64>> = (0..3)
                .map(|i| {
                    let q = h.n[i].to_rational()?;
                    Some(Float::with_val(prec, &n[i] - &q).to_f64())
                })
                .collect();
            let dist = diff.map_or(f64::NAN, |v| norm([v[0], v[1], v[2]]));
            let n: Vec<f64> = n.iter().map(Float::to_f64).collect();
            if dist <= *tol {
                Ok(())
            } else {
                Err(format!(
                    "check `exact-normal` failed: n = {:?} is {dist:e} from the exact {n:?} (bound {tol:e})",
                    h.n
                ))
            }
        }
        _ => Ok(()),
    }
}

/// The claims of every formulation of a shape's family on one query, derived once (the oracle
/// consulted once): the fuzz targets run each query through every formulation, and the exact
/// arithmetic is the bulk of their cost. Spheres share one claim (only Haines's re-projected
/// point has its own bound) and the two box formulations another.
pub struct Claims<R: Real> {
    claims: Vec<(Formulation, Option<Claim<R>>)>,
}

impl<R: Real> Claims<R> {
    /// Derives the claims, and checks `exact-claim-agrees-with-oracle` on them.
    ///
    /// # Panics
    /// When a claim disagrees with the oracle's `exact_hit`.
    #[must_use]
    pub fn new(shape: &Shape<R>, ray: &Ray<R>, t_min: &R, t_max: &R) -> Self {
        let mut claims: Vec<(Formulation, Option<Claim<R>>)> = Vec::new();
        for f in Formulation::ALL {
            if f.kind() != shape.kind() {
                continue;
            }
            // Reuse the family's shared claim where there is one.
            let shared =
                match (shape, claims.first()) {
                    (Shape::Box(_), Some((_, c))) => Some(c.clone()),
                    (Shape::Sphere(s), Some((_, c))) => Some(c.as_ref().map(|c| {
                        reproject_tol(c, s, f == Formulation::Sphere(SphereMethod::Haines))
                    })),
                    _ => None,
                };
            let claim = match shared {
                Some(c) => c,
                None => exact_claim(shape, f, ray, t_min, t_max),
            };
            claims.push((f, claim));
        }
        if claims.iter().any(|(_, c)| c.is_some()) {
            let oracle = exact_hit(shape, ray, t_min, t_max);
            for (f, claim) in &claims {
                let agrees = match (claim, &oracle) {
                    (None, _) | (Some(Claim::Miss), None) => true,
                    (Some(Claim::Hit(c)), Some(h)) => c.t == h.t,
                    _ => false,
                };
                assert!(
                    agrees,
                    "check `exact-claim-agrees-with-oracle` failed for {f} in {}: claim {claim:?}, oracle {oracle:?}\n  shape: {shape:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})",
                    R::NAME
                );
            }
        }
        Claims { claims }
    }

    /// [`judge`]s formulation `f`'s answer against its claim (`Ok` without one).
    ///
    /// # Errors
    /// The failed check's message.
    pub fn judge(&self, f: Formulation, ray: &Ray<R>, hit: Option<&Hit<R>>) -> Result<(), String> {
        match self.claims.iter().find(|(g, _)| *g == f) {
            Some((_, Some(claim))) => judge(claim, ray, hit),
            _ => Ok(()),
        }
    }
}

/// The sphere claim of one formulation from another's: the same `t` and normal, and the point's
/// bound of the on-ray formulations or of Haines's re-projection (see [`sphere_claim`]).
fn reproject_tol<R: Real>(c: &Claim<R>, s: &Sphere<R>, haines: bool) -> Claim<R> {
    let Claim::Hit(h) = c else {
        return Claim::Miss;
    };
    let mut h = h.clone();
    h.p_tol = if haines {
        haines_point_tol::<R>(&h.on_ray_tol, s)
    } else {
        h.on_ray_tol
    };
    Claim::Hit(h)
}

/// The bound on Haines's re-projected point, from the on-ray point's bound: the point on the
/// ray moves by at most its distance to the sphere (≤ the Euclidean length of its bound), then
/// rounds (pbrt-v4's `γ(5)·|p − c|` and `γ(1)·|p|`).
fn haines_point_tol<R: Real>(on_ray: &[f64; 3], s: &Sphere<R>) -> [f64; 3] {
    let (u, eta) = (unit::<R>(), eta::<R>());
    let rf = s.radius.to_f64();
    let cf = s.center.to_f64();
    let e = 3f64.sqrt() * max_abs(*on_ray);
    std::array::from_fn(|i| {
        (2.0 * e + gam(5.0, u) * rf + gam(2.0, u) * (cf[i].abs() + rf) + 4.0 * eta) * SLACK
    })
}

/// The exact judgement of one formulation on one query: [`exact_claim`], then [`judge`], and
/// `exact-claim-agrees-with-oracle`: a claimed hit is the oracle's `exact_hit` (same `t`), a
/// claimed miss is its miss.
///
/// # Errors
/// The failed check's message.
pub fn judge_exact<R: Real>(
    shape: &Shape<R>,
    f: Formulation,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: Option<&Hit<R>>,
) -> Result<(), String> {
    let Some(claim) = exact_claim(shape, f, ray, t_min, t_max) else {
        return Ok(());
    };
    let oracle = exact_hit(shape, ray, t_min, t_max);
    let agrees = match (&claim, &oracle) {
        (Claim::Miss, None) => true,
        (Claim::Hit(c), Some(h)) => c.t == h.t,
        _ => false,
    };
    assert!(
        agrees,
        "check `exact-claim-agrees-with-oracle` failed for {f} in {}: claim {claim:?}, oracle {oracle:?}\n  shape: {shape:?}\n  ray: {ray:?}\n  t range: ({t_min:?}, {t_max:?})",
        R::NAME
    );
    judge(&claim, ray, hit)
}

// ---------------------------------------------------------------------------------------------
// The watertight triangle near its edges, decided exactly
// ---------------------------------------------------------------------------------------------

/// The watertight test's edge decision, exactly: the sheared vertex coordinates are computed in
/// `R` exactly as the formulation computes them (translate, permute so that `z` is the dominant
/// axis of `d`, swapping `x` and `y` when `d_z < 0`, shear), and the three 2D edge functions of
/// those coordinates are then evaluated in rationals. Returns whether they share a sign (zero
/// counting as either, as the formulation counts it) and their magnitudes, or `None` when the
/// formulation's own values cannot follow the exact ones: a coordinate or an edge function
/// that is not finite in `R`, all three exactly 0, or a non-zero one below `R`'s smallest normal
/// (its wide fallback may round it to 0).
///
/// Why the formulation's decision is then exactly this one: `fl(fl(a·b) − fl(c·d))` is never of
/// the opposite sign to `a·b − c·d` (rounding is monotone), and when it is 0 all three are
/// recomputed in `R::Wide`, where the products are exact and the difference rounds once. The
/// float edge functions of this replica are compared with `Triangle::watertight_bounds` (which
/// reports the formulation's own) so that it cannot silently drift from the formulation.
#[must_use]
pub fn watertight_exact_edges<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
) -> Option<(bool, [f64; 3])> {
    if !ray.is_valid() {
        return None;
    }
    let kz = ray.d.max_abs_axis();
    let mut kx = (kz + 1) % 3;
    let mut ky = (kx + 1) % 3;
    if ray.d[kz] < R::zero() {
        std::mem::swap(&mut kx, &mut ky);
    }
    let d = ray.d.permute(kx, ky, kz);
    let sz = R::one() / &d.z;
    let sx = d.x.clone() * &sz;
    let sy = d.y.clone() * &sz;
    let xy: Vec<(R, R)> = tri
        .v
        .iter()
        .map(|v| {
            let p = (v - &ray.o).permute(kx, ky, kz);
            (
                p.x.clone() - sx.clone() * &p.z,
                p.y.clone() - sy.clone() * &p.z,
            )
        })
        .collect();
    let [(ax, ay), (bx, by), (cx, cy)] = [xy[0].clone(), xy[1].clone(), xy[2].clone()];
    // The float edge functions, as the formulation computes them (with its wide fallback).
    let mut e = [
        cx.clone() * &by - cy.clone() * &bx,
        ax.clone() * &cy - ay.clone() * &cx,
        bx.clone() * &ay - by.clone() * &ax,
    ];
    if e.iter().any(Real::is_zero) {
        let ew = |x1: &R, y1: &R, x2: &R, y2: &R| {
            R::from_wide(&(x1.to_wide() * &y1.to_wide() - x2.to_wide() * &y2.to_wide()))
        };
        e = [
            ew(&cx, &by, &cy, &bx),
            ew(&ax, &cy, &ay, &cx),
            ew(&bx, &ay, &by, &ax),
        ];
    }
    if !e.iter().all(Real::is_finite) {
        return None;
    }
    if let Some(b) = tri.watertight_bounds(ray) {
        assert!(
            b.edge == e,
            "the exact-edge replica of the watertight shear is out of date: it computes {e:?}, the formulation {:?}",
            b.edge
        );
    }
    let q: Vec<(Rational, Rational)> = xy
        .iter()
        .map(|(x, y)| Some((x.to_rational()?, y.to_rational()?)))
        .collect::<Option<_>>()?;
    let ef = |i: usize, j: usize| {
        // xⱼ·yᵢ − yⱼ·xᵢ, the products in the formulation's order.
        Rational::from(&q[j].0 * &q[i].1) - Rational::from(&q[j].1 * &q[i].0)
    };
    // u = cx·by − cy·bx, v = ax·cy − ay·cx, w = bx·ay − by·ax.
    let exact = [ef(1, 2), ef(2, 0), ef(0, 1)];
    if exact.iter().all(|x| *x == 0) {
        return None;
    }
    let tiny = min_normal::<R>();
    if exact.iter().any(|x| *x != 0 && x.to_f64().abs() < tiny) {
        return None;
    }
    let neg = exact.iter().any(|x| *x < 0);
    let pos = exact.iter().any(|x| *x > 0);
    Some((!(neg && pos), exact.map(|x| x.to_f64().abs())))
}

/// What the watertight formulation must answer by its exact edge decision
/// ([`watertight_exact_edges`]): a miss when the edge functions of its own sheared coordinates
/// disagree in sign (at any distance from an edge), a hit when they agree and the exact `t` is
/// clear of the range by [`watertight_claim`]'s margin (with its magnitude conditions).
#[must_use]
pub fn watertight_edge_claim<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
) -> Option<bool> {
    let (inside, _) = watertight_exact_edges(tri, ray)?;
    if !inside {
        return Some(false);
    }
    watertight_parts(tri, ray, t_min, t_max)?.t_clear
}

/// `watertight-exact-edges`: the watertight formulation's hit/miss `hit` against
/// [`watertight_edge_claim`].
///
/// # Errors
/// The failure message.
pub fn judge_watertight_edges<R: Real>(
    tri: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit: bool,
) -> Result<(), String> {
    match watertight_edge_claim(tri, ray, t_min, t_max) {
        Some(claim) if claim != hit => Err(format!(
            "check `watertight-exact-edges` failed in {}: the exact edge functions of the sheared coordinates say {}, watertight says {}",
            R::NAME,
            if claim { "hit" } else { "miss" },
            if hit { "hit" } else { "miss" },
        )),
        _ => Ok(()),
    }
}

/// The neighbour of `tri` across the edge opposite vertex `k`: the shared edge's vertices in the
/// opposite order and the opposite vertex reflected through the edge's midpoint (rounded in
/// `R`), so that the two triangles wind alike and tile a parallelogram. `None` when the
/// reflected vertex is not finite or the neighbour is degenerate in `R`.
#[must_use]
pub fn neighbour<R: Real>(tri: &Triangle<R>, k: usize) -> Option<Triangle<R>> {
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let w = &(&tri.v[i] + &tri.v[j]) - &tri.v[k];
    Triangle::new(tri.v[j].clone(), tri.v[i].clone(), w).ok()
}

/// `watertight-no-leak`: for two triangles `a` and `b` sharing an edge, a ray that the exact
/// edge decision puts inside one of them, with its `t` clear of the range, hits at least one of
/// them (`hit_a`, `hit_b` are the watertight formulation's answers); and each answer agrees
/// with its own exact edge decision ([`judge_watertight_edges`]).
///
/// # Errors
/// The failure message.
pub fn judge_watertight_pair<R: Real>(
    a: &Triangle<R>,
    b: &Triangle<R>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    hit_a: bool,
    hit_b: bool,
) -> Result<(), String> {
    let must_a = watertight_edge_claim(a, ray, t_min, t_max) == Some(true);
    let must_b = watertight_edge_claim(b, ray, t_min, t_max) == Some(true);
    if (must_a || must_b) && !hit_a && !hit_b {
        return Err(format!(
            "check `watertight-no-leak` failed in {}: the exact edge decision puts the ray inside {} but neither triangle is hit\n  a: {a:?}\n  b: {b:?}",
            R::NAME,
            if must_a { "a" } else { "b" }
        ));
    }
    judge_watertight_edges(a, ray, t_min, t_max, hit_a)?;
    judge_watertight_edges(b, ray, t_min, t_max, hit_b)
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
