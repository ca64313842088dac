//! The extension module `wheelspeed._core`: the facade's drivelines, engines and cars for
//! Python. Every computation returns a `dict` of numpy arrays (no per-point Python objects)
//! that the pure-Python package (`python/wheelspeed`) wraps in its result classes; every
//! computation runs with the GIL released; every refusal of the model is a
//! `wheelspeed.WheelspeedError` (a `ValueError`) carrying the Rust message.
//!
//! Drivelines, engines and cars pickle as their RON text (serde underneath), so they travel
//! to worker processes as exactly the model they were.

use driveline::Driveline;
use engine::{Engine, Load};
use numpy::ndarray::{Array2, Array3, Array4};
use numpy::{Complex64, IntoPyArray};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple, PyType};
use spectral::ToneRing;
use wheelspeed::{SearchOptions, SimulationOptions, SourceKind, SpeedProfile, Start, SteadyOptions};

create_exception!(
    _core,
    WheelspeedError,
    PyValueError,
    "Input the model refuses or a computation that failed; the message is the Rust error's."
);

/// The Rust error with its causes, as a `WheelspeedError`.
fn error(e: impl std::error::Error) -> PyErr {
    let mut message = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        message.push_str(": ");
        message.push_str(&s.to_string());
        source = s.source();
    }
    WheelspeedError::new_err(message)
}

fn refuse(message: String) -> PyErr {
    WheelspeedError::new_err(message)
}

/// A RON parse error with its place, `origin:line:column: message`.
fn ron_error_driveline(origin: &str, e: driveline::Error) -> PyErr {
    match e {
        driveline::Error::Ron { line, column, message } => refuse(format!("{origin}:{line}:{column}: {message}")),
        other => refuse(format!("{origin}: {other}")),
    }
}

fn ron_error_engine(origin: &str, e: engine::Error) -> PyErr {
    match e {
        engine::Error::Ron { line, column, message } => refuse(format!("{origin}:{line}:{column}: {message}")),
        other => refuse(format!("{origin}: {other}")),
    }
}

/// A torsional driveline: bodies, springs, dampers, gears, tyres.
#[pyclass(module = "wheelspeed._core", name = "Driveline", frozen)]
#[derive(Clone)]
struct PyDriveline {
    inner: Driveline,
}

#[pymethods]
impl PyDriveline {
    /// The bundled vehicle preset `name` (see `Driveline.presets()`).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        let presets = driveline::samples::presets();
        let names: Vec<String> = presets.iter().map(|(t, _)| t.name.clone()).collect();
        let topology = presets.into_iter().map(|(t, _)| t).find(|t| t.name == name).ok_or_else(|| {
            refuse(format!("`{name}` is not a bundled vehicle preset: choose one of {}", names.join(", ")))
        })?;
        Ok(Self { inner: Driveline::new(topology).map_err(|e| refuse(format!("preset `{name}`: {e}")))? })
    }

    /// The bundled vehicle presets' names.
    #[staticmethod]
    fn presets() -> Vec<String> {
        driveline::samples::presets().into_iter().map(|(t, _)| t.name).collect()
    }

    /// A driveline from the text of a vehicle RON file (the CLI's VEHICLE files); errors
    /// name the line and column.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<ron>"))]
    fn from_ron(text: &str, origin: &str) -> PyResult<Self> {
        Ok(Self { inner: Driveline::from_ron_str(text).map_err(|e| ron_error_driveline(origin, e))? })
    }

    /// The driveline as RON text: `Driveline.from_ron(d.to_ron())` is the same driveline.
    fn to_ron(&self) -> String {
        driveline::topology_to_ron_string(self.inner.topology())
    }

    /// The vehicle's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.topology().name.clone()
    }

    /// Gears of the gearbox (0: no gearbox; pass `gear=None` then).
    #[getter]
    fn gear_count(&self) -> usize {
        self.inner.gear_count()
    }

    /// The bodies' names, in model order.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.inner.topology().bodies.iter().map(|b| b.name.clone()).collect()
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((slf.get_type().getattr("from_ron")?, (slf.get().to_ron(),)))
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner.topology() == other.inner.topology()
    }

    fn __repr__(&self) -> String {
        let t = self.inner.topology();
        format!("Driveline({:?}: {} bodies, {} gears)", t.name, t.bodies.len(), self.inner.gear_count())
    }
}

