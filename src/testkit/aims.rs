//! Rays from strictly inside a [`ClosedMesh`], aimed exactly at its vertices and edges or grazing
//! its faces: the rays of the watertightness experiments.
//!
//! Every target is a point representable in the precision `R` under test, and every ray passes
//! through it *exactly* ([`ray_through`], checked in rational arithmetic), so a ray aimed at an
//! edge meets the edge itself, not a point beside it; a watertight intersector must report a hit
//! for every such ray from inside a closed mesh.

use rand::Rng;
use rug::Rational;

use super::mesh::{inside_exact, ClosedMesh};
use crate::geometry::{Ray, Vec3};
use crate::mesh::f64x3::{add, cross, norm, scale, sub};
use crate::real::Real;
use crate::testkit::queries::{random_in_ball, random_unit};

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
    mesh: &ClosedMesh,
    verts: &[Vec3<R>],
    tries: u32,
    rng: &mut impl Rng,
) -> Option<Vec3<R>> {
    let mut radius = mesh.inner_radius;
    for _ in 0..tries {
        let p = add(mesh.center, scale(random_in_ball(rng), radius));
        let pr = Vec3::<R>::from_f64(p);
        if inside_exact(verts, &mesh.mesh.triangles, &pr) {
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
/// `verts` must be `mesh.mesh.vertices_in::<R>()`.
pub fn inside_ray<R: Real>(
    mesh: &ClosedMesh,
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
                // Sorted, so the drawn index names the same edge whatever order the mesh's
                // triangles list them in.
                let mut edges = mesh.mesh.edges();
                edges.sort_unstable();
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
fn grazing_ray<R: Real>(
    mesh: &ClosedMesh,
    verts: &[Vec3<R>],
    rng: &mut impl Rng,
) -> Option<Ray<R>> {
    let faces = &mesh.mesh.triangles;
    let fi = rng.random_range(0..faces.len());
    let f = faces[fi];
    let k = rng.random_range(0..3);
    let (a, b, c) = (f[k], f[(k + 1) % 3], f[(k + 2) % 3]);
    let e = random_edge_point(&verts[a as usize], &verts[b as usize], 16, rng)?;
    // A point of the face near the opposite vertex c, pushed inwards along the face normal.
    let [pa, pb, pc] = [a, b, c].map(|i| mesh.mesh.vertices[i as usize]);
    let nrm = cross(sub(pb, pa), sub(pc, pa));
    let size = norm(sub(pb, pa)).max(norm(sub(pc, pa)));
    let unit_n = scale(nrm, 1.0 / norm(nrm));
    let w: f64 = rng.random_range(0.6..0.9);
    let on_face = add(scale(pc, w), scale(add(pa, pb), 0.5 * (1.0 - w)));
    let depth = size * libm::pow(10.0, rng.random_range(-6.0..-2.0));
    let o = Vec3::<R>::from_f64(sub(on_face, scale(unit_n, depth)));
    if !inside_exact(verts, faces, &o) {
        return None;
    }
    ray_through(&o, &e)
}

#[cfg(test)]
mod tests {
    use rand::rngs::SmallRng;
    use rand::SeedableRng;

    use super::*;
    use crate::testkit::mesh::{cube, random_convex, tetrahedron, uv_sphere};

    /// FNV-1a over 64-bit words.
    fn fnv(words: impl IntoIterator<Item = u64>) -> u64 {
        words.into_iter().fold(0xcbf2_9ce4_8422_2325, |h, w| {
            (h ^ w).wrapping_mul(0x0100_0000_01b3)
        })
    }

    /// Every bit of a closed mesh and of one ray per aim from inside it (`f64`).
    fn fingerprint(m: &ClosedMesh, rng: &mut SmallRng) -> u64 {
        let verts = m.mesh.vertices_in::<f64>();
        let mut words: Vec<u64> = m
            .mesh
            .vertices
            .iter()
            .flatten()
            .map(|c| c.to_bits())
            .collect();
        words.extend(m.mesh.triangles.iter().flatten().map(|&i| u64::from(i)));
        words.extend(m.center.iter().map(|c| c.to_bits()));
        words.push(m.inner_radius.to_bits());
        for aim in Aim::ALL {
            if let Some(r) = inside_ray(m, &verts, aim, rng) {
                words.extend(
                    r.o.to_f64()
                        .iter()
                        .chain(&r.d.to_f64())
                        .map(|c| c.to_bits()),
                );
            }
        }
        fnv(words)
    }

    /// The generators' draws are part of their contract: a seed names a mesh and its rays, so
    /// tests' cases and `raycheck probe` tables stay put. Pinned when the generators moved here
    /// from `src/probe/mesh.rs` (the `raycheck probe` tables were checked identical across the
    /// move); a change here changes every seeded mesh case (a `rand` upgrade that changes
    /// `SmallRng` will too).
    #[test]
    fn generators_draw_the_pinned_values() {
        let mut r = SmallRng::seed_from_u64(1);
        let sphere = uv_sphere(7, 1.0, 0.2, &mut r);
        let got = [
            fingerprint(&sphere, &mut r),
            fingerprint(&cube(), &mut SmallRng::seed_from_u64(2)),
            fingerprint(&tetrahedron(&mut r), &mut r),
            fingerprint(&random_convex(8, &mut r), &mut r),
        ];
        assert_eq!(got, PINNED);
        // The fingerprint sees a one-ulp move of one vertex (so the pin can fail).
        let mut moved = sphere.clone();
        moved.mesh.vertices[3][1] = moved.mesh.vertices[3][1].next_up();
        let mut r1 = SmallRng::seed_from_u64(9);
        let mut r2 = SmallRng::seed_from_u64(9);
        assert_ne!(fingerprint(&sphere, &mut r1), fingerprint(&moved, &mut r2));
    }

    /// Sphere (7 segments, jitter 0.2), cube, tetrahedron, convex hull of 8 points.
    const PINNED: [u64; 4] = [
        0xea92_25e4_d6e3_6810,
        0x235a_7d69_bc6b_939d,
        0x4f6c_6769_dbc1_2b90,
        0x9ebe_28ae_ab57_7c23,
    ];
}
