"""Every function of the Python package against the command line's JSON for
the same arguments: the same library call serialised once, so the values
are equal to the last digit (JSON numbers round-trip exactly)."""

import csv
import io
import pathlib
import pickle
import subprocess

import numpy as np
import pytest

import maglev
from cli import CLI, ROOT, cli

USER_MODEL = ROOT / "tests" / "data" / "delayed_oscillator.toml"
BAUTIN = ROOT / "tests" / "data" / "bautin_normal_form.toml"
BT = ROOT / "tests" / "data" / "bogdanov_takens.toml"
ROSSLER = ROOT / "tests" / "data" / "rossler.toml"
UNFOLDING = ROOT / "tests" / "data" / "bautin_unfolding.toml"
COMBINED = ROOT / "tests" / "data" / "hayes_combined.toml"
TORUS = ROOT / "tests" / "data" / "torus_curve.toml"


def test_models_equal_the_cli():
    assert maglev.models() == cli("models", "--json")
    names = {(m.name, m.variant) for m in maglev.models()}
    assert ("delayed_pd", "paper") in names and ("beam_mode", "") in names


# (python call, the same as CLI arguments); the examples of docs/cli.md
CASES = [
    (lambda: maglev.hopf("beam_mode", "kp", range=(1500, 1900), set={"kd": 100}),
     ["analyze", "hopf", "beam_mode", "--param", "kp", "--range", "1500", "1900", "--set", "kd=100"]),
    (lambda: maglev.hopf("delayed_pd", "tau", range=(0.01, 1)),
     ["analyze", "hopf", "delayed_pd", "--param", "tau", "--range", "0.01", "1"]),
    (lambda: maglev.hopf(str(USER_MODEL), "tau", range=(0.05, 0.5)),
     ["analyze", "hopf", USER_MODEL, "--param", "tau", "--range", "0.05", "0.5"]),
    (lambda: maglev.stability("beam_mode", set={"kp": 1800, "kd": 100}),
     ["analyze", "stability", "beam_mode", "--set", "kp=1800", "--set", "kd=100"]),
    (lambda: maglev.stability("delayed_pd", set={"tau": 0.2}),
     ["analyze", "stability", "delayed_pd", "--set", "tau=0.2"]),
    (lambda: maglev.ihb("aero_lift", (5, 25), set={"H": 25000, "t_p": 0.002}),
     ["analyze", "ihb", "aero_lift", "--range", "5", "25", "--set", "H=25000", "--set", "t_p=0.002"]),
    (lambda: maglev.floquet("aero_lift", set={"H": 25000, "t_p": 0.009}),
     ["analyze", "floquet", "aero_lift", "--set", "H=25000", "--set", "t_p=0.009"]),
    (lambda: maglev.floquet("delayed_pd", param="tau", set={"tau": 0.04731}),
     ["analyze", "floquet", "delayed_pd", "--param", "tau", "--set", "tau=0.04731"]),
    (lambda: maglev.floquet(str(BAUTIN), param="mu", range=(-0.5, 0.5)),
     ["analyze", "floquet", BAUTIN, "--param", "mu", "--range", "-0.5", "0.5"]),
    (lambda: maglev.critical_delay("aero_lift", "t_p", set={"H": 25000}),
     ["analyze", "critical-delay", "aero_lift", "--delay", "t_p", "--set", "H=25000"]),
    (lambda: maglev.branch("beam_mode", "kp", range=(1000, 1850), set={"kd": 100}),
     ["analyze", "branch", "beam_mode", "--param", "kp", "--range", "1000", "1850", "--set", "kd=100"]),
    (lambda: maglev.branch("delayed_pd", "tau", range=(0.01, 1), hopf=2),
     ["analyze", "branch", "delayed_pd", "--param", "tau", "--range", "0.01", "1", "--hopf", "2"]),
    (lambda: maglev.hopf_curve("beam_mode", ("kp", "kd"), range=(1300, 2500), set={"kd": 100}),
     ["analyze", "hopf-curve", "beam_mode", "--params", "kp", "kd", "--range", "1300", "2500", "--set", "kd=100"]),
    (lambda: maglev.branch(str(ROSSLER), "a", range=(-0.05, 0.135), set={"c": 5.7, "a": 0.1}, from_="period-doubling"),
     ["analyze", "branch", ROSSLER, "--param", "a", "--range", "-0.05", "0.135", "--set", "c=5.7", "--set", "a=0.1",
      "--from", "period-doubling"]),
    (lambda: maglev.equilibria(str(BT), "b1", range=(-0.5, 0.5)),
     ["analyze", "equilibria", BT, "--param", "b1", "--range", "-0.5", "0.5"]),
    (lambda: maglev.cycle_curve(str(UNFOLDING), "fold", ("b1", "b2"), range=(0.05, 2), start_range=(-0.5, 0.5)),
     ["analyze", "cycle-curve", UNFOLDING, "--kind", "fold", "--params", "b1", "b2", "--range", "0.05", "2",
      "--start-range", "-0.5", "0.5"]),
    (lambda: maglev.cycle_curve(str(TORUS), "torus", ("mu", "nu"), range=(0.25, 2.25), start_range=(-1.5, 0.5)),
     ["analyze", "cycle-curve", TORUS, "--kind", "torus", "--params", "mu", "nu", "--range", "0.25", "2.25",
      "--start-range", "-1.5", "0.5"]),
    (lambda: maglev.equilibria("delayed_pd", "kd", range=(10, 1000)),
     ["analyze", "equilibria", "delayed_pd", "--param", "kd", "--range", "10", "1000"]),
    (lambda: maglev.critical_delay(str(COMBINED), "tau", range=(0.01, 5), variant="sum"),
     ["analyze", "critical-delay", COMBINED, "--delay", "tau", "--range", "0.01", "5", "--variant", "sum"]),
]


