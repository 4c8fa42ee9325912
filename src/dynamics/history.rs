//! The past of a delay equation: the accepted integration steps with their
//! dense output, interpolated to the order of the method, and a constant
//! initial history before the start time.
//!
//! Each step `[t, t + h]` stores five coefficient vectors of the continuous
//! extension of Dormand and Prince (Hairer, Norsett, Wanner, *Solving ODEs I*,
//! sec. II.6, the `contd5` form):
//! `x(t + theta h) = r1 + theta (r2 + (1 - theta) (r3 + theta (r4 + (1 - theta) r5)))`.
//! A cubic Hermite interpolant (for fixed-step RK4) is the same form with `r5 = 0`.

use crate::dynamics::bytes::{Reader, Writer};

/// One accepted step with its dense output.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    pub t: f64,
    pub h: f64,
    /// `r1..r5`, each of length n, concatenated.
    pub r: Vec<f64>,
}

impl Segment {
    /// The cubic Hermite segment on `[t, t + h]` through `ya` and `yb` with
    /// slopes `fa` and `fb`, in the layout of Dormand-Prince's dense output
    /// (Hairer, Norsett, Wanner, eq. (II.6.12); its fifth coefficient zero).
    pub fn hermite(t: f64, h: f64, ya: &[f64], yb: &[f64], fa: &[f64], fb: &[f64]) -> Self {
        let n = ya.len();
        let mut r = vec![0.0; 5 * n];
        for i in 0..n {
            let d = yb[i] - ya[i];
            r[i] = ya[i];
            r[n + i] = d;
            r[2 * n + i] = h * fa[i] - d;
            r[3 * n + i] = d - h * fb[i] - r[2 * n + i];
        }
        Segment { t, h, r }
    }

    pub fn end(&self) -> f64 {
        self.t + self.h
    }

    fn eval(&self, s: f64, n: usize, out: &mut [f64]) {
        let th = ((s - self.t) / self.h).clamp(0.0, 1.0);
        let th1 = 1.0 - th;
        let r = &self.r;
        for i in 0..n {
            out[i] = r[i] + th * (r[n + i] + th1 * (r[2 * n + i] + th * (r[3 * n + i] + th1 * r[4 * n + i])));
        }
    }
}

/// The stored past.
#[derive(Clone, Debug, PartialEq)]
pub struct History {
    n: usize,
    /// Start time; before it the history is the constant `initial`.
    pub t_start: f64,
    pub initial: Vec<f64>,
    segments: std::collections::VecDeque<Segment>,
}

impl History {
    pub fn new(t_start: f64, initial: &[f64]) -> Self {
        History { n: initial.len(), t_start, initial: initial.to_vec(), segments: Default::default() }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n
    }

    pub fn len(&self) -> usize {
        self.segments.len()
    }

    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// End of the stored past.
    pub fn end(&self) -> f64 {
        self.segments.back().map(|s| s.end()).unwrap_or(self.t_start)
    }

    pub fn push(&mut self, seg: Segment) {
        debug_assert_eq!(seg.r.len(), 5 * self.n);
        self.segments.push_back(seg);
    }

    /// The state at time `s <= end()`.
    pub fn eval(&self, s: f64, out: &mut [f64]) {
        if s <= self.t_start || self.segments.is_empty() {
            out[..self.n].copy_from_slice(&self.initial);
            return;
        }
        let segs = &self.segments;
        // binary search for the segment containing s
        let (mut lo, mut hi) = (0usize, segs.len());
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if segs[mid].t <= s {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        segs[lo].eval(s, self.n, out);
    }

    /// Forgets the steps that ended before `t`, keeping at least one.
    pub fn prune_before(&mut self, t: f64) {
        while self.segments.len() > 1 && self.segments[0].end() < t {
            self.segments.pop_front();
        }
    }

    /// Earliest time the stored past covers exactly (the constant past is exact before `t_start`).
    pub fn covered_from(&self) -> f64 {
        match self.segments.front() {
            Some(s) if s.t > self.t_start => s.t,
            _ => f64::NEG_INFINITY,
        }
    }

    pub fn write(&self, w: &mut Writer) {
        w.usize(self.n);
        w.f64(self.t_start);
        w.f64s(&self.initial);
        w.usize(self.segments.len());
        for s in &self.segments {
            w.f64(s.t);
            w.f64(s.h);
            w.f64s(&s.r);
        }
    }

    pub fn read(r: &mut Reader) -> Result<Self, crate::dynamics::bytes::BytesError> {
        let n = r.usize()?;
        let t_start = r.f64()?;
        let initial = r.f64s()?;
        let count = r.usize()?;
        let mut segments = std::collections::VecDeque::with_capacity(count.min(1 << 20));
        for _ in 0..count {
            let t = r.f64()?;
            let h = r.f64()?;
            let rr = r.f64s()?;
            if rr.len() != 5 * n {
                return Err(crate::dynamics::bytes::BytesError::Malformed("history segment of the wrong size"));
            }
            segments.push_back(Segment { t, h, r: rr });
        }
        if initial.len() != n {
            return Err(crate::dynamics::bytes::BytesError::Malformed("initial history of the wrong size"));
        }
        use crate::dynamics::bytes::{all_finite, finite, BytesError};
        finite("history.t_start", t_start)?;
        all_finite("history.initial", &initial)?;
        let mut end: Option<f64> = None;
        for (k, s) in segments.iter().enumerate() {
            finite(&format!("history.segment[{k}].t"), s.t)?;
            if !(s.h > 0.0 && s.h.is_finite()) {
                return Err(BytesError::Invalid(format!("history.segment[{k}].h = {} must be positive", s.h)));
            }
            all_finite(&format!("history.segment[{k}]"), &s.r)?;
            if let Some(e) = end {
                if (s.t - e).abs() > 1e-9 * f64::max(1.0, s.t.abs()) {
                    return Err(BytesError::Invalid(format!(
                        "history.segment[{k}] starts at {} s, not where the one before ends ({e} s)",
                        s.t
                    )));
                }
            }
            end = Some(s.t + s.h);
        }
        Ok(History { n, t_start, initial, segments })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_segment_reproduces_a_cubic() {
        // x(t) = t^3 on [1, 3]: y0 = 1, y1 = 27, f0 = 3, f1 = 27, h = 2
        let (y0, y1, f0, f1, h) = (1.0, 27.0, 3.0, 27.0, 2.0);
        let d = y1 - y0;
        let r3 = h * f0 - d;
        let r4 = d - h * f1 - r3;
        let mut hist = History::new(1.0, &[1.0]);
        hist.push(Segment { t: 1.0, h, r: vec![y0, d, r3, r4, 0.0] });
        let mut out = [0.0];
        for s in [1.0, 1.5, 2.2, 3.0] {
            hist.eval(s, &mut out);
            assert!((out[0] - s * s * s).abs() < 1e-12, "{s}: {}", out[0]);
        }
        hist.eval(0.5, &mut out);
        assert_eq!(out[0], 1.0);
    }
}
