//! The continuation of the orbits: the curve `F(A, omega, mu) = 0` of the
//! harmonic balance with the phase condition, followed by pseudo-arclength
//! steps with the number of harmonics raised where an orbit needs them.

use nalgebra::{DMatrix, DVector};

use super::events::margin;
use super::start::Start;
use super::{End, Family, Options, Raw};
use crate::analysis::continuation::{self, Curve, Evaluation, Flow, Options as StepOptions};
use crate::analysis::harmonic::series::{pad_to, tail};
use crate::analysis::harmonic::{self, Balance, Extra, Response};
use crate::analysis::hopf::HopfPoint;
use crate::dynamics::model::Model;
use crate::dynamics::params::with;

/// The orbit curve `F(A, omega, mu) = 0`: the harmonic balance and the phase
/// condition `b_1(state) = 0`, in `y = (A, omega, mu)`.
struct OrbitCurve<'a, 'm> {
    bal: Balance<'m>,
    p: &'a [f64],
    index: usize,
    state: usize,
    /// Scale of mu (the range).
    mu_scale: f64,
}

impl OrbitCurve<'_, '_> {
    fn unknowns(&self) -> usize {
        self.bal.model.info().n_states() * self.bal.nb()
    }

    fn pack(&self, a: &[DVector<f64>], omega: f64, mu: f64) -> DVector<f64> {
        let m = self.unknowns();
        let mut y = DVector::<f64>::zeros(m + 2);
        y.rows_mut(0, m).copy_from(&harmonic::flat(a));
        y[m] = omega;
        y[m + 1] = mu;
        y
    }

    fn unpack(&self, y: &DVector<f64>) -> (Vec<DVector<f64>>, f64, f64) {
        let m = self.unknowns();
        let nb = self.bal.nb();
        (harmonic::unflat(&y.rows(0, m).into_owned(), m / nb, nb), y[m], y[m + 1])
    }

    fn phase_index(&self) -> usize {
        self.state * self.bal.nb() + self.bal.n + 1
    }
}

impl Curve for OrbitCurve<'_, '_> {
    fn evaluate(&self, y: &DVector<f64>) -> Option<Evaluation> {
        let (a, omega, mu) = self.unpack(y);
        if !(omega > 0.0) || !mu.is_finite() || y.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let q = with(self.p, self.index, mu);
        let e = self.bal.eval(&q, omega, &a, true);
        if e.r.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let m = self.unknowns();
        let mut residual = DVector::<f64>::zeros(m + 1);
        residual.rows_mut(0, m).copy_from(&e.r);
        residual[m] = y[self.phase_index()];
        let mut j = DMatrix::<f64>::zeros(m + 1, m + 2);
        j.view_mut((0, 0), (m, m)).copy_from(&e.jac);
        let hw = 1e-6 * omega.abs().max(1.0);
        j.set_column(m, &extend(harmonic::column(&self.bal, &q, omega, &a, Extra::Omega { forcing: None }, hw)));
        let hm = 1e-6 * mu.abs().max(1e-6 * self.mu_scale).max(1e-12);
        j.set_column(m + 1, &extend(harmonic::column(&self.bal, &q, omega, &a, Extra::Param(self.index), hm)));
        j[(m, self.phase_index())] = 1.0;
        Some(Evaluation { residual, jacobian: j, tolerance: 1e-11 * e.scale.max(1e-300) })
    }

    /// Each state's coefficients by their current size, omega by itself, mu by the range.
    fn scales(&self, y: &DVector<f64>) -> DVector<f64> {
        let (a, omega, _) = self.unpack(y);
        let mut sc = DVector::<f64>::zeros(y.len());
        harmonic::coefficient_scales(&a, &mut sc);
        let m = self.unknowns();
        sc[m] = omega.abs().max(1e-300);
        sc[m + 1] = self.mu_scale;
        sc
    }
}

/// A residual column with a zero for the phase row.
fn extend(c: DVector<f64>) -> DVector<f64> {
    let mut v = DVector::<f64>::zeros(c.len() + 1);
    v.rows_mut(0, c.len()).copy_from(&c);
    v
}

