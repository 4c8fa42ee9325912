//! The first orbit of a branch from a Hopf point (DDE-BIFTOOL calls this
//! step `dde_psol_from_hopf`): a small amplitude from the normal form,
//! solved by harmonic balance with the amplitude pinned and the parameter
//! free.

use nalgebra::DVector;

use super::events::{margin, margin_at};
use super::{BranchError, Options, Raw};
use crate::analysis::harmonic::series::tail;
use crate::analysis::harmonic::{self, Balance};
use crate::analysis::hopf::HopfPoint;
use crate::dynamics::model::Model;
use crate::dynamics::params::with;

/// The state whose first harmonic fixes the phase: the largest `|q_i|` relative to its amplitude law.
pub(super) fn phase_state(h: &HopfPoint) -> usize {
    let ratio = |k: usize| h.q[k].norm() / h.amplitude[k].max(1e-300);
    (0..h.q.len()).max_by(|&a, &b| ratio(a).total_cmp(&ratio(b))).unwrap_or(0)
}

/// Where a branch starts.
pub(super) struct Start {
    /// The first orbit next to the Hopf point.
    pub first: Raw,
    /// Its number of harmonics.
    pub n: usize,
    /// The amplitude of the phase state it was started with: an orbit far
    /// below it marks the branch's return to a Hopf point.
    pub amp0: f64,
    /// For a branch switched onto at a period doubling, the size of the odd
    /// harmonics of the phase state at the start ([`odd_part`]): an orbit
    /// far below it has rejoined the branch of half its period.
    pub odd0: Option<f64>,
}

/// The size of the odd harmonics of one state's coefficients
/// `[a0, a1..aN, b1..bN]`: zero on an orbit of half the period.
pub(super) fn odd_part(c: &[f64], n: usize) -> f64 {
    (1..=n).step_by(2).map(|k| c[k] * c[k] + c[n + k] * c[n + k]).sum::<f64>().sqrt()
}

/// The first orbit next to `hopf` within a range of width `width`.
pub(super) fn first_orbit(
    model: &dyn Model,
    hopf: &HopfPoint,
    opts: &Options,
    width: f64,
) -> Result<Start, BranchError> {
    let index = hopf.param_index;
    let p = hopf.params.clone();
    let state = phase_state(hopf);
    // the first orbit: a small amplitude from the normal form, solved with the
    // amplitude pinned and the parameter free
    let mut n = opts.harmonics.max(2);
    let solve_first = |n: usize, d: f64| -> Result<Raw, BranchError> {
        let bal = Balance::new(model, n);
        let nb = bal.nb();
        let amp = hopf.amplitude[state] * d.sqrt();
        let a: Vec<DVector<f64>> = harmonic::hopf_guess(hopf, state, amp, n)
            .coefficients
            .iter()
            .map(|c| DVector::from_column_slice(c))
            .collect();
        let mu = hopf.critical + if hopf.above { d } else { -d };
        let (a, omega, q) = harmonic::solve_free(
            &bal,
            &with(&p, index, mu),
            a,
            hopf.omega,
            &[state * nb + 1, state * nb + n + 1],
            Some(index),
        )
        .map_err(BranchError::Start)?;
        Ok(Raw { mu: q[index], a, omega, n, seen: None })
    };
    // a parameter offset of 1e-4 of the range, made smaller while the first
    // orbit moves a constraint of the model by more than a tenth of its value
    // at the equilibrium (a nearly degenerate Hopf point has large orbits
    // close to it)
    let at_rest = margin_at(model, &hopf.params, &hopf.equilibrium);
    let mut d = 1e-4 * width;
    // next to a nearly degenerate Hopf point (l1 near 0, a Bautin point
    // close by) the normal form's amplitude for that offset is large and
    // the orbit there may not be solvable from it (delayed_pd physical at
    // k_d = 208 V s/m: a singular Jacobian): smaller offsets, where the
    // normal form holds, until one is
    let mut first = solve_first(n, d);
    for _ in 0..4 {
        if first.is_ok() {
            break;
        }
        d /= 100.0;
        first = solve_first(n, d);
    }
    let mut first = first?;
    for _ in 0..6 {
        let moved = match (
            at_rest,
            margin(model, &with(&p, index, first.mu), &harmonic::finish(model, first.omega, n, first.a.clone())),
        ) {
            (Some((g0, _)), Some((g, _))) => g < 0.9 * g0,
            _ => false,
        };
        if !moved {
            break;
        }
        d /= 100.0;
        first = solve_first(n, d)?;
    }
    while tail(&harmonic::finish(model, first.omega, n, first.a.clone())) > opts.tail && n < opts.max_harmonics {
        n = (n + n / 2).min(opts.max_harmonics);
        first = solve_first(n, d)?;
    }
    let amp0 = hopf.amplitude[state] * d.sqrt();
    Ok(Start { first, n, amp0, odd0: None })
}
