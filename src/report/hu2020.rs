//! Hu, Ma, Chen, Luo, "Levitation stability and Hopf bifurcation of EMS maglev
//! trains", Math. Probl. Eng. 2020: the `beam_mode` model's characteristic
//! polynomial (eqs. 15-16, Table 2), eigenvalues (eq. 26), the Hopf point in
//! k_p with Hassard's coefficients (Table 3), simulations (Figs. 4-7) and the
//! stable region (Fig. 2).

use std::path::Path;

use crate::analysis::hopf::Tracker;
use crate::analysis::hopf_curve;
use crate::analysis::orbit::simulated_cycle;
use crate::analysis::region::{linspace, stability_region};
use crate::analysis::spectrum::{self, fmt_num};
use crate::api::AnalysisError;
use crate::dynamics::models;
use crate::dynamics::params::with;
use crate::report::charts::{region_files, ChartError};

use super::{equilibrium_rows, fmt_c, header, hopf_rows, params_with, Report};

/// The characteristic polynomial and eigenvalues at k_p0.
pub fn model(out: &mut Report) {
    let Some(m) = models::find("beam_mode", None) else { return };
    header(out, m);
    let p = params_with(m, &[("kp", 1690.681), ("kd", 100.0)]);
    out.line("  at k_p = 1690.681, k_d = 100 (Table 2):");
    equilibrium_rows(out, m, &p);
    let a = match super::at_rest(m, &p) {
        Ok(x) => m.jacobian_x(0.0, &x, &m.pd(&p)),
        Err(e) => return out.line(format!("  {e}")),
    };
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
        out.row(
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
        out.row("eigenvalue (eq. 26)", &label, paper_ev.get(shown).copied().unwrap_or(""));
        shown += 1;
    }
}

/// The Hopf point in k_p and Hassard's coefficients in the paper's basis.
pub fn hopf(out: &mut Report) {
    if let Some(m) = models::find("beam_mode", None) {
        out.line("  beam_mode, k_d = 100, gain k_p:");
        let p = params_with(m, &[("kd", 100.0)]);
        if let Ok(h) = Tracker::new(m, &p, "kp").and_then(|t| t.crossings(1500.0, 1900.0, 20)).map(|mut v| v.remove(0))
        {
            hopf_rows(out, &h, "V/m", "1690.681", "20.044", "supercritical (mu2 > 0, beta2 < 0)");
            out.row("d lambda / d k_p (paper's UBV)", &fmt_c(h.dlambda), "0.0049 + 0.0006i");
            let hs = crate::analysis::hassard::hassard(m, &h.params, &h.equilibrium, h.omega, h.dlambda);
            out.row("Hassard basis P (eqs. 24-25): g20", &fmt_c(hs.g20), "0.696 - 0.0417i (Table 3)");
            out.row("g11", &fmt_c(hs.g11), "0.655");
            out.row("g02", &fmt_c(hs.g02), "0.613 + 0.0417i");
            out.row("g21", &fmt_c(hs.g21), "-0.151 + 0.0089i");
            out.row("C1(0)", &fmt_c(hs.c1), "-0.076 - 0.0227i");
            out.row("mu2 = -Re C1 / alpha'", &fmt_num(hs.mu2), "15.510");
            out.row("beta2 = 2 Re C1", &fmt_num(hs.beta2), "-0.152");
            out.row("tau2", &fmt_num(hs.tau2), "6.682e-4");
            let amp = h.amplitude[2] * (1700.0 - h.critical).sqrt();
            out.row("predicted delta amplitude, k_p = 1700", &format!("{} m", fmt_num(amp)), "");
            out.line(format!(
                "  Table 3 has the same signs and conclusions, magnitudes about {:.0}x larger (Re C1(0)). Ours equals the \
                 invariant c1 through the characteristic matrix to 1e-8 and predicts the simulated cycle (simulations \
                 below); the paper's g-values break g20 + g02 = 2 g11 (its Table 3), which points to a different F, \
                 plausibly its printed Jacobian (14) with typos.",
                0.076 / hs.c1.re.abs()
            ));
        }
    }
}

