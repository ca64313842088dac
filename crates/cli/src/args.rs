//! Argument groups several commands share, and the typed value parsers of the command line:
//! a malformed value is refused by clap with the flag's name and the form it expects, before
//! any model work.

use crate::engines;
use clap::Args;
use engine::{CylinderState, Load};
use spectral::ToneRing;

/// A positive engine speed \[rpm\].
pub fn rpm(text: &str) -> Result<f64, String> {
    let v: f64 = text.trim().parse().map_err(|_| "not a number of revolutions per minute".to_owned())?;
    if !(v.is_finite() && v > 0.0) {
        return Err("the engine speed must be a positive number of revolutions per minute".to_owned());
    }
    Ok(v)
}

/// A positive, finite number of the unit `unit` (`--duration`, `--step`, `--segment`, …).
fn positive(text: &str, unit: &str) -> Result<f64, String> {
    let v: f64 = text.trim().parse().map_err(|_| format!("not a number of {unit}"))?;
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("give a positive number of {unit}"));
    }
    Ok(v)
}

/// A positive time in seconds.
pub fn seconds(text: &str) -> Result<f64, String> {
    positive(text, "seconds")
}

/// A positive frequency in Hz.
pub fn hertz(text: &str) -> Result<f64, String> {
    positive(text, "Hz")
}

/// `--modes K` or `--modes all`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeCount {
    /// Every mode.
    All,
    /// The lowest this many.
    Lowest(usize),
}

/// Parses [`ModeCount`].
pub fn mode_count(text: &str) -> Result<ModeCount, String> {
    if text.eq_ignore_ascii_case("all") {
        return Ok(ModeCount::All);
    }
    match text.parse::<usize>() {
        Ok(k) if k >= 1 => Ok(ModeCount::Lowest(k)),
        _ => Err(format!("`{text}` is neither a number of modes (1, 2, …) nor `all`")),
    }
}

/// A relative change given as `-20%`, `-20` or `+10 %` (−0.2, …), above −100 %.
pub fn percent(text: &str) -> Result<f64, String> {
    let trimmed = text.trim().trim_end_matches('%').trim();
    let value: f64 = trimmed.parse().map_err(|_| "not a percentage such as -20%".to_owned())?;
    if !value.is_finite() || value <= -100.0 {
        return Err("the change must be a finite percentage above -100%".to_owned());
    }
    Ok(value / 100.0)
}

/// Two numbers `A:B` with `A < B`; `what` names them in messages.
fn pair(text: &str, what: &str, example: &str) -> Result<(f64, f64), String> {
    let bad = || format!("use {what}, e.g. {example}");
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    let (a, b): (f64, f64) = (a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?);
    if !(a.is_finite() && b.is_finite()) {
        return Err(bad());
    }
    if a >= b {
        return Err(format!("the lower end {a} must be below the upper end {b}"));
    }
    Ok((a, b))
}

/// An engine speed range `FROM:TO` \[rpm\], `0 < FROM < TO`.
pub fn rpm_range(text: &str) -> Result<(f64, f64), String> {
    let (a, b) = pair(text, "FROM:TO in rpm", "800:5000")?;
    if a <= 0.0 {
        return Err("engine speeds must be positive".to_owned());
    }
    Ok((a, b))
}

/// A frequency band `LO:HI` \[Hz\], `0 ≤ LO < HI`.
pub fn band(text: &str) -> Result<(f64, f64), String> {
    let (a, b) = pair(text, "LO:HI in Hz", "30:60")?;
    if a < 0.0 {
        return Err("the band cannot start below 0 Hz".to_owned());
    }
    Ok((a, b))
}

/// Most speeds one `--rpm FROM:TO:STEP` grid may hold (numerical choice: a 25 rpm grid over
/// the whole speed range has a few hundred; a hundred thousand is a typo).
pub const MAX_GRID_SPEEDS: usize = 100_000;

/// An engine speed grid \[rpm\], ascending.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedGrid(pub Vec<f64>);

/// Parses a [`SpeedGrid`] `FROM:TO:STEP`, both ends included when the step divides.
pub fn speed_grid(text: &str) -> Result<SpeedGrid, String> {
    let bad = || "use FROM:TO:STEP in rpm, e.g. 800:5000:25".to_owned();
    let v: Vec<f64> = text.split(':').map(|p| p.trim().parse::<f64>().map_err(|_| bad())).collect::<Result<_, _>>()?;
    let [a, b, step] = v[..] else { return Err(bad()) };
    if !(a > 0.0 && b >= a && step > 0.0 && b.is_finite()) {
        return Err(bad());
    }
    let n = ((b - a) / step).floor() as usize;
    if n >= MAX_GRID_SPEEDS {
        return Err(format!("{} speeds is too many (at most {MAX_GRID_SPEEDS}); use a larger step", n + 1));
    }
    Ok(SpeedGrid((0..=n).map(|i| a + step * i as f64).collect()))
}

