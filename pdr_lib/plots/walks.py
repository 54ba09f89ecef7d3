"""Pictures of a whole walk: Fig 6.3.4 for any recording (checkpoints, tracks, fixes), and the spread of
checkpoint errors over many walks. Map x east, y north, metres.
"""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from pdr_lib.plots.style import figure

TRACK_COLORS = ["C1", "C0", "C2", "C4", "C5"]


def plot_walk(checkpoints, tracks: dict, fixes=(),
              title: str = "Fig 6.3.4: checkpoints and the dead-reckoned track"):
    """The checkpoints joined in order (the route as straight legs), each track (name → rows t, x, y)
    and the fixes used; checkpoints numbered as in the tables."""
    fig, ax = figure(figsize=(6.4, 5.6))
    cx = np.array([c["x"] for c in checkpoints])
    cy = np.array([c["y"] for c in checkpoints])
    ax.plot(cx, cy, color="0.2", lw=1.4, label="checkpoints, straight legs")
    ax.plot(cx, cy, "ks", ms=5, mfc="none")
    labels = {}  # a point passed twice gets one label "3,7"
    for i, (x, y) in enumerate(zip(cx, cy, strict=True)):
        labels.setdefault((round(x, 1), round(y, 1)), []).append(str(i + 1))
    for (x, y), numbers in labels.items():
        ax.annotate(",".join(numbers), (x, y), textcoords="offset points", xytext=(5, 5), fontsize=10)
    for (name, track), color in zip(tracks.items(), TRACK_COLORS, strict=False):
        track = np.asarray(track)
        ax.plot(track[:, 1], track[:, 2], color=color, lw=1.0, marker=".", ms=2.0, label=name)
    if len(fixes):
        fx, fy = np.array([[f["x"], f["y"]] for f in fixes]).T
        ax.plot(fx, fy, "o", color="C3", ms=9, mfc="none", mew=1.4, label="fixes")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_error_spread(errors, order=None, title="Checkpoint errors over every walk"):
    """Empirical distribution of checkpoint errors per method (``errors``: a frame with ``method`` and
    ``error_m``), the 75th percentile marked."""
    fig, ax = figure(figsize=(7.0, 3.6))
    order = order or list(dict.fromkeys(errors["method"]))
    for name, color in zip(order, TRACK_COLORS, strict=False):
        values = np.sort(errors.loc[errors["method"] == name, "error_m"].to_numpy(float))
        if not len(values):
            continue
        ax.step(values, np.arange(1, len(values) + 1) / len(values), where="post", color=color,
                label=f"{name} (75th pct {np.percentile(values, 75):.2f} m, n = {len(values)})")
    ax.axhline(0.75, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("checkpoint error [m]")
    ax.set_ylabel("fraction of checkpoints")
    ax.set_xscale("log")
    # Plain numbers at 1, 2, 5 of each decade: the default labels every minor tick of a short log axis,
    # and at 10 pt they run into each other.
    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.legend(loc="upper left")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_leg_offsets(legs, title="How far the compass is off on each leg between checkpoints"):
    """Histogram of each leg's heading offset (true direction − mean measured heading, deg), weighted by
    its length; ``legs`` from :func:`pdr_lib.evaluation.walks.leg_heading_offsets`."""
    fig, ax = figure(figsize=(6.4, 3.2))
    ax.hist(legs["offset_deg"], bins=np.arange(-90, 91, 7.5), weights=legs["length_m"], color="C0",
            edgecolor="white")
    ax.set_xlabel("true leg direction − measured heading [deg]")
    ax.set_ylabel("metres of legs")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_leg_agreement(deviations, title="Compass and gyroscope on the same legs"):
    """Each leg's deviation from its walk's mean offset, compass against gyroscope (deg); marker area ∝
    leg length. ``deviations`` from :func:`pdr_lib.evaluation.walks.leg_deviations`."""
    fig, ax = figure(figsize=(4.8, 4.4))
    ax.scatter(deviations["gyro_deg"], deviations["compass_deg"], s=4 * deviations["length_m"], alpha=0.6,
               color="C0", edgecolor="none")
    ax.plot([-90, 90], [-90, 90], color="0.5", lw=0.8, ls=":")
    ax.set_xlim(-90, 90)
    ax.set_ylim(-90, 90)
    ax.set_aspect("equal")
    ax.set_xlabel("gyroscope: leg deviation [deg]")
    ax.set_ylabel("magnetometer: leg deviation [deg]")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def plot_fix_budget(budget, target_m: float = 1.0, title="Where the error with fixes comes from"):
    """75th percentile of the scored points per budget row (``budget``: a frame with ``variant``,
    ``lengths`` and ``p75_m``), one bar per step-length model, the target marked."""
    fig, ax = figure(figsize=(7.0, 3.8))
    variants = list(dict.fromkeys(budget["variant"]))
    models = list(dict.fromkeys(budget["lengths"]))
    height = 0.8 / len(models)
    for j, (model, color) in enumerate(zip(models, TRACK_COLORS, strict=False)):
        rows = budget[budget["lengths"] == model].set_index("variant").reindex(variants)
        y = np.arange(len(variants)) + (j - (len(models) - 1) / 2) * height
        ax.barh(y, rows["p75_m"], height=height, color=color, label=model)
        for yi, value in zip(y, rows["p75_m"], strict=True):
            ax.annotate(f"{value:.2f}", (value, yi), xytext=(3, 0), textcoords="offset points", va="center",
                        fontsize=10)
    ax.axvline(target_m, color="C3", lw=1.0, ls="--", label=f"target {target_m:g} m")
    ax.set_yticks(np.arange(len(variants)), variants, fontsize=10)
    ax.invert_yaxis()
    ax.set_xlabel("75th percentile of the scored checkpoints [m]")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.16), ncols=2)  # under the axes, no wider than them
    ax.set_title(title)
    fig.tight_layout()
    return fig
