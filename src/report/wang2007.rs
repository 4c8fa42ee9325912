//! Wang, Li, Zhang, "Stability and Hopf bifurcation of the maglev system with
//! delayed speed feedback control", Acta Automatica Sinica 33(8), 2007: the
//! `delayed_pd` model's coefficients (eq. 8), crossing (eqs. 12, 14), Hopf
//! points in the delay, simulations (sec. 5) and Fig. 2.

use std::path::Path;

use crate::analysis::hopf::Tracker;
use crate::analysis::hopf_curve;
use crate::analysis::orbit::simulated_cycle;
use crate::analysis::region::Curve;
use crate::analysis::region::{critical_delay_curve, linspace};
use crate::analysis::spectrum::{self, fmt_num};
use crate::api::AnalysisError;
use crate::dynamics::models;
use crate::report::charts::{curves_csv, curves_svg, ChartError};

use super::{equilibrium_rows, header, hopf_rows, params_with, Report};

/// The model's linearisation beside eq. (8) and the crossing of eqs. (12), (14).
pub fn model(out: &mut Report, variant: &str) {
    let Some(m) = models::find("delayed_pd", Some(variant)) else { return };
    header(out, m);
    let p = m.info().default_params();
    equilibrium_rows(out, m, &p);
    let pd = m.pd(&p);
    let get = |n: &str| pd[m.info().param(n).expect("delayed_pd parameter")];
    let d = |n: &str| pd[m.info().derived(n).expect("delayed_pd derived")];
    let (a2, a3, ze, g, kp, kd, ka) = (d("A2"), d("A3"), get("ze"), get("g"), get("kp"), get("kd"), get("ka"));
    let q = match crate::dynamics::equilibrium::linearization_at(m, &p) {
        Ok(l) => spectrum::quasi_polynomial(&l),
        Err(e) => return out.line(format!("  {e}")),
    };
    out.line(format!(
        "  characteristic quasi-polynomial (from the generated Jacobians):\n    {}",
        spectrum::format_quasi(&q, &["τ"])
    ));
    let term = |e: u32, i: usize| {
        q.iter().find(|t| t.exponents == vec![e]).map(|t| t.coeffs.get(i).copied().unwrap_or(0.0)).unwrap_or(0.0)
    };
    let (a1, b1, c1) = (term(0, 2), term(0, 0), term(1, 1));
    let paper_a1 = a2 * ze + ka * g.sqrt() * a3;
    out.row("a1 (eq. 8)", &fmt_num(a1), &format!("{} = A2 ze + ka sqrt(g) A3", fmt_num(paper_a1)));
    out.row("b1 (eq. 8)", &fmt_num(b1), &format!("{} = sqrt(g) A3 kp - A2 g", fmt_num(g.sqrt() * a3 * kp - a2 * g)));
    out.row("c1 (eq. 8)", &fmt_num(c1), &format!("{} = kd sqrt(g) A3", fmt_num(kd * g.sqrt() * a3)));
    let crossings = spectrum::third_order_crossings(a1, b1, c1);
    match crossings.first() {
        Some((beta, tau)) => {
            out.row("beta_0 [rad/s] (eqs. 12, 14)", &fmt_num(*beta), if variant == "paper" { "20.3126" } else { "" });
            out.row("tau_0 [s] (eq. 14, n = 0)", &fmt_num(*tau), if variant == "paper" { "0.0472784" } else { "" });
        }
        None => out.row("beta_0 (eq. 12)", "no positive root", ""),
    }
    if variant == "paper" {
        out.line(
            "  The extraction prints S = 0.0047 m2; only S = 0.047 m2 (with g = 9.8) gives beta_0 and tau_0 above. Eq. (5) \
             with the printed feedback voltage has no equilibrium at the origin (its constant A2 z_e g is dropped on the \
             way to eq. (6)): this variant drops it; the `physical` variant keeps the bias voltage v0 = r i0 inside the \
             square-root term."
                .to_string(),
        );
    }
}

