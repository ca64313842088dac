//! Resolving an ENGINE argument and parsing `--load` and `--cylinders`.

use crate::vehicle::resolve;
use anyhow::{Context, Result, anyhow, bail};
use engine::{CylinderState, Engine, Load, RoadLoad};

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

/// Parses `--load`: `preset`, `0.8bar`, `80kPa`, `80000Pa`, `50Nm`, `lambda=1.6`, or
/// `road:RATIO` (the road load of a mid-size car, [`RoadLoad::mid_size_car`], through an
/// overall ratio gear × final drive).
pub fn parse_load(text: &str) -> Result<Load> {
    let t = text.trim();
    let number = |s: &str| -> Result<f64> {
        let v: f64 = s.trim().parse().map_err(|_| anyhow!("--load `{text}`: `{s}` is not a number"))?;
        if !v.is_finite() {
            bail!("--load `{text}`: the value must be finite");
        }
        Ok(v)
    };
    let lower = t.to_ascii_lowercase();
    let load = if lower == "preset" {
        Load::Preset
    } else if let Some(v) = lower.strip_prefix("lambda=") {
        Load::Lambda(number(v)?)
    } else if let Some(v) = lower.strip_prefix("road:") {
        Load::Road { road: RoadLoad::mid_size_car(), overall_ratio: number(v)? }
    } else if let Some(v) = lower.strip_suffix("kpa") {
        Load::IntakePressure(number(v)? * 1e3)
    } else if let Some(v) = lower.strip_suffix("bar") {
        Load::IntakePressure(units::bar_to_pa(number(v)?))
    } else if let Some(v) = lower.strip_suffix("pa") {
        Load::IntakePressure(number(v)?)
    } else if let Some(v) = lower.strip_suffix("nm") {
        Load::MeanTorque(number(v)?)
    } else {
        bail!(
            "--load `{text}` is not understood: use an intake pressure (`0.8bar`, `80kPa`), a mean torque (`50Nm`), \
             `lambda=1.6`, `road:4.1` (road load through overall ratio 4.1) or `preset`"
        );
    };
    Ok(load)
}

/// [`parse_load`] as a clap value parser.
pub fn parse_load_arg(text: &str) -> Result<Load, String> {
    parse_load(text).map_err(|e| e.to_string().trim_start_matches("--load ").to_owned())
}

/// Parses `--cylinders`: one letter per cylinder number, cylinder 1 first: `F` firing,
/// `M` misfire, `D` deactivated (e.g. `FFMF`); or the active set as cylinder numbers
/// (`1,4,6,7`: those fire, the others are deactivated).
pub fn parse_cylinders(text: &str, count: usize) -> Result<Vec<CylinderState>> {
    if text.chars().any(|c| c.is_ascii_digit()) {
        let mut states = vec![CylinderState::Deactivated; count];
        for part in text.split(',') {
            let n: usize = part.trim().parse().map_err(|_| {
                anyhow!("--cylinders `{text}`: `{part}` is not a cylinder number; list active cylinders like 1,4,6,7")
            })?;
            if n == 0 || n > count {
                bail!("--cylinders `{text}`: cylinder {n} does not exist (1..={count})");
            }
            states[n - 1] = CylinderState::Firing;
        }
        return Ok(states);
    }
    let states = text
        .trim()
        .chars()
        .enumerate()
        .map(|(i, c)| match c.to_ascii_uppercase() {
            'F' => Ok(CylinderState::Firing),
            'M' => Ok(CylinderState::Misfire),
            'D' => Ok(CylinderState::Deactivated),
            other => Err(anyhow!(
                "--cylinders `{text}`: letter {} is `{other}`; use F (firing), M (misfire) or D (deactivated)",
                i + 1
            )),
        })
        .collect::<Result<Vec<_>>>()?;
    if states.len() != count {
        bail!(
            "--cylinders `{text}` has {} letters for {count} cylinders: give one letter per cylinder, cylinder 1 first",
            states.len()
        );
    }
    Ok(states)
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

    #[test]
    fn loads_and_cylinders_parse() {
        assert_eq!(parse_load("0.8bar").unwrap(), Load::IntakePressure(0.8e5));
        assert_eq!(parse_load("80kPa").unwrap(), Load::IntakePressure(80e3));
        assert_eq!(parse_load("50Nm").unwrap(), Load::MeanTorque(50.0));
        assert_eq!(parse_load("lambda=1.6").unwrap(), Load::Lambda(1.6));
        assert!(matches!(parse_load("road:4.1").unwrap(), Load::Road { overall_ratio, .. } if overall_ratio == 4.1));
        assert!(parse_load("fast").is_err());
        assert!(parse_load("NaNbar").is_err());
        assert_eq!(parse_cylinders("FfMD", 4).unwrap()[2], CylinderState::Misfire);
        assert!(parse_cylinders("FFX", 3).is_err());
        assert!(parse_cylinders("FFF", 4).unwrap_err().to_string().contains("3 letters for 4 cylinders"));
        let active = parse_cylinders("1,4", 4).unwrap();
        assert_eq!(
            active,
            vec![CylinderState::Firing, CylinderState::Deactivated, CylinderState::Deactivated, CylinderState::Firing]
        );
        assert!(parse_cylinders("1,9", 4).is_err());
    }
}
