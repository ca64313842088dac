//! A newcomer's first run: two inertias on a spring, grounded by a tyre-like spring, checked
//! against its closed form, then driven harmonically and checked against the 2×2 inverse.
//!
//! `cargo run --release -p wheelspeed --example two_inertia`

use driveline::{Body, Driveline, Element, Ground, Port, Topology};
use integrate::{HarmonicSolver, LinearSystem};
use linalg::c64;
use std::f64::consts::PI;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (j1, j2, k, kg) = (1.0, 0.5, 4.0e4, 2.0e3);
    let body = |name: &str, inertia: f64| Body {
        assumed: false,
        name: name.into(),
        inertia_kg_m2: inertia,
        note: String::new(),
    };
    let topology = Topology {
        name: "two-inertia".into(),
        description: "J1 –k– J2 –kg– ground".into(),
        bodies: vec![body("J1", j1), body("J2", j2)],
        elements: vec![Element {
            assumed: false,
            name: "k".into(),
            from: "J1".into(),
            to: "J2".into(),
            stiffness_nm_per_rad: k,
            damping_nm_s_per_rad: 0.0,
            ratio: None,
            note: String::new(),
        }],
        grounds: vec![Ground {
            assumed: false,
            name: "kg".into(),
            body: "J2".into(),
            stiffness_nm_per_rad: kg,
            damping_nm_s_per_rad: 0.0,
            note: String::new(),
        }],
        dampers: vec![],
        excitations: vec![Port::cylinder(1, "J1")],
        outputs: vec![Port::wheel(driveline::WheelPosition::RearLeft, "J2")],
        ..Default::default()
    };
    let asm = Driveline::new(topology)?.assemble(None)?;
    let modes = modal::Modes::new(&asm)?;
    // Closed form: det(K − ω²M) = 0 is J1 J2 ω⁴ − (k J2 + (k + kg) J1) ω² + k kg = 0.
    let (a, b, c) = (j1 * j2, -(k * j2 + (k + kg) * j1), k * kg);
    let disc = (b * b - 4.0 * a * c).sqrt();
    let closed = [((-b - disc) / (2.0 * a)).sqrt() / (2.0 * PI), ((-b + disc) / (2.0 * a)).sqrt() / (2.0 * PI)];
    for (i, want) in closed.iter().enumerate() {
        let got = modes.frequency_hz(i);
        println!("mode {}: {got:.6} Hz (closed form {want:.6} Hz)", i + 1);
        // Backward-stable eigen solve: |δf|/f ≲ n ε (f_max/f)² ≈ 5e-14 here; 1e-10 is loose.
        assert!((got - want).abs() < 1e-10 * want);
    }
    // A unit torque on J1 at 10 Hz: X = Z⁻¹ e₁ with Z = K − ω²M.
    let sys = LinearSystem::new(asm.mass(), asm.damping(), asm.stiffness())?;
    let w = 2.0 * PI * 10.0;
    let mut x = [c64::new(1.0, 0.0), c64::new(0.0, 0.0)];
    HarmonicSolver::new(&sys).solve(w, &mut x)?;
    let det = (k - w * w * j1) * (k + kg - w * w * j2) - k * k;
    let want = k / det; // J2's response
    println!("J2 angle at 10 Hz per N m on J1: {:.6e} rad (closed form {want:.6e})", x[1].re);
    // A 2×2 elimination: rounding only.
    assert!((x[1].re - want).abs() < 1e-12 * want.abs());
    Ok(())
}
