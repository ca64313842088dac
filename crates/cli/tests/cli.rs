//! The `wheelspeed` command line end to end: JSON shapes the issue specifies, and bad input
//! that gets a clear error naming the file and the place (exit code 2, no panic, nothing on
//! stdout).

use std::path::PathBuf;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wheelspeed")).args(args).output().expect("runs")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = run(args);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("valid JSON")
}

fn failure(args: &[&str]) -> String {
    let out = run(args);
    assert_eq!(out.status.code(), Some(2), "stdout: {}", String::from_utf8_lossy(&out.stdout));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "{err}");
    err
}

fn temp_file(name: &str, text: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("wheelspeed-cli-test-{}-{name}", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn modes_json_has_the_specified_fields() {
    let v = json(&["modes", "rabeih-2wd", "--json"]);
    let f = v["natural_frequencies_hz"].as_array().unwrap();
    assert_eq!(f.len(), 14);
    // Table 4.3's first entry, to its printed precision.
    let t = driveline::samples::thesis::TABLE_4_3_HZ[0];
    assert!((f[0].as_f64().unwrap() - t.value).abs() <= t.last_digit);
    let m = &v["modes"][5];
    assert!(m["frequency_hz"].as_f64().unwrap() > 139.0);
    assert!(m["damping_ratio"].as_f64().unwrap() > 0.0);
    let ke: f64 = m["kinetic_energy_share"].as_object().unwrap().values().map(|x| x.as_f64().unwrap()).sum();
    assert!((ke - 1.0).abs() < 1e-12);
    assert!(m["strain_energy_share"]["k6"].is_number());
}

/// Issue 11: a near-massless pulley (J1 = 1e-9 kg m²) used to turn the three lowest modes
/// into 0 Hz "rigid-body" modes. Now: the condensed model's ≈ 4.16, 9.42, 13.44 Hz, every
/// damping ratio a number, each frequency with its accuracy bound, no warning.
#[test]
fn modes_of_a_badly_scaled_model() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/rabeih-2wd.ron")).unwrap();
    let path = temp_file("near-massless-pulley.ron", &text.replacen("inertia_kg_m2: 0.3,", "inertia_kg_m2: 1e-9,", 1));
    let v = json(&["modes", path.to_str().unwrap(), "--json"]);
    let f: Vec<String> = v["natural_frequencies_hz"].as_array().unwrap()[..3]
        .iter()
        .map(|x| format!("{:.2}", x.as_f64().unwrap()))
        .collect();
    assert_eq!(f, ["4.16", "9.42", "13.44"]);
    for m in v["modes"].as_array().unwrap() {
        assert!(m["damping_ratio"].is_number(), "{m}");
        assert!(m["frequency_relative_accuracy"].as_f64().unwrap() < 1e-12);
    }
    assert_eq!(v["warnings"], serde_json::json!([]));
    std::fs::remove_file(path).ok();
}

/// Issue 11: a 1000-body chain (the steel shaft in 999 segments) finishes at once and prints
/// the frequencies a dense solve gives; by default the lowest 30 (with a note), all with
/// `--modes all`, a band with `--max-frequency`.
#[test]
fn modes_of_a_thousand_body_shaft() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/examples/steel-shaft-fixed-free.ron"))
            .unwrap();
    let path = temp_file("shaft-1000.ron", &text.replace("segments: 200,", "segments: 999,"));
    let p = path.to_str().unwrap();
    let out = run(&["modes", p, "--json"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("lowest 30 modes"));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f: Vec<f64> = v["natural_frequencies_hz"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert_eq!(f.len(), 30);
    let line = driveline::Driveline::from_ron_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let asm = line.assemble(None).unwrap();
    let dense = linalg::SymmetricDefiniteEigen::dense(asm.stiffness().as_ref(), asm.mass().as_ref()).unwrap();
    // The dense route's backward error: a small multiple of n ε ‖A‖ on λ (absolute).
    let tol = 64.0 * 1000.0 * f64::EPSILON * dense.values()[999];
    for (i, fi) in f.iter().enumerate() {
        let l = (2.0 * std::f64::consts::PI * fi).powi(2);
        assert!((l - dense.values()[i]).abs() <= tol, "mode {}", i + 1);
    }
    let all = String::from_utf8(run(&["modes", p, "--modes", "all"]).stdout).unwrap();
    assert_eq!(all.lines().filter(|l| l.trim_start().starts_with(char::is_numeric)).count(), 1000);
    let band = json(&["modes", p, "--max-frequency", "3000", "--json"]);
    assert_eq!(band["natural_frequencies_hz"].as_array().unwrap().len(), 2, "794.6 and 2384 Hz");
    assert!(failure(&["modes", p, "--modes", "none"]).contains("`none`"));
    assert!(failure(&["modes", p, "--max-frequency", "-5"]).contains("positive"));
    std::fs::remove_file(path).ok();
}

#[test]
fn modes_in_a_gear_and_the_assumed_label() {
    let v = json(&["modes", "a4-tdi-quattro", "--gear", "4", "--json"]);
    assert_eq!(v["natural_frequencies_hz"].as_array().unwrap().len(), 19);
    assert!(v["gear_description"].as_str().unwrap().contains("assumed"));
    let table = String::from_utf8(run(&["modes", "a4-tdi-quattro", "--gear", "1"]).stdout).unwrap();
    assert!(table.contains("ratio 3.778") && table.contains("assumed"));
}

#[test]
fn sensitivity_json_ranks_k6_and_j12_first() {
    let v = json(&["sensitivity", "rabeih-4wd", "--mode", "6", "--change", "-20%", "--json"]);
    let t = driveline::samples::thesis::TABLE_4_4_HZ[5];
    assert!((v["base_frequency_hz"].as_f64().unwrap() - t.value).abs() <= t.last_digit);
    let entries = v["entries"].as_array().unwrap();
    let top: Vec<&str> = entries.iter().take(2).map(|e| e["parameter"].as_str().unwrap()).collect();
    assert!(top.contains(&"k6") && top.contains(&"J12"));
    for key in ["frequency_hz", "change_percent", "derivative_hz_per_unit"] {
        assert!(entries[0][key].is_number(), "{key}");
    }
    let changes: Vec<f64> = entries.iter().map(|e| e["change_percent"].as_f64().unwrap().abs()).collect();
    // Ranked by |change_percent|; changes within the ranking resolution are ties (symmetric
    // twins such as the two rear half shafts), ordered by name.
    assert!(changes.windows(2).all(|w| w[0] >= w[1] - modal::RANK_RESOLUTION_PERCENT), "ranked by |change_percent|");
}

/// `--parameter-set thesis`: the same schema, the thesis's independent parameters (Table 4.2:
/// J1…J14, k1…k15 and x), each with the derived values it moves.
#[test]
fn sensitivity_in_the_thesis_parameter_set() {
    let v =
        json(&["sensitivity", "rabeih-4wd", "--mode", "6", "--change", "-20%", "--parameter-set", "thesis", "--json"]);
    assert_eq!(v["parameter_set"], "thesis");
    let entries = v["entries"].as_array().unwrap();
    assert_eq!(entries.len(), 30);
    let names: Vec<&str> = entries.iter().map(|e| e["parameter"].as_str().unwrap()).collect();
    assert!(names.contains(&"x") && !names.contains(&"J17"));
    let j12 = entries.iter().find(|e| e["parameter"] == "J12").unwrap();
    assert_eq!(j12["moves"], serde_json::json!(["J12", "J17"]));
    for key in ["kind", "value", "frequency_hz", "change_percent", "derivative_hz_per_unit", "elasticity", "mac"] {
        assert!(!j12[key].is_null(), "{key}");
    }
    let default = json(&["sensitivity", "rabeih-4wd", "--mode", "6", "--json"]);
    assert_eq!(default["parameter_set"], "elements");
    assert_eq!(default["entries"].as_array().unwrap().len(), 41);
    let err = failure(&["sensitivity", "rabeih-4wd", "--mode", "6", "--parameter-set", "rabeih"]);
    assert!(err.contains("--parameter-set rabeih") && err.contains("elements, thesis"), "{err}");
}

#[test]
fn presets_lists_every_preset() {
    let out = String::from_utf8(run(&["presets"]).stdout).unwrap();
    for name in
        ["rabeih-2wd", "rabeih-4wd", "rabeih-4wd-text", "a4-tdi-quattro", "gm-family2-si", "a4-2.0-tdi", "a5-2.0-tfsi"]
    {
        assert!(out.lines().any(|l| l.trim_start().starts_with(&format!("{name} "))), "{name} missing");
    }
}

#[test]
fn unknown_vehicle() {
    let err = failure(&["modes", "no-such-car"]);
    assert!(err.contains("no-such-car") && err.contains("rabeih-2wd"), "{err}");
}

#[test]
fn missing_gear_and_bad_gear() {
    assert!(failure(&["modes", "a4-tdi-quattro"]).contains("--gear 1..6"));
    assert!(failure(&["modes", "a4-tdi-quattro", "--gear", "7"]).contains("gears 1 to 6"));
    assert!(failure(&["modes", "rabeih-2wd", "--gear", "2"]).contains("no gearbox"));
}

fn broken_preset(find: &str, replace: &str, name: &str) -> PathBuf {
    let text = include_str!("../../../data/rabeih-2wd.ron");
    assert!(text.contains(find), "fixture text `{find}` not in preset");
    temp_file(name, &text.replacen(find, replace, 1))
}

#[test]
fn bad_files_name_the_file_and_the_place() {
    let cases = [
        ("to: \"J3\"", "to: \"J33\"", "unknown.ron", "names unknown body `J33`"),
        ("inertia_kg_m2: 0.3", "inertia_kg_m2: -0.3", "negative-inertia.ron", "body `J1` has inertia_kg_m2 = -0.3"),
        ("stiffness_nm_per_rad: 200000.0", "stiffness_nm_per_rad: -1.0", "negative-k.ron", "element `k1`"),
        ("inertia_kg_m2: 0.3", "inertia_kg_m2: NaN", "nan.ron", "must be finite"),
        (
            "inertia_kg_m2: 0.3,",
            "inertia_kg_m2: 0.3, colour: 1,",
            "unknown-field.ron",
            ":11:33: Unexpected field named `colour`",
        ),
    ];
    for (find, replace, name, expected) in cases {
        let path = broken_preset(find, replace, name);
        let err = failure(&["modes", path.to_str().unwrap()]);
        assert!(err.contains(path.to_str().unwrap()), "{err}");
        assert!(err.contains(expected), "{name}: {err}");
        std::fs::remove_file(path).ok();
    }
}

#[test]
fn a_floating_part_is_named() {
    // Cut the propeller shaft: J11…J14 keep their tyres, J1…J10 float.
    let path = broken_preset("stiffness_nm_per_rad: 100000.0", "stiffness_nm_per_rad: 0.0", "cut.ron");
    let err = failure(&["modes", path.to_str().unwrap()]);
    assert!(err.contains("not connected") && err.contains("`J1`"), "{err}");
    std::fs::remove_file(path).ok();
}

#[test]
fn bad_sensitivity_arguments() {
    assert!(failure(&["sensitivity", "rabeih-2wd", "--mode", "15"]).contains("modes 1 to 14"));
    assert!(failure(&["sensitivity", "rabeih-2wd", "--mode", "2", "--change", "-100%"]).contains("-100%"));
}

#[test]
fn pressure_json_has_the_specified_fields() {
    let v = json(&["pressure", "a4-2.0-tdi", "--json"]);
    for field in ["peak_pressure_pa", "peak_angle_deg", "imep_pa", "mean_torque_nm", "t_ivc_k", "t_residual_k"] {
        assert!(v[field].as_f64().is_some_and(f64::is_finite), "{field}: {}", v[field]);
    }
    // Firing-TDC convention: a diesel peaks a little after TDC.
    let peak = v["peak_angle_deg"].as_f64().unwrap();
    assert!(peak > 0.0 && peak < 30.0, "{peak}");
    assert_eq!(v["phases"].as_array().unwrap().len(), 5);
    // The load option moves the operating point: a 50 N m target is met.
    let v = json(&["pressure", "a5-2.0-tfsi", "--load", "50Nm", "--json"]);
    assert!((v["mean_torque_nm"].as_f64().unwrap() - 50.0).abs() < 1e-6);
}

#[test]
fn torque_json_lists_order_amplitudes_and_cylinder_states_matter() {
    let amplitudes = |v: &serde_json::Value| -> Vec<(f64, f64)> {
        v["order_amplitudes_nm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|o| (o["order"].as_f64().unwrap(), o["amplitude_nm"].as_f64().unwrap()))
            .collect()
    };
    let healthy = amplitudes(&json(&["torque", "a4-2.0-tdi", "--json"]));
    assert_eq!(healthy[0].0, 0.5);
    let firing = healthy.iter().find(|o| o.0 == 2.0).unwrap().1;
    // Identical cylinders: engine order 0.5 vanishes to solver precision; with a misfire it
    // is a sizeable fraction of the firing order.
    assert!(healthy[0].1 < 1e-9 * firing);
    let misfire = amplitudes(&json(&["torque", "a4-2.0-tdi", "--cylinders", "FFMF", "--json"]));
    assert!(misfire[0].1 > 0.1 * firing);
}

#[test]
fn engine_files_are_written_whole_or_not_at_all() {
    let dir = std::env::temp_dir().join(format!("wheelspeed-cli-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, svg) = (dir.join("p.csv"), dir.join("p.svg"));
    let out = run(&["pressure", "gm-family2-si", "--csv", csv.to_str().unwrap(), "--svg", svg.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("crank_angle_deg,pressure_pa"));
    assert_eq!(text.lines().count(), 1 + 1440);
    let picture = std::fs::read_to_string(&svg).unwrap();
    assert!(picture.contains("<svg") && picture.contains("cylinder pressure [bar]") && picture.contains("combustion"));
    let tsvg = dir.join("t.svg");
    let out = run(&["torque", "a5-2.0-tfsi", "--svg", tsvg.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(std::fs::read_to_string(&tsvg).unwrap().contains("amplitude [N m]"));
    // A bad load fails before anything is written.
    let never = dir.join("never.svg");
    let err = failure(&["torque", "a5-2.0-tfsi", "--load", "900Nm", "--svg", never.to_str().unwrap()]);
    assert!(err.contains("unreachable") && err.contains("N m"), "{err}");
    assert!(!never.exists());
    // An unwritable destination is named.
    let err = failure(&["pressure", "a5-2.0-tfsi", "--csv", dir.join("no/such/dir/p.csv").to_str().unwrap()]);
    assert!(err.contains("p.csv"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_engine_input_is_named() {
    let err = failure(&["pressure", "no-such-engine"]);
    assert!(err.contains("a4-2.0-tdi"), "{err}");
    let err = failure(&["torque", "a4-2.0-tdi", "--rpm", "0"]);
    assert!(err.contains("--rpm"), "{err}");
    let err = failure(&["torque", "a4-2.0-tdi", "--rpm", "NaN"]);
    assert!(err.contains("--rpm"), "{err}");
    let err = failure(&["torque", "a4-2.0-tdi", "--cylinders", "FFX"]);
    assert!(err.contains("F (firing)"), "{err}");
    let err = failure(&["torque", "a4-2.0-tdi", "--load", "lots"]);
    assert!(err.contains("--load"), "{err}");
    let text =
        std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/engines/a4-2.0-tdi.ron"))
            .unwrap();
    let bad = temp_file("engine-bad.ron", &text.replace("rapid_burn_deg: 24.0", "rapid_burn_deg: -24.0"));
    let err = failure(&["pressure", bad.to_str().unwrap()]);
    assert!(err.contains("combustion.rapid_burn_deg") && err.contains("positive"), "{err}");
    let bad = temp_file("engine-typo.ron", &text.replace("bore_m", "bore_mm"));
    let err = failure(&["pressure", bad.to_str().unwrap()]);
    assert!(err.contains("engine-typo.ron:") && err.contains("bore_mm"), "{err}");
}

#[test]
fn spectrum_json_lists_orders_per_wheel() {
    let v = json(&["spectrum", "a4-tdi-quattro", "--rpm", "1750", "--gear", "4", "--load", "50Nm", "--json"]);
    assert_eq!(v["speed_rpm"], 1750.0);
    assert_eq!(v["gear"], 4);
    assert_eq!(v["engine"], "a4-2.0-tdi", "the vehicle names its default engine");
    let rear = v["wheels"]["rear_left"].as_array().unwrap();
    assert_eq!(rear.len(), 24, "orders 0.5 … 12");
    let firing = rear.iter().find(|o| o["order"] == 2.0).unwrap();
    // Firing order of a four-cylinder engine at 1750 rpm: 58.33 Hz (thesis Fig. 6.5).
    assert!((firing["frequency_hz"].as_f64().unwrap() - 58.333).abs() < 1e-3);
    assert!(firing["amplitude_rad_s"].as_f64().unwrap() > 0.0);
    // Order 4 at 116.7 Hz is seen by the 200 Hz sensor at 83.3 Hz.
    let o4 = rear.iter().find(|o| o["order"] == 4.0).unwrap();
    assert!((o4["sensor_frequency_hz"].as_f64().unwrap() - 83.333).abs() < 1e-3);
    assert!((v["mean_torque_nm"].as_f64().unwrap() - 50.0).abs() < 1e-3);
    let only =
        json(&["spectrum", "a5-tfsi-quattro", "--rpm", "2000", "--gear", "4", "--wheels", "front_left", "--json"]);
    assert_eq!(only["wheels"].as_object().unwrap().len(), 1);
    assert_eq!(only["engine"], "a5-2.0-tfsi");
}

#[test]
fn simulate_and_campbell_run_and_explain_themselves() {
    let v = json(&[
        "simulate",
        "a4-tdi-quattro",
        "--rpm",
        "2000",
        "--gear",
        "4",
        "--duration",
        "0.5",
        "--sensor",
        "--psd",
        "--segment",
        "0.25",
        "--json",
    ]);
    assert!(v["source"].as_str().unwrap().contains("48 teeth"));
    assert!(v["psd"].as_str().unwrap().contains("hann"));
    assert!(v["wheels"]["rear_left"]["mean_rad_s"].as_f64().unwrap() > 0.0);
    let c = json(&["campbell", "a4-tdi-quattro", "--rpm", "1000:3000", "--gear", "4", "--json"]);
    let crossings = c["crossings"].as_array().unwrap();
    // The ≈ 46 Hz mode meets order 1.5 near 1835 rpm in 4th gear (thesis Fig. 6.5's 43.75 Hz at 1750 rpm).
    assert!(crossings.iter().any(|x| x["order"] == 1.5 && (x["frequency_hz"].as_f64().unwrap() - 45.9).abs() < 0.5));
    assert_eq!(c["sensor_nyquist_hz"], 100.0);
}

#[test]
fn bad_response_input_is_named() {
    let err = failure(&["spectrum", "rabeih-4wd", "--rpm", "1500"]);
    assert!(err.contains("--engine"), "{err}");
    let err = failure(&["spectrum", "a4-tdi-quattro", "--rpm", "1500"]);
    assert!(err.contains("--gear"), "{err}");
    let err = failure(&["spectrum", "a4-tdi-quattro", "--rpm", "1500", "--gear", "4", "--wheels", "spare"]);
    assert!(err.contains("spare"), "{err}");
    let err = failure(&["simulate", "a4-tdi-quattro", "--gear", "4"]);
    assert!(err.contains("--rpm") && err.contains("--ramp"), "{err}");
    let err = failure(&["simulate", "a4-tdi-quattro", "--gear", "4", "--ramp", "1000-3000"]);
    assert!(err.contains("FROM_RPM:TO_RPM:SECONDS"), "{err}");
    let err = failure(&["simulate", "a4-tdi-quattro", "--gear", "4", "--rpm", "2000", "--start", "warm"]);
    assert!(err.contains("possible values: rest, static, steady"), "{err}");
    let err = failure(&["simulate", "a4-tdi-quattro", "--gear", "4", "--rpm", "2000", "--duration", "0.00005"]);
    assert!(err.contains("fewer than two samples"), "{err}");
    let err = failure(&[
        "simulate",
        "a4-tdi-quattro",
        "--gear",
        "4",
        "--rpm",
        "2000",
        "--duration",
        "0.002",
        "--sensor",
        "--psd",
    ]);
    assert!(err.contains("PSD") && err.contains("samples"), "{err}");
    let err = failure(&["campbell", "a4-tdi-quattro", "--rpm", "3000:1000"]);
    assert!(err.contains("rpm"), "{err}");
    let err = failure(&["spectrum", "rabeih-4wd", "--rpm", "1500", "--engine", "a4-2.0-tdi", "--teeth", "0"]);
    assert!(err.contains("tooth"), "{err}");
}

#[test]
fn search_pattern_names_sources_and_free_bands() {
    let v = json(&["search-pattern", "a4-tdi-quattro", "--rpm", "1200:2000:50", "--gears", "4", "--json"]);
    assert_eq!(v["options"]["band_hz"][0], 30.0);
    let d = v["disturbances"].as_array().unwrap();
    assert!(!d.is_empty());
    // The firing order crossing the ≈ 46 Hz mode is flagged and attributed to k6 / J12.
    let hit = d
        .iter()
        .find(|x| x["order"] == 2.0 && x["resonance"] == true && x["in_band"] == true)
        .expect("a resonant in-band firing order");
    assert_eq!(hit["mode"]["elements"][0]["name"], "k6");
    assert_eq!(hit["mode"]["bodies"][0]["name"], "J12");
    assert!(hit["amplitude_rad_s"]["front_right"].as_f64().unwrap() > 0.0, "all four wheels");
    assert!(v["free_bands"].is_array());
    let err = failure(&["search-pattern", "a4-tdi-quattro", "--gears", "2-9"]);
    assert!(err.contains("--gears"), "{err}");
    let err = failure(&["search-pattern", "a4-tdi-quattro", "--band", "60:30"]);
    assert!(err.contains("band"), "{err}");
}

/// Issue 14: a vehicle with a tyre model gets the monitor's section: the tyre mode over its
/// pressure, and the estimator's bias per gear × rpm for the road-only reference and each
/// suppression. The model-based cancellation's map is the reference's to 0.05 Hz in every
/// cell (measured ≤ 0.02: the true model removes the engine orders), where the unsuppressed
/// one is not; a vehicle without tyres has no such section.
#[test]
fn report_of_a_tyre_preset_has_the_monitor_section() {
    let dir = tempfile::tempdir().unwrap();
    let out = run(&["report", "a4-tdi-quattro-tyres", "--out", dir.path().to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let html = std::fs::read_to_string(dir.path().join("a4-tdi-quattro-tyres-report.html")).unwrap();
    assert!(html.contains("The tyre-pressure monitor") && html.contains("tyre pressure [bar]"));
    // The maps, in order: reference, reference corrected by the model, none, notch, model,
    // mask; cells by `<td class="num">`.
    let maps: Vec<Vec<f64>> = html
        .split("<table class=\"bias\">")
        .skip(1)
        .map(|t| {
            let t = &t[..t.find("</table>").unwrap()];
            t.split("<td class=\"num\">")
                .skip(1)
                .map(|c| c[..c.find("</td>").unwrap()].parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    assert_eq!(maps.len(), 6);
    assert!(maps.iter().all(|m| m.len() == 6 * 5), "6 gears × 5 speeds");
    let (reference, corrected, none, model, mask) = (&maps[0], &maps[1], &maps[2], &maps[4], &maps[5]);
    // The correction leaves a fraction of the reference's bias wherever it applies (12 s
    // drives: a cell's standard error is ≈ 0.1 Hz), and is absent where the ring holds reports.
    let pairs: Vec<(f64, f64)> =
        reference.iter().zip(corrected).filter(|(_, c)| !c.is_nan()).map(|(r, c)| (*r, *c)).collect();
    assert!(pairs.len() >= 20 && pairs.iter().all(|(_, c)| c.abs() < 0.4), "{corrected:?}");
    assert!(pairs.iter().map(|p| p.1.abs()).sum::<f64>() < 0.25 * pairs.iter().map(|p| p.0.abs()).sum::<f64>());
    // A cell without an estimate (NaN) is one where the ring is too slow for the band (1st gear
    // at 1000 rpm: blind windows), in every map alike.
    let same = |r: &f64, m: &f64| (r.is_nan() && m.is_nan()) || (r - m).abs() <= 0.05;
    assert!(reference.iter().zip(model).all(|(r, m)| same(r, m)), "{reference:?}\n{model:?}");
    assert!(reference[0].is_nan(), "1st gear at 1000 rpm is blind: {reference:?}");
    assert!(reference.iter().zip(none).any(|(r, n)| (r - n).abs() > 1.0), "the engine biases somewhere");
    assert!(mask.iter().any(|c| c.is_nan()), "masking leaves cells without an estimate");
}

#[test]
fn report_is_one_self_contained_html_file() {
    let dir = std::env::temp_dir().join(format!("wheelspeed-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = run(&["report", "a5-tfsi-quattro", "--out", dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let html = std::fs::read_to_string(dir.join("a5-tfsi-quattro-report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.trim_end().ends_with("</html>"));
    assert_eq!(html.matches("<svg").count(), html.matches("</svg>").count());
    assert_eq!(html.matches("<svg").count(), 2 * 6 + 3, "a map and a Campbell diagram per gear, three spectra");
    assert!(
        !html.contains("http://")
            || html.matches("http://").count() == html.matches("http://www.w3.org/2000/svg").count(),
        "no network resources"
    );
    assert!(html.contains("Assumed parameters") && html.contains("assumed"));
    assert!(!html.contains("The tyre-pressure monitor"), "no tyre model, no monitor section");
    std::fs::remove_dir_all(&dir).ok();
}

const EXAMPLE_LOG: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/logs/a4-tdi-quattro-runup-43hz.csv");

/// `fit` of the A4's k6 to the example run on order 2, the start of several tests' arguments.
const FIT_K6: [&str; 8] = ["fit", "a4-tdi-quattro", "--log", EXAMPLE_LOG, "--params", "k6", "--orders", "2"];

/// Issue 13: `orders --json` has `orders` (per wheel and order: speeds and amplitudes) and
/// `resonances` with the specified keys; the example run's resonance is at the rig's 43 Hz
/// (the truth it was generated with), within three of its standard errors.
#[test]
fn orders_of_the_example_run() {
    let v = json(&["orders", EXAMPLE_LOG, "--orders", "2", "--json"]);
    let tracks = v["orders"].as_array().unwrap();
    assert_eq!(tracks.len(), 4, "four wheels, one order");
    assert!(tracks[0]["speeds_rpm"].as_array().unwrap().len() > 50 && tracks[0]["amplitudes_rad_s"].is_array());
    assert!(tracks[0]["method"].as_str().unwrap().contains("least-squares") && tracks[0]["bandwidth_hz"] == 1.0);
    let resonances = v["resonances"].as_array().unwrap();
    assert!(!resonances.is_empty());
    for r in resonances {
        for key in ["wheel", "frequency_hz", "frequency_std_hz", "order", "speed_rpm", "damping_ratio"] {
            assert!(!r[key].is_null(), "{key}");
        }
        let (f, s) = (r["frequency_hz"].as_f64().unwrap(), r["frequency_std_hz"].as_f64().unwrap());
        assert!((f - 43.0).abs() <= 3.0 * s, "{f} ± {s}");
    }
}

/// `--tooth-errors`: the example log's ±0.1 % ring is estimated and removed before tracking
/// (the hidden-truth tests of `logs` check the errors themselves): every wheel reports 48
/// errors and a smaller high-passed RMS (measured 2.8e-2 → 1.7e-2 rad/s at the rear: what is
/// left is the run's vibration), the resonance is still found at the rig's 43 Hz within
/// three standard errors, and `fit` reports the same correction.
#[test]
fn tooth_errors_are_removed_on_request() {
    let v = json(&["orders", EXAMPLE_LOG, "--orders", "2", "--tooth-errors", "--json"]);
    let teeth = v["tooth_errors"].as_array().unwrap();
    assert_eq!(teeth.len(), 4);
    for t in teeth {
        assert_eq!(t["errors_rad"].as_array().unwrap().len(), 48);
        let (before, after) = (t["rms_before_rad_s"].as_f64().unwrap(), t["rms_after_rad_s"].as_f64().unwrap());
        assert!(after < 0.7 * before, "{t}");
    }
    for r in v["resonances"].as_array().unwrap() {
        let (f, s) = (r["frequency_hz"].as_f64().unwrap(), r["frequency_std_hz"].as_f64().unwrap());
        assert!((f - 43.0).abs() <= 3.0 * s, "{f} ± {s}");
    }
    let plain = json(&["orders", EXAMPLE_LOG, "--orders", "2", "--json"]);
    assert!(plain.get("tooth_errors").is_none());
    // No warning on the example; speeds rounded to 0.2 rad/s bury the ring's errors and warn.
    let out = run(&["orders", EXAMPLE_LOG, "--orders", "2", "--tooth-errors"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("removed little"));
    let mut rounded = logs::Log::read_csv(std::path::Path::new(EXAMPLE_LOG), None).unwrap();
    rounded.wheels.iter_mut().flat_map(|(_, v)| v.iter_mut()).for_each(|x| *x = (*x / 0.2).round() * 0.2);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rounded.csv");
    rounded.write_csv(std::fs::File::create(&path).unwrap()).unwrap();
    let out = run(&["orders", path.to_str().unwrap(), "--orders", "2", "--tooth-errors"]);
    assert!(out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("removed little at rear_left") && stderr.contains("rounded"), "{stderr}");
    let fit = json(&[&FIT_K6[..], &["--tooth-errors", "--json"]].concat());
    assert_eq!(fit["tooth_errors"], v["tooth_errors"]);
    assert_eq!(fit["identifiable"], true);
}

/// Issue 13: `fit --json` names its parameters with initial, value, scale and std; the
/// example run gives k6 back (truth × 0.7976) within two of its reported standard errors
/// (the run-up's peak puts the mode at 42.73 ± 0.21 Hz for the truth's 43.0: the resonance
/// route carries that into k6 as 2.1 %, with a 1.7 % standard error), and two parameters for one
/// resonance are refused with `identifiable: false` and no values; `--ron` writes a preset
/// that loads and has the fitted mode.
#[test]
fn fit_to_the_example_run() {
    let dir = tempfile::tempdir().unwrap();
    let ron = dir.path().join("fitted.ron");
    let v = json(&[&FIT_K6[..], &["--ron", ron.to_str().unwrap(), "--json"]].concat());
    let p = &v["parameters"][0];
    assert_eq!(p["name"], "k6");
    let scale = p["scale"].as_f64().unwrap();
    let std = p["std"].as_f64().unwrap() / p["initial"].as_f64().unwrap();
    assert!((scale - 0.7976).abs() <= 2.0 * std && std < 0.03, "{scale} ± {std}");
    assert_eq!(p["value"].as_f64().unwrap(), scale * p["initial"].as_f64().unwrap());
    assert!(p["std"].as_f64().unwrap() > 0.0 && v["identifiable"] == true);
    assert!(v["residual_after"].as_f64().unwrap() < v["residual_before"].as_f64().unwrap());
    let modes = json(&["modes", ron.to_str().unwrap(), "--gear", "4", "--json"]);
    let f6 = modes["natural_frequencies_hz"][5].as_f64().unwrap();
    assert!((f6 - v["resonances"][0]["measured_hz"].as_f64().unwrap()).abs() < 1e-6, "{f6}");
    let two = json(&["fit", "a4-tdi-quattro", "--log", EXAMPLE_LOG, "--params", "k6,J12", "--orders", "2", "--json"]);
    assert_eq!(two["identifiable"], false);
    assert!(two["parameters"].as_array().unwrap().iter().all(|p| p["value"].is_null()));
    assert!(two["reason"].as_str().unwrap().contains("cannot separate"));
    let err = failure(&["fit", "a4-tdi-quattro", "--log", EXAMPLE_LOG, "--params", "k99"]);
    assert!(err.contains("k99"), "{err}");
}

/// Bad logs through the command line: the file and the line are named, exit code 2.
#[test]
fn bad_logs_are_named() {
    let bad = temp_file(
        "backwards.csv",
        "time_s,engine_speed_rpm,rear_left_rad_s\n0,1000,30\n0.005,1000,30\n0.001,1000,30\n",
    );
    let err = failure(&["orders", bad.to_str().unwrap()]);
    assert!(err.contains("backwards.csv:4") && err.contains("time_s"), "{err}");
    let empty = temp_file("empty.csv", "");
    assert!(failure(&["orders", empty.to_str().unwrap()]).contains("empty"));
    let err = failure(&["orders", "/no/such/log.csv"]);
    assert!(err.contains("/no/such/log.csv"), "{err}");
    let garbage = temp_file("garbage.parquet", "time_s,engine_speed_rpm\n");
    let err = failure(&["orders", garbage.to_str().unwrap()]);
    assert!(err.contains("garbage.parquet") && err.contains("not a Parquet log"), "{err}");
}

/// The example run as Parquet gives the CSV's analysis, number for number.
#[test]
fn a_parquet_log_is_analysed_like_its_csv() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.parquet");
    let log = logs::Log::read_csv(std::path::Path::new(EXAMPLE_LOG), None).unwrap();
    log.write_parquet(std::fs::File::create(&path).unwrap()).unwrap();
    let mut from_parquet = json(&["orders", path.to_str().unwrap(), "--orders", "2", "--json"]);
    let mut from_csv = json(&["orders", EXAMPLE_LOG, "--orders", "2", "--json"]);
    from_parquet["log"] = serde_json::Value::Null;
    from_csv["log"] = serde_json::Value::Null;
    assert_eq!(from_parquet, from_csv);
}

/// A 30 s road-only drive of the A4 with tyres in 4th at 2000 rpm, the rear left 20 % low.
const LOSS_ON_THE_ROAD: [&str; 12] = [
    "tpms-sim",
    "a4-tdi-quattro-tyres",
    "--gear",
    "4",
    "--rpm",
    "2000",
    "--duration",
    "30",
    "--pressure-loss",
    "rear_left:20%",
    "--sources",
    "road",
];

/// Issue 14: `tpms-sim --json` has `wheels.<wheel>` with the specified keys and the settings
/// echoed; a 20 % loss at the rear left is detected there and only there (the library's
/// tests check the figures); unknown sources and vehicles without tyres are refused with the
/// fix named.
#[test]
fn tpms_sim_json_and_errors() {
    let v = json(&[&LOSS_ON_THE_ROAD[..], &["--json"]].concat());
    for key in
        ["vehicle", "gear", "rpm", "duration_s", "road", "seed", "sources", "suppress", "pressure_loss", "band_hz"]
    {
        assert!(!v[key].is_null(), "{key}");
    }
    assert_eq!(v["pressure_loss"]["rear_left"], 0.2);
    let rl = &v["wheels"]["rear_left"];
    for key in ["true_resonance_hz", "bias_hz", "std_hz", "usable_share", "estimates"] {
        assert!(!rl[key].is_null(), "{key}");
    }
    assert!(rl["detected_at_s"].is_number());
    for w in ["rear_right", "front_left", "front_right"] {
        assert!(v["wheels"][w]["detected_at_s"].is_null(), "{w}");
    }
    let e = &rl["estimates"][0];
    assert!(e["time_s"].is_number() && e["frequency_hz"].is_number() && e["quality"].is_number());
    assert_eq!(e["blind"], false);
    // The model's predicted reading and the corrected bias (the library's tests check their values).
    assert!(rl["expected_estimate_hz"].is_number() && rl["corrected_bias_hz"].is_number());
    // A ring too slow for the band: its windows are blind, said on stderr, and nothing is estimated.
    let slow = run(&["tpms-sim", "a4-tdi-quattro-tyres", "--gear", "1", "--rpm", "1000", "--duration", "5", "--json"]);
    assert!(slow.status.success(), "{}", String::from_utf8_lossy(&slow.stderr));
    let stderr = String::from_utf8_lossy(&slow.stderr);
    assert!(stderr.contains("windows blind") && stderr.contains("109 teeth per second"), "{stderr}");
    let slow: serde_json::Value = serde_json::from_slice(&slow.stdout).unwrap();
    assert!(slow["wheels"]["rear_left"]["bias_hz"].is_null());
    assert_eq!(slow["wheels"]["rear_left"]["estimates"][0]["blind"], true);
    // A short drive of the tyre preset with `extra` arguments, expected to fail.
    let refused = |vehicle: &str, extra: &[&str]| {
        let base = ["tpms-sim", vehicle, "--gear", "4", "--rpm", "2000", "--duration", "5"];
        failure(&[&base[..], extra].concat())
    };
    let err = refused("a4-tdi-quattro-tyres", &["--sources", "cardans"]);
    assert!(err.contains("cardans") && err.contains("engine, road, cardan, gear_mesh"), "{err}");
    let err = refused("a4-tdi-quattro-tyres", &["--suppress", "filter"]);
    assert!(err.contains("notch") && err.contains("model"), "{err}");
    // Every driveline source and the model-based cancellation run from the command line.
    let all = json(&[
        "tpms-sim",
        "a4-tdi-quattro-tyres",
        "--gear",
        "4",
        "--rpm",
        "1500",
        "--duration",
        "10",
        "--sources",
        "engine,road,cardan,gear_mesh,nonuniformity,tooth_pitch",
        "--suppress",
        "model",
        "--json",
    ]);
    assert_eq!(all["suppress"], "model");
    // The figure: estimates per wheel, the flagged loss, the monitored signal's PSD.
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("tpms.svg");
    let out = run(&[&LOSS_ON_THE_ROAD[..], &["--svg", svg.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let figure = std::fs::read_to_string(&svg).unwrap();
    assert!(figure.starts_with("<svg") && figure.contains("rear_left flagged") && figure.contains("front_right"));
    assert!(figure.contains("PSD"));
    assert_eq!(all["sources"].as_array().unwrap().len(), 6);
    assert!(all["wheels"]["rear_left"]["bias_hz"].is_number());
    let err = refused("a4-tdi-quattro", &[]);
    assert!(err.contains("-tyres"), "{err}");
    let err = refused("a4-tdi-quattro-tyres", &["--pressure-loss", "rear_left"]);
    assert!(err.contains("WHEEL:PERCENT"), "{err}");
}

/// Issue 14: the calibration table as a C99 header compiles with `gcc -std=c99 -Wall
/// -Wextra -Werror -pedantic`, and a C program that prints cells (`%.17g`, exact for a
/// double) reads the JSON's numbers bit for bit; the CSV has one row per cell; a notch at
/// the Nyquist frequency is the identity; the file is written whole or not at all.
#[test]
fn calibration_header_compiles_and_agrees_with_the_json() {
    let dir = tempfile::tempdir().unwrap();
    let at = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let base = ["calibration", "a4-tdi-quattro", "--rpm", "1000:3000:500", "--gears", "3-4", "--orders", "1,2,4"];
    for (format, file) in [("c-header", "cal.h"), ("json", "cal.json"), ("csv", "cal.csv")] {
        let out = run(&[&base[..], &["--format", format, "--out", &at(file)]].concat());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let program = "#include <stdio.h>\n#include \"cal.h\"\nint main(void) {\n  printf(\"%.17g %.17g %.17g %d %d\\n\", \
                   WS_AMPLITUDE_RAD_S[1][2][1][0], WS_PHASE_RAD[0][3][2][3], WS_NOTCH[0][1][1][3], WS_GEAR[1], WS_SPEEDS);\n  \
                   return 0;\n}\n";
    std::fs::write(at("read.c"), program).unwrap();
    let cc = std::process::Command::new("gcc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o", &at("read"), &at("read.c")])
        .output()
        .expect("gcc runs (every CI machine has it)");
    assert!(cc.status.success(), "{}", String::from_utf8_lossy(&cc.stderr));
    let printed = std::process::Command::new(at("read")).output().unwrap();
    let fields: Vec<String> = String::from_utf8(printed.stdout).unwrap().split_whitespace().map(String::from).collect();
    let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(at("cal.json")).unwrap()).unwrap();
    let c = |i: usize| fields[i].parse::<f64>().unwrap();
    assert_eq!(c(0), t["amplitude_rad_s"][1][2][1][0].as_f64().unwrap());
    assert_eq!(c(1), t["phase_rad"][0][3][2][3].as_f64().unwrap());
    assert_eq!(c(2), t["notch"][0][1][1][3].as_f64().unwrap());
    assert_eq!((fields[3].as_str(), fields[4].as_str()), ("4", "5"));
    // 1500 rpm, order 4: 100 Hz, the Nyquist frequency: no notch can sit there.
    assert_eq!(t["notch"][0][1][2], serde_json::json!([1.0, 0.0, 0.0, 0.0, 0.0]));
    assert!(t["amplitude_rad_s"][1][2][1][0].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(at("cal.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 5 * 3);
    // A bad order is refused and nothing is written.
    let err = failure(&[&base[..6], &["--orders", "0.3", "--format", "json", "--out", &at("bad.json")]].concat());
    assert!(err.contains("0.3") && err.contains("0.5"), "{err}");
    assert!(!dir.path().join("bad.json").exists());
    // The driveline sources as further lines: the header still compiles, the JSON names them.
    let tyres = ["calibration", "a4-tdi-quattro-tyres", "--rpm", "1000:2000:500", "--gears", "4", "--orders", "2"];
    for (format, file) in [("c-header", "src.h"), ("json", "src.json")] {
        let path = at(file);
        let out = run(&[&tyres[..], &["--sources", "cardan,gear_mesh", "--format", format, "--out", &path]].concat());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let header = std::fs::read_to_string(at("src.h")).unwrap();
    assert!(header.contains("#define WS_SOURCES 3") && header.contains("1 = cardan k10"), "{header}");
    std::fs::write(at("src.c"), "#include \"src.h\"\nint main(void) { return WS_LINES == 4 ? 0 : 1; }\n").unwrap();
    let cc = std::process::Command::new("gcc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"])
        .args(["-o", &at("src"), &at("src.c")])
        .output()
        .expect("gcc runs");
    assert!(cc.status.success(), "{}", String::from_utf8_lossy(&cc.stderr));
    assert!(std::process::Command::new(at("src")).status().unwrap().success());
    let t: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(at("src.json")).unwrap()).unwrap();
    assert_eq!(t["sources"], serde_json::json!(["cardan k10", "gear_mesh k8", "gear_mesh k11"]));
    let no = at("no.json");
    let err = failure(&[&tyres[..], &["--sources", "tooth_pitch", "--format", "json", "--out", &no]].concat());
    assert!(err.contains("no phase tied to the crank"), "{err}");
}

/// Issue 14: `tpms-sim --drive PROFILE.csv` runs a profile (JSON: `drive`, `rpm` null, each
/// estimate's `masked`), and bad profiles are refused with the file, line and column named;
/// `--drive` and `--rpm` exclude each other and one of them is needed.
#[test]
fn tpms_sim_runs_a_drive_profile() {
    let dir = tempfile::tempdir().unwrap();
    let write = |name: &str, text: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_owned()
    };
    let good = write("run.csv", "time_s,rpm,gear\n0,1200,4\n20,2400,4\n");
    let base = ["tpms-sim", "a4-tdi-quattro-tyres", "--duration", "20"];
    let v = json(&[&base[..], &["--drive", &good, "--suppress", "mask", "--json"]].concat());
    assert_eq!(v["drive"], good.as_str());
    assert!(v["rpm"].is_null());
    assert_eq!(v["gear"], 4);
    let estimates = v["wheels"]["rear_left"]["estimates"].as_array().unwrap();
    assert!(estimates.iter().any(|e| e["masked"] == true) && estimates.iter().any(|e| e["masked"] == false));
    let bad = write("bad.csv", "time_s,rpm,gear\n0,1200,4\n5,fast,4\n");
    let err = failure(&[&base[..], &["--drive", &bad]].concat());
    assert!(err.contains("bad.csv line 3") && err.contains("rpm") && err.contains("fast"), "{err}");
    let unknown = write("unknown.csv", "time_s,rpm,gear,speed\n0,1200,4,1\n");
    let err = failure(&[&base[..], &["--drive", &unknown]].concat());
    assert!(err.contains("unknown column `speed`"), "{err}");
    let backwards = write("back.csv", "time_s,rpm,gear\n0,1200,4\n0,1300,4\n");
    let err = failure(&[&base[..], &["--drive", &backwards]].concat());
    assert!(err.contains("sample 2"), "{err}");
    let err = failure(&[&base[..], &["--drive", &good, "--rpm", "2000"]].concat());
    assert!(err.contains("--rpm") && err.contains("--drive"), "{err}");
    let err = failure(&base);
    assert!(err.contains("--rpm"), "{err}");
}

/// The shipped A4 tolerance specification, from the workspace root.
fn a4_tolerance_spec() -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/tolerances/a4-tdi-quattro-10pct.ron")
        .to_string_lossy()
        .into_owned()
}

#[test]
fn report_with_a_tolerance_study_has_its_section() {
    let dir = tempfile::tempdir().unwrap();
    let spec = a4_tolerance_spec();
    let out = run(&[
        "report",
        "a4-tdi-quattro",
        "--out",
        dir.path().to_str().unwrap(),
        "--tolerance",
        &spec,
        "--tolerance-samples",
        "24",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let html = std::fs::read_to_string(dir.path().join("a4-tdi-quattro-report.html")).unwrap();
    let section = &html[html.find("<h2>Tolerances</h2>").expect("the section")..];
    let table = &section[section.find("<table class=\"tolerance-modes\">").unwrap()..];
    let table = &table[..table.find("</table>").unwrap()];
    let rows: Vec<Vec<f64>> = table
        .split("<tr><td>")
        .skip(1)
        .map(|r| {
            r.split("<td class=\"num\">").skip(1).map(|c| c[..c.find("</td>").unwrap()].parse().unwrap()).collect()
        })
        .collect();
    assert_eq!(rows.len(), 6, "one row per gear");
    // Gear 4's mode nearest 45 Hz is mode 6 at 45.89 Hz (the search pattern's); its band
    // holds the nominal value and is ordered.
    let g4 = &rows[3];
    assert_eq!((g4[0], g4[1]), (6.0, 45.89));
    assert!(g4[2] <= g4[3] && g4[3] <= g4[4] && g4[2] < 45.89 && 45.89 < g4[4], "{g4:?}");
    assert!(section.contains("<table class=\"tolerance-bands\">"));
}

#[test]
fn tolerance_refusals_name_the_file_and_the_fix() {
    let spec = a4_tolerance_spec();
    let err = failure(&["tolerance", "a4-tdi-quattro", "--spec", &spec, "--samples", "4", "--shard", "2/3"]);
    assert!(err.contains("give --out DIR"), "{err}");
    let err = failure(&["tolerance", "a4-tdi-quattro", "--spec", &spec, "--samples", "4", "--shard", "4/3"]);
    assert!(err.contains("1..=3"), "{err}");
    let bad =
        temp_file("bad-spec.ron", "(parameters: [\n  (select: Name(\"k99\"), distribution: Uniform(percent: 5.0))])");
    let err = failure(&["tolerance", "a4-tdi-quattro", "--spec", bad.to_str().unwrap(), "--samples", "4"]);
    assert!(err.contains("bad-spec.ron") && err.contains("no parameter `k99`"), "{err}");
    let broken = temp_file("broken-spec.ron", "(parameters: [\n  (select: Nme(\"k8\"))])");
    let err = failure(&["tolerance", "a4-tdi-quattro", "--spec", broken.to_str().unwrap(), "--samples", "4"]);
    assert!(err.contains("broken-spec.ron:2:"), "{err}");
    let empty = tempfile::tempdir().unwrap();
    let err = failure(&["tolerance-merge", empty.path().to_str().unwrap()]);
    assert!(err.contains("no shard-*.json files"), "{err}");
    let junk = temp_file("shard-1-of-1.json", "{\"header\": 3}");
    let err = failure(&["tolerance-merge", junk.to_str().unwrap()]);
    assert!(err.contains("not a tolerance shard"), "{err}");
}

/// A reader that stops early (`wheelspeed … | head`) closes the pipe: the command ends
/// quietly with success, no panic. The output (the shaft's 200 modes with their shapes,
/// 3.5 MB) is far larger than a pipe's buffer (64 KiB on Linux), so the write meets the
/// closed pipe whatever the timing.
#[test]
fn a_closed_pipe_ends_the_output_quietly() {
    use std::process::Stdio;
    let shaft = concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/examples/steel-shaft-fixed-free.ron");
    let mut child = Command::new(env!("CARGO_BIN_EXE_wheelspeed"))
        .args(["modes", shaft, "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("waits");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "exit {:?}: {err}", out.status.code());
    assert!(!err.contains("panicked"), "{err}");
}
