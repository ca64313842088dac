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
    Body, Damper, Derived, Element, FinalDrive, Gearbox, Ground, ParameterSet, Port, Power, Scalar, Topology,
    VehicleData,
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
    rabeih(&RabeihOptions {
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
    })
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

    let body = |name: String, inertia: f64, note: String| Body { name, inertia_kg_m2: inertia, note };
    let element = |name: String, from: String, to: String, k: f64, c: f64, note: String| Element {
        name,
        from,
        to,
        stiffness_nm_per_rad: k,
        damping_nm_s_per_rad: c,
        ratio: None,
        note,
    };
    let damper =
        |name: String, body: String, c: f64, note: String| Damper { name, body, damping_nm_s_per_rad: c, note };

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
    let mut outputs =
        vec![Port { name: "rear_left".into(), body: j(13) }, Port { name: "rear_right".into(), body: j(14) }];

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
        outputs.extend([
            Port { name: "front_left".into(), body: j(18) },
            Port { name: "front_right".into(), body: j(19) },
        ]);
    }

    let gearbox = opts.gear_ratios.as_ref().map(|(ratios, source)| Gearbox {
        element: k(8),
        ratios: ratios.clone(),
        source: source.clone(),
    });
    let final_drive = opts.final_drive.as_ref().map(|(ratio, source)| FinalDrive {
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
        excitations: (1..=n).map(|i| Port { name: format!("cylinder_{i}"), body: throw(i) }).collect(),
        outputs,
        gearbox,
        final_drive,
        vehicle: opts.vehicle.clone(),
        parameter_sets,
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
    ]
}
