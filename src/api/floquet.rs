//! Floquet multipliers of a periodic solution, by Chebyshev collocation and,
//! as a cross-check, by the paper's finite differences (`maglev analyze
//! floquet`, `maglev.floquet`).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use super::{
    admitted, around, floquet_sizes, nearest_hopf, ordered, pairs, AnalysisError, Hint, Solution, StateValues,
};
use crate::analysis::branch::{self, End, OrbitPoint};
use crate::analysis::critical;
use crate::analysis::floquet::{Discretisation, Multipliers, PeriodicSystem};
use crate::analysis::harmonic;
use crate::analysis::hopf::Direction;
use crate::dynamics::model::Model;

/// Floquet multipliers of the periodic response of a forced model (forcing
/// frequency parameter `forcing`) or, with `param`, of the periodic orbit of
/// an autonomous model born at the Hopf point in `param` nearest to its
/// value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FloquetRequest {
    /// The forcing-frequency parameter (Hz) of a forced model.
    pub forcing: String,
    /// For an autonomous model: the parameter of the Hopf point the orbit
    /// is born at; the orbit is reached along its branch.
    pub param: Option<String>,
    /// With `param`: the range of the parameter in which the Hopf point is
    /// sought and the branch runs to the parameter's value (which it must
    /// hold); default half to one and a half times the value.
    pub range: Option<(f64, f64)>,
    /// Continue the branch past orbits that violate a constraint of the
    /// model (the mathematical branch outside the physical domain).
    pub ignore_constraints: bool,
    /// Chebyshev nodes the collocation starts from, from 2 to `2000 / states
    /// - 1`; raised by half until the reported multipliers agree between two
    /// counts to 1e-9 ([`PeriodicSystem::multipliers_converged`]).
    pub nodes: usize,
    /// Cross-check by the paper's finite differences (Wu et al. 2021, eqs.
    /// (29)-(32)) with this many stages per delay and twice as many,
    /// extrapolated; most of the run time, so opt-in.
    pub check: Option<usize>,
    /// How many multipliers to report.
    pub count: usize,
}

impl Default for FloquetRequest {
    fn default() -> Self {
        FloquetRequest {
            forcing: "f".into(),
            param: None,
            range: None,
            ignore_constraints: false,
            nodes: 16,
            check: None,
            count: 6,
        }
    }
}

/// The most nodes the collocation is raised to on its own (the work grows
/// as the cube of the nodes: 64 nodes of a two-state delay model take about
/// a second).
pub const MAX_AUTO_NODES: usize = 64;

/// The Chebyshev side of a Floquet summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChebyshevVerdict {
    /// The nodes of the reported multipliers.
    pub nodes: usize,
    pub largest: f64,
    /// Estimated error of the reported multipliers (their largest change
    /// from the previous node count).
    pub error: f64,
}

/// The finite-difference side (Wu et al. 2021, eqs. (29)-(32)) at N and 2N stages.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FiniteDifferenceVerdict {
    pub stages: [usize; 2],
    pub largest: [f64; 2],
    /// Richardson extrapolation of the two (first-order method).
    pub extrapolated: f64,
    /// At 2N stages.
    pub multipliers: Vec<[f64; 2]>,
}

/// Floquet multipliers of a periodic solution.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FloquetSummary {
    pub model: String,
    pub variant: String,
    /// A forced response or an orbit.
    pub kind: Solution,
    /// s.
    pub period: f64,
    pub harmonics: usize,
    pub amplitude: StateValues,
    pub mean: StateValues,
    /// Chebyshev multipliers `[re, im]`, largest modulus first.
    pub multipliers: Vec<[f64; 2]>,
    /// Largest modulus (of an orbit: without the trivial multiplier).
    pub largest: f64,
    pub stable: bool,
    /// `|mu - 1|` of an orbit's trivial multiplier.
    pub trivial_error: Option<f64>,
    pub chebyshev: ChebyshevVerdict,
    /// The cross-check by the paper's finite differences (only when asked: `check`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finite_difference: Option<FiniteDifferenceVerdict>,
}

impl FloquetRequest {
    /// The request's own bounds for this model.
    pub fn validate(&self, model: &dyn Model) -> Result<(), AnalysisError> {
        if let Some(r) = self.range {
            if self.param.is_none() {
                return Err(AnalysisError::invalid(
                    "range",
                    "is the range of `param` (an orbit's branch); a forced response has none".to_string(),
                ));
            }
            ordered("range", r)?;
        }
        floquet_sizes(model.info(), self.nodes, self.check)
    }

