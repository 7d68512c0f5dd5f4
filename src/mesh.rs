//! The one indexed triangle mesh: procedural closed meshes, their rounding to a precision `R`, and
//! similarity transforms.
//!
//! An [`IndexedMesh`] is an indexed triangle list in `f64`: every triangle refers to its corners
//! by index, so two triangles sharing an edge share the very same vertex values, and after
//! rounding to any precision `R` they still do (one `f64` rounds to one `R`;
//! [`IndexedMesh::vertices_in`] rounds each vertex *once*). That bit-identity is the precondition
//! of a watertight test that finds no crack in a closed mesh; a mesh written as independent
//! triangle soups would test something else.
//!
//! The BVH's benches and tests ([`crate::accel`]), `raycheck probe` and the test kit's generators
//! ([`crate::testkit::mesh`], which adds an inside point to each mesh) all use this type.

use std::collections::HashMap;
use std::f64::consts::PI;

use crate::geometry::Vec3;
use crate::real::Real;
use crate::shapes::Triangle;

/// Small `[f64; 3]` vector helpers for mesh construction (plain `f64` arithmetic, each operation
/// rounded once, in the written order).
pub mod f64x3 {
    /// `a + b`.
    #[must_use]
    pub fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }
    /// `a − b`.
    #[must_use]
    pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    /// `s·a`.
    #[must_use]
    pub fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
        [a[0] * s, a[1] * s, a[2] * s]
    }
    /// `a × b`.
    #[must_use]
    pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    /// `a · b`.
    #[must_use]
    pub fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    /// `|a|`.
    #[must_use]
    pub fn norm(a: [f64; 3]) -> f64 {
        dot(a, a).sqrt()
    }
}

use f64x3::{add, dot, scale};

/// A 3×3 rotation matrix, rows first.
pub type Rotation = [[f64; 3]; 3];

/// The identity rotation.
pub const IDENTITY: Rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The rotation of the unit quaternion `q = (w, x, y, z)` (normalised here).
#[must_use]
pub fn rotation_from_quaternion(q: [f64; 4]) -> Rotation {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let [w, x, y, z] = q.map(|c| c / n);
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y - w * z),
            2.0 * (x * z + w * y),
        ],
        [
            2.0 * (x * y + w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z - w * x),
        ],
        [
            2.0 * (x * z - w * y),
            2.0 * (y * z + w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
    ]
}

/// `m · v`.
#[must_use]
pub fn rotate(m: &Rotation, v: [f64; 3]) -> [f64; 3] {
    [dot(m[0], v), dot(m[1], v), dot(m[2], v)]
}

/// The similarity `x ↦ rotation·(scale·x) + translate`, in `f64`.
#[must_use]
pub fn similarity(rotation: &Rotation, s: f64, translate: [f64; 3], x: [f64; 3]) -> [f64; 3] {
    add(rotate(rotation, scale(x, s)), translate)
}

/// A triangle mesh with shared vertices (given in `f64`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IndexedMesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices, counter-clockwise seen from outside (closed meshes):
    /// `(v1 − v0) × (v2 − v0)` points out of the mesh.
    pub triangles: Vec<[u32; 3]>,
}

impl IndexedMesh {
    /// A closed UV sphere: `rings ≥ 2` bands from pole to pole, `segments ≥ 3` around, two pole
    /// vertices; `2·segments·(rings − 1)` triangles. The seam reuses the first column of
    /// vertices, so the mesh has no open edge.
    ///
    /// # Panics
    /// When `rings < 2` or `segments < 3`.
    #[must_use]
    pub fn uv_sphere(center: [f64; 3], radius: f64, rings: usize, segments: usize) -> Self {
        Self::bumpy_sphere(center, radius, rings, segments, 0.0, 0.0)
    }

    /// A UV sphere with its radius displaced by `radius·amplitude·sin(f·θ)·sin(f·φ)`: closed, with
    /// curvature at every scale, so a BVH over it is not a trivially regular grid.
    ///
    /// # Panics
    /// When `rings < 2` or `segments < 3`.
    #[must_use]
    pub fn bumpy_sphere(
        center: [f64; 3],
        radius: f64,
        rings: usize,
        segments: usize,
        amplitude: f64,
        frequency: f64,
    ) -> Self {
        // At the poles (θ = 0 or π, φ = 0) the displacement is `amplitude·sin(·)·0 = ±0`, so the
        // poles sit at exactly `radius`.
        Self::sphere_with_radii(center, rings, segments, |theta, phi| {
            radius * (1.0 + amplitude * libm::sin(frequency * theta) * libm::sin(frequency * phi))
        })
    }

