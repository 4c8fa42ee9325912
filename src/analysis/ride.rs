//! Ride quality of a run: how a levitation gap fluctuates and how a car
//! body's vertical acceleration feels, by the two measures railway vehicle
//! dynamics uses.
//!
//! - ISO 2631-1:1997, Annex A: the frequency weighting `W_k` (vertical,
//!   whole body) and the weighted RMS acceleration `a_w`.
//! - Sperling's ride index `Wz` (vertical): per spectral line of amplitude
//!   `b` (cm/s^2) at `f` (Hz), `Wz = 0.896 (b^3 F(f) / f)^(1/10)` with
//!   `F(f) = 0.325 f^2` for 0.5-5.9 Hz, `400 / f^2` for 5.9-20 Hz and `1`
//!   above; lines combined as `(sum Wz_i^10)^(1/10)`. Lines below 0.5 Hz,
//!   where Sperling's weighting is not defined, do not count.
//!
//! Signals are uniformly sampled (an FMU run's communication points).

use rustfft::{num_complex::Complex64, FftPlanner};

/// A signal these measures cannot be taken of; each names the offending sample.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RideError {
    #[error("{what}: {n} sample(s); a ride measure needs at least 8")]
    TooShort { what: String, n: usize },
    #[error("{what}: {n_t} times but {n_x} values")]
    Lengths { what: String, n_t: usize, n_x: usize },
    #[error("{what}: the value at t = {t} s (sample {index}) is not finite")]
    NotFinite { what: String, index: usize, t: f64 },
    #[error("{what}: the samples are not uniform in time (step {step} s at t = {t} s, against {dt} s at the start); resample the run at fixed communication steps")]
    NotUniform { what: String, t: f64, step: f64, dt: f64 },
}

/// The sampling step of `t` after checking `t` and `x` (named `what` in errors).
fn check(what: &str, t: &[f64], x: &[f64]) -> Result<f64, RideError> {
    if t.len() != x.len() {
        return Err(RideError::Lengths { what: what.into(), n_t: t.len(), n_x: x.len() });
    }
    if t.len() < 8 {
        return Err(RideError::TooShort { what: what.into(), n: t.len() });
    }
    for (index, (&ti, &xi)) in t.iter().zip(x).enumerate() {
        if !ti.is_finite() || !xi.is_finite() {
            return Err(RideError::NotFinite { what: what.into(), index, t: ti });
        }
    }
    let dt = t[1] - t[0];
    for w in t.windows(2) {
        let step = w[1] - w[0];
        if !(dt > 0.0) || (step - dt).abs() > 1e-6 * dt {
            return Err(RideError::NotUniform { what: what.into(), t: w[0], step, dt });
        }
    }
    Ok(dt)
}

