//! One FMU instance: the FMI 2.0 Co-Simulation state machine over a
//! generated model and the shared delay integrator. Nothing here is C: the
//! ABI wrappers in `lib.rs` translate pointers and catch panics.

mod derivative;
mod state;

use maglev::analysis::margin;
use maglev::dynamics::dde::{Method, Options, SimError, Simulator};
use maglev::dynamics::equilibrium::{equilibrium_pd, EquilibriumError};
use maglev::dynamics::model::{At, Model};
use maglev::dynamics::number::shown;
use maglev::fmi::{Layout, LogCategory, Role, SolverVar, StabilityVar, Version, METHOD_NAME};

use crate::status::Status;

/// The phases of the FMI 2.0 Co-Simulation state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    Initialization,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

impl Phase {
    fn code(self) -> u32 {
        self as u32
    }
    fn from_code(c: u32) -> Option<Phase> {
        Some(match c {
            0 => Phase::Instantiated,
            1 => Phase::Initialization,
            2 => Phase::StepComplete,
            3 => Phase::StepFailed,
            4 => Phase::Terminated,
            5 => Phase::Error,
            _ => return None,
        })
    }
    pub fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "instantiated",
            Phase::Initialization => "initialization mode",
            Phase::StepComplete => "step complete",
            Phase::StepFailed => "step failed",
            Phase::Terminated => "terminated",
            Phase::Error => "error",
        }
    }
}

/// The FMI calls the instance names in its messages, by the standard's
/// version: FMI 3.0 has no fmi3SetupExperiment (its experiment is set by
/// fmi3EnterInitializationMode) and names its getters by type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetupExperiment,
    EnterInitialization,
    ExitInitialization,
    Terminate,
    GetReal,
    SetReal,
    GetInteger,
    SetInteger,
    DoStep,
    DirectionalDerivative,
}

impl Call {
    /// The function's name in `version`.
    pub fn name(self, version: Version) -> &'static str {
        let (two, three) = match self {
            Call::SetupExperiment => ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
            Call::EnterInitialization => ("fmi2EnterInitializationMode", "fmi3EnterInitializationMode"),
            Call::ExitInitialization => ("fmi2ExitInitializationMode", "fmi3ExitInitializationMode"),
            Call::Terminate => ("fmi2Terminate", "fmi3Terminate"),
            Call::GetReal => ("fmi2GetReal", "fmi3GetFloat64"),
            Call::SetReal => ("fmi2SetReal", "fmi3SetFloat64"),
            Call::GetInteger => ("fmi2GetInteger", "fmi3GetInt32"),
            Call::SetInteger => ("fmi2SetInteger", "fmi3SetInt32"),
            Call::DoStep => ("fmi2DoStep", "fmi3DoStep"),
            Call::DirectionalDerivative => ("fmi2GetDirectionalDerivative", "fmi3GetDirectionalDerivative"),
        };
        match version {
            Version::Fmi2 => two,
            Version::Fmi3 => three,
        }
    }
}

/// A message for the importer's logger.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    pub status: Status,
    pub category: LogCategory,
    pub text: String,
}

/// Result of an FMI call: a status and the messages to log.
pub type Outcome = Result<Status, Message>;

pub fn error(text: impl Into<String>) -> Message {
    Message { status: Status::Error, category: LogCategory::StatusError, text: text.into() }
}

pub fn warning(text: impl Into<String>) -> Message {
    Message { status: Status::Warning, category: LogCategory::StatusWarning, text: text.into() }
}

/// The state of one instance.
pub struct Instance {
    pub model: &'static dyn Model,
    /// The FMI version the instance was made by (the names in its messages,
    /// the value references beyond the Float64 layout).
    pub version: Version,
    pub layout: Layout,
    pub phase: Phase,
    p: Vec<f64>,
    solver: [f64; 4],
    method: i32,
    x_start: Vec<f64>,
    x_set: Vec<bool>,
    /// `start_offset.<state>`: added to the start of each state.
    x_offset: Vec<f64>,
    u: Vec<f64>,
    t_start: f64,
    /// The stopTime declared in fmi2SetupExperiment: no step may pass it (FMI 2.0, sec. 2.1.6).
    t_stop: Option<f64>,
    sim: Option<Simulator<'static>>,
    terminated: bool,
    last_step_status: Status,
    /// The stability outputs and the parameters they were computed at.
    stability: Option<(Vec<f64>, Vec<f64>)>,
    /// Warnings for the importer's log, taken by the ABI layer after each call.
    pub notes: Vec<Message>,
}

