//! The engines of the thesis as reference problems: the source of the presets in
//! `data/engines/`, and what tests, benches and reproductions use.
//!
//! Each field's source is recorded in [`EngineSpec::sources`]; values the thesis does not
//! give are MODEL.md §3's documented defaults and say "assumed".

use crate::spec::{Combustion, EngineSpec, Fuel, Geometry, OperatingPoint, STANDARD_ATMOSPHERE_PA, Thermo};
use std::collections::{BTreeMap, BTreeSet};

/// Where the values come from: `(field path, source)`, cited and assumed listed apart so
/// that [`EngineSpec::assumed`] says which are assumed as data. Every bundled engine shares
/// the first entries of each list.
type Sources = (BTreeMap<String, String>, BTreeSet<String>);

fn sources(cited: &[(&str, &str)], assumed: &[(&str, &str)]) -> Sources {
    let shared_cited = [
        ("crankcase_pressure_pa", "ambient (MODEL.md §4)"),
        ("reciprocating_mass_kg", "0, as in the thesis"),
        ("firing_order", "1-3-4-2 (MODEL.md §4)"),
    ];
    let shared_assumed = [(
        "thermo",
        "MODEL.md §3 defaults: IVC −180°, EVO 180°, k_c = k_e = 1.30, c_v 1000 J/(kg K), T_im 300 K, p_em 1.1 bar",
    )];
    let assumed_entries: Vec<&(&str, &str)> = shared_assumed.iter().chain(assumed).collect();
    let map = shared_cited
        .iter()
        .chain(cited)
        .chain(assumed_entries.iter().copied())
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    (map, assumed_entries.iter().map(|(k, _)| k.to_string()).collect())
}

/// A four-cylinder preset with the defaults every bundled engine shares: default firing
/// order (1-3-4-2), ambient crankcase pressure, no reciprocating mass (as in the thesis), all
/// cylinders firing with equal charge.
#[allow(clippy::too_many_arguments)]
fn four_cylinder(
    name: &str,
    description: &str,
    fuel: Fuel,
    geometry: Geometry,
    rod_length_m: f64,
    combustion: Combustion,
    thermo: Thermo,
    operating_point: OperatingPoint,
    (sources, assumed): Sources,
) -> EngineSpec {
    EngineSpec {
        name: name.into(),
        description: description.into(),
        fuel,
        geometry,
        rod_length_m,
        cylinders: 4,
        firing_order: None,
        combustion,
        thermo,
        operating_point,
        crankcase_pressure_pa: STANDARD_ATMOSPHERE_PA,
        reciprocating_mass_kg: 0.0,
        cylinder_states: None,
        charge_scale: None,
        sources,
        assumed,
    }
}

/// GM Family II 2.2 L SI lab engine of the thesis's §5.2 (Tables 5.4–5.5, RPM1): R 45 mm,
/// A_p 52.8 cm², V_cl 6.29e-5 m³ (ε ≈ 8.55), l 147 mm, x_r 0.1, λ 1, SOC 35° BTDC,
/// Δθ_d 10°, Δθ_b 20°, q_HV 45 MJ/kg. Four cylinders (the Family II is an inline four).
/// The intake pressure of Fig. 5.2 is not tabulated: 0.5 bar (assumed).
pub fn gm_family2_si() -> EngineSpec {
    four_cylinder(
        "gm-family2-si",
        "GM Family II SI lab engine, thesis Tables 5.4-5.5 (RPM1)",
        Fuel::Petrol,
        Geometry::RadiusArea { crank_radius_m: 0.045, piston_area_m2: 52.8e-4, clearance_volume_m3: 6.29e-5 },
        0.147,
        Combustion { start_deg: -35.0, flame_development_deg: 10.0, rapid_burn_deg: 20.0, mfb50_optimum_deg: 8.0 },
        Thermo { heating_value_j_per_kg: 45.0e6, ..Thermo::defaults(Fuel::Petrol, 0.1) },
        OperatingPoint { intake_pressure_pa: 0.5e5, lambda: 1.0 },
        sources(
            &[
                ("geometry", "thesis Table 5.4"),
                ("rod_length_m", "thesis Table 5.4"),
                ("cylinders", "GM Family II is an inline four"),
                ("combustion", "thesis Table 5.5 (RPM1); MFB50_opt 8° ATDC (Eriksson–Andersson)"),
                ("thermo.residual_gas_fraction", "thesis Table 5.4"),
                ("thermo.heating_value_j_per_kg", "thesis Table 5.4"),
                ("operating_point.lambda", "thesis Table 5.4"),
            ],
            &[("operating_point.intake_pressure_pa", "Fig. 5.2 is not tabulated")],
        ),
    )
}

