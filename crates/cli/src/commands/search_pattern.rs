//! `wheelspeed search-pattern VEHICLE …`: what an indirect tyre-pressure monitor must expect
//! from the engine and driveline.

use crate::args::{self, CarArgs, GearRange, SensorArgs, SpeedGrid};
use crate::car::{self, Gears};
use crate::render::{self, Files, NamedValues, Report};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::PathBuf;
use wheelspeed::{ModeMakeup, SearchOptions};

/// Where engine and driveline disturbances show in the sensor's spectrum, per speed and
/// gear, what they come from, and the speed bands free of them (tyre-pressure monitoring).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    car: CarArgs,
    /// Engine speeds FROM:TO:STEP in rpm.
    #[arg(long, default_value = "800:5000:25", value_parser = args::speed_grid)]
    rpm: SpeedGrid,
    /// Gears G or G1-G2 (default: every gear; `--gear G` alone means that one).
    #[arg(long, value_parser = args::gear_range)]
    gears: Option<GearRange>,
    /// The tyre band LO:HI in Hz, in the sensor's spectrum (default assumed 30:60).
    #[arg(long, default_value = "30:60", value_parser = args::band)]
    band: (f64, f64),
    /// Smallest sensor-seen amplitude reported, in rad/s.
    #[arg(long, default_value_t = wheelspeed::DEFAULT_THRESHOLD_RAD_S)]
    threshold: f64,
    /// Highest engine order.
    #[arg(long, default_value_t = wheelspeed::DEFAULT_MAX_ORDER)]
    orders: f64,
    /// Driveline sources searched beside the engine's orders, where the vehicle's RON has a
    /// `sources` section: cardan, gear_mesh, nonuniformity, tooth_pitch (comma separated;
    /// `none` for the engine's orders alone).
    #[arg(long, value_delimiter = ',', default_value = "cardan,gear_mesh,nonuniformity,tooth_pitch",
          value_parser = args::driveline_source)]
    sources: Vec<Option<wheelspeed::SourceKind>>,
    #[command(flatten)]
    sensor: SensorArgs,
    /// Print one JSON object instead of a summary.
    #[arg(long)]
    pub json: bool,
    /// Write every disturbance with its source as CSV to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
}

/// Modes listed per gear in the JSON: those below this frequency \[Hz\] (numerical choice:
/// every engine order of the bundled cars up to 12 × 5000 rpm lies below it).
pub const LISTED_MODES_BELOW_HZ: f64 = 1000.0;

/// Strongest in-band disturbances listed per gear in the text.
const TEXT_STRONGEST: usize = 5;

/// The `gear` key of a gear (`"none"` without a gearbox).
fn gear_key(g: Option<usize>) -> String {
    g.map_or("none".to_owned(), |g| g.to_string())
}

/// A body's share of kinetic energy.
#[derive(Serialize)]
pub struct BodyShare {
    name: String,
    kinetic_energy_share: f64,
}

/// A spring's share of strain energy.
#[derive(Serialize)]
pub struct ElementShare {
    name: String,
    strain_energy_share: f64,
}

/// What a mode is made of.
#[derive(Clone)]
pub struct Makeup {
    mode: usize,
    frequency_hz: f64,
    bodies: Vec<(String, f64)>,
    elements: Vec<(String, f64)>,
}

impl Makeup {
    fn of(m: &ModeMakeup) -> Self {
        Self { mode: m.mode, frequency_hz: m.frequency_hz, bodies: m.bodies.clone(), elements: m.springs.clone() }
    }

    /// `46.0 Hz: k6 60 %, … | J12 40 %, …`
    fn text(&self) -> String {
        let part = |v: &[(String, f64)]| {
            v.iter().map(|(n, s)| format!("{n} {:.0} %", 100.0 * s)).collect::<Vec<_>>().join(", ")
        };
        format!("{:.1} Hz: {} | {}", self.frequency_hz, part(&self.elements), part(&self.bodies))
    }
}

/// The JSON form of [`Makeup`]: shares as named objects.
#[derive(Serialize)]
struct MakeupJson {
    mode: usize,
    frequency_hz: f64,
    bodies: Vec<BodyShare>,
    elements: Vec<ElementShare>,
}

