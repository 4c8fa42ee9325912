//! Run-time models against the compiled-in code of the same model files:
//! every project model file loaded at run time gives the generated code's
//! values of every function (rhs, outputs, equilibrium, derived constants,
//! sparse Jacobians, second and third derivatives, constraints, residual
//! scales, B and C with complex arguments) to 1e-12 relative at 100 random
//! points near the equilibrium of every variant, the same sparsity patterns,
//! and hence the same Hopf points.

use maglev::dynamics::model::{At, Model, C64};
use maglev::dynamics::{models, runtime};
use rand::{Rng, SeedableRng};

const TOL: f64 = 1e-12;

/// Agreement to TOL relative to the size of the whole vector, or to `scale`
/// where given (the residual scale of an equation whose terms cancel).
fn close_to(a: &[f64], b: &[f64], scale: Option<&[f64]>, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    let size = a.iter().chain(b).fold(0.0f64, |m, v| m.max(v.abs()));
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let s = scale.map_or(size, |s| s[k]).max(x.abs()).max(1e-300);
        assert!((x - y).abs() <= TOL * s, "{what}[{k}]: compiled {x}, run-time {y}, scale {s}");
    }
}

fn close(a: &[f64], b: &[f64], what: &str) {
    close_to(a, b, None, what)
}

fn runtime_models() -> Vec<&'static runtime::RuntimeModel> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let mut out = Vec::new();
    for name in ["delayed_pd", "beam_mode", "aero_lift", "cascade_pid", "car_body", "rail_step", "irregularity"] {
        out.extend(runtime::load(&dir.join(format!("{name}.toml"))).unwrap());
    }
    out
}

