//! The registry of reproductions. The thesis's numbers come from the `samples::thesis`
//! modules (the comparison side, kept once); everything else is computed from [`Inputs`].

use super::{Item, Outcome, Row};
use anyhow::{Context, Result};
use driveline::samples::thesis::{self as published, Printed};
use driveline::samples::{self, InertiaRule, Rig, THESIS_LENGTH_RATIO, THESIS_PARAMETER_SET};
use driveline::{Driveline, Topology};
use engine::samples::thesis as engine_published;
use engine::{CylinderState, Engine, EngineSpec, Load};
use figures::{Curve, LineChart, Marker};
use serde_json::json;
use std::fmt::Write;
use wheelspeed::{Car, SimulationOptions, SpeedProfile, Start, SteadyOptions, SteadyState};

/// A relative reading tolerance for what the thesis reads by eye off a log-scale PSD plot
/// and prints as one or two digits ("≈ 12 %", "up to 30 %", "three times"): a quarter of
/// the value either way (assumed). The thesis's own pair "30 %" and "12 %", which it calls
/// "three times", is a ratio of 2.5 and passes it.
const READING_TOLERANCE: f64 = 0.25;

/// An order counts as a disturbance in a relative change when its amplitude is at least this
/// share of its largest value over the sweep: at a notch a relative change means nothing
/// (assumed).
const SIGNIFICANT_SHARE: f64 = 0.1;

/// The engine-speed sweep of the studies whose thesis speed is hidden (RPM1 …) \[rpm\]:
/// the range of the thesis's Test3 run-up and beyond, 50 rpm apart.
const STUDY_RPM: (f64, f64, f64) = (1000.0, 4000.0, 50.0);

/// The speeds tabulated in the studies (the thesis hides its own).
const TABULATED_RPM: [f64; 3] = [1500.0, 2000.0, 2500.0];

/// The spring whose strain energy identifies the ≈ 46 Hz mode in every variant (in the
/// unit-ratio 4WD car mode 6 is dominated by it, Fig. 6.8; a row of `a4-gears` shows it per
/// gear). Identifying it by its make-up and not by its index survives models that add or
/// remove modes (the rig variants).
const RESONANCE_SPRING: &str = "k6";

/// The model inputs of every reproduction: the thesis's drivelines and engines by default
/// ([`Inputs::thesis`]); tests change them to see the report follow.
#[derive(Debug, Clone)]
pub struct Inputs {
    /// Rabeih's 2WD driveline (Table 4.1).
    pub rabeih_2wd: Topology,
    /// The 4WD driveline, Table 4.4's inertia rule.
    pub rabeih_4wd: Topology,
    /// The 4WD driveline, the text's inertia rule.
    pub rabeih_4wd_text: Topology,
    /// The A4 quattro preset (Table 4.4's rule).
    pub a4: Topology,
    /// The A4 quattro with the text's rule.
    pub a4_text: Topology,
    /// The A4's 2.0 TDI.
    pub diesel: EngineSpec,
    /// The A5's 2.0 TFSI.
    pub petrol: EngineSpec,
}

impl Inputs {
    /// The bundled samples.
    pub fn thesis() -> Self {
        Self {
            rabeih_2wd: samples::rabeih_2wd(),
            rabeih_4wd: samples::rabeih_4wd(THESIS_LENGTH_RATIO, InertiaRule::Table),
            rabeih_4wd_text: samples::rabeih_4wd(THESIS_LENGTH_RATIO, InertiaRule::Text),
            a4: samples::a4_tdi_quattro(),
            a4_text: samples::a4_tdi_quattro_with(InertiaRule::Text),
            diesel: engine::samples::a4_2_0_tdi(),
            petrol: engine::samples::a5_2_0_tfsi(),
        }
    }

    /// Every driveline with the thesis-set parameter `name` (or else the component) scaled
    /// by `factor`, its derived values following.
    ///
    /// # Panics
    /// If a driveline has no such parameter (a test's typo).
    #[cfg_attr(not(test), allow(dead_code))]
    pub fn with_scaled_parameter(mut self, name: &str, factor: f64) -> Self {
        for t in
            [&mut self.rabeih_2wd, &mut self.rabeih_4wd, &mut self.rabeih_4wd_text, &mut self.a4, &mut self.a4_text]
        {
            let line = Driveline::new(t.clone()).expect("valid sample");
            let p = line
                .parameter_set(THESIS_PARAMETER_SET)
                .expect("the thesis set")
                .into_iter()
                .find(|p| p.name == name)
                .expect("a thesis parameter");
            *t = line.with_scaled(&p, factor).expect("scalable").topology().clone();
        }
        self
    }

    fn a4_car(&self, spec: &EngineSpec) -> Result<Car> {
        Ok(Car::new(Driveline::new(self.a4.clone())?, Engine::new(spec.clone())?)?)
    }
}

/// The registry, in report order.
pub fn registry() -> Vec<Item> {
    let list = |values: &[Printed]| values.iter().map(|p| p.text).collect::<Vec<_>>().join(" ");
    let (lo, hi, step) = STUDY_RPM;
    let (b0, b1) = published::TEST3_BAND_HZ;
    vec![
        Item {
            key: "table-4-3",
            thesis: "Table 4.3",
            claim: format!("Natural frequencies of the 2WD model below 400 Hz: {} Hz.", list(&published::TABLE_4_3_HZ)),
            computes: "Undamped modes of `rabeih-2wd` (Table 4.1, all ratios 1), symmetric-definite eigen solve.".into(),
            run: table_4_3,
        },
        Item {
            key: "table-4-4",
            thesis: "Table 4.4",
            claim: format!("Natural frequencies of the 4WD model below 400 Hz: {} Hz.", list(&published::TABLE_4_4_HZ)),
            computes: format!(
                "Undamped modes of the 19-body model with x = {THESIS_LENGTH_RATIO} under both inertia rules (MODEL.md §5.2)."
            ),
            run: table_4_4,
        },
        Item {
            key: "a4-gears",
            thesis: "§4.5, §6.1.1, Tests 3–4",
            claim: format!(
                "The car's measured resonance is ≈ {} Hz on the rig (Figs. 6.1–6.5) and {} Hz on the road (Fig. 6.6), in gear {}; Table 4.4's {} Hz \"corresponds well\" to the road value. The rig car \"did not have any tires mounted\", which the thesis offers as the probable reason for the difference.",
                published::RIG_RESONANCE_HZ.text,
                published::ROAD_RESONANCE_HZ.text,
                published::RESONANCE_GEAR,
                published::TABLE_4_4_HZ[published::RESONANCE_MODE - 1].text,
            ),
            computes: format!(
                "Natural frequencies of `a4-tdi-quattro` in each of its six (assumed) gears, mode {} per gear (in gear {} also the mode with the largest strain energy in {RESONANCE_SPRING}); the same car on the rig (§5.1.2: wheels removed, motors on the hubs) with free hubs, clamped hubs and assumed speed-controlled motors; the scale factors on {} and {} (thesis parameter set) that put the mode at the rig's frequency.",
                published::RESONANCE_MODE,
                published::RESONANCE_GEAR,
                published::FIG_6_8_DOMINANT[0],
                published::FIG_6_8_DOMINANT[1]
            ),
            run: a4_gears,
        },
        Item {
            key: "fig-6-8",
            thesis: "Fig. 6.8",
            claim: format!(
                "With the inertias and stiffnesses reduced by {:.0} % one at a time, {} and {} mainly determine the {}th 4WD natural frequency (≈ 46 Hz); it hardly depends on the wheels or the engine.",
                -100.0 * published::FIG_6_8_CHANGE,
                published::FIG_6_8_DOMINANT[0],
                published::FIG_6_8_DOMINANT[1],
                published::RESONANCE_MODE
            ),
            computes: format!(
                "One-at-a-time {:+.0} % and {:+.0} % on the thesis's parameter set of `rabeih-4wd` (J1…J14, k1…k15 and x; the front branch follows, Table 4.2), modes tracked by MAC, ranked; exact derivatives by the chain rule as elasticities. Beside it the same on every one of the 19 bodies and 22 springs on its own (`--parameter-set elements`).",
                100.0 * published::FIG_6_8_CHANGE,
                -100.0 * published::FIG_6_8_CHANGE
            ),
            run: fig_6_8,
        },
        Item {
            key: "example-2-1",
            thesis: "Example 2.1",
            claim: format!(
                "An {}-cylinder engine at {} rpm fires at {} Hz; with {} of {} cylinders active, at {} Hz.",
                engine_published::EXAMPLE_2_1_CYLINDERS,
                engine_published::EXAMPLE_2_1_RPM,
                engine_published::EXAMPLE_2_1_ALL_HZ,
                engine_published::EXAMPLE_2_1_ACTIVE,
                engine_published::EXAMPLE_2_1_CYLINDERS,
                engine_published::EXAMPLE_2_1_ACTIVE_HZ
            ),
            computes: "Torque harmonics of the A5 TFSI's cylinder on as many throws, all firing and with evenly spaced cylinders of the firing order deactivated; the lowest excited order's frequency.".into(),
            run: example_2_1,
        },
        Item {
            key: "fig-6-5",
            thesis: "Fig. 6.5",
            claim: format!(
                "Front wheel on the rig at {} rpm: the firing order at {} Hz; a larger peak at {} Hz, the 3rd half order exciting the ≈ {} Hz resonance.",
                published::FIG_6_5_RPM,
                published::FIG_6_5_FIRING_HZ.text,
                published::FIG_6_5_SUB_HZ.text,
                published::RIG_RESONANCE_HZ.text
            ),
            computes: format!(
                "Steady-state front and rear wheel speed per order of `a4-tdi-quattro` with its diesel in gear {} at its preset load: at {} rpm, and at the speed where order {} sits on the model's own resonance (the thesis's situation), with identical cylinders and with a weaker cylinder 3 (charge scale {WEAK_CYLINDER_CHARGE}, assumed); a sweep around it.",
                published::RESONANCE_GEAR,
                published::FIG_6_5_RPM,
                published::FIG_6_5_SUB_ORDER
            ),
            run: fig_6_5,
        },
        Item {
            key: "fig-6-9-10",
            thesis: "Figs. 6.9–6.10",
            claim: "The diesel car's wheel-speed disturbances are considerably larger than the petrol car's, measured and simulated.".into(),
            computes: format!(
                "The A4 driveline in gear {} with the A4 2.0 TDI and with the A5 2.0 TFSI, both at {} N m mean torque, {lo}–{hi} rpm: rear wheel firing-order amplitude.",
                published::RESONANCE_GEAR,
                published::TEST4_TORQUE_NM
            ),
            run: fig_6_9_10,
        },
        Item {
            key: "fig-6-11-12",
            thesis: "Figs. 6.11–6.12",
            claim: format!(
                "A ±{:.0} % compression ratio changes the disturbance amplitude by ≈ {:.0} % (diesel and petrol, front and rear), read off the PSD spectra of §6.1.1.",
                100.0 * engine_published::FIG_6_11_COMPRESSION_CHANGE,
                100.0 * engine_published::FIG_6_11_AMPLITUDE_CHANGE
            ),
            computes: format!(
                "Firing-order amplitude with ε × (1 ∓ {}) at fixed intake pressure and λ (only ε changes, as in the thesis), gear {}, {lo}–{hi} rpm, both engines, front and rear; the change of the amplitude and of the PSD (amplitude squared), which is what the thesis's plots show.",
                engine_published::FIG_6_11_COMPRESSION_CHANGE,
                published::RESONANCE_GEAR
            ),
            run: fig_6_11_12,
        },
        Item {
            key: "fig-6-13",
            thesis: "Fig. 6.13",
            claim: format!(
                "A ±{:.0} % flywheel inertia changes the disturbance amplitude by up to {:.0} %, about {} times the compression-ratio effect.",
                100.0 * published::FIG_6_13_INERTIA_CHANGE,
                100.0 * published::FIG_6_13_AMPLITUDE_CHANGE,
                published::FIG_6_13_TIMES_COMPRESSION
            ),
            computes: format!(
                "Diesel car in gear {} with J6 × (1 ∓ {}) over {lo}–{hi} rpm ({step} rpm steps): change of the firing-order amplitude and PSD, front and rear, per speed; the speeds where the PSD change is the thesis's; the ratio to the compression-ratio effect.",
                published::RESONANCE_GEAR,
                published::FIG_6_13_INERTIA_CHANGE
            ),
            run: fig_6_13,
        },
        Item {
            key: "fig-6-14",
            thesis: "Fig. 6.14",
            claim: format!(
                "With x = {THESIS_LENGTH_RATIO} the front-wheel disturbance is considerably smaller than the rear's, at three engine speeds."
            ),
            computes: format!(
                "Front/rear ratio of the A4 in gear {} with both 4WD inertia rules over {lo}–{hi} rpm, for the firing order, for order 0.5, for the other half orders and for the root sum square of every order.",
                published::RESONANCE_GEAR
            ),
            run: fig_6_14,
        },
        Item {
            key: "fig-5-8-10",
            thesis: "Figs. 5.8–5.10 (Test4)",
            claim: format!(
                "At a fixed engine torque of {} N m the disturbance amplitude rises with higher gears ({}), measured on the rig in its fixed-speed mode and simulated.",
                published::TEST4_TORQUE_NM,
                published::TEST4_GEARS.map(|g| g.to_string()).join(", ")
            ),
            computes: format!(
                "Rear wheel firing-order amplitude at {} N m in gears 2–6 over {lo}–{TEST4_TOP_RPM} rpm: the road model, and the car on the rig as Test4 ran it (wheels removed, assumed motors holding the hub speed through a PI loop, `driveline::samples::HubMotor::ASSUMED`).",
                published::TEST4_TORQUE_NM
            ),
            run: fig_5_8_10,
        },
        Item {
            key: "test3",
            thesis: "Test3 (Figs. 6.1–6.4)",
            claim: format!(
                "A run-up in gear {} exciting {b0}–{b1} Hz shows a resonance peak at ≈ {} Hz on front and rear wheels (rig); the road car shows {} Hz.",
                published::RESONANCE_GEAR,
                published::RIG_RESONANCE_HZ.text,
                published::ROAD_RESONANCE_HZ.text
            ),
            computes: format!(
                "Time simulation of `a4-tdi-quattro` in gear {}, a run-up whose firing order sweeps {b0} → {b1} Hz in {TEST3_DURATION_S} s, through the {}-tooth {} Hz sensor; Welch PSD (1 s Hann segments, linear detrend) and an order track.",
                published::RESONANCE_GEAR,
                spectral::DEFAULT_TEETH,
                spectral::DEFAULT_SAMPLE_RATE_HZ
            ),
            run: test3,
        },
    ]
}

