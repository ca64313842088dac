//! The tone-ring wheel-speed sensor (MODEL.md §6).

use crate::{Error, Result};
use std::f64::consts::PI;

/// One tooth edge passing the sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Time \[s\].
    pub time_s: f64,
    /// Tooth count (edges since angle 0; consecutive edges differ by 1).
    pub count: i64,
}

/// One reported wheel speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorSample {
    /// Report time \[s\].
    pub time_s: f64,
    /// Reported wheel speed \[rad/s\].
    pub speed_rad_s: f64,
}

/// A toothed ring and the ECU that turns its edges into speed samples at a fixed rate.
///
/// The ECU reports at `t_j = j / f_s` the nominal angle between the last edge before `t_j`
/// and the last edge before `t_{j−1}`, divided by the time between those two edges. With no
/// new edge in an interval it repeats its last value (assumed; slow wheels only).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ToneRing {
    teeth: usize,
    sample_rate_hz: f64,
    pitch_errors_rad: Vec<f64>,
}

/// Teeth of a typical ABS tone ring (MODEL.md §6).
pub const DEFAULT_TEETH: usize = 48;
/// Report rate of the thesis's test rig \[Hz\] (MODEL.md §6).
pub const DEFAULT_SAMPLE_RATE_HZ: f64 = 200.0;

impl Default for ToneRing {
    fn default() -> Self {
        Self { teeth: DEFAULT_TEETH, sample_rate_hz: DEFAULT_SAMPLE_RATE_HZ, pitch_errors_rad: Vec::new() }
    }
}

