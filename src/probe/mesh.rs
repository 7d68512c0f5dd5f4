//! Closed triangle meshes and rays that test them: the raw material of the watertightness
//! experiments.
//!
//! A [`Mesh`] is an indexed triangle list in `f64`: every triangle refers to its corners by index,
//! so two triangles sharing an edge share the very same vertex values, and after rounding to any
//! precision `R` they still do (one `f64` rounds to one `R`). That bit-identity is what a
//! watertight intersector relies on; a mesh written as independent triangle soups would test
//! something else.
//!
//! Insideness is decided exactly ([`inside_exact`]): a point strictly on the inner side of every
//! face plane of a closed, consistently oriented mesh has winding number ≥ 1, because every face
//! then contributes a positive solid angle and the total is a multiple of 4π. The check runs on the
//! mesh *as rounded to `R`*, so "inside" is a fact about the very triangles under test.

use std::cmp::Ordering;

use rand::Rng;
use rug::Rational;

use crate::geometry::{Ray, Vec3};
use crate::oracle::rational::{cross, dot, sub, Q3};
use crate::real::Real;
use crate::scene::{CameraSpec, Geometry, LoadedScene, Material, RenderDefaults, ShapeSpec};
use crate::shapes::{Shape, Triangle};

use crate::testkit::queries::{random_in_ball, random_unit};

