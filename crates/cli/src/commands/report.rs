//! `wheelspeed report VEHICLE [--engine E] [--out DIR]`: one self-contained HTML page (inline
//! SVG and script, no network) that a tyre-pressure engineer keeps open: per gear (a selector
//! shows one at a time; print shows all) the search-pattern map, the Campbell diagram and
//! the modes by the roles of their bodies and springs; the order spectra at three speeds;
//! for a vehicle with a tyre model, the tyre-pressure monitor's section (the tyre mode per
//! pressure, the estimator's bias over gear × engine speed with each suppression); and every
//! assumed parameter.

use crate::args::{CarArgs, GearRange, SensorArgs};
use crate::car::{self, Gears};
use crate::commands::campbell::figure_gears;
use crate::render::Files;
use crate::vehicle::Vehicle;
use anyhow::{Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use wheelspeed::{Car, SearchOptions, SearchPattern, SteadyOptions};

/// One self-contained HTML report of a vehicle (inline SVG, opens offline).
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    car: CarArgs,
    #[command(flatten)]
    sensor: SensorArgs,
    /// Folder for `<vehicle>-report.html`.
    #[arg(long, default_value = ".")]
    out: PathBuf,
    /// Add a tolerance study's section: this specification (RON, e.g.
    /// data/tolerances/a4-tdi-quattro-10pct.ron) over the report's gears and speeds.
    #[arg(long)]
    tolerance: Option<PathBuf>,
    /// Variants of the tolerance study (the percentiles' sampling error at 200 variants: the
    /// 5 % and 95 % points move by about ±1.5 % in probability).
    #[arg(long, default_value_t = 200)]
    tolerance_samples: usize,
    /// Seed of the tolerance study's draws.
    #[arg(long, default_value_t = 1)]
    tolerance_seed: u64,
}

/// The tolerance section: per gear the mode nearest the tyre band's centre with its
/// percentile band, and the robust free bands.
#[derive(Serialize)]
struct TolerancePage {
    description: String,
    samples: usize,
    seed: u64,
    parameters: usize,
    band_centre_hz: f64,
    modes: Vec<ToleranceMode>,
    bands: Vec<(String, f64, f64, f64)>,
    robust_share_percent: f64,
}

/// One gear's mode nearest the tyre band: nominal, 5/50/95 % and what drives it.
#[derive(Serialize)]
struct ToleranceMode {
    gear: String,
    mode: usize,
    nominal_hz: f64,
    percentiles_hz: Vec<f64>,
    drivers: String,
}

/// The tolerance study of the report's car over its gears and speed grid (the CLI's
/// `tolerance` with the report's search options).
fn tolerance_page(
    args: &Args,
    l: &crate::car::Loaded,
    gears: &[Option<usize>],
    speeds: &[f64],
    search: &SearchOptions,
) -> Result<Option<TolerancePage>> {
    let Some(path) = &args.tolerance else { return Ok(None) };
    let origin = path.display().to_string();
    let spec = super::tolerance::load_spec(path)?;
    let options = tolerance::StudyOptions {
        gears: gears.to_vec(),
        speeds_rpm: speeds.to_vec(),
        load: l.load,
        search: search.clone(),
    };
    let shard = tolerance::run(
        &l.car,
        &spec,
        args.tolerance_samples,
        args.tolerance_seed,
        tolerance::ShardId::WHOLE,
        &options,
        &|_| {},
    )
    .with_context(|| format!("{} with {origin}", l.origins()))?;
    let summary = tolerance::merge(&[shard])?;
    let centre = 0.5 * (search.band_hz.0 + search.band_hz.1);
    let key = |g: Option<usize>| g.map_or("—".to_owned(), |g| g.to_string());
    let modes = summary
        .per_gear
        .iter()
        .filter_map(|g| {
            let m = g
                .modes
                .iter()
                .min_by(|a, b| (a.nominal_hz - centre).abs().total_cmp(&(b.nominal_hz - centre).abs()))?;
            Some(ToleranceMode {
                gear: key(g.gear),
                mode: m.mode,
                nominal_hz: m.nominal_hz,
                percentiles_hz: m.percentiles_hz.clone(),
                drivers: m
                    .drivers
                    .iter()
                    .map(|d| format!("{} ({:+.2})", d.parameter, d.spearman))
                    .collect::<Vec<_>>()
                    .join(", "),
            })
        })
        .collect();
    let bands = summary
        .robust_free_bands
        .iter()
        .map(|b| (key(b.gear), b.from_rpm, b.to_rpm, 100.0 * b.min_free_probability))
        .collect();
    Ok(Some(TolerancePage {
        description: summary.header.description.clone(),
        samples: summary.header.samples,
        seed: summary.header.seed,
        parameters: summary.header.parameters.len(),
        band_centre_hz: centre,
        modes,
        bands,
        robust_share_percent: 100.0 * summary.robust_free_share,
    }))
}