/// Hopf points in the delay tau, with the normal form in the paper's normalisation (eq. 39).
pub fn hopf(out: &mut Report) {
    for (variant, dir) in [("paper", "supercritical (Delta = -14980.3 < 0)"), ("physical", "")] {
        let Some(m) = models::find("delayed_pd", Some(variant)) else { continue };
        out.line(format!("  delayed_pd/{variant}, delay tau:"));
        match Tracker::new(m, &m.info().default_params(), "tau").and_then(|t| t.crossings(0.001, 1.0, 100)) {
            Ok(hs) => {
                let h = &hs[0];
                let paper = variant == "paper";
                hopf_rows(out, h, "s", if paper { "0.0472784" } else { "" }, if paper { "20.3126" } else { "" }, dir);
                let seq: Vec<String> = hs.iter().map(|h| format!("{:.6}", h.critical)).collect();
                out.row("tau_n in (0, 1] s (eq. 14)", &seq.join(", "), "");
                let amp: Vec<String> = m
                    .info()
                    .states
                    .iter()
                    .zip(&h.amplitude)
                    .map(|(s, a)| format!("{} {} {}", s.name, fmt_num(*a), s.unit))
                    .collect();
                out.row("amplitude / sqrt(tau - tau_c)", &amp.join(", "), "");
                if paper {
                    // the paper's normalisation: q = v/2, v = [1, i beta, -beta^2] (eq. 25)
                    let s = 0.5 / h.q[0].norm();
                    out.row(
                        "Re c1 for q = [1, i beta, -beta^2]/2",
                        &fmt_num(h.c1.re * s * s),
                        "Delta = -14980.3 (eq. 39)",
                    );
                }
            }
            Err(e) => out.row("Hopf in tau", &e.to_string(), ""),
        }
    }
}

/// Simulations from a 1 mm disturbance (sec. 5, Fig. 3).
pub fn simulations(out: &mut Report) {
    if let Some(m) = models::find("delayed_pd", Some("paper")) {
        out.line("  delayed_pd/paper from z_a = 1 mm (paper, Fig. 3: decay at tau = 0.045 s, bounded periodic motion at 0.05 s):");
        for tau in [0.045, 0.048, 0.05] {
            let p = params_with(m, &[("tau", tau)]);
            let x0 = [1e-3, 0.0, 0.0];
            match simulated_cycle(m, &p, &x0, 0, 19.0, 20.0) {
                Ok((a, _)) => {
                    out.row(&format!("tau = {tau} s: amplitude at 19-20 s"), &format!("{} m", fmt_num(a)), "")
                }
                Err(e) => out.row(&format!("tau = {tau} s"), &e.to_string(), ""),
            }
        }
    }
}

/// Fig. 2: the critical delay against k_p, k_d and k_a.
pub fn figures(out: &mut Report, dir: &Path) -> Result<(), ChartError> {
    if let Some(m) = models::find("delayed_pd", Some("paper")) {
        let base = m.info().default_params();
        for (gain, lo, hi, unit, file) in [
            ("kp", 1200.0, 4000.0, "V/m", "wang2007_fig2a_tau_c_vs_kp"),
            ("kd", 100.0, 400.0, "V s/m", "wang2007_fig2b_tau_c_vs_kd"),
            ("ka", 2.0, 30.0, "V s2/m", "wang2007_fig2c_tau_c_vs_ka"),
        ] {
            let curve = critical_delay_curve(m, &base, gain, &linspace(lo, hi, 41), "tau", 0.3)?;
            // the same boundary by continuation of the Hopf point in tau at the default gain
            let gi = m.info().param(gain)?;
            let h =
                Tracker::new(m, &base, "tau").and_then(|t| t.crossings(1e-3, 0.3, 40)).map_err(AnalysisError::from)?;
            let hc = hopf_curve::from_hopf(m, &h[0], gi, &hopf_curve::Options::new((1e-3, 0.3)))
                .map_err(AnalysisError::from)?;
            let on_curve: Curve =
                hc.points.iter().filter(|q| (lo..=hi).contains(&q.p2)).map(|q| (q.p2, Some(q.p1))).collect();
            // the scans against the curve, at the scanned gains
            let worst = curve
                .iter()
                .filter_map(|&(g, t)| Some((hc.p1_where(g, t?)? - t?).abs()))
                .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.max(d))));
            out.row(
                &format!("tau_c against {gain}: Hopf curve by continuation"),
                &format!(
                    "{} points; largest difference from the 41 scans {}",
                    on_curve.len(),
                    worst.map_or("-".into(), |d| format!("{d:.1e} s"))
                ),
                "",
            );
            let series =
                vec![(format!("tau_c({gain}), 41 scans"), curve.clone()), ("Hopf curve".to_string(), on_curve)];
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
            out.row(
                &format!("tau_c against {gain}"),
                &format!(
                    "{} ({})",
                    ends.join("; "),
                    match (curve.first().and_then(|c| c.1), curve.last().and_then(|c| c.1)) {
                        (Some(a), Some(b)) if b > a => "increases",
                        (Some(_), Some(_)) => "decreases",
                        _ => "incomplete",
                    }
                ),
                if gain == "kp" { "increases with k_p" } else { "decreases" },
            );
        }
    }
    Ok(())
}