/// The charge scale of the weaker cylinder of `fig-6-5` (assumed: a 3 % cylinder-to-cylinder
/// spread, within what production engines show; the thesis does not say its cylinders differ).
const WEAK_CYLINDER_CHARGE: f64 = 0.97;

/// Test4's highest swept speed \[rpm\]: the thesis's four speeds D:RPM1–4 are hidden; 1000 to
/// 3500 rpm puts the firing order at 33–117 Hz, across the ≈ 40–46 Hz mode of gears 4–6
/// (assumed range).
const TEST4_TOP_RPM: f64 = 3500.0;

/// Duration of the `test3` run-up \[s\] (the thesis gives none).
const TEST3_DURATION_S: f64 = 10.0;

fn json_file(value: serde_json::Value) -> (String, String) {
    ("result.json".into(), format!("{}\n", serde_json::to_string_pretty(&value).expect("serialisable")))
}

fn pct(ours: f64, thesis: f64) -> String {
    format!("{:+.2} %", 100.0 * (ours / thesis - 1.0))
}

/// Within one unit of the printed value's last digit.
fn within_printed(ours: f64, p: &Printed) -> bool {
    (ours - p.value).abs() <= p.last_digit
}

fn printed_tolerance(p: &Printed) -> String {
    format!("±{} (one unit of the last printed digit)", p.last_digit)
}

/// Amplitude of engine order `order` on `wheel` (the facade's getter; the items list only
/// orders and wheels the steady state has).
fn amp(ss: &SteadyState, wheel: &str, order: f64) -> f64 {
    ss.amplitude(wheel, order).expect("an order and a wheel of the steady state")
}

/// Root sum square of the orders `keep` selects on `wheel`.
fn rss(ss: &SteadyState, wheel: &str, keep: impl Fn(f64) -> bool) -> f64 {
    let w = ss.wheel(wheel).expect("wheel");
    ss.orders.iter().zip(&w.speed).filter(|(o, _)| keep(**o)).map(|(_, v)| v.norm_sqr()).sum::<f64>().sqrt()
}

fn speeds(from: f64, to: f64, step: f64) -> Vec<f64> {
    let n = ((to - from) / step).round() as usize;
    (0..=n).map(|i| from + step * i as f64).collect()
}

fn study_speeds() -> Vec<f64> {
    speeds(STUDY_RPM.0, STUDY_RPM.1, STUDY_RPM.2)
}

fn index_of(rpm: &[f64], r: f64) -> usize {
    rpm.iter().position(|&x| (x - r).abs() < 1e-9).expect("speed in the sweep")
}

/// The firing order of a four-stroke engine with `cylinders` evenly firing cylinders.
fn firing_order(spec: &EngineSpec) -> f64 {
    spec.cylinders as f64 / 2.0
}

/// The wheel name without its side (`front_left` → `front`).
fn axle(wheel: &str) -> &str {
    wheel.split('_').next().unwrap_or(wheel)
}

/// A CSV file of numbers through the `csv` crate (`header` comma separated).
fn csv_of(header: &str, rows: impl IntoIterator<Item = Vec<f64>>) -> String {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(header.split(',')).expect("writing to memory");
    for r in rows {
        w.write_record(r.iter().map(|v| v.to_string())).expect("writing to memory");
    }
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("numbers are UTF-8")
}

/// The PSD change (amplitude squared) of an amplitude change, both in %.
fn psd_change(amplitude_change_percent: f64) -> f64 {
    100.0 * ((1.0 + amplitude_change_percent / 100.0).powi(2) - 1.0)
}

/// Amplitudes over engine speed on a log scale: the shape of most studies here.
fn speed_chart(title: &str, y_desc: &str, curves: &[Curve]) -> Result<String> {
    Ok(figures::line_chart_svg(&LineChart {
        title,
        x_desc: "engine speed [rpm]",
        y_desc,
        curves,
        log_y: true,
        markers: &[],
        points: false,
    })?)
}

/// Our natural frequencies as points against the thesis's printed values as marked crosses.
fn frequencies_svg(title: &str, curves: &[Curve], thesis: &[Printed]) -> Result<String> {
    let markers: Vec<Marker> = thesis
        .iter()
        .enumerate()
        .map(|(i, p)| Marker { label: format!("thesis {}", p.text), x: (i + 1) as f64, y: p.value })
        .collect();
    Ok(figures::line_chart_svg(&LineChart {
        title,
        x_desc: "mode number",
        y_desc: "natural frequency [Hz]",
        curves,
        log_y: true,
        markers: &markers,
        points: true,
    })?)
}

/// The frequency of the mode of `line` in `gear` with the largest strain-energy share in
/// [`RESONANCE_SPRING`] \[Hz\], and its index.
fn resonance(line: &Driveline, gear: Option<usize>) -> Result<(usize, f64)> {
    let modes = modal::Modes::undamped(&line.assemble(gear)?)?;
    let s = modes.spring_names().iter().position(|n| n == RESONANCE_SPRING).context("the resonance spring")?;
    let i = (0..modes.len())
        .max_by(|&a, &b| modes.strain_energy_shares(a)[s].total_cmp(&modes.strain_energy_shares(b)[s]))
        .context("no modes")?;
    Ok((i, modes.frequency_hz(i)))
}

