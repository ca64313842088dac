//! Reference drivelines: Rabeih's 2WD car (thesis Table 4.1) and Johansson's 4WD
//! extension (Tables 4.2, 4.4), generated for any number of crank throws.
//!
//! These are the single source of the bundled presets in `data/` (written by
//! `cargo xtask presets`, checked by a test), and of the tests, benches and
//! reproductions. Topology and damping layout follow MODEL.md §5.1–§5.2.
//!
//! Naming follows the thesis for a four-cylinder engine: `J1` pulley, `J2…J5` crank throws,
//! `J6` flywheel, … `J13`/`J14` rear wheels, `J15…J19` the front branch, springs `k1…k22`,
//! dampers `c1…c19`. With `N` cylinders the crank throws are `J2…J(N+1)` and every later
//! index shifts by `N − 4`.

use crate::topology::{
    Body, CardanJoint, Damper, Derived, DisturbanceSources, Element, FinalDrive, GearMesh, Gearbox, Ground,
    ParameterSet, Port, Power, Scalar, Shaft, Topology, TyreModel, TyreNonUniformity, VehicleData, WheelPosition,
};

/// Per-throw inertia of a crank throw [kg m²] (thesis Table 4.1, J2…J5).
pub const CRANK_THROW_INERTIA_KG_M2: f64 = 0.03;
/// Stiffness between neighbouring throws and from the last throw to the flywheel
/// [N m/rad] (Table 4.1, k2…k5).
pub const CRANK_THROW_STIFFNESS_NM_PER_RAD: f64 = 1.0e6;
/// Absolute damping of each crank throw [N m s/rad] (Table 4.1, c2…c5).
pub const CRANK_THROW_DAMPING_NM_S_PER_RAD: f64 = 2.0;
/// The front/rear propeller-shaft length ratio `x` of the thesis's 4WD studies (§4.4, Fig. 6.14).
pub const THESIS_LENGTH_RATIO: f64 = 0.28;

/// How the front propeller-shaft inertias follow from the rear ones (thesis §4.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InertiaRule {
    /// The text's rule (4.6) and Table 4.2: `J15 = J10·x`, `J16 = J11·x` (a shorter shaft is lighter).
    Text,
    /// The rule the published Table 4.4 was evidently computed with: `J15 = J10/x`,
    /// `J16 = J11/x` (MODEL.md §5.2: it reproduces Table 4.4 within 0.1 %).
    Table,
}

impl InertiaRule {
    fn apply(self, rear: f64, x: f64) -> f64 {
        rear * x.powi(self.exponent())
    }

    /// The power of `x` in `J_front = J_rear·xᵉ`.
    fn exponent(self) -> i32 {
        match self {
            InertiaRule::Text => 1,
            InertiaRule::Table => -1,
        }
    }

    fn describe(self) -> &'static str {
        match self {
            InertiaRule::Text => "the text's rule (4.6): J_front = J_rear·x",
            InertiaRule::Table => "Table 4.4's rule: J_front = J_rear/x (reproduces the published table)",
        }
    }
}

/// The front drive branch of a 4WD car (thesis §4.3–§4.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontBranch {
    /// Front/rear propeller-shaft length ratio `x ∈ (0, 1]`: `k_front = k_rear/x`.
    pub length_ratio: f64,
    /// How the front shaft inertias follow from the rear ones.
    pub inertia_rule: InertiaRule,
}

/// What to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct RabeihOptions {
    /// Preset name.
    pub name: String,
    /// Free-text description (sources, assumptions).
    pub description: String,
    /// Number of crank throws (cylinders), ≥ 1; the thesis has 4.
    pub cylinders: usize,
    /// The 4WD front branch, or `None` for Rabeih's rear-wheel-drive car.
    pub front: Option<FrontBranch>,
    /// Gearbox on the gear-mesh spring (`k8` for four cylinders), or `None` for unit ratios.
    pub gear_ratios: Option<(Vec<f64>, String)>,
    /// Final drive ratio on the axle input springs (`k11`, and `k18` for 4WD).
    pub final_drive: Option<(f64, String)>,
    /// The car around the driveline, if any.
    pub vehicle: Option<VehicleData>,
}

/// Rabeih's 14-body rear-wheel-drive driveline with unit ratios (thesis Table 4.1, Table 4.3).
pub fn rabeih_2wd() -> Topology {
    rabeih(&RabeihOptions {
        name: "rabeih-2wd".into(),
        description: "Rabeih's 14-body rear-wheel-drive driveline, thesis Table 4.1, all ratios 1 \
                      (Rabeih's equivalent system). Natural frequencies: Table 4.3."
            .into(),
        cylinders: 4,
        front: None,
        gear_ratios: None,
        final_drive: None,
        vehicle: None,
    })
}

/// Johansson's 19-body 4WD driveline with unit ratios (thesis Tables 4.1–4.2, 4.4).
pub fn rabeih_4wd(length_ratio: f64, inertia_rule: InertiaRule) -> Topology {
    let (name, which) = match inertia_rule {
        InertiaRule::Table => ("rabeih-4wd", "Table 4.4's inertia rule J15 = J10/x, J16 = J11/x"),
        InertiaRule::Text => ("rabeih-4wd-text", "the text's inertia rule (4.6) J15 = J10·x, J16 = J11·x"),
    };
    rabeih(&RabeihOptions {
        name: name.into(),
        description: format!(
            "Johansson's 19-body four-wheel-drive driveline, thesis Tables 4.1-4.2, x = {length_ratio}, \
             {which}; all ratios 1. Natural frequencies: Table 4.4 (MODEL.md §5.2)."
        ),
        cylinders: 4,
        front: Some(FrontBranch { length_ratio, inertia_rule }),
        gear_ratios: None,
        final_drive: None,
        vehicle: None,
    })
}