/// A linear run-up `FROM_RPM:TO_RPM:SECONDS`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ramp {
    /// Start speed \[rpm\].
    pub from_rpm: f64,
    /// End speed \[rpm\].
    pub to_rpm: f64,
    /// Duration of the ramp \[s\].
    pub seconds: f64,
}

impl std::fmt::Display for Ramp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}:{}:{}", self.from_rpm, self.to_rpm, self.seconds)
    }
}

/// Parses [`Ramp`].
pub fn ramp(text: &str) -> Result<Ramp, String> {
    let bad = || "use FROM_RPM:TO_RPM:SECONDS, e.g. 1000:3000:10".to_owned();
    let v: Vec<&str> = text.split(':').collect();
    let [a, b, s] = v[..] else { return Err(bad()) };
    let (from_rpm, to_rpm) = (rpm(a).map_err(|_| bad())?, rpm(b).map_err(|_| bad())?);
    Ok(Ramp { from_rpm, to_rpm, seconds: seconds(s).map_err(|_| bad())? })
}

/// `--gears G` or `--gears G1-G2` (checked against the gearbox when the vehicle is known).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GearRange(pub usize, pub usize);

/// Parses [`GearRange`].
pub fn gear_range(text: &str) -> Result<GearRange, String> {
    let bad = || "use G or G1-G2, e.g. 4 or 2-6".to_owned();
    let number = |s: &str| s.trim().parse::<usize>().ok().filter(|&g| g >= 1).ok_or_else(bad);
    let (a, b) = match text.split_once('-') {
        Some((a, b)) => (number(a)?, number(b)?),
        None => (number(text)?, number(text)?),
    };
    if a > b {
        return Err(format!("the first gear {a} is above the last {b}"));
    }
    Ok(GearRange(a, b))
}

impl GearRange {
    /// The gears of a driveline with `count` gears (`None` = every gear, or the one
    /// gearless configuration).
    pub fn resolve(range: Option<Self>, count: usize) -> anyhow::Result<Vec<Option<usize>>> {
        match range {
            None if count == 0 => Ok(vec![None]),
            None => Ok((1..=count).map(Some).collect()),
            Some(_) if count == 0 => anyhow::bail!("--gears: this driveline has no gearbox; leave --gears out"),
            Some(GearRange(a, b)) if b > count => {
                anyhow::bail!("--gears {a}-{b}: this gearbox has gears 1..={count}")
            }
            Some(GearRange(a, b)) => Ok((a..=b).map(Some).collect()),
        }
    }
}

/// `--load`: the preset operating point, this car's road load, or an explicit one.
#[derive(Debug, Clone, PartialEq)]
pub enum LoadChoice {
    /// The engine preset's own operating point.
    Preset,
    /// The car's road load in the chosen gear (`road`).
    Road,
    /// `0.8bar`, `50Nm`, `lambda=1.6`, `road:RATIO`, …
    Given(Load),
}

/// Parses an engine's `--load`: `preset`, `0.8bar`, `80kPa`, `80000Pa`, `50Nm`,
/// `lambda=1.6`, or `road:RATIO` (the road load of a mid-size car,
/// [`engine::RoadLoad::mid_size_car`], through an overall ratio gear × final drive).
pub fn engine_load(text: &str) -> Result<Load, String> {
    let number = |s: &str| -> Result<f64, String> {
        let v: f64 = s.trim().parse().map_err(|_| format!("`{s}` is not a number"))?;
        if !v.is_finite() {
            return Err("the value must be finite".into());
        }
        Ok(v)
    };
    let lower = text.trim().to_ascii_lowercase();
    Ok(if lower == "preset" {
        Load::Preset
    } else if let Some(v) = lower.strip_prefix("lambda=") {
        Load::Lambda(number(v)?)
    } else if let Some(v) = lower.strip_prefix("road:") {
        Load::Road { road: engine::RoadLoad::mid_size_car(), overall_ratio: number(v)? }
    } else if let Some(v) = lower.strip_suffix("kpa") {
        Load::IntakePressure(number(v)? * 1e3)
    } else if let Some(v) = lower.strip_suffix("bar") {
        Load::IntakePressure(units::bar_to_pa(number(v)?))
    } else if let Some(v) = lower.strip_suffix("pa") {
        Load::IntakePressure(number(v)?)
    } else if let Some(v) = lower.strip_suffix("nm") {
        Load::MeanTorque(number(v)?)
    } else {
        return Err("not understood: use an intake pressure (`0.8bar`, `80kPa`), a mean torque (`50Nm`), \
                    `lambda=1.6`, `road:4.1` (road load through overall ratio 4.1) or `preset`"
            .into());
    })
}

