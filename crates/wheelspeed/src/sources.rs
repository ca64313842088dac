//! Driveline disturbances that are not engine orders (issue 14): Cardan joints, gear meshes,
//! tyre non-uniformity and tone-ring pitch errors, as the vehicle's RON describes them
//! ([`driveline::DisturbanceSources`], where each mechanism and its literature is given).
//!
//! The first three act on the driveline and go through the same frequency response as the
//! engine's orders ([`SteadyStateSolver::source_lines`]): a Cardan joint or a gear mesh
//! imposes a kinematic error `Δθ` on its element's strain (`s = a θ_from + b θ_to` becomes
//! `a (θ_from + Δθ) + b θ_to`, the force `−k a Δθ (a, b)` on the element's two bodies, and its
//! relative damper's likewise), tyre non-uniformity a torque at each tyre's contact. Pitch
//! errors are the sensor's own and need no model ([`tooth_pitch_amplitude`]).

use crate::steady::SteadyStateSolver;
use crate::{Error, Result};
use linalg::c64;
use std::f64::consts::PI;

/// The kinds of driveline source, by the names the CLI's `--sources` takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum SourceKind {
    /// A Cardan joint: the 2nd order of its shaft's speed.
    Cardan,
    /// A gear mesh: the tooth count's order of its gear's speed.
    GearMesh,
    /// Tyre non-uniformity: the 1st and 2nd wheel order at each tyre.
    Nonuniformity,
    /// Tone-ring pitch errors: wheel orders 1 … N/2 in the sensor's report.
    ToothPitch,
}

impl SourceKind {
    /// Every kind, in a fixed order.
    pub const ALL: [SourceKind; 4] = [Self::Cardan, Self::GearMesh, Self::Nonuniformity, Self::ToothPitch];

    /// The name `--sources` and the JSON use.
    pub fn name(self) -> &'static str {
        match self {
            Self::Cardan => "cardan",
            Self::GearMesh => "gear_mesh",
            Self::Nonuniformity => "nonuniformity",
            Self::ToothPitch => "tooth_pitch",
        }
    }

    /// The kind named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// One line of a driveline source at one operating point.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct SourceLine {
    /// What it is.
    pub kind: SourceKind,
    /// Its name: `cardan k10`, `gear_mesh k8`, `nonuniformity 1 rear_left`, `tooth_pitch 3`.
    pub label: String,
    /// Frequency at the wheel \[Hz\].
    pub frequency_hz: f64,
    /// The same as an order of the crank's speed.
    pub engine_order: f64,
    /// For tyre non-uniformity, the index (into [`crate::Car::wheels`]) of the tyre that
    /// excites this line; its phase is that tyre's own, independent of the others'.
    pub exciting_wheel: Option<usize>,
    /// Complex speed amplitude at each wheel \[rad/s\] (real wheel, the order of
    /// [`crate::Car::wheels`]), with every source shaft at angle 0 at `t = 0`.
    pub speed: Vec<c64>,
}

/// The sensor-seen RMS amplitude \[rad/s\] of wheel order `k` that pitch errors of RMS
/// `sigma_rad` on a ring of `teeth` cause at a wheel turning at `wheel_speed_rad_s`: the
/// reported angle is the true one less the error pattern `δ(θ) = Σ A_k cos(kθ + φ_k)`, whose
/// derivative along the wheel's turn shows as the speed error `ω k A_k`; for independent
/// tooth errors `E[A_k²] = 4σ²/N` (before the sensor's averaging gain).
pub fn tooth_pitch_amplitude(sigma_rad: f64, teeth: usize, wheel_speed_rad_s: f64, k: usize) -> f64 {
    wheel_speed_rad_s * k as f64 * 2.0 * sigma_rad / (teeth as f64).sqrt()
}

