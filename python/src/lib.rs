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
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

use maglev::api::{
    self, branch::BranchRequest, critical::CriticalRequest, floquet::FloquetRequest, hopf::HopfRequest,
    hopf_curve::HopfCurveRequest, ihb::FrequencyRequest, models::ModelSummary, simulate::Fault,
    simulate::SimulateRequest,
};
use maglev::dynamics::dde::SimError;
use maglev::dynamics::model::Model as _;
use maglev::dynamics::runtime;
use maglev::dynamics::scenario::{self, Scenario};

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
        json(&ModelSummary::of(self.model.info()))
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
    let all: Vec<ModelSummary> = maglev::dynamics::models::ALL.iter().map(|m| ModelSummary::of(m.info())).collect();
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
    py.detach(|| api::models::equilibrium(sc.model, &sc.params, &sc.inputs)).map_err(fail)
}

/// A run sampled every `dt` to `stop` (`maglev simulate`; the request's
/// JSON holds `stop`, `dt`, ...): the column names, the rows as
/// native-endian f64 bytes (time, states, outputs), and the fault that
/// ended it early, as JSON, if one did.
#[pyfunction]
fn simulate<'py>(
    py: Python<'py>,
    m: &Model,
    set: Vec<(String, f64)>,
    request: &str,
) -> PyResult<(Vec<String>, Bound<'py, PyBytes>, Option<String>)> {
    let sc = scenario_of(m, &set)?;
    let req: SimulateRequest = api::from_json(request).map_err(fail)?;
    let info = sc.model.info();
    let steps = req.grid().map_err(fail)?.steps;
    let (rows, fault) = py.detach(|| -> PyResult<(Vec<f64>, Option<Fault>)> {
        let width = 1 + info.n_states() + info.outputs.len();
        let mut rows = Vec::with_capacity(width * (steps + 1));
        let run = req
            .run(&sc, |sim, _| -> Result<(), SimError> {
                rows.push(sim.time());
                rows.extend_from_slice(sim.state());
                rows.extend(sim.outputs());
                Ok(())
            })
            .map_err(fail)?;
        let fault = run.failure.as_ref().map(|e| Fault::of(e, &run.sim));
        Ok((rows, fault))
    })?;
    let mut names = vec!["time".to_string()];
    names.extend(info.states.iter().map(|q| q.name.to_string()));
    names.extend(info.outputs.iter().map(|q| q.name.to_string()));
    let bytes: Vec<u8> = rows.iter().flat_map(|v| v.to_ne_bytes()).collect();
    let fault = fault.map(|f| json(&f)).transpose()?;
    Ok((names, PyBytes::new(py, &bytes), fault))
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
    json(&py.detach(|| run(&req, sc.model, &sc.params)).map_err(fail)?)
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

/// The default request of the analysis `name` ("hopf", "floquet", "ihb",
/// "critical_delay", "branch", "hopf_curve", "simulate"), as JSON: the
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
        "simulate" => json(&SimulateRequest::default()),
        _ => Err(fail(format!("no analysis `{name}`"))),
    }
}

/// `maglev analyze stability --json`.
#[pyfunction]
fn stability(py: Python<'_>, m: &Model, set: Vec<(String, f64)>) -> PyResult<String> {
    let sc = scenario_of(m, &set)?;
    json(&py.detach(|| api::stability::run(sc.model, &sc.params)))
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
    Ok(py.detach(|| {
        values
            .chunks(idx.len())
            .map(|point| {
                let mut p = sc.params.clone();
                for (&i, &v) in idx.iter().zip(point) {
                    p[i] = v;
                }
                let s = api::stability::run(sc.model, &p);
                let [re, im] = s.rightmost.unwrap_or([f64::NAN, f64::NAN]);
                (re, im, s.stable)
            })
            .collect()
    }))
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
    py.detach(|| api::stability::region(sc.model, &sc.params, (x, &xs), (y, &ys))).map_err(fail)
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("MaglevError", m.py().get_type::<MaglevError>())?;
    m.add_class::<Model>()?;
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
    m.add_function(wrap_pyfunction!(stability, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    m.add_function(wrap_pyfunction!(stability_points, m)?)?;
    m.add_function(wrap_pyfunction!(stability_region, m)?)?;
    Ok(())
}
