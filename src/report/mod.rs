//! The reproduction report: for every model, what the project computes from
//! the generated code, beside the numbers printed in the papers.

use std::fmt::Write;

use nalgebra::DMatrix;

use crate::analysis::spectrum::{self, fmt_num};
use crate::dynamics::model::{Model, C64};
use crate::dynamics::models;

pub mod charts;
mod wu2021;

/// Parameter values with some overridden by name.
pub fn params_with(m: &dyn Model, set: &[(&str, f64)]) -> Vec<f64> {
    m.info().params_with(set).unwrap_or_else(|e| panic!("the report names its parameters: {e}"))
}

/// `[A_0, A_1, ...]` at the equilibrium for the given parameters.
pub fn linearization(m: &dyn Model, p: &[f64]) -> Vec<DMatrix<f64>> {
    let pd = m.pd(p);
    let x = m.equilibrium_point(&pd);
    m.linearization(&x, &pd)
}

fn fmt_c(z: C64) -> String {
    if z.im.abs() < 1e-9 * z.re.abs().max(1e-300) {
        fmt_num(z.re)
    } else if z.im >= 0.0 {
        format!("{} + {}i", fmt_num(z.re), fmt_num(z.im))
    } else {
        format!("{} - {}i", fmt_num(z.re), fmt_num(-z.im))
    }
}

fn row(out: &mut String, what: &str, ours: &str, paper: &str) {
    let _ = writeln!(out, "  {what:<34} {ours:<34} {paper}");
}

fn header(out: &mut String, m: &dyn Model) {
    let info = m.info();
    let _ = writeln!(out, "\n== {}: {}", info.full_name(), info.description);
    let _ = writeln!(out, "   {}", info.source);
    row(out, "quantity", "this project", "paper");
}

fn equilibrium_rows(out: &mut String, m: &dyn Model, p: &[f64]) {
    let info = m.info();
    let pd = m.pd(p);
    let x = m.equilibrium_point(&pd);
    for (s, v) in info.states.iter().zip(&x) {
        row(out, &format!("equilibrium {} [{}]", s.name, s.unit), &fmt_num(*v), "");
    }
}

/// Positive roots beta of eq. (12) of Wang et al. 2007 and the first delay tau_0 of
/// eq. (14), from the coefficients a1, b1, c1 of eq. (8).
pub fn wang_crossing(a1: f64, b1: f64, c1: f64) -> Vec<(f64, f64)> {
    // g(gamma) = gamma^3 + a1^2 gamma^2 - (2 a1 b1 + c1^2) gamma + b1^2
    let comp =
        DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -(b1 * b1), 2.0 * a1 * b1 + c1 * c1, -(a1 * a1)]);
    let mut out = Vec::new();
    for r in spectrum::eigenvalues(&comp) {
        if r.im.abs() < 1e-9 * r.re.abs() && r.re > 0.0 {
            let beta = r.re.sqrt();
            let cos = beta * beta / c1;
            let sin = (a1 * beta * beta - b1) / (c1 * beta);
            let mut theta = sin.atan2(cos);
            if theta < 0.0 {
                theta += 2.0 * std::f64::consts::PI;
            }
            out.push((beta, theta / beta));
        }
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    out
}