def test_a_combined_delay_is_hayes_critical_delay_less_the_other():
    """x(t - tau - tau_s): tau_c = T_c - tau_s, T_c = arccos(-a/b) / sqrt(b^2 - a^2) (Hayes 1950)."""
    a, b, tau_s = -1.0, -2.0, 0.1
    r = maglev.critical_delay(str(COMBINED), "tau", range=(0.01, 5), variant="sum")
    exact = np.arccos(-a / b) / np.sqrt(b * b - a * a) - tau_s
    assert abs(r.critical - exact) < 1e-9 * exact, (r.critical, exact)


def test_a_torus_curve_is_nu_equal_to_the_square_of_the_cycle_and_carries_its_angle():
    """tests/data/torus_curve.toml: tori where nu = (mu + 1)^2, the pair at theta = 2 pi w (mu + 1), w = 0.3."""
    c = maglev.cycle_curve(str(TORUS), "torus", ("mu", "nu"), range=(0.25, 2.25), start_range=(-1.5, 0.5))
    for q in c.points:
        assert abs(q.mu - (np.sqrt(q.nu) - 1)) < 1e-10
        assert abs(q.angle - 2 * np.pi * 0.3 * np.sqrt(q.nu)) < 1e-9
    assert [s.kind for s in c.special] == ["resonance-1:4", "resonance-1:3"]


@pytest.mark.parametrize("call,args", CASES, ids=[" ".join(map(str, a[1:3])) for _, a in CASES])
def test_analysis_equals_the_cli_json(call, args):
    got = call()
    assert isinstance(got, maglev.Result)
    assert got == cli(*args, "--json")


def test_results_read_as_attributes():
    h = maglev.hopf("beam_mode", "kp", range=(1500, 1900), set={"kd": 100})
    assert h.critical == h["critical"] and h.amplitude.z == h["amplitude"]["z"]
    with pytest.raises(AttributeError, match="critical"):
        h.nonexistent


def _cli_csv(args, tmp_path):
    out = tmp_path / "run.csv"
    subprocess.run([str(CLI), *map(str, args), "--csv", str(out)], check=True, capture_output=True)
    rows = list(csv.reader(io.StringIO(out.read_text())))
    header = [h.split(" [")[0] for h in rows[0]]
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return header, data