/// The page template (minijinja; HTML auto-escaped, figures inserted as `safe`).
const TEMPLATE: &str = include_str!("../../templates/report.html");

/// Engine speeds of the report's search pattern and Campbell diagram \[rpm\] (assumed: the
/// usual operating range of a passenger-car engine).
pub const SPEED_RANGE_RPM: (f64, f64) = (800.0, 5000.0);

/// Step of the search pattern's speed grid \[rpm\] (numerical choice: finer than any mode's
/// half-power width at these speeds; the map stays well under the page's 1 MB).
pub const SPEED_STEP_RPM: f64 = 25.0;

/// Engine speeds of the order spectra shown \[rpm\] (assumed: low, mid and high cruise).
pub const SPECTRUM_SPEEDS_RPM: [f64; 3] = [1500.0, 2500.0, 3500.0];

/// Modes listed in a gear's table: those the sensor can see up to the first alias band,
/// below this multiple of its Nyquist frequency (as the Campbell diagram).
pub const LISTED_MODES_NYQUIST_MULTIPLE: f64 = 2.5;

/// Orders labelled on a gear's search map: the strongest few (numerical choice: more crowd
/// the picture).
pub const LABELLED_ORDERS: usize = 6;

/// Strongest in-band disturbances listed per gear.
pub const LISTED_DISTURBANCES: usize = 8;

/// Tyre pressures of the report's tyre-mode figure, as fractions of the placard pressure
/// (assumed: a 40 % loss to a 10 % overfill spans what a monitor must tell apart).
pub const TPMS_PRESSURE_FRACTIONS: [f64; 6] = [0.6, 0.7, 0.8, 0.9, 1.0, 1.1];

/// Engine speeds of the bias map \[rpm\] (assumed: the cruise range in steps wide enough to
/// keep the map's 150 drives to seconds).
pub const TPMS_MAP_RPM: [f64; 5] = [1000.0, 1750.0, 2500.0, 3250.0, 4000.0];

/// Simulated time of each bias-map drive \[s\] (numerical choice: the settling time and five
/// of the default estimator's 2 s windows).
pub const TPMS_MAP_DURATION_S: f64 = 12.0;

/// The suppressions the bias map compares, with their names.
const TPMS_SUPPRESSIONS: [(tpms::Suppression, &str); 4] = [
    (tpms::Suppression::None, "none"),
    (tpms::Suppression::Notch, "notch"),
    (tpms::Suppression::Model, "model"),
    (tpms::Suppression::Mask, "mask"),
];

/// The name of the map that corrects the reference by the calibrated model's predicted
/// reading (`tpms::predict_readings`): what is left of the estimator's road-only bias.
const TPMS_CORRECTED_MAP: &str = "none, road only, corrected by the calibrated model's predicted reading";

/// One bias-map drive's cell, and for the reference its model-corrected cell.
type MapCell = (String, Option<String>);

/// One suppression's bias map: per gear a row of cells over [`TPMS_MAP_RPM`].
#[derive(Serialize)]
struct BiasMap {
    suppression: &'static str,
    /// Per gear: its key and the cells over [`TPMS_MAP_RPM`].
    rows: Vec<(String, Vec<String>)>,
}

/// The tyre-pressure monitor's section.
#[derive(Serialize)]
struct TpmsPage {
    modes_svg: String,
    band_hz: [f64; 2],
    rpm: Vec<f64>,
    maps: Vec<BiasMap>,
    road: String,
}

/// A body or spring by symbol and role, with its share of the mode's energy.
#[derive(Serialize)]
struct Part {
    name: String,
    role: String,
    share_percent: f64,
}

/// A mode in a gear's table.
#[derive(Serialize)]
struct ModeRow {
    mode: usize,
    frequency_hz: f64,
    seen_hz: f64,
    springs: Vec<Part>,
    bodies: Vec<Part>,
}

