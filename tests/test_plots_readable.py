"""Figures for a book: text of at least 10 pt that stays 10 pt on an 800-px notebook column, block
diagrams whose arrows are not hidden by the boxes, sign signals drawn as spans, not as a comb.

Every public plotting function of pdr_lib.plots (and the live view's frame) is drawn on small
synthetic inputs; each text drawn must show at 10 pt or more once a PNG wider than the column is
shrunk to it (size × min(1, 800 / width in px)), and no two texts may be drawn on each other."""

import functools
import io

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch
from PIL import Image

from pdr_lib.plots import steps as plots
from pdr_lib.plots import style as plotting


def _png_width(fig) -> int:
    return Image.open(io.BytesIO(plotting.png_bytes(fig))).size[0]


def test_text_is_at_least_10_pt():
    assert plotting.STYLE["font.size"] >= 10 and plotting.STYLE["legend.fontsize"] >= 10
    assert plotting.STYLE["figure.figsize"][0] * plotting.STYLE["savefig.dpi"] <= 800


def test_a_long_source_is_wrapped_not_widening_the_figure():
    fig, ax = plotting.figure()
    ax.plot([0, 1], [0, 1])
    plotting.stamp_source(
        fig,
        "(a) simulated: thesis route, user B, normal pace, seed 11, 20 Hz; "
        "(b) real: data/ms-indoor/5dd3ac0427889b0006b76db6.csv, and more words",
    )
    assert _png_width(fig) <= 800  # 7.8 in at 100 dpi and the 0.1 in pads of the tight box


def test_block_diagram_arrows_stand_clear_of_the_boxes():
    blocks = [f"stage {i}\nof the method" for i in range(7)]
    fig = plots.block_diagram(blocks, "a chain of seven")
    ax = fig.axes[0]
    boxes = [p.get_bbox() for p in ax.patches if isinstance(p, FancyBboxPatch)]
    arrows = [p for p in ax.patches if isinstance(p, FancyArrowPatch)]
    assert len(boxes) == 7 and len(arrows) == 6
    for arrow in arrows:
        (x0, y0), (x1, y1) = arrow._posA_posB
        assert np.hypot(x1 - x0, y1 - y0) >= 0.3  # inches of visible shaft and head
        for box in boxes:
            for x, y in ((x0, y0), (x1, y1)):
                inside = box.x0 - 0.03 < x < box.x1 + 0.03 and box.y0 - 0.03 < y < box.y1 + 0.03
                assert not inside, "an arrow end touches a box"
    assert _png_width(fig) <= 800


def test_a_sign_signal_is_drawn_as_spans():
    t = np.arange(0, 4, 0.01)
    y = np.sin(2 * np.pi * t)
    panels = [
        ("signal", [(y, {"color": "C0"})], ""),
        ("signs", [(np.sign(np.diff(y, prepend=y[0])), {"signs": True, "label": "sign"})], ""),
    ]
    fig = plots.stages(t, panels, 0.0, 4.0)
    signs = fig.axes[1]
    assert not signs.lines and sum(isinstance(c, PolyCollection) for c in signs.collections) == 2
    assert _png_width(fig) <= 800


# --- Every public plotting function, drawn on small synthetic inputs, read at notebook width -------------

NOTEBOOK_PX = 800  # a notebook column: a wider PNG is shrunk to it, and its text with it
MIN_PT = 10.0


def _rendered_texts(fig):
    """(PNG width [px], {text: (font size [pt], window extent)}) of the texts drawn: one draw at the
    saving dpi, and the width ``png_bytes`` gives (the tight box and its 0.1 in pad on either side)."""
    import matplotlib.text

    drawn = {}
    original = matplotlib.text.Text.draw

    def draw(self, renderer):
        original(self, renderer)
        if self.get_visible() and self.get_text().strip() and renderer is not None:
            drawn[self] = (self.get_fontsize(), self.get_window_extent(renderer))

    assert fig.dpi == plotting.STYLE["savefig.dpi"]
    if not hasattr(fig.canvas, "get_renderer"):  # a Figure made without pyplot (the live view's)
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
    matplotlib.text.Text.draw = draw
    try:
        fig.canvas.draw()
    finally:
        matplotlib.text.Text.draw = original
    box = fig.get_tightbbox(fig.canvas.get_renderer())
    return round((box.width + 0.2) * fig.dpi), drawn