@pytest.mark.parametrize("model,set_,extra", [
    ("delayed_pd", {"za": 1e-3}, []),
    ("aero_lift", {"H": 25000}, ["--rk4", "1e-4"]),
])
def test_simulate_equals_the_cli_csv(model, set_, extra, tmp_path):
    sets = [a for k, v in set_.items() for a in ("--set", f"{k}={v}")]
    header, data = _cli_csv(["simulate", model, "--stop", "0.5", "--dt", "0.01", *sets, *extra], tmp_path)
    rk4 = float(extra[1]) if extra else None
    got = maglev.simulate(model, 0.5, set=set_, dt=0.01, rk4=rk4)
    assert list(got) == header
    for j, name in enumerate(header):
        # the CSV prints 13 significant digits
        np.testing.assert_allclose(got[name], data[:, j], rtol=1e-12, atol=1e-300, err_msg=name)


def test_a_physical_fault_is_an_exception_with_time_and_reason():
    _, err = cli("simulate", "delayed_pd", "--stop", "3", "--set", "za=1e-3", "--set", "tau=0.2", ok=False)
    with pytest.raises(maglev.PhysicalFault) as e:
        maglev.simulate("delayed_pd", 3.0, set={"za": 1e-3, "tau": 0.2})
    f = e.value
    assert f.constraint == "gap_open" and 0 < f.time < 3
    assert str(f) in err  # the CLI's message
    assert f.result["time"][-1] <= f.time and len(f.result["time"]) > 10


@pytest.mark.parametrize("call,args", [
    (lambda: maglev.hopf("beam_mode", "k_p"), ["analyze", "hopf", "beam_mode", "--param", "k_p"]),
    (lambda: maglev.stability("beam_mode", set={"kq": 1}), ["analyze", "stability", "beam_mode", "--set", "kq=1"]),
    (lambda: maglev.stability("nonesuch"), ["analyze", "stability", "nonesuch"]),
    (lambda: maglev.stability("delayed_pd", variant="x"), ["analyze", "stability", "delayed_pd", "--variant", "x"]),
    (lambda: maglev.simulate("beam_mode", 1, dt=2), ["simulate", "beam_mode", "--stop", "1", "--dt", "2"]),
    (lambda: maglev.stability("no/such/file.toml"), ["analyze", "stability", "no/such/file.toml"]),
])
def test_errors_carry_the_cli_message(call, args):
    _, err = cli(*args, ok=False)
    with pytest.raises(maglev.MaglevError) as e:
        call()
    assert isinstance(e.value, ValueError)
    assert err.strip().splitlines()[-1] == f"error: {e.value}"


# (python call, the same as CLI arguments, the request field the message names)
NAMED = [
    (lambda: maglev.floquet("beam_mode", nodes=100000), ["analyze", "floquet", "beam_mode", "--nodes", "100000"],
     "nodes"),
    (lambda: maglev.hopf("delayed_pd", "tau", samples=1), ["analyze", "hopf", "delayed_pd", "--param", "tau",
                                                          "--samples", "1"], "samples"),
    (lambda: maglev.branch("beam_mode", "kp", range=(5, 1)), ["analyze", "branch", "beam_mode", "--param", "kp",
                                                              "--range", "5", "1"], "range"),
    (lambda: maglev.critical_delay("aero_lift", "t_p", check=10**7),
     ["analyze", "critical-delay", "aero_lift", "--delay", "t_p", "--check", "10000000"], "check"),
    (lambda: maglev.floquet("delayed_pd", param="tau", set={"tau": 0.047}),
     ["analyze", "floquet", "delayed_pd", "--param", "tau", "--set", "tau=0.047"], "ignore_constraints"),
]