/// Gear ratios of the Audi A4 2.0 TDI quattro preset. Not in the thesis: typical for this
/// six-speed gearbox, **assumed** (MODEL.md §5.3).
pub const A4_GEAR_RATIOS: [f64; 6] = [3.778, 2.118, 1.360, 0.971, 0.756, 0.625];

/// The Audi A4 2.0 TDI quattro of the thesis's Tests 1, 3b and 4: the 4WD driveline
/// (Table 4.4's rule, x = 0.28) as an equivalent system whose wheel side is already
/// referred through the final drive (final drive 1), with the gear on `k8` (MODEL.md §5.3).
pub fn a4_tdi_quattro() -> Topology {
    a4_tdi_quattro_with(InertiaRule::Table)
}

/// [`a4_tdi_quattro`] with either 4WD inertia rule: [`InertiaRule::Text`] gives the lighter
/// front shaft that §4.4 and Fig. 6.14 describe (`J15 = J10·x`); the name gains `-text`.
pub fn a4_tdi_quattro_with(rule: InertiaRule) -> Topology {
    let mut t = audi_quattro_with(
        "a4-tdi-quattro",
        "Audi A4 2.0 TDI quattro (thesis Tests 1, 3b, 4): the 19-body 4WD driveline of Tables 4.1-4.2 \
         with x = 0.28 and Table 4.4's inertia rule, as Rabeih's equivalent system referred through the \
         final drive (final drive 1), gear ratio on k8. Gear ratios ASSUMED (not in the thesis, MODEL.md §5.3).",
        &A4_GEAR_RATIOS,
        "assumed: typical six-speed ratios for this gearbox, not given in the thesis (MODEL.md §5.3)",
        quattro_estate("a4-2.0-tdi", 1600.0),
        rule,
    );
    if rule == InertiaRule::Text {
        t.name.push_str("-text");
        t.description = t.description.replace("Table 4.4's inertia rule", "the text's inertia rule (4.6) J15 = J10·x");
    }
    t
}

/// Belt and tread inertia of one tyre of the Audi `-tyres` variants \[kg m²\] (assumed: the
/// order of a 205/55 R16 passenger-car tyre's belt in the rigid-ring model, Pacejka 2012
/// ch. 9 — a tyre of 8-9 kg of which ≈ 6 kg sit in belt and tread at ≈ 0.3 m).
pub const TYRE_BELT_INERTIA_KG_M2: f64 = 0.6;

/// Sidewall torsional stiffness of the `-tyres` variants at the placard pressure \[N m/rad\]
/// (assumed: with the belt's inertia and Rabeih's tyre-to-road spring it puts the rim-belt
/// resonance near 45 Hz, inside the 40-50 Hz band Persson et al. 2002 report for the
/// torsional resonance an indirect TPMS tracks).
pub const TYRE_SIDEWALL_STIFFNESS_NM_PER_RAD: f64 = 2.4e4;

/// The pressure-borne share of the sidewall stiffness at the placard pressure (assumed: the
/// inflation pressure carries most of a radial tyre's sidewall stiffness; the model then
/// computes the resonance's pressure sensitivity, it is not set).
pub const TYRE_PRESSURE_SHARE: f64 = 0.8;

/// Sidewall damping of the `-tyres` variants \[N m s/rad\] (assumed: a damping ratio of about
/// 0.05 for the belt on its sidewall and road spring, `c = 2 ζ √(k J)`).
pub const TYRE_SIDEWALL_DAMPING_NM_S_PER_RAD: f64 = 17.0;

/// Placard pressure of the `-tyres` variants \[bar\] (assumed: typical of the class).
pub const TYRE_PLACARD_PRESSURE_BAR: f64 = 2.3;

/// The tyre model of the Audi `-tyres` variants, every value assumed (see the constants).
pub fn audi_tyre_model() -> TyreModel {
    TyreModel {
        belt_inertia_kg_m2: TYRE_BELT_INERTIA_KG_M2,
        sidewall_stiffness_nm_per_rad: TYRE_SIDEWALL_STIFFNESS_NM_PER_RAD,
        pressure_share: TYRE_PRESSURE_SHARE,
        sidewall_damping_nm_s_per_rad: TYRE_SIDEWALL_DAMPING_NM_S_PER_RAD,
        placard_pressure_bar: TYRE_PLACARD_PRESSURE_BAR,
        pressures_bar: Default::default(),
        source: "assumed: rigid-ring tyre (Zegelaar 1998; Pacejka 2012 ch. 9) with values chosen for a 45 Hz \
                 rim-belt resonance (Persson et al. 2002: 40-50 Hz); see driveline::samples::TYRE_*"
            .into(),
        assumed: true,
    }
}

/// `t` with the Audi tyre model at every wheel: the name gains `-tyres`.
pub fn with_tyres(mut t: Topology) -> Topology {
    t.name.push_str("-tyres");
    t.description.push_str(
        " With a torsional tyre model at each wheel (rim, belt, pressure-dependent sidewall; values ASSUMED, \
         driveline::samples::audi_tyre_model).",
    );
    t.tyres = Some(audi_tyre_model());
    t.sources = Some(audi_sources());
    t
}

/// Bend angle of the `-tyres` variants' one Cardan joint, at the rear propeller shaft's centre
/// (`k10`) \[degrees\] (assumed: an uncompensated residual angle; installation angles of
/// passenger-car propeller shafts are a few degrees, Seherr-Thoss et al. 2006 §1.2).
pub const CARDAN_ANGLE_DEG: f64 = 2.0;

/// Teeth of the gearbox mesh's input gear on `k8`'s `from` body (assumed: one number for
/// every gear, of the order of a passenger-car gearbox's constant-mesh gears).
pub const GEARBOX_MESH_TEETH: u32 = 35;

