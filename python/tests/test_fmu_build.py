"""maglev.fmu_build: the FMUs of `maglev fmu build MODEL`, from Python."""

import subprocess
import zipfile

import pytest

import maglev
from cli import CLI


def run(args):
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r


def test_fmu_build_writes_every_variant_as_the_cli_does(tmp_path):
    paths = maglev.fmu_build("delayed_pd", tmp_path / "py", platforms=["linux64"])
    assert [p.name for p in paths] == ["delayed_pd_paper.fmu", "delayed_pd_physical.fmu"]
    run([str(CLI), "fmu", "build", "delayed_pd", "--out", str(tmp_path / "cli"), "--platforms", "linux64"])
    for p in paths:
        with zipfile.ZipFile(p) as a, zipfile.ZipFile(tmp_path / "cli" / p.name) as b:
            assert sorted(a.namelist()) == sorted(b.namelist())
            # the same description (the same library call), and the same binary
            assert a.read("modelDescription.xml") == b.read("modelDescription.xml")
            so = [n for n in a.namelist() if n.endswith(".so")]
            assert a.read(so[0]) == b.read(so[0])


def test_fmu_build_fmi3_is_the_cli_s(tmp_path):
    """fmi=3: the FMI 3.0 twins, as `maglev fmu build --fmi 3` writes them."""
    paths = maglev.fmu_build("beam_mode", tmp_path / "py", platforms=["linux64"], fmi=3)
    run([str(CLI), "fmu", "build", "beam_mode", "--fmi", "3", "--out", str(tmp_path / "cli"), "--platforms", "linux64"])
    with zipfile.ZipFile(paths[0]) as a, zipfile.ZipFile(tmp_path / "cli" / paths[0].name) as b:
        xml = a.read("modelDescription.xml")
        assert b'fmiVersion="3.0"' in xml and xml == b.read("modelDescription.xml")
        assert "binaries/x86_64-linux/beam_mode.so" in a.namelist()


def test_fmu_build_of_a_model_file(tmp_path):
    text = run([str(CLI), "models", "--export", "beam_mode"]).stdout
    (tmp_path / "mine.toml").write_text(text)
    paths = maglev.fmu_build(str(tmp_path / "mine.toml"), tmp_path / "out", platforms=["linux64"])
    assert [p.name for p in paths] == ["beam_mode.fmu"]


def test_fmu_build_refuses_what_it_cannot_build(tmp_path):
    with pytest.raises(maglev.MaglevError, match="unknown model `nosuch`"):
        maglev.fmu_build("nosuch", tmp_path)
    with pytest.raises(maglev.MaglevError, match="unknown platform `win32`"):
        maglev.fmu_build("beam_mode", tmp_path, platforms=["win32"])
    with pytest.raises(TypeError, match="platforms must be a list"):
        maglev.fmu_build("beam_mode", tmp_path, platforms="linux64")
    with pytest.raises(TypeError, match="model must be"):
        maglev.fmu_build(3, tmp_path)
    for bad in (4, "3", 3.0, True):
        with pytest.raises(maglev.MaglevError, match="the FMI version is 2"):
            maglev.fmu_build("beam_mode", tmp_path, fmi=bad)


def test_version_names_the_commit():
    assert maglev.__version__ == run([str(CLI), "--version"]).stdout.split()[1]
