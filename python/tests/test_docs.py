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
