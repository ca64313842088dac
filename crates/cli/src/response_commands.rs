//! `wheelspeed spectrum`, `simulate` and `campbell`: the whole car.

use crate::engines;
use crate::output::Outputs;
use crate::vehicle::{self, Vehicle};
use anyhow::{Context, Result, anyhow, bail};
use engine::Load;
use serde_json::{Map, Value, json};
use spectral::{ToneRing, WelchOptions};
use std::fmt::Write;
use wheelspeed::{Car, SimulationOptions, SpeedProfile, Start, SteadyOptions};

/// Options naming the car.
pub struct CarArgs<'a> {
    pub vehicle: &'a str,
    pub engine: Option<&'a str>,
    pub gear: Option<usize>,
    pub load: Option<&'a str>,
    pub cylinders: Option<&'a str>,
    /// Whether the command works in one gear (then a gearbox needs `--gear`).
    pub require_gear: bool,
}

/// The sensor options.
pub struct SensorArgs {
    pub teeth: usize,
    pub sample_rate_hz: f64,
}

impl SensorArgs {
    pub fn ring(&self) -> Result<ToneRing> {
        ToneRing::new(self.teeth, self.sample_rate_hz).map_err(|e| anyhow!("--teeth/--sample-rate: {e}"))
    }
}

/// A car resolved from the command line.
pub struct Loaded {
    pub vehicle: Vehicle,
    pub car: Car,
    pub load: Load,
    pub engine_origin: String,
}

/// Resolves vehicle, engine (given or the vehicle's default), cylinder states and load.
pub fn load_car(args: &CarArgs) -> Result<Loaded> {
    let vehicle = vehicle::load(args.vehicle)?;
    let t = vehicle.line.topology();
    let engine_name = match (args.engine, &t.vehicle) {
        (Some(e), _) => e.to_owned(),
        (None, Some(v)) => v.engine.clone(),
        (None, None) => {
            let names: Vec<&str> = engines::ENGINE_PRESETS.iter().map(|(n, _)| *n).collect();
            bail!(
                "{}: this driveline names no default engine: pass --engine ENGINE (bundled: {})",
                vehicle.origin,
                names.join(", ")
            );
        }
    };
    let mut loaded = engines::load(&engine_name)?;
    if let Some(text) = args.cylinders {
        let states = engines::parse_cylinders(text, loaded.engine.cylinder_count())?;
        loaded.engine = loaded.engine.with_states(states).map_err(|e| anyhow!("{}: {e}", loaded.origin))?;
    }
    let car = Car::new(vehicle.line.clone(), loaded.engine).map_err(|e| anyhow!("{}: {e}", vehicle.origin))?;
    if args.require_gear || args.gear.is_some() {
        vehicle.assemble(args.gear)?; // the CLI's wording for gear errors
    }
    let load = match args.load {
        Some(text) if text.trim().eq_ignore_ascii_case("road") => car.road(),
        Some(text) => match engines::parse_load(text)? {
            // `road:RATIO` overrides the car's own ratio; plain `road` uses the gear's.
            Load::Road { overall_ratio, .. } => Load::Road { road: car.road_load(), overall_ratio },
            other => other,
        },
        None => Load::Preset,
    };
    Ok(Loaded { vehicle, car, load, engine_origin: loaded.origin })
}

fn wheel_filter(car: &Car, wheels: Option<&str>) -> Result<Vec<String>> {
    let all: Vec<String> = car.wheels().iter().map(|(n, _)| n.clone()).collect();
    match wheels {
        None => Ok(all),
        Some(list) => list
            .split(',')
            .map(|w| {
                let w = w.trim().to_owned();
                if all.contains(&w) {
                    Ok(w)
                } else {
                    Err(anyhow!("--wheels: no wheel `{w}`; this car has {}", all.join(", ")))
                }
            })
            .collect(),
    }
}

