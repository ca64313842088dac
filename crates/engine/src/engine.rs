//! A validated multi-cylinder engine: pressures, crank torque over the cycle, harmonics.

use crate::pressure::{CylinderInputs, CylinderPressure};
use crate::spec::{CylinderState, EngineSpec, Geometry, OperatingPoint, ResidualTemperature};
use crate::{Error, Result};
use crank::{C64, CycleGrid, SliderCrank};
use std::collections::HashMap;
use std::f64::consts::PI;
use std::sync::{Arc, Mutex};

/// Most cylinders an engine may have.
pub const MAX_CYLINDERS: usize = 16;

/// A validated engine at one operating point: geometry, firing order, cylinder states and
/// one [`CylinderPressure`] per cylinder.
#[derive(Debug, Clone, PartialEq)]
pub struct Engine {
    spec: EngineSpec,
    geometry: SliderCrank,
    firing_order: Vec<usize>,
    states: Vec<CylinderState>,
    charge: Vec<f64>,
    cylinders: Vec<CylinderPressure>,
}

fn finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() { Ok(value) } else { Err(Error::NonFinite { field: field.to_string(), value }) }
}

fn positive(field: &str, value: f64) -> Result<f64> {
    finite(field, value)?;
    if value > 0.0 { Ok(value) } else { Err(Error::NotPositive { field: field.to_string(), value }) }
}

fn non_negative(field: &str, value: f64) -> Result<f64> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::OutOfRange { field: field.to_string(), value, range: "[0, ∞)".into() })
    }
}

