"""Runs a vehicle SSP (`maglev ssp build`) in libcosim and, for comparison,
the same system in a fmpy master loop with the same Jacobi scheme.

Both return {(component, variable): array} sampled at every communication
point, "time" included, and the time of the first failed step (None if none).

    python fmpy-checks/ssp_run.py VEHICLE.ssp [--stop 3] [--step 1e-3] [--plot docs/vehicle_ssp.png]
"""

import argparse
import shutil
import zipfile
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
}


def read_system(ssp):
    """Components (name -> (source, {parameter: value})) and connections
    ((from component, from variable), (to component, to variable)) of the SSD."""
    with zipfile.ZipFile(ssp) as z:
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    comps, conns = {}, []
    for c in root.iter(f"{{{NS['ssd']}}}Component"):
        values = {p.get("name"): float(p.find("ssv:Real", NS).get("value")) for p in c.iter(f"{{{NS['ssv']}}}Parameter")}
        comps[c.get("name")] = (c.get("source"), values)
    for k in root.iter(f"{{{NS['ssd']}}}Connection"):
        conns.append(((k.get("startElement"), k.get("startConnector")), (k.get("endElement"), k.get("endConnector"))))
    return comps, conns


def libcosim(ssp, stop, step, record, level=None):
    """libcosim (libcosimpy) from the SSP file, fixed step `step` s."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    if level is not None:
        log_output_level(CosimLogLevel[level])
    ns = int(round(step * 1e9))
    ex = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=ns)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    index = {i.name.decode(): i.index for i in ex.slave_infos()}
    refs = {}
    for comp, var in record:
        vr = {v.name.decode(): v.reference for v in ex.slave_variables(index[comp])}
        refs[(comp, var)] = (index[comp], vr[var])
    n = int(round(stop / step))
    out = {key: np.full(n + 1, np.nan) for key in record}
    out["time"] = np.arange(n + 1) * step
    failed = None
    # the first step() initialises the system (no values before it): row 0 stays NaN
    for k in range(1, n + 1):
        if not ex.step():
            failed = (k - 1) * step
            out = {key: v[:k] for key, v in out.items()}
            break
        for key, (i, vr) in refs.items():
            out[key][k] = obs.last_real_values(i, [vr])[0]
    return out, failed


def _callbacks():
    """fmpy's callbacks with a logger that stays alive. fmpy routes every FMU's
    log calls through one C proxy that keeps the logger of the last
    simulate_fmu(logger=...) call; once that Python function is freed, the next
    FMU that logs (a discard's warning, say) calls freed memory and the process
    dies. A proxy re-armed with a module-level logger avoids it."""
    from ctypes import byref

    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE, printLogMessage)
    from fmpy.logging import addLoggerProxy

    global _CALLBACKS
    if _CALLBACKS is None:
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(printLogMessage)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        _CALLBACKS = cb
    addLoggerProxy(byref(_CALLBACKS))
    return _CALLBACKS


_CALLBACKS = None


def fmpy_loop(ssp, stop, step, record):
    """The same system in a fmpy master loop: every FMU steps from t to t + h,
    then every connection is copied (Jacobi); the SSD's parameter values are
    set before initialisation."""
    from fmpy import extract, read_model_description
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import FMU2Slave

    comps, conns = read_system(ssp)
    work = tempfile.mkdtemp(prefix="maglev-ssp-")
    with zipfile.ZipFile(ssp) as z:
        z.extractall(work)
    units = {}
    for name, (source, values) in comps.items():
        md = read_model_description(f"{work}/{source}", validate=False)
        d = extract(f"{work}/{source}")
        vr = {v.name: v.valueReference for v in md.modelVariables}
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate(callbacks=_callbacks())
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        if values:
            s.setReal([vr[k] for k in values], list(values.values()))
        units[name] = (s, vr, d)
    get = lambda c, v: units[c][0].getReal([units[c][1][v]])[0]

    def exchange():
        vals = [get(*a) for a, _ in conns]
        for (_, (c, v)), x in zip(conns, vals):
            units[c][0].setReal([units[c][1][v]], [x])

    exchange()
    for s, _, _ in units.values():
        s.exitInitializationMode()
    n = int(round(stop / step))
    out = {key: np.zeros(n + 1) for key in list(record) + ["time"]}

    def sample(k):
        out["time"][k] = k * step
        for c, v in record:
            out[(c, v)][k] = get(c, v)

    sample(0)
    failed = None
    for k in range(n):
        try:
            for s, _, _ in units.values():
                s.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
        except FMICallException:
            failed = k * step
            out = {key: v[: k + 1] for key, v in out.items()}
            break
        # sampled before the exchange, as libcosim's observer reads them: an
        # output that depends on an input (a gap on the rail input) still sees
        # the input of the step just taken
        sample(k + 1)
        exchange()
    for s, _, d in units.values():
        s.terminate()
        s.freeInstance()
        shutil.rmtree(d, ignore_errors=True)
    shutil.rmtree(work, ignore_errors=True)
    return out, failed


def plot(ssp, out, stop=3.0, step=1e-3):
    """The connections of one car and a rail-step run in libcosim, as one picture."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    rec = [(f"car1_magnet{j}", "gap") for j in (1, 2, 3, 4)] + [("car1_body", "z_c"), ("car1_body", "theta")]
    r, failed = libcosim(ssp, stop, step, rec)
    fig = plt.figure(figsize=(12, 4.6), constrained_layout=True)
    grid = fig.add_gridspec(2, 2, width_ratios=[1.15, 1])
    ax = fig.add_subplot(grid[:, 0])
    ax.set_axis_off()
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 7.2)

    def box(x, y, w, h, text, color):
        ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.05", fc=color, ec="k"))
        ax.text(x + w / 2, y + h / 2, text, ha="center", va="center", fontsize=8)

    box(1.0, 5.6, 8.0, 1.1, "car1_body (car_body.fmu)\nheave z_c, pitch theta; springs k_s, dampers c_s", "#dbe9f6")
    for j in range(4):
        x = 1.0 + 2.05 * j
        box(x, 2.9, 1.9, 1.2, f"car1_magnet{j + 1}\n(beam_mode.fmu)\nF_ext0 = M g / 4", "#fde2c8")
        ax.annotate("", xy=(x + 0.55, 5.55), xytext=(x + 0.55, 4.15), arrowprops=dict(arrowstyle="->"))
        ax.text(x + 0.6, 4.85, f"z, dz\n-> z_m{j + 1}, dz_m{j + 1}", fontsize=6.5)
        ax.annotate("", xy=(x + 1.45, 4.15), xytext=(x + 1.45, 5.55), arrowprops=dict(arrowstyle="->", color="tab:blue"))
        ax.text(x + 1.05, 4.25, f"F{j + 1}\n-> F_ext", fontsize=6.5, color="tab:blue")
        ax.annotate("", xy=(x + 0.95, 2.85), xytext=(x + 0.95, 1.55), arrowprops=dict(arrowstyle="->", color="tab:green"))
        ax.text(x + 1.0, 2.05, f"z_h{j + 1}, dz_h{j + 1}\n-> z_h, dz_h", fontsize=6.5, color="tab:green")
    box(1.0, 0.4, 8.0, 1.1, "car1_track (rail_step.fmu): a 1 mm step reached at t_step = 1 s,\npoint j later by (x_1 - x_j)/v", "#dff2df")
    ax.set_title("one car of `maglev ssp build`: 6 FMUs, 20 connections", fontsize=10)
    t = r["time"]
    g = fig.add_subplot(grid[0, 1])
    for j in (1, 2, 3, 4):
        g.plot(t, r[(f"car1_magnet{j}", "gap")] * 1e3, lw=0.9, label=f"magnet {j}")
    g.set(ylabel="air gap [mm]", title="rail step in libcosim (beam_mode, default gains)")
    g.legend(fontsize=7, ncol=2, loc="upper right")
    b = fig.add_subplot(grid[1, 1], sharex=g)
    b.plot(t, r[("car1_body", "z_c")] * 1e3, label="body heave z_c [mm]")
    b.plot(t, r[("car1_body", "theta")] * 1e3, label="body pitch theta [mrad]")
    b.set(xlabel="time [s]")
    b.legend(fontsize=7)
    fig.savefig(out, dpi=110)
    return failed


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ssp")
    ap.add_argument("--stop", type=float, default=3.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--level", default=None, help="libcosim log level (TRACE ... FATAL)")
    ap.add_argument("--plot", help="draw the connections and the run to this PNG")
    a = ap.parse_args()
    if a.plot:
        print("failed at", plot(a.ssp, a.plot, a.stop, a.step), "; wrote", a.plot)
    else:
        rec = [("car1_magnet1", "gap"), ("car1_magnet4", "gap")]
        r, failed = libcosim(a.ssp, a.stop, a.step, rec, a.level)
        print("libcosim: failed at", failed, "last gaps", [r[k][-1] for k in rec])
