"""The README's Python example prints what the README says it prints."""

import re
import subprocess
import sys

from cli import ROOT


def test_the_readme_example_prints_what_the_readme_shows():
    text = (ROOT / "README.md").read_text()
    section = text.split("## From Python", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    shown = re.search(r"```text\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) == 5
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    # standard output carries exactly what the example prints (the progress count is on stderr)
    assert r.stdout.splitlines() == shown.strip().splitlines()
    # and no Dask traceback or error at the end of the sweep (or at exit)
    assert "Traceback" not in r.stderr and "ERROR" not in r.stderr, r.stderr


def test_every_python_block_of_docs_python_md_runs(tmp_path):
    """Every Python block of docs/python.md runs as written from a scratch
    folder (with `import maglev`, the user's my_magnet.toml and the FMUs of
    `maglev fmu build --all --out out/fmus` there), except the one that needs
    a SLURM cluster; a printed line the docs show is what it prints."""
    import contextlib
    import io
    import os

    import matplotlib

    matplotlib.use("Agg")
    from cli import CLI

    text = (ROOT / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 4
    subprocess.run([str(CLI), "fmu", "build", "--all", "--out", str(tmp_path / "out" / "fmus"),
                    "--platforms", "linux64"], check=True, capture_output=True)
    exported = subprocess.run([str(CLI), "models", "--export", "beam_mode"], check=True, capture_output=True,
                              text=True).stdout
    (tmp_path / "my_magnet.toml").write_text(exported)
    here = os.getcwd()
    os.chdir(tmp_path)
    ran = 0
    try:
        for k, block in enumerate(blocks):
            if "SLURM" in block:
                continue
            ns = {}
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                exec(compile("import maglev\n" + block, f"docs/python.md block {k + 1}", "exec"), ns)
            ran += 1
            # `print(...)      # shown` : the line printed starts with what the comment shows
            for shown in re.findall(r"^\s*print\(.*?\)\s+# (\S+ [^\s:]+)", block, re.M):
                assert shown in out.getvalue(), (k + 1, shown, out.getvalue())
    finally:
        os.chdir(here)
    assert ran == len(blocks) - 1