impl Makeup {
    fn json(&self) -> MakeupJson {
        MakeupJson {
            mode: self.mode,
            frequency_hz: self.frequency_hz,
            bodies: self.bodies.iter().map(|(n, s)| BodyShare { name: n.clone(), kinetic_energy_share: *s }).collect(),
            elements: self
                .elements
                .iter()
                .map(|(n, s)| ElementShare { name: n.clone(), strain_energy_share: *s })
                .collect(),
        }
    }
}

/// One disturbance.
#[derive(Serialize)]
pub struct Disturbance {
    gear: Option<usize>,
    speed_rpm: f64,
    source: String,
    order: f64,
    frequency_hz: f64,
    sensor_frequency_hz: f64,
    sensor_gain: f64,
    amplitude_rad_s: NamedValues<f64>,
    in_band: bool,
    resonance: bool,
    #[serde(serialize_with = "makeup_json")]
    mode: Makeup,
}

fn makeup_json<S: serde::Serializer>(m: &Makeup, s: S) -> std::result::Result<S::Ok, S::Error> {
    m.json().serialize(s)
}

fn makeups_json<S: serde::Serializer>(modes: &NamedValues<Vec<Makeup>>, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.collect_map(modes.0.iter().map(|(g, list)| (g, list.iter().map(Makeup::json).collect::<Vec<_>>())))
}

/// The options the search ran with.
#[derive(Serialize)]
pub struct Options {
    band_hz: [f64; 2],
    threshold_rad_s: f64,
    max_order: f64,
    sensor_sample_rate_hz: f64,
    sensor_teeth: usize,
    speeds_rpm: [f64; 2],
    speed_count: usize,
    gears: Vec<String>,
    amplitude: &'static str,
}

/// The search pattern.
#[derive(Serialize)]
pub struct SearchPattern {
    vehicle: String,
    engine: String,
    options: Options,
    #[serde(serialize_with = "makeups_json")]
    modes: NamedValues<Vec<Makeup>>,
    disturbances: Vec<Disturbance>,
    free_bands: Vec<wheelspeed::FreeBand>,
    /// Per gear: its label for the text.
    #[serde(skip)]
    labels: Vec<(Option<usize>, String)>,
}

impl Args {
    /// Runs the search and writes the CSV if asked.
    pub fn run(&self) -> Result<SearchPattern> {
        let l = car::load(&self.car, Gears::Many)?;
        // `--gear G` alone means that one gear.
        let range = self.gears.or(self.car.gear.map(|g| GearRange(g, g)));
        let gears = GearRange::resolve(range, l.vehicle.line.gear_count())?;
        let options = SearchOptions {
            band_hz: self.band,
            threshold_rad_s: self.threshold,
            max_order: self.orders,
            sensor: self.sensor.ring()?,
            sources: self.sources.iter().flatten().copied().collect(),
        };
        let p =
            l.car.search_pattern(&gears, &self.rpm.0, &l.load, &options).with_context(|| l.vehicle.origin.clone())?;
        let makeup = |g: Option<usize>, m: usize| Makeup::of(p.mode(g, m).expect("mode of its gear"));
        let wheels: Vec<String> = l.car.wheels().iter().map(|(n, _)| n.clone()).collect();
        let disturbances: Vec<Disturbance> = p
            .disturbances
            .iter()
            .map(|d| Disturbance {
                gear: d.gear,
                speed_rpm: d.speed_rpm,
                source: d.source.clone(),
                order: d.order,
                frequency_hz: d.frequency_hz,
                sensor_frequency_hz: d.sensor_frequency_hz,
                sensor_gain: d.sensor_gain,
                amplitude_rad_s: NamedValues(d.amplitudes_rad_s.clone()),
                in_band: d.in_band,
                resonance: d.resonance,
                mode: makeup(d.gear, d.nearest_mode),
            })
            .collect();
        let mut files = Files::default();
        files.add(self.csv.as_deref(), || {
            let header: Vec<String> =
                ["gear", "speed_rpm", "source", "order", "frequency_hz", "sensor_frequency_hz", "sensor_gain"]
                    .map(String::from)
                    .into_iter()
                    .chain(wheels.iter().map(|w| format!("{w}_seen_rad_s")))
                    .chain(
                        ["in_band", "resonance", "nearest_mode", "mode_frequency_hz", "mode_makeup"].map(String::from),
                    )
                    .collect();
            render::csv(
                &header,
                disturbances.iter().map(|d| {
                    let numbers = [d.order, d.frequency_hz, d.sensor_frequency_hz, d.sensor_gain];
                    [gear_key(d.gear), d.speed_rpm.to_string(), d.source.clone()]
                        .into_iter()
                        .chain(numbers.map(|v| v.to_string()))
                        .chain(d.amplitude_rad_s.0.iter().map(|(_, a)| a.to_string()))
                        .chain([
                            d.in_band.to_string(),
                            d.resonance.to_string(),
                            d.mode.mode.to_string(),
                            d.mode.frequency_hz.to_string(),
                            d.mode.text(),
                        ])
                        .collect::<Vec<_>>()
                }),
            )
        })?;
        files.persist()?;
        let speeds = &self.rpm.0;
        Ok(SearchPattern {
            vehicle: l.vehicle.line.topology().name.clone(),
            engine: l.car.engine().spec().name.clone(),
            options: Options {
                band_hz: [self.band.0, self.band.1],
                threshold_rad_s: self.threshold,
                max_order: self.orders,
                sensor_sample_rate_hz: options.sensor.sample_rate_hz(),
                sensor_teeth: options.sensor.teeth(),
                speeds_rpm: [speeds[0], *speeds.last().expect("a grid has a speed")],
                speed_count: speeds.len(),
                gears: gears.iter().map(|g| gear_key(*g)).collect(),
                amplitude: "sensor-seen wheel-speed amplitude: steady-state amplitude × the sensor's averaging gain",
            },
            modes: p
                .modes
                .iter()
                .map(|(g, ms)| {
                    let listed = ms.iter().filter(|m| m.frequency_hz < LISTED_MODES_BELOW_HZ).map(Makeup::of).collect();
                    (gear_key(*g), listed)
                })
                .collect(),
            disturbances,
            free_bands: p.free_bands.clone(),
            labels: gears.iter().map(|&g| (g, l.vehicle.short_gear_label(g))).collect(),
        })
    }
}

