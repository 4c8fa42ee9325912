"""What a result is in a notebook: its units, a pandas DataFrame of its
points, a matplotlib figure, an HTML table. The units come from the model
the result names (its parameters' and states' units), never typed by hand.

A result's kind follows from its fields (the JSON the command line prints):
a branch has ``hopf`` and ``points``, a Hopf curve ``params`` and
``points``, a branch of equilibria ``param``, ``points`` and ``ends``, a
frequency response ``continuation``; every other result is one row of
scalars.
"""

import html as _html


def kind(r):
    """"branch", "hopf_curve", "cycle_curve", "equilibria", "frequency_response", "run" or "point"."""
    if "points" in r and "hopf" in r:
        return "branch"
    if "points" in r and "params" in r and "start" in r:
        return "cycle_curve"
    if "points" in r and "param" in r and "ends" in r:
        return "equilibria"
    if "points" in r and "params" in r:
        return "hopf_curve"
    if "points" in r and "continuation" in r:
        return "frequency_response"
    return "point"


def _description(r):
    """The model's description (parameters and states with units), or None."""
    from . import Model

    name = r.get("model")
    if not name:
        return None
    try:
        return Model(name, r.get("variant") or None)
    except Exception:  # a model file that is not at hand: no units
        return None


def _unit_of(model, name):
    if model is None:
        return ""
    for table in (model.parameters, model.states, model.inputs, model.outputs):
        if name in table:
            return table[name].unit
    return ""


def _per(a, b):
    """The unit of a quantity of unit `a` per unit of `b`."""
    if not b or b == "1":
        return a
    return f"{a}/({b})" if " " in b or "/" in b else f"{a}/{b}"


def units(r):
    """Field -> SI unit, flattened as in :func:`frame` (``amplitude.z``)."""
    m = _description(r)
    out = {"period": "s", "omega": "rad/s", "l1": "s", "frequency": "Hz", "largest": "1",
           "spectral_radius": "1", "trivial_error": "1", "accuracy": "1", "margin": "",
           "equilibrium_omega": "rad/s", "multiplier": "1", "rightmost": "1/s, rad/s"}
    states = list(m.states) if m is not None else []
    for s in states:
        out[f"amplitude.{s}"] = _unit_of(m, s)
        out[f"mean.{s}"] = _unit_of(m, s)
        out[f"state.{s}"] = _unit_of(m, s)
    out["unstable"] = "1"
    k = kind(r)
    if k == "branch" or "param" in r:
        p = r.get("param", "")
        pu = _unit_of(m, p)
        out.update({p: pu, "critical": pu, "range": pu, "dlambda_dparam": _per("1/s", pu),
                    "period_slope": _per("s", pu)})
        if "critical" in r and "direction" in r and "c1" in r:  # a Hopf point: amplitude per sqrt(param)
            for s in states:
                out[f"amplitude.{s}"] = _per(_unit_of(m, s), f"sqrt({pu})" if pu else "")
    if k == "hopf_curve":
        for p in r["params"]:
            out[p] = _unit_of(m, p)
        out["range"] = _unit_of(m, r["params"][0])
    if k == "cycle_curve":
        for p in r["params"]:
            out[p] = _unit_of(m, p)
        out["range"] = _unit_of(m, r["params"][1])
        out["start_range"] = _unit_of(m, r["params"][0])
        out["harmonics"] = "1"
        out["angle"] = "rad"
    if "delay" in r:  # a critical delay
        out.update({"critical": "s", "range": "s", "equilibrium_critical": "s"})
    if k == "frequency_response":
        out[r.get("param", "f")] = "Hz"
    return out


# the [re, im] pairs of results; every other pair of numbers is a range
# (`range_lo`, `range_hi`) or two values (`stages.0`, `stages.1`)
COMPLEX = {"c1", "dlambda_dparam", "multiplier", "rightmost"}


def flatten(d, prefix=""):
    """A result's fields as columns, one naming for DataFrames, sweeps and
    CSV: a dict by `prefix.key` (``amplitude.z``), a complex pair [re, im]
    as ``c1_re``, ``c1_im``, a range as ``range_lo``, ``range_hi``, another
    pair of numbers as ``name.0``, ``name.1``; anything else as it is."""
    out = {}
    for key, v in d.items():
        name = f"{prefix}{key}"
        if isinstance(v, dict):
            out.update(flatten(v, name + "."))
        elif (isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v)
              and not any(isinstance(x, bool) for x in v)):
            a, b = ("_re", "_im") if key in COMPLEX else ("_lo", "_hi") if key == "range" else (".0", ".1")
            out[name + a], out[name + b] = v
        else:
            out[name] = v
    return out