@functools.cache
def _synthetic_figures():
    """name → a function drawing one figure of every public plotting function of pdr_lib.plots."""
    from types import SimpleNamespace

    import pandas as pd

    from pdr_lib.plots import command_line, filters, heading, phones, simulator, step_length, track, walks
    from pdr_lib.studies.smoothing_lag import FAMILIES

    rng = np.random.default_rng(7)
    t = np.arange(0, 20, 0.05)
    v = 2.0 * np.sin(2 * np.pi * 1.8 * t) + rng.normal(0, 0.3, t.size)
    reference = np.arange(0.3, 20, 1 / 1.8)
    steps_idx = np.searchsorted(t, reference[:-1] + 0.05)
    checkpoints = [
        {"x": x, "y": y, "t": 3.0 * i} for i, (x, y) in enumerate([(0, 0), (10, 0), (10, 8), (0, 8)])
    ]
    track_xy = np.column_stack(
        [np.arange(30) * 0.5, np.linspace(0, 10, 30), np.r_[np.zeros(15), np.linspace(0, 8, 15)]]
    )
    truth_path = {"x": track_xy[:, 1], "y": track_xy[:, 2]}
    detectors = [
        "chapter6",
        "auto",
        "peak",
        "zero-crossing",
        "pan-tompkins",
        "template",
        "combined",
        "band-peaks",
        "band-peaks-bouts",
        "band-peaks-bouts4",
    ]
    columns = sorted({c for _, cs in step_length.GRID_PANELS for c in cs})
    grid = pd.DataFrame(
        rng.uniform(0.3, 150, (len(detectors), len(columns))), index=detectors, columns=columns
    )
    grid["ms-indoor fix/3 p75 m"] = rng.uniform(1.5, 3.0, len(detectors))
    walk_table = pd.DataFrame(
        {("phone", "m/s2"): [0.5, 0.55], ("belt", "m/s2"): [0.52, 0.6], ("phone", "g"): [0.9, 1.0]},
        index=[("mobgap-Test5", 100.0), ("mobgap-Test11", 100.0)],
    )
    walk_table.columns = pd.MultiIndex.from_tuples(walk_table.columns)
    models = pd.DataFrame(
        {"uncalibrated mean |err| %": [6.0, 9.0], "calibrated mean |err| %": [2.5, 3.0]},
        index=["Weinberg", "Kim et al."],
    )
    turns = pd.DataFrame(
        {
            "recording": np.repeat(["walk A", "walk B"], 20),
            "turn_per_step_deg": rng.uniform(0, 40, 40),
            "K": rng.uniform(0.4, 0.6, 40),
        }
    )
    g = 9.80665
    weinberg = {
        "slow": (np.full(10, 1.0 * g), np.full(10, 0.6)),
        "fast": (np.full(8, 3.0 * g), np.full(8, 0.9)),
    }
    errors = pd.DataFrame(
        {"method": np.repeat(["compass", "gyroscope"], 20), "error_m": rng.uniform(0.1, 8, 40)}
    )
    legs = pd.DataFrame({"offset_deg": rng.normal(0, 20, 30), "length_m": rng.uniform(2, 20, 30)})
    deviations = pd.DataFrame(
        {
            "gyro_deg": rng.normal(0, 10, 30),
            "compass_deg": rng.normal(0, 10, 30),
            "length_m": rng.uniform(2, 20, 30),
        }
    )
    budget = pd.DataFrame(
        {
            "variant": np.repeat(["truth lengths", "fix every 3rd", "no fix"], 2),
            "lengths": ["Weinberg", "stride"] * 3,
            "p75_m": rng.uniform(0.3, 4, 6),
        }
    )
    spread = pd.DataFrame(
        [
            {
                "group": grp,
                "method": m,
                "mean_abs_error_pct": rng.uniform(0.2, 40),
                "max_abs_error_pct": 45.0,
                "n": 12,
            }
            for grp in ("phones", "waist", "feet")
            for m in ("peak", "zero-crossing", "band-peaks-bouts4")
        ]
    )
    offsets = pd.DataFrame(
        {
            "recording": np.repeat([f"oxford/phone {i}" for i in range(6)], 10),
            "offset_deg": rng.normal(0, 20, 60),
        }
    )
    tradeoff = pd.DataFrame(
        [
            {
                "family": f,
                "parameter": p,
                "recording": r,
                "above_left": p / 10 + 0.02 * r,
                "delay_s": 0.02 * p,
                "below_kept": 1 - 0.05 * p,
            }
            for f in FAMILIES
            for p in range(1, 8)
            for r in range(3)
        ]
    )
    effects = pd.DataFrame(
        {
            "effect": ["none (baseline)", "sensor noise", "magnetic anomalies", "belt sway"],
            "az_rms_change_ms2": [0.0, 0.2, 0.0, 0.5],
            "heading_rms_error_deg": [1.0, 1.5, 6.0, 2.0],
        }
    )
    recording = SimpleNamespace(
        t=t, acc=np.column_stack([0.2 * v, 0.1 * v, 9.81 + v]), truth={"step_times": reference}
    )
    stats = [
        SimpleNamespace(
            p2p_raw=rng.uniform(3, 8, 20),
            p2p_thesis=rng.uniform(2, 5, 20),
            cadence_hz=np.array([1.7, 1.9]),
            freq_hz=np.linspace(0, 10, 50),
            psd=np.exp(-np.linspace(0, 10, 50)) + 1e-3,
        )
    ]
    speeds = pd.DataFrame({"recording": ["Test5 a", "Test11 b"], "speed_ms": [1.1, 1.3], "K": [0.5, 0.55]})
    simulated = pd.DataFrame(
        {"user": ["A", "A", "B", "B"], "speed_ms": [1.0, 1.4, 1.0, 1.4], "K": [0.5, 0.56] * 2}
    )
    calibration = SimpleNamespace(apply=lambda p: p - 1.0, offset=(1.0, 1.0))
    field = np.column_stack([np.cos(t) + 1.0, 0.8 * np.sin(t) + 1.0])
    segments = pd.DataFrame({"t0": [1.0, 8.0], "t1": [7.0, 15.0], "true_deg": [10.0, 100.0]})
    by_length = pd.DataFrame({"length_m": rng.uniform(3, 40, 12), "abs_error_deg": rng.uniform(0.3, 20, 12)})
    step_path = pd.DataFrame(
        {
            "x": np.cumsum(np.full(8, 0.7)),
            "y": np.zeros(8),
            "length_m": np.full(8, 0.7),
            "heading_deg": np.full(8, 90.0),
        }
    )
    mc = pd.DataFrame(
        {
            "point": np.repeat([2, 3, 4], 20),
            "implementation": np.tile(["thesis", "library"], 30),
            "error_m": rng.uniform(0, 5, 60),
        }
    )
    trace = {
        "smoothed": v,
        "maxima": np.arange(5, t.size, 11),
        "minima": np.arange(0, t.size, 11),
        "steps": steps_idx,
    }
    from pdr_lib.simulate import simulate_walk

    walk = simulate_walk(route="thesis", user="B", pace="normal", rate_hz=20.0, seed=11)
    return {
        "command_line.steps_figure": lambda: command_line.steps_figure(
            t, v, t[steps_idx], reference, "a recording"
        ),
        "command_line.track_figure": lambda: command_line.track_figure(
            track_xy, "a track", truth_path, checkpoints
        ),
        "filters.response": lambda: filters.response([4, 8, 16], 20.0, 1.8),
        "filters.variants": lambda: filters.variants(
            t, v, {"corrected": v, "printed": 0.9 * v}, {"listing": 1000 * v}, 2.0, 8.0, reference
        ),
        "filters.conditional_density": lambda: filters.conditional_density(
            np.linspace(-3, 3, 50),
            [np.exp(-(np.linspace(-3, 3, 50) ** 2))] * 5,
            [0, 2, 4],
            np.zeros(5),
            rng.normal(0, 1, 5),
            np.zeros(5),
            np.full(5, 0.5),
        ),
        "filters.fusion": lambda: filters.fusion(1.0, 0.5, 2.0, 0.3, 1.6, 0.2),
        "filters.tradeoff": lambda: filters.tradeoff(tradeoff),
        "filters.smoothing_example": lambda: filters.smoothing_example(
            t, v, {"moving average": v}, 2.0, 8.0, reference
        ),
        "heading.plot_turn_calibrations": lambda: heading.plot_turn_calibrations(
            field, {"hard iron": calibration}
        ),
        "heading.plot_heading_corrections": lambda: heading.plot_heading_corrections(
            (t, np.full(t.size, 30.0), {"raw": 30 + 5 * np.sin(t), "corrected": 30 + np.sin(t)}),
            (t, {"phone": np.where(t < 7.5, 10.0, 100.0)}, segments),
        ),
        "heading.plot_error_by_length": lambda: heading.plot_error_by_length(by_length, by_length.index < 2),
        "phones.error_by_group": lambda: phones.error_by_group(spread, highlight={"phones": "peak"}),
        "phones.axis_offsets": lambda: phones.axis_offsets(offsets),
        "phones.gravity_window": lambda: phones.gravity_window(
            t, {"library": v, "other": 0.9 * v}, np.abs(v), reference, 2.0, 8.0, "gravity"
        ),
        "simulator.plot_gait": lambda: simulator.plot_gait(walk, 5.0, 9.0),
        "simulator.plot_route": lambda: simulator.plot_route(walk),
        "simulator.plot_effects": lambda: simulator.plot_effects(effects),
        "simulator.plot_realism": lambda: simulator.plot_realism(
            ("real: a walk", recording, 2.0), ("simulated: a walk", recording, 2.0), stats, stats
        ),
        "simulator.plot_weinberg": lambda: simulator.plot_weinberg(speeds, simulated),
        "step_length.k_by_setup": lambda: step_length.k_by_setup(walk_table),
        "step_length.model_errors": lambda: step_length.model_errors(models),
        "step_length.turn_shortening": lambda: step_length.turn_shortening(turns, 30.0),
        "step_length.detector_grid": lambda: step_length.detector_grid(
            grid, {"waist": "peak", "phones": "band-peaks-bouts4", "feet": "combined"}
        ),
        "step_length.weinberg_walks": lambda: step_length.weinberg_walks(weinberg, 0.8, 0.75, {"slow": 6.5}),
        "steps.signal_with_reference": lambda: plots.signal_with_reference(
            t, v, reference, 2.0, 8.0, "a signal"
        ),
        "steps.peak_trace": lambda: plots.peak_trace(t, v, trace, reference, 2.0, 8.0, "maxima and minima"),
        "steps.steps_as_lines": lambda: plots.steps_as_lines(t, v, steps_idx, reference, 2.0, 8.0, "steps"),
        "steps.stages": lambda: plots.stages(
            t, [("signal", [(v, {"label": "v"})], "m/s²")], 2.0, 8.0, reference, steps_idx, "stages"
        ),
        "steps.block_diagram": lambda: plots.block_diagram(
            ["read", "smooth", "detect", "count", "length"], "chain"
        ),
        "steps.lowpass_responses": lambda: plots.lowpass_responses(
            [(np.logspace(-1, 2, 50), 1 / np.sqrt(1 + (np.logspace(-1, 2, 50) / 3) ** 2), "first order")],
            "low-pass",
        ),
        "style.show_placements": lambda: plotting.show_placements(
            [("waist", recording, v, 2.0), ("pocket", recording, v, 5.0)]
        ),
        "track.draw_pipeline": track.draw_pipeline,
        "track.plot_routes": lambda: track.plot_routes(
            truth_path, {"library": track_xy}, checkpoints, {2: (10.5, 0.3), 3: (9.5, 8.2)}
        ),
        "track.plot_error_distributions": lambda: track.plot_error_distributions(
            mc, {2: 1.0, 3: 2.0, 4: 1.5}, ["thesis", "library"]
        ),
        "track.plot_step_by_step": lambda: track.plot_step_by_step(step_path, (0.0, 0.0), checkpoints),
        "walks.plot_walk": lambda: walks.plot_walk(checkpoints, {"compass": track_xy}, checkpoints[1:2]),
        "walks.plot_error_spread": lambda: walks.plot_error_spread(errors),
        "walks.plot_leg_offsets": lambda: walks.plot_leg_offsets(legs),
        "walks.plot_leg_agreement": lambda: walks.plot_leg_agreement(deviations),
        "walks.plot_fix_budget": lambda: walks.plot_fix_budget(budget),
        # Not in pdr_lib.plots, but a figure a notebook shows (08): the live view's frame.
        "devices.live.LiveFigure": lambda: _live_frame(walk),
    }


