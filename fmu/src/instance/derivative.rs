//! `fmi2GetDirectionalDerivative` / `fmi3GetDirectionalDerivative`: outputs and states by inputs from the
//! model's exact Jacobians.

use maglev::dynamics::model::At;
use maglev::fmi::Role;

use super::{error, Call, Instance, Outcome, Phase};
use crate::status::Status;

impl Instance {
    /// d(unknowns)/d(knowns) * dv for outputs and states by inputs.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Outcome {
        let dd = self.name(Call::DirectionalDerivative);
        self.require(&[Phase::Initialization, Phase::StepComplete, Phase::StepFailed, Phase::Terminated], dd)?;
        let mut kin = Vec::new();
        for &k in knowns {
            match self.role(k)? {
                Role::Input(j) => kin.push(j),
                r => {
                    return Err(error(format!(
                        "{dd}: known {} (vr {k}) is not an input; derivatives are provided with respect to inputs",
                        self.layout.name(r)
                    )))
                }
            }
        }
        let mut uin = Vec::new();
        for &k in unknowns {
            match self.role(k)? {
                r @ (Role::Output(_) | Role::State(_)) => uin.push(r),
                r @ Role::Stability(_) => {
                    return Err(error(format!(
                        "{dd}: {} (vr {k}) depends on no input; it has no directional derivative",
                        self.layout.name(r)
                    )))
                }
                r => return Err(error(format!("{dd}: unknown {} (vr {k}) is not an output", self.layout.name(r)))),
            }
        }
        let info = self.model.info();
        let (x, xd, t) = match &self.sim {
            Some(sim) if self.phase != Phase::Initialization => {
                let x = sim.state().to_vec();
                let n = x.len();
                let mut xd = vec![0.0; n * info.n_delays()];
                for (k, d) in info.delays.iter().enumerate() {
                    sim.state_at(sim.time() - d.value(&self.p), &mut xd[k * n..(k + 1) * n]);
                }
                (x, xd, sim.time_origin() + sim.time())
            }
            _ => {
                let x = self.initial_state().map_err(|e| error(format!("{dd}: {e}")))?;
                let xd = self.model.constant_history(&x);
                (x, xd, self.t_start)
            }
        };
        let pd = self.model.pd(&self.p);
        let mut vals = vec![0.0; info.jac_yu_pattern.len()];
        self.model.jac_yu(At { t, x: &x, xd: &xd, u: &self.u, pd: &pd }, &mut vals);
        for (o, r) in dv_unknown.iter_mut().zip(&uin) {
            *o = 0.0;
            if let Role::Output(yi) = *r {
                for (kk, &(oi, j)) in info.jac_yu_pattern.iter().enumerate() {
                    if oi == yi {
                        if let Some(pos) = kin.iter().position(|&q| q == j) {
                            *o += vals[kk] * dv_known[pos];
                        }
                    }
                }
            }
        }
        Ok(Status::Ok)
    }
}
