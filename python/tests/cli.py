"""The CLI built by cargo, run with the same arguments as the Python call it
is compared with."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = ROOT / "target" / "release" / "maglev"


def cli(*args, ok=True):
    """Runs `maglev ARGS`; its stdout parsed as JSON when ok, else (stdout, stderr)."""
    if not CLI.exists():
        pytest.skip(f"{CLI} is not built (cargo build --release)")
    r = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, timeout=600)
    if ok:
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)
    assert r.returncode != 0, r.stdout
    return r.stdout, r.stderr