#[test]
fn every_function_equals_the_compiled_code() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(20261216);
    let loaded = runtime_models();
    assert_eq!(loaded.len(), models::ALL.len(), "one run-time model per compiled variant");
    for rt in loaded {
        let info = rt.info();
        let name = info.full_name();
        let c = models::find(info.name, Some(info.variant)).unwrap_or_else(|| panic!("{name} is compiled in"));
        let ci = c.info();
        assert_eq!(info.jac_v_pattern, ci.jac_v_pattern, "{name}");
        assert_eq!(info.jac_u_pattern, ci.jac_u_pattern, "{name}");
        assert_eq!(info.jac_p_pattern, ci.jac_p_pattern, "{name}");
        assert_eq!(info.jac_yu_pattern, ci.jac_yu_pattern, "{name}");
        assert_eq!(info.hess_v_pattern, ci.hess_v_pattern, "{name}");
        assert_eq!(info.third_v_pattern, ci.third_v_pattern, "{name}");
        assert_eq!(info.params.len(), ci.params.len());
        let (n, nv) = (info.n_states(), info.n_stacked());
        for _ in 0..100 {
            // parameters within 10 % of their defaults, states near the equilibrium
            let mut p: Vec<f64> =
                ci.default_params().iter().map(|v| v * (1.0 + 0.1 * rng.random_range(-1.0..1.0))).collect();
            // a random profile's seed is a whole number
            if let Some(k) = ci.param_index("seed") {
                p[k] = p[k].round();
            }
            let (pd_c, pd_r) = (c.pd(&p), rt.pd(&p));
            close(&pd_c, &pd_r, &format!("{name}: derive"));
            // the closed forms (checked: they solve the equations at every such point)
            let u0 = ci.default_inputs(&p);
            let x0 = maglev::dynamics::equilibrium::equilibrium_pd(c, &pd_c, &u0).unwrap();
            let x0_rt = maglev::dynamics::equilibrium::equilibrium_pd(rt, &pd_r, &u0).unwrap();
            close(&x0, &x0_rt, &format!("{name}: equilibrium"));
            let mut jitter = |v: f64| v + rng.random_range(-1.0..1.0) * if v != 0.0 { 0.05 * v.abs() } else { 1e-3 };
            let x: Vec<f64> = x0.iter().map(|&v| jitter(v)).collect();
            let xd: Vec<f64> = c.constant_history(&x0).iter().map(|&v| jitter(v)).collect();
            let u: Vec<f64> = ci.default_inputs(&p).iter().map(|&v| jitter(v)).collect();
            let t = rng.random_range(0.0..1.0);
            type F = fn(&dyn Model, At, &mut [f64]);
            let fns: [(&str, usize, F); 10] = [
                ("rhs", n, |m, at, o| m.rhs(at, o)),
                ("outputs", ci.outputs.len(), |m, at, o| m.outputs(at, o)),
                ("jac_v", ci.jac_v_pattern.len(), |m, at, o| m.jac_v(at, o)),
                ("jac_u", ci.jac_u_pattern.len(), |m, at, o| m.jac_u(at, o)),
                ("jac_p", ci.jac_p_pattern.len(), |m, at, o| m.jac_p(at, o)),
                ("jac_yu", ci.jac_yu_pattern.len(), |m, at, o| m.jac_yu(at, o)),
                ("constraints", ci.constraints.len(), |m, at, o| m.constraints(at, o)),
                ("hess_v", ci.hess_v_pattern.len(), |m, at, o| m.hess_v(at, o)),
                ("third_v", ci.third_v_pattern.len(), |m, at, o| m.third_v(at, o)),
                ("rhs_scale", n, |m, at, o| m.rhs_scale(at, o)),
            ];
            // the rhs is judged against each equation's residual scale (its terms cancel near x*)
            let mut rhs_scale = vec![0.0; n];
            let at = At { t, x: &x, xd: &xd, u: &u, pd: &pd_c };
            c.rhs_scale(at, &mut rhs_scale);
            // and df/dp likewise: where the terms' parameter derivatives cancel (delayed_pd's
            // physical variant: A2 and v0 both grow with r), the scale is the derivative of
            // the sum of the terms' magnitudes (a central difference: only its size matters)
            let jac_p_scale: Vec<f64> = ci
                .jac_p_pattern
                .iter()
                .map(|&(i, k)| {
                    let h = 1e-6 * p[k].abs().max(1e-12);
                    let scale_at = |d: f64| {
                        let mut q = p.clone();
                        q[k] += d;
                        let mut s = vec![0.0; n];
                        c.rhs_scale(At { pd: &c.pd(&q), ..at }, &mut s);
                        s[i]
                    };
                    ((scale_at(h) - scale_at(-h)) / (2.0 * h)).abs()
                })
                .collect();
            for (what, len, f) in fns {
                let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
                f(c, at, &mut a);
                f(rt, at, &mut b);
                let scale = match what {
                    "rhs" => Some(&rhs_scale[..]),
                    "jac_p" => Some(&jac_p_scale[..]),
                    _ => None,
                };
                close_to(&a, &b, scale, &format!("{name}: {what}"));
            }
            let z = |rng: &mut rand::rngs::StdRng| -> Vec<C64> {
                (0..nv).map(|_| C64::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))).collect()
            };
            let (a, b, cc) = (z(&mut rng), z(&mut rng), z(&mut rng));
            let (mut bc, mut br) = (vec![C64::new(0.0, 0.0); n], vec![C64::new(0.0, 0.0); n]);
            c.bilinear(at, &a, &b, &mut bc);
            rt.bilinear(at, &a, &b, &mut br);
            let parts = |v: &[C64]| v.iter().flat_map(|z| [z.re, z.im]).collect::<Vec<_>>();
            close(&parts(&bc), &parts(&br), &format!("{name}: B(a, b)"));
            c.trilinear(at, &a, &b, &cc, &mut bc);
            rt.trilinear(at, &a, &b, &cc, &mut br);
            close(&parts(&bc), &parts(&br), &format!("{name}: C(a, b, c)"));
        }
    }
}

/// The same Hopf point from the compiled and the run-time model (Wang et al.
/// 2007: tau_c of delayed_pd; Hu et al. 2020: k_p0 of beam_mode).
#[test]
fn the_same_hopf_points() {
    use maglev::analysis::hopf::Tracker;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    for (file, param, lo, hi, set) in
        [("delayed_pd", "tau", 0.01, 0.2, vec![]), ("beam_mode", "kp", 1500.0, 1900.0, vec![("kd", 100.0)])]
    {
        let rt = runtime::load(&dir.join(format!("{file}.toml"))).unwrap()[0];
        let c = models::find(file, None).unwrap();
        let p = c.info().params_with(&set).unwrap();
        let a = Tracker::new(c, &p, param).unwrap().crossings(lo, hi, 40).unwrap().remove(0);
        let b = Tracker::new(rt, &p, param).unwrap().crossings(lo, hi, 40).unwrap().remove(0);
        assert!(
            (a.critical - b.critical).abs() <= 1e-12 * a.critical.abs(),
            "{file}: {} vs {}",
            a.critical,
            b.critical
        );
        assert!((a.omega - b.omega).abs() <= 1e-12 * a.omega, "{file}");
        assert!((a.c1 - b.c1).norm() <= 1e-9 * a.c1.norm(), "{file}: c1 {} vs {}", a.c1, b.c1);
    }
}

