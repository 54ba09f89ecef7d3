"""Every output a student reads in an evidence notebook fits on a screen, as in the lessons.

The rule of docs/notebook-template.md (and tests/test_lessons.py): no text output over 25 lines or
100 characters wide; a long table is shown as a few rows or columns, its whole saved by
``plotting.save_table`` to figures/.
"""

import json

import pytest
from test_lessons import NOTEBOOKS, _text_outputs

MAX_LINES, MAX_WIDTH = 25, 100
EVIDENCE = [pytest.param(path, id=path.stem) for path in sorted((NOTEBOOKS / "evidence").glob("*.ipynb"))]


def test_the_evidence_notebooks_are_found():
    assert len(EVIDENCE) >= 10


@pytest.mark.parametrize("path", EVIDENCE)
def test_an_evidence_notebooks_outputs_fit_on_a_screen(path):
    cells = json.loads(path.read_text(encoding="utf-8"))["cells"]
    too_big = []
    for number, cell in enumerate(cells):
        for text in _text_outputs(cell):
            lines = text.splitlines()
            width = max((len(line) for line in lines), default=0)
            if len(lines) > MAX_LINES or width > MAX_WIDTH:
                source = "".join(cell["source"])[:60]
                too_big.append(f"cell {number} ({len(lines)} lines, {width} wide): {source!r}")
    assert not too_big, "\n".join(too_big)
