//! Calibration tables an ECU can load: per gear × engine speed × line (the engine orders,
//! then the driveline sources asked for), where the line shows in the wheel-speed signal,
//! how strongly, and the notch that removes it.
//!
//! The driveline sources tabulated are those whose phase is tied to the crank through the
//! gears: Cardan joints and gear meshes (their phase is the model's with every source shaft
//! at angle 0 when the first cylinder fires, `t = 0`; on the car each joint's and mesh's
//! offset is fixed, so one measured phase per line calibrates it). Tyre non-uniformity (a
//! phase per tyre, unknown to the model) and pitch errors (the ring's own) have none to
//! tabulate: `search-pattern` lists their amplitudes.
//!
//! Every number is the model's: the order's frequency `o · rpm / 60`, its alias at the
//! sensor rate, the sensor's averaging gain there, the steady state's amplitude and phase
//! at each wheel *as the sensor reports it* (the gain applied; the phase against the first
//! firing cylinder's TDC), and the coefficients of a notch at the alias
//! ([`crate::NOTCH_Q`]). The C header holds exactly these numbers (each printed as the
//! shortest decimal that reads back to the same `f64`, as the JSON's are).

use engine::Load;
use spectral::{Biquad, ToneRing};
use wheelspeed::{Car, SourceKind, SteadyOptions, SteadyStateSolver};

/// The calibration table; arrays are `[gear][rpm][line]` and, per wheel,
/// `[gear][rpm][line][wheel]`, the lines being the [`Calibration::orders`] and then the
/// [`Calibration::sources`].
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// The vehicle.
    pub vehicle: String,
    /// Gears (1 = first).
    pub gears: Vec<usize>,
    /// Engine speeds \[rpm\].
    pub rpm: Vec<f64>,
    /// Engine orders (multiples of the crank speed): the first lines.
    pub orders: Vec<f64>,
    /// The driveline sources' lines after the orders (`cardan k10`, `gear_mesh k8`, …).
    pub sources: Vec<String>,
    /// Wheel outputs, in the driveline's order.
    pub wheels: Vec<String>,
    /// Sensor rate \[Hz\].
    pub sample_rate_hz: f64,
    /// The notches' quality.
    pub notch_q: f64,
    /// The order's frequency \[Hz\].
    pub wheel_frequency_hz: Vec<Vec<Vec<f64>>>,
    /// Its alias at the sensor rate \[Hz\].
    pub sensor_frequency_hz: Vec<Vec<Vec<f64>>>,
    /// The sensor's averaging gain at the order's frequency.
    pub sensor_gain: Vec<Vec<Vec<f64>>>,
    /// Notch at the alias: `[b0, b1, b2, a1, a2]`; the identity `[1, 0, 0, 0, 0]` where the alias
    /// is at 0 Hz or the Nyquist frequency (no notch can sit there).
    pub notch: Vec<Vec<Vec<[f64; 5]>>>,
    /// Amplitude as the sensor reports it \[rad/s\].
    pub amplitude_rad_s: Vec<Vec<Vec<Vec<f64>>>>,
    /// Phase \[rad\] against the first firing cylinder's TDC.
    pub phase_rad: Vec<Vec<Vec<Vec<f64>>>>,
}

/// The identity section, for an alias where no notch can sit.
const NO_NOTCH: [f64; 5] = [1.0, 0.0, 0.0, 0.0, 0.0];

