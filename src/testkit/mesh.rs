//! Closed test meshes with a known inside: the raw material of the watertightness experiments
//! (`raycheck probe`, `tests/watertight.rs`, the property strategies).
//!
//! A [`ClosedMesh`] is an [`IndexedMesh`] (closed, outward-oriented) with a point inside it by
//! construction and a radius around that point meant to stay inside. The generators here — the
//! jittered sphere, the cube, random tetrahedra and random convex polyhedra — draw from a seeded
//! `rng`, so a seed names a mesh; their draw order is part of that contract (tests' cases and
//! `raycheck probe` tables depend on it).
//!
//! Insideness is decided exactly ([`inside_exact`]): a point strictly on the inner side of every
//! face plane of a closed, consistently oriented mesh has winding number ≥ 1, because every face
//! then contributes a positive solid angle and the total is a multiple of 4π. The check runs on the
//! mesh *as rounded to `R`*, so "inside" is a fact about the very triangles under test. Rays from
//! inside, aimed at vertices and edges, are in [`super::aims`].

use std::cmp::Ordering;

use rand::Rng;
use rug::Rational;

use crate::geometry::Vec3;
use crate::mesh::f64x3::{add, cross, dot, norm, scale, sub};
use crate::mesh::{rotation_from_quaternion, similarity, IndexedMesh, Rotation};
use crate::oracle::rational::{self as rat, Q3};
use crate::real::Real;
use crate::scene::{CameraSpec, Geometry, LoadedScene, Material, RenderDefaults, ShapeSpec};
use crate::shapes::Shape;
use crate::testkit::queries::{random_in_ball, random_unit};

/// A closed, outward-oriented [`IndexedMesh`] with a known inside.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedMesh {
    /// The mesh.
    pub mesh: IndexedMesh,
    /// A point inside the mesh by construction (the centre of a sphere, the centroid of a
    /// tetrahedron), moved along with the mesh by [`ClosedMesh::transformed`].
    pub center: [f64; 3],
    /// A radius around `center` meant to stay inside (before rounding to a precision); origins
    /// drawn from that ball are still checked exactly with [`inside_exact`].
    pub inner_radius: f64,
}

/// The kinds of closed mesh the generators make.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MeshKind {
    /// A latitude–longitude sphere, each vertex's radius jittered.
    Sphere,
    /// The cube `[−1, 1]³`, two triangles per face.
    Cube,
    /// A random tetrahedron.
    Tetrahedron,
    /// The convex hull of random points on the unit sphere.
    Convex,
}

/// A uniformly random rotation: a uniform point of the unit 4-sphere (rejection from the
/// 4-cube) as a quaternion.
pub fn random_rotation(rng: &mut impl Rng) -> Rotation {
    loop {
        let q: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
        let l2: f64 = q.iter().map(|c| c * c).sum();
        if l2 > 1e-4 && l2 <= 1.0 {
            return rotation_from_quaternion(q);
        }
    }
}

impl ClosedMesh {
    /// The mesh mapped by `x ↦ rotation·(scale·x) + translate`, computed once per vertex in
    /// `f64` so shared vertices stay bit-identical; the centre moves along.
    #[must_use]
    pub fn transformed(&self, rotation: &Rotation, scale: f64, translate: [f64; 3]) -> ClosedMesh {
        ClosedMesh {
            mesh: self.mesh.transformed(rotation, scale, translate),
            center: similarity(rotation, scale, translate, self.center),
            inner_radius: self.inner_radius * scale.abs(),
        }
    }

    /// A scene holding this mesh alone (a placeholder camera, one diffuse material), for
    /// [`crate::scene::Scene::build`].
    #[must_use]
    pub fn scene(&self) -> LoadedScene {
        triangles_scene(self.mesh.corners())
    }
}

