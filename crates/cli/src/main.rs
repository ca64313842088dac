//! `wheelspeed`: engine- and driveline-related disturbances on car wheel speed.
//!
//! The command line is an edge of the workspace: it reads files, resolves bundled presets
//! and prints tables or JSON; every number comes from the library crates.

mod commands;
mod engine_commands;
mod engines;
mod output;
mod response_commands;
mod tpms_commands;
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

/// `--modes K` or `--modes all`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeCount {
    /// Every mode.
    All,
    /// The lowest this many.
    Lowest(usize),
}

fn parse_mode_count(text: &str) -> Result<ModeCount, String> {
    if text.eq_ignore_ascii_case("all") {
        return Ok(ModeCount::All);
    }
    match text.parse::<usize>() {
        Ok(k) if k >= 1 => Ok(ModeCount::Lowest(k)),
        _ => Err(format!("`{text}` is neither a number of modes (1, 2, …) nor `all`")),
    }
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
        /// How many modes, from the lowest: a number or `all` (default: all up to 500 bodies,
        /// the lowest 30 above).
        #[arg(long, value_parser = parse_mode_count)]
        modes: Option<ModeCount>,
        /// Only the modes below this natural frequency [Hz].
        #[arg(long, conflicts_with = "modes", allow_negative_numbers = true)]
        max_frequency: Option<f64>,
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
        /// Which parameters to vary: `elements` (every inertia and stiffness on its own) or a
        /// set the driveline defines, e.g. `thesis` (J1…J14, k1…k15 and x, the front branch
        /// following them as in the thesis's Table 4.2).
        #[arg(long, default_value = driveline::ELEMENT_SET)]
        parameter_set: String,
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
    /// Steady-state wheel-speed amplitude per engine order for each wheel.
    Spectrum {
        #[command(flatten)]
        car: CarOptions,
        /// Engine speed in rpm.
        #[arg(long)]
        rpm: f64,
        /// Wheels to list, comma separated (default: all outputs of the driveline).
        #[arg(long)]
        wheels: Option<String>,
        /// Highest engine order (half orders included).
        #[arg(long, default_value_t = wheelspeed::DEFAULT_MAX_ORDER)]
        orders: f64,
        /// Add the linearised tyre slip damping c = C_x r0²/v at each wheel.
        #[arg(long)]
        slip_damping: bool,
        #[command(flatten)]
        sensor: SensorOptions,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Also write the amplitudes as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Also write the order spectrum (log scale, sensor Nyquist marked) as SVG.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Time simulation at constant speed or over a run-up, optionally through the sensor.
    Simulate {
        #[command(flatten)]
        car: CarOptions,
        /// Constant engine speed in rpm.
        #[arg(long)]
        rpm: Option<f64>,
        /// Linear run-up FROM_RPM:TO_RPM:SECONDS (then constant).
        #[arg(long)]
        ramp: Option<String>,
        /// Simulated time in seconds.
        #[arg(long, default_value_t = 2.0)]
        duration: f64,
        /// Integration step in seconds (Newmark average acceleration).
        #[arg(long, default_value_t = 2e-5)]
        step: f64,
        /// Start: rest, static (twisted by the mean torque) or steady (on the steady-state orbit).
        #[arg(long, default_value = "steady")]
        start: String,
        /// Report the wheel speeds as the tone-ring sensor does (at --sample-rate).
        #[arg(long)]
        sensor: bool,
        #[command(flatten)]
        sensor_options: SensorOptions,
        /// Also compute the Welch PSD of each wheel speed (Hann, 50 % overlap, constant detrend).
        #[arg(long)]
        psd: bool,
        /// Welch segment length in seconds.
        #[arg(long, default_value_t = 1.0)]
        segment: f64,
        /// Print one JSON object instead of a summary.
        #[arg(long)]
        json: bool,
        /// Write the time series as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Write the time series (and PSD) plot as SVG to this file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Natural frequencies per gear against engine-order lines, with the crossings.
    Campbell {
        /// A bundled preset name or the path of a RON driveline file.
        vehicle: String,
        /// Engine speed range FROM:TO in rpm.
        #[arg(long, default_value = "800:5000")]
        rpm: String,
        /// Only this gear (default: every gear of the gearbox).
        #[arg(long)]
        gear: Option<usize>,
        /// Highest engine order.
        #[arg(long, default_value_t = wheelspeed::DEFAULT_MAX_ORDER)]
        orders: f64,
        #[command(flatten)]
        sensor: SensorOptions,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Also write the diagram as SVG to this file.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Where engine and driveline disturbances show in the sensor's spectrum, per speed and
    /// gear, what they come from, and the speed bands free of them (tyre-pressure monitoring).
    SearchPattern {
        #[command(flatten)]
        car: CarOptions,
        /// Engine speeds FROM:TO:STEP in rpm.
        #[arg(long, default_value = "800:5000:25")]
        rpm: String,
        /// Gears G or G1-G2 (default: every gear).
        #[arg(long)]
        gears: Option<String>,
        /// The tyre band LO:HI in Hz, in the sensor's spectrum (default assumed 30:60).
        #[arg(long, default_value = "30:60")]
        band: String,
        /// Smallest sensor-seen amplitude reported, in rad/s.
        #[arg(long, default_value_t = wheelspeed::DEFAULT_THRESHOLD_RAD_S)]
        threshold: f64,
        /// Highest engine order.
        #[arg(long, default_value_t = wheelspeed::DEFAULT_MAX_ORDER)]
        orders: f64,
        #[command(flatten)]
        sensor: SensorOptions,
        /// Print one JSON object instead of a summary.
        #[arg(long)]
        json: bool,
        /// Write every disturbance with its source as CSV to this file.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// One self-contained HTML report of a vehicle (inline SVG, opens offline).
    Report {
        #[command(flatten)]
        car: CarOptions,
        #[command(flatten)]
        sensor: SensorOptions,
        /// Folder for `<vehicle>-report.html`.
        #[arg(long, default_value = ".")]
        out: PathBuf,
    },
}

#[derive(Args)]
struct CarOptions {
    /// A bundled vehicle preset (see `wheelspeed presets`) or the path of a RON driveline file.
    vehicle: String,
    /// Gear (1 = first) for a driveline with a gearbox.
    #[arg(long)]
    gear: Option<usize>,
    /// Engine preset or RON file (default: the one the vehicle names).
    #[arg(long)]
    engine: Option<String>,
    /// Load: `0.8bar`, `50Nm`, `lambda=1.6`, `road` (this car's road load in the chosen gear),
    /// `road:RATIO`, or `preset` (default).
    #[arg(long, allow_hyphen_values = true)]
    load: Option<String>,
    /// State per cylinder, cylinder 1 first: F firing, M misfire, D deactivated (e.g. FFMF);
    /// or the active set as numbers (e.g. 1,4,6,7: the others deactivated).
    #[arg(long)]
    cylinders: Option<String>,
}

impl CarOptions {
    /// For commands that sweep the gears themselves.
    fn args_all_gears(&self) -> response_commands::CarArgs<'_> {
        response_commands::CarArgs { require_gear: false, ..self.args() }
    }

    fn args(&self) -> response_commands::CarArgs<'_> {
        response_commands::CarArgs {
            vehicle: &self.vehicle,
            engine: self.engine.as_deref(),
            gear: self.gear,
            load: self.load.as_deref(),
            cylinders: self.cylinders.as_deref(),
            require_gear: true,
        }
    }
}

#[derive(Args)]
struct SensorOptions {
    /// Teeth of the wheel-speed sensor's tone ring.
    #[arg(long, default_value_t = spectral::DEFAULT_TEETH)]
    teeth: usize,
    /// Rate at which the ECU reports wheel speed, in Hz (alias --fs).
    #[arg(long, alias = "fs", default_value_t = spectral::DEFAULT_SAMPLE_RATE_HZ)]
    sample_rate: f64,
}

impl SensorOptions {
    fn args(&self) -> response_commands::SensorArgs {
        response_commands::SensorArgs { teeth: self.teeth, sample_rate_hz: self.sample_rate }
    }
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
        Command::Modes { vehicle, gear, modes, max_frequency, json } => {
            commands::modes(&vehicle, gear, modes, max_frequency, json)
        }
        Command::Sensitivity { vehicle, mode, change, gear, parameter_set, json } => {
            commands::sensitivity(&vehicle, mode, &change, gear, &parameter_set, json)
        }
        Command::Pressure { engine, json, csv, svg } => {
            engine_commands::pressure(&engine.args(), json, &output::Outputs::new(csv, svg))
        }
        Command::Torque { engine, json, csv, svg } => {
            engine_commands::torque(&engine.args(), json, &output::Outputs::new(csv, svg))
        }
        Command::Spectrum { car, rpm, wheels, orders, slip_damping, sensor, json, csv, svg } => {
            let spec =
                response_commands::SpectrumArgs { rpm, wheels: wheels.as_deref(), max_order: orders, slip_damping };
            response_commands::spectrum(&car.args(), &spec, &sensor.args(), json, &output::Outputs::new(csv, svg))
        }
        Command::Simulate {
            car,
            rpm,
            ramp,
            duration,
            step,
            start,
            sensor,
            sensor_options,
            psd,
            segment,
            json,
            csv,
            svg,
        } => response_commands::simulate(
            &car.args(),
            &response_commands::SimulateArgs {
                rpm,
                ramp: ramp.as_deref(),
                duration_s: duration,
                step_s: step,
                start: &start,
                sensor,
                psd,
                segment_s: segment,
            },
            &sensor_options.args(),
            json,
            &output::Outputs::new(csv, svg),
        ),
        Command::SearchPattern { car, rpm, gears, band, threshold, orders, sensor, json, csv } => {
            // `--gear G` alone means that one gear.
            let gears = gears.or(car.gear.map(|g| g.to_string()));
            let s = tpms_commands::SearchArgs {
                rpm: &rpm,
                gears: gears.as_deref(),
                band: &band,
                threshold,
                max_order: orders,
            };
            tpms_commands::search_pattern(
                &car.args_all_gears(),
                &s,
                &sensor.args(),
                json,
                &output::Outputs::new(csv, None),
            )
        }
        Command::Report { car, sensor, out } => tpms_commands::report(&car.args_all_gears(), &sensor.args(), &out),
        Command::Campbell { vehicle, rpm, gear, orders, sensor, json, svg } => response_commands::campbell(
            &vehicle,
            &rpm,
            gear,
            orders,
            &sensor.args(),
            json,
            &output::Outputs::new(None, svg),
        ),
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
