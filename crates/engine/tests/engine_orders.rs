//! Engine orders of a multi-cylinder engine (thesis §2.4–2.5, MODEL.md §4): identical,
//! evenly firing cylinders excite only multiples of the firing order; a misfiring,
//! deactivated or weaker cylinder brings in the half orders of the thesis's Fig. 6.5; and
//! Example 2.1's firing frequencies.

use engine::{CylinderState, Engine, EngineSpec, samples};

const GRID: usize = 1440;

fn half_order_amplitudes(spec: EngineSpec) -> Vec<f64> {
    let e = Engine::new(spec).unwrap();
    let h = e.torque_harmonics(&crank::CycleGrid::new(GRID));
    (0..=h.max_half_order()).map(|n| h.total(n, 0.0).norm()).collect()
}

#[test]
fn identical_four_cylinders_have_only_multiples_of_second_order() {
    for spec in samples::presets() {
        let name = spec.name.clone();
        let a = half_order_amplitudes(spec);
        let firing = a[4];
        for n in 1..=40 {
            if n % 4 != 0 {
                // The four phase factors e^{−i n kπ/2} sum to zero exactly; what remains is
                // rounding of the phase shift, ≈ 1e-15 relative.
                assert!(a[n] < 1e-12 * firing, "{name}: half order {n} = {}", a[n]);
            }
        }
        assert!(a[8] > 0.1 * firing, "{name}: 4th order present");
    }
}

fn with_cylinder_3(state: CylinderState) -> EngineSpec {
    let mut spec = samples::a4_2_0_tdi();
    let mut states = vec![CylinderState::Firing; 4];
    states[2] = state;
    spec.cylinder_states = Some(states);
    spec
}

#[test]
fn misfire_and_deactivation_bring_half_orders() {
    let healthy = half_order_amplitudes(samples::a4_2_0_tdi());
    for state in [CylinderState::Misfire, CylinderState::Deactivated] {
        let a = half_order_amplitudes(with_cylinder_3(state));
        // A cylinder missing from a 720° cycle leaves a once-per-cycle gap: every half
        // order appears, at 10–30 % of the firing order (measured 0.11–0.27).
        for n in [1, 2, 3] {
            assert!(a[n] > 0.1 * healthy[4], "{state:?}: half order {n} = {} vs firing {}", a[n], healthy[4]);
        }
        // The mean falls by about a quarter (the missing cylinder's work, ± its own loop).
        assert!(a[0] < 0.8 * healthy[0] && a[0] > 0.6 * healthy[0], "{state:?}: mean {}", a[0]);
    }
}

#[test]
fn cylinder_to_cylinder_variation_gives_small_half_orders() {
    let healthy = half_order_amplitudes(samples::a5_2_0_tfsi());
    let mut spec = samples::a5_2_0_tfsi();
    spec.charge_scale = Some(vec![1.0, 1.0, 0.95, 1.0]);
    let a = half_order_amplitudes(spec);
    // 5 % less charge in one cylinder: half orders of a few per cent of the firing order,
    // small against a misfire's but far above rounding.
    for n in [1, 2, 3] {
        assert!(a[n] > 1e-3 * healthy[4] && a[n] < 0.1 * healthy[4], "half order {n}: {}", a[n]);
    }
}

#[test]
fn example_2_1_eight_cylinders_at_1200_rpm() {
    // Thesis Example 2.1: 8 cylinders at 1200 rpm fire at 80 Hz; with 4 of 8 active, 40 Hz.
    use engine::samples::thesis as ex;
    let n = ex::EXAMPLE_2_1_CYLINDERS;
    let mut spec = samples::a5_2_0_tfsi();
    spec.cylinders = n;
    let lowest = |a: &[f64]| (1..a.len()).find(|&n| a[n] > 1e-9 * a[1..].iter().cloned().fold(0.0, f64::max)).unwrap();
    let a = half_order_amplitudes(spec.clone());
    assert_eq!(crank::engine_order_frequency_hz(ex::EXAMPLE_2_1_RPM, lowest(&a) as f64), ex::EXAMPLE_2_1_ALL_HZ);
    // Deactivate every second cylinder in the firing order, as a V8 with cylinder-on-demand.
    let order = crank::default_firing_order(n);
    let mut states = vec![CylinderState::Firing; n];
    for &c in order.iter().skip(1).step_by(n / ex::EXAMPLE_2_1_ACTIVE) {
        states[c - 1] = CylinderState::Deactivated;
    }
    spec.cylinder_states = Some(states);
    let e = Engine::new(spec.clone()).unwrap();
    assert_eq!(e.firing_count(), ex::EXAMPLE_2_1_ACTIVE);
    let a = half_order_amplitudes(spec);
    assert_eq!(crank::engine_order_frequency_hz(ex::EXAMPLE_2_1_RPM, lowest(&a) as f64), ex::EXAMPLE_2_1_ACTIVE_HZ);
}

