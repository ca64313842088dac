//! `wheelspeed search-pattern` and `wheelspeed report`: what an indirect tyre-pressure
//! monitor must expect from the engine and driveline.

use crate::output::Outputs;
use crate::response_commands::{CarArgs, SensorArgs, load_car, parse_range};
use anyhow::{Result, anyhow, bail};
use serde_json::{Map, Value, json};
use std::fmt::Write;
use std::path::Path;
use wheelspeed::{Car, ModeMakeup, SearchOptions, SearchPattern, SteadyOptions};

/// Options of `search-pattern`.
pub struct SearchArgs<'a> {
    pub rpm: &'a str,
    pub gears: Option<&'a str>,
    pub band: &'a str,
    pub threshold: f64,
    pub max_order: f64,
}

/// Parses `R1:R2:STEP`.
fn parse_speeds(text: &str) -> Result<Vec<f64>> {
    let bad = || anyhow!("--rpm `{text}`: use FROM:TO:STEP in rpm, e.g. 800:5000:25");
    let v: Vec<f64> = text.split(':').map(|p| p.trim().parse::<f64>().map_err(|_| bad())).collect::<Result<_>>()?;
    let [a, b, step] = v[..] else { return Err(bad()) };
    if !(a > 0.0 && b >= a && step > 0.0 && a.is_finite() && b.is_finite()) {
        return Err(bad());
    }
    let n = ((b - a) / step).floor() as usize;
    if n > 100_000 {
        bail!("--rpm `{text}`: {n} speeds is too many; use a larger step");
    }
    Ok((0..=n).map(|i| a + step * i as f64).collect())
}

/// Parses `--gears 2-6` or `--gears 4`; `None` = every gear (or none for a driveline without gearbox).
fn parse_gears(text: Option<&str>, count: usize) -> Result<Vec<Option<usize>>> {
    let Some(text) = text else {
        return Ok(if count == 0 { vec![None] } else { (1..=count).map(Some).collect() });
    };
    let bad = || anyhow!("--gears `{text}`: use G or G1-G2 with gears 1..={count}");
    let (a, b) = match text.split_once('-') {
        Some((a, b)) => (a.trim().parse::<usize>().map_err(|_| bad())?, b.trim().parse::<usize>().map_err(|_| bad())?),
        None => {
            let g = text.trim().parse::<usize>().map_err(|_| bad())?;
            (g, g)
        }
    };
    if count == 0 {
        bail!("--gears: this driveline has no gearbox; leave --gears out");
    }
    if a < 1 || b > count || a > b {
        return Err(bad());
    }
    Ok((a..=b).map(Some).collect())
}

fn gear_key(g: Option<usize>) -> String {
    g.map_or("none".to_owned(), |g| g.to_string())
}

fn makeup_json(m: &ModeMakeup) -> Value {
    json!({
        "mode": m.mode,
        "frequency_hz": m.frequency_hz,
        "bodies": m.bodies.iter().map(|(n, s)| json!({"name": n, "kinetic_energy_share": s})).collect::<Vec<_>>(),
        "elements": m.springs.iter().map(|(n, s)| json!({"name": n, "strain_energy_share": s})).collect::<Vec<_>>(),
    })
}

fn makeup_text(m: &ModeMakeup) -> String {
    let part =
        |v: &[(String, f64)]| v.iter().map(|(n, s)| format!("{n} {:.0} %", 100.0 * s)).collect::<Vec<_>>().join(", ");
    format!("{:.1} Hz: {} | {}", m.frequency_hz, part(&m.springs), part(&m.bodies))
}

fn search(
    car: &Car,
    load: &engine::Load,
    gears: &[Option<usize>],
    speeds: &[f64],
    options: &SearchOptions,
) -> Result<SearchPattern> {
    car.search_pattern(gears, speeds, load, options).map_err(|e| anyhow!("{e}"))
}

