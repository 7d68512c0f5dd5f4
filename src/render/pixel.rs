//! What every integrator plugs into the tile loop ([`Integrator`]: a pixel's channel values), and
//! the pixel loop of the radiance integrators (`whitted`, `direct`, `path`): camera samples, their
//! random numbers, and the mean and variance of the estimates. A radiance integrator supplies
//! only [`Radiance::li`], the estimate for one camera ray.

use glam::DVec3;
use rand::rngs::SmallRng;
use rand::Rng;

use crate::geometry::Ray;
use crate::real::Real;
use crate::scene::Scene;

use super::counters::Counters;
use super::sampling::pixel_rng;
use crate::options::RenderOptions;

/// Per-pixel values an integrator produces: one value per output channel.
pub(crate) trait Integrator<R: Real>: Sync {
    /// Output channel names.
    fn channels(&self) -> Vec<&'static str>;
    /// Writes the values of pixel `(x, y)` into `out`, one per channel (`out.len()` is the
    /// number of [`Self::channels`]; the tile loop passes a slice of one buffer per tile, so no
    /// pixel allocates).
    fn pixel(&self, scene: &Scene<R>, x: u32, y: u32, counters: &Counters, out: &mut [f64]);
}

/// A radiance estimator: one camera ray in, one estimate of the radiance along it out.
pub(crate) trait Radiance<R: Real>: Sync {
    /// The estimate for `ray`, drawing its random numbers from `rng` (the camera sample's).
    fn li(&self, scene: &Scene<R>, ray: Ray<R>, rng: &mut SmallRng, counters: &Counters) -> DVec3;
}

/// A radiance estimator with its pixel loop: `spp` camera samples per pixel, channels `R G B`
/// and, with `variance`, `R.var G.var B.var` (the variance of the mean, for Z-tests).
pub(crate) struct Pixels<E> {
    estimator: E,
    spp: u32,
    seed: u64,
    variance: bool,
}

impl<E> Pixels<E> {
    /// The pixel loop of `estimator` with the options' samples per pixel (at least 1) and seed.
    pub(crate) fn new(estimator: E, o: &RenderOptions, variance: bool) -> Self {
        Pixels {
            estimator,
            spp: o.spp.max(1),
            seed: o.seed,
            variance,
        }
    }
}

impl<R: Real, E: Radiance<R>> Integrator<R> for Pixels<E> {
    fn channels(&self) -> Vec<&'static str> {
        if self.variance {
            vec!["R", "G", "B", "R.var", "G.var", "B.var"]
        } else {
            vec!["R", "G", "B"]
        }
    }

    fn pixel(&self, scene: &Scene<R>, x: u32, y: u32, counters: &Counters, out: &mut [f64]) {
        let mut sum = DVec3::ZERO;
        let mut sum2 = DVec3::ZERO;
        for s in 0..self.spp {
            let mut rng = pixel_rng(self.seed, x, y, s);
            // One sample: the pixel centre exactly (so scenes lit only by delta lights render
            // deterministically); more: uniform jitter within the pixel (Mitsuba's `independent`
            // sampler with a `box` filter).
            let (jx, jy) = if self.spp == 1 {
                (0.5, 0.5)
            } else {
                (rng.random::<f64>(), rng.random::<f64>())
            };
            let ray: Ray<R> = scene.camera.ray(f64::from(x) + jx, f64::from(y) + jy);
            counters.primary();
            let v = self.estimator.li(scene, ray, &mut rng, counters);
            sum += v;
            sum2 += v * v;
        }
        let n = f64::from(self.spp);
        let mean = sum / n;
        out[..3].copy_from_slice(&[mean.x, mean.y, mean.z]);
        if !self.variance {
            return;
        }
        // Variance of the mean: the unbiased sample variance divided by n (0 for one sample).
        let var = if self.spp > 1 {
            ((sum2 - sum * mean) / (n - 1.0)).max(DVec3::ZERO) / n
        } else {
            DVec3::ZERO
        };
        out[3..6].copy_from_slice(&[var.x, var.y, var.z]);
    }
}
