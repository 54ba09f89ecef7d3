"""plotting.slider: the default figure is static and byte-stable; in a kernel, moving the knob redraws it."""

from __future__ import annotations

import base64
import json

import nbformat
import pytest
from nbclient import NotebookClient

from pdr_lib import notebook_tools
from pdr_lib.plots import style as plotting

DRAW = '''
from pdr_lib.plots import style as plotting
def draw(n):
    fig, ax = plotting.figure()
    ax.plot(range(n))
    return fig
'''


def test_outside_a_notebook_it_draws_the_default_once_and_returns_no_knob():
    drawn = []

    def draw(value):
        drawn.append(value)
        fig, _ = plotting.figure()
        return fig

    assert plotting.slider(draw, [1, 2, 3], 2, "n") is None
    assert drawn == [2]


def test_a_default_outside_the_values_is_refused():
    with pytest.raises(ValueError, match="default 5 is not among"):
        plotting.slider(lambda v: None, [1, 2], 5, "n")


def _execute(tmp_path, *code):
    # fixed cell ids: nbformat draws random ones, and the test compares bytes
    sources = enumerate((DRAW, *code))
    cells = [nbformat.v4.new_code_cell(source, id=f"cell{i}") for i, source in sources]
    notebook = nbformat.v4.new_notebook(cells=cells)
    NotebookClient(notebook, timeout=120, kernel_name="python3").execute()
    path = tmp_path / "nb.ipynb"
    nbformat.write(notebook, path)
    return path


def _images(cell) -> list[bytes]:
    outputs = cell["outputs"]
    return [base64.b64decode(o["data"]["image/png"]) for o in outputs if "image/png" in o.get("data", {})]


def test_in_a_kernel_the_knob_redraws_the_same_picture_and_strip_keeps_only_the_figure(tmp_path):
    path = _execute(tmp_path, 'knob = plotting.slider(draw, [2, 5, 9], 5, "points")',
                    "knob.value = 9", "from pdr_lib.plots import style as p\np.show(draw(9))")
    notebook = json.loads(path.read_text())
    slider_cell, _, reference_cell = notebook["cells"][1:4]
    views = [o for o in slider_cell["outputs"] if notebook_tools.WIDGET_VIEW in o.get("data", {})]
    assert len(views) == 1  # the knob was displayed in the kernel
    # moving the knob replaced the picture in place: it is now the figure drawn for 9
    assert _images(slider_cell) == _images(reference_cell)
    notebook_tools.strip(path)
    stripped = json.loads(path.read_text())["cells"][1]
    assert [o["output_type"] for o in stripped["outputs"]] == ["display_data"]
    assert "widgets" not in json.loads(path.read_text())["metadata"]  # nor the widgets' saved state


def test_two_runs_at_the_default_strip_to_the_same_bytes(tmp_path):
    first = _execute(tmp_path, 'knob = plotting.slider(draw, [2, 5, 9], 5, "points")')
    notebook_tools.strip(first)
    one = first.read_bytes()
    second = _execute(tmp_path, 'knob = plotting.slider(draw, [2, 5, 9], 5, "points")')
    notebook_tools.strip(second)
    assert second.read_bytes() == one
