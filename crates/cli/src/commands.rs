//! The subcommands. Each returns the text to print, so nothing is half-written on error.

use crate::vehicle::{self, PRESETS, Vehicle};
use anyhow::{Result, anyhow, bail};
use serde_json::{Map, Value, json};
use std::fmt::Write;

/// `wheelspeed presets`
pub fn presets() -> Result<String> {
    let mut out = String::from("vehicles (wheelspeed modes | sensitivity VEHICLE):\n");
    for (topology, summary) in driveline::samples::presets() {
        debug_assert!(PRESETS.iter().any(|(n, _)| *n == topology.name));
        writeln!(out, "  {:<20} {summary}", topology.name)?;
    }
    out.push_str("\nengines (wheelspeed pressure | torque ENGINE):\n");
    for (name, _) in crate::engines::ENGINE_PRESETS {
        let e = crate::engines::load(name)?;
        writeln!(
            out,
            "  {:<20} {} ({}, {} cylinders)",
            name,
            e.engine.spec().description,
            e.engine.spec().fuel.name(),
            e.engine.cylinder_count()
        )?;
    }
    Ok(out)
}

/// A body's or element's note without the trailing "(source)", for compact tables.
fn short_note(note: &str) -> &str {
    note.split(" (").next().unwrap_or(note)
}

fn note_of<'a>(v: &'a Vehicle, name: &str) -> &'a str {
    let t = v.line.topology();
    let note = t
        .bodies
        .iter()
        .find(|b| b.name == name)
        .map(|b| b.note.as_str())
        .or_else(|| t.elements.iter().find(|e| e.name == name).map(|e| e.note.as_str()))
        .or_else(|| t.grounds.iter().find(|g| g.name == name).map(|g| g.note.as_str()))
        .or_else(|| t.parameter_sets.iter().flat_map(|s| &s.scalars).find(|s| s.name == name).map(|s| s.note.as_str()))
        .unwrap_or("");
    short_note(note)
}

fn shares(names: &[String], values: Vec<f64>) -> Value {
    Value::Object(names.iter().cloned().zip(values.into_iter().map(Value::from)).collect::<Map<_, _>>())
}

/// A mode whose frequency may be off by more than this (relative) gets a warning: the tables
/// print four to six significant digits (numerical choice, a margin of ten below the last).
pub const ACCURACY_WARNING_RELATIVE: f64 = 1e-7;

/// One warning per run of modes whose frequency bound exceeds [`ACCURACY_WARNING_RELATIVE`].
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

/// Models up to this many bodies get every mode by default (numerical choice: the full
/// spectrum of such a tree takes well under a second).
pub const FULL_SPECTRUM_BODIES: usize = 500;

/// The modes shown by default for larger models (the lowest; `--modes all` for every one).
pub const DEFAULT_LARGE_MODEL_MODES: usize = 30;

