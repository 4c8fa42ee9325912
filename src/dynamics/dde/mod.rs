//! Integration of delay equations `x' = f(t, x(t), x(t - tau_1), ..., u, p)`
//! by the method of steps: every step is no longer than the shortest positive
//! delay, so the delayed arguments of all stages lie in the accepted past
//! ([`History`]), and steps end on the propagated discontinuities
//! `t0 + j tau_k` of the constant initial history.
//!
//! Two methods: the adaptive Dormand-Prince 5(4) pair with its continuous
//! extension (Hairer, Norsett, Wanner, *Solving ODEs I*, Table II.5.2 and
//! eq. (II.6.12)), and the classical fixed-step RK4 with cubic Hermite dense
//! output. Zero delays are the current state. The FMU and the analysis share
//! this integrator.
//!
//! ```
//! use maglev::dynamics::dde::{Options, Simulator};
//! use maglev::dynamics::equilibrium::equilibrium;
//! let m = maglev::dynamics::models::find("delayed_pd", Some("paper")).unwrap();
//! let p = m.info().default_params(); // tau = 0.045 s: stable
//! let mut x0 = equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
//! x0[0] = 1e-3; // 1 mm below the working point
//! let mut sim = Simulator::new(m, &p, &x0, 0.0, Options::default()).unwrap();
//! sim.advance(2.0).unwrap();
//! assert!(sim.state()[0].abs() < 1e-4);
//! ```
//!
//! The rooms: this module (settings, faults, the simulator and its
//! stepping to a time), `steps` (one Dormand-Prince or RK4 step, the
//! constraints checked along it) and `state` (the simulator as bytes).

mod state;
mod steps;

use crate::dynamics::history::{History, Segment};
use crate::dynamics::model::{At, Model};
use crate::dynamics::number::shown;

/// Integration method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Adaptive Dormand-Prince 5(4) with 4th-order dense output.
    Dopri5,
    /// Classical RK4 with a fixed step (s) and cubic Hermite dense output.
    Rk4 { step: f64 },
}

/// Integrator settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    pub method: Method,
    /// Relative tolerance (Dopri5).
    pub rtol: f64,
    /// Absolute tolerance in the states' SI units (Dopri5).
    pub atol: f64,
    /// Largest step, s.
    pub h_max: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { method: Method::Dopri5, rtol: 1e-6, atol: 1e-9, h_max: 0.01 }
    }
}

/// The output times of a run from 0 to `stop` every `dt`: `k dt` for
/// `k = 1..=steps`, the last clipped to `stop`. The command line and the
/// Python package sample a run on this one grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputGrid {
    /// End time, s.
    pub stop: f64,
    /// Output interval, s.
    pub dt: f64,
    /// Output times after the start.
    pub steps: usize,
}

impl OutputGrid {
    /// Checks `stop` and `dt` (positive, finite, `dt <= stop`) and that the
    /// run has at most `max_rows` rows after the start.
    pub fn new(stop: f64, dt: f64, max_rows: u64) -> Result<Self, SimError> {
        let positive = |v: f64| v > 0.0 && v.is_finite();
        if !positive(stop) || !positive(dt) {
            return Err(SimError::Invalid(format!("stop ({stop}) and dt ({dt}) must be positive")));
        }
        if dt > stop {
            return Err(SimError::Invalid(format!(
                "dt ({dt} s) is longer than stop ({stop} s): there would be no output row after the start"
            )));
        }
        let steps = (stop / dt).round();
        if steps > max_rows as f64 {
            return Err(SimError::Invalid(format!(
                "stop {stop} s with dt {dt:e} s makes {steps:.3e} rows, more than max_rows = {max_rows} (raise it to allow)"
            )));
        }
        Ok(OutputGrid { stop, dt, steps: steps as usize })
    }

    /// The `k`-th output time, s (`k = 0` is the start).
    pub fn time(&self, k: usize) -> f64 {
        (k as f64 * self.dt).min(self.stop)
    }
}

