"""A pytest fixture both Python test folders use (fmpy-checks/ and
python/tests/, imported by their conftest.py): every temporary folder goes
under pytest's base temp."""

import os
import tempfile

import pytest


@pytest.fixture(scope="session", autouse=True)
def _temporary_files_in_the_base_temp(tmp_path_factory):
    """Every temporary folder made in this process or its subprocesses
    (fmpy's `extract` among them: an unzipped FMU is 11 MB) goes under
    pytest's base temp, which a passing run removes
    (`-o tmp_path_retention_policy=failed`)."""
    before = (tempfile.tempdir, os.environ.get("TMPDIR"))
    tempfile.tempdir = str(tmp_path_factory.mktemp("tmp"))
    os.environ["TMPDIR"] = tempfile.tempdir
    yield
    tempfile.tempdir = before[0]
    if before[1] is None:
        os.environ.pop("TMPDIR", None)
    else:
        os.environ["TMPDIR"] = before[1]
