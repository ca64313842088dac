//! A mergeable quantile sketch with a relative-error guarantee: DDSketch's logarithmic
//! bins (Masson, Rim & Lee 2019, *DDSketch: a fast and fully-mergeable quantile sketch with
//! relative-error guarantees*, PVLDB 12(12)) over positive values, counts kept dense over the
//! occupied key range.
//!
//! Why not the `sketches-ddsketch` crate: its serialised form carries the padded bin buffer
//! and a floating-point sum whose bits depend on the merge order; here the whole state is
//! integers (key offset, counts) plus the exact minimum and maximum, so any sharding merges to
//! bit-identical sketches, and a shard file holds only the occupied bins.

use serde::{Deserialize, Serialize};

/// The relative accuracy of every quantile a [`LogSketch`] returns: `|q̂ − q| ≤ α q` for the
/// value `q` of the requested rank (assumed: 0.5 %, finer than the spread a ±10 % tolerance
/// gives and coarse enough that a cell holds a few hundred bins at most).
pub const RELATIVE_ACCURACY: f64 = 0.005;

/// Values at or below this go to the zero bin (an amplitude this small is no disturbance:
/// 1e-12 rad/s is eight orders below the search pattern's threshold).
pub const ZERO_BELOW: f64 = 1e-12;

/// `γ = (1 + α)/(1 − α)`: bin `k` holds `(γ^(k−1), γ^k]`.
fn gamma() -> f64 {
    (1.0 + RELATIVE_ACCURACY) / (1.0 - RELATIVE_ACCURACY)
}

/// A quantile sketch of non-negative values.
///
/// Serialised as one string, `"offset zeros min max counts"`, the counts comma-separated
/// with a run of `n` empty bins written `zn` (a shard holds ~100 k sketches: as JSON objects
/// with dense count arrays a 4-variant A4 shard took 29 MB, most of it zeros and keys).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(into = "String", try_from = "String")]
pub struct LogSketch {
    /// Key of `counts[0]`.
    offset: i32,
    /// Counts of keys `offset, offset + 1, …`.
    counts: Vec<u32>,
    /// Values at or below [`ZERO_BELOW`].
    zeros: u32,
    /// Smallest and largest value added (exact).
    min: f64,
    max: f64,
}

impl LogSketch {
    fn key(v: f64) -> i32 {
        (v.ln() / gamma().ln()).ceil() as i32
    }

    /// Adds a value (≥ 0, finite: the caller's amplitudes are).
    pub fn add(&mut self, v: f64) {
        if self.is_empty() {
            self.min = v;
            self.max = v;
        } else {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
        if v <= ZERO_BELOW {
            self.zeros += 1;
            return;
        }
        let k = Self::key(v);
        self.bump(k, 1);
    }

    fn bump(&mut self, k: i32, count: u32) {
        if self.counts.is_empty() {
            self.offset = k;
            self.counts.push(0);
        } else if k < self.offset {
            let grow = (self.offset - k) as usize;
            self.counts.splice(0..0, std::iter::repeat_n(0, grow));
            self.offset = k;
        } else if k >= self.offset + self.counts.len() as i32 {
            self.counts.resize((k - self.offset + 1) as usize, 0);
        }
        self.counts[(k - self.offset) as usize] += count;
    }

    /// No value added yet. `O(1)`, unlike [`LogSketch::count`], which sums the bins: `add`
    /// runs once per cell and variant (10⁹ times in a 10 000-variant A4 study), and summing
    /// there took a fifth of the study's time.
    pub fn is_empty(&self) -> bool {
        self.zeros == 0 && self.counts.is_empty()
    }

    /// Values added.
    pub fn count(&self) -> u64 {
        self.zeros as u64 + self.counts.iter().map(|&c| c as u64).sum::<u64>()
    }

    /// Adds `other`'s values: the result is the sketch of both sets, whatever the order.
    pub fn merge(&mut self, other: &LogSketch) {
        if other.is_empty() {
            return;
        }
        if self.is_empty() {
            *self = other.clone();
            return;
        }
        self.min = self.min.min(other.min);
        self.max = self.max.max(other.max);
        self.zeros += other.zeros;
        for (i, &c) in other.counts.iter().enumerate() {
            if c > 0 {
                self.bump(other.offset + i as i32, c);
            }
        }
    }

    /// The `q`-quantile (0 ≤ q ≤ 1) by the nearest-rank rule (rank `⌈q n⌉`, at least 1)
    /// within [`RELATIVE_ACCURACY`]; `None` for an empty sketch. The extremes are exact.
    pub fn quantile(&self, q: f64) -> Option<f64> {
        let n = self.count();
        if n == 0 {
            return None;
        }
        let rank = ((q * n as f64).ceil() as u64).clamp(1, n);
        if rank == 1 {
            return Some(self.min);
        }
        if rank == n {
            return Some(self.max);
        }
        if rank <= self.zeros as u64 {
            return Some(0.0);
        }
        let mut seen = self.zeros as u64;
        for (i, &c) in self.counts.iter().enumerate() {
            seen += c as u64;
            if seen >= rank {
                // The bin's value with relative error ≤ α from every point of (γ^(k−1), γ^k].
                let k = self.offset + i as i32;
                let v = 2.0 * gamma().powi(k) / (gamma() + 1.0);
                return Some(v.clamp(self.min, self.max));
            }
        }
        Some(self.max)
    }
}

impl From<LogSketch> for String {
    fn from(s: LogSketch) -> String {
        let mut out = format!("{} {} {} {} ", s.offset, s.zeros, s.min, s.max);
        let mut run = 0usize;
        let mut first = true;
        let mut token = |out: &mut String, t: String| {
            if !first {
                out.push(',');
            }
            first = false;
            out.push_str(&t);
        };
        for &c in &s.counts {
            if c == 0 {
                run += 1;
                continue;
            }
            if run > 0 {
                token(&mut out, format!("z{run}"));
                run = 0;
            }
            token(&mut out, c.to_string());
        }
        out
    }
}

impl TryFrom<String> for LogSketch {
    type Error = String;

