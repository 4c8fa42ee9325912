//! Wu, Zeng, Gao (IJSSD 2021): Table 2 and Figs. 3-11 from the
//! generated `aero_lift/paper` model. Every response is found by harmonic
//! balance and judged by its Floquet multipliers (Chebyshev collocation);
//! every critical delay is the Floquet crossing of the forced response.
//! The paper's case throughout: k_p = 2000 A/m, k_d = 20 A s/m,
//! H = 25 kN, f = 10 Hz unless a figure varies them; v = 600 km/h (not
//! printed in the paper, see `models/aero_lift.toml`).

use std::path::Path;

use rayon::prelude::*;

use super::{header, params_with, Report};
use crate::analysis::critical::{critical_delay, richardson, stability, Search};
use crate::analysis::floquet::Discretisation;
use crate::analysis::hopf::Tracker;
use crate::analysis::orbit::simulated_cycle;
use crate::analysis::region::linspace;
use crate::analysis::spectrum::{self, fmt_num};
use crate::dynamics::model::Model;
use crate::dynamics::models;
use crate::report::charts::{branches_csv, branches_svg, Branch, ChartError};

const CHEB: Discretisation = Discretisation::Chebyshev { nodes: 12 };
const LIFT: [f64; 3] = [1.2, 0.0, -1.2];

fn base(m: &dyn Model, set: &[(&str, f64)]) -> Vec<f64> {
    let mut s = vec![("H", 25000.0), ("kp", 2000.0), ("kd", 20.0), ("f", 10.0), ("t_p", 0.0), ("t_d", 0.0)];
    s.extend_from_slice(set);
    params_with(m, &s)
}

fn index(m: &dyn Model, name: &str) -> usize {
    m.info().param(name).expect("aero_lift has the parameters of Wu et al. 2021")
}

/// Half peak-to-peak amplitude of s (m) and stability of the response at `p`.
fn response(m: &dyn Model, p: &[f64]) -> (Option<f64>, bool) {
    match stability(m, p, index(m, "f"), CHEB) {
        Ok(s) => (Some(s.response.amplitude[0]), s.stable()),
        Err(_) => (None, false),
    }
}

fn critical(m: &dyn Model, p: &[f64], delay: &str, hi: f64) -> Option<f64> {
    let s =
        Search { forcing: index(m, "f"), delay: index(m, delay), range: (1e-4, hi), samples: 24, tol: 1e-8, d: CHEB };
    critical_delay(m, p, &s).ok().flatten().map(|c| c.delay)
}

/// The model's static terms and characteristic quasi-polynomial for three lift coefficients.
pub fn model(out: &mut Report) {
    let Some(m) = models::find("aero_lift", Some("paper")) else { return };
    header(out, m);
    for cl in [1.2, 0.0, -1.2] {
        let p = params_with(m, &[("C_L", cl)]);
        let pd = m.pd(&p);
        let info = m.info();
        let d = |n: &str| pd[info.derived(n).expect("aero_lift derived")];
        out.row(&format!("C_L = {cl:+.1}: F_L0 [N]"), &fmt_num(d("F_L0")), "");
        out.row(&format!("C_L = {cl:+.1}: I0 [A]"), &fmt_num(d("I0")), "");
        match crate::dynamics::equilibrium::linearization_at(m, &p) {
            Ok(l) => out.line(format!(
                "    characteristic quasi-polynomial: {}",
                spectrum::format_quasi(&spectrum::quasi_polynomial(&l), &["t_p", "t_d"])
            )),
            Err(e) => out.line(format!("    {e}")),
        }
    }
}

/// The equilibrium's critical t_p (H = 0) beside Table 2.
pub fn hopf(out: &mut Report) {
    if let Some(m) = models::find("aero_lift", Some("paper")) {
        out.line("  aero_lift/paper, position delay t_p, equilibrium alone (H = 0; Table 2 is for the forced response, f = 10 and 20 Hz):");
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
            out.row(&format!("C_L = {cl:+.1}: critical t_p"), &ours, paper);
        }
    }
}

