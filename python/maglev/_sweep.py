"""Parameter studies on Dask: one analysis over a grid of points.

The grid is cut into chunks, each chunk one Dask task (``Client.map``); a
worker evaluates its chunk's points one after another (the workers are the
parallelism). Dask recomputes the tasks of a worker that is lost, and
``retries`` reruns a task that raised. Everything about the grid is checked
here, before the first task is sent.
"""

import itertools
import math
import numbers
import os

from . import MaglevError, _model, _native, _pairs

#: The named analyses of :func:`sweep`.
ANALYSES = ("stability", "hopf", "critical_delay", "floquet", "simulate")


#: The most points a sweep takes unless told otherwise (``max_points=``):
#: a grid's points are held in memory, ~100 bytes each.
MAX_POINTS = 10_000_000


def _grid(grid, max_points=MAX_POINTS):
    """The points as (names, list of tuples) from a dict (its product, the
    first name varying slowest) or a pandas DataFrame; every value a finite
    number, at most ``max_points`` points."""
    try:
        import pandas as pd
    except ImportError:  # pragma: no cover
        pd = None
    if pd is not None and isinstance(grid, pd.DataFrame):
        names = [str(c) for c in grid.columns]
        columns = [list(grid[c]) for c in grid.columns]
    elif isinstance(grid, dict):
        names = [str(k) for k in grid]
        columns = []
        for k, v in grid.items():
            if isinstance(v, (str, bytes)) or not hasattr(v, "__iter__"):
                raise MaglevError(f"grid: `{k}` must be a sequence of values, not {v!r}")
            columns.append(list(v))
    else:
        raise MaglevError(f"grid must be a dict of name -> values or a pandas DataFrame, not {type(grid).__name__}")
    if not names:
        raise MaglevError("grid: no parameters")
    if len(set(names)) != len(names):
        raise MaglevError(f"grid: a name appears twice in {names}")
    # the size first: a huge product is refused before its values are looked at
    size = math.prod(len(c) for c in columns) if isinstance(grid, dict) else len(columns[0])
    if size > max_points:
        raise MaglevError(
            f"grid: {size:.3g} points, more than max_points = {max_points:.3g} (raise it to allow, "
            "or split the study into several sweeps)"
        )
    for k, col in zip(names, columns):
        if not col:
            raise MaglevError(f"grid: `{k}` has no values")
        for j, v in enumerate(col):
            if isinstance(v, bool) or not isinstance(v, numbers.Real):
                raise MaglevError(f"grid: `{k}`[{j}] = {v!r} is not a number")
            if not math.isfinite(v):
                raise MaglevError(f"grid: `{k}`[{j}] = {v} is not finite")
    if isinstance(grid, dict):
        points = list(itertools.product(*[[float(v) for v in c] for c in columns]))
    else:
        points = [tuple(float(v) for v in row) for row in zip(*columns)]
    return names, points


def _check_names(analysis, model, names, values, fixed):
    """The model, after every grid name (and its values, `name -> list`) and
    the fixed `set=` values are checked against it."""
    m = _model(model, fixed.get("variant"))
    params = m.parameters
    if analysis == "stability":
        known = set(params)
    else:
        known = set(params) | set(m.states) | set(m.inputs)
    for n in names:
        if n not in known:
            kind = "parameter" if analysis == "stability" else "parameter, state or input"
            raise MaglevError(f"grid: `{n}` is not a {kind} of {m.name}; known: {', '.join(sorted(known))}")
        p = params.get(n)
        if p is not None:
            lo = -math.inf if p.min is None else p.min
            hi = math.inf if p.max is None else p.max
            outside = [v for v in values[n] if not lo <= v <= hi]
            if outside:
                raise MaglevError(f"grid: `{n}` = {outside[0]} {p.unit} is outside its range [{lo}, {hi}] (model file)")
    overlap = set(names) & set((fixed.get("set") or {}))
    if overlap:
        raise MaglevError(f"grid: {sorted(overlap)} also in set=; give each value once")
    # the fixed values resolved as every task will resolve them (names, finite, ranges)
    _native.check(m._native, _pairs(fixed.get("set")))
    return m


