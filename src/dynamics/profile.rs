//! Random profiles along a guideway from a spectrum: the vertical
//! irregularity `z(x)` a vehicle's levitation points ride over.
//!
//! Method: harmonic superposition with random phases and frequencies
//! (Shinozuka and Deodatis, "Simulation of stochastic processes by spectral
//! representation", Appl. Mech. Rev. 44 (1991), eq. (42), with the frequency
//! of each harmonic drawn inside its band so that the profile does not repeat
//! after `2 pi / dOmega`):
//!
//! ```text
//! z(x) = sum_k a_k cos(Omega_k x + phi_k),   a_k = sqrt(2 S(Omega_k) dOmega),
//! Omega_k = Omega_min + (k + u_k) dOmega,    phi_k = 2 pi v_k,   k = 0..N-1,
//! ```
//!
//! `dOmega = (Omega_max - Omega_min) / N`, `u_k`, `v_k` uniform on [0, 1)
//! from the seed. Each harmonic carries the variance `S dOmega` of its band,
//! so the profile's variance is the integral of the one-sided spectrum `S`
//! over the band (to the quadrature error of the random midpoint rule), and
//! its spectrum is `S` in expectation. Chosen over filtered white noise
//! because the profile is a function evaluated at any `x`: the points of a
//! car (and the cars of a train) see one profile, each later by its distance,
//! exactly, with no sampling, no delay line and no interpolation.
//!
//! The table is built with integer arithmetic, IEEE `+ - * /` and `sqrt`
//! (exact on every platform), and evaluated with the pure-Rust `libm`, so a
//! seed gives the same profile bit for bit on Linux and Windows.

use std::f64::consts::PI;

use crate::dynamics::model::Scalar;

/// A one-sided spectral density `S(Omega)` of a profile, m^2/(rad/m)
/// (the profile's variance is its integral over `0..inf`).
#[derive(Clone, Debug, PartialEq)]
pub enum Spectrum {
    /// The German high-speed spectrum (low interference), vertical:
    /// `S(Omega) = A Omega_c^2 / ((Omega^2 + Omega_r^2) (Omega^2 + Omega_c^2))`;
    /// `a` in m rad, `omega_c` and `omega_r` in rad/m. The standard values
    /// are [`Spectrum::GERMAN_LOW_INTERFERENCE`].
    German { a: f64, omega_c: f64, omega_r: f64 },
    /// A table `(Omega, S)` of a measured spectrum, Omega increasing and
    /// positive, S positive; log-log interpolation between the points, zero
    /// outside them.
    Table(Vec<(f64, f64)>),
}

/// A spectrum or band the profile cannot be built from.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ProfileError {
    #[error("{name} = {value} must be positive and finite")]
    NotPositive { name: &'static str, value: f64 },
    #[error("the band [{0}, {1}] rad/m is empty: Omega_min must lie below Omega_max")]
    EmptyBand(f64, f64),
    #[error("the spectrum table needs at least two points, (Omega, S) with Omega increasing: {0}")]
    Table(String),
    #[error("harmonics = {0} must lie in [1, 1000000]")]
    Harmonics(usize),
    #[error("seed = {0} must be a whole number in [0, 2^53]")]
    Seed(f64),
}

impl Spectrum {
    /// The German low-interference vertical spectrum with its usual
    /// constants, A = 4.032e-7 m rad, Omega_c = 0.8246 rad/m,
    /// Omega_r = 0.0206 rad/m.
    pub const GERMAN_LOW_INTERFERENCE: Spectrum = Spectrum::German { a: 4.032e-7, omega_c: 0.8246, omega_r: 0.0206 };

    /// `S(Omega)`, m^2/(rad/m).
    pub fn density(&self, omega: f64) -> f64 {
        match self {
            Spectrum::German { a, omega_c, omega_r } => {
                let w2 = omega * omega;
                a * omega_c * omega_c / ((w2 + omega_r * omega_r) * (w2 + omega_c * omega_c))
            }
            Spectrum::Table(points) => {
                let (first, last) = (points[0], points[points.len() - 1]);
                if omega < first.0 || omega > last.0 {
                    return 0.0;
                }
                let i = points.partition_point(|p| p.0 <= omega).clamp(1, points.len() - 1);
                let ((w0, s0), (w1, s1)) = (points[i - 1], points[i]);
                let f = (libm::log(omega) - libm::log(w0)) / (libm::log(w1) - libm::log(w0));
                libm::exp(libm::log(s0) + f * (libm::log(s1) - libm::log(s0)))
            }
        }
    }