fn engine_failure(origin: &str) -> impl Fn(wheelspeed::Error) -> anyhow::Error + '_ {
    move |e| anyhow!("{origin}: {e}")
}

/// Options of `spectrum`.
#[derive(Clone, Copy)]
pub struct SpectrumArgs<'a> {
    pub rpm: f64,
    pub wheels: Option<&'a str>,
    pub max_order: f64,
    pub slip_damping: bool,
}

/// A wheel's name and its samples.
type Series = (String, Vec<f64>);

/// `wheelspeed spectrum VEHICLE --rpm R [--gear G] …`
pub fn spectrum(
    args: &CarArgs,
    spec: &SpectrumArgs,
    sensor: &SensorArgs,
    as_json: bool,
    outputs: &Outputs,
) -> Result<String> {
    let SpectrumArgs { rpm, wheels, max_order, slip_damping } = *spec;
    let rpm = engines::speed(rpm)?;
    let l = load_car(args)?;
    let ring = sensor.ring()?;
    let wheels = wheel_filter(&l.car, wheels)?;
    let options = SteadyOptions { max_order, tyre_slip_damping: slip_damping };
    let ss = l.car.steady_state(args.gear, rpm, &l.load, options).map_err(engine_failure(&l.vehicle.origin))?;
    let engine = l.car.engine_at(&l.load, args.gear, rpm).map_err(engine_failure(&l.engine_origin))?;
    let op = engine.spec().operating_point;
    let chosen: Vec<&wheelspeed::WheelState> = wheels.iter().map(|w| ss.wheel(w).expect("filtered")).collect();
    let title = format!(
        "{} + {} — {rpm} rpm, {}, mean torque {:.1} N m",
        l.vehicle.line.topology().name,
        engine.spec().name,
        l.vehicle.short_gear_label(args.gear),
        ss.mean_torque_nm
    );
    if let Some(path) = &outputs.csv {
        let mut csv = String::from("order,frequency_hz,sensor_frequency_hz,sensor_gain");
        for w in &chosen {
            write!(csv, ",{}_amplitude_rad_s", w.name)?;
        }
        csv.push('\n');
        for (k, &order) in ss.orders.iter().enumerate() {
            let f = ss.frequencies_hz[k];
            write!(
                csv,
                "{order},{f},{},{}",
                spectral::alias_frequency_hz(f, ring.sample_rate_hz()),
                ring.averaging_gain(f)
            )?;
            for w in &chosen {
                write!(csv, ",{}", w.speed[k].norm())?;
            }
            csv.push('\n');
        }
        outputs.stage(path, csv);
    }
    if let Some(path) = &outputs.svg {
        let series: Vec<figures::Curve> = chosen
            .iter()
            .map(|w| (w.name.clone(), ss.frequencies_hz.iter().zip(w.amplitudes()).map(|(&f, a)| (f, a)).collect()))
            .collect();
        outputs.stage(path, figures::order_spectrum_svg(&title, &series, ring.sample_rate_hz() / 2.0)?);
    }
    outputs.commit()?;
    if as_json {
        let mut per_wheel = Map::new();
        let mut means = Map::new();
        for w in &chosen {
            let list: Vec<Value> = ss
                .orders
                .iter()
                .enumerate()
                .map(|(k, &order)| {
                    let f = ss.frequencies_hz[k];
                    json!({
                        "order": order,
                        "frequency_hz": f,
                        "amplitude_rad_s": w.speed[k].norm(),
                        "phase_deg": w.speed[k].arg().to_degrees(),
                        "sensor_frequency_hz": spectral::alias_frequency_hz(f, ring.sample_rate_hz()),
                        "sensor_gain": ring.averaging_gain(f),
                    })
                })
                .collect();
            per_wheel.insert(w.name.clone(), Value::Array(list));
            means.insert(
                w.name.clone(),
                json!({"mean_speed_rad_s": w.mean_speed_rad_s, "mean_torque_nm": w.mean_torque_nm, "static_twist_rad": w.static_angle_rad}),
            );
        }
        let out = json!({
            "vehicle": l.vehicle.line.topology().name,
            "engine": engine.spec().name,
            "speed_rpm": rpm,
            "gear": args.gear,
            "gear_description": l.vehicle.gear_label(args.gear),
            "load": {"intake_pressure_pa": op.intake_pressure_pa, "lambda": op.lambda},
            "mean_torque_nm": ss.mean_torque_nm,
            "tyre_slip_damping": slip_damping,
            "sensor": {"teeth": ring.teeth(), "sample_rate_hz": ring.sample_rate_hz()},
            "wheels": per_wheel,
            "wheel_means": means,
            "convention": "amplitude of the real wheel's speed deviation per engine order (steady state, linear model); sensor_frequency_hz is where the order shows after sampling at sample_rate_hz, sensor_gain the ideal one-interval averaging",
        });
        return Ok(format!("{}\n", serde_json::to_string_pretty(&out)?));
    }
    let mut out = String::new();
    writeln!(out, "{title}")?;
    writeln!(
        out,
        "load: p_im {:.3} bar, λ {:.3}; sensor {} teeth at {} Hz\n",
        units::pa_to_bar(op.intake_pressure_pa),
        op.lambda,
        ring.teeth(),
        ring.sample_rate_hz()
    )?;
    write!(out, "{:>6}  {:>9}  {:>9}", "order", "f [Hz]", "seen [Hz]")?;
    for w in &chosen {
        write!(out, "  {:>14}", format!("{} [rad/s]", short(&w.name)))?;
    }
    out.push('\n');
    for (k, &order) in ss.orders.iter().enumerate() {
        let f = ss.frequencies_hz[k];
        write!(out, "{order:>6.1}  {f:>9.2}  {:>9.2}", spectral::alias_frequency_hz(f, ring.sample_rate_hz()))?;
        for w in &chosen {
            write!(out, "  {:>14.3e}", w.speed[k].norm())?;
        }
        out.push('\n');
    }
    writeln!(
        out,
        "\n'seen' is where the order appears in the {} Hz sensor signal (aliased above {} Hz).",
        ring.sample_rate_hz(),
        ring.sample_rate_hz() / 2.0
    )?;
    for w in &chosen {
        writeln!(
            out,
            "{}: mean speed {:.2} rad/s, mean torque {}",
            w.name,
            w.mean_speed_rad_s,
            w.mean_torque_nm.map_or("—".to_owned(), |t| format!("{t:.1} N m"))
        )?;
    }
    Ok(out)
}

