//! LU factorisation of a dense complex matrix with partial pivoting, by
//! blocks: the kernel of every shift, Newton step and null vector of a
//! large model's spectrum (`n` of several hundred), where nalgebra's
//! column-by-column elimination spends most of a Hopf scan.
//!
//! Right-looking blocked elimination (Golub and Van Loan, *Matrix
//! Computations*, 4th ed., sec. 3.2.11 and 3.4.6): a panel of [`BLOCK`]
//! columns is factored column by column, its row exchanges applied to the
//! whole rows, the block row right of it solved with the panel's unit lower
//! triangle, and the trailing matrix updated by one matrix product, which
//! matrixmultiply's `zgemm` runs with the processor's vector instructions
//! (chosen at run time). The arithmetic is that of unblocked elimination
//! in another order: the same pivots, and the factors equal to rounding.

use nalgebra::{DMatrix, DVector};

use crate::dynamics::model::C64;

/// Columns per panel.
const BLOCK: usize = 32;

/// Below this order the elimination is not blocked (the product's packing
/// costs more than it saves).
const BLOCKED_FROM: usize = 96;

/// `P M = L U`: unit lower `L` and upper `U` in one column-major array.
#[derive(Clone, Debug)]
pub struct Lu {
    n: usize,
    /// Column-major, `lu[i + j n]`.
    lu: Vec<C64>,
    /// Row `i` of `P M` is row `perm[i]` of `M`.
    perm: Vec<usize>,
}

impl Lu {
    /// The factors of the square matrix `m`; None when a pivot is zero (the
    /// matrix is singular to working precision) or not finite.
    ///
    /// ```
    /// use maglev::analysis::lu::Lu;
    /// use maglev::dynamics::model::C64;
    /// use nalgebra::{DMatrix, DVector};
    /// let m = DMatrix::from_row_slice(2, 2, &[C64::new(0.0, 1.0), C64::new(2.0, 0.0), C64::new(1.0, 0.0), C64::new(1.0, 0.0)]);
    /// let x = Lu::new(&m).unwrap().solve(&DVector::from_vec(vec![C64::new(1.0, 0.0), C64::new(0.0, 0.0)]));
    /// let r = &m * &x - DVector::from_vec(vec![C64::new(1.0, 0.0), C64::new(0.0, 0.0)]);
    /// assert!(r.norm() < 1e-15);
    /// ```
    pub fn new(m: &DMatrix<C64>) -> Option<Lu> {
        let n = m.nrows();
        assert_eq!(n, m.ncols(), "Lu::new of a {n} x {} matrix", m.ncols());
        let mut f = Lu { n, lu: m.as_slice().to_vec(), perm: (0..n).collect() };
        let block = if n >= BLOCKED_FROM { BLOCK } else { n.max(1) };
        let mut k0 = 0;
        while k0 < n {
            let kb = block.min(n - k0);
            f.panel(k0, kb)?;
            if k0 + kb < n {
                f.block_row(k0, kb);
                f.trailing(k0, kb);
            }
            k0 += kb;
        }
        // a NaN met only by zero multipliers is left in the factors: refused
        f.lu.iter().all(|z| z.is_finite()).then_some(f)
    }

