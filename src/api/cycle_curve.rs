//! A curve of cycle bifurcations in two parameters: the first fold of
//! cycles, period doubling or torus point of the branch in P1 continued in (P1, P2)
//! (`maglev analyze cycle-curve`, `maglev.cycle_curve`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{
    around, chosen_hopf, floquet_bounded, floquet_limits, ordered, pair, required, AnalysisError, StateValues,
};
use crate::analysis::branch;
use crate::analysis::cycle_curve::{self, Kind};
use crate::dynamics::model::Model;

/// The curve of the first point of `kind` on the branch in `params.0` (from
/// its Hopf point, within `start_range`), continued in `params` with the
/// second parameter within `range`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CycleCurveRequest {
    /// `fold` (of cycles), `period-doubling` or `torus` (Neimark-Sacker).
    pub kind: Kind,
    /// The two parameters: the branch is followed in the first, the curve in both.
    pub params: (String, String),
    /// The range of the second parameter (default: half to one and a half
    /// times its value, within its declared domain).
    pub range: Option<(f64, f64)>,
    /// The range of the first parameter for the branch the curve starts on:
    /// its Hopf point is sought in it (default: half to one and a half times
    /// the value).
    pub start_range: Option<(f64, f64)>,
    /// Start from the `hopf`-th Hopf point of the start range (1: the lowest)
    /// instead of the one nearest the first parameter's value.
    pub hopf: Option<usize>,
    /// Continue the start branch and the curve past orbits that violate a
    /// constraint of the model (outside the physical domain); else the curve
    /// ends at the first such orbit.
    pub ignore_constraints: bool,
    /// Chebyshev nodes of the Floquet collocation that checks each point's
    /// critical multiplier (delay models), from 2 to `2000 / states - 1`.
    pub nodes: usize,
}

impl Default for CycleCurveRequest {
    fn default() -> Self {
        CycleCurveRequest {
            kind: Kind::Fold,
            params: (String::new(), String::new()),
            range: None,
            start_range: None,
            hopf: None,
            ignore_constraints: false,
            nodes: 24,
        }
    }
}

/// One point of the curve (`points`): both parameters by name, the period
/// (s), the half peak-to-peak amplitude of every state, the harmonics and
/// the orbit's estimated relative error, and the critical Floquet
/// multiplier by collocation `[re, im]` (null where it is not trusted), and
/// on a torus curve the angle theta of the critical pair `exp(+-i theta)`
/// by the defining system (rad; null on the other curves).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CycleCurvePoint {
    #[serde(flatten)]
    pub params: BTreeMap<String, f64>,
    pub period: f64,
    pub amplitude: StateValues,
    pub harmonics: usize,
    pub accuracy: f64,
    pub multiplier: Option<[f64; 2]>,
    pub angle: Option<f64>,
}

/// The point of the branch in the first parameter the curve starts from (`start`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CycleCurveStart {
    /// The first parameter's value there.
    pub param: f64,
    /// s.
    pub period: f64,
    /// The branch's Hopf point in the first parameter.
    pub hopf: f64,
}

/// A codimension-two point met on the curve (`special`): its kind (`cusp`,
/// on a torus curve `resonance-1:1` .. `resonance-1:4`),
/// both parameters by name, the period (s) and what it means.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CycleCurveSpecial {
    pub kind: cycle_curve::CycleSpecialKind,
    #[serde(flatten)]
    pub params: BTreeMap<String, f64>,
    pub period: f64,
    pub detail: String,
}

/// A curve of cycle bifurcations in two parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CycleCurveSummary {
    pub model: String,
    pub variant: String,
    pub kind: Kind,
    pub params: [String; 2],
    /// The range of the second parameter.
    pub range: [f64; 2],
    /// The range of the first parameter for the start branch.
    pub start_range: [f64; 2],
    pub start: CycleCurveStart,
    pub points: Vec<CycleCurvePoint>,
    /// Codimension-two points met on the curve.
    pub special: Vec<CycleCurveSpecial>,
    /// Why the curve ends at its first and at its last point.
    pub ends: [String; 2],
}

impl CycleCurveRequest {
    /// The request's own bounds for this model.
    pub fn validate(&self, model: &dyn Model) -> Result<(), AnalysisError> {
        required("params", &self.params.0)?;
        required("params", &self.params.1)?;
        if self.params.0 == self.params.1 {
            return Err(AnalysisError::invalid(
                "params",
                format!("must be two different parameters (both are {})", self.params.0),
            ));
        }
        for (field, r) in [("range", self.range), ("start_range", self.start_range)] {
            if let Some(r) = r {
                ordered(field, r)?;
            }
        }
        let info = model.info();
        floquet_bounded(info, "nodes", self.nodes, 2, floquet_limits(info).0)
    }

    /// The curve; `progress` is told the number of points so far.
    pub fn run(
        &self,
        model: &dyn Model,
        p: &[f64],
        progress: impl FnMut(usize),
    ) -> Result<CycleCurveSummary, AnalysisError> {
        let info = model.info();
        let (p1, p2) = (&self.params.0, &self.params.1);
        let (i1, i2) = (info.param(p1)?, info.param(p2)?);
        self.validate(model)?;
        let (lo1, hi1) = ordered("start_range", self.start_range.unwrap_or_else(|| around(p[i1])))?;
        super::admitted(info, i1, "start_range", (lo1, hi1))?;
        let (lo, hi) = ordered("range", self.range.unwrap_or_else(|| around(p[i2])))?;
        super::admitted(info, i2, "range", (lo, hi))?;
        if !(lo..=hi).contains(&p[i2]) {
            return Err(AnalysisError::invalid(
                "range",
                format!("LO HI = ({lo}, {hi}) must contain {p2}'s value {}", p[i2]),
            ));
        }
        let h = chosen_hopf(model, p, p1, lo1, hi1, self.hopf)?;
        let mut bopts = branch::Options::new((lo1, hi1));
        bopts.ignore_constraints = self.ignore_constraints;
        // a fold is found by the turning parameter; a period doubling needs the multipliers
        bopts.nodes = if self.kind == Kind::Fold { 0 } else { self.nodes };
        // they only find the point, which is then solved on its defining system
        bopts.max_nodes = bopts.nodes;
        let b = branch::from_hopf(model, &h, &bopts, |_| {})?;
        let mut opts = cycle_curve::Options::new((lo, hi));
        opts.nodes = self.nodes;
        opts.ignore_constraints = self.ignore_constraints;
        let c = cycle_curve::from_branch(model, &b, self.kind, i2, &opts, progress)?;
        let named = |a: f64, b: f64| BTreeMap::from([(p1.to_string(), a), (p2.to_string(), b)]);
        Ok(CycleCurveSummary {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            kind: self.kind,
            params: [p1.to_string(), p2.to_string()],
            range: [lo, hi],
            start_range: [lo1, hi1],
            start: CycleCurveStart { param: c.start.param, period: c.start.period, hopf: h.critical },
            points: c
                .points
                .iter()
                .map(|q| CycleCurvePoint {
                    params: named(q.p1, q.p2),
                    period: q.period,
                    amplitude: info.state_map(&q.amplitude),
                    harmonics: q.harmonics,
                    accuracy: q.accuracy,
                    multiplier: q.multiplier.map(pair),
                    angle: q.angle,
                })
                .collect(),
            special: c
                .special
                .iter()
                .map(|s| CycleCurveSpecial {
                    kind: s.kind,
                    params: named(s.p1, s.p2),
                    period: s.period,
                    detail: s.detail.clone(),
                })
                .collect(),
            ends: c.ends,
        })
    }
}
