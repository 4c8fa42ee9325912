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
//! use maglev::dynamics::model::Model;
//! let m = maglev::dynamics::models::find("delayed_pd", Some("paper")).unwrap();
//! let p = m.info().default_params(); // tau = 0.045 s: stable
//! let mut x0 = m.equilibrium_point(&m.pd(&p));
//! x0[0] = 1e-3; // 1 mm below the working point
//! let mut sim = Simulator::new(m, &p, &x0, 0.0, Options::default()).unwrap();
//! sim.advance(2.0).unwrap();
//! assert!(sim.state()[0].abs() < 1e-4);
//! ```

use crate::dynamics::bytes::{BytesError, Reader, Writer};
use crate::dynamics::history::{History, Segment};
use crate::dynamics::model::{At, Model};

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
    #[error("invalid setting: {0}")]
    Invalid(String),
    #[error("at t = {t:.9} s: {steps} internal steps did not reach {t_end} s: the solution may be blowing up, or its steps are held far below the interval (by h_max or the shortest delay)")]
    TooManySteps { t: f64, t_end: f64, steps: u64 },
}

// Dormand-Prince 5(4) coefficients.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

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
            u: info.default_inputs(),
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
        let tau_max = info.delays.iter().map(|&i| p.get(i).copied().unwrap_or(0.0)).fold(0.0, f64::max);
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
            let (ya, yb, fa, fb) = (value(ta), value(tb), slope(ta), slope(tb));
            let mut r = vec![0.0; 5 * n];
            for i in 0..n {
                let d = yb[i] - ya[i];
                r[i] = ya[i];
                r[n + i] = d;
                r[2 * n + i] = h * fa[i] - d;
                r[3 * n + i] = d - h * fb[i] - r[2 * n + i];
            }
            hist.push(Segment { t: ta, h, r });
        }
        sim.history = hist;
        sim.breakpoints.clear();
        Ok(sim)
    }

    fn check_params(&self) -> Result<(), SimError> {
        check_params(self.model, &self.p, &self.pd)
    }

    fn delays(&self) -> Vec<f64> {
        self.model.info().delays.iter().map(|&i| self.p[i]).collect()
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
        for (k, &pi) in info.delays.iter().enumerate() {
            let tau = self.p[pi];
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

    fn check_constraints_at(&mut self, ts: f64, xs: &[f64]) -> Option<(usize, f64)> {
        let info = self.model.info();
        if info.constraints.is_empty() {
            return None;
        }
        let mut c = vec![0.0; info.constraints.len()];
        self.fill_delayed(ts, xs);
        self.model.constraints(At { t: self.origin + ts, x: xs, xd: &self.xd, u: &self.u, pd: &self.pd }, &mut c);
        c.iter().enumerate().find(|(_, &v)| !(v > 0.0)).map(|(i, &v)| (i, v))
    }

    fn min_positive_delay(&self) -> Option<f64> {
        self.delays().into_iter().filter(|&d| d > 0.0).min_by(f64::total_cmp)
    }

    /// Integrates to `t_end`, ending a step exactly there.
    pub fn advance(&mut self, t_end: f64) -> Result<(), SimError> {
        if !(t_end >= self.t) {
            return Err(SimError::Invalid(format!("cannot integrate backwards from {} to {t_end}", self.t)));
        }
        if let Some((i, v)) = self.check_constraints_at(self.t, &self.x.clone()) {
            let c = self.model.info().constraints[i];
            return Err(SimError::Constraint { t: self.origin + self.t, name: c.name, message: c.message, value: v });
        }
        let eps = 1e-13 * t_end.abs().max(1.0);
        // steps are at most h_max long; far more than that many means trouble
        let budget = 100_000 + (1000.0 * ((t_end - self.t) / self.opts.h_max).ceil()) as u64;
        let start_steps = self.stats.accepted + self.stats.rejected;
        while t_end - self.t > eps {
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
            if let Some(tau_max) = self.delays().into_iter().max_by(f64::total_cmp) {
                // what the next step's stages can reach, with a margin of at most one delay
                self.history.prune_before(self.t - tau_max - self.opts.h_max.min(tau_max));
            } else {
                self.history.prune_before(self.t);
            }
        }
        self.t = t_end;
        Ok(())
    }

    fn derivative_now(&mut self) -> Vec<f64> {
        if let Some(f) = &self.f {
            return f.clone();
        }
        let x = self.x.clone();
        let mut f = vec![0.0; x.len()];
        self.rhs(self.t, &x, &mut f);
        self.f = Some(f.clone());
        f
    }

    fn initial_step(&mut self, f0: &[f64], h_lim: f64) -> f64 {
        let n = self.x.len() as f64;
        let sc: Vec<f64> = self.x.iter().map(|v| self.opts.atol + self.opts.rtol * v.abs()).collect();
        let d0 = (self.x.iter().zip(&sc).map(|(v, s)| (v / s).powi(2)).sum::<f64>() / n).sqrt();
        let d1 = (f0.iter().zip(&sc).map(|(v, s)| (v / s).powi(2)).sum::<f64>() / n).sqrt();
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        h0.min(h_lim).max(1e-10)
    }

    fn dopri_step(&mut self, h_lim: f64) -> Result<(), SimError> {
        let n = self.x.len();
        let f0 = self.derivative_now();
        if f0.iter().any(|v| !v.is_finite()) {
            return Err(self.nonfinite_error(self.t, &self.x.clone()));
        }
        if self.h_next <= 0.0 {
            self.h_next = self.initial_step(&f0, h_lim);
        }
        let h_wanted = self.h_next;
        if !(h_wanted > 0.0 && h_wanted.is_finite()) {
            return Err(SimError::Invalid(format!("the step size {h_wanted} s is not positive and finite")));
        }
        // stretch a step that would leave a sliver before the limit
        let mut h = if h_wanted * 1.01 >= h_lim { h_lim } else { h_wanted };
        let t = self.t;
        let x = self.x.clone();
        let mut y = vec![0.0; n];
        // whether `y` holds a computed state (a rejected attempt's), for the check below
        let mut y_computed = false;
        // Below this a step no longer advances the time in double precision (t + h == t,
        // to 16 ulps), or is absurdly short: the solution is blowing up, or a constraint
        // is being crossed. It depends on |t| only through the resolution of t itself, so
        // a run started at t0 = 1e6 s steps as one started at 0 (no floor from h_max).
        let h_min = (16.0 * f64::EPSILON * t.abs()).max(1e-15);
        loop {
            if h < h_min && h < h_lim {
                if y_computed {
                    if let Some((i, v)) = self.check_constraints_at(t + h, &y) {
                        let c = self.model.info().constraints[i];
                        return Err(SimError::Constraint {
                            t: self.origin + t,
                            name: c.name,
                            message: c.message,
                            value: v,
                        });
                    }
                }
                return Err(SimError::StepTooSmall { t: self.origin + t, h });
            }
            let mut k = std::mem::take(&mut self.k);
            k[0].copy_from_slice(&f0);
            let stages: [(f64, &[f64]); 5] = [
                (C2, &[A21]),
                (C3, &[A31, A32]),
                (C4, &[A41, A42, A43]),
                (C5, &[A51, A52, A53, A54]),
                (1.0, &[A61, A62, A63, A64, A65]),
            ];
            let mut finite = true;
            for (s, (c, a)) in stages.iter().enumerate() {
                for i in 0..n {
                    let mut acc = 0.0;
                    for (j, aj) in a.iter().enumerate() {
                        acc += aj * k[j][i];
                    }
                    self.tmp[i] = x[i] + h * acc;
                }
                let xs = self.tmp.clone();
                let (lo, hi) = k.split_at_mut(s + 1);
                let _ = lo;
                self.rhs(t + c * h, &xs, &mut hi[0]);
                if hi[0].iter().any(|v| !v.is_finite()) {
                    finite = false;
                    break;
                }
            }
            if finite {
                for i in 0..n {
                    y[i] = x[i] + h * (A71 * k[0][i] + A73 * k[2][i] + A74 * k[3][i] + A75 * k[4][i] + A76 * k[5][i]);
                }
                y_computed = true;
                let yc = y.clone();
                let (_, hi) = k.split_at_mut(6);
                self.rhs(t + h, &yc, &mut hi[0]);
                finite = hi[0].iter().all(|v| v.is_finite()) && y.iter().all(|v| v.is_finite());
            }
            if !finite {
                self.k = k;
                self.stats.rejected += 1;
                h *= 0.25;
                continue;
            }
            let mut err = 0.0;
            for i in 0..n {
                let e = h * (E1 * k[0][i] + E3 * k[2][i] + E4 * k[3][i] + E5 * k[4][i] + E6 * k[5][i] + E7 * k[6][i]);
                let sc = self.opts.atol + self.opts.rtol * x[i].abs().max(y[i].abs());
                err += (e / sc).powi(2);
            }
            let err = (err / n as f64).sqrt();
            if err <= 1.0 {
                // dense output coefficients (contd5)
                let mut r = vec![0.0; 5 * n];
                for i in 0..n {
                    let d = y[i] - x[i];
                    r[i] = x[i];
                    r[n + i] = d;
                    r[2 * n + i] = h * k[0][i] - d;
                    r[3 * n + i] = d - h * k[6][i] - r[2 * n + i];
                    r[4 * n + i] =
                        h * (D1 * k[0][i] + D3 * k[2][i] + D4 * k[3][i] + D5 * k[4][i] + D6 * k[5][i] + D7 * k[6][i]);
                }
                let f_new = k[6].clone();
                self.k = k;
                if let Some(e) = self.accept(Segment { t, h, r }, &y, f_new)? {
                    return Err(e);
                }
                let fac = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
                // A step shortened to land on a communication point or a
                // breakpoint does not shrink the next one: the internal steps
                // do not depend on the communication grid.
                self.h_next = if h < h_wanted { (h * fac).max(h_wanted) } else { h * fac };
                return Ok(());
            }
            self.k = k;
            self.stats.rejected += 1;
            h *= (0.9 * err.powf(-0.2)).clamp(0.2, 0.9);
        }
    }

    /// Stores an accepted step after checking the constraints along it.
    fn accept(&mut self, seg: Segment, y: &[f64], f_new: Vec<f64>) -> Result<Option<SimError>, SimError> {
        let n = self.x.len();
        let (t, h) = (seg.t, seg.h);
        // constraints at the end of the step; locate a crossing on the dense output
        if let Some((ci, _)) = self.check_constraints_at(t + h, y) {
            let mut probe = History::new(self.history.t_start, &self.history.initial);
            probe.push(seg.clone());
            let mut xs = vec![0.0; n];
            let (mut lo, mut hi) = (t, t + h);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                probe.eval(mid, &mut xs);
                if self.check_constraints_at(mid, &xs).is_some() {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            probe.eval(hi, &mut xs);
            let c = self.model.info().constraints[ci];
            let mut vals = vec![0.0; self.model.info().constraints.len()];
            self.fill_delayed(hi, &xs);
            self.model
                .constraints(At { t: self.origin + hi, x: &xs, xd: &self.xd, u: &self.u, pd: &self.pd }, &mut vals);
            return Ok(Some(SimError::Constraint {
                t: self.origin + hi,
                name: c.name,
                message: c.message,
                value: vals[ci],
            }));
        }
        self.history.push(seg);
        self.t = t + h;
        self.x.copy_from_slice(y);
        self.f = Some(f_new);
        self.stats.accepted += 1;
        Ok(None)
    }

    fn rk4_step(&mut self, h: f64) -> Result<(), SimError> {
        let n = self.x.len();
        let t = self.t;
        let x = self.x.clone();
        let f0 = self.derivative_now();
        let mut k2 = vec![0.0; n];
        let mut k3 = vec![0.0; n];
        let mut k4 = vec![0.0; n];
        let xs: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * f0[i]).collect();
        self.rhs(t + 0.5 * h, &xs, &mut k2);
        let xs: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k2[i]).collect();
        self.rhs(t + 0.5 * h, &xs, &mut k3);
        let xs: Vec<f64> = (0..n).map(|i| x[i] + h * k3[i]).collect();
        self.rhs(t + h, &xs, &mut k4);
        let y: Vec<f64> = (0..n).map(|i| x[i] + h / 6.0 * (f0[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])).collect();
        let mut f1 = vec![0.0; n];
        self.rhs(t + h, &y, &mut f1);
        if y.iter().chain(&f1).chain(&k2).chain(&k3).chain(&k4).any(|v| !v.is_finite()) {
            if let Some((i, v)) = self.check_constraints_at(t + h, &y) {
                let c = self.model.info().constraints[i];
                return Err(SimError::Constraint {
                    t: self.origin + t + h,
                    name: c.name,
                    message: c.message,
                    value: v,
                });
            }
            return Err(self.nonfinite_error(t + h, &y));
        }
        let mut r = vec![0.0; 5 * n];
        for i in 0..n {
            let d = y[i] - x[i];
            r[i] = x[i];
            r[n + i] = d;
            r[2 * n + i] = h * f0[i] - d;
            r[3 * n + i] = d - h * f1[i] - r[2 * n + i];
        }
        match self.accept(Segment { t, h, r }, &y, f1)? {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn nonfinite_error(&mut self, t: f64, x: &[f64]) -> SimError {
        if let Some((i, v)) = self.check_constraints_at(t, x) {
            let c = self.model.info().constraints[i];
            return SimError::Constraint { t: self.origin + t, name: c.name, message: c.message, value: v };
        }
        SimError::NonFinite { t: self.origin + t, state: x.to_vec() }
    }

    /// The whole integrator state as bytes (without the model).
    pub fn write(&self, w: &mut Writer) {
        w.str(self.model.info().guid);
        w.f64s(&self.p);
        w.f64s(&self.u);
        w.f64(self.t);
        w.f64s(&self.x);
        match &self.f {
            Some(f) => {
                w.bool(true);
                w.f64s(f);
            }
            None => w.bool(false),
        }
        self.history.write(w);
        w.f64(self.h_next);
        write_options(w, &self.opts);
        w.f64s(&self.breakpoints);
        w.u64(self.stats.accepted);
        w.u64(self.stats.rejected);
        w.u64(self.stats.rhs_evals);
    }

    /// Restores a state written by [`Simulator::write`] for the same model.
    pub fn read(model: &'m dyn Model, r: &mut Reader) -> Result<Self, BytesError> {
        let guid = r.str()?;
        if guid != model.info().guid {
            return Err(BytesError::OtherModel(guid));
        }
        let p = r.f64s()?;
        let u = r.f64s()?;
        let t = r.f64()?;
        let x = r.f64s()?;
        let f = if r.bool()? { Some(r.f64s()?) } else { None };
        let history = History::read(r)?;
        let h_next = r.f64()?;
        let opts = read_options(r)?;
        let breakpoints = r.f64s()?;
        let stats = Stats { accepted: r.u64()?, rejected: r.u64()?, rhs_evals: r.u64()? };
        let info = model.info();
        let n = info.n_states();
        if p.len() != info.params.len()
            || u.len() != info.inputs.len()
            || x.len() != n
            || f.as_ref().is_some_and(|f| f.len() != n)
        {
            return Err(BytesError::Malformed("sizes do not match the model"));
        }
        // the same rules as a new simulator's, field by field
        use crate::dynamics::bytes::{all_finite, finite};
        all_finite("simulator.p", &p)?;
        all_finite("simulator.u", &u)?;
        finite("simulator.t", t)?;
        all_finite("simulator.x", &x)?;
        if let Some(f) = &f {
            all_finite("simulator.f", f)?;
        }
        if !(h_next >= 0.0 && h_next.is_finite()) {
            return Err(BytesError::Invalid(format!("simulator.h_next = {h_next} must be finite and not negative")));
        }
        check_options(&opts).map_err(|e| BytesError::Invalid(format!("simulator options: {e}")))?;
        all_finite("simulator.breakpoints", &breakpoints)?;
        if history.n_states() != n {
            return Err(BytesError::Malformed("history of the wrong size"));
        }
        if !history.is_empty() && (history.end() - t).abs() > 1e-9 * t.abs().max(1.0) {
            return Err(BytesError::Invalid(format!(
                "simulator.t = {t} s, but the history ends at {} s",
                history.end()
            )));
        }
        let pd = model.pd(&p);
        // the parameters (delays within their limits, derived constants finite) as a new simulator checks them
        check_params(model, &p, &pd).map_err(|e| BytesError::Invalid(format!("simulator: {e}")))?;
        Ok(Simulator {
            model,
            pd,
            p,
            u,
            t,
            origin: 0.0,
            x,
            f,
            history,
            h_next,
            opts,
            breakpoints,
            stats,
            xd: vec![0.0; n * info.n_delays()],
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
        })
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
    /// A positive delay, s: the method of steps takes steps no longer than the
    /// shortest delay, so a shorter one would make a millisecond cost more than
    /// 1000 steps. A delay of exactly 0 is allowed (no delay).
    pub const DELAY: (f64, f64) = (1e-6, 100.0);
}

fn within(what: &str, v: f64, (lo, hi): (f64, f64), unit: &str) -> Result<(), SimError> {
    if !(v >= lo && v <= hi) {
        return Err(SimError::Invalid(format!("{what} = {v}{unit} lies outside [{lo:e}, {hi:e}]{unit}")));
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
    if pd.iter().any(|v| !v.is_finite()) {
        return Err(SimError::Invalid("a derived constant is not finite for these parameters".into()));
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

fn write_options(w: &mut Writer, o: &Options) {
    match o.method {
        Method::Dopri5 => {
            w.u32(0);
            w.f64(0.0);
        }
        Method::Rk4 { step } => {
            w.u32(1);
            w.f64(step);
        }
    }
    w.f64(o.rtol);
    w.f64(o.atol);
    w.f64(o.h_max);
}

fn read_options(r: &mut Reader) -> Result<Options, BytesError> {
    let kind = r.u32()?;
    let step = r.f64()?;
    let method = match kind {
        0 => Method::Dopri5,
        1 => Method::Rk4 { step },
        _ => return Err(BytesError::Malformed("unknown integration method")),
    };
    Ok(Options { method, rtol: r.f64()?, atol: r.f64()?, h_max: r.f64()? })
}
