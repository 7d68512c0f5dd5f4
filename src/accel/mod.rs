//! TEMPORARY brute-force stand-in with the BVH's interface (replaced by the real BVH).

use crate::geometry::Ray;
use crate::real::Real;
use crate::shapes::Aabb;

/// Build options.
#[derive(Clone, Debug, Default)]
pub struct BuildOptions {}

/// Stand-in.
#[derive(Clone, Debug)]
pub struct Bvh<R> {
    n: u32,
    _p: std::marker::PhantomData<R>,
}

impl<R: Real> Bvh<R> {
    /// Stand-in build.
    #[must_use]
    pub fn build(bounds: &[Aabb<R>], _options: &BuildOptions) -> Self {
        Bvh {
            n: bounds.len() as u32,
            _p: std::marker::PhantomData,
        }
    }
    /// Stand-in closest hit.
    pub fn closest_hit<H>(
        &self,
        _ray: &Ray<R>,
        _t_min: &R,
        t_max: &R,
        mut test: impl FnMut(u32, &R) -> Option<(R, H)>,
    ) -> Option<(u32, H)> {
        let mut best = None;
        let mut t = t_max.clone();
        for i in 0..self.n {
            if let Some((ti, h)) = test(i, &t) {
                t = ti;
                best = Some((i, h));
            }
        }
        best
    }
    /// Stand-in any hit.
    pub fn any_hit(
        &self,
        _ray: &Ray<R>,
        _t_min: &R,
        t_max: &R,
        mut test: impl FnMut(u32, &R) -> bool,
    ) -> Option<u32> {
        (0..self.n).find(|&i| test(i, t_max))
    }
}