/// A reciprocating engine: geometry, thermodynamics, firing order, operating point.
#[pyclass(module = "wheelspeed._core", name = "Engine", frozen)]
#[derive(Clone)]
struct PyEngine {
    inner: Engine,
}

#[pymethods]
impl PyEngine {
    /// The bundled engine preset `name` (see `Engine.presets()`).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        engine_preset(name).map(|inner| Self { inner })
    }

    /// The bundled engine presets' names.
    #[staticmethod]
    fn presets() -> Vec<String> {
        engine::samples::presets().into_iter().map(|s| s.name).collect()
    }

    /// An engine from the text of an engine RON file; errors name the line and column.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<ron>"))]
    fn from_ron(text: &str, origin: &str) -> PyResult<Self> {
        Ok(Self { inner: Engine::from_ron_str(text).map_err(|e| ron_error_engine(origin, e))? })
    }

    /// The engine as RON text: `Engine.from_ron(e.to_ron())` is the same engine.
    fn to_ron(&self) -> String {
        engine::spec_to_ron_string(self.inner.spec())
    }

    /// The engine's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.spec().name.clone()
    }

    /// Number of cylinders.
    #[getter]
    fn cylinders(&self) -> usize {
        self.inner.cylinder_count()
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        Ok((slf.get_type().getattr("from_ron")?, (slf.get().to_ron(),)))
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner.spec() == other.inner.spec()
    }

    fn __repr__(&self) -> String {
        format!("Engine({:?}: {} cylinders)", self.inner.spec().name, self.inner.cylinder_count())
    }
}

fn engine_preset(name: &str) -> PyResult<Engine> {
    let specs = engine::samples::presets();
    let names: Vec<String> = specs.iter().map(|s| s.name.clone()).collect();
    let spec = specs.into_iter().find(|s| s.name == name).ok_or_else(|| {
        refuse(format!("`{name}` is not a bundled engine preset: choose one of {}", names.join(", ")))
    })?;
    Engine::new(spec).map_err(|e| refuse(format!("engine preset `{name}`: {e}")))
}

/// A whole car: a driveline driven by an engine (the facade's `wheelspeed::Car`). The
/// Python package's `wheelspeed.Car` derives from it and wraps the results.
#[pyclass(module = "wheelspeed._core", name = "CarCore", frozen, subclass)]
struct PyCar {
    car: wheelspeed::Car,
    driveline: PyDriveline,
    engine: PyEngine,
}

