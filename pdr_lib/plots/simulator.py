"""The simulator's figures (notebook 07 and its evidence): the gait, the route and its compass, each
sensor effect alone, the real and simulated signals side by side, Weinberg's K against speed.

Every figure uses the project style (:mod:`pdr_lib.plots.style`); the measurements drawn come from
:mod:`pdr_lib.studies.simulator_showcase` and :mod:`pdr_lib.studies.simulator_evidence`. Units: m/s²,
degrees, Hz, m.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from pdr_lib.conventions import wrap_degrees_signed
from pdr_lib.plots.style import WIDTH, figure, mark_times
from pdr_lib.simulate.realism import vertical


def plot_gait(walk, t0: float, t1: float):
    """The body's motion alone: vertical, forward and lateral specific force, heel strikes marked."""
    fig, ax = figure(1, 1, figsize=(WIDTH, 3.4))
    rec = walk.recording
    inside = (rec.t >= t0) & (rec.t <= t1)
    for column, label, color in (("az", "vertical (z, up)", "C0"), ("ax", "forward (x)", "C1"),
                                 ("ay", "lateral (y, left)", "C2")):
        ax.plot(rec.t[inside], rec.column(column)[inside], color=color, lw=1.2, label=label)
    steps = np.array(rec.truth["step_times"])
    mark_times(ax, steps[(steps >= t0) & (steps <= t1)], color="0.4", label="heel strike (truth)", ls=":")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("specific force [m/s²]")
    ax.legend(ncol=4, loc="upper center", bbox_to_anchor=(0.5, 1.14))
    fig.tight_layout()
    return fig


def plot_route(walk):
    """The true path with its checkpoints and the compass's view of the heading along it."""
    fig, (left, right) = figure(1, 2, figsize=(WIDTH, 3.8), gridspec_kw={"width_ratios": [1, 1.5]})
    path, truth = walk.truth_path, walk.recording.truth
    left.plot(path["x"], path["y"], color="C0", lw=1.5, label="true path")
    for i, c in enumerate(truth["checkpoints"], start=1):
        left.plot(c["x"], c["y"], "o", color="C3")
        left.annotate(f"{i}", (c["x"], c["y"]), textcoords="offset points", xytext=(5, 4))
    for d in walk.hidden["disturbances"]:
        left.plot(d["x"], d["y"], "x", color="C1", ms=7)
    left.plot([], [], "x", color="C1", label="magnetic anomaly")
    left.set_aspect("equal")
    left.set_xlabel("x east [m]")
    left.set_ylabel("y north [m]")
    left.legend(loc="center")
    rec = walk.recording
    magnetic = path["heading_deg"] - rec.meta["declination_deg"]
    right.plot(path["t"], np.unwrap(np.deg2rad(magnetic)) * 180 / np.pi,
               color="k", lw=1.2, label="true heading − declination")
    true_unwrapped = np.unwrap(np.deg2rad(magnetic)) * 180 / np.pi
    # The compass drawn on the truth's branch (truth + wrapped difference): never 360° apart.
    on_branch = np.interp(rec.t, path["t"], true_unwrapped)
    compass = on_branch + wrap_degrees_signed(rec.column("heading") - on_branch)
    right.plot(rec.t, compass, color="C0", lw=0.8, label="HMR3300 column")
    mark_times(right, [c["t"] for c in truth["checkpoints"]], color="C3", label="checkpoint passed")
    right.set_xlabel("time [s]")
    right.set_ylabel("magnetic heading [deg, unwrapped]")
    right.legend()
    fig.tight_layout()
    return fig


def plot_effects(table: pd.DataFrame):
    """Bar charts of :func:`pdr_lib.studies.simulator_showcase.effect_table`: what each effect does
    to az and to the compass."""
    fig, (left, right) = figure(1, 2, figsize=(WIDTH, 3.6))
    rows = table[table["effect"] != "none (baseline)"]
    y = np.arange(len(rows))
    left.barh(y, rows["az_rms_change_ms2"], color="C0")
    left.set_yticks(y, rows["effect"])
    left.set_xlabel("RMS change of az [m/s²]")
    left.invert_yaxis()
    left.set_title("what each effect alone changes\nin the vertical axis", loc="left")
    right.barh(y, rows["heading_rms_error_deg"], color="C1")
    base = float(table.loc[table["effect"] == "none (baseline)", "heading_rms_error_deg"].iloc[0])
    right.axvline(base, color="k", lw=0.8, ls="--")
    right.axvline(3.0, color="C3", lw=0.8, ls=":")
    right.set_title(f"dashed: all effects off ({base:.1f}°);\ndotted: HMR3300 spec, 3° RMS", loc="left")
    right.set_yticks(y, [""] * len(rows))
    right.set_xlabel("compass RMS error while walking [deg]")
    right.invert_yaxis()
    fig.tight_layout()
    return fig


