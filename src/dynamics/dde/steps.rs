//! One step of the integrator: the adaptive Dormand-Prince 5(4) pair with
//! its continuous extension (Hairer, Norsett, Wanner, *Solving ODEs I*,
//! Table II.5.2 and eq. (II.6.12)) or classical RK4 with cubic Hermite
//! dense output; an accepted step is checked against the model's
//! constraints along its dense output.

use super::{SimError, Simulator};
use crate::dynamics::history::{History, Segment};
use crate::dynamics::model::At;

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

impl Simulator<'_> {
    /// The fault of constraint `i` with value `v`, reported at time `ts` (s since the origin).
    fn constraint_error(&self, ts: f64, i: usize, v: f64) -> SimError {
        let c = self.model.info().constraints[i];
        SimError::Constraint { t: self.origin + ts, name: c.name, message: c.message, value: v }
    }

    /// The first constraint that is not positive at `(ts, xs)`, as the fault reported at `report_t`.
    pub(super) fn violation(&mut self, ts: f64, xs: &[f64], report_t: f64) -> Option<SimError> {
        self.check_constraints_at(ts, xs).map(|(i, v)| self.constraint_error(report_t, i, v))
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

    pub(super) fn dopri_step(&mut self, h_lim: f64) -> Result<(), SimError> {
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
                // the step cannot be taken: a constraint crossed within it is the reason
                if let Some(e) = y_computed.then(|| self.violation(t + h, &y, t)).flatten() {
                    return Err(e);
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
                self.rhs(t + c * h, &xs, &mut k[s + 1]);
                if k[s + 1].iter().any(|v| !v.is_finite()) {
                    finite = false;
                    break;
                }
            }
            if finite {
                for i in 0..n {
                    y[i] = x[i] + h * (A71 * k[0][i] + A73 * k[2][i] + A74 * k[3][i] + A75 * k[4][i] + A76 * k[5][i]);
                }
                y_computed = true;
                self.rhs(t + h, &y, &mut k[6]);
                finite = k[6].iter().all(|v| v.is_finite()) && y.iter().all(|v| v.is_finite());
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
                // dense output (contd5): the Hermite part and the fifth coefficient
                let mut seg = Segment::hermite(t, h, &x, &y, &k[0], &k[6]);
                for i in 0..n {
                    seg.r[4 * n + i] =
                        h * (D1 * k[0][i] + D3 * k[2][i] + D4 * k[3][i] + D5 * k[4][i] + D6 * k[5][i] + D7 * k[6][i]);
                }
                let f_new = k[6].clone();
                self.k = k;
                self.accept(seg, &y, f_new)?;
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

    /// Stores an accepted step after checking the constraints along it; a
    /// constraint that fails within it is the fault, located on the step's
    /// dense output.
    fn accept(&mut self, seg: Segment, y: &[f64], f_new: Vec<f64>) -> Result<(), SimError> {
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
            let mut vals = vec![0.0; self.model.info().constraints.len()];
            self.fill_delayed(hi, &xs);
            self.model
                .constraints(At { t: self.origin + hi, x: &xs, xd: &self.xd, u: &self.u, pd: &self.pd }, &mut vals);
            return Err(self.constraint_error(hi, ci, vals[ci]));
        }
        self.history.push(seg);
        self.t = t + h;
        self.x.copy_from_slice(y);
        self.f = Some(f_new);
        self.stats.accepted += 1;
        Ok(())
    }

    pub(super) fn rk4_step(&mut self, h: f64) -> Result<(), SimError> {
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
            return Err(self.nonfinite_error(t + h, &y));
        }
        self.accept(Segment::hermite(t, h, &x, &y, &f0, &f1), &y, f1)
    }

    /// The fault of a state that is not finite at `t`: a constraint it violates, if one does.
    fn nonfinite_error(&mut self, t: f64, x: &[f64]) -> SimError {
        self.violation(t, x, t).unwrap_or_else(|| SimError::NonFinite { t: self.origin + t, state: x.to_vec() })
    }
}
