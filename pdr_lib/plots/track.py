"""Pictures of chapter 6: the pipeline (Fig 6.1.3 redrawn), routes and tracks (Fig 6.3.4), and the
Monte Carlo distributions of the checkpoint errors. Map x east, y north, metres.
"""

from __future__ import annotations

import numpy as np
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

from pdr_lib.plots.style import WIDTH, figure

#: Boxes of the redrawn Fig 6.1.3: name → (x, y, label, kind); kind picks the colour (outside the
#: library, pdr_lib.devices, pdr_lib.track.tracker). The arrows follow the data; dashed ones are alternatives.
PIPELINE_BOXES = {
    "compass": (0.07, 0.84, "HMR3300\ncompass\nserial 19200\n8N1, 8 Hz,\ndegrees", "outside"),
    "accel": (0.07, 0.62, "H48C accel.\nvia a micro-\ncontroller,\n20 Hz, ADC\ncounts", "outside"),
    "emulator": (0.07, 0.40, "pdr emulate:\nboth devices\non ptys,\nfaults", "devices"),
    "file": (0.07, 0.13, "recording\nCSV + side-\ncar, or the\nsimulator", "outside"),
    "read_compass": (0.25, 0.84, "reader\nthread\n(pyserial)\nHMR3300\nparser", "devices"),
    "read_accel": (0.25, 0.62, "reader\nthread\n(pyserial)\nH48C parser", "devices"),
    "merger": (0.43, 0.73, "rows: one\nper accel.\nsample,\ncompass held,\nmonotonic t", "devices"),
    "writer": (0.25, 0.33, "recorder:\nsidecar first,\nrows flushed", "devices"),
    "chunks": (0.43, 0.33, "chunks of\nrows (queue,\nor a replay)", "devices"),
    "smooth": (0.61, 0.80, "moving\naverage of\na_z (0.40 s)", "tracker"),
    "heading": (0.61, 0.40, "heading\nsource:\ncircular\nmean,\ndeclination", "tracker"),
    "steps": (0.78, 0.80, "extrema with\nhysteresis\n→ step (raw\nranges)", "tracker"),
    "length": (0.78, 0.58, "Weinberg\nL = K·ΔA^¼", "tracker"),
    "position": (0.95, 0.40, "x += L·sin h\ny += L·cos h", "tracker"),
    "live": (0.95, 0.13, "live view:\ntrack, steps,\nheading (note-\nbook, window,\nterminal, PNG)",
             "devices"),
}
PIPELINE_ARROWS = [("compass", "read_compass", "-"), ("accel", "read_accel", "-"),
                   ("emulator", "read_compass", "--"), ("emulator", "read_accel", "--"),
                   ("file", "emulator", "-"),
                   ("read_compass", "merger", "-"), ("read_accel", "merger", "-"), ("merger", "writer", "-"),
                   ("writer", "file", "-"), ("merger", "chunks", "-"), ("file", "chunks", "--"),
                   ("chunks", "smooth", "-"), ("chunks", "heading", "-"), ("smooth", "steps", "-"),
                   ("steps", "length", "-"), ("length", "position", "-"), ("heading", "position", "-"),
                   ("position", "live", "-")]
BOX_COLOURS = {"outside": "#f4f4f4", "devices": "#fbeedd", "tracker": "#e8f0fa"}