/// A scene of the given triangles as one `mesh` shape, with a placeholder camera and one
/// diffuse material.
#[must_use]
pub fn triangles_scene(triangles: Vec<[[f64; 3]; 3]>) -> LoadedScene {
    LoadedScene {
        file: "<probe mesh>".into(),
        camera: CameraSpec {
            origin: [0.0, 0.0, 5.0],
            target: [0.0, 0.0, 0.0],
            up: [0.0, 1.0, 0.0],
            fov: 40.0,
            width: 1,
            height: 1,
        },
        materials: vec![(
            "white".into(),
            Material::Diffuse {
                albedo: [0.8, 0.8, 0.8],
            },
        )],
        shapes: vec![ShapeSpec {
            type_name: "mesh",
            material: 0,
            geometry: Geometry::Triangles(triangles),
        }],
        lights: Vec::new(),
        ambient: None,
        render: RenderDefaults::default(),
        warnings: Vec::new(),
    }
}

/// A latitude–longitude sphere of `segments` longitudes (≥ 3) and `segments / 2` latitude bands
/// (≥ 2), radius `radius`, each vertex's radius multiplied by `1 + jitter·U(−1, 1)` (`jitter` in
/// `[0, 0.5]`; 0 gives Embree's `createTriangleSphere`-style tessellation): the tessellation of
/// [`IndexedMesh::uv_sphere`], one draw per vertex in vertex order. The poles are single vertices
/// and the seam closes by index, so the mesh is closed.
///
/// # Panics
/// When `segments < 3` or `jitter` is outside `[0, 0.5]`.
pub fn uv_sphere(segments: u32, radius: f64, jitter: f64, rng: &mut impl Rng) -> ClosedMesh {
    assert!(segments >= 3, "uv_sphere: need at least 3 segments");
    assert!(
        (0.0..=0.5).contains(&jitter),
        "uv_sphere: jitter in [0, 0.5]"
    );
    let rings = (segments / 2).max(2);
    let mesh =
        IndexedMesh::sphere_with_radii([0.0; 3], rings as usize, segments as usize, |_, _| {
            radius * (1.0 + jitter * rng.random_range(-1.0..=1.0))
        });
    // The inscribed radius of the coarsest tessellation (3 segments, 2 bands) is ≈ 0.45 r; a
    // quarter of the smallest radius stays inside for every tessellation and jitter ≤ 0.5.
    ClosedMesh {
        mesh,
        center: [0.0; 3],
        inner_radius: 0.25 * radius * (1.0 - jitter),
    }
}

/// The cube `[−1, 1]³`, two triangles per face, outward: vertex `i` at `(±1, ±1, ±1)` by the bits
/// of `i`. (Not [`IndexedMesh::cube`]`(…, 1)`, whose vertex and triangle order differ: seeded
/// aims index into this order.)
#[must_use]
pub fn cube() -> ClosedMesh {
    let vertices: Vec<[f64; 3]> = (0..8)
        .map(|i| {
            [
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -1.0 } else { 1.0 },
                if i & 4 == 0 { -1.0 } else { 1.0 },
            ]
        })
        .collect();
    // Each face as a quad (a, b, c, d) counter-clockwise seen from outside.
    let quads = [
        [0, 4, 6, 2], // x = −1
        [1, 3, 7, 5], // x = +1
        [0, 1, 5, 4], // y = −1
        [2, 6, 7, 3], // y = +1
        [0, 2, 3, 1], // z = −1
        [4, 5, 7, 6], // z = +1
    ];
    let triangles = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    ClosedMesh {
        mesh: IndexedMesh {
            vertices,
            triangles,
        },
        center: [0.0; 3],
        inner_radius: 0.5,
    }
}

/// A random tetrahedron of four points in the unit ball, well-shaped (volume ≥ 0.02), oriented
/// outward.
pub fn tetrahedron(rng: &mut impl Rng) -> ClosedMesh {
    loop {
        let p: [[f64; 3]; 4] = std::array::from_fn(|_| random_in_ball(rng));
        let vol = dot(cross(sub(p[1], p[0]), sub(p[2], p[0])), sub(p[3], p[0])) / 6.0;
        if vol.abs() < 0.02 {
            continue;
        }
        // With positive volume, p3 lies on the positive side of (p0, p1, p2): that face must be
        // reversed to face away from p3.
        let faces = if vol > 0.0 {
            vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
        } else {
            vec![[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]]
        };
        let center = scale(add(add(p[0], p[1]), add(p[2], p[3])), 0.25);
        // Inradius = 3V / total area; half of it is the ball origins are drawn from (the
        // centroid need not be the incentre; the exact check confirms every origin).
        let area: f64 = faces
            .iter()
            .map(|f: &[usize; 3]| 0.5 * norm(cross(sub(p[f[1]], p[f[0]]), sub(p[f[2]], p[f[0]]))))
            .sum();
        let triangles = faces.iter().map(|f| f.map(|i| i as u32)).collect();
        return ClosedMesh {
            mesh: IndexedMesh {
                vertices: p.to_vec(),
                triangles,
            },
            center,
            inner_radius: 0.5 * 3.0 * vol.abs() / area,
        };
    }
}

