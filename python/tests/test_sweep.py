"""Parameter studies on Dask: a sweep on a LocalCluster of 2 worker
processes equals the serial computation point for point, survives a lost
worker, and refuses a bad grid before it sends a task."""

import os
import subprocess

import numpy as np
import pandas as pd
import pytest

import maglev
from cli import CLI, ROOT

KPS = np.linspace(1000.0, 3000.0, 100)  # A/m, the (k_p, k_d) plane of Hu et al. 2020, Fig. 2
KDS = np.linspace(10.0, 300.0, 100)


def test_a_10000_point_stability_sweep_equals_the_rayon_chart(cluster):
    df = maglev.sweep("stability", {"kd": KDS, "kp": KPS}, client=cluster, model="beam_mode", progress=False)
    assert len(df) == 10_000 and list(df.columns[:2]) == ["kd", "kp"]
    # grid order: the first name varies slowest, so rows are kd and columns kp
    np.testing.assert_array_equal(df.kd.values.reshape(100, 100)[:, 0], KDS)
    np.testing.assert_array_equal(df.kp.values.reshape(100, 100)[0], KPS)
    chart = maglev.stability_region("beam_mode", "kp", KPS, "kd", KDS)
    stable = df.stable.values.reshape(100, 100)
    assert 0.05 < chart.mean() < 0.95  # both verdicts occur on the grid
    np.testing.assert_array_equal(stable, chart)
    # and each row is the point's own stability() call
    for j in (0, 4321, 9999):
        one = maglev.stability("beam_mode", set={"kp": df.kp[j], "kd": df.kd[j]})
        assert [df.rightmost_re[j], df.rightmost_im[j]] == one.rightmost and df.stable[j] == one.stable


def test_a_sweep_survives_a_killed_worker(cluster, tmp_marker):
    marker = tmp_marker

    def stability_or_die(kp, kd):
        # the first time point (kp, kd) = (2000, 150) is reached, its worker dies
        if kp == 2000.0 and kd == 150.0 and not os.path.exists(marker):
            open(marker, "w").close()
            os._exit(1)
        s = maglev.stability("beam_mode", set={"kp": kp, "kd": kd})
        return {"stable": s.stable, "re": s.rightmost[0]}

    grid = {"kp": np.linspace(1000.0, 3000.0, 21), "kd": np.linspace(50.0, 250.0, 11)}
    df = maglev.sweep(stability_or_die, grid, client=cluster, chunk=5, progress=False)
    assert os.path.exists(marker), "the worker was not killed"
    assert len(df) == 21 * 11 and df.error.isna().all()
    for _, row in df.iterrows():
        s = maglev.stability("beam_mode", set={"kp": row.kp, "kd": row.kd})
        assert row.stable == s.stable and row.re == s.rightmost[0]
    # the cluster has its two workers again (raises if not within 30 s)
    cluster.wait_for_workers(2, timeout=30)


class NoClient:
    """A client that fails the test if a task is sent."""

    def __getattr__(self, name):
        raise AssertionError(f"a task was sent (client.{name}) before the grid was checked")


@pytest.mark.parametrize("analysis,grid,fixed,message", [
    ("stability", {"k_p": [1.0]}, {"model": "beam_mode"}, "`k_p` is not a parameter of beam_mode; known: "),
    ("stability", {"kp": [1000.0, float("nan")]}, {"model": "beam_mode"}, r"`kp`\[1\] = nan is not finite"),
    ("stability", {"kp": [1000.0, "x"]}, {"model": "beam_mode"}, r"`kp`\[1\] = 'x' is not a number"),
    ("stability", {"kp": []}, {"model": "beam_mode"}, "`kp` has no values"),
    ("stability", {}, {"model": "beam_mode"}, "no parameters"),
    ("stability", {"kp": 5.0}, {"model": "beam_mode"}, "must be a sequence"),
    ("stability", {"kp": [1.0]}, {"model": "nonesuch"}, "unknown model `nonesuch`"),
    ("stability", {"kp": [1.0]}, {}, "needs model="),
    ("stability", {"kp": [1.0]}, {"model": "beam_mode", "set": {"kd": float("inf")}}, "kd = inf is not finite"),
    ("stability", {"kp": [1.0]}, {"model": "beam_mode", "set": {"kp": 2.0}}, "also in set="),
    ("stability", {"kp": [1.0]}, {"model": "beam_mode", "param": "kp"}, "takes only model="),
    ("hopf", {"tau": [-1.0]}, {"model": "delayed_pd", "param": "kp"}, "outside its range"),
    ("stabilty", {"kp": [1.0]}, {"model": "beam_mode"}, "unknown analysis 'stabilty'"),
    # 10^12 points would be held in memory: refused at once, not a hang
    ("stability", {"kp": range(10**6), "kd": range(10**6)}, {"model": "beam_mode"}, "more than max_points"),
])
def test_a_bad_grid_fails_before_any_task(analysis, grid, fixed, message):
    with pytest.raises(maglev.MaglevError, match=message):
        maglev.sweep(analysis, grid, client=NoClient(), **fixed)


