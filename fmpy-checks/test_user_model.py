"""An FMU built from a user's model file outside the repository (a delayed
oscillator q'' = -k q(t - tau) - c q', k = 4, c = 0.5): fmpy validates it,
fmutool accepts it, and fmpy's simulation decays below the analytic critical
delay and grows above it. The one FMU library loads the model from the file
the FMU carries in resources/."""

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from conftest import maglev_exe

OSC = (pathlib.Path(__file__).resolve().parent.parent / "tests" / "data" / "delayed_oscillator.toml").read_text()


def critical_delay(k=4.0, c=0.5):
    w2 = (-c * c + math.sqrt(c**4 + 4 * k * k)) / 2
    w = math.sqrt(w2)
    return math.atan2(c * w, w2) / w


@pytest.fixture(scope="module")
def osc_fmu(tmp_path_factory):
    src = tmp_path_factory.mktemp("user") / "osc.toml"
    src.write_text(OSC)
    out = tmp_path_factory.mktemp("fmus")
    # run from another folder: nothing of the repository is needed
    subprocess.run([str(maglev_exe()), "fmu", "build", str(src), "--out", str(out)], check=True, capture_output=True,
                   cwd=str(out))
    return str(out / "osc.fmu")


def test_user_fmu_validates(osc_fmu):
    assert validate_fmu(osc_fmu) == []
    fmutool = pathlib.Path(sys.executable).with_name("fmutool")
    r = subprocess.run([str(fmutool), "-input", osc_fmu, "-check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


@pytest.mark.parametrize("factor, grows", [(0.85, False), (1.15, True)])
def test_user_fmu_decays_below_and_grows_above_the_critical_delay(osc_fmu, factor, grows):
    tau = factor * critical_delay()
    r = simulate_fmu(osc_fmu, start_values={"tau": tau, "q": 1e-3}, stop_time=60.0, output_interval=0.01,
                     output=["q"])
    q = np.abs(r["q"])
    n = len(q)
    early, late = q[: n // 6].max(), q[-n // 6:].max()
    assert (late > 2 * early) if grows else (late < 0.5 * early), (tau, early, late)
