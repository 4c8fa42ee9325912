//! The simulator as platform-independent bytes (an FMU's serialised
//! state): everything but the model, which the reader supplies.

use super::{check_options, check_params, limits, Method, Options, Simulator, Stats, BREAKPOINTS_PER_DELAY};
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
        check_options(&opts).map_err(|e| BytesError::Invalid(format!("simulator options: {e}")))?;
        // the next step: 0 (to be chosen) or one the stepper can have proposed, at least the
        // shortest step it takes at t and at most 5 h_max (its largest growth from a step <= h_max)
        let h_min = (16.0 * f64::EPSILON * t.abs()).max(1e-15);
        if !(h_next == 0.0 || (h_next >= h_min && h_next <= 5.0 * opts.h_max)) {
            return Err(BytesError::Invalid(format!(
                "simulator.h_next = {h_next} s must be 0 or within [{h_min:e}, {:e}] s",
                5.0 * opts.h_max
            )));
        }
        // the breakpoints: what the delays can have produced, sorted, after the run's start
        all_finite("simulator.breakpoints", &breakpoints)?;
        let most = BREAKPOINTS_PER_DELAY * info.n_delays();
        if breakpoints.len() > most {
            return Err(BytesError::Invalid(format!(
                "simulator.breakpoints: {} of them, but {} delays produce at most {most}",
                breakpoints.len(),
                info.n_delays()
            )));
        }
        if breakpoints.windows(2).any(|w| !(w[0] <= w[1])) {
            return Err(BytesError::Invalid("simulator.breakpoints are not in increasing order".into()));
        }
        let latest = history.t_start + BREAKPOINTS_PER_DELAY as f64 * limits::DELAY.1;
        if breakpoints.iter().any(|&b| !(b > history.t_start && b <= latest)) {
            return Err(BytesError::Invalid(format!(
                "simulator.breakpoints must lie in ({}, {latest}] s, after the start of the run",
                history.t_start
            )));
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::models;

    /// delayed_pd (one delay, tau = 0.045 s) after 0.1 s, written with its
    /// breakpoints and next step replaced, read back.
    fn restored(breakpoints: &[f64], h_next: f64) -> Result<(), BytesError> {
        let m = models::find("delayed_pd", Some("paper")).unwrap();
        let p = m.info().default_params();
        let x0 = crate::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
        let mut sim = Simulator::new(m, &p, &x0, 0.0, Options::default()).unwrap();
        sim.advance(0.1).unwrap();
        sim.breakpoints = breakpoints.to_vec();
        sim.h_next = h_next;
        let mut w = Writer::default();
        sim.write(&mut w);
        let mut back = Simulator::read(m, &mut Reader::new(&w.buf))?;
        // and what is accepted steps on
        back.advance(0.101).map_err(|e| BytesError::Invalid(e.to_string()))
    }

    /// The class of crafted breakpoints: at most 4 per delay, in increasing
    /// order, after the start and within 4 of the longest delay allowed;
    /// 3e6 of them (once a 95 s doStep) are refused at once.
    #[test]
    fn breakpoints_are_restored_only_as_the_delays_can_have_made_them() {
        let ok: [&[f64]; 5] = [&[], &[0.135, 0.18], &[0.09, 0.135, 0.18, 0.2], &[1e-9, 400.0], &[0.2, 0.2]];
        for b in ok {
            assert!(restored(b, 0.0).is_ok(), "{b:?}");
        }
        let many: Vec<f64> = (1..=3_000_000).map(|k| 0.1 + k as f64 * 2e-10).collect();
        let bad: [&[f64]; 6] = [&many, &[0.1, 0.2, 0.3, 0.4, 0.5], &[0.2, 0.135], &[0.0, 0.135], &[-1.0], &[400.1]];
        for b in bad {
            let t = std::time::Instant::now();
            let e = restored(b, 0.0).expect_err(&format!("{} breakpoints accepted", b.len()));
            assert!(e.to_string().contains("simulator.breakpoints"), "{e}");
            assert!(t.elapsed().as_secs_f64() < 1.0);
        }
    }

    /// The next step: 0, or what the stepper can have proposed.
    #[test]
    fn the_next_step_is_restored_only_as_the_stepper_can_have_made_it() {
        for h in [0.0, 1e-15, 1e-6, 0.01, 0.05] {
            assert!(restored(&[], h).is_ok(), "h_next = {h}");
        }
        for h in [5e-324, 1e-16, 0.0501, 1.0, -1e-3, f64::NAN, f64::INFINITY] {
            let e = restored(&[], h).expect_err(&format!("h_next = {h} accepted"));
            assert!(e.to_string().contains("simulator.h_next") || e.to_string().contains("not finite"), "{e}");
        }
    }
}
