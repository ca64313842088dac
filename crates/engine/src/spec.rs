//! The engine description: plain structs with units in their field names, read from RON.

use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// The fuel, which sets the defaults for the stoichiometric air/fuel ratio and the heating
/// value (MODEL.md §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Fuel {
    /// Spark-ignited petrol engine: load through the intake pressure.
    Petrol,
    /// Compression-ignited diesel engine: load mainly through λ.
    Diesel,
}

impl Fuel {
    /// Stoichiometric air/fuel ratio `(A/F)_s`: 14.7 petrol, 14.5 diesel (MODEL.md §3, assumed).
    pub fn stoichiometric_afr(self) -> f64 {
        match self {
            Fuel::Petrol => 14.7,
            Fuel::Diesel => 14.5,
        }
    }

    /// Lower heating value `q_HV` \[J/kg\]: 44 MJ/kg petrol, 42.5 MJ/kg diesel (MODEL.md §3,
    /// assumed; the GM lab engine of the thesis's Table 5.4 uses 45 MJ/kg).
    pub fn heating_value_j_per_kg(self) -> f64 {
        match self {
            Fuel::Petrol => 44.0e6,
            Fuel::Diesel => 42.5e6,
        }
    }

    /// Lower-case name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            Fuel::Petrol => "petrol",
            Fuel::Diesel => "diesel",
        }
    }
}

/// Cylinder geometry in one of the two forms the thesis quotes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Geometry {
    /// Bore, stroke and compression ratio (Tables 5.7, 6.1, 6.2).
    BoreStroke {
        /// Bore \[m\].
        bore_m: f64,
        /// Stroke \[m\] (twice the crank radius).
        stroke_m: f64,
        /// Compression ratio ε = V_max/V_min.
        compression_ratio: f64,
    },
    /// Crank radius, piston area and clearance volume (Table 5.4).
    RadiusArea {
        /// Crank radius \[m\].
        crank_radius_m: f64,
        /// Piston area \[m²\].
        piston_area_m2: f64,
        /// Clearance volume \[m³\].
        clearance_volume_m3: f64,
    },
}

/// Combustion phasing (MODEL.md §3.4 and §3.7). Angles in degrees, firing-TDC convention
/// (negative before TDC).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Combustion {
    /// Start of combustion θ_SOC \[deg\] (the thesis's "35° BTDC" is −35).
    pub start_deg: f64,
    /// Flame development angle Δθ_d \[deg\]: SOC to 10 % burned.
    pub flame_development_deg: f64,
    /// Rapid burn angle Δθ_b \[deg\]: 10 % to 85 % burned.
    pub rapid_burn_deg: f64,
    /// MFB50 of optimal phasing \[deg ATDC\]; θ_c = mfb50 − this. Default 8 (MODEL.md §3.4,
    /// Eriksson–Andersson).
    #[serde(default = "default_mfb50_optimum")]
    pub mfb50_optimum_deg: f64,
}

fn default_mfb50_optimum() -> f64 {
    8.0
}

/// How the residual gas temperature `T_r` is found (MODEL.md §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ResidualTemperature {
    /// `T_r = T_e(θ_EVO)`, solved consistently with `T_ivc` (closed form; the default). The
    /// model has no heat loss, so this `T_r` is high.
    Consistent,
    /// A fixed residual temperature \[K\].
    Fixed(f64),
}

/// Thermodynamic parameters of the pressure model. [`Thermo::defaults`] gives MODEL.md §3's
/// documented assumptions for a fuel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thermo {
    /// Inlet valve closing θ_IVC \[deg\] (default −180, BDC; the thesis's Table 5.4 "180°").
    pub ivc_deg: f64,
    /// Exhaust valve opening θ_EVO \[deg\] (default +180, BDC; assumed).
    pub evo_deg: f64,
    /// Polytropic exponent of compression k_c (default 1.30, assumed).
    pub compression_exponent: f64,
    /// Polytropic exponent of expansion k_e (default 1.30, assumed).
    pub expansion_exponent: f64,
    /// Specific heat at constant volume c_v \[J/(kg K)\] (default 1000, assumed).
    pub cv_j_per_kg_k: f64,
    /// Intake temperature T_im \[K\] (default 300, assumed).
    pub intake_temperature_k: f64,
    /// Exhaust manifold pressure p_em \[Pa\] (default 1.1 bar, assumed).
    pub exhaust_pressure_pa: f64,
    /// Stoichiometric air/fuel ratio (A/F)_s.
    pub stoichiometric_afr: f64,
    /// Fuel heating value q_HV \[J/kg\].
    pub heating_value_j_per_kg: f64,
    /// Residual gas fraction x_r, in \[0, 1).
    pub residual_gas_fraction: f64,
    /// How T_r is found.
    pub residual_temperature: ResidualTemperature,
}

