//! `wheelspeed tpms-sim <VEHICLE> (--rpm R --gear G | --drive PROFILE.csv) --duration S
//! [--pressure-loss rear_left:20%] [--road B] [--seed N] [--sources engine,road,cardan,
//! gear_mesh,nonuniformity,tooth_pitch] [--suppress none|notch|model|mask] [--json] [--svg
//! FILE]`: a drive at a steady operating point or over a profile, its sensor signal and the
//! indirect TPMS's estimate and detection on it.

use crate::args::{CarArgs, SensorArgs, rpm, seconds};
use crate::car::{self, Gears};
use crate::render::{self, Align, Files, NamedValues, Report};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::PathBuf;

/// The sources `--sources` knows beside the driveline's ([`wheelspeed::SourceKind`]).
const OWN_SOURCES: [&str; 2] = ["engine", "road"];

/// `--sources`' default: the engine and the road.
const DEFAULT_SOURCES: &str = "engine,road";

/// One `--sources` entry: `engine`, `road` or a driveline source.
fn source(text: &str) -> Result<String, String> {
    let text = text.trim();
    if OWN_SOURCES.contains(&text) || wheelspeed::SourceKind::from_name(text).is_some() {
        return Ok(text.to_owned());
    }
    let known: Vec<&str> =
        OWN_SOURCES.iter().copied().chain(wheelspeed::SourceKind::ALL.iter().map(|k| k.name())).collect();
    Err(format!("`{text}` is not a source (known: {})", known.join(", ")))
}

/// Suppression of engine disturbances before the estimator.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suppress {
    /// None.
    None,
    /// Notch filters at each strong engine order's aliased frequency inside the band.
    Notch,
    /// Skip the windows where a strong engine order lies inside the band.
    Mask,
    /// Subtract the calibrated model's prediction of the engine orders, tracked on the crank
    /// angle.
    Model,
}

/// Simulate a drive and run the tyre-pressure monitor on it.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    car: CarArgs,
    /// Engine speed [rpm] of a steady drive (in `--gear`).
    #[arg(long, value_parser = rpm, required_unless_present = "drive", conflicts_with = "drive")]
    rpm: Option<f64>,
    /// A drive profile instead of a steady drive: a CSV with the columns `time_s`, `rpm` and
    /// `gear` (empty for a driveline without a gearbox); engine speed linear between rows,
    /// the gear held from each row.
    #[arg(long, conflicts_with = "gear")]
    drive: Option<PathBuf>,
    /// Simulated time [s].
    #[arg(long, value_parser = seconds)]
    duration: f64,
    /// A pressure loss as WHEEL:PERCENT, e.g. rear_left:20% (repeat for several wheels).
    #[arg(long = "pressure-loss", value_parser = pressure_loss)]
    pressure_loss: Vec<(String, f64)>,
    /// ISO 8608 road class A … H.
    #[arg(long, default_value = "B", value_parser = road_class)]
    road: tpms::RoadClass,
    /// Seed of the random road.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Disturbance sources, comma separated: engine, road, and the vehicle's driveline sources
    /// cardan, gear_mesh, nonuniformity, tooth_pitch.
    #[arg(long, value_delimiter = ',', default_value = DEFAULT_SOURCES, value_parser = source)]
    sources: Vec<String>,
    /// Suppression of engine disturbances before the estimator.
    #[arg(long, value_enum, default_value_t = Suppress::None)]
    suppress: Suppress,
    #[command(flatten)]
    sensor: SensorArgs,
    /// Print one JSON object instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Write a figure (SVG) to this file: each wheel's estimate over time beside its true
    /// resonance, where a loss is flagged, and the monitored signal's PSD with the band.
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// Notch frequencies listed one by one in the text; more are shown as their range.
const TEXT_NOTCHES: usize = 4;

/// Samples per segment of the figure's PSD (numerical choice: 2.56 s at 200 Hz, a 0.4 Hz
/// resolution, finer than the estimator's band is wide by a factor 40).
const SVG_SEGMENT: usize = 512;

fn pressure_loss(text: &str) -> Result<(String, f64), String> {
    let (wheel, loss) = text.split_once(':').ok_or("use WHEEL:PERCENT, e.g. rear_left:20%")?;
    let value: f64 =
        loss.trim().trim_end_matches('%').trim().parse().map_err(|_| "the loss must be a percentage, e.g. 20%")?;
    if !(value > 0.0 && value < 100.0) {
        return Err("the loss must lie between 0 and 100 %".into());
    }
    Ok((wheel.trim().to_owned(), value / 100.0))
}

fn road_class(text: &str) -> Result<tpms::RoadClass, String> {
    tpms::RoadClass::from_letter(text).ok_or_else(|| "an ISO 8608 road class, A (very good) … H (very poor)".into())
}

