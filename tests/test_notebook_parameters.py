"""Every chapter notebook follows the template: one parameters cell whose defaults are the values it
sets, figures shown inline, no text pointing outside the repository, and exercises at the end."""

import ast
import json
import re
from pathlib import Path

import pytest

from pdr_lib.notebook_tools import set_parameters

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("[0-9]*.ipynb"))
EVIDENCE = sorted((Path(__file__).parent.parent / "notebooks" / "evidence").glob("[0-9]*.ipynb"))
#: Notebooks this template already applies to (others adopt it as they are written).
FOLLOWING = {"01_overview", "02_step_detection", "03_filtering", "04_heading", "05_step_length",
             "06_system", "07_simulator", "09_phones", "10_walks_and_fixes"}
OUTSIDE = re.compile(r"THESIS\.md|DEVICES\.md|DESIGN\.md|\.\./shared|issue \d|closing note")


def _cells(path):
    return json.loads(path.read_text(encoding="utf-8"))["cells"]


def _source(cell):
    return "".join(cell["source"])


@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if p.stem in FOLLOWING] + EVIDENCE,
                         ids=lambda p: p.parent.name + "/" + p.stem)
def test_parameters_cell_sets_exactly_its_defaults(path):
    cells = [c for c in _cells(path) if "parameters" in c.get("metadata", {}).get("tags", [])]
    assert len(cells) == 1, "one cell tagged 'parameters'"
    tree = ast.parse(_source(cells[0]))
    assigned = {t.id: ast.literal_eval(node.value) for node in tree.body if isinstance(node, ast.Assign)
                for t in node.targets if isinstance(t, ast.Name) and isinstance(node.value, ast.Constant)}
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "attr", "") == "Checks"]
    assert len(calls) == 1, "the cell builds teaching.Checks"
    defaults = {k.arg: ast.literal_eval(k.value) for k in calls[0].keywords}
    assert defaults and defaults == {name: assigned[name] for name in defaults}


@pytest.mark.parametrize("path", [p for p in NOTEBOOKS if p.stem in FOLLOWING], ids=lambda p: p.stem)
def test_figures_inline_exercises_and_nothing_outside(path):
    cells = _cells(path)
    saves = [c for c in cells if c["cell_type"] == "code" and "save_figure(" in _source(c)]
    assert saves, "a chapter notebook has figures"
    for cell in saves:  # committed executed: each figure cell shows its picture
        assert any("image/png" in o.get("data", {}) for o in cell.get("outputs", [])), _source(cell)[:80]
    assert any(_source(c).startswith("## Exercises") for c in cells if c["cell_type"] == "markdown")
    for cell in cells:
        assert not OUTSIDE.search(_source(cell)), _source(cell)[:120]


def test_set_parameters_changes_only_the_named_values(tmp_path):
    source = next(p for p in NOTEBOOKS if p.stem == "06_system")
    target = tmp_path / "nb.ipynb"
    set_parameters(source, target, {"seed": "2"})
    before = [c for c in _cells(source) if "parameters" in c.get("metadata", {}).get("tags", [])][0]
    after = [c for c in _cells(target) if "parameters" in c.get("metadata", {}).get("tags", [])][0]
    assert "seed = 2" in _source(after) and "seed = 1" not in _source(after).split("check =")[0]
    assert _source(before).replace("seed = 1 ", "seed = 2 ") == _source(after)
    with pytest.raises(SystemExit):
        set_parameters(source, target, {"no_such_knob": "1"})


def test_strip_joins_a_print_split_by_the_kernel():
    from pdr_lib.notebook_tools import merge_streams

    split = [{"output_type": "stream", "name": "stdout", "text": ["a: 1"]},
             {"output_type": "stream", "name": "stdout", "text": ["\n", "b: 2\n"]},
             {"output_type": "display_data", "data": {}, "metadata": {}},
             {"output_type": "stream", "name": "stdout", "text": ["c\n"]}]
    merged = merge_streams(split)
    assert [o["output_type"] for o in merged] == ["stream", "display_data", "stream"]
    assert merged[0]["text"] == ["a: 1\n", "b: 2\n"]
