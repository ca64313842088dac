//! `wheelspeed simulate VEHICLE (--rpm R | --ramp A:B:S) --duration S …`

use crate::args::{self, CarArgs, Ramp, SensorArgs};
use crate::car::{self, Gears};
use crate::render::{self, Files, NamedValues, Report};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use spectral::WelchOptions;
use std::path::PathBuf;
use wheelspeed::{SimulationOptions, SpeedProfile};

/// Longest simulated time accepted \[s\] (numerical choice: ten minutes at the default step
/// are 3·10⁷ steps, minutes of computing; longer runs are better split).
pub const MAX_DURATION_S: f64 = 600.0;

/// Peaks of each wheel's PSD listed in the text (the JSON lists [`JSON_PEAKS`]).
const TEXT_PEAKS: usize = 3;
/// Peaks of each wheel's PSD in the JSON.
const JSON_PEAKS: usize = 5;

/// How the simulation starts.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum StartArg {
    /// At rest.
    Rest,
    /// Twisted by the mean torque.
    Static,
    /// On the steady-state orbit.
    Steady,
}

/// Time simulation at constant speed or over a run-up, optionally through the sensor.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("speed").required(true).args(["rpm", "ramp"])))]
pub struct Args {
    #[command(flatten)]
    car: CarArgs,
    /// Constant engine speed in rpm.
    #[arg(long, value_parser = args::rpm)]
    rpm: Option<f64>,
    /// Linear run-up FROM_RPM:TO_RPM:SECONDS (then constant).
    #[arg(long, value_parser = args::ramp)]
    ramp: Option<Ramp>,
    /// Simulated time in seconds (at most 600).
    #[arg(long, default_value_t = 2.0, value_parser = args::seconds)]
    duration: f64,
    /// Integration step in seconds (Newmark average acceleration).
    #[arg(long, default_value_t = 2e-5, value_parser = args::seconds)]
    step: f64,
    /// Start: rest, static (twisted by the mean torque) or steady (on the steady-state orbit).
    #[arg(long, value_enum, default_value_t = StartArg::Steady)]
    start: StartArg,
    /// Report the wheel speeds as the tone-ring sensor does (at --sample-rate).
    #[arg(long)]
    sensor: bool,
    #[command(flatten)]
    sensor_options: SensorArgs,
    /// Also compute the Welch PSD of each wheel speed (Hann, 50 % overlap, linear detrend).
    #[arg(long)]
    psd: bool,
    /// Welch segment length in seconds.
    #[arg(long, default_value_t = 1.0, value_parser = args::seconds)]
    segment: f64,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// Write the time series as CSV to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Write the time series (and PSD) plot as SVG to this file.
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// A peak of a PSD.
#[derive(Serialize)]
pub struct PsdPeak {
    frequency_hz: f64,
    density: f64,
}

/// One wheel's series, summarised.
#[derive(Serialize)]
pub struct WheelSummary {
    mean_rad_s: f64,
    min_rad_s: f64,
    max_rad_s: f64,
    /// The strongest peaks of the PSD, DC bin excluded, strongest first.
    #[serde(skip_serializing_if = "Option::is_none")]
    psd_peaks: Option<Vec<PsdPeak>>,
}

/// A simulated run.
#[derive(Serialize)]
pub struct Simulate {
    vehicle: String,
    engine: String,
    gear: Option<usize>,
    duration_s: f64,
    steps: usize,
    samples: usize,
    source: String,
    psd: Option<String>,
    wheels: NamedValues<WheelSummary>,
    #[serde(skip)]
    title: String,
}

/// A wheel's name and its samples.
type Series = (String, Vec<f64>);

impl Args {
    /// Integrates the run and writes the files asked for.
    pub fn run(&self) -> Result<Simulate> {
        let profile = match (self.rpm, self.ramp) {
            (Some(r), None) => SpeedProfile::constant(r)?,
            (None, Some(r)) => SpeedProfile::ramp(r.from_rpm, r.to_rpm, r.seconds).context("--ramp")?,
            _ => bail!("give exactly one of --rpm R or --ramp FROM:TO:SECONDS"),
        };
        if self.duration > MAX_DURATION_S {
            bail!("--duration {}: give a duration in seconds, above 0 and at most {MAX_DURATION_S}", self.duration);
        }
        let start = match self.start {
            StartArg::Rest => wheelspeed::Start::Rest,
            StartArg::Static => wheelspeed::Start::Static,
            StartArg::Steady => wheelspeed::Start::SteadyState,
        };
        let l = car::load(&self.car, Gears::One)?;
        let ring = self.sensor_options.ring()?;
        let options =
            SimulationOptions { step_s: self.step, duration_s: self.duration, start, ..SimulationOptions::default() };
        let bar = indicatif::ProgressBar::new(100);
        bar.set_style(
            indicatif::ProgressStyle::with_template("simulating {bar:40} {percent:>3}% {elapsed}/{duration}")
                .expect("valid template"),
        );
        let result =
            l.car.simulate(self.car.gear, &profile, &l.load, &options, &mut |f| bar.set_position((100.0 * f) as u64));
        bar.finish_and_clear();
        let result = result.with_context(|| l.origins())?;
        if result.times_s.len() < 2 {
            bail!("--duration {} s records fewer than two samples: simulate for longer", self.duration);
        }
        // The series the user asked for: sensor reports, or the integration output.
        let (rate, times, series): (f64, Vec<f64>, Vec<Series>) = if self.sensor {
            let measured = result.sensor(&ring).with_context(|| l.vehicle.origin.clone())?;
            let times = measured[0].1.iter().map(|s| s.time_s).collect();
            let series = measured.into_iter().map(|(n, s)| (n, s.iter().map(|x| x.speed_rad_s).collect())).collect();
            (ring.sample_rate_hz(), times, series)
        } else {
            let rate = 1.0 / (result.times_s[1] - result.times_s[0]);
            let series = result.wheels.iter().map(|w| (w.name.clone(), w.speed_rad_s.clone())).collect();
            (rate, result.times_s.clone(), series)
        };
        let len = series.iter().map(|s| s.1.len()).min().unwrap_or(0).min(times.len());
        let psd = if self.psd {
            let segment = ((self.segment * rate).round() as usize).clamp(8, len.max(8));
            // Linear detrend per segment, as MATLAB's detrend before psd (thesis §6.1.1): a
            // run-up's rising mean speed would otherwise leak into the lowest bins.
            let opts = WelchOptions {
                sample_rate_hz: rate,
                segment_len: segment,
                overlap: segment / 2,
                detrend: spectral::Detrend::Linear,
                ..WelchOptions::default()
            };
            let spectra = series
                .iter()
                .map(|(n, x)| spectral::welch(&x[..len], &opts).with_context(|| format!("PSD of {n}")))
                .collect::<Result<Vec<_>>>()?;
            Some(spectra)
        } else {
            None
        };
        let title = format!(
            "{} + {} — {}, {}",
            l.vehicle.line.topology().name,
            l.car.engine().spec().name,
            match (self.ramp, self.rpm) {
                (Some(r), _) => format!("run-up {r}"),
                (None, r) => format!("{} rpm", r.unwrap_or_default()),
            },
            l.vehicle.short_gear_label(self.car.gear)
        );
        let mut files = Files::default();
        files.add(self.csv.as_deref(), || {
            let header: Vec<String> = ["time_s".to_owned(), "engine_rpm".to_owned()]
                .into_iter()
                .chain(series.iter().map(|(n, _)| format!("{n}_speed_rad_s")))
                .collect();
            render::csv(
                &header,
                (0..len).map(|i| {
                    [times[i], profile.rpm_at(times[i])]
                        .into_iter()
                        .chain(series.iter().map(move |(_, x)| x[i]))
                        .map(|v| v.to_string())
                }),
            )
        })?;
        files.add(self.svg.as_deref(), || {
            // The deviation from the mean rotation is what matters; plot the speed with its
            // linear trend removed (the mean is in the text output).
            let lines: Vec<figures::Curve> = series
                .iter()
                .map(|(n, x)| {
                    let d = spectral::detrend(&x[..len], spectral::Detrend::Linear);
                    (n.clone(), times[..len].iter().copied().zip(d).collect())
                })
                .collect();
            let spectra: Option<Vec<figures::Curve>> = psd.as_ref().map(|p| {
                series
                    .iter()
                    .zip(p)
                    .map(|((n, _), s)| {
                        let points = s.frequencies_hz.iter().copied().zip(s.values.iter().copied()).skip(1).collect();
                        (n.clone(), points)
                    })
                    .collect()
            });
            let caption = psd.as_ref().map(|p| p[0].options.describe());
            Ok(figures::time_series_svg(&title, &lines, spectra.as_deref(), caption.as_deref())?.into_bytes())
        })?;
        files.persist()?;
        let wheels = series
            .iter()
            .enumerate()
            .map(|(i, (n, x))| {
                let x = &x[..len];
                let mean = x.iter().sum::<f64>() / len.max(1) as f64;
                let (min, max) = x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
                // The DC bin (the mean speed left after detrending) is not a peak.
                let psd_peaks = psd.as_ref().map(|p| {
                    let s = &p[i];
                    spectral::find_peaks(&s.frequencies_hz[1..], &s.values[1..], 0.0, JSON_PEAKS)
                        .into_iter()
                        .map(|p| PsdPeak { frequency_hz: p.frequency_hz, density: p.value })
                        .collect()
                });
                (n.clone(), WheelSummary { mean_rad_s: mean, min_rad_s: min, max_rad_s: max, psd_peaks })
            })
            .collect();
        let source = if self.sensor {
            format!("tone-ring sensor: {} teeth, reported at {} Hz", ring.teeth(), ring.sample_rate_hz())
        } else {
            format!("integration output at {rate} Hz (step {} s)", result.step_s)
        };
        Ok(Simulate {
            vehicle: l.vehicle.line.topology().name.clone(),
            engine: l.car.engine().spec().name.clone(),
            gear: self.car.gear,
            duration_s: self.duration,
            steps: result.steps,
            samples: len,
            source,
            psd: psd.as_ref().map(|p| p[0].options.describe()),
            wheels,
            title,
        })
    }
}

impl Report for Simulate {
    fn text(&self) -> Result<String> {
        let mut out =
            format!("{}\n{} steps; {} samples from the {}\n", self.title, self.steps, self.samples, self.source);
        for (n, w) in &self.wheels.0 {
            out += &format!(
                "  {n:<12} mean {:9.3} rad/s, range {:9.3} … {:9.3}\n",
                w.mean_rad_s, w.min_rad_s, w.max_rad_s
            );
        }
        if let Some(describe) = &self.psd {
            out += &format!("\n{describe}\n");
            for (n, w) in &self.wheels.0 {
                let list: Vec<String> = w
                    .psd_peaks
                    .iter()
                    .flatten()
                    .take(TEXT_PEAKS)
                    .map(|p| format!("{:.2} Hz ({:.2e})", p.frequency_hz, p.density))
                    .collect();
                out += &format!("  {n:<12} peaks: {}\n", list.join(", "));
            }
        }
        Ok(out)
    }
}
