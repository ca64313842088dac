//! `wheelspeed`: engine- and driveline-related disturbances on car wheel speed.
//!
//! The command line is an edge of the workspace: it reads files, resolves bundled presets,
//! and renders what the library crates compute. Each command is a module of [`commands`]
//! with its clap arguments and a report type; [`render`] turns a report into JSON (serde),
//! text (tables by comfy-table), CSV (csv crate) and HTML (minijinja), and writes files
//! atomically (tempfile).

mod args;
mod car;
mod commands;
mod engines;
mod render;
mod vehicle;

use clap::{Parser, Subcommand};
use commands::*;
use render::print;
use std::process::ExitCode;

/// mimalloc instead of the system allocator: the steady states of a sweep, a search pattern or a
/// tolerance study are millions of small vectors made and dropped on several threads.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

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
    Modes(modes::Args),
    /// How every inertia and stiffness moves one natural frequency (thesis Fig. 6.8).
    Sensitivity(sensitivity::Args),
    /// One cylinder's pressure over the cycle (Eriksson–Andersson model) and the cycle figures.
    Pressure(pressure::Args),
    /// Engine crank torque over the cycle and its engine-order amplitudes.
    Torque(torque::Args),
    /// Steady-state wheel-speed amplitude per engine order for each wheel.
    Spectrum(spectrum::Args),
    /// Time simulation at constant speed or over a run-up, optionally through the sensor.
    Simulate(simulate::Args),
    /// Natural frequencies per gear against engine-order lines, with the crossings.
    Campbell(campbell::Args),
    /// Where engine and driveline disturbances show in the sensor's spectrum, per speed and
    /// gear, what they come from, and the speed bands free of them (tyre-pressure monitoring).
    SearchPattern(search_pattern::Args),
    /// One self-contained HTML report of a vehicle (inline SVG, opens offline).
    Report(report::Args),
    /// Order analysis of a recorded wheel-speed log: amplitude per order against engine
    /// speed, the rpm × frequency map, the resonances in the run; with --vehicle beside the
    /// model's prediction.
    Orders(orders::Args),
    /// Fit chosen parameters of a vehicle to a recorded run (resonances or order tracks).
    Fit(fit::Args),
    /// Simulate a drive at a steady operating point and run the indirect tyre-pressure
    /// monitor on it: each tyre's resonance estimate, its bias, and pressure-loss detection.
    TpmsSim(tpms_sim::Args),
    /// Calibration tables an ECU can load: per gear × speed × engine order the frequency, its
    /// alias, the sensor gain, amplitude and phase per wheel, and the notch (CSV, JSON, C99).
    Calibration(calibration::Args),
    /// A tolerance study over many variants of a car (whole, or one shard of it): percentiles
    /// of the natural frequencies and amplitudes, the probability that each speed is free of
    /// tyre-band disturbances, the robust free bands, the parameters that drive the spread.
    Tolerance(tolerance::Args),
    /// Merge a tolerance study's shard files into exactly the summary the unsharded run prints.
    ToleranceMerge(tolerance::MergeArgs),
}

fn run(command: Command) -> anyhow::Result<String> {
    match command {
        Command::Presets => print(&presets::run()?, false),
        Command::Modes(a) => print(&a.run()?, a.json),
        Command::Sensitivity(a) => print(&a.run()?, a.json),
        Command::Pressure(a) => print(&a.run()?, a.json),
        Command::Torque(a) => print(&a.run()?, a.json),
        Command::Spectrum(a) => print(&a.run()?, a.json),
        Command::Simulate(a) => print(&a.run()?, a.json),
        Command::Campbell(a) => print(&a.run()?, a.json),
        Command::SearchPattern(a) => print(&a.run()?, a.json),
        Command::Report(a) => print(&a.run()?, false),
        Command::Orders(a) => print(&a.run()?, a.json),
        Command::Fit(a) => print(&a.run()?, a.json),
        Command::TpmsSim(a) => print(&a.run()?, a.json),
        Command::Calibration(a) => print(&a.run()?, false),
        Command::Tolerance(a) => print(&a.run()?, a.json),
        Command::ToleranceMerge(a) => print(&a.run()?, a.json),
    }
}

fn main() -> ExitCode {
    match run(Cli::parse().command) {
        Ok(text) => write_stdout(&text),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Writes a command's output. A reader that stops early (`wheelspeed … | head`) closes the
/// pipe: that ends the output quietly and successfully, as for any Unix filter (`print!`
/// panicked there); any other write error is reported.
fn write_stdout(text: &str) -> ExitCode {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: writing the output to stdout: {e}");
            ExitCode::from(2)
        }
    }
}
