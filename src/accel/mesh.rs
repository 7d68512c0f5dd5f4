//! Primitive boxes, and procedural closed meshes for tests, benches and probes.
//!
//! An [`IndexedMesh`] keeps shared vertices shared: [`IndexedMesh::triangles`] rounds each vertex
//! to `R` *once*, so two triangles sharing an edge hold bit-identical copies of its endpoints —
//! the precondition of a watertight test that finds no crack in a closed mesh.

use std::collections::HashMap;
use std::f64::consts::PI;

use crate::geometry::Vec3;
use crate::real::Real;
use crate::shapes::{Aabb, Sphere, Triangle};

/// The box of a triangle: componentwise min/max of its vertices (exact, no rounding).
#[must_use]
pub fn triangle_bounds<R: Real>(t: &Triangle<R>) -> Aabb<R> {
    let [a, b, c] = &t.v;
    Aabb {
        min: a.min(b).min(c),
        max: a.max(b).max(c),
    }
}

/// A box that contains the sphere as represented in `R`: `c ∓ r` rounded to nearest, then moved
/// one representable value outwards (round-to-nearest errs by at most half an ulp, so one step
/// makes the bound safe).
#[must_use]
pub fn sphere_bounds<R: Real>(s: &Sphere<R>) -> Aabb<R> {
    let lo = s.center.map(|c| (c.clone() - &s.radius).next_down());
    let hi = s.center.map(|c| (c.clone() + &s.radius).next_up());
    Aabb { min: lo, max: hi }
}

/// A triangle mesh with shared vertices (given in `f64`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IndexedMesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Vertex indices, counter-clockwise seen from outside (closed meshes).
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
        assert!(
            rings >= 2 && segments >= 3,
            "uv sphere needs rings ≥ 2, segments ≥ 3"
        );
        let point = |theta: f64, phi: f64| {
            let r =
                radius * (1.0 + amplitude * (frequency * theta).sin() * (frequency * phi).sin());
            [
                center[0] + r * theta.sin() * phi.cos(),
                center[1] + r * theta.sin() * phi.sin(),
                center[2] + r * theta.cos(),
            ]
        };
        let mut vertices = vec![[center[0], center[1], center[2] + radius]];
        for i in 1..rings {
            let theta = PI * i as f64 / rings as f64;
            for j in 0..segments {
                vertices.push(point(theta, 2.0 * PI * j as f64 / segments as f64));
            }
        }
        vertices.push([center[0], center[1], center[2] - radius]);
        let south = (vertices.len() - 1) as u32;
        // Ring i ∈ 1..rings, column j (wrapping at the seam).
        let v = |i: usize, j: usize| (1 + (i - 1) * segments + j % segments) as u32;
        let mut triangles = Vec::with_capacity(2 * segments * (rings - 1));
        for j in 0..segments {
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

    /// The vertices rounded to `R` (each once).
    #[must_use]
    pub fn vertices_in<R: Real>(&self) -> Vec<Vec3<R>> {
        self.vertices.iter().map(|&v| Vec3::from_f64(v)).collect()
    }

    /// The triangles in `R`, sharing bit-identical vertices. Triangles that became degenerate by
    /// rounding are kept (as the struct, not through [`Triangle::new`]) so the mesh stays closed;
    /// intersectors report no hit for them.
    #[must_use]
    pub fn triangles<R: Real>(&self) -> Vec<Triangle<R>> {
        let v = self.vertices_in::<R>();
        self.triangles
            .iter()
            .map(|t| Triangle {
                v: t.map(|i| v[i as usize].clone()),
            })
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
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed mesh uses every edge exactly twice.
    fn assert_closed(m: &IndexedMesh) {
        let mut uses: HashMap<[u32; 2], u32> = HashMap::new();
        for t in &m.triangles {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                *uses.entry([a.min(b), a.max(b)]).or_default() += 1;
            }
        }
        assert!(uses.values().all(|&u| u == 2), "open or non-manifold edge");
    }

    #[test]
    fn procedural_meshes_are_closed() {
        let s = IndexedMesh::uv_sphere([0.0; 3], 1.0, 5, 7);
        assert_eq!(s.triangle_count(), 2 * 7 * 4);
        assert_closed(&s);
        let c = IndexedMesh::cube([1.0, 2.0, 3.0], 0.5, 3);
        assert_eq!(c.triangle_count(), 12 * 9);
        assert_eq!(c.vertices.len(), 6 * 9 + 2);
        assert_closed(&c);
        assert_closed(&IndexedMesh::bumpy_sphere_with_triangles(
            [0.0; 3], 1.0, 1000,
        ));
    }

    #[test]
    fn sphere_bounds_contain_the_exact_sphere() {
        let s = Sphere::new(Vec3::<f32>::from_f64([0.1, -0.3, 1e5]), 0.7f32).unwrap();
        let b = sphere_bounds(&s);
        for a in 0..3 {
            let c = crate::real::exact(&s.center[a]);
            let r = crate::real::exact(&s.radius);
            assert!(crate::real::exact(&b.min[a]) <= c.clone() - &r);
            assert!(crate::real::exact(&b.max[a]) >= c + r);
        }
    }
}