/// An in-band disturbance.
#[derive(Serialize)]
struct DisturbanceRow {
    speed_rpm: f64,
    order: f64,
    frequency_hz: f64,
    seen_hz: f64,
    amplitude_rad_s: f64,
    resonance: bool,
    mode: String,
}

/// Everything shown for one gear.
#[derive(Serialize)]
struct GearPage {
    key: String,
    label: String,
    short_label: String,
    modes: Vec<ModeRow>,
    free_bands: Vec<String>,
    in_band: usize,
    disturbances: Vec<DisturbanceRow>,
    map_svg: String,
    campbell_svg: String,
}

/// A parameter and where its value comes from.
#[derive(Serialize)]
struct Provenance {
    what: String,
    value: String,
    source: String,
    assumed: bool,
}

/// The page.
#[derive(Serialize)]
struct Page {
    vehicle: String,
    description: String,
    engine: String,
    engine_description: String,
    fuel: &'static str,
    cylinders: usize,
    firing_order: Vec<usize>,
    teeth: usize,
    sample_rate_hz: f64,
    nyquist_hz: f64,
    band_hz: (f64, f64),
    threshold_rad_s: f64,
    gears: Vec<GearPage>,
    spectra_label: String,
    spectra: Vec<String>,
    tpms: Option<TpmsPage>,
    tolerance: Option<TolerancePage>,
    provenance: Vec<Provenance>,
}

/// The report's result: where the page was written.
#[derive(Serialize)]
pub struct Written {
    path: PathBuf,
    bytes: usize,
}

impl crate::render::Report for Written {
    fn text(&self) -> Result<String> {
        Ok(format!("wrote {}\n", self.path.display()))
    }
}

/// Every value whose provenance a reader should see: the assumed bodies, springs, grounds and
/// dampers, the gear and final-drive ratios, the car data and the engine's sources, each with
/// its `assumed` flag from the topology or the engine spec.
fn provenance(v: &Vehicle, car: &Car) -> Vec<Provenance> {
    let t = v.line.topology();
    let entry = |what: String, value: String, source: &str, assumed: bool| Provenance {
        what,
        value,
        source: source.to_owned(),
        assumed,
    };
    let mut out: Vec<Provenance> = Vec::new();
    out.extend(
        t.bodies
            .iter()
            .filter(|b| b.assumed)
            .map(|b| entry(format!("body {}", b.name), format!("{} kg m²", b.inertia_kg_m2), &b.note, true)),
    );
    out.extend(
        t.elements.iter().filter(|e| e.assumed).map(|e| {
            entry(format!("element {}", e.name), format!("{} N m/rad", e.stiffness_nm_per_rad), &e.note, true)
        }),
    );
    out.extend(t.grounds.iter().filter(|g| g.assumed).map(|g| {
        let value = format!("{} N m/rad, {} N m s/rad", g.stiffness_nm_per_rad, g.damping_nm_s_per_rad);
        entry(format!("ground {}", g.name), value, &g.note, true)
    }));
    out.extend(
        t.dampers.iter().filter(|d| d.assumed).map(|d| {
            entry(format!("damper {}", d.name), format!("{} N m s/rad", d.damping_nm_s_per_rad), &d.note, true)
        }),
    );
    if let Some(gb) = &t.gearbox {
        out.push(entry(format!("gear ratios on {}", gb.element), format!("{:?}", gb.ratios), &gb.source, gb.assumed));
    }
    if let Some(fd) = &t.final_drive {
        let what = format!("final drive on {}", fd.elements.join(", "));
        out.push(entry(what, fd.ratio.to_string(), &fd.source, fd.assumed));
    }
    let d = car.data();
    out.push(entry(
        "car data".into(),
        format!(
            "rolling radius {} m, referred ratio {}, mass {} kg, c_w {}, A {} m², c_r {}, slip stiffness {} N",
            d.rolling_radius_m,
            d.referred_ratio,
            d.mass_kg,
            d.drag_coefficient,
            d.frontal_area_m2,
            d.rolling_resistance,
            d.slip_stiffness_n
        ),
        &d.note,
        d.assumed,
    ));
    let spec = car.engine().spec();
    out.extend(
        spec.sources.iter().map(|(k, s)| entry(format!("engine {k}"), String::new(), s, spec.assumed.contains(k))),
    );
    out
}

fn parts(v: &Vehicle, list: &[(String, f64)]) -> Vec<Part> {
    list.iter()
        .map(|(n, s)| Part { name: n.clone(), role: v.role_of(n).to_owned(), share_percent: 100.0 * s })
        .collect()
}

