//! Leaks on a scene's closed meshes: rays from strictly inside a closed triangle mesh that find
//! no hit at all, with the candidate's precision and triangle formulation.
//!
//! A `mesh` (or any `[[shapes]]` entry made of triangles) is *closed* when, its corners welded by
//! their exact `f64` values, every edge is shared by exactly two triangles. Such a surface has an
//! inside, and every ray from a point strictly inside crosses it before escaping: a miss is a
//! leak, whatever the ray's aim. The origins are taken just below faces (inside by the `f64`
//! winding number, at a margin far above any rounding of the mesh); the rays aim exactly at the
//! face's vertices and at representable points of its edges (the testkit's [`ray_through`] and
//! [`random_edge_point`], the watertightness experiments' aims), where cracks are, plus one
//! random direction.

use std::collections::HashMap;

use rand::rngs::SmallRng;
use rand::SeedableRng;

use crate::geometry::{Ray, Vec3};
use crate::mesh::f64x3::{add, cross, dot, norm, scale, sub};
use crate::real::Real;
use crate::scene::{Geometry, LoadedScene, Scene};
use crate::testkit::aims::{random_edge_point, ray_through};
use crate::testkit::queries::random_unit;

/// A closed mesh of the scene: its `[[shapes]]` index, welded vertices and faces (oriented
/// consistently), and the inside origins with the face each lies under.
#[derive(Clone, Debug)]
pub struct ClosedShape {
    /// Index of its `[[shapes]]` entry.
    pub shape: usize,
    /// Welded vertices (`f64`, as in the file after scale and translate).
    pub vertices: Vec<[f64; 3]>,
    /// Faces as vertex indices; `faces[i]` is the entry's triangle `i`.
    pub faces: Vec<[u32; 3]>,
    /// Points strictly inside, each with the face it lies just below.
    pub origins: Vec<([f64; 3], usize)>,
}

/// The closed meshes among the scene's triangle shapes, with up to `origins` inside origins
/// each. A shape of triangles that is open, or not orientable, is left out (it has no inside).
#[must_use]
pub fn closed_meshes(loaded: &LoadedScene, origins: usize) -> Vec<ClosedShape> {
    loaded
        .shapes
        .iter()
        .enumerate()
        .filter_map(|(i, s)| match &s.geometry {
            Geometry::Triangles(tris) if tris.len() >= 4 => closed_mesh(i, tris, origins),
            _ => None,
        })
        .collect()
}

/// Welds `tris`, checks closedness, orients and finds inside origins.
fn closed_mesh(shape: usize, tris: &[[[f64; 3]; 3]], origins: usize) -> Option<ClosedShape> {
    // Step: weld corners by their exact bits (a mesh written with shared vertices has bit-equal
    // corners; nothing is merged by tolerance).
    let mut index: HashMap<[u64; 3], u32> = HashMap::new();
    let mut vertices = Vec::new();
    let mut faces = Vec::with_capacity(tris.len());
    for t in tris {
        let f = t.map(|v| {
            *index.entry(v.map(f64::to_bits)).or_insert_with(|| {
                vertices.push(v);
                (vertices.len() - 1) as u32
            })
        });
        faces.push(f);
    }
    // Step: every undirected edge must belong to exactly two faces.
    let mut edge_faces: HashMap<[u32; 2], Vec<usize>> = HashMap::new();
    for (fi, f) in faces.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (f[k], f[(k + 1) % 3]);
            edge_faces.entry([a.min(b), a.max(b)]).or_default().push(fi);
        }
    }
    if edge_faces.values().any(|v| v.len() != 2) {
        return None;
    }
    let faces = orient(&faces, &edge_faces)?;
    let origins = inside_origins(&vertices, &faces, origins);
    (!origins.is_empty()).then_some(ClosedShape {
        shape,
        vertices,
        faces,
        origins,
    })
}

/// True when face `f` runs along the edge from `a` to `b` (in that direction).
fn runs(f: &[u32; 3], a: u32, b: u32) -> bool {
    (0..3).any(|k| f[k] == a && f[(k + 1) % 3] == b)
}

