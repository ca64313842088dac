//! `wheelspeed modes VEHICLE [--gear N] [--modes K|all | --max-frequency HZ] [--json]`

use crate::args::{self, ModeCount};
use crate::render::{self, Align, Report, SharedNames};
use crate::vehicle::{self, Vehicle};
use anyhow::{Context, Result};
use serde::Serialize;

/// Natural frequencies, damping and where each mode lives.
#[derive(clap::Args)]
pub struct Args {
    /// A bundled preset name (see `wheelspeed presets`) or the path of a RON driveline file.
    vehicle: String,
    /// Gear (1 = first) for a driveline with a gearbox.
    #[arg(long)]
    gear: Option<usize>,
    /// How many modes, from the lowest: a number or `all` (default: all up to 500 bodies,
    /// the lowest 30 above).
    #[arg(long, value_parser = args::mode_count)]
    modes: Option<ModeCount>,
    /// Only the modes below this natural frequency [Hz].
    #[arg(long, conflicts_with = "modes", value_parser = args::hertz, allow_negative_numbers = true)]
    max_frequency: Option<f64>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// A mode whose frequency may be off by more than this (relative) gets a warning: the tables
/// print four to six significant digits (numerical choice, a margin of ten below the last).
pub const ACCURACY_WARNING_RELATIVE: f64 = 1e-7;

/// Models up to this many bodies get every mode by default (numerical choice: the full
/// spectrum of such a tree takes well under a second).
pub const FULL_SPECTRUM_BODIES: usize = 500;

/// The modes shown by default for larger models (the lowest; `--modes all` for every one).
pub const DEFAULT_LARGE_MODEL_MODES: usize = 30;

/// One mode.
#[derive(Serialize)]
pub struct Mode {
    mode: usize,
    frequency_hz: f64,
    damped_frequency_hz: f64,
    damping_ratio: Option<f64>,
    frequency_relative_accuracy: f64,
    kinetic_energy_share: SharedNames<f64>,
    strain_energy_share: SharedNames<f64>,
    /// For the table: the body and the spring holding most energy, with their notes.
    #[serde(skip)]
    dominant: (String, String),
}

/// The modes of one driveline in one gear.
/// One wheel's tyre mode (a driveline with a tyre model).
#[derive(Serialize)]
pub struct TyreMode {
    wheel: String,
    /// The mode's number (from 1), as in `modes`.
    mode: usize,
    frequency_hz: f64,
    damping_ratio: Option<f64>,
    sidewall_energy_share: f64,
    pressure_bar: f64,
    /// ∂f/∂p of the tyre mode for this tyre's pressure [Hz/bar].
    hz_per_bar: f64,
    /// The tyre mode's drop for a 20 % loss of this tyre's pressure [Hz].
    loss_drop_hz: f64,
}

#[derive(Serialize)]
pub struct Modes {
    vehicle: String,
    description: String,
    gear: Option<usize>,
    gear_description: String,
    natural_frequencies_hz: Vec<f64>,
    modes: Vec<Mode>,
    /// With a tyre model: each wheel's tyre mode.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    tyres: Vec<TyreMode>,
    warnings: Vec<String>,
    #[serde(skip)]
    bodies: usize,
    #[serde(skip)]
    massless: usize,
}

/// One warning per mode whose frequency bound exceeds [`ACCURACY_WARNING_RELATIVE`].
fn accuracy_warnings(modes: &modal::Modes) -> Vec<String> {
    (0..modes.len())
        .filter(|&i| modes.relative_accuracy(i) > ACCURACY_WARNING_RELATIVE)
        .map(|i| {
            format!(
                "mode {} ({:.4} Hz) is accurate to only {:.1e} relative: the model is too badly scaled for the \
                 dense eigen route (a loop in the driveline with extreme inertias or stiffnesses)",
                i + 1,
                modes.frequency_hz(i),
                modes.relative_accuracy(i)
            )
        })
        .collect()
}

/// `name share % (role)` for the table.
fn labelled(v: &Vehicle, name: &str, share: f64) -> String {
    format!("{name} {:.0} % ({})", 100.0 * share, v.role_of(name))
}

impl Args {
    /// Computes the modes.
    pub fn run(&self) -> Result<Modes> {
        let v = vehicle::load(&self.vehicle)?;
        let asm = v.assemble(self.gear)?;
        let selection = match (self.modes, self.max_frequency) {
            (_, Some(f)) => modal::ModeSelection::BelowHz(f),
            (Some(ModeCount::All), None) => modal::ModeSelection::All,
            (Some(ModeCount::Lowest(k)), None) => modal::ModeSelection::Lowest(k),
            (None, None) if asm.len() <= FULL_SPECTRUM_BODIES => modal::ModeSelection::All,
            (None, None) => {
                eprintln!(
                    "note: {} has {} bodies: showing the lowest {DEFAULT_LARGE_MODEL_MODES} modes (--modes all for \
                     every one, --max-frequency HZ for a band)",
                    v.origin,
                    asm.len()
                );
                modal::ModeSelection::Lowest(DEFAULT_LARGE_MODEL_MODES)
            }
        };
        let modes = modal::Modes::selected(&asm, selection).with_context(|| v.origin.clone())?;
        let warnings = accuracy_warnings(&modes);
        for w in &warnings {
            eprintln!("warning: {}: {w}", v.origin);
        }
        let (body_names, spring_names) = (asm.shared_body_names(), asm.shared_spring_names());
        let shares = |names: &std::sync::Arc<[String]>, values: Vec<f64>| SharedNames { names: names.clone(), values };
        let list = (0..modes.len())
            .map(|i| {
                let m = modes.mode(i);
                let spring = m
                    .dominant_spring
                    .as_ref()
                    .map_or("— (rigid-body mode)".to_owned(), |(s, share)| labelled(&v, s, *share));
                Mode {
                    mode: i + 1,
                    frequency_hz: m.frequency_hz,
                    damped_frequency_hz: m.damped.frequency_hz,
                    damping_ratio: m.damped.damping_ratio,
                    frequency_relative_accuracy: m.relative_accuracy,
                    kinetic_energy_share: shares(&body_names, modes.kinetic_energy_shares(i)),
                    strain_energy_share: shares(&spring_names, modes.strain_energy_shares(i)),
                    dominant: (labelled(&v, &m.dominant_body.0, m.dominant_body.1), spring),
                }
            })
            .collect();
        let tyres = modal::tyre_modes(&v.line, self.gear)
            .with_context(|| v.origin.clone())?
            .into_iter()
            .map(|m| TyreMode {
                wheel: m.wheel,
                mode: m.mode + 1,
                frequency_hz: m.frequency_hz,
                damping_ratio: m.damping_ratio,
                sidewall_energy_share: m.sidewall_energy_share,
                pressure_bar: m.pressure_bar,
                hz_per_bar: m.hz_per_bar,
                loss_drop_hz: m.loss_drop_hz,
            })
            .collect();
        let t = v.line.topology();
        Ok(Modes {
            vehicle: t.name.clone(),
            description: t.description.clone(),
            gear: self.gear,
            gear_description: v.gear_label(self.gear),
            natural_frequencies_hz: modes.frequencies_hz(),
            modes: list,
            tyres,
            warnings,
            bodies: asm.len(),
            massless: asm.inertias().iter().filter(|&&j| j == 0.0).count(),
        })
    }
}

/// Width of the "most energy" columns (numerical choice: two fit an 80-column terminal with
/// the numbers).
const NOTE_COLUMN_WIDTH: usize = 40;

impl Report for Modes {
    fn text(&self) -> Result<String> {
        let condensed = if self.massless > 0 {
            format!(" ({} massless, condensed: {} modes)", self.massless, self.modes.len())
        } else {
            String::new()
        };
        let rows = self.modes.iter().map(|m| {
            [
                m.mode.to_string(),
                format!("{:.3}", m.frequency_hz),
                format!("{:.3}", m.damped_frequency_hz),
                m.damping_ratio.map_or("—".to_owned(), |z| format!("{:.2}", 100.0 * z)),
                render::truncate(&m.dominant.0, NOTE_COLUMN_WIDTH),
                render::truncate(&m.dominant.1, NOTE_COLUMN_WIDTH),
            ]
        });
        let table = render::table(
            &["mode", "f_n [Hz]", "f_d [Hz]", "ζ [%]", "most kinetic energy", "most strain energy"],
            &[Align::Right, Align::Right, Align::Right, Align::Right, Align::Left, Align::Left],
            rows,
        );
        let mut out = format!(
            "{} — {} bodies{condensed}; {}\n{}\n\n{table}",
            self.vehicle, self.bodies, self.gear_description, self.description
        );
        if !self.tyres.is_empty() {
            out += "\ntyre modes (per wheel: the mode its tyre's own resonance lies nearest, split off by ±0.01 bar; ∂f/∂p of that tyre's pressure):\n";
            out += &render::table(
                &["wheel", "mode", "f_n [Hz]", "ζ [%]", "sidewall share", "p [bar]", "∂f/∂p [Hz/bar]", "−20 % p [Hz]"],
                &[&[Align::Left][..], &[Align::Right; 7]].concat(),
                self.tyres.iter().map(|t| {
                    [
                        t.wheel.clone(),
                        t.mode.to_string(),
                        format!("{:.3}", t.frequency_hz),
                        t.damping_ratio.map_or("—".to_owned(), |z| format!("{:.2}", 100.0 * z)),
                        format!("{:.0} %", 100.0 * t.sidewall_energy_share),
                        format!("{:.2}", t.pressure_bar),
                        format!("{:.3}", t.hz_per_bar),
                        format!("{:.3}", -t.loss_drop_hz),
                    ]
                }),
            );
        }
        Ok(out)
    }
}