/// The page of gear `g`: modes, search map, Campbell diagram.
fn gear_page(v: &Vehicle, p: &SearchPattern, g: Option<usize>, nyquist: f64) -> Result<GearPage> {
    let fs = 2.0 * nyquist;
    let makeup = p.modes.iter().find(|(gear, _)| *gear == g).map(|m| m.1.as_slice()).unwrap_or_default();
    let modes: Vec<ModeRow> = makeup
        .iter()
        .filter(|m| m.frequency_hz < LISTED_MODES_NYQUIST_MULTIPLE * nyquist)
        .map(|m| ModeRow {
            mode: m.mode,
            frequency_hz: m.frequency_hz,
            seen_hz: spectral::alias_frequency_hz(m.frequency_hz, fs),
            springs: parts(v, &m.springs),
            bodies: parts(v, &m.bodies),
        })
        .collect();
    let band = p.options.band_hz;
    let peaks = p.peaks_in(g, band);
    let disturbances = peaks
        .iter()
        .take(LISTED_DISTURBANCES)
        .map(|d| {
            let m = p.mode(g, d.nearest_mode).expect("mode of its gear");
            let spring = m.springs.first().map_or(String::new(), |(n, _)| format!(", {n} ({})", v.role_of(n)));
            DisturbanceRow {
                speed_rpm: d.speed_rpm,
                order: d.order,
                frequency_hz: d.frequency_hz,
                seen_hz: d.sensor_frequency_hz,
                amplitude_rad_s: d.max_amplitude_rad_s(),
                resonance: d.resonance,
                mode: format!("mode {} at {:.1} Hz{spring}", m.mode, m.frequency_hz),
            }
        })
        .collect();
    // The strongest orders, labelled where each is strongest.
    let mut best: Vec<(f64, f64, f64, f64)> = Vec::new(); // (order, rpm, seen, amplitude)
    for d in p.in_gear(g) {
        let a = d.max_amplitude_rad_s();
        match best.iter_mut().find(|b| b.0 == d.order) {
            Some(b) if b.3 >= a => {}
            Some(b) => *b = (d.order, d.speed_rpm, d.sensor_frequency_hz, a),
            None => best.push((d.order, d.speed_rpm, d.sensor_frequency_hz, a)),
        }
    }
    best.sort_by(|a, b| b.3.total_cmp(&a.3));
    let labels: Vec<(String, f64, f64)> =
        best.iter().take(LABELLED_ORDERS).map(|b| (format!("order {}", b.0), b.1, b.2)).collect();
    let points: Vec<(f64, f64, f64)> =
        p.in_gear(g).map(|d| (d.speed_rpm, d.sensor_frequency_hz, d.max_amplitude_rad_s())).collect();
    let mode_lines: Vec<(String, f64)> = modes
        .iter()
        .map(|m| {
            let spring = m.springs.first().map_or(String::new(), |s| format!(" {}", s.name));
            (format!("mode {}{spring}", m.mode), m.seen_hz)
        })
        .collect();
    let label = v.short_gear_label(g);
    let map_svg = figures::search_map_svg(&figures::SearchMapFigure {
        title: &format!("{label}: search pattern"),
        speed_range_rpm: SPEED_RANGE_RPM,
        nyquist_hz: nyquist,
        band_hz: band,
        points: &points,
        threshold: p.options.threshold_rad_s,
        value_desc: "sensor-seen amplitude [rad/s]",
        modes: &mode_lines,
        labels: &labels,
    })?;
    let c = wheelspeed::campbell(&v.line, &[g], SPEED_RANGE_RPM.0, SPEED_RANGE_RPM.1, p.options.max_order)?;
    let gears = figure_gears(&c);
    let campbell_svg = figures::campbell_svg(&figures::CampbellFigure {
        title: &format!("{label}: natural frequencies and engine orders"),
        speed_range_rpm: c.speed_range_rpm,
        max_order: c.max_order,
        gears: &gears,
        nyquist_hz: nyquist,
        aliases: true,
    })?;
    Ok(GearPage {
        key: g.map_or("none".into(), |g| g.to_string()),
        label: v.gear_label(g),
        short_label: label,
        modes,
        free_bands: p.free_bands_in(g).map(|b| format!("{:.0}–{:.0} rpm", b.from_rpm, b.to_rpm)).collect(),
        in_band: peaks.len(),
        disturbances,
        map_svg,
        campbell_svg,
    })
}