/// The sign of `(b − a) × (c − a) · (p − a)`, exactly.
#[must_use]
pub fn orient_exact(a: &Q3, b: &Q3, c: &Q3, p: &Q3) -> Ordering {
    let n = rat::cross(&rat::sub(b, a), &rat::sub(c, a));
    rat::dot(&n, &rat::sub(p, a)).cmp0()
}

/// The sign of `(b − a) × (c − a) · (p − a)` for `f64` inputs, by a floating-point filter with
/// a rational fallback: the determinant is evaluated in `f64` with a forward error bound
/// (each term of the expansion carries at most 7 roundings relative to the permanent, plus the
/// 3 subtractions of the differences); only when the bound straddles 0 is it redone exactly.
#[must_use]
pub fn orient_f64(a: [f64; 3], b: [f64; 3], c: [f64; 3], p: [f64; 3]) -> Ordering {
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let n = cross(ab, ac);
    let det = dot(n, ap);
    // Permanent: the same expansion with absolute values, from the absolute differences.
    let abs = |v: [f64; 3]| v.map(f64::abs);
    let (aab, aac, aap) = (abs(ab), abs(ac), abs(ap));
    let perm_n = [
        aab[1] * aac[2] + aab[2] * aac[1],
        aab[2] * aac[0] + aab[0] * aac[2],
        aab[0] * aac[1] + aab[1] * aac[0],
    ];
    let perm = dot(perm_n, aap);
    // Differences are rounded (relative u each), products and sums add up to 7 more roundings:
    // 10u·(1 + small) covers all of it; 16u is generous.
    let bound = 16.0 * f64::EPSILON * perm;
    if det.is_finite() && perm.is_finite() && det.abs() > bound {
        return if det > 0.0 {
            Ordering::Greater
        } else {
            Ordering::Less
        };
    }
    let q = |v: [f64; 3]| v.map(|x| Rational::from_f64(x).expect("finite coordinate"));
    orient_exact(&q(a), &q(b), &q(c), &q(p))
}

/// True when `p` lies strictly on the inner side of every face plane of the closed, outward-
/// oriented mesh `verts`/`faces` (values in `R`): then `p` is strictly inside (winding number ≥ 1;
/// see the module documentation). Exact.
#[must_use]
pub fn inside_exact<R: Real>(verts: &[Vec3<R>], faces: &[[u32; 3]], p: &Vec3<R>) -> bool {
    if R::MANTISSA_BITS <= 53 {
        // Every value of R is an f64: use the filtered predicate.
        let v: Vec<[f64; 3]> = verts.iter().map(Vec3::to_f64).collect();
        let pf = p.to_f64();
        return faces.iter().all(|f| {
            orient_f64(v[f[0] as usize], v[f[1] as usize], v[f[2] as usize], pf) == Ordering::Less
        });
    }
    let Some(pq) = p.to_rational() else {
        return false;
    };
    let v: Vec<Q3> = verts
        .iter()
        .map(|x| x.to_rational().expect("finite vertex"))
        .collect();
    faces.iter().all(|f| {
        orient_exact(&v[f[0] as usize], &v[f[1] as usize], &v[f[2] as usize], &pq) == Ordering::Less
    })
}

