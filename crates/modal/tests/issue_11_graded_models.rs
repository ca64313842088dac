//! Issue 11: natural frequencies to high *relative* accuracy whatever the spread of inertias
//! and stiffnesses. A near-massless pulley (J1 = 1e-9 kg m²), a near-massless flywheel or
//! propeller-shaft part, a rigid coupling modelled as a 1e12 or 1e24 N m/rad spring: the
//! reduced matrix `M^{-1/2} K M^{-1/2}` then has a norm of 1e14 … 1e26, so a backward-stable
//! dense solver's absolute error `n ε ‖A‖` swamps the low modes (they used to come out 0 Hz).
//!
//! Reference, computed independently: the same `A` formed from the springs in double-double
//! arithmetic (`twofloat`, ~32 significant digits) and diagonalised by cyclic Jacobi, which
//! is accurate to `~1e-32 ‖A‖` absolutely — for every case here at least 1e-16 relative on
//! the modes below 400 Hz (the ratio ‖A‖/λ is below 1e16 for them). Tolerance: 1e-10
//! relative, the issue's; the accurate route's own bound is 12 n ε ≈ 4e-14.

use driveline::samples::{self, InertiaRule};
use driveline::{Assembly, Driveline, Topology};
use twofloat::TwoFloat;

/// Eigenvalues λ = ω² of `asm` in double-double: Jacobi on `S K S`, `S = M^{-1/2}`.
fn reference_eigenvalues(asm: &Assembly) -> Vec<f64> {
    let n = asm.len();
    let zero = TwoFloat::from(0.0);
    let scale: Vec<TwoFloat> = asm.inertias().iter().map(|&j| TwoFloat::from(j).sqrt().recip()).collect();
    let mut a = vec![vec![zero; n]; n];
    for s in asm.springs() {
        let k = TwoFloat::from(s.coefficient);
        let mut ends = vec![(s.first.0, TwoFloat::from(s.first.1))];
        if let Some((j, b)) = s.second {
            ends.push((j, TwoFloat::from(b)));
        }
        for &(p, x) in &ends {
            for &(q, y) in &ends {
                a[p][q] += k * x * y * scale[p] * scale[q];
            }
        }
    }
    // Cyclic Jacobi, rotations computed as in Rutishauser's `jacobi` (Handbook II/1), until
    // every off-diagonal entry is negligible against its two diagonal entries.
    for _sweep in 0..60 {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let apq = a[p][q];
                let tiny = TwoFloat::from(1e-34) * (a[p][p].abs() * a[q][q].abs()).sqrt();
                if apq.abs() <= tiny {
                    continue;
                }
                rotated = true;
                let theta = (a[q][q] - a[p][p]) / (TwoFloat::from(2.0) * apq);
                let one = TwoFloat::from(1.0);
                let t = one / (theta.abs() + (theta * theta + one).sqrt());
                let t = if theta < zero { -t } else { t };
                let c = (t * t + one).sqrt().recip();
                let s = t * c;
                for r in 0..n {
                    let (arp, arq) = (a[r][p], a[r][q]);
                    a[r][p] = c * arp - s * arq;
                    a[r][q] = s * arp + c * arq;
                }
                for r in 0..n {
                    let (apr, aqr) = (a[p][r], a[q][r]);
                    a[p][r] = c * apr - s * aqr;
                    a[q][r] = s * apr + c * aqr;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut values: Vec<f64> = (0..n).map(|i| f64::from(a[i][i])).collect();
    values.sort_by(f64::total_cmp);
    values
}

fn with(mut t: Topology, edit: impl FnOnce(&mut Topology)) -> Topology {
    edit(&mut t);
    t
}

fn set_inertia(name: &'static str, value: f64) -> impl FnOnce(&mut Topology) {
    move |t| t.bodies.iter_mut().find(|b| b.name == name).unwrap().inertia_kg_m2 = value
}

fn set_stiffness(name: &'static str, value: f64) -> impl FnOnce(&mut Topology) {
    move |t| t.elements.iter_mut().find(|e| e.name == name).unwrap().stiffness_nm_per_rad = value
}

/// The band the issue asks for: every mode below 400 Hz.
const BAND_HZ: f64 = 400.0;

fn check(t: Topology, label: &str) {
    let asm = Driveline::new(t).unwrap().assemble(None).unwrap();
    let modes = modal::Modes::new(&asm).unwrap();
    let reference = reference_eigenvalues(&asm);
    let mut checked = 0;
    for (i, &l) in reference.iter().enumerate() {
        let f_ref = l.sqrt() / (2.0 * std::f64::consts::PI);
        if f_ref > BAND_HZ {
            break;
        }
        let f = modes.frequency_hz(i);
        let rel = (f / f_ref - 1.0).abs();
        assert!(rel <= 1e-10, "{label}: mode {} {f} Hz vs reference {f_ref} Hz ({rel:e})", i + 1);
        assert!(modes.relative_accuracy(i) <= 1e-12, "{label}: mode {} bound {}", i + 1, modes.relative_accuracy(i));
        // The damped counterpart exists and is finite (no NaN damping ratio).
        let d = modes.damped(i);
        assert!(d.frequency_hz.is_finite() && d.damping_ratio.is_some_and(f64::is_finite), "{label}: {d:?}");
        checked += 1;
    }
    assert!(checked >= 3, "{label}: only {checked} modes below {BAND_HZ} Hz");
}

#[test]
fn near_massless_pulley_of_the_2wd_car() {
    let t = with(samples::rabeih_2wd(), set_inertia("J1", 1e-9));
    // The values: the model without J1 and k1 starts ≈ 4.16, 9.42, 13.44 Hz.
    let modes = modal::Modes::undamped(&Driveline::new(t.clone()).unwrap().assemble(None).unwrap()).unwrap();
    let f: Vec<String> = (0..3).map(|i| format!("{:.2}", modes.frequency_hz(i))).collect();
    assert_eq!(f, ["4.16", "9.42", "13.44"]);
    check(t, "J1 = 1e-9");
}

#[test]
fn near_massless_flywheel_and_propeller_shaft_of_the_4wd_car() {
    for body in ["J6", "J10"] {
        check(with(samples::rabeih_4wd(0.28, InertiaRule::Table), set_inertia(body, 1e-9)), body);
    }
}

#[test]
fn rigid_couplings_modelled_as_stiff_springs() {
    check(with(samples::rabeih_2wd(), set_stiffness("k7", 1e12)), "k7 = 1e12");
    check(with(samples::rabeih_2wd(), set_stiffness("k3", 1e12)), "k3 = 1e12");
    check(with(samples::rabeih_4wd(0.28, InertiaRule::Table), set_stiffness("k7", 1e12)), "4WD k7 = 1e12");
}

/// 1e24 N m/rad: the double-double reference loses its margin there (‖A‖/λ ≈ 1e26), so the
/// reference is the rigid coupling itself, J7 and J8 one body: the two differ by
/// O(k_other / 1e24) ≈ 1e-18 relative.
#[test]
fn a_1e24_spring_equals_the_rigid_coupling() {
    let stiff = with(samples::rabeih_2wd(), set_stiffness("k7", 1e24));
    let rigid = with(samples::rabeih_2wd(), |t| {
        let j8 = t.bodies.iter().find(|b| b.name == "J8").unwrap().inertia_kg_m2;
        t.bodies.iter_mut().find(|b| b.name == "J7").unwrap().inertia_kg_m2 += j8;
        t.bodies.retain(|b| b.name != "J8");
        t.elements.retain(|e| e.name != "k7");
        t.elements.iter_mut().find(|e| e.name == "k8").unwrap().from = "J7".into();
        t.dampers.iter_mut().filter(|d| d.body == "J8").for_each(|d| d.body = "J7".into());
    });
    let a = modal::Modes::new(&Driveline::new(stiff).unwrap().assemble(None).unwrap()).unwrap();
    let b = modal::Modes::new(&Driveline::new(rigid).unwrap().assemble(None).unwrap()).unwrap();
    let mut checked = 0;
    for i in 0..b.len() {
        if b.frequency_hz(i) > BAND_HZ {
            break;
        }
        let rel = (a.frequency_hz(i) / b.frequency_hz(i) - 1.0).abs();
        assert!(rel <= 1e-10, "mode {}: {} vs rigid {} ({rel:e})", i + 1, a.frequency_hz(i), b.frequency_hz(i));
        assert!(a.damped(i).damping_ratio.is_some_and(f64::is_finite), "mode {}: {:?}", i + 1, a.damped(i));
        checked += 1;
    }
    assert_eq!(checked, 6, "Table 4.3 has six modes below 400 Hz");
}