    /// The multipliers by collocation and, with `check`, by finite differences.
    pub fn run(&self, model: &dyn Model, p: &[f64]) -> Result<FloquetSummary, AnalysisError> {
        self.validate(model)?;
        let info = model.info();
        let (nodes, count) = (self.nodes, self.count);
        let (response, autonomous) = match (info.param_index(&self.forcing), &self.param) {
            (Some(fi), None) => {
                let f = p[fi];
                if !(f > 0.0 && f.is_finite()) {
                    return Err(AnalysisError::unanswered(format!(
                        "the forcing frequency {} = {f} Hz must be positive",
                        self.forcing
                    )));
                }
                (harmonic::converged(model, p, 2.0 * PI * f, 1e-9, 24)?, false)
            }
            (_, Some(name)) => {
                (orbit_on_branch(model, p, name, self.range, self.ignore_constraints, nodes.max(16))?.response, true)
            }
            (None, None) => {
                return Err(AnalysisError::Unanswered {
                    message: format!("{} has no forcing parameter `{}`", info.full_name(), self.forcing),
                    hint: Some(Hint {
                        field: "param",
                        text: "names the parameter of a Hopf point, for its periodic orbit",
                    }),
                })
            }
        };
        let sys = PeriodicSystem::of(model, p, &response);
        // every reported multiplier (and the trivial one) to 1e-9, with at
        // most MAX_AUTO_NODES nodes unless more were asked for
        let limit = super::floquet_limits(info).0.min(MAX_AUTO_NODES).max(nodes);
        let conv = sys.multipliers_converged(nodes, count + 1, 1e-9, limit)?;
        let cheb = conv.multipliers;
        let verdict = |mu: &Multipliers| {
            if autonomous {
                mu.nontrivial().1.first().map_or(0.0, |z| z.norm())
            } else {
                mu.spectral_radius()
            }
        };
        let rc = verdict(&cheb);
        let finite_difference = match self.check {
            Some(stages) => {
                let fd1 = sys.multipliers(Discretisation::FiniteDifference { stages })?;
                let fd2 = sys.multipliers(Discretisation::FiniteDifference { stages: 2 * stages })?;
                let (r1, r2) = (verdict(&fd1), verdict(&fd2));
                Some(FiniteDifferenceVerdict {
                    stages: [stages, 2 * stages],
                    largest: [r1, r2],
                    extrapolated: critical::richardson(r1, r2),
                    multipliers: pairs(&fd2.values, count),
                })
            }
            None => None,
        };
        Ok(FloquetSummary {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            kind: if autonomous { Solution::Orbit } else { Solution::ForcedResponse },
            period: response.period(),
            harmonics: response.harmonics,
            amplitude: info.state_map(&response.amplitude),
            mean: info.state_map(&response.mean),
            multipliers: pairs(&cheb.values, count),
            largest: rc,
            stable: rc < 1.0,
            trivial_error: autonomous.then(|| (cheb.nontrivial().0 - 1.0).norm()),
            chebyshev: ChebyshevVerdict { nodes: cheb.discretisation.resolution(), largest: rc, error: conv.error },
            finite_difference,
        })
    }
}

/// The periodic orbit of an autonomous model at the current value of `name`,
/// reached along the branch born at the Hopf point nearest to it
/// ([`branch::from_hopf`]) instead of jumping there from the normal form, so
/// that it is found wherever the branch reaches. Fails with the branch's
/// reason where it ends before the value (a constraint of the model fails on
/// the orbit, unless ignored).
pub fn orbit_on_branch(
    model: &dyn Model,
    p: &[f64],
    name: &str,
    range: Option<(f64, f64)>,
    ignore_constraints: bool,
    nodes: usize,
) -> Result<OrbitPoint, AnalysisError> {
    let info = model.info();
    let index = info.param(name)?;
    let v = p[index];
    let (lo, hi) = ordered("range", range.unwrap_or_else(|| around(v)))?;
    admitted(info, index, "range", (lo, hi))?;
    if !(lo..=hi).contains(&v) {
        return Err(AnalysisError::invalid(
            "range",
            format!("[{lo}, {hi}] must hold {name} = {v}, where the multipliers are wanted"),
        ));
    }
    let h = nearest_hopf(model, p, name, lo, hi)?;
    if h.direction == Direction::Degenerate {
        return Err(AnalysisError::unanswered(format!(
            "the Hopf point in {name} at {} is degenerate (l1 = 0): the normal form predicts no cycle to start from",
            h.critical
        )));
    }
    // the cycle side: straight to the value; otherwise the whole search range
    // (the branch may fold back past the Hopf point)
    let cycle_side = (v > h.critical) == h.above && v != h.critical;
    let range = if cycle_side { (v.min(h.critical), v.max(h.critical)) } else { (lo, hi) };
    let mut opts = branch::Options::new(range);
    opts.ignore_constraints = ignore_constraints;
    // the orbits on the way need no multipliers
    opts.nodes = 0;
    let b = branch::from_hopf(model, &h, &opts, |_| {})?;
    if let Some(o) = b.at(model, v, nodes) {
        return Ok(o);
    }
    let hint = matches!(b.end, End::Constraint(_))
        .then_some(Hint { field: "ignore_constraints", text: "continues the mathematical branch" });
    let side = if h.above { "above" } else { "below" };
    let message = if cycle_side {
        format!(
            "the branch of orbits from the Hopf point at {name} = {} ({}, cycles {side}) ends before {name} = {v}: {}",
            h.critical,
            h.direction.name(),
            b.end.reason(),
        )
    } else {
        format!(
            "{name} = {v} is on the side of the Hopf point at {} without cycles ({}: they exist {side}), and the branch from it does not come back to {v}: it ends at {name} = {}: {}",
            h.critical,
            h.direction.name(),
            b.points.last().map_or(h.critical, |o| o.param),
            b.end.reason(),
        )
    };
    Err(AnalysisError::Unanswered { message, hint })
}
