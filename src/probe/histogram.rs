//! A mergeable histogram of |ULP errors|: what a probe shard keeps of its samples so that shards
//! run apart can be summed and their quantiles read off the sum.
//!
//! **Resolution.** An exact-zero bucket, then buckets that split every binade `[2^e, 2^(e+1))` of
//! `f64` into `2^SUB_BITS = 128` equal parts ([`SUB_BITS`] = 7), over the whole `f64` range
//! (subnormals, `+∞` and NaN included, each in buckets of their own). A bucket is named by its
//! *key*: the `f64` bit pattern of its lower edge shifted right by `52 − SUB_BITS` (for a positive
//! `f64` the bit pattern grows with the value, so the key is the exponent and the top 7 bits of the
//! significand, and keys order as values do). A quantile read from the histogram is the middle of
//! the bucket holding the exact nearest-rank sample (clamped to the exact maximum), so it is
//! within a relative `2^−(SUB_BITS+1)` = 2⁻⁸ ≈ 0.39 % of the exact quantile for every normal
//! `f64` (a subnormal one is within half a bucket, `2^(45−1074)`, absolute).
//!
//! Merging is adding counts bucket by bucket: exact, and independent of the order of the shards.

use std::collections::BTreeMap;

/// Significand bits kept per bucket: `2^SUB_BITS` buckets per binade.
pub const SUB_BITS: u32 = 7;

/// Bits of the `f64` pattern dropped by a key (`52 − SUB_BITS`).
const SHIFT: u32 = 52 - SUB_BITS;

/// One past the largest key (the sign bit is never set: |errors| only).
pub const KEY_LIMIT: u64 = 1 << (63 - SHIFT);

/// Counts of |ULP errors|: an exact-zero bucket and the log-spaced buckets of the module docs.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct UlpHistogram {
    /// Errors exactly zero.
    zeros: u64,
    /// Count per key (only non-empty buckets).
    buckets: BTreeMap<u64, u64>,
}

/// The key of a positive (or NaN) |error|: its bit pattern's top bits; every NaN is one NaN.
fn key_of(x: f64) -> u64 {
    // One NaN: a payload must not split a bucket (and the survey sorts every NaN last).
    let x = if x.is_nan() { f64::NAN } else { x };
    x.to_bits() >> SHIFT
}

impl UlpHistogram {
    /// An empty histogram.
    #[must_use]
    pub fn new() -> UlpHistogram {
        UlpHistogram::default()
    }

    /// The histogram of `samples` (their absolute values).
    #[must_use]
    pub fn of(samples: &[f64]) -> UlpHistogram {
        let mut h = UlpHistogram::new();
        for &x in samples {
            h.push(x);
        }
        h
    }

    /// Counts one error (its absolute value).
    pub fn push(&mut self, x: f64) {
        let a = x.abs();
        if a == 0.0 {
            self.zeros += 1;
        } else {
            *self.buckets.entry(key_of(a)).or_insert(0) += 1;
        }
    }

    /// Adds another histogram's counts.
    pub fn merge(&mut self, other: &UlpHistogram) {
        self.zeros += other.zeros;
        for (&k, &c) in &other.buckets {
            *self.buckets.entry(k).or_insert(0) += c;
        }
    }

