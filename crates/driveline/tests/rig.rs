//! The car on the thesis's rig (§5.1.2: wheels removed, electric motors on the hubs):
//! `samples::on_rig` keeps a valid driveline in each of its three hub conditions.

use driveline::Driveline;
use driveline::samples::{self, HubMotor, Rig};

#[test]
fn free_hubs_lose_the_tyres_and_the_ground() {
    let t = samples::on_rig(&samples::a4_tdi_quattro(), Rig::FreeHubs);
    let line = Driveline::new(t).unwrap();
    let asm = line.assemble(Some(4)).unwrap();
    // Nothing ties the car to ground any more: a rigid-body mode appears.
    assert!(!asm.is_grounded());
    assert_eq!(line.topology().outputs.len(), 4);
    // The thesis set stays consistent without the tyre rules.
    assert!(line.parameter_set("thesis").is_ok());
}

#[test]
fn clamped_hubs_ground_the_half_shafts() {
    let road = samples::a4_tdi_quattro();
    let t = samples::on_rig(&road, Rig::ClampedHubs);
    assert_eq!(t.bodies.len(), road.bodies.len() - 4);
    assert!(t.outputs.is_empty());
    for shaft in ["k12", "k13", "k19", "k20"] {
        let g = t.grounds.iter().find(|g| g.name == shaft).unwrap();
        assert!(["J12", "J17"].contains(&g.body.as_str()), "{shaft} on {}", g.body);
    }
    let line = Driveline::new(t).unwrap();
    assert!(line.assemble(Some(4)).unwrap().is_grounded());
    assert!(line.parameter_set("thesis").is_ok());
}

#[test]
fn speed_controlled_motors_replace_tyres_by_the_controller() {
    let m = HubMotor::ASSUMED;
    // K_p = 2π f_c J and K_i = K_p 2π f_c / 4 (the documented tuning).
    let wc = 2.0 * std::f64::consts::PI * samples::RIG_SPEED_LOOP_HZ;
    assert!((m.proportional_gain_nm_s_per_rad - wc * m.inertia_kg_m2).abs() < 1e-12);
    assert!((m.integral_gain_nm_per_rad - m.proportional_gain_nm_s_per_rad * wc / 4.0).abs() < 1e-9);
    let t = samples::on_rig(&samples::a4_tdi_quattro(), Rig::SpeedControlled(m));
    let motors: Vec<_> = t.grounds.iter().filter(|g| g.name.starts_with("motor_")).collect();
    assert_eq!(motors.len(), 4);
    assert!(motors.iter().all(|g| g.stiffness_nm_per_rad == m.integral_gain_nm_per_rad));
    assert!(!t.grounds.iter().any(|g| ["k14", "k15", "k21", "k22"].contains(&g.name.as_str())));
    let line = Driveline::new(t).unwrap();
    assert_eq!(line.topology().outputs.len(), 4);
    assert!(line.parameter_set("thesis").is_ok());
}