/// Why a simulation stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error("at t = {t:.9} s: {message} (constraint `{name}` = {value:.3e})")]
    Constraint { t: f64, name: &'static str, message: &'static str, value: f64 },
    #[error("at t = {t:.9} s the right-hand side is not finite (state {state:?})")]
    NonFinite { t: f64, state: Vec<f64> },
    #[error("at t = {t:.9} s the step size fell to {h:.3e} s without meeting the tolerance")]
    StepTooSmall { t: f64, h: f64 },
    /// An interval longer than one call may integrate ([`limits::STEPS`]).
    #[error("{0}")]
    TooLong(String),
    #[error("invalid setting: {0}")]
    Invalid(String),
    #[error("at t = {t:.9} s: {steps} internal steps did not reach {t_end} s: the solution may be blowing up, or its steps are held far below the interval (by h_max or the shortest delay)")]
    TooManySteps { t: f64, t_end: f64, steps: u64 },
}

/// Number of propagated discontinuities `t0 + j tau` stepped onto per delay.
const BREAKPOINTS_PER_DELAY: usize = 4;

/// Counters of the work done.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub accepted: u64,
    pub rejected: u64,
    pub rhs_evals: u64,
}

/// A delay-equation initial value problem being integrated.
pub struct Simulator<'m> {
    model: &'m dyn Model,
    p: Vec<f64>,
    pd: Vec<f64>,
    u: Vec<f64>,
    t: f64,
    /// The model's time at the integrator's time 0: the model sees `origin + t`
    /// (0 unless set by [`Simulator::with_time_origin`]).
    origin: f64,
    x: Vec<f64>,
    /// Derivative at (t, x) (first-same-as-last), when known.
    f: Option<Vec<f64>>,
    history: History,
    h_next: f64,
    opts: Options,
    breakpoints: Vec<f64>,
    pub stats: Stats,
    // scratch
    xd: Vec<f64>,
    k: [Vec<f64>; 7],
    tmp: Vec<f64>,
}

impl<'m> Simulator<'m> {
    /// Starts at `t0` from `x0` with the constant past `x(t) = x0, t < t0`.
    pub fn new(model: &'m dyn Model, p: &[f64], x0: &[f64], t0: f64, opts: Options) -> Result<Self, SimError> {
        let info = model.info();
        let n = info.n_states();
        if p.len() != info.params.len() || x0.len() != n {
            return Err(SimError::Invalid(format!(
                "{} expects {} parameters and {} states",
                info.full_name(),
                info.params.len(),
                n
            )));
        }
        check_options(&opts)?;
        let mut sim = Simulator {
            model,
            p: p.to_vec(),
            pd: model.pd(p),
            u: info.default_inputs(p),
            t: t0,
            origin: 0.0,
            x: x0.to_vec(),
            f: None,
            history: History::new(t0, x0),
            h_next: 0.0,
            opts,
            breakpoints: Vec::new(),
            stats: Stats::default(),
            xd: vec![0.0; n * info.n_delays()],
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
        };
        sim.check_params()?;
        sim.set_breakpoints();
        Ok(sim)
    }

    /// Starts at `t0` from a given past `x(t), t0 - tau_max <= t <= t0`
    /// (`past(t, out)`), stored as cubic Hermite segments of `pieces` per
    /// longest delay with derivatives by central differences of `past`.
    pub fn with_past(
        model: &'m dyn Model,
        p: &[f64],
        past: &dyn Fn(f64, &mut [f64]),
        t0: f64,
        pieces: usize,
        opts: Options,
    ) -> Result<Self, SimError> {
        let info = model.info();
        let n = info.n_states();
        let tau_max = info.delays.iter().map(|d| d.value(p)).fold(0.0, f64::max);
        let mut x0 = vec![0.0; n];
        past(t0, &mut x0);
        let mut sim = Simulator::new(model, p, &x0, t0, opts)?;
        if tau_max == 0.0 {
            return Ok(sim);
        }
        let start = t0 - tau_max;
        let h = tau_max / pieces as f64;
        let eps = 1e-6 * h;
        let value = |t: f64| {
            let mut v = vec![0.0; n];
            past(t, &mut v);
            v
        };
        let slope = |t: f64| -> Vec<f64> {
            value(t + eps).iter().zip(value(t - eps)).map(|(a, b)| (a - b) / (2.0 * eps)).collect()
        };
        let mut hist = History::new(start, &value(start));
        for k in 0..pieces {
            let (ta, tb) = (start + k as f64 * h, start + (k + 1) as f64 * h);
            hist.push(Segment::hermite(ta, h, &value(ta), &value(tb), &slope(ta), &slope(tb)));
        }
        sim.history = hist;
        sim.breakpoints.clear();
        Ok(sim)
    }

