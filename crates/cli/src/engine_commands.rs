//! `wheelspeed pressure` and `wheelspeed torque`: the engine side of the model.

use crate::engines::{self, LoadedEngine};
use crate::output::Outputs;
use anyhow::{Result, anyhow};
use engine::{CylinderState, Engine, Load};
use serde_json::{Value, json};
use std::fmt::Write;

/// Samples per cycle of the printed traces and the harmonics: 0.5°.
pub const CYCLE_SAMPLES: usize = 1440;

/// Highest engine order listed by `torque` (24 half orders).
pub const MAX_LISTED_ORDER: f64 = 12.0;

/// Options shared by the engine commands.
pub struct EngineArgs<'a> {
    pub engine: &'a str,
    pub rpm: f64,
    pub load: Option<&'a str>,
    pub cylinders: Option<&'a str>,
}

/// Loads the engine and applies `--cylinders` and `--load` (in that order, so a torque target
/// is met with the chosen cylinders).
fn prepare(args: &EngineArgs) -> Result<(LoadedEngine, Load)> {
    let rpm = engines::speed(args.rpm)?;
    let mut loaded = engines::load(args.engine)?;
    if let Some(text) = args.cylinders {
        let states = engines::parse_cylinders(text, loaded.engine.cylinder_count())?;
        loaded.engine = loaded.engine.with_states(states).map_err(|e| anyhow!("{}: {e}", loaded.origin))?;
    }
    let load = match args.load {
        Some(text) => engines::parse_load(text)?,
        None => Load::Preset,
    };
    loaded.engine = loaded.engine.at_load(&load, rpm).map_err(|e| anyhow!("{}: {e}", loaded.origin))?;
    Ok((loaded, load))
}

fn load_json(e: &Engine) -> Value {
    let op = e.spec().operating_point;
    json!({ "intake_pressure_pa": op.intake_pressure_pa, "lambda": op.lambda })
}

/// The fields every engine command's JSON starts with, then `rest`.
fn engine_json(e: &Engine, rpm: f64, rest: Value) -> Value {
    let mut out = serde_json::Map::new();
    out.insert("engine".into(), json!(e.spec().name));
    out.insert("fuel".into(), json!(e.spec().fuel.name()));
    out.insert("speed_rpm".into(), json!(rpm));
    out.insert("load".into(), load_json(e));
    if let Value::Object(more) = rest {
        out.extend(more);
    }
    Value::Object(out)
}

fn states_json(e: &Engine) -> Vec<&'static str> {
    e.states().iter().map(|s| s.name()).collect()
}