/// One window's estimate.
#[derive(Serialize)]
pub struct Estimate {
    time_s: f64,
    /// Skipped by masking (a disturbing line in the band during the window).
    masked: bool,
    /// No usable estimate: the ring passed too few teeth per second to carry the band.
    blind: bool,
    frequency_hz: Option<f64>,
    frequency_std_hz: Option<f64>,
    damping_ratio: Option<f64>,
    quality: f64,
}

/// One wheel's monitor.
#[derive(Serialize)]
pub struct Wheel {
    pressure_bar: f64,
    true_resonance_hz: f64,
    bias_hz: Option<f64>,
    std_hz: Option<f64>,
    /// The estimator's reading on the road alone as the model predicts it (steady drives).
    expected_estimate_hz: Option<f64>,
    /// The bias left after the calibrated model's correction (steady drives).
    corrected_bias_hz: Option<f64>,
    detected_at_s: Option<f64>,
    usable_share: f64,
    notches_hz: Vec<f64>,
    masked: bool,
    estimates: Vec<Estimate>,
}

/// The simulated drive and the monitor's output.
#[derive(Serialize)]
pub struct TpmsSim {
    vehicle: String,
    /// The steady drive's gear, or the profile's first.
    gear: Option<usize>,
    /// The steady drive's engine speed (`null` for a profile).
    rpm: Option<f64>,
    /// The drive profile's file, if any.
    drive: Option<String>,
    duration_s: f64,
    road: String,
    seed: u64,
    sources: Vec<String>,
    suppress: String,
    pressure_loss: NamedValues<f64>,
    band_hz: [f64; 2],
    window_s: f64,
    forgetting: f64,
    detection_threshold_share: f64,
    wheels: NamedValues<Wheel>,
}