    /// The UV-sphere tessellation of [`IndexedMesh::uv_sphere`] with the radius of each vertex
    /// given by `radius(θ, φ)`, called once per vertex in vertex order: the north pole as
    /// `(0, 0)`, then ring by ring (`θ = π·i/rings`, `φ = 2π·j/segments`), then the south pole as
    /// `(π, 0)`. A `radius` that draws random numbers therefore draws them in that order.
    ///
    /// # Panics
    /// When `rings < 2` or `segments < 3`.
    #[must_use]
    pub fn sphere_with_radii(
        center: [f64; 3],
        rings: usize,
        segments: usize,
        mut radius: impl FnMut(f64, f64) -> f64,
    ) -> Self {
        assert!(
            rings >= 2 && segments >= 3,
            "uv sphere needs rings ≥ 2, segments ≥ 3"
        );
        let north = radius(0.0, 0.0);
        let mut vertices = vec![[center[0], center[1], center[2] + north]];
        for i in 1..rings {
            let theta = PI * i as f64 / rings as f64;
            for j in 0..segments {
                let phi = 2.0 * PI * j as f64 / segments as f64;
                let r = radius(theta, phi);
                vertices.push([
                    center[0] + r * libm::sin(theta) * libm::cos(phi),
                    center[1] + r * libm::sin(theta) * libm::sin(phi),
                    center[2] + r * libm::cos(theta),
                ]);
            }
        }
        let south = radius(PI, 0.0);
        vertices.push([center[0], center[1], center[2] - south]);
        let south = (vertices.len() - 1) as u32;
        // Ring i ∈ 1..rings, column j (wrapping at the seam).
        let v = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
        let mut triangles = Vec::with_capacity(2 * segments * (rings - 1));
        for j in 0..segments {
            // North cap: pole, then the first ring in increasing φ (counter-clockwise from above).
            triangles.push([0, v(1, j), v(1, j + 1)]);
        }
        for i in 1..rings - 1 {
            for j in 0..segments {
                triangles.push([v(i, j), v(i + 1, j), v(i + 1, j + 1)]);
                triangles.push([v(i, j), v(i + 1, j + 1), v(i, j + 1)]);
            }
        }
        for j in 0..segments {
            triangles.push([south, v(rings - 1, j + 1), v(rings - 1, j)]);
        }
        IndexedMesh {
            vertices,
            triangles,
        }
    }

    /// A bumpy sphere (amplitude 0.05, frequency 7) with about `target` triangles (at least 12).
    #[must_use]
    pub fn bumpy_sphere_with_triangles(center: [f64; 3], radius: f64, target: usize) -> Self {
        // 2·segments·(rings − 1) triangles with segments = 2·rings: ≈ 4·rings².
        let rings = ((target as f64 / 4.0).sqrt().round() as usize).max(2);
        Self::bumpy_sphere(center, radius, rings, 2 * rings, 0.05, 7.0)
    }

