"""The release artifacts of `bash scripts/dist` (dist/), used as a colleague
without the repository or Rust would: installed into a fresh venv in a
temporary folder, run with a PATH that holds no cargo or rustc.

Skipped when dist/ holds no wheel, unless MAGLEV_DIST_REQUIRED is set
(scripts/test-all sets it when it ran scripts/dist)."""

import glob
import json
import os
import pathlib
import re
import subprocess
import sys
import tarfile
import tempfile
import zipfile

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
DIST = ROOT / "dist"
WHEELS = sorted(glob.glob(str(DIST / "maglev-*-manylinux*.whl")))
TARBALLS = sorted(glob.glob(str(DIST / "maglev-*-x86_64-linux.tar.gz")))

if not WHEELS and not os.environ.get("MAGLEV_DIST_REQUIRED"):
    pytest.skip("dist/ has no wheel: run `bash scripts/dist` (scripts/test-all does)", allow_module_level=True)


def glibc_needed(path):
    """The newest GLIBC_x.y version `path` needs, as a tuple (objdump -T)."""
    out = subprocess.run(["objdump", "-T", str(path)], check=True, capture_output=True, text=True).stdout
    versions = {tuple(int(p) for p in m.split(".")) for m in re.findall(r"GLIBC_([0-9]+(?:\.[0-9]+)+)", out)}
    return max(versions) if versions else (0,)


def bare_env(bindir, home):
    """An environment whose PATH is `bindir` alone (no cargo, no rustc) and
    whose HOME is the empty folder `home`."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CARGO", "RUST", "MAGLEV_", "VIRTUAL_ENV"))}
    env["PATH"] = str(bindir)
    home.mkdir(parents=True, exist_ok=True)
    env["HOME"] = str(home)
    return env


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """A fresh venv with the wheel installed, offline: numpy, its one
    dependency, from the pinned copy scripts/setup keeps in .venv/wheels."""
    assert len(WHEELS) == 1, WHEELS
    d = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "venv", str(d / "venv")], check=True)
    py = d / "venv" / "bin" / "python"
    subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", "--no-index",
         "--find-links", str(ROOT / ".venv" / "wheels"), WHEELS[0]],
        check=True,
    )
    return d


def test_wheel_is_manylinux_2_17_and_carries_the_cli_and_both_fmu_libraries():
    name = os.path.basename(WHEELS[0])
    assert re.match(r"maglev-[0-9.]+-cp39-abi3-manylinux.*_2_17_x86_64.*\.whl$", name), name
    with zipfile.ZipFile(WHEELS[0]) as z:
        names = set(z.namelist())
        for f in ["maglev/bin/maglev", "maglev/bin/libmaglev_fmu.so", "maglev/bin/maglev_fmu.dll"]:
            assert f in names, f
        # the binary keeps its executable bit
        assert (z.getinfo("maglev/bin/maglev").external_attr >> 16) & 0o111, "maglev/bin/maglev is not executable"
    out = subprocess.run([sys.executable, "-m", "auditwheel", "show", WHEELS[0]], check=True, capture_output=True, text=True).stdout
    assert "manylinux_2_17_x86_64" in out, out


def test_installed_wheel_builds_every_fmu_without_rust(venv, tmp_path):
    env = bare_env(venv / "venv" / "bin", tmp_path / "home")
    work = venv / "work"
    work.mkdir(exist_ok=True)
    v = subprocess.run(["maglev", "--version"], cwd=work, env=env, capture_output=True, text=True, check=True).stdout
    assert re.match(r"maglev [0-9.]+ \(commit [0-9a-f]{7,}", v), v
    r = subprocess.run(["maglev", "fmu", "build", "--all", "--out", "fmus"], cwd=work, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "note:" not in r.stderr, r.stderr
    fmus = sorted((work / "fmus").glob("*.fmu"))
    assert len(fmus) >= 8, fmus
    from fmpy.validation import validate_fmu

    for f in fmus:
        with zipfile.ZipFile(f) as z:
            names = z.namelist()
            so = [n for n in names if n.startswith("binaries/linux64/") and n.endswith(".so")]
            dll = [n for n in names if n.startswith("binaries/win64/") and n.endswith(".dll")]
            assert so and dll, (f.name, names)
            md = z.read("modelDescription.xml").decode()
            assert re.search(r'generationTool="maglev [0-9.]+ \(commit [0-9a-f]{7,}', md), f.name
            with tempfile.TemporaryDirectory() as d:
                z.extract(so[0], d)
                assert glibc_needed(os.path.join(d, so[0])) <= (2, 17), f.name
        assert validate_fmu(str(f)) == [], f.name


def test_installed_wheel_python_builds_fmus_and_analyses(venv, tmp_path):
    env = bare_env(venv / "venv" / "bin", tmp_path / "home")
    work = venv / "py"
    work.mkdir(exist_ok=True)
    code = (
        "import maglev, json\n"
        "paths = maglev.fmu_build('beam_mode', 'out')\n"
        "print(json.dumps([str(p) for p in paths]))\n"
        "print(maglev.stability('delayed_pd').stable)\n"
    )
    r = subprocess.run(["python", "-c", code], cwd=work, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    paths = json.loads(lines[0])
    assert [os.path.basename(p) for p in paths] == ["beam_mode.fmu"], paths
    with zipfile.ZipFile(work / "out" / "beam_mode.fmu") as z:
        assert any(n.startswith("binaries/win64/") for n in z.namelist())
    assert lines[1] == "True", lines


def test_linux_archive_works_unpacked_anywhere(tmp_path):
    assert len(TARBALLS) == 1, TARBALLS
    d = tmp_path / "unpacked"
    d.mkdir()
    with tarfile.open(TARBALLS[0]) as t:
        t.extractall(d, filter="data")
    (top,) = [p for p in d.iterdir() if p.is_dir()]
    exe = top / "bin" / "maglev"
    for f in ["LICENSE-MIT", "LICENSE-APACHE", "README.md", "docs/cli.md", "bin/libmaglev_fmu.so", "bin/maglev_fmu.dll"]:
        assert (top / f).exists(), f
    assert glibc_needed(exe) <= (2, 28), glibc_needed(exe)
    assert glibc_needed(top / "bin" / "libmaglev_fmu.so") <= (2, 17)
    empty = d / "nothing"
    empty.mkdir()
    r = subprocess.run([str(exe), "fmu", "build", "delayed_pd", "--out", "x"], cwd=d, env=bare_env(empty, tmp_path / "home"), capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    built = sorted((d / "x").glob("*.fmu"))
    assert [f.name for f in built] == ["delayed_pd_paper.fmu", "delayed_pd_physical.fmu"], built
    from fmpy import simulate_fmu

    import numpy as np

    res = simulate_fmu(str(built[0]), stop_time=0.1)
    assert abs(res["time"][-1] - 0.1) < 1e-9, res["time"][-1]
    assert all(np.isfinite(res[n]).all() for n in res.dtype.names), res[:3]


WINDOWS = sorted(glob.glob(str(DIST / "maglev-*-x86_64-windows.zip")))


def wine():
    """Wine's 64-bit loader, or None."""
    for w in [os.environ.get("WINE"), "/usr/lib/wine/wine64", "/usr/bin/wine64", "/usr/bin/wine"]:
        if w and os.path.isfile(w):
            return w
    return None