def test_a_dataframe_of_points_and_a_hopf_sweep(cluster):
    points = pd.DataFrame({"kd": [60.0, 100.0, 140.0]})
    df = maglev.sweep("hopf", points, client=cluster, model="beam_mode", param="kp", range=(1000, 2500),
                      progress=False)
    for _, row in df.iterrows():
        h = maglev.hopf("beam_mode", "kp", range=(1000, 2500), set={"kd": row.kd})
        assert row.critical == h.critical and row.direction == h.direction and row.c1_re == h.c1[0]
        assert row["amplitude.z"] == h.amplitude.z and row.error is None
    # a point without a Hopf point in range is a row with its error, not a failed sweep
    df = maglev.sweep("hopf", {"kd": [100.0]}, client=cluster, model="beam_mode", param="kp",
                      range=(100, 200), progress=False)
    assert df.error[0] and "critical" not in df.columns or np.isnan(df.critical[0])


def _inverse(x):
    if x == 0:
        raise ZeroDivisionError("x is 0")
    if x < 0:
        raise maglev.MaglevError("x is negative")
    return {"inverse": 1.0 / x}


def test_a_callable_that_raises_is_its_points_error(cluster):
    """Issue 24 item 13: a callable that raises at some points records the
    exception at those points, as a named analysis records its error, and
    the other points keep their values."""
    xs = [-2.0, -1.0, 0.0, 0.5, 1.0, 2.0, 0.0, 4.0]
    df = maglev.sweep(_inverse, {"x": xs}, client=cluster, progress=False)
    assert len(df) == len(xs)
    for x, (_, row) in zip(xs, df.iterrows()):
        if x == 0:
            assert row.error == "ZeroDivisionError: x is 0" and np.isnan(row.inverse)
        elif x < 0:
            assert row.error == "x is negative" and np.isnan(row.inverse)
        else:
            assert row.error is None and row.inverse == 1.0 / x


def test_a_simulate_sweep_reports_faults(cluster):
    df = maglev.sweep("simulate", {"tau": [0.02, 0.2]}, client=cluster, model="delayed_pd",
                      set={"za": 1e-3}, stop=3.0, progress=False)
    ok, bad = df.iloc[0], df.iloc[1]
    assert pd.isna(ok.fault) and ok["time.final"] == 3.0
    r = maglev.simulate("delayed_pd", 3.0, set={"za": 1e-3, "tau": 0.02})
    assert ok["gap.final"] == r["gap"][-1] and ok["gap.min"] == r["gap"].min()
    assert "air gap closed" in bad.fault and bad["time.final"] <= bad["fault.time"] < 3.0
    with pytest.raises(maglev.PhysicalFault) as e:
        maglev.simulate("delayed_pd", 3.0, set={"za": 1e-3, "tau": 0.2})
    assert bad["fault.time"] == e.value.time and bad.fault == e.value.reason


@pytest.fixture(scope="module")
def delayed_pd_fmu(tmp_path_factory):
    out = str(tmp_path_factory.mktemp("sweep"))
    subprocess.run([str(CLI), "fmu", "build", "delayed_pd", "--out", out, "--platforms", "linux64"], check=True,
                   capture_output=True)
    return os.path.join(out, "delayed_pd_paper.fmu")


