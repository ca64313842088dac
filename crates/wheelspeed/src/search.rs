//! The disturbance search pattern an indirect tyre-pressure monitor needs: where engine and
//! driveline disturbances show in the sensor's wheel-speed spectrum, per engine speed and
//! gear, what they come from, and which speed bands are free of them.

use crate::car::Car;
use crate::sources::{SourceKind, tooth_pitch_amplitude};
use crate::steady::{SteadyOptions, SteadyState};
use crate::{Error, Result};
use driveline::Driveline;
use engine::Load;
use spectral::ToneRing;
use std::f64::consts::PI;

/// The tyre band searched by default \[Hz\]: where the torsional tyre resonance an indirect
/// TPMS tracks usually lies (assumed; pass your own band).
pub const DEFAULT_TYRE_BAND_HZ: (f64, f64) = (30.0, 60.0);

/// Disturbances below this sensor-seen amplitude \[rad/s\] are not reported by default
/// (assumed: about a tenth of the firing order of the bundled diesel car in 4th gear).
pub const DEFAULT_THRESHOLD_RAD_S: f64 = 1e-4;

/// An order within this relative distance of a natural frequency is flagged as amplified
/// by a resonance crossing (assumed: the half-power width of a mode with ≈ 2.5 % damping).
pub const RESONANCE_RELATIVE_DISTANCE: f64 = 0.05;

/// Options of [`Car::search_pattern`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SearchOptions {
    /// The tyre band \[Hz\] (in the sensor's spectrum).
    pub band_hz: (f64, f64),
    /// Smallest sensor-seen amplitude reported \[rad/s\].
    pub threshold_rad_s: f64,
    /// Highest engine order.
    pub max_order: f64,
    /// The wheel-speed sensor.
    pub sensor: ToneRing,
    /// The driveline sources searched beside the engine's orders, where the vehicle's
    /// `sources` section has them (default: every kind).
    pub sources: Vec<SourceKind>,
}

impl Default for SearchOptions {
    fn default() -> Self {
        Self {
            band_hz: DEFAULT_TYRE_BAND_HZ,
            threshold_rad_s: DEFAULT_THRESHOLD_RAD_S,
            max_order: crate::DEFAULT_MAX_ORDER,
            sensor: ToneRing::default(),
            sources: SourceKind::ALL.to_vec(),
        }
    }
}

/// The name [`Disturbance::source`] gives the engine's own orders.
pub const ENGINE_SOURCE: &str = "engine";

/// A driveline mode and what it is made of.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ModeMakeup {
    /// Mode number from 1.
    pub mode: usize,
    /// Natural frequency \[Hz\].
    pub frequency_hz: f64,
    /// Bodies holding most kinetic energy: (name, share), largest first, up to three.
    pub bodies: Vec<(String, f64)>,
    /// Elements holding most strain energy: (name, share), largest first, up to three.
    pub springs: Vec<(String, f64)>,
}

/// One expected peak.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Disturbance {
    /// Gear.
    pub gear: Option<usize>,
    /// Engine speed \[rpm\].
    pub speed_rpm: f64,
    /// What causes it: [`ENGINE_SOURCE`] for the engine's orders, else a driveline source's
    /// line (`cardan k10`, `gear_mesh k8`, `nonuniformity 1`, `tooth_pitch 3`, see
    /// [`crate::SourceLine::label`]; tyre non-uniformity summed over the tyres, whose phases
    /// are independent, as a root sum of squares; pitch errors at their expected RMS).
    pub source: String,
    /// Engine order (for a driveline source, its frequency as an order of the crank's speed).
    pub order: f64,
    /// Frequency at the wheel \[Hz\].
    pub frequency_hz: f64,
    /// Frequency in the sensor's output (aliased) \[Hz\].
    pub sensor_frequency_hz: f64,
    /// The sensor's averaging gain at the wheel frequency.
    pub sensor_gain: f64,
    /// Sensor-seen amplitude per wheel \[rad/s\] (wheel amplitude × gain), wheel order as the car's.
    pub amplitudes_rad_s: Vec<(String, f64)>,
    /// The nearest elastic driveline mode in this gear.
    pub nearest_mode: usize,
    /// Inside the tyre band (sensor frequency).
    pub in_band: bool,
    /// Within [`RESONANCE_RELATIVE_DISTANCE`] of the nearest mode.
    pub resonance: bool,
}

impl Disturbance {
    /// Largest sensor-seen amplitude over the wheels \[rad/s\].
    pub fn max_amplitude_rad_s(&self) -> f64 {
        self.amplitudes_rad_s.iter().map(|a| a.1).fold(0.0, f64::max)
    }
}