/// Computes the table for `car` at `load` over `gears` × `rpm` × (`orders`, then the lines
/// of the driveline `sources`), seen by `ring`. Orders must be positive multiples of ½ (the
/// steady state's half orders); sources must be Cardan joints or gear meshes (see the module).
pub fn calibration(
    car: &Car,
    gears: &[usize],
    rpm: &[f64],
    orders: &[f64],
    sources: &[SourceKind],
    load: &Load,
    ring: &ToneRing,
) -> Result<Calibration, crate::SimError> {
    let settings = |m: String| crate::SimError::Settings(m);
    if gears.is_empty() || rpm.is_empty() || orders.is_empty() {
        return Err(settings("calibration: give at least one gear, speed and order".into()));
    }
    if let Some(k) = sources.iter().find(|k| !matches!(k, SourceKind::Cardan | SourceKind::GearMesh)) {
        return Err(settings(format!(
            "calibration: `{}` has no phase tied to the crank to tabulate (only cardan and gear_mesh do); \
             search-pattern lists its amplitude",
            k.name()
        )));
    }
    if !sources.is_empty() && car.driveline().topology().sources.is_none() {
        return Err(settings(
            "calibration: the vehicle has no `sources` section: pick a `-tyres` preset or add `sources: \
             DisturbanceSources(…)` to its RON"
                .into(),
        ));
    }
    let mut labels: Vec<String> = Vec::new();
    if let Some(o) = orders.iter().find(|o| !(**o > 0.0 && (2.0 * **o).fract() == 0.0)) {
        return Err(settings(format!("calibration: order {o} is not a positive multiple of 0.5")));
    }
    let max_order = orders.iter().copied().fold(0.0, f64::max);
    let fs = ring.sample_rate_hz();
    let wheels: Vec<String> = car.wheels().iter().map(|(n, _)| n.clone()).collect();
    let q = crate::NOTCH_Q;
    let (mut wf, mut sf, mut sg, mut notch, mut amp, mut phase) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for &g in gears {
        let (mut wf_g, mut sf_g, mut sg_g, mut n_g, mut a_g, mut p_g) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let solver = SteadyStateSolver::new(car, Some(g), SteadyOptions::default())?;
        for &r in rpm {
            let ss = car.steady_state(Some(g), r, load, SteadyOptions { max_order, ..Default::default() })?;
            let (mut wf_r, mut sf_r, mut sg_r, mut n_r, mut a_r, mut p_r) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
            // Every line as (frequency, complex speed per wheel).
            let mut lines: Vec<(f64, Vec<linalg::c64>)> = orders
                .iter()
                .map(|&o| {
                    let k = ss.orders.iter().position(|x| *x == o).expect("half orders up to max_order are listed");
                    (o * r / 60.0, ss.wheels.iter().map(|w| w.speed[k]).collect())
                })
                .collect();
            let source_lines = solver.source_lines(r, sources)?;
            if labels.is_empty() {
                labels = source_lines.iter().map(|l| l.label.clone()).collect();
            }
            lines.extend(source_lines.into_iter().map(|l| (l.frequency_hz, l.speed)));
            for (f, speed) in lines {
                let alias = spectral::alias_frequency_hz(f, fs);
                let gain = ring.averaging_gain(f);
                wf_r.push(f);
                sf_r.push(alias);
                sg_r.push(gain);
                n_r.push(Biquad::notch(alias, q, fs).map_or(NO_NOTCH, |b| [b.b[0], b.b[1], b.b[2], b.a[0], b.a[1]]));
                a_r.push(speed.iter().map(|v| v.norm() * gain).collect::<Vec<f64>>());
                p_r.push(speed.iter().map(|v| v.arg()).collect::<Vec<f64>>());
            }
            wf_g.push(wf_r);
            sf_g.push(sf_r);
            sg_g.push(sg_r);
            n_g.push(n_r);
            a_g.push(a_r);
            p_g.push(p_r);
        }
        wf.push(wf_g);
        sf.push(sf_g);
        sg.push(sg_g);
        notch.push(n_g);
        amp.push(a_g);
        phase.push(p_g);
    }
    Ok(Calibration {
        vehicle: car.driveline().topology().name.clone(),
        gears: gears.to_vec(),
        rpm: rpm.to_vec(),
        orders: orders.to_vec(),
        sources: labels,
        wheels,
        sample_rate_hz: fs,
        notch_q: q,
        wheel_frequency_hz: wf,
        sensor_frequency_hz: sf,
        sensor_gain: sg,
        notch,
        amplitude_rad_s: amp,
        phase_rad: phase,
    })
}

/// `v` as the shortest decimal that reads back to the same `f64`, in C syntax (always with
/// a decimal point or an exponent, so that it is a double constant).
fn c_double(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") { s } else { format!("{s}.0") }
}

/// Nested braces of `values` with `leaf` printing the innermost level.
fn braces<T>(values: &[T], leaf: &dyn Fn(&T) -> String) -> String {
    format!("{{{}}}", values.iter().map(leaf).collect::<Vec<_>>().join(", "))
}