def draw_pipeline():
    """Fig 6.1.3 for the design as it is: devices (or their emulators, or a file) → readers → rows →
    recorder and the streaming tracker → live view; no shared lists, no busy waiting."""
    # 8 in wide and tall enough for five short lines a box: every label at 10 pt on a notebook's column.
    fig, ax = figure(figsize=(WIDTH, 7.2))
    ax.set_axis_off()
    ax.set_position((0.0, 0.0, 1.0, 0.93))
    ax.set_xlim(-0.01, 1.03)
    ax.set_ylim(0.02, 1.0)
    width, height = 0.13, 0.16
    for x, y, label, kind in PIPELINE_BOXES.values():
        ax.add_patch(FancyBboxPatch((x - width / 2, y - height / 2), width, height,
                                    boxstyle="round,pad=0.008", fc=BOX_COLOURS[kind], ec="0.3", lw=0.8))
        ax.text(x, y, label, ha="center", va="center", fontsize=10, linespacing=1.1)
    for a, b, style in PIPELINE_ARROWS:
        (xa, ya, *_), (xb, yb, *_) = PIPELINE_BOXES[a], PIPELINE_BOXES[b]
        begin = _box_edge(xa, ya, xb - xa, yb - ya, width, height)
        end = _box_edge(xb, yb, xa - xb, ya - yb, width, height)
        ax.add_patch(FancyArrowPatch(begin, end, arrowstyle="-|>", mutation_scale=11, lw=0.9, color="0.25",
                                     linestyle=style))
    ax.add_patch(FancyBboxPatch((0.527, 0.295), 0.50, 0.615, boxstyle="round,pad=0.005", fc="none",
                                ec="C0", lw=0.8, ls="--"))
    ax.text(0.53, 0.925, "pdr_lib.track.tracker.Tracker.update(chunk):\n"
                         "numpy on the chunk, a small state carried",
            fontsize=10, color="C0", va="bottom")
    ax.text(0.33, 0.925, "pdr_lib.devices", fontsize=10, color="#b0651a", va="bottom")
    fig.suptitle("Fig 6.1.3 redrawn: devices, emulators and files feed one streaming pipeline\n(the thesis "
                 "had three busy-waiting threads); dashed arrows: alternatives", x=0.01, ha="left")
    return fig


def _box_edge(x, y, dx, dy, width, height, pad=0.012):
    """Where the ray from a box's centre (x, y) along (dx, dy) leaves the box (plus a small gap)."""
    scale = min(width / 2 / abs(dx) if dx else np.inf, height / 2 / abs(dy) if dy else np.inf)
    norm = np.hypot(dx, dy)
    return x + dx * scale + pad * dx / norm, y + dy * scale + pad * dy / norm


def plot_routes(truth_path, tracks: dict, checkpoints, thesis_points=None):
    """Fig 6.3.4: the true path, each track (name → array t, x, y), checkpoints and the thesis's DR points."""
    fig, ax = figure(figsize=(7.0, 6.0))
    ax.plot(truth_path["x"], truth_path["y"], color="0.2", lw=1.6, label="true path (simulated)")
    styles = ["C1", "C0", "C2", "C4"]
    for (name, track), color in zip(tracks.items(), styles, strict=False):
        ax.plot(track[:, 1], track[:, 2], color=color, lw=1.0, marker=".", ms=2.5, label=name)
    cx, cy = np.array([[c["x"], c["y"]] for c in checkpoints]).T
    ax.plot(cx, cy, "ks", ms=6, mfc="none", label="checkpoints (Table 6.3.1)")
    for i, (x, y) in enumerate(zip(cx, cy, strict=True)):
        ax.annotate(str(i + 1), (x, y), textcoords="offset points", xytext=(6, 6), fontsize=10)
    if thesis_points is not None:
        tx, ty = np.array([thesis_points[p] for p in sorted(thesis_points)]).T
        ax.plot(tx, ty, "r^", ms=7, mfc="none", label="thesis's DR estimates (Table 6.3.2)")
    ax.set_aspect("equal")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.legend(loc="center")
    ax.set_title("Fig 6.3.4: true path and dead-reckoning paths on the thesis's route")
    return fig