    fn check(&self) -> Result<(), ProfileError> {
        let positive = |name, value: f64| {
            if value > 0.0 && value.is_finite() {
                Ok(())
            } else {
                Err(ProfileError::NotPositive { name, value })
            }
        };
        match self {
            Spectrum::German { a, omega_c, omega_r } => {
                positive("A", *a)?;
                positive("Omega_c", *omega_c)?;
                positive("Omega_r", *omega_r)
            }
            Spectrum::Table(points) => {
                if points.len() < 2 {
                    return Err(ProfileError::Table(format!("{} point(s)", points.len())));
                }
                for (k, &(w, s)) in points.iter().enumerate() {
                    positive("Omega (table)", w)?;
                    positive("S (table)", s)?;
                    if k > 0 && !(w > points[k - 1].0) {
                        return Err(ProfileError::Table(format!("Omega = {w} after {}", points[k - 1].0)));
                    }
                }
                Ok(())
            }
        }
    }
}

/// SplitMix64 (Steele, Lea and Flood, OOPSLA 2014): the stream of the
/// seed, the same on every platform.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform on [0, 1), 53 bits.
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The numbers a profile is built of, three per harmonic:
/// `[Omega_0, a_0, phi_0, Omega_1, a_1, phi_1, ...]` (rad/m, m, rad).
pub const PER_HARMONIC: usize = 3;

/// One random profile: its harmonics.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    table: Vec<f64>,
}

impl Profile {
    /// The profile of `spectrum` over the band `omega_min..omega_max`
    /// (rad/m; wavelengths `2 pi / Omega`) with `harmonics` harmonics, drawn
    /// from `seed` (a whole number; a model parameter is a float).
    ///
    /// ```
    /// use maglev::dynamics::profile::{Profile, Spectrum};
    /// let pi = std::f64::consts::PI;
    /// let p = Profile::new(&Spectrum::GERMAN_LOW_INTERFERENCE, 2.0 * pi / 300.0, 2.0 * pi, 1024, 7.0).unwrap();
    /// assert_eq!(p, Profile::new(&Spectrum::GERMAN_LOW_INTERFERENCE, 2.0 * pi / 300.0, 2.0 * pi, 1024, 7.0).unwrap());
    /// assert!(p.value(10.0).abs() < 0.05); // a few mm, not metres
    /// ```
    pub fn new(
        spectrum: &Spectrum,
        omega_min: f64,
        omega_max: f64,
        harmonics: usize,
        seed: f64,
    ) -> Result<Profile, ProfileError> {
        let mut table = vec![0.0; PER_HARMONIC * harmonics];
        build(spectrum, omega_min, omega_max, seed, &mut table)?;
        Ok(Profile { table })
    }

    /// `z(x)`, m, at the distance `x` along the guideway, m.
    pub fn value(&self, x: f64) -> f64 {
        evaluate(&self.table, 0, x)
    }

    /// `d^order z / dx^order` at `x` (order 1: the slope, m/m).
    pub fn derivative(&self, order: u32, x: f64) -> f64 {
        evaluate(&self.table, order, x)
    }

    /// The variance of the profile along an infinite guideway,
    /// `sum a_k^2 / 2`, m^2.
    pub fn variance(&self) -> f64 {
        self.table.chunks_exact(PER_HARMONIC).map(|h| h[1] * h[1] / 2.0).sum()
    }

    /// `[Omega_k, a_k, phi_k]` of every harmonic, flattened.
    pub fn table(&self) -> &[f64] {
        &self.table
    }
}

