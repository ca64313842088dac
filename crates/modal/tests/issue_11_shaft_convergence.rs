//! Issue 11: the shaft element. A uniform steel shaft fixed at one end and free at the other
//! has `f_n = (2n − 1)/(4L)·√(G/ρ)`; its lumped-mass discretisation into N segments converges
//! to it at second order, `error ∝ N⁻²`. Measured here for N = 25 … 400 on the first three
//! modes: the fitted exponent of each doubling, and the 200-segment example's error.

use driveline::Driveline;
use driveline::samples;

fn lowest_three(segments: usize) -> [f64; 3] {
    let asm = Driveline::new(samples::steel_shaft_fixed_free(segments)).unwrap().assemble(None).unwrap();
    let modes = modal::Modes::undamped(&asm).unwrap();
    [0, 1, 2].map(|i| modes.frequency_hz(i))
}

fn exact(n: usize) -> f64 {
    let t = samples::steel_shaft_fixed_free(1);
    let s = &t.shafts[0];
    (2 * n - 1) as f64 / (4.0 * s.length_m) * s.wave_speed_m_s()
}

#[test]
fn the_discretised_shaft_converges_at_second_order() {
    let counts = [25, 50, 100, 200, 400];
    let errors: Vec<[f64; 3]> = counts
        .iter()
        .map(|&n| {
            let f = lowest_three(n);
            [0, 1, 2].map(|i| (f[i] / exact(i + 1) - 1.0).abs())
        })
        .collect();
    for mode in 0..3 {
        for w in errors.windows(2) {
            // Exponent of one doubling: log2(e(N)/e(2N)); the clamp's 1e12 N m/rad adds a
            // constant ~2e-8 that the finest grids must stay above.
            let rate = (w[0][mode] / w[1][mode]).log2();
            assert!((1.9..=2.1).contains(&rate), "mode {}: rate {rate} from {:?}", mode + 1, errors);
        }
    }
    // The leading error term of the lumped chain: with θ = π(2n − 1)/(2N) the discrete
    // frequency is the continuous one times sin(θ/2)/(θ/2), a relative error θ²/24 (the next
    // term is θ⁴/1920, under 2 % of it for N ≥ 100); the clamp's compliance lengthens the
    // shaft by k_shaft/k_clamp ≈ 2e-8 of L, which lowers every mode by that much besides.
    // Measured at N = 200 (the bundled example): 2.59e-6, 2.32e-5, 6.43e-5.
    let t = samples::steel_shaft_fixed_free(1);
    let clamp = t.shafts[0].stiffness_nm_per_rad() / samples::SHAFT_CLAMP_STIFFNESS_NM_PER_RAD;
    for (k, &n) in counts.iter().enumerate().filter(|(_, n)| **n >= 100) {
        for mode in 0..3 {
            let theta = std::f64::consts::PI * (2 * mode + 1) as f64 / (2.0 * n as f64);
            let leading = theta * theta / 24.0 + clamp;
            let e = errors[k][mode];
            assert!(
                (e / leading - 1.0).abs() < 0.02,
                "N = {n}, mode {}: {e:e} vs θ²/24 + clamp = {leading:e}",
                mode + 1
            );
        }
    }
}

#[test]
fn the_bundled_example_is_the_200_segment_shaft() {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/examples/steel-shaft-fixed-free.ron"))
            .unwrap();
    let line = Driveline::from_ron_str(&text).unwrap();
    assert_eq!(line.topology().bodies.len(), 201);
    let modes = modal::Modes::undamped(&line.assemble(None).unwrap()).unwrap();
    for n in 1..=3 {
        assert!((modes.frequency_hz(n - 1) / exact(n) - 1.0).abs() < 1e-4);
    }
}
