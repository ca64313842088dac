//! Running a study (a shard of it) and merging shards into the summary.

use crate::sketch::{LogSketch, RELATIVE_ACCURACY};
use crate::spec::{Resolved, ToleranceSpec};
use crate::{Error, Result};
use engine::Load;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use wheelspeed::{Car, SearchOptions};

/// The quantiles every summary reports.
pub const QUANTILES: [f64; 3] = [0.05, 0.5, 0.95];

/// The share of variants in which a speed must be free for a band to be robust (the
/// issue's "free in ≥ 95 % of variants").
pub const ROBUST_FREE_SHARE: f64 = 0.95;

/// Parameters listed per mode as its drivers, by |Spearman ρ| (presentation choice).
pub const DRIVERS_PER_MODE: usize = 3;

/// Samples evaluated between two updates of the amplitude sketches (memory: one sample's
/// amplitudes are gears × speeds × wheels × orders doubles, 0.8 MB for the A4 over 169
/// speeds × 6 gears; numerical-engineering choice, no effect on the result).
const CHUNK: usize = 64;

/// Cells whose sketches are updated together (numerical-engineering choice: 512 sketches of
/// a few hundred bins stay in a core's L2 cache while the chunk's buffers stream past).
const SKETCH_BLOCK: usize = 512;

/// What a study evaluates per variant, beside the specification.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Gears (`None` for a driveline without gearbox).
    pub gears: Vec<Option<usize>>,
    /// Engine speeds \[rpm\].
    pub speeds_rpm: Vec<f64>,
    /// The engine's load.
    pub load: Load,
    /// How the search pattern decides what disturbs the tyre band.
    pub search: SearchOptions,
}

/// Which part of the samples a run evaluates: shard `index` (from 1) of `count`, the
/// contiguous block of samples `⌊(index−1)N/count⌋ … ⌊index·N/count⌋ − 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardId {
    /// From 1.
    pub index: usize,
    /// Shards in all.
    pub count: usize,
}

impl ShardId {
    /// The whole study.
    pub const WHOLE: ShardId = ShardId { index: 1, count: 1 };

    /// Parses `I/K` (1 ≤ I ≤ K).
    pub fn parse(text: &str) -> std::result::Result<Self, String> {
        let (i, k) = text.split_once('/').ok_or_else(|| format!("`{text}`: give the shard as I/K, e.g. 2/8"))?;
        let parse = |s: &str| s.trim().parse::<usize>().map_err(|_| format!("`{text}`: I and K must be whole numbers"));
        let (index, count) = (parse(i)?, parse(k)?);
        if !(1..=count).contains(&index) {
            return Err(format!("`{text}`: the shard index must lie in 1..={count}"));
        }
        Ok(Self { index, count })
    }

    /// Its samples out of `total`.
    pub fn samples(self, total: usize) -> std::ops::Range<usize> {
        let at = |i: usize| ((i as u128 * total as u128) / self.count as u128) as usize;
        at(self.index - 1)..at(self.index)
    }
}

/// What identifies a study: two shards merge only when these are equal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Vehicle and engine names.
    pub vehicle: String,
    /// The engine's name.
    pub engine: String,
    /// The specification's description.
    pub description: String,
    /// The parameter set the names refer to.
    pub parameter_set: String,
    /// The varied parameters, in order.
    pub parameters: Vec<String>,
    /// The run's seed.
    pub seed: u64,
    /// Samples of the whole study.
    pub samples: usize,
    /// Gears (`None`: no gearbox).
    pub gears: Vec<Option<usize>>,
    /// Engine speeds \[rpm\].
    pub speeds_rpm: Vec<f64>,
    /// The wheels, in the car's order.
    pub wheels: Vec<String>,
    /// The engine orders of the amplitude sketches.
    pub orders: Vec<f64>,
    /// Tyre band \[Hz\] and threshold \[rad/s\] of the search pattern.
    pub band_hz: (f64, f64),
    /// The search pattern's threshold \[rad/s\].
    pub threshold_rad_s: f64,
    /// The load, as the study was told it.
    pub load: String,
    /// The nominal car's elastic natural frequencies per gear \[Hz\].
    pub nominal_frequencies_hz: Vec<Vec<f64>>,
    /// How the amplitude sketches key their values ([`crate::sketch::KEY_MAPPING`]): shards
    /// keyed otherwise (another version) are refused by the merge, not misread.
    pub amplitude_keys: String,
}