/// The faces oriented consistently (each edge traversed once in each direction), by a
/// breadth-first walk over edge neighbours flipping where needed; `None` when not orientable.
fn orient(faces: &[[u32; 3]], edge_faces: &HashMap<[u32; 2], Vec<usize>>) -> Option<Vec<[u32; 3]>> {
    let mut out = faces.to_vec();
    let mut done = vec![false; faces.len()];
    for start in 0..faces.len() {
        if done[start] {
            continue;
        }
        done[start] = true;
        let mut queue = std::collections::VecDeque::from([start]);
        while let Some(fi) = queue.pop_front() {
            let f = out[fi];
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                let key = [a.min(b), a.max(b)];
                let Some(other) = edge_faces[&key].iter().copied().find(|&g| g != fi) else {
                    continue;
                };
                // A consistent neighbour runs the shared edge the other way (b → a).
                let consistent = runs(&out[other], b, a);
                if done[other] {
                    if !consistent {
                        return None;
                    }
                    continue;
                }
                if !consistent {
                    out[other].swap(1, 2);
                }
                done[other] = true;
                queue.push_back(other);
            }
        }
    }
    Some(out)
}

/// The winding number of the closed, consistently oriented mesh about `p` (f64): the sum of the
/// faces' signed solid angles over 4π (Van Oosterom–Strackee), ±1 inside, 0 outside.
fn winding(vertices: &[[f64; 3]], faces: &[[u32; 3]], p: [f64; 3]) -> f64 {
    let mut sum = 0.0;
    for f in faces {
        let [a, b, c] = f.map(|i| sub(vertices[i as usize], p));
        let (la, lb, lc) = (norm(a), norm(b), norm(c));
        // The solid angle's tangent half-angle formula: det / (products of lengths and dots).
        let num = dot(a, cross(b, c));
        let den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
        sum += 2.0 * libm::atan2(num, den);
    }
    sum / (4.0 * std::f64::consts::PI)
}

/// Up to `count` origins just below faces spread over the mesh: the face's centroid moved
/// inwards along its normal, then rounded to `f32` (so that every precision of the ladder, all
/// at least as wide, holds the origin exactly), kept where the winding number at the rounded
/// point is within `10⁻³` of ±1.
///
/// The depth is a hundredth of the face's shortest edge, at least 4 `f32` ULPs of the point (so
/// the rounding cannot carry it back to the surface), plus — when the mesh's vertices are not
/// all `f32` values — 64 `f32` ULPs of the mesh's magnitude, so that rounding the mesh to a
/// narrow precision cannot move the surface across the origin. A face whose quarter shortest
/// edge is below the depth gets no origin.
fn inside_origins(
    vertices: &[[f64; 3]],
    faces: &[[u32; 3]],
    count: usize,
) -> Vec<([f64; 3], usize)> {
    let to_f32 = |v: [f64; 3]| v.map(|x| f64::from(x as f32));
    let magnitude = vertices
        .iter()
        .flat_map(|v| v.iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    let ulp32 = |x: f64| f64::from(f32::EPSILON) * x;
    let exact32 = vertices.iter().all(|&v| to_f32(v) == v);
    let mesh_margin = if exact32 {
        0.0
    } else {
        64.0 * ulp32(magnitude)
    };
    let step = (faces.len() / count.max(1)).max(1);
    let mut out = Vec::new();
    for fi in (0..faces.len()).step_by(step) {
        let [a, b, c] = faces[fi].map(|i| vertices[i as usize]);
        let n = cross(sub(b, a), sub(c, a));
        let shortest = norm(sub(b, a)).min(norm(sub(c, b))).min(norm(sub(a, c)));
        let centroid = scale(add(add(a, b), c), 1.0 / 3.0);
        let point_magnitude = centroid.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let depth = (0.01 * shortest).max(4.0 * ulp32(point_magnitude)) + mesh_margin;
        if norm(n) == 0.0 || depth > 0.25 * shortest {
            continue;
        }
        let unit = scale(n, 1.0 / norm(n));
        // Either side may be the inside (the orientation's global sign is unknown).
        for side in [-depth, depth] {
            let p = to_f32(add(centroid, scale(unit, side)));
            let w = winding(vertices, faces, p);
            if (w.abs() - 1.0).abs() < 1e-3 {
                out.push((p, fi));
                break;
            }
        }
        if out.len() == count {
            break;
        }
    }
    out
}

/// One leak found: which mesh, the face under the origin, what the ray aimed at.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Leak {
    /// `[[shapes]]` index of the mesh.
    pub shape: usize,
    /// The triangle (within the shape) the origin lies under.
    pub face: usize,
    /// `a vertex`, `an edge` or `a random direction`.
    pub aim: &'static str,
}

