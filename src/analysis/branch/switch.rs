//! Branch switching at a period doubling (DDE-BIFTOOL's `DoublePsol`): the
//! orbit at the located period doubling, of period `T`, written as an orbit
//! of period `2 T` (its harmonics become the even harmonics at half the
//! frequency), is a solution of the doubled balance whose Jacobian is block
//! diagonal in the even and odd harmonics; at the period doubling the odd
//! block is singular, and its null vector is the Floquet eigenfunction of the
//! multiplier -1 (which is `2 T`-periodic and changes sign over `T`). The
//! first orbit of the new branch is the doubled orbit plus a small multiple
//! of that vector, solved with its first (odd) harmonic pinned and the
//! parameter free, in the time shift at which that harmonic is a pure
//! cosine; from there the branch is continued as any other.

use nalgebra::{DMatrix, DVector};

use super::start::Start;
use super::{curve, events, Branch, BranchError, End, Family, Options, Raw, SpecialKind};
use crate::analysis::harmonic::{self, Balance};
use crate::dynamics::model::Model;
use crate::dynamics::params::with;

/// The coefficients shifted in time by `phi / omega`: harmonic `k` rotated by `k phi`.
fn rotate(a: &mut [DVector<f64>], n: usize, phi: f64) {
    for c in a.iter_mut() {
        for k in 1..=n {
            let (s, co) = (k as f64 * phi).sin_cos();
            let (x, y) = (c[k], c[n + k]);
            c[k] = x * co + y * s;
            c[n + k] = -x * s + y * co;
        }
    }
}

/// The branch of period-doubled orbits born at the first period doubling of
/// `primary`, continued within `opts.range`.
pub fn period_doubled(
    model: &dyn Model,
    primary: &Branch,
    opts: &Options,
    progress: impl FnMut(usize),
) -> Result<Branch, BranchError> {
    let (lo, hi) = (opts.range.0.min(opts.range.1), opts.range.0.max(opts.range.1));
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(BranchError::Range(opts.range.0, opts.range.1));
    }
    let sp = primary
        .special
        .iter()
        .find(|s| s.kind == SpecialKind::PeriodDoubling)
        .ok_or_else(|| BranchError::NoPeriodDoubling {
            param: primary.hopf.param.clone(),
            end: primary.points.last().map_or(primary.hopf.critical, |o| o.param),
            why: primary.end.reason(),
        })?
        .clone();
    let hopf = &primary.hopf;
    let (p, index) = (&hopf.params, hopf.param_index);
    let at = primary.at(model, sp.param, 0).ok_or_else(|| {
        BranchError::Switch(format!("the orbit at the period doubling ({} = {}) was not solved", hopf.param, sp.param))
    })?;
    let r = &at.response;
    let (n, ns) = (r.harmonics, r.coefficients.len());
    let n2 = 2 * n;
    let nb2 = 2 * n2 + 1;
    // the orbit as one of twice the period
    let mut a: Vec<DVector<f64>> = r
        .coefficients
        .iter()
        .map(|c| {
            let mut d = DVector::<f64>::zeros(nb2);
            d[0] = c[0];
            for k in 1..=n {
                d[2 * k] = c[k];
                d[n2 + 2 * k] = c[n + k];
            }
            d
        })
        .collect();
    let omega = r.omega / 2.0;
    let bal = Balance::new(model, n2);
    let q = with(p, index, sp.param);
    let e = bal.eval(&q, omega, &a, true);
    // the null vector of the odd block: the eigenfunction of the multiplier -1
    let odd: Vec<usize> =
        (0..ns).flat_map(|s| (1..=n2).step_by(2).flat_map(move |k| [s * nb2 + k, s * nb2 + n2 + k])).collect();
    let m = DMatrix::from_fn(odd.len(), odd.len(), |i, j| e.jac[(odd[i], odd[j])]);
    if m.iter().any(|v| !v.is_finite()) {
        return Err(BranchError::Switch("the balance's Jacobian is not finite at the period doubling".into()));
    }
    let svd = m.svd(false, true);
    let vt = svd.v_t.ok_or_else(|| BranchError::Switch("no singular vectors".into()))?;
    let (kmin, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold((0, f64::INFINITY), |(bk, bv), (k, &v)| if v < bv { (k, v) } else { (bk, bv) });
    let mut v = vec![DVector::<f64>::zeros(nb2); ns];
    for (i, &k) in odd.iter().enumerate() {
        v[k / nb2][k % nb2] = vt[(kmin, i)];
    }
    // the phase state: the largest first harmonic of the eigenfunction relative to the state's amplitude
    let first = |c: &DVector<f64>| c[1].hypot(c[n2 + 1]);
    let state = (0..ns)
        .max_by(|&x, &y| {
            (first(&v[x]) / r.amplitude[x].max(1e-300)).total_cmp(&(first(&v[y]) / r.amplitude[y].max(1e-300)))
        })
        .unwrap_or(0);
    if !(first(&v[state]) > 0.0) {
        return Err(BranchError::Switch("the eigenfunction of the multiplier -1 has no first harmonic".into()));
    }
    // the time shift at which its first harmonic in that state is a pure cosine
    let phi = v[state][n2 + 1].atan2(v[state][1]);
    rotate(&mut a, n2, phi);
    rotate(&mut v, n2, phi);
    // a first odd harmonic of a thousandth of the orbit's largest amplitude
    // (not of the phase state's own: a direction at rest on the orbit, an
    // invariant plane across it, has none, and the switch went nowhere)
    let size = r.amplitude.iter().copied().fold(0.0, f64::max);
    let eps = 1e-3 * size / v[state][1];
    let guess: Vec<DVector<f64>> = a.iter().zip(&v).map(|(x, y)| x + y * eps).collect();
    let nb = bal.nb();
    let (a1, w1, q1) =
        harmonic::solve_free(&bal, &q, guess, omega, &[state * nb + 1, state * nb + n2 + 1], Some(index))
            .map_err(BranchError::Start)?;
    let odd0 = super::start::odd_part(a1[state].as_slice(), n2);
    let first = Raw { mu: q1[index], a: a1, omega: w1, n: n2, seen: None };
    let start = Start { first, n: n2, amp0: 0.0, odd0: Some(odd0) };
    let (raws, end) = curve::follow(model, hopf, state, opts, (lo, hi), start, progress);
    let (mut points, end, resolution) = super::resolution::resolved(model, hopf, &raws, opts, end)?;
    let mut end = end.unwrap_or(End::MaxPoints);
    let mut special = events::special_points(model, &mut points, opts.ignore_constraints, &mut end);
    let fam = Family { model, p, index, state };
    events::locate(&fam, &raws, &mut special, resolution.nodes, &mut end);
    Ok(Branch { hopf: hopf.clone(), phase_state: state, points, special, end, switched: Some(sp), resolution })
}