/// The same engine with the RPM2 parameters of Table 5.6 (rapid burn angle 18°).
pub fn gm_family2_si_rpm2() -> EngineSpec {
    let mut spec = gm_family2_si();
    spec.name = "gm-family2-si-rpm2".into();
    spec.description = "GM Family II SI lab engine, thesis Tables 5.4 and 5.6 (RPM2)".into();
    spec.combustion.rapid_burn_deg = 18.0;
    spec.sources.insert("combustion".into(), "thesis Table 5.6 (RPM2); MFB50_opt 8° ATDC (Eriksson–Andersson)".into());
    spec
}

/// Audi A4 2.0 TDI diesel (thesis Tables 5.7 and 6.1): bore 81 mm, stroke 95.5 mm, ε 16.5,
/// 1968 cm³. Rod 144 mm, p_im 1.0 bar, λ 2.0, SOC 5° BTDC, Δθ_d 6°, Δθ_b 24°, x_r 0.05:
/// MODEL.md §3's assumed defaults for a diesel.
pub fn a4_2_0_tdi() -> EngineSpec {
    four_cylinder(
        "a4-2.0-tdi",
        "Audi A4 2.0 TDI diesel, thesis Tables 5.7/6.1",
        Fuel::Diesel,
        Geometry::BoreStroke { bore_m: 0.081, stroke_m: 0.0955, compression_ratio: 16.5 },
        0.144,
        Combustion { start_deg: -5.0, flame_development_deg: 6.0, rapid_burn_deg: 24.0, mfb50_optimum_deg: 8.0 },
        Thermo::defaults(Fuel::Diesel, 0.05),
        OperatingPoint { intake_pressure_pa: 1.0e5, lambda: 2.0 },
        sources(
            &[("geometry", "thesis Tables 5.7 and 6.1"), ("cylinders", "1968 cm³ inline four (thesis Table 5.7)")],
            &[
                ("rod_length_m", "MODEL.md §3"),
                ("combustion", "MODEL.md §3 diesel defaults; thesis §3.3.7"),
                ("thermo.residual_gas_fraction", "MODEL.md §3, thesis §3.3.7"),
                ("thermo.heating_value_j_per_kg", "MODEL.md §3"),
                ("operating_point", "MODEL.md §3"),
            ],
        ),
    )
}

/// Audi A5 2.0 TFSI petrol (thesis Table 6.2): bore 82.5 mm, stroke 92.8 mm, ε 9.6,
/// 1984 cm³. Rod 144 mm, p_im 0.5 bar, λ 1, SOC 25° BTDC, Δθ_d 10°, Δθ_b 20°, x_r 0.1:
/// MODEL.md §3's assumed defaults.
pub fn a5_2_0_tfsi() -> EngineSpec {
    four_cylinder(
        "a5-2.0-tfsi",
        "Audi A5 2.0 TFSI petrol, thesis Table 6.2",
        Fuel::Petrol,
        Geometry::BoreStroke { bore_m: 0.0825, stroke_m: 0.0928, compression_ratio: 9.6 },
        0.144,
        Combustion { start_deg: -25.0, flame_development_deg: 10.0, rapid_burn_deg: 20.0, mfb50_optimum_deg: 8.0 },
        Thermo::defaults(Fuel::Petrol, 0.1),
        OperatingPoint { intake_pressure_pa: 0.5e5, lambda: 1.0 },
        sources(
            &[("geometry", "thesis Table 6.2"), ("cylinders", "1984 cm³ inline four (thesis Table 6.2)")],
            &[
                ("rod_length_m", "MODEL.md §3"),
                ("combustion", "MODEL.md §3"),
                ("thermo.residual_gas_fraction", "MODEL.md §3"),
                ("thermo.heating_value_j_per_kg", "MODEL.md §3"),
                ("operating_point", "MODEL.md §3"),
            ],
        ),
    )
}

/// Every bundled engine, in listing order.
pub fn presets() -> Vec<EngineSpec> {
    vec![gm_family2_si(), gm_family2_si_rpm2(), a4_2_0_tdi(), a5_2_0_tfsi()]
}

/// The thesis's published numbers about its engines, each with its source: the comparison
/// side of the reproductions and tests, kept here once.
pub mod thesis {
    /// Example 2.1: the number of cylinders.
    pub const EXAMPLE_2_1_CYLINDERS: usize = 8;
    /// Example 2.1: the engine speed \[rpm\].
    pub const EXAMPLE_2_1_RPM: f64 = 1200.0;
    /// Example 2.1: the firing frequency with every cylinder active \[Hz\].
    pub const EXAMPLE_2_1_ALL_HZ: f64 = 80.0;
    /// Example 2.1: the cylinders left active.
    pub const EXAMPLE_2_1_ACTIVE: usize = 4;
    /// Example 2.1: the firing frequency with those active \[Hz\].
    pub const EXAMPLE_2_1_ACTIVE_HZ: f64 = 40.0;
    /// Figs. 6.11–6.12: the compression ratio changed by ± this much.
    pub const FIG_6_11_COMPRESSION_CHANGE: f64 = 0.10;
    /// Figs. 6.11–6.12: "approximately 12 %" change of the disturbance amplitude.
    pub const FIG_6_11_AMPLITUDE_CHANGE: f64 = 0.12;
}