fn delayed_pd(out: &mut String, variant: &str) {
    let Some(m) = models::find("delayed_pd", Some(variant)) else { return };
    header(out, m);
    let p = m.info().default_params();
    equilibrium_rows(out, m, &p);
    let pd = m.pd(&p);
    let get = |n: &str| pd[m.info().param(n).expect("delayed_pd parameter")];
    let d = |n: &str| pd[m.info().derived(n).expect("delayed_pd derived")];
    let (a2, a3, ze, g, kp, kd, ka) = (d("A2"), d("A3"), get("ze"), get("g"), get("kp"), get("kd"), get("ka"));
    let q = spectrum::quasi_polynomial(&linearization(m, &p));
    let _ = writeln!(
        out,
        "  characteristic quasi-polynomial (from the generated Jacobians):\n    {}",
        spectrum::format_quasi(&q, &["τ"])
    );
    let term = |e: u32, i: usize| {
        q.iter().find(|t| t.exponents == vec![e]).map(|t| t.coeffs.get(i).copied().unwrap_or(0.0)).unwrap_or(0.0)
    };
    let (a1, b1, c1) = (term(0, 2), term(0, 0), term(1, 1));
    let paper_a1 = a2 * ze + ka * g.sqrt() * a3;
    row(out, "a1 (eq. 8)", &fmt_num(a1), &format!("{} = A2 ze + ka sqrt(g) A3", fmt_num(paper_a1)));
    row(out, "b1 (eq. 8)", &fmt_num(b1), &format!("{} = sqrt(g) A3 kp - A2 g", fmt_num(g.sqrt() * a3 * kp - a2 * g)));
    row(out, "c1 (eq. 8)", &fmt_num(c1), &format!("{} = kd sqrt(g) A3", fmt_num(kd * g.sqrt() * a3)));
    let crossings = wang_crossing(a1, b1, c1);
    match crossings.first() {
        Some((beta, tau)) => {
            row(out, "beta_0 [rad/s] (eqs. 12, 14)", &fmt_num(*beta), if variant == "paper" { "20.3126" } else { "" });
            row(out, "tau_0 [s] (eq. 14, n = 0)", &fmt_num(*tau), if variant == "paper" { "0.0472784" } else { "" });
        }
        None => row(out, "beta_0 (eq. 12)", "no positive root", ""),
    }
}

fn beam_mode(out: &mut String) {
    let Some(m) = models::find("beam_mode", None) else { return };
    header(out, m);
    let p = params_with(m, &[("kp", 1690.681), ("kd", 100.0)]);
    let _ = writeln!(out, "  at k_p = 1690.681, k_d = 100 (Table 2):");
    equilibrium_rows(out, m, &p);
    let a = m.jacobian_x(0.0, &m.equilibrium_point(&m.pd(&p)), &m.pd(&p));
    let c = spectrum::char_poly(&a);
    let n = c.len() - 1;
    let paper = ["5.147", "4.022e3", "1.070e4", "1.455e6", "3.468e6"];
    let kp = 1690.681;
    let kd = 100.0;
    let eq16 = [
        5.147,
        4.154 * kd + 3600.589,
        11.131 * kd + 4.154 * kp + 2563.807,
        14518.156 * kd + 11.131 * kp - 16159.558,
        14518.156 * kp - 21077684.888,
    ];
    for k in 1..=n {
        row(
            out,
            &format!("a{k} (eq. 15)"),
            &fmt_num(c[n - k]),
            &format!("{} (Table 2), {} (eq. 16)", paper[k - 1], fmt_num(eq16[k - 1])),
        );
    }
    let ev = spectrum::eigenvalues(&a);
    let paper_ev = ["±20.044i", "-1.379 ± 60.098i", "-2.389"];
    let mut shown = 0;
    for (i, z) in ev.iter().enumerate() {
        if z.im < -1e-9 {
            continue;
        }
        let label = if z.im.abs() > 1e-9 { format!("{} ± {}i", fmt_num(z.re), fmt_num(z.im)) } else { fmt_c(*z) };
        let _ = i;
        row(out, "eigenvalue (eq. 26)", &label, paper_ev.get(shown).copied().unwrap_or(""));
        shown += 1;
    }
}

fn aero_lift(out: &mut String) {
    let Some(m) = models::find("aero_lift", Some("paper")) else { return };
    header(out, m);
    for cl in [1.2, 0.0, -1.2] {
        let p = params_with(m, &[("C_L", cl)]);
        let pd = m.pd(&p);
        let info = m.info();
        let d = |n: &str| pd[info.derived(n).expect("aero_lift derived")];
        row(out, &format!("C_L = {cl:+.1}: F_L0 [N]"), &fmt_num(d("F_L0")), "");
        row(out, &format!("C_L = {cl:+.1}: I0 [A]"), &fmt_num(d("I0")), "");
        let q = spectrum::quasi_polynomial(&linearization(m, &p));
        let _ = writeln!(out, "    characteristic quasi-polynomial: {}", spectrum::format_quasi(&q, &["t_p", "t_d"]));
    }
}

