"""Nonlinear levitation dynamics of maglev vehicles, from Python.

The analyses of the ``maglev`` command line as functions: each takes a model
(a built-in name, a model file's path, or a :class:`Model`) and the values to
change as ``set={"kp": 1700.0}``, calls the same library function the command
line calls, and returns its result as a :class:`Result`: a ``dict`` with the
fields of the command's ``--json`` output, also readable as attributes.

>>> import maglev
>>> h = maglev.hopf("beam_mode", "kp", set={"kd": 100.0})
>>> round(h.critical, 3), h.direction
(1690.681, 'supercritical')

Parameter studies over grids run on Dask: :func:`sweep`, :func:`fmu_sweep`.
"""

import json as _json
import os as _os

from . import _native
from ._native import MaglevError

__all__ = [
    "MaglevError",
    "PhysicalFault",
    "SimulationError",
    "Result",
    "Model",
    "models",
    "simulate",
    "stability",
    "stability_region",
    "hopf",
    "floquet",
    "ihb",
    "critical_delay",
    "branch",
    "hopf_curve",
    "sweep",
    "fmu_sweep",
]


class Result(dict):
    """A result: the command line's JSON object as a ``dict``, its fields also
    readable as attributes (``h.critical`` is ``h["critical"]``)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(f"the result has no field {name!r}; its fields: {', '.join(self)}") from None

    def __dir__(self):
        return list(self) + list(super().__dir__())


def _objects(text):
    return _json.loads(text, object_hook=Result)


class SimulationError(MaglevError):
    """A run that ended before its stop time: ``time`` (s) where it ended,
    ``reason`` (the message), ``result`` (the rows up to there, as
    :func:`simulate` returns them)."""

    def __init__(self, message, time, reason, result):
        super().__init__(message)
        self.time = time
        self.reason = reason
        self.result = result


class PhysicalFault(SimulationError):
    """A run that left the model's physical domain (a constraint of its model
    file reached zero, e.g. the air gap closed); ``constraint`` names it."""

    def __init__(self, message, time, reason, result, constraint):
        super().__init__(message, time, reason, result)
        self.constraint = constraint


class Model:
    """A model: built in (``Model("delayed_pd", variant="paper")``) or a model
    file (``Model("my_magnet.toml")``).

    ``parameters``, ``states``, ``inputs`` and ``outputs`` map each name to its
    description (unit, description; a parameter also its default ``value``,
    ``symbol``, ``min``, ``max``). A model pickles with its model file's text,
    so Dask workers without the file can use it.
    """

    def __init__(self, name, variant=None):
        if isinstance(name, Model):
            name, variant = name._spec()[0], variant or name.variant or None
        self._file = None
        self._text = None
        # the native loader reads the file (with the command line's messages);
        # its text is kept for pickling
        self._native = _native.load(name, variant)
        if _native_is_path(name):
            with open(name, encoding="utf-8") as f:
                self._file, self._text = name, f.read()
        self._name = name
        self.description = _objects(self._native.describe())

    @classmethod
    def _restore(cls, name, variant, file, text):
        m = cls.__new__(cls)
        m._name, m._file, m._text = name, file, text
        m._native = _native.load_text(file, text, variant) if text is not None else _native.load(name, variant)
        m.description = _objects(m._native.describe())
        return m

    def _spec(self):
        return (self._name, self.variant or None, self._file, self._text)

    def __reduce__(self):
        return (Model._restore, self._spec())

    @property
    def name(self):
        """The model's name."""
        return self._native.name

    @property
    def variant(self):
        """The variant ("" for a model without variants)."""
        return self._native.variant

    @property
    def parameters(self):
        return {p.name: p for p in self.description.parameters}

    @property
    def states(self):
        return {q.name: q for q in self.description.states}

    @property
    def inputs(self):
        return {q.name: q for q in self.description.inputs}

    @property
    def outputs(self):
        return {q.name: q for q in self.description.outputs}

    def equilibrium(self, **params):
        """The equilibrium state (name -> value, SI) for these parameter values."""
        x = _native.equilibrium(self._native, _pairs(params))
        return dict(zip(self.states, x))

    def __repr__(self):
        return f"maglev.Model({self.name!r}, variant={self.variant!r})" if self.variant else f"maglev.Model({self.name!r})"


def _native_is_path(name):
    return name.endswith(".toml") or "/" in name or _os.sep in name


def _model(model, variant=None):
    if isinstance(model, Model) and variant is None:
        return model
    if not isinstance(model, (str, Model)):
        raise MaglevError(f"model must be a name, a model file's path or a maglev.Model, not {type(model).__name__}")
    return Model(model, variant)


def _pairs(values):
    """``{name: value}`` as the native ``[(name, float)]``; non-numbers refused by name."""
    if values is None:
        return []
    if not isinstance(values, dict):
        raise MaglevError(f"set must be a dict of name -> value, not {type(values).__name__}")
    out = []
    for k, v in values.items():
        try:
            out.append((str(k), float(v)))
        except (TypeError, ValueError):
            raise MaglevError(f"`{k}` = {v!r} is not a number") from None
    return out