def _flatten(prefix, value, row):
    """A result's fields as columns (the one naming of
    :func:`maglev._results.flatten`)."""
    from ._results import flatten

    row.update(flatten(value if isinstance(value, dict) else {prefix: value}, f"{prefix}." if prefix and isinstance(value, dict) else ""))


def _point_row(analysis, model, point, fixed):
    import maglev

    options = {k: v for k, v in fixed.items() if k != "set"}
    values = dict(fixed.get("set") or {})
    values.update(point)
    row = {}
    try:
        if callable(analysis):
            out = analysis(**point)
            if isinstance(out, dict):
                _flatten("", out, row)
            else:
                row["value"] = out
        elif analysis == "simulate":
            try:
                r = maglev.simulate(model, set=values, **options)
                row["fault"], row["fault.time"] = None, None
            except maglev.SimulationError as e:
                r, row["fault"], row["fault.time"] = e.result, e.reason, e.time
            for k, v in r.items():
                if k != "time":
                    row[f"{k}.final"], row[f"{k}.min"], row[f"{k}.max"] = float(v[-1]), float(v.min()), float(v.max())
            row["time.final"] = float(r["time"][-1])
        else:
            _flatten("", getattr(maglev, analysis)(model, set=values, **options), row)
        row.setdefault("error", None)
    except MaglevError as e:
        row["error"] = str(e)
    except Exception as e:  # a callable's own failure is its point's error, as an analysis' is
        if not callable(analysis):
            raise
        row["error"] = f"{type(e).__name__}: {e}"
    return row


_RESTORED = {}


def _restored(spec):
    """A task's model, loaded once per worker process (a model file is
    generated from its text only the first time)."""
    import maglev

    if spec is None:
        return None
    if spec not in _RESTORED:
        _RESTORED[spec] = maglev.Model._restore(*spec)
    return _RESTORED[spec]


def _chunk(analysis, spec, names, points, fixed):
    """One task: the results at a chunk of points, as a DataFrame (cheap for
    Dask to size and move, unlike a list of dicts)."""
    import pandas as pd

    import maglev

    model = _restored(spec)
    if analysis == "stability":
        flat = [float(v) for p in points for v in p]
        out = _native.stability_points(model._native, maglev._pairs(fixed.get("set")), list(names), flat)
        return pd.DataFrame(out, columns=["rightmost_re", "rightmost_im", "stable"])
    return pd.DataFrame.from_records([_point_row(analysis, model, dict(zip(names, p)), fixed) for p in points])


_SESSION = None


def _session_client(workers):
    """The client a sweep runs on when none is given: the Dask client already
    open in this session (``distributed.get_client()``), else one LocalCluster
    of this package's, made on the first sweep and kept for the session
    (closed at exit): threads in this process (the analyses release the GIL,
    so they run in parallel, and a script needs no ``if __name__ ==
    "__main__"`` guard, which spawned process workers would need)."""
    global _SESSION
    from dask.distributed import Client, LocalCluster, get_client

    try:
        return get_client()
    except ValueError:  # no client in this session
        pass
    if _SESSION is None or _SESSION[1].status != "running":
        cluster = LocalCluster(n_workers=1, threads_per_worker=workers, processes=False, dashboard_address=None)
        _SESSION = (cluster, Client(cluster, set_as_default=False))
        import atexit

        atexit.register(_close_session)
    return _SESSION[1]


def _close_session():
    global _SESSION
    if _SESSION is not None:
        cluster, client = _SESSION
        _SESSION = None
        client.close()
        cluster.close()


def _client_and_cleanup(client, workers):
    """The client to use; nothing to clean up (a session's cluster stays)."""
    if client is not None:
        return client, lambda: None
    return _session_client(workers), lambda: None