/// An indexed, closed, outward-oriented triangle mesh in `f64`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Faces as vertex indices, counter-clockwise seen from outside: `(v1 − v0) × (v2 − v0)`
    /// points out of the mesh.
    pub faces: Vec<[u32; 3]>,
    /// A point inside the mesh by construction (the centre of a sphere, the centroid of a
    /// tetrahedron), moved along with the mesh by [`Mesh::transformed`].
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

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale3(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn cross3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm3(a: [f64; 3]) -> f64 {
    dot3(a, a).sqrt()
}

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

/// `m · v`.
#[must_use]
pub fn rotate(m: &Rotation, v: [f64; 3]) -> [f64; 3] {
    [dot3(m[0], v), dot3(m[1], v), dot3(m[2], v)]
}

impl Mesh {
    /// The mesh mapped by `x ↦ rotation·(scale·x) + translate`, computed once per vertex in
    /// `f64` so shared vertices stay bit-identical.
    #[must_use]
    pub fn transformed(&self, rotation: &Rotation, scale: f64, translate: [f64; 3]) -> Mesh {
        let map = |v: [f64; 3]| add(rotate(rotation, scale3(v, scale)), translate);
        Mesh {
            vertices: self.vertices.iter().map(|&v| map(v)).collect(),
            faces: self.faces.clone(),
            center: map(self.center),
            inner_radius: self.inner_radius * scale.abs(),
        }
    }

    /// The faces as vertex triples (the form a scene's `mesh` takes).
    #[must_use]
    pub fn triangles(&self) -> Vec<[[f64; 3]; 3]> {
        self.faces
            .iter()
            .map(|f| f.map(|i| self.vertices[i as usize]))
            .collect()
    }

    /// The faces as [`Triangle<R>`]s (rounded to `R`), skipping those that degenerate in `R`.
    /// Returns the triangles and, for each, the index of its face.
    #[must_use]
    pub fn shapes<R: Real>(&self) -> (Vec<Triangle<R>>, Vec<usize>) {
        let verts: Vec<Vec3<R>> = self.vertices.iter().map(|&v| Vec3::from_f64(v)).collect();
        let mut tris = Vec::with_capacity(self.faces.len());
        let mut ids = Vec::with_capacity(self.faces.len());
        for (i, f) in self.faces.iter().enumerate() {
            let [a, b, c] = f.map(|k| verts[k as usize].clone());
            if let Ok(t) = Triangle::new(a, b, c) {
                tris.push(t);
                ids.push(i);
            }
        }
        (tris, ids)
    }

    /// The vertices rounded to `R`.
    #[must_use]
    pub fn vertices_in<R: Real>(&self) -> Vec<Vec3<R>> {
        self.vertices.iter().map(|&v| Vec3::from_f64(v)).collect()
    }

    /// Every undirected edge `(i, j)`, `i < j`, once.
    #[must_use]
    pub fn edges(&self) -> Vec<[u32; 2]> {
        let mut e: Vec<[u32; 2]> = self
            .faces
            .iter()
            .flat_map(|f| [[f[0], f[1]], [f[1], f[2]], [f[2], f[0]]])
            .map(|[a, b]| [a.min(b), a.max(b)])
            .collect();
        e.sort_unstable();
        e.dedup();
        e
    }

    /// True when every directed edge appears exactly once and its reverse exactly once: the mesh
    /// is closed and consistently oriented (each edge shared by exactly two faces).
    #[must_use]
    pub fn is_closed(&self) -> bool {
        let mut directed: Vec<[u32; 2]> = self
            .faces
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

    /// A scene holding this mesh alone (a placeholder camera, one diffuse material), for
    /// [`crate::scene::Scene::build`].
    #[must_use]
    pub fn scene(&self) -> LoadedScene {
        triangles_scene(self.triangles())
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
/// `[0, 0.5]`; 0 gives Embree's `createTriangleSphere`-style tessellation). The poles are single
/// vertices and the seam closes by index, so the mesh is closed.
///
/// # Panics
/// When `segments < 3` or `jitter` is outside `[0, 0.5]`.
pub fn uv_sphere(segments: u32, radius: f64, jitter: f64, rng: &mut impl Rng) -> Mesh {
    assert!(segments >= 3, "uv_sphere: need at least 3 segments");
    assert!(
        (0.0..=0.5).contains(&jitter),
        "uv_sphere: jitter in [0, 0.5]"
    );
    let n_phi = segments;
    let n_theta = (segments / 2).max(2);
    let mut rad = || radius * (1.0 + jitter * rng.random_range(-1.0..=1.0));
    let mut vertices = vec![[0.0, 0.0, rad()]];
    for t in 1..n_theta {
        let theta = std::f64::consts::PI * f64::from(t) / f64::from(n_theta);
        for p in 0..n_phi {
            let phi = 2.0 * std::f64::consts::PI * f64::from(p) / f64::from(n_phi);
            let rr = rad();
            vertices.push([
                rr * theta.sin() * phi.cos(),
                rr * theta.sin() * phi.sin(),
                rr * theta.cos(),
            ]);
        }
    }
    vertices.push([0.0, 0.0, -rad()]);
    let south = (vertices.len() - 1) as u32;
    let ring = |t: u32, p: u32| 1 + (t - 1) * n_phi + (p % n_phi);
    let mut faces = Vec::new();
    for p in 0..n_phi {
        // North cap: pole, then the first ring in increasing φ (counter-clockwise from above).
        faces.push([0, ring(1, p), ring(1, p + 1)]);
    }
    for t in 1..n_theta - 1 {
        for p in 0..n_phi {
            let (a, b) = (ring(t, p), ring(t, p + 1));
            let (c, d) = (ring(t + 1, p), ring(t + 1, p + 1));
            faces.push([a, c, d]);
            faces.push([a, d, b]);
        }
    }
    for p in 0..n_phi {
        faces.push([south, ring(n_theta - 1, p + 1), ring(n_theta - 1, p)]);
    }
    // The inscribed radius of the coarsest tessellation (3 segments, 2 bands) is ≈ 0.45 r; a
    // quarter of the smallest radius stays inside for every tessellation and jitter ≤ 0.5.
    Mesh {
        vertices,
        faces,
        center: [0.0; 3],
        inner_radius: 0.25 * radius * (1.0 - jitter),
    }
}

/// The cube `[−1, 1]³`, two triangles per face, outward.
#[must_use]
pub fn cube() -> Mesh {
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
    let faces = quads
        .iter()
        .flat_map(|&[a, b, c, d]| [[a, b, c], [a, c, d]])
        .collect();
    Mesh {
        vertices,
        faces,
        center: [0.0; 3],
        inner_radius: 0.5,
    }
}

/// A random tetrahedron of four points in the unit ball, well-shaped (volume ≥ 0.02), oriented
/// outward.
pub fn tetrahedron(rng: &mut impl Rng) -> Mesh {
    loop {
        let p: [[f64; 3]; 4] = std::array::from_fn(|_| random_in_ball(rng));
        let vol = dot3(cross3(sub3(p[1], p[0]), sub3(p[2], p[0])), sub3(p[3], p[0])) / 6.0;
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
        let center = scale3(add(add(p[0], p[1]), add(p[2], p[3])), 0.25);
        // Inradius = 3V / total area; half of it is the ball origins are drawn from (the
        // centroid need not be the incentre; the exact check confirms every origin).
        let area: f64 = faces
            .iter()
            .map(|f: &[usize; 3]| {
                0.5 * norm3(cross3(sub3(p[f[1]], p[f[0]]), sub3(p[f[2]], p[f[0]])))
            })
            .sum();
        let faces = faces.iter().map(|f| f.map(|i| i as u32)).collect();
        return Mesh {
            vertices: p.to_vec(),
            faces,
            center,
            inner_radius: 0.5 * 3.0 * vol.abs() / area,
        };
    }
}

/// The sign of `(b − a) × (c − a) · (p − a)`, exactly.
#[must_use]
pub fn orient_exact(a: &Q3, b: &Q3, c: &Q3, p: &Q3) -> Ordering {
    let n = cross(&sub(b, a), &sub(c, a));
    dot(&n, &sub(p, a)).cmp0()
}

/// The sign of `(b − a) × (c − a) · (p − a)` for `f64` inputs, by a floating-point filter with
/// a rational fallback: the determinant is evaluated in `f64` with a forward error bound
/// (each term of the expansion carries at most 7 roundings relative to the permanent, plus the
/// 3 subtractions of the differences); only when the bound straddles 0 is it redone exactly.
#[must_use]
pub fn orient_f64(a: [f64; 3], b: [f64; 3], c: [f64; 3], p: [f64; 3]) -> Ordering {
    let (ab, ac, ap) = (sub3(b, a), sub3(c, a), sub3(p, a));
    let n = cross3(ab, ac);
    let det = dot3(n, ap);
    // Permanent: the same expansion with absolute values, from the absolute differences.
    let abs = |v: [f64; 3]| v.map(f64::abs);
    let (aab, aac, aap) = (abs(ab), abs(ac), abs(ap));
    let perm_n = [
        aab[1] * aac[2] + aab[2] * aac[1],
        aab[2] * aac[0] + aab[0] * aac[2],
        aab[0] * aac[1] + aab[1] * aac[0],
    ];
    let perm = dot3(perm_n, aap);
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
pub fn convex_hull(points: &[[f64; 3]]) -> Option<Mesh> {
    let n = points.len();
    if n < 4 {
        return None;
    }
    let mut faces = Vec::new();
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
                    faces.push([i as u32, j as u32, k as u32]);
                } else if neg == 0 {
                    faces.push([i as u32, k as u32, j as u32]);
                }
            }
        }
    }
    let centroid = scale3(
        points.iter().fold([0.0; 3], |a, &p| add(a, p)),
        1.0 / n as f64,
    );
    // Distance from the centroid to the nearest face plane, halved.
    let inner = faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.map(|i| points[i as usize]);
            let nrm = cross3(sub3(b, a), sub3(c, a));
            (dot3(nrm, sub3(a, centroid)) / norm3(nrm)).abs()
        })
        .fold(f64::INFINITY, f64::min);
    let mesh = Mesh {
        vertices: points.to_vec(),
        faces,
        center: centroid,
        inner_radius: 0.5 * inner,
    };
    mesh.is_closed().then_some(mesh)
}

