//! `wheelspeed tolerance VEHICLE --spec FILE …` and `wheelspeed tolerance-merge DIR…`: a
//! tolerance study over many variants of a car, whole or one shard of it, and the merge of
//! shards into exactly the summary the whole run prints.

use crate::args::{self, CarArgs, GearRange, SensorArgs, SpeedGrid};
use crate::car::{self, Gears};
use crate::render::{self, Align, Files, Report};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::{Path, PathBuf};
use tolerance::{ShardId, StudyOptions, Summary, ToleranceSpec};
use wheelspeed::SearchOptions;

/// A tolerance study: per variant the modes and the search pattern; the summary gives the
/// natural frequencies' percentiles per gear, each order's amplitude percentiles per wheel,
/// the probability that each speed is free of tyre-band disturbances, the robust free bands
/// and the parameters that drive the spread.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    car: CarArgs,
    /// The tolerance specification (RON, e.g. data/tolerances/a4-tdi-quattro-10pct.ron).
    #[arg(long)]
    spec: PathBuf,
    /// Variants in the whole study.
    #[arg(long)]
    samples: usize,
    /// Seed of the variants' draws (variant i is the same in any shard).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Gears G or G1-G2 (default: every gear).
    #[arg(long, value_parser = args::gear_range)]
    gears: Option<GearRange>,
    /// Engine speeds FROM:TO:STEP in rpm.
    #[arg(long, default_value = "800:5000:25", value_parser = args::speed_grid)]
    rpm: SpeedGrid,
    /// Run only shard I of K (1-based): its contiguous block of the samples; needs --out.
    #[arg(long, value_parser = ShardId::parse)]
    shard: Option<ShardId>,
    /// Write this run's shard file `shard-I-of-K.json` into this directory (made if missing),
    /// for `wheelspeed tolerance-merge`.
    #[arg(long)]
    out: Option<PathBuf>,
    /// The tyre band LO:HI in Hz, in the sensor's spectrum.
    #[arg(long, default_value = "30:60", value_parser = args::band)]
    band: (f64, f64),
    /// Smallest sensor-seen amplitude that disturbs the band, in rad/s.
    #[arg(long, default_value_t = wheelspeed::DEFAULT_THRESHOLD_RAD_S)]
    threshold: f64,
    #[command(flatten)]
    sensor: SensorArgs,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// Merge the shard files of a tolerance study into its summary: exactly what the unsharded
/// run prints.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Directories of shard files (`shard-*.json`), or shard files.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
}

/// What `tolerance` prints: the summary of a whole run, or what a shard wrote.
#[derive(Serialize)]
#[serde(untagged)]
pub enum Output {
    /// A whole study.
    Summary(Box<SummaryReport>),
    /// One shard of several.
    Shard(ShardWritten),
}

/// A shard's run: where its results went.
#[derive(Serialize)]
pub struct ShardWritten {
    shard: String,
    samples: (usize, usize),
    file: String,
}

/// A study's summary, printed.
#[derive(Serialize)]
#[serde(transparent)]
pub struct SummaryReport(Summary);

/// Reads a tolerance specification; errors name the file, line and column.
pub fn load_spec(path: &Path) -> Result<ToleranceSpec> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {origin}"))?;
    ToleranceSpec::from_ron_str(&text).map_err(|e| match e {
        tolerance::Error::Ron { line, column, message } => anyhow::anyhow!("{origin}:{line}:{column}: {message}"),
        other => anyhow::anyhow!("{origin}: {other}"),
    })
}

fn shard_file(dir: &Path, id: ShardId) -> PathBuf {
    dir.join(format!("shard-{}-of-{}.json", id.index, id.count))
}

impl Args {
    /// Runs the study (or its shard).
    pub fn run(&self) -> Result<Output> {
        let shard = self.shard.unwrap_or(ShardId::WHOLE);
        if shard.count > 1 && self.out.is_none() {
            bail!(
                "--shard {}/{}: a shard is useful only merged: give --out DIR for its file",
                shard.index,
                shard.count
            );
        }
        let l = car::load(&self.car, Gears::Many)?;
        let origin = self.spec.display().to_string();
        let spec = load_spec(&self.spec)?;
        let range = self.gears.or(self.car.gear.map(|g| GearRange(g, g)));
        let gears = GearRange::resolve(range, l.vehicle.line.gear_count())?;
        let options = StudyOptions {
            gears,
            speeds_rpm: self.rpm.0.clone(),
            load: l.load,
            search: SearchOptions {
                band_hz: self.band,
                threshold_rad_s: self.threshold,
                sensor: self.sensor.ring()?,
                ..SearchOptions::default()
            },
        };
        let block = shard.samples(self.samples);
        let bar = indicatif::ProgressBar::new(block.len() as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template("variants {bar:40} {pos}/{len} {elapsed}/{duration}")
                .expect("valid template"),
        );
        let result = tolerance::run(&l.car, &spec, self.samples, self.seed, shard, &options, &|done| {
            bar.set_position(done as u64)
        });
        bar.finish_and_clear();
        let result = result.with_context(|| format!("{} with {origin}", l.origins()))?;
        let mut files = Files::default();
        let path = self.out.as_ref().map(|d| shard_file(d, shard));
        if let Some(dir) = &self.out {
            std::fs::create_dir_all(dir).with_context(|| format!("making {}", dir.display()))?;
        }
        files.add(path.as_deref(), || Ok(serde_json::to_vec(&result)?))?;
        files.persist()?;
        if shard.count > 1 {
            return Ok(Output::Shard(ShardWritten {
                shard: format!("{}/{}", shard.index, shard.count),
                samples: (block.start, block.end),
                file: path.expect("checked above").display().to_string(),
            }));
        }
        Ok(Output::Summary(Box::new(SummaryReport(tolerance::merge(&[result])?))))
    }
}