impl Header {
    /// Whether `other` describes the same study: every field but the nominal frequencies,
    /// which machines with other SIMD units may compute to other last bits.
    pub fn same_study(&self, other: &Header) -> bool {
        let strip = |h: &Header| Header { nominal_frequencies_hz: Vec::new(), ..h.clone() };
        strip(self) == strip(other)
    }
}

/// One variant's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleResult {
    /// Its index in the study.
    pub index: usize,
    /// The factor of each varied parameter.
    pub factors: Vec<f64>,
    /// Elastic natural frequencies per gear \[Hz\].
    pub frequencies_hz: Vec<Vec<f64>>,
    /// Per gear, one character per speed: `1` free of in-band disturbances, `0` not.
    pub free: Vec<String>,
}

/// The output of one run: its samples and the amplitude sketches over them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Shard {
    /// The study.
    pub header: Header,
    /// Which shard.
    pub shard: ShardId,
    /// Its samples, by index.
    pub samples: Vec<SampleResult>,
    /// Wheel-speed amplitude sketches, `[gear][speed][wheel][order]` flattened.
    pub amplitudes: Vec<LogSketch>,
}

/// Runs shard `shard` of a study of `samples` variants of `car` drawn from `spec` with `seed`.
/// `progress` is called with the samples done so far.
pub fn run(
    car: &Car,
    spec: &ToleranceSpec,
    samples: usize,
    seed: u64,
    shard: ShardId,
    options: &StudyOptions,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Shard> {
    if samples == 0 {
        return Err(Error::Spec("--samples must be at least 1".to_owned()));
    }
    if options.speeds_rpm.is_empty() || options.gears.is_empty() {
        return Err(Error::Spec("give at least one gear and one speed".to_owned()));
    }
    let resolved = spec.resolve(car.driveline())?;
    let model = |e: wheelspeed::Error| Error::Model(e.to_string());
    let (nominal, states) = car
        .search_pattern_with_states(&options.gears, &options.speeds_rpm, &options.load, &options.search)
        .map_err(model)?;
    let orders = states[0].orders.clone();
    let header = Header {
        vehicle: car.driveline().topology().name.clone(),
        engine: car.engine().spec().name.clone(),
        description: spec.description.clone(),
        parameter_set: spec.parameter_set.clone(),
        parameters: resolved.parameters.iter().map(|p| p.name.clone()).collect(),
        seed,
        samples,
        gears: options.gears.clone(),
        speeds_rpm: options.speeds_rpm.clone(),
        wheels: car.wheels().iter().map(|(n, _)| n.clone()).collect(),
        orders,
        band_hz: options.search.band_hz,
        threshold_rad_s: options.search.threshold_rad_s,
        load: format!("{:?}", options.load),
        nominal_frequencies_hz: nominal.modes.iter().map(|(_, m)| m.iter().map(|x| x.frequency_hz).collect()).collect(),
        amplitude_keys: crate::sketch::KEY_MAPPING.to_owned(),
    };
    let cells = header.gears.len() * header.speeds_rpm.len() * header.wheels.len() * header.orders.len();
    let mut amplitudes = vec![LogSketch::default(); cells];
    let mut results = Vec::new();
    let range: Vec<usize> = shard.samples(samples).collect();
    // One amplitude buffer per variant of a chunk, reused chunk after chunk (fresh 0.8 MB
    // buffers cost page faults: measured 11 % of a study).
    let mut buffers = vec![vec![0.0; cells]; CHUNK.min(range.len())];
    for chunk in range.chunks(CHUNK) {
        let evaluated = chunk
            .par_iter()
            .zip(buffers.par_iter_mut())
            .map(|(&i, buffer)| evaluate(car, &resolved, seed, i, options, &header, buffer))
            .collect::<Result<Vec<_>>>()?;
        let filled = &buffers[..chunk.len()];
        // Block by block of cells, all buffers at once: each buffer is read in runs of
        // SKETCH_BLOCK cells and a block's sketches stay in cache (cell by cell, with 64
        // strided reads per cell, the update took 27 % of a study; now 15 %).
        let rows: Vec<&[f64]> = filled.iter().map(|b| &b[..]).collect();
        amplitudes.par_chunks_mut(SKETCH_BLOCK).enumerate().for_each(|(b, sketches)| {
            let cells = b * SKETCH_BLOCK..b * SKETCH_BLOCK + sketches.len();
            let block: Vec<&[f64]> = rows.iter().map(|r| &r[cells.clone()]).collect();
            LogSketch::add_rows(sketches, &block);
        });
        results.extend(evaluated);
        progress(results.len());
    }
    Ok(Shard { header, shard, samples: results, amplitudes })
}

/// Variant `i`: its results; its amplitude per cell into `amplitudes`.
fn evaluate(
    car: &Car,
    resolved: &Resolved,
    seed: u64,
    i: usize,
    options: &StudyOptions,
    header: &Header,
    amplitudes: &mut [f64],
) -> Result<SampleResult> {
    let factors = resolved.factors(seed, i as u64);
    let line = resolved.variant(car.driveline(), &factors)?;
    let variant = car.with_driveline(line).map_err(|e| Error::Model(format!("variant {i}: {e}")))?;
    let (pattern, states) = variant
        .search_pattern_with_states(&options.gears, &options.speeds_rpm, &options.load, &options.search)
        .map_err(|e| Error::Model(format!("variant {i}: {e}")))?;
    let frequencies_hz: Vec<Vec<f64>> =
        pattern.modes.iter().map(|(_, m)| m.iter().map(|x| x.frequency_hz).collect()).collect();
    for (g, f) in frequencies_hz.iter().enumerate() {
        if f.len() != header.nominal_frequencies_hz[g].len() {
            return Err(Error::Model(format!(
                "variant {i} has {} elastic modes in gear {:?}, the nominal car {}: a tolerance changed the model's \
                 structure (a stiffness through zero?)",
                f.len(),
                header.gears[g],
                header.nominal_frequencies_hz[g].len()
            )));
        }
    }
    let speeds = header.speeds_rpm.len();
    let mut free = vec![vec![b'1'; speeds]; header.gears.len()];
    for d in pattern.disturbances.iter().filter(|d| d.in_band) {
        let g = header.gears.iter().position(|&x| x == d.gear).expect("a searched gear");
        let r = header.speeds_rpm.iter().position(|&x| x == d.speed_rpm).expect("a searched speed");
        free[g][r] = b'0';
    }
    // √(re² + im²), not `hypot`: amplitudes lie far from under- and overflow, and the
    // sketches' 0.5 % bins do not see an ulp.
    let values = states.iter().flat_map(|s| s.wheels.iter().flat_map(|w| w.speed.iter().map(|v| v.norm_sqr().sqrt())));
    for (slot, v) in amplitudes.iter_mut().zip(values) {
        *slot = v;
    }
    let result = SampleResult {
        index: i,
        factors,
        frequencies_hz,
        free: free.into_iter().map(|f| String::from_utf8(f).expect("ASCII")).collect(),
    };
    Ok(result)
}

/// The spread of one natural frequency.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ModeSpread {
    /// Mode number from 1 (elastic modes).
    pub mode: usize,
    /// The nominal car's frequency \[Hz\].
    pub nominal_hz: f64,
    /// The [`QUANTILES`] over the variants \[Hz\], exact (nearest rank).
    pub percentiles_hz: Vec<f64>,
    /// The parameters with the largest |Spearman ρ| against this frequency, largest first.
    pub drivers: Vec<Driver>,
}

