//! Curves of cycle bifurcations in two parameters: folds of cycles and
//! period doublings, continued in `(P1, P2)` by pseudo-arc-length
//! ([`crate::analysis::continuation`]) on a minimally extended system
//! (Govaerts, *Numerical Methods for Bifurcations of Dynamical Equilibria*,
//! SIAM 2000, ch. 4; MatCont's LPC and PD curves):
//!
//! ```text
//! F(A, omega; P1, P2) = 0        the harmonic balance of the orbit (with n harmonics)
//! b_1(state) = 0                 the phase condition
//! g(A, omega; P1, P2) = 0        the bifurcation's test function
//! ```
//!
//! `g` is the last unknown of the bordered system
//!
//! ```text
//! [ K   b ] [ v ]   [ 0 ]
//! [ c^T 0 ] [ g ] = [ 1 ],
//! ```
//!
//! zero exactly where the matrix `K` is singular, whatever the borders
//! `b`, `c` (renewed at every point to the left and right null vectors, so
//! that the bordered matrix stays well conditioned). For a fold of cycles `K`
//! is the Jacobian of the balance and the phase condition in `(A, omega)`:
//! singular where the orbit cannot be continued in P1, the multiplier +1
//! doubled. For a period doubling `K` is the block of the odd harmonics of
//! the balance of the same orbit written with `2 n` harmonics at half the
//! frequency: singular where the variational equation has a solution of
//! twice the period that changes sign over one, the multiplier -1 (the block
//! [`crate::analysis::branch::period_doubled`] switches on).
//!
//! The derivatives of `g` are `g_z = -w^T (dK/dz) v` (`w` the left solution
//! of the bordered system), and `(dK/dz) v`, the second derivative of the
//! balance in the direction `v`, is the central difference of its Jacobian
//! along `v`: two more Jacobians per evaluation, not one per unknown. `g`
//! itself is made of the exact Jacobian, so the curve is as accurate as the
//! orbits; its derivatives only steer Newton.
//!
//! Along the curve every orbit's Floquet multipliers are computed a second
//! way (collocation of the variational equation,
//! [`crate::analysis::floquet`]) and the critical one reported: it is +1 on
//! a fold curve and -1 on a period-doubling curve when both methods agree.
//! Harmonics are raised where an orbit needs them, as on a branch.

use std::cell::RefCell;

use nalgebra::{ComplexField, DMatrix, DVector};

use crate::analysis::branch::{self, Branch, BranchError, SpecialKind, TRIVIAL_TOLERANCE};
use crate::analysis::continuation::{self, Curve, Evaluation, Flow, Options as StepOptions};
use crate::analysis::floquet::{Discretisation, PeriodicSystem};
use crate::analysis::harmonic::series::{pad_to, tail};
use crate::analysis::harmonic::{self, Balance, Extra, Response};
use crate::dynamics::model::{Model, C64};
use crate::dynamics::params::with;

/// The bifurcation a curve continues.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// Fold (saddle-node) of cycles: a multiplier at +1 besides the trivial one.
    Fold,
    /// A multiplier at -1.
    PeriodDoubling,
    /// A complex pair `exp(+-i theta)` on the unit circle (Neimark-Sacker).
    Torus,
}

impl Kind {
    /// The name (`fold`, `period-doubling`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fold => "fold",
            Kind::PeriodDoubling => "period-doubling",
            Kind::Torus => "torus",
        }
    }

    fn special(self) -> SpecialKind {
        match self {
            Kind::Fold => SpecialKind::Fold,
            Kind::PeriodDoubling => SpecialKind::PeriodDoubling,
            Kind::Torus => SpecialKind::Torus,
        }
    }

    /// The critical multiplier, `theta` its angle on a torus curve.
    fn critical(self, theta: f64) -> C64 {
        match self {
            Kind::Fold => C64::new(1.0, 0.0),
            Kind::PeriodDoubling => C64::new(-1.0, 0.0),
            Kind::Torus => C64::from_polar(1.0, theta),
        }
    }
}

/// Settings of a curve of cycle bifurcations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The range of P2; the curve ends where it leaves it.
    pub range: (f64, f64),
    /// First and largest continuation step, scaled (P2 by its range).
    pub step: f64,
    pub max_step: f64,
    /// Points at most, each way.
    pub max_points: usize,
    /// Chebyshev nodes of the Floquet collocation of every orbit (0: none).
    pub nodes: usize,
    /// Largest size of the highest two harmonics relative to the amplitude.
    pub tail: f64,
    /// The curve ends when an orbit needs more harmonics.
    pub max_harmonics: usize,
    /// The curve ends where the period exceeds this multiple of the first one's.
    pub max_period_ratio: f64,
    /// Continue past orbits that violate a constraint of the model (the
    /// curve outside the physical domain); else the curve ends at the first.
    pub ignore_constraints: bool,
}

impl Options {
    /// Defaults for a range of P2.
    pub fn new(range: (f64, f64)) -> Self {
        Options {
            range,
            step: 0.01,
            max_step: 0.05,
            max_points: 400,
            nodes: 24,
            tail: 1e-11,
            max_harmonics: 120,
            max_period_ratio: 20.0,
            ignore_constraints: false,
        }
    }
}

