//! `cargo xtask example-log`: writes `data/logs/a4-tdi-quattro-runup-43hz.csv`, the
//! README's model-updating example — a run-up of the A4 preset whose clutch spring k6 is
//! softened until mode 6 sits at the rig car's 43 Hz (thesis Table 6.2's rig value), recorded
//! through a 48-tooth, 200 Hz sensor with tooth-pitch errors and noise. Synthetic, with a
//! known truth, so that `wheelspeed orders` and `wheelspeed fit` can be checked on it.

use crate::presets::write_atomically;
use anyhow::{Context, Result};
use std::path::Path;

/// Where the rig car showed the 46 Hz mode of the thesis's model \[Hz\] (thesis §6.3).
pub const RIG_RESONANCE_HZ: f64 = 43.0;

/// The run: 1000 → 2000 rpm in 40 s in 4th gear at the preset load (slow against the 1 s
/// analysis window: the firing order crosses mode 6's half-power width in ≈ 2.5 s).
pub const RUN: (f64, f64, f64) = (1000.0, 2000.0, 40.0);

/// Pitch errors ±0.1 % of a pitch and 2e-4 rad/s of noise (assumed: a good ring, a quiet
/// road).
const PITCH_ERROR_FRACTION: f64 = 2e-3;
const NOISE_RAD_S: f64 = 2e-4;

/// Deterministic pseudo-random numbers in [−½, ½) (example data only).
struct Noise(u64);
impl Noise {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

/// The k6 scale that puts mode 6 of the A4 in 4th gear at [`RIG_RESONANCE_HZ`] (Newton on
/// the exact eigenvalue derivative).
pub fn k6_scale() -> Result<f64> {
    let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro())?;
    let mut u: f64 = 0.0;
    for _ in 0..20 {
        let l = line.with_scaled_parameter("k6", u.exp())?;
        let p: Vec<_> = l.parameters().into_iter().filter(|p| p.name == "k6").collect();
        let (f, d) = modal::frequency_log_derivatives(&l, Some(4), &[6], &p)?;
        let step = (f[0] - RIG_RESONANCE_HZ) / d[0][0];
        u -= step;
        if step.abs() < 1e-14 {
            break;
        }
    }
    Ok(u.exp())
}

pub fn run(root: &Path) -> Result<()> {
    let scale = k6_scale()?;
    let line = driveline::Driveline::new(driveline::samples::a4_tdi_quattro())?.with_scaled_parameter("k6", scale)?;
    let car = wheelspeed::Car::new(line, engine::Engine::new(engine::samples::a4_2_0_tdi())?)?;
    let (from, to, seconds) = RUN;
    let profile = wheelspeed::SpeedProfile::ramp(from, to, seconds)?;
    let mut noise = Noise(2012);
    let pitch = 2.0 * std::f64::consts::PI / 48.0;
    let errors: Vec<f64> = (0..48).map(|_| PITCH_ERROR_FRACTION * pitch * noise.next()).collect();
    let ring = spectral::ToneRing::new(48, 200.0)?.with_pitch_errors(errors)?;
    let mut log = car.record(Some(4), &profile, seconds, &engine::Load::Preset, &ring)?;
    log.wheels.iter_mut().flat_map(|(_, v)| v.iter_mut()).for_each(|v| *v += NOISE_RAD_S * noise.next());
    let mut bytes = Vec::new();
    log.write_csv(&mut bytes).context("writing the log")?;
    let path = root.join("data/logs/a4-tdi-quattro-runup-43hz.csv");
    write_atomically(&path, std::str::from_utf8(&bytes)?)?;
    println!("wrote {} (k6 × {scale:.4}: mode 6 at {RIG_RESONANCE_HZ} Hz)", path.display());
    Ok(())
}