impl Engine {
    /// Validates a description and builds the per-cylinder pressure models.
    pub fn new(spec: EngineSpec) -> Result<Self> {
        let geometry = match spec.geometry {
            Geometry::BoreStroke { bore_m, stroke_m, compression_ratio } => {
                finite("geometry.compression_ratio", compression_ratio)?;
                SliderCrank::from_bore_stroke(bore_m, stroke_m, spec.rod_length_m, compression_ratio)?
            }
            Geometry::RadiusArea { crank_radius_m, piston_area_m2, clearance_volume_m3 } => {
                SliderCrank::new(crank_radius_m, spec.rod_length_m, piston_area_m2, clearance_volume_m3)?
            }
        };
        let n = spec.cylinders;
        if n == 0 || n > MAX_CYLINDERS {
            return Err(Error::OutOfRange {
                field: "cylinders".into(),
                value: n as f64,
                range: format!("1..={MAX_CYLINDERS}"),
            });
        }
        let firing_order = match &spec.firing_order {
            Some(order) => {
                let mut sorted = order.clone();
                sorted.sort_unstable();
                if sorted != (1..=n).collect::<Vec<_>>() {
                    return Err(Error::FiringOrder { cylinders: n, found: order.clone() });
                }
                order.clone()
            }
            None => crank::default_firing_order(n),
        };
        let states = match &spec.cylinder_states {
            Some(s) if s.len() != n => {
                return Err(Error::PerCylinderLength { field: "cylinder_states", cylinders: n, found: s.len() });
            }
            Some(s) => s.clone(),
            None => vec![CylinderState::Firing; n],
        };
        let charge = match &spec.charge_scale {
            Some(c) if c.len() != n => {
                return Err(Error::PerCylinderLength { field: "charge_scale", cylinders: n, found: c.len() });
            }
            Some(c) => {
                for (k, &x) in c.iter().enumerate() {
                    positive(&format!("charge_scale[{k}] (cylinder {})", k + 1), x)?;
                }
                c.clone()
            }
            None => vec![1.0; n],
        };
        non_negative("crankcase_pressure_pa", spec.crankcase_pressure_pa)?;
        non_negative("reciprocating_mass_kg", spec.reciprocating_mass_kg)?;
        let template = cylinder_inputs(&spec)?;
        let cylinders = states
            .iter()
            .zip(&charge)
            .map(|(&state, &scale)| {
                let inputs =
                    CylinderInputs { state, intake_pressure_pa: scale * template.intake_pressure_pa, ..template };
                CylinderPressure::new(geometry, inputs)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { spec, geometry, firing_order, states, charge, cylinders })
    }

    /// Reads and validates a RON engine description ([`EngineSpec`]).
    pub fn from_ron_str(text: &str) -> Result<Self> {
        Self::new(spec_from_ron_str(text)?)
    }

    /// The description it was built from.
    pub fn spec(&self) -> &EngineSpec {
        &self.spec
    }

    /// The slider crank shared by all cylinders.
    pub fn geometry(&self) -> &SliderCrank {
        &self.geometry
    }

    /// Number of cylinders.
    pub fn cylinder_count(&self) -> usize {
        self.cylinders.len()
    }

    /// Firing order (cylinder numbers from 1).
    pub fn firing_order(&self) -> &[usize] {
        &self.firing_order
    }

    /// State per cylinder number (index 0 is cylinder 1).
    pub fn states(&self) -> &[CylinderState] {
        &self.states
    }

    /// Charge scale per cylinder number.
    pub fn charge_scale(&self) -> &[f64] {
        &self.charge
    }

    /// Number of firing cylinders.
    pub fn firing_count(&self) -> usize {
        self.states.iter().filter(|&&s| s == CylinderState::Firing).count()
    }

    /// The pressure model of cylinder `number` (from 1).
    ///
    /// # Panics
    /// If `number` is not a cylinder of this engine.
    #[track_caller]
    pub fn cylinder(&self, number: usize) -> &CylinderPressure {
        assert!((1..=self.cylinders.len()).contains(&number), "cylinder {number} does not exist");
        &self.cylinders[number - 1]
    }

    /// Crank-angle offset \[rad\] of cylinder `number`: it fires this long after cylinder
    /// `firing_order\[0\]`, so its local angle is `θ = φ − offset`.
    ///
    /// # Panics
    /// If `number` is not a cylinder of this engine.
    #[track_caller]
    pub fn firing_offset(&self, number: usize) -> f64 {
        let k = self.firing_order.iter().position(|&c| c == number).expect("cylinder exists");
        crank::firing_offset(k, self.cylinders.len())
    }

    /// A copy at another operating point.
    pub fn with_operating_point(&self, operating_point: OperatingPoint) -> Result<Self> {
        Self::new(EngineSpec { operating_point, ..self.spec.clone() })
    }

    /// A copy with other cylinder states (one per cylinder number).
    pub fn with_states(&self, states: Vec<CylinderState>) -> Result<Self> {
        Self::new(EngineSpec { cylinder_states: Some(states), ..self.spec.clone() })
    }

    /// A copy with another compression ratio at the same bore, stroke and rod (the
    /// clearance volume changes), as in the thesis's Figs. 6.11–6.12.
    pub fn with_compression_ratio(&self, compression_ratio: f64) -> Result<Self> {
        let g = self.geometry.with_compression_ratio(compression_ratio)?;
        let geometry = Geometry::RadiusArea {
            crank_radius_m: g.crank_radius_m(),
            piston_area_m2: g.piston_area_m2(),
            clearance_volume_m3: g.clearance_volume_m3(),
        };
        Self::new(EngineSpec { geometry, ..self.spec.clone() })
    }

    /// Total displacement `N · V_d` \[m³\].
    pub fn displacement_m3(&self) -> f64 {
        self.cylinders.len() as f64 * self.geometry.displacement_m3()
    }

    /// Indicated work per cycle of the whole engine, `Σ ∮ p dV` \[J\].
    pub fn indicated_work_j(&self) -> f64 {
        self.cylinders.iter().map(CylinderPressure::indicated_work_j).sum()
    }

    /// Net indicated mean effective pressure of the engine, `Σ ∮ p dV / (N V_d)` \[Pa\]
    /// (pumping included; misfiring and deactivated cylinders count with their own loops).
    pub fn imep_pa(&self) -> f64 {
        self.indicated_work_j() / self.displacement_m3()
    }

    /// Cycle-mean crank torque of the whole engine, `IMEP · V_d,total / (4π)` \[N m\]. The
    /// crankcase pressure and the reciprocating inertia have zero mean over a cycle.
    pub fn mean_torque_nm(&self) -> f64 {
        self.indicated_work_j() / (4.0 * PI)
    }

    /// Gas torque \[N m\] of cylinder `number` at its own local angle `theta`.
    pub fn cylinder_gas_torque(&self, number: usize, theta: f64) -> f64 {
        let c = self.cylinder(number);
        self.geometry.gas_torque(theta, c.pressure(theta), self.spec.crankcase_pressure_pa)
    }

    /// Torque of every cylinder and of the engine over one cycle of the first cylinder's
    /// angle φ (the grid's angles) at `speed_rpm` (which only the reciprocating inertia
    /// sees).
    ///
    /// Each distinct cylinder (state, charge) is evaluated once at its local angles; a
    /// cylinder whose firing offset is a whole number of grid steps (every even-firing engine
    /// on a grid with a multiple of N samples) is that sequence rotated, others are evaluated
    /// directly.
    pub fn torque_cycle(&self, grid: &CycleGrid, speed_rpm: f64) -> TorqueCycle {
        let omega2 = units::rpm_to_rad_per_s(speed_rpm).powi(2);
        let m_rec = self.spec.reciprocating_mass_kg;
        let p_cc = self.spec.crankcase_pressure_pa;
        let samples = grid.len();
        let step = 4.0 * PI / samples as f64;
        let torque_at = |c: &CylinderPressure, theta: f64| {
            self.geometry.gas_torque(theta, c.pressure(theta), p_cc)
                + omega2 * self.geometry.inertia_torque_per_omega2(theta, m_rec)
        };
        let mut distinct: Vec<((CylinderState, f64), Vec<f64>)> = Vec::new();
        let mut per_cylinder = Vec::with_capacity(self.cylinders.len());
        for number in 1..=self.cylinders.len() {
            let c = self.cylinder(number);
            let offset = self.firing_offset(number);
            let shift = offset / step;
            let whole = (shift - shift.round()).abs() < 1e-9;
            if !whole {
                per_cylinder
                    .push(grid.angles().iter().map(|&phi| torque_at(c, crank::wrap_cycle(phi - offset))).collect());
                continue;
            }
            let key = (self.states[number - 1], self.charge[number - 1]);
            let index = match distinct.iter().position(|d| d.0 == key) {
                Some(i) => i,
                None => {
                    distinct.push((key, grid.angles().iter().map(|&t| torque_at(c, t)).collect()));
                    distinct.len() - 1
                }
            };
            // T(φᵢ) = g(φᵢ − δ) = g(θ_{i−s}).
            let local = &distinct[index].1;
            let s = shift.round() as usize % samples;
            per_cylinder.push((0..samples).map(|i| local[(i + samples - s) % samples]).collect());
        }
        let total = (0..samples).map(|i| per_cylinder.iter().map(|c: &Vec<f64>| c[i]).sum()).collect();
        TorqueCycle { angles: grid.angles().to_vec(), per_cylinder, total }
    }

    /// Half-order harmonics of each cylinder's torque, the gas part and the inertia part per
    /// unit ω² kept apart so that any speed is a scaling, not a recomputation.
    ///
    /// Each distinct cylinder (state, charge) is sampled once at its local angle and
    /// transformed once; cylinder `j` then gets `Fₙ e^{−i n δⱼ/2}` for its firing offset δⱼ —
    /// exact, whatever the offset and the grid.
    pub fn torque_harmonics(&self, grid: &CycleGrid) -> TorqueHarmonics {
        let p_cc = self.spec.crankcase_pressure_pa;
        let mut distinct: Vec<(CylinderState, f64, Vec<C64>)> = Vec::new();
        let mut gas = Vec::with_capacity(self.cylinders.len());
        for number in 1..=self.cylinders.len() {
            let key = (self.states[number - 1], self.charge[number - 1]);
            let local = match distinct.iter().find(|d| (d.0, d.1) == key) {
                Some(d) => d.2.clone(),
                None => {
                    let c = self.cylinder(number);
                    let sig: Vec<f64> =
                        grid.angles().iter().map(|&t| self.geometry.gas_torque(t, c.pressure(t), p_cc)).collect();
                    let h = grid.harmonics(&sig);
                    distinct.push((key.0, key.1, h.clone()));
                    h
                }
            };
            gas.push(shift(&local, self.firing_offset(number)));
        }
        let m_rec = self.spec.reciprocating_mass_kg;
        let inertia_local = if m_rec > 0.0 {
            let sig: Vec<f64> =
                grid.angles().iter().map(|&t| self.geometry.inertia_torque_per_omega2(t, m_rec)).collect();
            grid.harmonics(&sig)
        } else {
            vec![C64::new(0.0, 0.0); grid.len() / 2 + 1]
        };
        let inertia_per_omega2 =
            (1..=self.cylinders.len()).map(|number| shift(&inertia_local, self.firing_offset(number))).collect();
        TorqueHarmonics { gas, inertia_per_omega2 }
    }
}

/// Multiplies harmonic `n` by `e^{−i n δ/2}`: the harmonics of `f(φ − δ)` from those of `f`.
fn shift(h: &[C64], delta: f64) -> Vec<C64> {
    h.iter().enumerate().map(|(n, &f)| f * C64::from_polar(1.0, -(n as f64) * delta / 2.0)).collect()
}

/// Reads an [`EngineSpec`] from RON without validating it.
pub fn spec_from_ron_str(text: &str) -> Result<EngineSpec> {
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .from_str(text)
        .map_err(Error::from_ron)
}

/// Writes an [`EngineSpec`] as pretty RON that [`spec_from_ron_str`] reads back unchanged.
pub fn spec_to_ron_string(spec: &EngineSpec) -> String {
    let config = ron::ser::PrettyConfig::new()
        .struct_names(true)
        .escape_strings(false)
        .extensions(ron::extensions::Extensions::IMPLICIT_SOME);
    ron::ser::to_string_pretty(spec, config).expect("an engine spec always serializes")
}

/// Checks the thermodynamic and combustion fields and converts them to the model's inputs
/// (state firing, unit charge).
fn cylinder_inputs(spec: &EngineSpec) -> Result<CylinderInputs> {
    let t = &spec.thermo;
    let c = &spec.combustion;
    let op = &spec.operating_point;
    positive("operating_point.intake_pressure_pa", op.intake_pressure_pa)?;
    positive("operating_point.lambda", op.lambda)?;
    if crate::fuel_conversion_efficiency(op.lambda) <= 0.0 {
        return Err(Error::OutOfRange {
            field: "operating_point.lambda".into(),
            value: op.lambda,
            range: "(1/6, ∞) (η_f = 0.95 min(1, 1.2 λ − 0.2) must be positive)".into(),
        });
    }
    positive("thermo.exhaust_pressure_pa", t.exhaust_pressure_pa)?;
    positive("thermo.compression_exponent", t.compression_exponent)?;
    positive("thermo.expansion_exponent", t.expansion_exponent)?;
    positive("thermo.cv_j_per_kg_k", t.cv_j_per_kg_k)?;
    positive("thermo.intake_temperature_k", t.intake_temperature_k)?;
    positive("thermo.stoichiometric_afr", t.stoichiometric_afr)?;
    positive("thermo.heating_value_j_per_kg", t.heating_value_j_per_kg)?;
    let x_r = finite("thermo.residual_gas_fraction", t.residual_gas_fraction)?;
    if !(0.0..1.0).contains(&x_r) {
        return Err(Error::OutOfRange {
            field: "thermo.residual_gas_fraction".into(),
            value: x_r,
            range: "[0, 1)".into(),
        });
    }
    if let ResidualTemperature::Fixed(t_r) = t.residual_temperature {
        positive("thermo.residual_temperature", t_r)?;
    }
    finite("combustion.start_deg", c.start_deg)?;
    positive("combustion.flame_development_deg", c.flame_development_deg)?;
    positive("combustion.rapid_burn_deg", c.rapid_burn_deg)?;
    finite("combustion.mfb50_optimum_deg", c.mfb50_optimum_deg)?;
    finite("thermo.ivc_deg", t.ivc_deg)?;
    finite("thermo.evo_deg", t.evo_deg)?;
    let theta_c_deg = c.start_deg + c.flame_development_deg + 0.5 * c.rapid_burn_deg - c.mfb50_optimum_deg;
    let ordered = -360.0 <= t.ivc_deg
        && t.ivc_deg < c.start_deg
        && c.start_deg < t.evo_deg
        && t.ivc_deg < theta_c_deg
        && theta_c_deg < t.evo_deg
        && t.evo_deg < 360.0;
    if !ordered {
        return Err(Error::PhasingOrder { ivc_deg: t.ivc_deg, soc_deg: c.start_deg, theta_c_deg, evo_deg: t.evo_deg });
    }
    let rad = units::deg_to_rad;
    Ok(CylinderInputs {
        state: CylinderState::Firing,
        intake_pressure_pa: op.intake_pressure_pa,
        exhaust_pressure_pa: t.exhaust_pressure_pa,
        lambda: op.lambda,
        ivc: rad(t.ivc_deg),
        soc: rad(c.start_deg),
        evo: rad(t.evo_deg),
        flame_development: rad(c.flame_development_deg),
        rapid_burn: rad(c.rapid_burn_deg),
        mfb50_optimum: rad(c.mfb50_optimum_deg),
        compression_exponent: t.compression_exponent,
        expansion_exponent: t.expansion_exponent,
        cv_j_per_kg_k: t.cv_j_per_kg_k,
        intake_temperature_k: t.intake_temperature_k,
        stoichiometric_afr: t.stoichiometric_afr,
        heating_value_j_per_kg: t.heating_value_j_per_kg,
        residual_gas_fraction: x_r,
        residual_temperature: t.residual_temperature,
    })
}

/// Engine torque sampled over one cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueCycle {
    angles: Vec<f64>,
    per_cylinder: Vec<Vec<f64>>,
    total: Vec<f64>,
}