/// Errors that prevent a curve from starting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CycleCurveError {
    #[error("the range [{0}, {1}] of the second parameter is empty or not finite")]
    Range(f64, f64),
    #[error("the two parameters must differ (both are {0})")]
    Same(String),
    #[error("the second parameter's value {value} lies outside its range [{lo}, {hi}]")]
    Outside { value: f64, lo: f64, hi: f64 },
    #[error("the branch in {param} has no {kind} to start from (it ends at {param} = {end}: {why})")]
    NoStart { kind: &'static str, param: String, end: f64, why: String },
    #[error("the {kind} at {param} = {value} could not be solved on its defining system")]
    Start { kind: &'static str, param: String, value: f64 },
    #[error(transparent)]
    Branch(#[from] BranchError),
}

/// One point of the curve.
#[derive(Clone, Debug, PartialEq)]
pub struct CyclePoint {
    pub p1: f64,
    pub p2: f64,
    /// s.
    pub period: f64,
    /// Half peak-to-peak amplitude of every state.
    pub amplitude: Vec<f64>,
    pub harmonics: usize,
    /// Size of the highest two harmonics relative to the amplitude.
    pub accuracy: f64,
    /// The critical Floquet multiplier by collocation (the nontrivial one
    /// nearest +1 on a fold curve, -1 on a period-doubling curve,
    /// `exp(i angle)` on a torus curve, there with its imaginary part
    /// positive); None when not computed or not trusted (the trivial one off
    /// by more than [`TRIVIAL_TOLERANCE`]).
    pub multiplier: Option<C64>,
    /// On a torus curve, the angle `theta` in `[0, pi]` of the critical pair
    /// `exp(+-i theta)` by the defining system (rad); None on other curves.
    pub angle: Option<f64>,
    /// The largest of the other nontrivial multipliers by collocation (not
    /// the critical one, nor on a torus curve its conjugate); where it
    /// crosses the unit circle the curve meets another bifurcation
    /// ([`crossings`]). None where the multipliers are not computed or not
    /// trusted.
    pub leading: Option<C64>,
}

/// A codimension-two point met on a curve.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CycleSpecialKind {
    /// The curve's projection onto (P1, P2) has a cusp ([`cusps`]).
    Cusp,
    /// On a torus curve, the critical pair at `+1` (`theta = 0`): where the
    /// curve meets a fold curve. Ends the curve; not refined.
    #[serde(rename = "resonance-1:1")]
    Resonance1,
    /// The critical pair at `-1` (`theta = pi`): where the curve meets a
    /// period-doubling curve. Ends the curve; not refined.
    #[serde(rename = "resonance-1:2")]
    Resonance2,
    /// The critical pair at `exp(+-2 pi i / 3)`, solved on the defining
    /// system with `theta` fixed.
    #[serde(rename = "resonance-1:3")]
    Resonance3,
    /// The critical pair at `+-i`, solved on the defining system with
    /// `theta` fixed.
    #[serde(rename = "resonance-1:4")]
    Resonance4,
    /// Another real multiplier through +1 on a period-doubling curve, or a
    /// multiplier -1 on a fold curve: the curve meets the other kind
    /// (MatCont's LPPD). Detected, not refined ([`crossings`]).
    FoldFlip,
    /// A complex pair through the unit circle on a fold curve, or a real
    /// multiplier through +1 on a torus curve (LPNS). Detected, not refined.
    FoldTorus,
    /// A complex pair through the unit circle on a period-doubling curve, or
    /// a multiplier -1 on a torus curve (PDNS). Detected, not refined.
    FlipTorus,
    /// A second complex pair through the unit circle on a torus curve
    /// (NSNS). Detected, not refined.
    TorusTorus,
}

impl CycleSpecialKind {
    /// The name (`cusp`, `resonance-1:1` .. `resonance-1:4`, `fold-flip`,
    /// `fold-torus`, `flip-torus`, `torus-torus`).
    pub fn name(self) -> &'static str {
        match self {
            CycleSpecialKind::Cusp => "cusp",
            CycleSpecialKind::Resonance1 => "resonance-1:1",
            CycleSpecialKind::Resonance2 => "resonance-1:2",
            CycleSpecialKind::Resonance3 => "resonance-1:3",
            CycleSpecialKind::Resonance4 => "resonance-1:4",
            CycleSpecialKind::FoldFlip => "fold-flip",
            CycleSpecialKind::FoldTorus => "fold-torus",
            CycleSpecialKind::FlipTorus => "flip-torus",
            CycleSpecialKind::TorusTorus => "torus-torus",
        }
    }
}

/// The angle of `theta` folded into `[0, pi]`: `exp(+-i theta)` is one pair.
pub fn folded_angle(theta: f64) -> f64 {
    let t = theta.rem_euclid(2.0 * std::f64::consts::PI);
    if t > std::f64::consts::PI {
        2.0 * std::f64::consts::PI - t
    } else {
        t
    }
}

/// A codimension-two point of a curve, at its point `after`.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleSpecial {
    pub kind: CycleSpecialKind,
    pub p1: f64,
    pub p2: f64,
    /// s.
    pub period: f64,
    pub after: usize,
    pub detail: String,
}

/// A curve of cycle bifurcations, ordered along P2 increasing at its start.
#[derive(Clone, Debug)]
pub struct CycleCurve {
    pub kind: Kind,
    pub p1_index: usize,
    pub p2_index: usize,
    /// The point of the branch in P1 the curve starts from.
    pub start: branch::SpecialPoint,
    pub points: Vec<CyclePoint>,
    /// Codimension-two points met, in the order of `points`.
    pub special: Vec<CycleSpecial>,
    /// Why the curve ends at its first and at its last point.
    pub ends: [String; 2],
}

/// The defining system in `z = (A, omega, P1, P2)` with `n` harmonics.
struct Defining<'a, 'm> {
    kind: Kind,
    bal: Balance<'m>,
    /// The balance with `2 n` harmonics (period doubling).
    doubled: Option<Balance<'m>>,
    base: &'a [f64],
    i1: usize,
    i2: usize,
    state: usize,
    /// Scales of P1 and P2.
    scales: [f64; 2],
    /// The borders `b`, `c` of the bordered system, renewed between points.
    borders: RefCell<(DVector<f64>, DVector<f64>)>,
    /// The same for a torus curve's complex Hill matrix.
    cborders: RefCell<(DVector<C64>, DVector<C64>)>,
}

/// Residual (balance and phase) and Jacobian `(m + 1) x (m + 3)` in
/// `(A, omega, P1, P2)` of a balance, with the scale of its terms.
struct Full {
    r: DVector<f64>,
    j: DMatrix<f64>,
    scale: f64,
}

impl<'a, 'm> Defining<'a, 'm> {
    fn new(model: &'m dyn Model, kind: Kind, n: usize, base: &'a [f64], ix: [usize; 2], state: usize) -> Self {
        let ns = model.info().n_states();
        let k = Self::test_size(kind, ns, n);
        Defining {
            kind,
            bal: Balance::new(model, n),
            doubled: (kind == Kind::PeriodDoubling).then(|| Balance::new(model, 2 * n)),
            base,
            i1: ix[0],
            i2: ix[1],
            state,
            scales: [1.0, 1.0],
            borders: RefCell::new((DVector::zeros(k), DVector::zeros(k))),
            cborders: RefCell::new((DVector::zeros(k), DVector::zeros(k))),
        }
    }

    /// The order of `K`.
    fn test_size(kind: Kind, ns: usize, n: usize) -> usize {
        match kind {
            Kind::Fold => ns * (2 * n + 1) + 1,
            Kind::PeriodDoubling => ns * 2 * n,
            Kind::Torus => ns * (2 * n + 1),
        }
    }

    /// The number of unknowns: `(A, omega, P1, P2)`, and `theta` on a torus curve.
    fn dim(&self) -> usize {
        self.m() + 3 + usize::from(self.kind == Kind::Torus)
    }

    /// The angle `theta` of a torus curve's point (0 on other curves).
    fn theta(&self, z: &DVector<f64>) -> f64 {
        if self.kind == Kind::Torus {
            z[self.m() + 3]
        } else {
            0.0
        }
    }

    fn ns(&self) -> usize {
        self.bal.model.info().n_states()
    }

    fn m(&self) -> usize {
        self.ns() * self.bal.nb()
    }

    fn params(&self, z: &DVector<f64>) -> Vec<f64> {
        let m = self.m();
        with(&with(self.base, self.i1, z[m + 1]), self.i2, z[m + 2])
    }

    fn coefficients(&self, z: &DVector<f64>) -> Vec<DVector<f64>> {
        let m = self.m();
        harmonic::unflat(&z.rows(0, m).into_owned(), self.ns(), self.bal.nb())
    }

    /// The unknowns from the coefficients and `rest` = `(omega, P1, P2)`,
    /// `theta` after them on a torus curve (ignored on the others).
    fn pack(&self, a: &[DVector<f64>], rest: &[f64]) -> DVector<f64> {
        let m = self.m();
        let mut z = DVector::<f64>::zeros(self.dim());
        z.rows_mut(0, m).copy_from(&harmonic::flat(a));
        let k = (self.dim() - m).min(rest.len());
        z.rows_mut(m, k).copy_from_slice(&rest[..k]);
        z
    }