/// Parses [`LoadChoice`]: the forms of [`engine_load`], plus `road`.
pub fn load(text: &str) -> Result<LoadChoice, String> {
    if text.trim().eq_ignore_ascii_case("road") {
        return Ok(LoadChoice::Road);
    }
    match engine_load(text)? {
        Load::Preset => Ok(LoadChoice::Preset),
        other => Ok(LoadChoice::Given(other)),
    }
}

/// `--cylinders`: one state per cylinder, cylinder 1 first, or the set of active cylinders
/// (the others deactivated); its count is checked once the engine is known.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum CylinderSpec {
    /// `F` firing, `M` misfire, `D` deactivated per cylinder (`FFMF`).
    States(Vec<CylinderState>),
    /// The cylinders that fire (`1,4,6,7`), numbered from 1.
    Active(Vec<usize>),
}

impl CylinderSpec {
    /// The states for an engine of `count` cylinders.
    pub fn states(&self, count: usize) -> anyhow::Result<Vec<CylinderState>> {
        match self {
            Self::States(states) if states.len() != count => anyhow::bail!(
                "--cylinders has {} letters for {count} cylinders: give one letter per cylinder, cylinder 1 first",
                states.len()
            ),
            Self::States(states) => Ok(states.clone()),
            Self::Active(active) => {
                let mut states = vec![CylinderState::Deactivated; count];
                for &n in active {
                    if n == 0 || n > count {
                        anyhow::bail!("--cylinders: cylinder {n} does not exist (1..={count})");
                    }
                    states[n - 1] = CylinderState::Firing;
                }
                Ok(states)
            }
        }
    }
}

/// Parses [`CylinderSpec`].
pub fn cylinders(text: &str) -> Result<CylinderSpec, String> {
    let t = text.trim();
    if t.is_empty() {
        return Err("give one letter per cylinder (e.g. FFMF) or the active cylinders (e.g. 1,4,6,7)".into());
    }
    if t.chars().any(|c| c.is_ascii_digit()) {
        return t
            .split(',')
            .map(|p| {
                p.trim()
                    .parse::<usize>()
                    .map_err(|_| format!("`{p}` is not a cylinder number; list active cylinders like 1,4,6,7"))
            })
            .collect::<Result<_, _>>()
            .map(CylinderSpec::Active);
    }
    t.chars()
        .enumerate()
        .map(|(i, c)| match c.to_ascii_uppercase() {
            'F' => Ok(CylinderState::Firing),
            'M' => Ok(CylinderState::Misfire),
            'D' => Ok(CylinderState::Deactivated),
            other => Err(format!("letter {} is `{other}`; use F (firing), M (misfire) or D (deactivated)", i + 1)),
        })
        .collect::<Result<_, _>>()
        .map(CylinderSpec::States)
}

/// The car a whole-car command works on.
#[derive(Args, Debug, Clone)]
pub struct CarArgs {
    /// A bundled vehicle preset (see `wheelspeed presets`) or the path of a RON driveline file.
    pub vehicle: String,
    /// Gear (1 = first) for a driveline with a gearbox.
    #[arg(long)]
    pub gear: Option<usize>,
    /// Engine preset or RON file (default: the one the vehicle names).
    #[arg(long)]
    pub engine: Option<String>,
    /// Load: `0.8bar`, `50Nm`, `lambda=1.6`, `road` (this car's road load in the chosen gear),
    /// `road:RATIO`, or `preset` (default).
    #[arg(long, allow_hyphen_values = true, value_parser = load)]
    pub load: Option<LoadChoice>,
    /// State per cylinder, cylinder 1 first: F firing, M misfire, D deactivated (e.g. FFMF);
    /// or the active set as numbers (e.g. 1,4,6,7: the others deactivated).
    #[arg(long, value_parser = cylinders)]
    pub cylinders: Option<CylinderSpec>,
}

/// The wheel-speed sensor.
#[derive(Args, Debug, Clone)]
pub struct SensorArgs {
    /// Teeth of the wheel-speed sensor's tone ring.
    #[arg(long, default_value_t = spectral::DEFAULT_TEETH)]
    pub teeth: usize,
    /// Rate at which the ECU reports wheel speed, in Hz (alias --fs).
    #[arg(long, alias = "fs", default_value_t = spectral::DEFAULT_SAMPLE_RATE_HZ)]
    pub sample_rate: f64,
}

