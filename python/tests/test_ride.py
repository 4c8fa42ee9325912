"""maglev.ride against the same measures computed here with numpy from
their definitions (Sperling's formula per rfft line, ISO 2631-1's W_k
filters, Parseval), on signals with many lines and noise."""

import numpy as np
import pytest

import maglev


def signal(seed=3, n=6000, fs=200.0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / fs
    a = 0.2 * np.sin(2 * np.pi * 1.3 * t) + 0.05 * np.cos(2 * np.pi * 7.7 * t + 0.4) + 0.02 * rng.standard_normal(n)
    return t, a


def sperling_numpy(t, a):
    n = len(a)
    x = np.fft.rfft(a - a.mean())
    f = np.fft.rfftfreq(n, t[1] - t[0])
    b = 2 * np.abs(x) / n
    if n % 2 == 0:
        b[-1] /= 2
    b_cm = 100 * b[1:]
    f = f[1:]
    F = np.where(f < 0.5, 0.0, np.where(f < 5.9, 0.325 * f**2, np.where(f < 20, 400 / f**2, 1.0)))
    return 0.896 * np.sum(b_cm**3 * F / f) ** 0.1


def wk_numpy(f):
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w = lambda hz: 2 * np.pi * hz  # noqa: E731
    q = 1 / np.sqrt(2)
    hh = s**2 / (s**2 + s * w(0.4) / q + w(0.4) ** 2)
    hl = w(100) ** 2 / (s**2 + s * w(100) / q + w(100) ** 2)
    ht = (1 + s / w(12.5)) / (1 + s / (0.63 * w(12.5)) + (s / w(12.5)) ** 2)
    hs = (s**2 + s * w(2.37) / 0.91 + w(2.37) ** 2) / (s**2 + s * w(3.35) / 0.91 + w(3.35) ** 2)
    return np.abs(hh * hl * ht * hs)


def test_sperling_equals_numpys_from_the_formula():
    for seed in (1, 2, 3):
        t, a = signal(seed)
        assert maglev.ride.sperling(t, a) == pytest.approx(sperling_numpy(t, a), rel=1e-10)


def test_weighted_rms_equals_numpys_by_parseval():
    t, a = signal()
    n = len(a)
    x = np.fft.fft(a - a.mean())
    f = np.abs(np.fft.fftfreq(n, t[1] - t[0]))
    expected = np.sqrt(np.sum(np.abs(x) ** 2 * wk_numpy(f) ** 2)) / n
    assert maglev.ride.weighted_rms(t, a) == pytest.approx(expected, rel=1e-10)
    for f0 in (0.5, 1.0, 4.0, 6.3, 16.0, 63.0):
        assert maglev.ride.wk(f0) == pytest.approx(float(wk_numpy(f0)), rel=1e-12)


def test_gap_stats_equal_numpys():
    t, a = signal()
    z = 0.01 + 1e-3 * a
    s = maglev.ride.gap_stats(t, z)
    assert s["mean_m"] == pytest.approx(z.mean(), rel=1e-12)
    assert s["rms_m"] == pytest.approx(z.std(), rel=1e-10)
    assert s["min_m"] == z.min()
    assert s["t_min_s"] == t[np.argmin(z)]


def test_bad_signals_are_named():
    t, a = signal()
    t2 = t.copy()
    t2[100] += 1e-3
    with pytest.raises(maglev.MaglevError, match="not uniform"):
        maglev.ride.sperling(t2, a)
    a2 = a.copy()
    a2[5] = np.nan
    with pytest.raises(maglev.MaglevError, match="sample 5"):
        maglev.ride.weighted_rms(t, a2)
    with pytest.raises(maglev.MaglevError, match="only 'vertical'"):
        maglev.ride.sperling(t, a, direction="lateral")
    with pytest.raises(TypeError, match="sequence of numbers"):
        maglev.ride.gap_stats(t, ["x"] * len(t))
