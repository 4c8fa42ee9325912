"""Every FMU is correct FMI 2.0 according to tools nobody on this project wrote."""

import os
import subprocess
import sys
import pathlib

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from conftest import IDS


@pytest.mark.parametrize("fmu_id", IDS)
def test_fmpy_validate_reports_no_problem(fmus, fmu_id):
    assert validate_fmu(fmus[fmu_id]) == []


@pytest.mark.parametrize("fmu_id", IDS)
def test_fmutool_check_passes(fmus, fmu_id):
    fmutool = pathlib.Path(sys.executable).with_name("fmutool")
    r = subprocess.run([str(fmutool), "-input", fmus[fmu_id], "-check"], capture_output=True, text=True)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "compliant with FMI-2.0" in out and "No semantic error" in out, out


def test_model_description_as_fmpy_reads_it(fmus):
    md = read_model_description(fmus["beam_mode"])
    assert md.fmiVersion == "2.0"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert md.coSimulation.providesDirectionalDerivative
    names = {v.name: v for v in md.modelVariables}
    assert names["delta"].causality == "output" and names["delta"].initial == "exact"
    gap_type = names["gap"].declaredType
    assert gap_type.unit == "m" and gap_type.displayUnit == "mm"
    assert {u.name: u for u in md.unitDefinitions}["m"].displayUnits[0].name == "mm"
    assert names["kp"].variability == "tunable" and names["N"].variability == "fixed"
    assert {v.name for v in md.modelVariables if v.causality == "input"} == {"z_h", "dz_h", "F_ext"}
    outputs = {u.variable.name: u.dependencies for u in md.outputs}
    assert outputs["delta"] == [], "a state has no direct feedthrough"
    assert {d.name for d in outputs["gap"]} == {"z_h"}


@pytest.mark.parametrize("fmu_id", IDS)
def test_binaries_for_linux_and_windows(fmus, fmu_id):
    """linux64 always; win64 too when scripts/test-all built it (MAGLEV_WIN64_REQUIRED):
    the FMUs validated above then carry both."""
    import zipfile

    names = set(zipfile.ZipFile(fmus[fmu_id]).namelist())
    assert f"binaries/linux64/{fmu_id}.so" in names
    if os.environ.get("MAGLEV_WIN64_REQUIRED"):
        assert f"binaries/win64/{fmu_id}.dll" in names, sorted(names)
    platforms = {n.split("/")[1] for n in names if n.startswith("binaries/")}
    assert platforms <= {"linux64", "win64"}, platforms