/// The engine's load from a Python value: `None` (the engine's preset operating point), a
/// number (a mean engine torque \[N m\]), `"road"` (the road load at each speed and gear) or a
/// one-key dict `{"mean_torque_nm" | "intake_pressure_pa" | "lambda": value}`.
fn load_of(car: &wheelspeed::Car, load: Option<&Bound<'_, PyAny>>) -> PyResult<Load> {
    let bad = |what: String| {
        refuse(format!(
            "load={what}: give None (the engine's preset point), a mean torque in N m, \"road\", or a dict \
             {{\"mean_torque_nm\" | \"intake_pressure_pa\" | \"lambda\": value}}"
        ))
    };
    let Some(load) = load.filter(|l| !l.is_none()) else { return Ok(Load::Preset) };
    if let Ok(s) = load.extract::<String>() {
        return match s.as_str() {
            "road" => Ok(car.road()),
            "preset" => Ok(Load::Preset),
            _ => Err(bad(format!("{s:?}"))),
        };
    }
    if let Ok(t) = load.extract::<f64>() {
        return Ok(Load::MeanTorque(t));
    }
    if let Ok(d) = load.cast::<PyDict>() {
        if d.len() == 1 {
            let (key, value) = d.iter().next().expect("one item");
            let key: String = key.extract().map_err(|_| bad(format!("{d}")))?;
            let value: f64 = value.extract().map_err(|_| bad(format!("{d}")))?;
            return match key.as_str() {
                "mean_torque_nm" => Ok(Load::MeanTorque(value)),
                "intake_pressure_pa" => Ok(Load::IntakePressure(value)),
                "lambda" => Ok(Load::Lambda(value)),
                _ => Err(bad(format!("{d}"))),
            };
        }
    }
    Err(bad(load.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".to_owned())))
}

/// Every gear of the driveline (`[None]` without a gearbox), as the CLI's default.
fn all_gears(line: &Driveline) -> Vec<Option<usize>> {
    match line.gear_count() {
        0 => vec![None],
        n => (1..=n).map(Some).collect(),
    }
}

fn c(z: linalg::c64) -> Complex64 {
    Complex64::new(z.re, z.im)
}

/// A numpy array from rows of equal length (the caller guarantees the shape).
fn matrix(rows: usize, columns: usize, values: Vec<f64>) -> Array2<f64> {
    Array2::from_shape_vec((rows, columns), values).expect("rows × columns values")
}

fn steady_options(max_order: f64, tyre_slip_damping: bool) -> SteadyOptions {
    SteadyOptions { max_order, tyre_slip_damping, ..SteadyOptions::default() }
}

#[pymethods]
impl PyCar {
    #[new]
    #[pyo3(signature = (driveline, engine = None))]
    fn new(driveline: &PyDriveline, engine: Option<&PyEngine>) -> PyResult<Self> {
        let engine = match engine {
            Some(e) => e.clone(),
            None => {
                let t = driveline.inner.topology();
                let name = t.vehicle.as_ref().map(|v| v.engine.clone()).ok_or_else(|| {
                    refuse(format!(
                        "{}: this driveline names no default engine: pass engine=Engine.preset(…) (bundled: {})",
                        t.name,
                        PyEngine::presets().join(", ")
                    ))
                })?;
                PyEngine { inner: engine_preset(&name)? }
            }
        };
        let car = wheelspeed::Car::new(driveline.inner.clone(), engine.inner.clone()).map_err(error)?;
        Ok(Self { car, driveline: driveline.clone(), engine })
    }

    /// The car of the bundled vehicle preset `name` with the vehicle's default engine.
    #[classmethod]
    fn preset<'py>(cls: &Bound<'py, PyType>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let line = Bound::new(cls.py(), PyDriveline::preset(name)?)?;
        cls.call1((line,))
    }

    /// The driveline.
    #[getter]
    fn driveline(&self) -> PyDriveline {
        self.driveline.clone()
    }

    /// The engine.
    #[getter]
    fn engine(&self) -> PyEngine {
        self.engine.clone()
    }

    /// The observed wheels' names, in the order of every result's wheel axis.
    #[getter]
    fn wheels(&self) -> Vec<String> {
        self.car.wheels().iter().map(|(n, _)| n.clone()).collect()
    }

    /// Every gear (`[None]` without a gearbox).
    #[getter]
    fn gears(&self) -> Vec<Option<usize>> {
        all_gears(self.car.driveline())
    }

    #[pyo3(signature = (gear, count = None, max_frequency_hz = None))]
    fn _modes<'py>(
        &self,
        py: Python<'py>,
        gear: Option<usize>,
        count: Option<usize>,
        max_frequency_hz: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let selection = match (count, max_frequency_hz) {
            (Some(_), Some(_)) => return Err(refuse("give count or max_frequency_hz, not both".to_owned())),
            (Some(k), None) => modal::ModeSelection::Lowest(k),
            (None, Some(f)) => modal::ModeSelection::BelowHz(f),
            (None, None) => modal::ModeSelection::All,
        };
        let line = self.car.driveline();
        let modes = py.detach(|| {
            let asm = line.assemble(gear).map_err(|e| e.to_string())?;
            modal::Modes::selected(&asm, selection).map_err(|e| e.to_string())
        });
        let modes = modes.map_err(refuse)?;
        let (n, m) = (modes.body_names().len(), modes.len());
        let shapes = modes.shapes();
        let d = PyDict::new(py);
        d.set_item("gear", gear)?;
        d.set_item("frequencies_hz", modes.frequencies_hz().into_pyarray(py))?;
        let damped: Vec<_> = (0..m).map(|i| modes.damped(i)).collect();
        d.set_item(
            "damped_frequencies_hz",
            damped.iter().map(|x| x.frequency_hz).collect::<Vec<_>>().into_pyarray(py),
        )?;
        // A rigid-body mode's damping ratio is undefined: NaN there (the docs say so).
        let zeta: Vec<f64> = damped.iter().map(|x| x.damping_ratio.unwrap_or(f64::NAN)).collect();
        d.set_item("damping_ratios", zeta.into_pyarray(py))?;
        d.set_item("eigenvalues", damped.iter().map(|x| c(x.eigenvalue)).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item(
            "relative_accuracy",
            (0..m).map(|i| modes.relative_accuracy(i)).collect::<Vec<_>>().into_pyarray(py),
        )?;
        let shape_values = (0..n).flat_map(|b| (0..m).map(move |i| shapes[(b, i)])).collect();
        d.set_item("shapes", matrix(n, m, shape_values).into_pyarray(py))?;
        d.set_item("body_names", modes.body_names().to_vec())?;
        d.set_item("spring_names", modes.spring_names().to_vec())?;
        let s = modes.spring_names().len();
        let kinetic = (0..m).flat_map(|i| modes.kinetic_energy_shares(i)).collect();
        d.set_item("kinetic_energy_shares", matrix(m, n, kinetic).into_pyarray(py))?;
        let strain = (0..m).flat_map(|i| modes.strain_energy_shares(i)).collect();
        d.set_item("strain_energy_shares", matrix(m, s, strain).into_pyarray(py))?;
        // The modal crate's choice (ties to `DOMINANT_TIE_RELATIVE`: the first listed), as the CLI shows.
        d.set_item("dominant_bodies", (0..m).map(|i| modes.dominant_body(i).0).collect::<Vec<_>>())?;
        d.set_item("dominant_springs", (0..m).map(|i| modes.dominant_spring(i).map(|x| x.0)).collect::<Vec<_>>())?;
        Ok(d)
    }

    #[pyo3(signature = (gear, rpm, load = None, max_order = wheelspeed::DEFAULT_MAX_ORDER, tyre_slip_damping = false))]
    fn _steady_state<'py>(
        &self,
        py: Python<'py>,
        gear: Option<usize>,
        rpm: f64,
        load: Option<&Bound<'py, PyAny>>,
        max_order: f64,
        tyre_slip_damping: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let load = load_of(&self.car, load)?;
        let options = steady_options(max_order, tyre_slip_damping);
        let ss = py.detach(|| self.car.steady_state(gear, rpm, &load, options)).map_err(error)?;
        let sweep = sweep_dict(py, &[gear], &[rpm], &[ss])?;
        Ok(sweep)
    }

    #[pyo3(signature = (gear, rpm, load = None, max_order = wheelspeed::DEFAULT_MAX_ORDER))]
    fn _cylinder_torques<'py>(
        &self,
        py: Python<'py>,
        gear: Option<usize>,
        rpm: f64,
        load: Option<&Bound<'py, PyAny>>,
        max_order: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        let load = load_of(&self.car, load)?;
        if !(rpm.is_finite() && rpm > 0.0) {
            return Err(refuse(format!("rpm={rpm}: give a positive engine speed")));
        }
        let harmonics = py
            .detach(|| {
                let engine = self.car.engine_at(&load, gear, rpm)?;
                Ok::<_, wheelspeed::Error>(
                    engine.torque_harmonics(&crank::CycleGrid::new(wheelspeed::HARMONIC_GRID_SAMPLES)),
                )
            })
            .map_err(error)?;
        let omega = units::rpm_to_rad_per_s(rpm);
        let half_orders = ((2.0 * max_order).floor() as usize).min(harmonics.max_half_order());
        let cylinders = harmonics.cylinder_count();
        let values = (1..=cylinders)
            .flat_map(|cyl| (1..=half_orders).map(move |h| (cyl, h)))
            .map(|(cyl, h)| c(harmonics.cylinder(cyl, h, omega)))
            .collect();
        let d = PyDict::new(py);
        d.set_item("orders", (1..=half_orders).map(|h| h as f64 / 2.0).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item(
            "torque_nm",
            Array2::from_shape_vec((cylinders, half_orders), values).expect("cylinder × order").into_pyarray(py),
        )?;
        d.set_item("mean_torque_nm", harmonics.mean_torque_nm())?;
        Ok(d)
    }

    #[pyo3(signature = (gears, rpms, load = None, max_order = wheelspeed::DEFAULT_MAX_ORDER, tyre_slip_damping = false))]
    fn _sweep<'py>(
        &self,
        py: Python<'py>,
        gears: Option<Vec<Option<usize>>>,
        rpms: Vec<f64>,
        load: Option<&Bound<'py, PyAny>>,
        max_order: f64,
        tyre_slip_damping: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let load = load_of(&self.car, load)?;
        let gears = gears.unwrap_or_else(|| all_gears(self.car.driveline()));
        let options = steady_options(max_order, tyre_slip_damping);
        let states = py.detach(|| self.car.sweep(&gears, &rpms, &load, options)).map_err(error)?;
        sweep_dict(py, &gears, &rpms, &states)
    }

    #[pyo3(signature = (gear, rpm, duration_s, rpm_end = None, load = None, step_s = 1e-5, output_rate_hz = 10_000.0,
                        start = "steady", sensor = None))]
    #[allow(clippy::too_many_arguments)]
    fn _simulate<'py>(
        &self,
        py: Python<'py>,
        gear: Option<usize>,
        rpm: f64,
        duration_s: f64,
        rpm_end: Option<f64>,
        load: Option<&Bound<'py, PyAny>>,
        step_s: f64,
        output_rate_hz: f64,
        start: &str,
        sensor: Option<(usize, f64)>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let load = load_of(&self.car, load)?;
        let start = match start {
            "steady" => Start::SteadyState,
            "static" => Start::Static,
            "rest" => Start::Rest,
            other => return Err(refuse(format!("start={other:?}: give \"steady\", \"static\" or \"rest\""))),
        };
        let profile = match rpm_end {
            None => SpeedProfile::constant(rpm),
            Some(end) => SpeedProfile::ramp(rpm, end, duration_s),
        }
        .map_err(error)?;
        let ring = sensor.map(|(teeth, rate)| ToneRing::new(teeth, rate)).transpose().map_err(error)?;
        let options = SimulationOptions { step_s, duration_s, start, output_rate_hz, ..SimulationOptions::default() };
        let (sim, measured) = py
            .detach(|| {
                let sim = self.car.simulate(gear, &profile, &load, &options, &mut |_| {})?;
                let measured = ring.as_ref().map(|r| sim.sensor(r)).transpose()?;
                Ok::<_, wheelspeed::Error>((sim, measured))
            })
            .map_err(error)?;
        let d = PyDict::new(py);
        let (w, t) = (sim.wheels.len(), sim.times_s.len());
        d.set_item("gear", gear)?;
        d.set_item("times_s", sim.times_s.clone().into_pyarray(py))?;
        d.set_item("engine_rpm", sim.engine_rpm.clone().into_pyarray(py))?;
        d.set_item("wheels", sim.wheels.iter().map(|s| s.name.clone()).collect::<Vec<_>>())?;
        let speed = sim.wheels.iter().flat_map(|s| s.speed_rad_s.iter().copied()).collect();
        d.set_item("speed_rad_s", matrix(w, t, speed).into_pyarray(py))?;
        let angle = sim.wheels.iter().flat_map(|s| s.angle_rad.iter().copied()).collect();
        d.set_item("angle_rad", matrix(w, t, angle).into_pyarray(py))?;
        d.set_item("step_s", sim.step_s)?;
        if let Some(measured) = measured {
            let times: Vec<f64> =
                measured.first().map(|(_, s)| s.iter().map(|x| x.time_s).collect()).unwrap_or_default();
            let values = measured.iter().flat_map(|(_, s)| s.iter().map(|x| x.speed_rad_s)).collect();
            d.set_item("sensor_times_s", times.clone().into_pyarray(py))?;
            d.set_item("sensor_speed_rad_s", matrix(measured.len(), times.len(), values).into_pyarray(py))?;
        }
        Ok(d)
    }

    #[pyo3(signature = (gears, rpms, load = None, band_hz = wheelspeed::DEFAULT_TYRE_BAND_HZ,
                        threshold_rad_s = wheelspeed::DEFAULT_THRESHOLD_RAD_S, max_order = wheelspeed::DEFAULT_MAX_ORDER,
                        sensor = (spectral::DEFAULT_TEETH, spectral::DEFAULT_SAMPLE_RATE_HZ), sources = None))]
    #[allow(clippy::too_many_arguments)]
    fn _search_pattern<'py>(
        &self,
        py: Python<'py>,
        gears: Option<Vec<Option<usize>>>,
        rpms: Vec<f64>,
        load: Option<&Bound<'py, PyAny>>,
        band_hz: (f64, f64),
        threshold_rad_s: f64,
        max_order: f64,
        sensor: (usize, f64),
        sources: Option<Vec<String>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let load = load_of(&self.car, load)?;
        let gears = gears.unwrap_or_else(|| all_gears(self.car.driveline()));
        let sources = match sources {
            None => SourceKind::ALL.to_vec(),
            Some(names) => names
                .iter()
                .map(|n| {
                    SourceKind::from_name(n).ok_or_else(|| {
                        let known: Vec<&str> = SourceKind::ALL.iter().map(|k| k.name()).collect();
                        refuse(format!("sources: `{n}` is no driveline source: choose from {}", known.join(", ")))
                    })
                })
                .collect::<PyResult<_>>()?,
        };
        let options = SearchOptions {
            band_hz,
            threshold_rad_s,
            max_order,
            sensor: ToneRing::new(sensor.0, sensor.1).map_err(error)?,
            sources,
        };
        let p = py.detach(|| self.car.search_pattern(&gears, &rpms, &load, &options)).map_err(error)?;
        let ds = &p.disturbances;
        let wheels = self.wheels();
        let d = PyDict::new(py);
        d.set_item("gears", p.gears.clone())?;
        d.set_item("speeds_rpm", p.speeds_rpm.clone().into_pyarray(py))?;
        d.set_item("wheels", wheels.clone())?;
        d.set_item("band_hz", band_hz)?;
        d.set_item("threshold_rad_s", threshold_rad_s)?;
        // A gear as an integer column: 0 for a driveline without gearbox.
        d.set_item("gear", ds.iter().map(|x| x.gear.unwrap_or(0) as i64).collect::<Vec<_>>().into_pyarray(py))?;
        let column = |f: fn(&wheelspeed::Disturbance) -> f64| ds.iter().map(f).collect::<Vec<_>>();
        d.set_item("speed_rpm", column(|x| x.speed_rpm).into_pyarray(py))?;
        d.set_item("order", column(|x| x.order).into_pyarray(py))?;
        d.set_item("frequency_hz", column(|x| x.frequency_hz).into_pyarray(py))?;
        d.set_item("sensor_frequency_hz", column(|x| x.sensor_frequency_hz).into_pyarray(py))?;
        d.set_item("sensor_gain", column(|x| x.sensor_gain).into_pyarray(py))?;
        d.set_item("source", ds.iter().map(|x| x.source.clone()).collect::<Vec<_>>())?;
        d.set_item("nearest_mode", ds.iter().map(|x| x.nearest_mode as i64).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("in_band", ds.iter().map(|x| x.in_band).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("resonance", ds.iter().map(|x| x.resonance).collect::<Vec<_>>().into_pyarray(py))?;
        let amplitudes = ds.iter().flat_map(|x| x.amplitudes_rad_s.iter().map(|a| a.1)).collect();
        d.set_item("amplitudes_rad_s", matrix(ds.len(), wheels.len(), amplitudes).into_pyarray(py))?;
        let bands: Vec<(Option<usize>, f64, f64)> =
            p.free_bands.iter().map(|b| (b.gear, b.from_rpm, b.to_rpm)).collect();
        d.set_item("free_bands", bands)?;
        Ok(d)
    }

    #[pyo3(signature = (gear, rpm = None, tyre_slip_damping = false))]
    fn _state_space<'py>(
        &self,
        py: Python<'py>,
        gear: Option<usize>,
        rpm: Option<f64>,
        tyre_slip_damping: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        if tyre_slip_damping && rpm.is_none() {
            return Err(refuse("tyre_slip_damping=True needs rpm: the slip damping C_x r₀²/v depends on speed".into()));
        }
        let options = steady_options(wheelspeed::DEFAULT_MAX_ORDER, tyre_slip_damping);
        let solver = wheelspeed::SteadyStateSolver::new(&self.car, gear, options).map_err(error)?;
        let system = solver.system_at(rpm.unwrap_or(1000.0)).into_owned();
        let (m, cm, k) = (system.mass(), system.damping(), system.stiffness());
        let n = system.len();
        let names = self.car.driveline().assemble(gear).map_err(error)?.body_names().to_vec();
        let mut inverse_mass = vec![0.0; n];
        for i in 0..n {
            for j in 0..n {
                if i != j && m[(i, j)] != 0.0 {
                    return Err(refuse(format!(
                        "the mass matrix couples {} and {}: not a lumped model",
                        names[i], names[j]
                    )));
                }
            }
            if m[(i, i)] == 0.0 {
                return Err(refuse(format!(
                    "body {} is massless: a state-space model needs M⁻¹ (condense the massless junction first)",
                    names[i]
                )));
            }
            inverse_mass[i] = 1.0 / m[(i, i)];
        }
        let cylinders = self.car.engine().cylinder_count();
        let wheels = self.car.wheels();
        let referred = self.car.data().referred_ratio;
        // x = [θ; θ̇] (model coordinates), u = cylinder torques [N m], y = wheel speeds [rad/s].
        let mut a = Array2::<f64>::zeros((2 * n, 2 * n));
        for i in 0..n {
            a[(i, n + i)] = 1.0;
            for j in 0..n {
                a[(n + i, j)] = -k[(i, j)] * inverse_mass[i];
                a[(n + i, n + j)] = -cm[(i, j)] * inverse_mass[i];
            }
        }
        let mut b = Array2::<f64>::zeros((2 * n, cylinders));
        for cyl in 1..=cylinders {
            let body = self.car.cylinder_body(cyl);
            b[(n + body, cyl - 1)] += inverse_mass[body];
        }
        let mut cmat = Array2::<f64>::zeros((wheels.len(), 2 * n));
        for (w, (_, body)) in wheels.iter().enumerate() {
            cmat[(w, n + body)] = 1.0 / referred;
        }
        let d = PyDict::new(py);
        d.set_item("A", a.into_pyarray(py))?;
        d.set_item("B", b.into_pyarray(py))?;
        d.set_item("C", cmat.into_pyarray(py))?;
        d.set_item("D", Array2::<f64>::zeros((wheels.len(), cylinders)).into_pyarray(py))?;
        let states: Vec<String> =
            names.iter().map(|b| format!("angle {b}")).chain(names.iter().map(|b| format!("speed {b}"))).collect();
        d.set_item("states", states)?;
        d.set_item("inputs", (1..=cylinders).map(|c| format!("cylinder {c} torque")).collect::<Vec<_>>())?;
        d.set_item("outputs", self.wheels())?;
        Ok(d)
    }

    #[pyo3(signature = (spec, samples, seed, shard, gears, rpms, load = None, band_hz = wheelspeed::DEFAULT_TYRE_BAND_HZ,
                        threshold_rad_s = wheelspeed::DEFAULT_THRESHOLD_RAD_S,
                        sensor = (spectral::DEFAULT_TEETH, spectral::DEFAULT_SAMPLE_RATE_HZ)))]
    #[allow(clippy::too_many_arguments)]
    fn _tolerance_shard<'py>(
        &self,
        py: Python<'py>,
        spec: &str,
        samples: usize,
        seed: u64,
        shard: (usize, usize),
        gears: Option<Vec<Option<usize>>>,
        rpms: Vec<f64>,
        load: Option<&Bound<'py, PyAny>>,
        band_hz: (f64, f64),
        threshold_rad_s: f64,
        sensor: (usize, f64),
    ) -> PyResult<String> {
        let load = load_of(&self.car, load)?;
        let spec = tolerance::ToleranceSpec::from_ron_str(spec).map_err(|e| refuse(format!("spec: {e}")))?;
        let id = tolerance::ShardId::parse(&format!("{}/{}", shard.0, shard.1))
            .map_err(|e| refuse(format!("shard: {e}")))?;
        let options = tolerance::StudyOptions {
            gears: gears.unwrap_or_else(|| all_gears(self.car.driveline())),
            speeds_rpm: rpms,
            load,
            search: SearchOptions {
                band_hz,
                threshold_rad_s,
                sensor: ToneRing::new(sensor.0, sensor.1).map_err(error)?,
                ..SearchOptions::default()
            },
        };
        let result =
            py.detach(|| tolerance::run(&self.car, &spec, samples, seed, id, &options, &|_| {})).map_err(error)?;
        serde_json::to_string(&result).map_err(error)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let args = PyTuple::new(
            py,
            [Bound::new(py, me.driveline.clone())?.into_any(), Bound::new(py, me.engine.clone())?.into_any()],
        )?;
        Ok((slf.get_type().into_any(), args))
    }

    fn __repr__(&self) -> String {
        format!("Car({:?} with {:?})", self.driveline.name(), self.engine.name())
    }
}

