"""Figures for a book: text of at least 10 pt that stays 10 pt on an 800-px notebook column, block
diagrams whose arrows are not hidden by the boxes, sign signals drawn as spans, not as a comb."""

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
    plotting.stamp_source(fig, "(a) simulated: thesis route, user B, normal pace, seed 11, 20 Hz; "
                               "(b) real: data/ms-indoor/5dd3ac0427889b0006b76db6.csv, and more words")
    assert _png_width(fig) <= 810  # 8 in at 100 dpi and the 0.1 in pad of the tight box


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
    assert _png_width(fig) <= 810


def test_a_sign_signal_is_drawn_as_spans():
    t = np.arange(0, 4, 0.01)
    y = np.sin(2 * np.pi * t)
    panels = [("signal", [(y, {"color": "C0"})], ""),
              ("signs", [(np.sign(np.diff(y, prepend=y[0])), {"signs": True, "label": "sign"})], "")]
    fig = plots.stages(t, panels, 0.0, 4.0)
    signs = fig.axes[1]
    assert not signs.lines and sum(isinstance(c, PolyCollection) for c in signs.collections) == 2
    assert _png_width(fig) <= 810
