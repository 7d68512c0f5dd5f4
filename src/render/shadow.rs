//! Shadow rays: the one visibility test every integrator casts towards a light, with the count of
//! spurious self-intersections ("acne") the statistics report.

use crate::offset::Spawn;
use crate::real::Real;
use crate::scene::{Scene, SceneHit};
use crate::shapes::Shape;

use super::counters::Counters;

/// Casts a shadow ray from the hit `from`, counting it and whether it hit its own primitive
/// spuriously; true when the target is visible.
///
/// A hit on the primitive the ray starts on is counted as self-intersection ("acne") only where
/// exact geometry rules every such hit out: a ray leaving a plane, disc or triangle cannot meet it
/// again, nor can a ray leaving a sphere or box outwards (they are convex). Rays into a sphere or
/// box and rays leaving a quadric (possibly non-convex: the inside of an open cylinder shadows
/// itself) may legitimately hit their own primitive and are not counted.
#[must_use]
pub fn visible<R: Real>(
    scene: &Scene<R>,
    sp: &Spawn<R>,
    from: &SceneHit<R>,
    counters: &Counters,
) -> bool {
    let own = &scene.prims[from.prim as usize].shape;
    let must_miss_itself = match own {
        Shape::Plane(_) | Shape::Disc(_) | Shape::Triangle(_) => true,
        Shape::Sphere(_) | Shape::Box(_) => from.hit.n.dot(&sp.ray.d) > R::zero(),
        Shape::Quadric(_) => false,
    };
    let self_hit = must_miss_itself
        && sp.skip.is_none()
        && scene
            .intersect_prim(from.prim, &sp.ray, &sp.t_min, &sp.t_max)
            .is_some();
    counters.shadow(self_hit);
    !scene.occluded(&sp.ray, &sp.t_min, &sp.t_max, sp.skip)
}