    /// Whether the parameters are within their declared domains.
    fn admitted(&self, q: &[f64]) -> bool {
        let info = self.bal.model.info();
        [self.i1, self.i2].iter().all(|&i| {
            let pi = &info.params[i];
            q[i].is_finite()
                && pi.min.is_none_or(|m| q[i] >= m)
                && pi.max.is_none_or(|m| q[i] <= m)
                && (!pi.is_delay || q[i] >= 0.0)
        })
    }

    /// The balance `bal` at coefficients `a`, frequency `omega`, parameters
    /// `q`: residual with the phase row (phase index `phase`, None for no
    /// phase row) and the Jacobian in `(A, omega, P1, P2)`.
    fn full(&self, bal: &Balance, q: &[f64], omega: f64, a: &[DVector<f64>], phase: Option<usize>) -> Option<Full> {
        let e = bal.eval(q, omega, a, true);
        let m = e.r.len();
        let rows = m + usize::from(phase.is_some());
        let mut r = DVector::<f64>::zeros(rows);
        r.rows_mut(0, m).copy_from(&e.r);
        let mut j = DMatrix::<f64>::zeros(rows, m + 3);
        j.view_mut((0, 0), (m, m)).copy_from(&e.jac);
        j.view_mut((0, m), (m, 1)).copy_from(&bal.omega_column(q, omega, a));
        for (c, (&i, s)) in [self.i1, self.i2].iter().zip(self.scales).enumerate() {
            let h = 1e-6 * q[i].abs().max(1e-6 * s).max(1e-12);
            j.view_mut((0, m + 1 + c), (m, 1)).copy_from(&harmonic::column(bal, q, omega, a, Extra::Param(i), h));
        }
        if let Some(k) = phase {
            r[m] = a[k / bal.nb()][k % bal.nb()];
            j[(m, k)] = 1.0;
        }
        (r.iter().chain(j.iter()).all(|v| v.is_finite())).then_some(Full { r, j, scale: e.scale })
    }

    fn phase_index(&self) -> usize {
        self.state * self.bal.nb() + self.bal.n + 1
    }

    /// The orbit's coefficients with `2 n` harmonics at half the frequency
    /// (harmonic `k` becomes harmonic `2 k`).
    fn embedded(&self, a: &[DVector<f64>]) -> Vec<DVector<f64>> {
        let n = self.bal.n;
        let n2 = 2 * n;
        a.iter()
            .map(|c| {
                let mut d = DVector::<f64>::zeros(2 * n2 + 1);
                d[0] = c[0];
                for k in 1..=n {
                    d[2 * k] = c[k];
                    d[n2 + 2 * k] = c[n + k];
                }
                d
            })
            .collect()
    }

    /// Indices of the odd harmonics in the doubled coefficients.
    fn odd(&self) -> Vec<usize> {
        let n2 = 2 * self.bal.n;
        let nb2 = 2 * n2 + 1;
        (0..self.ns()).flat_map(|s| (1..=n2).step_by(2).flat_map(move |k| [s * nb2 + k, s * nb2 + n2 + k])).collect()
    }

    /// The index in the doubled coefficients of coefficient `k` of the orbit.
    fn doubled_index(&self, k: usize) -> usize {
        let (n, nb) = (self.bal.n, self.bal.nb());
        let (s, c) = (k / nb, k % nb);
        let nb2 = 4 * n + 1;
        s * nb2
            + if c == 0 {
                0
            } else if c <= n {
                2 * c
            } else {
                2 * n + 2 * (c - n)
            }
    }

    /// `K` at `z` and, with `dir`, `(dK/dz) v` for the direction `v = dir`
    /// (in `K`'s space): `k x (m + 3)`.
    fn test_matrix(
        &self,
        z: &DVector<f64>,
        full: &Full,
        dir: Option<&DVector<f64>>,
    ) -> Option<(DMatrix<f64>, Option<DMatrix<f64>>)> {
        let m = self.m();
        let (q, omega, a) = (self.params(z), z[m], self.coefficients(z));
        match self.kind {
            Kind::Fold => {
                let k = full.j.columns(0, m + 1).into_owned();
                let d = match dir {
                    None => None,
                    Some(v) => {
                        // the central difference of the Jacobian along v = (v_A, v_omega)
                        let size = v.rows(0, m).amax().max(1e-300);
                        let rel = a.iter().map(|c| c.amax()).fold(0.0, f64::max).max(1e-300);
                        let h = 1e-5 * rel / size;
                        let h = h.min(1e-5 * omega.abs() / v[m].abs().max(1e-300));
                        let at = |s: f64| {
                            let mut zs = z.clone();
                            zs.rows_mut(0, m + 1).axpy(s, v, 1.0);
                            let a = self.coefficients(&zs);
                            self.full(&self.bal, &q, zs[m], &a, Some(self.phase_index())).map(|f| f.j)
                        };
                        Some((at(h)? - at(-h)?) / (2.0 * h))
                    }
                };
                Some((k, d))
            }
            Kind::PeriodDoubling => {
                let bal2 = self.doubled.as_ref()?;
                let a2 = self.embedded(&a);
                let odd = self.odd();
                let e = bal2.eval(&q, omega / 2.0, &a2, true);
                let k = DMatrix::from_fn(odd.len(), odd.len(), |i, j| e.jac[(odd[i], odd[j])]);
                if k.iter().any(|v| !v.is_finite()) {
                    return None;
                }
                let d = match dir {
                    None => None,
                    Some(v) => {
                        let size = v.amax().max(1e-300);
                        let rel = a.iter().map(|c| c.amax()).fold(0.0, f64::max).max(1e-300);
                        let h = 1e-5 * rel / size;
                        let at = |s: f64| {
                            let mut b = a2.clone();
                            let nb2 = bal2.nb();
                            for (i, &o) in odd.iter().enumerate() {
                                b[o / nb2][o % nb2] += s * v[i];
                            }
                            self.full(bal2, &q, omega / 2.0, &b, None).map(|f| f.j)
                        };
                        let dj = (at(h)? - at(-h)?) / (2.0 * h);
                        // rows: the odd harmonics; columns: the orbit's unknowns through the embedding
                        let m2 = dj.ncols() - 3;
                        let mut out = DMatrix::<f64>::zeros(odd.len(), m + 3);
                        for (i, &o) in odd.iter().enumerate() {
                            for c in 0..m {
                                out[(i, c)] = dj[(o, self.doubled_index(c))];
                            }
                            out[(i, m)] = 0.5 * dj[(o, m2)];
                            out[(i, m + 1)] = dj[(o, m2 + 1)];
                            out[(i, m + 2)] = dj[(o, m2 + 2)];
                        }
                        Some(out)
                    }
                };
                Some((k, d))
            }
            Kind::Torus => None,
        }
    }

