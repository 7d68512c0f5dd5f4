//! The scene's BVH, in the scalar its precision traverses in ([`Real::BVH_SCALAR`]).
//!
//! `f32`, `f64` and `adaptive` build and traverse a BVH in their own type. A software precision
//! (`Mp<BITS>`, double-double) builds one in `f64` (`f32` for `Mp<24>`) over its primitives'
//! boxes rounded outward, and traverses it with its rays rounded and widened
//! ([`RoundedRay`]): the traversal stays conservative, only the primitive tests run in the
//! precision, and the nodes cost hardware floats (48 bytes a box instead of six MPFR numbers).

use std::cmp::Ordering;

use rayon::prelude::*;

use super::runtime::{Prim, PrimId};
use crate::accel::{rounded_outward, BuildOptions, Bvh, BvhFloat, RoundedRay};
use crate::geometry::{Ray, Vec3};
use crate::real::{BvhScalar, Real};
use crate::shapes::{Aabb, Shape};

/// A BVH over the scene's bounded primitives (ids are positions in the box list it was built
/// from).
#[derive(Debug)]
pub(crate) enum SceneBvh<R> {
    /// In the precision itself.
    Native(Bvh<R>),
    /// In `f32`, over boxes rounded outward.
    F32(Bvh<f32>),
    /// In `f64`, over boxes rounded outward.
    F64(Bvh<f64>),
}

/// A box containing the primitive as represented in `R` (outward-rounded where it is computed).
pub(super) fn prim_bounds<R: Real>(s: &Shape<R>) -> Option<Aabb<R>> {
    let out = |c: &Vec3<R>, r: &R| -> Aabb<R> {
        let lo = c.map(|x| (x.clone() - r).down_one_rounding());
        let hi = c.map(|x| (x.clone() + r).up_one_rounding());
        Aabb { min: lo, max: hi }
    };
    match s {
        Shape::Sphere(sp) => Some(out(&sp.center, &sp.radius)),
        // A disc lies within the sphere of its radius around its centre.
        Shape::Disc(d) => Some(out(&d.center, &d.radius)),
        Shape::Triangle(t) => Some(Aabb {
            min: t.v[0].min(&t.v[1]).min(&t.v[2]),
            max: t.v[0].max(&t.v[1]).max(&t.v[2]),
        }),
        Shape::Box(b) => Some(b.clone()),
        Shape::Quadric(q) => Some(q.bounds.clone()),
        Shape::Plane(_) => None,
    }
}

/// The box of a triangle with vertices `v` in `S`, rounded outward to `T`, taken from the
/// rounded vertices directly (rounding is monotone, so the least rounded-down coordinate is the
/// rounded-down least one: the same box as [`rounded_outward`] of the box in `S`, without
/// building that box first).
fn triangle_outward<S: Real, T: BvhFloat>(v: &[Vec3<S>; 3]) -> Aabb<T> {
    let least = |x: T, y: T| if y < x { y } else { x };
    let most = |x: T, y: T| if y > x { y } else { x };
    let lo = |a: usize| {
        least(
            least(T::below(&v[0][a]), T::below(&v[1][a])),
            T::below(&v[2][a]),
        )
    };
    let hi = |a: usize| {
        most(
            most(T::above(&v[0][a]), T::above(&v[1][a])),
            T::above(&v[2][a]),
        )
    };
    Aabb {
        min: Vec3::new(lo(0), lo(1), lo(2)),
        max: Vec3::new(hi(0), hi(1), hi(2)),
    }
}

/// The box of a bounded primitive (every shape but a plane), rounded outward to `T`
/// ([`rounded_outward`]; a triangle's by [`triangle_outward`]).
fn outward_bounds<R: Real, T: BvhFloat>(s: &Shape<R>) -> Aabb<T> {
    if let Shape::Triangle(t) = s {
        return triangle_outward(&t.v);
    }
    rounded_outward(&prim_bounds(s).expect("every shape but a plane is bounded"))
}

/// The BVH in the float `T` over the primitives `bounded` of `prims`, their boxes computed in
/// parallel (on the current rayon pool) and rounded outward as they are computed
/// ([`outward_bounds`]): one body for the `f32` and the `f64` BVH of [`SceneBvh::build`].
///
/// `f64_vertices(prim)` gives the `f64` vertices a triangle was made from when each is exactly
/// its vertex in `R` ([`Real::EXACT_F64_PRODUCTS`]); its box is then rounded from those `f64`
/// values instead of from the MPFR ones. The same box: `T::below`/`T::above` depend only on the
/// value (signed zeros included: MPFR keeps a zero's sign from the `f64` and gives it back), and
/// the values are equal; in `f64` each rounding is the value itself, where from MPFR it is an
/// `mpfr_get_d` (18 of them a triangle: 0.3 to 0.5 s of the 4.2 to 4.7 s `mp:256` build of a
/// 1 310 720-triangle mesh, measured on a loaded machine, against about 0.07 s from `f64`).
fn rounded<R: Real, T: BvhFloat>(
    prims: &[Prim<R>],
    bounded: &[PrimId],
    f64_vertices: &(impl Fn(&Prim<R>) -> Option<[[f64; 3]; 3]> + Sync),
    options: &BuildOptions,
) -> Bvh<T> {
    let boxes: Vec<Aabb<T>> = bounded
        .par_iter()
        .map(|&i| {
            let p = &prims[i as usize];
            match f64_vertices(p) {
                Some(v) => triangle_outward::<f64, T>(&v.map(Vec3::from_f64)),
                None => outward_bounds(&p.shape),
            }
        })
        .collect();
    Bvh::build(&boxes, options)
}

