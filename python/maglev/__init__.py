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
import math as _math
import numbers as _numbers
from collections import abc as _abc
import os as _os

from . import _native, _results
from ._native import MaglevError

__all__ = [
    "MaglevError",
    "PhysicalFault",
    "SimulationError",
    "Result",
    "Run",
    "Model",
    "models",
    "defaults",
    "simulate",
    "stability",
    "stability_region",
    "hopf",
    "floquet",
    "ihb",
    "critical_delay",
    "branch",
    "hopf_curve",
    "cycle_curve",
    "equilibria",
    "sweep",
    "fmu_sweep",
    "plot",
    "ride",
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

    @property
    def units(self):
        """Field -> SI unit (from the model the result names), the fields
        flattened as in :meth:`to_frame` (``amplitude.z``)."""
        return _results.units(self)

    def to_frame(self):
        """A pandas DataFrame: a branch's, a Hopf curve's or a frequency
        response's points, one row each; any other result as one row. The
        units are in ``df.attrs["units"]``."""
        return _results.frame(self)

    def plot(self, ax=None, **options):
        """Draws the result with matplotlib (a branch, a Hopf curve or a
        frequency response; stable solid, unstable dashed, special points
        labelled, axes with units); returns the axes."""
        return _results.plot(self, ax=ax, **options)

    def _repr_html_(self):
        return _results.html(self)


class Run(dict):
    """A simulation: ``{"time": array, <state>: array, ..., <output>: array}``
    (numpy, SI units), with :meth:`to_frame` and :meth:`plot`."""

    def __init__(self, columns, model):
        super().__init__(columns)
        self.model = model

    @property
    def units(self):
        """Column -> SI unit."""
        m = self.model
        table = {"time": "s"}
        for group in (m.states, m.outputs):
            table.update({k: v.unit for k, v in group.items()})
        return {k: table.get(k, "") for k in self}

    def to_frame(self):
        """The rows as a pandas DataFrame with a ``time`` column (units in ``df.attrs["units"]``)."""
        import pandas as pd

        df = pd.DataFrame(dict(self))
        df.attrs["model"], df.attrs["units"] = self.model.name, self.units
        return df

    def plot(self, names=None, ax=None):
        """The variables `names` (default: the first state) against time; returns the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        names = [names] if isinstance(names, str) else (names or [next(iter(self.model.states))])
        u = self.units
        for n in names:
            ax.plot(self["time"], self[n], label=f"{n} [{u[n]}]" if u[n] else n)
        ax.set_xlabel("time [s]")
        ax.set_ylabel(", ".join(f"{n} [{u[n]}]" if u[n] else n for n in names))
        ax.set_title(self.model.name)
        if len(names) > 1:
            ax.legend(loc="best", fontsize=9)
        return ax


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
    return [(str(k), _number(f"`{k}`", v)) for k, v in values.items()]


def _number(name, v):
    """``v`` as a float, or MaglevError naming ``name``: not a number (``None``,
    a string, a bool) or beyond the largest float (``10**400``)."""
    if isinstance(v, bool) or not isinstance(v, _numbers.Real):
        raise MaglevError(f"{name} = {v!r} is not a number")
    try:
        return float(v)
    except OverflowError:
        digits = str(abs(int(v)))
        shown = f"{'-' if v < 0 else ''}{digits[0]}e{len(digits) - 1}"
        raise MaglevError(f"{name} = {shown} (about) is beyond the largest number, 1.8e308") from None


def _floats(name, values):
    """A sequence of numbers as floats, or MaglevError naming ``name`` (and
    the index of the offending value)."""
    if hasattr(values, "tolist") and callable(values.tolist):
        values = values.tolist()
    if isinstance(values, (str, bytes, dict)) or not isinstance(values, _abc.Iterable):
        raise MaglevError(f"{name} must be a sequence of numbers, not {type(values).__name__}")
    return [_number(f"{name}[{i}]", v) for i, v in enumerate(values)]


def models():
    """Every built-in model's description (``maglev models --json``)."""
    return _objects(_native.models())


def defaults(analysis):
    """The options an analysis takes where a keyword is left at ``None``:
    ``maglev.defaults("floquet").nodes`` is 16. ``analysis`` is one of
    "hopf", "floquet", "ihb", "critical_delay", "branch", "hopf_curve",
    "cycle_curve", "equilibria", "simulate"."""
    return _objects(_native.defaults(analysis))


def _plain(name, value):
    """A keyword's value as JSON takes it: numpy scalars as Python numbers,
    tuples as lists; a float that is not finite refused by name."""
    if hasattr(value, "tolist") and callable(value.tolist):  # numpy scalars and arrays
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(name, v) for v in value]
    if isinstance(value, float) and not _math.isfinite(value):
        raise MaglevError(f"{name} = {value} is not a finite number")
    return value


def _request(**options):
    """The request's JSON: the options given (``None`` ones take the
    request's defaults), by the names of its fields."""
    return _json.dumps({k: _plain(k, v) for k, v in options.items() if v is not None})