/// Fills `table` (length [`PER_HARMONIC`] times the number of harmonics)
/// with the profile's harmonics: what a model's `derive` does for each
/// profile it declares.
pub fn build(
    spectrum: &Spectrum,
    omega_min: f64,
    omega_max: f64,
    seed: f64,
    table: &mut [f64],
) -> Result<(), ProfileError> {
    spectrum.check()?;
    let n = table.len() / PER_HARMONIC;
    if n == 0 || n > 1_000_000 || !table.len().is_multiple_of(PER_HARMONIC) {
        return Err(ProfileError::Harmonics(n));
    }
    for (name, value) in [("Omega_min", omega_min), ("Omega_max", omega_max)] {
        if !(value > 0.0 && value.is_finite()) {
            return Err(ProfileError::NotPositive { name, value });
        }
    }
    if !(omega_min < omega_max) {
        return Err(ProfileError::EmptyBand(omega_min, omega_max));
    }
    if !((0.0..=9_007_199_254_740_992.0).contains(&seed) && seed == seed.trunc()) {
        return Err(ProfileError::Seed(seed));
    }
    let mut rng = SplitMix(seed as u64);
    let d_omega = (omega_max - omega_min) / n as f64;
    for (k, h) in table.chunks_exact_mut(PER_HARMONIC).enumerate() {
        let (u, v) = (rng.uniform(), rng.uniform());
        let omega = omega_min + (k as f64 + u) * d_omega;
        h[0] = omega;
        h[1] = (2.0 * spectrum.density(omega) * d_omega).sqrt();
        h[2] = 2.0 * PI * v;
    }
    Ok(())
}

/// `d^order/dx^order sum_k a_k cos(Omega_k x + phi_k)` of a table made by
/// [`build`]: `sum_k a_k Omega_k^order cos(Omega_k x + phi_k + order pi/2)`.
pub fn evaluate(table: &[f64], order: u32, x: f64) -> f64 {
    let mut sum = 0.0;
    for h in table.chunks_exact(PER_HARMONIC) {
        let (omega, a, phase) = (h[0], h[1], h[2]);
        let arg = omega * x + phase;
        let (s, c) = libm::sincos(arg);
        // cos(arg + order pi/2) by the order's quarter turn, exactly
        let turned = match order % 4 {
            0 => c,
            1 => -s,
            2 => -c,
            _ => s,
        };
        let mut scale = a;
        for _ in 0..order {
            scale *= omega;
        }
        sum += scale * turned;
    }
    sum
}

/// What a generated or run-time model's `derive` calls for each profile it
/// declares: the table of the spectrum family `spectrum` (`german`, or
/// `table` with its `points`) from its arguments
/// `[A, Omega_c, Omega_r, Omega_min, Omega_max, seed]` (a table's first three unused; values of
/// `T`, of which only the real parts count: a table has no derivative by the
/// parameters). Arguments the profile cannot be built from give a table of
/// NaN, which the model's users refuse by name
/// ([`ModelInfo::non_finite`](crate::dynamics::model::ModelInfo::non_finite)).
pub fn build_t<T: Scalar>(spectrum: &str, points: &[(f64, f64)], args: &[T], table: &mut [T]) {
    let mut values = vec![0.0; table.len()];
    let a: Vec<f64> = args.iter().map(|v| v.re()).collect();
    let built = match (spectrum, a.as_slice()) {
        ("german", &[a, omega_c, omega_r, omega_min, omega_max, seed]) => {
            build(&Spectrum::German { a, omega_c, omega_r }, omega_min, omega_max, seed, &mut values)
        }
        ("table", &[_, _, _, omega_min, omega_max, seed]) => {
            build(&Spectrum::Table(points.to_vec()), omega_min, omega_max, seed, &mut values)
        }
        _ => Err(ProfileError::Table(format!("unknown spectrum family `{spectrum}` or arguments {a:?}"))),
    };
    match built {
        Ok(()) => table.iter_mut().zip(&values).for_each(|(t, v)| *t = T::cst(*v)),
        Err(_) => table.iter_mut().for_each(|t| *t = T::cst(f64::NAN)),
    }
}