    /// A torus curve's Hill matrix `K(theta)` at `z` and its derivative in theta.
    fn hill(&self, z: &DVector<f64>) -> Option<(DMatrix<C64>, DMatrix<C64>)> {
        let m = self.m();
        let (k, dk) = self.bal.hill(&self.params(z), z[m], &self.coefficients(z), self.theta(z));
        k.iter().all(|v| v.is_finite()).then_some((k, dk))
    }

    /// The borders from the singular vectors of `K`'s smallest singular value.
    fn init_borders(&self, z: &DVector<f64>) -> Option<()> {
        if self.kind == Kind::Torus {
            *self.cborders.borrow_mut() = null_vectors(self.hill(z)?.0)?;
            return Some(());
        }
        let m = self.m();
        let (q, a) = (self.params(z), self.coefficients(z));
        let full = self.full(&self.bal, &q, z[m], &a, Some(self.phase_index()))?;
        let (k, _) = self.test_matrix(z, &full, None)?;
        *self.borders.borrow_mut() = null_vectors(k)?;
        Some(())
    }

    /// The borders renewed to the null vectors at the point `z`.
    fn renew_borders(&self, z: &DVector<f64>) {
        if self.kind == Kind::Torus {
            let Some((k, _)) = self.hill(z) else { return };
            let renewed = {
                let (b, c) = &*self.cborders.borrow();
                bordered(&k, b, c).and_then(|(v, _, w)| renewed(&v, &w))
            };
            if let Some(r) = renewed {
                *self.cborders.borrow_mut() = r;
            }
            return;
        }
        let m = self.m();
        let (q, a) = (self.params(z), self.coefficients(z));
        let Some(full) = self.full(&self.bal, &q, z[m], &a, Some(self.phase_index())) else { return };
        let Some((k, _)) = self.test_matrix(z, &full, None) else { return };
        let renewed = {
            let (b, c) = &*self.borders.borrow();
            bordered(&k, b, c).and_then(|(v, _, w)| renewed(&v, &w))
        };
        if let Some(r) = renewed {
            *self.borders.borrow_mut() = r;
        }
    }

    /// A torus curve's residual and Jacobian at `z`: the balance and phase
    /// (`full`), then `Re g` and `Im g` of the complex bordered system of
    /// `K(theta)`. `g_z = -w^T (dK/dz) v`: in the coefficients by
    /// [`Balance::hill_gradient`], in theta exactly, in omega and the
    /// parameters by central differences of `w^T K v`.
    fn evaluate_torus(&self, z: &DVector<f64>, q: &[f64], a: &[DVector<f64>], full: Full) -> Option<Evaluation> {
        let m = self.m();
        let (omega, theta) = (z[m], self.theta(z));
        let (k, dk) = self.hill(z)?;
        let (v, g, w) = {
            let (b, c) = &*self.cborders.borrow();
            bordered(&k, b, c)?
        };
        let mut gz = DVector::<C64>::zeros(m + 4);
        gz.rows_mut(0, m).copy_from(&(-self.bal.hill_gradient(q, omega, a, theta, &v, &w)));
        let wkv = |q: &[f64], omega: f64| w.dot(&(self.bal.hill(q, omega, a, theta).0 * &v));
        let h = 1e-6 * omega;
        gz[m] = -(wkv(q, omega + h) - wkv(q, omega - h)) / (2.0 * h);
        for (c, (&i, s)) in [self.i1, self.i2].iter().zip(self.scales).enumerate() {
            let h = 1e-6 * q[i].abs().max(1e-6 * s).max(1e-12);
            gz[m + 1 + c] = -(wkv(&with(q, i, q[i] + h), omega) - wkv(&with(q, i, q[i] - h), omega)) / (2.0 * h);
        }
        gz[m + 3] = -w.dot(&(dk * &v));
        if gz.iter().any(|x| !x.is_finite()) {
            return None;
        }
        // scaled as on the other curves (see evaluate)
        let sc = self.scales(z);
        let size = gz.iter().zip(sc.iter()).map(|(g, s)| g.re.abs().max(g.im.abs()) * s).fold(0.0, f64::max);
        if !(size > 0.0 && size.is_finite()) {
            return None;
        }
        let unit = full.scale.max(1e-300) / size;
        let mut residual = DVector::<f64>::zeros(m + 3);
        residual.rows_mut(0, m + 1).copy_from(&full.r);
        (residual[m + 1], residual[m + 2]) = (g.re * unit, g.im * unit);
        let mut jacobian = DMatrix::<f64>::zeros(m + 3, m + 4);
        jacobian.view_mut((0, 0), (m + 1, m + 3)).copy_from(&full.j);
        for c in 0..m + 4 {
            (jacobian[(m + 1, c)], jacobian[(m + 2, c)]) = (gz[c].re * unit, gz[c].im * unit);
        }
        Some(Evaluation { residual, jacobian, tolerance: 1e-11 * full.scale.max(1e-300) })
    }
}

/// The bordered system `[K b; c^T 0] [v; g] = [0; 1]` and its transpose
/// `[K b; c^T 0]^T [w; h] = [0; 1]`: `v`, `g` and `w` (plain transposes,
/// no conjugation: `dg = -w^T dK v`).
fn bordered<T: ComplexField + Copy>(
    k: &DMatrix<T>,
    b: &DVector<T>,
    c: &DVector<T>,
) -> Option<(DVector<T>, T, DVector<T>)> {
    let s = k.nrows();
    let mut mm = DMatrix::<T>::zeros(s + 1, s + 1);
    mm.view_mut((0, 0), (s, s)).copy_from(k);
    mm.view_mut((0, s), (s, 1)).copy_from(b);
    mm.view_mut((s, 0), (1, s)).copy_from(&c.transpose());
    let mut e = DVector::<T>::zeros(s + 1);
    e[s] = T::one();
    let x = mm.clone().lu().solve(&e)?;
    let y = mm.transpose().lu().solve(&e)?;
    let ok = x.iter().chain(y.iter()).all(|v| v.is_finite());
    ok.then(|| (x.rows(0, s).into_owned(), x[s], y.rows(0, s).into_owned()))
}

/// Borders `(b, c)` from the singular vectors of `K`'s smallest singular
/// value: `K v ~ 0` for `v = conj(c)`, `w^T K ~ 0` for `w = conj(b)`.
fn null_vectors<T: ComplexField<RealField = f64> + Copy>(k: DMatrix<T>) -> Option<(DVector<T>, DVector<T>)> {
    let svd = k.svd(true, true);
    let (u, vt) = (svd.u?, svd.v_t?);
    let kmin = svd.singular_values.iter().enumerate().min_by(|x, y| x.1.total_cmp(y.1))?.0;
    Some((u.column(kmin).into_owned(), vt.row(kmin).transpose()))
}

/// Borders renewed to the bordered system's solutions `v`, `w`:
/// `(conj(w), conj(v))` normalised, so that `w^T b` and `c^T v` are real
/// and positive.
fn renewed<T: ComplexField<RealField = f64> + Copy>(
    v: &DVector<T>,
    w: &DVector<T>,
) -> Option<(DVector<T>, DVector<T>)> {
    let (nv, nw) = (v.norm(), w.norm());
    (nv > 0.0 && nw > 0.0 && nv.is_finite() && nw.is_finite())
        .then(|| (w.conjugate().unscale(nw), v.conjugate().unscale(nv)))
}