#[test]
fn diesel_fluctuates_more_than_petrol_at_equal_mean_torque() {
    // MODEL.md §7 (thesis Figs. 6.9–6.10): at the same 50 N m, the diesel's higher
    // compression and later, faster pressure rise give a larger torque fluctuation.
    let grid = crank::CycleGrid::new(GRID);
    let diesel = Engine::new(samples::a4_2_0_tdi()).unwrap().solve_mean_torque(50.0).unwrap();
    let petrol = Engine::new(samples::a5_2_0_tfsi()).unwrap().solve_mean_torque(50.0).unwrap();
    let span = |e: &Engine| {
        let t = e.torque_cycle(&grid, 1750.0);
        let max = t.total().iter().cloned().fold(f64::MIN, f64::max);
        let min = t.total().iter().cloned().fold(f64::MAX, f64::min);
        max - min
    };
    let (hd, hp) = (diesel.torque_harmonics(&grid), petrol.torque_harmonics(&grid));
    for (e, h) in [(&diesel, &hd), (&petrol, &hp)] {
        // Solved to TORQUE_TARGET_RELATIVE_TOLERANCE; the grid mean agrees to the 1e-6
        // relative of the quadrature check in eriksson_andersson_cycle.rs.
        assert!((e.mean_torque_nm() - 50.0).abs() < 50.0 * engine::TORQUE_TARGET_RELATIVE_TOLERANCE * 10.0);
        assert!((h.mean_torque_nm() - 50.0).abs() < 50.0 * 1e-6);
    }
    assert!(span(&diesel) > 1.2 * span(&petrol), "diesel {} vs petrol {}", span(&diesel), span(&petrol));
    assert!(hd.total(4, 0.0).norm() > 1.2 * hp.total(4, 0.0).norm());
}

#[test]
fn any_number_of_cylinders_fires_at_its_own_order() {
    for n in 1..=engine::MAX_CYLINDERS {
        let mut spec = samples::a5_2_0_tfsi();
        spec.cylinders = n;
        let a = half_order_amplitudes(spec);
        let max = a[1..].iter().cloned().fold(0.0, f64::max);
        let lowest = (1..a.len()).find(|&k| a[k] > 1e-9 * max).unwrap();
        assert_eq!(lowest, n, "{n} cylinders");
    }
}

#[test]
fn torque_cycle_equals_direct_evaluation_on_any_grid() {
    // 1440 samples: offsets are whole grid steps (rotation path); 1442: they are not (direct).
    let mut spec = samples::a4_2_0_tdi();
    spec.cylinder_states =
        Some(vec![CylinderState::Firing, CylinderState::Firing, CylinderState::Misfire, CylinderState::Firing]);
    let e = Engine::new(spec).unwrap();
    for samples in [1440, 1442] {
        let grid = crank::CycleGrid::new(samples);
        let cycle = e.torque_cycle(&grid, 2000.0);
        for number in 1..=4 {
            for (i, &phi) in grid.angles().iter().enumerate().step_by(13) {
                let direct = e.cylinder_gas_torque(number, crank::wrap_cycle(phi - e.firing_offset(number)));
                // The rotated sample is the same function at an angle equal up to rounding of
                // the offset (≈ 1e-15 rad) times the steepest slope (≈ 1e4 N m/rad).
                assert!((cycle.cylinder(number)[i] - direct).abs() < 1e-8, "{samples}: cyl {number} at {phi}");
            }
        }
    }
}
