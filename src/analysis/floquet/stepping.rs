//! The fundamental matrix of the discretised variational equation over one
//! period: classical RK4 (the block-sparse or, up to `DENSE_MAX`, dense
//! product by `Psi(t)`) or, where the history's stiffness would hold RK4 to
//! tiny steps, the L-stable 3-stage Radau IIA method, chosen by their
//! estimated work.

use nalgebra::DMatrix;

use super::{Chain, Discretisation, FloquetError, Multipliers, PeriodicSystem};

/// Up to this dimension RK4 multiplies by `Psi` as a dense matrix (one small
/// product a stage beats the block-sparse apply's many short loops).
pub(super) const DENSE_MAX: usize = 64;

/// Classical RK4 for the fundamental matrix of `X' = F(t) X`, `X(0) = I`,
/// over `steps` steps of `h`: `coefficients(t)` prepares `F(t)` (the one at a
/// step's end starts the next step), `mul(F, X, out)` sets `out = F X`.
pub(super) fn rk4<C>(
    dim: usize,
    steps: usize,
    h: f64,
    coefficients: impl Fn(f64) -> Result<C, FloquetError>,
    mul: impl Fn(&C, &DMatrix<f64>, &mut DMatrix<f64>),
) -> Result<DMatrix<f64>, FloquetError> {
    let mut x = DMatrix::<f64>::identity(dim, dim);
    let mut k = DMatrix::<f64>::zeros(dim, dim);
    let mut stage = DMatrix::<f64>::zeros(dim, dim);
    let mut acc = DMatrix::<f64>::zeros(dim, dim);
    let mut c0 = coefficients(0.0)?;
    // stage = x + a k and acc = b acc + c k in one pass
    let fused = |stage: &mut DMatrix<f64>,
                 acc: &mut DMatrix<f64>,
                 x: &DMatrix<f64>,
                 k: &DMatrix<f64>,
                 a: f64,
                 b: f64,
                 c: f64| {
        let lanes = stage.as_mut_slice().iter_mut().zip(acc.as_mut_slice()).zip(x.as_slice().iter().zip(k.as_slice()));
        for ((st, ac), (&xi, &ki)) in lanes {
            *st = xi + a * ki;
            *ac = b * *ac + c * ki;
        }
    };
    for s in 0..steps {
        crate::dynamics::interrupt::check();
        let t = s as f64 * h;
        let cm = coefficients(t + h / 2.0)?;
        let c1 = coefficients(t + h)?;
        mul(&c0, &x, &mut k);
        fused(&mut stage, &mut acc, &x, &k, h / 2.0, 0.0, 1.0);
        mul(&cm, &stage, &mut k);
        fused(&mut stage, &mut acc, &x, &k, h / 2.0, 1.0, 2.0);
        mul(&cm, &stage, &mut k);
        fused(&mut stage, &mut acc, &x, &k, h, 1.0, 2.0);
        mul(&c1, &stage, &mut k);
        for ((xi, &ai), &ki) in x.as_mut_slice().iter_mut().zip(acc.as_slice()).zip(k.as_slice()) {
            *xi += h / 6.0 * (ai + ki);
        }
        c0 = c1;
    }
    if x.iter().any(|v| !v.is_finite()) {
        return Err(FloquetError::NonFinite(h * steps as f64));
    }
    Ok(x)
}

/// RK4 is replaced by Radau IIA when the stiffness of a short delay's
/// history would make RK4's estimated work this many times Radau's.
pub(super) const RADAU_FROM: f64 = 1.5;

/// Radau IIA (order 5) takes this many of RK4's smooth steps in one. Measured
/// on aero_lift's forced response (H = 25 kN, f = 10 Hz, t_p = 5e-5 to 1e-3
/// s, Chebyshev 12 nodes), the largest multipliers' distance to RK4's at its
/// stable step: 1x 3e-13, 2x 2e-13, 4x 5e-12, 8x 2e-10 (the order-5 factor
/// of 32 per doubling).
pub(super) const RADAU_STEPS_PER_RK4: f64 = 4.0;

/// The cost of one of Radau's LU and solve flops in RK4's dense-product flops
/// (measured with examples on aero_lift, 12 and 16 nodes: 2.2-3).
pub(super) const RADAU_FLOP_COST: f64 = 2.5;

/// The cost of one of RK4's block-sparse flops in dense-product flops (measured).
pub(super) const RK4_FLOP_COST: f64 = 10.0;