impl Args {
    pub fn run(&self) -> Result<TpmsSim> {
        let profile = self.drive.as_deref().map(read_profile).transpose()?;
        let first_gear = profile.as_ref().map_or(self.car.gear, |p| p.gears()[0]);
        let l = car::load(&CarArgs { gear: first_gear, ..self.car.clone() }, Gears::One)?;
        // The estimator's band is the first gear's (the tyre mode moves by well under its width
        // from gear to gear).
        let band = tpms::tyre_band_hz(&l.car, first_gear).with_context(|| l.vehicle.origin.clone())?;
        let estimator = tpms::EstimatorOptions { band_hz: band, ..Default::default() };
        let drive = tpms::Drive {
            gear: first_gear,
            rpm: self.rpm.unwrap_or(f64::NAN),
            load: l.load,
            duration_s: self.duration,
            losses: self.pressure_loss.clone(),
            road: self.road,
            seed: self.seed,
            sources: tpms::Sources {
                engine: self.sources.iter().any(|s| s == "engine"),
                road: self.sources.iter().any(|s| s == "road"),
                driveline: self.sources.iter().filter_map(|s| wheelspeed::SourceKind::from_name(s)).collect(),
            },
            suppression: match self.suppress {
                Suppress::None => tpms::Suppression::None,
                Suppress::Notch => tpms::Suppression::Notch,
                Suppress::Mask => tpms::Suppression::Mask,
                Suppress::Model => tpms::Suppression::Model,
            },
            estimator: estimator.clone(),
            ring: self.sensor.ring()?,
            profile,
        };
        let out = tpms::simulate_drive(&l.car, &drive).with_context(|| l.origins())?;
        let blind: Vec<String> = out
            .iter()
            .filter_map(|w| {
                let n = w.window_blind.iter().filter(|&&b| b).count();
                (n > 0).then(|| format!("{} {n} of {}", w.wheel, w.window_blind.len()))
            })
            .collect();
        if !blind.is_empty() {
            eprintln!(
                "warning: windows blind ({}): the {}-tooth ring passed fewer than {:.0} teeth per second, too few \
                 to carry the {:.1}–{:.1} Hz band — no estimate there",
                blind.join(", "),
                drive.ring.teeth(),
                tpms::min_tooth_rate_hz(band),
                band[0],
                band[1]
            );
        }
        // The model's prediction of the road-only reading and its correction, at a steady point.
        let predicted = match drive.profile {
            Some(_) => None,
            None => match tpms::predict_readings(&l.car, &drive) {
                Ok(p) => Some(p),
                Err(e) => {
                    eprintln!("warning: no model-based correction of the estimates: {e}");
                    None
                }
            },
        };
        let mut files = Files::default();
        files.add(self.svg.as_deref(), || {
            let fs = drive.ring.sample_rate_hz();
            let mut lines: Vec<figures::Curve> = Vec::new();
            let mut markers = Vec::new();
            // Each wheel's model resonance as a thin line in its colour.
            let levels: Vec<(usize, f64)> = out.iter().enumerate().map(|(k, w)| (k, w.true_resonance_hz)).collect();
            for w in &out {
                let points: Vec<(f64, f64)> =
                    w.estimates.iter().filter_map(|e| e.frequency_hz.map(|f| (e.time_s, f))).collect();
                if let Some(t) = w.detected_at_s
                    && let Some(f) = w.estimates.iter().find(|e| e.time_s == t).and_then(|e| e.frequency_hz)
                {
                    markers.push(figures::Marker { label: format!("{} flagged", w.wheel), x: t, y: f });
                }
                lines.push((format!("{} (thin: the model's {:.2} Hz)", w.wheel, w.true_resonance_hz), points));
            }
            let opts = spectral::WelchOptions {
                sample_rate_hz: fs,
                segment_len: SVG_SEGMENT,
                overlap: SVG_SEGMENT / 2,
                detrend: spectral::Detrend::Linear,
                ..spectral::WelchOptions::default()
            };
            let spectra = out
                .iter()
                .map(|w| {
                    let psd = spectral::welch(&w.signal_rad_s, &opts).with_context(|| format!("PSD of {}", w.wheel))?;
                    Ok((w.wheel.clone(), psd.frequencies_hz.into_iter().zip(psd.values).collect()))
                })
                .collect::<Result<Vec<figures::Curve>>>()?;
            let title = format!(
                "{} {}: the monitor's resonance estimate (suppression {})",
                l.vehicle.line.topology().name,
                operating_point(first_gear, self.rpm, self.drive.as_deref()),
                format!("{:?}", self.suppress).to_lowercase()
            );
            let caption = format!(
                "the monitored signal's PSD (Welch, {SVG_SEGMENT} samples); the estimator's band {:.1}–{:.1} Hz",
                band[0], band[1]
            );
            Ok(figures::series_svg(&figures::SeriesFigure {
                title: &title,
                y_desc: "estimated tyre resonance [Hz]",
                lines: &lines,
                markers: &markers,
                levels: &levels,
                spectra: Some(&spectra),
                spectrum_caption: Some(&caption),
                band_hz: Some((band[0], band[1])),
            })?
            .into_bytes())
        })?;
        files.persist()?;
        Ok(TpmsSim {
            vehicle: l.vehicle.line.topology().name.clone(),
            gear: first_gear,
            rpm: self.rpm,
            drive: self.drive.as_ref().map(|p| p.display().to_string()),
            duration_s: self.duration,
            road: format!("{:?}", self.road),
            seed: self.seed,
            sources: self.sources.clone(),
            suppress: format!("{:?}", self.suppress).to_lowercase(),
            pressure_loss: NamedValues(self.pressure_loss.clone()),
            band_hz: band,
            window_s: estimator.window_s,
            forgetting: estimator.forgetting,
            detection_threshold_share: tpms::DETECTION_SHARE_OF_LOSS_DROP,
            wheels: NamedValues(
                out.into_iter()
                    .enumerate()
                    .map(|(i, w)| {
                        let p = predicted.as_ref().map(|p| &p[i]);
                        (
                            w.wheel,
                            Wheel {
                                pressure_bar: w.pressure_bar,
                                true_resonance_hz: w.true_resonance_hz,
                                bias_hz: w.bias_hz,
                                std_hz: w.std_hz,
                                expected_estimate_hz: p.map(|p| p.expected_hz),
                                corrected_bias_hz: p
                                    .zip(w.bias_hz)
                                    .map(|(p, b)| p.corrected(w.true_resonance_hz + b) - w.true_resonance_hz),
                                detected_at_s: w.detected_at_s,
                                usable_share: w.usable_share,
                                notches_hz: w.notches_hz,
                                masked: w.masked,
                                estimates: w
                                    .estimates
                                    .into_iter()
                                    .zip(w.window_masked.into_iter().zip(w.window_blind))
                                    .map(|(e, (masked, blind))| Estimate {
                                        time_s: e.time_s,
                                        masked,
                                        blind,
                                        frequency_hz: e.frequency_hz,
                                        frequency_std_hz: e.frequency_std_hz,
                                        damping_ratio: e.damping_ratio,
                                        quality: e.quality,
                                    })
                                    .collect(),
                            },
                        )
                    })
                    .collect(),
            ),
        })
    }
}

