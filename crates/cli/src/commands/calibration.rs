//! `wheelspeed calibration <VEHICLE> --rpm A:B:STEP --gears G1-G2 [--orders …] --format
//! csv|json|c-header --out FILE`: per gear × engine speed × engine order the order's
//! frequency, its alias at the sensor rate, the sensor's gain, the amplitude and phase per
//! wheel as the sensor reports them, and the notch biquad at the alias — a table an ECU can
//! load. `--sources cardan,gear_mesh` appends the vehicle's Cardan joints and gear meshes as
//! further lines (the driveline sources whose phase is tied to the crank).

use crate::args::{self, CarArgs, GearRange, SensorArgs, SpeedGrid};
use crate::car::{self, Gears};
use crate::render::{Files, Report};
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::PathBuf;

/// Output formats.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// One row per gear × speed × order.
    Csv,
    /// The arrays, `[gear][rpm][order]` (and `[wheel]`).
    Json,
    /// A C99 header of `const` arrays.
    CHeader,
}

/// Calibration tables for an ECU: where each engine order shows, how strongly, its notch.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    car: CarArgs,
    /// Engine speeds FROM:TO:STEP in rpm.
    #[arg(long, value_parser = args::speed_grid)]
    rpm: SpeedGrid,
    /// Gears G or G1-G2 (default: every gear).
    #[arg(long, value_parser = args::gear_range)]
    gears: Option<GearRange>,
    /// Engine orders, comma separated (multiples of 0.5).
    #[arg(long, value_delimiter = ',', default_values_t = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0])]
    orders: Vec<f64>,
    /// Driveline sources appended as lines after the orders: cardan, gear_mesh (comma
    /// separated; default none).
    #[arg(long, value_delimiter = ',', default_value = "none", value_parser = args::driveline_source)]
    sources: Vec<Option<wheelspeed::SourceKind>>,
    /// The file's format.
    #[arg(long, value_enum)]
    format: Format,
    /// Where to write the table (written whole or not at all).
    #[arg(long)]
    out: PathBuf,
    /// Prefix of the C header's names.
    #[arg(long, default_value = "WS_")]
    prefix: String,
    #[command(flatten)]
    sensor: SensorArgs,
}

/// What was written.
#[derive(Serialize)]
pub struct Written {
    out: PathBuf,
    vehicle: String,
    cells: usize,
    format: String,
}

/// The JSON form of the table.
#[derive(Serialize)]
struct Table<'a> {
    vehicle: &'a str,
    load: String,
    sample_rate_hz: f64,
    notch_q: f64,
    gears: &'a [usize],
    rpm: &'a [f64],
    orders: &'a [f64],
    /// The driveline sources' lines, after the orders on the third axis.
    sources: &'a [String],
    wheels: &'a [String],
    wheel_frequency_hz: &'a [Vec<Vec<f64>>],
    sensor_frequency_hz: &'a [Vec<Vec<f64>>],
    sensor_gain: &'a [Vec<Vec<f64>>],
    /// `[b0, b1, b2, a1, a2]`.
    notch: &'a [Vec<Vec<[f64; 5]>>],
    amplitude_rad_s: &'a [Vec<Vec<Vec<f64>>>],
    phase_rad: &'a [Vec<Vec<Vec<f64>>>],
}

fn csv_bytes(t: &tpms::Calibration) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> =
        ["gear", "rpm", "source", "order", "wheel_frequency_hz", "sensor_frequency_hz", "sensor_gain", "notch_b0"]
            .map(String::from)
            .to_vec();
    header.extend(["notch_b1", "notch_b2", "notch_a1", "notch_a2"].map(String::from));
    for wheel in &t.wheels {
        header.push(format!("{wheel}_amplitude_rad_s"));
        header.push(format!("{wheel}_phase_rad"));
    }
    w.write_record(&header)?;
    for (g, &gear) in t.gears.iter().enumerate() {
        for (r, &rpm) in t.rpm.iter().enumerate() {
            let labels = t
                .orders
                .iter()
                .map(|o| ("engine".to_owned(), o.to_string()))
                .chain(t.sources.iter().map(|s| (s.clone(), String::new())));
            for (o, (source, order)) in labels.enumerate() {
                let mut row = vec![gear.to_string(), rpm.to_string(), source, order];
                for v in [t.wheel_frequency_hz[g][r][o], t.sensor_frequency_hz[g][r][o], t.sensor_gain[g][r][o]] {
                    row.push(v.to_string());
                }
                row.extend(t.notch[g][r][o].iter().map(f64::to_string));
                for k in 0..t.wheels.len() {
                    row.push(t.amplitude_rad_s[g][r][o][k].to_string());
                    row.push(t.phase_rad[g][r][o][k].to_string());
                }
                w.write_record(&row)?;
            }
        }
    }
    w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))
}

impl Args {
    pub fn run(&self) -> Result<Written> {
        let l = car::load(&self.car, Gears::Many)?;
        let range = self.gears.or(self.car.gear.map(|g| GearRange(g, g)));
        let gears = GearRange::resolve(range, l.vehicle.line.gear_count())?;
        let gears: Vec<usize> = gears.into_iter().flatten().collect();
        if gears.is_empty() {
            anyhow::bail!("{}: a calibration table is per gear: this driveline has no gearbox", l.vehicle.origin);
        }
        let ring = self.sensor.ring()?;
        let sources: Vec<wheelspeed::SourceKind> = self.sources.iter().flatten().copied().collect();
        let table = tpms::calibration(&l.car, &gears, &self.rpm.0, &self.orders, &sources, &l.load, &ring)
            .with_context(|| l.origins())?;
        if !self.prefix.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
            || self.prefix.starts_with(|c: char| c.is_ascii_digit())
        {
            anyhow::bail!("--prefix `{}` is not the start of a C identifier (letters, digits, _)", self.prefix);
        }
        let mut files = Files::default();
        files.add(Some(&self.out), || {
            Ok(match self.format {
                Format::Csv => csv_bytes(&table)?,
                Format::Json => serde_json::to_vec_pretty(&Table {
                    vehicle: &table.vehicle,
                    load: format!("{:?}", l.load),
                    sample_rate_hz: table.sample_rate_hz,
                    notch_q: table.notch_q,
                    gears: &table.gears,
                    rpm: &table.rpm,
                    orders: &table.orders,
                    sources: &table.sources,
                    wheels: &table.wheels,
                    wheel_frequency_hz: &table.wheel_frequency_hz,
                    sensor_frequency_hz: &table.sensor_frequency_hz,
                    sensor_gain: &table.sensor_gain,
                    notch: &table.notch,
                    amplitude_rad_s: &table.amplitude_rad_s,
                    phase_rad: &table.phase_rad,
                })?,
                Format::CHeader => table.to_c_header(&self.prefix).into_bytes(),
            })
        })?;
        files.persist()?;
        Ok(Written {
            out: self.out.clone(),
            vehicle: table.vehicle.clone(),
            cells: table.gears.len() * table.rpm.len() * (table.orders.len() + table.sources.len()),
            format: format!("{:?}", self.format),
        })
    }
}

impl Report for Written {
    fn text(&self) -> Result<String> {
        Ok(format!(
            "wrote {} ({}: {} gear × speed × line cells of {})\n",
            self.out.display(),
            self.format,
            self.cells,
            self.vehicle
        ))
    }
}