impl PeriodicSystem<'_> {
    /// `Psi(t)` as a dense matrix (not transposed) from the coefficients `a`.
    fn dense(&self, chain: &Chain, a: &[DMatrix<f64>], dim: usize) -> DMatrix<f64> {
        let n = self.n;
        let mut psi = DMatrix::<f64>::zeros(dim, dim);
        psi.rows_mut(0, n).copy_from(&self.first_row(chain, a, dim));
        for (i, row) in chain.rows.iter().enumerate() {
            for &(j, w) in row {
                for c in 0..n {
                    psi[((i + 1) * n + c, j * n + c)] += w;
                }
            }
        }
        psi
    }

    /// The first block row of `Psi(t)` (`n x dim`): `A_0 y(t) + sum_k A_k
    /// y(t - tau_k)` with `y(t - tau_k) = sum_j w_j node_j`.
    pub(super) fn first_row(&self, chain: &Chain, a: &[DMatrix<f64>], dim: usize) -> DMatrix<f64> {
        let n = self.n;
        let mut top = DMatrix::<f64>::zeros(n, dim);
        top.view_mut((0, 0), (n, n)).copy_from(&a[0]);
        for (taps, &k) in chain.taps.iter().zip(&chain.which) {
            for &(j, w) in taps {
                let mut block = top.view_mut((0, j * n), (n, n));
                block += &a[k] * w;
            }
        }
        top
    }

    /// The chain's rows as one matrix `W` (`nodes x (nodes + 1)`, node 0 the
    /// current state): `Psi` below its first block row is `W (x) I_n`.
    pub(super) fn chain_rows(&self, chain: &Chain) -> DMatrix<f64> {
        let mut w = DMatrix::<f64>::zeros(chain.nodes, chain.nodes + 1);
        for (i, row) in chain.rows.iter().enumerate() {
            for &(j, v) in row {
                w[(i, j)] += v;
            }
        }
        w
    }

    /// `(Psi Phi)^T` from `x = Phi^T` in two products: the first block row
    /// `x T^T`, and the chain `(W (x) I_n)`, which on the transpose is `V W^T`
    /// for `V` the same memory as `x` seen as a `(dim n) x (nodes + 1)`
    /// matrix (node `j`'s `n` columns of `x` are its contiguous column `j`).
    /// `2 dim n (dim + nodes (nodes + 1))` flops instead of the dense `2 dim^3`.
    pub(super) fn apply_dense(
        &self,
        w_t: &DMatrix<f64>,
        top_t: &DMatrix<f64>,
        x: &DMatrix<f64>,
        out: &mut DMatrix<f64>,
    ) {
        let n = self.n;
        let dim = x.nrows();
        // (a few columns: by columns of x, each read once for all of them)
        let (xs, ts) = (x.as_slice(), top_t.as_slice());
        let (top, _) = out.as_mut_slice().split_at_mut(dim * n);
        top.fill(0.0);
        for r in 0..dim {
            let xr = &xs[r * dim..(r + 1) * dim];
            for c in 0..n {
                let w = ts[c * dim + r];
                if w != 0.0 {
                    for (o, &v) in top[c * dim..(c + 1) * dim].iter_mut().zip(xr) {
                        *o += w * v;
                    }
                }
            }
        }
        let (nodes1, nodes) = (w_t.nrows(), w_t.ncols());
        if nodes == 0 {
            return;
        }
        let v = nalgebra::DMatrixView::from_slice(x.as_slice(), dim * n, nodes1);
        let mut lower = nalgebra::DMatrixViewMut::from_slice(&mut out.as_mut_slice()[dim * n..], dim * n, nodes);
        lower.gemm(1.0, &v, w_t, 0.0);
    }

    /// The monodromy matrix by the 3-stage Radau IIA method (order 5,
    /// L-stable, stiffly accurate: Hairer & Wanner, *Solving ODEs II*,
    /// Table IV.5.6) with steps near `h`: each step solves the stage system
    /// `(I - h (A (x) I) diag(Psi(t + c_j h))) X = 1 (x) Phi` and keeps the last
    /// stage. The stiff modes of a short delay's history are damped as they
    /// should be, whatever the step.
    pub(super) fn radau(
        &self,
        chain: &Chain,
        d: Discretisation,
        dim: usize,
        h: f64,
    ) -> Result<Multipliers, FloquetError> {
        let s6 = 6f64.sqrt();
        let c = [(4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0];
        let a = [
            [(88.0 - 7.0 * s6) / 360.0, (296.0 - 169.0 * s6) / 1800.0, (-2.0 + 3.0 * s6) / 225.0],
            [(296.0 + 169.0 * s6) / 1800.0, (88.0 + 7.0 * s6) / 360.0, (-2.0 - 3.0 * s6) / 225.0],
            [(16.0 - s6) / 36.0, (16.0 + s6) / 36.0, 1.0 / 9.0],
        ];
        let steps = (self.period / h).ceil() as usize;
        let h = self.period / steps as f64;
        let mut phi = DMatrix::<f64>::identity(dim, dim);
        let mut m = DMatrix::<f64>::zeros(3 * dim, 3 * dim);
        let mut rhs = DMatrix::<f64>::zeros(3 * dim, dim);
        for s in 0..steps {
            crate::dynamics::interrupt::check();
            let t = s as f64 * h;
            let psi: Vec<DMatrix<f64>> = c
                .iter()
                .map(|&cj| Ok(self.dense(chain, &self.coefficients_at(t + cj * h)?, dim)))
                .collect::<Result<_, FloquetError>>()?;
            m.fill(0.0);
            for i in 0..3 {
                for j in 0..3 {
                    let mut block = m.view_mut((i * dim, j * dim), (dim, dim));
                    block.copy_from(&(&psi[j] * (-h * a[i][j])));
                }
                for r in 0..dim {
                    m[(i * dim + r, i * dim + r)] += 1.0;
                }
                rhs.view_mut((i * dim, 0), (dim, dim)).copy_from(&phi);
            }
            let x = m.clone().lu().solve(&rhs).ok_or(FloquetError::NonFinite(t))?;
            phi.copy_from(&x.view((2 * dim, 0), (dim, dim)));
            if phi.iter().any(|v| !v.is_finite()) {
                return Err(FloquetError::NonFinite(t));
            }
        }
        let mut values = crate::analysis::spectrum::eigenvalues(&phi);
        values.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        Ok(Multipliers { values, discretisation: d, dimension: dim, steps })
    }
}