fn short(name: &str) -> String {
    name.split('_').map(|p| p.chars().next().unwrap_or('?').to_ascii_uppercase()).collect()
}

/// Parses `R1:R2:SECONDS`.
pub fn parse_ramp(text: &str) -> Result<(f64, f64, f64)> {
    let parts: Vec<&str> = text.split(':').collect();
    let bad = || anyhow!("--ramp `{text}`: use FROM_RPM:TO_RPM:SECONDS, e.g. 1000:3000:10");
    if parts.len() != 3 {
        return Err(bad());
    }
    let v: Vec<f64> = parts.iter().map(|p| p.trim().parse::<f64>().map_err(|_| bad())).collect::<Result<_>>()?;
    Ok((v[0], v[1], v[2]))
}

/// Parses `R1:R2`.
pub fn parse_range(text: &str) -> Result<(f64, f64)> {
    let bad = || anyhow!("--rpm `{text}`: use FROM:TO, e.g. 800:5000");
    let (a, b) = text.split_once(':').ok_or_else(bad)?;
    Ok((a.trim().parse().map_err(|_| bad())?, b.trim().parse().map_err(|_| bad())?))
}

/// Options of `simulate`.
pub struct SimulateArgs<'a> {
    pub rpm: Option<f64>,
    pub ramp: Option<&'a str>,
    pub duration_s: f64,
    pub step_s: f64,
    pub start: &'a str,
    pub sensor: bool,
    pub psd: bool,
    pub segment_s: f64,
}

