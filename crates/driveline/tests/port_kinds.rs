//! Ports carry their kind (issue 12): tools find the cylinders and wheels by kind; a file
//! written before kinds existed still works (the kind follows from the name); a kind in the
//! wrong list, or two ports on one cylinder, is refused with the port named.

use driveline::{Driveline, Error, Port, PortKind, WheelPosition, samples};

#[test]
fn presets_say_what_their_ports_are() {
    let t = samples::rabeih_2wd();
    assert_eq!(t.excitations[0].kind, PortKind::Cylinder(1));
    assert_eq!(t.outputs[0].kind, PortKind::Wheel(WheelPosition::RearLeft));
}

#[test]
fn a_port_without_a_kind_is_read_by_the_old_naming_convention() {
    let plain = |name: &str| Port { name: name.into(), body: "J2".into(), kind: PortKind::Unspecified };
    assert_eq!(plain("cylinder_3").kind(), PortKind::Cylinder(3));
    assert_eq!(plain("front_right").kind(), PortKind::Wheel(WheelPosition::FrontRight));
    assert_eq!(plain("cylinder_x").kind(), PortKind::Other);
    assert_eq!(plain("probe").kind(), PortKind::Other);
    // A RON file without `kind:` fields loads and keeps its cylinders.
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../data/rabeih-2wd.ron")).unwrap();
    let old: String = text.lines().filter(|l| !l.trim_start().starts_with("kind:")).map(|l| format!("{l}\n")).collect();
    let line = Driveline::from_ron_str(&old).unwrap();
    assert!(line.topology().excitations.iter().all(|p| p.kind == PortKind::Unspecified));
    assert_eq!(line.topology().excitations[3].kind(), PortKind::Cylinder(4));
}

#[test]
fn misplaced_or_repeated_kinds_are_refused() {
    let mut t = samples::rabeih_2wd();
    t.outputs[0].kind = PortKind::Cylinder(1);
    let err = Driveline::new(t).unwrap_err();
    assert!(matches!(&err, Error::PortKind { port, list: "output", .. } if port == "rear_left"), "{err}");
    let mut t = samples::rabeih_2wd();
    t.excitations[1].kind = PortKind::Cylinder(1);
    let err = Driveline::new(t).unwrap_err();
    assert!(err.to_string().contains("cylinder_2") && err.to_string().contains("already"), "{err}");
}
