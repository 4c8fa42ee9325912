"""Benchmark of a vehicle in libcosim: a train of 4 cars x 4 magnets (24
FMUs: per car a body, a track input and four beam_mode magnets), simulated
seconds per wall second, and the cost per FMU step against a single
beam_mode FMU stepped by libcosim in the same run; then the same train over
2 km of random guideway (`--track irregularity`, 20 s at 100 m/s).

    .venv/bin/python fmpy-checks/bench_ssp.py [--cars 4] [--stop 3] [--guideway 2000] [--write docs/ssp-bench.md]
"""

import argparse
import os
import subprocess
import tempfile
import time

from conftest import maglev_exe


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cars", type=int, default=4)
    ap.add_argument("--stop", type=float, default=3.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--guideway", type=float, default=2000.0, help="length of random guideway, m (at 100 m/s)")
    ap.add_argument("--write")
    a = ap.parse_args()
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.ERROR)
    tmp = tempfile.mkdtemp(prefix="maglev-bench-ssp-")
    ssp = os.path.join(tmp, "train.ssp")
    subprocess.run([str(maglev_exe()), "ssp", "build", "--cars", str(a.cars), "--out", ssp, "--platforms", "linux64"],
                   check=True, capture_output=True)
    subprocess.run([str(maglev_exe()), "fmu", "build", "beam_mode", "--out", tmp, "--platforms", "linux64"],
                   check=True, capture_output=True)
    ns = int(round(a.step * 1e9))
    n = int(round(a.stop / a.step))

    ex = CosimExecution.from_ssp_file(ssp_path=ssp, step_size=ns)
    fmus = ex.num_slaves()
    ex.step()  # initialisation and the first step, not timed
    t0 = time.perf_counter()
    for _ in range(n - 1):
        assert ex.step()
    train = time.perf_counter() - t0

    one = CosimExecution.from_step_size(ns)
    one.add_local_slave(CosimLocalSlave(fmu_path=os.path.join(tmp, "beam_mode.fmu"), instance_name="magnet"))
    one.step()
    t0 = time.perf_counter()
    for _ in range(n - 1):
        assert one.step()
    single = time.perf_counter() - t0

    # the train over random guideway: every car's track an `irregularity`
    g_ssp = os.path.join(tmp, "guideway.ssp")
    g_stop = a.guideway / 100.0
    subprocess.run([str(maglev_exe()), "ssp", "build", "--cars", str(a.cars), "--track", "irregularity", "--speed", "100",
                    "--stop", str(g_stop), "--out", g_ssp, "--platforms", "linux64"], check=True, capture_output=True)
    g = CosimExecution.from_ssp_file(ssp_path=g_ssp, step_size=ns)
    g_n = int(round(g_stop / a.step))
    g.step()
    t0 = time.perf_counter()
    for _ in range(g_n - 1):
        assert g.step(), "a step of the train over the random guideway failed"
    guideway = time.perf_counter() - t0

    per_train = train / ((n - 1) * fmus)
    per_single = single / (n - 1)
    lines = [
        f"# Vehicle benchmark: one run of `fmpy-checks/bench_ssp.py` ({os.cpu_count()} cores)",
        "",
        f"libcosim (libcosimpy 0.0.6), fixed step {a.step * 1e3:g} ms, {n - 1} timed steps ({a.stop:g} s, initialisation excluded).",
        "",
        "| system | FMUs | wall [s] | simulated s per wall s | per FMU step [us] | ratio to the single FMU |",
        "|---|---|---|---|---|---|",
        f"| one beam_mode FMU | 1 | {single:.3f} | {a.stop / single:.1f} | {per_single * 1e6:.1f} | 1 |",
        f"| train: {a.cars} cars x 4 magnets | {fmus} | {train:.3f} | {a.stop / train:.2f} | {per_train * 1e6:.1f} | {per_train / per_single:.2f} |",
        "",
        f"The same train over {a.guideway / 1000:g} km of random guideway (`--track irregularity`, 100 m/s, "
        f"{g_n - 1} timed steps of {a.step * 1e3:g} ms; each track FMU evaluates 2048 harmonics at its four points "
        "every step):",
        "",
        "| system | FMUs | simulated [s] | wall [s] | real-time factor (simulated s per wall s) |",
        "|---|---|---|---|---|",
        f"| train over random guideway | {g.num_slaves()} | {g_stop:g} | {guideway:.2f} | {g_stop / guideway:.2f} |",
    ]
    print("\n".join(lines))
    if a.write:
        with open(a.write, "w") as f:
            f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
