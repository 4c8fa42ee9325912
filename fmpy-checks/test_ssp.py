"""A whole vehicle as an SSP (`maglev ssp build`): a car body (car_body) on
four levitation points (beam_mode), over a rail step (rail_step), run by
libcosim (libcosimpy) and compared with a fmpy master loop and fmpy.ssp."""

import os
import subprocess
import sys
import zipfile

import numpy as np
import pytest

import ssp_run
from conftest import maglev_exe

G = 9.81
# beam_mode's levitated mass per point (Hu et al. 2020, Table 1: M = 750 kg) and
# car_body's default mass: the magnets keep 750 - 2000/4 = 250 kg
M_POINT, M_BODY = 750.0, 2000.0


def build(tmp, name, *sets, cars=1, extra=()):
    out = os.path.join(tmp, name)
    args = [str(maglev_exe()), "ssp", "build", "--out", out, "--cars", str(cars), "--platforms", "linux64", *extra]
    for s in sets:
        args += ["--set", s]
    r = subprocess.run(args, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def ssps(tmp_path_factory):
    tmp = str(tmp_path_factory.mktemp("ssp"))
    return {"default": build(tmp, "vehicle.ssp"), "kp4500": build(tmp, "kp4500.ssp", "magnet.kp=4500")}


GAPS = [(f"car1_magnet{j}", "gap") for j in (1, 2, 3, 4)]
FORCES = [(f"car1_magnet{j}", "force") for j in (1, 2, 3, 4)]
BODY = [("car1_body", "z_c"), ("car1_body", "theta"), ("car1_body", "F1"), ("car1_magnet1", "delta")]


def test_the_ssd_validates_against_the_ssp_schema(ssps):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(ssps["default"], validate=True)
    comps = {c.name for c in ssd.system.elements}
    assert comps == {"car1_body", "car1_track"} | {f"car1_magnet{j}" for j in (1, 2, 3, 4)}
    assert len(ssd.system.connections) == 20
    names = set(zipfile.ZipFile(ssps["default"]).namelist())
    assert {"resources/beam_mode.fmu", "resources/car_body.fmu", "resources/rail_step.fmu"} <= names


def test_libcosim_settles_with_the_levitation_forces_carrying_the_weight(ssps):
    r, failed = ssp_run.libcosim(ssps["default"], 0.9, 1e-3, GAPS + FORCES)
    assert failed is None
    total = sum(r[k][-1] for k in FORCES)
    weight = (4 * M_POINT) * G  # four points of 750 kg each: magnets 4 x 250 kg, body 2000 kg
    assert abs(total - weight) < 1e-6 * weight, total
    for k in GAPS:
        assert abs(r[k][-1] - 0.008) < 1e-9, (k, r[k][-1])  # the working gap delta0 of Hu et al.


def test_a_rail_step_decays_at_the_default_gains(ssps):
    r, failed = ssp_run.libcosim(ssps["default"], 6.0, 1e-3, GAPS)
    assert failed is None
    t = r["time"]
    for k in GAPS:
        g = r[k]
        amp = lambda a, b: np.nanmax(g[(t >= a) & (t <= b)]) - np.nanmin(g[(t >= a) & (t <= b)])
        assert amp(1.0, 2.0) > 5e-4, "the 1 mm step moves the magnet"
        assert amp(5.0, 6.0) < 1e-3 * amp(1.0, 2.0), (k, amp(1.0, 2.0), amp(5.0, 6.0))


def test_beyond_the_critical_gain_libcosim_reports_the_discard_and_its_reason(ssps):
    # the C library logs on stderr: run it in a child at libcosim's WARNING level
    code = (
        "import sys; sys.path.insert(0, %r); import ssp_run; "
        "r, f = ssp_run.libcosim(%r, 6.0, 1e-3, [('car1_magnet1', 'gap')], 'WARNING'); print('failed', f)"
        % (os.path.dirname(ssp_run.__file__), ssps["kp4500"])
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    failed = float(p.stdout.split("failed")[-1])
    assert 1.0 < failed < 3.0, "the oscillation from the rail step at 1 s grows until a gap closes"
    out = p.stdout + p.stderr
    assert "[warning]" in out and "the magnet reached the rail (air gap closed)" in out, out[-2000:]
    assert "cannot continue past" in out


def test_a_fmpy_master_loop_equals_libcosim(ssps):
    rec = GAPS + FORCES + BODY
    a, fa = ssp_run.libcosim(ssps["default"], 3.0, 1e-3, rec)
    b, fb = ssp_run.fmpy_loop(ssps["default"], 3.0, 1e-3, rec)
    assert fa is None and fb is None
    for k in rec:
        scale = np.nanmax(np.abs(b[k]))
        err = np.nanmax(np.abs(a[k][1:] - b[k][1:])) / scale
        assert err < 1e-9, (k, err)
    # and the failure at k_p = 4500 at the same communication point
    _, fa = ssp_run.libcosim(ssps["kp4500"], 6.0, 1e-3, GAPS[:1])
    _, fb = ssp_run.fmpy_loop(ssps["kp4500"], 6.0, 1e-3, GAPS[:1])
    assert fa is not None and fa == fb


def test_fmpy_simulate_ssp_runs_it(ssps):
    """fmpy.ssp.simulate_ssp runs the archive but does not apply the SSD's
    parameter bindings (and starts every connected input at 0): with the
    bindings passed as its parameter_set the first 0.5 s stay at rest."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    comps, _ = ssp_run.read_system(ssps["default"])
    bindings = ParameterSet(
        name="bindings",
        parameters=[
            Parameter(name=f"{c}.{n}", type="Real", value=v) for c, (_, values) in comps.items() for n, v in values.items()
        ],
    )
    r = simulate_ssp(ssps["default"], stop_time=0.5, step_size=1e-3, parameter_set=bindings)
    gap = r["car1_magnet1.gap"]
    assert abs(gap[-1] - 0.008) < 1e-4, gap[-1]
    # without them every magnet is on its defaults (750 kg, F_ext0 = 0) under the
    # body's forces: it falls away, and the FMU says so (the gap_held fault)
    with pytest.raises(Exception, match="discard"):
        simulate_ssp(ssps["default"], stop_time=0.5, step_size=1e-3)


def test_a_train_of_cars_runs_in_libcosim(tmp_path):
    ssp = build(str(tmp_path), "train.ssp", cars=2)
    rec = [("car1_magnet1", "gap"), ("car2_magnet1", "gap")]
    r, failed = ssp_run.libcosim(ssp, 2.0, 1e-3, rec)
    assert failed is None
    t = r["time"]
    # car 2's front point reaches the step 25 m / 100 m/s = 0.25 s after car 1's
    first = lambda g: t[np.nanargmax(np.abs(g - 0.008) > 1e-5)]
    assert abs(first(r[rec[1]]) - first(r[rec[0]]) - 0.25) < 2e-3


def test_a_car_rides_1_km_of_random_guideway_in_libcosim(tmp_path):
    """`--track irregularity` at 100 m/s for 10 s (1 km) in libcosim with 1 ms
    steps: no step fails, the gaps stay open, and in the recorded run point 2
    sees exactly what point 1 saw tau_2 = (x_1 - x_2)/v = 2 m / (100 m/s) =
    20 steps earlier (the profile is evaluated, not delayed). The ride
    measures of the run (maglev.ride) are those numpy computes from the
    same samples."""
    import maglev

    ssp = build(str(tmp_path), "guideway.ssp", extra=("--track", "irregularity", "--stop", "10"))
    track = [("car1_track", f"z_h{j}") for j in (1, 2)]
    r, failed = ssp_run.libcosim(ssp, 10.0, 1e-3, GAPS + track + [("car1_body", "a_c")])
    assert failed is None
    # from the first communication point on (ssp_run leaves the start unrecorded)
    r = {k: v[1:] for k, v in r.items()}
    assert all(np.all(np.isfinite(v)) for v in r.values())
    t, z1, z2 = r["time"], r[track[0]], r[track[1]]
    assert np.max(np.abs(z2[20:] - z1[:-20])) < 1e-12
    assert np.std(z1[-5000:]) > 1e-3, "the profile is there: millimetres"
    for g in GAPS:
        assert np.min(r[g]) > 0.0, g
        s = maglev.ride.gap_stats(t, r[g])
        assert s["mean_m"] == pytest.approx(np.mean(r[g]), rel=1e-12)
        assert s["min_m"] == np.min(r[g])
    # the run as CSV, measured by `maglev ride` and by numpy from the same file
    cols = GAPS + [("car1_body", "a_c")]
    csv = tmp_path / "run.csv"
    np.savetxt(csv, np.column_stack([t] + [r[c] for c in cols]), delimiter=",", comments="", fmt="%.17g",
               header=",".join(["time"] + [f"{c}.{v}" for c, v in cols]))
    out = subprocess.run([str(maglev_exe()), "ride", str(csv), "--json"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    import json

    rep = json.loads(out.stdout)
    assert rep == maglev.ride.report(csv), "the CLI and Python give one report"
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    tt = data[:, 0]
    (car,) = rep["cars"]
    for k, g in enumerate(car["gaps"]):
        z = data[:, 1 + k]
        assert g["column"] == f"car1_magnet{k + 1}.gap"
        assert g["mean_m"] == pytest.approx(z.mean(), rel=1e-12)
        assert g["rms_m"] == pytest.approx(z.std(), rel=1e-9)
        assert g["min_m"] == z.min() and g["t_min_s"] == tt[np.argmin(z)]
    a = data[:, -1]
    (c,) = car["comfort"]
    assert c["rms_m_s2"] == pytest.approx(a.std(), rel=1e-9)
    # Sperling per rfft line and the W_k-weighted RMS (Parseval), from their definitions
    n = len(a)
    x = np.fft.rfft(a - a.mean())
    f = np.fft.rfftfreq(n, tt[1] - tt[0])[1:]
    b = 2 * np.abs(x[1:]) / n
    if n % 2 == 0:
        b[-1] /= 2
    F = np.where(f < 0.5, 0.0, np.where(f < 5.9, 0.325 * f**2, np.where(f < 20, 400 / f**2, 1.0)))
    assert c["sperling_wz"] == pytest.approx(0.896 * np.sum((100 * b) ** 3 * F / f) ** 0.1, rel=1e-9)
    wk = np.array([maglev.ride.wk(v) for v in f])
    power = np.abs(x[1:]) ** 2 * 2 / n**2
    if n % 2 == 0:
        power[-1] /= 2
    assert c["weighted_rms_m_s2"] == pytest.approx(np.sqrt(np.sum(power * wk**2)), rel=1e-9)
    print(out.stdout)