fn cascade_pid(out: &mut String) {
    let Some(m) = models::find("cascade_pid", None) else { return };
    header(out, m);
    let p = m.info().default_params();
    let _ = writeln!(out, "  at Table 1, row 1 (k_p = 10, k_i = 300, k_d = 1953.8):");
    equilibrium_rows(out, m, &p);
    let pd = m.pd(&p);
    let a = m.jacobian_x(0.0, &m.equilibrium_point(&pd), &pd);
    let c = spectrum::char_poly(&a);
    let _ = writeln!(
        out,
        "  characteristic polynomial: {}",
        spectrum::format_quasi(&[spectrum::QuasiTerm { exponents: vec![], coeffs: c.clone() }], &[])
    );
    let ev = spectrum::eigenvalues(&a);
    for z in ev {
        row(out, "eigenvalue", &fmt_c(z), "");
    }
    let get = |n: &str| pd[m.info().param(n).expect("cascade_pid parameter")];
    let (k, r, mm, z0, g, kc1, kc2, kp) =
        (get("k"), get("R"), get("m"), get("z0"), get("g"), get("kc1"), get("kc2"), get("kp"));
    let kpp = kc1 * (kp - (r / kc1 + kc2) * (mm * g / k).sqrt()) / (2.0 * k);
    let rr = (r + kc1 * kc2) * z0 / (2.0 * k);
    let w2 = 2.0 * kpp * (g * k / mm).sqrt() / rr;
    row(out, "K_p of eq. (6)", &fmt_num(kpp), "");
    row(out, "omega^2 = 2 K_p sqrt(gk/m)/|RR| (9)", &fmt_num(w2), "1954.2 (= (2 pi 7.0356)^2)");
}

/// Half peak-to-peak amplitude and mean period of state `idx` over `[t0, t1]`
/// of a simulation from `x0`, or the failure that stopped it.
pub fn cycle(
    m: &'static dyn Model,
    p: &[f64],
    x0: &[f64],
    idx: usize,
    t0: f64,
    t1: f64,
) -> Result<(f64, f64), crate::dynamics::dde::SimError> {
    use crate::dynamics::dde::{Options, Simulator};
    let mut sim = Simulator::new(m, p, x0, 0.0, Options::default())?;
    sim.advance(t0)?;
    let dt = 1e-3;
    let mut samples = Vec::new();
    let n = ((t1 - t0) / dt).round() as usize;
    for k in 1..=n {
        sim.advance(t0 + k as f64 * dt)?;
        samples.push((sim.time(), sim.state()[idx]));
    }
    let mean = samples.iter().map(|s| s.1).sum::<f64>() / samples.len() as f64;
    let (lo, hi) = samples.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| (a.min(s.1), b.max(s.1)));
    let mut up = Vec::new();
    for w in samples.windows(2) {
        if w[0].1 < mean && w[1].1 >= mean {
            up.push(w[0].0 + (mean - w[0].1) / (w[1].1 - w[0].1) * dt);
        }
    }
    let period = if up.len() > 1 { (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64 } else { f64::NAN };
    Ok(((hi - lo) / 2.0, period))
}

fn harmonic_balance(out: &mut String) {
    let Some(m) = models::find("aero_lift", Some("paper")) else { return };
    let _ = writeln!(out, "\n== periodic response of aero_lift (Wu et al. 2021, incremental harmonic balance, Fig. 2 cases: k_p = 2000, k_d = 20, f = 10 Hz, H = 25 kN)");
    let omega = 2.0 * std::f64::consts::PI * 10.0;
    for tp in [0.001, 0.004, 0.007] {
        let p = params_with(m, &[("H", 25000.0), ("f", 10.0), ("t_p", tp)]);
        match crate::analysis::ihb::converged(m, &p, omega, 1e-8, 12) {
            Ok(r) => {
                let x0 = m.equilibrium_point(&m.pd(&p));
                let sim = cycle(m, &p, &x0, 0, 58.0, 60.0)
                    .map(|(a, _)| format!("{} m", fmt_num(a)))
                    .unwrap_or_else(|e| e.to_string());
                row(
                    out,
                    &format!("t_p = {tp} s: amplitude of s"),
                    &format!("IHB {} m ({} harmonics), simulation {sim}", fmt_num(r.amplitude[0]), r.harmonics),
                    "Fig. 2: IHB = Runge-Kutta",
                );
            }
            Err(e) => row(out, &format!("t_p = {tp} s"), &e.to_string(), ""),
        }
    }
}