fn solver_index(s: SolverVar) -> usize {
    SolverVar::ALL.iter().position(|&x| x == s).expect("every solver variable is listed")
}

/// The integrator settings of the solver variables and `solver.method`.
fn options_of(solver: &[f64], method: i32) -> Options {
    let g = |s| solver[solver_index(s)];
    let method = if method == 1 { Method::Rk4 { step: g(SolverVar::Rk4Step) } } else { Method::Dopri5 };
    Options { method, rtol: g(SolverVar::Rtol), atol: g(SolverVar::Atol), h_max: g(SolverVar::HMax) }
}

impl Instance {
    pub fn new(model: &'static dyn Model, version: Version) -> Self {
        let info = model.info();
        let p = info.default_params();
        // the start values before initialisation: the equilibrium (which `maglev fmu build` checked
        // at these defaults), else the model file's values; exit_initialization checks it again
        let (pd, u) = (model.pd(&p), info.default_inputs(&p));
        let x_start = equilibrium_pd(model, &pd, &u).unwrap_or_else(|_| {
            let mut x = vec![0.0; info.n_states()];
            model.equilibrium(&pd, &u, &mut x);
            x
        });
        Instance {
            model,
            version,
            layout: Layout::new(model),
            phase: Phase::Instantiated,
            x_set: vec![false; x_start.len()],
            x_offset: vec![0.0; x_start.len()],
            x_start,
            p,
            solver: SolverVar::ALL.map(|s| s.default_value()),
            method: 0,
            u,
            t_start: 0.0,
            t_stop: None,
            sim: None,
            terminated: false,
            last_step_status: Status::Ok,
            stability: None,
            notes: Vec::new(),
        }
    }

    /// The stability outputs at the parameters in force ([`Layout`]'s
    /// `Role::Stability` order: the rightmost root's real part, then each
    /// delay's margin), computed when those parameters differ from the ones
    /// they were last computed at; a value that cannot be had is NaN, and
    /// why goes to the log as a warning.
    fn stability(&mut self) -> &[f64] {
        if self.stability.as_ref().is_none_or(|(at, _)| *at != self.p) {
            let (model, p) = (self.model, &self.p);
            let mut values = Vec::new();
            match margin::rightmost(model, p) {
                Some(re) => values.push(re),
                None => {
                    values.push(f64::NAN);
                    self.notes.push(warning(
                        "stability.rightmost is NaN: the equilibrium or its linearisation does not exist at the parameters in force",
                    ));
                }
            }
            for d in model.info().delay_params() {
                let m = margin::delay_margin(model, p, d);
                if let margin::DelayMargin::Unknown(why) = &m {
                    let name = model.info().params[d].name;
                    self.notes.push(warning(format!("stability.critical_delay.{name} is NaN: {why}")));
                }
                values.push(m.value());
            }
            self.stability = Some((p.clone(), values));
        }
        self.stability.as_ref().map(|(_, v)| v.as_slice()).unwrap_or_default()
    }

    /// The value of a stability output.
    fn stability_value(&mut self, v: StabilityVar) -> f64 {
        let k = match v {
            StabilityVar::Rightmost => 0,
            StabilityVar::CriticalDelay(k) => 1 + k,
        };
        self.stability()[k]
    }