/// `wheelspeed modes VEHICLE [--gear N] [--modes K|all | --max-frequency HZ] [--json]`
pub fn modes(
    arg: &str,
    gear: Option<usize>,
    count: Option<crate::ModeCount>,
    max_frequency: Option<f64>,
    as_json: bool,
) -> Result<String> {
    let v = vehicle::load(arg)?;
    let asm = v.assemble(gear)?;
    let selection = match (count, max_frequency) {
        (_, Some(f)) if !(f.is_finite() && f > 0.0) => {
            bail!("--max-frequency {f}: give a positive frequency in Hz")
        }
        (_, Some(f)) => modal::ModeSelection::BelowHz(f),
        (Some(crate::ModeCount::All), None) => modal::ModeSelection::All,
        (Some(crate::ModeCount::Lowest(k)), None) => modal::ModeSelection::Lowest(k),
        (None, None) if asm.len() <= FULL_SPECTRUM_BODIES => modal::ModeSelection::All,
        (None, None) => {
            eprintln!(
                "note: {} has {} bodies: showing the lowest {DEFAULT_LARGE_MODEL_MODES} modes (--modes all for every one, \
                 --max-frequency HZ for a band)",
                v.origin,
                asm.len()
            );
            modal::ModeSelection::Lowest(DEFAULT_LARGE_MODEL_MODES)
        }
    };
    let modes = modal::Modes::selected(&asm, selection).map_err(|e| anyhow!("{}: {e}", v.origin))?;
    let t = v.line.topology();
    let warnings = accuracy_warnings(&modes);
    for w in &warnings {
        eprintln!("warning: {}: {w}", v.origin);
    }
    if as_json {
        let list: Vec<Value> = (0..modes.len())
            .map(|i| {
                let d = modes.damped(i);
                json!({
                    "mode": i + 1,
                    "frequency_hz": modes.frequency_hz(i),
                    "damped_frequency_hz": d.frequency_hz,
                    "damping_ratio": d.damping_ratio,
                    "frequency_relative_accuracy": modes.relative_accuracy(i),
                    "kinetic_energy_share": shares(modes.body_names(), modes.kinetic_energy_shares(i)),
                    "strain_energy_share": shares(modes.spring_names(), modes.strain_energy_shares(i)),
                })
            })
            .collect();
        let out = json!({
            "vehicle": t.name,
            "description": t.description,
            "gear": gear,
            "gear_description": v.gear_label(gear),
            "natural_frequencies_hz": modes.frequencies_hz(),
            "modes": list,
            "warnings": warnings,
        });
        return Ok(format!("{}\n", serde_json::to_string_pretty(&out)?));
    }
    let mut out = String::new();
    let massless = asm.inertias().iter().filter(|&&j| j == 0.0).count();
    let condensed =
        if massless > 0 { format!(" ({massless} massless, condensed: {} modes)", modes.len()) } else { String::new() };
    writeln!(out, "{} — {} bodies{condensed}; {}", t.name, asm.len(), v.gear_label(gear))?;
    writeln!(out, "{}\n", t.description)?;
    writeln!(
        out,
        "{:>4}  {:>9}  {:>9}  {:>7}  {:<40}  {:<40}",
        "mode", "f_n [Hz]", "f_d [Hz]", "ζ [%]", "most kinetic energy", "most strain energy"
    )?;
    for i in 0..modes.len() {
        let d = modes.damped(i);
        let zeta = d.damping_ratio.map_or("—".to_owned(), |z| format!("{:.2}", 100.0 * z));
        let (body, bshare) = modes.dominant_body(i);
        let body_col = format!("{body} {:.0} % ({})", 100.0 * bshare, note_of(&v, body));
        let spring_col = modes.dominant_spring(i).map_or("— (rigid-body mode)".to_owned(), |(s, share)| {
            format!("{s} {:.0} % ({})", 100.0 * share, note_of(&v, s))
        });
        writeln!(
            out,
            "{:>4}  {:>9.3}  {:>9.3}  {:>7}  {:<40}  {:<40}",
            i + 1,
            modes.frequency_hz(i),
            d.frequency_hz,
            zeta,
            truncate(&body_col, 40),
            truncate(&spring_col, 40)
        )?;
    }
    Ok(out)
}

fn truncate(s: &str, width: usize) -> String {
    if s.chars().count() <= width { s.to_owned() } else { s.chars().take(width - 1).chain(['…']).collect() }
}

/// Parses `-20%`, `-20` or `+10 %` as a relative change (−0.2, …).
pub fn parse_percent(text: &str) -> Result<f64> {
    let trimmed = text.trim().trim_end_matches('%').trim();
    let value: f64 = trimmed.parse().map_err(|_| anyhow!("--change `{text}` is not a percentage such as -20%"))?;
    if !value.is_finite() || value <= -100.0 {
        bail!("--change {text}: the change must be a finite percentage above -100%");
    }
    Ok(value / 100.0)
}

