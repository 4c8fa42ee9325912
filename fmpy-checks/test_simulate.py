"""fmpy.simulate_fmu in Co-Simulation: parameters through start_values,
inputs as structured arrays, the call logger on; agreement with the Rust
reference simulation; the papers' behaviour seen through fmpy."""

import numpy as np
import pytest
from fmpy import simulate_fmu

from conftest import rust_reference


def amplitude(t, y, t0, t1):
    m = (t >= t0) & (t <= t1)
    return (y[m].max() - y[m].min()) / 2


def test_inputs_start_values_and_logger_match_the_rust_reference(fmus):
    calls = []
    t = np.linspace(0.0, 2.0, 3)
    signals = np.array([(ti, 0.0, 0.0, 500.0) for ti in t], dtype=[("time", np.float64), ("z_h", np.float64), ("dz_h", np.float64), ("F_ext", np.float64)])
    res = simulate_fmu(
        fmus["beam_mode"],
        start_values={"kp": 1650.0, "delta": 0.0081},
        input=signals,
        stop_time=2.0,
        output_interval=1e-3,
        relative_tolerance=1e-6,
        output=["delta", "gap", "force", "i"],
        fmi_call_logger=lambda s: calls.append(s),
    )
    assert any("fmi2DoStep" in c for c in calls) and any("fmi2SetReal" in c for c in calls)
    ref = rust_reference("beam_mode", None, {"kp": 1650.0, "delta": 0.0081, "F_ext": 500.0}, 2.0, 1e-3)
    assert len(res) == len(ref["time"])
    np.testing.assert_allclose(res["time"], ref["time"], atol=1e-12)
    scale = np.abs(ref["delta"] - ref["delta"][-1]).max()
    assert np.abs(res["delta"] - ref["delta"]).max() < 1e-4 * scale
    assert np.abs(res["i"] - ref["i"]).max() < 1e-4 * np.abs(ref["i"] - ref["i"][-1]).max()
    # the 500 N pulling down is carried by more current: the force settles at (m g + 500) minus the beam's share... here simply above m g
    assert res["force"][-1] > 750 * 9.81


def test_a_track_step_moves_the_gap(fmus):
    signals = np.array([(0.0, 0.0, 0.0, 0.0), (0.5, 0.0, 0.0, 0.0), (0.5, 1e-3, 0.0, 0.0), (3.0, 1e-3, 0.0, 0.0)],
                       dtype=[("time", np.float64), ("z_h", np.float64), ("dz_h", np.float64), ("F_ext", np.float64)])
    res = simulate_fmu(fmus["beam_mode"], start_values={"kp": 1650.0}, input=signals, stop_time=3.0, output_interval=1e-3, output=["gap", "z_h"])
    before = res["gap"][res["time"] < 0.5]
    assert np.abs(before - 0.008).max() < 1e-9, "at rest before the step"
    assert res["gap"][(res["time"] > 0.5) & (res["time"] < 0.6)].min() < 0.0079, "the rail step narrows the gap"


@pytest.mark.parametrize("tau,fate", [(0.045, "decays"), (0.048, "grows")])
def test_wang2007_delay(fmus, tau, fate):
    za0 = 1e-3 if fate == "decays" else 1e-4
    res = simulate_fmu(fmus["delayed_pd_paper"], start_values={"tau": tau, "za": za0}, stop_time=20.0, output_interval=1e-3, output=["za"])
    a_early, a_late = amplitude(res["time"], res["za"], 5, 6), amplitude(res["time"], res["za"], 19, 20)
    if fate == "decays":
        assert a_late < 0.05 * amplitude(res["time"], res["za"], 0, 1)
    else:
        assert a_late > 3 * a_early


def test_wang2007_gap_closes_at_0_05_s_and_fmpy_stops_there(fmus):
    messages = []
    res = simulate_fmu(fmus["delayed_pd_paper"], start_values={"tau": 0.05, "za": 1e-3}, stop_time=20.0, output_interval=1e-3,
                       output=["gap"], logger=lambda *a: messages.append(a))
    t_end = res["time"][-1]
    assert 8.0 < t_end < 9.0, t_end
    assert any(b"reached the guideway" in m[-1] if isinstance(m[-1], bytes) else "reached the guideway" in str(m[-1]) for m in messages), messages