/// A sweep's arrays: `speed[gear, rpm, wheel, order]` complex \[rad/s\], `mean_torque_nm[gear,
/// rpm]`, `mean_speed_rad_s[gear, rpm, wheel]`, `frequencies_hz[rpm, order]`.
fn sweep_dict<'py>(
    py: Python<'py>,
    gears: &[Option<usize>],
    rpms: &[f64],
    states: &[wheelspeed::SteadyState],
) -> PyResult<Bound<'py, PyDict>> {
    let first = states.first().ok_or_else(|| refuse("no speeds given: pass at least one rpm".to_owned()))?;
    let (g, r, w, o) = (gears.len(), rpms.len(), first.wheels.len(), first.orders.len());
    if let Some(s) = states.iter().find(|s| s.orders.len() != o) {
        return Err(refuse(format!("{} rpm lists {} orders, the first point {o}", s.speed_rpm, s.orders.len())));
    }
    let speed = states.iter().flat_map(|s| s.wheels.iter().flat_map(|wh| wh.speed.iter().map(|&z| c(z)))).collect();
    let mean_speed = states.iter().flat_map(|s| s.wheels.iter().map(|wh| wh.mean_speed_rad_s)).collect();
    let d = PyDict::new(py);
    d.set_item("gears", gears.to_vec())?;
    d.set_item("speeds_rpm", rpms.to_vec().into_pyarray(py))?;
    d.set_item("orders", first.orders.clone().into_pyarray(py))?;
    d.set_item("wheels", first.wheels.iter().map(|wh| wh.name.clone()).collect::<Vec<_>>())?;
    d.set_item(
        "speed",
        Array4::from_shape_vec((g, r, w, o), speed).expect("gear × rpm × wheel × order").into_pyarray(py),
    )?;
    d.set_item(
        "mean_speed_rad_s",
        Array3::from_shape_vec((g, r, w), mean_speed).expect("gear × rpm × wheel").into_pyarray(py),
    )?;
    // Each order's frequency at each speed (gear-independent: the first gear's points).
    let frequencies = states[..r].iter().flat_map(|s| s.frequencies_hz.iter().copied()).collect();
    d.set_item("frequencies_hz", matrix(r, o, frequencies).into_pyarray(py))?;
    let torque = states.iter().map(|s| s.mean_torque_nm).collect();
    d.set_item("mean_torque_nm", matrix(g, r, torque).into_pyarray(py))?;
    Ok(d)
}