    fn check_params(&self) -> Result<(), SimError> {
        check_params(self.model, &self.p, &self.pd)
    }

    fn delays(&self) -> Vec<f64> {
        self.model.info().delay_values(&self.p)
    }

    /// The longest past a later step may read: each delay as it is, a
    /// tunable one (which may grow during the run) at its declared maximum,
    /// within [`limits::DELAY`]. `None`: the model has no delays.
    fn past_needed(&self) -> Option<f64> {
        let info = self.model.info();
        // each delay parameter at the most it may take, then each delay
        let most: Vec<f64> = (0..info.params.len())
            .map(|i| {
                let p = &info.params[i];
                if p.is_delay && p.tunable {
                    p.bounds().1.min(limits::DELAY.1).max(self.p[i])
                } else {
                    self.p[i]
                }
            })
            .collect();
        info.delays.iter().map(|d| d.value(&most).min(limits::DELAY.1.max(d.value(&self.p)))).max_by(f64::total_cmp)
    }

    fn set_breakpoints(&mut self) {
        let t0 = self.history.t_start;
        let mut b: Vec<f64> = Vec::new();
        for tau in self.delays() {
            if tau > 0.0 {
                b.extend((1..=BREAKPOINTS_PER_DELAY).map(|j| t0 + j as f64 * tau));
            }
        }
        b.sort_by(f64::total_cmp);
        b.dedup();
        b.retain(|&s| s > self.t);
        self.breakpoints = b;
    }