impl Curve for Defining<'_, '_> {
    fn evaluate(&self, z: &DVector<f64>) -> Option<Evaluation> {
        let m = self.m();
        let omega = z[m];
        if !(omega > 0.0) || z.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let q = self.params(z);
        if !self.admitted(&q) {
            return None;
        }
        let a = self.coefficients(z);
        let full = self.full(&self.bal, &q, omega, &a, Some(self.phase_index()))?;
        if self.kind == Kind::Torus {
            return self.evaluate_torus(z, &q, &a, full);
        }
        let (k, _) = self.test_matrix(z, &full, None)?;
        let (v, g, w) = {
            let (b, c) = &*self.borders.borrow();
            bordered(&k, b, c)?
        };
        let (_, dk) = self.test_matrix(z, &full, Some(&v))?;
        let gz = -(dk?.transpose() * &w);
        // g in the units of the balance's residual, scaled so that the
        // corrector's tolerance on it means a Newton step of 1e-11 of the
        // unknowns' scales (a tolerance on g by K's size alone let a point
        // 1e-6 off the fold in the amplitude pass)
        let size = gz.component_mul(&self.scales(z)).amax();
        if !(size > 0.0 && size.is_finite()) {
            return None;
        }
        let unit = full.scale.max(1e-300) / size;
        let mut residual = DVector::<f64>::zeros(m + 2);
        residual.rows_mut(0, m + 1).copy_from(&full.r);
        residual[m + 1] = g * unit;
        let mut jacobian = DMatrix::<f64>::zeros(m + 2, m + 3);
        jacobian.view_mut((0, 0), (m + 1, m + 3)).copy_from(&full.j);
        jacobian.view_mut((m + 1, 0), (1, m + 3)).copy_from(&(gz * unit).transpose());
        Some(Evaluation { residual, jacobian, tolerance: 1e-11 * full.scale.max(1e-300) })
    }

    fn scales(&self, z: &DVector<f64>) -> DVector<f64> {
        let m = self.m();
        let mut sc = DVector::<f64>::zeros(self.dim());
        harmonic::coefficient_scales(&self.coefficients(z), &mut sc);
        sc[m] = z[m].abs().max(1e-300);
        sc[m + 1] = self.scales[0];
        sc[m + 2] = self.scales[1];
        if self.kind == Kind::Torus {
            // theta in radians
            sc[m + 3] = 1.0;
        }
        sc
    }
}

/// The point of the curve on the hyperplane `w . (z - guess) = 0` (P2
/// fixed where `w` is the unit vector along it), Newton from `guess`, the
/// borders renewed on the way (from a guess off the curve they are only
/// approximate).
fn solve_at(sys: &Defining, guess: &DVector<f64>, w: &DVector<f64>) -> Option<DVector<f64>> {
    let mut z = guess.clone();
    for _ in 0..3 {
        let (y, _, _) = continuation::correct(sys, &z, w, &sys.scales(&z), 30)?;
        sys.renew_borders(&y);
        if (&y - &z).component_div(&sys.scales(&y)).amax() < 1e-10 {
            return Some(y);
        }
        z = y;
    }
    Some(z)
}

/// A fold, period doubling or torus point of a branch in the parameter `i1`
/// (the other parameters `base`), solved on its defining system from a
/// nearby orbit (coefficients `a` with `n` harmonics, `omega`, at `p1`; the
/// phase fixed by `state`; a torus point from the angle `theta` of its
/// multiplier, unused for the other kinds), P1's scale `scale`: the
/// parameter and the period. The defining system makes the period as exact
/// as the parameter, where an extremum of the parameter along the branch
/// (flat there) fixes the amplitude, and so the period, only to the square
/// root of the orbits' accuracy. None for a model of one parameter (the
/// system is written in two, the second held) or where Newton fails.
#[allow(clippy::too_many_arguments)]
pub(crate) fn refine(
    model: &dyn Model,
    kind: Kind,
    base: &[f64],
    (i1, state): (usize, usize),
    (a, omega, n): (&[DVector<f64>], f64, usize),
    p1: f64,
    scale: f64,
    theta: f64,
) -> Option<Refined> {
    let i2 = (0..model.info().params.len()).find(|&i| i != i1)?;
    let mut sys = Defining::new(model, kind, n, base, [i1, i2], state);
    sys.scales = [scale, base[i2].abs().max(1e-6)];
    let z = sys.pack(a, &[omega, p1, base[i2], theta]);
    sys.init_borders(&z)?;
    let m = sys.m();
    let mut w = DVector::<f64>::zeros(sys.dim());
    w[m + 2] = 1.0;
    let y = solve_at(&sys, &z, &w)?;
    Some(Refined { param: y[m + 1], period: 2.0 * std::f64::consts::PI / y[m] })
}

/// A special point of a branch solved on its defining system ([`refine`]).
pub(crate) struct Refined {
    pub(crate) param: f64,
    /// s.
    pub(crate) period: f64,
}