/// Leak counts of one mesh set in one scene build.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LeakCount {
    /// Rays cast.
    pub rays: u64,
    /// Rays that found no hit.
    pub leaks: u64,
    /// The first few leaks (at most 8).
    pub first: Vec<Leak>,
}

/// Casts the leak rays of every mesh in `meshes` through `scene` (the candidate's precision and
/// formulations) and counts the misses. The rays are drawn from a fixed seed per mesh, so every
/// candidate in the same precision casts the same rays.
#[must_use]
pub fn count_leaks<R: Real>(scene: &Scene<R>, meshes: &[ClosedShape]) -> LeakCount {
    let mut out = LeakCount::default();
    for m in meshes {
        let mut rng = SmallRng::seed_from_u64(0x1eac_0000 + m.shape as u64);
        let verts: Vec<Vec3<R>> = m.vertices.iter().map(|&v| Vec3::from_f64(v)).collect();
        for &(o, fi) in &m.origins {
            let origin = Vec3::<R>::from_f64(o);
            let f = m.faces[fi];
            let mut rays: Vec<(Option<Ray<R>>, &'static str)> = Vec::new();
            // Exactly at each vertex of the face above, and at a representable point of each
            // of its edges: where a non-watertight test has its cracks.
            for k in 0..3 {
                let (a, b) = (&verts[f[k] as usize], &verts[f[(k + 1) % 3] as usize]);
                rays.push((ray_through(&origin, a), "a vertex"));
                let e = random_edge_point(a, b, 16, &mut rng);
                rays.push((e.and_then(|p| ray_through(&origin, &p)), "an edge"));
            }
            rays.push((
                Some(Ray::new(
                    origin.clone(),
                    Vec3::from_f64(random_unit(&mut rng)),
                )),
                "a random direction",
            ));
            for (ray, aim) in rays {
                let Some(ray) = ray else { continue };
                out.rays += 1;
                if scene
                    .closest(&ray, &R::zero(), &R::infinity(), None)
                    .is_none()
                {
                    out.leaks += 1;
                    if out.first.len() < 8 {
                        out.first.push(Leak {
                            shape: m.shape,
                            face: fi,
                            aim,
                        });
                    }
                }
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::IndexedMesh;

    fn corners(m: &IndexedMesh) -> Vec<[[f64; 3]; 3]> {
        m.corners()
    }

    /// A closed cube is found, with origins inside (winding ±1); with one face removed it is
    /// open and left out; with a face flipped it is re-oriented and still found.
    #[test]
    fn closed_meshes_are_found_and_open_ones_left_out() {
        let cube = IndexedMesh::cube([0.5, 0.0, -2.0], 1.0, 2);
        let found = closed_mesh(3, &corners(&cube), 16).expect("closed");
        assert_eq!(found.shape, 3);
        assert!(!found.origins.is_empty());
        for (p, _) in &found.origins {
            assert!((p[0] - 0.5).abs() < 1.0 && p[1].abs() < 1.0 && (p[2] + 2.0).abs() < 1.0);
        }
        let mut open = corners(&cube);
        open.pop();
        assert!(closed_mesh(0, &open, 16).is_none());
        let mut flipped = corners(&cube);
        flipped[5].swap(1, 2);
        assert!(closed_mesh(0, &flipped, 16).is_some());
    }

    /// The winding number is ±1 inside the unit cube and 0 outside.
    #[test]
    fn winding_number_inside_and_outside() {
        let cube = IndexedMesh::cube([0.0; 3], 1.0, 1);
        let w_in = winding(&cube.vertices, &cube.triangles, [0.1, 0.2, -0.3]);
        let w_out = winding(&cube.vertices, &cube.triangles, [3.0, 0.0, 0.0]);
        assert!((w_in.abs() - 1.0).abs() < 1e-12, "{w_in}");
        assert!(w_out.abs() < 1e-12, "{w_out}");
    }
}
