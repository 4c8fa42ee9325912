//! Random profiles in model files (`[[profile]]`) and the `irregularity`
//! track built on one: its outputs are the library's profile
//! (`dynamics::profile`, built independently here from the same spectrum)
//! at each levitation point's place, point j is point 1 later by tau_j, a
//! seed is one profile, and every misuse of a profile in a model file is
//! refused at its line.

use maglev::dynamics::dde::{Options, Simulator};
use maglev::dynamics::model::{At, Model};
use maglev::dynamics::models;
use maglev::dynamics::profile::{Profile, Spectrum};
use maglev::dynamics::runtime;

fn irregularity() -> &'static dyn Model {
    models::find("irregularity", None).expect("built in")
}

/// The outputs at time `t` for the parameters `p`.
fn outputs(m: &dyn Model, p: &[f64], t: f64) -> Vec<f64> {
    let pd = m.pd(p);
    let mut y = vec![0.0; m.info().outputs.len()];
    m.outputs(At { t, x: &[0.0], xd: &[], u: &[], pd: &pd }, &mut y);
    y
}

fn with(m: &dyn Model, set: &[(&str, f64)]) -> Vec<f64> {
    let mut p = m.info().default_params();
    for (n, v) in set {
        p[m.info().param_index(n).expect("a parameter")] = *v;
    }
    p
}

#[test]
fn the_outputs_are_the_librarys_profile_at_each_point() {
    let m = irregularity();
    let p = with(m, &[("seed", 7.0), ("x_lag", 25.0), ("v", 83.0), ("amplitude_scale", 1.5)]);
    let pi = std::f64::consts::PI;
    let spectrum = Spectrum::German { a: 4.032e-7 * 2.25, omega_c: 0.8246, omega_r: 0.0206 };
    let profile = Profile::new(&spectrum, 2.0 * pi / 300.0, 2.0 * pi / 1.0, 2048, 7.0).unwrap();
    let tau = [0.0, 0.08, 0.16, 0.24];
    for t in [0.0, 0.37, 0.9, 5.0, 40.0] {
        let y = outputs(m, &p, t);
        for j in 0..4 {
            let x = 83.0 * (t - tau[j]) - 25.0;
            // faded in along the run-in length x_in = 100 m: a tanh step at 50 m, 10 m wide
            let th = ((x - 50.0) / 10.0).tanh();
            let (w, dw) = ((1.0 + th) / 2.0, (1.0 - th * th) / 20.0);
            let z = w * profile.value(x);
            assert!((y[2 * j] - z).abs() <= 1e-14 * z.abs().max(1e-9), "z_h{} at {t} s: {} vs {z}", j + 1, y[2 * j]);
            let dz = 83.0 * (w * profile.derivative(1, x) + dw * profile.value(x));
            assert!((y[2 * j + 1] - dz).abs() <= 1e-13 * dz.abs().max(1e-9), "dz_h{} at {t} s", j + 1);
        }
        if t >= 5.0 {
            // past the run-in, the profile itself
            assert!((y[0] - profile.value(83.0 * t - 25.0)).abs() < 1e-15);
        }
    }
}

#[test]
fn point_j_is_point_1_later_by_its_delay_exactly() {
    let m = irregularity();
    let p = with(m, &[("seed", 3.0), ("tau2", 0.05), ("tau3", 0.1), ("tau4", 0.3)]);
    for k in 0..200 {
        let t = 0.5 + 0.137 * k as f64;
        let y = outputs(m, &p, t);
        for (j, tau) in [(1, 0.05), (2, 0.1), (3, 0.3)] {
            let earlier = outputs(m, &p, t - tau);
            assert!((y[2 * j] - earlier[0]).abs() < 1e-12, "z_h{} at {t} s", j + 1);
            assert!((y[2 * j + 1] - earlier[1]).abs() < 1e-12 * 100.0, "dz_h{} at {t} s", j + 1);
        }
    }
}

#[test]
fn the_rate_is_the_time_derivative_of_the_displacement() {
    let m = irregularity();
    let p = m.info().default_params();
    for t in [0.3, 2.0, 9.9] {
        let h = 1e-6;
        let (a, b) = (outputs(m, &p, t + h), outputs(m, &p, t - h));
        let y = outputs(m, &p, t);
        for j in 0..4 {
            let fd = (a[2 * j] - b[2 * j]) / (2.0 * h);
            assert!(
                (fd - y[2 * j + 1]).abs() < 1e-6 * y[2 * j + 1].abs().max(1e-3),
                "point {} at {t}: {fd} vs {}",
                j + 1,
                y[2 * j + 1]
            );
        }
    }
}

#[test]
fn a_seed_is_one_profile_and_the_run_time_model_is_the_compiled_one() {
    let m = irregularity();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/irregularity.toml");
    let rt = runtime::load(&dir).unwrap()[0];
    let (p1, p2) = (with(m, &[("seed", 11.0)]), with(m, &[("seed", 12.0)]));
    for t in [0.0, 1.0, 17.25] {
        let (a, b, c) = (outputs(m, &p1, t), outputs(rt, &p1, t), outputs(m, &p2, t));
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        // the run-time program writes 2 pi / lambda as 2 pi * (1 / lambda): the
        // band's ends (and so every harmonic) may differ in the last bit
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() <= 1e-12 * x.abs().max(1e-6), "compiled {x} and run-time {y} at {t} s");
        }
        assert_eq!(bits(&a), bits(&outputs(m, &p1, t)), "the same seed again");
        assert!(a.iter().zip(&c).all(|(x, y)| x != y), "another seed, another profile: {a:?} {c:?}");
    }
}

