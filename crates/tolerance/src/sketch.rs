//! A mergeable quantile sketch with a relative-error guarantee: DDSketch (Masson, Rim & Lee
//! 2019, *DDSketch: a fast and fully-mergeable quantile sketch with relative-error
//! guarantees*, PVLDB 12(12)) over positive values, counts kept dense over the occupied key
//! range.
//!
//! The key of a value is DDSketch's *quadratically interpolated* mapping (the
//! `QuadraticallyInterpolatedMapping` of Datadog's `sketches-java`): the binary exponent `e`
//! and significand `s ∈ [1, 2)` of the double give `ℓ(v) = e − (s − 5)(s − 1)/3`, a monotone
//! function equal to `log₂ v` at powers of two; the key is `⌊ℓ(v) · KEY_MULTIPLIER⌋`. Its
//! slope against `ln v` is `s (6 − 2s)/3 ≥ 4/3`, so a key's values span at most a factor
//! `γ = (1 + α)/(1 − α)` when `KEY_MULTIPLIER = 3/(4 ln γ)`: the same guarantee as
//! the exact `⌈log_γ v⌉` with 8 % more keys, and no logarithm — bit operations and four
//! products (the logarithm, a libm call, and its `ceil` took a fifth of a tolerance study).
//!
//! Why not the `sketches-ddsketch` crate: its serialised form carries the padded bin buffer
//! and a floating-point sum whose bits depend on the merge order; here the whole state is
//! integers (key offset, counts) plus the exact minimum and maximum, so any sharding merges to
//! bit-identical sketches, and a shard file holds only the occupied bins.

use serde::{Deserialize, Serialize};

/// The relative accuracy of every quantile a [`LogSketch`] returns: `|q̂ − q| ≤ α q` for the
/// value `q` of the requested rank, up to rounding (assumed: 0.5 %, finer than the spread a
/// ±10 % tolerance gives and coarse enough that a cell holds a few hundred bins at most).
pub const RELATIVE_ACCURACY: f64 = 0.005;

/// Values at or below this go to the zero bin (an amplitude this small is no disturbance:
/// 1e-12 rad/s is eight orders below the search pattern's threshold).
pub const ZERO_BELOW: f64 = 1e-12;

/// `3/(4 ln γ)` for `γ = (1 + α)/(1 − α)`, α = [`RELATIVE_ACCURACY`], written out so that
/// every build and platform computes the same keys (a libm `ln` may differ in the last bit);
/// a test checks it against the formula.
pub const KEY_MULTIPLIER: f64 = 74.9993749958346;

/// Names the key mapping in a shard's header: shards keyed otherwise do not merge.
pub const KEY_MAPPING: &str = "ddsketch quadratic log2, alpha 0.005";

/// The key [`LogSketch::add_rows`] gives a value of the zero bin (no value's key: keys of
/// values above [`ZERO_BELOW`] are above −3000).
const ZERO_KEY: i32 = i32::MIN;

/// `ℓ(v) = e − (s − 5)(s − 1)/3` for `v = s · 2^e`, `s ∈ [1, 2)` (positive normal `v`).
fn log2_like(v: f64) -> f64 {
    let bits = v.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i64 - 1023;
    let significand = f64::from_bits((bits & ((1 << 52) - 1)) | (1023 << 52));
    exponent as f64 - (significand - 5.0) * (significand - 1.0) / 3.0
}

