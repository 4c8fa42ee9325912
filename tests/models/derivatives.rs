//! Every generated derivative against exact automatic differentiation
//! (num-dual's hyper-hyper-dual numbers), at 100 random points near the
//! equilibrium of every model variant.

use maglev::dynamics::model::{At, GenericModel, Model, Scalar, C64};
use maglev::dynamics::models::{aero_lift, beam_mode, cascade_pid, delayed_pd};
use num_dual::HyperHyperDual64 as H3;
use rand::{Rng, SeedableRng};

const TOL: f64 = 1e-12;

/// Relative agreement with a scale taken from the size of the whole tensor
/// row, so that entries that cancel to ~0 are judged against their peers.
fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= TOL * scale.max(a.abs()).max(b.abs()).max(1e-300)
}

struct Point {
    t: f64,
    x: Vec<f64>,
    xd: Vec<f64>,
    u: Vec<f64>,
    p: Vec<f64>,
    pd: Vec<f64>,
}

fn random_point<M: Model>(m: &M, rng: &mut impl Rng) -> Point {
    let info = m.info();
    let p = info.default_params();
    let pd = m.pd(&p);
    let x0 = maglev::dynamics::equilibrium::equilibrium_pd(m, &pd, &m.info().default_inputs(&pd)).unwrap();
    // Perturb each state by up to 5 % of its magnitude, or by a small absolute
    // amount when its equilibrium is zero (deviation coordinates).
    let scale = |v: f64, small: f64| if v.abs() > 0.0 { 0.05 * v.abs() } else { small };
    let small = [1e-3, 1e-2, 1e-1, 1.0];
    let x: Vec<f64> = x0
        .iter()
        .enumerate()
        .map(|(i, &v)| v + rng.random_range(-1.0..1.0) * scale(v, small[i.min(3)] * 1e-1))
        .collect();
    let xd: Vec<f64> = (0..info.n_delays())
        .flat_map(|_| x0.clone())
        .enumerate()
        .map(|(i, v)| v + rng.random_range(-1.0..1.0) * scale(v, small[(i % x0.len()).min(3)] * 1e-1))
        .collect();
    // inputs: a guideway displacement of up to 0.1 mm, its rate up to 1 mm/s, forces up to 100 N
    let u_scale = |unit: &str| match unit {
        "m" => 1e-4,
        "m/s" => 1e-3,
        _ => 100.0,
    };
    let u: Vec<f64> = info.inputs.iter().map(|i| i.default + rng.random_range(-1.0..1.0) * u_scale(i.unit)).collect();
    Point { t: rng.random_range(0.0..0.1), x, xd, u, p, pd }
}

/// f(v) evaluated with hyper-hyper-duals seeded on stacked indices j, k, l.
fn h3_rhs<M: GenericModel>(pt: &Point, seeds: [Option<usize>; 3]) -> Vec<H3> {
    let n = pt.x.len();
    let mut v: Vec<H3> = pt.x.iter().chain(pt.xd.iter()).map(|&c| H3::cst(c)).collect();
    for (e, s) in seeds.iter().enumerate() {
        if let Some(j) = s {
            v[*j] = match e {
                0 => v[*j].derivative1(),
                1 => v[*j].derivative2(),
                _ => v[*j].derivative3(),
            };
        }
    }
    let u: Vec<H3> = pt.u.iter().map(|&c| H3::cst(c)).collect();
    let pd: Vec<H3> = pt.pd.iter().map(|&c| H3::cst(c)).collect();
    let mut dx = vec![H3::cst(0.0); n];
    M::rhs_g(At { t: pt.t, x: &v[..n], xd: &v[n..], u: &u, pd: &pd }, &mut dx);
    dx
}

