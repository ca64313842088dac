//! The declarative description of a driveline, as read from and written to RON.
//!
//! Every component has a name; connections refer to bodies by name, never by index.
//! Field names carry their unit. Unknown fields are rejected, so a typo in a file is an
//! error, not a silently ignored parameter.

use serde::{Deserialize, Serialize};

/// A whole driveline: bodies, the elements that join them, ground, ports and gears.
///
/// `Default` is the empty (invalid) driveline, for struct literals that name only what they
/// have: `Topology { name, bodies, elements, ..Default::default() }`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Topology {
    /// Short identifier (the preset name for bundled presets).
    pub name: String,
    /// What this driveline is and where its numbers come from.
    #[serde(default)]
    pub description: String,
    /// Rigid rotating bodies. Their order is the order of the degrees of freedom.
    pub bodies: Vec<Body>,
    /// Torsional springs (with optional relative dampers) between two bodies.
    #[serde(default)]
    pub elements: Vec<Element>,
    /// Springs and/or dampers from a body to ground (the mean-speed reference), e.g. tyres.
    #[serde(default)]
    pub grounds: Vec<Ground>,
    /// Absolute dampers: viscous damping of one body against ground.
    #[serde(default)]
    pub dampers: Vec<Damper>,
    /// Named excitation ports: which body each torque source (cylinder) drives.
    #[serde(default)]
    pub excitations: Vec<Port>,
    /// Named outputs: the bodies whose speed is observed (the wheels).
    #[serde(default)]
    pub outputs: Vec<Port>,
    /// The gearbox: which element carries the selected gear's ratio.
    #[serde(default)]
    pub gearbox: Option<Gearbox>,
    /// The final drive: which elements carry the axle ratio.
    #[serde(default)]
    pub final_drive: Option<FinalDrive>,
    /// The car around the driveline: default engine, tyres, road load (used by the
    /// whole-vehicle crate; the driveline itself never reads it).
    #[serde(default)]
    pub vehicle: Option<VehicleData>,
    /// Named parameter sets beside the built-in `elements` set (every inertia and stiffness
    /// on its own): a generator's independent parameters, from which some component values
    /// follow (the thesis's J1…J14, k1…k15 and x for its 4WD car, Table 4.2).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parameter_sets: Vec<ParameterSet>,
    /// Distributed-mass shafts between two bodies, each expanded into segments (lumped
    /// bodies and springs with generated names) when the driveline is validated.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub shafts: Vec<Shaft>,
    /// A torsional tyre model at every wheel output (see [`TyreModel`]), expanded when the
    /// driveline is validated; `None`: each wheel body is rim and tyre in one (Rabeih's
    /// one-body wheels, the thesis's presets).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tyres: Option<TyreModel>,
    /// Disturbance sources in the driveline that are not engine orders (Cardan joints, gear
    /// meshes, tyre non-uniformity, tone-ring pitch errors): where they act and how strong
    /// they are; the simulation and the search pattern switch each on or off by name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sources: Option<DisturbanceSources>,
}

/// Driveline disturbances that are not engine orders (see [`Topology::sources`]). Each
/// acts at an order of a shaft's mean speed and goes through the same linear model as the
/// engine's orders:
///
/// * a **Cardan joint** at angle `β` in element `e` makes its output lag its input by
///   `Δθ = (β²/4) sin 2θ` (`tan θ₂ = tan θ₁ / cos β` to second order in `β`; Seherr-Thoss,
///   Schmelz & Aucktor 2006, *Universal Joints and Driveshafts*, 2nd ed., Springer, §1.2):
///   the 2nd order of the shaft's speed, imposed on the element's strain;
/// * a **gear mesh** in element `e` has a transmission error `TE cos(z θ)` at its tooth
///   count `z` (Smith 2003, *Gear Noise and Vibration*, 2nd ed., Marcel Dekker, ch. 2),
///   imposed on the element's strain likewise;
/// * **tyre non-uniformity**: a tangential force variation at the 1st and 2nd wheel order,
///   a torque `F r₀` at each tyre's contact, its phase independent per tyre (Pacejka 2012,
///   *Tire and Vehicle Dynamics*, 3rd ed., §9.2 on tyre uniformity);
/// * **tone-ring pitch errors**: each tooth off its nominal position by an independent
///   error of RMS `σ`; the sensor then reports wheel orders `k = 1 … N/2` of amplitude
///   `ω k A_k`, `A_k` the pattern's harmonic (expected RMS `2σ/√N`).
///
/// An imposed strain is the element's `from` body's angle in the model's coordinates (the
/// real shaft angle on every body upstream of the final drive of the bundled presets).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSources {
    /// Cardan (universal) joints.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cardan_joints: Vec<CardanJoint>,
    /// Gear meshes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gear_meshes: Vec<GearMesh>,
    /// Tyre non-uniformity at every wheel output.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tyre_nonuniformity: Option<TyreNonUniformity>,
    /// RMS tooth-position error of the tone rings \[rad\] (`None`: perfect rings).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tooth_pitch_error_rms_rad: Option<f64>,
    /// Where the values come from.
    #[serde(default)]
    pub source: String,
    /// True where the values are assumed rather than taken from a source.
    #[serde(default)]
    pub assumed: bool,
}

