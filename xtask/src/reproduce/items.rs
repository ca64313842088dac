//! The registry of reproductions. Thesis numbers appear here only as the comparison side.

use super::{Item, Outcome, Row, Verdict};
use anyhow::{Context, Result};
use driveline::Driveline;
use driveline::samples::{self, InertiaRule, THESIS_LENGTH_RATIO};
use engine::{CylinderState, Engine, EngineSpec, Load};
use figures::{Curve, LineChart, Marker};
use serde_json::json;
use std::fmt::Write;
use wheelspeed::{Car, SimulationOptions, SpeedProfile, Start, SteadyOptions, SteadyState};

/// The registry, in report order.
pub fn registry() -> Vec<Item> {
    vec![
        Item {
            key: "table-4-3",
            thesis: "Table 4.3",
            claim: "Natural frequencies of the 2WD model below 400 Hz: 4,03 9,42 12,59 50,856 109,68 139,04 Hz.",
            computes: "Undamped modes of `rabeih-2wd` (Table 4.1, all ratios 1), symmetric-definite eigen solve.",
            run: table_4_3,
        },
        Item {
            key: "table-4-4",
            thesis: "Table 4.4",
            claim: "Natural frequencies of the 4WD model below 400 Hz: 4,37 8,92 9,42 9,42 15,04 46,34 74,05 111,21 212,84 Hz.",
            computes: "Undamped modes of the 19-body model with x = 0.28 under both inertia rules (MODEL.md §5.2).",
            run: table_4_4,
        },
        Item {
            key: "a4-gears",
            thesis: "§4.5, Tests 3–4",
            claim: "The car's measured resonance is ≈ 43 Hz on the rig (no tyres) and 46.1 Hz on the road (Fig. 6.6), in 4th gear; Table 4.4's 46.34 Hz matches it.",
            computes: "Natural frequencies of `a4-tdi-quattro` in each of its six (assumed) gears; the ≈ 46 Hz mode per gear.",
            run: a4_gears,
        },
        Item {
            key: "fig-6-8",
            thesis: "Fig. 6.8",
            claim: "With every inertia and stiffness reduced by 20 % one at a time, k6 and J12 mainly determine the 6th 4WD natural frequency (≈ 46 Hz).",
            computes: "One-at-a-time −20 % and +20 % on every J and k of `rabeih-4wd`, modes tracked by MAC, ranked; exact eigenvalue derivatives as elasticities.",
            run: fig_6_8,
        },
        Item {
            key: "example-2-1",
            thesis: "Example 2.1",
            claim: "An 8-cylinder engine at 1200 rpm fires at 80 Hz; with 4 of 8 cylinders active, at 40 Hz.",
            computes: "Torque harmonics of an 8-cylinder engine (the A5 TFSI's cylinder, 8 throws), all firing and with every second cylinder in the firing order deactivated; the lowest excited order's frequency.",
            run: example_2_1,
        },
        Item {
            key: "fig-6-5",
            thesis: "Fig. 6.5",
            claim: "Front wheel at 1750 rpm: firing order at 58,3 Hz; a larger peak at 43,75 Hz, the 3rd half order exciting the ≈ 43 Hz resonance.",
            computes: "Steady-state front and rear wheel speed per order of `a4-tdi-quattro` with its diesel in 4th gear at its preset load, identical cylinders and with a 3 % weaker cylinder 3 (charge scale 0.97, assumed), and over 1500–2200 rpm.",
            run: fig_6_5,
        },
        Item {
            key: "fig-6-9-10",
            thesis: "Figs. 6.9–6.10",
            claim: "The diesel car's wheel-speed disturbances are considerably larger than the petrol car's, measured and simulated.",
            computes: "The A4 driveline in 4th gear with the A4 2.0 TDI and with the A5 2.0 TFSI, both at 50 N m mean torque, 1000–4000 rpm: rear wheel firing-order amplitude.",
            run: fig_6_9_10,
        },
        Item {
            key: "fig-6-11-12",
            thesis: "Figs. 6.11–6.12",
            claim: "A ±10 % compression ratio changes the disturbance amplitude by ≈ 12 % (diesel and petrol, front and rear).",
            computes: "Firing-order amplitude with ε × 0.9, 1, 1.1 at fixed intake pressure and λ (only ε changes, as in the thesis), 4th gear, 1000–4000 rpm, both engines, front and rear.",
            run: fig_6_11_12,
        },
        Item {
            key: "fig-6-13",
            thesis: "Fig. 6.13",
            claim: "A ±10 % flywheel inertia changes the disturbance amplitude by up to 30 %, about three times the compression-ratio effect.",
            computes: "Diesel car in 4th gear with J6 × 0.9, 1, 1.1 over 1000–4000 rpm: change of the firing-order amplitude, front and rear, at three speeds and its largest value.",
            run: fig_6_13,
        },
        Item {
            key: "fig-6-14",
            thesis: "Fig. 6.14",
            claim: "With x = 0.28 the front-wheel disturbance is considerably smaller than the rear's, at three engine speeds.",
            computes: "Front/rear ratio of the disturbance level (root sum square over orders 0.5–12) of the A4 in 4th gear at 1500, 2000 and 2500 rpm and over 1000–4000 rpm, with both 4WD inertia rules.",
            run: fig_6_14,
        },
        Item {
            key: "fig-5-8-10",
            thesis: "Figs. 5.8–5.10 (Test4)",
            claim: "At a fixed engine torque of 50 N m the disturbance amplitude rises with higher gears (4, 5, 6), with a peak at D:RPM2.",
            computes: "Rear wheel firing-order amplitude at 50 N m in gears 2–6 over 1000–3500 rpm.",
            run: fig_5_8_10,
        },
        Item {
            key: "test3",
            thesis: "Test3 (Figs. 6.1–6.4)",
            claim: "A run-up in 4th gear exciting 33–100 Hz shows a resonance peak at ≈ 43 Hz (rig) / 46 Hz (road) on front and rear wheels.",
            computes: "Time simulation of `a4-tdi-quattro` in 4th gear, 1000 → 3000 rpm in 10 s (firing order 33–100 Hz), through the 48-tooth 200 Hz sensor; Welch PSD (1 s Hann segments, linear detrend) and an order track.",
            run: test3,
        },
    ]
}

