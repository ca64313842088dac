//! `wheelspeed`: engine- and driveline-related disturbances on car wheel speed.
//!
//! The command line is an edge of the workspace: it reads files, resolves bundled presets
//! and prints tables or JSON; every number comes from the library crates.

mod commands;
mod engine_commands;
mod engines;
mod output;
mod plot;
mod vehicle;

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "wheelspeed", version, about = "Engine and driveline disturbances on car wheel speed")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the bundled vehicle and engine presets.
    Presets,
    /// Natural frequencies, damping and where each mode lives.
    Modes {
        /// A bundled preset name (see `wheelspeed presets`) or the path of a RON driveline file.
        vehicle: String,
        /// Gear (1 = first) for a driveline with a gearbox.
        #[arg(long)]
        gear: Option<usize>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// How every inertia and stiffness moves one natural frequency (thesis Fig. 6.8).
    Sensitivity {
        /// A bundled preset name or the path of a RON driveline file.
        vehicle: String,
        /// The mode to study, counted from 1 in ascending frequency.
        #[arg(long)]
        mode: usize,
        /// The one-at-a-time relative change, in percent (`-20%` or `-20`).
        #[arg(long, default_value = "-20%", allow_hyphen_values = true)]
        change: String,
        /// Gear (1 = first) for a driveline with a gearbox.
        #[arg(long)]
        gear: Option<usize>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// One cylinder's pressure over the cycle (Eriksson–Andersson model) and the cycle figures.
    Pressure {
        #[command(flatten)]
        engine: EngineOptions,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Also write the trace (0.5° steps) as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Also write the pressure plot, phases marked, as SVG to this file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Engine crank torque over the cycle and its engine-order amplitudes.
    Torque {
        #[command(flatten)]
        engine: EngineOptions,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Also write the torque per cylinder and in total (0.5° steps) as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Also write the torque and order-spectrum plot as SVG to this file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
}

#[derive(Args)]
struct EngineOptions {
    /// A bundled engine preset name (see `wheelspeed presets`) or the path of a RON engine file.
    engine: String,
    /// Engine speed in rpm (the pressure model does not depend on it; the reciprocating inertia,
    /// the order frequencies and a road load do).
    #[arg(long, default_value_t = engines::DEFAULT_SPEED_RPM)]
    rpm: f64,
    /// Load: `0.8bar` or `80kPa` (intake pressure), `50Nm` (target mean torque, met by the
    /// intake pressure of a petrol engine or λ of a diesel), `lambda=1.6`, `road:4.1` (road
    /// load of a mid-size car through overall ratio 4.1), or `preset` (default).
    #[arg(long, allow_hyphen_values = true)]
    load: Option<String>,
    /// State per cylinder, cylinder 1 first: F firing, M misfire, D deactivated (e.g. FFMF).
    #[arg(long)]
    cylinders: Option<String>,
}

impl EngineOptions {
    fn args(&self) -> engine_commands::EngineArgs<'_> {
        engine_commands::EngineArgs {
            engine: &self.engine,
            rpm: self.rpm,
            load: self.load.as_deref(),
            cylinders: self.cylinders.as_deref(),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Presets => commands::presets(),
        Command::Modes { vehicle, gear, json } => commands::modes(&vehicle, gear, json),
        Command::Sensitivity { vehicle, mode, change, gear, json } => {
            commands::sensitivity(&vehicle, mode, &change, gear, json)
        }
        Command::Pressure { engine, json, csv, svg } => {
            engine_commands::pressure(&engine.args(), json, &output::Outputs::new(csv, svg))
        }
        Command::Torque { engine, json, csv, svg } => {
            engine_commands::torque(&engine.args(), json, &output::Outputs::new(csv, svg))
        }
    };
    match result {
        Ok(text) => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