/// A band of engine speed free of in-band disturbances above the threshold.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct FreeBand {
    /// Gear.
    pub gear: Option<usize>,
    /// Lowest free speed of the band \[rpm\].
    pub from_rpm: f64,
    /// Highest free speed of the band \[rpm\].
    pub to_rpm: f64,
}

/// The search pattern of a car over gears and speeds.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SearchPattern {
    /// The options used.
    pub options: SearchOptions,
    /// The gears searched, in order.
    pub gears: Vec<Option<usize>>,
    /// The engine speeds searched \[rpm\], ascending.
    pub speeds_rpm: Vec<f64>,
    /// The modes of each gear (elastic modes only).
    pub modes: Vec<(Option<usize>, Vec<ModeMakeup>)>,
    /// Every disturbance above the threshold, gear-major then speed then order.
    pub disturbances: Vec<Disturbance>,
    /// Per gear, the speed bands free of in-band disturbances.
    pub free_bands: Vec<FreeBand>,
}

impl SearchPattern {
    /// The make-up of mode `mode` (from 1) in `gear`.
    pub fn mode(&self, gear: Option<usize>, mode: usize) -> Option<&ModeMakeup> {
        self.modes.iter().find(|(g, _)| *g == gear)?.1.iter().find(|m| m.mode == mode)
    }

    /// The disturbances of `gear`, by speed then order.
    pub fn in_gear(&self, gear: Option<usize>) -> impl Iterator<Item = &Disturbance> {
        self.disturbances.iter().filter(move |d| d.gear == gear)
    }

    /// The disturbances of `gear` that the sensor shows inside `band_hz` (inclusive), the
    /// strongest first.
    pub fn peaks_in(&self, gear: Option<usize>, band_hz: (f64, f64)) -> Vec<&Disturbance> {
        let mut hits: Vec<&Disturbance> = self
            .in_gear(gear)
            .filter(|d| d.sensor_frequency_hz >= band_hz.0 && d.sensor_frequency_hz <= band_hz.1)
            .collect();
        hits.sort_by(|a, b| b.max_amplitude_rad_s().total_cmp(&a.max_amplitude_rad_s()));
        hits
    }

    /// The free speed bands of `gear`.
    pub fn free_bands_in(&self, gear: Option<usize>) -> impl Iterator<Item = &FreeBand> {
        self.free_bands.iter().filter(move |b| b.gear == gear)
    }

    /// The map of `gear` as the sensor sees it: per searched speed and per frequency bin of
    /// width `bin_hz` from 0 to the sensor's Nyquist frequency, the largest sensor-seen
    /// amplitude of any wheel and order in that bin (`None`: nothing above the threshold).
    pub fn heat_map(&self, gear: Option<usize>, bin_hz: f64) -> HeatMap {
        let nyquist = self.options.sensor.sample_rate_hz() / 2.0;
        let bins = (nyquist / bin_hz).floor() as usize + 1;
        let frequencies_hz: Vec<f64> = (0..bins).map(|j| j as f64 * bin_hz).collect();
        let mut cells = vec![vec![None; bins]; self.speeds_rpm.len()];
        for d in self.in_gear(gear) {
            let i = self.speeds_rpm.partition_point(|&r| r < d.speed_rpm);
            let j = ((d.sensor_frequency_hz / bin_hz).round() as usize).min(bins - 1);
            let a = d.max_amplitude_rad_s();
            let cell: &mut Option<f64> = &mut cells[i][j];
            *cell = Some(cell.map_or(a, |v| v.max(a)));
        }
        HeatMap { speeds_rpm: self.speeds_rpm.clone(), frequencies_hz, cells }
    }
}

/// A search pattern binned for a colour map: [`SearchPattern::heat_map`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct HeatMap {
    /// Row coordinates: engine speed \[rpm\].
    pub speeds_rpm: Vec<f64>,
    /// Column coordinates: bin centres in the sensor's spectrum \[Hz\].
    pub frequencies_hz: Vec<f64>,
    /// `cells[speed][bin]`: the largest sensor-seen amplitude \[rad/s\] in the bin.
    pub cells: Vec<Vec<Option<f64>>>,
}

fn top(names: &[String], shares: Vec<f64>) -> Vec<(String, f64)> {
    let mut pairs: Vec<(String, f64)> = names.iter().cloned().zip(shares).collect();
    pairs.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    pairs.truncate(3);
    pairs
}