impl Report for TpmsSim {
    fn text(&self) -> Result<String> {
        let losses: Vec<String> =
            self.pressure_loss.0.iter().map(|(w, l)| format!("{w} −{:.0} %", 100.0 * l)).collect();
        let mut out = format!(
            "{} {} for {} s, road class {} (seed {}), sources {}, suppression {}; pressure loss: {}\n\
             estimator: AR(2) on {:.1}–{:.1} Hz, {} s windows, forgetting {}\n\n",
            self.vehicle,
            operating_point(self.gear, self.rpm, self.drive.as_ref().map(std::path::Path::new)),
            self.duration_s,
            self.road,
            self.seed,
            self.sources.join(","),
            self.suppress,
            if losses.is_empty() { "none".to_owned() } else { losses.join(", ") },
            self.band_hz[0],
            self.band_hz[1],
            self.window_s,
            self.forgetting
        );
        let opt = |v: Option<f64>, digits: usize| v.map_or("—".to_owned(), |x| format!("{x:.digits$}"));
        out += &render::table(
            &[
                "wheel",
                "p [bar]",
                "true [Hz]",
                "bias [Hz]",
                "std [Hz]",
                "corrected bias [Hz]",
                "usable",
                "detected at [s]",
                "notches [Hz]",
            ],
            &[&[Align::Left][..], &[Align::Right; 7], &[Align::Left]].concat(),
            self.wheels.0.iter().map(|(name, w)| {
                [
                    name.clone(),
                    format!("{:.2}", w.pressure_bar),
                    format!("{:.3}", w.true_resonance_hz),
                    opt(w.bias_hz, 3),
                    opt(w.std_hz, 3),
                    opt(w.corrected_bias_hz, 3),
                    format!("{:.0} %", 100.0 * w.usable_share),
                    opt(w.detected_at_s, 1),
                    match w.notches_hz.as_slice() {
                        // A scheduled notch over a profile: the range it swept.
                        [first, .., last] if w.notches_hz.len() > TEXT_NOTCHES => format!("{first:.0}–{last:.0}"),
                        list => list.iter().map(|f| format!("{f:.1}")).collect::<Vec<_>>().join(", "),
                    },
                ]
            }),
        );
        if self.wheels.0.iter().any(|(_, w)| w.corrected_bias_hz.is_some()) {
            out += "\ncorrected bias: after the calibrated model's correction (its predicted reading of the road-only \
                    signal at the placard pressure and 20 % low, each against its tyre mode)\n";
        }
        Ok(out)
    }
}

/// The drive profile in `path`: a CSV with a header naming `time_s`, `rpm` and `gear` (in any
/// order; other columns are an error), one row per sample.
fn read_profile(path: &std::path::Path) -> Result<tpms::DriveProfile> {
    let place = |line: u64| format!("{} line {line}", path.display());
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("{}: cannot read the drive profile", path.display()))?;
    let header = reader.headers().with_context(|| place(1))?.clone();
    let column = |name: &str| header.iter().position(|h| h.trim() == name);
    let (Some(t), Some(r), Some(g)) = (column("time_s"), column("rpm"), column("gear")) else {
        anyhow::bail!("{}: the header must name the columns time_s, rpm and gear", place(1));
    };
    if let Some(other) = header.iter().find(|h| !["time_s", "rpm", "gear"].contains(&h.trim())) {
        anyhow::bail!("{}: unknown column `{other}` (known: time_s, rpm, gear)", place(1));
    }
    let (mut times, mut rpm, mut gears) = (Vec::new(), Vec::new(), Vec::new());
    for (k, record) in reader.records().enumerate() {
        let line = k as u64 + 2;
        let record = record.with_context(|| place(line))?;
        let number = |i: usize, name: &str| -> Result<f64> {
            let cell = record.get(i).unwrap_or("").trim();
            cell.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| anyhow::anyhow!("{} column {name}: `{cell}` is not a number", place(line)))
        };
        times.push(number(t, "time_s")?);
        rpm.push(number(r, "rpm")?);
        let cell = record.get(g).unwrap_or("").trim();
        gears.push(if cell.is_empty() {
            None
        } else {
            Some(cell.parse::<usize>().ok().filter(|&v| v >= 1).ok_or_else(|| {
                anyhow::anyhow!(
                    "{} column gear: `{cell}` is not a gear (1, 2, …; empty without a gearbox)",
                    place(line)
                )
            })?)
        });
    }
    tpms::DriveProfile::new(times, rpm, gears).with_context(|| path.display().to_string())
}

/// `gear 4 at 2000 rpm`, or `over the drive profile FILE`.
fn operating_point(gear: Option<usize>, rpm: Option<f64>, drive: Option<&std::path::Path>) -> String {
    match (drive, rpm) {
        (Some(path), _) => format!("over the drive profile {}", path.display()),
        (None, rpm) => format!(
            "gear {} at {} rpm",
            gear.map_or("—".to_owned(), |g| g.to_string()),
            rpm.map_or("—".to_owned(), |r| r.to_string())
        ),
    }
}
