//! `maglev._native`: the library calls the Python package `maglev` wraps.
//!
//! A thin shell like the command line: each function resolves the model and
//! its `set` values as the CLI's `MODEL --set NAME=VALUE` does
//! ([`Scenario::with_values`]), deserialises the keyword arguments (as JSON)
//! into the same request of [`maglev::api`] the CLI builds from its flags,
//! runs it with the GIL released, and returns the result's JSON
//! serialisation, the one the CLI prints with `--json`;
//! `maglev/__init__.py` turns it into Python objects. Errors raise
//! `MaglevError` with the library's message, which names a request field as
//! Python's keyword (`nodes`) where the CLI shows its flag (`--nodes`).

use pyo3::create_exception;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use maglev::api::{
    self, branch::BranchRequest, critical::CriticalRequest, cycle_curve::CycleCurveRequest,
    equilibria::EquilibriaRequest, floquet::FloquetRequest, hopf::HopfRequest, hopf_curve::HopfCurveRequest,
    ihb::FrequencyRequest, models::ModelSummary, simulate::Fault, simulate::SimulateRequest,
};
use maglev::dynamics::dde::SimError;
use maglev::dynamics::interrupt;
use maglev::dynamics::model::Model as _;
use maglev::dynamics::runtime;
use maglev::dynamics::scenario::{self, Scenario};
use maglev::fmi::package::{build_fmu, Binaries, Platform};
use maglev::fmi::Version;

create_exception!(
    maglev,
    MaglevError,
    PyValueError,
    "A bad argument or a failed analysis; the message names the input."
);

fn fail(e: impl std::fmt::Display) -> PyErr {
    MaglevError::new_err(e.to_string())
}

fn json(value: &impl serde::Serialize) -> PyResult<String> {
    serde_json::to_string(value).map_err(fail)
}

/// A model: built in, or loaded from a model file (kept with its text, so
/// that a Dask worker without the file can load it again).
#[pyclass(frozen, module = "maglev._native")]
struct Model {
    model: &'static dyn maglev::dynamics::model::Model,
}

#[pymethods]
impl Model {
    /// The model's name.
    #[getter]
    fn name(&self) -> &'static str {
        self.model.info().name
    }
    /// The variant, empty for a model without variants.
    #[getter]
    fn variant(&self) -> &'static str {
        self.model.info().variant
    }
    /// Identifies the model's variables and equations (the FMU's guid).
    #[getter]
    fn guid(&self) -> &'static str {
        self.model.info().guid
    }
    /// The description `maglev models --json` prints for it, as JSON.
    fn describe(&self) -> PyResult<String> {
        json(&ModelSummary::of(self.model))
    }
}

/// A built-in model by name, or a model file by path (`maglev ... MODEL`).
#[pyfunction]
#[pyo3(signature = (name, variant=None))]
fn load(py: Python<'_>, name: &str, variant: Option<&str>) -> PyResult<Model> {
    let (name, variant) = (name.to_string(), variant.map(str::to_string));
    py.detach(move || scenario::find_model(&name, variant.as_deref())).map(|model| Model { model }).map_err(fail)
}

/// A model from the text of a model file; `file` names it in messages.
#[pyfunction]
#[pyo3(signature = (file, text, variant=None))]
fn load_text(py: Python<'_>, file: &str, text: &str, variant: Option<&str>) -> PyResult<Model> {
    let (file, text, variant) = (file.to_string(), text.to_string(), variant.map(str::to_string));
    py.detach(move || {
        let recorded =
            std::path::Path::new(&file).file_name().map_or(file.clone(), |n| n.to_string_lossy().to_string());
        let all = runtime::load_str(&file, &recorded, &text).map_err(fail)?;
        let pick = match &variant {
            None => all.first(),
            Some(v) => all.iter().find(|m| m.info().variant == v),
        };
        pick.map(|&m| Model { model: m }).ok_or_else(|| {
            let vs: Vec<&str> = all.iter().map(|m| m.info().variant).collect();
            fail(format!(
                "model file {file} has no variant `{}`; its variants are: {}",
                variant.unwrap_or_default(),
                vs.join(", ")
            ))
        })
    })
}