impl TorqueCycle {
    /// First-cylinder crank angle φ of each sample \[rad\].
    pub fn angles(&self) -> &[f64] {
        &self.angles
    }

    /// Torque of cylinder `number` (from 1) \[N m\].
    ///
    /// # Panics
    /// If `number` is not a cylinder.
    #[track_caller]
    pub fn cylinder(&self, number: usize) -> &[f64] {
        &self.per_cylinder[number - 1]
    }

    /// Engine torque, the sum over cylinders \[N m\].
    pub fn total(&self) -> &[f64] {
        &self.total
    }
}

/// Half-order harmonics of each cylinder's crank torque, referenced to the first firing
/// cylinder's TDC: cylinder torque `T(φ) = Σₙ Re(Fₙ e^{i n φ/2})` with
/// `Fₙ = Gₙ + ω² Iₙ` (gas part `G`, inertia part per unit ω² `I`). Half order `n` has the
/// frequency `n · rpm / 120`.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueHarmonics {
    gas: Vec<Vec<C64>>,
    inertia_per_omega2: Vec<Vec<C64>>,
}

impl TorqueHarmonics {
    /// Highest half order available (half the number of grid samples).
    pub fn max_half_order(&self) -> usize {
        self.gas[0].len() - 1
    }

    /// Number of cylinders.
    pub fn cylinder_count(&self) -> usize {
        self.gas.len()
    }