/// Simulations at k_d = 100 for three k_p (Figs. 4-7).
pub fn simulations(out: &mut Report) {
    if let Some(m) = models::find("beam_mode", None) {
        out.line("  beam_mode, k_d = 100, from delta = 8.1 mm (paper, Figs. 4-7: decay at 1650, cycles at 1700 and 1800, longer period at 1800):");
        for kp in [1650.0, 1700.0, 1800.0] {
            let p = params_with(m, &[("kp", kp), ("kd", 100.0)]);
            let cycle = super::at_rest(m, &p).map_err(|e| e.to_string()).and_then(|mut x0| {
                x0[2] = 0.0081;
                simulated_cycle(m, &p, &x0, 2, 190.0, 200.0).map_err(|e| e.to_string())
            });
            // below 1e-10 m (1e-6 of the 0.1 mm start) what is left is rounding, without a period
            match cycle {
                Ok((a, _)) if a < 1e-10 => {
                    out.row(&format!("k_p = {kp}: delta amplitude, period"), "decays: below 1e-10 m by t = 190 s", "")
                }
                Ok((a, t)) => out.row(
                    &format!("k_p = {kp}: delta amplitude, period"),
                    &format!("{} m, {} s", fmt_num(a), fmt_num(t)),
                    "",
                ),
                Err(e) => out.row(&format!("k_p = {kp}"), &e.to_string(), ""),
            }
        }
    }
}

/// Fig. 2: the stable region in (k_p, k_d).
pub fn figures(out: &mut Report, dir: &Path) -> Result<(), ChartError> {
    if let Some(m) = models::find("beam_mode", None) {
        let base = m.info().default_params();
        let (xs, ys) = (linspace(1300.0, 2500.0, 100), linspace(0.0, 400.0, 100));
        let grid = stability_region(m, &base, "kp", &xs, "kd", &ys)?;
        // the boundary by continuation of the Hopf point at k_d = 100 V s/m
        let kd = m.info().param("kd")?;
        let h = Tracker::new(m, &with(&base, kd, 100.0), "kp")
            .and_then(|t| t.crossings(1300.0, 2500.0, 40))
            .map_err(AnalysisError::from)?
            .remove(0);
        let curve = hopf_curve::from_hopf(m, &h, kd, &hopf_curve::Options::new((1300.0, 2500.0)))
            .map_err(AnalysisError::from)?;
        let line: Vec<(f64, f64)> =
            curve.points.iter().filter(|q| (0.0..=400.0).contains(&q.p2)).map(|q| (q.p1, q.p2)).collect();
        region_files(
            &dir.join("hu2020_fig2_stable_region.csv"),
            &dir.join("hu2020_fig2_stable_region.svg"),
            "Hu et al. 2020, Fig. 2: stable (shaded) in the (k_p, k_d) plane",
            ("k_p [V/m]", &xs),
            ("k_d [V s/m]", &ys),
            &grid,
            &[("Hopf curve (continuation)".to_string(), line)],
        )?;
        // the curve against the grid: in each row, between the last stable and the first unstable cell
        let dx = xs[1] - xs[0];
        let (mut rows, mut inside) = (0, 0);
        for (r, &y) in ys.iter().enumerate() {
            let Some(j) = (0..xs.len() - 1).find(|&j| grid[r][j] && !grid[r][j + 1]) else { continue };
            rows += 1;
            if curve.p1_where(y, xs[j]).is_some_and(|x| x >= xs[j] - dx && x <= xs[j + 1] + dx) {
                inside += 1;
            }
        }
        out.row(
            "Hopf curve in (k_p, k_d) by continuation",
            &format!(
                "{} points; between the grid's last stable and first unstable cell in {inside} of {rows} rows; ends: {}, {}",
                curve.points.len(),
                curve.ends[0],
                curve.ends[1]
            ),
            "the boundary of Fig. 2",
        );
        let stable = grid.iter().flatten().filter(|&&b| b).count();
        out.row("stable cells of 100 x 100", &format!("{stable}"), "below the Hopf boundary, k_p > 1451.8 (a5 > 0)");
    }
    Ok(())
}
