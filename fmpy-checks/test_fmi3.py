"""The FMI 3.0 FMUs (`maglev fmu build --all --fmi 3`), checked by tools
nobody on this project wrote, and against their FMI 2.0 twins: the same
model, variables and integrator behind both ABIs of the one library."""

import ctypes
import os
import shutil
import subprocess
import sys
import pathlib
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import IDS


@pytest.mark.parametrize("fmu_id", IDS)
def test_fmpy_validate_reports_no_problem(fmus3, fmu_id):
    assert validate_fmu(fmus3[fmu_id]) == []


@pytest.mark.parametrize("fmu_id", IDS)
def test_fmutool_check_passes(fmus3, fmu_id):
    fmutool = pathlib.Path(sys.executable).with_name("fmutool")
    r = subprocess.run([str(fmutool), "-input", fmus3[fmu_id], "-check"], capture_output=True, text=True)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "compliant with FMI-3.0" in out and "No semantic error" in out, out


def test_model_description_as_fmpy_reads_it(fmus, fmus3):
    md = read_model_description(fmus3["beam_mode"])
    md2 = read_model_description(fmus["beam_mode"])
    assert md.fmiVersion == "3.0" and md.guid == md2.guid
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and not cs.hasEventMode
    # fmpy 0.3 reads FMI 3.0's providesDirectionalDerivatives by its FMI 2.0 name: read the XML
    xml = zipfile.ZipFile(fmus3["beam_mode"]).read("modelDescription.xml").decode()
    assert 'providesDirectionalDerivatives="true"' in xml
    names = {v.name: v for v in md.modelVariables}
    # the same Float64 variables by the same names and value references as the FMI 2.0 twin
    reals2 = {v.name: v.valueReference for v in md2.modelVariables if v.type == "Real"}
    assert {n: names[n].valueReference for n in reals2} == reals2
    assert names["time"].causality == "independent" and names["time"].type == "Float64"
    assert names["solver.method"].type == "Int32"
    vrs = [v.valueReference for v in md.modelVariables]
    assert len(vrs) == len(set(vrs)), "FMI 3.0 value references are unique across types"
    gap_type = names["gap"].declaredType
    assert gap_type.unit == "m" and gap_type.displayUnit == "mm" and gap_type.quantity == "Length"
    assert names["stability.rightmost"].declaredType.quantity == "GrowthRate"
    md_pd = read_model_description(fmus3["delayed_pd_paper"])
    tau_c = {v.name: v for v in md_pd.modelVariables}["stability.critical_delay.tau"]
    assert tau_c.declaredType.quantity == "Time" and tau_c.variability == "discrete" and tau_c.causality == "output"
    assert names["kp"].variability == "tunable" and names["N"].variability == "fixed"
    outputs = {u.variable.name: u.dependencies for u in md.outputs}
    assert outputs["delta"] == [], "a state has no direct feedthrough"
    assert {d.name for d in outputs["gap"]} == {"z_h"}


@pytest.mark.parametrize("fmu_id", IDS)
def test_binaries_in_fmi3_platform_folders(fmus3, fmu_id):
    names = set(zipfile.ZipFile(fmus3[fmu_id]).namelist())
    assert f"binaries/x86_64-linux/{fmu_id}.so" in names
    if os.environ.get("MAGLEV_WIN64_REQUIRED"):
        assert f"binaries/x86_64-windows/{fmu_id}.dll" in names, sorted(names)
    platforms = {n.split("/")[1] for n in names if n.startswith("binaries/")}
    assert platforms <= {"x86_64-linux", "x86_64-windows"}, platforms


