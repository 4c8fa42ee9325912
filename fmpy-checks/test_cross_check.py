"""A cross-check tree in the fmi-cross-check layout, made by
`maglev fmu cross-check`: fmpy's vendor-repository validator finds no
problem, and fmpy's simulation of each FMU with its `_in.csv` reproduces its
`_ref.csv` within the tolerance of its `_ref.opt`."""

import os
import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.cross_check import validate_result
from fmpy.util import read_csv, read_ref_opt_file

from conftest import IDS, maglev_exe


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    root = str(tmp_path_factory.mktemp("cross-check"))
    subprocess.run([str(maglev_exe()), "fmu", "cross-check", "--out", root], check=True, capture_output=True)
    return root


def model_dir(tree, fmu_id):
    version = os.listdir(os.path.join(tree, "fmus", "2.0", "cs", "linux64", "maglev"))[0]
    return os.path.join(tree, "fmus", "2.0", "cs", "linux64", "maglev", version, fmu_id)


def test_vendor_repo_validator_finds_no_problem(tree):
    r = subprocess.run([sys.executable, "-m", "fmpy.cross_check.validate_vendor_repo", tree], capture_output=True, text=True)
    assert "0 problems found" in r.stdout and f"Validated {len(IDS)} FMUs" in r.stdout, r.stdout + r.stderr
    assert r.returncode == 0


@pytest.mark.parametrize("fmu_id", IDS)
def test_fmpy_reproduces_the_reference(tree, fmu_id):
    d = model_dir(tree, fmu_id)
    opt = read_ref_opt_file(os.path.join(d, f"{fmu_id}_ref.opt"))
    ref = read_csv(os.path.join(d, f"{fmu_id}_ref.csv"))
    in_csv = os.path.join(d, f"{fmu_id}_in.csv")
    inputs = read_csv(in_csv) if os.path.isfile(in_csv) else None
    res = simulate_fmu(os.path.join(d, f"{fmu_id}.fmu"), start_time=opt["StartTime"], stop_time=opt["StopTime"], output_interval=opt["StepSize"],
                       relative_tolerance=opt["RelTol"], input=inputs, output=list(ref.dtype.names[1:]))
    assert validate_result(result=res, reference=ref, t_start=opt["StartTime"], t_stop=opt["StopTime"]) is None
    # closer than the cross-check band: the FMU's tolerance (rtol 1e-6) against the rtol 1e-10 reference
    for name in ref.dtype.names[1:]:
        span = np.ptp(ref[name]) + 1e-12 * np.abs(ref[name]).max()
        assert np.abs(res[name] - ref[name]).max() <= 1e-4 * span + 1e-9 * np.abs(ref[name]).max(), name
