"""Figures of notebook 09 (phones): step-count error per placement group, walking-axis offsets."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdr_lib.plots.style import WIDTH, figure


def error_by_group(spread: pd.DataFrame, groups=("phones", "waist", "feet"), cap_pct: float = 30.0,
                   highlight: dict | None = None):
    """Bars: mean |count error| [%] per method for each group; whiskers to the largest |error|.

    Values above ``cap_pct`` are drawn at the cap and labelled with their value; ``highlight`` maps a
    group to the method drawn in red (the default chosen for it).
    """
    highlight = highlight or {}
    methods = list(dict.fromkeys(spread["method"]))
    fig, axes = figure(1, len(groups), figsize=(WIDTH, 3.4), sharey=True)
    for ax, group in zip(np.atleast_1d(axes), groups):
        rows = spread[spread["group"] == group].set_index("method").reindex(methods)
        mean, worst = rows["mean_abs_error_pct"].to_numpy(), rows["max_abs_error_pct"].to_numpy()
        y = np.arange(len(methods))
        colours = ["C3" if m == highlight.get(group) else "C0" for m in methods]
        ax.barh(y, np.minimum(mean, cap_pct), color=colours)
        ax.errorbar(np.minimum(mean, cap_pct), y, xerr=[np.zeros_like(mean), np.clip(worst - mean, 0, None)],
                    fmt="none", ecolor="0.3", capsize=2, lw=0.8)
        for yi, m in zip(y, mean):
            if m > cap_pct:
                ax.text(cap_pct, yi, f" {m:.0f}", va="center", fontsize=10)
        ax.axvline(1.0, color="0.4", ls=":", lw=1)
        ax.set_xlim(0, cap_pct * 1.15)
        ax.set_title(f"{group} (n = {int(rows['n'].max())})", loc="left")
        ax.set_xlabel("mean |count error| [%]")
        ax.set_yticks(y, methods)
    np.atleast_1d(axes)[0].invert_yaxis()
    fig.suptitle("Step count per placement: mean |error| (bar), largest (whisker); red: the default; "
                 "dotted: the 1 % target",
                 x=0.01, ha="left", fontsize=10)
    fig.tight_layout()
    return fig


def axis_offsets(offsets: pd.DataFrame):
    """Per recording, the windows' angle between the sensor's x axis and the walking line [deg]."""
    labels = list(dict.fromkeys(offsets["recording"]))
    fig, ax = figure(figsize=(WIDTH, 0.22 * len(labels) + 1.2))
    for i, name in enumerate(labels):
        a = offsets.loc[offsets["recording"] == name, "offset_deg"].to_numpy()
        ax.plot(a, np.full(len(a), i), "|", color="C0", ms=8, alpha=0.6)
        ax.plot(np.median(a), i, "o", color="C3", ms=4)
    ax.set_yticks(range(len(labels)), labels, fontsize=10)
    ax.invert_yaxis()
    ax.set_xlim(-90, 90)
    ax.set_xlabel("walking line relative to the sensor's x axis [deg] (4 s windows; dot: median)")
    ax.set_title("Where the device points vs where the walker goes (PCA of the horizontal acceleration)",
                 loc="left")
    fig.tight_layout()
    return fig


def gravity_window(t, vertical: dict, angle_deg, reference, t0: float, t1: float, title: str = ""):
    """Left: vertical accelerations (name → (N,) [m/s²]) between ``t0`` and ``t1`` [s], the reference
    steps dotted; right: the angle [deg] between an estimate of gravity and the library's, over the
    whole recording (``angle_deg``: (N,))."""
    t = np.asarray(t, dtype=float)
    shown = (t >= t0) & (t <= t1)
    fig, (left, right) = figure(1, 2, figsize=(WIDTH, 3.4), gridspec_kw={"width_ratios": [1.6, 1.0]})
    for (name, v), colour in zip(vertical.items(), ("0.55", "C0", "C1"), strict=False):
        width = 1.6 if colour == "0.55" else 1.0
        left.plot(t[shown], np.asarray(v)[shown], color=colour, lw=width, label=name)
    for s in np.asarray(reference, dtype=float):
        if t0 <= s <= t1:
            left.axvline(s, color="0.3", ls=":", lw=0.8)
    left.set_xlabel("t [s] (dotted: reference steps)")
    left.set_ylabel("vertical acceleration [m/s²]")
    left.legend(loc="upper right")
    right.plot(t, angle_deg, color="C0", lw=0.6)
    right.set_xlabel("t [s], whole walk")
    right.set_ylabel("gravity direction: estimate − library [deg]")
    right.set_ylim(0, max(5.0, float(np.nanpercentile(angle_deg, 99.5)) * 1.1))
    fig.suptitle(title, x=0.01, ha="left", fontsize=10)
    fig.tight_layout()
    return fig
