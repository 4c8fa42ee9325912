"""Two stability maps from parameter sweeps on Dask (docs/python.md).

    .venv/bin/python docs/examples/stability_maps.py [--out docs/python_stability_maps.png] [--workers 2]

Left: where the equilibrium of beam_mode (Hu et al. 2020) is stable in the
(k_p, k_d) plane of its PD gains, coloured by the real part of the rightmost
characteristic root (Hu et al. 2020, Fig. 2 draws the same region).
Right: the critical delay t_p of aero_lift's equilibrium (Wu et al. 2021)
over its gains, where the equilibrium loses stability as the delay grows.
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from dask.distributed import Client, LocalCluster  # noqa: E402

import maglev  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="docs/python_stability_maps.png")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--side", type=int, default=40, help="points per axis of the critical-delay map")
    a = ap.parse_args()
    with LocalCluster(n_workers=a.workers, threads_per_worker=1, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        kp, kd = np.linspace(1000, 3000, 200), np.linspace(10, 300, 200)
        beam = maglev.sweep("stability", {"kd": kd, "kp": kp}, client=client, model="beam_mode")
        kp2, kd2 = np.linspace(1500, 3500, a.side), np.linspace(10, 60, a.side)
        delay = maglev.sweep("critical_delay", {"kd": kd2, "kp": kp2}, client=client,
                             model="aero_lift", delay="t_p", forcing="none")
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    re = beam.rightmost_re.values.reshape(len(kd), len(kp))
    im = left.pcolormesh(kp, kd, re, cmap="RdBu_r", vmin=-2, vmax=2, shading="auto")
    left.contour(kp, kd, beam.stable.values.reshape(len(kd), len(kp)).astype(float), levels=[0.5], colors="k")
    fig.colorbar(im, ax=left, label="Re of the rightmost root [1/s] (clipped to +-2)", extend="both")
    # axis labels in the units the models declare (the sweep's df.attrs["units"])
    label = lambda df, n: f"{n} [{df.attrs['units'][n]}]"  # noqa: E731
    left.set(xlabel=label(beam, "kp"), ylabel=label(beam, "kd"), title="beam_mode: stable where Re < 0 (black: boundary)")
    tc = delay.critical.values.reshape(len(kd2), len(kp2)) * 1e3
    im = right.pcolormesh(kp2, kd2, tc, cmap="viridis", shading="auto")
    fig.colorbar(im, ax=right, label="critical delay t_p [ms]")
    right.set(xlabel=label(delay, "kp"), ylabel=label(delay, "kd"), title="aero_lift: critical delay of the equilibrium")
    # no crossing: the magnet's negative stiffness exceeds k_p's, unstable at any delay
    none = np.isnan(tc)
    if none.any():
        right.text(kp2[np.where(none.any(axis=0))[0]].mean(), kd2.mean(), "unstable\nalready at\nt_p -> 0",
                   ha="center", va="center")
    fig.suptitle(f"maglev.sweep on a Dask LocalCluster of {a.workers} workers: "
                 f"{len(beam)} + {len(delay)} points")
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}: {int(beam.stable.sum())} of {len(beam)} beam_mode points stable; "
          f"critical t_p from {np.nanmin(tc):.2f} to {np.nanmax(tc):.2f} ms "
          f"({int(np.isnan(tc).sum())} points without a crossing in (0, 0.1] s)")


if __name__ == "__main__":
    main()
