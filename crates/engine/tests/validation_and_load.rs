//! Bad engine data gets an error that names the field and the fix; load targets are met or
//! reported unreachable with the reachable span (issue 3).

use engine::{Engine, EngineSpec, Error, Geometry, Load, RoadLoad, samples, spec_from_ron_str, spec_to_ron_string};

fn err(spec: EngineSpec) -> Error {
    Engine::new(spec).expect_err("must be rejected")
}

#[test]
fn impossible_geometry_is_rejected() {
    let mut s = samples::a4_2_0_tdi();
    s.geometry = Geometry::BoreStroke { bore_m: 0.081, stroke_m: 0.0955, compression_ratio: 1.0 };
    assert!(matches!(err(s), Error::Geometry(crank::Error::CompressionRatio { .. })));
    let mut s = samples::a4_2_0_tdi();
    s.rod_length_m = 0.04;
    let e = err(s);
    assert!(matches!(e, Error::Geometry(crank::Error::RodTooShort { .. })), "{e}");
    assert!(e.to_string().contains("must exceed the crank radius"));
    let mut s = samples::gm_family2_si();
    s.geometry = Geometry::RadiusArea { crank_radius_m: 0.045, piston_area_m2: f64::NAN, clearance_volume_m3: 6.29e-5 };
    assert!(err(s).to_string().contains("piston_area_m2"));
}

#[test]
fn bad_combustion_and_operating_point_are_named() {
    type Change = Box<dyn Fn(&mut EngineSpec)>;
    let cases: Vec<(Change, &str)> = vec![
        (Box::new(|s| s.combustion.rapid_burn_deg = 0.0), "combustion.rapid_burn_deg"),
        (Box::new(|s| s.combustion.flame_development_deg = -3.0), "combustion.flame_development_deg"),
        (Box::new(|s| s.operating_point.lambda = 0.0), "operating_point.lambda"),
        (Box::new(|s| s.operating_point.lambda = 0.1), "operating_point.lambda"),
        (Box::new(|s| s.operating_point.intake_pressure_pa = -1.0), "operating_point.intake_pressure_pa"),
        (Box::new(|s| s.thermo.cv_j_per_kg_k = f64::INFINITY), "thermo.cv_j_per_kg_k"),
        (Box::new(|s| s.thermo.residual_gas_fraction = 1.0), "thermo.residual_gas_fraction"),
        (Box::new(|s| s.reciprocating_mass_kg = -0.1), "reciprocating_mass_kg"),
        (Box::new(|s| s.cylinders = 0), "cylinders"),
        (Box::new(|s| s.cylinders = 17), "cylinders"),
        (Box::new(|s| s.charge_scale = Some(vec![1.0, 0.0, 1.0, 1.0])), "charge_scale[1] (cylinder 2)"),
        (Box::new(|s| s.charge_scale = Some(vec![1.0; 3])), "charge_scale"),
        (Box::new(|s| s.firing_order = Some(vec![1, 3, 3, 2])), "firing_order"),
    ];
    for (change, field) in cases {
        let mut s = samples::a5_2_0_tfsi();
        change(&mut s);
        let message = err(s).to_string();
        assert!(message.contains(field), "{field}: {message}");
    }
}

#[test]
fn valve_and_combustion_angles_must_be_in_cycle_order() {
    for (ivc, soc, evo) in
        [(-180.0, -190.0, 180.0), (-180.0, -35.0, -40.0), (-400.0, -35.0, 180.0), (-180.0, 185.0, 180.0)]
    {
        let mut s = samples::a5_2_0_tfsi();
        s.thermo.ivc_deg = ivc;
        s.combustion.start_deg = soc;
        s.thermo.evo_deg = evo;
        let e = err(s);
        assert!(matches!(e, Error::PhasingOrder { .. }), "{ivc} {soc} {evo}: {e}");
        assert!(e.to_string().contains("IVC"));
    }
}