/// The convex hull of `n` (≥ 4) random points on the unit sphere (retried until it is closed and
/// contains its centroid comfortably). Points not on the hull cannot occur (all lie on the
/// sphere), so every point is a vertex.
///
/// # Panics
/// When `n < 4`.
pub fn random_convex(n: usize, rng: &mut impl Rng) -> Mesh {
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

/// A ray from `o` that passes *exactly* through `target` at `t = 1`, both in `R`.
///
/// The direction is `d = fl(target − o)`; when `o + d ≠ target` exactly, the origin moves to
/// `fl(target − d)`, which is usually exact (Sterbenz: `target` and `d` are close whenever `o` is
/// small against them) so that `o' + d = target` holds. Checked exactly; `None` when neither works
/// (the caller draws another origin).
#[must_use]
pub fn ray_through<R: Real>(o: &Vec3<R>, target: &Vec3<R>) -> Option<Ray<R>> {
    let d = target - o;
    if d.is_zero() || !d.is_finite() {
        return None;
    }
    let exact = |o: &Vec3<R>| -> bool {
        match (o.to_rational(), d.to_rational(), target.to_rational()) {
            (Some(oq), Some(dq), Some(tq)) => {
                (0..3).all(|i| Rational::from(&oq[i] + &dq[i]) == tq[i])
            }
            _ => false,
        }
    };
    if exact(o) {
        return Some(Ray::new(o.clone(), d));
    }
    let o2 = target - &d;
    exact(&o2).then(|| Ray::new(o2, d))
}

/// The point `a + s·(b − a)` computed exactly, if it is representable in `R` (every coordinate
/// rounds to itself): a point of the segment that a ray can aim at exactly.
#[must_use]
pub fn exact_segment_point<R: Real>(a: &Vec3<R>, b: &Vec3<R>, s: &Rational) -> Option<Vec3<R>> {
    let (aq, bq) = (a.to_rational()?, b.to_rational()?);
    let mut out = Vec::with_capacity(3);
    for i in 0..3 {
        let q = Rational::from(&bq[i] - &aq[i]) * s + &aq[i];
        let r = R::from_rational(&q);
        if r.to_rational()? != q {
            return None;
        }
        out.push(r);
    }
    let z = out.pop()?;
    let y = out.pop()?;
    let x = out.pop()?;
    Some(Vec3::new(x, y, z))
}

/// A representable point strictly inside the segment `(a, b)`: tries `s = 1/2`, then random
/// dyadic `s = k/2^m` (`k` odd, `m ≤ 12`), up to `tries` times.
pub fn random_edge_point<R: Real>(
    a: &Vec3<R>,
    b: &Vec3<R>,
    tries: u32,
    rng: &mut impl Rng,
) -> Option<Vec3<R>> {
    if let Some(p) = exact_segment_point(a, b, &Rational::from((1, 2))) {
        return Some(p);
    }
    for _ in 0..tries {
        let m: u32 = rng.random_range(1..=12);
        let k: u64 = 2 * rng.random_range(0..(1u64 << (m - 1))) + 1;
        let s = Rational::from((k, 1u64 << m));
        if let Some(p) = exact_segment_point(a, b, &s) {
            if p != *a && p != *b {
                return Some(p);
            }
        }
    }
    None
}

/// A random origin strictly inside the mesh (exact check in `R`): drawn from the ball of
/// `mesh.inner_radius` around `mesh.center`, the ball halved after each rejection; `None` after
/// `tries` rejections.
pub fn random_inside<R: Real>(
    mesh: &Mesh,
    verts: &[Vec3<R>],
    tries: u32,
    rng: &mut impl Rng,
) -> Option<Vec3<R>> {
    let mut radius = mesh.inner_radius;
    for _ in 0..tries {
        let p = add(mesh.center, scale3(random_in_ball(rng), radius));
        let pr = Vec3::<R>::from_f64(p);
        if inside_exact(verts, &mesh.faces, &pr) {
            return Some(pr);
        }
        radius *= 0.5;
    }
    None
}

/// What a ray from inside a mesh is aimed at.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Aim {
    /// A random direction.
    Random,
    /// Exactly at a vertex.
    Vertex,
    /// Exactly at a representable point of an edge (shared by two faces).
    Edge,
    /// Exactly at a representable edge point, from an origin just below one of the edge's
    /// faces: the ray meets the surface at a grazing angle.
    Grazing,
}