/// Transmission error of the gearbox mesh as an angle of its input gear \[rad\] (assumed:
/// 1 µm at a 35 mm base radius; Smith 2003 ch. 2 gives 0.5–2 µm for good automotive gears).
pub const GEARBOX_TRANSMISSION_ERROR_RAD: f64 = 1e-6 / 0.035;

/// Teeth of the final drive's pinion on `k11`'s `from` body (assumed: 11, with a 3.5 axle
/// ratio a 39-tooth crown wheel).
pub const PINION_TEETH: u32 = 11;

/// Transmission error of the final-drive mesh as a pinion angle \[rad\] (assumed: 2 µm at a
/// 25 mm base radius: hypoid sets run rougher than gearbox gears, Smith 2003 ch. 2).
pub const PINION_TRANSMISSION_ERROR_RAD: f64 = 2e-6 / 0.025;

/// Tangential force variation of each tyre at the 1st and 2nd wheel order \[N\] (assumed: tens
/// of newtons for a passenger-car tyre at road speed, Pacejka 2012 §9.2).
pub const TYRE_FORCE_VARIATION_N: [f64; 2] = [40.0, 20.0];

/// RMS tooth-position error of the tone rings \[rad\] (assumed: 1e-4 rad, 0.08 % of a
/// 48-tooth ring's pitch, the ±0.1 % ring of issue 13's hidden-truth tests).
pub const TOOTH_PITCH_ERROR_RMS_RAD: f64 = 1e-4;

/// The disturbance sources of the Audi `-tyres` variants, every value assumed (see the
/// constants and [`DisturbanceSources`] for each mechanism's literature).
pub fn audi_sources() -> DisturbanceSources {
    DisturbanceSources {
        cardan_joints: vec![CardanJoint { element: "k10".into(), angle_deg: CARDAN_ANGLE_DEG }],
        gear_meshes: vec![
            GearMesh {
                element: "k8".into(),
                teeth: GEARBOX_MESH_TEETH,
                transmission_error_rad: GEARBOX_TRANSMISSION_ERROR_RAD,
            },
            GearMesh {
                element: "k11".into(),
                teeth: PINION_TEETH,
                transmission_error_rad: PINION_TRANSMISSION_ERROR_RAD,
            },
        ],
        tyre_nonuniformity: Some(TyreNonUniformity {
            first_order_n: TYRE_FORCE_VARIATION_N[0],
            second_order_n: TYRE_FORCE_VARIATION_N[1],
        }),
        tooth_pitch_error_rms_rad: Some(TOOTH_PITCH_ERROR_RMS_RAD),
        source: "assumed: typical magnitudes (see driveline::samples::CARDAN_ANGLE_DEG and the constants beside it)"
            .into(),
        assumed: true,
    }
}

/// The Audi quattro presets: the 4WD driveline with Table 4.4's rule and x = 0.28, the gear
/// on `k8`, a unit final drive (equivalent system) and the car's data.
fn audi_quattro(name: &str, description: &str, gears: &[f64], gear_source: &str, vehicle: VehicleData) -> Topology {
    audi_quattro_with(name, description, gears, gear_source, vehicle, InertiaRule::Table)
}

fn audi_quattro_with(
    name: &str,
    description: &str,
    gears: &[f64],
    gear_source: &str,
    vehicle: VehicleData,
    inertia_rule: InertiaRule,
) -> Topology {
    let mut t = rabeih(&RabeihOptions {
        name: name.into(),
        description: description.into(),
        cylinders: 4,
        front: Some(FrontBranch { length_ratio: THESIS_LENGTH_RATIO, inertia_rule }),
        gear_ratios: Some((gears.to_vec(), gear_source.into())),
        final_drive: Some((
            1.0,
            "equivalent system: the thesis's parameters are already referred through the final drive \
             (MODEL.md §5.3)"
                .into(),
        )),
        vehicle: Some(vehicle),
    });
    // Every Audi gear set is assumed (MODEL.md §5.3): the thesis gives one ratio at most.
    if let Some(gb) = t.gearbox.as_mut() {
        gb.assumed = true;
    }
    t
}

/// Gear ratios of the A5 2.0 TFSI quattro preset: its 4th gear equals the A4's 3rd (thesis
/// §5.1.3, Test2; MODEL.md §5.3); the others are the A4's ratios shifted one gear up with a
/// 1st gear of 4.923 (assumed; the thesis gives none).
pub const A5_GEAR_RATIOS: [f64; 6] = [4.923, 3.778, 2.118, 1.360, 0.971, 0.756];

/// Final drive folded into the Audi presets' equivalent system \[-\]: the model's wheel
/// bodies turn this much faster than the wheels (assumed, typical of the class).
pub const AUDI_REFERRED_FINAL_DRIVE: f64 = 3.5;

/// The car data of the Audi presets: an estate/coupé of the A4/A5 class (all assumed,
/// typical published figures) with `engine` as its default engine.
fn quattro_estate(engine: &str, mass_kg: f64) -> VehicleData {
    VehicleData {
        assumed: true,
        engine: engine.into(),
        rolling_radius_m: 0.32,
        referred_ratio: AUDI_REFERRED_FINAL_DRIVE,
        mass_kg,
        drag_coefficient: 0.30,
        frontal_area_m2: 2.2,
        rolling_resistance: 0.012,
        slip_stiffness_n: 1.0e5,
        note: "assumed: typical values for the class (the thesis gives none); referred_ratio is the final \
               drive folded into the equivalent system (MODEL.md §5.3)"
            .into(),
    }
}