@pytest.mark.parametrize("kp,fate", [(1650.0, "decays"), (1700.0, "cycle"), (1800.0, "cycle")])
def test_hu2020_gain(fmus, kp, fate):
    res = simulate_fmu(fmus["beam_mode"], start_values={"kp": kp, "kd": 100.0, "delta": 0.0081}, stop_time=200.0, output_interval=2e-3, output=["delta"])
    late = amplitude(res["time"], res["delta"], 190, 200)
    if fate == "decays":
        assert late < 1e-9
    else:
        assert late > 1e-3 and abs(late - amplitude(res["time"], res["delta"], 170, 180)) < 1e-3 * late


def test_wu2021_forced_response_matches_the_rust_simulation(fmus):
    """H = 25000 N at f = 10 Hz (Wu et al. 2021, sec. 5), t_p = 5 ms: the
    steady periodic response through fmpy equals the Rust simulation's."""
    sets = {"H": 25000.0, "f": 10.0, "t_p": 0.005}
    res = simulate_fmu(fmus["aero_lift_paper"], start_values=sets, stop_time=20.0, output_interval=1e-3, output=["s"])
    ref = rust_reference("aero_lift", "paper", sets, 20.0, 1e-3)
    a_fmu = amplitude(res["time"], res["s"], 18, 20)
    a_ref = amplitude(ref["time"], ref["s"], 18, 20)
    assert 5e-4 < a_ref < 2e-3, a_ref
    assert abs(a_fmu - a_ref) < 1e-4 * a_ref, (a_fmu, a_ref)


def test_wu2021_forced_response_matches_the_harmonic_balance(fmus):
    """The same forced response through fmpy equals `maglev analyze ihb` at 10 Hz."""
    import json
    import subprocess

    from conftest import maglev_exe

    sets = {"H": 25000.0, "f": 10.0, "t_p": 0.005}
    res = simulate_fmu(fmus["aero_lift_paper"], start_values=sets, stop_time=40.0, output_interval=1e-4, output=["s"])
    out = subprocess.run([str(maglev_exe()), "analyze", "ihb", "aero_lift", "--variant", "paper", "--range", "10", "11", "--points", "2",
                          "--harmonics", "8", "--set", "H=25000", "--set", "t_p=0.005", "--json"], check=True, capture_output=True, text=True).stdout
    ihb = json.loads(out)["points"][0]["amplitude"]["s"]
    a_fmu = amplitude(res["time"], res["s"], 38, 40)
    assert abs(a_fmu - ihb) < 1e-3 * ihb, (a_fmu, ihb)


@pytest.mark.parametrize("tp,h", [(0.009, 10000.0), (0.0105, 1000.0)])
def test_wu2021_floquet_verdict_seen_through_fmpy(fmus, tp, h):
    """`maglev analyze floquet` judges the forced response at t_p = 9 ms
    stable and at 10.5 ms unstable (critical about 10.01 ms); the FMU run
    from the equilibrium settles on the response in the first case and
    departs from it in the second, its free oscillation growing by about the
    largest multiplier per period. (Under 25 kN the start from rest at 9 ms
    already leaves the stable response's basin: tests/analysis/ihb.rs, a_runaway_fails_fast.)"""
    import json
    import subprocess

    from conftest import maglev_exe

    out = subprocess.run([str(maglev_exe()), "analyze", "floquet", "aero_lift", "--set", f"H={h}", "--set", f"t_p={tp}", "--json"],
                         check=True, capture_output=True, text=True).stdout
    v = json.loads(out)
    stop = 30.0 if v["stable"] else 7.0
    res = simulate_fmu(fmus["aero_lift_paper"], start_values={"H": h, "f": 10.0, "t_p": tp}, stop_time=stop, output_interval=1e-3, output=["s"])
    t, s = res["time"], res["s"]
    assert t[-1] >= stop - 1e-9, f"the run stopped at {t[-1]} s"
    a = v["amplitude"]["s"]
    if v["stable"]:
        assert v["largest"] < 1.0
        a_late = amplitude(t, s, 28, 30)
        # 1 ms samples of a 10 Hz motion may miss the peak by 1 - cos(pi / 100) = 5e-4
        assert abs(a_late - a) < 1e-3 * a_late, (a_late, a)
    else:
        assert v["largest"] > 1.0
        # what grows beyond the response is the unstable mode
        # (windows of 2 s: the free oscillation is at about 1.2 Hz)
        early, later = amplitude(t, s, 1, 3), amplitude(t, s, 4, 6)
        assert later > early > a, (early, later, a)
        growth = (later - a) / (early - a)
        predicted = v["largest"] ** 30  # 30 periods of 0.1 s
        assert 0.7 * predicted < growth < 1.4 * predicted, (growth, predicted)