impl Args {
    /// Computes every part of the page and writes it.
    pub fn run(&self) -> Result<Written> {
        let l = car::load(&self.car, Gears::Many)?;
        let ring = self.sensor.ring()?;
        let car = &l.car;
        let v = &l.vehicle;
        let t = v.line.topology();
        let e = car.engine().spec();
        let gears = GearRange::resolve(None, v.line.gear_count())?;
        let nyquist = ring.sample_rate_hz() / 2.0;
        let (lo, hi) = SPEED_RANGE_RPM;
        let speeds: Vec<f64> =
            (0..=((hi - lo) / SPEED_STEP_RPM).round() as usize).map(|i| lo + SPEED_STEP_RPM * i as f64).collect();
        let options = SearchOptions { sensor: ring.clone(), ..SearchOptions::default() };
        let p = car.search_pattern(&gears, &speeds, &l.load, &options).with_context(|| v.origin.clone())?;
        let pages = gears.iter().map(|&g| gear_page(v, &p, g, nyquist)).collect::<Result<Vec<_>>>()?;
        let mid = gears[gears.len() / 2];
        let spectra = SPECTRUM_SPEEDS_RPM
            .iter()
            .map(|&rpm| {
                let ss = car.steady_state(mid, rpm, &l.load, SteadyOptions::default())?;
                let series: Vec<figures::Curve> = ss
                    .wheels
                    .iter()
                    .map(|w| {
                        (w.name.clone(), ss.frequencies_hz.iter().zip(w.amplitudes()).map(|(&f, a)| (f, a)).collect())
                    })
                    .collect();
                let title = format!("{rpm} rpm, mean torque {:.0} N m", ss.mean_torque_nm);
                Ok(figures::order_spectrum_svg(&title, &series, nyquist)?)
            })
            .collect::<Result<Vec<_>>>()?;
        let page = Page {
            vehicle: t.name.clone(),
            description: t.description.clone(),
            engine: e.name.clone(),
            engine_description: e.description.clone(),
            fuel: e.fuel.name(),
            cylinders: car.engine().cylinder_count(),
            firing_order: car.engine().firing_order().to_vec(),
            teeth: ring.teeth(),
            sample_rate_hz: ring.sample_rate_hz(),
            nyquist_hz: nyquist,
            band_hz: options.band_hz,
            threshold_rad_s: options.threshold_rad_s,
            gears: pages,
            spectra_label: v.short_gear_label(mid),
            spectra,
            tpms: tpms_page(car, &l.load, mid, &gears, &ring).with_context(|| v.origin.clone())?,
            tolerance: tolerance_page(self, &l, &gears, &speeds, &options)?,
            provenance: provenance(v, car),
        };
        let mut env = minijinja::Environment::new();
        env.add_filter("sci", |v: f64| format!("{v:.2e}"));
        env.add_template("report.html", TEMPLATE)?;
        let html = env.get_template("report.html")?.render(&page).context("rendering the report template")?;
        let path = self.out.join(format!("{}-report.html", t.name));
        let mut files = Files::default();
        let bytes = html.len();
        files.add(Some(&path), || Ok(html.into_bytes()))?;
        files.persist()?;
        Ok(Written { path, bytes })
    }
}