/// `wheelspeed sensitivity VEHICLE --mode K [--change -20%] [--gear N] [--parameter-set S] [--json]`
pub fn sensitivity(
    arg: &str,
    mode: usize,
    change: &str,
    gear: Option<usize>,
    parameter_set: &str,
    as_json: bool,
) -> Result<String> {
    let change = parse_percent(change)?;
    let v = vehicle::load(arg)?;
    v.assemble(gear)?; // the CLI's wording for gear errors
    let s = modal::sensitivity_in_set(&v.line, gear, mode, change, parameter_set).map_err(|e| match e {
        modal::Error::Driveline(driveline::Error::UnknownParameterSet { name, known }) => {
            anyhow!("{}: --parameter-set {name}: no such set; choose one of {}", v.origin, known.join(", "))
        }
        other => anyhow!("{}: {other}", v.origin),
    })?;
    let kind = |k: driveline::ParameterKind| k.label();
    if as_json {
        let entries: Vec<Value> = s
            .entries
            .iter()
            .map(|e| {
                json!({
                    "parameter": e.parameter,
                    "kind": kind(e.kind),
                    "value": e.value,
                    "frequency_hz": e.frequency_hz,
                    "change_percent": e.change_percent,
                    "derivative_hz_per_unit": e.derivative_hz_per_unit,
                    "elasticity": e.elasticity,
                    "mac": e.mac,
                    "moves": e.moves,
                })
            })
            .collect();
        let out = json!({
            "vehicle": v.line.topology().name,
            "gear": gear,
            "gear_description": v.gear_label(gear),
            "mode": s.mode,
            "parameter_set": s.parameter_set,
            "applied_change_percent": 100.0 * s.change,
            "base_frequency_hz": s.base_frequency_hz,
            "entries": entries,
        });
        return Ok(format!("{}\n", serde_json::to_string_pretty(&out)?));
    }
    let mut out = String::new();
    writeln!(
        out,
        "{} — mode {} at {:.3} Hz; {}",
        v.line.topology().name,
        s.mode,
        s.base_frequency_hz,
        v.gear_label(gear)
    )?;
    if s.parameter_set == driveline::ELEMENT_SET {
        writeln!(
            out,
            "each inertia and stiffness changed by {:+.1} % one at a time; modes tracked by MAC\n",
            100.0 * s.change
        )?;
    } else {
        writeln!(
            out,
            "each parameter of the set `{}` changed by {:+.1} % one at a time, the values derived from it \
             following (column `moves`); modes tracked by MAC\n",
            s.parameter_set,
            100.0 * s.change
        )?;
    }
    writeln!(
        out,
        "{:>4}  {:<9}  {:<9}  {:>12}  {:>10}  {:>9}  {:>11}  {:>6}  what",
        "rank", "parameter", "kind", "value", "f [Hz]", "Δf [%]", "elasticity", "MAC"
    )?;
    for (rank, e) in s.entries.iter().enumerate() {
        writeln!(
            out,
            "{:>4}  {:<9}  {:<9}  {:>12.4e}  {:>10.3}  {:>+9.3}  {:>+11.4}  {:>6.3}  {}",
            rank + 1,
            e.parameter,
            kind(e.kind),
            e.value,
            e.frequency_hz,
            e.change_percent,
            e.elasticity,
            e.mac,
            if e.moves.len() > 1 || e.moves.first() != Some(&e.parameter) {
                format!("moves {}; {}", e.moves.join(", "), note_of(&v, &e.parameter))
            } else {
                note_of(&v, &e.parameter).to_owned()
            }
        )?;
    }
    writeln!(
        out,
        "\nelasticity = (p/f)·df/dp from the exact eigenvalue derivative: % change of f per 1 % change of p."
    )?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::parse_percent;

    #[test]
    fn percentages() {
        assert_eq!(parse_percent("-20%").unwrap(), -0.2);
        assert_eq!(parse_percent("-20").unwrap(), -0.2);
        assert_eq!(parse_percent("+10 %").unwrap(), 0.1);
        assert!(parse_percent("-100%").is_err());
        assert!(parse_percent("NaN").is_err());
        assert!(parse_percent("abc").is_err());
    }
}
