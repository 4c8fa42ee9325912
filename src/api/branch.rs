//! The branch of periodic orbits from a Hopf point, continued in its
//! parameter (`maglev analyze branch`, `maglev.branch`).

use serde::{Deserialize, Serialize};

use super::{
    around, chosen_hopf, floquet_bounded, floquet_limits, ordered, pair, pairs, required, AnalysisError, StateValues,
};
use crate::analysis::branch::resolution::REPORTED;
use crate::analysis::branch::{self, Branch, End, SpecialKind};
use crate::analysis::hopf::Direction;
use crate::dynamics::model::Model;

/// The branch of periodic orbits in `param` from the Hopf point nearest to
/// its current value within `range`, continued within the range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BranchRequest {
    /// The continuation parameter.
    pub param: String,
    /// The parameter's range: the Hopf point is sought in it and the branch
    /// ends at its ends (default: half to one and a half times the value).
    pub range: Option<(f64, f64)>,
    /// Start from the `hopf`-th Hopf point of the range (1: the lowest)
    /// instead of the one nearest the parameter's value.
    pub hopf: Option<usize>,
    /// Continue past orbits that violate a constraint of the model; the
    /// first violation is still reported.
    pub ignore_constraints: bool,
    /// Chebyshev nodes the Floquet collocation (delay models) starts from,
    /// from 2 to `2000 / states - 1`; raised by half, up to
    /// [`MAX_AUTO_NODES`](super::floquet::MAX_AUTO_NODES) unless more were asked
    /// for, until the reported multipliers change by at most 1e-9 from one
    /// count to the next at the orbits checked
    /// ([`resolution`](crate::analysis::branch::resolution)).
    pub nodes: usize,
    /// Where the branch is born: at the Hopf point (the default), or at the
    /// first period doubling of the branch from it (`period-doubling`).
    #[serde(rename = "from")]
    pub origin: Origin,
}

/// Where a branch is born.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Origin {
    #[default]
    Hopf,
    PeriodDoubling,
}

impl Default for BranchRequest {
    fn default() -> Self {
        BranchRequest {
            param: String::new(),
            range: None,
            hopf: None,
            ignore_constraints: false,
            nodes: 24,
            origin: Origin::Hopf,
        }
    }
}

/// One orbit of a branch (`points`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchOrbit {
    pub param: f64,
    /// s.
    pub period: f64,
    pub harmonics: usize,
    /// Relative size of the highest two harmonics: the orbit's estimated relative error.
    pub accuracy: f64,
    /// Half peak-to-peak amplitude of every state.
    pub amplitude: StateValues,
    pub mean: StateValues,
    /// The largest nontrivial Floquet multipliers `[re, im]` (at most
    /// [`REPORTED`](crate::analysis::branch::resolution::REPORTED)), largest modulus first.
    pub multipliers: Vec<[f64; 2]>,
    pub largest: f64,
    /// `|mu - 1|` of the trivial multiplier.
    pub trivial_error: f64,
    pub stable: bool,
    /// Whether the multipliers are trusted (`trivial_error` <= 1e-4); `stable` is false when not.
    pub reliable: bool,
    /// Smallest value of the model's constraints on the orbit (positive: inside its domain).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
}

/// A special point of a branch (`special`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchSpecial {
    pub kind: SpecialKind,
    pub param: f64,
    /// s.
    pub period: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multiplier: Option<[f64; 2]>,
    pub detail: String,
}

/// Why a branch ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EndReason {
    Range,
    Constraint,
    Period,
    Homoclinic,
    Harmonics,
    Hopf,
    Rejoined,
    Singular,
    Continuation,
    MaxPoints,
}

impl EndReason {
    fn of(end: &End) -> Self {
        match end {
            End::Range => EndReason::Range,
            End::Constraint(_) => EndReason::Constraint,
            End::Period(_) => EndReason::Period,
            End::Homoclinic(..) => EndReason::Homoclinic,
            End::Harmonics(_) => EndReason::Harmonics,
            End::Hopf => EndReason::Hopf,
            End::Rejoined => EndReason::Rejoined,
            End::Continuation(_) => EndReason::Continuation,
            End::Singular(_) => EndReason::Singular,
            End::MaxPoints => EndReason::MaxPoints,
        }
    }
}

/// Why and where a branch ends (`end`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchEnd {
    pub reason: EndReason,
    pub message: String,
    /// The parameter of the last orbit.
    pub param: f64,
}

/// The Hopf point a branch starts from (`hopf`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchStart {
    pub critical: f64,
    /// rad/s.
    pub omega: f64,
    /// s.
    pub period: f64,
    /// s.
    pub l1: f64,
    pub direction: Direction,
}