#[test]
fn ron_errors_carry_line_and_column_and_presets_round_trip() {
    for spec in samples::presets() {
        let text = spec_to_ron_string(&spec);
        assert_eq!(spec_from_ron_str(&text).unwrap(), spec);
    }
    let text = spec_to_ron_string(&samples::a4_2_0_tdi()).replace("rod_length_m", "rod_length_mm");
    match spec_from_ron_str(&text) {
        Err(Error::Ron { line, column, message }) => {
            assert!(line > 1 && column > 1);
            assert!(message.contains("rod_length_mm"), "{message}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn mean_torque_targets_are_met_by_intake_pressure_or_lambda() {
    let petrol = Engine::new(samples::a5_2_0_tfsi()).unwrap();
    let solved = petrol.at_load(&Load::MeanTorque(50.0), 2000.0).unwrap();
    assert!((solved.mean_torque_nm() - 50.0).abs() < 1e-8);
    assert_eq!(solved.spec().operating_point.lambda, 1.0, "petrol load is the throttle");
    let diesel = Engine::new(samples::a4_2_0_tdi()).unwrap();
    let solved = diesel.at_load(&Load::MeanTorque(50.0), 2000.0).unwrap();
    assert!((solved.mean_torque_nm() - 50.0).abs() < 1e-8);
    assert_eq!(solved.spec().operating_point.intake_pressure_pa, 1.0e5, "diesel load is the fuel");
    assert!(solved.spec().operating_point.lambda > 2.0, "less torque than the preset: leaner");

    match diesel.solve_mean_torque(5000.0) {
        Err(e @ Error::Unreachable { .. }) => assert!(e.to_string().contains("λ in [1, 10]"), "{e}"),
        other => panic!("{other:?}"),
    }
    assert!(matches!(petrol.solve_mean_torque(-500.0), Err(Error::Unreachable { .. })));
}

#[test]
fn road_load_sets_the_mean_torque() {
    let road = RoadLoad::mid_size_car();
    // Closed form at 2000 rpm through an overall ratio of 4 (e.g. direct gear, final drive 4).
    let v = units::rpm_to_rad_per_s(2000.0) / 4.0 * road.rolling_radius_m;
    let force = 0.5 * 1.2 * 0.30 * 2.2 * v * v + 1600.0 * engine::STANDARD_GRAVITY * 0.012;
    assert!((road.engine_torque_nm(2000.0, 4.0) - force * 0.32 / 4.0).abs() < 1e-9);
    let e = Engine::new(samples::a4_2_0_tdi()).unwrap();
    let at = e.at_load(&Load::Road { road, overall_ratio: 4.0 }, 2000.0).unwrap();
    assert!((at.mean_torque_nm() - road.engine_torque_nm(2000.0, 4.0)).abs() < 1e-8);
    let bad = e.at_load(&Load::Road { road, overall_ratio: 0.0 }, 2000.0).unwrap_err();
    assert!(bad.to_string().contains("overall_ratio"));
    let bad = e.at_load(&Load::Road { road, overall_ratio: 4.0 }, 0.0).unwrap_err();
    assert!(bad.to_string().contains("speed_rpm"));
}

#[test]
fn harmonics_cache_returns_the_same_entry_for_any_speed() {
    let e = Engine::new(samples::a5_2_0_tfsi()).unwrap();
    let cache = engine::HarmonicsCache::new(e.clone(), 720);
    let op = e.spec().operating_point;
    let first = cache.get(&op).unwrap();
    let again = cache.get(&op).unwrap();
    assert!(std::sync::Arc::ptr_eq(&first, &again));
    assert_eq!(cache.len(), 1);
    assert_eq!(*first, e.torque_harmonics(&crank::CycleGrid::new(720)));
    let other = engine::OperatingPoint { intake_pressure_pa: 0.8e5, ..op };
    assert!(cache.get(&other).unwrap().mean_torque_nm() > first.mean_torque_nm());
    assert_eq!(cache.len(), 2);
    assert!(cache.get(&engine::OperatingPoint { lambda: -1.0, ..op }).is_err());
}