fn simulations(out: &mut String) {
    let _ = writeln!(out, "\n== simulations (method of steps, Dormand-Prince 5(4), rtol 1e-6)");
    if let Some(m) = models::find("delayed_pd", Some("paper")) {
        let _ = writeln!(out, "  delayed_pd/paper from z_a = 1 mm (paper, Fig. 3: decay at tau = 0.045 s, bounded periodic motion at 0.05 s):");
        for tau in [0.045, 0.048, 0.05] {
            let p = params_with(m, &[("tau", tau)]);
            let x0 = [1e-3, 0.0, 0.0];
            match cycle(m, &p, &x0, 0, 19.0, 20.0) {
                Ok((a, _)) => {
                    row(out, &format!("tau = {tau} s: amplitude at 19-20 s"), &format!("{} m", fmt_num(a)), "")
                }
                Err(e) => row(out, &format!("tau = {tau} s"), &e.to_string(), ""),
            }
        }
    }
    if let Some(m) = models::find("beam_mode", None) {
        let _ = writeln!(out, "  beam_mode, k_d = 100, from delta = 8.1 mm (paper, Figs. 4-7: decay at 1650, cycles at 1700 and 1800, longer period at 1800):");
        for kp in [1650.0, 1700.0, 1800.0] {
            let p = params_with(m, &[("kp", kp), ("kd", 100.0)]);
            let mut x0 = m.equilibrium_point(&m.pd(&p));
            x0[2] = 0.0081;
            match cycle(m, &p, &x0, 2, 190.0, 200.0) {
                Ok((a, t)) => row(
                    out,
                    &format!("k_p = {kp}: delta amplitude, period"),
                    &format!("{} m, {} s", fmt_num(a), fmt_num(t)),
                    "",
                ),
                Err(e) => row(out, &format!("k_p = {kp}"), &e.to_string(), ""),
            }
        }
    }
}

fn hopf_rows(
    out: &mut String,
    h: &crate::analysis::hopf::HopfPoint,
    unit: &str,
    paper_crit: &str,
    paper_omega: &str,
    paper_dir: &str,
) {
    row(out, &format!("critical {} [{unit}]", h.param), &format!("{:.7}", h.critical), paper_crit);
    row(out, "omega [rad/s]", &format!("{:.6}", h.omega), paper_omega);
    row(out, &format!("d lambda / d {}", h.param), &fmt_c(h.dlambda), "");
    row(out, "c1 (|q| = 1), l1 = Re c1 / omega", &format!("{}, {:.4e}", fmt_c(h.c1), h.l1), "");
    row(
        out,
        "direction",
        &format!("{} (cycle {})", h.direction.name(), if h.above { "above" } else { "below" }),
        paper_dir,
    );
}