def simulate(model, stop, set=None, dt=None, rtol=None, atol=None, rk4=None, max_rows=None, max_bytes=None, variant=None):
    """Integrates the model from its equilibrium (or the states in ``set``) to
    ``stop`` s, sampled every ``dt`` s (``maglev simulate``; options left at
    ``None`` take ``defaults("simulate")``: dt 1 ms, rtol 1e-6,
    atol 1e-9, adaptive Dormand-Prince unless ``rk4`` gives a fixed step).
    A run whose rows would take more than ``max_bytes`` (4 GiB) is refused
    before it starts; the rows are held once, the columns are views of them.

    Returns ``{"time": array, <state>: array, ..., <output>: array}`` (numpy,
    SI units). A run that leaves the model's domain raises
    :class:`PhysicalFault` (``time``, ``reason``, ``constraint``, and the rows
    up to the fault as ``result``); one that fails numerically raises
    :class:`SimulationError`.
    """
    import numpy as np

    m = _model(model, variant)
    names, raw, fault = _native.simulate(
        m._native, _pairs(set),
        _request(stop=stop, dt=dt, rtol=rtol, atol=atol, rk4=rk4, max_rows=max_rows, max_bytes=max_bytes),
    )
    # one copy of the rows, the run's own (numpy reads them in place); the
    # columns are views of it
    rows = np.asarray(raw)
    result = Run({n: rows[:, j] for j, n in enumerate(names)}, m)
    if fault is not None:
        f = _json.loads(fault)
        if f["constraint"] is not None:
            raise PhysicalFault(f["message"], f["time"], f["message"], result, f["constraint"])
        raise SimulationError(f["message"], f["time"], f["message"], result)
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
    rows = _native.stability_region(m._native, _pairs(set), x, _floats("xs", xs), y, _floats("ys", ys))
    return np.array(rows, dtype=bool).reshape(len(ys), len(xs))


# Each analysis below passes its keywords, by the names of the request's
# fields, to the same request the command line builds from its flags
# (``samples`` is ``--samples``); an option left at ``None`` takes the
# request's default (:func:`defaults`).

def hopf(model, param, range=None, set=None, samples=None, variant=None):
    """Hopf points of the equilibrium in ``param`` with the normal form of the
    cycle (``maglev analyze hopf``): the first, the others in ``others``."""
    m = _model(model, variant)
    return _objects(_native.hopf(m._native, _pairs(set), _request(param=param, range=range, samples=samples)))


def floquet(model, forcing=None, param=None, set=None, ignore_constraints=None, nodes=None, check=None, count=None,
            variant=None, range=None):
    """Floquet multipliers of the periodic response of a forced model, or of
    the orbit of an autonomous one born at its Hopf point in ``param``
    (``maglev analyze floquet``); ``check=N`` adds the finite-difference
    cross-check with N stages; ``range`` (LO, HI) is where the Hopf point
    in ``param`` is sought (default half to one and a half times the value)."""
    m = _model(model, variant)
    req = _request(forcing=forcing, param=param, range=range, ignore_constraints=ignore_constraints, nodes=nodes,
                   check=check, count=count)
    return _objects(_native.floquet(m._native, _pairs(set), req))


def ihb(model, range, param=None, set=None, points=None, harmonics=None, variant=None):
    """Periodic responses along the forcing frequency by harmonic balance
    (``maglev analyze ihb``); ``range`` (LO, HI) in Hz is required."""
    m = _model(model, variant)
    req = _request(range=range, param=param, points=points, harmonics=harmonics)
    return _objects(_native.ihb(m._native, _pairs(set), req))


def critical_delay(model, delay, range=None, set=None, forcing=None, samples=None, nodes=None, check=None,
                   variant=None):
    """The delay at which the periodic response (forced model) or the
    equilibrium loses stability (``maglev analyze critical-delay``)."""
    m = _model(model, variant)
    req = _request(delay=delay, range=range, forcing=forcing, samples=samples, nodes=nodes, check=check)
    return _objects(_native.critical_delay(m._native, _pairs(set), req))


def branch(model, param, range=None, set=None, ignore_constraints=None, nodes=None, variant=None, hopf=None,
           from_=None):
    """The branch of periodic orbits from a Hopf point in ``param``
    (``maglev analyze branch``): the one nearest the value, or with
    ``hopf=N`` the N-th of the range (1: the lowest); with
    ``from_="period-doubling"`` the branch of twice the period switched onto
    at the first period doubling of that branch (``--from``). ``nodes`` is
    where the Floquet collocation starts; ``collocation`` says the nodes it
    was raised to and the estimated error of the multipliers."""
    m = _model(model, variant)
    req = _request(param=param, range=range, hopf=hopf, ignore_constraints=ignore_constraints, nodes=nodes,
                   **{"from": from_})
    return _objects(_native.branch(m._native, _pairs(set), req))


def hopf_curve(model, params, range=None, set=None, variant=None):
    """The Hopf curve in two parameters ``params = (p1, p2)`` with the first
    Lyapunov coefficient along it (``maglev analyze hopf-curve``)."""
    m = _model(model, variant)
    return _objects(_native.hopf_curve(m._native, _pairs(set), _request(params=params, range=range)))