/// Fig. 2's cases: harmonic balance against simulation.
pub fn harmonic_balance(out: &mut Report) {
    let Some(m) = models::find("aero_lift", Some("paper")) else { return };
    out.heading("periodic response of aero_lift (Wu et al. 2021, incremental harmonic balance, Fig. 2 cases: k_p = 2000, k_d = 20, f = 10 Hz, H = 25 kN)");
    let omega = 2.0 * std::f64::consts::PI * 10.0;
    for tp in [0.001, 0.004, 0.007] {
        let p = params_with(m, &[("H", 25000.0), ("f", 10.0), ("t_p", tp)]);
        match crate::analysis::harmonic::converged(m, &p, omega, 1e-8, 12) {
            Ok(r) => {
                let sim = super::at_rest(m, &p)
                    .map_err(|e| e.to_string())
                    .and_then(|x0| simulated_cycle(m, &p, &x0, 0, 58.0, 60.0).map_err(|e| e.to_string()))
                    .map(|(a, _)| format!("{} m", fmt_num(a)))
                    .unwrap_or_else(|e| e);
                out.row(
                    &format!("t_p = {tp} s: amplitude of s"),
                    &format!("IHB {} m ({} harmonics), simulation {sim}", fmt_num(r.amplitude[0]), r.harmonics),
                    "Fig. 2: IHB = Runge-Kutta",
                );
            }
            Err(e) => out.row(&format!("t_p = {tp} s"), &e.to_string(), ""),
        }
    }
}

/// Table 2: the critical t_p for C_L = 1.2, 0, -1.2 at f = 10 and 20 Hz.
pub fn table2(out: &mut Report) {
    let Some(m) = crate::dynamics::models::find("aero_lift", Some("paper")) else { return };
    out.heading("Table 2 of Wu et al. 2021 (aero_lift): critical t_p of the forced response (H = 25 kN, k_p = 2000, k_d = 20; Floquet, Chebyshev 12 nodes; check: finite differences N = 50, 100 extrapolated)");
    let paper = [[0.01195, 0.01195], [0.01230, 0.0123], [0.01225, 0.01225]];
    // (index into C_L = 0, -1.2; critical t_p of the forced response)
    let mut forced: Vec<(usize, f64)> = Vec::new();
    for (i, cl) in LIFT.iter().enumerate() {
        for (j, f) in [10.0, 20.0].iter().enumerate() {
            let p = base(m, &[("C_L", *cl), ("f", *f)]);
            let (fi, ti) = (index(m, "f"), index(m, "t_p"));
            let search = |range, samples, d| Search { forcing: fi, delay: ti, range, samples, tol: 1e-10, d };
            let ours = match critical_delay(m, &p, &search((1e-3, 0.03), 29, CHEB)) {
                Ok(Some(c)) => {
                    let fd = |n| {
                        let d = Discretisation::FiniteDifference { stages: n };
                        critical_delay(m, &p, &search((0.98 * c.delay, 1.02 * c.delay), 1, d))
                            .ok()
                            .flatten()
                            .map(|c| c.delay)
                    };
                    let check = match (fd(50), fd(100)) {
                        (Some(a), Some(b)) => format!("{:.6}", richardson(a, b)),
                        _ => "-".into(),
                    };
                    let rel = (c.delay - paper[i][j]) / paper[i][j];
                    if i > 0 {
                        forced.push((i - 1, c.delay));
                    }
                    format!("{:.6} s (FD {check}; {:+.1} %)", c.delay, 100.0 * rel)
                }
                Ok(None) => "none: unstable at every t_p (I0 > k_p delta0)".into(),
                Err(e) => e.to_string(),
            };
            out.row(&format!("C_L = {cl:+.1}, f = {f} Hz"), &ours, &format!("{} s", paper[i][j]));
        }
    }
    // the equilibrium alone (spectral method) at C_L = 0 and -1.2, against the forced values above
    let eq: Vec<Option<f64>> = [0.0, -1.2]
        .iter()
        .map(|&cl| {
            Tracker::new(m, &params_with(m, &[("C_L", cl)]), "t_p")
                .and_then(|t| t.crossings(0.0005, 0.05, 60))
                .ok()
                .map(|hs| hs[0].critical)
        })
        .collect();
    let moved = forced.iter().filter_map(|&(k, v)| eq[k].map(|e| ((v - e) / e).abs())).fold(0.0, f64::max);
    let p0 = base(m, &[("C_L", 0.0)]);
    let pd = m.pd(&p0);
    let (kp, kd) = (p0[index(m, "kp")], p0[index(m, "kd")]);
    let k1 = kp - pd[m.info().derived("I0").expect("aero_lift derives I0")] / p0[index(m, "delta0")];
    let ms = |v: Option<f64>| v.map_or("none".to_string(), |v| format!("{:.4}", 1e3 * v));
    out.line(format!(
        "  The forced response moves the equilibrium's critical t_p ({} / {} ms for C_L = 0 / -1.2, spectral method) by at most {:.2e}: \
         the paper's 'no effect of f' holds. The gap to the paper is in the equilibrium itself: its static stiffness k1 = \
         k_p - I0/delta0 = {} A/m at C_L = 0 (I0 from F0 = m g + F_L0, sec. 2) is nearly zero against k_p = {kp}, so the delay \
         only has to cancel the damping, k_p s(t - t_p) ~ k_p s - k_p t_p s': t_p,c ~ k_d/k_p = {:.1} ms (Fig. 6 below: it grows \
         with k_d). At C_L = 0 neither v nor the sign of the lift enters, so {:.1} ms cannot come from them; it would take k_d ~ {:.1}. \
         C_L = +1.2 at 600 km/h makes k1 negative (statically unstable). Not tuned (see the model file).",
        ms(eq[0]),
        ms(eq[1]),
        moved,
        fmt_num(k1),
        1e3 * kd / kp,
        1e3 * paper[1][0],
        paper[1][0] * kp,
    ));
}