impl ToneRing {
    /// A perfect ring of `teeth` teeth reported at `sample_rate_hz`.
    pub fn new(teeth: usize, sample_rate_hz: f64) -> Result<Self> {
        if teeth == 0 {
            return Err(Error::Parameter { name: "teeth", value: 0.0, expected: "at least one tooth" });
        }
        if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
            return Err(Error::Parameter {
                name: "sensor sample rate [Hz]",
                value: sample_rate_hz,
                expected: "a positive, finite rate",
            });
        }
        Ok(Self { teeth, sample_rate_hz, pitch_errors_rad: Vec::new() })
    }

    /// The same ring with a position error per tooth \[rad\] (one per tooth; the ECU still
    /// assumes the nominal pitch, so the errors show as a wheel-order pattern in the speed).
    pub fn with_pitch_errors(mut self, errors_rad: Vec<f64>) -> Result<Self> {
        if errors_rad.len() != self.teeth {
            return Err(Error::LengthMismatch {
                what: "pitch errors and teeth (give one error per tooth)",
                first: errors_rad.len(),
                second: self.teeth,
            });
        }
        let pitch = self.pitch_rad();
        if let Some(e) = errors_rad.iter().find(|e| !e.is_finite() || e.abs() >= 0.5 * pitch) {
            return Err(Error::Parameter {
                name: "pitch error [rad]",
                value: *e,
                expected: "finite and below half a pitch",
            });
        }
        self.pitch_errors_rad = errors_rad;
        Ok(self)
    }

    /// Number of teeth.
    pub fn teeth(&self) -> usize {
        self.teeth
    }

    /// Report rate \[Hz\].
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Nominal tooth pitch `2π/N` \[rad\].
    pub fn pitch_rad(&self) -> f64 {
        2.0 * PI / self.teeth as f64
    }

    /// Gain of the ideal one-interval average at `frequency_hz`: `|sin(πf/f_s)/(πf/f_s)|`.
    pub fn averaging_gain(&self, frequency_hz: f64) -> f64 {
        let x = PI * frequency_hz / self.sample_rate_hz;
        if x == 0.0 { 1.0 } else { (x.sin() / x).abs() }
    }

    fn edge_angle(&self, count: i64) -> f64 {
        let err = if self.pitch_errors_rad.is_empty() {
            0.0
        } else {
            self.pitch_errors_rad[count.rem_euclid(self.teeth as i64) as usize]
        };
        count as f64 * self.pitch_rad() + err
    }

    /// Edge times from a sampled wheel angle \[rad\] and speed \[rad/s\] at increasing
    /// `times` \[s\], interpolating each step with the cubic Hermite polynomial of angle and
    /// speed. The wheel must turn forwards (angle non-decreasing).
    pub fn edges(&self, times: &[f64], angle: &[f64], speed: &[f64]) -> Result<Vec<Edge>> {
        let n = times.len();
        if angle.len() != n || speed.len() != n {
            let other = if angle.len() != n { angle.len() } else { speed.len() };
            return Err(Error::LengthMismatch { what: "times against angle or speed", first: n, second: other });
        }
        crate::check_finite(angle)?;
        crate::check_finite(speed)?;
        let mut edges = Vec::new();
        if n < 2 {
            return Ok(edges);
        }
        let pitch = self.pitch_rad();
        let mut count = (angle[0] / pitch).floor() as i64;
        while self.edge_angle(count) <= angle[0] {
            count += 1;
        }
        for i in 0..n - 1 {
            let (t0, t1, a0, a1) = (times[i], times[i + 1], angle[i], angle[i + 1]);
            let h = t1 - t0;
            if h.is_nan() || h <= 0.0 {
                return Err(Error::NotIncreasing { index: i + 1 });
            }
            if a1 < a0 {
                return Err(Error::Backwards { from_s: t0, to_s: t1 });
            }
            let (m0, m1) = (h * speed[i], h * speed[i + 1]);
            let p = |s: f64| {
                let (s2, s3) = (s * s, s * s * s);
                (2.0 * s3 - 3.0 * s2 + 1.0) * a0
                    + (s3 - 2.0 * s2 + s) * m0
                    + (-2.0 * s3 + 3.0 * s2) * a1
                    + (s3 - s2) * m1
            };
            loop {
                let target = self.edge_angle(count);
                if target > a1 {
                    break;
                }
                // p(0) = a0 < target ≤ a1 = p(1): bisect (52 halvings reach rounding).
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..52 {
                    let mid = 0.5 * (lo + hi);
                    if p(mid) < target { lo = mid } else { hi = mid }
                }
                edges.push(Edge { time_s: t0 + hi * h, count });
                count += 1;
            }
        }
        Ok(edges)
    }

    /// Speed reports at `start_s + j/f_s`, `j = 1, 2, …` up to `end_s`, from `edges`.
    pub fn report(&self, edges: &[Edge], start_s: f64, end_s: f64) -> Vec<SensorSample> {
        self.report_with_windows(edges, start_s, end_s).into_iter().map(|(sample, _)| sample).collect()
    }

    /// As [`Self::report`], each report with the times `(t_a, t_b)` of the two edges it
    /// averages between (a held report keeps its window): the report is the wheel's mean
    /// speed over that window, `(θ(t_b) − θ(t_a)) / (t_b − t_a)`, so a signal that is known
    /// as an angle can be predicted report by report exactly.
    pub fn report_with_windows(&self, edges: &[Edge], start_s: f64, end_s: f64) -> Vec<(SensorSample, (f64, f64))> {
        let dt = 1.0 / self.sample_rate_hz;
        let mut out = Vec::new();
        let mut next = 0usize;
        // The last edge at or before the previous report time.
        let mut last: Option<Edge> = None;
        while next < edges.len() && edges[next].time_s <= start_s {
            last = Some(edges[next]);
            next += 1;
        }
        let mut held = (f64::NAN, (f64::NAN, f64::NAN));
        let mut j = 1usize;
        loop {
            let t = start_s + j as f64 * dt;
            if t > end_s + 1e-12 * dt {
                break;
            }
            let mut current = last;
            while next < edges.len() && edges[next].time_s <= t {
                current = Some(edges[next]);
                next += 1;
            }
            if let (Some(a), Some(b)) = (last, current)
                && b.count > a.count
            {
                held = ((b.count - a.count) as f64 * self.pitch_rad() / (b.time_s - a.time_s), (a.time_s, b.time_s));
            }
            if held.0.is_finite() {
                out.push((SensorSample { time_s: t, speed_rad_s: held.0 }, held.1));
            }
            last = current;
            j += 1;
        }
        out
    }

    /// Edges and reports in one call, over the span of `times`.
    pub fn measure(&self, times: &[f64], angle: &[f64], speed: &[f64]) -> Result<Vec<SensorSample>> {
        let edges = self.edges(times, angle, speed)?;
        let (start, end) = match (times.first(), times.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => return Ok(Vec::new()),
        };
        Ok(self.report(&edges, start, end))
    }
}
