"""Bad use through fmpy gets an FMI error, not a crash of the Python
process: each case runs in a subprocess whose exit and output are checked."""

import subprocess
import sys
import textwrap

import pytest

PRELUDE = textwrap.dedent("""
    import math, sys
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi1 import FMICallException
    path = sys.argv[1]
    md = read_model_description(path)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    s.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    def expect_error(f, *args):
        try:
            f(*args)
        except FMICallException as e:
            print("ERROR", e.status)
            return
        print("NO ERROR")
        sys.exit(3)
""")

CASES = {
    "step before initialisation": "expect_error(s.doStep, 0.0, 1e-3)",
    "unknown value reference": "expect_error(s.setReal, [99999], [1.0])",
    "NaN input": "s.setupExperiment(startTime=0.0); s.enterInitializationMode(); expect_error(s.setReal, [vr['z_h']], [math.nan])",
    "step off the communication point": "s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode(); expect_error(s.doStep, 0.7, 1e-3)",
    "negative step": "s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode(); expect_error(s.doStep, 0.0, -1e-3)",
    "state after initialisation": "s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode(); expect_error(s.setReal, [vr['za']], [0.001])",
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_call_is_an_fmi_error(fmus, case):
    code = PRELUDE + CASES[case] + "\nprint('ALIVE')\n"
    r = subprocess.run([sys.executable, "-c", code, fmus["delayed_pd_paper"]], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "ERROR 3" in r.stdout and "ALIVE" in r.stdout, r.stdout + r.stderr


# The hardening cases at the fmpy level (each in a subprocess with a time limit, as above).
CASES_LIMITS = {
    "a tiny h_max": "s.setupExperiment(startTime=0.0); s.enterInitializationMode(); expect_error(s.setReal, [vr['solver.h_max']], [1e-12])",
    "a tiny delay": "s.setupExperiment(startTime=0.0); s.enterInitializationMode(); expect_error(s.setReal, [vr['tau']], [1e-12])",
    "a huge delay": "s.setupExperiment(startTime=0.0); s.enterInitializationMode(); expect_error(s.setReal, [vr['tau']], [1e6])",
    "stopTime before startTime": "expect_error(s.setupExperiment, None, 1.0, 0.5)",
    "a step past stopTime": "s.setupExperiment(startTime=0.0, stopTime=1e-3); s.enterInitializationMode(); s.exitInitializationMode(); s.doStep(0.0, 1e-3); expect_error(s.doStep, 1e-3, 1e-3)",
    "a corrupt serialised state": "s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode(); st = s.getFMUstate(); b = bytearray(s.serializeFMUstate(st)); b[40] ^= 0x10; expect_error(s.deSerializeFMUstate, bytes(b))",
}


@pytest.mark.parametrize("case", sorted(CASES_LIMITS))
def test_limits_are_fmi_errors(fmus, case):
    code = PRELUDE + CASES_LIMITS[case] + "\nprint('ALIVE')\n"
    r = subprocess.run([sys.executable, "-c", code, fmus["delayed_pd_paper"]], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "ERROR 3" in r.stdout and "ALIVE" in r.stdout, r.stdout + r.stderr


def test_an_experiment_a_day_in_stays_at_the_equilibrium(fmus):
    """fmpy runs the FMU from t0 = 86400 s: 100 steps of 1 ms at the equilibrium."""
    from fmpy import simulate_fmu
    r = simulate_fmu(fmus["beam_mode"], start_time=86400.0, stop_time=86400.1, output_interval=1e-3, output=["gap"])
    gap = r["gap"]
    assert len(gap) >= 100 and abs(gap.max() - gap.min()) < 1e-12, (gap.min(), gap.max())
