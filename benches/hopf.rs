//! Time to find tau_c and the Lyapunov coefficient of delayed_pd, and to
//! compute a 100 x 100 stability chart of beam_mode, with the generated
//! derivatives against the same computation with central finite
//! differences of the right-hand side, in one run.
//!
//! `cargo bench --bench hopf`

use std::time::Instant;

use maglev::analysis::hopf::Tracker;
use maglev::analysis::region::{linspace, stability_region};
use maglev::dynamics::model::{At, Model, ModelInfo, C64};
use maglev::dynamics::models;

/// A model whose derivatives are central differences of its right-hand side.
struct Fd(&'static dyn Model);

impl Fd {
    fn f(&self, t: f64, v: &[f64], u: &[f64], pd: &[f64]) -> Vec<f64> {
        let n = self.0.info().n_states();
        let mut out = vec![0.0; n];
        self.0.rhs(At { t, x: &v[..n], xd: &v[n..], u, pd }, &mut out);
        out
    }
    fn stack(x: &[f64], xd: &[f64]) -> Vec<f64> {
        x.iter().chain(xd).copied().collect()
    }
    /// d^k f along real directions by central differences.
    fn dir(&self, t: f64, v: &[f64], u: &[f64], pd: &[f64], dirs: &[&[f64]]) -> Vec<f64> {
        let n = self.0.info().n_states();
        let h = match dirs.len() {
            1 => 1e-6,
            2 => 1e-4,
            _ => 1e-3,
        };
        let scale: Vec<f64> = v.iter().map(|x| x.abs().max(1e-3)).collect();
        let mut acc = vec![0.0; n];
        let k = dirs.len();
        for mask in 0..(1u32 << k) {
            let mut w = v.to_vec();
            let mut sign = 1.0;
            for (j, d) in dirs.iter().enumerate() {
                let s = if mask >> j & 1 == 1 { 1.0 } else { -1.0 };
                sign *= s;
                for i in 0..w.len() {
                    w[i] += s * h * d[i] * scale[i];
                }
            }
            let fw = self.f(t, &w, u, pd);
            for i in 0..n {
                acc[i] += sign * fw[i];
            }
        }
        let denom = (2.0 * h).powi(k as i32);
        acc.iter().map(|a| a / denom).collect()
    }
}

fn unscale(v: &[f64], w: &[C64]) -> (Vec<f64>, Vec<f64>) {
    // directions are taken relative to the point's scale; divide it out
    let s: Vec<f64> = v.iter().map(|x| x.abs().max(1e-3)).collect();
    (w.iter().zip(&s).map(|(z, s)| z.re / s).collect(), w.iter().zip(&s).map(|(z, s)| z.im / s).collect())
}

impl Model for Fd {
    fn info(&self) -> &'static ModelInfo {
        self.0.info()
    }
    fn derive(&self, p: &[f64], pd: &mut [f64]) {
        self.0.derive(p, pd)
    }
    fn rhs(&self, at: At, dx: &mut [f64]) {
        self.0.rhs(at, dx)
    }
    fn outputs(&self, at: At, y: &mut [f64]) {
        self.0.outputs(at, y)
    }
    fn equilibrium(&self, pd: &[f64], u: &[f64], x: &mut [f64]) {
        self.0.equilibrium(pd, u, x)
    }
    fn jac_v(&self, at: At, out: &mut [f64]) {
        let At { t, x, xd, u, pd } = at;
        let v = Self::stack(x, xd);
        let m = v.len();
        let cols: Vec<Vec<f64>> = (0..m)
            .map(|j| {
                let mut e = vec![0.0; m];
                e[j] = 1.0 / v[j].abs().max(1e-3);
                self.dir(t, &v, u, pd, &[&e])
            })
            .collect();
        for (k, &(i, j)) in self.info().jac_v_pattern.iter().enumerate() {
            out[k] = cols[j][i];
        }
    }
    fn jac_u(&self, at: At, out: &mut [f64]) {
        self.0.jac_u(at, out)
    }
    fn jac_p(&self, at: At, out: &mut [f64]) {
        self.0.jac_p(at, out)
    }
    fn jac_yu(&self, at: At, out: &mut [f64]) {
        self.0.jac_yu(at, out)
    }
    fn constraints(&self, at: At, out: &mut [f64]) {
        self.0.constraints(at, out)
    }
    fn hess_v(&self, at: At, out: &mut [f64]) {
        self.0.hess_v(at, out)
    }
    fn third_v(&self, at: At, out: &mut [f64]) {
        self.0.third_v(at, out)
    }
    fn rhs_scale(&self, at: At, out: &mut [f64]) {
        self.0.rhs_scale(at, out)
    }
    fn bilinear(&self, at: At, a: &[C64], b: &[C64], out: &mut [C64]) {
        let At { t, x, xd, u, pd } = at;
        let v = Self::stack(x, xd);
        let (ar, ai) = unscale(&v, a);
        let (br, bi) = unscale(&v, b);
        let d = |p: &[f64], q: &[f64]| self.dir(t, &v, u, pd, &[p, q]);
        let (rr, ii, ri, ir) = (d(&ar, &br), d(&ai, &bi), d(&ar, &bi), d(&ai, &br));
        for i in 0..out.len() {
            out[i] = C64::new(rr[i] - ii[i], ri[i] + ir[i]);
        }
    }
    fn trilinear(&self, at: At, a: &[C64], b: &[C64], c: &[C64], out: &mut [C64]) {
        let At { t, x, xd, u, pd } = at;
        let v = Self::stack(x, xd);
        let parts = |w: &[C64]| unscale(&v, w);
        let (pa, pb, pc) = (parts(a), parts(b), parts(c));
        for o in out.iter_mut() {
            *o = C64::new(0.0, 0.0);
        }
        // expand (ar + i ai)(br + i bi)(cr + i ci) over the 8 real combinations
        for mask in 0..8u32 {
            let pick =
                |p: &(Vec<f64>, Vec<f64>), bit: u32| if mask >> bit & 1 == 1 { p.1.clone() } else { p.0.clone() };
            let (x1, x2, x3) = (pick(&pa, 0), pick(&pb, 1), pick(&pc, 2));
            let d = self.dir(t, &v, u, pd, &[&x1, &x2, &x3]);
            let k = mask.count_ones();
            let factor = [C64::new(1.0, 0.0), C64::new(0.0, 1.0), C64::new(-1.0, 0.0), C64::new(0.0, -1.0)][k as usize];
            for i in 0..out.len() {
                out[i] += factor * d[i];
            }
        }
    }
}

