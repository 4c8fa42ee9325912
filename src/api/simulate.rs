//! A run of a model from its equilibrium (or the states set), sampled on a
//! grid of output times (`maglev simulate`, `maglev.simulate`).

use serde::{Deserialize, Serialize};

use crate::dynamics::dde::{Method, Options, OutputGrid, SimError, Simulator};
use crate::dynamics::scenario::Scenario;

/// Rows a run may have unless `max_rows` says otherwise.
pub const MAX_ROWS: u64 = 10_000_000;

/// Bytes of rows a caller that keeps them (Python) may hold unless
/// `max_bytes` says otherwise: 4 GiB.
pub const MAX_BYTES: u64 = 4 << 30;

/// A run from t = 0 to `stop`, sampled every `dt`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulateRequest {
    /// End time, s: required.
    pub stop: f64,
    /// Output interval, s.
    pub dt: f64,
    /// Relative tolerance of the adaptive Dormand-Prince method.
    pub rtol: f64,
    /// Absolute tolerance, in the SI units of the states.
    pub atol: f64,
    /// Fixed-step RK4 with this step (s) instead.
    pub rk4: Option<f64>,
    /// The most output rows (`stop / dt`) the run may have.
    pub max_rows: u64,
    /// The most bytes the rows may take where they are kept rather than
    /// streamed (`maglev.simulate`): rows x columns x 8.
    pub max_bytes: u64,
}

impl Default for SimulateRequest {
    fn default() -> Self {
        SimulateRequest {
            stop: 0.0,
            dt: 1e-3,
            rtol: 1e-6,
            atol: 1e-9,
            rk4: None,
            max_rows: MAX_ROWS,
            max_bytes: MAX_BYTES,
        }
    }
}

/// What ended a run before its stop time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Fault {
    /// s.
    pub time: f64,
    /// The constraint that was violated (a physical fault: the model left
    /// its domain), or none (a numerical failure).
    pub constraint: Option<String>,
    pub message: String,
}

impl Fault {
    /// The fault `e` of the run `sim`.
    pub fn of(e: &SimError, sim: &Simulator) -> Self {
        let (time, constraint) = match e {
            SimError::Constraint { t, name, .. } => (*t, Some(name.to_string())),
            SimError::NonFinite { t, .. } | SimError::StepTooSmall { t, .. } | SimError::TooManySteps { t, .. } => {
                (*t, None)
            }
            SimError::Invalid(_) | SimError::TooLong(_) => (sim.time(), None),
        };
        Fault { time, constraint, message: e.to_string() }
    }
}

/// A finished run: the simulator at its end and what stopped it early, if anything did.
pub struct Run {
    pub sim: Simulator<'static>,
    pub failure: Option<SimError>,
}

impl SimulateRequest {
    /// The output times (checked: `stop`, `dt`, `max_rows`).
    pub fn grid(&self) -> Result<OutputGrid, SimError> {
        OutputGrid::new(self.stop, self.dt, self.max_rows)
    }

    /// The rows of a run whose rows have `width` columns, checked against
    /// `max_bytes` for a caller that keeps them all: a run that would not
    /// fit is refused before it starts, by its size.
    pub fn kept_rows(&self, width: usize) -> Result<usize, SimError> {
        let rows = self.grid()?.steps + 1;
        let bytes = rows as f64 * width as f64 * 8.0;
        if bytes > self.max_bytes as f64 {
            let gib = self.max_bytes as f64 / (1u64 << 30) as f64;
            let shown = if gib >= 1.0 { format!(" ({gib:.1} GiB)") } else { String::new() };
            return Err(SimError::Invalid(format!(
                "stop {} s with dt {:e} s makes {rows} rows of {width} columns, {bytes:.3e} bytes, more than max_bytes = {}{shown}: give a longer dt or a shorter stop, or raise max_bytes",
                self.stop, self.dt, self.max_bytes
            )));
        }
        Ok(rows)
    }

    /// The integrator's settings.
    pub fn options(&self) -> Options {
        let method = match self.rk4 {
            Some(step) => Method::Rk4 { step },
            None => Method::Dopri5,
        };
        Options { method, rtol: self.rtol, atol: self.atol, ..Options::default() }
    }

    /// Runs the scenario, calling `record` at the start and at every output
    /// time (with the row's index). A fault of the run ends it and is
    /// returned in [`Run::failure`]; an error of `record` ends it too.
    pub fn run<E: From<SimError>>(
        &self,
        sc: &Scenario,
        mut record: impl FnMut(&mut Simulator<'static>, usize) -> Result<(), E>,
    ) -> Result<Run, E> {
        let grid = self.grid()?;
        let mut sim = Simulator::new(sc.model, &sc.params, &sc.x0, 0.0, self.options())?;
        sim.set_inputs(&sc.inputs)?;
        record(&mut sim, 0)?;
        for k in 1..=grid.steps {
            if let Err(e) = sim.advance(grid.time(k)) {
                return Ok(Run { sim, failure: Some(e) });
            }
            record(&mut sim, k)?;
        }
        Ok(Run { sim, failure: None })
    }
}
