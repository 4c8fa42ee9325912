//! ns per evaluation of the generated Jacobian, B(a, b) and C(a, b, c) of the
//! beam_mode model against the same quantities by num-dual (exact AD) and by
//! central finite differences, measured in one run and printed as ratios.
//!
//! `cargo bench --bench derivatives`

use std::hint::black_box;
use std::time::Instant;

use maglev::dynamics::model::{At, GenericModel, Model, Scalar};
use maglev::dynamics::models::beam_mode::BeamMode;
use num_dual::{Dual64, HyperDual64, HyperHyperDual64};

type M = BeamMode;

fn time<F: FnMut()>(mut f: F) -> f64 {
    // warm up, then pick an iteration count giving ~0.3 s
    for _ in 0..1000 {
        f();
    }
    let mut iters = 1000u64;
    loop {
        let t = Instant::now();
        for _ in 0..iters {
            f();
        }
        let el = t.elapsed().as_secs_f64();
        if el > 0.3 {
            return el / iters as f64 * 1e9;
        }
        iters *= 4;
    }
}

fn main() {
    let m = M::default();
    let info = m.info();
    let n = info.n_states();
    let pd = m.pd(&info.default_params());
    let x0 = maglev::dynamics::equilibrium::equilibrium_pd(&m, &pd, &m.info().default_inputs(&pd)).unwrap();
    let x: Vec<f64> = x0.iter().enumerate().map(|(i, v)| v * (1.0 + 0.01 * (i as f64 + 1.0)) + 1e-4).collect();
    let u: Vec<f64> = vec![];
    let xd: Vec<f64> = vec![];
    let a: Vec<f64> = (0..n).map(|i| 0.3 + 0.1 * i as f64).collect();
    let b: Vec<f64> = (0..n).map(|i| -0.2 + 0.15 * i as f64).collect();
    let c: Vec<f64> = (0..n).map(|i| 0.5 - 0.05 * i as f64).collect();
    let f = |xx: &[f64], out: &mut [f64]| M::rhs_g(At { t: 0.0, x: xx, xd: &[], u: &u, pd: &pd }, out);

    // ---- Jacobian
    let mut vals = vec![0.0; info.jac_v_pattern.len()];
    let gen_j = time(|| {
        m.jac_v(At { t: 0.0, x: black_box(&x), xd: &xd, u: &u, pd: &pd }, &mut vals);
        black_box(&vals);
    });
    let pd_d: Vec<Dual64> = pd.iter().map(|&v| Dual64::cst(v)).collect();
    let mut jd = vec![0.0; n * n];
    let mut xs = vec![Dual64::cst(0.0); n];
    let mut o = vec![Dual64::cst(0.0); n];
    let ad_j = time(|| {
        let xx = black_box(&x);
        for j in 0..n {
            for k in 0..n {
                xs[k] = if k == j { Dual64::cst(xx[k]).derivative() } else { Dual64::cst(xx[k]) };
            }
            M::rhs_g(At { t: 0.0, x: &xs, xd: &[], u: &[], pd: &pd_d }, &mut o);
            for i in 0..n {
                jd[i * n + j] = o[i].eps;
            }
        }
        black_box(&jd);
    });
    let mut jf = vec![0.0; n * n];
    let mut xp = x.clone();
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    let fd_j = time(|| {
        let xx = black_box(&x);
        for j in 0..n {
            let h = 1e-6 * xx[j].abs().max(1e-3);
            xp[j] = xx[j] + h;
            f(&xp, &mut fp);
            xp[j] = xx[j] - h;
            f(&xp, &mut fm);
            xp[j] = xx[j];
            for i in 0..n {
                jf[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        black_box(&jf);
    });

    // ---- B(a, b)
    let mut bo = vec![0.0; n];
    let gen_b = time(|| {
        M::bilinear_g(At { t: 0.0, x: black_box(&x), xd: &xd, u: &u, pd: &pd }, &a, &b, &mut bo);
        black_box(&bo);
    });
    let pd_h: Vec<HyperDual64> = pd.iter().map(|&v| HyperDual64::cst(v)).collect();
    let mut xs = vec![HyperDual64::cst(0.0); n];
    let mut o = vec![HyperDual64::cst(0.0); n];
    let ad_b = time(|| {
        let xx = black_box(&x);
        for k in 0..n {
            xs[k] = HyperDual64::new(xx[k], a[k], b[k], 0.0);
        }
        M::rhs_g(At { t: 0.0, x: &xs, xd: &[], u: &[], pd: &pd_h }, &mut o);
        for i in 0..n {
            bo[i] = o[i].eps1eps2;
        }
        black_box(&bo);
    });
    let mut acc = vec![0.0; n];
    let mut tmp = vec![0.0; n];
    let fd_b = time(|| {
        let xx = black_box(&x);
        let h = 1e-4;
        acc.fill(0.0);
        for (s, t, w) in [(1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0)] {
            for k in 0..n {
                xp[k] = xx[k] + h * (s * a[k] + t * b[k]) * xx[k].abs().max(1e-3);
            }
            f(&xp, &mut tmp);
            for i in 0..n {
                acc[i] += w * tmp[i];
            }
        }
        black_box(&acc);
    });

    // ---- C(a, b, c)
    let mut co = vec![0.0; n];
    let gen_c = time(|| {
        M::trilinear_g(At { t: 0.0, x: black_box(&x), xd: &xd, u: &u, pd: &pd }, &a, &b, &c, &mut co);
        black_box(&co);
    });
    let pd_h3: Vec<HyperHyperDual64> = pd.iter().map(|&v| HyperHyperDual64::cst(v)).collect();
    let mut xs = vec![HyperHyperDual64::cst(0.0); n];
    let mut o = vec![HyperHyperDual64::cst(0.0); n];
    let ad_c = time(|| {
        let xx = black_box(&x);
        for k in 0..n {
            xs[k] = HyperHyperDual64::new(xx[k], a[k], b[k], c[k], 0.0, 0.0, 0.0, 0.0);
        }
        M::rhs_g(At { t: 0.0, x: &xs, xd: &[], u: &[], pd: &pd_h3 }, &mut o);
        for i in 0..n {
            co[i] = o[i].eps1eps2eps3;
        }
        black_box(&co);
    });
    let fd_c = time(|| {
        let xx = black_box(&x);
        let h = 1e-3;
        acc.fill(0.0);
        for s in [1.0f64, -1.0] {
            for t in [1.0f64, -1.0] {
                for r in [1.0f64, -1.0] {
                    for k in 0..n {
                        xp[k] = xx[k] + h * (s * a[k] + t * b[k] + r * c[k]) * xx[k].abs().max(1e-3);
                    }
                    f(&xp, &mut tmp);
                    for i in 0..n {
                        acc[i] += s * t * r * tmp[i];
                    }
                }
            }
        }
        black_box(&acc);
    });

    println!("beam_mode (beam_mode, 5 states): ns per evaluation, ratio to the generated code");
    println!(
        "{:<26} {:>12} {:>12} {:>12} {:>10} {:>10}",
        "quantity", "generated", "num-dual", "central FD", "AD/gen", "FD/gen"
    );
    for (q, g, a, d) in
        [("Jacobian df/dx (5x5)", gen_j, ad_j, fd_j), ("B(a, b)", gen_b, ad_b, fd_b), ("C(a, b, c)", gen_c, ad_c, fd_c)]
    {
        println!("{q:<26} {g:>12.1} {a:>12.1} {d:>12.1} {:>10.1} {:>10.1}", a / g, d / g);
    }
}