def _gather(client, futures, progress):
    """The futures' results in order; with ``progress``, a count of the
    finished tasks on standard error (a widget in a notebook), so that
    standard output carries nothing but what the user prints."""
    if progress and len(futures) > 1:
        import sys

        if "ipykernel" in sys.modules:
            from dask.distributed import progress as bar

            bar(futures)
        else:
            from dask.distributed import as_completed

            done = 0
            for _ in as_completed(futures, loop=client.loop):
                done += 1
                print(f"\r  {done}/{len(futures)} tasks", end="", file=sys.stderr, flush=True)
            print(file=sys.stderr)
    return client.gather(futures)


def _workers(client):
    try:
        return max(1, len(client.scheduler_info().get("workers", {})))
    except Exception:  # a client-like object without a scheduler
        return 1


def _frame(names, points, parts):
    """The points' values beside their results, in grid order."""
    import pandas as pd

    inputs = pd.DataFrame(points, columns=names)
    results = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()
    # a column that is a grid name too (a callable returning its input) keeps the grid's
    results = results.drop(columns=[c for c in results.columns if c in names])
    df = pd.concat([inputs, results], axis=1)
    # what describes the study rather than a point (the model, the parameter, the
    # normalisation of c1), the same for every point, is a property of the frame
    for c in _DESCRIPTIVE & set(df.columns):
        values = df[c].dropna().unique()
        if len(values) == 1 and df[c].notna().all():
            df.attrs[c] = values[0]
            df = df.drop(columns=[c])
    return df


_DESCRIPTIVE = {"model", "variant", "param", "delay", "normalization", "method", "continuation"}


def sweep(analysis, grid, client=None, chunk=None, retries=1, progress=True, workers=None, max_points=MAX_POINTS,
          **fixed):
    """Evaluates one analysis at every point of a grid on Dask.

    analysis: "stability" (the rightmost characteristic root and ``stable``),
        "hopf", "critical_delay", "floquet", "simulate" (final, min and max of
        every state and output, and ``fault`` with ``fault.time``), or a callable taking a point's
        values as keyword arguments and returning a dict (or a value).
    grid: ``{name: values}`` (their product; the first name varies slowest) or
        a pandas DataFrame of points. Names are parameters (also states or
        inputs, except for "stability") of the model.
    client: a ``dask.distributed.Client``; default the session's client
        (``distributed.get_client()``) if one is open, else a LocalCluster
        made once for the session: ``workers`` threads (default: the cores)
        in this process (the analyses release the GIL). Give a client of
        process workers, or of a cluster (dask-jobqueue, dask-kubernetes),
        for more.
    progress: a count of finished tasks on standard error (a widget in a
        notebook); standard output carries only what you print.
    chunk: points per task (default: about 8 tasks per worker).
    fixed: ``model=...`` (with a named analysis), ``set={...}`` for values
        that stay fixed, and the analysis' own arguments (e.g. ``param="kp"``).

    max_points: the largest grid accepted (its points are held in memory).

    Returns a pandas DataFrame: one row per point, in grid order, with the
    point's values and the result's fields (``error`` holds the message where
    an analysis failed at a point, e.g. no Hopf point in range, or where a
    callable raised: ``"ZeroDivisionError: division by zero"``; Ctrl-C and
    other ``BaseException`` subclasses still stop the study).
    """
    names, points = _grid(grid, max_points)
    spec = None
    if callable(analysis):
        pass
    elif analysis in ANALYSES:
        if "model" not in fixed:
            raise MaglevError(f"sweep({analysis!r}) needs model=...")
        model = fixed.pop("model")
        values = {n: [p[j] for p in points] for j, n in enumerate(names)}
        m = _check_names(analysis, model, names, values, fixed)
        spec = m._spec()
        if analysis == "stability" and set(fixed) - {"set", "variant"}:
            raise MaglevError(f"sweep('stability') takes only model=, set= and variant=, not {sorted(set(fixed) - {'set', 'variant'})}")
        fixed.pop("variant", None)
    else:
        raise MaglevError(f"unknown analysis {analysis!r}; the analyses are: {', '.join(ANALYSES)} (or a callable)")
    if chunk is not None and (not isinstance(chunk, numbers.Integral) or chunk < 1):
        raise MaglevError(f"chunk must be a positive integer, not {chunk!r}")
    client, close = _client_and_cleanup(client, workers or os.cpu_count() or 1)
    try:
        n = chunk or max(1, math.ceil(len(points) / (8 * _workers(client))))
        blocks = [points[i:i + n] for i in range(0, len(points), n)]
        futures = client.map(
            _chunk, [analysis] * len(blocks), [spec] * len(blocks), [names] * len(blocks), blocks,
            [fixed] * len(blocks), retries=retries, pure=False,
        )
        parts = _gather(client, futures, progress)
    finally:
        close()
    df = _frame(names, points, parts)
    if spec is not None:
        # what the grid's columns are, for plots with the model's units
        df.attrs["analysis"] = analysis
        df.attrs["model"], df.attrs["variant"] = m.name, m.variant
        df.attrs["units"] = {n: _unit(m, n) for n in names}
    return df