def test_an_fmu_sweep_equals_fmpy_runs(cluster, delayed_pd_fmu):
    import fmpy

    grid = {"kd": [40.0, 60.0], "z_h": [0.0, 2e-4]}
    df = maglev.fmu_sweep(delayed_pd_fmu, grid, stop=1.0, outputs=["gap", "current"], step=1e-3, client=cluster,
                          progress=False)
    assert len(df) == 4 and df.error.isna().all()
    for _, row in df.iterrows():
        r = fmpy.simulate_fmu(delayed_pd_fmu, stop_time=1.0, output_interval=1e-3,
                              start_values={"kd": row.kd, "z_h": row.z_h}, output=["gap", "current"])
        assert row["gap.final"] == r["gap"][-1] and row["current.max"] == r["current"].max()
    with pytest.raises(maglev.MaglevError, match="`za` is not a parameter or input"):
        maglev.fmu_sweep(delayed_pd_fmu, {"za": [1e-3]}, stop=1.0, outputs="gap", client=NoClient())
    with pytest.raises(maglev.MaglevError, match="not finite"):
        maglev.fmu_sweep(delayed_pd_fmu, {"kd": [float("nan")]}, stop=1.0, outputs="gap", client=NoClient())


def test_an_fmu_run_that_stops_early_is_the_points_error(cluster, delayed_pd_fmu):
    """delayed_pd at kd = 300 with the rail 0.2 mm up closes its gap before
    3 s (the FMU's fmi2Discard): that row carries the time it stopped and the
    FMU's reason; the stable one beside it none."""
    import fmpy

    df = maglev.fmu_sweep(delayed_pd_fmu, {"kd": [60.0, 300.0], "z_h": [2e-4]}, stop=3.0, outputs="gap",
                          step=1e-3, client=cluster, progress=False)
    ok, bad = df.iloc[0], df.iloc[1]
    assert ok.error is None and ok["time.final"] == 3.0
    r = fmpy.simulate_fmu(delayed_pd_fmu, stop_time=3.0, output_interval=1e-3,
                          start_values={"kd": 300.0, "z_h": 2e-4}, output=["gap"])
    assert 0 < bad["time.final"] == r["time"][-1] < 3.0
    assert f"stopped the run at t = {bad['time.final']} s of 3.0 s" in bad.error, bad.error
    assert "gap" in bad.error, bad.error


def test_the_gil_is_released_during_an_analysis():
    import threading
    import time

    done = threading.Event()
    ticks = 0

    def work():
        maglev.branch("beam_mode", "kp", range=(1000, 1850), set={"kd": 100})
        done.set()

    t0 = time.perf_counter()
    threading.Thread(target=work).start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    elapsed = time.perf_counter() - t0
    # Python kept running beside the native call: ~1 tick per ms of it
    assert elapsed > 0.02 and ticks > 0.3 * elapsed / 0.001, (ticks, elapsed)


def test_a_sweep_reuses_the_sessions_client_and_makes_its_own_cluster_once():
    """client=None: the Dask client already open in the session; without one,
    one cluster of the package's for the whole session, not one per call."""
    import subprocess
    import sys

    code = """
import maglev, maglev._sweep as s
from dask.distributed import Client, LocalCluster
grid = {"kd": [60.0, 100.0], "kp": [1500.0, 1700.0]}
a = maglev.sweep("stability", grid, model="beam_mode", progress=False)
first = s._SESSION
b = maglev.sweep("stability", grid, model="beam_mode", progress=False)
assert s._SESSION is first and first is not None, "the session cluster is made once"
s._close_session()
with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as c, Client(c) as mine:
    d = maglev.sweep("stability", grid, model="beam_mode", progress=False)
    assert s._SESSION is None, "the open client is used, no cluster of its own"
assert a.equals(b) and a.equals(d)
print("ok")
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "ok\n"
    assert "Traceback" not in r.stderr and "ERROR" not in r.stderr, r.stderr