/// The curve of the first point of `kind` on `branch` (a branch in P1)
/// continued in `(P1, P2)`, `p2` the index of the second parameter, P2
/// within `opts.range`; `progress` sees the number of points found.
pub fn from_branch(
    model: &dyn Model,
    branch: &Branch,
    kind: Kind,
    p2: usize,
    opts: &Options,
    mut progress: impl FnMut(usize),
) -> Result<CycleCurve, CycleCurveError> {
    let (lo, hi) = (opts.range.0.min(opts.range.1), opts.range.0.max(opts.range.1));
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(CycleCurveError::Range(opts.range.0, opts.range.1));
    }
    let info = model.info();
    let i1 = branch.hopf.param_index;
    let p1_name = info.params[i1].name.to_string();
    if p2 == i1 {
        return Err(CycleCurveError::Same(p1_name));
    }
    // the range within P2's declared domain
    let pi2 = &info.params[p2];
    let lo = pi2.min.map_or(lo, |m| lo.max(m)).max(if pi2.is_delay { 0.0 } else { f64::NEG_INFINITY });
    let hi = pi2.max.map_or(hi, |m| hi.min(m));
    if !(hi > lo) {
        return Err(CycleCurveError::Range(opts.range.0, opts.range.1));
    }
    let base = branch.hopf.params.clone();
    let v2 = base[p2];
    if v2 < lo || v2 > hi {
        return Err(CycleCurveError::Outside { value: v2, lo, hi });
    }
    let sp =
        branch.special.iter().find(|s| s.kind == kind.special()).cloned().ok_or_else(|| CycleCurveError::NoStart {
            kind: kind.name(),
            param: p1_name.clone(),
            end: branch.points.last().map_or(branch.hopf.critical, |o| o.param),
            why: branch.end.reason(),
        })?;
    let not_solved = || CycleCurveError::Start { kind: kind.name(), param: p1_name.clone(), value: sp.param };
    // the branch's orbit nearest the located point
    let near = branch
        .points
        .iter()
        .min_by(|a, b| (a.param - sp.param).abs().total_cmp(&(b.param - sp.param).abs()))
        .ok_or_else(not_solved)?;
    let r0 = &near.response;
    let n = r0.harmonics;
    let state = branch.phase_state;
    let width1 = branch.points.iter().map(|o| o.param).fold(f64::NEG_INFINITY, f64::max)
        - branch.points.iter().map(|o| o.param).fold(f64::INFINITY, f64::min);
    // P1's scale: the branch's extent, at least a hundredth of its value (a
    // branch that folds soon after its Hopf point spans 5e-7 s of a 44 ms
    // delay, on which the curve, moving 1e-4 s per unit of P2, crawled)
    let scales = [width1.abs().max(1e-2 * sp.param.abs()).max(1e-12), hi - lo];
    let first_period = sp.period;
    let make = |n: usize| {
        let mut d = Defining::new(model, kind, n, &base, [i1, p2], state);
        d.scales = scales;
        d
    };
    let sys = make(n);
    let a0: Vec<DVector<f64>> = r0.coefficients.iter().map(|c| DVector::from_column_slice(c)).collect();
    // a torus point: the angle of its multiplier (collocated on the branch)
    let theta0 = match kind {
        Kind::Torus => sp.multiplier.map(|z| z.arg().abs()).ok_or_else(not_solved)?,
        _ => 0.0,
    };
    let guess = sys.pack(&a0, &[r0.omega, sp.param, v2, theta0]);
    // Newton on the square system with P2 fixed: the hyperplane P2 = v2
    let m = sys.m();
    // the unit vector along P2 in a system's unknowns
    let along_p2 = |sys: &Defining| {
        let mut e = DVector::<f64>::zeros(sys.dim());
        e[sys.m() + 2] = 1.0;
        e
    };
    let e2 = along_p2(&sys);
    sys.init_borders(&guess).ok_or_else(not_solved)?;
    let start = solve_at(&sys, &guess, &e2).ok_or_else(not_solved)?;
    let point = |sys: &Defining, z: &DVector<f64>| -> CyclePoint {
        let m = sys.m();
        let q = sys.params(z);
        let r = harmonic::finish(model, z[m], sys.bal.n, sys.coefficients(z));
        let (multiplier, leading) = (opts.nodes > 0)
            .then(|| {
                PeriodicSystem::of(model, &q, &r).multipliers(Discretisation::Chebyshev { nodes: opts.nodes }).ok()
            })
            .flatten()
            .map(|mu| mu.nontrivial())
            .filter(|(t, _)| (t - 1.0).norm() <= TRIVIAL_TOLERANCE)
            .map_or((None, None), |(_, rest)| critical_and_leading(kind, folded_angle(sys.theta(z)), rest));
        CyclePoint {
            p1: z[m + 1],
            p2: z[m + 2],
            period: r.period(),
            accuracy: tail(&r),
            harmonics: sys.bal.n,
            amplitude: r.amplitude,
            multiplier,
            angle: (kind == Kind::Torus).then(|| folded_angle(sys.theta(z))),
            leading,
        }
    };
    let amp_start = harmonic::finish(model, start[m], n, sys.coefficients(&start)).amplitude[state];
    // where the orbit leaves the model's domain (a constraint not positive on it)
    let outside = |q: &[f64], r: &Response| -> Option<String> {
        if opts.ignore_constraints {
            return None;
        }
        let (g, k) = branch::events::margin(model, q, r)?;
        (g <= 0.0).then(|| {
            let c = &info.constraints[k];
            format!(
                "the orbit leaves the model's domain at {} = {}, {} = {}: {} ({})",
                info.params[i1].name,
                crate::dynamics::number::shown(q[i1]),
                info.params[p2].name,
                crate::dynamics::number::shown(q[p2]),
                c.message,
                c.name
            )
        })
    };
    let mut halves: Vec<(Vec<CyclePoint>, String)> = Vec::new();
    let mut found = 0usize;
    // strong resonances met on a torus curve, each at its point of the curve
    let mut resonances: Vec<(CycleSpecialKind, CyclePoint)> = Vec::new();
    for dir in [-1.0, 1.0] {
        let mut n_here = n;
        let mut sys = make(n_here);
        if sys.init_borders(&start).is_none() {
            return Err(not_solved());
        }
        sys.renew_borders(&start);
        let mut z = start.clone();
        let mut towards = &e2 * dir;
        let mut pts: Vec<CyclePoint> = Vec::new();
        let why: String;
        // the last point's theta, across changes of the harmonics
        let mut prev_theta: Option<f64> = None;
        loop {
            let mut stop: Option<String> = None;
            let mut more_harmonics = false;
            let copts = StepOptions {
                step: opts.step,
                max_step: opts.max_step,
                max_points: opts.max_points.saturating_sub(pts.len()) + 1,
                ..StepOptions::default()
            };
            // the last point and secant (scaled), for the test of a curve turning back on itself
            let mut last: Option<(DVector<f64>, Option<DVector<f64>>)> = None;
            let (ys, failed) = continuation::follow_partial(&sys, z.clone(), &towards, copts, |y| {
                let sc = sys.scales(y);
                let reversed = match &last {
                    Some((prev, Some(secant))) => (y - prev).component_div(&sc).dot(secant) < 0.0,
                    _ => false,
                };
                let secant = last.as_ref().map(|(prev, _)| (y - prev).component_div(&sc));
                let before = last.replace((y.clone(), secant)).map(|(p, _)| p);
                sys.renew_borders(y);
                let mm = sys.m();
                let r = harmonic::finish(model, y[mm], sys.bal.n, sys.coefficients(y));
                let ends_at = if kind == Kind::Torus {
                    let theta = sys.theta(y);
                    if let Some(t0) = prev_theta {
                        for (rk, z) in strong_resonances(&sys, before.as_ref(), t0, y) {
                            resonances.push((rk, point(&sys, &z)));
                        }
                    }
                    prev_theta = Some(theta);
                    resonance_end(folded_angle(theta))
                } else {
                    None
                };
                if let Some((rk, text)) = ends_at {
                    resonances.push((rk, point(&sys, y)));
                    stop = Some(text.into());
                } else if reversed {
                    // a smooth curve followed in small steps never does: the
                    // defining system is singular here (a codimension-two point)
                    stop = Some(format!(
                        "the curve cannot be followed past {} = {}, {} = {} (the continuation turns back on itself: a singular point of the defining system)",
                        info.params[i1].name,
                        crate::dynamics::number::shown(y[mm + 1]),
                        info.params[p2].name,
                        crate::dynamics::number::shown(y[mm + 2])
                    ));
                } else if let Some(why) = outside(&sys.params(y), &r) {
                    stop = Some(why);
                } else if tail(&r) > opts.tail {
                    more_harmonics = true;
                } else if y[mm + 2] < lo || y[mm + 2] > hi {
                    stop = Some(format!("{} leaves its range", info.params[p2].name));
                } else if r.period() > opts.max_period_ratio * first_period {
                    stop = Some(format!(
                        "the period grew to {:.6e} s, {} times the first (towards a homoclinic orbit?)",
                        r.period(),
                        opts.max_period_ratio
                    ));
                } else if r.amplitude[state] < 1e-3 * amp_start {
                    stop = Some(match kind {
                        Kind::Fold => "the cycles shrink to the equilibrium: the curve ends at a generalised-Hopf (Bautin) point of the Hopf curve".into(),
                        Kind::PeriodDoubling => "the cycles shrink to the equilibrium (a Hopf point with a root at half its frequency?)".into(),
                        Kind::Torus => "the cycles shrink to the equilibrium: the curve ends at a double-Hopf (Hopf-Hopf) point of the Hopf curve".into(),
                    });
                } else {
                    found += 1;
                    progress(found);
                    return Flow::Continue;
                }
                Flow::Stop
            });
            // every point but the start (kept already) and one that stopped the continuation
            let keep = ys.len().saturating_sub(usize::from(stop.is_some() || more_harmonics));
            for y in ys.iter().take(keep).skip(usize::from(!pts.is_empty())) {
                pts.push(point(&sys, y));
            }
            if let Some(s) = &stop {
                // the point past the range moved onto its end
                let last = ys.last().expect("a stopped continuation has a point");
                let mm = sys.m();
                if last[mm + 2] < lo || last[mm + 2] > hi {
                    let mut pred = last.clone();
                    pred[mm + 2] = if last[mm + 2] > hi { hi } else { lo };
                    if let Some(y) = solve_at(&sys, &pred, &along_p2(&sys)) {
                        pts.push(point(&sys, &y));
                    }
                }
                why = s.clone();
                break;
            }
            if more_harmonics {
                let back = ys.len().saturating_sub(2);
                let n_new = (n_here + n_here / 2).max(n_here + 2);
                if n_new > opts.max_harmonics || ys.len() < 2 {
                    why = format!("the orbit needs more than {} harmonics", opts.max_harmonics.min(n_here));
                    break;
                }
                let (from, secant) = (&ys[back], &ys[ys.len() - 1] - &ys[back]);
                let next = make(n_new);
                let lift = |y: &DVector<f64>| {
                    let mm = sys.m();
                    next.pack(&pad_to(&sys.coefficients(y), n_here, n_new), y.rows(mm, y.len() - mm).as_slice())
                };
                let z_new = lift(from);
                let t_new = lift(&(from + &secant)) - &z_new;
                if next.init_borders(&z_new).is_none() {
                    why = "the defining system with more harmonics is singular".into();
                    break;
                }
                let Some(zs) = solve_at(&next, &z_new, &along_p2(&next)) else {
                    why = "the orbit could not be solved with more harmonics".into();
                    break;
                };
                (sys, z, towards, n_here) = (next, zs, t_new, n_new);
                continue;
            }
            // a continuation stopped by a declared bound of a parameter: the
            // curve's point on that bound
            if let (Some(e), Some(last)) = (&failed, ys.last()) {
                let mm = sys.m();
                let near = |v: f64, b: f64, scale: f64| (v - b).abs() <= 1e-3 * scale;
                if let Some(b) = [lo, hi].into_iter().find(|&b| near(last[mm + 2], b, hi - lo)) {
                    let mut pred = last.clone();
                    pred[mm + 2] = b;
                    if let Some(y) = solve_at(&sys, &pred, &along_p2(&sys)) {
                        pts.push(point(&sys, &y));
                    }
                    why = format!("{} leaves its range", info.params[p2].name);
                    break;
                }
                let pi = &info.params[i1];
                let edge = [pi.min, pi.max, pi.is_delay.then_some(0.0)]
                    .into_iter()
                    .flatten()
                    .find(|&b| near(last[mm + 1], b, scales[0]));
                if let Some(b) = edge {
                    why = format!("{} reaches the end of its domain ({b}; {e})", pi.name);
                    break;
                }
            }
            why = match failed {
                Some(e) => format!("the continuation cannot go on ({e})"),
                None if pts.len() >= opts.max_points => "the largest number of points".into(),
                None => "no step could be taken".into(),
            };
            break;
        }
        halves.push((pts, why));
    }
    let (back, back_why) = halves.remove(0);
    let (fwd, fwd_why) = halves.remove(0);
    let points: Vec<CyclePoint> = back.into_iter().skip(1).rev().chain(fwd).collect();
    let mut special = cusps(kind, &points);
    special.extend(crossings(kind, &points));
    special.extend(resonances.into_iter().map(|(rk, q)| resonance(rk, q, &points)));
    special.sort_by_key(|s| s.after);
    Ok(CycleCurve { kind, p1_index: i1, p2_index: p2, start: sp, points, special, ends: [back_why, fwd_why] })
}