impl MergeArgs {
    /// Reads every shard and merges them.
    pub fn run(&self) -> Result<SummaryReport> {
        let mut files = Vec::new();
        for input in &self.inputs {
            if input.is_dir() {
                let mut found: Vec<PathBuf> = std::fs::read_dir(input)
                    .with_context(|| format!("reading {}", input.display()))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| {
                        p.file_name()
                            .and_then(|n| n.to_str())
                            .is_some_and(|n| n.starts_with("shard-") && n.ends_with(".json"))
                    })
                    .collect();
                if found.is_empty() {
                    bail!(
                        "{}: no shard-*.json files (write them with `wheelspeed tolerance … --shard I/K --out DIR`)",
                        input.display()
                    );
                }
                found.sort();
                files.extend(found);
            } else if input.is_file() {
                files.push(input.clone());
            } else {
                bail!("{}: neither a directory of shard files nor a shard file", input.display());
            }
        }
        let shards = files
            .iter()
            .map(|f| {
                let text = std::fs::read(f).with_context(|| format!("reading {}", f.display()))?;
                serde_json::from_slice::<tolerance::Shard>(&text).map_err(|e| {
                    anyhow::anyhow!("{}:{}:{}: not a tolerance shard: {e}", f.display(), e.line(), e.column())
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(SummaryReport(tolerance::merge(&shards)?))
    }
}

/// Modes listed in the text: those below this frequency \[Hz\] (presentation choice: the
/// search pattern's and the tyre band's range).
const TEXT_MODES_BELOW_HZ: f64 = 400.0;

fn gear_label(g: Option<usize>) -> String {
    g.map_or("—".to_owned(), |g| g.to_string())
}

impl Report for SummaryReport {
    fn text(&self) -> Result<String> {
        let s = &self.0;
        let h = &s.header;
        let mut out = format!(
            "{} with {}: {} variants (seed {}), {}\n{} parameters varied ({}); {} speeds {:.0}–{:.0} rpm\n\n",
            h.vehicle,
            h.engine,
            h.samples,
            h.seed,
            h.description,
            h.parameters.len(),
            h.parameter_set,
            h.speeds_rpm.len(),
            h.speeds_rpm.first().copied().unwrap_or(f64::NAN),
            h.speeds_rpm.last().copied().unwrap_or(f64::NAN),
        );
        let rows = s.per_gear.iter().flat_map(|g| {
            g.modes.iter().filter(|m| m.nominal_hz < TEXT_MODES_BELOW_HZ).map(move |m| {
                let drivers = m
                    .drivers
                    .iter()
                    .map(|d| format!("{} {:+.2}", d.parameter, d.spearman))
                    .collect::<Vec<_>>()
                    .join(", ");
                [
                    gear_label(g.gear),
                    m.mode.to_string(),
                    format!("{:.2}", m.nominal_hz),
                    format!("{:.2}", m.percentiles_hz[0]),
                    format!("{:.2}", m.percentiles_hz[1]),
                    format!("{:.2}", m.percentiles_hz[2]),
                    drivers,
                ]
            })
        });
        let r = Align::Right;
        out.push_str(&render::table(
            &["gear", "mode", "nominal Hz", "5 %", "50 %", "95 %", "drivers (Spearman ρ)"],
            &[r, r, r, r, r, r, Align::Left],
            rows,
        ));
        out.push_str(&format!(
            "\nRobust free bands (free of tyre-band disturbances {:.0}–{:.0} Hz above {} rad/s in ≥ {:.0} % of variants):\n",
            h.band_hz.0,
            h.band_hz.1,
            h.threshold_rad_s,
            100.0 * s.robust_free_share
        ));
        if s.robust_free_bands.is_empty() {
            out.push_str("  none\n");
        } else {
            let rows = s.robust_free_bands.iter().map(|b| {
                [
                    gear_label(b.gear),
                    format!("{:.0}", b.from_rpm),
                    format!("{:.0}", b.to_rpm),
                    format!("{:.1} %", 100.0 * b.min_free_probability),
                ]
            });
            let r = Align::Right;
            out.push_str(&render::table(&["gear", "from rpm", "to rpm", "least free share"], &[r, r, r, r], rows));
        }
        out.push_str("\nFrequency percentiles exact (nearest rank); amplitude percentiles in the JSON within 0.5 %.\n");
        Ok(out)
    }
}

impl Report for Output {
    fn text(&self) -> Result<String> {
        match self {
            Output::Summary(s) => s.text(),
            Output::Shard(w) => Ok(format!(
                "shard {}: samples {}…{} written to {}\n",
                w.shard,
                w.samples.0,
                w.samples.1.saturating_sub(1),
                w.file
            )),
        }
    }
}