    pub fn model(&self) -> &'m dyn Model {
        self.model
    }

    /// Integrates in time since `origin`: the model is evaluated at `origin + time()`
    /// and errors report that time, while the steps, the breakpoints and the
    /// history live in the integrator's own time, which starts near 0. A run
    /// started a day into a co-simulation then steps exactly as one started at
    /// 0 (the resolution of `t` does not enter). Start the simulator at 0 to use it.
    pub fn with_time_origin(mut self, origin: f64) -> Self {
        self.origin = origin;
        self
    }

    /// See [`Simulator::with_time_origin`].
    pub fn time_origin(&self) -> f64 {
        self.origin
    }

    /// Sets the time origin of a restored simulator (its bytes do not hold it).
    pub fn set_time_origin(&mut self, origin: f64) {
        self.origin = origin;
    }
    pub fn time(&self) -> f64 {
        self.t
    }
    pub fn state(&self) -> &[f64] {
        &self.x
    }
    pub fn params(&self) -> &[f64] {
        &self.p
    }
    pub fn pd(&self) -> &[f64] {
        &self.pd
    }
    pub fn inputs(&self) -> &[f64] {
        &self.u
    }
    pub fn options(&self) -> Options {
        self.opts
    }
    pub fn history(&self) -> &History {
        &self.history
    }

    /// New input values, held constant until the next change.
    pub fn set_inputs(&mut self, u: &[f64]) -> Result<(), SimError> {
        if u.len() != self.u.len() {
            return Err(SimError::Invalid(format!("expected {} inputs", self.u.len())));
        }
        if let Some((i, v)) = u.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SimError::Invalid(format!("input {} = {v}", self.model.info().inputs[i].name)));
        }
        if u != self.u.as_slice() {
            self.u.copy_from_slice(u);
            self.f = None;
        }
        Ok(())
    }

    /// New parameter values (delays may not change once the past is stored).
    pub fn set_params(&mut self, p: &[f64]) -> Result<(), SimError> {
        if p.len() != self.p.len() {
            return Err(SimError::Invalid(format!("expected {} parameters", self.p.len())));
        }
        let old = std::mem::replace(&mut self.p, p.to_vec());
        let old_pd = std::mem::replace(&mut self.pd, self.model.pd(p));
        if let Err(e) = self.check_params() {
            self.p = old;
            self.pd = old_pd;
            return Err(e);
        }
        self.f = None;
        Ok(())
    }

    /// Options (tolerances, method) for the following steps.
    pub fn set_options(&mut self, opts: Options) -> Result<(), SimError> {
        check_options(&opts)?;
        self.opts = opts;
        Ok(())
    }

    /// The delayed states `x(t - tau_k)` at stage time `ts` for stage state `xs`.
    fn fill_delayed(&mut self, ts: f64, xs: &[f64]) {
        let n = self.x.len();
        let info = self.model.info();
        for (k, d) in info.delays.iter().enumerate() {
            let tau = d.value(&self.p);
            let out = &mut self.xd[k * n..(k + 1) * n];
            if tau == 0.0 {
                out.copy_from_slice(xs);
            } else {
                self.history.eval(ts - tau, out);
            }
        }
    }

    fn rhs(&mut self, ts: f64, xs: &[f64], out: &mut [f64]) {
        self.fill_delayed(ts, xs);
        self.stats.rhs_evals += 1;
        self.model.rhs(At { t: self.origin + ts, x: xs, xd: &self.xd, u: &self.u, pd: &self.pd }, out);
    }

    /// The outputs at the current time.
    pub fn outputs(&mut self) -> Vec<f64> {
        let info = self.model.info();
        let mut y = vec![0.0; info.outputs.len()];
        let x = self.x.clone();
        self.fill_delayed(self.t, &x);
        self.model.outputs(At { t: self.origin + self.t, x: &self.x, xd: &self.xd, u: &self.u, pd: &self.pd }, &mut y);
        y
    }

    /// The state at a past time `s <= time()` (the constant past before the start).
    pub fn state_at(&self, s: f64, out: &mut [f64]) {
        if s >= self.t {
            out.copy_from_slice(&self.x);
        } else {
            self.history.eval(s, out);
        }
    }

    fn min_positive_delay(&self) -> Option<f64> {
        self.delays().into_iter().filter(|&d| d > 0.0).min_by(f64::total_cmp)
    }

    /// The fewest internal steps that reach `t_end`, or why the interval is
    /// refused: no step is longer than h_max, the RK4 step or the shortest
    /// delay, and one call takes at most [`limits::STEPS`] of them.
    pub fn check_interval(&self, t_end: f64) -> Result<f64, SimError> {
        let mut longest = self.opts.h_max;
        if let Method::Rk4 { step } = self.opts.method {
            longest = longest.min(step);
        }
        if let Some(tau) = self.min_positive_delay() {
            longest = longest.min(tau);
        }
        let needed = ((t_end - self.t) / longest).ceil();
        if !(needed <= limits::STEPS) {
            return Err(SimError::TooLong(format!(
                "the interval from {} to {} s needs at least {needed:.3e} internal steps of at most {longest:e} s (h_max, the RK4 step or the shortest delay); one call takes at most {:e}, an interval of at most {} s",
                shown(self.origin + self.t),
                shown(self.origin + t_end),
                limits::STEPS,
                shown(limits::STEPS * longest)
            )));
        }
        Ok(needed.max(0.0))
    }

    /// Integrates to `t_end`, ending a step exactly there.
    pub fn advance(&mut self, t_end: f64) -> Result<(), SimError> {
        if !(t_end >= self.t) {
            return Err(SimError::Invalid(format!("cannot integrate backwards from {} to {t_end}", self.t)));
        }
        if let Some(e) = self.violation(self.t, &self.x.clone(), self.t) {
            return Err(e);
        }
        let eps = 1e-13 * t_end.abs().max(1.0);
        let needed = self.check_interval(t_end)?;
        // far more steps than needed means trouble (steps collapsing, a solution blowing up)
        let budget = 100_000 + 1000 * needed as u64;
        let start_steps = self.stats.accepted + self.stats.rejected;
        while t_end - self.t > eps {
            crate::dynamics::interrupt::check();
            if self.stats.accepted + self.stats.rejected - start_steps > budget {
                return Err(SimError::TooManySteps {
                    t: self.origin + self.t,
                    t_end: self.origin + t_end,
                    steps: budget,
                });
            }
            let mut h_lim = (t_end - self.t).min(self.opts.h_max);
            if let Some(tau) = self.min_positive_delay() {
                h_lim = h_lim.min(tau);
            }
            while let Some(&b) = self.breakpoints.first() {
                if b <= self.t + eps {
                    self.breakpoints.remove(0);
                } else {
                    break;
                }
            }
            if let Some(&b) = self.breakpoints.first() {
                if b - self.t < h_lim {
                    h_lim = b - self.t;
                }
            }
            match self.opts.method {
                Method::Dopri5 => self.dopri_step(h_lim)?,
                Method::Rk4 { step } => {
                    let mut h = step.min(h_lim);
                    // land on t_end exactly instead of leaving a sliver
                    if t_end - self.t - h < 1e-9 * step {
                        h = t_end - self.t;
                    }
                    self.rk4_step(h)?
                }
            }
            if let Some(tau_max) = self.past_needed() {
                // what the next step's stages can reach, with a margin of at most one delay
                self.history.prune_before(self.t - tau_max - self.opts.h_max.min(tau_max));
            } else {
                self.history.prune_before(self.t);
            }
        }
        self.t = t_end;
        Ok(())
    }
}

