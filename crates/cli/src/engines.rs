//! Resolving an ENGINE argument and parsing `--load` and `--cylinders`.

use crate::vehicle::resolve;
use anyhow::{Context, Result, anyhow};
use engine::{Engine, Load};

/// The bundled engine presets, the files in `data/engines/`, embedded at compile time.
pub const ENGINE_PRESETS: &[(&str, &str)] = &[
    ("gm-family2-si", include_str!("../../../data/engines/gm-family2-si.ron")),
    ("gm-family2-si-rpm2", include_str!("../../../data/engines/gm-family2-si-rpm2.ron")),
    ("a4-2.0-tdi", include_str!("../../../data/engines/a4-2.0-tdi.ron")),
    ("a5-2.0-tfsi", include_str!("../../../data/engines/a5-2.0-tfsi.ron")),
];

/// Default engine speed of the engine commands \[rpm\]: the 1750 rpm of the thesis's Fig. 6.5.
pub const DEFAULT_SPEED_RPM: f64 = 1750.0;

/// Samples per cycle of the printed traces and the harmonics: 0.5°.
pub const CYCLE_SAMPLES: usize = 1440;

/// A loaded engine and where it came from (for messages).
pub struct LoadedEngine {
    pub engine: Engine,
    pub origin: String,
}

/// Loads a bundled engine by name, or else a RON engine file by path.
pub fn load(arg: &str) -> Result<LoadedEngine> {
    let (text, origin) = resolve(arg, ENGINE_PRESETS, "engine")?;
    let engine = Engine::from_ron_str(&text).map_err(|e| match e {
        engine::Error::Ron { line, column, message } => anyhow!("{origin}:{line}:{column}: {message}"),
        other => anyhow!("{origin}: {other}"),
    })?;
    Ok(LoadedEngine { engine, origin })
}

/// Loads the engine of an engine command and applies `--cylinders` and `--load` (in that
/// order, so a torque target is met with the chosen cylinders).
pub fn prepare(args: &crate::args::EngineArgs) -> Result<LoadedEngine> {
    let mut loaded = load(&args.engine)?;
    if let Some(spec) = &args.cylinders {
        let states = spec.states(loaded.engine.cylinder_count())?;
        loaded.engine = loaded.engine.with_states(states).with_context(|| loaded.origin.clone())?;
    }
    let load = args.load.unwrap_or(Load::Preset);
    loaded.engine = loaded.engine.at_load(&load, args.rpm).with_context(|| loaded.origin.clone())?;
    Ok(loaded)
}

/// The intake pressure and λ an engine runs at.
#[derive(serde::Serialize)]
pub struct OperatingPoint {
    intake_pressure_pa: f64,
    lambda: f64,
}

impl From<engine::OperatingPoint> for OperatingPoint {
    fn from(op: engine::OperatingPoint) -> Self {
        Self { intake_pressure_pa: op.intake_pressure_pa, lambda: op.lambda }
    }
}

/// The fields every engine command's JSON starts with.
#[derive(serde::Serialize)]
pub struct EngineSummary {
    engine: String,
    fuel: &'static str,
    speed_rpm: f64,
    load: OperatingPoint,
}

impl EngineSummary {
    /// `e` at `rpm`.
    pub fn of(e: &Engine, rpm: f64) -> Self {
        Self {
            engine: e.spec().name.clone(),
            fuel: e.spec().fuel.name(),
            speed_rpm: rpm,
            load: e.spec().operating_point.into(),
        }
    }
}

/// A short description of the operating point.
pub fn operating_label(e: &Engine, rpm: f64) -> String {
    let op = e.spec().operating_point;
    format!("{rpm} rpm, p_im {:.3} bar, λ {:.3}", units::pa_to_bar(op.intake_pressure_pa), op.lambda)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_generated_engine_is_embedded() {
        let generated: Vec<String> = engine::samples::presets().into_iter().map(|s| s.name).collect();
        let embedded: Vec<&str> = ENGINE_PRESETS.iter().map(|(n, _)| *n).collect();
        assert_eq!(generated, embedded);
        for (name, _) in ENGINE_PRESETS {
            load(name).unwrap();
        }
    }
}