impl Report for SearchPattern {
    fn text(&self) -> Result<String> {
        let o = &self.options;
        let mut out = format!(
            "{} + {}: {} speeds × {} gears; tyre band {}–{} Hz; threshold {} rad/s (sensor-seen); sensor {} teeth at \
             {} Hz\n\n",
            self.vehicle,
            self.engine,
            o.speed_count,
            self.labels.len(),
            o.band_hz[0],
            o.band_hz[1],
            o.threshold_rad_s,
            o.sensor_teeth,
            o.sensor_sample_rate_hz
        );
        for (g, label) in &self.labels {
            let here: Vec<&Disturbance> = self.disturbances.iter().filter(|d| d.gear == *g).collect();
            let mut strongest: Vec<&&Disturbance> = here.iter().filter(|d| d.in_band).collect();
            let bands: Vec<String> = self
                .free_bands
                .iter()
                .filter(|b| b.gear == *g)
                .map(|b| format!("{:.0}–{:.0}", b.from_rpm, b.to_rpm))
                .collect();
            out += &format!(
                "{label}: {} disturbances above threshold, {} in the tyre band\n",
                here.len(),
                strongest.len()
            );
            out += &format!(
                "  free speed bands [rpm]: {}\n",
                if bands.is_empty() { "none".to_owned() } else { bands.join(", ") }
            );
            let max = |d: &Disturbance| d.amplitude_rad_s.0.iter().map(|a| a.1).fold(0.0, f64::max);
            strongest.sort_by(|a, b| max(b).total_cmp(&max(a)));
            for d in strongest.iter().take(TEXT_STRONGEST) {
                out += &format!(
                    "  {:>6.0} rpm  {:<18} {:>6.1} Hz → seen {:>5.1} Hz  {:.2e} rad/s{}  near mode {} ({})\n",
                    d.speed_rpm,
                    if d.source == wheelspeed::ENGINE_SOURCE { format!("order {}", d.order) } else { d.source.clone() },
                    d.frequency_hz,
                    d.sensor_frequency_hz,
                    max(d),
                    if d.resonance { "  RESONANCE" } else { "" },
                    d.mode.mode,
                    d.mode.text()
                );
            }
        }
        out += "\nAll disturbances with their sources: --csv FILE or --json.\n";
        Ok(out)
    }
}