#[test]
fn parameters_a_profile_cannot_be_built_from_are_named() {
    let m = irregularity();
    for set in [[("lambda_min", 400.0)], [("seed", 2.5)]] {
        let p = with(m, &set);
        let pd = m.pd(&p);
        let why = m.info().non_finite(&pd).expect("refused");
        assert!(why.contains("random profile `zeta`"), "{why}");
        let err = Simulator::new(m, &p, &[0.0], 0.0, Options::default()).err().expect("refused");
        assert!(err.to_string().contains("random profile `zeta`"), "{err}");
    }
}

#[test]
fn misused_profiles_are_refused_at_their_line() {
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/irregularity.toml")).unwrap();
    let cases: [(&str, &str, &str); 6] = [
        (
            "equations = [\"der(level) = 0\"]",
            "equations = [\"der(level) = zeta(t)\"]",
            "in [[output]] expressions only",
        ),
        ("zeta(v*t - x_lag, 1)", "zeta(level, 1)", "`t` and the parameters only"),
        ("zeta(v*t - x_lag, 1)", "zeta(v*t, 0.5)", "whole number from 0 to 3"),
        ("zeta(v*t - x_lag, 1)", "zeta + 0", "is a random profile"),
        ("spectrum = \"german\"", "spectrum = \"french\"", "unknown spectrum `french`"),
        ("harmonics = 2048", "harmonics = 0", "harmonics = 0 must lie in"),
    ];
    for (from, to, says) in cases {
        assert!(base.contains(from), "{from}");
        let text = base.replacen(from, to, 1);
        let line = text.lines().position(|l| l.contains(to)).unwrap() + 1;
        let err = runtime::load_str("mine.toml", "mine.toml", &text).err().expect("refused").to_string();
        assert!(err.contains(says), "{to}: {err}");
        assert!(err.starts_with(&format!("mine.toml:{line}:")), "{to}: {err}");
    }
}

/// The irregularity with a user's own spectrum, `spectrum = "table"`: the
/// power law S = 1e-6 Omega^-2 tabulated at its ends (log-log interpolation
/// reproduces it exactly).
fn with_table(table: &str) -> String {
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/irregularity.toml")).unwrap();
    let german = "spectrum = \"german\"\nA = \"A*amplitude_scale^2\"\nOmega_c = \"Omega_c\"\nOmega_r = \"Omega_r\"\n";
    assert!(base.contains(german));
    base.replacen(german, &format!("spectrum = \"table\"\n{table}\n"), 1)
}

#[test]
fn a_users_table_spectrum_is_the_librarys_table_profile() {
    let text = with_table("table = [[0.01, 1e-2], [10.0, 1e-8]]");
    let m = runtime::load_str("mine.toml", "mine.toml", &text).unwrap()[0];
    let p = with(m, &[("seed", 5.0)]);
    let pi = std::f64::consts::PI;
    let spectrum = Spectrum::Table(vec![(0.01, 1e-2), (10.0, 1e-8)]);
    let profile = Profile::new(&spectrum, 2.0 * pi / 300.0, 2.0 * pi / 1.0, 2048, 5.0).unwrap();
    for t in [2.0, 7.5, 30.0] {
        let y = outputs(m, &p, t);
        let z = profile.value(100.0 * t);
        // the run-time tape writes 2 pi / lambda as 2 pi * (1 / lambda): the last bit may differ
        assert!((y[0] - z).abs() <= 1e-12 * z.abs().max(1e-6), "at {t} s: {} vs {z}", y[0]);
    }
    // its points are part of its identity
    let other =
        runtime::load_str("mine.toml", "mine.toml", &with_table("table = [[0.01, 1e-2], [10.0, 2e-8]]")).unwrap()[0];
    assert_ne!(m.info().guid, other.info().guid);
}

#[test]
fn bad_tables_are_refused_at_their_line() {
    for (table, says) in [
        ("table = [[0.01, 1e-2]]", "needs at least two"),
        ("table = [[0.1, 1e-2], [0.05, 1e-3]]", "Omega must increase"),
        ("table = [[0.1, -1e-2], [0.5, 1e-3]]", "must be positive"),
        ("A = \"A\"\ntable = [[0.1, 1e-2], [0.5, 1e-3]]", "takes its points, not `A`"),
        ("", "needs `table = [[Omega, S], ...]`"),
    ] {
        let err = runtime::load_str("mine.toml", "mine.toml", &with_table(table)).err().expect("refused").to_string();
        assert!(err.contains(says) && err.starts_with("mine.toml:"), "{table}: {err}");
    }
    let base = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/irregularity.toml")).unwrap();
    let text = base.replacen("harmonics = 2048", "harmonics = 2048\ntable = [[0.1, 1e-2], [0.5, 1e-3]]", 1);
    let err = runtime::load_str("mine.toml", "mine.toml", &text).err().expect("refused").to_string();
    assert!(err.contains("belongs to `spectrum = \"table\"`"), "{err}");
}