def test_windows_archive_builds_the_same_fmu_and_analysis_under_wine(tmp_path):
    """maglev.exe from the Windows archive, under Wine, builds delayed_pd's FMUs
    with the same modelDescription and the same binaries as the Linux CLI of
    the archive beside it, and `analyze hopf` gives the same JSON (numbers to
    1e-12)."""
    assert len(WINDOWS) == 1, WINDOWS
    w = wine()
    if w is None:
        assert not os.environ.get("MAGLEV_WIN64_REQUIRED"), "no Wine found (apt-get install wine64)"
        pytest.skip("no Wine here: the Windows CLI is not run")
    with zipfile.ZipFile(WINDOWS[0]) as z:
        z.extractall(tmp_path)
    (top,) = [p for p in tmp_path.iterdir() if p.is_dir()]
    for f in ["maglev.exe", "maglev_fmu.dll", "libmaglev_fmu.so", "LICENSE-MIT", "docs/cli.md"]:
        assert (top / f).exists(), f
    # Wine 8 lacks two DLLs Rust's std imports (docs/fmu.md): the test-only
    # stand-ins of tests/win64/ beside the exe, never part of the archive
    src = ROOT / "tests" / "win64"
    mingw = "x86_64-w64-mingw32-gcc"
    subprocess.run([mingw, "-O2", "-shared", str(src / "bcryptprimitives.c"), str(src / "bcryptprimitives.def"),
                    "-ladvapi32", "-o", str(top / "bcryptprimitives.dll")], check=True)
    subprocess.run([mingw, "-shared", str(src / "empty.c"), str(src / "synch.def"), "-o",
                    str(top / "api-ms-win-core-synch-l1-2-0.dll")], check=True)
    env = {"WINEPREFIX": str(tmp_path / "prefix"), "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree,mshtml=",
           "HOME": str(tmp_path), "PATH": "/usr/bin:/bin"}
    work = tmp_path / "work"
    work.mkdir()

    def windows(*args):
        r = subprocess.run([w, str(top / "maglev.exe"), *args], cwd=work, env=env, capture_output=True, text=True,
                           timeout=600)
        assert r.returncode == 0, (args, r.stdout, r.stderr)
        return r.stdout

    assert re.match(r"maglev [0-9.]+ \(commit [0-9a-f]{7,}", windows("--version"))
    windows("fmu", "build", "delayed_pd", "--out", "win")
    # the Linux CLI of the archive, unpacked beside it
    with tarfile.open(TARBALLS[0]) as t:
        t.extractall(tmp_path / "linux", filter="data")
    (lin,) = list((tmp_path / "linux").iterdir())
    r = subprocess.run([str(lin / "bin" / "maglev"), "fmu", "build", "delayed_pd", "--out", "lin"], cwd=work,
                       capture_output=True, text=True, check=True)
    for name in ["delayed_pd_paper.fmu", "delayed_pd_physical.fmu"]:
        with zipfile.ZipFile(work / "win" / name) as a, zipfile.ZipFile(work / "lin" / name) as b:
            assert sorted(a.namelist()) == sorted(b.namelist()), name
            for n in a.namelist():
                if n.startswith("binaries/") or n == "modelDescription.xml":
                    assert a.read(n) == b.read(n), (name, n)
    args = ["analyze", "hopf", "delayed_pd", "--param", "tau", "--range", "0.01", "0.1", "--json"]
    got = json.loads(windows(*args))
    want = json.loads(subprocess.run([str(lin / "bin" / "maglev"), *args], capture_output=True, text=True,
                                     check=True).stdout)
    same(got, want)


