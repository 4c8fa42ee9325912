"""Fixtures of the Python package's tests."""

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def _temporary_files_in_the_base_temp(tmp_path_factory):
    """Every temporary folder made in this process or its subprocesses
    (fmpy's `extract` among them: an unzipped FMU is 11 MB) goes under
    pytest's base temp, which a passing run removes
    (`-o tmp_path_retention_policy=failed`)."""
    import tempfile

    before = (tempfile.tempdir, os.environ.get("TMPDIR"))
    tempfile.tempdir = str(tmp_path_factory.mktemp("tmp"))
    os.environ["TMPDIR"] = tempfile.tempdir
    yield
    tempfile.tempdir = before[0]
    if before[1] is None:
        os.environ.pop("TMPDIR", None)
    else:
        os.environ["TMPDIR"] = before[1]


@pytest.fixture(scope="session")
def cluster():
    """A LocalCluster of 2 worker processes (loopback only) for the session."""
    from dask.distributed import Client, LocalCluster

    c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    client = Client(c)
    yield client
    client.close()
    c.close()


@pytest.fixture
def tmp_marker(tmp_path):
    return os.fspath(tmp_path / "killed-once")
