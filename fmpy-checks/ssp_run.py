"""Runs a vehicle SSP (`maglev ssp build`) in libcosim and, for comparison,
the same system in a fmpy master loop with the same Jacobi scheme.

Both return {(component, variable): array} sampled at every communication
point, "time" included, and the time of the first failed step (None if none).

    python fmpy-checks/ssp_run.py VEHICLE.ssp [--stop 3] [--step 1e-3]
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


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("ssp")
    ap.add_argument("--stop", type=float, default=3.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--level", default=None, help="libcosim log level (TRACE ... FATAL)")
    a = ap.parse_args()
    rec = [("car1_magnet1", "gap"), ("car1_magnet4", "gap")]
    r, failed = libcosim(a.ssp, a.stop, a.step, rec, a.level)
    print("libcosim: failed at", failed, "last gaps", [r[k][-1] for k in rec])
