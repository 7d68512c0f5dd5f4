//! The scene's BVH, in the scalar its precision traverses in ([`Real::BVH_SCALAR`]).
//!
//! `f32`, `f64` and `adaptive` build and traverse a BVH in their own type. A software precision
//! (`Mp<BITS>`, double-double) builds one in `f64` (`f32` for `Mp<24>`) over its primitives'
//! boxes rounded outward, and traverses it with its rays rounded and widened
//! ([`RoundedRay`]): the traversal stays conservative, only the primitive tests run in the
//! precision, and the nodes cost hardware floats (48 bytes a box instead of six MPFR numbers).

use std::cmp::Ordering;

use crate::accel::{BuildOptions, Bvh, BvhFloat, RoundedRay};
use crate::geometry::Ray;
use crate::real::{BvhScalar, Real};
use crate::shapes::Aabb;

/// A BVH over the scene's bounded primitives (ids are positions in the box list it was built
/// from).
#[derive(Debug)]
pub(super) enum SceneBvh<R> {
    /// In the precision itself.
    Native(Bvh<R>),
    /// In `f32`, over boxes rounded outward.
    F32(Bvh<f32>),
    /// In `f64`, over boxes rounded outward.
    F64(Bvh<f64>),
}

/// `b` rounded outward to `T`: a box containing it.
fn outward<R: Real, T: BvhFloat>(b: &Aabb<R>) -> Aabb<T> {
    Aabb {
        min: b.min.map(T::below),
        max: b.max.map(T::above),
    }
}

impl<R: Real> SceneBvh<R> {
    /// Builds the BVH over `boxes` (one per bounded primitive, in id order) in `R`'s BVH scalar.
    /// The boxes are consumed one at a time, so a software precision never holds them all.
    pub(super) fn build(boxes: impl Iterator<Item = Aabb<R>>) -> Self {
        let options = BuildOptions::default();
        match R::BVH_SCALAR {
            BvhScalar::Native => SceneBvh::Native(Bvh::build(&boxes.collect::<Vec<_>>(), &options)),
            BvhScalar::F32 => {
                let boxes: Vec<Aabb<f32>> = boxes.map(|b| outward(&b)).collect();
                SceneBvh::F32(Bvh::build(&boxes, &options))
            }
            BvhScalar::F64 => {
                let boxes: Vec<Aabb<f64>> = boxes.map(|b| outward(&b)).collect();
                SceneBvh::F64(Bvh::build(&boxes, &options))
            }
        }
    }

    /// Calls `visit(prim)` for every primitive whose box the ray may meet in `(t_min, t_cur)`,
    /// front to back; `visit` returns `Some(t)` to shrink `t_cur` to `t` (see
    /// [`Bvh::visit_candidates`]). Nothing is visited for an invalid ray or `!(t_min < t_max)`.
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