@pytest.mark.parametrize("fmu_id", IDS)
def test_trajectory_equals_the_fmi2_twin(fmus, fmus3, fmu_id):
    """fmpy simulates both versions from the same disturbed start: the
    trajectories agree to 1e-12 relative (and they move)."""
    md = read_model_description(fmus3[fmu_id])
    offsets = [v.name for v in md.modelVariables if v.name.startswith("start_offset.")]
    start = {offsets[0]: 1e-4}
    runs = [simulate_fmu(f, stop_time=0.5, output_interval=1e-3, start_values=start) for f in (fmus[fmu_id], fmus3[fmu_id])]
    a, b = runs
    assert np.array_equal(a["time"], b["time"])
    names = [n for n in a.dtype.names if n != "time"]
    moved = False
    for n in names:
        same = a[n] == b[n]  # an infinite critical delay equals only itself
        if not same.all():
            scale = max(np.abs(a[n][np.isfinite(a[n])]).max(initial=0.0), 1e-300)
            assert np.abs(a[n] - b[n])[~same].max() <= 1e-12 * scale, n
        moved |= np.ptp(a[n]) > 0
    assert moved, "the disturbed start moves the trajectory"


def vrs(md, names):
    byname = {v.name: v.valueReference for v in md.modelVariables}
    return [byname[n] for n in names]


def test_serialised_state_continues_identically_in_a_new_instance(fmus3):
    path = fmus3["delayed_pd_paper"]
    md = read_model_description(path)
    where = extract(path)
    try:
        def slave(name):
            s = FMU3Slave(guid=md.guid, unzipDirectory=where, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            s.instantiate()
            return s

        za, gap = vrs(md, ["za", "gap"])
        a = slave("a")
        a.enterInitializationMode(startTime=0.0)
        a.setFloat64([za], [1e-3])
        a.exitInitializationMode()
        t = 0.0
        for _ in range(300):
            a.doStep(t, 1e-3)
            t += 1e-3
        state = a.getFMUState()
        blob = a.serializeFMUState(state)
        first = []
        for k in range(300):
            a.doStep(t + k * 1e-3, 1e-3)
            first.append(a.getFloat64([za, gap]))
        b = slave("b")
        b.setFMUState(b.deserializeFMUState(blob))
        second = []
        for k in range(300):
            b.doStep(t + k * 1e-3, 1e-3)
            second.append(b.getFloat64([za, gap]))
        assert first == second
        a.setFMUState(state)
        third = [a.doStep(t + k * 1e-3, 1e-3) and None or a.getFloat64([za, gap]) for k in range(300)]
        assert first == third
        a.freeFMUState(state)
        for s in (a, b):
            s.terminate()
            s.freeInstance()
    finally:
        shutil.rmtree(where, ignore_errors=True)


def test_a_closing_gap_is_a_discard_with_terminate_simulation(fmus3):
    """wang2007 at tau = 0.05 s from za = 1 mm: the gap closes between 8 and 9 s
    (as in the FMI 2.0 test); fmi3DoStep answers fmi3Discard, sets
    terminateSimulation, gives the last valid time and logs the reason."""
    path = fmus3["delayed_pd_paper"]
    md = read_model_description(path)
    where = extract(path)
    messages = []
    try:
        s = FMU3Slave(guid=md.guid, unzipDirectory=where, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="gap")
        s.instantiate(loggingOn=True, logMessage=lambda env, status, category, message: messages.append(message))
        tau, za, t_vr = vrs(md, ["tau", "za", "time"])
        s.enterInitializationMode(startTime=0.0)
        s.setFloat64([tau, za], [0.05, 1e-3])
        s.exitInitializationMode()
        flags = [ctypes.c_bool() for _ in range(3)]
        last = ctypes.c_double()
        t, status = 0.0, 0
        while t < 20.0 and status == 0:
            status = s.dll.fmi3DoStep(s.component, ctypes.c_double(t), ctypes.c_double(1e-3), ctypes.c_bool(True),
                                      *(ctypes.byref(f) for f in flags), ctypes.byref(last))
            t += 1e-3
        assert status == 2, status  # fmi3Discard
        assert flags[1].value and not flags[0].value and not flags[2].value
        assert 8.0 < last.value < 9.0 and last.value <= t
        assert s.getFloat64([t_vr]) == [last.value]
        assert any(b"reached the guideway" in m for m in messages), messages
        s.terminate()
        s.freeInstance()
    finally:
        shutil.rmtree(where, ignore_errors=True)
