//! An instance as versioned, position-independent bytes (the FMU state and
//! its serialisation): sealed by a checksum, every field checked as it is
//! read back, so corrupt bytes are refused rather than run.

use maglev::dynamics::bytes::{all_finite, finite, fnv1a64, BytesError, Reader, Writer};
use maglev::dynamics::dde::Simulator;
use maglev::fmi::{SolverVar, METHOD_NAME};

use super::{Instance, Phase};
use crate::status::Status;

const STATE_MAGIC: &[u8; 8] = b"MGLVFMU\0";
/// 2: the simulator runs in time since the start (its origin is the saved startTime).
/// 3: the start offsets follow the set starts.
const STATE_VERSION: u32 = 3;

impl Instance {
    /// The complete instance state as versioned, position-independent bytes.
    pub fn save(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.buf.extend_from_slice(STATE_MAGIC);
        w.u32(STATE_VERSION);
        w.str(self.model.info().guid);
        w.u32(self.phase.code());
        w.f64s(&self.p);
        w.f64s(&self.solver);
        w.u32(self.method as u32);
        w.f64s(&self.x_start);
        w.f64s(&self.x_set.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect::<Vec<_>>());
        w.f64s(&self.x_offset);
        w.f64s(&self.u);
        w.f64(self.t_start);
        w.bool(self.terminated);
        w.u32(self.last_step_status.code() as u32);
        match &self.sim {
            Some(s) => {
                w.bool(true);
                s.write(&mut w);
            }
            None => w.bool(false),
        }
        // sealed: the last 8 bytes are FNV-1a-64 of all before them
        let sum = fnv1a64(&w.buf);
        w.u64(sum);
        w.buf
    }

