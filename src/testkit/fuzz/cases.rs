//! The case types of the intersector targets: one ray part ([`RayCase`]) and one case per
//! family (sphere, plane, disc, triangle, quadric, box), each decoded from fuzz bytes, encoded
//! back for seeds, and aimed at a point of its primitive (`target`).

use super::bounds::{add, dot, scale, sub};
use super::decode::{encode_all, Bytes, MODE_EXACT};
use crate::geometry::Ray;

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
            flags: Field::read(b),
            o: Field::read(b),
            d: Field::read(b),
            aim: Field::read(b),
            t_min: Field::read(b),
            t_max: Field::read(b),
        }
    }

    /// Appends its encoding.
    pub fn encode(&self, out: &mut Vec<u8>) {
        self.flags.write(out);
        [self.o, self.d, self.aim].write(out);
        [self.t_min, self.t_max].write(out);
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
    pub(crate) fn target(&self) -> [f64; 3] {
        let l = dot(self.ray.aim, self.ray.aim).sqrt();
        add(self.center, scale(self.ray.aim, self.radius / l))
    }
}

impl PlaneCase {
    pub(crate) fn target(&self) -> [f64; 3] {
        on_plane(self.point, self.normal, self.ray.aim)
    }
}

impl DiscCase {
    pub(crate) fn target(&self) -> [f64; 3] {
        on_plane(self.center, self.normal, self.ray.aim)
    }
}

impl TriangleCase {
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
    pub(crate) fn target(&self) -> [f64; 3] {
        let [v0, v1, v2] = self.vertices();
        let [b1, b2, _] = self.ray.aim;
        add(v0, add(scale(sub(v1, v0), b1), scale(sub(v2, v0), b2)))
    }
}

impl QuadricCase {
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

/// `p + a` projected onto the plane through `p` with normal `n` (any length), in `f64`: the
/// aimed-at point of planes and discs.
fn on_plane(p: [f64; 3], n: [f64; 3], a: [f64; 3]) -> [f64; 3] {
    add(p, sub(a, scale(n, dot(a, n) / dot(n, n))))
}

/// A field of a case, in the byte format of [`super::decode`]: read from the cursor, written
/// back as raw bits (a flags byte as itself).
trait Field: Sized {
    fn read(b: &mut Bytes<'_>) -> Self;
    fn write(&self, out: &mut Vec<u8>);
}

impl Field for u8 {
    fn read(b: &mut Bytes<'_>) -> Self {
        b.u8()
    }
    fn write(&self, out: &mut Vec<u8>) {
        out.push(*self);
    }
}

impl Field for f64 {
    fn read(b: &mut Bytes<'_>) -> Self {
        b.num()
    }
    fn write(&self, out: &mut Vec<u8>) {
        encode_all(out, &[*self]);
    }
}

impl<T: Field, const N: usize> Field for [T; N] {
    fn read(b: &mut Bytes<'_>) -> Self {
        std::array::from_fn(|_| T::read(b))
    }
    fn write(&self, out: &mut Vec<u8>) {
        self.iter().for_each(|x| x.write(out));
    }
}

impl Field for RayCase {
    fn read(b: &mut Bytes<'_>) -> Self {
        RayCase::decode(b)
    }
    fn write(&self, out: &mut Vec<u8>) {
        self.encode(out);
    }
}

/// `decode` and `encode` of a case type from its fields in byte order (a mode byte first, see
/// [`Bytes::new`]; encoded cases use [`MODE_EXACT`]).
macro_rules! case_codec {
    ($($t:ident { $($field:ident),* })*) => {$(
        impl $t {
            /// Decodes a case from fuzz bytes.
            #[must_use]
            pub fn decode(data: &[u8]) -> Self {
                let b = &mut Bytes::new(data);
                // Struct expressions evaluate their fields in the order written: byte order.
                $t { $($field: Field::read(b)),* }
            }
            /// The bytes that decode to this case.
            #[must_use]
            pub fn encode(&self) -> Vec<u8> {
                let mut out = vec![MODE_EXACT];
                $(self.$field.write(&mut out);)*
                out
            }
        }
    )*};
}

case_codec! {
    SphereCase { center, radius, ray }
    PlaneCase { point, normal, ray }
    DiscCase { center, normal, radius, ray }
    TriangleCase { flags, v, ray }
    QuadricCase { flags, coef, min, max, ray }
    BoxCase { flags, min, max, ray }
}