/// The factor on thesis-set parameter `name` that puts the resonance at `target_hz`
/// (bisection on log(factor) over [1/4, 4], to 1e-9 relative: the frequency is monotonic in
/// one stiffness or inertia). `None` if the target is outside what that range reaches.
fn factor_for(line: &Driveline, gear: Option<usize>, name: &str, target_hz: f64) -> Result<Option<f64>> {
    let p = line
        .parameter_set(THESIS_PARAMETER_SET)?
        .into_iter()
        .find(|p| p.name == name)
        .with_context(|| format!("thesis parameter {name}"))?;
    let f = |s: f64| -> Result<f64> { Ok(resonance(&line.with_scaled(&p, s)?, gear)?.1 - target_hz) };
    let (mut a, mut b) = (0.25f64.ln(), 4.0f64.ln());
    let (fa, fb) = (f(a.exp())?, f(b.exp())?);
    if fa * fb > 0.0 {
        return Ok(None);
    }
    while b - a > 1e-9 {
        let m = 0.5 * (a + b);
        if f(m.exp())? * fa > 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(Some((0.5 * (a + b)).exp()))
}

/// The ≈ 46 Hz resonance of the A4 in the resonance gear on the road and on the rig, and
/// what it would take to put it at the rig's frequency.
struct RigStudy {
    road_hz: f64,
    road_mode: usize,
    free_hubs_hz: f64,
    clamped_hubs_hz: f64,
    motors_hz: f64,
    /// Share of the road mode's kinetic energy in the wheel bodies.
    wheel_kinetic_share: f64,
    /// Factors on the two Fig. 6.8 parameters that give the rig's frequency.
    factors: Vec<(&'static str, Option<f64>)>,
}

impl RigStudy {
    fn new(inputs: &Inputs) -> Result<Self> {
        let gear = Some(published::RESONANCE_GEAR);
        let road = Driveline::new(inputs.a4.clone())?;
        let on = |rig| -> Result<f64> { Ok(resonance(&Driveline::new(samples::on_rig(&inputs.a4, rig))?, gear)?.1) };
        let (road_mode, road_hz) = resonance(&road, gear)?;
        let modes = modal::Modes::undamped(&road.assemble(gear)?)?;
        let shares = modes.kinetic_energy_shares(road_mode);
        let wheel_kinetic_share: f64 = inputs
            .a4
            .outputs
            .iter()
            .map(|o| shares[modes.body_names().iter().position(|b| *b == o.body).expect("output body")])
            .sum();
        let mut factors = Vec::new();
        for name in published::FIG_6_8_DOMINANT {
            factors.push((name, factor_for(&road, gear, name, published::RIG_RESONANCE_HZ.value)?));
        }
        Ok(Self {
            road_hz,
            road_mode,
            free_hubs_hz: on(Rig::FreeHubs)?,
            clamped_hubs_hz: on(Rig::ClampedHubs)?,
            motors_hz: on(Rig::SpeedControlled(samples::HubMotor::ASSUMED))?,
            wheel_kinetic_share,
            factors,
        })
    }

    /// The largest shift the hub conditions give [%].
    fn largest_hub_shift_percent(&self) -> f64 {
        [self.free_hubs_hz, self.clamped_hubs_hz, self.motors_hz]
            .iter()
            .map(|f| 100.0 * (f / self.road_hz - 1.0).abs())
            .fold(0.0, f64::max)
    }

    fn rows(&self) -> Vec<Row> {
        let rig = &published::RIG_RESONANCE_HZ;
        let mut rows = vec![
            Row::new(
                "rig, tyres removed, hubs free (road-simulation mode)",
                format!("{} Hz", rig.text),
                format!("{:.2} Hz", self.free_hubs_hz),
                format!("{:+.1e} Hz vs road model", self.free_hubs_hz - self.road_hz),
            ),
            Row::new(
                "rig, hubs clamped (ideal fixed-speed mode)",
                format!("{} Hz", rig.text),
                format!("{:.2} Hz", self.clamped_hubs_hz),
                format!("{:+.1e} Hz vs road model", self.clamped_hubs_hz - self.road_hz),
            ),
            Row::new(
                "rig, assumed hub motors with PI speed control",
                format!("{} Hz", rig.text),
                format!("{:.2} Hz", self.motors_hz),
                format!("{:+.1e} Hz vs road model", self.motors_hz - self.road_hz),
            ),
        ];
        for (name, factor) in &self.factors {
            rows.push(Row::new(
                format!("{name} (thesis set) that puts the mode at {} Hz", rig.text),
                "—",
                factor.map_or("out of ×0.25…×4".to_owned(), |s| format!("× {s:.3}")),
                factor.map_or("—".to_owned(), |s| format!("{:+.1} %", 100.0 * (s - 1.0))),
            ));
        }
        rows
    }

    /// One sentence: what the model says about the rig's lower frequency.
    fn explanation(&self) -> String {
        let change = |name: &str| {
            self.factors
                .iter()
                .find(|(n, _)| *n == name)
                .and_then(|(_, f)| *f)
                .map_or(format!("no change of {name} within ×0.25…×4"), |s| {
                    format!("{name} {:+.0} %", 100.0 * (s - 1.0))
                })
        };
        format!(
            "On the rig the model's mode barely moves: tyres removed {:.2} Hz, hubs clamped {:.2} Hz, assumed speed-controlled hub motors {:.2} Hz, against {:.2} Hz on the road (at most {:.2} %), because at that frequency the wheels hardly move behind the soft half shafts whatever holds them: they carry {:.2} % of the mode's kinetic energy. The missing tyres do not explain the rig's {} Hz; what moves the mode there is what Fig. 6.8 names: {} or {} (thesis parameter set) — a second car of the same model (the thesis's Figs. 6.5 and 6.6 come from two cars) with a softer clutch or dual-mass-flywheel spring, or heavier differentials, would do it.",
            self.free_hubs_hz,
            self.clamped_hubs_hz,
            self.motors_hz,
            self.road_hz,
            self.largest_hub_shift_percent(),
            100.0 * self.wheel_kinetic_share,
            published::RIG_RESONANCE_HZ.text,
            change(published::FIG_6_8_DOMINANT[0]),
            change(published::FIG_6_8_DOMINANT[1]),
        )
    }

    fn json(&self) -> serde_json::Value {
        json!({
            "road_hz": self.road_hz,
            "road_mode": self.road_mode + 1,
            "rig_free_hubs_hz": self.free_hubs_hz,
            "rig_clamped_hubs_hz": self.clamped_hubs_hz,
            "rig_motors_hz": self.motors_hz,
            "wheel_kinetic_energy_share": self.wheel_kinetic_share,
            "factors_for_rig_frequency": self.factors.iter().map(|(n, f)| json!({"parameter": n, "factor": f})).collect::<Vec<_>>(),
        })
    }
}

/// Rows comparing computed frequencies with a printed table, one check per mode.
fn table_rows(ours: &[f64], table: &[Printed]) -> (Vec<Row>, usize) {
    let mut held = 0;
    let rows = table
        .iter()
        .zip(ours)
        .enumerate()
        .map(|(i, (p, &f))| {
            let holds = within_printed(f, p);
            held += usize::from(holds);
            Row::new(format!("mode {}", i + 1), p.text, format!("{f:.4}"), pct(f, p.value))
                .checked(holds, printed_tolerance(p))
        })
        .collect();
    (rows, held)
}

/// Printed entries that are not our value correctly rounded to the printed decimals.
fn not_rounded(ours: &[f64], table: &[Printed]) -> Vec<String> {
    table
        .iter()
        .zip(ours)
        .filter_map(|(p, &f)| {
            let decimals = (-p.last_digit.log10()).round().max(0.0) as usize;
            let rounded = format!("{f:.decimals$}").replace('.', ",");
            (rounded != p.text).then(|| format!("{f:.4} → \"{}\" (rounded: {rounded})", p.text))
        })
        .collect()
}

fn table_4_3(inputs: &Inputs) -> Result<Outcome> {
    let table = &published::TABLE_4_3_HZ;
    let f = modal::Modes::undamped(&Driveline::new(inputs.rabeih_2wd.clone())?.assemble(None)?)?.frequencies_hz();
    let (mut rows, held) = table_rows(&f, table);
    rows.push(Row::new("next mode (first above 400 Hz)", "—", format!("{:.1}", f[table.len()]), "—"));
    let odd = not_rounded(&f, table);
    let csv = csv_of("mode,frequency_hz", f.iter().enumerate().map(|(i, &v)| vec![(i + 1) as f64, v]));
    Ok(Outcome {
        rows,
        notes: format!(
            "{held} of {} frequencies agree within one unit of the thesis's last printed digit. {}",
            table.len(),
            if odd.is_empty() {
                "Every printed value is ours correctly rounded.".to_owned()
            } else {
                format!(
                    "Not ours correctly rounded, so the table mixes rounding with truncation or double rounding: {}.",
                    odd.join("; ")
                )
            }
        ),
        files: vec![
            json_file(json!({"frequencies_hz": f})),
            ("frequencies.csv".into(), csv),
            (
                "table-4-3.svg".into(),
                frequencies_svg(
                    "Table 4.3: 2WD natural frequencies, ours (points) and the thesis's (crosses)",
                    &[(
                        "ours".to_owned(),
                        f.iter().take(table.len()).enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect(),
                    )],
                    table,
                )?,
            ),
        ],
    })
}

fn table_4_4(inputs: &Inputs) -> Result<Outcome> {
    let table = &published::TABLE_4_4_HZ;
    let freqs = |t: &Topology| -> Result<Vec<f64>> {
        Ok(modal::Modes::undamped(&Driveline::new(t.clone())?.assemble(None)?)?.frequencies_hz())
    };
    let (ours, text) = (freqs(&inputs.rabeih_4wd)?, freqs(&inputs.rabeih_4wd_text)?);
    let (mut rows, held) = table_rows(&ours, table);
    for (row, (&t, p)) in rows.iter_mut().zip(text.iter().zip(table)) {
        row.quantity.push_str(" (table rule)");
        row.ours = format!("{} (table rule); {t:.3} (text rule)", row.ours);
        row.difference = format!("{}; {}", row.difference, pct(t, p.value));
    }
    let text_held = table.iter().zip(&text).filter(|(p, f)| within_printed(**f, p)).count();
    let (worst, worst_mode) = table
        .iter()
        .zip(&text)
        .enumerate()
        .map(|(i, (p, f))| (100.0 * (f / p.value - 1.0), i + 1))
        .fold((0.0f64, 0), |a, x| if x.0.abs() > a.0.abs() { x } else { a });
    let csv =
        csv_of("mode,table_rule_hz,text_rule_hz", (0..ours.len()).map(|i| vec![(i + 1) as f64, ours[i], text[i]]));
    let curve = |f: &[f64]| f.iter().take(table.len()).enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect();
    Ok(Outcome {
        rows,
        notes: format!(
            "With J15 = J10/x, J16 = J11/x (the table's rule) {held} of {} frequencies agree within one unit of the last printed digit; with the rule the text and Table 4.2 state (J15 = J10·x) {text_held} do, and mode {worst_mode} is off by {worst:+.2} % — the published table was evidently computed with the other rule (MODEL.md §5.2).",
            table.len()
        ),
        files: vec![
            json_file(json!({"table_rule_hz": ours, "text_rule_hz": text})),
            ("frequencies.csv".into(), csv),
            (
                "table-4-4.svg".into(),
                frequencies_svg(
                    "Table 4.4: 4WD natural frequencies with both inertia rules (points) and the thesis's (crosses)",
                    &[
                        ("table rule J15 = J10/x".to_owned(), curve(&ours)),
                        ("text rule J15 = J10·x".to_owned(), curve(&text)),
                    ],
                    table,
                )?,
            ),
        ],
    })
}

fn a4_gears(inputs: &Inputs) -> Result<Outcome> {
    let line = Driveline::new(inputs.a4.clone())?;
    let ratios = line.topology().gearbox.as_ref().context("the A4 has a gearbox")?.ratios.clone();
    let shown = published::TABLE_4_4_HZ.len();
    let mut rows = Vec::new();
    let mut csv = String::from("gear,ratio,mode,frequency_hz,dominant_spring\n");
    let mut per_gear = Vec::new();
    let mut gear_curves: Vec<Curve> = Vec::new();
    let (road, rig, table6) = (
        &published::ROAD_RESONANCE_HZ,
        &published::RIG_RESONANCE_HZ,
        &published::TABLE_4_4_HZ[published::RESONANCE_MODE - 1],
    );
    // The thesis's own "corresponds well": its model's 46.34 Hz against the road's 46.1 Hz.
    let thesis_gap = (table6.value - road.value).abs();
    let mut in_gear = (0.0, String::new());
    for g in 1..=line.gear_count() {
        let modes = modal::Modes::undamped(&line.assemble(Some(g))?)?;
        let f = modes.frequencies_hz();
        for i in 0..shown.min(f.len()) {
            let spring = modes.dominant_spring(i).map_or("-".to_owned(), |s| s.0.to_owned());
            writeln!(csv, "{g},{},{},{},{spring}", ratios[g - 1], i + 1, f[i])?;
        }
        gear_curves
            .push((format!("gear {g}"), f.iter().take(shown).enumerate().map(|(i, &v)| ((i + 1) as f64, v)).collect()));
        // The thesis's "sixth natural frequency" by its index in every gear; in the
        // resonance gear it must also be the mode that strains k6 most (checked below).
        let i = published::RESONANCE_MODE - 1;
        let fr = f[i];
        let dominant = modes.dominant_spring(i).map_or("-".to_owned(), |s| s.0.to_owned());
        let row = Row::new(
            format!("gear {g} (ratio {}, assumed): mode {} ({dominant} strains most)", ratios[g - 1], i + 1),
            if g == published::RESONANCE_GEAR { format!("{} (road)", road.text) } else { "—".into() },
            format!("{fr:.2} Hz"),
            if g == published::RESONANCE_GEAR { format!("{} vs road", pct(fr, road.value)) } else { "—".into() },
        );
        if g == published::RESONANCE_GEAR {
            let (k6_mode, _) = resonance(&line, Some(g))?;
            in_gear = (
                fr,
                format!(
                    "{dominant} strains most; the mode that strains {RESONANCE_SPRING} most is mode {}",
                    k6_mode + 1
                ),
            );
            rows.push(row.checked(
                (fr - road.value).abs() <= thesis_gap,
                format!(
                    "±{thesis_gap:.2} Hz: the thesis's own \"corresponds well\" (Table 4.4's {} Hz vs the road's {} Hz)",
                    table6.text, road.text
                ),
            ));
        } else {
            rows.push(row);
        }
        per_gear.push(
            json!({"gear": g, "ratio": ratios[g - 1], "mode6_hz": fr, "frequencies_hz": &f[..shown.min(f.len())]}),
        );
    }
    let (fr, dominant) = in_gear;
    rows.push(
        Row::new(
            format!("gear {}: the same mode against the rig", published::RESONANCE_GEAR),
            format!("{} (rig)", rig.text),
            format!("{fr:.2} Hz"),
            pct(fr, rig.value),
        )
        .checked(within_printed(fr, rig), printed_tolerance(rig)),
    );
    let study = RigStudy::new(inputs)?;
    rows.extend(study.rows());
    let first = per_gear.first().and_then(|g| g["mode6_hz"].as_f64()).unwrap_or(f64::NAN);
    let last = per_gear.last().and_then(|g| g["mode6_hz"].as_f64()).unwrap_or(f64::NAN);
    Ok(Outcome {
        rows,
        notes: format!(
            "With the gear on k8 mode {} moves from {first:.1} Hz in 1st to {last:.1} Hz in {}th; in gear {} it is {fr:.2} Hz ({dominant}), {} from the road measurement. {}",
            published::RESONANCE_MODE,
            line.gear_count(),
            published::RESONANCE_GEAR,
            pct(fr, road.value),
            study.explanation()
        ),
        files: vec![
            json_file(json!({"gears": per_gear, "rig": study.json()})),
            ("modes_per_gear.csv".into(), csv),
            (
                "a4-gears.svg".into(),
                figures::line_chart_svg(&LineChart {
                    title: "a4-tdi-quattro: natural frequencies per gear (assumed ratios); road and rig resonances marked",
                    x_desc: "mode number",
                    y_desc: "natural frequency [Hz]",
                    curves: &gear_curves,
                    log_y: true,
                    markers: &[
                        Marker {
                            label: format!("thesis: {} Hz on the road", road.text),
                            x: published::RESONANCE_MODE as f64,
                            y: road.value,
                        },
                        Marker {
                            label: format!("thesis: {} Hz on the rig", rig.text),
                            x: published::RESONANCE_MODE as f64,
                            y: rig.value,
                        },
                    ],
                    points: true,
                })?,
            ),
        ],
    })
}

fn fig_6_8(inputs: &Inputs) -> Result<Outcome> {
    let line = Driveline::new(inputs.rabeih_4wd.clone())?;
    let (mode, change) = (published::RESONANCE_MODE, published::FIG_6_8_CHANGE);
    let down = modal::sensitivity_in_set(&line, None, mode, change, THESIS_PARAMETER_SET)?;
    let up = modal::sensitivity_in_set(&line, None, mode, -change, THESIS_PARAMETER_SET)?;
    let elements = modal::sensitivity(&line, None, mode, change)?;
    let up_of =
        |name: &str| up.entries.iter().find(|e| e.parameter == name).map(|e| e.change_percent).unwrap_or(f64::NAN);
    let dominant = published::FIG_6_8_DOMINANT;
    let shown = 6;
    let mut rows = Vec::new();
    for (rank, e) in down.entries.iter().take(shown).enumerate() {
        rows.push(Row::new(
            format!(
                "thesis set, rank {}: {}{} {:+.0} % / {:+.0} % (elasticity)",
                rank + 1,
                e.parameter,
                if e.moves.len() > 1 { format!(" (moves {})", e.moves.join(", ")) } else { String::new() },
                100.0 * change,
                -100.0 * change
            ),
            if dominant.contains(&e.parameter.as_str()) { "dominant" } else { "smaller" },
            format!("{:+.2} % / {:+.2} % ({:+.3})", e.change_percent, up_of(&e.parameter), e.elasticity),
            "—",
        ));
    }
    let top: Vec<&str> = down.entries.iter().take(dominant.len()).map(|e| e.parameter.as_str()).collect();
    let top_holds = dominant.iter().all(|d| top.contains(d));
    rows.push(
        Row::new("thesis set: the two largest effects", dominant.join(", "), top.join(", "), "—")
            .checked(top_holds, "the same two parameters, in either order"),
    );
    // "Does not depend on neither the parameters related to the wheels or the engine": read
    // as each of them moving the mode by less than a quarter of the smaller dominant effect.
    let t = line.topology();
    let wheels: Vec<&str> = t.outputs.iter().map(|o| o.body.as_str()).collect();
    let tyres: Vec<&str> =
        t.grounds.iter().filter(|g| wheels.contains(&g.body.as_str())).map(|g| g.name.as_str()).collect();
    // The engine: the cylinders' throws and what hangs in front of the first (the pulley),
    // and the crankshaft springs between them.
    let first_throw = t.excitations.first().map(|p| p.body.as_str()).unwrap_or_default();
    let mut engine_bodies: Vec<&str> =
        t.elements.iter().filter(|e| e.to == first_throw).map(|e| e.from.as_str()).collect();
    engine_bodies.extend(t.excitations.iter().map(|p| p.body.as_str()));
    let engine_springs: Vec<&str> = t
        .elements
        .iter()
        .filter(|e| engine_bodies.contains(&e.from.as_str()) && engine_bodies.contains(&e.to.as_str()))
        .map(|e| e.name.as_str())
        .collect();
    engine_bodies.extend(engine_springs);
    let smaller_dominant = down
        .entries
        .iter()
        .filter(|e| dominant.contains(&e.parameter.as_str()))
        .map(|e| e.change_percent.abs())
        .fold(f64::INFINITY, f64::min);
    let limit = READING_TOLERANCE * smaller_dominant;
    let (worst, worst_name) = down
        .entries
        .iter()
        .filter(|e| {
            let n = e.parameter.as_str();
            wheels.contains(&n) || tyres.contains(&n) || engine_bodies.contains(&n)
        })
        .map(|e| (e.change_percent.abs(), e.parameter.clone()))
        .fold((0.0, String::new()), |a, x| if x.0 > a.0 { x } else { a });
    rows.push(
        Row::new(
            format!(
                "largest effect of a wheel, tyre or engine parameter ({}, {}, {})",
                wheels.join(" "),
                tyres.join(" "),
                engine_bodies.join(" ")
            ),
            "hardly any",
            format!("{worst:.2} % ({worst_name})"),
            "—",
        )
        .checked(
            worst < limit,
            format!("< {limit:.2} %: a quarter of the smaller dominant effect (assumed reading of \"not remarkably\")"),
        ),
    );
    let element_top: Vec<String> =
        elements.entries.iter().take(4).map(|e| format!("{} {:+.2} %", e.parameter, e.change_percent)).collect();
    rows.push(Row::new(
        format!("element set (each of the {} bodies and springs on its own): top four", elements.entries.len()),
        "—",
        element_top.join(", "),
        "—",
    ));
    let get = |s: &modal::Sensitivity, n: &str| s.entries.iter().find(|e| e.parameter == n).map(|e| e.change_percent);
    let front_diff = line
        .parameter_set(THESIS_PARAMETER_SET)?
        .into_iter()
        .find(|p| p.name == dominant[1])
        .and_then(|p| p.components().nth(1).map(|(c, _)| c.to_owned()))
        .unwrap_or_default();
    let bars: Vec<(String, f64)> = down.entries.iter().map(|e| (e.parameter.clone(), e.change_percent)).collect();
    let svg = figures::bar_chart_svg(
        &format!(
            "Fig. 6.8: mode {mode} ({:.2} Hz) of the 4WD model, each thesis parameter {:+.0} % one at a time",
            down.base_frequency_hz,
            100.0 * change
        ),
        "change of the natural frequency [%]",
        &bars,
    )?;
    let csv = csv_of(
        "rank,change_minus20_percent,change_plus20_percent,elasticity",
        down.entries
            .iter()
            .enumerate()
            .map(|(i, e)| vec![(i + 1) as f64, e.change_percent, up_of(&e.parameter), e.elasticity]),
    );
    let names: Vec<&str> = down.entries.iter().map(|e| e.parameter.as_str()).collect();
    let element_names: Vec<&str> = elements.entries.iter().map(|e| e.parameter.as_str()).collect();
    Ok(Outcome {
        rows,
        notes: format!(
            "In the thesis's parameter set the two largest effects are {} and {}: the flywheel–clutch spring and the differentials' inertia, which §6.3 reads as \"the equivalent mass of the differential gears on the rear and the front axle\" — in this set {} −20 % changes {} with it ({:+.2} %). Varying each of the 19 bodies on its own splits that effect between {} ({:+.2} %) and {} ({:+.2} %), which is why the element set ranks them differently. The exact derivatives (chain rule over the derived values) rank the set the same way; ±20 % are not symmetric because the frequency is nonlinear in each parameter.",
            top[0],
            top.get(1).copied().unwrap_or("-"),
            dominant[1],
            front_diff,
            get(&down, dominant[1]).unwrap_or(f64::NAN),
            dominant[1],
            get(&elements, dominant[1]).unwrap_or(f64::NAN),
            front_diff,
            get(&elements, &front_diff).unwrap_or(f64::NAN),
        ),
        files: vec![
            json_file(json!({
                "base_frequency_hz": down.base_frequency_hz,
                "parameter_set": down.parameter_set,
                "ranking": names,
                "element_set_ranking": element_names,
            })),
            ("ranking.csv".into(), csv),
            ("fig-6-8.svg".into(), svg),
        ],
    })
}

/// Engine torque amplitude per half order 1 ..= `count`.
fn torque_orders(spec: &EngineSpec, count: usize) -> Result<Vec<f64>> {
    let e = Engine::new(spec.clone())?;
    let h = e.torque_harmonics(&crank::CycleGrid::new(1440));
    Ok((1..=count.min(h.max_half_order())).map(|n| h.total(n, 0.0).norm()).collect())
}

/// "Excited" = above this share of the strongest harmonic: the rest is rounding of the
/// phases (the FFT's relative precision is ~1e-15; every real order is far above).
const EXCITED_SHARE: f64 = 1e-9;

/// The frequency of the lowest excited order at `rpm` \[Hz\].
fn lowest_order_hz(spec: &EngineSpec, rpm: f64) -> Result<f64> {
    let a = torque_orders(spec, usize::MAX)?;
    let max = a.iter().cloned().fold(0.0, f64::max);
    let n = a.iter().position(|&v| v > EXCITED_SHARE * max).context("no excited order")? + 1;
    Ok(crank::engine_order_frequency_hz(rpm, n as f64))
}

fn example_2_1(inputs: &Inputs) -> Result<Outcome> {
    use engine_published as ex;
    let mut spec = inputs.petrol.clone();
    spec.cylinders = ex::EXAMPLE_2_1_CYLINDERS;
    let rpm = ex::EXAMPLE_2_1_RPM;
    let all = lowest_order_hz(&spec, rpm)?;
    let shown = 6 * ex::EXAMPLE_2_1_CYLINDERS;
    let all_orders = torque_orders(&spec, shown)?;
    // Every other cylinder of the firing order off, as many times as needed.
    let order = crank::default_firing_order(ex::EXAMPLE_2_1_CYLINDERS);
    let stride = ex::EXAMPLE_2_1_CYLINDERS / ex::EXAMPLE_2_1_ACTIVE;
    let mut states = vec![CylinderState::Deactivated; ex::EXAMPLE_2_1_CYLINDERS];
    for &c in order.iter().step_by(stride) {
        states[c - 1] = CylinderState::Firing;
    }
    spec.cylinder_states = Some(states);
    let part_orders = torque_orders(&spec, shown)?;
    let part = lowest_order_hz(&spec, rpm)?;
    let max_all = all_orders.iter().cloned().fold(0.0, f64::max);
    let to_curve = |name: String, a: &[f64]| -> Curve {
        (
            name,
            a.iter()
                .enumerate()
                .filter(|&(_, &v)| v > EXCITED_SHARE * max_all)
                .map(|(n, &v)| (crank::engine_order_frequency_hz(rpm, (n + 1) as f64), v))
                .collect(),
        )
    };
    let n = ex::EXAMPLE_2_1_CYLINDERS;
    let m = ex::EXAMPLE_2_1_ACTIVE;
    let at = |a: &[f64], hz: f64| {
        let k = (hz / crank::engine_order_frequency_hz(rpm, 1.0)).round() as usize;
        a.get(k.saturating_sub(1)).copied().unwrap_or(f64::NAN)
    };
    let svg = figures::line_chart_svg(&LineChart {
        title: &format!(
            "Example 2.1: engine torque harmonics at {rpm} rpm, {n} cylinders (points above rounding level)"
        ),
        x_desc: "frequency [Hz]",
        y_desc: "torque amplitude [N m]",
        curves: &[
            to_curve(format!("{n} of {n} firing"), &all_orders),
            to_curve(format!("{m} of {n} firing"), &part_orders),
        ],
        log_y: true,
        markers: &[
            Marker {
                label: format!("{} Hz", ex::EXAMPLE_2_1_ALL_HZ),
                x: ex::EXAMPLE_2_1_ALL_HZ,
                y: at(&all_orders, all),
            },
            Marker {
                label: format!("{} Hz", ex::EXAMPLE_2_1_ACTIVE_HZ),
                x: ex::EXAMPLE_2_1_ACTIVE_HZ,
                y: at(&part_orders, part),
            },
        ],
        points: true,
    })?;
    // (2.1) is exact; the only error is the FFT's rounding, far below this.
    let exact = "±1e-9 Hz: (2.1) is exact";
    Ok(Outcome {
        rows: vec![
            Row::new(
                format!("{n} of {n} firing, {rpm} rpm: firing frequency"),
                format!("{} Hz", ex::EXAMPLE_2_1_ALL_HZ),
                format!("{all} Hz"),
                pct(all, ex::EXAMPLE_2_1_ALL_HZ),
            )
            .checked((all - ex::EXAMPLE_2_1_ALL_HZ).abs() < 1e-9, exact),
            Row::new(
                format!("{m} of {n} firing (the others deactivated)"),
                format!("{} Hz", ex::EXAMPLE_2_1_ACTIVE_HZ),
                format!("{part} Hz"),
                pct(part, ex::EXAMPLE_2_1_ACTIVE_HZ),
            )
            .checked((part - ex::EXAMPLE_2_1_ACTIVE_HZ).abs() < 1e-9, exact),
        ],
        notes: format!(
            "The lowest order in the computed torque spectrum is the firing order: {all} Hz with {n} cylinders firing, {part} Hz with {m}. Deactivated cylinders (trapped charge, no net work) still add torque, but only at multiples of the remaining firing order because they are evenly spaced too."
        ),
        files: vec![json_file(json!({"all_firing_hz": all, "part_firing_hz": part})), ("example-2-1.svg".into(), svg)],
    })
}

fn fig_6_5(inputs: &Inputs) -> Result<Outcome> {
    let car = inputs.a4_car(&inputs.diesel)?;
    let mut weak = inputs.diesel.clone();
    let mut scale = vec![1.0; weak.cylinders];
    scale[2] = WEAK_CYLINDER_CHARGE;
    weak.charge_scale = Some(scale);
    let car_weak = car.with_engine(Engine::new(weak)?)?;
    let gear = Some(published::RESONANCE_GEAR);
    let opts = SteadyOptions::default();
    let (sub, firing) = (published::FIG_6_5_SUB_ORDER, firing_order(&inputs.diesel));
    let (front, rear) = ("front_left", "rear_left");
    let rpm_thesis = published::FIG_6_5_RPM;
    let ss = car.steady_state(gear, rpm_thesis, &Load::Preset, opts)?;
    let freq = |s: &SteadyState, order: f64| s.frequency_hz(order).expect("order");
    let (_, fr) = resonance(car.driveline(), gear)?;
    // Where the sub order sits on the model's resonance: f = rpm · order / 60.
    let rpm_on = 60.0 * fr / sub;
    let on = car.steady_state(gear, rpm_on, &Load::Preset, opts)?;
    let on_weak = car_weak.steady_state(gear, rpm_on, &Load::Preset, opts)?;
    let at_weak = car_weak.steady_state(gear, rpm_thesis, &Load::Preset, opts)?;
    let ratio = |s: &SteadyState, w: &str| amp(s, w, sub) / amp(s, w, firing);
    let lo = (rpm_thesis.min(rpm_on) / 10.0).floor() * 10.0 - 250.0;
    let hi = (rpm_thesis.max(rpm_on) / 10.0).ceil() * 10.0 + 250.0;
    let sweep = car.sweep(&[gear], &speeds(lo, hi, 10.0), &Load::Preset, opts)?;
    let curve = |order: f64, wheel: &str| -> Curve {
        (format!("{wheel}, order {order}"), sweep.iter().map(|s| (s.speed_rpm, amp(s, wheel, order))).collect())
    };
    let curves = vec![curve(sub, front), curve(firing, front), curve(sub, rear), curve(firing, rear)];
    let peak_rpm = curves[0].1.iter().cloned().fold((0.0, 0.0), |a, p| if p.1 > a.1 { p } else { a }).0;
    let svg = figures::line_chart_svg(&LineChart {
        title: &format!(
            "Fig. 6.5: orders {sub} and {firing} on the wheels, gear {}, preset load",
            published::RESONANCE_GEAR
        ),
        x_desc: "engine speed [rpm]",
        y_desc: "wheel-speed amplitude [rad/s]",
        curves: &curves,
        log_y: true,
        markers: &[
            Marker { label: format!("thesis: {rpm_thesis} rpm"), x: rpm_thesis, y: amp(&ss, front, sub) },
            Marker { label: format!("order {sub} on the model's {fr:.1} Hz"), x: rpm_on, y: amp(&on, front, sub) },
        ],
        points: false,
    })?;
    let csv = csv_of(
        "speed_rpm,front_sub_order,front_firing_order,rear_sub_order,rear_firing_order",
        sweep.iter().map(|s| {
            vec![s.speed_rpm, amp(s, front, sub), amp(s, front, firing), amp(s, rear, sub), amp(s, rear, firing)]
        }),
    );
    let (f_firing, f_sub) = (freq(&ss, firing), freq(&ss, sub));
    let rig = &published::RIG_RESONANCE_HZ;
    let r_on = ratio(&on, front);
    let r_thesis = ratio(&ss, front);
    let rows = vec![
        Row::new(
            format!("firing order frequency at {rpm_thesis} rpm"),
            format!("{} Hz", published::FIG_6_5_FIRING_HZ.text),
            format!("{f_firing:.2} Hz"),
            pct(f_firing, published::FIG_6_5_FIRING_HZ.value),
        )
        .checked(
            within_printed(f_firing, &published::FIG_6_5_FIRING_HZ),
            printed_tolerance(&published::FIG_6_5_FIRING_HZ),
        ),
        Row::new(
            format!("order {sub} frequency at {rpm_thesis} rpm"),
            format!("{} Hz", published::FIG_6_5_SUB_HZ.text),
            format!("{f_sub:.2} Hz"),
            pct(f_sub, published::FIG_6_5_SUB_HZ.value),
        )
        .checked(within_printed(f_sub, &published::FIG_6_5_SUB_HZ), printed_tolerance(&published::FIG_6_5_SUB_HZ)),
        Row::new(
            "the resonance it excites",
            format!("≈ {} Hz (rig)", rig.text),
            format!("{fr:.2} Hz (gear {})", published::RESONANCE_GEAR),
            pct(fr, rig.value),
        )
        .checked(within_printed(fr, rig), printed_tolerance(rig)),
        Row::new(
            format!("front: order {sub} / order {firing} where order {sub} sits on the resonance ({rpm_on:.0} rpm)"),
            "> 1 (\"the larger peak\")",
            format!("{r_on:.2}"),
            "—",
        )
        .checked(r_on > 1.0, "above 1"),
        Row::new(
            format!("front: order {sub} / order {firing} at {rpm_thesis} rpm"),
            "> 1",
            format!("{r_thesis:.2}"),
            "—",
        ),
        Row::new(
            format!(
                "front, cylinder 3 at {:.0} % charge: the same ratio at {rpm_on:.0} / {rpm_thesis} rpm",
                100.0 * WEAK_CYLINDER_CHARGE
            ),
            "> 1",
            format!("{:.2} / {:.2}", ratio(&on_weak, front), ratio(&at_weak, front)),
            "—",
        ),
        Row::new(
            format!("speed where order {sub} peaks on the front wheel"),
            format!("≈ {rpm_thesis} rpm"),
            format!("{peak_rpm:.0} rpm"),
            pct(peak_rpm, rpm_thesis),
        ),
    ];
    let holds = if r_on > 1.0 { "holds" } else { "does not hold" };
    Ok(Outcome {
        rows,
        notes: format!(
            "The frequencies follow from (2.1) exactly. The model's resonance sits at {fr:.2} Hz, not at the rig's {} Hz (`a4-gears` shows that the rig's hub conditions do not move it), so order {sub} meets it at {rpm_on:.0} rpm (the sweep's order-{sub} peak is at {peak_rpm:.0} rpm) rather than at {rpm_thesis} rpm. At that speed — the thesis's situation — the front wheel's order {sub} is {r_on:.2} times its firing order, so the thesis's \"larger peak\" {holds} in the model; at {rpm_thesis} rpm, off the model's resonance, it is {r_thesis:.2}. Identical cylinders excite half orders here because each cylinder drives its own throw of an elastic crankshaft; a cylinder at {:.0} % charge makes the ratio {:.2} at {rpm_on:.0} rpm.",
            rig.text,
            100.0 * WEAK_CYLINDER_CHARGE,
            ratio(&on_weak, front),
        ),
        files: vec![
            json_file(json!({
                "resonance_hz": fr,
                "speed_on_resonance_rpm": rpm_on,
                "ratio_on_resonance": r_on,
                "ratio_at_thesis_speed": r_thesis,
                "ratio_weak_cylinder_on_resonance": ratio(&on_weak, front),
                "ratio_weak_cylinder_at_thesis_speed": ratio(&at_weak, front),
                "sub_order_peak_rpm": peak_rpm,
            })),
            ("sweep.csv".into(), csv),
            ("fig-6-5.svg".into(), svg),
        ],
    })
}

fn fig_6_9_10(inputs: &Inputs) -> Result<Outcome> {
    let diesel = inputs.a4_car(&inputs.diesel)?;
    let petrol = diesel.with_engine(Engine::new(inputs.petrol.clone())?)?;
    let rpm = study_speeds();
    let load = Load::MeanTorque(published::TEST4_TORQUE_NM);
    let gear = Some(published::RESONANCE_GEAR);
    let (fd, fp) = (firing_order(&inputs.diesel), firing_order(&inputs.petrol));
    let sd = diesel.sweep(&[gear], &rpm, &load, SteadyOptions::default())?;
    let sp = petrol.sweep(&[gear], &rpm, &load, SteadyOptions::default())?;
    let wheel = "rear_left";
    let ratios: Vec<f64> = sd.iter().zip(&sp).map(|(d, p)| amp(d, wheel, fd) / amp(p, wheel, fp)).collect();
    let (min, max) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    let curves = vec![
        (
            format!("diesel ({}), order {fd}", inputs.diesel.name),
            sd.iter().map(|s| (s.speed_rpm, amp(s, wheel, fd))).collect(),
        ),
        (
            format!("petrol ({}), order {fp}", inputs.petrol.name),
            sp.iter().map(|s| (s.speed_rpm, amp(s, wheel, fp))).collect(),
        ),
    ];
    let svg = speed_chart(
        &format!(
            "Figs. 6.9–6.10: rear wheel firing order, gear {}, {} N m",
            published::RESONANCE_GEAR,
            published::TEST4_TORQUE_NM
        ),
        "wheel-speed amplitude [rad/s]",
        &curves,
    )?;
    let csv = csv_of(
        "speed_rpm,diesel_rad_s,petrol_rad_s",
        sd.iter().zip(&sp).map(|(d, p)| vec![d.speed_rpm, amp(d, wheel, fd), amp(p, wheel, fp)]),
    );
    let (ed, ep) = (Engine::new(inputs.diesel.clone())?, Engine::new(inputs.petrol.clone())?);
    let at = TABULATED_RPM[1];
    let (lo, hi) = (rpm[0], rpm[rpm.len() - 1]);
    // Equal to rounding: the ratio of two solves of the same driveline.
    let constant = (max - min) <= 1e-9 * max;
    Ok(Outcome {
        rows: vec![
            Row::new(
                format!("diesel / petrol, firing order, {at} rpm"),
                "> 1 (\"considerably smaller in the petrol car\")",
                format!("{:.2}", ratios[index_of(&rpm, at)]),
                "—",
            ),
            Row::new(
                format!("diesel / petrol over {lo}–{hi} rpm"),
                "> 1",
                if constant { format!("{min:.2} at every speed") } else { format!("{min:.2} … {max:.2}") },
                "—",
            )
            .checked(min > 1.0, "above 1 at every speed of the sweep"),
        ],
        notes: format!(
            "At equal mean torque the diesel's compression ratio of {:.1} against the petrol's {:.1}, with λ = {} against {} and combustion starting at {}° against {}°, gives {} times the petrol's firing-order torque and so of its wheel-speed disturbance. {} The thesis's own figures are spectra at undisclosed speeds; the ratio is the comparable quantity.",
            ed.geometry().compression_ratio(),
            ep.geometry().compression_ratio(),
            inputs.diesel.operating_point.lambda,
            inputs.petrol.operating_point.lambda,
            inputs.diesel.combustion.start_deg,
            inputs.petrol.combustion.start_deg,
            if constant { format!("{min:.2}") } else { format!("{min:.2}–{max:.2}") },
            if constant {
                "The ratio does not depend on speed: the pressure model has none, the reciprocating inertia is off (as in the thesis) and both engines drive the same driveline."
            } else {
                "The ratio varies with speed because a speed-dependent term (reciprocating inertia) is on."
            }
        ),
        files: vec![
            json_file(json!({"ratio_min": min, "ratio_max": max})),
            ("sweep.csv".into(), csv),
            ("fig-6-9-10.svg".into(), svg),
        ],
    })
}

fn scaled_cr(spec: &EngineSpec, factor: f64) -> Result<Engine> {
    let e = Engine::new(spec.clone())?;
    Ok(e.with_compression_ratio(e.geometry().compression_ratio() * factor)?)
}

/// Firing-order amplitude changes [%] of `variants` against `base` on `wheel`, per speed.
fn changes(base: &[SteadyState], variants: [&[SteadyState]; 2], wheel: &str, order: f64) -> Vec<[f64; 2]> {
    (0..base.len())
        .map(|i| variants.map(|v| 100.0 * (amp(&v[i], wheel, order) / amp(&base[i], wheel, order) - 1.0)))
        .collect()
}

/// Is `value` within [`READING_TOLERANCE`] of `claim`?
fn reads_as(value: f64, claim: f64) -> bool {
    (value / claim - 1.0).abs() <= READING_TOLERANCE
}

fn reading_tolerance(claim: f64, unit: &str) -> String {
    format!(
        "{:.1}–{:.1}{unit}: ±{:.0} % of the thesis's reading (assumed: read by eye off a log-scale PSD plot)",
        claim * (1.0 - READING_TOLERANCE),
        claim * (1.0 + READING_TOLERANCE),
        100.0 * READING_TOLERANCE
    )
}

fn fig_6_11_12(inputs: &Inputs) -> Result<Outcome> {
    let rpm = study_speeds();
    let (dc, claim) =
        (engine_published::FIG_6_11_COMPRESSION_CHANGE, 100.0 * engine_published::FIG_6_11_AMPLITUDE_CHANGE);
    let gear = Some(published::RESONANCE_GEAR);
    let at = TABULATED_RPM[1];
    let mut rows = Vec::new();
    let mut csv = String::from(
        "engine,wheel,speed_rpm,amplitude_change_minus_percent,amplitude_change_plus_percent,psd_change_minus_percent,psd_change_plus_percent\n",
    );
    let mut cases = Vec::new();
    let mut curves: Vec<Curve> = Vec::new();
    let mut holding = Vec::new();
    let mut summary = Vec::new();
    let mut spread = 0.0f64;
    for (name, spec) in [("diesel", &inputs.diesel), ("petrol", &inputs.petrol)] {
        let base = inputs.a4_car(spec)?;
        let lo = base.with_engine(scaled_cr(spec, 1.0 - dc)?)?;
        let hi = base.with_engine(scaled_cr(spec, 1.0 + dc)?)?;
        let run = |c: &Car| c.sweep(&[gear], &rpm, &Load::Preset, SteadyOptions::default());
        let (b, l, h) = (run(&base)?, run(&lo)?, run(&hi)?);
        let order = firing_order(spec);
        for wheel in ["front_left", "rear_left"] {
            let amp_changes = changes(&b, [&l, &h], wheel, order);
            let psd: Vec<[f64; 2]> = amp_changes.iter().map(|c| c.map(psd_change)).collect();
            for (i, (a, p)) in amp_changes.iter().zip(&psd).enumerate() {
                writeln!(csv, "{name},{wheel},{},{},{},{},{}", rpm[i], a[0], a[1], p[0], p[1])?;
            }
            if wheel == "rear_left" {
                for (j, sign) in [(0, "−"), (1, "+")] {
                    curves.push((
                        format!("{name}, ε {sign}{:.0} %, PSD", 100.0 * dc),
                        rpm.iter().copied().zip(psd.iter().map(|c| c[j])).collect(),
                    ));
                }
            }
            let range = |v: &[[f64; 2]]| {
                v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                    (a.min(c[0].min(c[1])), b.max(c[0].max(c[1])))
                })
            };
            let (p_lo, p_hi) = range(&psd);
            let i = index_of(&rpm, at);
            spread = spread.max((p_hi - p_lo) - (psd[i][1] - psd[i][0]));
            let holds = psd[i].iter().all(|p| reads_as(p.abs(), claim));
            if holds {
                holding.push(format!("{name} {}", axle(wheel)));
            }
            summary.push(format!(
                "{name} {} {:+.1} / {:+.1} % (amplitude {:+.1} / {:+.1} %)",
                axle(wheel),
                psd[i][0],
                psd[i][1],
                amp_changes[i][0],
                amp_changes[i][1]
            ));
            cases.push(json!({
                "engine": name,
                "wheel": wheel,
                "at_rpm": at,
                "amplitude_change_percent": amp_changes[i],
                "psd_change_percent": psd[i],
                "psd_change_range_percent": [p_lo, p_hi],
            }));
            rows.push(
                Row::new(
                    format!("{name}, {}: ε −{:.0} % / +{:.0} %, {at} rpm", axle(wheel), 100.0 * dc, 100.0 * dc),
                    format!("≈ ∓{claim:.0} % (PSD)"),
                    format!(
                        "PSD {:+.1} % / {:+.1} %; amplitude {:+.1} % / {:+.1} %",
                        psd[i][0], psd[i][1], amp_changes[i][0], amp_changes[i][1]
                    ),
                    format!("PSD over {}–{} rpm: {p_lo:+.1} … {p_hi:+.1} %", rpm[0], rpm[rpm.len() - 1]),
                )
                .checked(holds, reading_tolerance(claim, " % either way")),
            );
        }
    }
    let speed_note = if spread < 1e-6 {
        "The change is the same at every speed, because only the torque amplitude changes, not the driveline".to_owned()
    } else {
        format!("The change varies with speed by up to {spread:.2} points")
    };
    Ok(Outcome {
        rows,
        notes: format!(
            "The thesis's spectra are PSDs (§6.1.1: MATLAB `detrend` and `psd`), whose height goes with the amplitude squared, so its ≈ {claim:.0} % is a PSD reading. At {at} rpm, with p_im, λ and the combustion phasing fixed and only the clearance volume changed, the model gives {}. The thesis's value holds in the PSD reading for {}; read as amplitudes every change is about half as large. {speed_note}. Like the thesis, this ignores the thermal effects of a real change of ε.",
            summary.join("; "),
            if holding.is_empty() { "no case".to_owned() } else { holding.join(", ") }
        ),
        files: vec![
            json_file(json!({"cases": cases})),
            ("changes.csv".into(), csv),
            (
                "fig-6-11-12.svg".into(),
                figures::line_chart_svg(&LineChart {
                    title: &format!(
                        "Figs. 6.11–6.12: PSD change of the rear firing order with ε ± {:.0} % (thesis ≈ ± {claim:.0} %)",
                        100.0 * dc
                    ),
                    x_desc: "engine speed [rpm]",
                    y_desc: "PSD change [%]",
                    curves: &curves,
                    log_y: false,
                    markers: &[
                        Marker { label: format!("thesis ≈ +{claim:.0} %"), x: at, y: claim },
                        Marker { label: format!("thesis ≈ −{claim:.0} %"), x: at, y: -claim },
                    ],
                    points: false,
                })?,
            ),
        ],
    })
}

