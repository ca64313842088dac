//! `wheelspeed`: engine- and driveline-related disturbances on car wheel speed.
//!
//! The command line is an edge of the workspace: it reads files, resolves bundled presets
//! and prints tables or JSON; every number comes from the library crates.

mod commands;
mod vehicle;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "wheelspeed", version, about = "Engine and driveline disturbances on car wheel speed")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the bundled vehicle presets.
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
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Presets => commands::presets(),
        Command::Modes { vehicle, gear, json } => commands::modes(&vehicle, gear, json),
        Command::Sensitivity { vehicle, mode, change, gear, json } => {
            commands::sensitivity(&vehicle, mode, &change, gear, json)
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