/// `wheelspeed simulate VEHICLE (--rpm R | --ramp A:B:S) --duration S …`
pub fn simulate(
    args: &CarArgs,
    sim: &SimulateArgs,
    sensor: &SensorArgs,
    as_json: bool,
    outputs: &Outputs,
) -> Result<String> {
    let profile = match (sim.rpm, sim.ramp) {
        (Some(r), None) => SpeedProfile::constant(engines::speed(r)?)?,
        (None, Some(text)) => {
            let (a, b, s) = parse_ramp(text)?;
            SpeedProfile::ramp(engines::speed(a)?, engines::speed(b)?, s).map_err(|e| anyhow!("--ramp: {e}"))?
        }
        _ => bail!("give exactly one of --rpm R or --ramp FROM:TO:SECONDS"),
    };
    let start = match sim.start {
        "rest" => Start::Rest,
        "static" => Start::Static,
        "steady" => Start::SteadyState,
        other => bail!("--start `{other}`: use rest, static or steady"),
    };
    if !(sim.duration_s.is_finite() && sim.duration_s > 0.0 && sim.duration_s <= 600.0) {
        bail!("--duration {}: give a duration in seconds, above 0 and at most 600", sim.duration_s);
    }
    let l = load_car(args)?;
    let ring = sensor.ring()?;
    let options =
        SimulationOptions { step_s: sim.step_s, duration_s: sim.duration_s, start, ..SimulationOptions::default() };
    let bar = indicatif::ProgressBar::new(100);
    bar.set_style(
        indicatif::ProgressStyle::with_template("simulating {bar:40} {percent:>3}% {elapsed}/{duration}")
            .expect("valid template"),
    );
    let result = l.car.simulate(args.gear, &profile, &l.load, &options, &mut |f| bar.set_position((100.0 * f) as u64));
    bar.finish_and_clear();
    let result = result.map_err(engine_failure(&l.vehicle.origin))?;
    if result.times_s.len() < 2 {
        bail!("--duration {} s records fewer than two samples: simulate for longer", sim.duration_s);
    }
    // The series the user asked for: sensor reports, or the integration output.
    let (rate, times, series): (f64, Vec<f64>, Vec<Series>) = if sim.sensor {
        let measured = result.sensor(&ring).map_err(engine_failure(&l.vehicle.origin))?;
        let times = measured[0].1.iter().map(|s| s.time_s).collect();
        let series = measured.into_iter().map(|(n, s)| (n, s.iter().map(|x| x.speed_rad_s).collect())).collect();
        (ring.sample_rate_hz(), times, series)
    } else {
        let rate = 1.0 / (result.times_s[1] - result.times_s[0]);
        (rate, result.times_s.clone(), result.wheels.iter().map(|w| (w.name.clone(), w.speed_rad_s.clone())).collect())
    };
    let len = series.iter().map(|s| s.1.len()).min().unwrap_or(0).min(times.len());
    let psd = if sim.psd {
        let segment = ((sim.segment_s * rate).round() as usize).clamp(8, len.max(8));
        // Linear detrend per segment, as MATLAB's detrend before psd (thesis §6.1.1): a run-up's
        // rising mean speed would otherwise leak into the lowest bins.
        let opts = WelchOptions {
            sample_rate_hz: rate,
            segment_len: segment,
            overlap: segment / 2,
            detrend: spectral::Detrend::Linear,
            ..WelchOptions::default()
        };
        Some(
            series
                .iter()
                .map(|(n, x)| {
                    Ok((n.clone(), spectral::welch(&x[..len], &opts).with_context(|| format!("PSD of {n}"))?))
                })
                .collect::<Result<Vec<_>>>()?,
        )
    } else {
        None
    };
    let title = format!(
        "{} + {} — {}, {}",
        l.vehicle.line.topology().name,
        l.car.engine().spec().name,
        match sim.ramp {
            Some(r) => format!("run-up {r}"),
            None => format!("{} rpm", sim.rpm.unwrap_or_default()),
        },
        l.vehicle.short_gear_label(args.gear)
    );
    if let Some(path) = &outputs.csv {
        let mut csv = String::from("time_s,engine_rpm");
        for (n, _) in &series {
            write!(csv, ",{n}_speed_rad_s")?;
        }
        csv.push('\n');
        for i in 0..len {
            let t = times[i];
            write!(csv, "{t},{}", profile.rpm_at(t))?;
            for (_, x) in &series {
                write!(csv, ",{}", x[i])?;
            }
            csv.push('\n');
        }
        outputs.stage(path, csv);
    }
    if let Some(path) = &outputs.svg {
        // The deviation from the mean rotation is what matters; plot the speed with its
        // linear trend removed (the mean is in the text output).
        let lines: Vec<figures::Curve> = series
            .iter()
            .map(|(n, x)| {
                let d = spectral::detrend(&x[..len], spectral::Detrend::Linear);
                (n.clone(), times[..len].iter().copied().zip(d).collect())
            })
            .collect();
        let spectra: Option<Vec<figures::Curve>> = psd.as_ref().map(|p| {
            p.iter()
                .map(|(n, s)| {
                    (n.clone(), s.frequencies_hz.iter().copied().zip(s.values.iter().copied()).skip(1).collect())
                })
                .collect()
        });
        let caption = psd.as_ref().map(|p| p[0].1.options.describe());
        outputs.stage(path, figures::time_series_svg(&title, &lines, spectra.as_deref(), caption.as_deref())?);
    }
    outputs.commit()?;

    let source = if sim.sensor {
        format!("tone-ring sensor: {} teeth, reported at {} Hz", ring.teeth(), ring.sample_rate_hz())
    } else {
        format!("integration output at {rate} Hz (step {} s)", result.step_s)
    };
    if as_json {
        let mut w = Map::new();
        for (n, x) in &series {
            let mean = x[..len].iter().sum::<f64>() / len.max(1) as f64;
            let (min, max) =
                x[..len].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            let mut entry = json!({"mean_rad_s": mean, "min_rad_s": min, "max_rad_s": max});
            if let Some(p) = &psd {
                let s = &p.iter().find(|(m, _)| m == n).expect("same wheels").1;
                let peaks = spectral::find_peaks(&s.frequencies_hz, &s.values, 0.0, 5);
                entry["psd_peaks"] = Value::Array(
                    peaks.iter().map(|p| json!({"frequency_hz": p.frequency_hz, "density": p.value})).collect(),
                );
            }
            w.insert(n.clone(), entry);
        }
        let out = json!({
            "vehicle": l.vehicle.line.topology().name,
            "engine": l.car.engine().spec().name,
            "gear": args.gear,
            "duration_s": sim.duration_s,
            "steps": result.steps,
            "samples": len,
            "source": source,
            "psd": psd.as_ref().map(|p| p[0].1.options.describe()),
            "wheels": w,
        });
        return Ok(format!("{}\n", serde_json::to_string_pretty(&out)?));
    }
    let mut out = String::new();
    writeln!(out, "{title}")?;
    writeln!(out, "{} steps; {len} samples from the {source}", result.steps)?;
    for (n, x) in &series {
        let mean = x[..len].iter().sum::<f64>() / len.max(1) as f64;
        let (min, max) = x[..len].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        writeln!(out, "  {n:<12} mean {mean:9.3} rad/s, range {min:9.3} … {max:9.3}")?;
    }
    if let Some(p) = &psd {
        writeln!(out, "\n{}", p[0].1.options.describe())?;
        for (n, s) in p {
            let peaks = spectral::find_peaks(&s.frequencies_hz[1..], &s.values[1..], 0.0, 3);
            let list: Vec<String> =
                peaks.iter().map(|p| format!("{:.2} Hz ({:.2e})", p.frequency_hz, p.value)).collect();
            writeln!(out, "  {n:<12} peaks: {}", list.join(", "))?;
        }
    }
    Ok(out)
}