/// Figs. 3-11 as CSV and SVG in `dir`; returns a summary.
pub fn figures(out: &mut Report, dir: &Path) -> Result<(), ChartError> {
    let Some(m) = crate::dynamics::models::find("aero_lift", Some("paper")) else { return Ok(()) };
    out.heading("Wu et al. 2021 Figs. 3-11".to_string());
    out.note(format!("written to {}", dir.display()));
    let freqs = [5.0, 10.0, 15.0, 20.0, 25.0];
    let panels = ["a", "b", "c"];
    let mm = |b: Branch| -> Branch { b.into_iter().map(|(x, y, s)| (x, y.map(|v| v * 1e3), s)).collect() };
    // Figs. 3 and 7: amplitude against one delay, one panel per lift coefficient
    for (fig, delay, hi) in [(3, "t_p", 0.05), (7, "t_d", 0.1)] {
        eprintln!("wu2021: Fig. {fig} (amplitude against {delay}) ...");
        for (k, cl) in LIFT.iter().enumerate() {
            let xs = linspace(0.0, hi, 51);
            let series: Vec<(String, Branch)> = freqs
                .par_iter()
                .map(|&f| {
                    let b: Branch = xs
                        .iter()
                        .map(|&x| {
                            let (y, s) = response(m, &base(m, &[("C_L", *cl), ("f", f), (delay, x)]));
                            (x, y, s)
                        })
                        .collect();
                    (format!("f = {f} Hz"), mm(b))
                })
                .collect();
            let name = format!("wu2021_fig{fig}{}_amplitude_vs_{delay}", panels[k]);
            branches_csv(&dir.join(format!("{name}.csv")), &format!("{delay} [s]"), "amplitude [mm]", &series)?;
            branches_svg(
                &dir.join(format!("{name}.svg")),
                &format!("Wu et al. 2021, Fig. {fig}{}: amplitude of s against {delay}, C_L = {cl}", panels[k]),
                &format!("{delay} [s]"),
                "amplitude [mm]",
                &series,
            )?;
            let at10 = &series[1].1;
            let first_unstable = at10.iter().find(|p| !p.2).map(|p| format!("{:.3} s", p.0)).unwrap_or("none".into());
            out.row(
                &format!("Fig. {fig}{} (C_L = {cl:+.1}), f = 10 Hz", panels[k]),
                &format!(
                    "{delay} = 0: {}, first unstable {delay}: {first_unstable}",
                    at10[0].1.map_or("-".into(), |v| format!("{v:.4} mm"))
                ),
                "",
            );
        }
    }
    // Figs. 4 and 8: amplitude-frequency curves at three delays, arc-length continuation
    for (fig, delay, values) in [(4, "t_p", [0.002, 0.005, 0.01]), (8, "t_d", [0.002, 0.01, 0.08])] {
        eprintln!("wu2021: Fig. {fig} (amplitude-frequency curves at three {delay}) ...");
        for (k, &d) in values.iter().enumerate() {
            let series: Vec<(String, Branch)> = LIFT
                .par_iter()
                .map(|&cl| {
                    let p = base(m, &[("C_L", cl), (delay, d)]);
                    let fi = index(m, "f");
                    let b: Branch = match crate::analysis::harmonic::trace_converged(
                        m,
                        &p,
                        fi,
                        30.0,
                        5.0,
                        1e-4,
                        16,
                        crate::analysis::harmonic::TraceOptions {
                            harmonics: 6,
                            max_points: 1000,
                            ..Default::default()
                        },
                    ) {
                        // from the small responses at 30 Hz down to 5 Hz, kept within the range
                        Ok(tr) => tr
                            .iter()
                            .filter(|s| (5.0..=30.0).contains(&s.frequency))
                            .map(|s| {
                                let mut q = p.clone();
                                q[fi] = s.frequency;
                                let st = crate::analysis::floquet::PeriodicSystem::of(m, &q, &s.response)
                                    .multipliers(CHEB)
                                    .map(|mu| mu.spectral_radius() < 1.0)
                                    .unwrap_or(false);
                                (s.frequency, Some(s.response.amplitude[0] * 1e3), st)
                            })
                            .collect(),
                        Err(_) => Vec::new(),
                    };
                    (format!("C_L = {cl}"), b)
                })
                .collect();
            let name = format!("wu2021_fig{fig}{}_amplitude_vs_f_{delay}_{}ms", panels[k], d * 1e3);
            if series.iter().all(|s| s.1.is_empty()) {
                out.row(&format!("Fig. {fig}{} ({delay} = {d} s)", panels[k]), "no response found", "");
                continue;
            }
            branches_csv(&dir.join(format!("{name}.csv")), "f [Hz]", "amplitude [mm]", &series)?;
            branches_svg(
                &dir.join(format!("{name}.svg")),
                &format!("Wu et al. 2021, Fig. {fig}{}: amplitude-frequency, {delay} = {d} s", panels[k]),
                "f [Hz]",
                "amplitude [mm]",
                &series,
            )?;
            let c0 = &series[1].1;
            if c0.is_empty() {
                out.row(
                    &format!("Fig. {fig}{} ({delay} = {d} s), C_L = 0", panels[k]),
                    "the continuation found no response from 5 Hz",
                    "",
                );
                continue;
            }
            let peak =
                c0.iter().filter_map(|p| p.1.map(|y| (p.0, y))).fold((0.0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
            let stable = c0.iter().all(|p| p.2);
            out.row(
                &format!("Fig. {fig}{} ({delay} = {d} s), C_L = 0", panels[k]),
                &format!(
                    "largest {:.4} mm at {:.2} Hz, {}",
                    peak.1,
                    peak.0,
                    if stable { "stable" } else { "partly unstable" }
                ),
                if fig == 4 { "peak near 15 Hz" } else { "peak near 10 Hz" },
            );
        }
    }
    // Figs. 5, 6, 9, 10: critical delay against a gain
    for (fig, delay, gain, lo, hi, hi_delay) in [
        (5, "t_p", "kp", 1500.0, 4000.0, 0.03),
        (6, "t_p", "kd", 5.0, 60.0, 0.03),
        (9, "t_d", "kp", 1500.0, 4000.0, 0.15),
        (10, "t_d", "kd", 5.0, 60.0, 0.15),
    ] {
        eprintln!("wu2021: Fig. {fig} (critical {delay} against {gain}) ...");
        let xs = linspace(lo, hi, 21);
        let series: Vec<(String, Branch)> = LIFT
            .iter()
            .map(|&cl| {
                let b: Branch = xs
                    .par_iter()
                    .map(|&g| {
                        let p = base(m, &[("C_L", cl), (gain, g)]);
                        let c = critical(m, &p, delay, hi_delay);
                        (g, c, true)
                    })
                    .collect();
                (format!("C_L = {cl}"), b)
            })
            .collect();
        let name = format!("wu2021_fig{fig}_critical_{delay}_vs_{gain}");
        let unit = if gain == "kp" { "A/m" } else { "A s/m" };
        branches_csv(
            &dir.join(format!("{name}.csv")),
            &format!("{gain} [{unit}]"),
            &format!("critical {delay} [s]"),
            &series,
        )?;
        branches_svg(
            &dir.join(format!("{name}.svg")),
            &format!("Wu et al. 2021, Fig. {fig}: critical {delay} against {gain}"),
            &format!("{gain} [{unit}]"),
            &format!("critical {delay} [s]"),
            &series,
        )?;
        let c0: Vec<(f64, f64)> = series[1].1.iter().filter_map(|p| p.1.map(|y| (p.0, y))).collect();
        let trend = match (c0.first(), c0.last()) {
            (Some(a), Some(b)) => format!("{gain} = {}: {:.5} s -> {gain} = {}: {:.5} s", a.0, a.1, b.0, b.1),
            _ => "none".into(),
        };
        let paper = match fig {
            5 => "decreases with k_p",
            6 => "increases with k_d",
            _ => "decreases",
        };
        out.row(&format!("Fig. {fig}: C_L = 0"), &trend, paper);
    }
    // Fig. 11: the (t_p, t_d) stability boundary
    eprintln!("wu2021: Fig. 11 (stability boundary in (t_p, t_d)) ...");
    let tds = linspace(0.0, 0.06, 25);
    let series: Vec<(String, Branch)> = LIFT
        .iter()
        .map(|&cl| {
            let b: Branch = tds
                .par_iter()
                .map(|&td| {
                    let p = base(m, &[("C_L", cl), ("t_d", td)]);
                    (td, critical(m, &p, "t_p", 0.03), true)
                })
                .collect();
            (format!("C_L = {cl}"), b)
        })
        .collect();
    // plotted with t_p across, t_d up: stable below-left
    let swapped: Vec<(String, Branch)> = series
        .iter()
        .map(|(n, b)| (n.clone(), b.iter().filter_map(|&(td, tp, s)| tp.map(|tp| (tp, Some(td), s))).collect()))
        .collect();
    branches_csv(&dir.join("wu2021_fig11_boundary_tp_td.csv"), "critical t_p [s]", "t_d [s]", &swapped)?;
    branches_svg(
        &dir.join("wu2021_fig11_boundary_tp_td.svg"),
        "Wu et al. 2021, Fig. 11: stability boundary (stable below-left)",
        "t_p [s]",
        "t_d [s]",
        &swapped,
    )?;
    let c0 = &series[1].1;
    out.row(
        "Fig. 11: C_L = 0 critical t_p",
        &format!(
            "t_d = 0: {}, t_d = 0.06 s: {}",
            c0[0].1.map_or("-".into(), |v| format!("{v:.5} s")),
            c0.last().and_then(|p| p.1).map_or("none".into(), |v| format!("{v:.5} s"))
        ),
        "boundary falls as t_d grows",
    );
    Ok(())
}
