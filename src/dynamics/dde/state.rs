//! The simulator as platform-independent bytes (an FMU's serialised
//! state): everything but the model, which the reader supplies.

use super::{check_options, check_params, Method, Options, Simulator, Stats};
use crate::dynamics::bytes::{BytesError, Reader, Writer};
use crate::dynamics::history::History;
use crate::dynamics::model::Model;

impl<'m> Simulator<'m> {
    /// The whole integrator state as bytes (without the model).
    pub fn write(&self, w: &mut Writer) {
        w.str(self.model.info().guid);
        w.f64s(&self.p);
        w.f64s(&self.u);
        w.f64(self.t);
        w.f64s(&self.x);
        match &self.f {
            Some(f) => {
                w.bool(true);
                w.f64s(f);
            }
            None => w.bool(false),
        }
        self.history.write(w);
        w.f64(self.h_next);
        write_options(w, &self.opts);
        w.f64s(&self.breakpoints);
        w.u64(self.stats.accepted);
        w.u64(self.stats.rejected);
        w.u64(self.stats.rhs_evals);
    }

    /// Restores a state written by [`Simulator::write`] for the same model.
    pub fn read(model: &'m dyn Model, r: &mut Reader) -> Result<Self, BytesError> {
        let guid = r.str()?;
        if guid != model.info().guid {
            return Err(BytesError::OtherModel(guid));
        }
        let p = r.f64s()?;
        let u = r.f64s()?;
        let t = r.f64()?;
        let x = r.f64s()?;
        let f = if r.bool()? { Some(r.f64s()?) } else { None };
        let history = History::read(r)?;
        let h_next = r.f64()?;
        let opts = read_options(r)?;
        let breakpoints = r.f64s()?;
        let stats = Stats { accepted: r.u64()?, rejected: r.u64()?, rhs_evals: r.u64()? };
        let info = model.info();
        let n = info.n_states();
        if p.len() != info.params.len()
            || u.len() != info.inputs.len()
            || x.len() != n
            || f.as_ref().is_some_and(|f| f.len() != n)
        {
            return Err(BytesError::Malformed("sizes do not match the model"));
        }
        // the same rules as a new simulator's, field by field
        use crate::dynamics::bytes::{all_finite, finite};
        all_finite("simulator.p", &p)?;
        all_finite("simulator.u", &u)?;
        finite("simulator.t", t)?;
        all_finite("simulator.x", &x)?;
        if let Some(f) = &f {
            all_finite("simulator.f", f)?;
        }
        if !(h_next >= 0.0 && h_next.is_finite()) {
            return Err(BytesError::Invalid(format!("simulator.h_next = {h_next} must be finite and not negative")));
        }
        check_options(&opts).map_err(|e| BytesError::Invalid(format!("simulator options: {e}")))?;
        all_finite("simulator.breakpoints", &breakpoints)?;
        if history.n_states() != n {
            return Err(BytesError::Malformed("history of the wrong size"));
        }
        if !history.is_empty() && (history.end() - t).abs() > 1e-9 * t.abs().max(1.0) {
            return Err(BytesError::Invalid(format!(
                "simulator.t = {t} s, but the history ends at {} s",
                history.end()
            )));
        }
        let pd = model.pd(&p);
        // the parameters (delays within their limits, derived constants finite) as a new simulator checks them
        check_params(model, &p, &pd).map_err(|e| BytesError::Invalid(format!("simulator: {e}")))?;
        Ok(Simulator {
            model,
            pd,
            p,
            u,
            t,
            origin: 0.0,
            x,
            f,
            history,
            h_next,
            opts,
            breakpoints,
            stats,
            xd: vec![0.0; n * info.n_delays()],
            k: std::array::from_fn(|_| vec![0.0; n]),
            tmp: vec![0.0; n],
        })
    }
}

fn write_options(w: &mut Writer, o: &Options) {
    match o.method {
        Method::Dopri5 => {
            w.u32(0);
            w.f64(0.0);
        }
        Method::Rk4 { step } => {
            w.u32(1);
            w.f64(step);
        }
    }
    w.f64(o.rtol);
    w.f64(o.atol);
    w.f64(o.h_max);
}

fn read_options(r: &mut Reader) -> Result<Options, BytesError> {
    let kind = r.u32()?;
    let step = r.f64()?;
    let method = match kind {
        0 => Method::Dopri5,
        1 => Method::Rk4 { step },
        _ => return Err(BytesError::Malformed("unknown integration method")),
    };
    Ok(Options { method, rtol: r.f64()?, atol: r.f64()?, h_max: r.f64()? })
}