/// `wheelspeed pressure ENGINE [--rpm R] [--load L] [--cylinders S] [--json] [--csv F] [--svg F]`
pub fn pressure(args: &EngineArgs, as_json: bool, outputs: &Outputs) -> Result<String> {
    let (loaded, _) = prepare(args)?;
    let e = &loaded.engine;
    let c = e.cylinder(1);
    let (peak_pa, peak_theta) = c.peak();
    let phases: Vec<(&'static str, f64, f64)> =
        c.phases().iter().map(|&(p, a, b)| (p.name(), a.to_degrees(), b.to_degrees())).collect();
    let grid = crank::CycleGrid::new(CYCLE_SAMPLES);
    let title = format!(
        "{} — cylinder 1 ({}), {}",
        e.spec().name,
        c.inputs().state.name(),
        engines::operating_label(e, args.rpm)
    );

    if let Some(path) = &outputs.csv {
        let mut csv = String::from("crank_angle_deg,pressure_pa,volume_m3,burned_fraction,phase\n");
        for &t in grid.angles() {
            let x_b = if c.inputs().state == CylinderState::Firing { c.wiebe().fraction(t) } else { 0.0 };
            writeln!(
                csv,
                "{},{},{},{},{}",
                t.to_degrees(),
                c.pressure(t),
                e.geometry().volume(t),
                x_b,
                c.phase(t).name()
            )?;
        }
        outputs.stage(path, csv);
    }
    if let Some(path) = &outputs.svg {
        let motored = e.with_states(vec![CylinderState::Misfire; e.cylinder_count()])?;
        let to_bar = |p: f64| units::pa_to_bar(p);
        let trace: Vec<(f64, f64)> = grid.angles().iter().map(|&t| (t.to_degrees(), to_bar(c.pressure(t)))).collect();
        let m = motored.cylinder(1);
        let motored_trace: Vec<(f64, f64)> =
            grid.angles().iter().map(|&t| (t.to_degrees(), to_bar(m.pressure(t)))).collect();
        let svg = figures::pressure_svg(&figures::PressureFigure {
            title: &title,
            trace: &trace,
            motored: &motored_trace,
            phases: &phases,
            peak: (peak_theta.to_degrees(), to_bar(peak_pa)),
        })?;
        outputs.stage(path, svg);
    }
    outputs.commit()?;

    if as_json {
        let out = engine_json(
            e,
            args.rpm,
            json!({
                "cylinder": 1,
                "cylinder_state": c.inputs().state.name(),
                "peak_pressure_pa": peak_pa,
                "peak_angle_deg": peak_theta.to_degrees(),
                "imep_pa": e.imep_pa(),
                "mean_torque_nm": e.mean_torque_nm(),
                "t_ivc_k": c.ivc_temperature_k(),
                "t_residual_k": c.residual_temperature_k(),
                "combustion_temperature_rise_k": c.combustion_temperature_rise_k(),
                "combustion_position_deg": c.combustion_position().to_degrees(),
                "compression_ratio": e.geometry().compression_ratio(),
                "displacement_m3": e.displacement_m3(),
                "angle_convention": "degrees from the cylinder's firing TDC, cycle [-360, 360)",
                "phases": phases.iter().map(|(n, a, b)| json!({"phase": n, "start_deg": a, "end_deg": b})).collect::<Vec<_>>(),
            }),
        );
        return Ok(format!("{}\n", serde_json::to_string_pretty(&out)?));
    }
    let mut out = String::new();
    writeln!(out, "{title}")?;
    writeln!(out, "{}\n", e.spec().description)?;
    let rows = [
        (
            "peak pressure",
            format!("{:.2} bar at {:+.1}° (from firing TDC)", units::pa_to_bar(peak_pa), peak_theta.to_degrees()),
        ),
        ("IMEP (net)", format!("{:.3} bar", units::pa_to_bar(e.imep_pa()))),
        ("mean torque (engine)", format!("{:.2} N m", e.mean_torque_nm())),
        ("T at IVC", format!("{:.1} K", c.ivc_temperature_k())),
        ("residual gas T_r", format!("{:.1} K", c.residual_temperature_k())),
        ("ΔT_comb", format!("{:.0} K", c.combustion_temperature_rise_k())),
        ("combustion position θ_c", format!("{:+.1}°", c.combustion_position().to_degrees())),
        ("compression ratio", format!("{:.2}", e.geometry().compression_ratio())),
    ];
    for (k, v) in rows {
        writeln!(out, "  {k:<26} {v}")?;
    }
    writeln!(out, "\n  phases:")?;
    for (n, a, b) in &phases {
        writeln!(out, "    {n:<12} {a:+7.1}° … {b:+7.1}°")?;
    }
    Ok(out)
}

/// `wheelspeed torque ENGINE [--rpm R] [--load L] [--cylinders S] [--json] [--csv F] [--svg F]`
pub fn torque(args: &EngineArgs, as_json: bool, outputs: &Outputs) -> Result<String> {
    let (loaded, _) = prepare(args)?;
    let e = &loaded.engine;
    let grid = crank::CycleGrid::new(CYCLE_SAMPLES);
    let cycle = e.torque_cycle(&grid, args.rpm);
    let harmonics = e.torque_harmonics(&grid);
    let omega = units::rpm_to_rad_per_s(args.rpm);
    let max_half = (2.0 * MAX_LISTED_ORDER) as usize;
    let orders: Vec<(f64, f64, f64)> = harmonics
        .order_amplitudes(max_half, omega)
        .into_iter()
        .map(|(order, amp)| (order, amp, crank::engine_order_frequency_hz(args.rpm, 2.0 * order)))
        .collect();
    let total = cycle.total();
    let max = total.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = total.iter().copied().fold(f64::INFINITY, f64::min);
    // The exact cycle mean (phase-wise quadrature of ∮ p dV); the grid mean agrees to ~1e-6.
    let mean = e.mean_torque_nm();
    let title =
        format!("{} — {}, cylinders {}", e.spec().name, engines::operating_label(e, args.rpm), state_letters(e));

    if let Some(path) = &outputs.csv {
        let mut csv = String::from("crank_angle_deg,engine_torque_nm");
        for c in 1..=e.cylinder_count() {
            write!(csv, ",cylinder_{c}_nm")?;
        }
        csv.push('\n');
        for (i, &phi) in cycle.angles().iter().enumerate() {
            write!(csv, "{},{}", phi.to_degrees(), total[i])?;
            for c in 1..=e.cylinder_count() {
                write!(csv, ",{}", cycle.cylinder(c)[i])?;
            }
            csv.push('\n');
        }
        outputs.stage(path, csv);
    }
    if let Some(path) = &outputs.svg {
        let angles: Vec<f64> = cycle.angles().iter().map(|a| a.to_degrees()).collect();
        let cylinders: Vec<(String, Vec<f64>)> = (1..=e.cylinder_count())
            .map(|c| (format!("cylinder {c} ({})", e.states()[c - 1].name()), cycle.cylinder(c).to_vec()))
            .collect();
        let svg = figures::torque_svg(&figures::TorqueFigure {
            title: &title,
            angles_deg: &angles,
            total,
            cylinders: &cylinders,
            mean,
            orders: &orders,
        })?;
        outputs.stage(path, svg);
    }
    outputs.commit()?;

    if as_json {
        let out = engine_json(
            e,
            args.rpm,
            json!({
                "firing_order": e.firing_order(),
                "cylinder_states": states_json(e),
                "mean_torque_nm": mean,
                "min_torque_nm": min,
                "max_torque_nm": max,
                "peak_to_peak_nm": max - min,
                "order_amplitudes_nm": orders.iter().map(|&(order, amplitude, f)| json!({
                    "order": order,
                    "amplitude_nm": amplitude,
                    "frequency_hz": f,
                })).collect::<Vec<_>>(),
                "order_convention": "engine order = multiple of crank speed; half orders are the 4-stroke cycle's harmonics",
            }),
        );
        return Ok(format!("{}\n", serde_json::to_string_pretty(&out)?));
    }
    let mut out = String::new();
    writeln!(out, "{title}")?;
    writeln!(out, "firing order {:?}\n", e.firing_order())?;
    writeln!(out, "  mean torque        {mean:8.2} N m")?;
    writeln!(out, "  min / max          {min:8.2} / {max:.2} N m")?;
    writeln!(out, "  peak to peak       {:8.2} N m\n", max - min)?;
    writeln!(out, "{:>7}  {:>10}  {:>14}", "order", "f [Hz]", "amplitude [N m]")?;
    let strongest = orders.iter().map(|o| o.1).fold(0.0, f64::max);
    for &(order, amp, f) in &orders {
        // Orders at rounding level (e.g. the half orders of identical cylinders) are shown as 0.
        let shown = if amp < 1e-9 * strongest { 0.0 } else { amp };
        writeln!(out, "{order:>7.1}  {f:>10.2}  {shown:>14.3}")?;
    }
    Ok(out)
}

fn state_letters(e: &Engine) -> String {
    e.states()
        .iter()
        .map(|s| match s {
            CylinderState::Firing => 'F',
            CylinderState::Misfire => 'M',
            CylinderState::Deactivated => 'D',
        })
        .collect()
}
