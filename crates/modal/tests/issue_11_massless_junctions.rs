//! Issue 11: massless junctions (`inertia_kg_m2: 0`) are condensed statically. A spring
//! split in two by a massless body is the same driveline: its modes equal the unsplit one's
//! to rounding; a massless leaf changes nothing; a massless body with three springs goes
//! through the dense Schur complement and agrees with a nearly massless one to the size of
//! that mass.

use driveline::samples::{self, InertiaRule};
use driveline::{Body, Driveline, Element, Topology};

fn modes(t: Topology) -> modal::Modes {
    modal::Modes::new(&Driveline::new(t).unwrap().assemble(None).unwrap()).unwrap()
}

/// Splits element `name` into two springs in series through a massless body: stiffnesses
/// `k/f` and `k/(1 − f)` (in series: `k`).
fn split(mut t: Topology, name: &str, f: f64) -> Topology {
    let i = t.elements.iter().position(|e| e.name == name).unwrap();
    let e = t.elements.remove(i);
    t.bodies.push(Body {
        assumed: false,
        name: format!("{name}_junction"),
        inertia_kg_m2: 0.0,
        note: "massless".into(),
    });
    let junction = format!("{name}_junction");
    t.elements.push(Element {
        assumed: false,
        name: format!("{name}a"),
        from: e.from.clone(),
        to: junction.clone(),
        stiffness_nm_per_rad: e.stiffness_nm_per_rad / f,
        damping_nm_s_per_rad: 0.0,
        ratio: None,
        note: String::new(),
    });
    t.elements.push(Element {
        assumed: false,
        name: format!("{name}b"),
        from: junction,
        to: e.to,
        stiffness_nm_per_rad: e.stiffness_nm_per_rad / (1.0 - f),
        damping_nm_s_per_rad: 0.0,
        ratio: e.ratio,
        note: String::new(),
    });
    // The parameter set named the element that is gone.
    t.parameter_sets.clear();
    t
}

#[test]
fn a_spring_split_by_a_massless_junction_is_the_same_driveline() {
    for (base, name) in [(samples::rabeih_2wd(), "k7"), (samples::rabeih_4wd(0.28, InertiaRule::Table), "k9")] {
        let whole = modes(base.clone());
        let parts = modes(split(base, name, 0.3));
        assert_eq!(parts.len(), whole.len(), "one mode per body with inertia");
        for i in 0..whole.len() {
            // Series springs k/0.3 and k/0.7 recombine to k within a few ulps.
            let rel = (parts.frequency_hz(i) / whole.frequency_hz(i) - 1.0).abs();
            assert!(
                rel <= 1e-12,
                "{name}, mode {}: {} vs {} ({rel:e})",
                i + 1,
                parts.frequency_hz(i),
                whole.frequency_hz(i)
            );
            // The damped modes too (the split element has no damper): the tree refinement
            // handles the zero inertia; both are checked at rounding level, and differ by
            // the conditioning of the damped eigenvalue (measured ≤ 1e-12 relative).
            let (s, w) = (parts.damped(i).eigenvalue, whole.damped(i).eigenvalue);
            assert!((s - w).norm() <= 1e-10 * w.norm(), "{name}, damped mode {}: {s} vs {w}", i + 1);
        }
        assert_eq!(parts.damped_route(), modal::DampedRoute::TreeRefined);
        // The junction's angle is recovered by static equilibrium: it sits 30 % of the way
        // along the spring, and its strain energy split 30/70 between the halves.
        let n = parts.body_names().len();
        let j = parts.body_names().iter().position(|b| b.ends_with("_junction")).unwrap();
        let (a, b) = {
            let t = Driveline::new(split(samples::rabeih_2wd(), "k7", 0.3)).unwrap();
            let asm = t.assemble(None).unwrap();
            (asm.body_index("J7").unwrap(), asm.body_index("J8").unwrap())
        };
        if name == "k7" {
            for m in 0..parts.len() {
                let phi = parts.shapes().col(m);
                let expect = phi[a] + 0.3 * (phi[b] - phi[a]);
                assert!((phi[j] - expect).abs() <= 1e-12 * (phi[a].abs() + phi[b].abs()), "mode {}", m + 1);
                assert_eq!(parts.kinetic_energy_shares(m)[j], 0.0);
            }
        }
        assert!(j < n);
    }
}

#[test]
fn a_massless_leaf_changes_nothing() {
    let base = samples::rabeih_2wd();
    let mut t = base.clone();
    t.bodies.push(Body { assumed: false, name: "sensor_ring".into(), inertia_kg_m2: 0.0, note: String::new() });
    t.elements.push(Element {
        assumed: false,
        name: "ring_mount".into(),
        from: "J13".into(),
        to: "sensor_ring".into(),
        stiffness_nm_per_rad: 1e4,
        damping_nm_s_per_rad: 0.0,
        ratio: None,
        note: String::new(),
    });
    let (a, b) = (modes(base), modes(t));
    for i in 0..a.len() {
        assert!((a.frequency_hz(i) / b.frequency_hz(i) - 1.0).abs() <= 1e-13, "mode {}", i + 1);
    }
}

/// The differential J12 joins three springs: massless, it goes through the dense Schur
/// complement. Against J12 = 1e-9 kg m² (the accurate forest route): the modes differ by the
/// effect of that mass, O(1e-9 / 0.02) relative for the lightest neighbour — bounded here by
/// 1e-6.
#[test]
fn a_massless_body_with_three_springs_is_condensed_densely() {
    let with = |j: f64| {
        let mut t = samples::rabeih_2wd();
        t.bodies.iter_mut().find(|b| b.name == "J12").unwrap().inertia_kg_m2 = j;
        modes(t)
    };
    let (zero, tiny) = (with(0.0), with(1e-9));
    assert_eq!(zero.len(), 13);
    for i in 0..zero.len() {
        if tiny.frequency_hz(i) > 400.0 {
            break;
        }
        let rel = (zero.frequency_hz(i) / tiny.frequency_hz(i) - 1.0).abs();
        assert!(rel <= 1e-6, "mode {}: {} vs {} ({rel:e})", i + 1, zero.frequency_hz(i), tiny.frequency_hz(i));
    }
}

#[test]
fn ports_and_outputs_on_a_massless_body_are_refused() {
    let mut t = samples::rabeih_2wd();
    t.bodies.iter_mut().find(|b| b.name == "J13").unwrap().inertia_kg_m2 = 0.0;
    let err = Driveline::new(t).unwrap_err().to_string();
    assert!(err.contains("output `rear_left`") && err.contains("J13") && err.contains("inertia_kg_m2 = 0"), "{err}");
    let mut t = samples::rabeih_2wd();
    t.bodies.iter_mut().find(|b| b.name == "J2").unwrap().inertia_kg_m2 = 0.0;
    let err = Driveline::new(t).unwrap_err().to_string();
    assert!(err.contains("excitation `cylinder_1`"), "{err}");
}
