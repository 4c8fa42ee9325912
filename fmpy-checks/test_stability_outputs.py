"""The FMUs' stability outputs (`stability.rightmost`, 1/s, and
`stability.critical_delay.<d>`, s), read through fmpy from both FMI
versions, against the CLI's `maglev analyze stability` and `maglev analyze
critical-delay` (over the range the FMU searches, [0, 100] s): the same
numbers to 1e-9, at initialisation and after a tunable gain changes between
steps."""

import json
import math
import shutil
import subprocess

import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from conftest import maglev_exe

CASES = [
    ("delayed_pd_paper", "delayed_pd", {"tau": 0.04}),
    ("delayed_pd_paper", "delayed_pd", {"tau": 0.05}),
    ("delayed_pd_paper", "delayed_pd", {"tau": 0.04, "kd": 80.0}),
    ("beam_mode", "beam_mode", {"kp": 1800.0}),
    ("aero_lift_paper", "aero_lift", {"t_p": 0.005}),
]


def cli(*args):
    r = subprocess.run([str(maglev_exe()), "analyze", *args, "--json"], capture_output=True, text=True, check=True)
    return json.loads(r.stdout)


def expected(model, sets, delays):
    s = [a for k, v in sets.items() for a in ("--set", f"{k}={v}")]
    out = {"stability.rightmost": cli("stability", model, *s)["rightmost"][0]}
    for d in delays:
        c = cli("critical-delay", model, "--delay", d, "--range", "0", "100", *s)["equilibrium_critical"]
        out[f"stability.critical_delay.{d}"] = math.inf if c is None else c
    return out


def close(a, b):
    return a == b or abs(a - b) <= 1e-9 * max(abs(b), 1e-12)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("fmu_id,model,sets", CASES)
def test_stability_outputs_equal_the_cli(fmus, fmus3, version, fmu_id, model, sets):
    path = (fmus if version == 2 else fmus3)[fmu_id]
    md = read_model_description(path)
    names = [v.name for v in md.modelVariables if v.name.startswith("stability.")]
    delays = [n.split(".", 2)[2] for n in names if n.startswith("stability.critical_delay.")]
    want = expected(model, sets, delays)
    assert sorted(want) == sorted(names)
    r = simulate_fmu(path, start_values=sets, stop_time=0.01, output_interval=1e-3, output=names)
    for n in names:
        assert (r[n] == r[n][0]).all(), f"{n} is constant over a run at fixed parameters"
        assert close(r[n][0], want[n]), (n, r[n][0], want[n])


@pytest.mark.parametrize("version", [2, 3])
def test_stability_outputs_follow_a_tunable_gain(fmus, fmus3, version):
    """delayed_pd: kd changed from 200 to 80 V s/m between steps; the next
    read gives the CLI's margin at kd = 80 (and the same at 200 before)."""
    path = (fmus if version == 2 else fmus3)["delayed_pd_paper"]
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [vr["stability.rightmost"], vr["stability.critical_delay.tau"]]
    where = extract(path)
    try:
        if version == 2:
            s = FMU2Slave(guid=md.guid, unzipDirectory=where, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="gain")
            s.instantiate()
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            get, set_ = s.getReal, s.setReal
        else:
            s = FMU3Slave(guid=md.guid, unzipDirectory=where, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="gain")
            s.instantiate()
            s.enterInitializationMode(startTime=0.0)
            get, set_ = s.getFloat64, s.setFloat64
        s.exitInitializationMode()
        before = get(outs)
        want = expected("delayed_pd", {}, ["tau"])
        assert close(before[0], want["stability.rightmost"]) and close(before[1], want["stability.critical_delay.tau"])
        t = 0.0
        for _ in range(10):
            s.doStep(t, 1e-3)
            t += 1e-3
        set_([vr["kd"]], [80.0])
        after = get(outs)
        want = expected("delayed_pd", {"kd": 80.0}, ["tau"])
        assert close(after[0], want["stability.rightmost"]) and close(after[1], want["stability.critical_delay.tau"]), (after, want)
        assert after[1] > before[1] * 1.2, "a smaller derivative gain tolerates a longer delay"
        s.doStep(t, 1e-3)
        assert get(outs) == after
        s.terminate()
        s.freeInstance()
    finally:
        shutil.rmtree(where, ignore_errors=True)