/// The inverse of [`log2_like`]: `s = 3 − √(4 − 3f)` for the fractional part `f` of `y`.
fn log2_like_inverse(y: f64) -> f64 {
    let exponent = y.floor();
    let significand = 3.0 - (4.0 - 3.0 * (y - exponent)).sqrt();
    significand * 2f64.powi(exponent as i32)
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
    /// Bin `k` holds `[L_k, L_{k+1})` with `L_k = ℓ⁻¹(k / KEY_MULTIPLIER)`.
    fn key(v: f64) -> i32 {
        let t = log2_like(v) * KEY_MULTIPLIER;
        // ⌊t⌋ without a libm call (t is far inside the i32 range for v > ZERO_BELOW).
        let truncated = t as i32;
        truncated - i32::from((truncated as f64) > t)
    }

    /// The value reported for bin `k`: `2 L U / (L + U)` for its bounds `L`, `U`, within
    /// `(U − L)/(U + L) ≤ (γ − 1)/(γ + 1) = α` of every value in the bin.
    fn bin_value(k: i32) -> f64 {
        let lower = log2_like_inverse(k as f64 / KEY_MULTIPLIER);
        let upper = log2_like_inverse((k + 1) as f64 / KEY_MULTIPLIER);
        2.0 * lower * upper / (lower + upper)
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

    /// Adds `rows[r][i]` to `sketches[i]` for every row `r` (a block of cells and a chunk of
    /// variants at once): the same sketches as adding value by value, with the keys computed
    /// in one pass and each sketch's key range grown once (value by value, the growth tests
    /// and the dependent read-modify-writes cost 20 ns per value).
    ///
    /// # Panics
    /// If a row is shorter than `sketches`.
    #[track_caller]
    pub fn add_rows(sketches: &mut [LogSketch], rows: &[&[f64]]) {
        if rows.is_empty() {
            return;
        }
        let cells = sketches.len();
        let mut keys = vec![0i32; rows.len() * cells];
        let mut low = vec![f64::INFINITY; cells];
        let mut high = vec![f64::NEG_INFINITY; cells];
        let mut key_low = vec![i32::MAX; cells];
        let mut key_high = vec![i32::MIN; cells];
        for (row, keys) in rows.iter().zip(keys.chunks_mut(cells)) {
            let row = &row[..cells];
            for i in 0..cells {
                let v = row[i];
                low[i] = low[i].min(v);
                high[i] = high[i].max(v);
                let k = if v <= ZERO_BELOW { ZERO_KEY } else { Self::key(v) };
                keys[i] = k;
                if k != ZERO_KEY {
                    key_low[i] = key_low[i].min(k);
                    key_high[i] = key_high[i].max(k);
                }
            }
        }
        for (i, s) in sketches.iter_mut().enumerate() {
            if s.is_empty() {
                (s.min, s.max) = (low[i], high[i]);
            } else {
                (s.min, s.max) = (s.min.min(low[i]), s.max.max(high[i]));
            }
            if key_low[i] <= key_high[i] {
                s.cover(key_low[i], key_high[i]);
            }
        }
        for keys in keys.chunks(cells) {
            for (s, &k) in sketches.iter_mut().zip(keys) {
                if k == ZERO_KEY {
                    s.zeros += 1;
                } else {
                    s.counts[(k - s.offset) as usize] += 1;
                }
            }
        }
    }

    /// Grows the counts to hold keys `lo..=hi`.
    fn cover(&mut self, lo: i32, hi: i32) {
        if self.counts.is_empty() {
            self.offset = lo;
            self.counts.resize((hi - lo + 1) as usize, 0);
            return;
        }
        if lo < self.offset {
            let grow = (self.offset - lo) as usize;
            self.counts.splice(0..0, std::iter::repeat_n(0, grow));
            self.offset = lo;
        }
        if hi >= self.offset + self.counts.len() as i32 {
            self.counts.resize((hi - self.offset + 1) as usize, 0);
        }
    }

    fn bump(&mut self, k: i32, count: u32) {
        self.cover(k, k);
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
                let v = Self::bin_value(self.offset + i as i32);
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

    /// The written-out multiplier is the formula's; every bin spans at most a factor γ, and
    /// its reported value is within α of both its bounds (the guarantee, checked over the
    /// keys of 1e-12 … 1e6, where the slope of ℓ is smallest at s → 1 and s → 2).
    #[test]
    fn every_bin_spans_at_most_gamma() {
        let gamma = (1.0 + RELATIVE_ACCURACY) / (1.0 - RELATIVE_ACCURACY);
        assert!((KEY_MULTIPLIER - 3.0 / (4.0 * gamma.ln())).abs() <= 2.0 * f64::EPSILON * KEY_MULTIPLIER);
        let (lo, hi) = (LogSketch::key(1.01e-12), LogSketch::key(1e6));
        for k in lo..=hi {
            let lower = log2_like_inverse(k as f64 / KEY_MULTIPLIER);
            let upper = log2_like_inverse((k + 1) as f64 / KEY_MULTIPLIER);
            // Rounding of ℓ⁻¹ (a square root and a power of two): a few ulps.
            assert!(upper / lower <= gamma * (1.0 + 1e-13), "key {k}: {lower} … {upper}");
            let v = LogSketch::bin_value(k);
            for b in [lower, upper] {
                assert!((v - b).abs() <= RELATIVE_ACCURACY * b * (1.0 + 1e-12), "key {k}");
            }
            // Keys are monotone and the bounds map back to their keys (up to the rounding at
            // the bound itself).
            assert_eq!(LogSketch::key(lower * (1.0 + 1e-12)), k, "{lower}");
            assert_eq!(LogSketch::key(upper * (1.0 - 1e-12)), k, "{upper}");
        }
        // Exact at powers of two: ℓ(2^e) = e.
        for e in [-40, -1, 0, 1, 20] {
            assert_eq!(log2_like(2f64.powi(e)), e as f64);
        }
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

    /// A block added row by row is the block added value by value, zeros and growth at
    /// both ends included.
    #[test]
    fn adding_rows_is_adding_values() {
        let rows: Vec<Vec<f64>> = (0..5)
            .map(|r| {
                (0..7)
                    .map(|i| if (r + i) % 4 == 0 { 0.0 } else { 1e-3 * (1.7f64).powi((r * 7 + i) % 13 - 4) })
                    .collect()
            })
            .collect();
        let mut by_value = vec![LogSketch::default(); 7];
        let mut by_rows = by_value.clone();
        for (s, v) in by_value.iter_mut().zip(&rows[0]) {
            s.add(*v);
        }
        LogSketch::add_rows(&mut by_rows, &[&rows[0]]);
        assert_eq!(by_rows, by_value);
        for row in &rows[1..] {
            for (s, &v) in by_value.iter_mut().zip(row) {
                s.add(v);
            }
        }
        let rest: Vec<&[f64]> = rows[1..].iter().map(|r| &r[..]).collect();
        LogSketch::add_rows(&mut by_rows, &rest);
        assert_eq!(by_rows, by_value);
        assert!(by_rows.iter().any(|s| s.zeros > 0) && by_rows.iter().all(|s| s.count() == 5));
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