/// A parameter's rank correlation with a result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Driver {
    /// The parameter.
    pub parameter: String,
    /// Spearman's ρ over the variants (ρ² ≈ the share of the variance it explains when the
    /// response is monotone and nearly additive).
    pub spearman: f64,
}

/// One gear's part of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GearSummary {
    /// The gear (`None`: no gearbox).
    pub gear: Option<usize>,
    /// Every elastic mode's spread.
    pub modes: Vec<ModeSpread>,
    /// Per speed, the share of variants free of in-band disturbances.
    pub free_probability: Vec<f64>,
    /// Per wheel, per quantile, `[speed][order]` amplitude \[rad/s\] (within
    /// [`RELATIVE_ACCURACY`]).
    pub amplitudes_rad_s: Vec<WheelAmplitudes>,
}

/// One wheel's amplitude percentiles in one gear.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WheelAmplitudes {
    /// The wheel.
    pub wheel: String,
    /// Per [`QUANTILES`] entry: `[speed][order]` \[rad/s\].
    pub percentiles: Vec<Vec<Vec<f64>>>,
}

/// A speed band free of in-band disturbances in at least [`ROBUST_FREE_SHARE`] of variants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustBand {
    /// The gear.
    pub gear: Option<usize>,
    /// Lowest and highest speed of the band \[rpm\].
    pub from_rpm: f64,
    /// Highest speed of the band \[rpm\].
    pub to_rpm: f64,
    /// The smallest free share over the band.
    pub min_free_probability: f64,
}

