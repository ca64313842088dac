//! The cycle-level claims of MODEL.md §3 for the Eriksson–Andersson model (SAE 2002-01-0371,
//! thesis §3.3): the Wiebe curve passes exactly through its defining points, a motored cycle
//! is a closed polytropic loop, `∮ p dV = ∮ T_g dθ`, mean torque = IMEP·V_d/(4π), and the
//! residual-gas loop is consistent.

use engine::{CylinderState, Engine, ResidualTemperature, Wiebe, samples};
use std::f64::consts::PI;

#[test]
fn wiebe_hits_10_and_85_percent_at_its_defining_angles() {
    for (soc, dd, db) in [(-35.0, 10.0, 20.0), (-35.0, 10.0, 18.0), (-5.0, 6.0, 24.0), (-25.0, 10.0, 20.0)] {
        let w = Wiebe::new(soc, dd, db);
        // Exact by construction up to rounding in ln/exp/powf: a few ε.
        assert!((w.fraction(soc + dd) - 0.10).abs() < 1e-14, "{soc} {dd} {db}");
        assert!((w.fraction(soc + dd + db) - 0.85).abs() < 1e-14, "{soc} {dd} {db}");
        assert_eq!(w.fraction(soc), 0.0);
        // Past the nominal duration it is not 1 yet (MODEL.md §3.7 says ≈ 0.98; it is 0.93 for
        // the diesel defaults 6°/24°), and it keeps rising: no step when it is not cut off.
        let end = w.fraction(soc + w.duration());
        assert!(end > 0.9 && end < 0.999, "{end}");
        assert!(w.fraction(soc + 2.0 * w.duration()) > end);
    }
}

fn motored(spec: engine::EngineSpec) -> Engine {
    let n = spec.cylinders;
    Engine::new(engine::EngineSpec { cylinder_states: Some(vec![CylinderState::Misfire; n]), ..spec }).unwrap()
}

#[test]
fn a_motored_cycle_is_a_closed_polytropic_loop() {
    for spec in samples::presets() {
        let e = motored(spec);
        let c = e.cylinder(1);
        let g = e.geometry();
        let inputs = c.inputs();
        let k = inputs.compression_exponent;
        assert_eq!(inputs.compression_exponent, inputs.expansion_exponent, "the presets use k_c = k_e");
        // Between IVC and EVO the pressure is one polytrope p V^k = const, compression and
        // expansion alike (relative rounding of powf: 1e-13).
        let pv_k = inputs.intake_pressure_pa * g.volume(inputs.ivc).powf(k);
        for i in 0..=400 {
            let t = inputs.ivc + (inputs.evo - inputs.ivc) * i as f64 / 400.0 * 0.999_999;
            let r = c.pressure(t) * g.volume(t).powf(k) / pv_k;
            assert!((r - 1.0).abs() < 1e-12, "{} at {t}: {r}", e.spec().name);
        }
        // With IVC and EVO at BDC the loop closes on itself and encloses no area: the cycle
        // work is the pumping loop alone, (p_im − p_em) V_d (closed form; quadrature
        // error of the Gauss rule on a smooth integrand is at rounding level).
        let w = c.indicated_work_j();
        let pumping = (inputs.intake_pressure_pa - inputs.exhaust_pressure_pa) * g.displacement_m3();
        assert!((w - pumping).abs() < 1e-9 * pumping.abs(), "{}: {w} vs {pumping}", e.spec().name);
    }
}

/// `∮ p dV` as a Stieltjes sum over volume increments on a fine grid: an independent route
/// that never uses the torque lever.
fn work_by_volume_increments(e: &Engine, cylinder: usize, samples: usize) -> f64 {
    let c = e.cylinder(cylinder);
    let g = e.geometry();
    let h = 4.0 * PI / samples as f64;
    (0..samples)
        .map(|i| {
            let (a, b) = (-2.0 * PI + i as f64 * h, -2.0 * PI + (i + 1) as f64 * h);
            // Midpoint pressure: the jumps at −360°, IVC, EVO fall on grid points, never inside.
            c.pressure(0.5 * (a + b)) * (g.volume(b) - g.volume(a))
        })
        .sum()
}

#[test]
fn cycle_work_equals_cycle_integral_of_gas_torque_and_mean_torque_is_imep_vd_over_4pi() {
    let grid = crank::CycleGrid::new(1440);
    for spec in samples::presets() {
        let e = Engine::new(spec).unwrap();
        let by_volume: f64 = (1..=e.cylinder_count()).map(|c| work_by_volume_increments(&e, c, 72_000)).sum();
        // Route 2: the cycle mean of the sampled crank torque (against ambient crankcase
        // pressure, which does no net work) times 4π.
        let by_torque = e.torque_harmonics(&grid).mean_torque_nm() * 4.0 * PI;
        let mean = e.imep_pa() * e.displacement_m3() / (4.0 * PI);
        // Midpoint rule with h = 0.01°: O(h²) ≈ 3e-8 relative; the 1440-sample torque mean
        // is a rectangle rule on a periodic integrand with kinks at SOC and EVO: measured
        // 0.9e-7 (GM) to 4e-7 (diesel, whose Wiebe exponent is smallest), so 1e-6.
        assert!(
            (by_volume - by_torque).abs() < 1e-6 * by_volume.abs(),
            "{}: {by_volume} vs {by_torque}",
            e.spec().name
        );
        assert!((mean * 4.0 * PI - by_volume).abs() < 1e-6 * by_volume.abs(), "{}", e.spec().name);
        assert!((e.mean_torque_nm() - mean).abs() < 1e-12 * mean.abs());
    }
}