/// Every built-in model's description, as JSON (`maglev models --json`).
#[pyfunction]
fn models() -> PyResult<String> {
    let all: Vec<ModelSummary> = maglev::dynamics::models::ALL.iter().map(|m| ModelSummary::of(*m)).collect();
    json(&all)
}

fn scenario_of(m: &Model, set: &[(String, f64)]) -> PyResult<Scenario> {
    Scenario::with_values(m.model, set).map_err(fail)
}

/// Checks the values of `set` as every function resolves them (known names,
/// finite, within their ranges), without computing anything.
#[pyfunction]
fn check(m: &Model, set: Vec<(String, f64)>) -> PyResult<()> {
    scenario_of(m, &set).map(|_| ())
}

/// The equilibrium state for the parameters in `set`.
#[pyfunction]
fn equilibrium(py: Python<'_>, m: &Model, set: Vec<(String, f64)>) -> PyResult<Vec<f64>> {
    let sc = scenario_of(m, &set)?;
    interruptible(py, || api::models::equilibrium(sc.model, &sc.params, &sc.inputs))?.map_err(fail)
}

/// Rows of a run kept for numpy without a copy: `numpy.asarray` reads
/// them through `__array_interface__` (shape rows x columns, native f64),
/// and the array keeps this object, the rows' owner, alive.
#[pyclass(frozen, module = "maglev._native")]
struct Rows {
    data: Vec<f64>,
    width: usize,
}

#[pymethods]
impl Rows {
    #[getter]
    fn __array_interface__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("shape", (self.data.len() / self.width.max(1), self.width))?;
        d.set_item("typestr", if cfg!(target_endian = "little") { "<f8" } else { ">f8" })?;
        // writable: the arrays are the caller's (nothing else reads these rows)
        d.set_item("data", (self.data.as_ptr() as usize, false))?;
        d.set_item("version", 3)?;
        Ok(d)
    }
}

/// Runs `f` on a worker thread with the GIL released while this thread
/// looks for signals every 50 ms: Ctrl-C stops `f` at its next
/// [`interrupt::check`] and raises `KeyboardInterrupt` (or whatever the
/// signal's handler raised) here, within a fraction of a second.
fn interruptible<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    use std::sync::mpsc::{channel, RecvTimeoutError};
    py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = channel();
            let worker = s.spawn(move || {
                // a send fails only when this call has gone, which it cannot while the scope lasts
                let _ = tx.send(interrupt::run(f));
            });
            let mut signal: Option<PyErr> = None;
            let outcome = loop {
                match rx.recv_timeout(std::time::Duration::from_millis(50)) {
                    Ok(r) => break Some(r),
                    Err(RecvTimeoutError::Disconnected) => break None,
                    Err(RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                interrupt::request();
                                signal = Some(e);
                            }
                        }
                    }
                }
            };
            let joined = worker.join();
            match (outcome, signal) {
                (_, Some(e)) => Err(e),
                (Some(Ok(v)), None) => Ok(v),
                (Some(Err(interrupt::Interrupted)), None) => Err(PyKeyboardInterrupt::new_err("interrupted")),
                // the worker panicked: go on unwinding (PyO3 raises PanicException)
                (None, None) => match joined {
                    Err(p) => std::panic::resume_unwind(p),
                    Ok(()) => Err(fail("the computation ended without a result")),
                },
            }
        })
    })
}