/// What a study found, the same whatever the sharding.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The study.
    #[serde(flatten)]
    pub header: Header,
    /// The quantiles reported.
    pub quantiles: Vec<f64>,
    /// The amplitude sketches' relative accuracy.
    pub amplitude_relative_accuracy: f64,
    /// Share of variants that must be free for a robust band.
    pub robust_free_share: f64,
    /// Per gear.
    pub per_gear: Vec<GearSummary>,
    /// The robust free bands, gear by gear.
    pub robust_free_bands: Vec<RobustBand>,
}

/// Merges shards (any order, any split) into the summary; they must be of one study and
/// together hold each of its samples exactly once.
pub fn merge(shards: &[Shard]) -> Result<Summary> {
    let first = shards.first().ok_or_else(|| Error::Merge("no shard given".to_owned()))?;
    for s in shards {
        if s.header.amplitude_keys != first.header.amplitude_keys {
            return Err(Error::Merge(format!(
                "shard {}/{} keys its amplitude sketches as `{}`, shard {}/{} as `{}`: rerun one with the other's \
                 wheelspeed version",
                s.shard.index,
                s.shard.count,
                s.header.amplitude_keys,
                first.shard.index,
                first.shard.count,
                first.header.amplitude_keys
            )));
        }
        if !s.header.same_study(&first.header) {
            return Err(Error::Merge(format!(
                "shard {}/{} is of another study than shard {}/{} (vehicle, spec, seed, samples, gears or speeds \
                 differ)",
                s.shard.index, s.shard.count, first.shard.index, first.shard.count
            )));
        }
    }
    let h = &first.header;
    let mut samples: Vec<&SampleResult> = shards.iter().flat_map(|s| &s.samples).collect();
    samples.sort_by_key(|s| s.index);
    for (want, s) in samples.iter().enumerate() {
        if s.index != want {
            let what = if s.index < want { "twice" } else { "missing" };
            let at = if s.index < want { s.index } else { want };
            return Err(Error::Merge(format!("sample {at} is {what}: give every shard of the study once")));
        }
    }
    if samples.len() != h.samples {
        return Err(Error::Merge(format!(
            "the shards hold samples 0…{} of {}: samples {}…{} are missing (give every shard of the study)",
            samples.len().saturating_sub(1),
            h.samples,
            samples.len(),
            h.samples - 1
        )));
    }
    let mut amplitudes = first.amplitudes.clone();
    for s in &shards[1..] {
        for (a, b) in amplitudes.iter_mut().zip(&s.amplitudes) {
            a.merge(b);
        }
    }
    let n = samples.len();
    let factor_ranks: Vec<Vec<f64>> =
        (0..h.parameters.len()).map(|p| ranks(&samples.iter().map(|s| s.factors[p]).collect::<Vec<_>>())).collect();
    let (speeds, wheels, orders) = (h.speeds_rpm.len(), h.wheels.len(), h.orders.len());
    let per_gear = (0..h.gears.len())
        .map(|g| {
            let modes = (0..h.nominal_frequencies_hz[g].len())
                .map(|m| {
                    let values: Vec<f64> = samples.iter().map(|s| s.frequencies_hz[g][m]).collect();
                    let value_ranks = ranks(&values);
                    let mut drivers: Vec<Driver> = h
                        .parameters
                        .iter()
                        .zip(&factor_ranks)
                        .map(|(p, r)| Driver { parameter: p.clone(), spearman: pearson(r, &value_ranks) })
                        .collect();
                    drivers.sort_by(|a, b| b.spearman.abs().total_cmp(&a.spearman.abs()));
                    drivers.truncate(DRIVERS_PER_MODE);
                    ModeSpread {
                        mode: m + 1,
                        nominal_hz: h.nominal_frequencies_hz[g][m],
                        percentiles_hz: QUANTILES.iter().map(|&q| nearest_rank(&values, q)).collect(),
                        drivers,
                    }
                })
                .collect();
            let free_probability = (0..speeds)
                .map(|r| samples.iter().filter(|s| s.free[g].as_bytes()[r] == b'1').count() as f64 / n as f64)
                .collect();
            let amplitudes_rad_s = (0..wheels)
                .map(|w| WheelAmplitudes {
                    wheel: h.wheels[w].clone(),
                    percentiles: QUANTILES
                        .iter()
                        .map(|&q| {
                            (0..speeds)
                                .map(|r| {
                                    (0..orders)
                                        .map(|o| {
                                            let cell = ((g * speeds + r) * wheels + w) * orders + o;
                                            amplitudes[cell].quantile(q).unwrap_or(f64::NAN)
                                        })
                                        .collect()
                                })
                                .collect()
                        })
                        .collect(),
                })
                .collect();
            GearSummary { gear: h.gears[g], modes, free_probability, amplitudes_rad_s }
        })
        .collect::<Vec<_>>();
    let robust_free_bands = per_gear.iter().flat_map(|g| robust_bands(g, &h.speeds_rpm)).collect();
    Ok(Summary {
        header: h.clone(),
        quantiles: QUANTILES.to_vec(),
        amplitude_relative_accuracy: RELATIVE_ACCURACY,
        robust_free_share: ROBUST_FREE_SHARE,
        per_gear,
        robust_free_bands,
    })
}

