"""A result in a notebook: units from the model, a DataFrame of its points,
a matplotlib figure, a short HTML table; a simulation likewise."""

import pathlib
import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import maglev  # noqa: E402


@pytest.fixture(scope="module")
def branch():
    return maglev.branch("beam_mode", "kp", range=(1000, 1850), set={"kd": 100})


def test_units_come_from_the_model(branch):
    m = maglev.Model("beam_mode")
    u = branch.units
    assert u["kp"] == m.parameters["kp"].unit and u["amplitude.z"] == m.states["z"].unit
    assert u["period"] == "s"
    h = maglev.hopf("delayed_pd", "tau", range=(0.01, 0.1))
    assert h.units["critical"] == maglev.Model("delayed_pd").parameters["tau"].unit == "s"
    assert h.units["omega"] == "rad/s"


def test_a_branch_as_a_data_frame(branch):
    df = branch.to_frame()
    assert len(df) == len(branch.points)
    assert list(df.columns[:2]) == ["kp", "period"]
    for i in (0, len(df) // 2, len(df) - 1):
        p = branch.points[i]
        assert df.kp[i] == p.param and df["amplitude.z"][i] == p.amplitude.z and df.stable[i] == p.stable
    assert df.attrs["model"] == "beam_mode" and df.attrs["units"]["amplitude.z"] == "m"
    one = maglev.hopf("beam_mode", "kp", range=(1500, 1900), set={"kd": 100}).to_frame()
    assert len(one) == 1 and one.c1_re[0] == maglev.hopf("beam_mode", "kp", range=(1500, 1900), set={"kd": 100}).c1[0]


def test_a_branch_plot_has_units_styles_and_special_points(branch):
    ax = branch.plot()
    assert ax.get_xlabel() == "kp [V/m]" and ax.get_ylabel() == "amplitude of z [m]"
    kinds = {s.kind for s in branch.special}
    assert kinds and kinds <= {t.get_text() for t in ax.texts}
    xs = np.concatenate([line.get_xdata() for line in ax.lines if line.get_linestyle() in ("-", "--")])
    assert xs.min() == branch.points[0].param
    curve = maglev.hopf_curve("beam_mode", ("kp", "kd"), range=(1300, 2500), set={"kd": 100})
    ax = curve.plot()
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("kp [V/m]", "kd [V s/m]")
    assert "bautin" in {t.get_text() for t in ax.texts}
    eq = maglev.equilibria("beam_mode", "kp")
    ax = eq.plot()
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("kp [V/m]", "z [m]")
    assert {"hopf", "branch-point"} <= {t.get_text() for t in ax.texts}
    df = eq.to_frame()
    assert df.columns[0] == "kp" and "state.z" in df.columns and df.attrs["units"]["state.z"] == "m"
    assert len(df) == len(eq.points) and df.unstable.iloc[0] == 1 and df.rightmost_re.iloc[0] > 0
    with pytest.raises(ValueError, match="nothing to plot"):
        maglev.stability("beam_mode").plot()


def test_a_cycle_curve_as_a_frame_and_a_plot():
    # the Bautin normal form's fold-of-cycles curve b1 = -b2^2/4 (Kuznetsov, sec. 8.3)
    path = str(pathlib.Path(__file__).resolve().parents[2] / "tests" / "data" / "bautin_unfolding.toml")
    c = maglev.cycle_curve(path, "fold", ("b1", "b2"), range=(0.05, 2), start_range=(-0.5, 0.5))
    df = c.to_frame()
    assert list(df.columns[:2]) == ["b1", "b2"] and df.attrs["kind"] == "fold"
    assert abs(df.b1 + df.b2 ** 2 / 4).max() < 1e-9 and abs(df.multiplier_re - 1).max() < 1e-5
    ax = c.plot()
    # a model file's result carries no units (the model is not at hand by name)
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("b1", "b2")


def test_the_html_table_is_short_with_units(branch):
    text = branch._repr_html_()
    assert text.startswith("<table>") and len(text) < 5000
    assert f"{len(branch.points)} points: kp from" in text and "V/m" in text
    assert "s</td>" in maglev.hopf("beam_mode", "kp", range=(1500, 1900), set={"kd": 100})._repr_html_()


def test_a_simulation_as_a_frame_and_a_plot():
    r = maglev.simulate("delayed_pd", 0.5, set={"za": 1e-3}, dt=0.01)
    assert isinstance(r["za"], np.ndarray)
    df = r.to_frame()
    assert list(df.columns[:2]) == ["time", "za"] and np.array_equal(df.za.to_numpy(), r["za"])
    assert r.units["za"] == maglev.Model("delayed_pd").states["za"].unit and r.units["time"] == "s"
    ax = r.plot(["za", "gap"])
    assert ax.get_xlabel() == "time [s]" and len(ax.lines) == 2


def test_a_stability_map_of_a_sweep_has_the_models_units():
    df = maglev.sweep("stability", {"kd": [50.0, 100.0, 150.0], "kp": [1400.0, 1700.0, 2000.0]},
                      model="beam_mode", progress=False)
    assert df.attrs["units"] == {"kd": "V s/m", "kp": "V/m"}
    ax = maglev.plot.stability_map(df, "kp", "kd")
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("kp [V/m]", "kd [V s/m]")
    with pytest.raises(maglev.MaglevError, match="no column `kq`"):
        maglev.plot.stability_map(df, "kq", "kd")