/// The orbits from `start` to where the branch ends within `(lo, hi)`, and
/// why it ends, the phase fixed by the first harmonic of `state`; the orbit
/// past an end of the range is moved onto it.
/// `progress` sees the number of orbits found.
pub(super) fn follow(
    model: &dyn Model,
    hopf: &HopfPoint,
    state: usize,
    opts: &Options,
    (lo, hi): (f64, f64),
    start: Start,
    mut progress: impl FnMut(usize),
) -> (Vec<Raw>, Option<End>) {
    let Start { first, mut n, amp0, odd0 } = start;
    let (p, index) = (&hopf.params, hopf.param_index);
    let width = hi - lo;
    let mut raws: Vec<Raw> = vec![first];
    let mut end: Option<End> = None;
    // the direction of growing amplitude, then the last secant
    let mut orientation: Option<DVector<f64>> = None;
    let mut step = opts.step;
    while end.is_none() {
        let bal = Balance::new(model, n);
        let curve = OrbitCurve { bal, p, index, state, mu_scale: width };
        let last = raws.last().expect("the first orbit");
        let start = curve.pack(&pad_to(&last.a, last.n, n), last.omega, last.mu);
        let towards = match &orientation {
            Some(o) => o.clone(),
            None => {
                let mut t = DVector::<f64>::zeros(start.len());
                t[state * curve.bal.nb() + 1] = 1.0;
                t
            }
        };
        let mut more_harmonics = false;
        let mut stop: Option<End> = None;
        let found_before = raws.len();
        let copts = StepOptions {
            step,
            max_step: opts.max_step,
            max_points: opts.max_points.saturating_sub(raws.len()) + 1,
            ..StepOptions::default()
        };
        // the response and margin of every new point, made once for the checks and kept
        let mut seen: Vec<(Response, Option<(f64, usize)>)> = Vec::new();
        // (parameter, period) of the last orbits, for the homoclinic test
        let mut recent: Vec<(f64, f64)> = raws
            .iter()
            .rev()
            .take(super::HOMOCLINIC_WINDOW)
            .rev()
            .map(|r| (r.mu, 2.0 * std::f64::consts::PI / r.omega))
            .collect();
        let (points, failed) = continuation::follow_partial(&curve, start, &towards, copts, |y| {
            let (a, omega, mu) = curve.unpack(y);
            let r = harmonic::finish(model, omega, n, a);
            let g = margin(model, &with(p, index, mu), &r);
            recent.push((mu, r.period()));
            let flow = if tail(&r) > opts.tail {
                more_harmonics = true;
                Flow::Stop
            } else if mu < lo || mu > hi {
                stop = Some(End::Range);
                Flow::Stop
            } else if r.period() > opts.max_period_ratio * hopf.period {
                stop = Some(End::Period(r.period()));
                Flow::Stop
            } else if super::unbounded_period(&recent, width, hopf.period) {
                stop = Some(End::Homoclinic(mu, r.period()));
                Flow::Stop
            } else if r.amplitude[state] < 0.1 * amp0 {
                stop = Some(End::Hopf);
                Flow::Stop
            } else if odd0.is_some_and(|o| super::start::odd_part(&r.coefficients[state], n) < 0.1 * o) {
                stop = Some(End::Rejoined);
                Flow::Stop
            } else if !opts.ignore_constraints && g.is_some_and(|(g, _)| g <= 0.0) {
                // outside the domain: this orbit is kept as evidence, the branch ends
                stop = Some(End::Constraint(String::new()));
                Flow::Stop
            } else {
                progress(found_before + 1);
                Flow::Continue
            };
            seen.push((r, g));
            flow
        });
        let dim = points.first().map_or(0, |y| y.len());
        // the new points (the first is the start, already kept)
        for (y, made) in points.iter().skip(1).zip(seen) {
            let (a, omega, mu) = curve.unpack(y);
            raws.push(Raw { mu, a, omega, n, seen: Some(made) });
        }
        if points.len() >= 2 {
            orientation = Some(&points[points.len() - 1] - &points[points.len() - 2]);
        }
        if more_harmonics {
            // re-solve the last orbit at its parameter with more harmonics
            raws.pop();
            let n_new = (n + n / 2).max(n + 2);
            if n_new > opts.max_harmonics {
                end = Some(End::Harmonics(opts.max_harmonics));
                break;
            }
            // the secant at the old resolution, padded
            if let Some(o) = &orientation {
                let m_old = dim - 2;
                let ns = model.info().n_states();
                let a_o = harmonic::unflat(&o.rows(0, m_old).into_owned(), ns, 2 * n + 1);
                let mut y = DVector::<f64>::zeros(ns * (2 * n_new + 1) + 2);
                y.rows_mut(0, ns * (2 * n_new + 1)).copy_from(&harmonic::flat(&pad_to(&a_o, n, n_new)));
                let len = y.len();
                y[len - 2] = o[m_old];
                y[len - 1] = o[m_old + 1];
                orientation = Some(y);
            }
            n = n_new;
            step = (step / 2.0).max(1e-4);
            continue;
        }
        if let Some(s) = stop {
            end = Some(s);
        } else if let Some(e) = failed {
            end = Some(End::Continuation(e.to_string()));
        } else if raws.len() >= opts.max_points {
            end = Some(End::MaxPoints);
        } else if points.len() <= 1 {
            end = Some(End::Continuation("no step could be taken".into()));
        }
    }
    let fam = Family { model, p, index, state };
    // the point past the end of the range is moved onto it
    if end == Some(End::Range) {
        if let Some(last) = raws.pop() {
            let target = if last.mu > hi { hi } else { lo };
            match fam.at_param(&last, target) {
                Some(r) => raws.push(r),
                None => raws.push(last),
            }
        }
    }
    (raws, end)
}