/// [`evaluate`] over any [`Scalar`]: the value and derivatives at the real
/// part of `x` by `libm` (the same bits on every platform, and for `f64`
/// exactly [`evaluate`]), carried to a dual number's parts by the Taylor
/// polynomial of degree 3 (exact for derivatives up to the third, the
/// highest any user of a model takes).
pub fn evaluate_t<T: Scalar>(table: &[T], order: u32, x: T) -> T {
    let x0 = x.re();
    let mut d = [0.0; 4];
    for h in table.chunks_exact(PER_HARMONIC) {
        let (omega, a, phase) = (h[0].re(), h[1].re(), h[2].re());
        let arg = omega * x0 + phase;
        let (s, c) = libm::sincos(arg);
        let mut scale = a;
        for _ in 0..order {
            scale *= omega;
        }
        // d^(order + j) of a cos: a quarter turn per order
        for (j, dj) in d.iter_mut().enumerate() {
            let turned = match (order as usize + j) % 4 {
                0 => c,
                1 => -s,
                2 => -c,
                _ => s,
            };
            *dj += scale * turned;
            scale *= omega;
        }
    }
    let h = x - T::cst(x0);
    T::cst(d[0]) + h * (T::cst(d[1]) + h * (T::cst(d[2] / 2.0) + h * T::cst(d[3] / 6.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BAND: (f64, f64) = (2.0 * PI / 300.0, 2.0 * PI / 1.0);

    fn german(seed: f64, n: usize) -> Profile {
        Profile::new(&Spectrum::GERMAN_LOW_INTERFERENCE, BAND.0, BAND.1, n, seed).unwrap()
    }

    /// The integral of the German spectrum from 0 to `w` by partial
    /// fractions: `A Oc^2/(Oc^2 - Or^2) (atan(w/Or)/Or - atan(w/Oc)/Oc)`.
    fn german_integral(w: f64) -> f64 {
        let (a, oc, or) = (4.032e-7, 0.8246, 0.0206);
        a * oc * oc / (oc * oc - or * or) * ((w / or).atan() / or - (w / oc).atan() / oc)
    }

    /// `sum a_k^2 / 2 = sum S(Omega_k) dOmega` with `Omega_k` uniform in its
    /// band is an unbiased estimate of the integral of S (Monte Carlo per
    /// band), whose standard deviation is about
    /// `sqrt(sum (S'(centre) dOmega^2)^2 / 12)`: within four of those.
    #[test]
    fn the_variance_is_the_spectrums_integral_over_the_band() {
        let exact = german_integral(BAND.1) - german_integral(BAND.0);
        let n = 2048;
        let d = (BAND.1 - BAND.0) / n as f64;
        let s = |w: f64| Spectrum::GERMAN_LOW_INTERFERENCE.density(w);
        let sigma = (0..n)
            .map(|k| {
                let c = BAND.0 + (k as f64 + 0.5) * d;
                let slope = (s(c + 1e-6) - s(c - 1e-6)) / 2e-6;
                (slope * d * d).powi(2) / 12.0
            })
            .sum::<f64>()
            .sqrt();
        for seed in [0.0, 1.0, 99.0, 1234.0] {
            let v = german(seed, n).variance();
            eprintln!("seed {seed}: error {:.2e} of {exact:.3e}, sigma {sigma:.2e}", v - exact);
            assert!((v - exact).abs() < 4.0 * sigma, "seed {seed}: {v} vs {exact} (sigma {sigma:e})");
        }
    }

    #[test]
    fn a_seed_is_one_profile_and_another_seed_another() {
        let (a, b, c) = (german(42.0, 512), german(42.0, 512), german(43.0, 512));
        let bits = |p: &Profile| p.table().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a.value(123.456).to_bits(), b.value(123.456).to_bits());
        let differ = (0..100).filter(|&i| a.value(i as f64 * 3.7) != c.value(i as f64 * 3.7)).count();
        assert_eq!(differ, 100);
        // the SplitMix64 stream of seed 0, from its published reference implementation
        let mut r = SplitMix(0);
        assert_eq!(r.next(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(r.next(), 0x6e78_9e6a_a1b9_65f4);
    }

    #[test]
    fn derivatives_match_central_differences() {
        let p = german(5.0, 256);
        for x in [0.0, 17.3, 1234.5] {
            for order in 0..4 {
                let h = 1e-4;
                let fd = (p.derivative(order, x + h) - p.derivative(order, x - h)) / (2.0 * h);
                let an = p.derivative(order + 1, x);
                let scale = p.derivative(order + 1, x).abs().max(p.derivative(order, x).abs());
                assert!((fd - an).abs() < 1e-5 * scale, "order {order} at {x}: {fd} vs {an}");
            }
        }
    }

    /// Welch's estimate (Hann window, half overlap) of one realisation over
    /// 4 km, averaged over octave bands from 0.05 to 1.6 rad/m, against the
    /// band average of S: within three standard errors of an estimate with
    /// that many independent spectral lines (the periodogram of a band of
    /// `m` lines over `s` segments has a relative standard error of about
    /// `1/sqrt(m s)`; half-overlapping Hann segments count as 0.9 each).
    #[test]
    fn welchs_estimate_over_4_km_is_the_spectrum_in_octave_bands() {
        let p = german(2026.0, 2048);
        let (dx, length, seg) = (0.25, 4000.0, 1000.0);
        let n = (length / dx) as usize;
        let z: Vec<f64> = (0..n).map(|i| p.value(i as f64 * dx)).collect();
        let m = (seg / dx) as usize;
        let hann: Vec<f64> = (0..m).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / m as f64).cos()).collect();
        let u: f64 = hann.iter().map(|w| w * w).sum::<f64>() * dx;
        let starts: Vec<usize> = (0..).map(|k| k * m / 2).take_while(|s| s + m <= n).collect();
        let d_omega = 2.0 * PI / seg;
        // one-sided periodogram in angular wavenumber:
        // S(Omega_j) = |sum z w e^{-i Omega x} dx|^2 / (pi sum w^2 dx)
        let psd = |j: usize| -> f64 {
            let w = j as f64 * d_omega;
            let mut total = 0.0;
            for &s in &starts {
                let (mut re, mut im) = (0.0, 0.0);
                for i in 0..m {
                    let x = i as f64 * dx;
                    re += z[s + i] * hann[i] * (w * x).cos() * dx;
                    im -= z[s + i] * hann[i] * (w * x).sin() * dx;
                }
                total += (re * re + im * im) / (PI * u);
            }
            total / starts.len() as f64
        };
        let mut lo = 0.05;
        while lo < 1.6 - 1e-9 {
            let hi = 2.0 * lo;
            let lines: Vec<usize> =
                (1..).take_while(|&j| j as f64 * d_omega < hi).filter(|&j| j as f64 * d_omega >= lo).collect();
            let estimate = lines.iter().map(|&j| psd(j)).sum::<f64>() / lines.len() as f64;
            let expected = (german_integral(hi) - german_integral(lo)) / (hi - lo);
            let dof = lines.len() as f64 * starts.len() as f64 * 0.9;
            let sigma = 1.0 / dof.sqrt();
            let ratio = estimate / expected;
            eprintln!("[{lo}, {hi}] rad/m: ratio {ratio}, 3 sigma {}", 3.0 * sigma);
            assert!(
                (ratio - 1.0).abs() < 3.0 * sigma,
                "[{lo}, {hi}] rad/m: {estimate:e} vs {expected:e} (ratio {ratio}, 3 sigma {})",
                3.0 * sigma
            );
            lo = hi;
        }
    }

    #[test]
    fn bad_spectra_and_bands_are_named() {
        let s = Spectrum::GERMAN_LOW_INTERFERENCE;
        assert_eq!(Profile::new(&s, 1.0, 1.0, 10, 0.0), Err(ProfileError::EmptyBand(1.0, 1.0)));
        assert_eq!(
            Profile::new(&s, -1.0, 1.0, 10, 0.0),
            Err(ProfileError::NotPositive { name: "Omega_min", value: -1.0 })
        );
        assert_eq!(Profile::new(&s, 0.1, 1.0, 0, 0.0), Err(ProfileError::Harmonics(0)));
        assert_eq!(Profile::new(&s, 0.1, 1.0, 10, 1.5), Err(ProfileError::Seed(1.5)));
        assert!(Profile::new(&s, 0.1, 1.0, 10, f64::NAN).is_err());
        let bad = Spectrum::German { a: f64::NAN, omega_c: 1.0, omega_r: 1.0 };
        assert!(matches!(Profile::new(&bad, 0.1, 1.0, 10, 0.0), Err(ProfileError::NotPositive { name: "A", .. })));
        let t = Spectrum::Table(vec![(1.0, 1e-6), (0.5, 1e-7)]);
        assert!(matches!(Profile::new(&t, 0.1, 1.0, 10, 0.0), Err(ProfileError::Table(_))));
    }

    #[test]
    fn a_table_interpolates_log_log_and_reproduces_a_power_law() {
        // S = c Omega^-2 tabulated at two points: log-log interpolation is exact
        let c = 1e-6;
        let t = Spectrum::Table(vec![(0.1, c / 0.01), (2.0, c / 4.0)]);
        for w in [0.1, 0.3, 1.0, 1.7, 2.0] {
            assert!((t.density(w) / (c / (w * w)) - 1.0).abs() < 1e-12, "{w}");
        }
        assert_eq!(t.density(0.05), 0.0);
        assert_eq!(t.density(2.5), 0.0);
    }
}