@pytest.mark.parametrize("call,args,field", NAMED, ids=[f for _, _, f in NAMED])
def test_errors_name_the_keyword_where_the_cli_names_the_flag(call, args, field):
    _, err = cli(*args, ok=False)
    with pytest.raises(maglev.MaglevError) as e:
        call()
    message = str(e.value)
    flag = "--" + field.replace("_", "-")
    assert "--" not in message and field in message, message
    assert err.strip().splitlines()[-1] == "error: " + message.replace(field, flag, 1)


def test_bad_keywords_are_refused_by_name():
    with pytest.raises(maglev.MaglevError, match=r"^nodes is not valid: invalid type: string \"many\", expected a whole number, at least 0$"):
        maglev.floquet("aero_lift", nodes="many")
    with pytest.raises(maglev.MaglevError, match=r"^range = nan is not a finite number$"):
        maglev.hopf("beam_mode", "kp", range=(float("nan"), 1.0))
    with pytest.raises(maglev.MaglevError, match=r"^samples is not valid: invalid value: integer `-3`"):
        maglev.hopf("beam_mode", "kp", samples=-3)


@pytest.mark.parametrize("analysis,command", [
    ("hopf", ["analyze", "hopf"]), ("floquet", ["analyze", "floquet"]), ("ihb", ["analyze", "ihb"]),
    ("critical_delay", ["analyze", "critical-delay"]), ("branch", ["analyze", "branch"]),
    ("simulate", ["simulate"]),
])
def test_defaults_are_the_cli_defaults(analysis, command):
    """A keyword left at None takes the value the CLI's flag defaults to."""
    import re
    help_text = subprocess.run([str(CLI), *command, "--help"], check=True, capture_output=True, text=True).stdout
    shown = dict(re.findall(r"--([a-z-]+) <[A-Z_]+> [^\[\n]*\[default: ([^\]]+)\]", help_text))
    given = maglev.defaults(analysis)
    assert shown, help_text
    for flag, text in shown.items():
        value = given[flag.replace("-", "_")]
        assert (float(text) == value) if isinstance(value, (int, float)) else (text == value), (flag, text, value)


def test_an_unknown_analysis_has_no_defaults():
    with pytest.raises(maglev.MaglevError, match="no analysis `nonesuch`"):
        maglev.defaults("nonesuch")


def test_nan_and_non_numbers_are_refused_by_name():
    with pytest.raises(maglev.MaglevError, match="kp = NaN is not finite"):
        maglev.stability("beam_mode", set={"kp": float("nan")})
    with pytest.raises(maglev.MaglevError, match="`kp` = 'fast' is not a number"):
        maglev.stability("beam_mode", set={"kp": "fast"})


def test_model_description_and_equilibrium():
    m = maglev.Model("delayed_pd", variant="paper")
    assert m.parameters["tau"].unit == "s" and m.parameters["tau"].delay
    assert set(m.states) == {"za", "dza", "ddza"} and "gap" in m.outputs
    assert repr(m) == "maglev.Model('delayed_pd', variant='paper')"
    b = maglev.Model("beam_mode")
    # the static equilibrium: the magnet force carries the load, so the
    # deviation states are zero for the default load
    eq = b.equilibrium(kp=1800)
    assert set(eq) == set(b.states)


def test_a_model_file_pickles_with_its_text(tmp_path):
    copy = tmp_path / "osc.toml"
    copy.write_text(USER_MODEL.read_text())
    m = maglev.Model(str(copy))
    blob = pickle.dumps(m)
    copy.unlink()  # a worker without the file
    back = pickle.loads(blob)
    assert back.guid if hasattr(back, "guid") else True
    assert back._native.guid == m._native.guid
    assert maglev.hopf(back, "tau", range=(0.05, 0.5)) == maglev.hopf(m, "tau", range=(0.05, 0.5))


