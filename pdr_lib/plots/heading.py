"""Pictures of chapter 4: the turn's ellipse and its calibrations (Fig 4.3.1), headings before and
after correction (Fig 4.5.1), the real walks' segment errors by length (the error budget). Headings in
degrees clockwise from north; field in µT or raw counts.
"""

from __future__ import annotations

import numpy as np

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.plots.style import WIDTH, figure, plt, use_style


def plot_turn_calibrations(points, calibrations: dict, units: str = "counts"):
    """Fig 4.3.1: the raw (forward, left) field of a turn and the circle after each calibration."""
    fig, axes = figure(1, 2, figsize=(WIDTH, 4.8))
    raw, corrected = axes
    raw.plot(points[:, 0], points[:, 1], ".", ms=2, color="0.3", label="raw turn")
    raw.plot([0], [0], "+", color="C3", ms=10)  # the origin, where a calibrated turn is centred
    raw.set_title("raw: an off-centre ellipse (+ is (0, 0))", loc="left")
    for i, (name, calibration) in enumerate(calibrations.items()):
        c = calibration.apply(points)
        corrected.plot(c[:, 0], c[:, 1], ".", ms=2, color=f"C{i}", label=name)
        raw.plot(*calibration.offset, "x", color=f"C{i}", ms=8)
    corrected.plot([0], [0], "+", color="C3", ms=10)
    corrected.set_title("calibrated (× on the left: each centre)", loc="left")
    for ax, columns in ((raw, 1), (corrected, 2)):
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"forward [{units}]")
        # Below the axes: wherever a turn's points fall, the legend hides none of them.
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.14), ncol=columns, markerscale=4,
                  handletextpad=0.2, columnspacing=0.8)
    raw.set_ylabel(f"left [{units}]")
    fig.tight_layout()
    return fig


def plot_heading_corrections(sim, real, walking=None):
    """Fig 4.5.1: (a) simulated walk — the magnetometer heading's error against the exact heading,
    before and after the corrections, over time and (right) as the share of the walk within each
    |error|, where the gain is read off at a glance; (b) a real phone walk — headings against the
    surveyed segments' bearings.

    ``sim`` = (t, true_deg, {name: heading}); ``walking`` (t0, t1) limits the share to the walk
    (default: the whole recording); ``real`` = (t, {name: heading}, segments) with ``segments`` rows
    t0, t1, true_deg (already turned into the heading's frame)."""
    use_style()
    fig = plt.figure(figsize=(WIDTH, 7.4))
    grid = fig.add_gridspec(2, 3, height_ratios=(1.0, 1.0))
    over_time, share = fig.add_subplot(grid[0, :2]), fig.add_subplot(grid[0, 2])
    axis_b = fig.add_subplot(grid[1, :])
    t, truth, headings = sim
    inside = np.ones(len(t), bool) if walking is None else (t >= walking[0]) & (t <= walking[1])
    for i, (name, h) in enumerate(headings.items()):
        error = wrap_degrees_signed(np.asarray(h) - truth)
        over_time.plot(t, error, lw=0.8, color=f"C{i}")
        sorted_error = np.sort(np.abs(error[inside]))
        median = float(np.median(sorted_error))
        share.plot(sorted_error, 100 * np.arange(1, len(sorted_error) + 1) / len(sorted_error), lw=1.6,
                   color=f"C{i}", label=f"{name}\n(median {median:.1f}°)")
        share.plot([median, median], [0, 50], ls=":", lw=1.2, color=f"C{i}")
    share.axhline(50, ls=":", lw=0.8, color="0.4")
    over_time.axhline(0, color="k", lw=0.6)
    over_time.set(ylabel="heading − truth [deg]", xlabel="time [s]")
    over_time.set_title("(a) simulated walk: error against the exact heading", loc="left")
    share.set(xscale="log", xlim=(0.3, 60), ylim=(0, 100), xlabel="|error| [deg]",
              ylabel="% of the walk within")
    share.set_xticks([1, 3, 10, 30], ["1", "3", "10", "30"])
    # Below the panel, outside the data: it names the curves of both (a) panels.
    share.legend(loc="upper right", bbox_to_anchor=(1.0, -0.22), borderaxespad=0.0, handlelength=1.2)
    t, headings, segments = real
    for i, (name, h) in enumerate(headings.items()):
        axis_b.plot(t, np.unwrap(np.asarray(h), period=360), lw=0.8, color=f"C{i + 2}", label=name)
    reference = np.unwrap(np.asarray(next(iter(headings.values()))), period=360)
    for k, row in enumerate(segments.itertuples()):
        near = reference[np.searchsorted(t, 0.5 * (row.t0 + row.t1))]
        level = row.true_deg + 360 * np.round((near - row.true_deg) / 360)
        axis_b.plot([row.t0, row.t1], [level, level], color="k", lw=2.2,
                    label="surveyed segment" if k == 0 else None)
    axis_b.set(ylabel="heading [deg, unwrapped]", xlabel="time [s]")
    axis_b.set_title("(b) real phone walk: heading and each surveyed segment's bearing", loc="left")
    axis_b.legend(loc="upper right", ncol=1, borderaxespad=0.2)
    fig.tight_layout()
    return fig


def plot_error_by_length(segments, first, waypoint_error_m: float = 0.5, target_deg: float = 3.0):
    """Each surveyed segment's |bearing error| against its length, the walks' first segments marked;
    beside them the turn a waypoint ``waypoint_error_m`` off sideways gives a segment (atan(σ/L))."""
    fig, ax = figure(figsize=(WIDTH, 4.6))
    first = np.asarray(first, dtype=bool)
    length, error = segments["length_m"].to_numpy(float), segments["abs_error_deg"].to_numpy(float)
    ax.plot(length[~first], error[~first], "o", ms=5, color="C0", alpha=0.8, label="segment")
    ax.plot(length[first], error[first], "s", ms=6, color="C3", alpha=0.8, label="a walk's first segment")
    grid = np.linspace(max(1.0, length.min() * 0.9), length.max() * 1.05, 200)
    ax.plot(grid, np.degrees(np.arctan(waypoint_error_m / grid)), "-", color="0.2",
            label=f"one waypoint {waypoint_error_m:g} m off sideways")
    ax.axhline(target_deg, color="C2", ls="--", lw=1, label=f"{target_deg:g}° target")
    ax.set_yscale("log")
    ax.set_xlabel("segment length [m]")
    ax.set_ylabel("|bearing error| [deg]")
    ax.set_title("Real phone walks: each surveyed segment's bearing error by its length", loc="left")
    ax.legend(loc="upper right")
    fig.tight_layout()
    return fig
