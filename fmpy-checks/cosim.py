"""Co-simulation of a car body (a pythonfmu FMU, vehicle/Vehicle.py) on two
levitation points (this project's beam_mode FMU, one instance each), with a
fmpy master loop (Jacobi: every FMU steps, then the connections are copied).

Connections, per levitation point i = 1 (front), 2 (rear):
    beam_mode_i.z   -> Vehicle.z_m<i>    magnet position, m (downwards)
    beam_mode_i.dz  -> Vehicle.dz_m<i>   magnet velocity, m/s
    Vehicle.F_<i>   -> beam_mode_i.F_ext suspension force on the magnet, N (downwards)
    track           -> beam_mode_i.z_h, dz_h   rail step of `bump` m at t_bump (front), t_bump + 0.05 s (rear)

    python fmpy-checks/cosim.py [--out docs/cosim.png]   (runs and plots)
"""

import argparse
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

HERE = pathlib.Path(__file__).resolve().parent


def build_vehicle(out_dir):
    exe = pathlib.Path(sys.executable).with_name("pythonfmu")
    subprocess.run([str(exe), "build", "-f", str(HERE / "vehicle" / "Vehicle.py"), "-d", str(out_dir)], check=True, capture_output=True)
    return os.path.join(out_dir, "Vehicle.fmu")


class Unit:
    def __init__(self, path, name, params):
        self.md = read_model_description(path, validate=False)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.s.instantiate()
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        self.set(params)

    def set(self, values):
        if values:
            self.s.setReal([self.vr[k] for k in values], list(values.values()))

    def get(self, names):
        return dict(zip(names, self.s.getReal([self.vr[n] for n in names])))

    def close(self):
        self.s.terminate()
        self.s.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def run(beam_fmu, vehicle_fmu, h=1e-3, stop=3.0, kp=1650.0, kd=200.0, bump=1e-3, t_bump=1.0, magnet_mass=250.0, body_mass=1000.0):
    """Returns a dict of arrays (time, gap_1, gap_2, force_1, force_2, z_b,
    theta, F_1, F_2) up to the stop time or to the last communication point
    before a magnet FMU reported fmi2Discard (then `failed_at` is that time)."""
    from fmpy.fmi1 import FMICallException
    # the magnets are biased for their share of the body weight (F_ext0)
    params = {"m": magnet_mass, "kp": kp, "kd": kd, "F_ext0": 0.5 * body_mass * 9.81}
    mags = [Unit(beam_fmu, f"magnet{i}", params) for i in (1, 2)]
    veh = Unit(vehicle_fmu, "vehicle", {})
    for i, m in enumerate(mags, 1):
        x = m.get(["z", "dz"])
        veh.set({f"z_m{i}": x["z"], f"dz_m{i}": x["dz"]})
    veh.s.exitInitializationMode()
    f = veh.get(["F_1", "F_2"])
    for i, m in enumerate(mags, 1):
        m.set({"F_ext": f[f"F_{i}"]})
        m.s.exitInitializationMode()
    n = int(round(stop / h))
    out = {k: np.zeros(n + 1) for k in ["time", "gap_1", "gap_2", "force_1", "force_2", "z_b", "theta", "F_1", "F_2"]}

    def record(k, t):
        out["time"][k] = t
        for i, m in enumerate(mags, 1):
            y = m.get(["gap", "force"])
            out[f"gap_{i}"][k], out[f"force_{i}"][k] = y["gap"], y["force"]
        v = veh.get(["z_b", "theta", "F_1", "F_2"])
        for key in ["z_b", "theta", "F_1", "F_2"]:
            out[key][k] = v[key]

    record(0, 0.0)
    out["failed_at"] = None
    for k in range(n):
        t = k * h
        for i, m in enumerate(mags, 1):
            t_i = t_bump + 0.05 * (i - 1)
            m.set({"z_h": bump if t >= t_i - 1e-12 else 0.0})
        try:
            for u in mags + [veh]:
                u.s.doStep(t, h)
        except FMICallException:
            out["failed_at"] = t
            for key in out:
                if key != "failed_at":
                    out[key] = out[key][: k + 1]
            break
        # Jacobi exchange at the new communication point
        xs = [m.get(["z", "dz"]) for m in mags]
        fv = veh.get(["F_1", "F_2"])
        for i, (m, x) in enumerate(zip(mags, xs), 1):
            veh.set({f"z_m{i}": x["z"], f"dz_m{i}": x["dz"]})
            m.set({"F_ext": fv[f"F_{i}"]})
        record(k + 1, (k + 1) * h)
    for u in mags + [veh]:
        u.close()
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="docs/cosim.png")
    ap.add_argument("--beam", default=None, help="beam_mode.fmu (default: built with target/release/maglev)")
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="maglev-cosim-")
    beam = a.beam
    if beam is None:
        exe = HERE.parent / "target" / "release" / "maglev"
        subprocess.run([str(exe), "fmu", "build", "beam_mode", "--out", tmp], check=True, capture_output=True, cwd=HERE.parent)
        beam = os.path.join(tmp, "beam_mode.fmu")
    veh = build_vehicle(tmp)
    stable = run(beam, veh, kp=1650.0, stop=4.0)
    unstable = run(beam, veh, kp=4500.0, stop=4.0)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for res, label in [(stable, "k_p = 1650 V/m"), (unstable, "k_p = 4500 V/m (gap closes)")]:
        ax[0].plot(res["time"], res["gap_1"] * 1e3, label=f"front gap, {label}")
        ax[1].plot(res["time"], (res["force_1"] + res["force_2"]) / 1e3, label=f"levitation force, {label}")
        if res["failed_at"] is not None:
            ax[0].plot([res["time"][-1]], [res["gap_1"][-1] * 1e3], "kx")
    ax[1].axhline((2 * 250.0 + 1000.0) * 9.81 / 1e3, color="k", lw=0.8, ls="--", label="weight of body and magnets")
    ax[0].set_ylabel("gap [mm]")
    ax[1].set_ylabel("force [kN]")
    ax[1].set_xlabel("time [s]")
    ax[0].set_title("Car body (pythonfmu) on two beam_mode FMUs (k_d = 200 V s/m); 1 mm rail step at 1 s / 1.05 s", fontsize=10)
    for x in ax:
        x.legend(fontsize=7)
        x.grid(alpha=0.3)
    fig.tight_layout()
    os.makedirs(os.path.dirname(a.out) or ".", exist_ok=True)
    fig.savefig(a.out, dpi=110)
    print(a.out)


if __name__ == "__main__":
    main()
