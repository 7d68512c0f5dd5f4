//! How the error of a specular chain grows with its length, per precision: the measuring core of
//! `examples/chain_table.rs` and of the report's chains section (one function, so both print the
//! same numbers).
//!
//! Many camera rays of a scene are each traced as a specular chain ([`trace_chain_with`]: mirror
//! reflections, glass refractions, total internal reflections) in the precision under test and in
//! the reference [`Ref`] = `Mp<1024>`, and the hit after `K = 0..=max_k` interactions is compared
//! in the reference's type ([`compare_chains`]). Per K and precision: the relative hit-point
//! errors `|p − p_ref| / |p_ref|` of the chains that kept the reference's topology, and how many
//! did not (reached K through other primitives, escaped, or met a non-specular surface where the
//! reference did not).
//!
//! Film positions are drawn uniformly over the image from the seed, on a grid of 2⁻¹⁶ pixel, so
//! that every precision (down to `f32`, for images up to 256 pixels across) starts from the same
//! exact camera-ray inputs: what differs between precisions is the program, not its input.

use std::time::{Duration, Instant};

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::geometry::optics::refract_cos_t_f64;
use crate::geometry::refract;
use crate::offset::OffsetStrategy;
use crate::real::{Mp, Precision, Real};
use crate::scene::{IntersectConfig, LoadedScene, Scene};
use crate::with_real;

use super::aov::{compare_chains, trace_chain_with, Chain, ChainDiff, RefractFn};

/// The reference precision of every chain.
pub type Ref = Mp<1024>;

/// Film positions are exact multiples of `1/FILM_GRID` pixel.
pub const FILM_GRID: f64 = 65536.0;

/// What to measure.
#[derive(Clone, Debug)]
pub struct ChainConfig {
    /// Number of camera rays (chains).
    pub rays: usize,
    /// Seed of the film positions.
    pub seed: u64,
    /// Longest chain, in specular interactions.
    pub max_k: u32,
    /// Precisions under test, each narrower than the reference.
    pub precisions: Vec<Precision>,
    /// Also measure each precision wider than 53 bits with the deliberately weak Snell step that
    /// computes `cos_t` in `f64` (rows marked `+f64 cos_t`).
    pub weak: bool,
    /// Offset strategy of the spawned segments.
    pub offset: OffsetStrategy,
}

/// What cannot be measured.
#[derive(Debug, thiserror::Error)]
pub enum ChainSurveyError {
    /// A precision under test is not narrower than the reference.
    #[error("precisions: {0} is not narrower than the Mp<1024> reference")]
    NotNarrower(Precision),
}

/// One precision (or weak variant) at one chain length `K`.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainRow {
    /// Specular interactions before the compared hit.
    pub k: usize,
    /// Precision name, with ` +f64 cos_t` for the weak variant.
    pub precision: String,
    /// Significand bits of the precision.
    pub bits: u32,
    /// Chains that reached K in the precision or in the reference.
    pub chains: usize,
    /// Of those, chains whose topology differs from the reference's.
    pub topology: usize,
    /// Sorted relative hit-point errors of the chains that kept the topology.
    pub errors: Vec<f64>,
}

impl ChainRow {
    /// The `q`-quantile of the relative errors (nearest rank, `⌈q·n⌉`), `None` without any.
    #[must_use]
    pub fn quantile(&self, q: f64) -> Option<f64> {
        if self.errors.is_empty() {
            return None;
        }
        let i = ((q * self.errors.len() as f64).ceil() as usize).clamp(1, self.errors.len()) - 1;
        Some(self.errors[i])
    }

    /// The fraction of chains whose topology differs (`None` when no chain reached K).
    #[must_use]
    pub fn topology_fraction(&self) -> Option<f64> {
        (self.chains > 0).then(|| self.topology as f64 / self.chains as f64)
    }
}

/// The survey's result.
#[derive(Clone, Debug)]
pub struct ChainSurvey {
    /// Per precision (then its weak variant, when asked), the rows for `K = 0..=max_k`.
    pub rows: Vec<Vec<ChainRow>>,
    /// Wall time of the reference chains.
    pub reference_time: Duration,
}

/// `rays` film positions over a `width × height` image drawn from `seed`, each on the 2⁻¹⁶-pixel
/// grid (exact in `f32` for images up to 256 = 2⁸ pixels across: 8 + 16 = 24 bits).
#[must_use]
pub fn film_positions(width: u32, height: u32, rays: usize, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = SmallRng::seed_from_u64(seed);
    (0..rays)
        .map(|_| {
            // Uniform in [0, w), floored to the grid.
            let x = (rng.random::<f64>() * f64::from(width) * FILM_GRID).floor() / FILM_GRID;
            let y = (rng.random::<f64>() * f64::from(height) * FILM_GRID).floor() / FILM_GRID;
            (x, y)
        })
        .collect()
}

