//! `wheelspeed torque ENGINE [--rpm R] [--load L] [--cylinders S] [--json] [--csv F] [--svg F]`

use crate::args::EngineArgs;
use crate::engines::{self, CYCLE_SAMPLES};
use crate::render::{self, Files, Report};
use anyhow::Result;
use engine::{CylinderState, Engine};
use serde::Serialize;
use std::path::PathBuf;

/// Engine crank torque over the cycle and its engine-order amplitudes.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    engine: EngineArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the torque per cylinder and in total (0.5° steps) as CSV to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also write the torque and order-spectrum plot as SVG to this file.
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// Highest engine order listed by `torque` (24 half orders).
pub const MAX_LISTED_ORDER: f64 = 12.0;

/// Orders below this fraction of the strongest are printed as 0 in the table: they are
/// rounding level (e.g. the half orders of identical cylinders; numerical choice, far above
/// the harmonics' rounding and far below any physical order).
pub const ROUNDING_LEVEL_RELATIVE: f64 = 1e-9;

/// One engine order.
#[derive(Serialize)]
pub struct OrderAmplitude {
    order: f64,
    amplitude_nm: f64,
    frequency_hz: f64,
}

/// The engine torque over one cycle.
#[derive(Serialize)]
pub struct Torque {
    #[serde(flatten)]
    engine: engines::EngineSummary,
    firing_order: Vec<usize>,
    cylinder_states: Vec<&'static str>,
    mean_torque_nm: f64,
    min_torque_nm: f64,
    max_torque_nm: f64,
    peak_to_peak_nm: f64,
    order_amplitudes_nm: Vec<OrderAmplitude>,
    order_convention: &'static str,
    #[serde(skip)]
    title: String,
}

fn state_letters(e: &Engine) -> String {
    e.states()
        .iter()
        .map(|s| match s {
            CylinderState::Firing => 'F',
            CylinderState::Misfire => 'M',
            CylinderState::Deactivated => 'D',
        })
        .collect()
}

impl Args {
    /// Computes the torque cycle and writes the files asked for.
    pub fn run(&self) -> Result<Torque> {
        let loaded = engines::prepare(&self.engine)?;
        let e = &loaded.engine;
        let rpm = self.engine.rpm;
        let grid = crank::CycleGrid::new(CYCLE_SAMPLES);
        let cycle = e.torque_cycle(&grid, rpm);
        let harmonics = e.torque_harmonics(&grid);
        let omega = units::rpm_to_rad_per_s(rpm);
        let orders: Vec<OrderAmplitude> = harmonics
            .order_amplitudes((2.0 * MAX_LISTED_ORDER) as usize, omega)
            .into_iter()
            .map(|(order, amplitude_nm)| OrderAmplitude {
                order,
                amplitude_nm,
                frequency_hz: crank::engine_order_frequency_hz(rpm, 2.0 * order),
            })
            .collect();
        let total = cycle.total();
        let max = total.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = total.iter().copied().fold(f64::INFINITY, f64::min);
        // The exact cycle mean (phase-wise quadrature of ∮ p dV); the grid mean agrees to ~1e-6.
        let mean = e.mean_torque_nm();
        let title = format!("{} — {}, cylinders {}", e.spec().name, engines::operating_label(e, rpm), state_letters(e));
        let mut files = Files::default();
        files.add(self.csv.as_deref(), || {
            let header: Vec<String> = ["crank_angle_deg".to_owned(), "engine_torque_nm".to_owned()]
                .into_iter()
                .chain((1..=e.cylinder_count()).map(|c| format!("cylinder_{c}_nm")))
                .collect();
            render::csv(
                &header,
                cycle.angles().iter().enumerate().map(|(i, &phi)| {
                    let cycle = &cycle;
                    [phi.to_degrees(), total[i]]
                        .into_iter()
                        .chain((1..=e.cylinder_count()).map(move |c| cycle.cylinder(c)[i]))
                        .map(|v| v.to_string())
                }),
            )
        })?;
        files.add(self.svg.as_deref(), || {
            let angles: Vec<f64> = cycle.angles().iter().map(|a| a.to_degrees()).collect();
            let cylinders: Vec<(String, Vec<f64>)> = (1..=e.cylinder_count())
                .map(|c| (format!("cylinder {c} ({})", e.states()[c - 1].name()), cycle.cylinder(c).to_vec()))
                .collect();
            let lines: Vec<(f64, f64, f64)> =
                orders.iter().map(|o| (o.order, o.amplitude_nm, o.frequency_hz)).collect();
            Ok(figures::torque_svg(&figures::TorqueFigure {
                title: &title,
                angles_deg: &angles,
                total,
                cylinders: &cylinders,
                mean,
                orders: &lines,
            })?
            .into_bytes())
        })?;
        files.persist()?;
        Ok(Torque {
            engine: engines::EngineSummary::of(e, rpm),
            firing_order: e.firing_order().to_vec(),
            cylinder_states: e.states().iter().map(|s| s.name()).collect(),
            mean_torque_nm: mean,
            min_torque_nm: min,
            max_torque_nm: max,
            peak_to_peak_nm: max - min,
            order_amplitudes_nm: orders,
            order_convention: "engine order = multiple of crank speed; half orders are the 4-stroke cycle's harmonics",
            title,
        })
    }
}

impl Report for Torque {
    fn text(&self) -> Result<String> {
        let strongest = self.order_amplitudes_nm.iter().map(|o| o.amplitude_nm).fold(0.0, f64::max);
        use render::Align::Right;
        let table = render::table(
            &["order", "f [Hz]", "amplitude [N m]"],
            &[Right, Right, Right],
            self.order_amplitudes_nm.iter().map(|o| {
                let shown = if o.amplitude_nm < ROUNDING_LEVEL_RELATIVE * strongest { 0.0 } else { o.amplitude_nm };
                [format!("{:.1}", o.order), format!("{:.2}", o.frequency_hz), format!("{shown:.3}")]
            }),
        );
        Ok(format!(
            "{}\nfiring order {:?}\n\n  mean torque        {:8.2} N m\n  min / max          {:8.2} / {:.2} N m\n  \
             peak to peak       {:8.2} N m\n\n{table}",
            self.title,
            self.firing_order,
            self.mean_torque_nm,
            self.min_torque_nm,
            self.max_torque_nm,
            self.peak_to_peak_nm
        ))
    }
}