def frame(r):
    """A pandas DataFrame: a branch's, a curve's or a response's points, one
    row each (the parameter as a column named by it); else the result's
    scalars as one row. Fields the same for every row (model, variant,
    normalisation...) go to ``df.attrs``."""
    import pandas as pd

    k = kind(r)
    if k == "point":
        row = {key: v for key, v in flatten(r).items() if not isinstance(v, list)}
        df = pd.DataFrame([row])
    else:
        rows = []
        for p in r["points"]:
            row = flatten({key: v for key, v in p.items() if key != "multipliers"})
            if k in ("branch", "equilibria"):
                row = {r["param"]: row.pop("param"), **row}
            rows.append(row)
        df = pd.DataFrame(rows)
    df.attrs.update({key: r[key] for key in ("model", "variant", "param", "params", "normalization", "kind",
                                             "continuation") if key in r})
    df.attrs["units"] = {c: u for c, u in units(r).items() if c in df.columns}
    return df


def _label(name, unit):
    return f"{name} [{unit}]" if unit else name


def plot(r, ax=None, state=None):
    """A matplotlib figure of the result on `ax` (a new one by default): a
    branch as the amplitude of `state` (default: the first) against the
    parameter, stable solid and unstable dashed, special points marked and
    labelled; a branch of equilibria as `state` against the parameter
    likewise; a Hopf curve, solid where it bounds the stable region; a
    frequency response likewise. Returns the axes."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    k = kind(r)
    u = units(r)
    if k in ("branch", "frequency_response"):
        states = list(r["points"][0]["amplitude"]) if r["points"] else []
        m = _description(r)
        if state is None:
            state = list(m.states)[0] if m is not None else states[0]
        xkey = "param" if k == "branch" else "frequency"
        xname = r["param"] if k == "branch" else r.get("param", "f")
        xs = [p[xkey] for p in r["points"]]
        ys = [p["amplitude"][state] for p in r["points"]]
        st = [bool(p["stable"]) for p in r["points"]]
        _runs(ax, xs, ys, st, f"half peak-to-peak amplitude of {state}")
        for sp in r.get("special", []):
            y = _on_curve(xs, ys, sp["param"])
            ax.plot([sp["param"]], [y], "o", color="black", ms=5)
            ax.annotate(sp["kind"], (sp["param"], y), textcoords="offset points", xytext=(5, 5), fontsize=9)
        ax.set_xlabel(_label(xname, u.get(xname, "")))
        ax.set_ylabel(_label(f"amplitude of {state}", u.get(f"amplitude.{state}", "")))
    elif k == "equilibria":
        m = _description(r)
        names = list(r["points"][0]["state"]) if r["points"] else []
        if state is None:
            state = list(m.states)[0] if m is not None else names[0]
        xs = [p["param"] for p in r["points"]]
        ys = [p["state"][state] for p in r["points"]]
        st = [bool(p["stable"]) for p in r["points"]]
        _runs(ax, xs, ys, st, f"equilibria, {state}")
        for sp in r.get("special", []):
            ax.plot([sp["param"]], [sp["state"][state]], "o", color="black", ms=5)
            ax.annotate(sp["kind"], (sp["param"], sp["state"][state]), textcoords="offset points", xytext=(5, 5),
                        fontsize=9)
        ax.set_xlabel(_label(r["param"], u.get(r["param"], "")))
        ax.set_ylabel(_label(state, u.get(f"state.{state}", "")))
    elif k == "cycle_curve":
        p1, p2 = r["params"]
        ax.plot([p[p1] for p in r["points"]], [p[p2] for p in r["points"]], "-", color="C3",
                label=f"{r['kind']} of cycles" if r["kind"] == "fold" else r["kind"])
        for sp in r.get("special", []):
            ax.plot([sp[p1]], [sp[p2]], "o", color="black", ms=5)
            ax.annotate(sp["kind"], (sp[p1], sp[p2]), textcoords="offset points", xytext=(5, 5), fontsize=9)
        ax.set_xlabel(_label(p1, u.get(p1, "")))
        ax.set_ylabel(_label(p2, u.get(p2, "")))
    elif k == "hopf_curve":
        p1, p2 = r["params"]
        xs = [p[p1] for p in r["points"]]
        ys = [p[p2] for p in r["points"]]
        st = [p["others_unstable"] == 0 for p in r["points"]]
        _runs(ax, xs, ys, st, "Hopf curve", stable_label="bounds the stable region", unstable_label="other roots unstable")
        for sp in r.get("special", []):
            ax.plot([sp[p1]], [sp[p2]], "o", color="black", ms=5)
            ax.annotate(sp["kind"], (sp[p1], sp[p2]), textcoords="offset points", xytext=(5, 5), fontsize=9)
        ax.set_xlabel(_label(p1, u.get(p1, "")))
        ax.set_ylabel(_label(p2, u.get(p2, "")))
    else:
        raise ValueError(f"a {k} result has nothing to plot; see .to_frame()")
    title = r.get("model", "") + (f"/{r['variant']}" if r.get("variant") else "")
    ax.set_title(title)
    ax.legend(loc="best", fontsize=9)
    return ax


def _on_curve(xs, ys, x):
    """The curve's value at `x`, interpolated on the segment that brackets it
    (the nearest one where the curve folds), else at the nearest point."""
    best = None
    for i in range(len(xs) - 1):
        a, b = xs[i], xs[i + 1]
        if min(a, b) <= x <= max(a, b) and a != b:
            y = ys[i] + (ys[i + 1] - ys[i]) * (x - a) / (b - a)
            if best is None or abs(b - a) < best[0]:
                best = (abs(b - a), y)
    if best is not None:
        return best[1]
    return ys[min(range(len(xs)), key=lambda i: abs(xs[i] - x))]


def _runs(ax, xs, ys, stable, what, stable_label="stable", unstable_label="unstable"):
    """Solid where stable, dashed where not, each run joined to the next."""
    color = "C0"
    seen = set()
    i = 0
    while i < len(xs):
        j = i
        while j + 1 < len(xs) and stable[j + 1] == stable[i]:
            j += 1
        end = min(j + 1, len(xs) - 1)
        label = stable_label if stable[i] else unstable_label
        ax.plot(xs[i:end + 1], ys[i:end + 1], "-" if stable[i] else "--", color=color,
                label=None if label in seen else f"{what}: {label}")
        seen.add(label)
        i = j + 1


def _fmt(v, unit=""):
    if isinstance(v, float):
        s = f"{v:.10g}"
    elif isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v):
        s = f"[{v[0]:.6g}, {v[1]:.6g}]"
    else:
        s = str(v)
    return _html.escape(s + (f" {unit}" if unit else ""))


def html(r):
    """An HTML table of the result: scalar fields with their units, a list
    of points summarised by its length and range."""
    u = units(r)
    rows = []
    for key, v in r.items():
        if isinstance(v, list) and v and isinstance(v[0], dict):
            if key == "points":
                x = r.get("param") if kind(r) in ("branch", "equilibria") else ("frequency" if kind(r) == "frequency_response" else None)
                xs = [p.get("param", p.get("frequency")) for p in v] if x else []
                span = f": {x} from {min(xs):.6g} to {max(xs):.6g} {u.get(x, '')}" if xs else ""
                text = f"{len(v)} points{span} (.to_frame() for all)"
            else:
                text = "; ".join(", ".join(f"{a}={_fmt(b)}" for a, b in p.items() if not isinstance(b, (dict, list)))
                                 for p in v[:5]) + (" ..." if len(v) > 5 else "")
            rows.append((key, _html.escape(text)))
        elif isinstance(v, dict):
            rows.append((key, ", ".join(f"{a} = {_fmt(b, u.get(f'{key}.{a}', ''))}" for a, b in v.items())))
        elif isinstance(v, list) and len(v) > 6:
            rows.append((key, _html.escape(f"{len(v)} values")))
        else:
            rows.append((key, _fmt(v, u.get(key, "") if not isinstance(v, (str, bool)) else "")))
    body = "".join(f"<tr><th style='text-align:left'>{_html.escape(k)}</th><td style='text-align:left'>{v}</td></tr>"
                   for k, v in rows)
    return f"<table>{body}</table>"