    /// The closed surface of the cube `center ± half`, each face an `n × n` grid of squares split
    /// into two triangles (`12·n²` triangles); vertices on the cube's edges are shared between
    /// faces. Every triangle is axis-aligned, so every leaf box of its BVH is flat.
    ///
    /// # Panics
    /// When `n == 0`.
    #[must_use]
    pub fn cube(center: [f64; 3], half: f64, n: usize) -> Self {
        assert!(n > 0, "cube needs n ≥ 1");
        let mut index: HashMap<[usize; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let mut vertex = |g: [usize; 3]| {
            *index.entry(g).or_insert_with(|| {
                let c = |a: usize| center[a] + half * (2.0 * g[a] as f64 / n as f64 - 1.0);
                vertices.push([c(0), c(1), c(2)]);
                (vertices.len() - 1) as u32
            })
        };
        let mut triangles = Vec::with_capacity(12 * n * n);
        for axis in 0..3 {
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            for side in [0, n] {
                for p in 0..n {
                    for q in 0..n {
                        let g = |du: usize, dw: usize| {
                            let mut g = [0; 3];
                            g[axis] = side;
                            g[u] = p + du;
                            g[w] = q + dw;
                            g
                        };
                        let (a, b, c, d) = (
                            vertex(g(0, 0)),
                            vertex(g(1, 0)),
                            vertex(g(1, 1)),
                            vertex(g(0, 1)),
                        );
                        // (u, w, axis) is right-handed: CCW in (u, w) faces +axis.
                        if side == n {
                            triangles.push([a, b, c]);
                            triangles.push([a, c, d]);
                        } else {
                            triangles.push([a, c, b]);
                            triangles.push([a, d, c]);
                        }
                    }
                }
            }
        }
        IndexedMesh {
            vertices,
            triangles,
        }
    }

    /// Number of triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The mesh mapped by `x ↦ rotation·(scale·x) + translate` ([`similarity`]), computed once
    /// per vertex in `f64` so shared vertices stay bit-identical.
    #[must_use]
    pub fn transformed(&self, rotation: &Rotation, scale: f64, translate: [f64; 3]) -> Self {
        IndexedMesh {
            vertices: self
                .vertices
                .iter()
                .map(|&v| similarity(rotation, scale, translate, v))
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// The vertices rounded to `R` (each once).
    #[must_use]
    pub fn vertices_in<R: Real>(&self) -> Vec<Vec3<R>> {
        self.vertices.iter().map(|&v| Vec3::from_f64(v)).collect()
    }

    /// The triangles in `R`, sharing bit-identical vertices. Triangles that became degenerate by
    /// rounding are kept ([`Triangle::from_vertices`], not [`Triangle::new`]) so the mesh stays
    /// closed; intersectors report no hit for them.
    #[must_use]
    pub fn triangles<R: Real>(&self) -> Vec<Triangle<R>> {
        let v = self.vertices_in::<R>();
        self.triangles
            .iter()
            .map(|t| Triangle::from_vertices(t.map(|i| v[i as usize].clone())))
            .collect()
    }

    /// The triangles in `R` that [`Triangle::new`] accepts (those that degenerate by rounding are
    /// skipped), with, for each, the index of its triangle in [`IndexedMesh::triangles`].
    #[must_use]
    pub fn nondegenerate_triangles<R: Real>(&self) -> (Vec<Triangle<R>>, Vec<usize>) {
        let verts = self.vertices_in::<R>();
        let mut tris = Vec::with_capacity(self.triangles.len());
        let mut ids = Vec::with_capacity(self.triangles.len());
        for (i, f) in self.triangles.iter().enumerate() {
            let [a, b, c] = f.map(|k| verts[k as usize].clone());
            if let Ok(t) = Triangle::new(a, b, c) {
                tris.push(t);
                ids.push(i);
            }
        }
        (tris, ids)
    }

    /// The triangles as corner triples in `f64` (the form a scene's `mesh` shape takes).
    #[must_use]
    pub fn corners(&self) -> Vec<[[f64; 3]; 3]> {
        self.triangles
            .iter()
            .map(|f| f.map(|i| self.vertices[i as usize]))
            .collect()
    }

    /// The distinct edges `[a, b]` with `a < b`, in first-seen order.
    #[must_use]
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut seen = HashMap::new();
        let mut out = Vec::new();
        for t in &self.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let e = [a.min(b), a.max(b)];
                if seen.insert(e, ()).is_none() {
                    out.push(e);
                }
            }
        }
        out
    }

    /// True when every directed edge appears exactly once and its reverse exactly once: the mesh
    /// is closed and consistently oriented (each edge shared by exactly two triangles).
    #[must_use]
    pub fn is_closed(&self) -> bool {
        let mut directed: Vec<[u32; 2]> = self
            .triangles
            .iter()
            .flat_map(|f| [[f[0], f[1]], [f[1], f[2]], [f[2], f[0]]])
            .collect();
        directed.sort_unstable();
        let n = directed.len();
        directed.dedup();
        if directed.len() != n {
            return false;
        }
        directed
            .iter()
            .all(|&[a, b]| directed.binary_search(&[b, a]).is_ok())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn procedural_meshes_are_closed() {
        let s = IndexedMesh::uv_sphere([0.0; 3], 1.0, 5, 7);
        assert_eq!(s.triangle_count(), 2 * 7 * 4);
        assert!(s.is_closed());
        let c = IndexedMesh::cube([1.0, 2.0, 3.0], 0.5, 3);
        assert_eq!(c.triangle_count(), 12 * 9);
        assert_eq!(c.vertices.len(), 6 * 9 + 2);
        assert!(c.is_closed());
        assert!(IndexedMesh::bumpy_sphere_with_triangles([0.0; 3], 1.0, 1000).is_closed());
        assert_eq!(s.edges().len(), 3 * s.triangle_count() / 2);
    }

    /// `is_closed` catches an open mesh (a triangle removed) and a flipped triangle.
    #[test]
    fn is_closed_rejects_open_and_misoriented_meshes() {
        let mut open = IndexedMesh::cube([0.0; 3], 1.0, 2);
        open.triangles.pop();
        assert!(!open.is_closed());
        let mut flipped = IndexedMesh::uv_sphere([0.0; 3], 1.0, 3, 5);
        flipped.triangles[4].swap(1, 2);
        assert!(!flipped.is_closed());
    }

    /// The poles of a bumpy sphere sit at exactly `radius` (the displacement vanishes there).
    #[test]
    fn bumpy_sphere_poles_are_undisplaced() {
        let m = IndexedMesh::bumpy_sphere([1.0, 2.0, 3.0], 2.0, 6, 12, 0.05, 7.0);
        assert_eq!(m.vertices[0], [1.0, 2.0, 5.0]);
        assert_eq!(*m.vertices.last().unwrap(), [1.0, 2.0, 1.0]);
    }
}