def _live_frame(walk):
    from pdr_lib.devices.live import LiveFigure, LiveTrack, replay_chunks, run

    live = LiveTrack.for_recording(walk.recording)
    run(live, replay_chunks(walk.recording), (), every_s=5.0)
    return LiveFigure(live, title="live track: a simulated walk").draw()


def _public_plotting_functions():
    """module.name of every public function defined in a pdr_lib.plots module that returns a figure."""
    import importlib
    import inspect
    import pkgutil

    import pdr_lib.plots

    # Not figures: the style's machinery (writing, showing, the slider) and helpers drawing into an axes.
    machinery = {
        "use_style",
        "figure",
        "write_figures",
        "writing_figures",
        "figure_format",
        "figure_bytes",
        "png_bytes",
        "write_figure",
        "stamp_source",
        "show",
        "save_figure",
        "save_table",
        "slider",
        "mark_times",
        "write_plot",
    }
    names = set()
    for info in pkgutil.iter_modules(pdr_lib.plots.__path__):
        module = importlib.import_module(f"pdr_lib.plots.{info.name}")
        for name, obj in vars(module).items():
            if (
                inspect.isfunction(obj)
                and obj.__module__ == module.__name__
                and not name.startswith("_")
                and name not in machinery
            ):
                names.add(f"{info.name}.{name}")
    return names


