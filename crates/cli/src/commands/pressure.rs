//! `wheelspeed pressure ENGINE [--rpm R] [--load L] [--cylinders S] [--json] [--csv F] [--svg F]`

use crate::args::EngineArgs;
use crate::engines::{self, CYCLE_SAMPLES};
use crate::render::{self, Files, Report};
use anyhow::Result;
use engine::CylinderState;
use serde::Serialize;
use std::path::PathBuf;

/// One cylinder's pressure over the cycle (Eriksson–Andersson model) and the cycle figures.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    engine: EngineArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the trace (0.5° steps) as CSV to this file.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Also write the pressure plot, phases marked, as SVG to this file.
    #[arg(long)]
    svg: Option<PathBuf>,
}

/// A phase of the cycle.
#[derive(Serialize)]
pub struct Phase {
    phase: &'static str,
    start_deg: f64,
    end_deg: f64,
}

/// Cylinder 1's cycle.
#[derive(Serialize)]
pub struct Pressure {
    #[serde(flatten)]
    engine: engines::EngineSummary,
    cylinder: usize,
    cylinder_state: &'static str,
    peak_pressure_pa: f64,
    peak_angle_deg: f64,
    imep_pa: f64,
    mean_torque_nm: f64,
    t_ivc_k: f64,
    t_residual_k: f64,
    combustion_temperature_rise_k: f64,
    combustion_position_deg: f64,
    compression_ratio: f64,
    displacement_m3: f64,
    angle_convention: &'static str,
    phases: Vec<Phase>,
    #[serde(skip)]
    title: String,
    #[serde(skip)]
    description: String,
}

impl Args {
    /// Computes the cycle and writes the files asked for.
    pub fn run(&self) -> Result<Pressure> {
        let loaded = engines::prepare(&self.engine)?;
        let e = &loaded.engine;
        let c = e.cylinder(1);
        let (peak_pa, peak_theta) = c.peak();
        let phases: Vec<Phase> = c
            .phases()
            .iter()
            .map(|&(p, a, b)| Phase { phase: p.name(), start_deg: a.to_degrees(), end_deg: b.to_degrees() })
            .collect();
        let grid = crank::CycleGrid::new(CYCLE_SAMPLES);
        let title = format!(
            "{} — cylinder 1 ({}), {}",
            e.spec().name,
            c.inputs().state.name(),
            engines::operating_label(e, self.engine.rpm)
        );
        let mut files = Files::default();
        files.add(self.csv.as_deref(), || {
            let header = ["crank_angle_deg", "pressure_pa", "volume_m3", "burned_fraction", "phase"].map(String::from);
            let firing = c.inputs().state == CylinderState::Firing;
            render::csv(
                &header,
                grid.angles().iter().map(|&t| {
                    let x_b = if firing { c.wiebe().fraction(t) } else { 0.0 };
                    [t.to_degrees(), c.pressure(t), e.geometry().volume(t), x_b]
                        .map(|v| v.to_string())
                        .into_iter()
                        .chain([c.phase(t).name().to_owned()])
                }),
            )
        })?;
        files.add(self.svg.as_deref(), || {
            let motored = e.with_states(vec![CylinderState::Misfire; e.cylinder_count()])?;
            let to_bar = |p: f64| units::pa_to_bar(p);
            let trace: Vec<(f64, f64)> =
                grid.angles().iter().map(|&t| (t.to_degrees(), to_bar(c.pressure(t)))).collect();
            let m = motored.cylinder(1);
            let motored_trace: Vec<(f64, f64)> =
                grid.angles().iter().map(|&t| (t.to_degrees(), to_bar(m.pressure(t)))).collect();
            let marks: Vec<(&str, f64, f64)> = phases.iter().map(|p| (p.phase, p.start_deg, p.end_deg)).collect();
            Ok(figures::pressure_svg(&figures::PressureFigure {
                title: &title,
                trace: &trace,
                motored: &motored_trace,
                phases: &marks,
                peak: (peak_theta.to_degrees(), to_bar(peak_pa)),
            })?
            .into_bytes())
        })?;
        files.persist()?;
        Ok(Pressure {
            engine: engines::EngineSummary::of(e, self.engine.rpm),
            cylinder: 1,
            cylinder_state: c.inputs().state.name(),
            peak_pressure_pa: peak_pa,
            peak_angle_deg: peak_theta.to_degrees(),
            imep_pa: e.imep_pa(),
            mean_torque_nm: e.mean_torque_nm(),
            t_ivc_k: c.ivc_temperature_k(),
            t_residual_k: c.residual_temperature_k(),
            combustion_temperature_rise_k: c.combustion_temperature_rise_k(),
            combustion_position_deg: c.combustion_position().to_degrees(),
            compression_ratio: e.geometry().compression_ratio(),
            displacement_m3: e.displacement_m3(),
            angle_convention: "degrees from the cylinder's firing TDC, cycle [-360, 360)",
            phases,
            title,
            description: e.spec().description.clone(),
        })
    }
}

impl Report for Pressure {
    fn text(&self) -> Result<String> {
        let rows = [
            (
                "peak pressure",
                format!(
                    "{:.2} bar at {:+.1}° (from firing TDC)",
                    units::pa_to_bar(self.peak_pressure_pa),
                    self.peak_angle_deg
                ),
            ),
            ("IMEP (net)", format!("{:.3} bar", units::pa_to_bar(self.imep_pa))),
            ("mean torque (engine)", format!("{:.2} N m", self.mean_torque_nm)),
            ("T at IVC", format!("{:.1} K", self.t_ivc_k)),
            ("residual gas T_r", format!("{:.1} K", self.t_residual_k)),
            ("ΔT_comb", format!("{:.0} K", self.combustion_temperature_rise_k)),
            ("combustion position θ_c", format!("{:+.1}°", self.combustion_position_deg)),
            ("compression ratio", format!("{:.2}", self.compression_ratio)),
        ];
        use render::Align::{Left, Right};
        let figures = render::table(&[], &[Left, Left], rows.map(|(k, v)| [format!("  {k}"), v]));
        let phases = render::table(
            &[],
            &[Left, Right, Left, Right],
            self.phases.iter().map(|p| {
                [format!("    {}", p.phase), format!("{:+.1}°", p.start_deg), "…".into(), format!("{:+.1}°", p.end_deg)]
            }),
        );
        Ok(format!("{}\n{}\n\n{figures}\n  phases:\n{phases}", self.title, self.description))
    }
}