/// `wheelspeed campbell VEHICLE --rpm A:B [--gear G] [--orders MAX] …`
pub fn campbell(
    vehicle_arg: &str,
    rpm: &str,
    gear: Option<usize>,
    max_order: f64,
    sensor: &SensorArgs,
    as_json: bool,
    outputs: &Outputs,
) -> Result<String> {
    let (lo, hi) = parse_range(rpm)?;
    let v = vehicle::load(vehicle_arg)?;
    let ring = sensor.ring()?;
    let gears: Vec<Option<usize>> = match gear {
        Some(g) => {
            v.assemble(Some(g))?;
            vec![Some(g)]
        }
        None if v.line.gear_count() > 0 => (1..=v.line.gear_count()).map(Some).collect(),
        None => vec![None],
    };
    // Any engine with the right cylinder count will do: Campbell needs only the driveline.
    let cylinders = v.line.topology().excitations.iter().filter(|p| p.name.starts_with("cylinder_")).count().max(1);
    let mut spec = engine::samples::a4_2_0_tdi();
    spec.cylinders = cylinders;
    let car = Car::new(v.line.clone(), engine::Engine::new(spec)?).map_err(|e| anyhow!("{}: {e}", v.origin))?;
    let c = car.campbell(&gears, lo, hi, max_order).map_err(|e| anyhow!("{}: {e}", v.origin))?;
    let nyquist = ring.sample_rate_hz() / 2.0;
    let title = format!("{} — Campbell diagram, engine orders 0.5…{max_order}", v.line.topology().name);
    if let Some(path) = &outputs.svg {
        outputs.stage(path, figures::campbell_svg(&title, &c, nyquist)?);
    }
    outputs.commit()?;
    if as_json {
        let out = json!({
            "vehicle": v.line.topology().name,
            "speed_range_rpm": [lo, hi],
            "max_order": max_order,
            "sensor_nyquist_hz": nyquist,
            "gears": c.gears.iter().map(|g| json!({
                "gear": g.gear,
                "gear_description": v.gear_label(g.gear),
                "frequencies_hz": g.frequencies_hz,
                "dominant_springs": g.dominant_springs,
            })).collect::<Vec<_>>(),
            "crossings": c.crossings.iter().map(|x| json!({
                "gear": x.gear, "mode": x.mode, "frequency_hz": x.frequency_hz, "order": x.order,
                "speed_rpm": x.speed_rpm, "dominant_spring": x.dominant_spring,
            })).collect::<Vec<_>>(),
        });
        return Ok(format!("{}\n", serde_json::to_string_pretty(&out)?));
    }
    let mut out = String::new();
    writeln!(out, "{title}; {lo}…{hi} rpm; sensor Nyquist {nyquist} Hz\n")?;
    for g in &c.gears {
        let list: Vec<String> = g.frequencies_hz.iter().map(|f| format!("{f:.2}")).collect();
        writeln!(out, "{}: {} Hz", v.gear_label(g.gear), list.join(", "))?;
    }
    writeln!(out, "\n{:>5}  {:>4}  {:>9}  {:>6}  {:>8}  where", "gear", "mode", "f [Hz]", "order", "rpm")?;
    for x in &c.crossings {
        writeln!(
            out,
            "{:>5}  {:>4}  {:>9.2}  {:>6.1}  {:>8.0}  {}{}",
            x.gear.map_or("—".into(), |g| g.to_string()),
            x.mode,
            x.frequency_hz,
            x.order,
            x.speed_rpm,
            x.dominant_spring,
            if x.frequency_hz > nyquist { "  (above the sensor's Nyquist: aliased)" } else { "" }
        )?;
    }
    Ok(out)
}