impl SensorArgs {
    /// The tone ring these options describe.
    pub fn ring(&self) -> anyhow::Result<ToneRing> {
        ToneRing::new(self.teeth, self.sample_rate).map_err(|e| anyhow::anyhow!("--teeth/--sample-rate: {e}"))
    }
}

/// How a recorded run is order-tracked (`orders`, `fit`).
#[derive(Args, Debug, Clone)]
pub struct TrackArgs {
    /// Engine orders to track, comma separated.
    #[arg(long, value_delimiter = ',', default_values_t = logs::TrackOptions::default().orders)]
    pub orders: Vec<f64>,
    /// Analysis window [s]: the bandwidth of every track is 1/window.
    #[arg(long, default_value_t = logs::TrackOptions::default().window_s, value_parser = seconds)]
    pub window: f64,
    /// Step between windows [s].
    #[arg(long, default_value_t = logs::TrackOptions::default().hop_s, value_parser = seconds)]
    pub hop: f64,
    /// Estimate each tone ring's tooth-pitch errors from the log (--teeth teeth) and remove
    /// them before tracking. The log must hold the reports at full precision: the edge times
    /// are reconstructed from them.
    #[arg(long)]
    pub tooth_errors: bool,
}

/// `--tooth-errors` warns where the fit takes less than this share off a wheel's
/// high-passed RMS (assumed: the example's ±0.1 % ring loses 39 %; rounding of 0.2 rad/s,
/// which buries the ring's errors, leaves a 6 % reduction).
pub const TOOTH_FIT_WARNING_REDUCTION: f64 = 0.2;

/// One wheel's tooth-error correction, as the JSON reports it.
#[derive(serde::Serialize, Debug)]
pub struct ToothCorrection {
    wheel: String,
    /// RMS of the high-passed speed before and after the correction [rad/s].
    rms_before_rad_s: f64,
    rms_after_rad_s: f64,
    /// Each tooth's edge error [rad], from the last edge before the log's first sample.
    errors_rad: Vec<f64>,
}

impl ToothCorrection {
    /// One line of text: the wheel and its RMS before → after.
    pub fn line(&self) -> String {
        format!("  {:<12} {:.3e} → {:.3e} rad/s\n", self.wheel, self.rms_before_rad_s, self.rms_after_rad_s)
    }
}

impl TrackArgs {
    /// The tracker's options.
    pub fn options(&self) -> logs::TrackOptions {
        logs::TrackOptions { orders: self.orders.clone(), window_s: self.window, hop_s: self.hop }
    }

    /// The log to track: `log` itself, or with `--tooth-errors` without its rings' tooth
    /// errors, with what was removed.
    pub fn prepare(&self, log: logs::Log, teeth: usize) -> anyhow::Result<(logs::Log, Vec<ToothCorrection>)> {
        if !self.tooth_errors {
            return Ok((log, Vec::new()));
        }
        let options = logs::ToothOptions { teeth, ..Default::default() };
        let found = logs::estimate_tooth_errors(&log, &options)
            .map_err(|e| anyhow::anyhow!("{}: --tooth-errors: {e}", log.source))?;
        for t in &found {
            if t.rms_after_rad_s > (1.0 - TOOTH_FIT_WARNING_REDUCTION) * t.rms_before_rad_s {
                eprintln!(
                    "warning: {}: --tooth-errors removed little at {} ({:.3e} → {:.3e} rad/s high-passed RMS): the \
                     ring may be good, or the log's speeds are rounded too coarsely to rebuild the edge times from \
                     them; the correction is applied",
                    log.source, t.wheel, t.rms_before_rad_s, t.rms_after_rad_s
                );
            }
        }
        let corrected = log.without_tooth_errors(&found);
        let report = found
            .into_iter()
            .map(|t| ToothCorrection {
                wheel: t.wheel,
                rms_before_rad_s: t.rms_before_rad_s,
                rms_after_rad_s: t.rms_after_rad_s,
                errors_rad: t.errors_rad,
            })
            .collect();
        Ok((corrected, report))
    }
}

