//! The bundled presets in `data/` are exactly what `driveline::samples` generates (so no
//! parameter was copied by hand), each validates, and the thesis's structure holds:
//! 14 bodies for 2WD, 19 for 4WD, the 4WD front branch from x = 0.28 by the named rule.

use driveline::samples::{self, InertiaRule};
use driveline::{Driveline, topology_from_ron_str};
use std::path::PathBuf;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data")
}

#[test]
fn data_files_equal_the_generator() {
    for (generated, _) in samples::presets() {
        let path = data_dir().join(format!("{}.ron", generated.name));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let parsed = topology_from_ron_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(parsed, generated, "{} is stale: run `cargo xtask presets`", path.display());
        Driveline::new(parsed).unwrap();
    }
}

#[test]
fn thesis_structure() {
    assert_eq!(samples::rabeih_2wd().bodies.len(), 14);
    let t = samples::rabeih_4wd(0.28, InertiaRule::Table);
    assert_eq!(t.bodies.len(), 19);
    let inertia = |t: &driveline::Topology, n: &str| t.bodies.iter().find(|b| b.name == n).unwrap().inertia_kg_m2;
    let stiffness =
        |t: &driveline::Topology, n: &str| t.elements.iter().find(|e| e.name == n).unwrap().stiffness_nm_per_rad;
    // Table 4.2 with x = 0.28: k16 = k9/x; the two inertia rules.
    assert!((stiffness(&t, "k16") - 0.1e6 / 0.28).abs() < 1e-6);
    assert!((inertia(&t, "J15") - 0.02 / 0.28).abs() < 1e-15);
    let text = samples::rabeih_4wd(0.28, InertiaRule::Text);
    assert!((inertia(&text, "J15") - 0.02 * 0.28).abs() < 1e-15);
    // The A4 preset carries six assumed gear ratios on k8 and a unit final drive.
    let a4 = samples::a4_tdi_quattro();
    let gb = a4.gearbox.as_ref().unwrap();
    assert_eq!((gb.element.as_str(), gb.ratios.len()), ("k8", 6));
    assert!(gb.assumed && a4.vehicle.as_ref().unwrap().assumed);
    assert_eq!(a4.final_drive.as_ref().unwrap().ratio, 1.0);
    // Rabeih's own values are the thesis's, none assumed.
    let rabeih = samples::rabeih_2wd();
    assert!(rabeih.bodies.iter().all(|b| !b.assumed) && rabeih.elements.iter().all(|e| !e.assumed));
}

#[test]
fn example_files_equal_the_generator() {
    for (name, generated) in samples::examples() {
        let path = data_dir().join("examples").join(format!("{name}.ron"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let parsed = topology_from_ron_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(parsed, generated, "{} is stale: run `cargo xtask presets`", path.display());
        Driveline::new(parsed).unwrap();
    }
}

/// A shaft's expansion: N springs, N − 1 inner bodies, the whole inertia shared out (half a
/// segment to each end), and bad geometry refused with the shaft named.
#[test]
fn shafts_expand_into_segments() {
    let t = samples::steel_shaft_fixed_free(10);
    let s = t.shafts[0].clone();
    let line = Driveline::new(t.clone()).unwrap();
    let e = line.topology();
    assert!(e.shafts.is_empty());
    assert_eq!(e.bodies.len(), 2 + 9);
    assert_eq!(e.elements.len(), 10);
    let total: f64 = e.bodies.iter().map(|b| b.inertia_kg_m2).sum();
    assert!((total - s.inertia_kg_m2()).abs() <= 1e-15 * total);
    // Ten springs of 10 k in series are k.
    let compliance: f64 = e.elements.iter().map(|x| 1.0 / x.stiffness_nm_per_rad).sum();
    assert!((1.0 / compliance / s.stiffness_nm_per_rad() - 1.0).abs() < 1e-14);
    for (edit, needle) in [
        (Box::new(|s: &mut driveline::Shaft| s.segments = 0) as Box<dyn Fn(&mut driveline::Shaft)>, "segments"),
        (Box::new(|s: &mut driveline::Shaft| s.inner_diameter_m = 0.05), "inner_diameter_m"),
        (Box::new(|s: &mut driveline::Shaft| s.density_kg_m3 = -1.0), "density_kg_m3"),
        (Box::new(|s: &mut driveline::Shaft| s.to = "nowhere".into()), "nowhere"),
    ] {
        let mut bad = t.clone();
        edit(&mut bad.shafts[0]);
        let err = Driveline::new(bad).unwrap_err().to_string();
        assert!(err.contains("shaft `shaft`") && err.contains(needle), "{err}");
    }
}