/// A Cardan joint in an element (see [`DisturbanceSources`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CardanJoint {
    /// The element (between two bodies) whose strain the joint disturbs.
    pub element: String,
    /// Joint (bend) angle \[degrees\], 0 … 45.
    pub angle_deg: f64,
}

/// A gear mesh in an element (see [`DisturbanceSources`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GearMesh {
    /// The element (between two bodies) whose strain the mesh disturbs.
    pub element: String,
    /// Teeth of the gear on the element's `from` body: the mesh order of its speed.
    pub teeth: u32,
    /// Amplitude of the transmission error as an angle of the `from` body \[rad\].
    pub transmission_error_rad: f64,
}

/// Tangential force variation of every tyre at its contact (see [`DisturbanceSources`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreNonUniformity {
    /// Amplitude at the 1st wheel order \[N\].
    pub first_order_n: f64,
    /// Amplitude at the 2nd wheel order \[N\].
    pub second_order_n: f64,
}

/// The torsional tyre: each wheel output's body splits into the **rim** (hub, brake disc,
/// tone ring — what the sensor sees; it keeps the output port and the absolute dampers) and
/// the **belt** (tread and belt package, body `{wheel body}_belt`), joined by the sidewall,
/// a spring and damper `{wheel body}_sidewall` whose stiffness depends on the inflation
/// pressure. The wheel's ties to ground (the tyre-to-road springs) move to the belt, and so
/// does the tyre's linearised slip damping where the whole-vehicle model adds it: the road
/// acts on the tread. This is the rotational part of the rigid-ring tyre model (Zegelaar
/// 1998, *The dynamic response of tyres to brake torque variations and road unevennesses*,
/// TU Delft; Pacejka 2012, *Tire and Vehicle Dynamics*, 3rd ed., ch. 9), whose rim-belt mode
/// is the torsional resonance an indirect TPMS tracks (Persson, Gustafsson & Drevö 2002,
/// *Indirect tire pressure monitoring using sensor fusion*, SAE 2002-01-1250: 40-50 Hz).
///
/// Values are those of the real tyre; on a driveline that is an equivalent system referred
/// through the final drive (`vehicle.referred_ratio = i`), inertias, stiffnesses and
/// dampings are divided by `i²` when expanded, which keeps every frequency.
///
/// Sidewall stiffness at pressure `p`: `k(p) = k₀ ((1 − β) + β p / p₀)`, `p₀` the placard
/// pressure and `β` the pressure-borne share of the stiffness at `p₀` (the rest is the
/// carcass's structural stiffness).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TyreModel {
    /// Belt and tread inertia of one tyre \[kg m²\] (taken out of the wheel body's inertia).
    pub belt_inertia_kg_m2: f64,
    /// Sidewall torsional stiffness at the placard pressure, `k₀` \[N m/rad\].
    pub sidewall_stiffness_nm_per_rad: f64,
    /// The pressure-borne share `β` of `k₀` (0 … 1).
    pub pressure_share: f64,
    /// Sidewall damping \[N m s/rad\].
    pub sidewall_damping_nm_s_per_rad: f64,
    /// The placard (cold, nominal) pressure `p₀` \[bar\].
    pub placard_pressure_bar: f64,
    /// The pressure of each tyre, by wheel output name (`rear_left`, …) \[bar\]; a wheel
    /// not listed is at the placard pressure.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub pressures_bar: std::collections::BTreeMap<String, f64>,
    /// Where the values come from.
    #[serde(default)]
    pub source: String,
    /// True where the values are assumed rather than taken from a source.
    #[serde(default)]
    pub assumed: bool,
}

impl TyreModel {
    /// The sidewall stiffness at `pressure_bar`, `k₀ ((1 − β) + β p / p₀)` \[N m/rad\] (the
    /// real tyre's, before any referral).
    pub fn sidewall_stiffness_at(&self, pressure_bar: f64) -> f64 {
        let beta = self.pressure_share;
        self.sidewall_stiffness_nm_per_rad * ((1.0 - beta) + beta * pressure_bar / self.placard_pressure_bar)
    }

