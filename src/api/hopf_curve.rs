//! A Hopf curve in two parameters by continuation of the characteristic
//! equation, with the first Lyapunov coefficient along it (`maglev analyze
//! hopf-curve`, `maglev.hopf_curve`).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::{around, nearest_hopf, ordered, required, AnalysisError};
use crate::analysis::hopf_curve::{self, CodimTwo};
use crate::dynamics::model::Model;

/// The Hopf curve in `params = (P1, P2)` through the Hopf point in P1
/// (within `range`) nearest to its current value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HopfCurveRequest {
    /// The two parameters; the curve starts at the Hopf point in the first.
    pub params: (String, String),
    /// The range of the first parameter (default: half to one and a half
    /// times its value).
    pub range: Option<(f64, f64)>,
}

/// One point of a Hopf curve (`points`): the two parameters by name,
/// `omega` (rad/s), `l1` (s, null where the normal form fails) and
/// `others_unstable` (roots with positive real part besides the pair; 0
/// where the curve bounds the stable region).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopfCurvePoint {
    #[serde(flatten)]
    pub params: BTreeMap<String, f64>,
    pub omega: f64,
    pub l1: Option<f64>,
    pub others_unstable: usize,
}

/// What a special point of a Hopf curve is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum CurveSpecialKind {
    /// Generalised Hopf: l1 passes zero.
    Bautin,
    /// Zero-Hopf: a real root passes 0 too (l1 passes a pole).
    ZeroHopf,
    /// A 1:2 resonance: another root reaches 2 i omega (l1 passes a pole).
    HopfHopf,
}

/// A special point of a Hopf curve (`special`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopfCurveSpecial {
    pub kind: CurveSpecialKind,
    #[serde(flatten)]
    pub params: BTreeMap<String, f64>,
    pub omega: f64,
    /// Second Lyapunov coefficient at a Bautin point (null where it cannot be computed).
    pub l2: Option<f64>,
}

/// A Hopf curve in two parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopfCurveSummary {
    pub model: String,
    pub variant: String,
    pub params: [String; 2],
    /// The range of the first parameter.
    pub range: [f64; 2],
    pub points: Vec<HopfCurvePoint>,
    pub special: Vec<HopfCurveSpecial>,
    /// Why the curve ends at its first and at its last point.
    pub ends: [String; 2],
}

impl HopfCurveRequest {
    /// The request's own bounds.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        required("params", &self.params.0)?;
        required("params", &self.params.1)?;
        if let Some(r) = self.range {
            ordered("range", r)?;
        }
        Ok(())
    }

    /// The curve, its Bautin points and why it ends.
    pub fn run(&self, model: &dyn Model, p: &[f64]) -> Result<HopfCurveSummary, AnalysisError> {
        let info = model.info();
        let (p1, p2) = (&self.params.0, &self.params.1);
        let (i1, i2) = (info.param(p1)?, info.param(p2)?);
        self.validate()?;
        super::spectral_size(info)?;
        let (lo, hi) = ordered("range", self.range.unwrap_or_else(|| around(p[i1])))?;
        super::admitted(info, i1, "range", (lo, hi))?;
        let h = nearest_hopf(model, p, p1, lo, hi)?;
        let c = hopf_curve::from_hopf(model, &h, i2, &hopf_curve::Options::new((lo, hi)))?;
        let named = |a: f64, b: f64| BTreeMap::from([(p1.to_string(), a), (p2.to_string(), b)]);
        Ok(HopfCurveSummary {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            params: [p1.to_string(), p2.to_string()],
            range: [lo, hi],
            points: c
                .points
                .iter()
                .map(|q| HopfCurvePoint {
                    params: named(q.p1, q.p2),
                    omega: q.omega,
                    l1: q.l1,
                    others_unstable: q.others_unstable,
                })
                .collect(),
            special: c
                .bautin
                .iter()
                .map(|b| HopfCurveSpecial {
                    kind: match b.kind {
                        CodimTwo::Bautin => CurveSpecialKind::Bautin,
                        CodimTwo::ZeroHopf => CurveSpecialKind::ZeroHopf,
                        CodimTwo::HopfHopf => CurveSpecialKind::HopfHopf,
                    },
                    params: named(b.p1, b.p2),
                    omega: b.omega,
                    l2: b.l2,
                })
                .collect(),
            ends: c.ends,
        })
    }
}
