"""Benchmark of parameter studies: points per second of a sweep on a Dask
LocalCluster of 1 and 2 worker processes against the same points in this
process (rayon on every core, and one core), in one run.

    .venv/bin/python python/bench_sweep.py [--points 10000] [--write docs/sweep-bench.md]

Two analyses: "stability" of beam_mode over (k_p, k_d) (about 5 us a point:
the sweep's own cost shows) and the critical delay t_p of aero_lift's
equilibrium over (k_p, k_d) (tens of ms a point: the analysis dominates).
From the measured rates it estimates what a 10^6-point study costs on N
workers: per point the worker's time, per task the scheduler's.
"""

import argparse
import math
import os
import platform
import sys
import time

import numpy as np

import maglev


def timed(f, repeat=3):
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=10_000, help="points of the stability sweep (a square grid)")
    ap.add_argument("--delays", type=int, default=144, help="points of the critical-delay sweep (a square grid)")
    ap.add_argument("--write", help="also write the table as Markdown to this file")
    a = ap.parse_args()
    from dask.distributed import Client, LocalCluster

    side = int(round(math.sqrt(a.points)))
    kps, kds = np.linspace(1000.0, 3000.0, side), np.linspace(10.0, 300.0, side)
    grid = {"kd": kds, "kp": kps}
    dside = int(round(math.sqrt(a.delays)))
    dgrid = {"kd": np.linspace(10.0, 40.0, dside), "kp": np.linspace(1500.0, 3000.0, dside)}
    delay_args = dict(model="aero_lift", delay="t_p", forcing="none")
    lines = []

    def say(s=""):
        print(s, flush=True)
        lines.append(s)

    say(f"# Sweep benchmark: one run of `python/bench_sweep.py` ({os.cpu_count()} cores, Python "
        f"{platform.python_version()})")
    say()
    say("Points per second (best of 3; LocalCluster started before timing, 1 thread per worker).")
    say()
    table = {"stability": [], "delay": []}
    rates = {}
    n = side * side
    t_rayon, chart = timed(lambda: maglev.stability_region("beam_mode", "kp", kps, "kd", kds))
    m = maglev.Model("beam_mode")
    flat = [v for kd in kds for kp in kps for v in (kd, kp)]
    t_serial, _ = timed(lambda: maglev._native.stability_points(m._native, [], ["kd", "kp"], flat))
    table["stability"].append(f"| stability, beam_mode | {n} | in process, rayon | {t_rayon:.4f} | {n / t_rayon:.0f} | 1 |")
    table["stability"].append(f"| stability, beam_mode | {n} | in process, 1 core | {t_serial:.4f} | "
                              f"{n / t_serial:.0f} | {t_rayon / t_serial:.2f} |")
    dpts = [(kd, kp) for kd in dgrid["kd"] for kp in dgrid["kp"]]
    t_dserial, _ = timed(lambda: [maglev.critical_delay("aero_lift", "t_p", forcing="none",
                                                         set={"kd": kd, "kp": kp}) for kd, kp in dpts], repeat=1)
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as c, \
                Client(c) as client:
            maglev.sweep("stability", {"kp": [1000.0]}, client=client, model="beam_mode", progress=False)  # warm
            t, df = timed(lambda: maglev.sweep("stability", grid, client=client, model="beam_mode", progress=False))
            assert (df.stable.values.reshape(side, side) == chart).all()
            tasks = math.ceil(n / max(1, math.ceil(n / (8 * workers))))
            rates[("stability", workers)] = (n / t, tasks, t)
            table["stability"].append(f"| stability, beam_mode | {n} | Dask, {workers} worker{'s' * (workers > 1)} | "
                                      f"{t:.4f} | {n / t:.0f} | {t_rayon / t:.3f} |")
            t, df = timed(lambda: maglev.sweep("critical_delay", dgrid, client=client, progress=False,
                                               **delay_args), repeat=1)
            assert df.error.isna().all()
            rates[("delay", workers)] = (len(dpts) / t, None, t)
            table["delay"].append(f"| critical delay, aero_lift | {len(dpts)} | Dask, {workers} "
                                  f"worker{'s' * (workers > 1)} | {t:.3f} | {len(dpts) / t:.1f} | {t_dserial / t:.2f} |")
    table["delay"].insert(0, f"| critical delay, aero_lift | {len(dpts)} | in process, 1 core | {t_dserial:.3f} | "
                             f"{len(dpts) / t_dserial:.1f} | 1 |")
    say("| analysis | points | where | time [s] | points/s | ratio to the first row of its analysis |")
    say("|---|---|---|---|---|---|")
    for row in table["stability"] + table["delay"]:
        say(row)
    say()
    # a 10^6-point study on N workers in tasks of 1000 points: per point the
    # critical-delay analysis' time on one worker (the sweep on 1 worker, which
    # the analysis dominates), per task the overhead measured on the stability
    # sweep (1 worker: its time less the points' serial time, per task); both
    # shared by the N workers (1000 tasks are far from the scheduler's limit)
    per_point = 1.0 / rates[("delay", 1)][0]
    r1, tasks1, t1 = rates[("stability", 1)]
    per_task = max(0.0, (t1 - t_serial) / tasks1)
    per_stable = t_serial / n
    say("What a 10^6-point study costs on N workers, estimated from these rates: per point the "
        f"analysis' time on one worker ({per_point * 1e3:.1f} ms a critical delay, {per_stable * 1e6:.1f} us a "
        f"stability verdict), per task of 1000 points the {per_task * 1e3:.1f} ms the sweep adds (dispatch, "
        "moving the chunk and its results), both shared by the N workers; a cluster's start-up and "
        "network are not included.")
    say()
    say("| workers N | critical delay, 10^6 points | stability, 10^6 points |")
    say("|---|---|---|")
    tasks = 1e6 / 1000
    for workers in (1, 2, 16, 64, 256):
        td = (1e6 * per_point + tasks * per_task) / workers
        ts = (1e6 * per_stable + tasks * per_task) / workers
        say(f"| {workers} | {td / 3600:.3f} h | {ts:.2f} s |")
    if a.write:
        with open(a.write, "w") as f:
            f.write("\n".join(lines) + "\n")
        print(f"wrote {a.write}", file=sys.stderr)


if __name__ == "__main__":
    main()