/// The settings and delays the integrator accepts. They bound the work and the
/// memory of a run: with steps of at least `STEP.0` a 1 ms interval takes at
/// most 1e4 steps, and the history spans at most twice the longest delay
/// (`DELAY.1`).
pub mod limits {
    /// Relative tolerance.
    pub const RTOL: (f64, f64) = (1e-14, 0.5);
    /// Absolute tolerance (SI units of the states).
    pub const ATOL: (f64, f64) = (1e-300, 1.0);
    /// `h_max` and the RK4 step, s.
    pub const STEP: (f64, f64) = (1e-7, 1e6);
    /// Internal steps one call of `advance` (one FMU doStep) may need at
    /// least: its interval over the longest step it may take. About 10 s of
    /// work for a small model; longer intervals are refused, not attempted.
    pub const STEPS: f64 = 1e7;
    /// A positive delay, s: the method of steps takes steps no longer than the
    /// shortest delay, so a shorter one would make a millisecond cost more than
    /// 1000 steps. A delay of exactly 0 is allowed (no delay).
    pub const DELAY: (f64, f64) = (1e-6, 100.0);
}

fn within(what: &str, v: f64, (lo, hi): (f64, f64), unit: &str) -> Result<(), SimError> {
    if !(v >= lo && v <= hi) {
        return Err(SimError::Invalid(format!(
            "{what} = {}{unit} lies outside [{lo:e}, {hi:e}]{unit}",
            crate::dynamics::number::shown(v)
        )));
    }
    Ok(())
}

/// Finite parameters, delays 0 or within [`limits::DELAY`], finite derived constants `pd`.
fn check_params(model: &dyn Model, p: &[f64], pd: &[f64]) -> Result<(), SimError> {
    for (pi, &v) in model.info().params.iter().zip(p) {
        if !v.is_finite() {
            return Err(SimError::Invalid(format!("parameter {} = {v}", pi.name)));
        }
        if pi.is_delay && v != 0.0 {
            within(&format!("delay {}", pi.name), v, limits::DELAY, " s")?;
        }
    }
    for (k, d) in model.info().delays.iter().enumerate() {
        let v = d.value(p);
        if d.plain().is_none() && v != 0.0 {
            within(&format!("delay {}", model.info().delay_label(k)), v, limits::DELAY, " s")?;
        }
    }
    if let Some(what) = model.info().non_finite(pd) {
        return Err(SimError::Invalid(format!("{what} (for these parameters)")));
    }
    Ok(())
}

fn check_options(o: &Options) -> Result<(), SimError> {
    within("rtol", o.rtol, limits::RTOL, "")?;
    within("atol", o.atol, limits::ATOL, "")?;
    within("h_max", o.h_max, limits::STEP, " s")?;
    if let Method::Rk4 { step } = o.method {
        within("RK4 step", step, limits::STEP, " s")?;
    }
    Ok(())
}