/// The chains of the camera rays through `film` positions, in `R`.
fn chains<R: Real>(
    loaded: &LoadedScene,
    film: &[(f64, f64)],
    max_k: u32,
    offset: OffsetStrategy,
    step: RefractFn<R>,
) -> Vec<Chain<R>> {
    let scene = Scene::<R>::build(loaded, IntersectConfig::default());
    film.par_iter()
        .map(|&(x, y)| trace_chain_with(&scene, scene.camera.ray(x, y), max_k, offset, step, None))
        .collect()
}

/// The rows of precision `R` (with the weak Snell step when `weak`) against the reference chains.
fn rows<R: Real>(
    loaded: &LoadedScene,
    film: &[(f64, f64)],
    cfg: &ChainConfig,
    reference: &[Chain<Ref>],
    weak: bool,
) -> Vec<ChainRow> {
    let step: RefractFn<R> = if weak {
        refract_cos_t_f64::<R>
    } else {
        refract::<R>
    };
    let ours = chains::<R>(loaded, film, cfg.max_k, cfg.offset, step);
    (0..=cfg.max_k as usize)
        .map(|k| {
            let mut row = ChainRow {
                k,
                precision: if weak {
                    format!("{} +f64 cos_t", R::NAME)
                } else {
                    R::NAME.to_string()
                },
                bits: R::MANTISSA_BITS,
                chains: 0,
                topology: 0,
                errors: Vec::new(),
            };
            for (a, b) in ours.iter().zip(reference) {
                match compare_chains(a, b, k) {
                    ChainDiff::NeitherReached => continue,
                    ChainDiff::Topology => row.topology += 1,
                    // The error is a magnitude far inside f64's range: f64 for the statistics.
                    ChainDiff::Same { p, .. } => row.errors.push(p.to_f64()),
                }
                row.chains += 1;
            }
            row.errors.sort_by(f64::total_cmp);
            row
        })
        .collect()
}

/// Traces the chains of `cfg.rays` camera rays of `loaded` (film positions from
/// [`film_positions`]) in the reference and in every precision of `cfg`, and compares them per K.
///
/// # Errors
/// [`ChainSurveyError::NotNarrower`] when a precision has 1024 bits or more.
pub fn chain_survey(
    loaded: &LoadedScene,
    cfg: &ChainConfig,
) -> Result<ChainSurvey, ChainSurveyError> {
    if let Some(&p) = cfg.precisions.iter().find(|p| p.bits() >= 1024) {
        return Err(ChainSurveyError::NotNarrower(p));
    }
    let (w, h) = (loaded.camera.width, loaded.camera.height);
    let film = film_positions(w, h, cfg.rays, cfg.seed);
    let start = Instant::now();
    let reference = chains::<Ref>(loaded, &film, cfg.max_k, cfg.offset, refract::<Ref>);
    let reference_time = start.elapsed();
    let mut all = Vec::new();
    for &p in &cfg.precisions {
        all.push(with_real!(p, R => rows::<R>(loaded, &film, cfg, &reference, false)));
        if cfg.weak && p.bits() > 53 {
            all.push(with_real!(p, R => rows::<R>(loaded, &film, cfg, &reference, true)));
        }
    }
    Ok(ChainSurvey {
        rows: all,
        reference_time,
    })
}

/// A quantile in the table's notation: `2.21e-8`, `0`, or `—` when there is none.
#[must_use]
pub fn sci(x: Option<f64>) -> String {
    match x {
        None => "—".into(),
        Some(0.0) => "0".into(),
        Some(v) => format!("{v:.2e}"),
    }
}

/// `log2(x / u)` with `u = 2^−bits`: how many bits of the precision the error has eaten.
#[must_use]
pub fn bits_lost(x: Option<f64>, bits: u32) -> String {
    match x {
        Some(v) if v > 0.0 => format!("{:.1}", libm::log2(v) + f64::from(bits)),
        Some(_) => "0".into(),
        None => "—".into(),
    }
}

/// The column headings of [`table_rows`].
pub const TABLE_HEADER: [&str; 8] = [
    "K",
    "precision",
    "chains",
    "topology differs",
    "median rel. error",
    "p99",
    "max",
    "max in bits lost (log₂(max/u))",
];

/// The table's body, K by K and within K in the survey's precision order: the cells of
/// [`TABLE_HEADER`], already formatted.
#[must_use]
pub fn table_rows(survey: &ChainSurvey) -> Vec<Vec<String>> {
    let ks = survey.rows.first().map_or(0, Vec::len);
    let mut out = Vec::new();
    for k in 0..ks {
        for rs in &survey.rows {
            let r = &rs[k];
            let frac = if r.chains == 0 {
                "—".to_string()
            } else {
                format!(
                    "{} ({:.2} %)",
                    r.topology,
                    100.0 * r.topology as f64 / r.chains as f64
                )
            };
            out.push(vec![
                r.k.to_string(),
                r.precision.clone(),
                r.chains.to_string(),
                frac,
                sci(r.quantile(0.5)),
                sci(r.quantile(0.99)),
                sci(r.errors.last().copied()),
                bits_lost(r.errors.last().copied(), r.bits),
            ]);
        }
    }
    out
}
