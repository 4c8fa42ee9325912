"""Ride quality of a run (the library's ``analysis::ride``): Sperling's ride
index, the ISO 2631-1 ``W_k`` weighting and weighted RMS, and the statistics
of a levitation gap. Signals are uniformly sampled: ``t`` in s, accelerations
in m/s^2, gaps in m; any sequence of numbers (lists, numpy arrays, pandas
columns).

>>> import maglev, numpy as np
>>> t = np.arange(4000) / 200.0
>>> round(maglev.ride.sperling(t, 0.3 * np.sin(2 * np.pi * 2.0 * t)), 3)
2.381
"""

import json as _json
import os as _os

from . import _native


def _floats(name, values):
    try:
        return [float(v) for v in values]
    except (TypeError, ValueError) as e:
        raise TypeError(f"{name} must be a sequence of numbers ({e})") from None


def sperling(t, a, direction="vertical"):
    """Sperling's ride index ``Wz`` of the acceleration `a` (m/s^2) sampled at
    the times `t` (s): ``0.896 (sum b^3 F(f) / f)^(1/10)`` over the spectral
    lines of amplitude ``b`` (cm/s^2) from 0.5 Hz up."""
    if direction != "vertical":
        raise _native.MaglevError(f"direction {direction!r}: only 'vertical' is implemented")
    return _native.ride_sperling(_floats("t", t), _floats("a", a))


def weighted_rms(t, a):
    """The ISO 2631-1 ``W_k``-weighted RMS acceleration ``a_w`` (m/s^2) of the
    vertical acceleration `a` (m/s^2) sampled at the times `t` (s)."""
    return _native.ride_weighted_rms(_floats("t", t), _floats("a", a))


def wk(f):
    """``|W_k(f)|`` of ISO 2631-1 Annex A at the frequency `f` (Hz)."""
    return _native.ride_wk(float(f))


def gap_stats(t, z):
    """The gap `z` (m) at the times `t` (s): ``{"mean_m", "rms_m", "min_m",
    "t_min_s"}`` (the RMS of the fluctuation about the mean)."""
    mean, rms, low, t_low = _native.ride_gap_stats(_floats("t", t), _floats("z", z))
    return {"mean_m": mean, "rms_m": rms, "min_m": low, "t_min_s": t_low}


def report(run, gaps=(), accelerations=()):
    """The report ``maglev ride RUN --json`` prints, as a dict: per car its
    gaps' statistics and its body's comfort (RMS, W_k-weighted RMS,
    Sperling's Wz). `run` is a CSV file (header, time in s first, columns
    ``car1_magnet1.gap``, ``car1_body.a_c``, ...); `gaps` and
    `accelerations` name other columns to measure instead."""
    if isinstance(gaps, str) or isinstance(accelerations, str):
        raise TypeError("gaps and accelerations are lists of column names")
    return _json.loads(_native.ride_report(_os.fspath(run), list(gaps), list(accelerations)))
