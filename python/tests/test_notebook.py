"""docs/examples/tour.ipynb runs: its code cells, in order, in one namespace
(as a kernel runs them), from a scratch folder, with matplotlib's Agg
backend; what its text says is checked against what the cells computed."""

import os

import matplotlib

matplotlib.use("Agg")

import nbformat  # noqa: E402

from cli import ROOT  # noqa: E402


def test_the_tour_notebook_runs(tmp_path):
    nb = nbformat.read(ROOT / "docs" / "examples" / "tour.ipynb", as_version=4)
    cells = [c.source for c in nb.cells if c.cell_type == "code"]
    assert len(cells) >= 5
    ns = {}
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        for k, source in enumerate(cells):
            try:
                exec(compile(source, f"tour.ipynb cell {k + 1}", "exec"), ns)
            except Exception as e:  # noqa: BLE001 - name the cell that failed
                raise AssertionError(f"cell {k + 1} failed: {e!r}\n{source}") from e
    finally:
        os.chdir(here)
    # the text's claims: Hu et al. 2020, Table 1; the motion decays to the 8 mm gap
    assert abs(ns["h"].critical - 1690.681) < 1e-2 and abs(ns["h"].omega - 20.044) < 1e-2
    assert ns["h"].direction == "supercritical" and ns["h"].side == "above"
    assert len(ns["df"]) == len(ns["b"].points)
    assert 0 < ns["map_"].stable.sum() < len(ns["map_"])
    assert abs(ns["res"]["gap"][-1] - 0.008) < 1e-4