impl Aim {
    /// Every aim, in table order.
    pub const ALL: [Aim; 4] = [Aim::Random, Aim::Vertex, Aim::Edge, Aim::Grazing];

    /// Short name for tables.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Aim::Random => "random",
            Aim::Vertex => "vertex",
            Aim::Edge => "edge",
            Aim::Grazing => "grazing",
        }
    }
}

/// A ray from strictly inside `mesh` (as rounded to `R`), aimed as `aim` says; `None` when no
/// such ray was found in a few tries (a rare representability failure; callers count it).
/// `verts` must be `mesh.vertices_in::<R>()`.
pub fn inside_ray<R: Real>(
    mesh: &Mesh,
    verts: &[Vec3<R>],
    aim: Aim,
    rng: &mut impl Rng,
) -> Option<Ray<R>> {
    for _ in 0..8 {
        let ray = match aim {
            Aim::Random => {
                let o = random_inside(mesh, verts, 12, rng)?;
                Some(Ray::new(o, Vec3::from_f64(random_unit(rng))))
            }
            Aim::Vertex => {
                let o = random_inside(mesh, verts, 12, rng)?;
                let v = &verts[rng.random_range(0..verts.len())];
                ray_through(&o, v)
            }
            Aim::Edge => {
                let o = random_inside(mesh, verts, 12, rng)?;
                let edges = mesh.edges();
                let [a, b] = edges[rng.random_range(0..edges.len())];
                random_edge_point(&verts[a as usize], &verts[b as usize], 16, rng)
                    .and_then(|p| ray_through(&o, &p))
            }
            Aim::Grazing => grazing_ray(mesh, verts, rng),
        };
        if ray.is_some() {
            return ray;
        }
    }
    None
}