    /// `dk/dp` \[N m/rad per bar\].
    pub fn sidewall_stiffness_per_bar(&self) -> f64 {
        self.sidewall_stiffness_nm_per_rad * self.pressure_share / self.placard_pressure_bar
    }

    /// The pressure of the tyre at wheel output `wheel` \[bar\].
    pub fn pressure_bar(&self, wheel: &str) -> f64 {
        self.pressures_bar.get(wheel).copied().unwrap_or(self.placard_pressure_bar)
    }
}

/// The name of the belt body that the tyre model adds to wheel body `wheel_body`.
pub fn belt_body_name(wheel_body: &str) -> String {
    format!("{wheel_body}_belt")
}

/// The name of the sidewall element that the tyre model adds to wheel body `wheel_body`.
pub fn sidewall_name(wheel_body: &str) -> String {
    format!("{wheel_body}_sidewall")
}

/// A uniform circular shaft (solid, or hollow with `inner_diameter_m > 0`) of distributed
/// mass and stiffness between two bodies, discretised into `segments` equal parts (thesis
/// (4.2)–(4.4) as corrected in MODEL.md: `J = ρ l π (D⁴ − d⁴)/32`, `k = G π (D⁴ − d⁴)/(32 l)`).
///
/// Segment `j` (of length `l/N`) is a spring `{name}_k{j}`; the `N − 1` inner nodes are bodies
/// `{name}_{j}` with one segment's inertia each, and each end body receives half a segment's
/// inertia (the lumped-mass discretisation: second-order accurate in `1/N`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shaft {
    /// Unique name; the generated bodies and springs start with it.
    pub name: String,
    /// The body at one end.
    pub from: String,
    /// The body at the other end.
    pub to: String,
    /// Length \[m\].
    pub length_m: f64,
    /// Outer diameter \[m\].
    pub outer_diameter_m: f64,
    /// Inner diameter \[m\] (0 for a solid shaft).
    #[serde(default)]
    pub inner_diameter_m: f64,
    /// Shear modulus G \[Pa\] (steel ≈ 79.3e9).
    pub shear_modulus_pa: f64,
    /// Density ρ \[kg/m³\] (steel ≈ 7850).
    pub density_kg_m3: f64,
    /// Number of segments `N ≥ 1`.
    pub segments: usize,
    /// Where the values come from.
    #[serde(default)]
    pub note: String,
}

impl Shaft {
    /// Polar second moment of area `π (D⁴ − d⁴) / 32` \[m⁴\].
    pub fn polar_moment_m4(&self) -> f64 {
        std::f64::consts::PI * (self.outer_diameter_m.powi(4) - self.inner_diameter_m.powi(4)) / 32.0
    }

    /// The whole shaft's inertia `ρ l π (D⁴ − d⁴)/32` \[kg m²\].
    pub fn inertia_kg_m2(&self) -> f64 {
        self.density_kg_m3 * self.length_m * self.polar_moment_m4()
    }

    /// The whole shaft's torsional stiffness `G π (D⁴ − d⁴)/(32 l)` \[N m/rad\].
    pub fn stiffness_nm_per_rad(&self) -> f64 {
        self.shear_modulus_pa * self.polar_moment_m4() / self.length_m
    }

    /// The continuous shaft's torsional wave speed `√(G/ρ)` \[m/s\].
    pub fn wave_speed_m_s(&self) -> f64 {
        (self.shear_modulus_pa / self.density_kg_m3).sqrt()
    }
}

/// A named set of independent parameters. Its parameters are every inertia and stiffness
/// that is not the `target` of a [`Derived`] rule, plus its [`Scalar`]s; changing one of
/// them changes every component value derived from it, as a generator would.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSet {
    /// The set's name (`thesis`); `elements` is reserved for the built-in set.
    pub name: String,
    /// Where the rules come from.
    #[serde(default)]
    pub source: String,
    /// Named numbers that are no component's value (the length ratio `x`), each positive.
    #[serde(default)]
    pub scalars: Vec<Scalar>,
    /// Component values that follow from others.
    #[serde(default)]
    pub derived: Vec<Derived>,
}

/// A named positive number of a [`ParameterSet`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scalar {
    /// Unique name, distinct from every component name (`x`).
    pub name: String,
    /// Its value (positive, finite).
    pub value: f64,
    /// What it is and where it comes from.
    #[serde(default)]
    pub note: String,
}