impl<R: Real> SceneBvh<R> {
    /// Builds the BVH over the primitives `bounded` of `prims` (BVH id `i` is `bounded[i]`) in
    /// `R`'s BVH scalar. The boxes are computed in parallel (on the current rayon pool); a
    /// software precision's are rounded outward as they are computed, never held in `R` (a
    /// triangle's from the `f64` vertices `f64_vertices` gives, see [`rounded`]).
    pub(super) fn build(
        prims: &[Prim<R>],
        bounded: &[PrimId],
        f64_vertices: impl Fn(&Prim<R>) -> Option<[[f64; 3]; 3]> + Sync,
    ) -> Self {
        let options = BuildOptions::default();
        let shape = |i: &PrimId| &prims[*i as usize].shape;
        match R::BVH_SCALAR {
            BvhScalar::Native => {
                let boxes: Vec<Aabb<R>> = bounded
                    .par_iter()
                    .map(|i| prim_bounds(shape(i)).expect("every shape but a plane is bounded"))
                    .collect();
                SceneBvh::Native(Bvh::build(&boxes, &options))
            }
            BvhScalar::F32 => SceneBvh::F32(rounded(prims, bounded, &f64_vertices, &options)),
            BvhScalar::F64 => SceneBvh::F64(rounded(prims, bounded, &f64_vertices, &options)),
        }
    }

    /// Calls `visit(prim)` for every primitive whose box the ray may meet in `(t_min, t_cur)`,
    /// front to back; `visit` returns `Some(t)` to shrink `t_cur` to `t` (see
    /// [`Bvh::visit_candidates`]). Nothing is visited for an invalid ray or `!(t_min < t_max)`.
    #[inline]
    pub(super) fn visit(
        &self,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        mut visit: impl FnMut(u32) -> Option<R>,
    ) {
        match self {
            SceneBvh::Native(b) => b.visit_candidates(ray, t_min, t_max, |i, _| visit(i)),
            SceneBvh::F32(b) => visit_rounded(b, ray, t_min, t_max, visit),
            SceneBvh::F64(b) => visit_rounded(b, ray, t_min, t_max, visit),
        }
    }

    /// The first primitive (front to back) for which `test(prim)` holds among those whose box
    /// the ray may meet in `(t_min, t_max)`.
    #[inline]
    pub(super) fn any(
        &self,
        ray: &Ray<R>,
        t_min: &R,
        t_max: &R,
        mut test: impl FnMut(u32) -> bool,
    ) -> Option<u32> {
        match self {
            SceneBvh::Native(b) => b.any_hit(ray, t_min, t_max, |i, _| test(i)),
            SceneBvh::F32(b) => any_rounded(b, ray, t_min, t_max, test),
            SceneBvh::F64(b) => any_rounded(b, ray, t_min, t_max, test),
        }
    }
}

/// [`SceneBvh::visit`] in a BVH of float `T`: the ray and the interval rounded (the interval
/// outward), each new `t_cur` rounded up.
fn visit_rounded<R: Real, T: BvhFloat>(
    bvh: &Bvh<T>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    mut visit: impl FnMut(u32) -> Option<R>,
) {
    // The query's validity is decided in `R`, as the native traversal decides it.
    if t_min.partial_cmp(t_max) != Some(Ordering::Less) {
        return;
    }
    let Some(rounded) = RoundedRay::<T>::new(ray) else {
        return;
    };
    bvh.visit_candidates_rounded(&rounded, &T::below(t_min), &T::above(t_max), |i, _| {
        visit(i).map(|t| T::above(&t))
    });
}

/// [`SceneBvh::any`] in a BVH of float `T`.
fn any_rounded<R: Real, T: BvhFloat>(
    bvh: &Bvh<T>,
    ray: &Ray<R>,
    t_min: &R,
    t_max: &R,
    test: impl FnMut(u32) -> bool,
) -> Option<u32> {
    if t_min.partial_cmp(t_max) != Some(Ordering::Less) {
        return None;
    }
    let rounded = RoundedRay::<T>::new(ray)?;
    bvh.any_hit_rounded(&rounded, &T::below(t_min), &T::above(t_max), test)
}
