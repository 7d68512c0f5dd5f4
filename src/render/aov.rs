//! Geometric AOVs at exact pixel centres: what tier 1 of the comparisons checks.

use crate::real::Real;
use crate::scene::Scene;

use super::{Counters, Integrator};

/// The AOV integrator: `mask t P.X P.Y P.Z N.X N.Y N.Z shape prim`. A miss gives `mask = 0`,
/// `shape = prim = −1` and zeros elsewhere. `t` is the distance from the camera (unit directions).
pub struct Aov;

impl<R: Real> Integrator<R> for Aov {
    fn channels(&self) -> Vec<&'static str> {
        vec![
            "mask", "t", "P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z", "shape", "prim",
        ]
    }

    fn pixel(&self, scene: &Scene<R>, x: u32, y: u32, counters: &Counters) -> Vec<f64> {
        let ray = scene.camera.pixel_center_ray(x, y);
        counters.primary();
        match scene.closest(&ray, &R::zero(), &R::infinity(), None) {
            None => vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0],
            Some(sh) => {
                let (shape, prim) = scene.origin_of(sh.prim);
                let h = &sh.hit;
                vec![
                    1.0,
                    h.t.to_f64(),
                    h.p.x.to_f64(),
                    h.p.y.to_f64(),
                    h.p.z.to_f64(),
                    h.n.x.to_f64(),
                    h.n.y.to_f64(),
                    h.n.z.to_f64(),
                    f64::from(shape),
                    f64::from(prim),
                ]
            }
        }
    }
}