/// A run sampled every `dt` to `stop` (`maglev simulate`; the request's
/// JSON holds `stop`, `dt`, ...): the column names, the rows (time,
/// states, outputs; for `numpy.asarray`), and the fault that ended it
/// early, as JSON, if one did. The rows are checked against the request's
/// `max_bytes` before the run and grow as they come (a run that faults
/// early takes what it made), held once.
#[pyfunction]
fn simulate(
    py: Python<'_>,
    m: &Model,
    set: Vec<(String, f64)>,
    request: &str,
) -> PyResult<(Vec<String>, Rows, Option<String>)> {
    let sc = scenario_of(m, &set)?;
    let req: SimulateRequest = api::from_json(request).map_err(fail)?;
    let info = sc.model.info();
    let width = 1 + info.n_states() + info.outputs.len();
    let rows = req.kept_rows(width).map_err(fail)?;
    let (data, fault) = interruptible(py, || -> PyResult<(Vec<f64>, Option<Fault>)> {
        // a first block, then doubling as the rows come (large blocks grow in place)
        let mut data = Vec::with_capacity(width * rows.min(4096));
        let run = req
            .run(&sc, |sim, _| -> Result<(), SimError> {
                data.push(sim.time());
                data.extend_from_slice(sim.state());
                data.extend(sim.outputs());
                Ok(())
            })
            .map_err(fail)?;
        data.shrink_to_fit();
        let fault = run.failure.as_ref().map(|e| Fault::of(e, &run.sim));
        Ok((data, fault))
    })??;
    let mut names = vec!["time".to_string()];
    names.extend(info.states.iter().map(|q| q.name.to_string()));
    names.extend(info.outputs.iter().map(|q| q.name.to_string()));
    let fault = fault.map(|f| json(&f)).transpose()?;
    Ok((names, Rows { data, width }, fault))
}