/// The engine an engine command works on.
#[derive(Args, Debug, Clone)]
pub struct EngineArgs {
    /// A bundled engine preset name (see `wheelspeed presets`) or the path of a RON engine file.
    pub engine: String,
    /// Engine speed in rpm (the pressure model does not depend on it; the reciprocating inertia,
    /// the order frequencies and a road load do).
    #[arg(long, default_value_t = engines::DEFAULT_SPEED_RPM, value_parser = rpm)]
    pub rpm: f64,
    /// Load: `0.8bar` or `80kPa` (intake pressure), `50Nm` (target mean torque, met by the
    /// intake pressure of a petrol engine or λ of a diesel), `lambda=1.6`, `road:4.1` (road
    /// load of a mid-size car through overall ratio 4.1), or `preset` (default).
    #[arg(long, allow_hyphen_values = true, value_parser = engine_load)]
    pub load: Option<Load>,
    /// State per cylinder, cylinder 1 first: F firing, M misfire, D deactivated (e.g. FFMF).
    #[arg(long, value_parser = cylinders)]
    pub cylinders: Option<CylinderSpec>,
}

/// A driveline source of `--sources` (`none`: no driveline source).
pub fn driveline_source(text: &str) -> Result<Option<wheelspeed::SourceKind>, String> {
    if text.trim() == "none" {
        return Ok(None);
    }
    wheelspeed::SourceKind::from_name(text.trim()).map(Some).ok_or_else(|| {
        let known: Vec<&str> = wheelspeed::SourceKind::ALL.iter().map(|k| k.name()).collect();
        format!("`{text}` is not a driveline source (known: {}, or none)", known.join(", "))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentages() {
        assert_eq!(percent("-20%").unwrap(), -0.2);
        assert_eq!(percent("-20").unwrap(), -0.2);
        assert_eq!(percent("+10 %").unwrap(), 0.1);
        assert!(percent("-100%").is_err());
        assert!(percent("NaN").is_err());
        assert!(percent("abc").is_err());
    }

    #[test]
    fn ranges_grids_and_gears() {
        assert_eq!(rpm_range("800:5000").unwrap(), (800.0, 5000.0));
        assert!(rpm_range("3000:1000").unwrap_err().contains("below the upper end"));
        assert!(rpm_range("0:1000").is_err());
        assert!(band("60:30").unwrap_err().contains("lower end 60"));
        assert_eq!(band("0:60").unwrap(), (0.0, 60.0));
        assert_eq!(speed_grid("1000:1100:50").unwrap().0, vec![1000.0, 1050.0, 1100.0]);
        assert!(speed_grid("1000:1100").is_err());
        assert!(speed_grid("1000:900000:1").unwrap_err().contains("too many"));
        assert_eq!(ramp("1000:3000:10").unwrap(), Ramp { from_rpm: 1000.0, to_rpm: 3000.0, seconds: 10.0 });
        assert!(ramp("1000-3000").is_err());
        assert_eq!(gear_range("2-6").unwrap(), GearRange(2, 6));
        assert_eq!(gear_range("4").unwrap(), GearRange(4, 4));
        assert!(gear_range("0").is_err() && gear_range("5-2").is_err());
        assert!(GearRange::resolve(Some(GearRange(2, 9)), 6).is_err());
        assert_eq!(GearRange::resolve(None, 0).unwrap(), vec![None]);
        assert_eq!(mode_count("all").unwrap(), ModeCount::All);
        assert!(mode_count("0").is_err());
    }

    #[test]
    fn loads_and_cylinders() {
        assert_eq!(load("road").unwrap(), LoadChoice::Road);
        assert_eq!(load("preset").unwrap(), LoadChoice::Preset);
        assert_eq!(load("50Nm").unwrap(), LoadChoice::Given(Load::MeanTorque(50.0)));
        assert!(load("fast").is_err());
        assert_eq!(engine_load("0.8bar").unwrap(), Load::IntakePressure(0.8e5));
        assert_eq!(engine_load("80kPa").unwrap(), Load::IntakePressure(80e3));
        assert_eq!(engine_load("lambda=1.6").unwrap(), Load::Lambda(1.6));
        assert!(matches!(engine_load("road:4.1").unwrap(), Load::Road { overall_ratio, .. } if overall_ratio == 4.1));
        assert!(engine_load("NaNbar").is_err());
        assert_eq!(cylinders("FfMD").unwrap().states(4).unwrap()[2], CylinderState::Misfire);
        assert!(cylinders("FFX").is_err() && cylinders("").is_err());
        assert!(cylinders("FFF").unwrap().states(4).unwrap_err().to_string().contains("3 letters for 4 cylinders"));
        let active = cylinders("1,4").unwrap().states(4).unwrap();
        assert_eq!(
            active,
            vec![CylinderState::Firing, CylinderState::Deactivated, CylinderState::Deactivated, CylinderState::Firing]
        );
        assert!(cylinders("1,9").unwrap().states(4).is_err());
    }
}