/// The spectrum of `x` about its mean: `X_k = sum_j (x_j - mean) e^{-2 pi i j k / n}`.
fn spectrum(x: &[f64]) -> Vec<Complex64> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let mut buf: Vec<Complex64> = x.iter().map(|&v| Complex64::new(v - mean, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(buf.len()).process(&mut buf);
    buf
}

/// `|W_k(f)|` of ISO 2631-1:1997, Annex A (Table A.2's parameters for
/// `W_k`): band limiting (high pass at 0.4 Hz, low pass at 100 Hz, both
/// `Q = 1/sqrt 2`), the acceleration-velocity transition (`f_3 = f_4 = 12.5`
/// Hz, `Q_4 = 0.63`) and the upward step (`f_5 = 2.37` Hz, `Q_5 = 0.91`,
/// `f_6 = 3.35` Hz, `Q_6 = 0.91`), `f` in Hz.
pub fn wk(f: f64) -> f64 {
    let s = Complex64::new(0.0, 2.0 * std::f64::consts::PI * f);
    let w = |hz: f64| 2.0 * std::f64::consts::PI * hz;
    let q1 = std::f64::consts::FRAC_1_SQRT_2;
    let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
    let high = s * s / (s * s + s * w1 / q1 + w1 * w1);
    let low = w2 * w2 / (s * s + s * w2 / q1 + w2 * w2);
    let transition = (1.0 + s / w3) / (1.0 + s / (0.63 * w4) + s * s / (w4 * w4));
    let step = (s * s + s * w5 / 0.91 + w5 * w5) / (s * s + s * w6 / 0.91 + w6 * w6);
    (high * low * transition * step).norm()
}

/// The `W_k`-weighted RMS acceleration `a_w` (m/s^2) of the vertical
/// acceleration `a` (m/s^2) sampled at the times `t` (s): the weighting
/// applied line by line to the spectrum (Parseval).
pub fn weighted_rms(t: &[f64], a: &[f64]) -> Result<f64, RideError> {
    let dt = check("acceleration", t, a)?;
    let n = a.len();
    let x = spectrum(a);
    let df = 1.0 / (n as f64 * dt);
    let sum: f64 = x
        .iter()
        .enumerate()
        .map(|(k, xk)| {
            let f = k.min(n - k) as f64 * df;
            xk.norm_sqr() * wk(f).powi(2)
        })
        .sum();
    Ok((sum / (n as f64 * n as f64)).sqrt())
}

/// Sperling's `F(f)`, vertical (module documentation); 0 below 0.5 Hz.
fn sperling_f(f: f64) -> f64 {
    if f < 0.5 {
        0.0
    } else if f < 5.9 {
        0.325 * f * f
    } else if f < 20.0 {
        400.0 / (f * f)
    } else {
        1.0
    }
}

/// Sperling's ride index `Wz` (vertical) of the acceleration `a` (m/s^2)
/// sampled at the times `t` (s), from the amplitudes of its spectral lines.
pub fn sperling(t: &[f64], a: &[f64]) -> Result<f64, RideError> {
    let dt = check("acceleration", t, a)?;
    let n = a.len();
    let x = spectrum(a);
    let df = 1.0 / (n as f64 * dt);
    let mut sum = 0.0;
    for (k, xk) in x.iter().enumerate().take(n / 2 + 1).skip(1) {
        // one-sided amplitude; the Nyquist line of an even n is its own mirror
        let b_cm = if 2 * k == n { xk.norm() / n as f64 } else { 2.0 * xk.norm() / n as f64 } * 100.0;
        let f = k as f64 * df;
        sum += b_cm.powi(3) * sperling_f(f) / f;
    }
    Ok(0.896 * sum.powf(0.1))
}

/// The statistics of a levitation gap over a run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct GapStats {
    /// m.
    pub mean_m: f64,
    /// RMS of the fluctuation about the mean, m.
    pub rms_m: f64,
    /// m.
    pub min_m: f64,
    /// When the minimum occurs, s.
    pub t_min_s: f64,
}

