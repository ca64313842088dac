//! The calibration table is the model's numbers, cell by cell.

use tpms::calibration;

#[test]
fn cells_are_the_steady_state_through_the_sensor() {
    let car = wheelspeed::Car::new(
        driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap(),
        engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap(),
    )
    .unwrap();
    let ring = spectral::ToneRing::new(48, 200.0).unwrap();
    let load = engine::Load::Preset;
    let t = calibration(&car, &[4], &[1350.0, 2700.0], &[0.5, 2.0, 4.5], &[], &load, &ring).unwrap();
    for (r, &rpm) in t.rpm.iter().enumerate() {
        let ss = car.steady_state(Some(4), rpm, &load, Default::default()).unwrap();
        for (o, &order) in t.orders.iter().enumerate() {
            let f = order * rpm / 60.0;
            assert_eq!(t.wheel_frequency_hz[0][r][o], f);
            assert_eq!(t.sensor_frequency_hz[0][r][o], spectral::alias_frequency_hz(f, 200.0));
            assert_eq!(t.sensor_gain[0][r][o], ring.averaging_gain(f));
            let k = ss.orders.iter().position(|x| *x == order).unwrap();
            for (w, state) in ss.wheels.iter().enumerate() {
                assert_eq!(t.amplitude_rad_s[0][r][o][w], state.speed[k].norm() * ring.averaging_gain(f));
                assert_eq!(t.phase_rad[0][r][o][w], state.speed[k].arg());
            }
            // The notch removes its alias: |H| = 0 there (to rounding).
            let [b0, b1, b2, a1, a2] = t.notch[0][r][o];
            let notch = spectral::Biquad { b: [b0, b1, b2], a: [a1, a2] };
            assert!(notch.response(t.sensor_frequency_hz[0][r][o], 200.0).norm() < 1e-12);
        }
    }
    assert!(calibration(&car, &[4], &[1000.0], &[0.3], &[], &load, &ring).is_err());
    assert!(calibration(&car, &[], &[1000.0], &[1.0], &[], &load, &ring).is_err());
}

/// The driveline sources asked for follow the orders as lines, each the model's line through
/// the sensor; sources without a phase tied to the crank are refused, as is a vehicle without
/// a `sources` section.
#[test]
fn driveline_sources_follow_the_orders() {
    use wheelspeed::SourceKind;
    let car = wheelspeed::Car::new(
        driveline::Driveline::new(driveline::samples::with_tyres(driveline::samples::a4_tdi_quattro())).unwrap(),
        engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap(),
    )
    .unwrap();
    let ring = spectral::ToneRing::new(48, 200.0).unwrap();
    let load = engine::Load::Preset;
    let kinds = [SourceKind::Cardan, SourceKind::GearMesh];
    let t = calibration(&car, &[3, 4], &[1500.0, 2500.0], &[2.0], &kinds, &load, &ring).unwrap();
    assert_eq!(t.sources, ["cardan k10", "gear_mesh k8", "gear_mesh k11"]);
    for (g, &gear) in t.gears.iter().enumerate() {
        let solver = wheelspeed::SteadyStateSolver::new(&car, Some(gear), Default::default()).unwrap();
        for (r, &rpm) in t.rpm.iter().enumerate() {
            for (s, line) in solver.source_lines(rpm, &kinds).unwrap().iter().enumerate() {
                let cell = t.orders.len() + s;
                assert_eq!(t.wheel_frequency_hz[g][r][cell], line.frequency_hz);
                let gain = ring.averaging_gain(line.frequency_hz);
                for w in 0..t.wheels.len() {
                    assert_eq!(t.amplitude_rad_s[g][r][cell][w], line.speed[w].norm() * gain);
                    assert_eq!(t.phase_rad[g][r][cell][w], line.speed[w].arg());
                }
            }
        }
    }
    let err = calibration(&car, &[4], &[1500.0], &[2.0], &[SourceKind::Nonuniformity], &load, &ring).unwrap_err();
    assert!(err.to_string().contains("no phase tied to the crank"), "{err}");
    let plain = wheelspeed::Car::new(
        driveline::Driveline::new(driveline::samples::a4_tdi_quattro()).unwrap(),
        engine::Engine::new(engine::samples::a4_2_0_tdi()).unwrap(),
    )
    .unwrap();
    let err = calibration(&plain, &[4], &[1500.0], &[2.0], &kinds, &load, &ring).unwrap_err();
    assert!(err.to_string().contains("no `sources` section"), "{err}");
}
