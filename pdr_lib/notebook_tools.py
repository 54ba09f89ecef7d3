"""Keep executed notebooks byte-stable: drop per-run metadata after ``make figures``.

``python -m pdr_lib.notebook_tools strip NB.ipynb ...`` removes execution timings, normalises the
kernel metadata and empties the outputs of cells tagged ``run-dependent`` (wall-clock timings), so
re-running the notebooks on the same machine leaves ``git diff`` empty.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

RUN_DEPENDENT = "run-dependent"
KERNELSPEC = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}


def strip(path: Path) -> bool:
    notebook = json.loads(path.read_text(encoding="utf-8"))
    before = json.dumps(notebook, sort_keys=True)
    notebook.setdefault("metadata", {})["kernelspec"] = KERNELSPEC
    notebook["metadata"].get("language_info", {}).pop("version", None)
    notebook["metadata"].pop("widgets", None)
    for cell in notebook.get("cells", []):
        cell.get("metadata", {}).pop("execution", None)
        cell.get("metadata", {}).pop("ExecuteTime", None)
        # Outputs that differ on every run (wall-clock times) are not kept: git diff stays empty.
        if RUN_DEPENDENT in cell.get("metadata", {}).get("tags", []):
            cell["outputs"], cell["execution_count"] = [], None
    changed = json.dumps(notebook, sort_keys=True) != before
    text = json.dumps(notebook, indent=1, ensure_ascii=False) + "\n"
    path.write_text(text, encoding="utf-8")
    return changed


def main(argv: list[str]) -> int:
    if not argv or argv[0] != "strip":
        print("usage: python -m pdr_lib.notebook_tools strip NOTEBOOK.ipynb ...", file=sys.stderr)
        return 2
    for name in argv[1:]:
        strip(Path(name))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