fn fig_6_13(inputs: &Inputs) -> Result<Outcome> {
    let rpm = study_speeds();
    let dj = published::FIG_6_13_INERTIA_CHANGE;
    let claim = 100.0 * published::FIG_6_13_AMPLITUDE_CHANGE;
    let times = published::FIG_6_13_TIMES_COMPRESSION;
    let gear = Some(published::RESONANCE_GEAR);
    let base = inputs.a4_car(&inputs.diesel)?;
    let flywheel = "J6";
    let lo = base.with_driveline(base.driveline().with_scaled_parameter(flywheel, 1.0 - dj)?)?;
    let hi = base.with_driveline(base.driveline().with_scaled_parameter(flywheel, 1.0 + dj)?)?;
    let run = |c: &Car| c.sweep(&[gear], &rpm, &Load::Preset, SteadyOptions::default());
    let (b, l, h) = (run(&base)?, run(&lo)?, run(&hi)?);
    let order = firing_order(&inputs.diesel);
    let dc = engine_published::FIG_6_11_COMPRESSION_CHANGE;
    let cr_cars = [
        base.with_engine(scaled_cr(&inputs.diesel, 1.0 - dc)?)?,
        base.with_engine(scaled_cr(&inputs.diesel, 1.0 + dc)?)?,
    ];
    let mut rows = Vec::new();
    let mut csv = String::from(
        "wheel,speed_rpm,amplitude_change_minus_percent,amplitude_change_plus_percent,psd_change_minus_percent,psd_change_plus_percent\n",
    );
    let mut summary = Vec::new();
    let mut sentences = Vec::new();
    for wheel in ["front_left", "rear_left"] {
        let amplitude = changes(&b, [&l, &h], wheel, order);
        let psd: Vec<[f64; 2]> = amplitude.iter().map(|c| c.map(psd_change)).collect();
        for i in 0..rpm.len() {
            writeln!(csv, "{wheel},{},{},{},{},{}", rpm[i], amplitude[i][0], amplitude[i][1], psd[i][0], psd[i][1])?;
        }
        for r in TABULATED_RPM {
            let i = index_of(&rpm, r);
            rows.push(Row::new(
                format!("{}, firing order, {r} rpm: J6 −{:.0} % / +{:.0} %", axle(wheel), 100.0 * dj, 100.0 * dj),
                format!("up to ±{claim:.0} % (PSD)"),
                format!(
                    "PSD {:+.1} % / {:+.1} %; amplitude {:+.1} % / {:+.1} %",
                    psd[i][0], psd[i][1], amplitude[i][0], amplitude[i][1]
                ),
                "—",
            ));
        }
        // Where the firing order is a real disturbance.
        let a: Vec<f64> = b.iter().map(|s| amp(s, wheel, order)).collect();
        let strongest = a.iter().cloned().fold(0.0, f64::max);
        let significant: Vec<usize> = (0..rpm.len()).filter(|&i| a[i] >= SIGNIFICANT_SHARE * strongest).collect();
        let largest = |i: usize| psd[i][0].abs().max(psd[i][1].abs());
        let (m, m_at) =
            significant.iter().map(|&i| (largest(i), i)).fold((0.0, 0), |x, y| if y.0 > x.0 { y } else { x });
        let matching: Vec<f64> =
            significant.iter().filter(|&&i| reads_as(largest(i), claim)).map(|&i| rpm[i]).collect();
        let found = !matching.is_empty();
        let where_ = if found {
            format!(
                "at {} of {} speeds, {:.0}–{:.0} rpm",
                matching.len(),
                significant.len(),
                matching[0],
                matching[matching.len() - 1]
            )
        } else {
            format!("at none of {} speeds", significant.len())
        };
        rows.push(
            Row::new(
                format!("{}: speeds where the largest PSD change reads \"up to {claim:.0} %\"", axle(wheel)),
                format!("up to {claim:.0} % (at the hidden FW:RPM)"),
                where_.clone(),
                format!("largest {m:.1} % at {:.0} rpm", rpm[m_at]),
            )
            .checked(
                found,
                format!(
                    "{} at some speed where the firing order is ≥ {:.0} % of its maximum",
                    reading_tolerance(claim, " %"),
                    100.0 * SIGNIFICANT_SHARE
                ),
            ),
        );
        // The compression-ratio effect, at the speeds where the thesis's reading holds (its
        // "three times" compares the two at FW:RPM), or else where the change is largest.
        let compared: Vec<usize> = if found {
            significant.iter().copied().filter(|&i| reads_as(largest(i), claim)).collect()
        } else {
            vec![m_at]
        };
        let mut ratios = Vec::new();
        for &i in &compared {
            let mut cr_max = 0.0f64;
            for c in &cr_cars {
                let s = c.steady_state(gear, rpm[i], &Load::Preset, SteadyOptions::default())?;
                cr_max = cr_max.max(psd_change(100.0 * (amp(&s, wheel, order) / amp(&b[i], wheel, order) - 1.0)).abs());
            }
            ratios.push((largest(i) / cr_max, rpm[i], cr_max));
        }
        let ratio_holds = ratios.iter().any(|r| reads_as(r.0, times));
        let (r_lo, r_hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(r.0), b.max(r.0)));
        let cr_effect = ratios.first().map_or(f64::NAN, |r| r.2);
        let ratio_text = if ratios.len() == 1 { format!("{r_lo:.2}") } else { format!("{r_lo:.2} … {r_hi:.2}") };
        let ratio_where = if found { "at those speeds".to_owned() } else { format!("at {:.0} rpm", rpm[m_at]) };
        rows.push(
            Row::new(
                format!("{}: flywheel PSD change / compression-ratio PSD change (ε ±{:.0} %, {cr_effect:.1} %) {ratio_where}", axle(wheel), 100.0 * dc),
                format!("≈ {times}"),
                ratio_text.clone(),
                "—",
            )
            .checked(ratio_holds, format!("{} at one of those speeds", reading_tolerance(times, ""))),
        );
        sentences.push(format!("{} wheel: largest PSD change {m:.1} % at {:.0} rpm (amplitude {:.1} %); \"up to {claim:.0} %\" reads {where_}, where the change is {ratio_text} times the ε effect ({cr_effect:.1} %)", axle(wheel), rpm[m_at], amplitude[m_at][0].abs().max(amplitude[m_at][1].abs())));
        summary.push(json!({
            "wheel": wheel,
            "largest_psd_change_percent": m,
            "largest_amplitude_change_percent": amplitude[m_at][0].abs().max(amplitude[m_at][1].abs()),
            "at_rpm": rpm[m_at],
            "speeds_matching_thesis_rpm": matching,
            "ratio_to_compression_ratio_effect": ratios.iter().map(|r| json!({"rpm": r.1, "ratio": r.0})).collect::<Vec<_>>(),
        }));
    }
    let (_, fr) = resonance(base.driveline(), gear)?;
    let curves: Vec<Curve> = ["rear_left", "front_left"]
        .iter()
        .flat_map(|&w| {
            [(&b, "J6".to_owned()), (&l, format!("J6 × {}", 1.0 - dj)), (&h, format!("J6 × {}", 1.0 + dj))].map(
                |(set, label)| {
                    (
                        format!("{} {label}", axle(w)),
                        set.iter().map(|s| (s.speed_rpm, amp(s, w, order))).collect::<Vec<_>>(),
                    )
                },
            )
        })
        .collect();
    let svg = speed_chart(
        &format!(
            "Fig. 6.13: firing order with the flywheel inertia ± {:.0} %, gear {}",
            100.0 * dj,
            published::RESONANCE_GEAR
        ),
        "wheel-speed amplitude [rad/s]",
        &curves,
    )?;
    Ok(Outcome {
        rows,
        notes: format!(
            "The thesis's spectra are PSDs, so its \"up to {claim:.0} %\" is compared in the PSD reading (amplitude squared). The flywheel inertia filters the engine's torque pulsation and moves the mode next to it (J6 borders k6, Fig. 6.8): the change grows where the firing order ({order}) approaches the {fr:.1} Hz resonance, i.e. near {:.0} rpm. {}. The thesis's speed FW:RPM is hidden, so the speeds where its reading holds are listed.",
            60.0 * fr / order,
            sentences.join("; ")
        ),
        files: vec![json_file(json!({"wheels": summary})), ("changes.csv".into(), csv), ("fig-6-13.svg".into(), svg)],
    })
}