#[test]
fn crankcase_pressure_and_inertia_do_not_change_the_mean_torque() {
    let grid = crank::CycleGrid::new(1440);
    let base = samples::a5_2_0_tfsi();
    let e0 = Engine::new(engine::EngineSpec { crankcase_pressure_pa: 0.0, ..base.clone() }).unwrap();
    let e1 = Engine::new(engine::EngineSpec { reciprocating_mass_kg: 0.6, ..base }).unwrap();
    let m0 = e0.torque_harmonics(&grid).mean_torque_nm();
    let h1 = e1.torque_harmonics(&grid);
    let omega = units::rpm_to_rad_per_s(4000.0);
    // The crankcase term ∮ p_cc dV vanishes exactly; on the grid only to the rectangle rule's
    // accuracy for a periodic analytic integrand (spectral: rounding).
    assert!((m0 - h1.total(0, omega).re).abs() < 1e-9 * m0);
    // And the inertia torque is pure second order and above, scaled by ω².
    assert!(h1.total(4, omega).norm() > 2.0 * h1.total(4, 0.0).norm());
}

#[test]
fn harmonics_reconstruct_the_sampled_torque_at_any_speed() {
    let grid = crank::CycleGrid::new(720);
    let spec = engine::EngineSpec {
        reciprocating_mass_kg: 0.5,
        cylinder_states: Some(vec![
            CylinderState::Firing,
            CylinderState::Misfire,
            CylinderState::Firing,
            CylinderState::Deactivated,
        ]),
        charge_scale: Some(vec![1.0, 1.0, 0.9, 1.0]),
        ..samples::a4_2_0_tdi()
    };
    let e = Engine::new(spec).unwrap();
    let h = e.torque_harmonics(&grid);
    for rpm in [900.0, 3500.0] {
        let omega = units::rpm_to_rad_per_s(rpm);
        let cycle = e.torque_cycle(&grid, rpm);
        let scale = cycle.total().iter().map(|t| t.abs()).fold(0.0, f64::max);
        for (i, &phi) in grid.angles().iter().enumerate().step_by(7) {
            let sum: f64 = (0..=h.max_half_order())
                .map(|n| (h.total(n, omega) * crank::C64::from_polar(1.0, n as f64 * phi / 2.0)).re)
                .sum();
            // Inverse DFT of the grid's own samples: exact up to rounding (√N ε · scale).
            assert!(
                (sum - cycle.total()[i]).abs() < 1e-10 * scale,
                "{rpm} rpm, φ = {phi}: {sum} vs {}",
                cycle.total()[i]
            );
        }
    }
}

#[test]
fn residual_temperature_is_consistent_and_fixed_is_an_option() {
    let e = Engine::new(samples::gm_family2_si()).unwrap();
    let c = e.cylinder(1);
    let t = &e.spec().thermo;
    let x_r = t.residual_gas_fraction;
    let mix = (1.0 - x_r) * t.intake_temperature_k + x_r * c.residual_temperature_k();
    assert!((c.ivc_temperature_k() - mix).abs() < 1e-9 * mix);
    // T_r equals T_e(EVO) of the expansion asymptote: p_e V / T constant along it, so
    // recompute T_e(EVO) from the state at θ_c.
    let g = e.geometry();
    let i = c.inputs();
    let theta_c = c.combustion_position();
    let t3 = c.ivc_temperature_k() * (g.volume(i.ivc) / g.volume(theta_c)).powf(i.compression_exponent - 1.0)
        + c.combustion_temperature_rise_k();
    let t_evo = t3 * (g.volume(theta_c) / g.volume(i.evo)).powf(i.expansion_exponent - 1.0);
    assert!((t_evo - c.residual_temperature_k()).abs() < 1e-9 * t_evo);

    let mut spec = samples::gm_family2_si();
    spec.thermo.residual_temperature = ResidualTemperature::Fixed(900.0);
    let fixed = Engine::new(spec).unwrap();
    assert_eq!(fixed.cylinder(1).residual_temperature_k(), 900.0);
    // A cooler residual gives a cooler charge and so a larger pressure ratio p3/p2.
    assert!(fixed.cylinder(1).ivc_temperature_k() < c.ivc_temperature_k());
    assert!(fixed.cylinder(1).peak().0 > c.peak().0);
}

#[test]
fn ignition_timing_moves_the_peak() {
    // With θ_SOC in mfb50 ((3.18) corrected) an earlier spark gives an earlier peak.
    let mut early = samples::a5_2_0_tfsi();
    early.combustion.start_deg = -35.0;
    let late = Engine::new(samples::a5_2_0_tfsi()).unwrap();
    let early = Engine::new(early).unwrap();
    assert!(early.cylinder(1).peak().1 < late.cylinder(1).peak().1);
    assert!(early.cylinder(1).combustion_position() < late.cylinder(1).combustion_position());
}
