"""Fixtures of the Python package's tests."""

import os
import pathlib
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "tests" / "support"))
from pytest_temp import _temporary_files_in_the_base_temp  # noqa: E402,F401 (an autouse fixture)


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