fn hopf_section(out: &mut String) {
    use crate::analysis::hopf::Tracker;
    let _ = writeln!(out, "\n== Hopf points (collocation + Newton, normal form through the characteristic matrix)");
    for (variant, dir) in [("paper", "supercritical (Delta = -14980.3 < 0)"), ("physical", "")] {
        let Some(m) = models::find("delayed_pd", Some(variant)) else { continue };
        let _ = writeln!(out, "  delayed_pd/{variant}, delay tau:");
        match Tracker::new(m, &m.info().default_params(), "tau").and_then(|t| t.crossings(0.001, 1.0, 100)) {
            Ok(hs) => {
                let h = &hs[0];
                let paper = variant == "paper";
                hopf_rows(out, h, "s", if paper { "0.0472784" } else { "" }, if paper { "20.3126" } else { "" }, dir);
                let seq: Vec<String> = hs.iter().map(|h| format!("{:.6}", h.critical)).collect();
                row(out, "tau_n in (0, 1] s (eq. 14)", &seq.join(", "), "");
                let amp: Vec<String> = m
                    .info()
                    .states
                    .iter()
                    .zip(&h.amplitude)
                    .map(|(s, a)| format!("{} {} {}", s.name, fmt_num(*a), s.unit))
                    .collect();
                row(out, "amplitude / sqrt(tau - tau_c)", &amp.join(", "), "");
                if paper {
                    // the paper's normalisation: q = v/2, v = [1, i beta, -beta^2] (eq. 25)
                    let s = 0.5 / h.q[0].norm();
                    row(
                        out,
                        "Re c1 for q = [1, i beta, -beta^2]/2",
                        &fmt_num(h.c1.re * s * s),
                        "Delta = -14980.3 (eq. 39)",
                    );
                }
            }
            Err(e) => row(out, "Hopf in tau", &e.to_string(), ""),
        }
    }
    if let Some(m) = models::find("beam_mode", None) {
        let _ = writeln!(out, "  beam_mode, k_d = 100, gain k_p:");
        let p = params_with(m, &[("kd", 100.0)]);
        if let Ok(h) = Tracker::new(m, &p, "kp").and_then(|t| t.crossings(1500.0, 1900.0, 20)).map(|mut v| v.remove(0))
        {
            hopf_rows(out, &h, "V/m", "1690.681", "20.044", "supercritical (mu2 > 0, beta2 < 0)");
            row(out, "d lambda / d k_p (paper's UBV)", &fmt_c(h.dlambda), "0.0049 + 0.0006i");
            let hs = crate::analysis::hassard::hassard(m, &h.params, &h.equilibrium, h.omega, h.dlambda);
            row(out, "Hassard basis P (eqs. 24-25): g20", &fmt_c(hs.g20), "0.696 - 0.0417i (Table 3)");
            row(out, "g11", &fmt_c(hs.g11), "0.655");
            row(out, "g02", &fmt_c(hs.g02), "0.613 + 0.0417i");
            row(out, "g21", &fmt_c(hs.g21), "-0.151 + 0.0089i");
            row(out, "C1(0)", &fmt_c(hs.c1), "-0.076 - 0.0227i");
            row(out, "mu2 = -Re C1 / alpha'", &fmt_num(hs.mu2), "15.510");
            row(out, "beta2 = 2 Re C1", &fmt_num(hs.beta2), "-0.152");
            row(out, "tau2", &fmt_num(hs.tau2), "6.682e-4");
            let amp = h.amplitude[2] * (1700.0 - h.critical).sqrt();
            row(out, "predicted delta amplitude, k_p = 1700", &format!("{} m", fmt_num(amp)), "");
        }
    }
    if let Some(m) = models::find("aero_lift", Some("paper")) {
        let _ = writeln!(out, "  aero_lift/paper, position delay t_p, equilibrium alone (H = 0; Table 2 is for the forced response, f = 10 and 20 Hz):");
        for (cl, paper) in [(1.2, "0.01195 s"), (0.0, "0.01230 s"), (-1.2, "0.01225 s")] {
            let p = params_with(m, &[("C_L", cl)]);
            let ours = match Tracker::new(m, &p, "t_p").and_then(|t| t.crossings(0.0005, 0.05, 60)) {
                Ok(hs) => {
                    format!("{:.6} s, omega {:.3} rad/s, {}", hs[0].critical, hs[0].omega, hs[0].direction.name())
                }
                Err(e) => match e {
                    crate::analysis::hopf::HopfError::NoCrossing { .. } => {
                        "none: statically unstable (I0 > k_p delta0)".to_string()
                    }
                    e => e.to_string(),
                },
            };
            row(out, &format!("C_L = {cl:+.1}: critical t_p"), &ours, paper);
        }
    }
    if let Some(m) = models::find("cascade_pid", None) {
        let _ = writeln!(out, "  cascade_pid, Table 1 rows (Hopf in k_d sought in [1, 5000] V s/m):");
        let table = [
            (10.0, 300.0, "1953.8", "7.0356"),
            (110.0, 600.0, "1875.7", "6.8935"),
            (210.0, 900.0, "1797.6", "6.7483"),
            (310.0, 1200.0, "1719.5", "6.6"),
            (410.0, 1500.0, "1641.4", "6.4482"),
            (510.0, 1800.0, "1563.3", "6.2928"),
            (610.0, 2100.0, "1485.2", "6.1335"),
            (710.0, 2400.0, "1407.1", "5.9699"),
            (810.0, 2700.0, "1329.1", "5.8017"),
            (910.0, 3000.0, "1251", "5.6285"),
        ];
        for (kp, ki, kd, f) in table {
            let p = params_with(m, &[("kp", kp), ("ki", ki)]);
            let ours = match Tracker::new(m, &p, "kd").and_then(|t| t.crossings(1.0, 5000.0, 40)) {
                Ok(hs) => format!(
                    "k_d = {:.2}, f = {:.4} Hz, {}",
                    hs[0].critical,
                    hs[0].omega / (2.0 * std::f64::consts::PI),
                    hs[0].direction.name()
                ),
                Err(_) => "no Hopf (K_p < 0, a3 < 0)".to_string(),
            };
            row(out, &format!("k_p = {kp}, k_i = {ki}"), &ours, &format!("k_d = {kd}, f = {f} Hz, unstable cycle"));
        }
        for kp in [1500.0, 2000.0, 3000.0] {
            let p = params_with(m, &[("kp", kp)]);
            if let Ok(hs) = Tracker::new(m, &p, "kd").and_then(|t| t.crossings(1.0, 2000.0, 40)) {
                let h = &hs[0];
                row(
                    out,
                    &format!("k_p = {kp}, k_i = 300 (above 1380.5)"),
                    &format!(
                        "k_d = {:.3}, f = {:.4} Hz, {}",
                        h.critical,
                        h.omega / (2.0 * std::f64::consts::PI),
                        h.direction.name()
                    ),
                    "",
                );
            }
        }
    }
}

