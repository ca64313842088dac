//! `wheelspeed campbell VEHICLE --rpm A:B [--gear G] [--orders MAX] …`

use crate::args::{self, SensorArgs};
use crate::render::{self, Align, Files, Report};
use crate::vehicle;
use anyhow::{Context, Result};
use serde::Serialize;
use std::path::PathBuf;

/// Natural frequencies per gear against engine-order lines, with the crossings.
#[derive(clap::Args)]
pub struct Args {
    /// A bundled preset name or the path of a RON driveline file.
    vehicle: String,
    /// Engine speed range FROM:TO in rpm.
    #[arg(long, default_value = "800:5000", value_parser = args::rpm_range)]
    rpm: (f64, f64),
    /// Only this gear (default: every gear of the gearbox).
    #[arg(long)]
    gear: Option<usize>,
    /// Highest engine order.
    #[arg(long, default_value_t = wheelspeed::DEFAULT_MAX_ORDER)]
    orders: f64,
    #[command(flatten)]
    sensor: SensorArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the diagram as SVG to this file.
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// The modes of one gear.
#[derive(Serialize)]
pub struct Gear {
    gear: Option<usize>,
    gear_description: String,
    frequencies_hz: Vec<f64>,
    dominant_springs: Vec<String>,
}

/// The Campbell diagram.
#[derive(Serialize)]
pub struct Campbell {
    vehicle: String,
    speed_range_rpm: [f64; 2],
    max_order: f64,
    sensor_nyquist_hz: f64,
    gears: Vec<Gear>,
    crossings: Vec<wheelspeed::Crossing>,
    #[serde(skip)]
    title: String,
}

impl Args {
    /// Computes the diagram (it needs only the driveline) and writes the SVG if asked.
    pub fn run(&self) -> Result<Campbell> {
        let (lo, hi) = self.rpm;
        let v = vehicle::load(&self.vehicle)?;
        let ring = self.sensor.ring()?;
        let gears: Vec<Option<usize>> = match self.gear {
            Some(g) => {
                v.assemble(Some(g))?;
                vec![Some(g)]
            }
            None if v.line.gear_count() > 0 => (1..=v.line.gear_count()).map(Some).collect(),
            None => vec![None],
        };
        let c = wheelspeed::campbell(&v.line, &gears, lo, hi, self.orders).with_context(|| v.origin.clone())?;
        let nyquist = ring.sample_rate_hz() / 2.0;
        let title = format!("{} — Campbell diagram, engine orders 0.5…{}", v.line.topology().name, self.orders);
        let mut files = Files::default();
        files.add(self.svg.as_deref(), || {
            let gears = figure_gears(&c);
            let fig = figures::CampbellFigure {
                title: &title,
                speed_range_rpm: c.speed_range_rpm,
                max_order: c.max_order,
                gears: &gears,
                nyquist_hz: nyquist,
                aliases: gears.len() == 1,
            };
            Ok(figures::campbell_svg(&fig)?.into_bytes())
        })?;
        files.persist()?;
        Ok(Campbell {
            vehicle: v.line.topology().name.clone(),
            speed_range_rpm: [lo, hi],
            max_order: self.orders,
            sensor_nyquist_hz: nyquist,
            gears: c
                .gears
                .into_iter()
                .map(|g| Gear {
                    gear: g.gear,
                    gear_description: v.gear_label(g.gear),
                    frequencies_hz: g.frequencies_hz,
                    dominant_springs: g.dominant_springs,
                })
                .collect(),
            crossings: c.crossings,
            title,
        })
    }
}

/// The gears of a Campbell diagram as the figure draws them: one line colour per gear,
/// its crossings marked.
pub fn figure_gears(c: &wheelspeed::Campbell) -> Vec<figures::CampbellGear> {
    c.gears
        .iter()
        .map(|g| figures::CampbellGear {
            label: g.gear.map_or("modes".to_owned(), |n| format!("gear {n}")),
            frequencies_hz: g.frequencies_hz.clone(),
            crossings: c.crossings.iter().filter(|x| x.gear == g.gear).map(|x| (x.speed_rpm, x.frequency_hz)).collect(),
        })
        .collect()
}

impl Report for Campbell {
    fn text(&self) -> Result<String> {
        let [lo, hi] = self.speed_range_rpm;
        let nyquist = self.sensor_nyquist_hz;
        let gears: String = self
            .gears
            .iter()
            .map(|g| {
                let list: Vec<String> = g.frequencies_hz.iter().map(|f| format!("{f:.2}")).collect();
                format!("{}: {} Hz\n", g.gear_description, list.join(", "))
            })
            .collect();
        let rows = self.crossings.iter().map(|x| {
            let aliased = if x.frequency_hz > nyquist { "  (above the sensor's Nyquist: aliased)" } else { "" };
            [
                x.gear.map_or("—".into(), |g| g.to_string()),
                x.mode.to_string(),
                format!("{:.2}", x.frequency_hz),
                format!("{:.1}", x.order),
                format!("{:.0}", x.speed_rpm),
                format!("{}{aliased}", x.dominant_spring),
            ]
        });
        use Align::{Left, Right};
        let table = render::table(
            &["gear", "mode", "f [Hz]", "order", "rpm", "where"],
            &[Right, Right, Right, Right, Right, Left],
            rows,
        );
        Ok(format!("{}; {lo}…{hi} rpm; sensor Nyquist {nyquist} Hz\n\n{gears}\n{table}", self.title))
    }
}