/// The cos of the angle between two successive steps of the curve in the
/// (P1, P2) plane below which it is a cusp: the steps turn by more than 120
/// degrees. At an ordinary turning point of the curve in one parameter the
/// other goes on, and the steps turn by little.
pub const CUSP_COS: f64 = -0.5;

/// Where the curve's projection onto (P1, P2) has a cusp: both parameters
/// turn back at one point (the steps before and after it, each parameter
/// scaled by its span over the curve, at more than 120 degrees). On a fold
/// curve this is a cusp of cycles, where the two folds of the one-parameter
/// branches meet and vanish; on a period-doubling curve, where two period
/// doublings do. Detected, not refined: located at the point where the
/// steps turn, to within a step of the curve.
fn cusps(kind: Kind, points: &[CyclePoint]) -> Vec<CycleSpecial> {
    let span = |f: fn(&CyclePoint) -> f64| {
        let (lo, hi) = points.iter().map(f).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        (hi - lo).max(f64::MIN_POSITIVE)
    };
    let (s1, s2) = (span(|q| q.p1), span(|q| q.p2));
    let step = |a: &CyclePoint, b: &CyclePoint| ((b.p1 - a.p1) / s1, (b.p2 - a.p2) / s2);
    let mut out = Vec::new();
    for k in 1..points.len().saturating_sub(1) {
        let (u, v) = (step(&points[k - 1], &points[k]), step(&points[k], &points[k + 1]));
        let (nu, nv) = (u.0.hypot(u.1), v.0.hypot(v.1));
        if nu == 0.0 || nv == 0.0 {
            continue;
        }
        let cos = (u.0 * v.0 + u.1 * v.1) / (nu * nv);
        if cos < CUSP_COS {
            let q = &points[k];
            out.push(CycleSpecial {
                kind: CycleSpecialKind::Cusp,
                p1: q.p1,
                p2: q.p2,
                period: q.period,
                after: k,
                detail: format!(
                    "both parameters turn back (the steps turn by {:.0} degrees): the two {}s of the one-parameter branches meet and vanish",
                    cos.acos().to_degrees(),
                    kind.name()
                ),
            });
        }
    }
    out
}

/// The angle of the critical pair within which a torus curve ends at a
/// 1:1 or 1:2 resonance (rad): there the pair meets at +1 or -1 and the
/// defining system, singular at theta = 0 for the trivial multiplier and
/// branching onto the period-doubling curve at theta = pi, no longer
/// follows one pair.
pub const RESONANCE_END: f64 = 0.02;

/// Whether a torus curve ends at a strong resonance at the folded angle
/// `angle`, and why.
fn resonance_end(angle: f64) -> Option<(CycleSpecialKind, &'static str)> {
    if angle < RESONANCE_END {
        Some((
            CycleSpecialKind::Resonance1,
            "the critical pair reaches +1: a 1:1 resonance, where the torus curve meets a fold curve",
        ))
    } else if angle > std::f64::consts::PI - RESONANCE_END {
        Some((
            CycleSpecialKind::Resonance2,
            "the critical pair reaches -1: a 1:2 resonance, where the torus curve meets a period-doubling curve",
        ))
    } else {
        None
    }
}