/// The Audi A5 2.0 TFSI quattro of the thesis's Test2: the A4's driveline (the thesis uses
/// Rabeih's parameters for both cars) with the A5's gear ratios and petrol engine.
pub fn a5_tfsi_quattro() -> Topology {
    audi_quattro(
        "a5-tfsi-quattro",
        "Audi A5 2.0 TFSI quattro (thesis Test2): the driveline of a4-tdi-quattro with 4th gear equal to \
         the A4's 3rd (thesis §5.1.3); other ratios ASSUMED.",
        &A5_GEAR_RATIOS,
        "4th = the A4's 3rd (thesis §5.1.3); the others assumed (MODEL.md §5.3)",
        quattro_estate("a5-2.0-tfsi", 1550.0),
    )
}

/// Generates the thesis driveline for any number of crank throws, 2WD or 4WD.
///
/// # Panics
/// If `cylinders` is 0 or the length ratio is not in `(0, 1]` (programmer errors: a
/// generator input, not user data).
#[track_caller]
pub fn rabeih(opts: &RabeihOptions) -> Topology {
    assert!(opts.cylinders >= 1, "at least one cylinder");
    if let Some(f) = &opts.front {
        assert!(f.length_ratio > 0.0 && f.length_ratio <= 1.0, "length ratio x must be in (0, 1]");
    }
    let n = opts.cylinders;
    // Thesis index (valid for 4 cylinders) → index for n cylinders.
    let shift = |i: usize| if i >= 6 { i + n - 4 } else { i };
    let j = |i: usize| format!("J{}", shift(i));
    let k = |i: usize| format!("k{}", shift(i));
    let c = |i: usize| format!("c{}", shift(i));
    const T41: &str = "thesis Table 4.1";
    const T42: &str = "thesis Table 4.2";

    let body = |name: String, inertia: f64, note: String| Body { assumed: false, name, inertia_kg_m2: inertia, note };
    let element = |name: String, from: String, to: String, k: f64, c: f64, note: String| Element {
        assumed: false,
        name,
        from,
        to,
        stiffness_nm_per_rad: k,
        damping_nm_s_per_rad: c,
        ratio: None,
        note,
    };
    let damper = |name: String, body: String, c: f64, note: String| Damper {
        assumed: false,
        name,
        body,
        damping_nm_s_per_rad: c,
        note,
    };

    let mut bodies = vec![body(j(1), 0.3, format!("torsional damper / pulley ({T41})"))];
    let mut elements = vec![];
    let mut dampers = vec![];
    let throw = |i: usize| format!("J{}", i + 1); // throw i = 1..=n is body J(i+1)
    for i in 1..=n {
        bodies.push(body(throw(i), CRANK_THROW_INERTIA_KG_M2, format!("crank throw of cylinder {i} ({T41}, J2-J5)")));
        dampers.push(damper(
            format!("c{}", i + 1),
            throw(i),
            CRANK_THROW_DAMPING_NM_S_PER_RAD,
            format!("absolute damping of crank throw {i} ({T41}, c2-c5)"),
        ));
    }
    elements.push(element(k(1), j(1), throw(1), 0.2e6, 3.0, format!("pulley to crank; relative damper c1 ({T41})")));
    for i in 1..=n {
        let to = if i < n { throw(i + 1) } else { j(6) };
        elements.push(element(
            format!("k{}", i + 1),
            throw(i),
            to,
            CRANK_THROW_STIFFNESS_NM_PER_RAD,
            0.0,
            format!("crankshaft section after throw {i} ({T41}, k2-k5)"),
        ));
    }
    bodies.extend([
        body(j(6), 1.0, format!("flywheel ({T41})")),
        body(j(7), 0.05, format!("clutch ({T41})")),
        body(j(8), 0.03, format!("gearbox input ({T41})")),
        body(j(9), 0.05, format!("gearbox output; 4WD transfer node ({T41})")),
        body(j(10), 0.02, format!("rear propeller shaft, part 1 ({T41})")),
        body(j(11), 0.02, format!("rear propeller shaft, part 2 ({T41})")),
        body(j(12), 0.3, format!("rear differential ({T41})")),
        body(j(13), 2.0, format!("rear left wheel ({T41}; left/right assignment assumed)")),
        body(j(14), 2.0, format!("rear right wheel ({T41}; left/right assignment assumed)")),
    ]);
    elements.extend([
        element(k(6), j(6), j(7), 0.05e6, 4.42, format!("flywheel to clutch; relative damper c6 ({T41})")),
        element(k(7), j(7), j(8), 2.0e6, 0.0, format!("clutch to gearbox input ({T41})")),
        element(k(8), j(8), j(9), 1.0e6, 0.0, format!("gear mesh: carries the gear ratio ({T41})")),
        element(k(9), j(9), j(10), 0.1e6, 0.0, format!("gearbox output to rear propeller shaft ({T41})")),
        element(k(10), j(10), j(11), 0.1e6, 0.0, format!("rear propeller shaft ({T41})")),
        element(k(11), j(11), j(12), 0.2e6, 0.0, format!("rear propeller shaft to differential; final drive ({T41})")),
        element(k(12), j(12), j(14), 5.0e3, 0.0, format!("rear right half shaft ({T41})")),
        element(k(13), j(12), j(13), 5.0e3, 0.0, format!("rear left half shaft ({T41})")),
    ]);
    let tyre = |name: String, body: String, note: String| Ground {
        assumed: false,
        name,
        body,
        stiffness_nm_per_rad: 2.0e3,
        damping_nm_s_per_rad: 0.0,
        note,
    };
    let mut grounds = vec![
        tyre(k(14), j(14), format!("rear right tyre to road ({T41})")),
        tyre(k(15), j(13), format!("rear left tyre to road ({T41})")),
    ];
    for (i, value) in [(7, 1.0), (8, 1.0), (9, 1.0), (10, 1.8), (11, 1.8), (12, 2.0), (13, 10.0), (14, 10.0)] {
        dampers.push(damper(c(i), j(i), value, format!("absolute damping ({T41})")));
    }
    let mut outputs = vec![Port::wheel(WheelPosition::RearLeft, j(13)), Port::wheel(WheelPosition::RearRight, j(14))];

    if let Some(front) = &opts.front {
        let x = front.length_ratio;
        let rule = front.inertia_rule;
        let rear_inertia = |i: usize| bodies.iter().find(|b| b.name == j(i)).expect("rear body").inertia_kg_m2;
        let (j10, j11) = (rear_inertia(10), rear_inertia(11));
        bodies.extend([
            body(
                j(15),
                rule.apply(j10, x),
                format!("front propeller shaft, part 1: from J10 by {} ({T42})", rule.describe()),
            ),
            body(
                j(16),
                rule.apply(j11, x),
                format!("front propeller shaft, part 2: from J11 by {} ({T42})", rule.describe()),
            ),
            body(j(17), 0.3, format!("front differential, = J12 ({T42})")),
            body(j(18), 2.0, format!("front left wheel, = J13 ({T42}; left/right assignment assumed)")),
            body(j(19), 2.0, format!("front right wheel, = J14 ({T42}; left/right assignment assumed)")),
        ]);
        elements.extend([
            element(k(16), j(9), j(15), 0.1e6 / x, 0.0, format!("transfer to front propeller shaft, k9/x ({T42})")),
            element(k(17), j(15), j(16), 0.1e6 / x, 0.0, format!("front propeller shaft, k10/x ({T42})")),
            element(
                k(18),
                j(16),
                j(17),
                0.2e6 / x,
                0.0,
                format!("front shaft to differential, k11/x; final drive ({T42})"),
            ),
            element(k(19), j(17), j(18), 5.0e3, 0.0, format!("front left half shaft, = k12 ({T42})")),
            element(k(20), j(17), j(19), 5.0e3, 0.0, format!("front right half shaft, = k13 ({T42})")),
        ]);
        grounds.extend([
            tyre(k(21), j(18), format!("front left tyre to road, = k14 ({T42})")),
            tyre(k(22), j(19), format!("front right tyre to road, = k15 ({T42})")),
        ]);
        for (i, value) in [(15, 1.8), (16, 1.8), (17, 2.0), (18, 10.0), (19, 10.0)] {
            dampers.push(damper(c(i), j(i), value, format!("absolute damping, = c{} ({T42})", shift(i - 5))));
        }
        outputs.extend([Port::wheel(WheelPosition::FrontLeft, j(18)), Port::wheel(WheelPosition::FrontRight, j(19))]);
    }

    let gearbox = opts.gear_ratios.as_ref().map(|(ratios, source)| Gearbox {
        assumed: false,
        element: k(8),
        ratios: ratios.clone(),
        source: source.clone(),
    });
    let final_drive = opts.final_drive.as_ref().map(|(ratio, source)| FinalDrive {
        assumed: false,
        elements: if opts.front.is_some() { vec![k(11), k(18)] } else { vec![k(11)] },
        ratio: *ratio,
        source: source.clone(),
    });
    let parameter_sets = vec![thesis_parameter_set(opts, &k, &j)];
    Topology {
        name: opts.name.clone(),
        description: opts.description.clone(),
        bodies,
        elements,
        grounds,
        dampers,
        excitations: (1..=n).map(|i| Port::cylinder(i, throw(i))).collect(),
        outputs,
        gearbox,
        final_drive,
        vehicle: opts.vehicle.clone(),
        parameter_sets,
        shafts: vec![],
        tyres: None,
        sources: None,
    }
}