/// Runs an analysis: the request from its JSON text (the keyword
/// arguments), in the scenario of `set`, with the GIL released; the
/// result's JSON.
fn analyse<R, S>(
    py: Python<'_>,
    m: &Model,
    set: &[(String, f64)],
    request: &str,
    run: impl FnOnce(&R, &'static dyn maglev::dynamics::model::Model, &[f64]) -> Result<S, api::AnalysisError> + Send,
) -> PyResult<String>
where
    R: serde::de::DeserializeOwned + Sync,
    S: serde::Serialize + Send,
{
    let sc = scenario_of(m, set)?;
    let req: R = api::from_json(request).map_err(fail)?;
    json(&interruptible(py, || run(&req, sc.model, &sc.params))?.map_err(fail)?)
}

/// `maglev analyze hopf --json`.
#[pyfunction]
fn hopf(py: Python<'_>, m: &Model, set: Vec<(String, f64)>, request: &str) -> PyResult<String> {
    analyse(py, m, &set, request, |r: &HopfRequest, model, p| r.run(model, p))
}

/// `maglev analyze floquet --json`.
#[pyfunction]
fn floquet(py: Python<'_>, m: &Model, set: Vec<(String, f64)>, request: &str) -> PyResult<String> {
    analyse(py, m, &set, request, |r: &FloquetRequest, model, p| r.run(model, p))
}

/// `maglev analyze ihb --json`.
#[pyfunction]
fn ihb(py: Python<'_>, m: &Model, set: Vec<(String, f64)>, request: &str) -> PyResult<String> {
    analyse(py, m, &set, request, |r: &FrequencyRequest, model, p| r.run(model, p))
}

/// `maglev analyze critical-delay --json`.
#[pyfunction]
fn critical_delay(py: Python<'_>, m: &Model, set: Vec<(String, f64)>, request: &str) -> PyResult<String> {
    analyse(py, m, &set, request, |r: &CriticalRequest, model, p| r.run(model, p))
}

/// `maglev analyze branch --json`.
#[pyfunction]
fn branch(py: Python<'_>, m: &Model, set: Vec<(String, f64)>, request: &str) -> PyResult<String> {
    analyse(py, m, &set, request, |r: &BranchRequest, model, p| r.run(model, p, |_| {}).map(|(s, _)| s))
}

/// `maglev analyze hopf-curve --json`.
#[pyfunction]
fn hopf_curve(py: Python<'_>, m: &Model, set: Vec<(String, f64)>, request: &str) -> PyResult<String> {
    analyse(py, m, &set, request, |r: &HopfCurveRequest, model, p| r.run(model, p))
}

/// `maglev analyze cycle-curve --json`.
#[pyfunction]
fn cycle_curve(py: Python<'_>, m: &Model, set: Vec<(String, f64)>, request: &str) -> PyResult<String> {
    analyse(py, m, &set, request, |r: &CycleCurveRequest, model, p| r.run(model, p, |_| {}))
}

/// `maglev analyze equilibria --json`.
#[pyfunction]
fn equilibria(py: Python<'_>, m: &Model, set: Vec<(String, f64)>, request: &str) -> PyResult<String> {
    analyse(py, m, &set, request, |r: &EquilibriaRequest, model, p| r.run(model, p))
}

/// The default request of the analysis `name` ("hopf", "floquet", "ihb",
/// "critical_delay", "branch", "hopf_curve", "cycle_curve", "equilibria", "simulate"), as JSON: the
/// values the Python functions' `None` options take.
#[pyfunction]
fn defaults(name: &str) -> PyResult<String> {
    match name {
        "hopf" => json(&HopfRequest::default()),
        "floquet" => json(&FloquetRequest::default()),
        "ihb" => json(&FrequencyRequest::default()),
        "critical_delay" => json(&CriticalRequest::default()),
        "branch" => json(&BranchRequest::default()),
        "hopf_curve" => json(&HopfCurveRequest::default()),
        "cycle_curve" => json(&CycleCurveRequest::default()),
        "equilibria" => json(&EquilibriaRequest::default()),
        "simulate" => json(&SimulateRequest::default()),
        _ => Err(fail(format!("no analysis `{name}`"))),
    }
}

/// `maglev analyze stability --json`.
#[pyfunction]
fn stability(py: Python<'_>, m: &Model, set: Vec<(String, f64)>) -> PyResult<String> {
    let sc = scenario_of(m, &set)?;
    json(&interruptible(py, || api::stability::run(sc.model, &sc.params))?.map_err(fail)?)
}

/// The parameter indices of `names`, each a parameter of the model.
fn param_indices(m: &Model, names: &[String]) -> PyResult<Vec<usize>> {
    names.iter().map(|n| m.model.info().param(n).map_err(fail)).collect()
}

/// [`stability`] at many points, one after another (a sweep's chunk: the
/// worker, not this call, is the unit of parallelism). `values` holds the
/// points row after row, one value per name. Per point: the rightmost
/// root's real and imaginary parts (NaN where there is no equilibrium) and
/// whether it is stable.
#[pyfunction]
fn stability_points(
    py: Python<'_>,
    m: &Model,
    set: Vec<(String, f64)>,
    names: Vec<String>,
    values: Vec<f64>,
) -> PyResult<Vec<(f64, f64, bool)>> {
    let sc = scenario_of(m, &set)?;
    let idx = param_indices(m, &names)?;
    if idx.is_empty() || !values.len().is_multiple_of(idx.len()) {
        return Err(fail(format!("{} values do not make points of {} parameters", values.len(), idx.len())));
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(fail(format!("a point has the value {v}, not a finite number")));
    }
    api::spectral_size(sc.model.info()).map_err(fail)?;
    interruptible(py, || {
        values
            .chunks(idx.len())
            .map(|point| {
                let mut p = sc.params.clone();
                for (&i, &v) in idx.iter().zip(point) {
                    p[i] = v;
                }
                // (the size, the only refusal, is checked above)
                let s = api::stability::run(sc.model, &p).ok();
                let [re, im] = s.as_ref().and_then(|s| s.rightmost).unwrap_or([f64::NAN, f64::NAN]);
                (re, im, s.is_some_and(|s| s.stable))
            })
            .collect()
    })
}

/// Whether the equilibrium is stable on the grid `xs` x `ys` of two
/// parameters, rows `ys` (rayon, in this process): the serial chart a sweep
/// must reproduce.
#[pyfunction]
fn stability_region(
    py: Python<'_>,
    m: &Model,
    set: Vec<(String, f64)>,
    x: &str,
    xs: Vec<f64>,
    y: &str,
    ys: Vec<f64>,
) -> PyResult<Vec<Vec<bool>>> {
    let sc = scenario_of(m, &set)?;
    interruptible(py, || api::stability::region(sc.model, &sc.params, (x, &xs), (y, &ys)))?.map_err(fail)
}

/// `maglev fmu build MODEL --out OUT`: the FMUs of every variant of `model`
/// (a built-in name or a model file), each carrying the libraries
/// `[(platform folder, path)]` (the Python side passes the package's own);
/// their paths.
#[pyfunction]
fn fmu_build(
    py: Python<'_>,
    model: &str,
    out: &str,
    libraries: Vec<(String, String)>,
    fmi: u32,
) -> PyResult<Vec<String>> {
    let version = Version::from_major(fmi)
        .ok_or_else(|| fail(format!("fmi = {fmi}: the FMI version is 2 (FMI 2.0) or 3 (FMI 3.0)")))?;
    let models = scenario::variants(model).map_err(fail)?;
    let mut binaries = Binaries::default();
    for (folder, path) in &libraries {
        let p = Platform::from_folder(folder)
            .ok_or_else(|| fail(format!("unknown platform `{folder}` (known: linux64, win64)")))?;
        binaries = binaries.with(p, path);
    }
    interruptible(py, || {
        models
            .iter()
            .map(|&m| build_fmu(m, version, &binaries, std::path::Path::new(out)).map(|p| p.display().to_string()))
            .collect::<Result<Vec<_>, _>>()
    })?
    .map_err(fail)
}

/// ISO 2631-1's `|W_k(f)|` at `f` Hz (`maglev.ride.wk`).
#[pyfunction]
fn ride_wk(f: f64) -> f64 {
    maglev::analysis::ride::wk(f)
}

/// Sperling's vertical ride index of the acceleration `a` (m/s^2) at the times `t` (s).
#[pyfunction]
fn ride_sperling(t: Vec<f64>, a: Vec<f64>) -> PyResult<f64> {
    maglev::analysis::ride::sperling(&t, &a).map_err(fail)
}

/// The W_k-weighted RMS acceleration (m/s^2) of `a` (m/s^2) at the times `t` (s).
#[pyfunction]
fn ride_weighted_rms(t: Vec<f64>, a: Vec<f64>) -> PyResult<f64> {
    maglev::analysis::ride::weighted_rms(&t, &a).map_err(fail)
}

/// `(mean, rms, min, t_min)` of a gap `z` (m) at the times `t` (s).
#[pyfunction]
fn ride_gap_stats(t: Vec<f64>, z: Vec<f64>) -> PyResult<(f64, f64, f64, f64)> {
    let s = maglev::analysis::ride::gap_stats(&t, &z).map_err(fail)?;
    Ok((s.mean_m, s.rms_m, s.min_m, s.t_min_s))
}

/// The report of a recorded run (CSV) as JSON, as `maglev ride FILE --json` prints it.
#[pyfunction]
fn ride_report(file: &str, gaps: Vec<String>, accelerations: Vec<String>) -> PyResult<String> {
    use maglev::api::ride::{RideRequest, Run};
    let text = std::fs::read_to_string(file).map_err(|e| fail(format!("cannot read the run {file}: {e}")))?;
    let run = Run::from_csv(file, &text).map_err(fail)?;
    json(&RideRequest { gaps, accelerations }.run(&run).map_err(fail)?)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MaglevError", m.py().get_type::<MaglevError>())?;
    m.add_class::<Model>()?;
    m.add_class::<Rows>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(load_text, m)?)?;
    m.add_function(wrap_pyfunction!(models, m)?)?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(equilibrium, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(hopf, m)?)?;
    m.add_function(wrap_pyfunction!(floquet, m)?)?;
    m.add_function(wrap_pyfunction!(ihb, m)?)?;
    m.add_function(wrap_pyfunction!(critical_delay, m)?)?;
    m.add_function(wrap_pyfunction!(branch, m)?)?;
    m.add_function(wrap_pyfunction!(hopf_curve, m)?)?;
    m.add_function(wrap_pyfunction!(cycle_curve, m)?)?;
    m.add_function(wrap_pyfunction!(equilibria, m)?)?;
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    m.add_function(wrap_pyfunction!(stability_points, m)?)?;
    m.add_function(wrap_pyfunction!(stability_region, m)?)?;
    m.add_function(wrap_pyfunction!(fmu_build, m)?)?;
    m.add_function(wrap_pyfunction!(ride_wk, m)?)?;
    m.add_function(wrap_pyfunction!(ride_sperling, m)?)?;
    m.add_function(wrap_pyfunction!(ride_weighted_rms, m)?)?;
    m.add_function(wrap_pyfunction!(ride_gap_stats, m)?)?;
    m.add_function(wrap_pyfunction!(ride_report, m)?)?;
    m.add("VERSION", maglev::VERSION)?;
    Ok(())
}
