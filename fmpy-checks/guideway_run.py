"""One car over 1 km of random guideway in libcosim (`maglev ssp build
--track irregularity`, 100 m/s, 10 s at 1 ms), at beam_mode's default gains
and with the derivative gain raised: the ride report of each (`maglev ride`)
as markdown, and a picture of the gap and the body's acceleration over the
distance with the rail profile's Welch estimate against its spectrum.

    .venv/bin/python fmpy-checks/guideway_run.py [--write docs/guideway.md] [--plot docs/guideway.png]
"""

import argparse
import json
import os
import subprocess
import tempfile

import numpy as np

import ssp_run
from conftest import maglev_exe

SPEED, STOP, STEP = 100.0, 10.0, 1e-3
RUNS = [("default gains (k_p = 1650 V/m, k_d = 100 V s/m)", []), ("k_d = 150 V s/m", ["--set", "magnet.kd=150"])]
COLS = [(f"car1_magnet{j}", "gap") for j in (1, 2, 3, 4)] + [("car1_body", "a_c"), ("car1_track", "z_h1")]


def run(tmp, name, sets):
    ssp = os.path.join(tmp, name + ".ssp")
    subprocess.run([str(maglev_exe()), "ssp", "build", "--track", "irregularity", "--speed", str(SPEED), "--stop",
                    str(STOP), "--platforms", "linux64", "--out", ssp, *sets], check=True, capture_output=True)
    r, failed = ssp_run.libcosim(ssp, STOP, STEP, COLS)
    assert failed is None, f"{name}: a step failed at {failed} s"
    r = {k: v[1:] for k, v in r.items()}  # from the first communication point on
    csv = os.path.join(tmp, name + ".csv")
    np.savetxt(csv, np.column_stack([r["time"]] + [r[c] for c in COLS]), delimiter=",", comments="", fmt="%.17g",
               header=",".join(["time"] + [f"{c}.{v}" for c, v in COLS]))
    out = subprocess.run([str(maglev_exe()), "ride", csv, "--json"], check=True, capture_output=True, text=True)
    return r, json.loads(out.stdout)


def welch(z, dx, seg):
    """One-sided Welch estimate in angular wavenumber (Hann, half overlap)."""
    m = int(seg / dx)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(m) / m)
    starts = range(0, len(z) - m + 1, m // 2)
    p = np.mean([np.abs(np.fft.rfft((z[s:s + m] - z[s:s + m].mean()) * w)) ** 2 for s in starts], axis=0)
    omega = 2 * np.pi * np.fft.rfftfreq(m, dx)
    return omega, p * dx / (np.pi * np.sum(w**2))


def german(omega, a=4.032e-7, oc=0.8246, orr=0.0206):
    return a * oc**2 / ((omega**2 + orr**2) * (omega**2 + oc**2))


def table(report):
    (car,) = report["cars"]
    rows = ["| signal | mean | RMS | min (at) | W_k-weighted RMS | Sperling Wz |", "|---|---|---|---|---|---|"]
    for g in car["gaps"]:
        rows.append(f"| `{g['column']}` | {1e3 * g['mean_m']:.3f} mm | {1e3 * g['rms_m']:.3f} mm | "
                    f"{1e3 * g['min_m']:.3f} mm ({g['t_min_s']:.3f} s) | | |")
    for c in car["comfort"]:
        rows.append(f"| `{c['column']}` | | {c['rms_m_s2']:.4f} m/s^2 | | {c['weighted_rms_m_s2']:.4f} m/s^2 | "
                    f"{c['sperling_wz']:.3f} |")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write")
    ap.add_argument("--plot")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="maglev-guideway-")
    results = [(label, *run(tmp, f"run{k}", sets)) for k, (label, sets) in enumerate(RUNS)]
    lines = [
        "# One car over 1 km of random guideway: one run of `fmpy-checks/guideway_run.py`",
        "",
        f"`maglev ssp build --track irregularity` (seed 1, German high-speed low-interference spectrum, 1-300 m), "
        f"{SPEED:g} m/s for {STOP:g} s in libcosim at {STEP * 1e3:g} ms steps; the ride report of `maglev ride`.",
    ]
    for label, _, rep in results:
        lines += ["", f"## {label}", ""] + table(rep)
    text = "\n".join(lines) + "\n"
    print(text)
    if a.write:
        with open(a.write, "w") as f:
            f.write(text)
    if a.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(3, 1, figsize=(9, 9))
        for label, r, _ in results:
            x = SPEED * r["time"]
            ax[0].plot(x, 1e3 * r[("car1_magnet1", "gap")], lw=0.8, label=f"gap of magnet 1, {label}")
            ax[1].plot(x, r[("car1_body", "a_c")], lw=0.6, label=label)
        r0 = results[0][1]
        ax[0].plot(SPEED * r0["time"], 1e3 * r0[("car1_track", "z_h1")], "k", lw=0.6, label="rail profile under point 1")
        ax[0].set(xlabel="distance [m]", ylabel="[mm]", title="gap and rail profile (downwards)")
        ax[1].set(xlabel="distance [m]", ylabel="a_c [m/s^2]", title="body's vertical acceleration")
        z = r0[("car1_track", "z_h1")][int(1.0 / STEP):]  # past the run-in
        omega, s = welch(z, SPEED * STEP, 200.0)
        keep = (omega > 0.03) & (omega < 6.0)
        ax[2].loglog(omega[keep], s[keep], lw=0.8, label="Welch estimate of the rail profile (900 m, 200 m segments)")
        ax[2].loglog(omega[keep], german(omega[keep]), "k--", label="S(Omega), German low interference")
        ax[2].set(xlabel="Omega [rad/m]", ylabel="S [m^2/(rad/m)]", title="the profile's spectrum")
        for x in ax:
            x.legend(fontsize=8)
            x.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(a.plot, dpi=90)


if __name__ == "__main__":
    main()