/// [`GapStats`] of the gap `z` (m) sampled at the times `t` (s).
pub fn gap_stats(t: &[f64], z: &[f64]) -> Result<GapStats, RideError> {
    check("gap", t, z)?;
    let n = z.len() as f64;
    let mean = z.iter().sum::<f64>() / n;
    let rms = (z.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    let (k, &min) = z.iter().enumerate().fold((0, &z[0]), |best, (k, v)| if *v < *best.1 { (k, v) } else { best });
    Ok(GapStats { mean_m: mean, rms_m: rms, min_m: min, t_min_s: t[k] })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn sampled(f_s: f64, seconds: f64, a: impl Fn(f64) -> f64) -> (Vec<f64>, Vec<f64>) {
        let n = (f_s * seconds).round() as usize;
        let t: Vec<f64> = (0..n).map(|i| i as f64 / f_s).collect();
        let x = t.iter().map(|&t| a(t)).collect();
        (t, x)
    }

    /// ISO 2631-1:1997, Table 3 (W_k, x 1000, at the one-third-octave
    /// centre frequencies), rounded there to three figures: within 0.2 %.
    #[test]
    fn wk_is_the_standards_table() {
        let table = [
            (0.5, 418.0),
            (0.8, 477.0),
            (1.0, 482.0),
            (1.6, 494.0),
            (2.0, 531.0),
            (2.5, 631.0),
            (3.15, 804.0),
            (4.0, 967.0),
            (5.0, 1039.0),
            (6.3, 1054.0),
            (8.0, 1036.0),
            (10.0, 988.0),
            (12.5, 902.0),
            (16.0, 768.0),
            (20.0, 636.0),
            (31.5, 405.0),
            (63.0, 186.0),
        ];
        for (f, w) in table {
            let ours = 1000.0 * wk(f);
            eprintln!("Wk {f} Hz: {ours:.2} vs {w} ({:+.3} %)", 100.0 * (ours / w - 1.0));
            assert!((ours / w - 1.0).abs() < 2e-3, "{f} Hz: {ours:.1} vs {w}");
        }
    }

    #[test]
    fn sperling_of_a_pure_sine_is_the_formula() {
        // b = 0.3 m/s^2 = 30 cm/s^2 at 2 Hz and 8 Hz, whole periods in the record
        for (f, big_f) in [(2.0, 0.325 * 4.0), (8.0, 400.0 / 64.0), (25.0, 1.0)] {
            let (t, a) = sampled(200.0, 20.0, |t| 0.3 * (2.0 * PI * f * t).sin());
            let expected = 0.896 * (30.0f64.powi(3) * big_f / f).powf(0.1);
            let wz = sperling(&t, &a).unwrap();
            assert!((wz - expected).abs() < 1e-3, "{f} Hz: {wz} vs {expected}");
        }
        // two lines combine as the tenth-power sum
        let (t, a) = sampled(200.0, 20.0, |t| 0.3 * (2.0 * PI * 2.0 * t).sin() + 0.1 * (2.0 * PI * 8.0 * t).cos());
        let one = |b: f64, f: f64, big_f: f64| 0.896 * (b.powi(3) * big_f / f).powf(0.1);
        let expected = (one(30.0, 2.0, 1.3).powi(10) + one(10.0, 8.0, 6.25).powi(10)).powf(0.1);
        assert!((sperling(&t, &a).unwrap() - expected).abs() < 1e-3);
    }

    #[test]
    fn weighted_rms_of_a_sine_is_its_rms_times_wk() {
        for f in [1.0, 4.0, 10.0] {
            let (t, a) = sampled(500.0, 10.0, |t| 0.5 * (2.0 * PI * f * t).sin());
            let aw = weighted_rms(&t, &a).unwrap();
            let expected = 0.5 / 2f64.sqrt() * wk(f);
            assert!((aw / expected - 1.0).abs() < 1e-9, "{f} Hz: {aw} vs {expected}");
        }
    }

    #[test]
    fn gap_statistics_and_bad_signals() {
        let (t, z) = sampled(100.0, 2.0, |t| 0.01 + 0.001 * (2.0 * PI * t).cos());
        let s = gap_stats(&t, &z).unwrap();
        assert!((s.mean_m - 0.01).abs() < 1e-12);
        assert!((s.rms_m - 0.001 / 2f64.sqrt()).abs() < 1e-12);
        assert!((s.min_m - 0.009).abs() < 1e-12);
        assert!((s.t_min_s - 0.5).abs() < 1e-12);
        let mut bad = z.clone();
        bad[7] = f64::NAN;
        assert!(matches!(gap_stats(&t, &bad), Err(RideError::NotFinite { index: 7, .. })));
        let mut jittered = t.clone();
        jittered[50] += 0.003;
        assert!(matches!(sperling(&jittered, &z), Err(RideError::NotUniform { .. })));
        assert!(matches!(weighted_rms(&t[..5], &z[..5]), Err(RideError::TooShort { n: 5, .. })));
        assert!(matches!(sperling(&t, &z[..10]), Err(RideError::Lengths { .. })));
    }
}