/// The bands of consecutive speeds free in at least [`ROBUST_FREE_SHARE`] of variants.
fn robust_bands(g: &GearSummary, speeds: &[f64]) -> Vec<RobustBand> {
    let mut out = Vec::new();
    let mut start: Option<usize> = None;
    for r in 0..=speeds.len() {
        let robust = r < speeds.len() && g.free_probability[r] >= ROBUST_FREE_SHARE;
        match (robust, start) {
            (true, None) => start = Some(r),
            (false, Some(s)) => {
                let min = g.free_probability[s..r].iter().copied().fold(1.0, f64::min);
                out.push(RobustBand {
                    gear: g.gear,
                    from_rpm: speeds[s],
                    to_rpm: speeds[r - 1],
                    min_free_probability: min,
                });
                start = None;
            }
            _ => {}
        }
    }
    out
}

/// The `q`-quantile of `values` by the nearest-rank rule: the `⌈q n⌉`-th smallest (at least
/// the first), the same rule as the amplitude sketches'.
pub fn nearest_rank(values: &[f64], q: f64) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

/// Ranks from 1, ties given their mean rank.
fn ranks(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]).then(a.cmp(&b)));
    let mut out = vec![0.0; values.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            out[k] = mean;
        }
        i = j + 1;
    }
    out
}

/// Pearson's correlation (0 where either side is constant).
fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    if saa == 0.0 || sbb == 0.0 { 0.0 } else { sab / (saa * sbb).sqrt() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_samples() {
        for total in [1, 7, 10, 1000] {
            for count in 1..=9 {
                let mut all = Vec::new();
                for index in 1..=count {
                    all.extend(ShardId { index, count }.samples(total));
                }
                assert_eq!(all, (0..total).collect::<Vec<_>>());
            }
        }
        assert!(ShardId::parse("0/3").is_err() && ShardId::parse("4/3").is_err() && ShardId::parse("3").is_err());
        assert_eq!(ShardId::parse("2/3"), Ok(ShardId { index: 2, count: 3 }));
    }

    #[test]
    fn ranks_and_correlation() {
        assert_eq!(ranks(&[3.0, 1.0, 2.0, 1.0]), vec![4.0, 1.5, 3.0, 1.5]);
        let a = [1.0, 2.0, 3.0, 4.0];
        assert!((pearson(&ranks(&a), &ranks(&[1.0, 8.0, 27.0, 64.0])) - 1.0).abs() < 1e-15);
        assert!((pearson(&ranks(&a), &ranks(&[4.0, 3.0, 2.0, 1.0])) + 1.0).abs() < 1e-15);
        assert_eq!(nearest_rank(&[5.0, 1.0, 3.0, 2.0, 4.0], 0.5), 3.0);
        assert_eq!(nearest_rank(&[5.0, 1.0, 3.0, 2.0, 4.0], 0.05), 1.0);
    }
}