/// Which engine orders a group keeps.
type OrderFilter = Box<dyn Fn(f64) -> bool>;

fn fig_6_14(inputs: &Inputs) -> Result<Outcome> {
    let rpm = study_speeds();
    let gear = Some(published::RESONANCE_GEAR);
    let order = firing_order(&inputs.diesel);
    let (front, rear) = ("front_left", "rear_left");
    let lowest = 0.5;
    let is_half = |o: f64| o.fract() != 0.0;
    let mut rows = Vec::new();
    let mut curves: Vec<Curve> = Vec::new();
    let mut summary = Vec::new();
    let mut sentences = Vec::new();
    for (name, topology) in [("table rule", &inputs.a4), ("text rule", &inputs.a4_text)] {
        let car = Car::new(Driveline::new(topology.clone())?, Engine::new(inputs.diesel.clone())?)?;
        let sweep = car.sweep(&[gear], &rpm, &Load::Preset, SteadyOptions::default())?;
        let groups: [(&str, OrderFilter); 4] = [
            ("firing order", Box::new(move |o| o == order)),
            ("order 0.5", Box::new(move |o| o == lowest)),
            ("other half orders", Box::new(move |o| is_half(o) && o != lowest)),
            ("all orders (root sum square)", Box::new(|_| true)),
        ];
        let ratio = |s: &SteadyState, keep: &dyn Fn(f64) -> bool| rss(s, front, keep) / rss(s, rear, keep);
        for (label, keep) in &groups {
            let ratios: Vec<f64> = sweep.iter().map(|s| ratio(s, keep.as_ref())).collect();
            let at: Vec<String> = TABULATED_RPM.iter().map(|&r| format!("{:.2}", ratios[index_of(&rpm, r)])).collect();
            let below = ratios.iter().filter(|&&r| r < 1.0).count();
            let row = Row::new(
                format!("{name}, {label}: front / rear at {} rpm", TABULATED_RPM.map(|r| r.to_string()).join(" / ")),
                "< 1 (\"considerably smaller\")",
                at.join(" / "),
                format!("front < rear at {below} of {} speeds, {}–{} rpm", ratios.len(), rpm[0], rpm[rpm.len() - 1]),
            );
            if *label == "firing order" {
                rows.push(row.checked(
                    below == ratios.len(),
                    "below 1 at every speed of the sweep (the thesis's database finding for 4WD cars)",
                ));
                sentences.push(format!(
                    "{name}: the firing order is quieter at the front at {below} of {} speeds",
                    ratios.len()
                ));
            } else {
                rows.push(row);
            }
            summary.push(
                json!({"rule": name, "orders": label, "front_over_rear": ratios, "speeds_front_below_rear": below}),
            );
        }
        // Which order leads the rear's root-sum-square level, and by how much (energy share).
        let leading: Vec<String> = TABULATED_RPM
            .iter()
            .map(|&r| {
                let s = &sweep[index_of(&rpm, r)];
                let w = s.wheel(rear).expect("wheel");
                let total: f64 = w.speed.iter().map(|v| v.norm_sqr()).sum();
                let (k, e) = w
                    .speed
                    .iter()
                    .map(|v| v.norm_sqr())
                    .enumerate()
                    .fold((0, 0.0), |a, x| if x.1 > a.1 { x } else { a });
                format!("order {} ({:.0} %)", s.orders[k], 100.0 * e / total)
            })
            .collect();
        rows.push(Row::new(
            format!(
                "{name}: the order that leads the rear level (energy share) at {} rpm",
                TABULATED_RPM.map(|r| r.to_string()).join(" / ")
            ),
            "—",
            leading.join(" / "),
            "—",
        ));
        // Where the front's firing order is the louder one, as speed ranges.
        let louder: Vec<bool> = sweep.iter().map(|s| amp(s, front, order) >= amp(s, rear, order)).collect();
        let mut ranges = Vec::new();
        let mut i = 0;
        while i < rpm.len() {
            if louder[i] {
                let j = (i..rpm.len()).take_while(|&j| louder[j]).last().unwrap_or(i);
                ranges.push(format!(
                    "{:.0}–{:.0} rpm ({:.0}–{:.0} Hz)",
                    rpm[i],
                    rpm[j],
                    rpm[i] * order / 60.0,
                    rpm[j] * order / 60.0
                ));
                i = j + 1;
            } else {
                i += 1;
            }
        }
        sentences.push(format!(
            "the rear level is led by {} at {} rpm; the front's firing order is the louder at {}",
            leading.join(" / "),
            TABULATED_RPM.map(|r| r.to_string()).join(" / "),
            if ranges.is_empty() { "no speed".to_owned() } else { ranges.join(", ") }
        ));
        for (w, label) in [(rear, "rear"), (front, "front")] {
            curves.push((
                format!("{label}, firing order ({name})"),
                sweep.iter().map(|s| (s.speed_rpm, amp(s, w, order))).collect(),
            ));
        }
    }
    let modes = modal::Modes::undamped(&Driveline::new(inputs.a4.clone())?.assemble(gear)?)?;
    let (f_lo, f_hi) = (rpm[0] * order / 60.0, rpm[rpm.len() - 1] * order / 60.0);
    let crossed: Vec<String> = (0..modes.len())
        .filter(|&i| (f_lo..=f_hi).contains(&modes.frequency_hz(i)))
        .map(|i| format!("{:.1} Hz (most kinetic energy in {})", modes.frequency_hz(i), modes.dominant_body(i).0))
        .collect();
    let svg = speed_chart(
        &format!(
            "Fig. 6.14: front vs rear firing order, gear {}, x = {THESIS_LENGTH_RATIO}",
            published::RESONANCE_GEAR
        ),
        "wheel-speed amplitude [rad/s]",
        &curves,
    )?;
    Ok(Outcome {
        rows,
        notes: format!(
            "Front/rear ratios per group of orders: {}. Over the sweep the firing order runs from {f_lo:.0} to {f_hi:.0} Hz and crosses the table-rule modes at {} in gear {}. The thesis's three speeds FW:RPM1–3 are hidden; it may have looked where the front is quieter.",
            sentences.join("; "),
            crossed.join(", "),
            published::RESONANCE_GEAR
        ),
        files: vec![json_file(json!({"cases": summary})), ("fig-6-14.svg".into(), svg)],
    })
}

