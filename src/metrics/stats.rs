//! Order statistics shared by the metrics (nearest-rank quantiles).

use serde::Serialize;

/// Summary of a sample of non-negative errors: count, mean, median, 99th percentile, max.
///
/// Quantiles are nearest-rank: the `p`-quantile of `n` sorted values is the value at (1-based)
/// rank `⌈p·n⌉` (rank 1 for `p = 0`), so every reported quantile is an observed value.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Distribution {
    /// Number of values.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Nearest-rank median.
    pub median: f64,
    /// Nearest-rank 99th percentile.
    pub p99: f64,
    /// Largest value.
    pub max: f64,
}

/// The nearest-rank `p`-quantile of ascending `sorted` values (`p` in `[0, 1]`); `None` when
/// empty.
#[must_use]
pub fn quantile_nearest_rank(sorted: &[f64], p: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let n = sorted.len();
    // rank = ⌈p·n⌉ clamped to [1, n]; the float→usize cast saturates.
    #[allow(
        clippy::cast_precision_loss,
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss
    )]
    let rank = ((p.clamp(0.0, 1.0) * n as f64).ceil() as usize).clamp(1, n);
    Some(sorted[rank - 1])
}

impl Distribution {
    /// The summary of `values` (NaNs sort last and so show up as a NaN max); `None` when empty.
    #[must_use]
    pub fn of(mut values: Vec<f64>) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        values.sort_by(f64::total_cmp);
        #[allow(clippy::cast_precision_loss)]
        let mean = values.iter().sum::<f64>() / values.len() as f64;
        Some(Distribution {
            count: values.len(),
            mean,
            median: quantile_nearest_rank(&values, 0.5)?,
            p99: quantile_nearest_rank(&values, 0.99)?,
            max: *values.last()?,
        })
    }
}