def cycle_curve(model, kind, params, range=None, start_range=None, set=None, hopf=None, ignore_constraints=None,
                nodes=None, variant=None):
    """The curve of folds of cycles (``kind="fold"``), period doublings
    (``kind="period-doubling"``) or torus points (``kind="torus"``) in two
    parameters ``params = (p1, p2)``: the first such point of the branch in
    ``p1`` (from its Hopf point within ``start_range``) continued with ``p2``
    within ``range``, each point with its period and its critical Floquet
    multiplier by collocation, on a torus curve also the angle (rad) of the
    critical pair (``maglev analyze cycle-curve``)."""
    m = _model(model, variant)
    req = _request(kind=kind, params=params, range=range, start_range=start_range, hopf=hopf,
                   ignore_constraints=ignore_constraints, nodes=nodes)
    return _objects(_native.cycle_curve(m._native, _pairs(set), req))


def equilibria(model, param, range=None, set=None, variant=None):
    """The branch of equilibria in ``param`` through the equilibrium at its
    value, through folds, with every point's unstable roots and rightmost
    root, and its folds, Hopf points (``omega``, ``l1``) and branch points
    (``maglev analyze equilibria``). ``range`` must hold the value."""
    m = _model(model, variant)
    return _objects(_native.equilibria(m._native, _pairs(set), _request(param=param, range=range)))


def _fmu_libraries():
    """The FMU libraries this installation has, ``[(platform, path)]``: the
    wheel's own (``maglev/bin/``, beside its CLI), else, for a package used
    in place in a checkout, the newest of what ``cargo build --release
    --workspace``, ``cargo zigbuild`` (for glibc 2.17, as ``scripts/test-all``
    runs it) and ``scripts/build-win64`` built, as the CLI chooses;
    ``MAGLEV_FMU_LIBRARY`` and ``MAGLEV_FMU_LIBRARY_WIN64`` win over both."""
    here = _os.path.dirname(_os.path.abspath(__file__))
    target = _os.path.join(_os.path.dirname(_os.path.dirname(here)), "target")
    places = {
        "linux64": ("MAGLEV_FMU_LIBRARY", _os.path.join(here, "bin", "libmaglev_fmu.so"),
                    [_os.path.join(target, "release", "libmaglev_fmu.so"),
                     _os.path.join(target, "release", "deps", "libmaglev_fmu.so"),
                     _os.path.join(target, "x86_64-unknown-linux-gnu", "release", "libmaglev_fmu.so")]),
        "win64": ("MAGLEV_FMU_LIBRARY_WIN64", _os.path.join(here, "bin", "maglev_fmu.dll"),
                  [_os.path.join(target, "win64", "x86_64-pc-windows-gnu", "release", "maglev_fmu.dll")]),
    }
    found = []
    for platform, (var, own, built) in places.items():
        path = _os.environ.get(var)
        if not path and _os.path.isfile(own):
            path = own
        if not path:
            built = [p for p in built if _os.path.isfile(p)]
            path = max(built, key=_os.path.getmtime) if built else None
        if path:
            found.append((platform, path))
    return found


def fmu_build(model, out, platforms=None, fmi=2):
    """FMI 2.0 (``fmi=2``) or FMI 3.0 (``fmi=3``) Co-Simulation FMUs of every
    variant of ``model`` (a built-in name or a model file) in the folder
    ``out`` (``maglev fmu build MODEL --out OUT --fmi N``); their paths.
    ``platforms``: a list of ``"linux64"``, ``"win64"``; by default every
    platform whose library this installation has (the wheel carries both)."""
    if isinstance(fmi, bool) or not isinstance(fmi, int) or fmi not in (2, 3):
        raise MaglevError(f"fmi = {fmi!r}: the FMI version is 2 (FMI 2.0) or 3 (FMI 3.0)")
    if not isinstance(model, (str, _os.PathLike)):
        raise TypeError(f"model must be a built-in name or a model file's path, not {type(model).__name__}")
    if not isinstance(out, (str, _os.PathLike)):
        raise TypeError(f"out must be a folder's path, not {type(out).__name__}")
    have = dict(_fmu_libraries())
    if platforms is None:
        chosen = list(have)
    else:
        if isinstance(platforms, str) or not all(isinstance(p, str) for p in platforms):
            raise TypeError("platforms must be a list of platform names, e.g. ['linux64', 'win64']")
        chosen = list(platforms)
        for p in chosen:
            if p not in ("linux64", "win64"):
                raise MaglevError(f"unknown platform `{p}` (known: linux64, win64)")
            if p not in have:
                raise MaglevError(f"this installation has no {p} FMU library (the wheel from scripts/dist carries both)")
    if not chosen:
        raise MaglevError("this installation has no FMU library (the wheel from scripts/dist carries them)")
    paths = _native.fmu_build(_os.fspath(model), _os.fspath(out), [(p, have[p]) for p in chosen], fmi)
    import pathlib

    return [pathlib.Path(p) for p in paths]


__version__ = _native.VERSION.split(" ")[0]

from ._sweep import fmu_sweep, sweep  # noqa: E402
from . import plot  # noqa: E402,F401
from . import ride  # noqa: E402,F401
