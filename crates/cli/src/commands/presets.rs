//! `wheelspeed presets`

use crate::render::{self, Align, Report};
use crate::{engines, vehicle};
use anyhow::Result;
use serde::Serialize;

/// One bundled preset.
#[derive(Serialize)]
pub struct Preset {
    name: String,
    summary: String,
}

/// The bundled vehicles and engines.
#[derive(Serialize)]
pub struct Presets {
    vehicles: Vec<Preset>,
    engines: Vec<Preset>,
}

/// `wheelspeed presets`
pub fn run() -> Result<Presets> {
    let vehicles = driveline::samples::presets()
        .into_iter()
        .map(|(topology, summary)| {
            debug_assert!(vehicle::PRESETS.iter().any(|(n, _)| *n == topology.name));
            Preset { name: topology.name, summary: summary.to_owned() }
        })
        .collect();
    let engines = engines::ENGINE_PRESETS
        .iter()
        .map(|(name, _)| {
            let e = engines::load(name)?;
            let spec = e.engine.spec();
            let summary =
                format!("{} ({}, {} cylinders)", spec.description, spec.fuel.name(), e.engine.cylinder_count());
            Ok(Preset { name: (*name).to_owned(), summary })
        })
        .collect::<Result<_>>()?;
    Ok(Presets { vehicles, engines })
}

fn listing(list: &[Preset]) -> String {
    render::table(&[], &[Align::Left, Align::Left], list.iter().map(|p| [format!("  {}", p.name), p.summary.clone()]))
}

impl Report for Presets {
    fn text(&self) -> Result<String> {
        Ok(format!(
            "vehicles (wheelspeed modes | sensitivity VEHICLE):\n{}\nengines (wheelspeed pressure | torque ENGINE):\n{}",
            listing(&self.vehicles),
            listing(&self.engines)
        ))
    }
}