    /// The name of `call` in this instance's FMI version.
    pub(crate) fn name(&self, call: Call) -> &'static str {
        call.name(self.version)
    }

    fn require(&self, allowed: &[Phase], what: &str) -> Result<(), Message> {
        if allowed.contains(&self.phase) {
            Ok(())
        } else {
            Err(error(format!("{what} is not allowed in state `{}`", self.phase.name())))
        }
    }

    pub fn setup_experiment(&mut self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> Outcome {
        let setup = self.name(Call::SetupExperiment);
        self.require(&[Phase::Instantiated], setup)?;
        if !start.is_finite() {
            return Err(error(format!("{setup}: startTime = {start} is not finite")));
        }
        if let Some(stop) = stop {
            if !(stop.is_finite() && stop >= start) {
                return Err(error(format!(
                    "{setup}: stopTime = {stop} must be finite and not before startTime = {start}"
                )));
            }
        }
        self.t_stop = stop;
        if let Some(tol) = tolerance {
            if !(tol > 0.0 && tol < 1.0) {
                return Err(error(format!("{setup}: tolerance = {tol} must lie in (0, 1)")));
            }
            self.solver[solver_index(SolverVar::Rtol)] = tol;
        }
        self.t_start = start;
        Ok(Status::Ok)
    }

    pub fn enter_initialization(&mut self) -> Outcome {
        let enter = self.name(Call::EnterInitialization);
        self.require(&[Phase::Instantiated], enter)?;
        self.phase = Phase::Initialization;
        Ok(Status::Ok)
    }

    fn options(&self) -> Options {
        options_of(&self.solver, self.method)
    }

    /// The initial state: set values, else the equilibrium of the current
    /// parameters, plus the start offsets.
    fn initial_state(&self) -> Result<Vec<f64>, EquilibriumError> {
        // the equilibrium of the parameters as set, at the inputs' defaults (inputs set
        // otherwise disturb it from the start), unless every state is given
        let eq = if self.x_set.iter().all(|&s| s) {
            self.x_start.clone()
        } else {
            let u = self.model.info().default_inputs(&self.p);
            equilibrium_pd(self.model, &self.model.pd(&self.p), &u)?
        };
        Ok((0..eq.len()).map(|i| if self.x_set[i] { self.x_start[i] } else { eq[i] } + self.x_offset[i]).collect())
    }

    pub fn exit_initialization(&mut self) -> Outcome {
        let exit = self.name(Call::ExitInitialization);
        self.require(&[Phase::Initialization], exit)?;
        let x0 = self.initial_state().map_err(|e| error(format!("{exit}: {e}")))?;
        // the integrator runs in time since the start (see Simulator::with_time_origin)
        let mut sim = Simulator::new(self.model, &self.p, &x0, 0.0, self.options())
            .map_err(|e| error(format!("{exit}: {e}")))?
            .with_time_origin(self.t_start);
        sim.set_inputs(&self.u).map_err(|e| error(format!("{exit}: {e}")))?;
        // the initial state must itself be admissible (an open gap, say)
        if let Err(e) = sim.advance(0.0) {
            return Err(error(format!("{exit}: the initial state is not admissible: {e}")));
        }
        self.sim = Some(sim);
        self.phase = Phase::StepComplete;
        // the stability outputs at the parameters the run starts with (their cost is initialisation's)
        self.stability();
        Ok(Status::Ok)
    }

    pub fn terminate(&mut self) -> Outcome {
        let term = self.name(Call::Terminate);
        self.require(&[Phase::StepComplete, Phase::StepFailed, Phase::Initialization], term)?;
        self.phase = Phase::Terminated;
        Ok(Status::Ok)
    }

    pub fn reset(&mut self) -> Outcome {
        if self.phase == Phase::Error {
            // allowed: reset leaves the error state
        }
        let fresh = Instance::new(self.model, self.version);
        *self = fresh;
        Ok(Status::Ok)
    }

    fn role(&self, vr: u32) -> Result<Role, Message> {
        self.layout.role(vr).ok_or_else(|| {
            let last = self.layout.roles.len() - 1;
            match (self.version, self.layout.time_vr(self.version)) {
                (_, Some(t)) if t == vr => {
                    error(format!("value reference {vr} is `time`, the independent variable: it can be read, not set"))
                }
                (Version::Fmi2, _) => {
                    error(format!("unknown value reference {vr} for a Real variable (valid: 0..{last})"))
                }
                (Version::Fmi3, Some(t)) => {
                    error(format!("unknown value reference {vr} for a Float64 variable (valid: 0..{t})"))
                }
                (Version::Fmi3, None) => {
                    error(format!("unknown value reference {vr} for a Float64 variable (valid: 0..{last})"))
                }
            }
        })
    }

    /// The current state and delayed states for evaluating outputs.
    fn current_outputs(&mut self) -> Result<(Vec<f64>, Vec<f64>), Message> {
        let get = self.name(Call::GetReal);
        match &mut self.sim {
            Some(sim) if self.phase != Phase::Initialization => Ok((sim.state().to_vec(), sim.outputs())),
            _ => {
                let x = self.initial_state().map_err(|e| error(format!("{get}: {e}")))?;
                let info = self.model.info();
                let xd = self.model.constant_history(&x);
                let mut y = vec![0.0; info.outputs.len()];
                let pd = self.model.pd(&self.p);
                self.model.outputs(At { t: self.t_start, x: &x, xd: &xd, u: &self.u, pd: &pd }, &mut y);
                Ok((x, y))
            }
        }
    }

    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Outcome {
        let get = self.name(Call::GetReal);
        self.require(
            &[Phase::Initialization, Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error],
            get,
        )?;
        // `None`: FMI 3.0's independent variable, the time
        let time_vr = self.layout.time_vr(self.version);
        let roles: Vec<Option<Role>> = vrs
            .iter()
            .map(|&v| if Some(v) == time_vr { Ok(None) } else { self.role(v).map(Some) })
            .collect::<Result<_, _>>()?;
        let need_y = roles.iter().any(|r| matches!(r, Some(Role::State(_) | Role::Output(_))));
        let (x, y) = if need_y { self.current_outputs()? } else { (vec![], vec![]) };
        let now = self.time();
        for (o, r) in out.iter_mut().zip(&roles) {
            let Some(r) = r else {
                *o = now;
                continue;
            };
            *o = match *r {
                Role::Param(k) => self.p[k],
                Role::Solver(s) => self.solver[solver_index(s)],
                Role::State(k) => x[k],
                Role::Output(k) => y[k],
                Role::Input(k) => self.u[k],
                Role::StartOffset(k) => self.x_offset[k],
                Role::Stability(v) => self.stability_value(v),
            };
        }
        Ok(Status::Ok)
    }

    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> Outcome {
        let set = self.name(Call::SetReal);
        let exit = self.name(Call::ExitInitialization);
        self.require(&[Phase::Instantiated, Phase::Initialization, Phase::StepComplete], set)?;
        let info = self.model.info();
        // validate everything before changing anything
        let mut new_p = self.p.clone();
        let mut params_changed = false;
        for (&vr, &v) in vrs.iter().zip(vals) {
            let r = self.role(vr)?;
            let name = self.layout.name(r);
            if !v.is_finite() {
                return Err(error(format!("{set}: {name} (vr {vr}) = {v} is not finite")));
            }
            let running = self.phase == Phase::StepComplete;
            match r {
                Role::Param(k) => {
                    let p = &info.params[k];
                    if running && !p.tunable {
                        return Err(error(format!(
                            "{set}: parameter {name} (vr {vr}) is fixed and cannot change after initialisation"
                        )));
                    }
                    if !p.admits(v) {
                        let (min, max) = p.bounds();
                        return Err(error(format!("{set}: {name} = {v} lies outside [{min}, {max}]")));
                    }
                    let (lo, hi) = maglev::dynamics::dde::limits::DELAY;
                    if p.is_delay && v != 0.0 && !(v >= lo && v <= hi) {
                        return Err(error(format!(
                            "{set}: delay {name} = {v} s lies outside [{lo:e}, {hi:e}] s (or 0): the method of steps takes steps no longer than the shortest delay"
                        )));
                    }
                    new_p[k] = v;
                    params_changed = true;
                }
                Role::Solver(s) => {
                    if running {
                        return Err(error(format!("{set}: {name} is fixed and cannot change after initialisation")));
                    }
                    let (lo, hi) = s.range();
                    if !(v >= lo && v <= hi) {
                        return Err(error(format!(
                            "{set}: {name} = {v} lies outside [{lo:e}, {hi:e}] (the integrator's limits: they bound the work of a step)"
                        )));
                    }
                }
                Role::State(_) | Role::StartOffset(_) => {
                    if running {
                        return Err(error(format!("{set}: {name} is a start and can only be set before {exit}")));
                    }
                }
                Role::Output(_) | Role::Stability(_) => {
                    return Err(error(format!("{set}: {name} (vr {vr}) is a calculated output and cannot be set")))
                }
                Role::Input(_) => {}
            }
        }
        if params_changed {
            let pd = self.model.pd(&new_p);
            if let Some(what) = self.model.info().non_finite(&pd) {
                return Err(error(format!("{set}: these parameter values are refused: {what}")));
            }
        }
        for (&vr, &v) in vrs.iter().zip(vals) {
            match self.role(vr)? {
                Role::Param(k) => self.p[k] = v,
                Role::Solver(s) => self.solver[solver_index(s)] = v,
                Role::State(k) => {
                    self.x_start[k] = v;
                    self.x_set[k] = true;
                }
                Role::Input(k) => self.u[k] = v,
                Role::StartOffset(k) => self.x_offset[k] = v,
                Role::Output(_) | Role::Stability(_) => {}
            }
        }
        if let Some(sim) = &mut self.sim {
            if self.phase == Phase::StepComplete {
                sim.set_inputs(&self.u).map_err(|e| error(format!("{set}: {e}")))?;
                if params_changed {
                    sim.set_params(&self.p).map_err(|e| error(format!("{set}: {e}")))?;
                }
            }
        }
        // a parameter changed between steps: the stability outputs follow now, not inside a step
        if params_changed && self.phase == Phase::StepComplete {
            self.stability();
        }
        Ok(Status::Ok)
    }

    /// Whether `vr` is `solver.method`'s, else the error naming the valid one.
    fn method_vr(&self, vr: u32) -> Result<(), Message> {
        let m = self.layout.method_vr(self.version);
        if vr == m {
            Ok(())
        } else {
            Err(error(format!("unknown value reference {vr} for an Integer variable (valid: {m}, {METHOD_NAME})")))
        }
    }

    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Outcome {
        let get_int = self.name(Call::GetInteger);
        self.require(
            &[Phase::Initialization, Phase::StepComplete, Phase::StepFailed, Phase::Terminated, Phase::Error],
            get_int,
        )?;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            self.method_vr(vr)?;
            *o = self.method;
        }
        Ok(Status::Ok)
    }

    pub fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> Outcome {
        let set_int = self.name(Call::SetInteger);
        self.require(&[Phase::Instantiated, Phase::Initialization], set_int)?;
        for (&vr, &v) in vrs.iter().zip(vals) {
            self.method_vr(vr)?;
            if !(0..=1).contains(&v) {
                return Err(error(format!("{set_int}: {METHOD_NAME} = {v}; use 0 (Dormand-Prince) or 1 (RK4)")));
            }
        }
        for &v in vals {
            self.method = v;
        }
        Ok(Status::Ok)
    }

    pub fn no_variables(&self, kind: &str, vrs: &[u32]) -> Outcome {
        match vrs.first() {
            Some(vr) => Err(error(format!("unknown value reference {vr}: this FMU has no {kind} variables"))),
            None => Ok(Status::Ok),
        }
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Outcome {
        let step = self.name(Call::DoStep);
        let setup = self.name(Call::SetupExperiment);
        if self.phase == Phase::StepFailed {
            return Err(error(format!(
                "{step}: the previous step failed at t = {}; the instance can only be terminated, reset or restored",
                self.time()
            )));
        }
        self.require(&[Phase::StepComplete], step)?;
        if !t.is_finite() || !h.is_finite() {
            return Err(error(format!(
                "{step}: currentCommunicationPoint = {t} and communicationStepSize = {h} must be finite"
            )));
        }
        if h <= 0.0 {
            return Err(error(format!("{step}: communicationStepSize = {h} must be positive")));
        }
        let now = self.time();
        if (t - now).abs() > 1e-9 * now.abs().max(1.0) {
            return Err(error(format!("{step}: the step starts at {t} s but the FMU is at {now} s")));
        }
        if let Some(stop) = self.t_stop {
            if now + h > stop + 1e-9 * stop.abs().max(1.0) {
                return Err(error(format!(
                    "{step}: the step from {now} s by {h} s passes the stopTime {stop} s declared in {setup}"
                )));
            }
        }
        let Some(sim) = self.sim.as_mut() else {
            return Err(error(format!("{step}: the instance has no simulation (a restored state without one?)")));
        };
        // a step no integration can follow is a bad argument: refused, the instance as it was
        if let Err(e) = sim.check_interval(sim.time() + h) {
            return Err(error(format!("{step}: communicationStepSize = {h} s: {e}; take shorter steps")));
        }
        match sim.advance(sim.time() + h) {
            Ok(()) => {
                self.last_step_status = Status::Ok;
                Ok(Status::Ok)
            }
            Err(e) => {
                self.phase = Phase::StepFailed;
                self.terminated = true;
                self.last_step_status = Status::Discard;
                let text = match &e {
                    SimError::Invalid(_) => format!("{step}: {e}"),
                    _ => format!(
                        "{step} from t = {} s: {e}; the simulation cannot continue past t = {} s",
                        shown(now),
                        shown(sim.time_origin() + sim.time())
                    ),
                };
                Err(Message { status: Status::Discard, category: LogCategory::StatusDiscard, text })
            }
        }
    }

    pub fn time(&self) -> f64 {
        self.sim.as_ref().map(|s| s.time_origin() + s.time()).unwrap_or(self.t_start)
    }

    pub fn terminated(&self) -> bool {
        self.terminated
    }

    pub fn last_step_status(&self) -> Status {
        self.last_step_status
    }
}