    fn try_from(text: String) -> Result<Self, String> {
        let bad =
            || format!("`{}`: not a sketch (offset zeros min max counts)", text.chars().take(60).collect::<String>());
        let mut parts = text.splitn(5, ' ');
        let mut next = || parts.next().ok_or_else(bad);
        let offset: i32 = next()?.parse().map_err(|_| bad())?;
        let zeros: u32 = next()?.parse().map_err(|_| bad())?;
        let min: f64 = next()?.parse().map_err(|_| bad())?;
        let max: f64 = next()?.parse().map_err(|_| bad())?;
        let rle = next()?;
        let mut counts = Vec::new();
        for t in rle.split(',').filter(|t| !t.is_empty()) {
            match t.strip_prefix('z') {
                Some(n) => counts.extend(std::iter::repeat_n(0, n.parse::<usize>().map_err(|_| bad())?)),
                None => counts.push(t.parse().map_err(|_| bad())?),
            }
        }
        Ok(LogSketch { offset, counts, zeros, min, max })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Quantiles of a known set within the guarantee; merging in any split gives the same
    /// sketch.
    #[test]
    fn quantiles_are_within_the_relative_accuracy_and_merges_are_exact() {
        let values: Vec<f64> = (1..=1000).map(|i| 1e-3 * (1.0 + 0.01 * i as f64).powi(3)).collect();
        let mut whole = LogSketch::default();
        values.iter().for_each(|&v| whole.add(v));
        for q in [0.05, 0.25, 0.5, 0.9, 0.95] {
            let exact = values[(q * 1000.0f64).ceil() as usize - 1];
            let got = whole.quantile(q).unwrap();
            assert!((got - exact).abs() <= RELATIVE_ACCURACY * exact * (1.0 + 1e-12), "q {q}: {got} vs {exact}");
        }
        assert_eq!(whole.quantile(0.0), Some(values[0]));
        assert_eq!(whole.quantile(1.0), Some(values[999]));
        let (mut a, mut b, mut c) = (LogSketch::default(), LogSketch::default(), LogSketch::default());
        for (i, &v) in values.iter().enumerate() {
            [&mut a, &mut b, &mut c][i % 3].add(v);
        }
        let mut merged = c.clone();
        merged.merge(&a);
        merged.merge(&b);
        assert_eq!(merged, whole);
    }

    #[test]
    fn the_text_form_round_trips() {
        let mut s = LogSketch::default();
        let back = |s: &LogSketch| LogSketch::try_from(String::from(s.clone())).unwrap();
        assert_eq!(back(&s), s);
        for v in [1e-3, 2.5e-3, 2.5e-3, 0.0, 7.0, 1e-3 * (1.0 + 1e-15)] {
            s.add(v);
            assert_eq!(back(&s), s);
        }
        assert!(String::from(s.clone()).contains(",z"), "runs of empty bins are compressed");
        assert!(LogSketch::try_from("1 2 x".to_owned()).is_err());
    }

    /// Zeros (values at or below `ZERO_BELOW`) survive a merge.
    #[test]
    fn merges_keep_the_zeros() {
        let values = [0.0, 3.0, 0.0, 1e-13, 2.0, 5.0];
        let mut whole = LogSketch::default();
        values.iter().for_each(|&v| whole.add(v));
        let (mut a, mut b) = (LogSketch::default(), LogSketch::default());
        values[..3].iter().for_each(|&v| a.add(v));
        values[3..].iter().for_each(|&v| b.add(v));
        a.merge(&b);
        assert_eq!(a, whole);
    }

    #[test]
    fn zeros_and_empty() {
        let mut s = LogSketch::default();
        assert_eq!(s.quantile(0.5), None);
        s.add(0.0);
        s.add(0.0);
        s.add(1.0);
        assert_eq!(s.quantile(0.5), Some(0.0));
        assert_eq!(s.quantile(0.95), Some(1.0));
    }
}