def plot_error_distributions(errors, thesis_errors: dict, implementations):
    """One panel per checkpoint: the error distribution of each implementation, the thesis's run marked."""
    points = sorted(thesis_errors)
    fig, axes = figure(1, len(points), figsize=(WIDTH, 3.4), sharey=True)
    top = float(np.nanpercentile(errors["error_m"], 99))
    bins = np.linspace(0.0, max(top, max(thesis_errors.values())) * 1.05, 30)
    for ax, point in zip(axes, points, strict=True):
        for name, color in zip(implementations, ["C1", "C0", "C2"], strict=False):
            values = errors.loc[(errors.point == point) & (errors.implementation == name), "error_m"]
            ax.hist(values, bins=bins, histtype="step", color=color, lw=1.2, label=name)
        ax.axvline(thesis_errors[point], color="C3", lw=1.5, ls="--", label="thesis's single run")
        ax.set_title(f"point {point}")
        ax.set_xlabel("error [m]")
    axes[0].set_ylabel("walks")
    # Under the panels, across the figure: inside one panel it covered that panel's histograms.
    fig.legend(*axes[-1].get_legend_handles_labels(), loc="lower center", ncols=3, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle("Checkpoint errors over simulated walks of the thesis's route (users A/B/C, 3 paces)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.09, 1, 1))
    return fig


def plot_step_by_step(path, start, checkpoints, first_steps=6):
    """Dead reckoning drawn step by step: the whole track against surveyed points, and the first
    steps as arrows labelled with their length and heading (``path`` from
    :func:`pdr_lib.track.dead_reckoning.step_by_step`)."""
    fig, (whole, zoom) = figure(1, 2, figsize=(WIDTH, 4.4), gridspec_kw={"width_ratios": [1.2, 1]})
    xs = np.concatenate(([start[0]], path["x"].to_numpy()))
    ys = np.concatenate(([start[1]], path["y"].to_numpy()))
    cx, cy = np.array([[c["x"], c["y"]] for c in checkpoints]).T
    whole.plot(cx, cy, "s-", color="0.25", mfc="none", ms=6, lw=0.8, label="surveyed points (truth)")
    whole.plot(xs, ys, ".-", color="C0", ms=3, lw=1.0, label=f"dead reckoning ({len(path)} steps)")
    whole.plot(xs[:first_steps + 1], ys[:first_steps + 1], "-", color="C1", lw=2.5, alpha=0.6,
               label=f"the first {first_steps} steps (right)")
    whole.set_aspect("equal", adjustable="datalim")
    whole.set(xlabel="map x [m]", ylabel="map y [m]")
    whole.legend(loc="upper left", bbox_to_anchor=(0.0, -0.14), ncol=2)
    # Each arrow numbered at its middle; the numbers' length and heading listed under the panel, where
    # they cannot run into each other however short the steps are drawn.
    n = min(first_steps, len(path))
    lines = []
    for i in range(n):
        zoom.add_patch(FancyArrowPatch((xs[i], ys[i]), (xs[i + 1], ys[i + 1]), arrowstyle="-|>",
                                       mutation_scale=12, color="C1", lw=1.4))
        row = path.iloc[i]
        middle = ((xs[i] + xs[i + 1]) / 2, (ys[i] + ys[i + 1]) / 2)
        zoom.annotate(f"{i + 1}", middle, textcoords="offset points", xytext=(0, 5), ha="center", va="bottom",
                      fontsize=10)
        lines.append(f"{i + 1}: L {row.length_m:.2f} m, h {row.heading_deg:.0f}°")
    zoom.annotate("\n".join(lines), (0.0, 0.0), xycoords="axes fraction", textcoords="offset points",
                  xytext=(0, -38), ha="left", va="top", fontsize=10)  # under the x label
    zoom.plot(xs[0], ys[0], "o", color="C2", ms=7)
    zoom.annotate("start", (xs[0], ys[0]), textcoords="offset points", xytext=(0, -8), ha="center", va="top",
                  fontsize=10)
    pad = 0.8
    zoom.set(xlim=(xs[:n + 1].min() - pad, xs[:n + 1].max() + pad),
             ylim=(ys[:n + 1].min() - pad, ys[:n + 1].max() + pad))
    zoom.set_aspect("equal", adjustable="box")  # the limits above stay; the box takes the aspect
    zoom.set(xlabel="map x [m]", title="x += L·sin h,  y += L·cos h")
    fig.tight_layout()
    return fig
