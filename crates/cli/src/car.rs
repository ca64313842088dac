//! Resolving the car of a whole-car command: vehicle, engine (given or the vehicle's
//! default), cylinder states and load.

use crate::args::{CarArgs, LoadChoice};
use crate::engines;
use crate::vehicle::{self, Vehicle};
use anyhow::{Context, Result, bail};
use engine::Load;
use wheelspeed::Car;

/// A car resolved from the command line.
pub struct Loaded {
    pub vehicle: Vehicle,
    pub car: Car,
    pub load: Load,
    pub engine_origin: String,
}

impl Loaded {
    /// Where the car came from, for messages: `preset `a4-tdi-quattro` with preset `a4-2.0-tdi``.
    pub fn origins(&self) -> String {
        format!("{} with {}", self.vehicle.origin, self.engine_origin)
    }
}

/// Whether the command works in one gear (then a gearbox needs `--gear`) or sweeps them.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Gears {
    /// One gear: `--gear` is required when there is a gearbox.
    One,
    /// The command chooses the gears itself.
    Many,
}

/// Resolves the car `args` names.
pub fn load(args: &CarArgs, gears: Gears) -> Result<Loaded> {
    let vehicle = vehicle::load(&args.vehicle)?;
    let t = vehicle.line.topology();
    let engine_name = match (&args.engine, &t.vehicle) {
        (Some(e), _) => e.clone(),
        (None, Some(v)) => v.engine.clone(),
        (None, None) => {
            let names: Vec<&str> = engines::ENGINE_PRESETS.iter().map(|(n, _)| *n).collect();
            bail!(
                "{}: this driveline names no default engine: pass --engine ENGINE (bundled: {})",
                vehicle.origin,
                names.join(", ")
            );
        }
    };
    let mut loaded = engines::load(&engine_name)?;
    if let Some(spec) = &args.cylinders {
        let states = spec.states(loaded.engine.cylinder_count())?;
        loaded.engine = loaded.engine.with_states(states).with_context(|| loaded.origin.clone())?;
    }
    let car = Car::new(vehicle.line.clone(), loaded.engine).with_context(|| vehicle.origin.clone())?;
    if gears == Gears::One || args.gear.is_some() {
        vehicle.assemble(args.gear)?; // the CLI's wording for gear errors
    }
    let load = match &args.load {
        Some(LoadChoice::Road) => car.road(),
        // `road:RATIO` overrides the car's own ratio; plain `road` uses the gear's.
        Some(LoadChoice::Given(Load::Road { overall_ratio, .. })) => {
            Load::Road { road: car.road_load(), overall_ratio: *overall_ratio }
        }
        Some(LoadChoice::Given(other)) => *other,
        Some(LoadChoice::Preset) | None => Load::Preset,
    };
    Ok(Loaded { vehicle, car, load, engine_origin: loaded.origin })
}