/// The tyre-pressure monitor's section of a car with a tyre model (`None` without): the tyre
/// mode of each wheel over [`TPMS_PRESSURE_FRACTIONS`] of the placard pressure (all four at
/// once) in gear `mid`, and per suppression the estimator's bias — the mean over the wheels
/// of the mean usable estimate less the model's resonance — over `gears` × [`TPMS_MAP_RPM`],
/// each a [`TPMS_MAP_DURATION_S`] drive with the engine on a class-B road (seed 1). A cell
/// without a usable estimate (masked) shows a dash.
fn tpms_page(
    car: &Car,
    load: &engine::Load,
    mid: Option<usize>,
    gears: &[Option<usize>],
    ring: &spectral::ToneRing,
) -> Result<Option<TpmsPage>> {
    let line = car.driveline();
    let Some(tyres) = line.tyres() else { return Ok(None) };
    let mut curves: Vec<figures::Curve> = Vec::new();
    for fraction in TPMS_PRESSURE_FRACTIONS {
        let p = fraction * tyres.placard_pressure_bar;
        let mut at = line.clone();
        for wheel in car.wheels().iter().map(|(n, _)| n) {
            at = at.with_tyre_pressure(wheel, p)?;
        }
        for m in modal::tyre_modes(&at, mid)? {
            match curves.iter_mut().find(|c| c.0 == m.wheel) {
                Some(c) => c.1.push((p, m.frequency_hz)),
                None => curves.push((m.wheel.clone(), vec![(p, m.frequency_hz)])),
            }
        }
    }
    let modes_svg = figures::line_chart_svg(&figures::LineChart {
        title: "the tyre's torsional resonance over its pressure (all four tyres at once)",
        x_desc: "tyre pressure [bar]",
        y_desc: "tyre mode [Hz]",
        curves: &curves,
        log_y: false,
        markers: &[],
        points: true,
    })?;
    let band = tpms::tyre_band_hz(car, mid)?;
    // Every (map, gear, rpm) drive at once, in parallel; the first map is the reference
    // without the engine.
    let maps_spec: Vec<(tpms::Suppression, bool, &'static str)> =
        std::iter::once((tpms::Suppression::None, false, "none, road only (the engine off: the reference)"))
            .chain(TPMS_SUPPRESSIONS.iter().map(|&(s, name)| (s, true, name)))
            .collect();
    let bands = gears.iter().map(|&g| tpms::tyre_band_hz(car, g)).collect::<Result<Vec<_>, _>>()?;
    let jobs: Vec<(usize, usize, f64)> = (0..maps_spec.len())
        .flat_map(|m| (0..gears.len()).flat_map(move |g| TPMS_MAP_RPM.iter().map(move |&r| (m, g, r))))
        .collect();
    let cells = jobs
        .par_iter()
        .map(|&(m, g, rpm)| {
            let (suppression, engine, _) = maps_spec[m];
            let drive = tpms::Drive {
                gear: gears[g],
                rpm,
                load: *load,
                duration_s: TPMS_MAP_DURATION_S,
                losses: Vec::new(),
                road: tpms::RoadClass::B,
                seed: 1,
                sources: tpms::Sources { engine, ..tpms::Sources::default() },
                suppression,
                estimator: tpms::EstimatorOptions { band_hz: bands[g], ..Default::default() },
                ring: ring.clone(),
                profile: None,
            };
            let outcome = tpms::simulate_drive(car, &drive)?;
            let cell = |biases: Vec<f64>| {
                if biases.is_empty() {
                    "—".to_owned()
                } else {
                    format!("{:+.2}", biases.iter().sum::<f64>() / biases.len() as f64)
                }
            };
            // The reference also with the calibrated model's correction, where it has one
            // (not where the ring holds reports: `predict_readings` says why).
            let corrected = (m == 0).then(|| match tpms::predict_readings(car, &drive) {
                Ok(p) => cell(
                    outcome
                        .iter()
                        .zip(&p)
                        .filter_map(|(w, p)| {
                            w.bias_hz.map(|b| p.corrected(w.true_resonance_hz + b) - w.true_resonance_hz)
                        })
                        .collect(),
                ),
                Err(_) => "—".to_owned(),
            });
            Ok((cell(outcome.iter().filter_map(|w| w.bias_hz).collect()), corrected))
        })
        .collect::<Result<Vec<MapCell>>>()?;
    let per_map = gears.len() * TPMS_MAP_RPM.len();
    let map = |name: &'static str, m: usize, cell: &dyn Fn(&MapCell) -> String| BiasMap {
        suppression: name,
        rows: gears
            .iter()
            .enumerate()
            .map(|(g, gear)| {
                let from = m * per_map + g * TPMS_MAP_RPM.len();
                (
                    gear.map_or("—".to_owned(), |g| g.to_string()),
                    cells[from..from + TPMS_MAP_RPM.len()].iter().map(cell).collect(),
                )
            })
            .collect(),
    };
    let mut maps: Vec<BiasMap> =
        maps_spec.iter().enumerate().map(|(m, &(_, _, name))| map(name, m, &|c| c.0.clone())).collect();
    maps.insert(1, map(TPMS_CORRECTED_MAP, 0, &|c| c.1.clone().unwrap_or_else(|| "—".to_owned())));
    Ok(Some(TpmsPage { modes_svg, band_hz: band, rpm: TPMS_MAP_RPM.to_vec(), maps, road: "B".into() }))
}