fn time<T>(f: impl Fn() -> T) -> (f64, T) {
    let t = Instant::now();
    let r = f();
    (t.elapsed().as_secs_f64(), r)
}

fn main() {
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let fd: &'static dyn Model = Box::leak(Box::new(Fd(m)));
    let p = m.info().default_params();
    let hopf = |model: &dyn Model| Tracker::new(model, &p, "tau").unwrap().crossings(0.001, 0.1, 20).unwrap().remove(0);
    let (tg, hg) = time(|| hopf(m));
    let (tf, hf) = time(|| hopf(fd));
    println!(
        "delayed_pd tau_c and l1: generated {:.1} ms, finite differences {:.1} ms ({:.2}x)",
        tg * 1e3,
        tf * 1e3,
        tf / tg
    );
    // the roots followed by Newton between collocations (default) against collocation at every sample
    let scan = |tracking: bool, model: &'static dyn Model, param: &str, lo: f64, hi: f64| {
        let mut t = Tracker::new(model, &model.info().default_params(), param).unwrap();
        t.tracking = tracking;
        time(|| t.crossings(lo, hi, 40).unwrap())
    };
    let aero = models::find("aero_lift", Some("paper")).unwrap();
    for (model, param, lo, hi) in [(m, "tau", 0.001, 1.0), (aero, "t_p", 0.001, 0.1)] {
        let (tt, a) = scan(true, model, param, lo, hi);
        let (tc, b) = scan(false, model, param, lo, hi);
        println!(
            "{} Hopf points + l1 in {param} [{lo}, {hi}], 40 samples: tracked {:.1} ms, collocation at every sample {:.1} ms ({:.1}x); {} crossings, equal: {}",
            model.info().full_name(),
            tt * 1e3,
            tc * 1e3,
            tc / tt,
            a.len(),
            a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| (x.critical - y.critical).abs() <= 1e-9 * y.critical)
        );
    }
    println!(
        "  tau_c {:.10} vs {:.10}; c1 {:.6e} vs {:.6e} (relative difference {:.1e})",
        hg.critical,
        hf.critical,
        hg.c1,
        hf.c1,
        (hg.c1 - hf.c1).norm() / hg.c1.norm()
    );
    let b = models::find("beam_mode", None).unwrap();
    let bfd: &'static dyn Model = Box::leak(Box::new(Fd(b)));
    let (xs, ys) = (linspace(1300.0, 2500.0, 100), linspace(0.0, 400.0, 100));
    let base = b.info().default_params();
    let (cg, gg) = time(|| stability_region(b, &base, "kp", &xs, "kd", &ys).unwrap());
    let (cf, gf) = time(|| stability_region(bfd, &base, "kp", &xs, "kd", &ys).unwrap());
    let differ = gg.iter().flatten().zip(gf.iter().flatten()).filter(|(a, b)| a != b).count();
    println!("beam_mode 100 x 100 stability chart: generated {:.1} ms, finite differences {:.1} ms ({:.2}x); cells that differ: {differ}", cg * 1e3, cf * 1e3, cf / cg);
}
