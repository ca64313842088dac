//! `wheelspeed spectrum VEHICLE --rpm R [--gear G] …`

use crate::args::{self, CarArgs, SensorArgs};
use crate::car::{self, Gears};
use crate::engines::OperatingPoint;
use crate::render::{self, Align, Files, NamedValues, Report};
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::PathBuf;
use wheelspeed::SteadyOptions;

/// Steady-state wheel-speed amplitude per engine order for each wheel.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    car: CarArgs,
    /// Engine speed in rpm.
    #[arg(long, value_parser = args::rpm)]
    rpm: f64,
    /// Wheels to list, comma separated (default: all outputs of the driveline).
    #[arg(long, value_delimiter = ',')]
    wheels: Vec<String>,
    /// Highest engine order (half orders included).
    #[arg(long, default_value_t = wheelspeed::DEFAULT_MAX_ORDER)]
    orders: f64,
    /// Add the linearised tyre slip damping c = C_x r0²/v at each wheel.
    #[arg(long)]
    slip_damping: bool,
    #[command(flatten)]
    sensor: SensorArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the amplitudes as CSV to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also write the order spectrum (log scale, sensor Nyquist marked) as SVG.
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// One order at one wheel.
#[derive(Serialize)]
pub struct OrderLine {
    order: f64,
    frequency_hz: f64,
    amplitude_rad_s: f64,
    phase_deg: f64,
    sensor_frequency_hz: f64,
    sensor_gain: f64,
}

/// A wheel's mean motion.
#[derive(Serialize)]
pub struct WheelMeans {
    mean_speed_rad_s: f64,
    mean_torque_nm: Option<f64>,
    static_twist_rad: Option<f64>,
}

/// The tone ring.
#[derive(Serialize)]
pub struct Sensor {
    pub teeth: usize,
    pub sample_rate_hz: f64,
}

/// The order spectrum of the chosen wheels.
#[derive(Serialize)]
pub struct Spectrum {
    vehicle: String,
    engine: String,
    speed_rpm: f64,
    gear: Option<usize>,
    gear_description: String,
    load: OperatingPoint,
    mean_torque_nm: f64,
    tyre_slip_damping: bool,
    sensor: Sensor,
    wheels: NamedValues<Vec<OrderLine>>,
    wheel_means: NamedValues<WheelMeans>,
    convention: &'static str,
    #[serde(skip)]
    title: String,
    #[serde(skip)]
    load_label: String,
}