    /// Errors counted.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.zeros + self.buckets.values().sum::<u64>()
    }

    /// Errors exactly zero.
    #[must_use]
    pub fn zeros(&self) -> u64 {
        self.zeros
    }

    /// The non-empty buckets as `(key, count)`, keys increasing.
    pub fn buckets(&self) -> impl Iterator<Item = (u64, u64)> + '_ {
        self.buckets.iter().map(|(&k, &c)| (k, c))
    }

    /// A histogram from its parts, checked: keys below [`KEY_LIMIT`], strictly increasing, counts
    /// positive. The error says which entry is wrong.
    ///
    /// # Errors
    /// A key out of range or out of order, a zero count.
    pub fn from_parts(zeros: u64, buckets: &[(u64, u64)]) -> Result<UlpHistogram, String> {
        let mut map = BTreeMap::new();
        let mut last = None;
        for (i, &(k, c)) in buckets.iter().enumerate() {
            if k >= KEY_LIMIT {
                return Err(format!("buckets[{i}]: key {k} is not below {KEY_LIMIT}"));
            }
            if last.is_some_and(|l| k <= l) {
                return Err(format!("buckets[{i}]: key {k} does not increase"));
            }
            if c == 0 {
                return Err(format!(
                    "buckets[{i}]: count 0 (only non-empty buckets are listed)"
                ));
            }
            last = Some(k);
            map.insert(k, c);
        }
        Ok(UlpHistogram {
            zeros,
            buckets: map,
        })
    }

    /// The lower edge of bucket `key`.
    #[must_use]
    pub fn lower_edge(key: u64) -> f64 {
        f64::from_bits(key << SHIFT)
    }

    /// The value a quantile in bucket `key` is reported as: the middle of the bucket (the lower
    /// edge with the next significand bit set), or the bucket's one value for `+∞` and NaN.
    #[must_use]
    pub fn representative(key: u64) -> f64 {
        let lo = Self::lower_edge(key);
        if lo.is_finite() {
            f64::from_bits((key << SHIFT) | (1 << (SHIFT - 1)))
        } else {
            lo
        }
    }

    /// The largest error's bucket holds `max` (or every error is zero and so is `max`): the check
    /// that a shard's exact maximum belongs to its histogram.
    #[must_use]
    pub fn holds_max(&self, max: f64) -> bool {
        match self.buckets.keys().next_back() {
            Some(&k) => (max > 0.0 || max.is_nan()) && key_of(max) == k,
            None => self.zeros > 0 && max == 0.0,
        }
    }

    /// The `q`-quantile (nearest rank, as the probe table's exact one: the sample of rank
    /// `round((n − 1)·q)`), read as the middle of its bucket and clamped to `max` (the exact
    /// maximum, when known, which is also the answer for the last rank); `None` for an empty
    /// histogram. See the module docs for the resolution.
    #[must_use]
    pub fn quantile(&self, q: f64, max: Option<f64>) -> Option<f64> {
        let n = self.count();
        if n == 0 {
            return None;
        }
        // The rank of the exact quantile, as `Cell::quantile_opt` computes it.
        let rank = ((n - 1) as f64 * q).round() as u64;
        // The last rank is the maximum itself.
        if let (true, Some(m)) = (rank == n - 1, max) {
            return Some(m);
        }
        if rank < self.zeros {
            return Some(0.0);
        }
        // Walk the buckets to the one holding that rank.
        let mut below = self.zeros;
        for (&k, &c) in &self.buckets {
            if rank < below + c {
                let v = Self::representative(k);
                // The exact maximum is a sample of the top bucket: the middle may lie beyond it.
                return Some(match max {
                    Some(m) if m.total_cmp(&v).is_lt() => m,
                    _ => v,
                });
            }
            below += c;
        }
        unreachable!("the rank is below the count")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact nearest-rank quantile of sorted samples (the probe table's).
    fn exact(sorted: &[f64], q: f64) -> f64 {
        sorted[((sorted.len() - 1) as f64 * q).round() as usize]
    }

    /// The histogram's quantiles are within 2⁻⁸ (relative) of the exact ones over errors spread
    /// across 40 binades, and a histogram one sub-bit coarser is not (the check can fail).
    #[test]
    fn quantiles_are_within_the_stated_resolution() {
        let mut xs: Vec<f64> = (0..5000u64)
            .map(|i| {
                let u = (i.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64 / (1u64 << 53) as f64;
                libm::exp2(40.0 * u - 20.0)
            })
            .collect();
        xs.extend([0.0; 50]);
        xs.sort_by(f64::total_cmp);
        let h = UlpHistogram::of(&xs);
        assert_eq!(h.count(), xs.len() as u64);
        let max = *xs.last().unwrap();
        let (n, mut worst_coarse) = (xs.len(), 0f64);
        // Every rank: q = i/(n − 1) is the sample of rank i.
        for i in 0..n {
            let q = i as f64 / (n - 1) as f64;
            let (e, got) = (exact(&xs, q), h.quantile(q, Some(max)).unwrap());
            let rel = if e == 0.0 { got } else { (got - e).abs() / e };
            assert!(rel <= 2f64.powi(-8), "q {q}: exact {e}, histogram {got}");
            // The broken variant: 6 sub-bits (the bucket's middle up to 2⁻⁷ from its samples).
            let coarse = f64::from_bits(((e.to_bits() >> 46) << 46) | (1 << 45));
            if e > 0.0 {
                worst_coarse = worst_coarse.max((coarse - e).abs() / e);
            }
        }
        assert_eq!(h.quantile(1.0, Some(max)), Some(max), "the max is exact");
        assert!(
            worst_coarse > 2f64.powi(-8),
            "a coarser histogram should miss the bound somewhere"
        );
    }

    /// Merging is adding: split anyhow, the merged histogram is the whole one; ∞ and NaN (any
    /// payload) have buckets of their own above every finite value.
    #[test]
    fn merge_is_exact_and_the_extremes_have_buckets() {
        let xs = [
            0.0,
            0.5,
            1.0,
            1.004,
            3.0,
            1e300,
            5e-324,
            f64::INFINITY,
            f64::NAN,
            -f64::NAN,
        ];
        let whole = UlpHistogram::of(&xs);
        let mut a = UlpHistogram::of(&xs[..4]);
        a.merge(&UlpHistogram::of(&xs[4..]));
        assert_eq!(a, whole);
        let keys: Vec<u64> = whole.buckets().map(|(k, _)| k).collect();
        assert!(keys.windows(2).all(|w| w[0] < w[1]));
        assert!(UlpHistogram::lower_edge(keys[keys.len() - 1]).is_nan());
        assert_eq!(
            UlpHistogram::lower_edge(keys[keys.len() - 2]),
            f64::INFINITY
        );
        assert_eq!(whole.zeros(), 1);
        assert!(whole.quantile(1.0, None).unwrap().is_nan());
        // A broken merge (zeros dropped) is seen by the equality.
        let mut b = UlpHistogram::of(&xs[1..4]);
        b.merge(&UlpHistogram::of(&xs[4..]));
        assert_ne!(b, whole);
    }

    /// `from_parts` rejects what a hand-edited shard could hold.
    #[test]
    fn from_parts_checks_keys_and_counts() {
        assert!(UlpHistogram::from_parts(0, &[(3, 1), (5, 2)]).is_ok());
        assert!(UlpHistogram::from_parts(0, &[(5, 1), (3, 2)]).is_err());
        assert!(UlpHistogram::from_parts(0, &[(3, 0)]).is_err());
        assert!(UlpHistogram::from_parts(0, &[(KEY_LIMIT, 1)]).is_err());
        let h = UlpHistogram::of(&[2.0, 3.0]);
        assert!(h.holds_max(3.0) && !h.holds_max(2.0));
    }
}