/// The 1:3 and 1:4 resonances between a torus curve's points with angles
/// `t0` and `y`'s, each solved on the defining system with theta fixed (the
/// hyperplane theta = const), from the point between `before` (the previous
/// point, when of the same system) and `y`.
fn strong_resonances(
    sys: &Defining,
    before: Option<&DVector<f64>>,
    t0: f64,
    y: &DVector<f64>,
) -> Vec<(CycleSpecialKind, DVector<f64>)> {
    use std::f64::consts::PI;
    let (m, t1) = (sys.m(), sys.theta(y));
    let mut out = Vec::new();
    for (rk, alpha) in [(CycleSpecialKind::Resonance3, 2.0 * PI / 3.0), (CycleSpecialKind::Resonance4, PI / 2.0)] {
        // the values of theta whose folded angle is alpha, near the step
        let k0 = (t1 / (2.0 * PI)).round() as i64;
        let crossed = (k0 - 1..=k0 + 1)
            .flat_map(|k| [alpha + 2.0 * PI * k as f64, -alpha + 2.0 * PI * k as f64])
            .find(|&c| (c - t0) * (c - t1) <= 0.0 && t0 != t1);
        let Some(c) = crossed else { continue };
        let mut guess = match before {
            Some(b) if b.len() == y.len() => b + (y - b) * ((c - t0) / (t1 - t0)),
            _ => y.clone(),
        };
        guess[m + 3] = c;
        let mut e = DVector::<f64>::zeros(sys.dim());
        e[m + 3] = 1.0;
        if let Some(z) = solve_at(sys, &guess, &e) {
            out.push((rk, z));
        }
        sys.renew_borders(y);
    }
    out
}

/// A resonance met at the curve's point `q`, placed after the point of
/// `points` before it.
fn resonance(kind: CycleSpecialKind, q: CyclePoint, points: &[CyclePoint]) -> CycleSpecial {
    let nearest = (0..points.len())
        .min_by(|&a, &b| {
            let d = |k: usize| ((points[k].p1 - q.p1).abs(), (points[k].p2 - q.p2).abs());
            let (da, db) = (d(a), d(b));
            (da.0 + da.1).total_cmp(&(db.0 + db.1))
        })
        .unwrap_or(0);
    let angle = q.angle.unwrap_or(0.0);
    // the point before: the nearest one or its predecessor, by the angle
    let after = match points.get(nearest).and_then(|p| p.angle) {
        Some(a) if nearest > 0 && points[nearest - 1].angle.is_some_and(|b| (b - angle) * (a - angle) <= 0.0) => {
            nearest - 1
        }
        _ => nearest,
    };
    let detail = match kind {
        CycleSpecialKind::Resonance1 | CycleSpecialKind::Resonance2 => {
            "where the curve ends (detected, not refined)".to_string()
        }
        _ => format!(
            "the critical pair at exp(+-{:.6} i): the invariant torus may lock onto a cycle of {} times the period",
            angle,
            if kind == CycleSpecialKind::Resonance3 { 3 } else { 4 }
        ),
    };
    CycleSpecial { kind, p1: q.p1, p2: q.p2, period: q.period, after, detail }
}

/// The critical multiplier among the nontrivial ones `rest` (nearest +1, -1
/// or `exp(i angle)`; on a torus curve the member of the pair above the real
/// axis) and the largest of the others (on a torus curve without the
/// critical one's conjugate).
fn critical_and_leading(kind: Kind, angle: f64, mut rest: Vec<C64>) -> (Option<C64>, Option<C64>) {
    let up = |x: C64| if kind == Kind::Torus && x.im < 0.0 { x.conj() } else { x };
    let target = kind.critical(angle);
    let nearest = |rest: &[C64], to: C64| {
        (0..rest.len()).min_by(|&a, &b| (rest[a] - to).norm().total_cmp(&(rest[b] - to).norm()))
    };
    let Some(k) =
        (0..rest.len()).min_by(|&a, &b| (up(rest[a]) - target).norm().total_cmp(&(up(rest[b]) - target).norm()))
    else {
        return (None, None);
    };
    let critical = rest.remove(k);
    if kind == Kind::Torus {
        if let Some(j) = nearest(&rest, critical.conj()) {
            rest.remove(j);
        }
    }
    let leading = rest.into_iter().max_by(|a, b| a.norm().total_cmp(&b.norm()));
    (Some(up(critical)), leading)
}

/// Where the largest non-critical multiplier of two successive points lies
/// on either side of the unit circle: the curve meets another bifurcation,
/// named by the kind of the curve and where the multiplier crosses (+1, -1,
/// or as a complex pair). Detected, not refined: placed by linear
/// interpolation of the log of the multiplier's modulus between the two
/// points.
fn crossings(kind: Kind, points: &[CyclePoint]) -> Vec<CycleSpecial> {
    let mut out = Vec::new();
    for (k, w) in points.windows(2).enumerate() {
        let (Some(a), Some(b)) = (w[0].leading, w[1].leading) else { continue };
        // ln |mu|: a multiplier exp(lambda T) moves with its exponent
        let (fa, fb) = (a.norm().ln(), b.norm().ln());
        if fa * fb >= 0.0 || !(fa.is_finite() && fb.is_finite()) {
            continue;
        }
        let s = fa / (fa - fb);
        let z = a + (b - a) * s;
        let complex = a.im.abs() > 1e-6 * a.norm() && b.im.abs() > 1e-6 * b.norm();
        let (what, other) = if complex {
            ("a complex pair", "torus")
        } else if z.re > 0.0 {
            ("a real multiplier at +1", "fold")
        } else {
            ("a real multiplier at -1", "period-doubling")
        };
        let special = match (kind, other) {
            (Kind::Fold, "period-doubling") | (Kind::PeriodDoubling, "fold") => CycleSpecialKind::FoldFlip,
            (Kind::Fold, "torus") | (Kind::Torus, "fold") => CycleSpecialKind::FoldTorus,
            (Kind::PeriodDoubling, "torus") | (Kind::Torus, "period-doubling") => CycleSpecialKind::FlipTorus,
            (Kind::Torus, "torus") => CycleSpecialKind::TorusTorus,
            // a second +1 on a fold curve, a second -1 on a period-doubling curve
            _ => continue,
        };
        let lerp = |x: f64, y: f64| x + (y - x) * s;
        out.push(CycleSpecial {
            kind: special,
            p1: lerp(w[0].p1, w[1].p1),
            p2: lerp(w[0].p2, w[1].p2),
            period: lerp(w[0].period, w[1].period),
            after: k,
            detail: format!(
                "{what} besides the critical one crosses the unit circle ({:.6}{:+.6}i, |mu| {:.6} -> {:.6}): the curve meets a {other} curve (detected, not refined)",
                z.re,
                z.im,
                a.norm(),
                b.norm()
            ),
        });
    }
    out
}