def test_two_files_that_differ_in_a_derived_constant_are_two_models(tmp_path):
    # the same file name in two folders, one process: the second file's
    # trajectory, not the first one's (the identity hashes every expression)
    text = USER_MODEL.read_text().replace(
        "[[state]]\nname = \"q\"",
        '[[derived]]\nname = "w"\nexpr = "W"\nunit = "1/s"\n\n[[state]]\nname = "q"',
    ).replace("-k*q(t - tau)", "-w*w*q(t - tau)")
    runs = []
    for folder, w in (("d1", "sqrt(k)"), ("d2", "3*sqrt(k)")):
        (tmp_path / folder).mkdir()
        f = tmp_path / folder / "osc.toml"
        f.write_text(text.replace('"W"', f'"{w}"'))
        runs.append((maglev.Model(str(f))._native.guid, maglev.simulate(str(f), 2.0, set={"q": 1e-3})["q"]))
    (g1, q1), (g2, q2) = runs
    assert g1 != g2
    # w^2 = k against 9 k: the periods differ by 3, so the trajectories part at once
    assert abs(q1[-1] - q2[-1]) > 1e-5, (q1[-1], q2[-1])


def test_an_equilibrium_that_is_not_one_is_refused_as_the_cli_refuses_it(tmp_path):
    # the closed form q = a + e is exact at e = 0 only; the error is the CLI's line
    f = tmp_path / "off.toml"
    f.write_text(
        USER_MODEL.read_text()
        .replace("-k*q(t - tau)", "-k*(q(t - tau) - a)")
        .replace("[[delay]]", '[[parameter]]\nname = "a"\nvalue = 1.0\nunit = "m"\n\n'
                 '[[parameter]]\nname = "e"\nvalue = 0.0\nunit = "m"\n\n[[delay]]')
        .replace('values = { q = "0", v = "0" }', 'values = { q = "a + e", v = "0" }')
    )
    assert maglev.stability(str(f))["stable"] in (True, False)
    for call, args in (
        (lambda: maglev.simulate(str(f), 1.0, set={"e": 1e-3}), ["simulate", str(f), "--set", "e=0.001", "--stop", "1"]),
        (lambda: maglev.stability(str(f), set={"e": 1e-3}), ["analyze", "stability", str(f), "--set", "e=0.001"]),
    ):
        with pytest.raises(maglev.MaglevError, match="is not an equilibrium: the equation of `v` has residual") as e:
            call()
        _, err = cli(*args, ok=False)
        assert str(e.value) in err, (str(e.value), err)


def test_a_stability_map_refuses_values_outside_a_parameters_range():
    with pytest.raises(maglev.MaglevError, match=r"^xs\[0\] = -1 is not a value of tau: finite within \[0, inf\] s$"):
        maglev.stability_region("delayed_pd", "tau", [-1.0, 0.05], "kp", [1000.0])
    with pytest.raises(maglev.MaglevError, match=r"^ys\[1\] = NaN is not a value of kp"):
        maglev.stability_region("delayed_pd", "tau", [0.05], "kp", [1000.0, float("nan")])


def _chain(n):
    """`n` first-order lags in a loop, as a model file."""
    t = '[model]\nname = "chain"\ndescription = "lags"\nsource = "test"\n\n'
    t += '[[parameter]]\nname = "k"\nvalue = 0.5\nunit = "1/s"\n\n'
    eqs = []
    for i in range(n):
        t += f'[[state]]\nname = "x{i}"\nunit = "m"\n\n'
        eqs.append(f'"der(x{i}) = {"k*x%d" % (n - 1) if i == 0 else "x%d" % (i - 1)} - x{i}"')
    return t + f"[dynamics]\nequations = [{', '.join(eqs)}]\n"