/// A grazing ray: pick a face and an edge of it, a representable point `e` of that edge, and an
/// origin just below the face (depth `10^U(−6, −2)` of the face's size, near the opposite vertex),
/// checked to be inside; aim exactly at `e`. The ray meets the surface near `e` at an angle of
/// about depth/size.
fn grazing_ray<R: Real>(mesh: &Mesh, verts: &[Vec3<R>], rng: &mut impl Rng) -> Option<Ray<R>> {
    let fi = rng.random_range(0..mesh.faces.len());
    let f = mesh.faces[fi];
    let k = rng.random_range(0..3);
    let (a, b, c) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
    let e = random_edge_point(&verts[a as usize], &verts[b as usize], 16, rng)?;
    // A point of the face near the opposite vertex c, pushed inwards along the face normal.
    let [pa, pb, pc] = [a, b, c].map(|i| mesh.vertices[i as usize]);
    let nrm = cross3(sub3(pb, pa), sub3(pc, pa));
    let size = norm3(sub3(pb, pa)).max(norm3(sub3(pc, pa)));
    let unit_n = scale3(nrm, 1.0 / norm3(nrm));
    let w: f64 = rng.random_range(0.6..0.9);
    let on_face = add(scale3(pc, w), scale3(add(pa, pb), 0.5 * (1.0 - w)));
    let depth = size * 10f64.powf(rng.random_range(-6.0..-2.0));
    let o = Vec3::<R>::from_f64(sub3(on_face, scale3(unit_n, depth)));
    if !inside_exact(verts, &mesh.faces, &o) {
        return None;
    }
    ray_through(&o, &e)
}

/// The faces of `mesh` as [`Shape`]s in `R`.
#[must_use]
pub fn mesh_shapes<R: Real>(mesh: &Mesh) -> Vec<Shape<R>> {
    mesh.shapes::<R>()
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
pub fn inside_by_construction<R: Real>(mesh: &Mesh, p: &Vec3<R>) -> bool {
    let c = mesh.center;
    let r_in = mesh
        .faces
        .iter()
        .map(|f| {
            let [a, b, cc] = f.map(|i| mesh.vertices[i as usize]);
            let n = cross3(sub3(b, a), sub3(cc, a));
            dot3(n, sub3(a, c)) / norm3(n)
        })
        .fold(f64::INFINITY, f64::min);
    let delta = mesh
        .vertices
        .iter()
        .map(|&v| norm3(sub3(Vec3::<R>::from_f64(v).to_f64(), v)))
        .fold(0.0, f64::max);
    let dist = norm3(sub3(p.to_f64(), c));
    // p itself may not be an f64 (wide R): its f64 rounding moves it by ≤ 2⁻⁵³ relative.
    let p_round = norm3(p.to_f64()) * f64::EPSILON;
    r_in > 0.0 && dist + delta + p_round < r_in * (1.0 - 1e-9)
}
