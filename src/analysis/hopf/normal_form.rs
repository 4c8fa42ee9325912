//! `c1` of the Poincare normal form at a Hopf point from the generated
//! second and third derivatives, `c1 = p^H [C(Q, Q, Q̄) + B(Q̄, H20) +
//! 2 B(Q, H11)] / 2` on the stacked argument (for ODEs Kuznetsov, *Elements
//! of Applied Bifurcation Theory*, eq. (3.20); for delay equations the same
//! through the characteristic matrix).

use nalgebra::{DMatrix, DVector};

use super::HopfError;
use crate::analysis::spectrum::Linearization;
use crate::dynamics::model::{At, Model, C64};

/// `Q = [v, v e^{-lambda tau_1}, ...]`: a vector on the stacked argument for
/// the eigenfunction `e^{lambda theta} v`.
pub fn stacked(v: &DVector<C64>, lambda: C64, delays: &[f64]) -> Vec<C64> {
    let mut out: Vec<C64> = v.iter().copied().collect();
    for &tau in delays {
        let e = (-lambda * tau).exp();
        out.extend(v.iter().map(|z| z * e));
    }
    out
}

/// `c1` of the Poincare normal form for eigenvectors `q`, `p` (normalised by
/// `p^H Delta'(i omega) q = 1`) at the equilibrium `x` of the parameters
/// `params` (any equilibrium: one on a branch past a fold, too).
pub fn cubic_coefficient(
    model: &dyn Model,
    params: &[f64],
    x: &[f64],
    lin: &Linearization,
    omega: f64,
    q: &DVector<C64>,
    p: &DVector<C64>,
) -> Result<C64, HopfError> {
    let info = model.info();
    let n = info.n_states();
    let pd = model.pd(params);
    let xd = model.constant_history(x);
    let u = info.default_inputs(params);
    let iw = C64::new(0.0, omega);
    let qq = stacked(q, iw, &lin.delays);
    let qb: Vec<C64> = qq.iter().map(|z| z.conj()).collect();
    let mut b_qq = vec![C64::new(0.0, 0.0); n];
    let mut b_qqb = vec![C64::new(0.0, 0.0); n];
    let at = At { t: 0.0, x, xd: &xd, u: &u, pd: &pd };
    model.bilinear(at, &qq, &qq, &mut b_qq);
    model.bilinear(at, &qq, &qb, &mut b_qqb);
    let solve = |m: DMatrix<C64>, rhs: &[C64]| -> Option<DVector<C64>> {
        crate::analysis::lu::Lu::new(&m).map(|lu| lu.solve(&DVector::from_column_slice(rhs)))
    };
    let name = info.full_name();
    let h20 = solve(lin.char_matrix(iw * 2.0), &b_qq).ok_or_else(|| HopfError::Refinement(name.clone(), omega))?;
    let h11 =
        solve(lin.char_matrix(C64::new(0.0, 0.0)), &b_qqb).ok_or_else(|| HopfError::Refinement(name.clone(), omega))?;
    let h20s = stacked(&h20, iw * 2.0, &lin.delays);
    let h11s = stacked(&h11, C64::new(0.0, 0.0), &lin.delays);
    let mut c = vec![C64::new(0.0, 0.0); n];
    let mut b1 = vec![C64::new(0.0, 0.0); n];
    let mut b2 = vec![C64::new(0.0, 0.0); n];
    model.trilinear(at, &qq, &qq, &qb, &mut c);
    model.bilinear(at, &qb, &h20s, &mut b1);
    model.bilinear(at, &qq, &h11s, &mut b2);
    let g: Vec<C64> = (0..n).map(|i| c[i] + b1[i] + b2[i] * 2.0).collect();
    let s: C64 = p.iter().zip(&g).map(|(pi, gi)| pi.conj() * gi).sum();
    Ok(s * 0.5)
}