fn fig_5_8_10(inputs: &Inputs) -> Result<Outcome> {
    let rpm = speeds(STUDY_RPM.0, TEST4_TOP_RPM, STUDY_RPM.2);
    let gears: Vec<Option<usize>> = (2..=6).map(Some).collect();
    let order = firing_order(&inputs.diesel);
    let load = Load::MeanTorque(published::TEST4_TORQUE_NM);
    let wheel = "rear_left";
    let compared = published::TEST4_GEARS;
    let road = inputs.a4_car(&inputs.diesel)?;
    let rig = road.with_driveline(Driveline::new(samples::on_rig(
        &inputs.a4,
        Rig::SpeedControlled(samples::HubMotor::ASSUMED),
    ))?)?;
    let per_gear = |car: &Car| -> Result<Vec<Vec<f64>>> {
        let sweep = car.sweep(&gears, &rpm, &load, SteadyOptions::default())?;
        Ok(sweep.chunks(rpm.len()).map(|c| c.iter().map(|s| amp(s, wheel, order)).collect()).collect())
    };
    let (road_amp, rig_amp) = (per_gear(&road)?, per_gear(&rig)?);
    let column = |g: usize| g - 2; // gears 2…6 → rows 0…4
    let rising = |a: &[Vec<f64>], i: usize| compared.windows(2).all(|w| a[column(w[0])][i] < a[column(w[1])][i]);
    let count = |a: &[Vec<f64>]| (0..rpm.len()).filter(|&i| rising(a, i)).count();
    let (road_rises, rig_rises) = (count(&road_amp), count(&rig_amp));
    let gear_list = compared.map(|g| g.to_string()).join(" → ");
    let mut rows = Vec::new();
    for &r in &[1500.0, 2000.0, 2500.0, 3000.0] {
        let i = index_of(&rpm, r);
        let values: Vec<String> = road_amp.iter().map(|g| format!("{:.2e}", g[i])).collect();
        rows.push(Row::new(
            format!("road model: rear, order {order}, {r} rpm, gears 2…6 [rad/s]"),
            format!("rises with gear ({gear_list})"),
            values.join(" / "),
            if rising(&road_amp, i) { format!("rises {gear_list}") } else { format!("does not rise {gear_list}") },
        ));
    }
    let (lo, hi) = (rpm[0], rpm[rpm.len() - 1]);
    rows.push(
        Row::new(
            format!("road model: speeds where {gear_list} rises ({lo}–{hi} rpm)"),
            "all",
            format!("{road_rises} of {}", rpm.len()),
            "—",
        )
        .checked(road_rises == rpm.len(), "at every speed of the sweep"),
    );
    rows.push(
        Row::new(
            format!(
                "rig model (Test4 as run: assumed hub motors, {} Hz speed loop): speeds where {gear_list} rises",
                samples::RIG_SPEED_LOOP_HZ
            ),
            "all",
            format!("{rig_rises} of {}", rpm.len()),
            "—",
        )
        .checked(rig_rises == rpm.len(), "at every speed of the sweep"),
    );
    // The mechanism: above the k6 mode the cluster behind the gear is mass-controlled, its
    // output-side acceleration ≈ r·T/J, so the wheel amplitude goes with the gear ratio r.
    let line = Driveline::new(inputs.a4.clone())?;
    let ratios = line.topology().gearbox.as_ref().context("gearbox")?.ratios.clone();
    let (first, last) = (compared[0], compared[compared.len() - 1]);
    let (_, f_first) = resonance(&line, Some(first))?;
    let above: Vec<usize> = (0..rpm.len()).filter(|&i| rpm[i] * order / 60.0 > f_first).collect();
    let mut amp_ratios: Vec<f64> =
        above.iter().map(|&i| road_amp[column(last)][i] / road_amp[column(first)][i]).collect();
    amp_ratios.sort_by(f64::total_cmp);
    let median = amp_ratios.get(amp_ratios.len() / 2).copied().unwrap_or(f64::NAN);
    let gear_ratio = ratios[last - 1] / ratios[first - 1];
    rows.push(Row::new(
        format!("road model: median amplitude gear {last} / gear {first} where order {order} is above the gear-{first} resonance ({f_first:.1} Hz, {} speeds)", above.len()),
        "—",
        format!("{median:.2}"),
        format!("gear ratio r{last}/r{first} = {gear_ratio:.2}"),
    ));
    let curves: Vec<Curve> = (0..gears.len())
        .map(|g| (format!("gear {} (road)", g + 2), rpm.iter().copied().zip(road_amp[g].iter().copied()).collect()))
        .chain(compared.iter().map(|&g| {
            (format!("gear {g} (rig)"), rpm.iter().copied().zip(rig_amp[column(g)].iter().copied()).collect())
        }))
        .collect();
    let svg = speed_chart(
        &format!(
            "Figs. 5.8–5.10 (Test4): rear wheel firing order at {} N m per gear, road and rig",
            published::TEST4_TORQUE_NM
        ),
        "wheel-speed amplitude [rad/s]",
        &curves,
    )?;
    let csv = csv_of(
        "speed_rpm,gear2,gear3,gear4,gear5,gear6,rig_gear4,rig_gear5,rig_gear6",
        (0..rpm.len()).map(|i| {
            let mut r = vec![rpm[i]];
            r.extend(road_amp.iter().map(|g| g[i]));
            r.extend(compared.iter().map(|&g| rig_amp[column(g)][i]));
            r
        }),
    );
    let m = samples::HubMotor::ASSUMED;
    Ok(Outcome {
        rows,
        notes: format!(
            "With the gear as an energy-consistent ratio on k8 (MODEL.md §5.3) the firing order at fixed engine speed and torque rises {gear_list} at only {road_rises} of {} speeds. The mechanism: above the ≈ {f_first:.0} Hz mode of k6 the cluster behind the gear is mass-controlled, so its output-side speed goes with the gear ratio times the torque through k6 — the median gear-{last}/gear-{first} amplitude ratio above that mode is {median:.2}, against r{last}/r{first} = {gear_ratio:.2} — and the wheel amplitude falls in higher gears. On the rig as Test4 ran it (wheels removed; motors of {} kg m² holding the hub speed by a PI loop, K_p = {:.0} N m s/rad, K_i = {:.0} N m/rad, all assumed) it rises at {rig_rises} of {}: the hub conditions do not change the mechanism. The thesis implemented the gear as a one-way gain on the speed (§4.5, Fig. 4.3), which scales the wheel speed with the gear and makes its simulated rise follow by construction; its measured rise is not explained by this linear model with Rabeih's parameters. The gear ratios are assumed.",
            rpm.len(),
            m.inertia_kg_m2,
            m.proportional_gain_nm_s_per_rad,
            m.integral_gain_nm_per_rad,
            rpm.len()
        ),
        files: vec![
            json_file(json!({
                "speeds": rpm.len(),
                "speeds_rising_road": road_rises,
                "speeds_rising_rig": rig_rises,
                "median_amplitude_ratio_above_resonance": median,
                "gear_ratio_ratio": gear_ratio,
            })),
            ("per_gear.csv".into(), csv),
            ("fig-5-8-10.svg".into(), svg),
        ],
    })
}

