//! Campbell diagram: natural frequencies per gear against engine-order lines.

use crate::car::{Car, check_rpm};
use crate::{Error, Result};
use driveline::Driveline;

/// The modes of one gear.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct GearModes {
    /// Gear.
    pub gear: Option<usize>,
    /// Undamped natural frequencies \[Hz\], ascending (rigid-body modes left out).
    pub frequencies_hz: Vec<f64>,
    /// The spring holding most strain energy per mode.
    pub dominant_springs: Vec<String>,
}

/// An engine order meeting a natural frequency.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Crossing {
    /// Gear.
    pub gear: Option<usize>,
    /// Mode number from 1 (ascending, elastic modes only).
    pub mode: usize,
    /// The mode's frequency \[Hz\].
    pub frequency_hz: f64,
    /// Engine order (0.5, 1, …).
    pub order: f64,
    /// Engine speed of the crossing \[rpm\]: `60 f / order`.
    pub speed_rpm: f64,
    /// Where the mode lives (most strain energy).
    pub dominant_spring: String,
}

/// Natural frequencies per gear and their crossings with engine orders.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Campbell {
    /// Speed range \[rpm\].
    pub speed_range_rpm: (f64, f64),
    /// Highest engine order drawn.
    pub max_order: f64,
    /// Modes per gear.
    pub gears: Vec<GearModes>,
    /// Crossings inside the speed range, by gear then speed.
    pub crossings: Vec<Crossing>,
}

impl Car {
    /// The Campbell diagram of the car's driveline: [`campbell`].
    pub fn campbell(&self, gears: &[Option<usize>], rpm_min: f64, rpm_max: f64, max_order: f64) -> Result<Campbell> {
        campbell(self.driveline(), gears, rpm_min, rpm_max, max_order)
    }
}

/// The Campbell diagram of `driveline` over `[rpm_min, rpm_max]` for `gears`, half orders up
/// to `max_order`. It needs only the driveline: the engine's orders are lines `f = order ·
/// rpm / 60` whatever the engine.
pub fn campbell(
    driveline: &Driveline,
    gears: &[Option<usize>],
    rpm_min: f64,
    rpm_max: f64,
    max_order: f64,
) -> Result<Campbell> {
    {
        check_rpm(rpm_min)?;
        check_rpm(rpm_max)?;
        if rpm_max <= rpm_min {
            return Err(Error::Parameter {
                field: "rpm range",
                value: rpm_max,
                expected: "an upper speed above the lower",
            });
        }
        if !(max_order.is_finite() && max_order >= 0.5) {
            return Err(Error::Parameter { field: "max_order", value: max_order, expected: "an engine order ≥ 0.5" });
        }
        let mut out = Vec::new();
        let mut crossings = Vec::new();
        for &gear in gears {
            let asm = driveline.assemble(gear)?;
            let modes = modal::Modes::undamped(&asm)?;
            let mut frequencies_hz = Vec::new();
            let mut dominant_springs = Vec::new();
            for i in 0..modes.len() {
                if let Some((spring, _)) = modes.dominant_spring(i) {
                    frequencies_hz.push(modes.frequency_hz(i));
                    dominant_springs.push(spring.to_string());
                }
            }
            for (m, (&f, spring)) in frequencies_hz.iter().zip(&dominant_springs).enumerate() {
                for h in 1..=(2.0 * max_order).floor() as usize {
                    let order = h as f64 / 2.0;
                    let rpm = 60.0 * f / order;
                    if rpm >= rpm_min && rpm <= rpm_max {
                        crossings.push(Crossing {
                            gear,
                            mode: m + 1,
                            frequency_hz: f,
                            order,
                            speed_rpm: rpm,
                            dominant_spring: spring.clone(),
                        });
                    }
                }
            }
            out.push(GearModes { gear, frequencies_hz, dominant_springs });
        }
        crossings.sort_by(|a, b| a.gear.cmp(&b.gear).then(a.speed_rpm.total_cmp(&b.speed_rpm)));
        Ok(Campbell { speed_range_rpm: (rpm_min, rpm_max), max_order, gears: out, crossings })
    }
}
