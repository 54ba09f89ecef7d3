"""Drawing helpers for the chapter-5 figures (notebook 05), so the notebook shows the method.

Units: K for ΔA in m/s² unless a label says g; errors in %; heading changes in degrees per step.
"""

from __future__ import annotations

import numpy as np

from pdr_lib.length import models as length_models
from pdr_lib.plots import style as plotting


def k_by_setup(table, units: str = "m/s2", thesis=(0.50, 0.57)):
    """Grouped bars: Weinberg's K per walk (rows of ``table``) under each setup (its columns)."""
    fig, ax = plotting.figure(figsize=(plotting.WIDTH, 4))
    setups = [c[0] for c in table.columns if c[1] == units]
    labels = [f"{i[0]} ({i[-1]:g} Hz)" if isinstance(i, tuple) else str(i) for i in table.index]
    width = 0.8 / len(setups)
    x = np.arange(len(labels))
    for j, setup in enumerate(setups):
        ax.bar(x + (j - (len(setups) - 1) / 2) * width, table[(setup, units)], width, label=setup)
    band = f"thesis Table 5.2.1: K {thesis[0]:.2f}–{thesis[1]:.2f}"
    ax.axhspan(*thesis, color="0.85", zorder=0, label=band)
    ax.axhline(length_models.convert_K(length_models.K_CODE, "g", units), color="C3", lw=1,
               label=f"thesis code K 0.95 (g) in {units}: "
                     f"{length_models.convert_K(length_models.K_CODE, 'g', units):.3f}")
    ax.set_xticks(x, labels, rotation=30, ha="right", fontsize=10)
    ax.set(ylabel=f"K for ΔA in {units}", title="Weinberg's K of the same walks, read four ways")
    ax.legend(ncols=2, loc="upper left")
    ax.set_ylim(0, table[[c for c in table.columns if c[1] == units]].to_numpy().max() * 1.35)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def model_errors(summary, targets=(5.0, 2.0)):
    """Bars: mean |distance error| per model, uncalibrated and calibrated, with the two targets."""
    fig, ax = plotting.figure(figsize=(8, 3.6))
    x = np.arange(len(summary))
    ax.bar(x - 0.2, summary["uncalibrated mean |err| %"], 0.4, label="uncalibrated (height only)")
    ax.bar(x + 0.2, summary["calibrated mean |err| %"], 0.4, label="calibrated on one walk")
    ax.axhline(targets[0], color="C3", lw=1, ls="--", label=f"target uncalibrated {targets[0]:g} %")
    ax.axhline(targets[1], color="C2", lw=1, ls="--", label=f"target calibrated {targets[1]:g} %")
    ax.set_xticks(x, summary.index, rotation=20, ha="right")
    ax.set(ylabel="mean |distance error| [%]", title="Step-length models on the mobgap walks, end to end")
    # Two rows of legend over head room above the bars: at 10 pt one column covered them.
    bars = summary[["uncalibrated mean |err| %", "calibrated mean |err| %"]].to_numpy(float)
    ax.set_ylim(0, max(float(np.nanmax(bars)), *targets) * 1.45)
    ax.legend(ncols=2, loc="upper left")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def turn_shortening(table, half_deg: float):
    """Per stride: K (stride / Weinberg's with K = 1) against the heading change per step, and the
    fitted ``K₀ / (1 + Δh / half)``."""
    fig, ax = plotting.figure(figsize=(6.5, 3.8))
    for name, group in table.groupby("recording"):
        ax.scatter(group.turn_per_step_deg, group.K, s=10, alpha=0.7, label=name)
    k0 = float(table.K[table.turn_per_step_deg < 5.0].median())
    turn = np.linspace(0, table.turn_per_step_deg.max(), 100)
    ax.plot(turn, k0 * length_models.turn_factor(turn, half_deg), color="k", lw=1.5,
            label=f"{k0:.2f} / (1 + Δh / {half_deg:.0f}°)")
    ax.set(xlabel="heading change per step (half the stride's) [deg]", ylabel="stride / Weinberg (K = 1)",
           title="Turning steps are shorter than their acceleration says")
    ax.legend(ncols=2)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


#: The panels of :func:`detector_grid`: (title, columns of ``step_length_eval.detector_grid``).
GRID_PANELS = (("mobgap distance (waist)", ("mobgap uncalibrated %", "mobgap calibrated %")),
               ("Oxford count (phones)", ("oxford count %",)),
               ("gaitmap count (feet)", ("gaitmap count %",)),
               ("ms-indoor stepped distance (phones)", ("ms-indoor distance %",)),
               ("ms-indoor positions (phones)", ("ms-indoor fix/3 p75 m",)),
               ("simulated route (waist)", ("simulated distance %", "simulated final % (median)")))