def same(a, b, path="$"):
    """The same JSON: the same keys, strings and flags; numbers equal to 1e-12
    of their size (the platforms' libm may round exp and sin differently in
    the last bit)."""
    assert type(a) is type(b) or {type(a), type(b)} <= {int, float}, (path, a, b)
    if isinstance(a, dict):
        assert a.keys() == b.keys(), (path, a.keys() ^ b.keys())
        for k in a:
            same(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{i}]")
    elif isinstance(a, float) or isinstance(b, float):
        assert abs(a - b) <= 1e-12 * max(abs(a), abs(b), 1e-300), (path, a, b)
    else:
        assert a == b, (path, a, b)


@pytest.mark.skipif(not os.environ.get("MAGLEV_DIST_REQUIRED"), reason="a full build (minutes): scripts/test-all runs it")
def test_cargo_install_builds_working_fmus_from_another_folder(tmp_path):
    """`cargo install --path . --root T` in a fresh clone: `T/bin/maglev fmu
    build` of a model file in another folder builds its FMU library from the
    clone once (no option, no environment variable) and gives an FMU that
    fmpy simulates; with cargo-zigbuild on the PATH (the venv's), that
    library needs at most glibc 2.17."""
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CARGO_TARGET", "MAGLEV_"))}
    env["PATH"] = f"{ROOT / '.venv' / 'bin'}:{env.get('PATH', '')}"
    subprocess.run(["cargo", "install", "--quiet", "--offline", "--locked", "--path", str(clone), "--root",
                    str(tmp_path / "T")], check=True, env=env)
    other = tmp_path / "elsewhere"
    other.mkdir()
    exe = tmp_path / "T" / "bin" / "maglev"
    text = subprocess.run([str(exe), "models", "--export", "beam_mode"], capture_output=True, text=True,
                          check=True, env=env).stdout
    (other / "mine.toml").write_text(text)
    r = subprocess.run([str(exe), "fmu", "build", "mine.toml", "--out", "x", "--platforms", "linux64"], cwd=other,
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert "building it once" in r.stderr and "cargo zigbuild, for glibc 2.17" in r.stderr, r.stderr
    from fmpy import simulate_fmu

    fmu = other / "x" / "beam_mode.fmu"
    res = simulate_fmu(str(fmu), stop_time=0.1)
    assert abs(res["time"][-1] - 0.1) < 1e-9
    with zipfile.ZipFile(fmu) as z:
        (lib,) = [n for n in z.namelist() if n.startswith("binaries/linux64/")]
        z.extract(lib, tmp_path / "unzipped")
    assert glibc_needed(tmp_path / "unzipped" / lib) <= (2, 17)