/// The convex hull of `points` (in general position: no four coplanar, no three collinear), by
/// brute force with exact orientation tests: a triple is a face when every other point lies
/// strictly on its negative side. `None` when four points are coplanar (degenerate input) or the
/// hull is not closed.
#[must_use]
pub fn convex_hull(points: &[[f64; 3]]) -> Option<ClosedMesh> {
    let n = points.len();
    if n < 4 {
        return None;
    }
    let mut triangles = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            for k in j + 1..n {
                let mut pos = 0;
                let mut neg = 0;
                for (m, &pm) in points.iter().enumerate() {
                    if m == i || m == j || m == k {
                        continue;
                    }
                    match orient_f64(points[i], points[j], points[k], pm) {
                        Ordering::Greater => pos += 1,
                        Ordering::Less => neg += 1,
                        Ordering::Equal => return None,
                    }
                }
                if pos == 0 {
                    triangles.push([i as u32, j as u32, k as u32]);
                } else if neg == 0 {
                    triangles.push([i as u32, k as u32, j as u32]);
                }
            }
        }
    }
    let centroid = scale(
        points.iter().fold([0.0; 3], |a, &p| add(a, p)),
        1.0 / n as f64,
    );
    // Distance from the centroid to the nearest face plane, halved.
    let inner = triangles
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| points[i as usize]);
            let nrm = cross(sub(b, a), sub(c, a));
            (dot(nrm, sub(a, centroid)) / norm(nrm)).abs()
        })
        .fold(f64::INFINITY, f64::min);
    let mesh = IndexedMesh {
        vertices: points.to_vec(),
        triangles,
    };
    mesh.is_closed().then_some(ClosedMesh {
        mesh,
        center: centroid,
        inner_radius: 0.5 * inner,
    })
}

/// The convex hull of `n` (≥ 4) random points on the unit sphere (retried until it is closed and
/// contains its centroid comfortably). Points not on the hull cannot occur (all lie on the
/// sphere), so every point is a vertex.
///
/// # Panics
/// When `n < 4`.
pub fn random_convex(n: usize, rng: &mut impl Rng) -> ClosedMesh {
    assert!(n >= 4, "random_convex: need at least 4 points");
    loop {
        let pts: Vec<[f64; 3]> = (0..n).map(|_| random_unit(rng)).collect();
        if let Some(m) = convex_hull(&pts) {
            if m.inner_radius > 0.02 {
                return m;
            }
        }
    }
}

/// The triangles of `mesh` that are non-degenerate in `R`, as [`Shape`]s.
#[must_use]
pub fn mesh_shapes<R: Real>(mesh: &IndexedMesh) -> Vec<Shape<R>> {
    mesh.nondegenerate_triangles::<R>()
        .0
        .into_iter()
        .map(Shape::Triangle)
        .collect()
}

/// A certificate that `p` (in `R`) is strictly inside the mesh as rounded to `R`, for a mesh
/// whose `f64` form is convex and contains `mesh.center`: with `r_in` the distance from the
/// centre to the nearest face plane and `δ` the largest distance any vertex moves when rounded
/// to `R`, every point within `r_in − δ` of the centre is inside. (Rounding moves every point of
/// the surface by at most `δ` — a point of a triangle is a convex combination of its corners —
/// so the straight-line deformation from the `f64` mesh to the rounded one never crosses that
/// ball, and winding numbers do not change under a deformation that avoids the point.)
///
/// Unlike [`inside_exact`] this survives faces that fold over when rounding collapses them (the
/// pole caps of a finely tessellated sphere far from the origin in `f32`). The distances are
/// computed in `f64` and the certificate demands a relative margin of `10⁻⁹`.
#[must_use]
pub fn inside_by_construction<R: Real>(mesh: &ClosedMesh, p: &Vec3<R>) -> bool {
    let c = mesh.center;
    let m = &mesh.mesh;
    let r_in = m
        .triangles
        .iter()
        .map(|f| {
            let [a, b, cc] = f.map(|i| m.vertices[i as usize]);
            let n = cross(sub(b, a), sub(cc, a));
            dot(n, sub(a, c)) / norm(n)
        })
        .fold(f64::INFINITY, f64::min);
    let delta = m
        .vertices
        .iter()
        .map(|&v| norm(sub(Vec3::<R>::from_f64(v).to_f64(), v)))
        .fold(0.0, f64::max);
    let dist = norm(sub(p.to_f64(), c));
    // p itself may not be an f64 (wide R): its f64 rounding moves it by ≤ 2⁻⁵³ relative.
    let p_round = norm(p.to_f64()) * f64::EPSILON;
    r_in > 0.0 && dist + delta + p_round < r_in * (1.0 - 1e-9)
}
