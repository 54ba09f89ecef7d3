"""Pictures of chapter 4: the turn's ellipse and its calibrations (Fig 4.3.1), headings before and
after correction (Fig 4.5.1), the real walks' segment errors by length (the error budget). Headings in
degrees clockwise from north; field in µT or raw counts.
"""

from __future__ import annotations

import numpy as np

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.plots.style import figure


def plot_turn_calibrations(points, calibrations: dict, units: str = "counts"):
    """Fig 4.3.1: the raw (forward, left) field of a turn and the circle after each calibration."""
    fig, axes = figure(1, 2, figsize=(8.6, 4.0))
    raw, corrected = axes
    raw.plot(points[:, 0], points[:, 1], ".", ms=2, color="0.3", label="raw turn")
    raw.plot([0], [0], "+", color="C3", ms=10)  # the origin, where a calibrated turn is centred
    raw.set_title("raw: an off-centre ellipse (+ is (0, 0))", loc="left")
    for i, (name, calibration) in enumerate(calibrations.items()):
        c = calibration.apply(points)
        corrected.plot(c[:, 0], c[:, 1], ".", ms=2, color=f"C{i}", label=name)
        raw.plot(*calibration.offset, "x", color=f"C{i}", ms=8)
    corrected.plot([0], [0], "+", color="C3", ms=10)
    corrected.set_title("after each calibration (× on the left: its centre)", loc="left")
    for ax in axes:
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel(f"forward [{units}]")
        ax.legend(loc="upper right", markerscale=4)
    raw.legend(loc="upper right", markerscale=4)
    raw.set_ylabel(f"left [{units}]")
    fig.tight_layout()
    return fig


def plot_heading_corrections(sim, real):
    """Fig 4.5.1: (a) simulated walk — true heading and the magnetometer heading before and after
    the corrections; (b) a real phone walk — headings against the surveyed segments' bearings.

    ``sim`` = (t, true_deg, {name: heading}); ``real`` = (t, {name: heading}, segments) with
    ``segments`` rows t0, t1, true_deg (already turned into the heading's frame)."""
    fig, axes = figure(2, 1, figsize=(8.6, 6.2))
    t, truth, headings = sim
    for i, (name, h) in enumerate(headings.items()):
        axes[0].plot(t, wrap_degrees_signed(h - truth), lw=0.8, color=f"C{i}", label=name)
    axes[0].axhline(0, color="k", lw=0.6)
    axes[0].set_ylabel("heading − truth [deg]")
    axes[0].set_title("(a) simulated walk: error against the exact heading", loc="left")
    t, headings, segments = real
    for i, (name, h) in enumerate(headings.items()):
        axes[1].plot(t, np.unwrap(np.asarray(h), period=360), lw=0.8, color=f"C{i}", label=name)
    reference = np.unwrap(np.asarray(next(iter(headings.values()))), period=360)
    for k, row in enumerate(segments.itertuples()):
        near = reference[np.searchsorted(t, 0.5 * (row.t0 + row.t1))]
        level = row.true_deg + 360 * np.round((near - row.true_deg) / 360)
        axes[1].plot([row.t0, row.t1], [level, level], color="k", lw=2.2,
                     label="surveyed segment" if k == 0 else None)
    axes[1].set_ylabel("heading [deg, unwrapped]")
    axes[1].set_title("(b) real phone walk: heading and the bearing of each surveyed segment", loc="left")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.legend(loc="upper right", ncol=2)
    fig.tight_layout()
    return fig


def plot_error_by_length(segments, first, waypoint_error_m: float = 0.5, target_deg: float = 3.0):
    """Each surveyed segment's |bearing error| against its length, the walks' first segments marked;
    beside them the turn a waypoint ``waypoint_error_m`` off sideways gives a segment (atan(σ/L))."""
    fig, ax = figure(figsize=(8.0, 4.2))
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
    ax.set_title("Real phone walks: the bearing error of each surveyed segment by its length", loc="left")
    ax.legend(loc="upper right")
    fig.tight_layout()
    return fig