/// The collocation of a branch's multipliers (`collocation`; absent for
/// models without delays, whose multipliers need none).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchCollocation {
    /// Chebyshev nodes of every orbit's multipliers.
    pub nodes: usize,
    /// The estimated error of the reported multipliers and the trivial one
    /// (absolute; relative above modulus 1), the largest over the orbits
    /// checked: the collocation's, extrapolated from the changes between
    /// `nodes / 2`, `2 nodes / 3` and `nodes`, or the trivial multiplier's
    /// distance from 1 where that is larger.
    pub error: f64,
    /// Orbits checked (evenly spread, the longest period, the most
    /// harmonics, both sides of each change of stability).
    pub checked: usize,
    /// Whether `error` is within 1e-9.
    pub met: bool,
    /// The largest distance of the trivial multiplier from 1 over the
    /// orbits checked: an error that more nodes do not remove (the orbit's
    /// and the time stepping's).
    pub floor: f64,
}

/// A branch of periodic orbits.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchSummary {
    pub model: String,
    pub variant: String,
    pub param: String,
    pub range: [f64; 2],
    pub hopf: BranchStart,
    /// For a branch switched onto at a period doubling: that point.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub switched: Option<BranchSpecial>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collocation: Option<BranchCollocation>,
    pub points: Vec<BranchOrbit>,
    pub special: Vec<BranchSpecial>,
    pub end: BranchEnd,
}

impl BranchRequest {
    /// The request's own bounds for this model.
    pub fn validate(&self, model: &dyn Model) -> Result<(), AnalysisError> {
        required("param", &self.param)?;
        if let Some(r) = self.range {
            ordered("range", r)?;
        }
        let info = model.info();
        floquet_bounded(info, "nodes", self.nodes, 2, floquet_limits(info).0)
    }

    /// The summary and the branch itself; `progress` is told the number of
    /// orbits so far.
    pub fn run(
        &self,
        model: &dyn Model,
        p: &[f64],
        progress: impl FnMut(usize),
    ) -> Result<(BranchSummary, Branch), AnalysisError> {
        let info = model.info();
        let index = info.param(&self.param)?;
        self.validate(model)?;
        let name = &self.param;
        let (lo, hi) = self.range.unwrap_or_else(|| around(p[index]));
        ordered("range", (lo, hi))?;
        super::admitted(info, index, "range", (lo, hi))?;
        let h = chosen_hopf(model, p, name, lo, hi, self.hopf)?;
        let mut opts = branch::Options::new((lo, hi));
        opts.ignore_constraints = self.ignore_constraints;
        opts.nodes = self.nodes;
        opts.max_nodes = floquet_limits(info).0.min(super::floquet::MAX_AUTO_NODES).max(self.nodes);
        let b = match self.origin {
            Origin::Hopf => branch::from_hopf(model, &h, &opts, progress)?,
            Origin::PeriodDoubling => {
                let primary = branch::from_hopf(model, &h, &opts, |_| {})?;
                branch::period_doubled(model, &primary, &opts, progress)?
            }
        };
        let special_of = |s: &branch::SpecialPoint| BranchSpecial {
            kind: s.kind,
            param: s.param,
            period: s.period,
            multiplier: s.multiplier.map(pair),
            detail: s.detail.clone(),
        };
        let points = b
            .points
            .iter()
            .map(|o| BranchOrbit {
                param: o.param,
                period: o.response.period(),
                harmonics: o.response.harmonics,
                accuracy: o.accuracy,
                amplitude: info.state_map(&o.response.amplitude),
                mean: info.state_map(&o.response.mean),
                multipliers: pairs(&o.multipliers, REPORTED),
                largest: o.largest,
                trivial_error: (o.trivial - 1.0).norm(),
                stable: o.stable,
                reliable: o.reliable,
                margin: o.margin.map(|m| m.0),
            })
            .collect();
        let special = b.special.iter().map(special_of).collect();
        let summary = BranchSummary {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            param: name.to_string(),
            range: [lo, hi],
            hopf: BranchStart {
                critical: h.critical,
                omega: h.omega,
                period: h.period,
                l1: h.l1,
                direction: h.direction,
            },
            switched: b.switched.as_ref().map(special_of),
            collocation: b.resolution.error.map(|error| BranchCollocation {
                nodes: b.resolution.nodes,
                error,
                checked: b.resolution.checked,
                met: b.resolution.met,
                floor: b.resolution.floor,
            }),
            points,
            special,
            end: BranchEnd {
                reason: EndReason::of(&b.end),
                message: b.end.reason(),
                param: b.points.last().map_or(h.critical, |o| o.param),
            },
        };
        Ok((summary, b))
    }
}
