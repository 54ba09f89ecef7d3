"""The lesson's Weinberg figure (notebook 05's slider) draws what the formula gives."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from pdr_lib.length import models as length_models  # noqa: E402
from pdr_lib.plots import step_length as plots  # noqa: E402


def test_weinberg_walks_draws_each_walks_distance_and_its_error():
    g = 9.80665
    walks = {"normal": (np.full(10, 1.0 * g), np.full(10, 0.7)),  # ΔA of 1 g: each step is K long
             "fast": (np.full(8, 16.0 * g), np.full(8, 1.5))}  # 16 g: 2 K
    fig = plots.weinberg_walks(walks, 0.8, 0.75, thesis={"normal": 7.5})
    totals = fig.axes[1]
    heights = sorted(round(p.get_height(), 9) for p in totals.patches)
    assert heights == sorted([7.0, 12.0, 8.0, 12.8])  # true 10 × 0.7 and 8 × 1.5; Weinberg 10 × 0.8, 8 × 1.6
    labels = {t.get_text() for t in totals.texts}
    assert labels == {"+14.3 %", "+6.7 %"}  # 8 / 7 and 12.8 / 12
    assert "K = 0.8 " in fig.get_suptitle()
    steps = fig.axes[0]
    estimates = np.concatenate([c.get_offsets()[:, 1] for c in steps.collections])
    assert np.allclose(np.sort(estimates), np.sort(np.r_[length_models.weinberg(walks["normal"][0], 0.8, "g"),
                                                         length_models.weinberg(walks["fast"][0], 0.8, "g")]))
    matplotlib.pyplot.close(fig)


def test_weinberg_walks_needs_no_thesis_numbers():
    fig = plots.weinberg_walks({"slow": (np.array([2.0, 3.0]), np.array([0.5, 0.6]))}, 0.9, 0.9)
    assert len(fig.axes) == 2
    matplotlib.pyplot.close(fig)


@pytest.mark.parametrize("bad", [{}, {"normal": (np.array([]), np.array([]))}])
def test_weinberg_walks_refuses_no_steps(bad):
    with pytest.raises(ValueError, match="step"):
        plots.weinberg_walks(bad, 0.9, 0.9)
