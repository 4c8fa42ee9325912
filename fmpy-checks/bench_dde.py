"""Benchmark (not a test): delayed_pd and aero_lift simulated for 10 s by this
project's FMU through fmpy, by the FMU through the raw C ABI from Rust
(benches/dde_compare.rs) and by jitcdde on the same equations, each with its
error against a reference by another method (fixed-step RK4, h = 1e-5 s): the FMU at its default tolerance with 1 ms
communication steps, jitcdde at rtol 1e-6 and at 1e-10 (about the FMU's error); wall times and ratios from one run.

    .venv/bin/pip install -r fmpy-checks/bench-requirements.txt
    .venv/bin/python fmpy-checks/bench_dde.py
"""

import math
import pathlib
import subprocess
import tempfile
import time

import numpy as np
from fmpy import simulate_fmu

from conftest import rust_reference

ROOT = pathlib.Path(__file__).resolve().parent.parent

# the constants of models/delayed_pd.toml and models/aero_lift.toml
N, r, M, mu0, ze, S, g, kp, kd, ka = 320.0, 0.5, 500.0, 4e-7 * math.pi, 0.008, 0.047, 9.8, 2000.0, 200.0, 10.0
A1 = N**2 * mu0 * S
A2, A3 = 4 * r / A1, 2 / math.sqrt(M * A1)


def rust_abi():
    out = subprocess.run(["cargo", "bench", "-q", "--bench", "dde_compare"], cwd=ROOT, check=True, capture_output=True, text=True).stdout
    rows = {}
    for line in out.splitlines():
        parts = line.split(",")
        if len(parts) == 3 and parts[0] in ("wang2007", "wu2021"):
            rows[parts[0]] = (float(parts[1]), float(parts[2]))
    return rows


def reference(model, variant, sets, var):
    ref = rust_reference(model, variant, sets, 10.0, 1e-3, rk4=1e-5)
    return ref["time"], ref[var]


def jit_wang2007(rtol):
    from jitcdde import jitcdde, y, t
    import symengine

    tau = 0.045
    f = [y(1), y(2), A2 * (y(0) + ze) * (g - y(2)) - A2 * ze * g - A3 * symengine.sqrt(g - y(2)) * (kp * y(0) + kd * y(1, t - tau) + ka * y(2))]
    dde = jitcdde(f, verbose=False)
    dde.constant_past([1e-3, 0.0, 0.0])
    dde.set_integration_parameters(rtol=rtol, atol=rtol * 1e-3, max_step=0.01)
    dde.compile_C(verbose=False)
    dde.adjust_diff()
    return dde, 0


def jit_wu2021(rtol):
    from jitcdde import jitcdde, y, t
    import symengine

    m, delta0, Nm, A, gg, kp2, kd2, H, freq, tp = 6300.0, 0.01, 290.0, 0.622, 9.8, 2000.0, 20.0, 25000.0, 10.0, 0.005
    I0 = 2 * delta0 / Nm * math.sqrt(m * gg / (mu0 * A))
    k2 = mu0 * A * Nm**2 / (4 * delta0**2)
    k1 = 2 * k2 * I0
    mu11, mu12, mu21 = k1 * kp2, -k1 * I0 / delta0, k1 * kd2
    mu31, mu32, mu33 = k2 * kp2**2, -k2 * 4 * I0 * kp2 / delta0, k2 * 3 * I0**2 / delta0**2
    mu41, mu42, mu51 = 2 * k2 * kp2 * kd2, -k2 * 4 * I0 * kd2 / delta0, k2 * kd2**2
    s, ds, sp = y(0), y(1), y(0, t - tp)
    force = mu11 * sp + mu12 * s + mu21 * ds + mu31 * sp**2 + mu32 * s * sp + mu33 * s**2 + mu41 * sp * ds + mu42 * s * ds + mu51 * ds**2
    f = [ds, (H * symengine.sin(2 * math.pi * freq * t) - force) / m]
    dde = jitcdde(f, verbose=False)
    dde.constant_past([0.0, 0.0])
    dde.set_integration_parameters(rtol=rtol, atol=rtol * 1e-3, max_step=0.01)
    dde.compile_C(verbose=False)
    dde.adjust_diff()
    return dde, 0


def run_jit(make, rtol):
    dde, i = make(rtol)  # compiling is not timed
    ts = np.arange(1, 10001) * 1e-3
    t0 = time.perf_counter()
    vals = np.array([dde.integrate(tt)[i] for tt in ts])
    return time.perf_counter() - t0, ts, vals


def main():
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([str(ROOT / "target/release/maglev"), "fmu", "build", "--all", "--out", d], check=True, capture_output=True)
        abi = rust_abi()
        cases = [
            ("wang2007", "delayed_pd", "paper", {"tau": 0.045, "za": 0.001}, "za", jit_wang2007),
            ("wu2021", "aero_lift", "paper", {"H": 25000.0, "f": 10.0, "t_p": 0.005}, "s", jit_wu2021),
        ]
        print(f"{'scenario':<9} {'method':<26} {'wall [s]':>9} {'max error':>11} {'ratio to C ABI':>15}")
        for name, model, variant, sets, var, jit in cases:
            t_ref, y_ref = reference(model, variant, sets, var)
            t0 = time.perf_counter()
            res = simulate_fmu(f"{d}/{model}_{variant}.fmu", start_values=sets, stop_time=10.0, output_interval=1e-3, output=[var])
            t_fmpy = time.perf_counter() - t0
            e_fmpy = np.abs(res[var] - y_ref).max()
            rows = []
            for rtol in (1e-6, 1e-10):
                t_jit, ts, vj = run_jit(jit, rtol)
                rows.append((f"jitcdde (rtol {rtol:g})", t_jit, np.abs(vj - y_ref[1:]).max()))
            t_abi, e_abi = abi[name]
            for method, tt, ee in [("FMU, raw C ABI (Rust)", t_abi, e_abi), ("FMU through fmpy", t_fmpy, e_fmpy)] + rows:
                print(f"{name:<9} {method:<26} {tt:>9.3f} {ee:>11.2e} {tt / t_abi:>14.1f}x")


if __name__ == "__main__":
    main()