/// The name of the generator's parameter set (thesis §4.4, Table 4.2, §6.3).
pub const THESIS_PARAMETER_SET: &str = "thesis";

/// The thesis's independent parameters: J1…J14 and k1…k15 (Table 4.1) and, for 4WD, the
/// length ratio `x`, from which Table 4.2 derives the front branch: `J15, J16` from `J10,
/// J11` and `x` (by the chosen rule), `J17…J19 = J12…J14`, `k16…k18 = k9…k11/x`,
/// `k19…k22 = k12…k15`. §6.3 reads J12 as "the equivalent mass of the differential gears on
/// the rear *and the front* axle": changing J12 changes J17 too. The dampers c15…c19 =
/// c10…c14 are not sensitivity parameters and are left out.
fn thesis_parameter_set(
    opts: &RabeihOptions,
    k: &dyn Fn(usize) -> String,
    j: &dyn Fn(usize) -> String,
) -> ParameterSet {
    let mut scalars = Vec::new();
    let mut derived = Vec::new();
    if let Some(front) = &opts.front {
        scalars.push(Scalar {
            name: "x".into(),
            value: front.length_ratio,
            note: "front/rear propeller-shaft length ratio (thesis §4.4)".into(),
        });
        let by_x = |target: String, from: String, exponent: i32| Derived {
            target,
            from,
            powers: vec![Power { scalar: "x".into(), exponent }],
        };
        let same = |target: String, from: String| Derived { target, from, powers: vec![] };
        let rule = front.inertia_rule.exponent();
        derived.extend([by_x(j(15), j(10), rule), by_x(j(16), j(11), rule)]);
        derived.extend((17..=19).map(|i| same(j(i), j(i - 5))));
        derived.extend((16..=18).map(|i| by_x(k(i), k(i - 7), -1)));
        derived.extend((19..=22).map(|i| same(k(i), k(i - 7))));
    }
    ParameterSet {
        name: THESIS_PARAMETER_SET.into(),
        source: "thesis Tables 4.1-4.2 and §6.3: J1-J14, k1-k15 (and x for 4WD) are independent, \
                 the front branch follows them"
            .into(),
        scalars,
        derived,
    }
}