/// The whole report.
pub fn report() -> String {
    let mut out = String::from("Reproduction report: numbers computed from the generated models beside the papers'.\n");
    delayed_pd(&mut out, "paper");
    delayed_pd(&mut out, "physical");
    beam_mode(&mut out);
    aero_lift(&mut out);
    cascade_pid(&mut out);
    hopf_section(&mut out);
    harmonic_balance(&mut out);
    wu2021::table2(&mut out);
    simulations(&mut out);
    out
}

/// Writes the stability charts (CSV and SVG) into `dir`; returns a summary.
pub fn figures(dir: &std::path::Path) -> Result<String, crate::report::charts::ChartError> {
    use crate::report::charts::*;
    let mut out = String::new();
    let _ = writeln!(out, "\n== stability charts (rayon), written to {}", dir.display());
    if let Some(m) = models::find("delayed_pd", Some("paper")) {
        let base = m.info().default_params();
        for (gain, lo, hi, unit, file) in [
            ("kp", 1200.0, 4000.0, "V/m", "wang2007_fig2a_tau_c_vs_kp"),
            ("kd", 100.0, 400.0, "V s/m", "wang2007_fig2b_tau_c_vs_kd"),
            ("ka", 2.0, 30.0, "V s2/m", "wang2007_fig2c_tau_c_vs_ka"),
        ] {
            let curve = critical_delay_curve(m, &base, gain, &linspace(lo, hi, 41), "tau", 0.3)?;
            let series = vec![(format!("tau_c({gain})"), curve.clone())];
            curves_csv(&dir.join(format!("{file}.csv")), gain, "tau_c [s]", &series)?;
            curves_svg(
                &dir.join(format!("{file}.svg")),
                &format!("Wang et al. 2007, Fig. 2: critical delay against {gain}"),
                &format!("{gain} [{unit}]"),
                "tau_c [s]",
                &series,
            )?;
            let ends: Vec<String> = [curve.first(), curve.last()]
                .iter()
                .flatten()
                .map(|(g, t)| format!("{gain} = {g}: {}", t.map(|v| format!("{v:.6} s")).unwrap_or("none".into())))
                .collect();
            row(
                &mut out,
                &format!("tau_c against {gain}"),
                &ends.join("; "),
                if gain == "kp" { "increases with k_p" } else { "decreases" },
            );
        }
    }
    if let Some(m) = models::find("beam_mode", None) {
        let base = m.info().default_params();
        let (xs, ys) = (linspace(1300.0, 2500.0, 100), linspace(0.0, 400.0, 100));
        let grid = stability_region(m, &base, "kp", &xs, "kd", &ys)?;
        region_files(
            &dir.join("hu2020_fig2_stable_region.csv"),
            &dir.join("hu2020_fig2_stable_region.svg"),
            "Hu et al. 2020, Fig. 2: stable (shaded) in the (k_p, k_d) plane",
            ("k_p [V/m]", &xs),
            ("k_d [V s/m]", &ys),
            &grid,
        )?;
        let stable = grid.iter().flatten().filter(|&&b| b).count();
        row(
            &mut out,
            "stable cells of 100 x 100",
            &format!("{stable}"),
            "below the Hopf boundary, k_p > 1451.8 (a5 > 0)",
        );
    }
    out.push_str(&wu2021::figures(dir)?);
    Ok(out)
}
