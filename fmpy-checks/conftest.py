"""Shared fixtures: the FMUs of this build, made once per test session with
`maglev fmu build --all` (the release binary that scripts/test-all builds)."""

import os
import pathlib
import subprocess
import sys
import tempfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "support"))
from pytest_temp import _temporary_files_in_the_base_temp  # noqa: E402,F401 (an autouse fixture)

IDS = ["aero_lift_paper", "aero_lift_full", "beam_mode", "car_body", "cascade_pid", "delayed_pd_paper", "delayed_pd_physical", "irregularity", "rail_step"]


def maglev_exe():
    exe = ROOT / "target" / "release" / "maglev"
    if not exe.exists():
        raise RuntimeError(f"{exe} is missing: run `cargo build --release --workspace` (scripts/test-all does)")
    return exe


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    subprocess.run([str(maglev_exe()), "fmu", "build", "--all", "--out", str(out)], check=True, capture_output=True)
    return out


@pytest.fixture(scope="session")
def fmus(fmu_dir):
    return {i: str(fmu_dir / f"{i}.fmu") for i in IDS}


@pytest.fixture(scope="session")
def fmus3(tmp_path_factory):
    """The FMI 3.0 twins of `fmus` (`maglev fmu build --all --fmi 3`)."""
    out = tmp_path_factory.mktemp("fmus3")
    subprocess.run([str(maglev_exe()), "fmu", "build", "--all", "--fmi", "3", "--out", str(out)], check=True, capture_output=True)
    return {i: str(out / f"{i}.fmu") for i in IDS}


def rust_reference(model, variant, sets, stop, dt, rtol=1e-9, rk4=None):
    """`maglev simulate` with a tight tolerance (or fixed-step RK4 with step
    `rk4`): time and named columns."""
    import numpy as np

    with tempfile.TemporaryDirectory() as d:
        csv = os.path.join(d, "ref.csv")
        args = [str(maglev_exe()), "simulate", model, "--stop", str(stop), "--dt", str(dt), "--csv", csv]
        args += ["--rk4", str(rk4)] if rk4 else ["--rtol", str(rtol), "--atol", "1e-12"]
        if variant:
            args += ["--variant", variant]
        for k, v in sets.items():
            args += ["--set", f"{k}={v}"]
        subprocess.run(args, check=True, capture_output=True)
        with open(csv) as f:
            header = [h.split(" [")[0] for h in f.readline().strip().split(",")]
        data = np.loadtxt(csv, delimiter=",", skiprows=1)
    return {h: data[:, i] for i, h in enumerate(header)}