def test_every_public_plotting_function_is_drawn_here():
    drawn = {name for name in _synthetic_figures() if not name.startswith("devices.")}
    assert _public_plotting_functions() == drawn


def _overlap(a, b) -> float:
    """Area of the intersection of two boxes over the smaller one's."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    if w <= 0 or h <= 0:
        return 0.0
    return w * h / max(1e-9, min(a.width * a.height, b.width * b.height))


def test_every_figure_reads_at_10_pt_at_notebook_width():
    import matplotlib.pyplot as plt

    small, crowded = [], []
    for name, draw in _synthetic_figures().items():
        fig = draw()
        plotting.stamp_source(fig, "simulated: a synthetic input of the readability test")
        width, drawn = _rendered_texts(fig)
        shrink = min(1.0, NOTEBOOK_PX / width)
        below = sorted(
            (size * shrink, text.get_text())
            for text, (size, _) in drawn.items()
            if size * shrink < MIN_PT - 1e-6
        )
        if below:
            small.append(
                f"{name} ({width} px wide): {len(below)} texts below {MIN_PT:g} pt shown, the smallest "
                f"{below[0][1][:30]!r} at {below[0][0]:.1f} pt"
            )
        boxes = list(drawn.items())
        for i, (a, (_, box_a)) in enumerate(boxes):
            for b, (_, box_b) in boxes[i + 1 :]:
                if _overlap(box_a, box_b) > 0.02:
                    crowded.append(f"{name}: {a.get_text()[:30]!r} overlaps {b.get_text()[:30]!r}")
        plt.close(fig)
    assert not small, "text below 10 pt at notebook width:\n" + "\n".join(small)
    assert not crowded, "texts drawn on each other:\n" + "\n".join(crowded)
