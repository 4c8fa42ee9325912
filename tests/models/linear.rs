//! Linearisations from the generated Jacobians against the papers.

use maglev::analysis::spectrum;
use maglev::analysis::spectrum::third_order_crossings;
use maglev::dynamics::models;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// beam_mode, eq. (26): at k_d = 100, k_p = k_p0 = 1690.681 the Jacobian has
/// +-20.044i, -1.379 +- 60.098i and -2.389 (4 significant digits).
#[test]
fn beam_mode_eigenvalues_at_kp0() {
    let m = models::find("beam_mode", None).unwrap();
    let p = m.info().params_with(&[("kp", 1690.681), ("kd", 100.0)]).unwrap();
    let pd = m.pd(&p);
    let a = m.jacobian_x(
        0.0,
        &maglev::dynamics::equilibrium::equilibrium_pd(m, &pd, &m.info().default_inputs(&pd)).unwrap(),
        &pd,
    );
    let ev = spectrum::eigenvalues(&a);
    let hopf = ev.iter().find(|z| (z.im - 20.044).abs() < 0.01).expect("a pair near 20.044i");
    assert!(hopf.re.abs() < 1e-3, "real part {}", hopf.re);
    assert!(rel(hopf.im, 20.044) < 5e-5);
    let beam = ev.iter().find(|z| z.im > 50.0).expect("the beam pair");
    assert!(rel(beam.re, -1.379) < 5e-4 && rel(beam.im, 60.098) < 5e-5, "{beam}");
    let real = ev.iter().find(|z| z.im.abs() < 1e-9).expect("a real root");
    assert!(rel(real.re, -2.389) < 5e-4, "{real}");
    // Table 2: a5 = 3.468e6 and a4 = 1.455e6 of the characteristic polynomial.
    let c = spectrum::char_poly(&a);
    assert!(rel(c[0], 3.468e6) < 5e-4 && rel(c[1], 1.455e6) < 5e-4 && rel(c[4], 5.147) < 5e-4);
}

/// delayed_pd, eq. (8): the quasi-polynomial of the `paper` variant is
/// lambda^3 + a1 lambda^2 + b1 + c1 lambda exp(-lambda tau) with the paper's
/// a1, b1, c1 (S = 0.047 m^2), and eqs. (12)/(14) on these coefficients give
/// beta_0 = 20.3126 rad/s and tau_0 = 0.0472784 s within 0.1 %.
#[test]
fn delayed_pd_paper_quasi_polynomial() {
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let p = m.info().default_params();
    let get = |n: &str| p[m.info().param_index(n).unwrap()];
    let (nn, r, mm, mu0, ze, s, g, kp, kd, ka) =
        (get("N"), get("r"), get("M"), get("mu0"), get("ze"), get("S"), get("g"), get("kp"), get("kd"), get("ka"));
    assert_eq!(s, 0.047);
    let a1c = nn * nn * mu0 * s;
    let a2 = 4.0 * r / a1c;
    let a3 = 2.0 / (mm * a1c).sqrt();
    let (a1, b1, c1) = (a2 * ze + ka * g.sqrt() * a3, g.sqrt() * a3 * kp - a2 * g, kd * g.sqrt() * a3);
    let q = spectrum::quasi_polynomial(&maglev::dynamics::equilibrium::linearization_at(m, &p).unwrap());
    assert_eq!(q.len(), 2, "{q:?}");
    let t0 = q.iter().find(|t| t.exponents == vec![0]).unwrap();
    let t1 = q.iter().find(|t| t.exponents == vec![1]).unwrap();
    assert!(rel(t0.coeffs[3], 1.0) < 1e-14);
    assert!(rel(t0.coeffs[2], a1) < 1e-12, "a1 {} vs {a1}", t0.coeffs[2]);
    assert!(t0.coeffs[1].abs() < 1e-9 * c1);
    assert!(rel(t0.coeffs[0], b1) < 1e-12, "b1 {} vs {b1}", t0.coeffs[0]);
    assert!(rel(t1.coeffs[1], c1) < 1e-12, "c1 {} vs {c1}", t1.coeffs[1]);
    assert!(t1.coeffs[0].abs() < 1e-9 * b1 && t1.coeffs.get(2).is_none_or(|c| c.abs() < 1e-9));
    let (beta, tau) = third_order_crossings(a1, b1, c1)[0];
    assert!(rel(beta, 20.3126) < 1e-3, "beta_0 = {beta}");
    assert!(rel(tau, 0.0472784) < 1e-3, "tau_0 = {tau}");
}

/// The `physical` variant differs from `paper` only in a1: the term
/// A2 z_e (g - z'') - A3 v0 sqrt(g - z'') contributes -A2 z_e + A3 v0/(2 sqrt g)
/// = -A2 z_e / 2 to d(z''')/dz'' because v0 = r i0 = A2 z_e sqrt(g) / A3.
#[test]
fn delayed_pd_physical_a1_is_halved_in_its_ze_part() {
    let paper = models::find("delayed_pd", Some("paper")).unwrap();
    let phys = models::find("delayed_pd", Some("physical")).unwrap();
    let p = paper.info().default_params();
    let qa = spectrum::quasi_polynomial(&maglev::dynamics::equilibrium::linearization_at(paper, &p).unwrap());
    let qb = spectrum::quasi_polynomial(&maglev::dynamics::equilibrium::linearization_at(phys, &p).unwrap());
    let a1 = |q: &[spectrum::QuasiTerm]| q.iter().find(|t| t.exponents == vec![0]).unwrap().coeffs[2];
    let get = |n: &str| p[paper.info().param_index(n).unwrap()];
    let a2 = 4.0 * get("r") / (get("N").powi(2) * get("mu0") * get("S"));
    assert!(rel(a1(&qa) - a1(&qb), a2 * get("ze") / 2.0) < 1e-10);
}

/// aero_lift: the static stiffness of the linearization is
/// -2 (m g + F_L0) / (m delta0) (the negative magnetic stiffness, from
/// F0 = m g + F_L0 and F ~ 1/delta^2).
#[test]
fn aero_lift_negative_stiffness() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    for cl in [1.2, 0.0, -1.2] {
        let p = m.info().params_with(&[("C_L", cl)]).unwrap();
        let get = |n: &str| p[m.info().param_index(n).unwrap()];
        let fl0 = 0.5 * cl * get("rho") * get("A_v") * get("v").powi(2) / 8.0;
        let q = spectrum::quasi_polynomial(&maglev::dynamics::equilibrium::linearization_at(m, &p).unwrap());
        let t0 = q.iter().find(|t| t.exponents == vec![0, 0]).unwrap();
        let want = -2.0 * (get("m") * get("g") + fl0) / (get("m") * get("delta0"));
        assert!(rel(t0.coeffs[0], want) < 1e-12, "C_L = {cl}: {} vs {want}", t0.coeffs[0]);
    }
}