fn check_model<M: GenericModel + Default>() {
    let m = M::default();
    let info = m.info();
    let name = info.full_name();
    let n = info.n_states();
    let nv = info.n_stacked();
    let mut rng = rand::rngs::StdRng::seed_from_u64(20261212);
    for _ in 0..100 {
        let pt = random_point(&m, &mut rng);
        // values: f64 rhs equals the dual number's real part
        let mut dx = vec![0.0; n];
        m.rhs(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd }, &mut dx);
        let plain = h3_rhs::<M>(&pt, [None, None, None]);
        for i in 0..n {
            assert!(close(dx[i], plain[i].re, 0.0), "{name}: rhs[{i}]");
        }

        // first derivatives w.r.t. v
        let mut jac = vec![0.0; info.jac_v_pattern.len()];
        m.jac_v(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd }, &mut jac);
        let mut dense = vec![vec![0.0; nv]; n];
        for (k, &(i, j)) in info.jac_v_pattern.iter().enumerate() {
            dense[i][j] = jac[k];
        }
        let mut first_ad = vec![vec![0.0; nv]; n];
        for j in 0..nv {
            let f = h3_rhs::<M>(&pt, [Some(j), None, None]);
            for i in 0..n {
                first_ad[i][j] = f[i].eps1;
            }
        }
        for i in 0..n {
            let row = first_ad[i].iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for j in 0..nv {
                assert!(
                    close(dense[i][j], first_ad[i][j], row),
                    "{name}: df{i}/dv{j}: {} vs AD {}",
                    dense[i][j],
                    first_ad[i][j]
                );
            }
        }

        // second and third derivatives: dense tensors from the generated
        // sparse ones, against AD over every (j <= k <= l)
        let hess = m.hessian_dense(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd });
        let third = m.third_dense(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd });
        let mut h_ad = vec![vec![0.0; nv * nv]; n];
        let mut t_ad = vec![vec![0.0; nv * nv * nv]; n];
        for j in 0..nv {
            for k in j..nv {
                for l in k..nv {
                    let f = h3_rhs::<M>(&pt, [Some(j), Some(k), Some(l)]);
                    for i in 0..n {
                        h_ad[i][j * nv + k] = f[i].eps1eps2;
                        t_ad[i][(j * nv + k) * nv + l] = f[i].eps1eps2eps3;
                    }
                }
            }
        }
        for i in 0..n {
            let hs = h_ad[i].iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let ts = t_ad[i].iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for j in 0..nv {
                for k in j..nv {
                    let g = hess[i][(j, k)];
                    let a = h_ad[i][j * nv + k];
                    assert!(close(g, a, hs), "{name}: d2f{i}/dv{j}dv{k}: {g} vs AD {a}");
                    for l in k..nv {
                        let g = third[i][(j * nv + k) * nv + l];
                        let a = t_ad[i][(j * nv + k) * nv + l];
                        assert!(close(g, a, ts), "{name}: d3f{i}/dv{j}dv{k}dv{l}: {g} vs AD {a}");
                    }
                }
            }
        }

        // multilinear forms with complex arguments against the AD tensors
        let rc = |rng: &mut rand::rngs::StdRng| -> Vec<C64> {
            (0..nv).map(|_| C64::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))).collect()
        };
        let (a, b, c) = (rc(&mut rng), rc(&mut rng), rc(&mut rng));
        let mut bo = vec![C64::new(0.0, 0.0); n];
        let mut co = vec![C64::new(0.0, 0.0); n];
        m.bilinear(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd }, &a, &b, &mut bo);
        m.trilinear(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd }, &a, &b, &c, &mut co);
        for i in 0..n {
            let sym2 = |j: usize, k: usize| if j <= k { h_ad[i][j * nv + k] } else { h_ad[i][k * nv + j] };
            let mut want = C64::new(0.0, 0.0);
            let mut scale = 0.0;
            for j in 0..nv {
                for k in 0..nv {
                    let h = sym2(j, k);
                    want += a[j] * b[k] * h;
                    scale += (a[j] * b[k]).norm() * h.abs();
                }
            }
            assert!((bo[i] - want).norm() <= TOL * scale.max(1e-300), "{name}: B(a,b)[{i}]");
            let mut want = C64::new(0.0, 0.0);
            let mut scale = 0.0;
            for j in 0..nv {
                for k in 0..nv {
                    for l in 0..nv {
                        let mut idx = [j, k, l];
                        idx.sort();
                        let t = t_ad[i][(idx[0] * nv + idx[1]) * nv + idx[2]];
                        want += a[j] * b[k] * c[l] * t;
                        scale += (a[j] * b[k] * c[l]).norm() * t.abs();
                    }
                }
            }
            assert!((co[i] - want).norm() <= TOL * scale.max(1e-300), "{name}: C(a,b,c)[{i}]");
        }

        // inputs and parameters (parameters through the derived constants)
        let mut ju = vec![0.0; info.jac_u_pattern.len()];
        m.jac_u(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd }, &mut ju);
        for j in 0..info.inputs.len() {
            let v: Vec<H3> = pt.x.iter().chain(pt.xd.iter()).map(|&c| H3::cst(c)).collect();
            let mut u: Vec<H3> = pt.u.iter().map(|&c| H3::cst(c)).collect();
            u[j] = u[j].derivative1();
            let pd: Vec<H3> = pt.pd.iter().map(|&c| H3::cst(c)).collect();
            let mut f = vec![H3::cst(0.0); n];
            M::rhs_g(At { t: pt.t, x: &v[..n], xd: &v[n..], u: &u, pd: &pd }, &mut f);
            for i in 0..n {
                let g = info.jac_u_pattern.iter().position(|&(a, b)| a == i && b == j).map(|k| ju[k]).unwrap_or(0.0);
                assert!(close(g, f[i].eps1, 0.0), "{name}: df{i}/du{j}");
            }
        }
        let mut jp = vec![0.0; info.jac_p_pattern.len()];
        m.jac_p(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd }, &mut jp);
        for j in 0..info.params.len() {
            let v: Vec<H3> = pt.x.iter().chain(pt.xd.iter()).map(|&c| H3::cst(c)).collect();
            let u: Vec<H3> = pt.u.iter().map(|&c| H3::cst(c)).collect();
            let mut p: Vec<H3> = pt.p.iter().map(|&c| H3::cst(c)).collect();
            p[j] = p[j].derivative1();
            let mut pd = vec![H3::cst(0.0); info.n_pd()];
            M::derive_g(&p, &mut pd);
            let mut f = vec![H3::cst(0.0); n];
            M::rhs_g(At { t: pt.t, x: &v[..n], xd: &v[n..], u: &u, pd: &pd }, &mut f);
            for i in 0..n {
                let g = info.jac_p_pattern.iter().position(|&(a, b)| a == i && b == j).map(|k| jp[k]).unwrap_or(0.0);
                // scale: the parameter's contribution relative to the equation's terms
                let mut sc = vec![0.0; n];
                m.rhs_scale(At { t: pt.t, x: &pt.x, xd: &pt.xd, u: &pt.u, pd: &pt.pd }, &mut sc);
                let s = sc[i] / pt.p[j].abs().max(1e-300);
                assert!(
                    close(g, f[i].eps1, s),
                    "{name}: df{i}/dp{j} ({}): {g} vs AD {}",
                    info.params[j].name,
                    f[i].eps1
                );
            }
        }
    }
}