/// `target = from × Π scalarᵉ`: a component value that follows from another of the same
/// kind (an inertia from an inertia, a stiffness from a stiffness) and the set's scalars.
/// The file keeps the target's value too; it must equal the rule's (checked when the set
/// is used), so that every other command reads the same number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Derived {
    /// The derived inertia or stiffness (`J15`).
    pub target: String,
    /// The independent component it follows (`J10`).
    pub from: String,
    /// Powers of the set's scalars (`[(scalar: "x", exponent: -1)]` for `J15 = J10/x`).
    #[serde(default)]
    pub powers: Vec<Power>,
}

/// One factor `scalarᵉ` of a [`Derived`] rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Power {
    /// The scalar's name.
    pub scalar: String,
    /// Its integer exponent.
    pub exponent: i32,
}

/// What a whole-vehicle computation needs beyond M, C and K (MODEL.md §5.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleData {
    /// Name of the default engine preset (e.g. `a4-2.0-tdi`).
    pub engine: String,
    /// Tyre rolling radius r₀ \[m\].
    pub rolling_radius_m: f64,
    /// Ratio folded into an equivalent system's wheel side: the model's wheel bodies turn
    /// this many times faster than the real wheels (1 when the wheel bodies are the wheels).
    pub referred_ratio: f64,
    /// Vehicle mass \[kg\] for the road load.
    pub mass_kg: f64,
    /// Aerodynamic drag coefficient c_w.
    pub drag_coefficient: f64,
    /// Frontal area \[m²\].
    pub frontal_area_m2: f64,
    /// Rolling resistance coefficient c_r.
    pub rolling_resistance: f64,
    /// Longitudinal slip stiffness C_x of one tyre \[N per unit slip\] (MODEL.md §5.4).
    pub slip_stiffness_n: f64,
    /// Where these values come from.
    #[serde(default)]
    pub note: String,
    /// Whether the value is assumed (not from the thesis or a cited source): reports list it
    /// and label it wherever it is printed. The note or source says why.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assumed: bool,
}

/// A rigid rotating body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Unique name (the thesis's `J1`, `J2`, …).
    pub name: String,
    /// Mass moment of inertia [kg m²]; must be positive.
    pub inertia_kg_m2: f64,
    /// What the body is and where the value comes from.
    #[serde(default)]
    pub note: String,
    /// Whether the value is assumed (not from the thesis or a cited source): reports list it
    /// and label it wherever it is printed. The note or source says why.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assumed: bool,
}

/// A torsional spring between two bodies, with an optional relative damper in parallel and
/// an optional fixed speed ratio.
///
/// With ratio `r = ω_from/ω_to` the spring sits on the output side: its energy is
/// `½ k (θ_from/r − θ_to)²` (MODEL.md §5.3), which keeps M, C and K symmetric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Element {
    /// Unique name (the thesis's `k1`, `k2`, …).
    pub name: String,
    /// Input-side body.
    pub from: String,
    /// Output-side body.
    pub to: String,
    /// Torsional stiffness [N m/rad], referred to the output side; must be ≥ 0.
    pub stiffness_nm_per_rad: f64,
    /// Relative viscous damping in parallel [N m s/rad]; must be ≥ 0.
    #[serde(default)]
    pub damping_nm_s_per_rad: f64,
    /// Fixed speed ratio `ω_from/ω_to` (> 0). Absent means 1; a gearbox or final drive
    /// naming this element sets it instead.
    #[serde(default)]
    pub ratio: Option<f64>,
    /// What the element is and where the values come from.
    #[serde(default)]
    pub note: String,
    /// Whether the value is assumed (not from the thesis or a cited source): reports list it
    /// and label it wherever it is printed. The note or source says why.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assumed: bool,
}

/// A spring and/or damper from one body to ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// Unique name (the thesis's tyre springs `k14`, `k15`, …).
    pub name: String,
    /// The body tied to ground.
    pub body: String,
    /// Stiffness to ground [N m/rad]; must be ≥ 0.
    #[serde(default)]
    pub stiffness_nm_per_rad: f64,
    /// Damping to ground [N m s/rad]; must be ≥ 0.
    #[serde(default)]
    pub damping_nm_s_per_rad: f64,
    /// What it is and where the values come from.
    #[serde(default)]
    pub note: String,
    /// Whether the value is assumed (not from the thesis or a cited source): reports list it
    /// and label it wherever it is printed. The note or source says why.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assumed: bool,
}

