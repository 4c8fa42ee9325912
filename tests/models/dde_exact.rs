//! The delay integrator against a closed-form solution: x'(t) = -x(t - 1)
//! with x = 1 for t <= 0, solved by steps: 1 - t on [0, 1],
//! t^2/2 - 2t + 3/2 on [1, 2], and -1/2 + (t-1)^2 - (t-1)^3/6 - 3t/2 + 13/6 on [2, 3].

use maglev::dynamics::bytes::{Reader, Writer};
use maglev::dynamics::dde::{Method, Options, Simulator};
use maglev::dynamics::model::*;

struct Lag;

static INFO: ModelInfo = ModelInfo {
    guid: "{test-lag}",
    name: "lag",
    variant: "",
    type_name: "Lag",
    description: "x' = -x(t - tau)",
    variant_description: "",
    source: "test",
    file: "",
    params: &[ParamInfo {
        name: "tau",
        symbol: "tau",
        unit: "s",
        description: "",
        value: 1.0,
        tunable: false,
        is_delay: true,
        min: None,
        max: None,
    }],
    derived: &[],
    profiles: &[],
    states: &[QuantityInfo { name: "x", symbol: "x", unit: "1", description: "" }],
    inputs: &[],
    outputs: &[],
    constraints: &[],
    delays: &[Delay { terms: &[(0, 1.0)] }],
    equations: &["der(x) = -x(t - tau)"],
    equilibrium_exact: true,
    jac_v_pattern: &[(0, 1)],
    jac_u_pattern: &[],
    jac_p_pattern: &[],
    jac_yu_pattern: &[],
    hess_v_pattern: &[],
    third_v_pattern: &[],
};

impl Model for Lag {
    fn info(&self) -> &'static ModelInfo {
        &INFO
    }
    fn derive(&self, p: &[f64], pd: &mut [f64]) {
        pd.copy_from_slice(p);
    }
    fn rhs(&self, at: At, dx: &mut [f64]) {
        dx[0] = -at.xd[0];
    }
    fn outputs(&self, _: At, _: &mut [f64]) {}
    fn equilibrium(&self, _: &[f64], _: &[f64], x: &mut [f64]) {
        x[0] = 0.0;
    }
    fn jac_v(&self, _: At, out: &mut [f64]) {
        out[0] = -1.0;
    }
    fn jac_u(&self, _: At, _: &mut [f64]) {}
    fn jac_p(&self, _: At, _: &mut [f64]) {}
    fn jac_yu(&self, _: At, _: &mut [f64]) {}
    fn constraints(&self, _: At, _: &mut [f64]) {}
    fn hess_v(&self, _: At, _: &mut [f64]) {}
    fn third_v(&self, _: At, _: &mut [f64]) {}
    fn rhs_scale(&self, at: At, out: &mut [f64]) {
        out[0] = at.xd[0].abs();
    }
    fn bilinear(&self, _: At, _: &[C64], _: &[C64], out: &mut [C64]) {
        out[0] = C64::new(0.0, 0.0);
    }
    fn trilinear(&self, _: At, _: &[C64], _: &[C64], _: &[C64], out: &mut [C64]) {
        out[0] = C64::new(0.0, 0.0);
    }
}

fn exact(t: f64) -> f64 {
    if t <= 0.0 {
        1.0
    } else if t <= 1.0 {
        1.0 - t
    } else if t <= 2.0 {
        t * t / 2.0 - 2.0 * t + 1.5
    } else {
        let s = t - 1.0;
        -0.5 + s * s - s * s * s / 6.0 - 1.5 * t + 13.0 / 6.0
    }
}

fn run(opts: Options) -> f64 {
    let mut sim = Simulator::new(&Lag, &[1.0], &[1.0], 0.0, opts).unwrap();
    let mut worst = 0.0f64;
    for k in 1..=300 {
        let t = k as f64 * 0.01;
        sim.advance(t).unwrap();
        worst = worst.max((sim.state()[0] - exact(t)).abs());
    }
    // the stored past agrees too
    let mut x = [0.0];
    for s in [2.05, 2.5, 2.95] {
        sim.state_at(s, &mut x);
        worst = worst.max((x[0] - exact(s)).abs());
    }
    worst
}

#[test]
fn dopri5_meets_its_tolerance() {
    for rtol in [1e-6, 1e-9] {
        let err = run(Options { rtol, atol: rtol * 1e-2, ..Options::default() });
        assert!(err < 10.0 * rtol, "rtol {rtol}: error {err}");
    }
}

#[test]
fn rk4_is_exact_on_piecewise_cubics() {
    // The solution is a cubic on each unit interval, steps land on the
    // breakpoints, and RK4 with cubic Hermite dense output integrates cubics exactly.
    let err = run(Options { method: Method::Rk4 { step: 0.01 }, ..Options::default() });
    assert!(err < 1e-12, "error {err}");
}

#[test]
fn saved_state_continues_bit_identically() {
    let mut a = Simulator::new(&Lag, &[1.0], &[1.0], 0.0, Options::default()).unwrap();
    a.advance(1.3).unwrap();
    let mut w = Writer::default();
    a.write(&mut w);
    let mut b = Simulator::read(&Lag, &mut Reader::new(&w.buf)).unwrap();
    a.advance(2.7).unwrap();
    b.advance(2.7).unwrap();
    assert_eq!(a.state()[0].to_bits(), b.state()[0].to_bits());
    assert_eq!(a.stats, b.stats);
}