impl SteadyStateSolver<'_> {
    /// The lines of the vehicle's Cardan joints, gear meshes and tyre non-uniformity
    /// (`kinds` picks which) at `speed_rpm`, each through the model's frequency response in
    /// this gear. Pitch errors are not among them (the sensor's, see
    /// [`tooth_pitch_amplitude`]). Empty without a `sources` section.
    pub fn source_lines(&self, speed_rpm: f64, kinds: &[SourceKind]) -> Result<Vec<SourceLine>> {
        let car = self.car();
        let line = car.driveline();
        let Some(sources) = line.topology().sources.as_ref() else { return Ok(Vec::new()) };
        crate::car::check_rpm(speed_rpm)?;
        let crank = units::rpm_to_rad_per_s(speed_rpm);
        let mut harmonic = self.harmonic_solver_at(speed_rpm);
        let n = self.system().len();
        let referred = car.data().referred_ratio;
        let factors = self.body_factors();
        let mut out = Vec::new();
        // The response to `rhs` at `omega`, as the wheels' complex speeds (real wheels).
        let mut respond = |omega: f64, mut rhs: Vec<c64>| -> Result<Vec<c64>> {
            harmonic.solve(omega, &mut rhs)?;
            Ok(car.wheels().iter().map(|&(_, body)| rhs[body] * c64::new(0.0, omega) / referred).collect())
        };
        // A kinematic error `Δθ` (complex amplitude) of `element`'s from body at `omega`.
        let strain_force = |element: &str, delta: c64, omega: f64| -> Result<Vec<c64>> {
            let mut rhs = vec![c64::new(0.0, 0.0); n];
            let mut found = false;
            for (list, factor) in [(self.springs(), c64::new(1.0, 0.0)), (self.dampers(), c64::new(0.0, omega))] {
                for s in list.iter().filter(|s| s.name == element) {
                    let Some((j, b)) = s.second else { continue };
                    let (i, a) = s.first;
                    let force = factor * s.coefficient * a * delta;
                    rhs[i] -= force * a;
                    rhs[j] -= force * b;
                    found = true;
                }
            }
            if found {
                Ok(rhs)
            } else {
                Err(Error::Source {
                    element: element.to_owned(),
                    reason: "has neither a spring nor a relative damper in this gear: a kinematic source needs one",
                })
            }
        };
        let from_speed = |element: &str| -> Result<f64> {
            let e = line.topology().elements.iter().find(|e| e.name == element).expect("validated source element");
            let body = line.body_index(&e.from).expect("validated element");
            factors[body].map(|f| f * crank).ok_or_else(|| Error::Source {
                element: element.to_owned(),
                reason: "is not driven by the engine: its `from` body must turn with the crank",
            })
        };
        let engine_order = |omega: f64| omega / crank;
        // The kinematic sources: (kind, name prefix, element, order of the element's `from`
        // shaft, the strain's complex amplitude).
        let mut kinematic: Vec<(SourceKind, &str, &str, f64, c64)> = Vec::new();
        if kinds.contains(&SourceKind::Cardan) {
            for joint in &sources.cardan_joints {
                let beta = joint.angle_deg.to_radians();
                // Δθ = (β²/4) sin 2θ = Re(−i β²/4 · e^{i 2θ}).
                kinematic.push((SourceKind::Cardan, "cardan", &joint.element, 2.0, c64::new(0.0, -beta * beta / 4.0)));
            }
        }
        if kinds.contains(&SourceKind::GearMesh) {
            for mesh in &sources.gear_meshes {
                let delta = c64::new(mesh.transmission_error_rad, 0.0);
                kinematic.push((SourceKind::GearMesh, "gear_mesh", &mesh.element, f64::from(mesh.teeth), delta));
            }
        }
        for (kind, prefix, element, order, delta) in kinematic {
            let omega = order * from_speed(element)?;
            let rhs = strain_force(element, delta, omega)?;
            out.push(SourceLine {
                kind,
                label: format!("{prefix} {element}"),
                frequency_hz: omega / (2.0 * PI),
                engine_order: engine_order(omega),
                exciting_wheel: None,
                speed: respond(omega, rhs)?,
            });
        }
        if kinds.contains(&SourceKind::Nonuniformity)
            && let Some(u) = &sources.tyre_nonuniformity
        {
            let radius = car.data().rolling_radius_m;
            for (w, ((name, body), factor)) in car.wheels().iter().zip(self.wheel_factors()).enumerate() {
                let contact = line.contact_body(&line.topology().bodies[*body].name).unwrap_or(*body);
                // The real wheel turns at ω_model / referred; its torque is referred by ÷ referred.
                let wheel_speed = crank * factor / referred;
                for (order, force) in [(1.0, u.first_order_n), (2.0, u.second_order_n)] {
                    let omega = order * wheel_speed;
                    let mut rhs = vec![c64::new(0.0, 0.0); n];
                    rhs[contact] = c64::new(force * radius / referred, 0.0);
                    out.push(SourceLine {
                        kind: SourceKind::Nonuniformity,
                        label: format!("nonuniformity {order} {name}"),
                        frequency_hz: omega / (2.0 * PI),
                        engine_order: engine_order(omega),
                        exciting_wheel: Some(w),
                        speed: respond(omega, rhs)?,
                    });
                }
            }
        }
        Ok(out)
    }
}