def _unit(m, name):
    for table in (m.parameters, m.states, m.inputs):
        if name in table:
            return table[name].unit
    return ""


_EXTRACTED = {}


# fmpy routes every FMU's log calls through one C proxy (it formats the
# FMI logger's varargs) that keeps the callbacks of the last call that armed
# it; callbacks that live as long as the process, re-armed before each use,
# keep it from calling freed memory.
_CALLBACKS = None
_MESSAGES = {}


_PRINTING = None


def _record(env, instance, status, category, message):
    name = instance.decode("utf-8", "replace") if instance else ""
    if name.startswith("maglev_sweep_"):
        _MESSAGES.setdefault(name, []).append((status, message.decode("utf-8", "replace") if message else ""))


def _armed(logger):
    """Process-long callbacks with `logger`, the proxy armed with them."""
    from ctypes import byref

    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(cb))
    return cb


def _callbacks():
    """The recording callbacks, armed (made once per process)."""
    from ctypes import byref

    from fmpy.logging import addLoggerProxy

    global _CALLBACKS
    if _CALLBACKS is None:
        _CALLBACKS = _armed(_record)
    addLoggerProxy(byref(_CALLBACKS))
    return _CALLBACKS


def _printing_again():
    """The proxy armed with process-long callbacks that print, as fmpy's own
    do, for the runs that follow in this process."""
    from ctypes import byref

    from fmpy.fmi2 import printLogMessage
    from fmpy.logging import addLoggerProxy

    global _PRINTING
    if _PRINTING is None:
        _PRINTING = _armed(printLogMessage)
    addLoggerProxy(byref(_PRINTING))


def _stop_reason(where, description, names, point, stop, step):
    """Why a run of the FMU that fmpy ended early stopped: the same run once
    more, step by step, with the FMU's log messages kept; the last warning or
    error it logged (its fmi2Discard reason)."""
    import itertools as _it

    from fmpy.fmi2 import FMU2Slave

    name = f"maglev_sweep_{os.getpid()}_{next(_RUNS)}"
    vrs = {v.name: v.valueReference for v in description.modelVariables}
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=where,
                    modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
    try:
        fmu.instantiate(callbacks=_callbacks(), loggingOn=True)
        fmu.setupExperiment(startTime=0.0)
        fmu.setReal([vrs[n] for n in names], [float(v) for v in point])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for k in _it.count():
            t = k * step
            if t >= stop:
                break
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=min(step, stop - t))
    except Exception:  # the discard (or error) itself: its reason was logged
        pass
    finally:
        try:
            fmu.terminate()
        except Exception:
            pass
        try:
            fmu.freeInstance()
        except Exception:
            pass
        _printing_again()
    logged = [m for status, m in _MESSAGES.pop(name, []) if status >= 1]
    return logged[-1] if logged else "no reason logged"