/// The electric motor the thesis's rig mounts on each hub in place of the wheel (§5.1.2), in
/// the model's wheel coordinates, with its speed controller. The thesis gives no rig data:
/// every value is **assumed** ([`HubMotor::ASSUMED`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HubMotor {
    /// Rotor, hub adapter and remaining hub inertia \[kg m²\].
    pub inertia_kg_m2: f64,
    /// Proportional gain of the speed controller: a damper to ground \[N m s/rad\].
    pub proportional_gain_nm_s_per_rad: f64,
    /// Integral gain of the speed controller: a spring to ground \[N m/rad\].
    pub integral_gain_nm_per_rad: f64,
}

/// Crossover of the rig's assumed speed loop \[Hz\]: a dynamometer that "maintains [the
/// wheel speed] regardless of the applied torque" (§5.1.2) needs a fast loop; 10 Hz is
/// assumed (typical of hub dynamometers; the thesis gives none).
pub const RIG_SPEED_LOOP_HZ: f64 = 10.0;

impl HubMotor {
    /// The assumed rig motor: the inertia of the wheel it replaces (Table 4.1, J13 = 2 kg m²,
    /// so only the tyre changes), a PI speed loop with [`RIG_SPEED_LOOP_HZ`] crossover on that
    /// inertia (`K_p = 2π f_c J`) and its integral corner a quarter of the crossover
    /// (`K_i = K_p · 2π f_c / 4`, a common well-damped tuning). All assumed.
    pub const ASSUMED: HubMotor = {
        let inertia = 2.0;
        let wc = 2.0 * std::f64::consts::PI * RIG_SPEED_LOOP_HZ;
        HubMotor {
            inertia_kg_m2: inertia,
            proportional_gain_nm_s_per_rad: wc * inertia,
            integral_gain_nm_per_rad: wc * inertia * wc / 4.0,
        }
    };
}

/// How the hubs are held when a car runs on the thesis's rig (§5.1.2: wheels removed,
/// electric motors on the hubs, two modes: road simulation and fixed wheel speed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rig {
    /// Tyres removed and nothing holding the hubs: the road-simulation mode as the
    /// oscillation sees it (the motor's braking torque follows the mean speed only). The
    /// wheel bodies keep their inertia; the driveline has no ground, so a rigid-body mode
    /// at 0 Hz appears.
    FreeHubs,
    /// An ideal fixed-speed mode: the hubs do not move at all. The wheel bodies are removed
    /// and the half shafts end on ground; there is no wheel-speed output left.
    ClampedHubs,
    /// The fixed-speed mode with a real motor: each wheel body becomes the motor's inertia,
    /// tied to ground by its PI speed controller (a spring `K_i` and a damper `K_p`) instead
    /// of the tyre. The wheel-speed outputs stay on the hubs, where the car's sensor is.
    SpeedControlled(HubMotor),
}

/// The car `t` on the rig: its wheel bodies (the bodies of its outputs) held as `rig` says,
/// the tyres (ground springs on the wheel bodies) removed. Absolute dampers on the wheel
/// bodies are kept as hub losses (assumed). Rules of the parameter sets that name a removed
/// component are dropped.
///
/// # Panics
/// If an element that ends on a wheel body has a speed ratio (a programmer error: the
/// thesis's half shafts have none).
pub fn on_rig(t: &Topology, rig: Rig) -> Topology {
    let mut t = t.clone();
    let wheels: Vec<String> = t.outputs.iter().map(|o| o.body.clone()).collect();
    let on_wheel = |b: &String| wheels.contains(b);
    t.grounds.retain(|g| !on_wheel(&g.body));
    t.name.push_str(match rig {
        Rig::FreeHubs => "-rig-free-hubs",
        Rig::ClampedHubs => "-rig-clamped-hubs",
        Rig::SpeedControlled(_) => "-rig-motors",
    });
    match rig {
        Rig::FreeHubs => {}
        Rig::SpeedControlled(m) => {
            for b in t.bodies.iter_mut().filter(|b| on_wheel(&b.name)) {
                b.inertia_kg_m2 = m.inertia_kg_m2;
                b.note = format!("rig hub motor in place of the wheel (thesis §5.1.2); {}", b.note);
                b.assumed = true;
            }
            for w in &wheels {
                t.grounds.push(Ground {
                    assumed: true,
                    name: format!("motor_{w}"),
                    body: w.clone(),
                    stiffness_nm_per_rad: m.integral_gain_nm_per_rad,
                    damping_nm_s_per_rad: m.proportional_gain_nm_s_per_rad,
                    note: "rig motor's PI speed controller: K_i as a spring, K_p as a damper".into(),
                });
            }
        }
        Rig::ClampedHubs => {
            let (to_wheel, rest): (Vec<Element>, Vec<Element>) =
                t.elements.drain(..).partition(|e| on_wheel(&e.to) || on_wheel(&e.from));
            t.elements = rest;
            for e in to_wheel {
                assert!(e.ratio.is_none(), "element `{}` to a wheel has a ratio", e.name);
                let body = if on_wheel(&e.to) { e.from.clone() } else { e.to.clone() };
                t.grounds.push(Ground {
                    assumed: false,
                    name: e.name.clone(),
                    body,
                    stiffness_nm_per_rad: e.stiffness_nm_per_rad,
                    damping_nm_s_per_rad: e.damping_nm_s_per_rad,
                    note: format!("{}; ends on the clamped hub", e.note),
                });
            }
            t.bodies.retain(|b| !on_wheel(&b.name));
            t.dampers.retain(|d| !on_wheel(&d.body));
            t.outputs.clear();
        }
    }
    let exists = |n: &str, t: &Topology| {
        t.bodies.iter().any(|b| b.name == n)
            || t.elements.iter().any(|e| e.name == n)
            || t.grounds.iter().any(|g| g.name == n && g.stiffness_nm_per_rad > 0.0)
    };
    let snapshot = t.clone();
    for set in &mut t.parameter_sets {
        set.derived.retain(|d| exists(&d.target, &snapshot) && exists(&d.from, &snapshot));
    }
    t
}