/// Merges tolerance shards (the JSON texts `CarCore._tolerance_shard` returns) into the
/// summary's JSON: exactly what `wheelspeed tolerance … --json` prints for the unsharded run.
#[pyfunction]
fn _tolerance_merge(py: Python<'_>, shards: Vec<String>) -> PyResult<String> {
    py.detach(|| {
        let shards = shards
            .iter()
            .enumerate()
            .map(|(i, s)| serde_json::from_str::<tolerance::Shard>(s).map_err(|e| format!("shard {i}: {e}")))
            .collect::<Result<Vec<_>, _>>()?;
        let summary = tolerance::merge(&shards).map_err(|e| e.to_string())?;
        serde_json::to_string_pretty(&summary).map(|t| t + "\n").map_err(|e| e.to_string())
    })
    .map_err(refuse)
}

/// The extension module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyDriveline>()?;
    m.add_class::<PyEngine>()?;
    m.add_class::<PyCar>()?;
    m.add_function(wrap_pyfunction!(_tolerance_merge, m)?)?;
    m.add("WheelspeedError", m.py().get_type::<WheelspeedError>())?;
    m.add("DEFAULT_MAX_ORDER", wheelspeed::DEFAULT_MAX_ORDER)?;
    m.add("DOMINANT_TIE_RELATIVE", modal::DOMINANT_TIE_RELATIVE)?;
    m.add("DEFAULT_TYRE_BAND_HZ", wheelspeed::DEFAULT_TYRE_BAND_HZ)?;
    m.add("DEFAULT_THRESHOLD_RAD_S", wheelspeed::DEFAULT_THRESHOLD_RAD_S)?;
    m.add("DEFAULT_SENSOR", (spectral::DEFAULT_TEETH, spectral::DEFAULT_SAMPLE_RATE_HZ))?;
    Ok(())
}