impl Thermo {
    /// MODEL.md §3's defaults for `fuel`, with residual gas fraction `x_r`.
    pub fn defaults(fuel: Fuel, residual_gas_fraction: f64) -> Self {
        Self {
            ivc_deg: -180.0,
            evo_deg: 180.0,
            compression_exponent: 1.30,
            expansion_exponent: 1.30,
            cv_j_per_kg_k: 1000.0,
            intake_temperature_k: 300.0,
            exhaust_pressure_pa: 1.1e5,
            stoichiometric_afr: fuel.stoichiometric_afr(),
            heating_value_j_per_kg: fuel.heating_value_j_per_kg(),
            residual_gas_fraction,
            residual_temperature: ResidualTemperature::Consistent,
        }
    }
}

/// The load-setting inputs of one operating point. Engine speed is not among them: the
/// Eriksson–Andersson model has no speed dependence; speed enters only through the
/// reciprocating inertia and the order frequencies.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatingPoint {
    /// Intake manifold pressure p_im \[Pa\] (= p_ivc).
    pub intake_pressure_pa: f64,
    /// Air/fuel equivalence ratio λ.
    pub lambda: f64,
}

/// What a cylinder does (MODEL.md §4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CylinderState {
    /// Normal combustion.
    Firing,
    /// Valves work, no combustion (ΔT_comb = 0): a motored polytropic loop.
    Misfire,
    /// Valves shut: the trapped charge is compressed and expanded polytropically every
    /// revolution ([`crate::DEACTIVATED_TRAPPED_PRESSURE_FACTOR`] sets the trapped pressure).
    Deactivated,
}

impl CylinderState {
    /// Lower-case name, as printed.
    pub fn name(self) -> &'static str {
        match self {
            CylinderState::Firing => "firing",
            CylinderState::Misfire => "misfire",
            CylinderState::Deactivated => "deactivated",
        }
    }
}

/// A complete engine description. Read it from RON with [`crate::Engine::from_ron_str`] and
/// validate it with [`crate::Engine::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineSpec {
    /// Short name, e.g. `a4-2.0-tdi`.
    pub name: String,
    /// One line for listings.
    #[serde(default)]
    pub description: String,
    /// Petrol or diesel.
    pub fuel: Fuel,
    /// Cylinder geometry.
    pub geometry: Geometry,
    /// Con-rod length l \[m\].
    pub rod_length_m: f64,
    /// Number of cylinders (1 to [`crate::MAX_CYLINDERS`]).
    pub cylinders: usize,
    /// Firing order, cylinder numbers from 1; `None` takes [`crank::default_firing_order`].
    /// Cylinders fire evenly, 720°/N apart, in this order.
    #[serde(default)]
    pub firing_order: Option<Vec<usize>>,
    /// Combustion phasing.
    pub combustion: Combustion,
    /// Thermodynamic parameters.
    pub thermo: Thermo,
    /// The default operating point.
    pub operating_point: OperatingPoint,
    /// Crankcase pressure p_cc \[Pa\] behind the piston (default 101 325; 0 reproduces the
    /// thesis's (3.23)).
    #[serde(default = "default_crankcase_pressure")]
    pub crankcase_pressure_pa: f64,
    /// Oscillating mass per cylinder m_rec \[kg\] (piston, pin, part of the rod); default 0 as
    /// in the thesis.
    #[serde(default)]
    pub reciprocating_mass_kg: f64,
    /// State per cylinder number (index 0 is cylinder 1); `None` = all firing.
    #[serde(default)]
    pub cylinder_states: Option<Vec<CylinderState>>,
    /// Cylinder-to-cylinder variation: a scale per cylinder number on the trapped charge
    /// (that cylinder's p_ivc = scale · p_im); `None` = all 1.
    #[serde(default)]
    pub charge_scale: Option<Vec<f64>>,
    /// Where each value comes from: field path → source ("thesis Table 5.4", "MODEL.md §3", …).
    #[serde(default)]
    pub sources: BTreeMap<String, String>,
    /// The field paths of [`EngineSpec::sources`] whose values are assumed (not from the
    /// thesis or a cited source): reports list and label them.
    #[serde(default, skip_serializing_if = "BTreeSet::is_empty")]
    pub assumed: BTreeSet<String>,
}

/// Default crankcase pressure: one standard atmosphere \[Pa\] (MODEL.md §4).
pub const STANDARD_ATMOSPHERE_PA: f64 = 101_325.0;

fn default_crankcase_pressure() -> f64 {
    STANDARD_ATMOSPHERE_PA
}