/// The thesis's published numbers about its drivelines and cars, each with its source: the
/// comparison side of the reproductions (`cargo xtask reproduce`) and of the tests, kept
/// here once.
pub mod thesis {
    /// A number as the thesis prints it (decimal comma kept), with the unit of its last
    /// printed digit: the tolerance of a comparison "to its printed precision".
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct Printed {
        /// The text as printed.
        pub text: &'static str,
        /// Its value.
        pub value: f64,
        /// One unit of the last printed digit.
        pub last_digit: f64,
    }

    const fn hz(text: &'static str, value: f64, last_digit: f64) -> Printed {
        Printed { text, value, last_digit }
    }

    /// Table 4.3: natural frequencies of the 2WD model below 400 Hz \[Hz\].
    pub const TABLE_4_3_HZ: [Printed; 6] = [
        hz("4,03", 4.03, 0.01),
        hz("9,42", 9.42, 0.01),
        hz("12,59", 12.59, 0.01),
        hz("50,856", 50.856, 0.001),
        hz("109,68", 109.68, 0.01),
        hz("139,04", 139.04, 0.01),
    ];

    /// Table 4.4: natural frequencies of the 4WD model (x = 0.28) below 400 Hz \[Hz\].
    pub const TABLE_4_4_HZ: [Printed; 9] = [
        hz("4,37", 4.37, 0.01),
        hz("8,92", 8.92, 0.01),
        hz("9,42", 9.42, 0.01),
        hz("9,42", 9.42, 0.01),
        hz("15,04", 15.04, 0.01),
        hz("46,34", 46.34, 0.01),
        hz("74,05", 74.05, 0.01),
        hz("111,21", 111.21, 0.01),
        hz("212,84", 212.84, 0.01),
    ];

    /// The resonance of the diesel car on the rig (Test3b, Figs. 6.1–6.5: wheels removed,
    /// electric motors on the hubs, §5.1.2) \[Hz\].
    pub const RIG_RESONANCE_HZ: Printed = hz("43", 43.0, 1.0);
    /// The resonance of the second car on the road (Fig. 6.6, at 1741 rpm) \[Hz\].
    pub const ROAD_RESONANCE_HZ: Printed = hz("46,1", 46.1, 0.1);
    /// The gear both were driven in (Test3, §5.1.3).
    pub const RESONANCE_GEAR: usize = 4;
    /// The 4WD mode the thesis studies (§6.1.1: "the sixth natural frequency … 46 Hz").
    pub const RESONANCE_MODE: usize = 6;
    /// Fig. 6.8: every inertia and stiffness changed by this much, one at a time.
    pub const FIG_6_8_CHANGE: f64 = -0.2;
    /// Fig. 6.8: the parameters that "mainly determine" the 6th mode.
    pub const FIG_6_8_DOMINANT: [&str; 2] = ["k6", "J12"];
    /// Fig. 6.5: the engine speed of the rig spectrum \[rpm\].
    pub const FIG_6_5_RPM: f64 = 1750.0;
    /// Fig. 6.5: the firing order's frequency at that speed \[Hz\].
    pub const FIG_6_5_FIRING_HZ: Printed = hz("58,3", 58.3, 0.1);
    /// Fig. 6.5: the 3rd half order's frequency, the "larger peak" \[Hz\].
    pub const FIG_6_5_SUB_HZ: Printed = hz("43,75", 43.75, 0.01);
    /// Fig. 6.5: the half order (N = 3 in (2.1)) that excites the resonance.
    pub const FIG_6_5_SUB_ORDER: f64 = 1.5;
    /// Fig. 6.13: the flywheel inertia changed by ± this much.
    pub const FIG_6_13_INERTIA_CHANGE: f64 = 0.10;
    /// Fig. 6.13: "up to 30 %" change of the disturbance amplitude.
    pub const FIG_6_13_AMPLITUDE_CHANGE: f64 = 0.30;
    /// Fig. 6.13: "three times the change when a change in compression rate where done".
    pub const FIG_6_13_TIMES_COMPRESSION: f64 = 3.0;
    /// Test4 (§5.1.3): the fixed engine torque \[N m\].
    pub const TEST4_TORQUE_NM: f64 = 50.0;
    /// Test4, Figs. 5.8–5.10: the gears compared; the amplitude "rises with higher gears".
    pub const TEST4_GEARS: [usize; 3] = [4, 5, 6];
    /// Test3 (§5.1.3): the run-up excites the firing order over this band \[Hz\].
    pub const TEST3_BAND_HZ: (f64, f64) = (33.0, 100.0);
}

/// Shear modulus of steel \[Pa\] (a typical handbook value for carbon steel; used by the
/// shaft example).
pub const STEEL_SHEAR_MODULUS_PA: f64 = 79.3e9;
/// Density of steel \[kg/m³\] (typical handbook value).
pub const STEEL_DENSITY_KG_M3: f64 = 7850.0;
/// Stiffness of the ground spring that clamps the shaft example's fixed end \[N m/rad\]: 5e7
/// times the whole shaft's 2.0e4, so the clamp moves the modes by ~2e-8 relative (assumed:
/// "fixed" for any printed digit; the accurate eigen route resolves the spread).
pub const SHAFT_CLAMP_STIFFNESS_NM_PER_RAD: f64 = 1e12;