def _range(r, what="range"):
    if r is None:
        return None
    try:
        lo, hi = r
        return (float(lo), float(hi))
    except (TypeError, ValueError):
        raise MaglevError(f"{what} must be a pair (LO, HI) of numbers, not {r!r}") from None


def models():
    """Every built-in model's description (``maglev models --json``)."""
    return _objects(_native.models())


def simulate(model, stop, set=None, dt=1e-3, rtol=1e-6, atol=1e-9, rk4=None, max_rows=10_000_000, variant=None):
    """Integrates the model from its equilibrium (or the states in ``set``) to
    ``stop`` s, sampled every ``dt`` s (``maglev simulate``).

    Returns ``{"time": array, <state>: array, ..., <output>: array}`` (numpy,
    SI units). A run that leaves the model's domain raises
    :class:`PhysicalFault` (``time``, ``reason``, ``constraint``, and the rows
    up to the fault as ``result``); one that fails numerically raises
    :class:`SimulationError`.
    """
    import numpy as np

    m = _model(model, variant)
    names, raw, fault = _native.simulate(
        m._native, _pairs(set), float(stop), float(dt), float(rtol), float(atol),
        None if rk4 is None else float(rk4), int(max_rows),
    )
    rows = np.frombuffer(raw, dtype=np.float64).reshape(-1, len(names))
    result = {n: rows[:, j].copy() for j, n in enumerate(names)}
    if fault is not None:
        t, constraint, message = fault
        if constraint is not None:
            raise PhysicalFault(message, t, message, result, constraint)
        raise SimulationError(message, t, message, result)
    return result


def stability(model, set=None, variant=None):
    """Whether the equilibrium is asymptotically stable, by its rightmost
    characteristic root (``maglev analyze stability``)."""
    return _objects(_native.stability(_model(model, variant)._native, _pairs(set)))


def stability_region(model, x, xs, y, ys, set=None, variant=None):
    """Stability of the equilibrium on the grid ``xs`` x ``ys`` of two
    parameters, in this process on every core (rayon): a boolean numpy array
    with one row per value of ``y``."""
    import numpy as np

    m = _model(model, variant)
    rows = _native.stability_region(m._native, _pairs(set), x, [float(v) for v in xs], y, [float(v) for v in ys])
    return np.array(rows, dtype=bool).reshape(len(ys), len(xs))


def hopf(model, param, range=None, set=None, samples=40, variant=None):
    """Hopf points of the equilibrium in ``param`` with the normal form of the
    cycle (``maglev analyze hopf``): the first, the others in ``others``."""
    m = _model(model, variant)
    return _objects(_native.hopf(m._native, _pairs(set), param, _range(range), int(samples)))


def floquet(model, forcing="f", param=None, set=None, ignore_constraints=False, nodes=16, check=None, count=6,
            variant=None):
    """Floquet multipliers of the periodic response of a forced model, or of
    the orbit of an autonomous one born at its Hopf point in ``param``
    (``maglev analyze floquet``); ``check=N`` adds the finite-difference
    cross-check with N stages."""
    m = _model(model, variant)
    return _objects(_native.floquet(
        m._native, _pairs(set), forcing, param, bool(ignore_constraints), int(nodes),
        None if check is None else int(check), int(count),
    ))


def ihb(model, range, param="f", set=None, points=None, harmonics=6, variant=None):
    """Periodic responses along the forcing frequency by harmonic balance
    (``maglev analyze ihb``)."""
    m = _model(model, variant)
    r = _range(range)
    if r is None:
        raise MaglevError("range (LO, HI) is required")
    return _objects(_native.ihb(m._native, _pairs(set), param, r, None if points is None else int(points),
                                int(harmonics)))


def critical_delay(model, delay, range=None, set=None, forcing="f", samples=40, nodes=12, check=None, variant=None):
    """The delay at which the periodic response (forced model) or the
    equilibrium loses stability (``maglev analyze critical-delay``)."""
    m = _model(model, variant)
    return _objects(_native.critical_delay(
        m._native, _pairs(set), delay, _range(range), forcing, int(samples), int(nodes),
        None if check is None else int(check),
    ))


def branch(model, param, range=None, set=None, ignore_constraints=False, nodes=24, variant=None):
    """The branch of periodic orbits from a Hopf point in ``param``
    (``maglev analyze branch``)."""
    m = _model(model, variant)
    return _objects(_native.branch(m._native, _pairs(set), param, _range(range), bool(ignore_constraints),
                                   int(nodes)))


def hopf_curve(model, params, range=None, set=None, variant=None):
    """The Hopf curve in two parameters ``params = (p1, p2)`` with the first
    Lyapunov coefficient along it (``maglev analyze hopf-curve``)."""
    m = _model(model, variant)
    try:
        p1, p2 = params
    except (TypeError, ValueError):
        raise MaglevError(f"params must be two parameter names (P1, P2), not {params!r}") from None
    return _objects(_native.hopf_curve(m._native, _pairs(set), p1, p2, _range(range)))


from ._sweep import fmu_sweep, sweep  # noqa: E402