impl Args {
    /// Solves the steady state and writes the files asked for.
    pub fn run(&self) -> Result<Spectrum> {
        let l = car::load(&self.car, Gears::One)?;
        let ring = self.sensor.ring()?;
        let all: Vec<&str> = l.car.wheels().iter().map(|(n, _)| n.as_str()).collect();
        if let Some(w) = self.wheels.iter().find(|w| !all.contains(&w.trim())) {
            bail!("--wheels: no wheel `{w}`; this car has {}", all.join(", "));
        }
        let options =
            SteadyOptions { max_order: self.orders, tyre_slip_damping: self.slip_damping, ..SteadyOptions::default() };
        let (gear, rpm) = (self.car.gear, self.rpm);
        let ss = l.car.steady_state(gear, rpm, &l.load, options).with_context(|| l.origins())?;
        let op = ss.operating_point.context("the steady state carries its operating point")?;
        let engine = l.car.engine().spec().name.clone();
        let chosen: Vec<&wheelspeed::WheelState> = ss
            .wheels
            .iter()
            .filter(|w| self.wheels.is_empty() || self.wheels.iter().any(|c| c.trim() == w.name))
            .collect();
        let fs = ring.sample_rate_hz();
        let line = |w: &wheelspeed::WheelState, k: usize| {
            let f = ss.frequencies_hz[k];
            OrderLine {
                order: ss.orders[k],
                frequency_hz: f,
                amplitude_rad_s: w.speed[k].norm(),
                phase_deg: w.speed[k].arg().to_degrees(),
                sensor_frequency_hz: spectral::alias_frequency_hz(f, fs),
                sensor_gain: ring.averaging_gain(f),
            }
        };
        let wheels: NamedValues<Vec<OrderLine>> =
            chosen.iter().map(|w| (w.name.clone(), (0..ss.orders.len()).map(|k| line(w, k)).collect())).collect();
        let title = format!(
            "{} + {} — {rpm} rpm, {}, mean torque {:.1} N m",
            l.vehicle.line.topology().name,
            engine,
            l.vehicle.short_gear_label(gear),
            ss.mean_torque_nm
        );
        let mut files = Files::default();
        files.add(self.csv.as_deref(), || {
            let header: Vec<String> = ["order", "frequency_hz", "sensor_frequency_hz", "sensor_gain"]
                .map(String::from)
                .into_iter()
                .chain(chosen.iter().map(|w| format!("{}_amplitude_rad_s", w.name)))
                .collect();
            render::csv(
                &header,
                (0..ss.orders.len()).map(|k| {
                    let first = &wheels.0[0].1[k];
                    [first.order, first.frequency_hz, first.sensor_frequency_hz, first.sensor_gain]
                        .into_iter()
                        .chain(wheels.0.iter().map(move |(_, lines)| lines[k].amplitude_rad_s))
                        .map(|v| v.to_string())
                }),
            )
        })?;
        files.add(self.svg.as_deref(), || {
            let series: Vec<figures::Curve> = wheels
                .0
                .iter()
                .map(|(n, lines)| (n.clone(), lines.iter().map(|o| (o.frequency_hz, o.amplitude_rad_s)).collect()))
                .collect();
            Ok(figures::order_spectrum_svg(&title, &series, fs / 2.0)?.into_bytes())
        })?;
        files.persist()?;
        Ok(Spectrum {
            vehicle: l.vehicle.line.topology().name.clone(),
            engine,
            speed_rpm: rpm,
            gear,
            gear_description: l.vehicle.gear_label(gear),
            load: OperatingPoint::from(op),
            mean_torque_nm: ss.mean_torque_nm,
            tyre_slip_damping: self.slip_damping,
            sensor: Sensor { teeth: ring.teeth(), sample_rate_hz: fs },
            wheel_means: chosen
                .iter()
                .map(|w| {
                    let means = WheelMeans {
                        mean_speed_rad_s: w.mean_speed_rad_s,
                        mean_torque_nm: w.mean_torque_nm,
                        static_twist_rad: w.static_angle_rad,
                    };
                    (w.name.clone(), means)
                })
                .collect(),
            wheels,
            convention: "amplitude of the real wheel's speed deviation per engine order (steady state, linear model); \
                         sensor_frequency_hz is where the order shows after sampling at sample_rate_hz, sensor_gain \
                         the ideal one-interval averaging",
            title,
            load_label: format!(
                "load: p_im {:.3} bar, λ {:.3}; sensor {} teeth at {} Hz",
                units::pa_to_bar(op.intake_pressure_pa),
                op.lambda,
                ring.teeth(),
                fs
            ),
        })
    }
}

/// `rear_left` → `RL`, for column headers.
fn initials(name: &str) -> String {
    name.split('_').map(|p| p.chars().next().unwrap_or('?').to_ascii_uppercase()).collect()
}

impl Report for Spectrum {
    fn text(&self) -> Result<String> {
        let header: Vec<String> = ["order", "f [Hz]", "seen [Hz]"]
            .map(String::from)
            .into_iter()
            .chain(self.wheels.0.iter().map(|(n, _)| format!("{} [rad/s]", initials(n))))
            .collect();
        let header: Vec<&str> = header.iter().map(String::as_str).collect();
        let orders = self.wheels.0.first().map_or(0, |(_, lines)| lines.len());
        let rows = (0..orders).map(|k| {
            let first = &self.wheels.0[0].1[k];
            [
                format!("{:.1}", first.order),
                format!("{:.2}", first.frequency_hz),
                format!("{:.2}", first.sensor_frequency_hz),
            ]
            .into_iter()
            .chain(self.wheels.0.iter().map(|(_, lines)| format!("{:.3e}", lines[k].amplitude_rad_s)))
            .collect::<Vec<_>>()
        });
        let table = render::table(&header, &vec![Align::Right; header.len()], rows);
        let fs = self.sensor.sample_rate_hz;
        let means: String = self
            .wheel_means
            .0
            .iter()
            .map(|(n, m)| {
                format!(
                    "{n}: mean speed {:.2} rad/s, mean torque {}\n",
                    m.mean_speed_rad_s,
                    m.mean_torque_nm.map_or("—".to_owned(), |t| format!("{t:.1} N m"))
                )
            })
            .collect();
        Ok(format!(
            "{}\n{}\n\n{table}\n'seen' is where the order appears in the {fs} Hz sensor signal (aliased above {} Hz).\n{means}",
            self.title,
            self.load_label,
            fs / 2.0
        ))
    }
}