/// `wheelspeed search-pattern VEHICLE …`
pub fn search_pattern(
    args: &CarArgs,
    s: &SearchArgs,
    sensor: &SensorArgs,
    as_json: bool,
    outputs: &Outputs,
) -> Result<String> {
    let speeds = parse_speeds(s.rpm)?;
    let (lo, hi) = parse_range(s.band).map_err(|_| anyhow!("--band `{}`: use LO:HI in Hz, e.g. 30:60", s.band))?;
    let l = load_car(args)?;
    let gears = parse_gears(s.gears, l.vehicle.line.gear_count())?;
    let options = SearchOptions {
        band_hz: (lo, hi),
        threshold_rad_s: s.threshold,
        max_order: s.max_order,
        sensor: sensor.ring()?,
    };
    let p = search(&l.car, &l.load, &gears, &speeds, &options).map_err(|e| anyhow!("{}: {e}", l.vehicle.origin))?;
    let name = l.vehicle.line.topology().name.clone();
    let mode_of = |g: Option<usize>, m: usize| p.mode(g, m).expect("mode of its gear");
    if let Some(path) = &outputs.csv {
        let wheels: Vec<String> = l.car.wheels().iter().map(|(n, _)| n.clone()).collect();
        let mut csv = String::from("gear,speed_rpm,order,frequency_hz,sensor_frequency_hz,sensor_gain");
        for w in &wheels {
            write!(csv, ",{w}_seen_rad_s")?;
        }
        csv.push_str(",in_band,resonance,nearest_mode,mode_frequency_hz,mode_makeup\n");
        for d in &p.disturbances {
            write!(
                csv,
                "{},{},{},{},{},{}",
                gear_key(d.gear),
                d.speed_rpm,
                d.order,
                d.frequency_hz,
                d.sensor_frequency_hz,
                d.sensor_gain
            )?;
            for (_, a) in &d.amplitudes_rad_s {
                write!(csv, ",{a}")?;
            }
            let m = mode_of(d.gear, d.nearest_mode);
            writeln!(csv, ",{},{},{},{},\"{}\"", d.in_band, d.resonance, m.mode, m.frequency_hz, makeup_text(m))?;
        }
        outputs.stage(path, csv);
    }
    outputs.commit()?;
    if as_json {
        let mut modes = Map::new();
        for (g, ms) in &p.modes {
            modes.insert(
                gear_key(*g),
                Value::Array(ms.iter().filter(|m| m.frequency_hz < 1000.0).map(makeup_json).collect()),
            );
        }
        let out = json!({
            "vehicle": name,
            "engine": l.car.engine().spec().name,
            "options": {
                "band_hz": [lo, hi], "threshold_rad_s": s.threshold, "max_order": s.max_order,
                "sensor_sample_rate_hz": options.sensor.sample_rate_hz(), "sensor_teeth": options.sensor.teeth(),
                "speeds_rpm": [speeds[0], *speeds.last().expect("speeds")], "speed_count": speeds.len(),
                "gears": gears.iter().map(|g| gear_key(*g)).collect::<Vec<_>>(),
                "amplitude": "sensor-seen wheel-speed amplitude: steady-state amplitude × the sensor's averaging gain",
            },
            "modes": modes,
            "disturbances": p.disturbances.iter().map(|d| json!({
                "gear": d.gear, "speed_rpm": d.speed_rpm, "order": d.order,
                "frequency_hz": d.frequency_hz, "sensor_frequency_hz": d.sensor_frequency_hz, "sensor_gain": d.sensor_gain,
                "amplitude_rad_s": d.amplitudes_rad_s.iter().map(|(n, a)| (n.clone(), json!(a))).collect::<Map<_, _>>(),
                "in_band": d.in_band, "resonance": d.resonance,
                "mode": makeup_json(mode_of(d.gear, d.nearest_mode)),
            })).collect::<Vec<_>>(),
            "free_bands": p.free_bands.iter().map(|b| json!({"gear": b.gear, "from_rpm": b.from_rpm, "to_rpm": b.to_rpm})).collect::<Vec<_>>(),
        });
        return Ok(format!("{}\n", serde_json::to_string_pretty(&out)?));
    }
    let mut out = String::new();
    writeln!(
        out,
        "{name} + {}: {} speeds × {} gears; tyre band {lo}–{hi} Hz; threshold {} rad/s (sensor-seen); sensor {} teeth at {} Hz\n",
        l.car.engine().spec().name,
        speeds.len(),
        gears.len(),
        s.threshold,
        options.sensor.teeth(),
        options.sensor.sample_rate_hz()
    )?;
    for &g in &gears {
        let label = l.vehicle.short_gear_label(g);
        let here: Vec<_> = p.disturbances.iter().filter(|d| d.gear == g).collect();
        let in_band = here.iter().filter(|d| d.in_band).count();
        let bands: Vec<String> =
            p.free_bands.iter().filter(|b| b.gear == g).map(|b| format!("{:.0}–{:.0}", b.from_rpm, b.to_rpm)).collect();
        writeln!(out, "{label}: {} disturbances above threshold, {in_band} in the tyre band", here.len())?;
        writeln!(
            out,
            "  free speed bands [rpm]: {}",
            if bands.is_empty() { "none".to_owned() } else { bands.join(", ") }
        )?;
        let mut strongest: Vec<_> = here.iter().filter(|d| d.in_band).collect();
        strongest.sort_by(|a, b| b.max_amplitude_rad_s().total_cmp(&a.max_amplitude_rad_s()));
        for d in strongest.iter().take(5) {
            let m = mode_of(g, d.nearest_mode);
            writeln!(
                out,
                "  {:>6.0} rpm  order {:>4}  {:>6.1} Hz → seen {:>5.1} Hz  {:.2e} rad/s{}  near mode {} ({})",
                d.speed_rpm,
                d.order,
                d.frequency_hz,
                d.sensor_frequency_hz,
                d.max_amplitude_rad_s(),
                if d.resonance { "  RESONANCE" } else { "" },
                m.mode,
                makeup_text(m)
            )?;
        }
    }
    writeln!(out, "\nAll disturbances with their sources: --csv FILE or --json.")?;
    Ok(out)
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `wheelspeed report VEHICLE [--engine E] [--out DIR]`: one self-contained HTML file.
pub fn report(args: &CarArgs, sensor: &SensorArgs, out_dir: &Path) -> Result<String> {
    let l = load_car(args)?;
    let ring = sensor.ring()?;
    let car = &l.car;
    let t = l.vehicle.line.topology();
    let e = car.engine().spec();
    let gears = parse_gears(None, l.vehicle.line.gear_count())?;
    let nyquist = ring.sample_rate_hz() / 2.0;
    let mut html = String::new();
    writeln!(
        html,
        "<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>wheelspeed report: {0}</title>\
         <style>body{{font-family:sans-serif;max-width:1000px;margin:2em auto;color:#222}}table{{border-collapse:collapse;margin:1em 0}}\
         td,th{{border:1px solid #ccc;padding:3px 8px;font-size:13px;text-align:left}}th{{background:#eee}}svg{{max-width:100%;height:auto}}\
         .assumed{{color:#a40}}</style></head><body>",
        escape(&t.name)
    )?;
    writeln!(html, "<h1>Engine and driveline disturbances on the wheel speed: {}</h1>", escape(&t.name))?;
    writeln!(
        html,
        "<p>{}</p><p>Engine: <b>{}</b> — {} ({}, {} cylinders, firing order {:?}).</p>",
        escape(&t.description),
        escape(&e.name),
        escape(&e.description),
        e.fuel.name(),
        car.engine().cylinder_count(),
        car.engine().firing_order()
    )?;
    writeln!(
        html,
        "<p>Sensor: {} teeth, reported at {} Hz (Nyquist {nyquist} Hz). Generated by <code>wheelspeed report</code>; every number below is computed by the model.</p>",
        ring.teeth(),
        ring.sample_rate_hz()
    )?;

    writeln!(html, "<h2>Assumed parameters</h2><ul>")?;
    let mut assumed = Vec::new();
    for b in &t.bodies {
        if b.note.contains("assumed") {
            assumed.push(format!("body {} = {} kg m²: {}", b.name, b.inertia_kg_m2, b.note));
        }
    }
    for el in &t.elements {
        if el.note.contains("assumed") {
            assumed.push(format!("element {} = {} N m/rad: {}", el.name, el.stiffness_nm_per_rad, el.note));
        }
    }
    if let Some(gb) = &t.gearbox {
        assumed.push(format!("gear ratios {:?} on {}: {}", gb.ratios, gb.element, gb.source));
    }
    if let Some(fd) = &t.final_drive {
        assumed.push(format!("final drive {} on {:?}: {}", fd.ratio, fd.elements, fd.source));
    }
    let d = car.data();
    assumed.push(format!(
        "car data: rolling radius {} m, referred ratio {}, mass {} kg, c_w {}, A {} m², c_r {}, slip stiffness {} N: {}",
        d.rolling_radius_m, d.referred_ratio, d.mass_kg, d.drag_coefficient, d.frontal_area_m2, d.rolling_resistance, d.slip_stiffness_n, d.note
    ));
    for (k, v) in &e.sources {
        assumed.push(format!("engine {k}: {v}"));
    }
    for a in &assumed {
        let class = if a.contains("assumed") { " class=\"assumed\"" } else { "" };
        writeln!(html, "<li{class}>{}</li>", escape(a))?;
    }
    writeln!(html, "</ul>")?;

    writeln!(html, "<h2>Natural frequencies and what each mode is made of</h2>")?;
    for &g in &gears {
        let makeup = wheelspeed::mode_makeup(car, g).map_err(|e| anyhow!("{e}"))?;
        writeln!(
            html,
            "<h3>{}</h3><table><tr><th>mode</th><th>f [Hz]</th><th>strain energy (elements)</th><th>kinetic energy (bodies)</th></tr>",
            escape(&l.vehicle.gear_label(g))
        )?;
        for m in makeup.iter().filter(|m| m.frequency_hz < 2.5 * nyquist) {
            let part = |v: &[(String, f64)]| {
                v.iter().map(|(n, s)| format!("{n} {:.0} %", 100.0 * s)).collect::<Vec<_>>().join(", ")
            };
            writeln!(
                html,
                "<tr><td>{}</td><td>{:.2}</td><td>{}</td><td>{}</td></tr>",
                m.mode,
                m.frequency_hz,
                part(&m.springs),
                part(&m.bodies)
            )?;
        }
        writeln!(html, "</table>")?;
    }

    writeln!(html, "<h2>Campbell diagram</h2>")?;
    let c = car.campbell(&gears, 800.0, 5000.0, wheelspeed::DEFAULT_MAX_ORDER).map_err(|e| anyhow!("{e}"))?;
    html.push_str(&figures::campbell_svg(&format!("{} — natural frequencies and engine orders", t.name), &c, nyquist)?);

    let mid = gears[gears.len() / 2];
    writeln!(html, "<h2>Wheel-speed spectra ({}, preset load)</h2>", escape(&l.vehicle.short_gear_label(mid)))?;
    for rpm in [1500.0, 2500.0, 3500.0] {
        let ss = car.steady_state(mid, rpm, &l.load, SteadyOptions::default()).map_err(|e| anyhow!("{e}"))?;
        let series: Vec<figures::Curve> = ss
            .wheels
            .iter()
            .map(|w| (w.name.clone(), ss.frequencies_hz.iter().zip(w.amplitudes()).map(|(&f, a)| (f, a)).collect()))
            .collect();
        html.push_str(&figures::order_spectrum_svg(
            &format!("{rpm} rpm, mean torque {:.0} N m", ss.mean_torque_nm),
            &series,
            nyquist,
        )?);
    }

    writeln!(
        html,
        "<h2>Search pattern</h2><p>Sensor-seen amplitude of every engine order (0.5–12) per engine speed, at the frequency where the sensor shows it (aliased above {nyquist} Hz). Tyre band {}–{} Hz.</p>",
        wheelspeed::DEFAULT_TYRE_BAND_HZ.0,
        wheelspeed::DEFAULT_TYRE_BAND_HZ.1
    )?;
    let speeds: Vec<f64> = (0..=168).map(|i| 800.0 + 25.0 * i as f64).collect();
    let options = SearchOptions { threshold_rad_s: 0.0, sensor: ring.clone(), ..SearchOptions::default() };
    let p = search(car, &l.load, &gears, &speeds, &options)?;
    let bins: Vec<f64> = (0..=nyquist as usize).map(|f| f as f64).collect();
    for &g in &gears {
        let mut cells = vec![vec![None; bins.len()]; speeds.len()];
        for dist in p.disturbances.iter().filter(|x| x.gear == g) {
            let i = speeds.iter().position(|&r| r == dist.speed_rpm).expect("speed of the sweep");
            let j = (dist.sensor_frequency_hz.round() as usize).min(bins.len() - 1);
            let a = dist.max_amplitude_rad_s();
            let cell: &mut Option<f64> = &mut cells[i][j];
            *cell = Some(cell.map_or(a, |v: f64| v.max(a)));
        }
        html.push_str(&figures::heatmap_svg(
            &format!("{}: search pattern", l.vehicle.short_gear_label(g)),
            "engine speed [rpm]",
            "frequency in the sensor signal [Hz]",
            &speeds,
            &bins,
            &cells,
            "wheel-speed amplitude [rad/s]",
        )?);
    }
    let strict = SearchOptions { sensor: ring.clone(), ..SearchOptions::default() };
    let free = search(car, &l.load, &gears, &speeds, &strict)?;
    writeln!(
        html,
        "<h2>Free speed bands</h2><p>Engine speeds with no disturbance above {} rad/s (sensor-seen) inside the tyre band.</p><table><tr><th>gear</th><th>free bands [rpm]</th></tr>",
        wheelspeed::DEFAULT_THRESHOLD_RAD_S
    )?;
    for &g in &gears {
        let bands: Vec<String> = free
            .free_bands
            .iter()
            .filter(|b| b.gear == g)
            .map(|b| format!("{:.0}–{:.0}", b.from_rpm, b.to_rpm))
            .collect();
        writeln!(
            html,
            "<tr><td>{}</td><td>{}</td></tr>",
            escape(&l.vehicle.short_gear_label(g)),
            if bands.is_empty() { "none".into() } else { bands.join(", ") }
        )?;
    }
    writeln!(html, "</table></body></html>")?;

    let path = out_dir.join(format!("{}-report.html", t.name));
    let outputs = Outputs::new(None, None);
    outputs.stage(&path, html);
    outputs.commit()?;
    Ok(format!("wrote {}\n", path.display()))
}