    /// Restores bytes written by [`Instance::save`] for the same model.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), BytesError> {
        if bytes.len() < 16 || &bytes[..8] != STATE_MAGIC {
            return Err(BytesError::BadMagic);
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if u64::from_le_bytes(sum.try_into().map_err(|_| BytesError::Truncated)?) != fnv1a64(body) {
            return Err(BytesError::Checksum);
        }
        let mut r = Reader::new(&body[8..]);
        let version = r.u32()?;
        if version != STATE_VERSION {
            return Err(BytesError::Version(version, STATE_VERSION));
        }
        let guid = r.str()?;
        if guid != self.model.info().guid {
            return Err(BytesError::OtherModel(guid));
        }
        let phase = Phase::from_code(r.u32()?).ok_or(BytesError::Malformed("unknown phase"))?;
        let p = r.f64s()?;
        let solver = r.f64s()?;
        let method = r.u32()? as i32;
        let x_start = r.f64s()?;
        let x_set_codes = r.f64s()?;
        if x_set_codes.iter().any(|&v| v != 0.0 && v != 1.0) {
            return Err(BytesError::Invalid("x_set holds a value other than 0 and 1".into()));
        }
        let x_set: Vec<bool> = x_set_codes.into_iter().map(|v| v == 1.0).collect();
        let x_offset = r.f64s()?;
        let u = r.f64s()?;
        let t_start = r.f64()?;
        let terminated = r.bool()?;
        let last_step_status = Status::from_code(r.u32()?).ok_or(BytesError::Malformed("unknown step status"))?;
        let mut sim = if r.bool()? { Some(Simulator::read(self.model, &mut r)?) } else { None };
        if !r.done() {
            return Err(BytesError::Malformed("trailing bytes"));
        }
        let info = self.model.info();
        if p.len() != info.params.len()
            || solver.len() != 4
            || x_start.len() != info.n_states()
            || x_set.len() != info.n_states()
            || x_offset.len() != info.n_states()
            || u.len() != info.inputs.len()
        {
            return Err(BytesError::Malformed("sizes do not match the model"));
        }
        // every field by the rules fmi2SetReal and the state machine apply
        all_finite("p", &p)?;
        for (k, q) in info.params.iter().enumerate() {
            let v = p[k];
            if !q.admits(v) {
                return Err(BytesError::Invalid(format!("parameter {} = {v} lies outside its range", q.name)));
            }
        }
        for (s, &v) in SolverVar::ALL.iter().zip(&solver) {
            let (lo, hi) = s.range();
            if !(v >= lo && v <= hi) {
                return Err(BytesError::Invalid(format!("{} = {v} lies outside [{lo:e}, {hi:e}]", s.name())));
            }
        }
        if method != 0 && method != 1 {
            return Err(BytesError::Invalid(format!("{METHOD_NAME} = {method} is neither 0 nor 1")));
        }
        all_finite("x_start", &x_start)?;
        all_finite("x_offset", &x_offset)?;
        all_finite("u", &u)?;
        finite("t_start", t_start)?;
        let running = matches!(phase, Phase::StepComplete | Phase::StepFailed);
        let before = matches!(phase, Phase::Instantiated | Phase::Initialization);
        if (running && sim.is_none()) || (before && sim.is_some()) {
            return Err(BytesError::Invalid(format!(
                "phase `{}` {} a simulation",
                phase.name(),
                if sim.is_some() { "cannot have" } else { "needs" }
            )));
        }
        if let Some(s) = &sim {
            if s.params() != &p[..] {
                return Err(BytesError::Invalid("the simulation's parameters differ from the instance's".into()));
            }
            if s.inputs() != &u[..] {
                return Err(BytesError::Invalid("the simulation's inputs differ from the instance's".into()));
            }
            if s.options() != super::options_of(&solver, method) {
                return Err(BytesError::Invalid(
                    "the simulation's settings differ from the instance's solver.*".into(),
                ));
            }
        }
        // the status flags as fmi2DoStep leaves them: a failed step terminates with Discard
        let failed = last_step_status == Status::Discard;
        if !matches!(last_step_status, Status::Ok | Status::Discard)
            || terminated != failed
            || (phase == Phase::StepFailed) != (failed && phase != Phase::Terminated && phase != Phase::Error)
        {
            return Err(BytesError::Invalid(format!(
                "inconsistent status: phase `{}`, terminated {terminated}, last step {last_step_status:?}",
                phase.name()
            )));
        }
        self.phase = phase;
        self.p = p;
        self.solver.copy_from_slice(&solver);
        self.method = method;
        self.x_start = x_start;
        self.x_set = x_set;
        self.x_offset = x_offset;
        self.u = u;
        self.t_start = t_start;
        if let Some(sim) = sim.as_mut() {
            sim.set_time_origin(t_start);
        }
        self.terminated = terminated;
        self.last_step_status = last_step_status;
        self.sim = sim;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every combination of phase, `terminated` and last step status written
    /// into a saved state is restored exactly when fmi2DoStep can have left
    /// it so (a failed step: StepFailed, terminated, Discard; later
    /// Terminated keeps the flags), and refused otherwise.
    #[test]
    fn status_flags_are_restored_only_as_the_state_machine_leaves_them() {
        let m = maglev::dynamics::models::find("delayed_pd", Some("paper")).unwrap();
        let mut a = Instance::new(m, maglev::fmi::Version::Fmi2);
        a.setup_experiment(None, 0.0, None).unwrap();
        a.enter_initialization().unwrap();
        a.exit_initialization().unwrap();
        a.do_step(0.0, 1e-3).unwrap();
        let phases = [Phase::StepComplete, Phase::StepFailed, Phase::Terminated];
        let statuses = [Status::Ok, Status::Warning, Status::Discard, Status::Error, Status::Fatal, Status::Pending];
        let mut accepted = 0;
        for phase in phases {
            for terminated in [false, true] {
                for status in statuses {
                    a.phase = phase;
                    a.terminated = terminated;
                    a.last_step_status = status;
                    let bytes = a.save();
                    let consistent = match phase {
                        Phase::StepComplete => !terminated && status == Status::Ok,
                        Phase::StepFailed => terminated && status == Status::Discard,
                        _ => (terminated && status == Status::Discard) || (!terminated && status == Status::Ok),
                    };
                    let mut b = Instance::new(m, maglev::fmi::Version::Fmi2);
                    let got = b.restore(&bytes);
                    assert_eq!(got.is_ok(), consistent, "{phase:?} terminated {terminated} {status:?}: {got:?}");
                    accepted += consistent as usize;
                }
            }
        }
        assert_eq!(accepted, 4);
    }
}