impl Calibration {
    /// The table as a C99 header: `const double` arrays, sizes as `#define`s, units and axes
    /// in comments; `prefix` starts every name (e.g. `WS_`).
    pub fn to_c_header(&self, prefix: &str) -> String {
        let p = prefix.to_ascii_uppercase();
        let guard = format!("{p}CALIBRATION_H");
        let mut h = String::new();
        let line = |h: &mut String, s: &str| {
            h.push_str(s);
            h.push('\n');
        };
        line(
            &mut h,
            &format!("/* Wheel-speed disturbance calibration for `{}`, generated by wheelspeed.", self.vehicle),
        );
        line(&mut h, " * Axes: gear (G), engine speed (R) [rpm], line (L: the engine orders, then the driveline");
        line(&mut h, " * sources), wheel (W).");
        line(
            &mut h,
            &format!(
                " * Sensor rate {} Hz; notches are biquads y = (b0 x + b1 x1 + b2 x2) - a1 y1 - a2 y2, Q = {}.",
                self.sample_rate_hz, self.notch_q
            ),
        );
        line(&mut h, " * Amplitudes are as the sensor reports them [rad/s]; phases [rad] against the first");
        line(&mut h, " * firing cylinder's TDC. Every number is the model's (see `wheelspeed calibration`). */");
        line(&mut h, &format!("#ifndef {guard}"));
        line(&mut h, &format!("#define {guard}"));
        line(&mut h, "");
        line(&mut h, &format!("#define {p}GEARS {}", self.gears.len()));
        line(&mut h, &format!("#define {p}SPEEDS {}", self.rpm.len()));
        line(&mut h, &format!("#define {p}ORDERS {}", self.orders.len()));
        line(&mut h, &format!("#define {p}SOURCES {}", self.sources.len()));
        line(&mut h, &format!("#define {p}LINES ({p}ORDERS + {p}SOURCES)"));
        line(&mut h, &format!("#define {p}WHEELS {}", self.wheels.len()));
        line(&mut h, &format!("#define {p}SAMPLE_RATE_HZ {}", c_double(self.sample_rate_hz)));
        line(&mut h, "");
        let wheels = self.wheels.iter().enumerate().map(|(i, w)| format!("{i} = {w}")).collect::<Vec<_>>().join(", ");
        line(&mut h, &format!("/* Wheels: {wheels}. */"));
        line(&mut h, &format!("static const int {p}GEAR[{p}GEARS] = {};", braces(&self.gears, &|g| g.to_string())));
        line(
            &mut h,
            &format!(
                "/* Engine speed axis [rpm]. */\nstatic const double {p}RPM[{p}SPEEDS] = {};",
                braces(&self.rpm, &|v| c_double(*v))
            ),
        );
        line(
            &mut h,
            &format!(
                "/* Engine order axis. */\nstatic const double {p}ORDER[{p}ORDERS] = {};",
                braces(&self.orders, &|v| c_double(*v))
            ),
        );
        if !self.sources.is_empty() {
            let names = self
                .sources
                .iter()
                .enumerate()
                .map(|(i, s)| format!("{} = {s}", self.orders.len() + i))
                .collect::<Vec<_>>()
                .join(", ");
            line(&mut h, &format!("/* Driveline source lines (line index = name): {names}. */"));
        }
        let dims3 = format!("[{p}GEARS][{p}SPEEDS][{p}LINES]");
        let cube = |name: &str, comment: &str, v: &Vec<Vec<Vec<f64>>>| {
            let text = braces(v, &|r| braces(r, &|o| braces(o, &|x| c_double(*x))));
            format!("/* {comment} */\nstatic const double {p}{name}{dims3} = {text};")
        };
        line(&mut h, &cube("WHEEL_FREQUENCY_HZ", "The line's frequency [Hz].", &self.wheel_frequency_hz));
        line(&mut h, &cube("SENSOR_FREQUENCY_HZ", "Its alias at the sensor rate [Hz].", &self.sensor_frequency_hz));
        line(&mut h, &cube("SENSOR_GAIN", "The sensor's averaging gain at the line's frequency.", &self.sensor_gain));
        let notch = braces(&self.notch, &|r| braces(r, &|o| braces(o, &|c| braces(c, &|x| c_double(*x)))));
        line(
            &mut h,
            &format!(
                "/* Notch at the alias: b0, b1, b2, a1, a2 (identity where the alias is at 0 Hz or Nyquist). */\nstatic const double {p}NOTCH{dims3}[5] = {notch};"
            ),
        );
        let per_wheel = |name: &str, comment: &str, v: &Vec<Vec<Vec<Vec<f64>>>>| {
            let text = braces(v, &|r| braces(r, &|o| braces(o, &|w| braces(w, &|x| c_double(*x)))));
            format!("/* {comment} */\nstatic const double {p}{name}{dims3}[{p}WHEELS] = {text};")
        };
        line(
            &mut h,
            &per_wheel(
                "AMPLITUDE_RAD_S",
                "Amplitude per wheel as the sensor reports it [rad/s].",
                &self.amplitude_rad_s,
            ),
        );
        line(&mut h, &per_wheel("PHASE_RAD", "Phase per wheel [rad].", &self.phase_rad));
        line(&mut h, "");
        line(&mut h, &format!("#endif /* {guard} */"));
        h
    }
}