fn test3(inputs: &Inputs) -> Result<Outcome> {
    let car = inputs.a4_car(&inputs.diesel)?;
    let order = firing_order(&inputs.diesel);
    let (b0, b1) = published::TEST3_BAND_HZ;
    let profile = SpeedProfile::ramp(60.0 * b0 / order, 60.0 * b1 / order, TEST3_DURATION_S)?;
    let opts = SimulationOptions {
        step_s: 2e-5,
        duration_s: TEST3_DURATION_S,
        start: Start::SteadyState,
        output_rate_hz: 5000.0,
        ..Default::default()
    };
    let gear = Some(published::RESONANCE_GEAR);
    let sim = car.simulate(gear, &profile, &Load::Preset, &opts, &mut |_| {})?;
    let ring = spectral::ToneRing::default();
    let measured = sim.sensor(&ring)?;
    let fs = ring.sample_rate_hz();
    let segment_len = fs.round() as usize; // 1 s segments: 1 Hz bins
    let welch = spectral::WelchOptions {
        sample_rate_hz: fs,
        segment_len,
        overlap: segment_len / 2,
        detrend: spectral::Detrend::Linear,
        ..Default::default()
    };
    let bin = fs / segment_len as f64;
    let (_, fr) = resonance(car.driveline(), gear)?;
    let rig = &published::RIG_RESONANCE_HZ;
    let mut rows = Vec::new();
    let mut peaks_json = Vec::new();
    let mut files = Vec::new();
    let mut peaks = Vec::new();
    for wheel in ["rear_left", "front_left"] {
        let x: Vec<f64> =
            measured.iter().find(|(n, _)| n == wheel).context("wheel")?.1.iter().map(|s| s.speed_rad_s).collect();
        let psd = spectral::welch(&x, &welch)?;
        // The resonance: the strongest PSD line in the excited band.
        let band: Vec<usize> =
            (0..psd.frequencies_hz.len()).filter(|&k| (b0..=b1).contains(&psd.frequencies_hz[k])).collect();
        let k = *band.iter().max_by(|&&a, &&b| psd.values[a].total_cmp(&psd.values[b])).context("band")?;
        let f = psd.frequencies_hz[k];
        peaks.push(f);
        peaks_json.push(json!({"wheel": wheel, "peak_hz": f}));
        rows.push(
            Row::new(
                format!("{}: PSD peak in {b0}–{b1} Hz (sensor, {bin} Hz bins) against the model's mode", axle(wheel)),
                "a resonance peak",
                format!("{f:.0} Hz (mode: {fr:.2} Hz)"),
                format!("{:+.2} Hz", f - fr),
            )
            .checked((f - fr).abs() <= bin, format!("±{bin} Hz: one PSD bin")),
        );
        rows.push(
            Row::new(
                format!("{}: the peak against the rig", axle(wheel)),
                format!("{} Hz (rig)", rig.text),
                format!("{f:.0} Hz"),
                pct(f, rig.value),
            )
            .checked(within_printed(f, rig), printed_tolerance(rig)),
        );
        if wheel == "rear_left" {
            // The run-up's mean speed is a straight line in time: remove it before the
            // short-time spectra, or it leaks into their lowest bins.
            let spec = spectral::spectrogram(
                &spectral::detrend(&x, spectral::Detrend::Linear),
                fs,
                segment_len,
                3 * segment_len / 4,
                spectral::Window::Hann,
            )?;
            let rpm_at: Vec<f64> = spec.times_s.iter().map(|&t| profile.rpm_at(t)).collect();
            // Bin 0 (the segment mean) is left out of the colour map.
            let cells: Vec<Vec<Option<f64>>> = spec
                .amplitude
                .iter()
                .map(|row| row.iter().enumerate().map(|(k, &v)| (k > 0).then_some(v)).collect())
                .collect();
            files.push((
                "spectrogram.svg".into(),
                figures::heatmap_svg(
                    "Test3: rear wheel speed (sensor) during the run-up",
                    "engine speed [rpm]",
                    "frequency [Hz]",
                    &rpm_at,
                    &spec.frequencies_hz,
                    &cells,
                    "amplitude [rad/s]",
                )?,
            ));
            let orders = [published::FIG_6_5_SUB_ORDER, order];
            let track = spectral::order_track(&spec, &rpm_at, &orders);
            let curves: Vec<Curve> = orders
                .iter()
                .enumerate()
                .map(|(j, o)| {
                    (
                        format!("order {o}"),
                        rpm_at.iter().zip(&track).filter_map(|(&r, row)| row[j].map(|a| (r, a))).collect(),
                    )
                })
                .collect();
            let peak = curves[1].1.iter().cloned().fold((0.0, 0.0), |a, p| if p.1 > a.1 { p } else { a });
            rows.push(Row::new(
                format!("rear: engine speed of the order-{order} peak"),
                "—",
                format!("{:.0} rpm ({:.1} Hz)", peak.0, peak.0 * order / 60.0),
                "—",
            ));
            files.push((
                "order-track.svg".into(),
                speed_chart("Test3: order track of the rear wheel speed (sensor)", "amplitude [rad/s]", &curves)?,
            ));
            let mut csv = String::from("frequency_hz,psd_rad2_s2_per_hz\n");
            for (f, v) in psd.frequencies_hz.iter().zip(&psd.values) {
                writeln!(csv, "{f},{v}")?;
            }
            files.push(("rear_psd.csv".into(), csv));
        }
    }
    let study = RigStudy::new(inputs)?;
    files.insert(
        0,
        json_file(json!({"steps": sim.steps, "welch": welch.describe(), "peaks": peaks_json, "rig": study.json()})),
    );
    Ok(Outcome {
        rows,
        notes: format!(
            "The simulated sensor signal of the run-up shows the model's {fr:.2} Hz mode on front and rear wheels (PSD peaks at {} Hz), as the thesis's run-up shows its resonance on both; the road car's {} Hz agrees with it, the rig's {} Hz does not. {}",
            peaks.iter().map(|f| format!("{f:.0}")).collect::<Vec<_>>().join(" and "),
            published::ROAD_RESONANCE_HZ.text,
            rig.text,
            study.explanation()
        ),
        files,
    })
}