/// The elastic modes of `driveline` in `gear` with their make-up.
pub fn mode_makeup(driveline: &Driveline, gear: Option<usize>) -> Result<Vec<ModeMakeup>> {
    let asm = driveline.assemble(gear)?;
    let modes = modal::Modes::undamped(&asm)?;
    Ok((0..modes.len())
        .filter(|&i| modes.dominant_spring(i).is_some())
        .enumerate()
        .map(|(k, i)| ModeMakeup {
            mode: k + 1,
            frequency_hz: modes.frequency_hz(i),
            bodies: top(modes.body_names(), modes.kinetic_energy_shares(i)),
            springs: top(modes.spring_names(), modes.strain_energy_shares(i)),
        })
        .collect())
}

impl Car {
    /// Expected disturbances over `gears` × `speeds_rpm` with the engine at `load`: per
    /// operating point the orders whose sensor-seen amplitude reaches the threshold, with
    /// their frequency at the wheel and after the sensor, the nearest mode and its make-up,
    /// the tyre-band and resonance flags; and per gear the speed bands free of in-band
    /// disturbances. Runs as a parallel sweep; deterministic.
    pub fn search_pattern(
        &self,
        gears: &[Option<usize>],
        speeds_rpm: &[f64],
        load: &Load,
        options: &SearchOptions,
    ) -> Result<SearchPattern> {
        Ok(self.search_pattern_with_states(gears, speeds_rpm, load, options)?.0)
    }

    /// [`Car::search_pattern`] and the steady states behind it (gear-major, as
    /// [`Car::sweep`]): every engine order's amplitude at every point, above the threshold or
    /// not, for studies that need both (a tolerance study's amplitude percentiles). The states
    /// hold the wheels only: [`crate::SteadyState::angles`] is empty
    /// ([`crate::SteadyOptions::body_angles`] off).
    pub fn search_pattern_with_states(
        &self,
        gears: &[Option<usize>],
        speeds_rpm: &[f64],
        load: &Load,
        options: &SearchOptions,
    ) -> Result<(SearchPattern, Vec<SteadyState>)> {
        let (lo, hi) = options.band_hz;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi) {
            return Err(Error::Parameter { field: "band_hz", value: hi, expected: "a band LO:HI with 0 ≤ LO < HI" });
        }
        if !(options.threshold_rad_s.is_finite() && options.threshold_rad_s >= 0.0) {
            return Err(Error::Parameter {
                field: "threshold_rad_s",
                value: options.threshold_rad_s,
                expected: "a non-negative amplitude",
            });
        }
        let modes = gears.iter().map(|&g| Ok((g, mode_makeup(self.driveline(), g)?))).collect::<Result<Vec<_>>>()?;
        let states = self.sweep(
            gears,
            speeds_rpm,
            load,
            SteadyOptions { max_order: options.max_order, body_angles: false, ..SteadyOptions::default() },
        )?;
        let fs = options.sensor.sample_rate_hz();
        let mut disturbances = Vec::new();
        let mut free_bands = Vec::new();
        let pitch_sigma = self.driveline().topology().sources.as_ref().and_then(|s| s.tooth_pitch_error_rms_rad);
        for (g, (gear, gear_modes)) in modes.iter().enumerate() {
            let solver = crate::SteadyStateSolver::new(self, *gear, SteadyOptions::default())?;
            let mut free_start: Option<f64> = None;
            let mut last_free = f64::NAN;
            for (r, &rpm) in speeds_rpm.iter().enumerate() {
                let ss = &states[g * speeds_rpm.len() + r];
                let mut disturbed = false;
                // The engine's orders below the threshold at every wheel are dropped before any
                // allocation (most of them: a tolerance study runs this per variant).
                let mut lines: Vec<Line> = ss
                    .orders
                    .iter()
                    .enumerate()
                    .filter(|&(k, _)| {
                        let largest = ss.wheels.iter().map(|w| w.speed[k].norm_sqr()).fold(0.0, f64::max);
                        let seen = largest.sqrt() * options.sensor.averaging_gain(ss.frequencies_hz[k]);
                        seen > 0.0 && seen >= options.threshold_rad_s * (1.0 - BELOW_THRESHOLD_MARGIN)
                    })
                    .map(|(k, &order)| {
                        let amplitudes = ss.wheels.iter().map(|w| w.speed[k].norm()).collect();
                        (ENGINE_SOURCE.to_owned(), order, ss.frequencies_hz[k], amplitudes)
                    })
                    .collect();
                lines.extend(source_lines(&solver, rpm, &options.sources)?);
                if let Some(sigma) = pitch_sigma.filter(|_| options.sources.contains(&SourceKind::ToothPitch)) {
                    let teeth = options.sensor.teeth();
                    let crank = units::rpm_to_rad_per_s(rpm);
                    let wheel = ss.wheels[0].mean_speed_rad_s;
                    for k in 1..=teeth / 2 {
                        let amplitudes = ss
                            .wheels
                            .iter()
                            .map(|w| tooth_pitch_amplitude(sigma, teeth, w.mean_speed_rad_s, k))
                            .collect();
                        let omega = k as f64 * wheel;
                        lines.push((format!("tooth_pitch {k}"), omega / crank, omega / (2.0 * PI), amplitudes));
                    }
                }
                for (source, order, f, wheel_amplitudes) in lines {
                    let gain = options.sensor.averaging_gain(f);
                    let amplitudes: Vec<(String, f64)> =
                        ss.wheels.iter().zip(&wheel_amplitudes).map(|(w, a)| (w.name.clone(), a * gain)).collect();
                    let max = amplitudes.iter().map(|a| a.1).fold(0.0, f64::max);
                    if max < options.threshold_rad_s || max == 0.0 {
                        continue;
                    }
                    let seen = spectral::alias_frequency_hz(f, fs);
                    let nearest = gear_modes
                        .iter()
                        .min_by(|a, b| (a.frequency_hz - f).abs().total_cmp(&(b.frequency_hz - f).abs()))
                        .expect("a driveline has elastic modes");
                    let in_band = seen >= lo && seen <= hi;
                    disturbed |= in_band;
                    disturbances.push(Disturbance {
                        gear: *gear,
                        speed_rpm: rpm,
                        source,
                        order,
                        frequency_hz: f,
                        sensor_frequency_hz: seen,
                        sensor_gain: gain,
                        amplitudes_rad_s: amplitudes,
                        nearest_mode: nearest.mode,
                        in_band,
                        resonance: (nearest.frequency_hz - f).abs()
                            <= RESONANCE_RELATIVE_DISTANCE * nearest.frequency_hz,
                    });
                }
                if disturbed {
                    if let Some(start) = free_start.take() {
                        free_bands.push(FreeBand { gear: *gear, from_rpm: start, to_rpm: last_free });
                    }
                } else {
                    free_start.get_or_insert(rpm);
                    last_free = rpm;
                }
            }
            if let Some(start) = free_start {
                free_bands.push(FreeBand { gear: *gear, from_rpm: start, to_rpm: last_free });
            }
        }
        let pattern = SearchPattern {
            options: options.clone(),
            gears: gears.to_vec(),
            speeds_rpm: speeds_rpm.to_vec(),
            modes,
            disturbances,
            free_bands,
        };
        Ok((pattern, states))
    }
}