def plot_realism(real_example, sim_example, real_stats, sim_stats):
    """Real (left) and simulated (right) side by side: 4 s of vertical acceleration, then the
    per-step peak-to-peak distributions, cadence, and the spectrum."""
    fig, axes = figure(2, 2, figsize=(WIDTH, 6.4))
    for ax, (label, rec, t0), color in ((axes[0, 0], real_example, "C0"), (axes[0, 1], sim_example, "C1")):
        heel = np.array(rec.truth["step_times"])
        tv, av = vertical(rec.t, rec.acc, t0, t0 + 4.0)
        ax.plot(tv, av, color=color, lw=1.2)
        mark_times(ax, heel[(heel >= t0) & (heel <= t0 + 4)], color="0.4", label="heel strike", ls=":")
        ax.set_title(label)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("vertical acceleration [m/s²]")
        ax.set_ylim(-6, 7)
        ax.legend(loc="upper right")
    ax = axes[1, 0]
    groups = [np.concatenate([getattr(s, kind) for s in stats])
              for kind in ("p2p_raw", "p2p_thesis") for stats in (real_stats, sim_stats)]
    parts = ax.boxplot(groups, whis=(5, 95), showfliers=False, patch_artist=True)
    for patch, color in zip(parts["boxes"], ["C0", "C1", "C0", "C1"]):
        patch.set_facecolor(color)
        patch.set_alpha(0.5)
    ax.set_xticks([1, 2, 3, 4], ["real\nraw", "sim.\nraw", "real\n20 Hz\n+ MA8", "sim.\n20 Hz\n+ MA8"])
    ax.set_ylabel("peak-to-peak per step [m/s²]")
    cadence_real = np.concatenate([s.cadence_hz for s in real_stats])
    cadence_sim = np.concatenate([s.cadence_hz for s in sim_stats])
    ax.set_title(f"cadence: real {cadence_real.min():.2f}–{cadence_real.max():.2f} Hz (per bout), "
                 f"sim. {cadence_sim.min():.2f}–{cadence_sim.max():.2f} Hz", fontsize=10)
    ax = axes[1, 1]
    for stats, color, label in ((real_stats, "C0", "real"), (sim_stats, "C1", "simulated")):
        for i, s in enumerate(stats):
            ax.semilogy(s.freq_hz, s.psd, color=color, lw=0.9, alpha=0.7, label=label if i == 0 else None)
    ax.set_xlim(0, 12)
    ax.set_ylim(1e-4, 1e2)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("PSD of vertical acc. [(m/s²)²/Hz]")
    ax.legend()
    fig.tight_layout()
    return fig


def plot_weinberg(real: pd.DataFrame, simulated: pd.DataFrame, thesis_k=(0.50, 0.55, 0.57)):
    """Weinberg's K against walking speed: real mobgap bouts and simulated walks (one point each)."""
    fig, ax = figure(1, 1, figsize=(7.0, 3.8))
    straight = real["recording"].str.contains("Test5")
    ax.plot(real.speed_ms[~straight], real.K[~straight], "o", color="C0", alpha=0.6,
            label="real: mobgap bout, daily-living course")
    ax.plot(real.speed_ms[straight], real.K[straight], "s", color="C0", label="real: mobgap straight walk")
    for (user, rows), marker in zip(simulated.groupby("user"), "^vD"):
        ax.plot(rows.speed_ms, rows.K, marker + "-", color="C1", label=f"simulated user {user} (slow → fast)")
    for k in thesis_k:
        ax.axhline(k, color="0.5", lw=0.7, ls=":")
    # At the axes' left whatever the speeds drawn: a label at a data x could fall outside and widen the PNG.
    ax.text(0.01, thesis_k[-1] + 0.01, "thesis Table 5.2.1: K = 0.50 / 0.55 / 0.57 (units not stated)",
            fontsize=10, color="0.35", transform=ax.get_yaxis_transform())
    ax.set_xlabel("walking speed [m/s] (step length × cadence)")
    ax.set_ylabel("K = step / ΔA^¼  (ΔA: 20 Hz + MA8, m/s²)")
    ax.legend(loc="lower right")
    fig.tight_layout()
    return fig
