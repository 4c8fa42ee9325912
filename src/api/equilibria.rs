//! The branch of equilibria in one parameter, with its stability, folds,
//! Hopf points and branch points (`maglev analyze equilibria`,
//! `maglev.equilibria`).

use serde::{Deserialize, Serialize};

use super::{around, ordered, pair, required, AnalysisError, StateValues};
use crate::analysis::equilibria::{self, Kind};
use crate::dynamics::model::Model;

/// The branch of equilibria in `param` through the equilibrium at its
/// value, both ways until it leaves `range`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EquilibriaRequest {
    /// The continuation parameter.
    pub param: String,
    /// The parameter's range, which must hold its value (default: half to
    /// one and a half times the value).
    pub range: Option<(f64, f64)>,
}

/// One equilibrium of the branch (`points`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EquilibriumRow {
    pub param: f64,
    /// The equilibrium, every state by name in its unit.
    pub state: StateValues,
    /// Characteristic roots with positive real part (null where they cannot be counted).
    pub unstable: Option<usize>,
    /// Whether the rightmost root lies in the open left half-plane.
    pub stable: bool,
    /// The rightmost characteristic root `[re, im]`, 1/s and rad/s.
    pub rightmost: Option<[f64; 2]>,
}

/// A special point of the branch (`special`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EquilibriumSpecial {
    /// `fold`, `hopf` or `branch-point`.
    pub kind: Kind,
    pub param: f64,
    pub state: StateValues,
    /// rad/s (Hopf points).
    pub omega: Option<f64>,
    /// First Lyapunov coefficient, s (Hopf points; negative: supercritical).
    pub l1: Option<f64>,
}

/// A branch of equilibria.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EquilibriaSummary {
    pub model: String,
    pub variant: String,
    pub param: String,
    pub range: [f64; 2],
    pub points: Vec<EquilibriumRow>,
    pub special: Vec<EquilibriumSpecial>,
    /// Why the branch ends at its first and at its last point.
    pub ends: [String; 2],
}

impl EquilibriaRequest {
    /// The request's own bounds.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        required("param", &self.param)?;
        if let Some(r) = self.range {
            ordered("range", r)?;
        }
        Ok(())
    }

    /// The branch, its special points and why it ends.
    pub fn run(&self, model: &dyn Model, p: &[f64]) -> Result<EquilibriaSummary, AnalysisError> {
        self.validate()?;
        let info = model.info();
        let index = info.param(&self.param)?;
        super::spectral_size(info)?;
        let v = p[index];
        let (lo, hi) = ordered("range", self.range.unwrap_or_else(|| around(v)))?;
        super::admitted(info, index, "range", (lo, hi))?;
        if !(lo <= v && v <= hi) {
            return Err(AnalysisError::invalid(
                "range",
                format!("LO HI = ({lo}, {hi}) must hold the value {} = {v} where the branch starts", self.param),
            ));
        }
        let b = equilibria::follow(model, p, index, &equilibria::Options::new((lo, hi)))?;
        let named =
            |x: &[f64]| -> StateValues { info.states.iter().zip(x).map(|(s, &v)| (s.name.to_string(), v)).collect() };
        Ok(EquilibriaSummary {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            param: self.param.clone(),
            range: [lo, hi],
            points: b
                .points
                .iter()
                .map(|q| EquilibriumRow {
                    param: q.param,
                    state: named(&q.x),
                    unstable: q.unstable,
                    stable: q.rightmost.is_some_and(|z| z.re < 0.0),
                    rightmost: q.rightmost.map(pair),
                })
                .collect(),
            special: b
                .special
                .iter()
                .map(|s| EquilibriumSpecial {
                    kind: s.kind,
                    param: s.param,
                    state: named(&s.x),
                    omega: s.omega,
                    l1: s.l1,
                })
                .collect(),
            ends: b.ends,
        })
    }
}