#[test]
fn delayed_pd_paper() {
    check_model::<delayed_pd::DelayedPdPaper>();
}

#[test]
fn delayed_pd_physical() {
    check_model::<delayed_pd::DelayedPdPhysical>();
}

#[test]
fn beam_mode() {
    check_model::<beam_mode::BeamMode>();
}

#[test]
fn aero_lift_paper() {
    check_model::<aero_lift::AeroLiftPaper>();
}

#[test]
fn aero_lift_full() {
    check_model::<aero_lift::AeroLiftFull>();
}

#[test]
fn cascade_pid() {
    check_model::<cascade_pid::CascadePid>();
}

/// The equilibrium of every variant solves the generated residual to 1e-12,
/// relative to the size of the terms that cancel in each equation.
#[test]
fn equilibria_are_exact() {
    for m in maglev::dynamics::models::ALL {
        let info = m.info();
        assert!(info.equilibrium_exact, "{}", info.full_name());
        let pd = m.pd(&info.default_params());
        let x = maglev::dynamics::equilibrium::equilibrium_pd(*m, &pd, &m.info().default_inputs(&pd)).unwrap();
        let xd = m.constant_history(&x);
        let u = info.default_inputs(&pd);
        let mut f = vec![0.0; x.len()];
        let mut s = vec![0.0; x.len()];
        m.rhs(At { t: 0.0, x: &x, xd: &xd, u: &u, pd: &pd }, &mut f);
        m.rhs_scale(At { t: 0.0, x: &x, xd: &xd, u: &u, pd: &pd }, &mut s);
        for i in 0..x.len() {
            let scaled = if s[i] == 0.0 { f[i].abs() } else { f[i].abs() / s[i] };
            assert!(
                scaled < 1e-12,
                "{}: residual of {} = {} (scale {})",
                info.full_name(),
                info.states[i].name,
                f[i],
                s[i]
            );
        }
    }
}

/// car_body's output `a_c` is its heave equation's right-hand side,
/// der(dz_c), at any state and input (the acceleration ride comfort is
/// judged by, as an FMU output).
#[test]
fn car_body_acceleration_output_is_its_heave_equation() {
    let m = maglev::dynamics::models::find("car_body", None).unwrap();
    let info = m.info();
    let pd = m.pd(&info.default_params());
    let k = info.outputs.iter().position(|o| o.name == "a_c").expect("a_c");
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    for _ in 0..100 {
        let x: Vec<f64> = (0..info.n_states()).map(|_| rng.random_range(-0.01..0.01)).collect();
        let u: Vec<f64> = (0..info.inputs.len()).map(|_| rng.random_range(-0.01..0.01)).collect();
        let at = maglev::dynamics::model::At { t: 0.0, x: &x, xd: &[], u: &u, pd: &pd };
        let (mut dx, mut y) = (vec![0.0; x.len()], vec![0.0; info.outputs.len()]);
        m.rhs(at, &mut dx);
        m.outputs(at, &mut y);
        assert!((y[k] - dx[1]).abs() <= 1e-12 * dx[1].abs().max(1.0), "{} vs {}", y[k], dx[1]);
    }
}
