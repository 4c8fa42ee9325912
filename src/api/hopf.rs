//! Hopf points of the equilibrium in one parameter, with the normal form of
//! the cycle (`maglev analyze hopf`, `maglev.hopf`).

use serde::{Deserialize, Serialize};

use super::{bounded, pair, required, AnalysisError, StateValues};
use crate::analysis::hopf::{Direction, HopfPoint, Tracker};
use crate::dynamics::model::{Model, ModelInfo};

/// Every Hopf point of the equilibrium in `param` over `range`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HopfRequest {
    /// The bifurcation parameter.
    pub param: String,
    /// The search range, in the parameter's unit (default: half to twice
    /// the parameter's value; 0 to 1 where it is 0).
    pub range: Option<(f64, f64)>,
    /// Parameter samples that bracket the crossings, in [2, 10000].
    pub samples: usize,
}

impl Default for HopfRequest {
    fn default() -> Self {
        HopfRequest { param: String::new(), range: None, samples: 40 }
    }
}

/// The side of the critical value the cycles lie on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    Above,
    Below,
    /// A degenerate point (l1 = 0): the normal form predicts no cycle.
    None,
}

/// A Hopf point of the equilibrium with the normal form of its cycle.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopfSummary {
    pub model: String,
    pub variant: String,
    pub param: String,
    /// Critical value, in the parameter's unit.
    pub critical: f64,
    /// Crossing frequency, rad/s.
    pub omega: f64,
    /// `2 pi / omega`, s.
    pub period: f64,
    /// `d lambda / d param` at the crossing, `[re, im]`, 1/s per unit of the parameter.
    pub dlambda_dparam: [f64; 2],
    /// Poincare normal-form coefficient `[re, im]` in the normalisation `normalization`.
    pub c1: [f64; 2],
    pub normalization: String,
    /// First Lyapunov coefficient `Re c1 / omega`, s.
    pub l1: f64,
    pub direction: Direction,
    pub side: Side,
    /// Half peak-to-peak amplitude of each state is about `coefficient * sqrt(|mu - mu_c|)`.
    pub amplitude: StateValues,
    /// `dT / d param` on the cycle, s per unit of the parameter.
    pub period_slope: f64,
    /// Further crossings in the range, in the order found.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub others: Vec<HopfSummary>,
}

impl HopfSummary {
    pub fn of(info: &ModelInfo, h: &HopfPoint) -> Self {
        HopfSummary {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            param: h.param.clone(),
            critical: h.critical,
            omega: h.omega,
            period: h.period,
            dlambda_dparam: pair(h.dlambda),
            c1: pair(h.c1),
            normalization: HopfPoint::normalization().to_string(),
            l1: h.l1,
            direction: h.direction,
            side: match (h.direction, h.above) {
                (Direction::Degenerate, _) => Side::None,
                (_, true) => Side::Above,
                (_, false) => Side::Below,
            },
            amplitude: info.state_map(&h.amplitude),
            period_slope: h.period_slope,
            others: Vec::new(),
        }
    }
}

impl HopfRequest {
    /// The request's own bounds.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        required("param", &self.param)?;
        bounded("samples", self.samples, 2, super::limits::HOPF_SAMPLES)
    }

    /// The first Hopf point found, with the others in [`HopfSummary::others`].
    pub fn run(&self, model: &dyn Model, p: &[f64]) -> Result<HopfSummary, AnalysisError> {
        self.validate()?;
        super::spectral_size(model.info())?;
        let t = Tracker::new(model, p, &self.param)?;
        let v = p[t.index];
        let (lo, hi) = match self.range {
            Some(r) => r,
            None if v != 0.0 => (0.5 * v.min(2.0 * v), 2.0 * v.max(0.5 * v)),
            None => (0.0, 1.0),
        };
        super::admitted(model.info(), t.index, "range", (lo, hi))?;
        let points = t.crossings(lo, hi, self.samples)?;
        let info = model.info();
        let mut first = HopfSummary::of(info, &points[0]);
        first.others = points[1..].iter().map(|h| HopfSummary::of(info, h)).collect();
        Ok(first)
    }
}
