"""The chapter notebooks rewritten as lessons meet the lesson bar (docs/notebook-template.md).

A lesson: at most 1,800 words of text; no output over 25 lines or 100 characters wide; no check
receipts shown (the checks assert silently); the method written out in the notebook before the
library's version; exercises with worked solutions in collapsed <details> blocks; a slider; its
evidence (if any) in notebooks/evidence/, linked in one sentence.
"""

import json
import re
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
#: The notebooks rewritten as lessons so far (the others are still the research log they were).
LESSONS = ["01_overview", "02_step_detection", "03_filtering", "04_heading", "05_step_length",
           "06_system", "07_simulator", "08_devices_live", "09_phones", "10_walks_and_fixes"]


def _cells(name):
    return json.loads((NOTEBOOKS / f"{name}.ipynb").read_text(encoding="utf-8"))["cells"]


def _text_outputs(cell):
    for output in cell.get("outputs", []):
        data = output.get("data", {})
        if "image/png" in data:
            continue
        yield "".join(output.get("text", "")) or "".join(data.get("text/plain", ""))


@pytest.mark.parametrize("name", LESSONS)
def test_a_lesson_is_short_and_its_outputs_readable(name):
    cells = _cells(name)
    words = sum(len(re.findall(r"\S+", "".join(c["source"]))) for c in cells if c["cell_type"] == "markdown")
    assert words <= 1800, f"{words} words"
    assert len(cells) <= 30
    for cell in cells:
        for text in _text_outputs(cell):
            lines = text.splitlines()
            assert len(lines) <= 25, "".join(cell["source"])[:80]
            assert max((len(line) for line in lines), default=0) <= 100, "".join(cell["source"])[:80]
            assert not any(line.startswith("ok ") for line in lines), "a check receipt is shown"


@pytest.mark.parametrize("name", LESSONS)
def test_a_lesson_writes_the_method_out_has_a_slider_and_worked_solutions(name):
    cells = _cells(name)
    code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    assert re.search(r"^def \w+\(", code, re.M), "the method is written out in the notebook"
    assert "plotting.slider(" in code
    exercises = [c for c in cells if c["cell_type"] == "markdown" and "## Exercises" in "".join(c["source"])]
    assert exercises
    text = "".join(exercises[-1]["source"]).split("## Exercises", 1)[1]
    assert text.count("<details>") >= 2 and text.count("<details>") == text.count("</details>")
    assert "predict" in text.lower(), "an exercise asks to predict before running"


@pytest.mark.parametrize("name", LESSONS)
def test_a_lessons_evidence_is_linked_and_exists(name):
    text = "".join("".join(c["source"]) for c in _cells(name) if c["cell_type"] == "markdown")
    for link in re.findall(r"evidence/[\w.]+\.ipynb", text):
        assert (NOTEBOOKS / link).is_file(), link