/// A steel shaft, 1 m long and 40 mm in diameter, fixed at one end by a stiff ground spring
/// and free at the other, in `segments` segments: the continuous shaft's modes are
/// `f_n = (2n − 1)/(4L) · √(G/ρ)` (794.6, 2384, 3973 Hz), which the discretisation approaches
/// as `O(1/N²)`. The source of `data/examples/steel-shaft-fixed-free.ron` (200 segments).
pub fn steel_shaft_fixed_free(segments: usize) -> Topology {
    let body =
        |name: &str, note: &str| Body { assumed: false, name: name.into(), inertia_kg_m2: 0.0, note: note.into() };
    Topology {
        name: "steel-shaft-fixed-free".into(),
        description: format!(
            "A uniform steel shaft (1 m, 40 mm, G = {STEEL_SHEAR_MODULUS_PA:e} Pa, ρ = {STEEL_DENSITY_KG_M3} kg/m³) \
             fixed at `root` and free at `tip`, {segments} segments: f_n = (2n − 1)/(4L)·√(G/ρ)."
        ),
        bodies: vec![
            body("root", "fixed end: half a segment's inertia from the shaft, clamped to ground"),
            body("tip", "free end: half a segment's inertia from the shaft"),
        ],
        elements: vec![],
        grounds: vec![Ground {
            assumed: true,
            name: "clamp".into(),
            body: "root".into(),
            stiffness_nm_per_rad: SHAFT_CLAMP_STIFFNESS_NM_PER_RAD,
            damping_nm_s_per_rad: 0.0,
            note: "a stiff ground spring for the fixed end (assumed, see SHAFT_CLAMP_STIFFNESS_NM_PER_RAD)".into(),
        }],
        dampers: vec![],
        excitations: vec![],
        outputs: vec![],
        gearbox: None,
        final_drive: None,
        vehicle: None,
        parameter_sets: vec![],
        shafts: vec![Shaft {
            name: "shaft".into(),
            from: "root".into(),
            to: "tip".into(),
            length_m: 1.0,
            outer_diameter_m: 0.04,
            inner_diameter_m: 0.0,
            shear_modulus_pa: STEEL_SHEAR_MODULUS_PA,
            density_kg_m3: STEEL_DENSITY_KG_M3,
            segments,
            note: "steel, handbook values".into(),
        }],
        tyres: None,
        sources: None,
    }
}

/// A synthetic driveline of `n` bodies for scaling studies: a chain grounded at its first
/// body (or, with `branched`, a comb: every fourth body hangs off the body two before it),
/// inertias 0.01–0.91 kg m² and stiffnesses 1e4–1.01e6 N m/rad in repeating patterns, a
/// relative damper of 0.5 N m s/rad on every element. All values assumed (test data).
pub fn lumped_chain(n: usize, branched: bool) -> Topology {
    assert!(n >= 1, "at least one body");
    let bodies = (0..n)
        .map(|i| Body {
            assumed: true,
            name: format!("b{i}"),
            inertia_kg_m2: 0.01 * (1.0 + (i % 7) as f64 * 15.0),
            note: String::new(),
        })
        .collect();
    let elements = (1..n)
        .map(|i| Element {
            assumed: true,
            name: format!("k{i}"),
            from: format!("b{}", if branched && i % 4 == 3 { i - 2 } else { i - 1 }),
            to: format!("b{i}"),
            stiffness_nm_per_rad: 1e4 * (1.0 + (i % 5) as f64 * 25.0),
            damping_nm_s_per_rad: 0.5,
            ratio: None,
            note: String::new(),
        })
        .collect();
    Topology {
        name: format!("{}-{n}", if branched { "comb" } else { "chain" }),
        description: "synthetic scaling-study driveline (assumed values)".into(),
        bodies,
        elements,
        grounds: vec![Ground {
            assumed: true,
            name: "ground".into(),
            body: "b0".into(),
            stiffness_nm_per_rad: 1e3,
            damping_nm_s_per_rad: 1.0,
            note: String::new(),
        }],
        ..Default::default()
    }
}

/// The examples in `data/examples/` (file name without `.ron`, topology).
pub fn examples() -> Vec<(&'static str, Topology)> {
    vec![("steel-shaft-fixed-free", steel_shaft_fixed_free(200))]
}

/// The bundled presets, by name, with a one-line summary each.
pub fn presets() -> Vec<(Topology, &'static str)> {
    vec![
        (rabeih_2wd(), "14-body rear-wheel drive, thesis Table 4.1, unit ratios (Table 4.3)"),
        (
            rabeih_4wd(THESIS_LENGTH_RATIO, InertiaRule::Table),
            "19-body 4WD, x = 0.28, Table 4.4's inertia rule J15 = J10/x (reproduces Table 4.4)",
        ),
        (
            rabeih_4wd(THESIS_LENGTH_RATIO, InertiaRule::Text),
            "19-body 4WD, x = 0.28, the text's inertia rule J15 = J10·x (MODEL.md §5.2)",
        ),
        (a4_tdi_quattro(), "Audi A4 2.0 TDI quattro: 4WD, 6 gears on k8 (ratios assumed), final drive 1"),
        (a5_tfsi_quattro(), "Audi A5 2.0 TFSI quattro: the A4 driveline, 4th gear = A4's 3rd, petrol engine"),
        (with_tyres(a4_tdi_quattro()), "the A4 with a torsional tyre model per wheel (rim, belt, sidewall; assumed)"),
        (with_tyres(a5_tfsi_quattro()), "the A5 with a torsional tyre model per wheel (rim, belt, sidewall; assumed)"),
    ]
}