    /// Harmonic `Fₙ` \[N m\] of cylinder `number` (from 1) at half order `n` and crank speed
    /// `omega` \[rad/s\].
    ///
    /// # Panics
    /// If `number` or `half_order` is out of range.
    #[track_caller]
    pub fn cylinder(&self, number: usize, half_order: usize, omega: f64) -> C64 {
        self.gas[number - 1][half_order] + self.inertia_per_omega2[number - 1][half_order] * (omega * omega)
    }

    /// Harmonic of the engine torque (sum over cylinders) \[N m\].
    pub fn total(&self, half_order: usize, omega: f64) -> C64 {
        (1..=self.gas.len()).map(|c| self.cylinder(c, half_order, omega)).sum()
    }

    /// Cycle-mean engine torque \[N m\].
    pub fn mean_torque_nm(&self) -> f64 {
        self.total(0, 0.0).re
    }

    /// Amplitudes of the engine torque at half orders `1..=max_half_order` at crank speed
    /// `omega`, as `(engine order n/2, amplitude \[N m\])`.
    pub fn order_amplitudes(&self, max_half_order: usize, omega: f64) -> Vec<(f64, f64)> {
        (1..=max_half_order.min(self.max_half_order())).map(|n| (n as f64 / 2.0, self.total(n, omega).norm())).collect()
    }
}

