//! The delay at which a response loses stability: of the periodic response
//! of a forced model by its Floquet multipliers, of the equilibrium of an
//! autonomous one as its Hopf point (`maglev analyze critical-delay`,
//! `maglev.critical_delay`).

use serde::{Deserialize, Serialize};

use super::{bounded, floquet_sizes, limits, pair, required, AnalysisError, Solution, StateValues};
use crate::analysis::critical::{self, Search};
use crate::analysis::floquet::Discretisation;
use crate::analysis::hopf::{HopfError, Tracker};
use crate::dynamics::model::Model;

/// The smallest value of the delay `delay` in `range` at which the forced
/// response (forcing frequency parameter `forcing`) loses stability; for a
/// model without that parameter, the equilibrium's Hopf point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CriticalRequest {
    /// The delay parameter.
    pub delay: String,
    /// The search range `(LO, HI)`, s, `0 <= LO < HI` (default: 0.1 ms to 0.1 s).
    pub range: Option<(f64, f64)>,
    /// The forcing-frequency parameter (Hz) of a forced model.
    pub forcing: String,
    /// Grid steps that bracket the crossing, in [1, 1000].
    pub samples: usize,
    /// Chebyshev nodes of the collocation, from 2 to `2000 / states - 1`.
    pub nodes: usize,
    /// Also find it with the paper's finite differences, N and 2N stages
    /// per delay, extrapolated.
    pub check: Option<usize>,
}

impl Default for CriticalRequest {
    fn default() -> Self {
        CriticalRequest { delay: String::new(), range: None, forcing: "f".into(), samples: 40, nodes: 12, check: None }
    }
}

/// The finite-difference check of a critical delay (N and 2N stages).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FiniteDifferenceCritical {
    pub stages: [usize; 2],
    /// s, `None` when not found within 2 % of the Chebyshev value.
    pub critical: [Option<f64>; 2],
    pub extrapolated: Option<f64>,
}

/// The delay at which a response loses stability.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CriticalSummary {
    pub model: String,
    pub variant: String,
    pub delay: String,
    /// Search range, s.
    pub range: [f64; 2],
    /// A forced response or the equilibrium.
    pub kind: Solution,
    pub method: String,
    /// s; `None` when stability does not change in the range.
    pub critical: Option<f64>,
    /// The largest Floquet multiplier at the critical delay, `[re, im]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multiplier: Option<[f64; 2]>,
    /// Half peak-to-peak amplitude of the response at the critical delay.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<StateValues>,
    /// The equilibrium's Hopf point in the same delay (spectral method), s.
    pub equilibrium_critical: Option<f64>,
    /// rad/s.
    pub equilibrium_omega: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finite_difference: Option<FiniteDifferenceCritical>,
}

impl CriticalRequest {
    /// The request's own bounds for this model; the search range.
    pub fn validate(&self, model: &dyn Model) -> Result<(f64, f64), AnalysisError> {
        required("delay", &self.delay)?;
        bounded("samples", self.samples, 1, limits::CRITICAL_SAMPLES)?;
        floquet_sizes(model.info(), self.nodes, self.check)?;
        match self.range {
            Some((lo, hi)) if lo >= 0.0 && hi > lo => Ok((lo, hi)),
            Some(_) => Err(AnalysisError::invalid("range", "LO HI needs 0 <= LO < HI")),
            None => Ok((1e-4, 0.1)),
        }
    }

    /// Floquet multipliers by Chebyshev collocation bracketed on `samples`
    /// steps; with `check`, also by finite differences.
    pub fn run(&self, model: &dyn Model, p: &[f64]) -> Result<CriticalSummary, AnalysisError> {
        let info = model.info();
        let di = info.delay(&self.delay)?;
        let (lo, hi) = self.validate(model)?;
        super::admitted(info, di, "range", (lo, hi))?;
        let (samples, nodes) = (self.samples, self.nodes);
        // the equilibrium's Hopf point: none in the range is an answer, a range the
        // sampling cannot resolve is an error
        let eq = match Tracker::new(model, p, &self.delay)?.first_crossing(lo, hi, samples.max(10)) {
            Ok(first) => first,
            Err(e @ HopfError::Unresolved { .. }) => return Err(e.into()),
            Err(_) => None,
        };
        let mut out = CriticalSummary {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            delay: self.delay.clone(),
            range: [lo, hi],
            kind: Solution::Equilibrium,
            method: "hopf, spectral method".to_string(),
            critical: eq.as_ref().map(|h| h.critical),
            multiplier: None,
            amplitude: None,
            equilibrium_critical: eq.as_ref().map(|h| h.critical),
            equilibrium_omega: eq.as_ref().map(|h| h.omega),
            finite_difference: None,
        };
        let Some(fi) = info.param_index(&self.forcing) else { return Ok(out) };
        let search = |lo, hi, samples, d| Search { forcing: fi, delay: di, range: (lo, hi), samples, tol: 1e-10, d };
        let c = critical::critical_delay(model, p, &search(lo, hi, samples, Discretisation::Chebyshev { nodes }))?;
        out.kind = Solution::ForcedResponse;
        out.method = format!("floquet, chebyshev collocation with {nodes} nodes");
        out.critical = c.as_ref().map(|c| c.delay);
        if let Some(c) = &c {
            out.multiplier = Some(pair(c.multiplier));
            out.amplitude = Some(info.state_map(&c.response.amplitude));
            if let Some(n) = self.check {
                let (a, b) = (0.98 * c.delay, 1.02 * c.delay);
                let fd = |n| -> Result<Option<f64>, AnalysisError> {
                    let s = search(a, b, 1, Discretisation::FiniteDifference { stages: n });
                    Ok(critical::critical_delay(model, p, &s)?.map(|c| c.delay))
                };
                let (f1, f2) = (fd(n)?, fd(2 * n)?);
                out.finite_difference = Some(FiniteDifferenceCritical {
                    stages: [n, 2 * n],
                    critical: [f1, f2],
                    extrapolated: f1.zip(f2).map(|(x, y)| critical::richardson(x, y)),
                });
            }
        }
        Ok(out)
    }
}
