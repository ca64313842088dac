//! `wheelspeed report VEHICLE [--engine E] [--out DIR]`: one self-contained HTML page (inline
//! SVG and script, no network) that a tyre-pressure engineer keeps open: per gear (a selector
//! shows one at a time; print shows all) the search-pattern map, the Campbell diagram and
//! the modes by the roles of their bodies and springs; the order spectra at three speeds;
//! and every assumed parameter.

use crate::args::{CarArgs, GearRange, SensorArgs};
use crate::car::{self, Gears};
use crate::commands::campbell::figure_gears;
use crate::render::Files;
use crate::vehicle::Vehicle;
use anyhow::{Context, Result};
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
