//! `wheelspeed sensitivity VEHICLE --mode K [--change -20%] [--gear N] [--parameter-set S] [--json]`

use crate::args;
use crate::render::{self, Align, Report};
use crate::vehicle;
use anyhow::{Result, anyhow};
use serde::Serialize;

/// How every inertia and stiffness moves one natural frequency (thesis Fig. 6.8).
#[derive(clap::Args)]
pub struct Args {
    /// A bundled preset name or the path of a RON driveline file.
    vehicle: String,
    /// The mode to study, counted from 1 in ascending frequency.
    #[arg(long)]
    mode: usize,
    /// The one-at-a-time relative change, in percent (`-20%` or `-20`).
    #[arg(long, default_value = "-20%", allow_hyphen_values = true, value_parser = args::percent)]
    change: f64,
    /// Gear (1 = first) for a driveline with a gearbox.
    #[arg(long)]
    gear: Option<usize>,
    /// Which parameters to vary: `elements` (every inertia and stiffness on its own) or a
    /// set the driveline defines, e.g. `thesis` (J1…J14, k1…k15 and x, the front branch
    /// following them as in the thesis's Table 4.2).
    #[arg(long, default_value = driveline::ELEMENT_SET)]
    parameter_set: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// One parameter's effect.
#[derive(Serialize)]
pub struct Entry {
    parameter: String,
    kind: &'static str,
    value: f64,
    frequency_hz: f64,
    change_percent: f64,
    derivative_hz_per_unit: f64,
    elasticity: f64,
    mac: f64,
    moves: Vec<String>,
    /// For the table: what the parameter is.
    #[serde(skip)]
    role: String,
}

/// The ranked sensitivities of one mode.
#[derive(Serialize)]
pub struct Sensitivity {
    vehicle: String,
    gear: Option<usize>,
    gear_description: String,
    mode: usize,
    parameter_set: String,
    applied_change_percent: f64,
    base_frequency_hz: f64,
    entries: Vec<Entry>,
}

impl Args {
    /// Computes the sensitivities.
    pub fn run(&self) -> Result<Sensitivity> {
        let v = vehicle::load(&self.vehicle)?;
        v.assemble(self.gear)?; // the CLI's wording for gear errors
        let s = modal::sensitivity_in_set(&v.line, self.gear, self.mode, self.change, &self.parameter_set).map_err(
            |e| match e {
                modal::Error::Driveline(driveline::Error::UnknownParameterSet { name, known }) => {
                    anyhow!("{}: --parameter-set {name}: no such set; choose one of {}", v.origin, known.join(", "))
                }
                other => anyhow::Error::new(other).context(v.origin.clone()),
            },
        )?;
        let entries = s
            .entries
            .into_iter()
            .map(|e| Entry {
                role: v.role_of(&e.parameter).to_owned(),
                kind: e.kind.label(),
                value: e.value,
                frequency_hz: e.frequency_hz,
                change_percent: e.change_percent,
                derivative_hz_per_unit: e.derivative_hz_per_unit,
                elasticity: e.elasticity,
                mac: e.mac,
                moves: e.moves,
                parameter: e.parameter,
            })
            .collect();
        Ok(Sensitivity {
            vehicle: v.line.topology().name.clone(),
            gear: self.gear,
            gear_description: v.gear_label(self.gear),
            mode: s.mode,
            parameter_set: s.parameter_set,
            applied_change_percent: 100.0 * s.change,
            base_frequency_hz: s.base_frequency_hz,
            entries,
        })
    }
}

impl Report for Sensitivity {
    fn text(&self) -> Result<String> {
        let how = if self.parameter_set == driveline::ELEMENT_SET {
            format!(
                "each inertia and stiffness changed by {:+.1} % one at a time; modes tracked by MAC",
                self.applied_change_percent
            )
        } else {
            format!(
                "each parameter of the set `{}` changed by {:+.1} % one at a time, the values derived from it \
                 following (column `moves`); modes tracked by MAC",
                self.parameter_set, self.applied_change_percent
            )
        };
        let rows = self.entries.iter().enumerate().map(|(rank, e)| {
            let what = if e.moves.len() > 1 || e.moves.first() != Some(&e.parameter) {
                format!("moves {}; {}", e.moves.join(", "), e.role)
            } else {
                e.role.clone()
            };
            [
                (rank + 1).to_string(),
                e.parameter.clone(),
                e.kind.to_owned(),
                format!("{:.4e}", e.value),
                format!("{:.3}", e.frequency_hz),
                format!("{:+.3}", e.change_percent),
                format!("{:+.4}", e.elasticity),
                format!("{:.3}", e.mac),
                what,
            ]
        });
        use Align::{Left, Right};
        let table = render::table(
            &["rank", "parameter", "kind", "value", "f [Hz]", "Δf [%]", "elasticity", "MAC", "what"],
            &[Right, Left, Left, Right, Right, Right, Right, Right, Left],
            rows,
        );
        Ok(format!(
            "{} — mode {} at {:.3} Hz; {}\n{how}\n\n{table}\nelasticity = (p/f)·df/dp from the exact eigenvalue \
             derivative: % change of f per 1 % change of p.\n",
            self.vehicle, self.mode, self.base_frequency_hz, self.gear_description
        ))
    }
}