    /// The order of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    fn at(&self, i: usize, j: usize) -> C64 {
        self.lu[i + j * self.n]
    }

    /// Unblocked elimination of columns `k0 .. k0 + kb` (rows `k0 ..`), the
    /// row exchanges applied across all columns.
    fn panel(&mut self, k0: usize, kb: usize) -> Option<()> {
        let n = self.n;
        for j in k0..k0 + kb {
            let col = &self.lu[j * n..(j + 1) * n];
            let (p, best) = (j..n).map(|i| (i, col[i].norm())).fold((j, -1.0), |a, b| if b.1 > a.1 { b } else { a });
            if !(best > 0.0 && best.is_finite()) {
                return None;
            }
            if p != j {
                for c in 0..n {
                    self.lu.swap(j + c * n, p + c * n);
                }
                self.perm.swap(j, p);
            }
            let pivot = self.lu[j + j * n];
            let inv = C64::new(1.0, 0.0) / pivot;
            for i in j + 1..n {
                self.lu[i + j * n] *= inv;
            }
            // the panel's columns right of j
            let (left, right) = self.lu.split_at_mut((j + 1) * n);
            let l = &left[j * n..];
            for c in 0..(k0 + kb - j - 1) {
                let colc = &mut right[c * n..(c + 1) * n];
                let u = colc[j];
                if u == C64::new(0.0, 0.0) {
                    continue;
                }
                for i in j + 1..n {
                    colc[i] -= l[i] * u;
                }
            }
        }
        Some(())
    }

    /// `U_12 = L_11^{-1} A_12`: the block row right of the panel.
    fn block_row(&mut self, k0: usize, kb: usize) {
        let n = self.n;
        let (left, right) = self.lu.split_at_mut((k0 + kb) * n);
        for c in 0..(n - k0 - kb) {
            let colc = &mut right[c * n..(c + 1) * n];
            for j in k0..k0 + kb {
                let u = colc[j];
                if u == C64::new(0.0, 0.0) {
                    continue;
                }
                let l = &left[j * n..(j + 1) * n];
                for i in j + 1..k0 + kb {
                    colc[i] -= l[i] * u;
                }
            }
        }
    }

    /// `A_22 -= L_21 U_12`, one matrix product.
    fn trailing(&mut self, k0: usize, kb: usize) {
        let n = self.n;
        let r0 = k0 + kb;
        let m = n - r0;
        let ptr = self.lu.as_mut_ptr() as *mut [f64; 2];
        let stride = n as isize;
        // SAFETY: C64 is `#[repr(C)] { re, im }`, the layout of [f64; 2].
        // L_21 (rows r0.., columns k0..r0), U_12 (rows k0..r0, columns r0..)
        // and A_22 (rows r0.., columns r0..) are disjoint regions of the one
        // n x n column-major buffer; every index stays below n * n.
        unsafe {
            let l21 = ptr.add(r0 + k0 * n) as *const [f64; 2];
            let u12 = ptr.add(k0 + r0 * n) as *const [f64; 2];
            let a22 = ptr.add(r0 + r0 * n);
            matrixmultiply::zgemm(
                matrixmultiply::CGemmOption::Standard,
                matrixmultiply::CGemmOption::Standard,
                m,
                kb,
                m,
                [-1.0, 0.0],
                l21,
                1,
                stride,
                u12,
                1,
                stride,
                [1.0, 0.0],
                a22,
                1,
                stride,
            );
        }
    }

    /// `M^{-1} b` in place.
    pub fn solve_in_place(&self, b: &mut [C64]) {
        let n = self.n;
        assert_eq!(b.len(), n);
        let mut x: Vec<C64> = self.perm.iter().map(|&p| b[p]).collect();
        for j in 0..n {
            let xj = x[j];
            if xj != C64::new(0.0, 0.0) {
                let col = &self.lu[j * n..(j + 1) * n];
                for i in j + 1..n {
                    x[i] -= col[i] * xj;
                }
            }
        }
        for j in (0..n).rev() {
            let col = &self.lu[j * n..(j + 1) * n];
            x[j] /= col[j];
            let xj = x[j];
            if xj != C64::new(0.0, 0.0) {
                for i in 0..j {
                    x[i] -= col[i] * xj;
                }
            }
        }
        b.copy_from_slice(&x);
    }

    /// `M^{-1} b`.
    pub fn solve(&self, b: &DVector<C64>) -> DVector<C64> {
        let mut x = b.clone();
        self.solve_in_place(x.as_mut_slice());
        x
    }

    /// `M^{-1} B`, column by column.
    pub fn solve_matrix(&self, b: &DMatrix<C64>) -> DMatrix<C64> {
        let mut x = b.clone();
        let n = self.n;
        for c in 0..x.ncols() {
            self.solve_in_place(&mut x.as_mut_slice()[c * n..(c + 1) * n]);
        }
        x
    }

    /// `M^{-H} b` (the adjoint system, from the same factors:
    /// `M^H = U^H L^H P`).
    pub fn solve_adjoint(&self, b: &DVector<C64>) -> DVector<C64> {
        let n = self.n;
        let mut y = b.clone();
        // U^H z = b: forward, U^H lower
        for j in 0..n {
            let col = &self.lu[j * n..(j + 1) * n];
            let mut s = y[j];
            for i in 0..j {
                s -= col[i].conj() * y[i];
            }
            y[j] = s / col[j].conj();
        }
        // L^H w = z: backward, L^H unit upper
        for j in (0..n).rev() {
            let col = &self.lu[j * n..(j + 1) * n];
            let mut s = y[j];
            for i in j + 1..n {
                s -= col[i].conj() * y[i];
            }
            y[j] = s;
        }
        // x = P^T w
        let mut x = DVector::<C64>::zeros(n);
        for (i, &p) in self.perm.iter().enumerate() {
            x[p] = y[i];
        }
        x
    }

    /// `det M`.
    pub fn determinant(&self) -> C64 {
        let mut d = C64::new(1.0, 0.0);
        for i in 0..self.n {
            d *= self.at(i, i);
        }
        // the permutation's sign, from its cycles
        let mut seen = vec![false; self.n];
        for s in 0..self.n {
            if seen[s] {
                continue;
            }
            let mut len = 0;
            let mut i = s;
            while !seen[i] {
                seen[i] = true;
                i = self.perm[i];
                len += 1;
            }
            if len % 2 == 0 {
                d = -d;
            }
        }
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn random(n: usize, seed: u64) -> DMatrix<C64> {
        let mut s = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(7);
        let mut next = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        DMatrix::from_fn(n, n, |_, _| C64::new(next(), next()))
    }

    /// Solves of random systems of many orders (unblocked and blocked, one
    /// and several panels, a ragged last one) leave residuals at rounding,
    /// `|M x - b| <= 1e-12 |M| |x|`, for the system and its adjoint; the
    /// determinant equals nalgebra's (an independent elimination) to 1e-10.
    #[test]
    fn solves_and_determinants_of_random_matrices() {
        for (k, &n) in [1usize, 2, 5, 17, 95, 96, 97, 143, 200, 261].iter().enumerate() {
            let m = random(n, k as u64);
            let lu = Lu::new(&m).unwrap();
            let b = DVector::from_fn(n, |i, _| C64::new(1.0 + i as f64, -0.5));
            let x = lu.solve(&b);
            let scale = m.norm() * x.norm();
            assert!((&m * &x - &b).norm() <= 1e-12 * scale, "{n}: {}", (&m * &x - &b).norm() / scale);
            let y = lu.solve_adjoint(&b);
            assert!((m.adjoint() * &y - &b).norm() <= 1e-12 * m.norm() * y.norm(), "{n}: adjoint");
            let (ours, theirs) = (lu.determinant(), m.clone().lu().determinant());
            assert!((ours - theirs).norm() <= 1e-10 * theirs.norm(), "{n}: det {ours} vs {theirs}");
        }
    }

    /// A matrix with an exactly zero column is refused, as is one with a
    /// NaN; a permutation matrix (every pivot found by exchange) is not.
    #[test]
    fn singular_and_non_finite_refused_permutations_not() {
        for n in [3usize, 120] {
            let mut m = random(n, 9);
            m.column_mut(n / 2).fill(C64::new(0.0, 0.0));
            assert!(Lu::new(&m).is_none(), "{n}: zero column");
            let mut m = random(n, 10);
            m[(n - 1, 1)] = C64::new(f64::NAN, 0.0);
            assert!(Lu::new(&m).is_none(), "{n}: NaN");
            let p = DMatrix::from_fn(n, n, |i, j| C64::new(if (i + 1) % n == j { 1.0 } else { 0.0 }, 0.0));
            let lu = Lu::new(&p).unwrap();
            let b = DVector::from_fn(n, |i, _| C64::new(i as f64, 0.0));
            assert!((&p * lu.solve(&b) - &b).norm() == 0.0, "{n}: permutation");
        }
    }
}
