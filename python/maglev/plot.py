"""Plots of parameter studies with the units of their model.

>>> df = maglev.sweep("stability", {"kd": kds, "kp": kps}, model="beam_mode")
>>> maglev.plot.stability_map(df, "kp", "kd")
"""


def stability_map(df, x, y, ax=None, column="stable", model=None):
    """The stable points of a sweep (``df[column]``, default ``stable``) over
    the grid of `x` and `y`: filled where stable, with axis labels in the
    units of the sweep's model (``df.attrs``, or `model` given as a name or
    :class:`maglev.Model`). Returns the axes."""
    import matplotlib.pyplot as plt
    import numpy as np

    from . import Model, MaglevError

    for n in (x, y, column):
        if n not in df.columns:
            raise MaglevError(f"the sweep has no column `{n}`; its columns: {', '.join(map(str, df.columns))}")
    units = dict(df.attrs.get("units", {}))
    if model is not None:
        m = model if isinstance(model, Model) else Model(model)
        for n in (x, y):
            for table in (m.parameters, m.states, m.inputs):
                if n in table:
                    units[n] = table[n].unit
    if ax is None:
        _, ax = plt.subplots()
    table = df.pivot_table(index=y, columns=x, values=column, aggfunc="first")
    xs, ys = table.columns.to_numpy(dtype=float), table.index.to_numpy(dtype=float)
    values = table.to_numpy(dtype=float)
    ax.pcolormesh(xs, ys, np.ma.masked_invalid(values), shading="nearest", cmap="Blues", vmin=0, vmax=1.4)
    if np.nanmin(values) < 1 <= np.nanmax(values):
        ax.contour(xs, ys, values, levels=[0.5], colors="black", linewidths=1)
    label = lambda n: f"{n} [{units[n]}]" if units.get(n) else n  # noqa: E731
    ax.set_xlabel(label(x))
    ax.set_ylabel(label(y))
    name = df.attrs.get("model") or getattr(model, "name", model) or ""
    ax.set_title(f"{name}: {column} (filled)" if name else f"{column} (filled)")
    return ax