/// The relative margin below the threshold within which an engine order is kept for the
/// exact test (`√(re² + im²)` may differ from the reported `hypot` by an ulp; numerical
/// choice, far above that).
const BELOW_THRESHOLD_MARGIN: f64 = 1e-9;

/// One line of the pattern before the sensor: source, order, frequency \[Hz\] and the
/// amplitude at each wheel \[rad/s\].
type Line = (String, f64, f64, Vec<f64>);

/// The driveline sources' lines at `rpm`, tyre non-uniformity summed over the exciting tyres
/// as a root sum of squares (independent phases: the expected amplitude).
fn source_lines(solver: &crate::SteadyStateSolver<'_>, rpm: f64, kinds: &[SourceKind]) -> Result<Vec<Line>> {
    let mut out: Vec<Line> = Vec::new();
    for line in solver.source_lines(rpm, kinds)? {
        let label = match line.exciting_wheel {
            // `nonuniformity 1 rear_left` → `nonuniformity 1`: one line per order.
            Some(_) => line.label.rsplit_once(' ').map_or(line.label.clone(), |(head, _)| head.to_owned()),
            None => line.label.clone(),
        };
        let squares: Vec<f64> = line.speed.iter().map(|v| v.norm_sqr()).collect();
        match out.iter_mut().find(|(l, ..)| *l == label) {
            Some((.., sum)) => sum.iter_mut().zip(&squares).for_each(|(s, q)| *s += q),
            None => out.push((label, line.engine_order, line.frequency_hz, squares)),
        }
    }
    for (.., sum) in &mut out {
        sum.iter_mut().for_each(|s| *s = s.sqrt());
    }
    Ok(out)
}
