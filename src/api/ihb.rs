//! The periodic response of a forced model along its forcing frequency by
//! harmonic balance (`maglev analyze ihb`, `maglev.ihb`).

use serde::{Deserialize, Serialize};

use super::{bounded, limits, required, AnalysisError, StateValues};
use crate::analysis::floquet::{Discretisation, PeriodicSystem};
use crate::analysis::harmonic::{self, TraceOptions};
use crate::dynamics::model::Model;
use crate::dynamics::params::with;

/// The periodic response from `range.0` to `range.1` Hz.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FrequencyRequest {
    /// The forcing-frequency parameter, Hz.
    pub param: String,
    /// The frequency range `(LO, HI)`, Hz, `0 < LO < HI`: required.
    pub range: Option<(f64, f64)>,
    /// Natural continuation on this many equally spaced frequencies, in [2,
    /// 10000] (default: arc-length continuation, which follows folds).
    pub points: Option<usize>,
    /// Harmonics per state, in [1, 64] (with arc-length continuation the
    /// first number tried, raised until the largest response changes by
    /// less than 1e-6 with two more).
    pub harmonics: usize,
}

impl Default for FrequencyRequest {
    fn default() -> Self {
        FrequencyRequest { param: "f".into(), range: None, points: None, harmonics: 6 }
    }
}

/// How the frequency was stepped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Continuation {
    /// Pseudo-arclength along the curve, through its folds.
    ArcLength,
    /// Equally spaced frequencies, each from the last.
    Natural,
}

/// One periodic response on an amplitude-frequency curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResponsePoint {
    /// Forcing frequency, Hz.
    pub frequency: f64,
    /// Half peak-to-peak amplitude of every state.
    pub amplitude: StateValues,
    pub mean: StateValues,
    pub harmonics: usize,
    /// Largest Floquet multiplier modulus (Chebyshev collocation, 12 nodes).
    pub spectral_radius: f64,
    pub stable: bool,
}

/// The periodic response of a forced model along its forcing frequency.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrequencyResponse {
    pub model: String,
    pub variant: String,
    pub param: String,
    pub continuation: Continuation,
    pub points: Vec<ResponsePoint>,
}

impl FrequencyRequest {
    /// The request's own bounds; the frequency range it needs.
    pub fn validate(&self) -> Result<(f64, f64), AnalysisError> {
        required("param", &self.param)?;
        let Some((lo, hi)) = self.range else {
            return Err(AnalysisError::invalid("range", "LO HI is required (Hz)"));
        };
        if !(hi > lo && lo > 0.0 && hi.is_finite()) {
            return Err(AnalysisError::invalid("range", format!("LO HI needs 0 < LO < HI (got {lo}, {hi})")));
        }
        if let Some(n) = self.points {
            bounded("points", n, 2, limits::IHB_POINTS)?;
        }
        bounded("harmonics", self.harmonics, 1, limits::HARMONICS)?;
        Ok((lo, hi))
    }

    /// Every response judged by its Floquet multipliers.
    pub fn run(&self, model: &dyn Model, p: &[f64]) -> Result<FrequencyResponse, AnalysisError> {
        let info = model.info();
        let fi = info.param(&self.param)?;
        let (lo, hi) = self.validate()?;
        let harmonics = self.harmonics;
        let sweep = match self.points {
            Some(points) => {
                let fs: Vec<f64> = (0..points).map(|k| lo + (hi - lo) * k as f64 / (points - 1) as f64).collect();
                harmonic::sweep(model, p, fi, &fs, harmonics)?
            }
            None => harmonic::trace_converged(
                model,
                p,
                fi,
                lo,
                hi,
                1e-6,
                24,
                TraceOptions { harmonics, ..Default::default() },
            )?,
        };
        let points = sweep
            .iter()
            .map(|s| {
                let q = with(p, fi, s.frequency);
                let rho = PeriodicSystem::of(model, &q, &s.response)
                    .multipliers(Discretisation::Chebyshev { nodes: 12 })?
                    .spectral_radius();
                Ok(ResponsePoint {
                    frequency: s.frequency,
                    amplitude: info.state_map(&s.response.amplitude),
                    mean: info.state_map(&s.response.mean),
                    harmonics: s.response.harmonics,
                    spectral_radius: rho,
                    stable: rho < 1.0,
                })
            })
            .collect::<Result<Vec<_>, AnalysisError>>()?;
        Ok(FrequencyResponse {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            param: self.param.clone(),
            continuation: if self.points.is_some() { Continuation::Natural } else { Continuation::ArcLength },
            points,
        })
    }
}