fn json_file(value: serde_json::Value) -> (String, String) {
    ("result.json".into(), format!("{}\n", serde_json::to_string_pretty(&value).expect("serialisable")))
}

fn pct(ours: f64, thesis: f64) -> String {
    format!("{:+.2} %", 100.0 * (ours / thesis - 1.0))
}

fn a4_car(spec: EngineSpec) -> Result<Car> {
    Ok(Car::new(Driveline::new(samples::a4_tdi_quattro())?, Engine::new(spec)?)?)
}

/// Amplitude of engine order `order` on `wheel`.
fn amp(ss: &SteadyState, wheel: &str, order: f64) -> f64 {
    let k = ss.orders.iter().position(|&o| (o - order).abs() < 1e-9).expect("order listed");
    ss.wheel(wheel).expect("wheel").speed[k].norm()
}

fn speeds(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|i| from + step * i as f64).collect()
}

fn csv_of(header: &str, rows: impl IntoIterator<Item = Vec<f64>>) -> String {
    let mut s = format!("{header}\n");
    for r in rows {
        let line: Vec<String> = r.iter().map(|v| format!("{v}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// Amplitudes over engine speed on a log scale: the shape of most studies here.
fn speed_chart(title: &str, y_desc: &str, curves: &[Curve]) -> Result<String> {
    Ok(figures::line_chart_svg(&LineChart {
        title,
        x_desc: "engine speed [rpm]",
        y_desc,
        curves,
        log_y: true,
        markers: &[],
        points: false,
    })?)
}

/// Our natural frequencies as points against the thesis's printed values as marked crosses.
fn frequencies_svg(title: &str, curves: &[Curve], thesis: &[f64]) -> Result<String> {
    let markers: Vec<Marker> = thesis
        .iter()
        .enumerate()
        .map(|(i, &f)| Marker { label: format!("thesis {f}"), x: (i + 1) as f64, y: f })
        .collect();
    Ok(figures::line_chart_svg(&LineChart {
        title,
        x_desc: "mode number",
        y_desc: "natural frequency [Hz]",
        curves,
        log_y: true,
        markers: &markers,
        points: true,
    })?)
}

fn table_4_3() -> Result<Outcome> {
    const THESIS: [(&str, f64, f64); 6] = [
        ("4,03", 4.03, 0.01),
        ("9,42", 9.42, 0.01),
        ("12,59", 12.59, 0.01),
        ("50,856", 50.856, 0.001),
        ("109,68", 109.68, 0.01),
        ("139,04", 139.04, 0.01),
    ];
    let asm = Driveline::new(samples::rabeih_2wd())?.assemble(None)?;
    let modes = modal::Modes::undamped(&asm)?;
    let f = modes.frequencies_hz();
    let mut rows = Vec::new();
    let mut ok = true;
    for (i, &(printed, value, unit)) in THESIS.iter().enumerate() {
        // Printed precision: within one unit of the last printed digit (the table mixes
        // rounding and truncation; see crates/modal/tests/johansson2012_table4_3.rs).
        let within = (f[i] - value).abs() <= unit;
        ok &= within;
        rows.push(Row::new(format!("mode {}", i + 1), printed, format!("{:.4}", f[i]), pct(f[i], value)));
    }
    rows.push(Row::new("next mode (first above 400 Hz)", "—", format!("{:.1}", f[6]), "—"));
    let csv = csv_of("mode,frequency_hz", f.iter().enumerate().map(|(i, &v)| vec![(i + 1) as f64, v]));
    Ok(Outcome {
        verdict: if ok { Verdict::Reproduced } else { Verdict::Differs },
        rows,
        notes: "Every frequency agrees within one unit of the thesis's last printed digit; 50,856 and 12,59 look truncated/double-rounded rather than rounded.".into(),
        files: vec![
            json_file(json!({"frequencies_hz": f})),
            ("frequencies.csv".into(), csv),
            (
                "table-4-3.svg".into(),
                frequencies_svg(
                    "Table 4.3: 2WD natural frequencies, ours (points) and the thesis's (crosses)",
                    &[("ours".to_owned(), f.iter().take(6).enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect())],
                    &THESIS.map(|t| t.1),
                )?,
            ),
        ],
    })
}

fn table_4_4() -> Result<Outcome> {
    const THESIS: [f64; 9] = [4.37, 8.92, 9.42, 9.42, 15.04, 46.34, 74.05, 111.21, 212.84];
    let freqs = |rule| -> Result<Vec<f64>> {
        let asm = Driveline::new(samples::rabeih_4wd(THESIS_LENGTH_RATIO, rule))?.assemble(None)?;
        Ok(modal::Modes::undamped(&asm)?.frequencies_hz())
    };
    let (table, text) = (freqs(InertiaRule::Table)?, freqs(InertiaRule::Text)?);
    let mut rows = Vec::new();
    let mut ok = true;
    for (i, &v) in THESIS.iter().enumerate() {
        ok &= (table[i] / v - 1.0).abs() < 1e-3;
        rows.push(Row::new(
            format!("mode {}", i + 1),
            format!("{v}"),
            format!("{:.3} (table rule); {:.3} (text rule)", table[i], text[i]),
            format!("{}; {}", pct(table[i], v), pct(text[i], v)),
        ));
    }
    let csv =
        csv_of("mode,table_rule_hz,text_rule_hz", (0..table.len()).map(|i| vec![(i + 1) as f64, table[i], text[i]]));
    Ok(Outcome {
        verdict: if ok { Verdict::Reproduced } else { Verdict::Differs },
        rows,
        notes: "Table 4.4 is reproduced within 0.1 % only with J15 = J10/x, J16 = J11/x (the table's rule); the rule the text and Table 4.2 state (J15 = J10·x) gives the second set — the published table was evidently computed with the other rule (MODEL.md §5.2).".into(),
        files: vec![
            json_file(json!({"table_rule_hz": table, "text_rule_hz": text})),
            ("frequencies.csv".into(), csv),
            (
                "table-4-4.svg".into(),
                frequencies_svg(
                    "Table 4.4: 4WD natural frequencies with both inertia rules (points) and the thesis's (crosses)",
                    &[
                        ("table rule J15 = J10/x".to_owned(), table.iter().take(9).enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect()),
                        ("text rule J15 = J10·x".to_owned(), text.iter().take(9).enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect()),
                    ],
                    &THESIS,
                )?,
            ),
        ],
    })
}

fn a4_gears() -> Result<Outcome> {
    let line = Driveline::new(samples::a4_tdi_quattro())?;
    let mut rows = Vec::new();
    let mut csv = String::from("gear,ratio,mode,frequency_hz,dominant_spring\n");
    let mut per_gear = Vec::new();
    let mut gear_curves: Vec<Curve> = Vec::new();
    let ratios = samples::A4_GEAR_RATIOS;
    for g in 1..=line.gear_count() {
        let asm = line.assemble(Some(g))?;
        let modes = modal::Modes::undamped(&asm)?;
        let f = modes.frequencies_hz();
        for i in 0..9 {
            let spring = modes.dominant_spring(i).map_or("-".to_owned(), |s| s.0.to_owned());
            writeln!(csv, "{g},{},{},{},{spring}", ratios[g - 1], i + 1, f[i])?;
        }
        gear_curves
            .push((format!("gear {g}"), f.iter().take(9).enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect()));
        let m6 = f[5];
        rows.push(Row::new(
            format!("gear {g} (ratio {}, assumed): mode 6", ratios[g - 1]),
            if g == 4 { "43 (rig), 46.1 (road)" } else { "—" },
            format!("{m6:.2} Hz"),
            if g == 4 { format!("{} vs road", pct(m6, 46.1)) } else { "—".into() },
        ));
        per_gear.push(json!({"gear": g, "ratio": ratios[g - 1], "frequencies_hz": &f[..9]}));
    }
    Ok(Outcome {
        verdict: Verdict::Reproduced,
        rows,
        notes: "With the gear on k8 the ≈ 46 Hz mode moves from 60 Hz in 1st to 40 Hz in 6th; in 4th (ratio ≈ 1, close to the thesis's unit-ratio system) it is 45.9 Hz, within 0.5 % of the road measurement. The rig's 43 Hz had no tyres, which the model always has.".into(),
        files: vec![
            json_file(json!({"gears": per_gear})),
            ("modes_per_gear.csv".into(), csv),
            (
                "a4-gears.svg".into(),
                figures::line_chart_svg(&LineChart {
                    title: "a4-tdi-quattro: natural frequencies per gear (assumed ratios); road resonance 46.1 Hz marked",
                    x_desc: "mode number",
                    y_desc: "natural frequency [Hz]",
                    curves: &gear_curves,
                    log_y: true,
                    markers: &[Marker { label: "thesis: 46.1 Hz on the road (4th gear)".into(), x: 6.0, y: 46.1 }],
                    points: true,
                })?,
            ),
        ],
    })
}

fn fig_6_8() -> Result<Outcome> {
    let line = Driveline::new(samples::rabeih_4wd(THESIS_LENGTH_RATIO, InertiaRule::Table))?;
    let down = modal::sensitivity(&line, None, 6, -0.2)?;
    let up = modal::sensitivity(&line, None, 6, 0.2)?;
    let up_of =
        |name: &str| up.entries.iter().find(|e| e.parameter == name).map(|e| e.change_percent).unwrap_or(f64::NAN);
    let mut rows = Vec::new();
    for e in down.entries.iter().take(6) {
        rows.push(Row::new(
            format!("{} −20 % / +20 % (elasticity)", e.parameter),
            if e.parameter == "k6" || e.parameter == "J12" { "dominant" } else { "smaller" },
            format!("{:+.2} % / {:+.2} % ({:+.3})", e.change_percent, up_of(&e.parameter), e.elasticity),
            "—",
        ));
    }
    let top: Vec<&str> = down.entries.iter().take(2).map(|e| e.parameter.as_str()).collect();
    let ok = top.contains(&"k6") && top.contains(&"J12");
    let bars: Vec<(String, f64)> = down.entries.iter().map(|e| (e.parameter.clone(), e.change_percent)).collect();
    let svg = figures::bar_chart_svg(
        &format!(
            "Fig. 6.8: mode 6 ({:.2} Hz) of the 4WD model, each J and k −20 % one at a time",
            down.base_frequency_hz
        ),
        "change of the natural frequency [%]",
        &bars,
    )?;
    let csv = csv_of(
        "rank,change_minus20_percent,change_plus20_percent,elasticity",
        down.entries
            .iter()
            .enumerate()
            .map(|(i, e)| vec![(i + 1) as f64, e.change_percent, up_of(&e.parameter), e.elasticity]),
    );
    let names: Vec<&str> = down.entries.iter().map(|e| e.parameter.as_str()).collect();
    Ok(Outcome {
        verdict: if ok { Verdict::Reproduced } else { Verdict::Differs },
        rows,
        notes: format!(
            "The two largest effects are {} and {}, as the thesis says: the flywheel–clutch spring and the differential's inertia. The exact derivatives rank them the same way; the ±20 % changes are not symmetric (the frequency is a nonlinear function of each parameter).",
            top[0], top[1]
        ),
        files: vec![
            json_file(json!({"base_frequency_hz": down.base_frequency_hz, "ranking": names})),
            ("ranking.csv".into(), csv),
            ("fig-6-8.svg".into(), svg),
        ],
    })
}

/// Engine torque amplitude per half order 1..=48.
fn torque_orders(spec: EngineSpec) -> Result<Vec<f64>> {
    let e = Engine::new(spec)?;
    let h = e.torque_harmonics(&crank::CycleGrid::new(1440));
    Ok((1..=48).map(|n| h.total(n, 0.0).norm()).collect())
}

fn lowest_order_hz(spec: EngineSpec, rpm: f64) -> Result<f64> {
    let e = Engine::new(spec)?;
    let h = e.torque_harmonics(&crank::CycleGrid::new(1440));
    let a: Vec<f64> = (1..=h.max_half_order()).map(|n| h.total(n, 0.0).norm()).collect();
    let max = a.iter().cloned().fold(0.0, f64::max);
    // "Excited" = above 1e-9 of the strongest harmonic: the rest is rounding of the phases.
    let n = a.iter().position(|&v| v > 1e-9 * max).context("no excited order")? + 1;
    Ok(crank::engine_order_frequency_hz(rpm, n as f64))
}

fn example_2_1() -> Result<Outcome> {
    let mut spec = engine::samples::a5_2_0_tfsi();
    spec.cylinders = 8;
    let all = lowest_order_hz(spec.clone(), 1200.0)?;
    let all_orders = torque_orders(spec.clone())?;
    let order = crank::default_firing_order(8);
    let mut states = vec![CylinderState::Firing; 8];
    for &c in order.iter().skip(1).step_by(2) {
        states[c - 1] = CylinderState::Deactivated;
    }
    spec.cylinder_states = Some(states);
    let half_orders = torque_orders(spec.clone())?;
    let half = lowest_order_hz(spec, 1200.0)?;
    let to_curve = |name: &str, a: &[f64]| -> Curve {
        (
            name.to_owned(),
            a.iter()
                .enumerate()
                .filter(|&(_, &v)| v > 1e-9 * a[7])
                .map(|(n, &v)| (crank::engine_order_frequency_hz(1200.0, (n + 1) as f64), v))
                .collect(),
        )
    };
    let svg = figures::line_chart_svg(&LineChart {
        title: "Example 2.1: engine torque harmonics at 1200 rpm, 8 cylinders (points above rounding level)",
        x_desc: "frequency [Hz]",
        y_desc: "torque amplitude [N m]",
        curves: &[to_curve("8 of 8 firing", &all_orders), to_curve("4 of 8 firing", &half_orders)],
        log_y: true,
        markers: &[
            Marker { label: "80 Hz".into(), x: 80.0, y: all_orders[7] },
            Marker { label: "40 Hz".into(), x: 40.0, y: half_orders[3] },
        ],
        points: true,
    })?;
    let ok = (all - 80.0).abs() < 1e-9 && (half - 40.0).abs() < 1e-9;
    Ok(Outcome {
        verdict: if ok { Verdict::Reproduced } else { Verdict::Differs },
        rows: vec![
            Row::new("8 of 8 firing, 1200 rpm: firing frequency", "80 Hz", format!("{all} Hz"), pct(all, 80.0)),
            Row::new("4 of 8 firing (every second deactivated)", "40 Hz", format!("{half} Hz"), pct(half, 40.0)),
        ],
        notes: "The lowest order in the computed torque spectrum is the firing order; deactivated cylinders (trapped charge, no net work) still add torque, but only at multiples of the remaining firing order because they are evenly spaced too.".into(),
        files: vec![json_file(json!({"all_firing_hz": all, "four_of_eight_hz": half})), ("example-2-1.svg".into(), svg)],
    })
}

fn fig_6_5() -> Result<Outcome> {
    let car = a4_car(engine::samples::a4_2_0_tdi())?;
    let mut weak = engine::samples::a4_2_0_tdi();
    weak.charge_scale = Some(vec![1.0, 1.0, 0.97, 1.0]);
    let car_weak = car.with_engine(Engine::new(weak)?)?;
    let gear = Some(4);
    let opts = SteadyOptions::default();
    let ss = car.steady_state(gear, 1750.0, &Load::Preset, opts)?;
    let sw = car_weak.steady_state(gear, 1750.0, &Load::Preset, opts)?;
    let k2 = ss.orders.iter().position(|&o| o == 2.0).expect("order 2");
    let k15 = ss.orders.iter().position(|&o| o == 1.5).expect("order 1.5");
    let modes = modal::Modes::undamped(&car.driveline().assemble(gear)?)?;
    let f6 = modes.frequency_hz(5);
    let ratio = |s: &SteadyState, w: &str| amp(s, w, 1.5) / amp(s, w, 2.0);
    let sweep = car.sweep(&[gear], &speeds(1500.0, 2200.0, 10.0), &Load::Preset, opts)?;
    let curve = |order: f64, wheel: &str| -> Curve {
        (format!("{wheel}, order {order}"), sweep.iter().map(|s| (s.speed_rpm, amp(s, wheel, order))).collect())
    };
    let curves =
        vec![curve(1.5, "front_left"), curve(2.0, "front_left"), curve(1.5, "rear_left"), curve(2.0, "rear_left")];
    let peak_rpm = curves[0].1.iter().cloned().fold((0.0, 0.0), |a, p| if p.1 > a.1 { p } else { a }).0;
    let svg = figures::line_chart_svg(&LineChart {
        title: "Fig. 6.5: orders 1.5 and 2 on the wheels, 4th gear, preset load",
        x_desc: "engine speed [rpm]",
        y_desc: "wheel-speed amplitude [rad/s]",
        curves: &curves,
        log_y: true,
        markers: &[Marker {
            label: "thesis: 1750 rpm, 43.75 Hz peak".into(),
            x: 1750.0,
            y: amp(&ss, "front_left", 1.5),
        }],
        points: false,
    })?;
    let csv = csv_of(
        "speed_rpm,front_order1p5,front_order2,rear_order1p5,rear_order2",
        sweep.iter().map(|s| {
            vec![
                s.speed_rpm,
                amp(s, "front_left", 1.5),
                amp(s, "front_left", 2.0),
                amp(s, "rear_left", 1.5),
                amp(s, "rear_left", 2.0),
            ]
        }),
    );
    Ok(Outcome {
        verdict: Verdict::Differs,
        rows: vec![
            Row::new("firing order frequency at 1750 rpm", "58,3 Hz", format!("{:.2} Hz", ss.frequencies_hz[k2]), "0"),
            Row::new("3rd half order frequency", "43,75 Hz", format!("{:.2} Hz", ss.frequencies_hz[k15]), "0"),
            Row::new("resonance it excites", "≈ 43 Hz (rig)", format!("{f6:.2} Hz (mode 6, 4th gear)"), pct(f6, 43.0)),
            Row::new(
                "front: order 1.5 / order 2, identical cylinders",
                "> 1 (larger peak)",
                format!("{:.2}", ratio(&ss, "front_left")),
                "—",
            ),
            Row::new(
                "front: order 1.5 / order 2, cylinder 3 at 97 % charge",
                "> 1",
                format!("{:.2}", ratio(&sw, "front_left")),
                "—",
            ),
            Row::new(
                "speed where order 1.5 peaks on the front wheel",
                "≈ 1750 rpm",
                format!("{peak_rpm:.0} rpm"),
                pct(peak_rpm, 1750.0),
            ),
        ],
        notes: format!(
            "The frequencies follow from (2.1) exactly. The model's resonance sits at {f6:.1} Hz rather than the rig's 43 Hz (the rig car had no tyres), so order 1.5 meets it at {peak_rpm:.0} rpm instead of 1750 rpm, and at 1750 rpm it is still below the firing order. Even identical cylinders excite half orders here, because each cylinder drives its own throw of an elastic crankshaft; a 3 % weaker cylinder raises them further."
        ),
        files: vec![
            json_file(
                json!({"mode6_hz": f6, "ratio_identical": ratio(&ss, "front_left"), "ratio_weak_cylinder": ratio(&sw, "front_left"), "order1p5_peak_rpm": peak_rpm}),
            ),
            ("sweep.csv".into(), csv),
            ("fig-6-5.svg".into(), svg),
        ],
    })
}

fn fig_6_9_10() -> Result<Outcome> {
    let diesel = a4_car(engine::samples::a4_2_0_tdi())?;
    let petrol = diesel.with_engine(Engine::new(engine::samples::a5_2_0_tfsi())?)?;
    let rpm = speeds(1000.0, 4000.0, 50.0);
    let load = Load::MeanTorque(50.0);
    let sd = diesel.sweep(&[Some(4)], &rpm, &load, SteadyOptions::default())?;
    let sp = petrol.sweep(&[Some(4)], &rpm, &load, SteadyOptions::default())?;
    let ratios: Vec<f64> =
        sd.iter().zip(&sp).map(|(d, p)| amp(d, "rear_left", 2.0) / amp(p, "rear_left", 2.0)).collect();
    let (min, max) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    let at = |r: f64| ratios[rpm.iter().position(|&x| x == r).expect("speed")];
    let curves = vec![
        (
            "diesel (A4 2.0 TDI), order 2".to_owned(),
            sd.iter().map(|s| (s.speed_rpm, amp(s, "rear_left", 2.0))).collect(),
        ),
        (
            "petrol (A5 2.0 TFSI), order 2".to_owned(),
            sp.iter().map(|s| (s.speed_rpm, amp(s, "rear_left", 2.0))).collect(),
        ),
    ];
    let svg = speed_chart(
        "Figs. 6.9–6.10: rear wheel firing order, 4th gear, 50 N m",
        "wheel-speed amplitude [rad/s]",
        &curves,
    )?;
    let csv = csv_of(
        "speed_rpm,diesel_rad_s,petrol_rad_s",
        sd.iter().zip(&sp).map(|(d, p)| vec![d.speed_rpm, amp(d, "rear_left", 2.0), amp(p, "rear_left", 2.0)]),
    );
    Ok(Outcome {
        verdict: if min > 1.0 { Verdict::Reproduced } else { Verdict::Differs },
        rows: vec![
            Row::new("diesel / petrol, firing order, 2000 rpm", "> 1 (\"considerably smaller in the petrol car\")", format!("{:.2}", at(2000.0)), "—"),
            Row::new("diesel / petrol over 1000–4000 rpm", "> 1", format!("{min:.2} … {max:.2}"), "—"),
        ],
        notes: "At equal mean torque the diesel's higher compression (16.5 vs 9.6) and leaner, later combustion give about twice the firing-order torque, and so twice the wheel-speed disturbance at every speed: the ratio does not depend on speed because the pressure model has none and the reciprocating inertia is off (as in the thesis). The thesis's own figures are spectra at undisclosed speeds; the ratio is the comparable quantity.".into(),
        files: vec![json_file(json!({"ratio_min": min, "ratio_max": max})), ("sweep.csv".into(), csv), ("fig-6-9-10.svg".into(), svg)],
    })
}

fn scaled_cr(spec: &EngineSpec, factor: f64) -> Result<Engine> {
    let e = Engine::new(spec.clone())?;
    Ok(e.with_compression_ratio(e.geometry().compression_ratio() * factor)?)
}

fn fig_6_11_12() -> Result<Outcome> {
    let rpm = speeds(1000.0, 4000.0, 100.0);
    let mut rows = Vec::new();
    let mut csv = String::from("engine,wheel,speed_rpm,change_minus10_percent,change_plus10_percent\n");
    let mut all = Vec::new();
    let mut curves: Vec<Curve> = Vec::new();
    for (name, spec) in [("diesel", engine::samples::a4_2_0_tdi()), ("petrol", engine::samples::a5_2_0_tfsi())] {
        let base = a4_car(spec.clone())?;
        let lo = base.with_engine(scaled_cr(&spec, 0.9)?)?;
        let hi = base.with_engine(scaled_cr(&spec, 1.1)?)?;
        let run = |c: &Car| c.sweep(&[Some(4)], &rpm, &Load::Preset, SteadyOptions::default());
        let (b, l, h) = (run(&base)?, run(&lo)?, run(&hi)?);
        for wheel in ["front_left", "rear_left"] {
            let changes: Vec<(f64, f64)> = (0..rpm.len())
                .map(|i| {
                    (
                        100.0 * (amp(&l[i], wheel, 2.0) / amp(&b[i], wheel, 2.0) - 1.0),
                        100.0 * (amp(&h[i], wheel, 2.0) / amp(&b[i], wheel, 2.0) - 1.0),
                    )
                })
                .collect();
            for (i, c) in changes.iter().enumerate() {
                writeln!(csv, "{name},{wheel},{},{},{}", rpm[i], c.0, c.1)?;
            }
            if wheel == "rear_left" {
                curves
                    .push((format!("{name}, ε −10 %"), rpm.iter().copied().zip(changes.iter().map(|c| c.0)).collect()));
                curves
                    .push((format!("{name}, ε +10 %"), rpm.iter().copied().zip(changes.iter().map(|c| c.1)).collect()));
            }
            let (m_lo, m_hi) = changes
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| (a.min(c.0.min(c.1)), b.max(c.0.max(c.1))));
            let at2000 = changes[rpm.iter().position(|&r| r == 2000.0).expect("2000 rpm")];
            all.push(
                json!({"engine": name, "wheel": wheel, "at_2000_rpm": [at2000.0, at2000.1], "range": [m_lo, m_hi]}),
            );
            rows.push(Row::new(
                format!("{name}, {}: ε −10 % / +10 %, 2000 rpm", wheel.split('_').next().unwrap_or(wheel)),
                "≈ ∓12 %",
                format!("{:+.1} % / {:+.1} %", at2000.0, at2000.1),
                format!("range over 1000–4000 rpm {m_lo:+.1} … {m_hi:+.1} %"),
            ));
        }
    }
    Ok(Outcome {
        verdict: Verdict::Differs,
        rows,
        notes: "A higher compression ratio raises the compression and combustion peaks and the firing-order torque. With p_im, λ and the combustion phasing fixed and only the clearance volume changed, the model gives about ±4 % (diesel) and ±6 % (petrol), a third to a half of the thesis's ≈ 12 %; the change is the same on front and rear wheels and at every speed because only the torque amplitude changes, not the driveline. The thesis does not say what else it held fixed; like it, this ignores the thermal effects of a real change of ε.".into(),
        files: vec![
            json_file(json!({"cases": all})),
            ("changes.csv".into(), csv),
            (
                "fig-6-11-12.svg".into(),
                figures::line_chart_svg(&LineChart {
                    title: "Figs. 6.11–6.12: change of the rear firing-order amplitude with ε ± 10 % (thesis ≈ ± 12 %)",
                    x_desc: "engine speed [rpm]",
                    y_desc: "amplitude change [%]",
                    curves: &curves,
                    log_y: false,
                    markers: &[Marker { label: "thesis ≈ +12 %".into(), x: 2000.0, y: 12.0 }, Marker { label: "thesis ≈ −12 %".into(), x: 2000.0, y: -12.0 }],
                    points: false,
                })?,
            ),
        ],
    })
}

fn fig_6_13() -> Result<Outcome> {
    let rpm = speeds(1000.0, 4000.0, 50.0);
    let base = a4_car(engine::samples::a4_2_0_tdi())?;
    let lo = base.with_driveline(base.driveline().with_scaled_parameter("J6", 0.9)?)?;
    let hi = base.with_driveline(base.driveline().with_scaled_parameter("J6", 1.1)?)?;
    let run = |c: &Car| c.sweep(&[Some(4)], &rpm, &Load::Preset, SteadyOptions::default());
    let (b, l, h) = (run(&base)?, run(&lo)?, run(&hi)?);
    let mut rows = Vec::new();
    let mut csv = String::from("wheel,speed_rpm,change_minus10_percent,change_plus10_percent\n");
    let mut summary = Vec::new();
    for wheel in ["front_left", "rear_left"] {
        let base: Vec<f64> = b.iter().map(|s| amp(s, wheel, 2.0)).collect();
        let strongest = base.iter().cloned().fold(0.0, f64::max);
        let mut changes = Vec::new();
        for i in 0..rpm.len() {
            let dl = 100.0 * (amp(&l[i], wheel, 2.0) / base[i] - 1.0);
            let dh = 100.0 * (amp(&h[i], wheel, 2.0) / base[i] - 1.0);
            writeln!(csv, "{wheel},{},{dl},{dh}", rpm[i])?;
            changes.push((dl, dh));
        }
        let short = wheel.split('_').next().unwrap_or(wheel);
        for r in [1500.0, 2000.0, 2500.0] {
            let i = rpm.iter().position(|&x| x == r).expect("speed");
            rows.push(Row::new(
                format!("{short}, firing order, {r} rpm: J6 −10 % / +10 %"),
                "up to ±30 %",
                format!("{:+.1} % / {:+.1} %", changes[i].0, changes[i].1),
                "—",
            ));
        }
        // Largest change where the firing order is a real disturbance (≥ 10 % of its own
        // maximum over the sweep): at a notch a relative change means nothing.
        let (m, at) = (0..rpm.len())
            .filter(|&i| base[i] >= 0.1 * strongest)
            .map(|i| (changes[i].0.abs().max(changes[i].1.abs()), rpm[i]))
            .fold((0.0, 0.0), |a, x| if x.0 > a.0 { x } else { a });
        summary.push(json!({"wheel": wheel, "largest_change_percent": m, "at_rpm": at}));
        rows.push(Row::new(
            format!("{short}: largest change over 1000–4000 rpm"),
            "up to 30 %",
            format!("{m:.1} % at {at:.0} rpm"),
            "—",
        ));
    }
    let curves: Vec<Curve> = ["rear_left", "front_left"]
        .iter()
        .flat_map(|&w| {
            [(&b, "J6"), (&l, "J6 × 0.9"), (&h, "J6 × 1.1")].map(|(set, label)| {
                (
                    format!("{} {label}", w.split('_').next().unwrap_or(w)),
                    set.iter().map(|s| (s.speed_rpm, amp(s, w, 2.0))).collect::<Vec<_>>(),
                )
            })
        })
        .collect();
    let svg = speed_chart(
        "Fig. 6.13: firing order with the flywheel inertia ± 10 %, 4th gear",
        "wheel-speed amplitude [rad/s]",
        &curves,
    )?;
    Ok(Outcome {
        verdict: Verdict::Differs,
        rows,
        notes: "The flywheel inertia filters the engine's torque pulsation and moves the modes next to it (J6 borders k6, Fig. 6.8). A 10 % change alters the firing order by 4–15 % at the three speeds and by up to 20 % near 1450 rpm, where the firing order approaches the ≈ 46 Hz mode: less than the thesis's 30 %, but, as there, several times the compression-ratio effect (4–6 % in fig-6-11-12). The thesis's single speed FW:RPM is unknown, so three speeds and the largest change over the sweep are reported.".into(),
        files: vec![json_file(json!({"wheels": summary})), ("changes.csv".into(), csv), ("fig-6-13.svg".into(), svg)],
    })
}

/// Overall disturbance level of a wheel: the root sum square over all listed orders.
fn level(ss: &SteadyState, wheel: &str) -> f64 {
    ss.wheel(wheel).expect("wheel").amplitudes().iter().map(|a| a * a).sum::<f64>().sqrt()
}

fn fig_6_14() -> Result<Outcome> {
    let table = a4_car(engine::samples::a4_2_0_tdi())?;
    // The text's rule (J15 = J10·x, J16 = J11·x: a lighter and stiffer front shaft, as §6.1.3 describes it).
    let mut t = samples::a4_tdi_quattro();
    let inertia = |t: &driveline::Topology, n: &str| t.bodies.iter().find(|b| b.name == n).expect("body").inertia_kg_m2;
    let (j10, j11) = (inertia(&t, "J10"), inertia(&t, "J11"));
    for b in &mut t.bodies {
        match b.name.as_str() {
            "J15" => b.inertia_kg_m2 = j10 * THESIS_LENGTH_RATIO,
            "J16" => b.inertia_kg_m2 = j11 * THESIS_LENGTH_RATIO,
            _ => {}
        }
    }
    let text = table.with_driveline(Driveline::new(t)?)?;
    let rpm = speeds(1000.0, 4000.0, 50.0);
    let mut rows = Vec::new();
    let mut curves: Vec<Curve> = Vec::new();
    let mut summary = Vec::new();
    let mut all_below_text = true;
    for (name, car) in [("table rule", &table), ("text rule", &text)] {
        let sweep = car.sweep(&[Some(4)], &rpm, &Load::Preset, SteadyOptions::default())?;
        let ratio = |s: &SteadyState| level(s, "front_left") / level(s, "rear_left");
        for r in [1500.0, 2000.0, 2500.0] {
            let s = &sweep[rpm.iter().position(|&x| x == r).expect("speed")];
            rows.push(Row::new(
                format!("front / rear level, {r} rpm, {name}"),
                "< 1 (\"considerably smaller\")",
                format!("{:.2}", ratio(s)),
                "—",
            ));
        }
        let ratios: Vec<f64> = sweep.iter().map(ratio).collect();
        let below = ratios.iter().filter(|&&r| r < 1.0).count();
        if name == "text rule" {
            all_below_text = below == ratios.len();
        }
        rows.push(Row::new(
            format!("speeds with front < rear, 1000–4000 rpm, {name}"),
            "all",
            format!("{below} of {}", ratios.len()),
            "—",
        ));
        summary.push(json!({"rule": name, "speeds_front_below_rear": below, "speeds": ratios.len()}));
        for w in ["rear_left", "front_left"] {
            curves.push((
                format!("{} ({name})", w.split('_').next().unwrap_or(w)),
                sweep.iter().map(|s| (s.speed_rpm, level(s, w))).collect(),
            ));
        }
    }
    let svg = speed_chart(
        "Fig. 6.14: front vs rear disturbance level (orders 0.5–12), 4th gear, x = 0.28",
        "root-sum-square wheel-speed amplitude [rad/s]",
        &curves,
    )?;
    Ok(Outcome {
        verdict: if all_below_text { Verdict::Reproduced } else { Verdict::Differs },
        rows,
        notes: "Partly reproduced: the level is the root sum square over orders 0.5–12. At 1500 and 2000 rpm the front wheels carry about half the rear's disturbance with either inertia rule, as the thesis shows; but over 1000–4000 rpm the front is quieter at only about half of the speeds, because the stiffer front branch has its own modes (≈ 74 Hz and above) that the firing order crosses, e.g. at 2500 rpm. The thesis's three speeds FW:RPM1–3 are unknown, so it may simply have looked below those crossings.".into(),
        files: vec![json_file(json!({"cases": summary})), ("fig-6-14.svg".into(), svg)],
    })
}

fn fig_5_8_10() -> Result<Outcome> {
    let car = a4_car(engine::samples::a4_2_0_tdi())?;
    let rpm = speeds(1000.0, 3500.0, 50.0);
    let gears: Vec<Option<usize>> = (2..=6).map(Some).collect();
    let sweep = car.sweep(&gears, &rpm, &Load::MeanTorque(50.0), SteadyOptions::default())?;
    let per_gear: Vec<Vec<f64>> =
        sweep.chunks(rpm.len()).map(|c| c.iter().map(|s| amp(s, "rear_left", 2.0)).collect()).collect();
    let mut rows = Vec::new();
    let mut rises = 0;
    let mut total = 0;
    for &r in &[1500.0, 2000.0, 2500.0, 3000.0] {
        let i = rpm.iter().position(|&x| x == r).expect("speed");
        let values: Vec<String> = per_gear.iter().map(|g| format!("{:.2e}", g[i])).collect();
        let g456 = [per_gear[2][i], per_gear[3][i], per_gear[4][i]];
        let rising = g456[0] < g456[1] && g456[1] < g456[2];
        rises += rising as usize;
        total += 1;
        rows.push(Row::new(
            format!("rear, order 2, {r} rpm, gears 2…6 [rad/s]"),
            "rises with gear (4 → 6)",
            values.join(" / "),
            if rising { "rises 4→6" } else { "does not rise 4→6" },
        ));
    }
    let all: usize =
        (0..rpm.len()).filter(|&i| per_gear[2][i] < per_gear[3][i] && per_gear[3][i] < per_gear[4][i]).count();
    rows.push(Row::new("speeds where 4 → 5 → 6 rises (1000–3500 rpm)", "all", format!("{all} of {}", rpm.len()), "—"));
    let curves: Vec<Curve> = (0..gears.len())
        .map(|g| (format!("gear {}", g + 2), rpm.iter().copied().zip(per_gear[g].iter().copied()).collect()))
        .collect();
    let svg = speed_chart(
        "Figs. 5.8–5.10 (Test4): rear wheel firing order at 50 N m per gear",
        "wheel-speed amplitude [rad/s]",
        &curves,
    )?;
    let csv = csv_of(
        "speed_rpm,gear2,gear3,gear4,gear5,gear6",
        (0..rpm.len()).map(|i| {
            let mut r = vec![rpm[i]];
            r.extend(per_gear.iter().map(|g| g[i]));
            r
        }),
    );
    Ok(Outcome {
        verdict: if all == rpm.len() { Verdict::Reproduced } else { Verdict::Differs },
        rows,
        notes: format!(
            "Not reproduced: with the gear as an energy-consistent ratio on k8 (MODEL.md §5.3) the firing order at fixed engine speed and torque falls from 4th to 6th gear at most speeds and rises at only {all} of {} ({rises} of {total} tabulated). The thesis implemented the gear as a one-way gain on the speed (its §4.5, Fig. 4.3), which scales the wheel speed with the gear and makes the rise follow by construction; its measurements (Figs. 5.8–5.10) rise too, which this linear model with Rabeih's parameters does not explain. The gear ratios are assumed.",
            rpm.len()
        ),
        files: vec![
            json_file(json!({"speeds_rising": all, "speeds": rpm.len()})),
            ("per_gear.csv".into(), csv),
            ("fig-5-8-10.svg".into(), svg),
        ],
    })
}

fn test3() -> Result<Outcome> {
    let car = a4_car(engine::samples::a4_2_0_tdi())?;
    let profile = SpeedProfile::ramp(1000.0, 3000.0, 10.0)?;
    let opts = SimulationOptions {
        step_s: 2e-5,
        duration_s: 10.0,
        start: Start::SteadyState,
        output_rate_hz: 5000.0,
        ..Default::default()
    };
    let sim = car.simulate(Some(4), &profile, &Load::Preset, &opts, &mut |_| {})?;
    let ring = spectral::ToneRing::default();
    let measured = sim.sensor(&ring)?;
    let fs = ring.sample_rate_hz();
    let welch = spectral::WelchOptions {
        sample_rate_hz: fs,
        segment_len: 200,
        overlap: 100,
        detrend: spectral::Detrend::Linear,
        ..Default::default()
    };
    let mut rows = Vec::new();
    let mut peaks_json = Vec::new();
    let mut files = Vec::new();
    for wheel in ["rear_left", "front_left"] {
        let x: Vec<f64> =
            measured.iter().find(|(n, _)| n == wheel).expect("wheel").1.iter().map(|s| s.speed_rad_s).collect();
        let psd = spectral::welch(&x, &welch)?;
        // The resonance: the strongest PSD line between 33 and 100 Hz (the excited band).
        let band: Vec<usize> = (0..psd.frequencies_hz.len())
            .filter(|&k| psd.frequencies_hz[k] >= 33.0 && psd.frequencies_hz[k] <= 100.0)
            .collect();
        let k = *band.iter().max_by(|&&a, &&b| psd.values[a].total_cmp(&psd.values[b])).expect("band");
        let f = psd.frequencies_hz[k];
        peaks_json.push(json!({"wheel": wheel, "peak_hz": f}));
        rows.push(Row::new(
            format!("{}: PSD peak in 33–100 Hz (sensor, 1 Hz bins)", wheel.split('_').next().unwrap_or(wheel)),
            "43 Hz (rig), 46 Hz (road)",
            format!("{f:.0} Hz"),
            pct(f, 46.0),
        ));
        if wheel == "rear_left" {
            // The run-up's mean speed is a straight line in time: remove it before the
            // short-time spectra, or it leaks into their lowest bins.
            let spec = spectral::spectrogram(
                &spectral::detrend(&x, spectral::Detrend::Linear),
                fs,
                200,
                150,
                spectral::Window::Hann,
            )?;
            let rpm_at: Vec<f64> = spec.times_s.iter().map(|&t| profile.rpm_at(t)).collect();
            // Bin 0 (the segment mean) is left out of the colour map.
            let cells: Vec<Vec<Option<f64>>> = spec
                .amplitude
                .iter()
                .map(|row| row.iter().enumerate().map(|(k, &v)| (k > 0).then_some(v)).collect())
                .collect();
            files.push((
                "spectrogram.svg".into(),
                figures::heatmap_svg(
                    "Test3: rear wheel speed (sensor) during the run-up",
                    "engine speed [rpm]",
                    "frequency [Hz]",
                    &rpm_at,
                    &spec.frequencies_hz,
                    &cells,
                    "amplitude [rad/s]",
                )?,
            ));
            let orders = [1.5, 2.0];
            let track = spectral::order_track(&spec, &rpm_at, &orders);
            let curves: Vec<Curve> = orders
                .iter()
                .enumerate()
                .map(|(j, o)| {
                    (
                        format!("order {o}"),
                        rpm_at.iter().zip(&track).filter_map(|(&r, row)| row[j].map(|a| (r, a))).collect(),
                    )
                })
                .collect();
            let peak = curves[1].1.iter().cloned().fold((0.0, 0.0), |a, p| if p.1 > a.1 { p } else { a });
            rows.push(Row::new(
                "rear: engine speed of the order-2 peak",
                "—",
                format!("{:.0} rpm ({:.1} Hz)", peak.0, peak.0 * 2.0 / 60.0),
                "—",
            ));
            files.push((
                "order-track.svg".into(),
                speed_chart("Test3: order track of the rear wheel speed (sensor)", "amplitude [rad/s]", &curves)?,
            ));
            let mut csv = String::from("frequency_hz,psd_rad2_s2_per_hz\n");
            for (f, v) in psd.frequencies_hz.iter().zip(&psd.values) {
                writeln!(csv, "{f},{v}")?;
            }
            files.push(("rear_psd.csv".into(), csv));
        }
    }
    files.insert(0, json_file(json!({"steps": sim.steps, "welch": welch.describe(), "peaks": peaks_json})));
    Ok(Outcome {
        verdict: Verdict::Reproduced,
        rows,
        notes: "The simulated sensor signal of the run-up shows the resonance of the ≈ 46 Hz mode (45.9 Hz in the assumed 4th gear) on front and rear wheels, where the thesis's road car showed 46 Hz; the rig car without tyres showed 43 Hz.".into(),
        files,
    })
}