/// Torque harmonics of one engine per operating point, computed once and shared.
///
/// The gas harmonics do not depend on speed and the inertia part scales with ω², so one
/// entry per (intake pressure, λ) serves every speed. Lookups are thread-safe.
#[derive(Debug)]
pub struct HarmonicsCache {
    engine: Engine,
    grid: CycleGrid,
    entries: Mutex<HashMap<(u64, u64), Arc<TorqueHarmonics>>>,
}

impl HarmonicsCache {
    /// A cache for `engine` (its geometry and cylinder states) on a grid of `samples` per
    /// cycle.
    pub fn new(engine: Engine, samples: usize) -> Self {
        Self { engine, grid: CycleGrid::new(samples), entries: Mutex::new(HashMap::new()) }
    }

    /// The engine at its own operating point.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// Harmonics at operating point `op`, computed on first use.
    pub fn get(&self, op: &OperatingPoint) -> Result<Arc<TorqueHarmonics>> {
        let key = (op.intake_pressure_pa.to_bits(), op.lambda.to_bits());
        if let Some(h) = self.entries.lock().expect("cache lock").get(&key) {
            return Ok(Arc::clone(h));
        }
        let h = Arc::new(self.engine.with_operating_point(*op)?.torque_harmonics(&self.grid));
        Ok(Arc::clone(self.entries.lock().expect("cache lock").entry(key).or_insert(h)))
    }

    /// Number of cached operating points.
    pub fn len(&self) -> usize {
        self.entries.lock().expect("cache lock").len()
    }

    /// True when nothing is cached yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