def detector_grid(grid, chosen: dict):
    """One panel per kind of truth: each detector's mean |error| [%] (log scale), the default for
    that placement group (``chosen``, group → detector) in red.

    Three rows of two panels, so an 8 in notebook column shows every label at 10 pt (six panels in a
    row needed 15 in, shrunk to a third on screen); the detectors are named on the left.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    detectors = [d for d in grid.index if d != "auto"]
    rows = -(-len(GRID_PANELS) // 2)
    fig_height = 0.2 * len(detectors) * rows + 1.3 * rows + 0.6  # 10 pt labels a bar apart, titles, axes
    fig, axes = plotting.figure(rows, 2, figsize=(plotting.WIDTH, fig_height),
                                sharey=True)
    y = np.arange(len(detectors))
    picked = {"mobgap": chosen["waist"], "simulated": chosen["waist"], "Oxford": chosen["phones"],
              "ms-indoor": chosen["phones"], "gaitmap": chosen["feet"]}
    for ax, (title, columns) in zip(axes.flat, GRID_PANELS):
        default = picked[title.split()[0]]
        height = 0.8 / len(columns)
        for j, column in enumerate(columns):
            values = grid.loc[detectors, column].clip(lower=0.1)
            colors = ["C3" if d == default else f"C{j}" for d in detectors]
            ax.barh(y + (j - (len(columns) - 1) / 2) * height, values, height, color=colors,
                    alpha=1.0 if j == 0 else 0.55)
        in_metres = columns[0].endswith(" m")  # a position error: linear from 0
        if in_metres:
            ax.set_xlim(0, None)
        else:
            ax.set_xscale("log")
            ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0) if _decades(values) < 1.5 else (1.0,)))
            ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
            ax.xaxis.set_minor_formatter(NullFormatter())
        if len(columns) > 1:  # the first column's bars in blue, the second's in (paler) orange
            first, second = (c.replace(" %", "").split(" ", 1)[1] for c in columns)
            title += f"\nblue: {first}, orange: {second}"
        ax.set_title(title, loc="left", fontsize=10)
        ax.set_xlabel("75th pct, fix every 3rd point [m]" if in_metres else "mean |error| [%]")
        if not in_metres:
            ax.axvline(5.0, color="0.4", lw=0.8, ls="--")
    for ax in axes.flat[len(GRID_PANELS):]:
        ax.set_visible(False)
    axes.flat[0].set_yticks(y, detectors)
    axes.flat[0].invert_yaxis()
    fig.suptitle("Each detector × the default model on every kind of truth\n(red: the tracker's default for "
                 "that placement; dashed: 5 %)", x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0.02, 1, 1))
    return fig


def _decades(values) -> float:
    """How many decades ``values`` span (for a log axis's tick density)."""
    values = np.asarray(values, float)
    values = values[values > 0]
    return float(np.log10(values.max() / values.min())) if len(values) else 0.0


def weinberg_walks(walks: dict, K: float, K_calibrated: float, thesis: dict | None = None):
    """Weinberg's ``L = K·(ΔA/g)^¼`` on walks of known length, for one K (the slider's).

    ``walks``: pace → (ΔA per step [m/s²], true length per step [m]). Left: every step's length
    against its true length; right: each walk's distance against the truth, beside ``thesis``
    (pace → the distance the thesis printed, Table 5.2.2) where given. ``K_calibrated`` is marked in
    the title: the K a calibration walk gave.
    """
    empty = [pace for pace, (delta, _) in walks.items() if np.size(delta) == 0]
    if not walks or empty:
        raise ValueError(f"weinberg_walks: no steps to draw (walks without a step: {empty or 'all'})")
    fig, (steps, totals) = plotting.figure(1, 2, figsize=(plotting.WIDTH, 4.0),
                                           gridspec_kw={"width_ratios": [1, 1.2]})
    paces = list(walks)
    top = 0.0
    for i, pace in enumerate(paces):
        delta, true = (np.asarray(v, float) for v in walks[pace])
        estimate = length_models.weinberg(delta, K, "g")
        steps.scatter(true, estimate, s=9, alpha=0.6, color=f"C{i}", label=pace)
        top = max(top, float(np.nanmax(true)), float(np.nanmax(estimate)))
    line = np.array([0.0, top * 1.05])
    steps.plot(line, line, color="0.3", lw=0.8, ls="--", label="estimate = truth")
    steps.set(xlim=(0.3, top * 1.05), ylim=(0.3, top * 1.05), xlabel="true step length [m]",
              ylabel="K·(ΔA/g)^¼ [m]", title="each step\n")
    steps.legend(loc="upper left")
    x = np.arange(len(paces))
    estimated = [float(length_models.weinberg(np.asarray(walks[p][0], float), K, "g").sum()) for p in paces]
    true_m = [float(np.sum(walks[p][1])) for p in paces]
    totals.bar(x - 0.2, true_m, 0.4, color="0.75", label="true distance")
    totals.bar(x + 0.2, estimated, 0.4, color=[f"C{i}" for i in range(len(paces))],
               label=f"Weinberg, K = {K:.3g}")
    for xi, e, t in zip(x, estimated, true_m):
        totals.annotate(f"{100 * (e / t - 1):+.1f} %", (xi + 0.2, e), textcoords="offset points",
                        xytext=(0, 3), ha="center", fontsize=10)
    if thesis:
        shown = [p in thesis for p in paces]
        totals.plot(x[shown] + 0.2, [thesis[p] for p in paces if p in thesis], "r_", ms=22, mew=2,
                    label="thesis, Table 5.2.2 (its own K)")
    totals.set_xticks(x, paces)
    # Head room for the legend's rows above the bars and their labels.
    totals.set(ylabel="distance [m]", ylim=(0, max(max(estimated), max(true_m)) * 1.7),
               title=f"each walk\n(a calibration walk gave K = {K_calibrated:.3f})")
    totals.legend(loc="upper right")
    fig.suptitle(f"Weinberg's step length with K = {K:.3g} (ΔA in g), 75 m walked at three paces",
                 x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig
