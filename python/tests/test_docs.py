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
    # Dask's text progress bar rewrites its line with \r and clears it with ESC[2K
    out = re.sub(r"\r?\[#* *\] \| +\d+% Completed \| +[\d.]+\w*\s*(\x1b\[2K)?\r?", "", r.stdout)
    lines = [line for line in out.splitlines() if line.strip()]
    assert lines == shown.strip().splitlines()