def test_runs_are_bounded_by_bytes_and_refused_before_they_start(tmp_path):
    """Issue 24 item 5: a run whose rows would not fit in memory raised an
    allocation abort of the interpreter (1000 states for 1e4 s: 80 GB);
    it is refused before it starts, by rows x columns x 8 against
    max_bytes, for many sizes, and a run within the budget holds its rows
    once (the columns are views of one block of exactly rows x columns)."""
    import time

    path = tmp_path / "chain.toml"
    for n, stop, dt in [(1000, 1e4, 1e-3), (10, 1e7, 1e-3), (200, 1e3, 1e-5), (3, 1e6, 1e-4)]:
        path.write_text(_chain(n))
        width = 1 + n
        rows = round(stop / dt) + 1
        t = time.time()
        with pytest.raises(maglev.MaglevError, match=f"makes {rows} rows of {width} columns") as e:
            maglev.simulate(str(path), stop, dt=dt, max_rows=10**12)
        assert time.time() - t < 2.0
        assert "more than max_bytes" in str(e.value)
    # a small budget refuses what the default takes, by the same arithmetic
    # (delayed_pd: time, 3 states, 4 outputs)
    with pytest.raises(maglev.MaglevError, match=r"makes 1001 rows of 8 columns, 6.406e4 bytes, more than max_bytes = 64063:"):
        maglev.simulate("delayed_pd", 1.0, max_bytes=64063)
    r = maglev.simulate("delayed_pd", 1.0, max_bytes=64064)
    cols = list(r)
    block = r["time"].base
    assert all(r[c].base is block for c in cols), "every column a view of one block"
    assert block.nbytes == 1001 * len(cols) * 8 and block.shape == (1001, len(cols))


@pytest.mark.parametrize(
    "call, keyword",
    [
        (lambda: maglev.hopf("delayed_pd", "tau", samples=-1), "samples"),
        (lambda: maglev.hopf("delayed_pd", "tau", samples=2.5), "samples"),
        (lambda: maglev.hopf("delayed_pd", "tau", samples="3"), "samples"),
        (lambda: maglev.hopf("delayed_pd", "tau", samples=10**30), "samples"),
        (lambda: maglev.floquet("aero_lift", nodes=-1, set={"H": 1000}), "nodes"),
        (lambda: maglev.simulate("delayed_pd", 1.0, max_rows=-1), "max_rows"),
        (lambda: maglev.simulate("delayed_pd", 1.0, max_bytes=-1), "max_bytes"),
        (lambda: maglev.simulate("delayed_pd", 10**400), "stop"),
        (lambda: maglev.simulate("delayed_pd", "1"), "stop"),
        (lambda: maglev.simulate("delayed_pd", True), "stop"),
        (lambda: maglev.simulate("delayed_pd", 1, set={"tau": 10**400}), "`tau`"),
        (lambda: maglev.simulate("delayed_pd", 1, set={"tau": -(10**309)}), "`tau`"),
        (lambda: maglev.simulate("delayed_pd", 1, set={"tau": None}), "`tau`"),
        (lambda: maglev.simulate("delayed_pd", 1, set={"tau": True}), "`tau`"),
        (lambda: maglev.hopf("delayed_pd", None), "param"),
        (lambda: maglev.hopf("delayed_pd", 3), "param"),
        (lambda: maglev.hopf("delayed_pd", "tau", range=[1]), "range"),
        (lambda: maglev.ihb("aero_lift", range=[1, 2], points=-5), "points"),
        (lambda: maglev.critical_delay("aero_lift", "t_p", samples=-1), "samples"),
        (lambda: maglev.branch("beam_mode", "kp", range=(1000, 1850), nodes=-3), "nodes"),
        (lambda: maglev.stability_region("delayed_pd", "tau", None, "kd", [1.0]), "xs"),
        (lambda: maglev.stability_region("delayed_pd", "tau", [0.1, 10**400], "kd", [1.0]), "xs[1]"),
        (lambda: maglev.stability_region("delayed_pd", "tau", [0.1], "kd", "abc"), "ys"),
        (lambda: maglev.stability_region("delayed_pd", "tau", [0.1], "kd", [1.0, None]), "ys[1]"),
    ],
)
def test_arguments_of_the_wrong_sign_or_type_are_refused_by_name(call, keyword):
    """Issue 24 item 13: every bad argument raises MaglevError naming it
    (never OverflowError or TypeError), in words, not Rust's types."""
    with pytest.raises(maglev.MaglevError) as e:
        call()
    text = str(e.value)
    assert text.startswith(keyword) or f" {keyword} " in f" {text}", text
    for jargon in ("usize", "u64", "f64"):
        assert jargon not in text, text
