//! Shi, She, "The periodic motion stability analysis of the nonlinear maglev
//! control system", J. Dynamics and Control 3(3), 2005: the `cascade_pid`
//! model rebuilt from eqs. (1)-(3), its characteristic polynomial, K_p of
//! eq. (6), omega^2 of eq. (9) and the Hopf points of Table 1's rows.

use crate::analysis::hopf::Tracker;
use crate::analysis::spectrum::{self, fmt_num};
use crate::dynamics::models;

use super::{equilibrium_rows, fmt_c, header, params_with, Report};

/// The characteristic polynomial at Table 1's first row, with eqs. (6), (9).
pub fn model(out: &mut Report) {
    let Some(m) = models::find("cascade_pid", None) else { return };
    header(out, m);
    let p = m.info().default_params();
    out.line("  at Table 1, row 1 (k_p = 10, k_i = 300, k_d = 1953.8):");
    equilibrium_rows(out, m, &p);
    let pd = m.pd(&p);
    let a = match super::at_rest(m, &p) {
        Ok(x) => m.jacobian_x(0.0, &x, &pd),
        Err(e) => return out.line(format!("  {e}")),
    };
    let c = spectrum::char_poly(&a);
    out.line(format!(
        "  characteristic polynomial: {}",
        spectrum::format_quasi(&[spectrum::QuasiTerm { exponents: vec![], coeffs: c.clone() }], &[])
    ));
    let ev = spectrum::eigenvalues(&a);
    for z in ev {
        out.row("eigenvalue", &fmt_c(z), "");
    }
    let get = |n: &str| pd[m.info().param(n).expect("cascade_pid parameter")];
    let (k, r, mm, z0, g, kc1, kc2, kp) =
        (get("k"), get("R"), get("m"), get("z0"), get("g"), get("kc1"), get("kc2"), get("kp"));
    let kpp = kc1 * (kp - (r / kc1 + kc2) * (mm * g / k).sqrt()) / (2.0 * k);
    let rr = (r + kc1 * kc2) * z0 / (2.0 * k);
    let w2 = 2.0 * kpp * (g * k / mm).sqrt() / rr;
    out.row("K_p of eq. (6)", &fmt_num(kpp), "");
    out.row("omega^2 = 2 K_p sqrt(gk/m)/|RR| (9)", &fmt_num(w2), "1954.2 (= (2 pi 7.0356)^2)");
    out.line(format!(
        "  The extraction garbles eqs. (2), (4), (7); the model is rebuilt from eqs. (1)-(3) (RR's sign corrected). \
         K_p of eq. (6) is negative for every row of Table 1 (k_p <= 910 < (R/k_c1 + k_c2) sqrt(mg/k) = {} V/m), so a3 < 0 \
         and eq. (9) gives omega^2 < 0: Table 1 does not follow from eqs. (8)-(9).",
        fmt_num(threshold(m))
    ));
}

/// The gain below which K_p of eq. (6) is negative: `(R/k_c1 + k_c2) sqrt(m g / k)`, V/m.
fn threshold(m: &dyn crate::dynamics::model::Model) -> f64 {
    let pd = m.pd(&m.info().default_params());
    let get = |n: &str| pd[m.info().param(n).expect("cascade_pid parameter")];
    (get("R") / get("kc1") + get("kc2")) * (get("m") * get("g") / get("k")).sqrt()
}

/// Hopf points in k_d for Table 1's rows and for gains above K_p = 0.
pub fn hopf(out: &mut Report) {
    if let Some(m) = models::find("cascade_pid", None) {
        out.line("  cascade_pid, Table 1 rows (Hopf in k_d sought in [1, 5000] V s/m):");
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
            out.row(&format!("k_p = {kp}, k_i = {ki}"), &ours, &format!("k_d = {kd}, f = {f} Hz, unstable cycle"));
        }
        for kp in [1500.0, 2000.0, 3000.0] {
            let p = params_with(m, &[("kp", kp)]);
            if let Ok(hs) = Tracker::new(m, &p, "kd").and_then(|t| t.crossings(1.0, 2000.0, 40)) {
                let h = &hs[0];
                out.row(
                    &format!("k_p = {kp}, k_i = 300 (above {:.1})", threshold(m)),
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