/// Every closed-form equilibrium of the project's model files solves its
/// equations wherever it is used: at 300 random points with every parameter
/// within 10 % of its default (within its range) and the default inputs,
/// the residual is at rounding level (`equilibrium_pd` refuses above 1e-9 of
/// the terms).
#[test]
fn every_closed_form_equilibrium_holds_at_every_parameter() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(24);
    for m in models::ALL.iter().copied().filter(|m| m.info().equilibrium_exact) {
        let info = m.info();
        for _ in 0..300 {
            let p: Vec<f64> = info
                .params
                .iter()
                .map(|q| {
                    let v = q.value * (1.0 + 0.1 * rng.random_range(-1.0..1.0));
                    let (lo, hi) = q.bounds();
                    // a random profile's seed is a whole number
                    if q.name == "seed" {
                        v.round()
                    } else {
                        v.clamp(lo, hi)
                    }
                })
                .collect();
            let pd = m.pd(&p);
            if let Err(e) = maglev::dynamics::equilibrium::equilibrium_pd(m, &pd, &info.default_inputs(&pd)) {
                panic!("{e}\n  p = {p:?}");
            }
        }
    }
}

/// beam_mode's closed form holds under any load and track position (the
/// vehicle starts its magnets at rest under their share of the body): at 200
/// random F_ext0 = F_ext in [0, 10 kN] and z_h in [-1, 1] mm the residual is
/// at rounding level, and at F_ext = F_ext0, z_h = 0 it is Hu et al. 2020,
/// eq. (12): delta = delta0, i = I0.
#[test]
fn beam_modes_closed_form_holds_under_any_load() {
    let m = models::find("beam_mode", None).unwrap();
    let info = m.info();
    let mut rng = rand::rngs::StdRng::seed_from_u64(12);
    let (kf0, kf, kz) = (
        info.param_index("F_ext0").unwrap(),
        info.inputs.iter().position(|i| i.name == "F_ext").unwrap(),
        info.inputs.iter().position(|i| i.name == "z_h").unwrap(),
    );
    for _ in 0..200 {
        let mut p = info.default_params();
        let mut u = info.default_inputs(&p);
        let load = rng.random_range(0.0..1e4);
        p[kf0] = load;
        u[kf] = load;
        u[kz] = rng.random_range(-1e-3..1e-3);
        let pd = m.pd(&p);
        let mut x = vec![0.0; info.n_states()];
        m.equilibrium(&pd, &u, &mut x);
        let xd = m.constant_history(&x);
        let (mut f, mut scale) = (vec![0.0; x.len()], vec![0.0; x.len()]);
        m.rhs(At { t: 0.0, x: &x, xd: &xd, u: &u, pd: &pd }, &mut f);
        m.rhs_scale(At { t: 0.0, x: &x, xd: &xd, u: &u, pd: &pd }, &mut scale);
        for k in 0..x.len() {
            assert!(
                f[k].abs() <= 1e-12 * scale[k],
                "F = {load} N, z_h = {}: der({}) = {}",
                u[kz],
                info.states[k].name,
                f[k]
            );
        }
        u[kz] = 0.0;
        m.equilibrium(&pd, &u, &mut x);
        let d = |n: &str| pd[info.derived(n).or_else(|_| info.param(n)).unwrap()];
        let (delta, i) = (x[info.state_index("delta").unwrap()], x[info.state_index("i").unwrap()]);
        assert!((delta - d("delta0")).abs() <= 1e-12 * d("delta0"), "{delta}");
        assert!((i - d("I0")).abs() <= 1e-12 * d("I0"), "{i} vs I0 {}", d("I0"));
    }
}