_RUNS = itertools.count()


def _fmu_chunk(fmu, names, points, stop, outputs, step):
    """One task: fmpy simulations of a chunk of points (the FMU extracted once
    per worker). A run that ends before `stop` (fmpy stops quietly at an
    fmi2Discard with terminated) is the point's error, with the time it
    stopped and the FMU's reason."""
    import fmpy

    key = os.path.abspath(fmu)
    if key not in _EXTRACTED:
        _EXTRACTED[key] = (fmpy.extract(fmu), fmpy.read_model_description(fmu))
    where, description = _EXTRACTED[key]
    import pandas as pd

    rows = []
    for p in points:
        row = {}
        try:
            r = fmpy.simulate_fmu(
                where, model_description=description, stop_time=stop, output_interval=step,
                start_values=dict(zip(names, p)), output=list(outputs),
            )
            for o in outputs:
                v = r[o]
                row[f"{o}.final"], row[f"{o}.min"], row[f"{o}.max"] = float(v[-1]), float(v.min()), float(v.max())
            t_end = float(r["time"][-1])
            row["time.final"] = t_end
            if t_end < stop - 0.5 * step:
                reason = _stop_reason(where, description, names, p, stop, step)
                row["error"] = f"the FMU stopped the run at t = {t_end} s of {stop} s: {reason}"
            else:
                row["error"] = None
        except Exception as e:  # fmpy raises on fmi2Error: the point's result
            row["error"] = str(e)
        rows.append(row)
    return pd.DataFrame.from_records(rows)


def fmu_sweep(fmu_path, grid, stop, outputs, step=None, client=None, chunk=None, retries=1, progress=True,
              workers=None, max_points=MAX_POINTS):
    """fmpy simulations of an FMU at every point of a grid (start values of
    its parameters or inputs), as Dask tasks; per point the final, min and
    max of each output, and ``error`` where the run failed (e.g. the FMU's
    fmi2Discard at a closing gap)."""
    import fmpy

    names, points = _grid(grid, max_points)
    try:
        description = fmpy.read_model_description(fmu_path)
    except Exception as e:
        raise MaglevError(f"cannot read the FMU {fmu_path}: {e}") from None
    variables = {v.name: v for v in description.modelVariables}
    for n in names:
        v = variables.get(n)
        if v is None or v.causality not in ("parameter", "input") or v.variability == "constant":
            settable = sorted(k for k, v in variables.items() if v.causality in ("parameter", "input"))
            raise MaglevError(f"grid: `{n}` is not a parameter or input of {fmu_path}; they are: {', '.join(settable)}")
    outputs = [outputs] if isinstance(outputs, str) else list(outputs)
    for o in outputs:
        if o not in variables:
            raise MaglevError(f"`{o}` is not a variable of {fmu_path}")
    if not (isinstance(stop, numbers.Real) and math.isfinite(stop) and stop > 0):
        raise MaglevError(f"stop must be a positive number of seconds, not {stop!r}")
    step = step or (description.defaultExperiment.stepSize if description.defaultExperiment else None) or stop / 500
    client, close = _client_and_cleanup(client, workers or os.cpu_count() or 1)
    try:
        n = chunk or max(1, math.ceil(len(points) / (8 * _workers(client))))
        blocks = [points[i:i + n] for i in range(0, len(points), n)]
        futures = client.map(
            _fmu_chunk, [os.path.abspath(fmu_path)] * len(blocks), [names] * len(blocks), blocks,
            [float(stop)] * len(blocks), [outputs] * len(blocks), [float(step)] * len(blocks),
            retries=retries, pure=False,
        )
        parts = _gather(client, futures, progress)
    finally:
        close()
    return _frame(names, points, parts)