/// An absolute viscous damper on one body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damper {
    /// Unique name (the thesis's `c2`, `c3`, …).
    pub name: String,
    /// The damped body.
    pub body: String,
    /// Damping coefficient [N m s/rad]; must be ≥ 0.
    pub damping_nm_s_per_rad: f64,
    /// Where the value comes from.
    #[serde(default)]
    pub note: String,
    /// Whether the value is assumed (not from the thesis or a cited source): reports list it
    /// and label it wherever it is printed. The note or source says why.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assumed: bool,
}

/// A named place where a torque enters or a speed is observed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Port {
    /// Port name (`cylinder_1`, `rear_left`, …).
    pub name: String,
    /// The body it acts on or observes.
    pub body: String,
    /// What the port is; see [`Port::kind`] for a port that does not say.
    #[serde(default, skip_serializing_if = "PortKind::is_unspecified")]
    pub kind: PortKind,
}

/// What a port is, so that a tool finds the cylinders and the wheels by kind, not by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum PortKind {
    /// Not given: [`Port::kind`] infers it from the name (`cylinder_N`, `rear_left`, …), the
    /// convention of files written before ports had kinds.
    #[default]
    Unspecified,
    /// Where cylinder N's gas and inertia torque enters (an excitation; N from 1).
    Cylinder(usize),
    /// A wheel whose speed is observed (an output).
    Wheel(WheelPosition),
    /// Any other port.
    Other,
}

impl PortKind {
    /// Whether the kind was left out.
    pub fn is_unspecified(&self) -> bool {
        *self == Self::Unspecified
    }
}

/// Where a wheel sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum WheelPosition {
    /// Front left.
    FrontLeft,
    /// Front right.
    FrontRight,
    /// Rear left.
    RearLeft,
    /// Rear right.
    RearRight,
}

impl WheelPosition {
    /// Every position.
    pub const ALL: [Self; 4] = [Self::FrontLeft, Self::FrontRight, Self::RearLeft, Self::RearRight];

    /// The conventional port name: `front_left`, …
    pub fn name(self) -> &'static str {
        match self {
            Self::FrontLeft => "front_left",
            Self::FrontRight => "front_right",
            Self::RearLeft => "rear_left",
            Self::RearRight => "rear_right",
        }
    }
}

impl Port {
    /// The excitation port of cylinder `n` (from 1) on `body`, named `cylinder_n`.
    pub fn cylinder(n: usize, body: impl Into<String>) -> Self {
        Self { name: format!("cylinder_{n}"), body: body.into(), kind: PortKind::Cylinder(n) }
    }

    /// The output port of the wheel at `position` on `body`, named by the position.
    pub fn wheel(position: WheelPosition, body: impl Into<String>) -> Self {
        Self { name: position.name().to_owned(), body: body.into(), kind: PortKind::Wheel(position) }
    }

    /// The port's kind: as given, or for a port that does not say, inferred from its name by
    /// the convention of the files written before kinds existed (`cylinder_N` a cylinder,
    /// `front_left` … `rear_right` a wheel, anything else [`PortKind::Other`]).
    pub fn kind(&self) -> PortKind {
        if self.kind != PortKind::Unspecified {
            return self.kind;
        }
        if let Some(n) = self.name.strip_prefix("cylinder_").and_then(|n| n.parse::<usize>().ok()).filter(|&n| n > 0) {
            return PortKind::Cylinder(n);
        }
        WheelPosition::ALL.into_iter().find(|w| w.name() == self.name).map_or(PortKind::Other, PortKind::Wheel)
    }
}

/// A gearbox: the element that carries the gear ratio, and the ratio of each gear.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gearbox {
    /// Name of the element whose ratio is the selected gear's.
    pub element: String,
    /// Ratios `ω_in/ω_out` of gears 1, 2, …; each > 0.
    pub ratios: Vec<f64>,
    /// Where the ratios come from ("assumed" where they are not published).
    #[serde(default)]
    pub source: String,
    /// Whether the value is assumed (not from the thesis or a cited source): reports list it
    /// and label it wherever it is printed. The note or source says why.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assumed: bool,
}

/// A final drive: one ratio carried by one or more elements (one per driven axle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinalDrive {
    /// Names of the elements that carry the axle ratio.
    pub elements: Vec<String>,
    /// Ratio `ω_in/ω_out` (> 0).
    pub ratio: f64,
    /// Where the ratio comes from.
    #[serde(default)]
    pub source: String,
    /// Whether the value is assumed (not from the thesis or a cited source): reports list it
    /// and label it wherever it is printed. The note or source says why.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub assumed: bool,
}
