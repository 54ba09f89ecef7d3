"""Keep executed notebooks byte-stable: drop per-run metadata after ``make figures``.

``python -m pdr_lib.notebook_tools strip NB.ipynb ...`` removes execution timings, normalises the
kernel metadata, empties the outputs of cells tagged ``run-dependent`` (wall-clock timings) and drops
the views of sliders (``plotting.slider``: their widget ids change on every run; the figure stays), so
re-running the notebooks on the same machine leaves ``git diff`` empty.

``python -m pdr_lib.notebook_tools set NB.ipynb OUT.ipynb name=value ...`` writes a copy of a
notebook whose parameters cell (tagged ``parameters``) has other values — to check that a notebook
runs end to end with a knob turned (``jupyter nbconvert --execute OUT.ipynb``).

``python -m pdr_lib.notebook_tools knobs NB.ipynb ...`` (``make knobs``) does that for each notebook
with the values its parameters cell names on a line ``# make knobs: name=value ...``, executes the
copy in a temporary folder (nothing written into figures/) and fails if a cell raises.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

RUN_DEPENDENT = "run-dependent"
WIDGET_VIEW = "application/vnd.jupyter.widget-view+json"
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
        if "outputs" in cell:
            # A slider's view names a fresh widget id on every run; the figure it drives stays.
            outputs = merge_streams(cell["outputs"])
            cell["outputs"] = [output for output in outputs if WIDGET_VIEW not in output.get("data", {})]
    changed = json.dumps(notebook, sort_keys=True) != before
    text = json.dumps(notebook, indent=1, ensure_ascii=False) + "\n"
    path.write_text(text, encoding="utf-8")
    return changed


def merge_streams(outputs: list) -> list:
    """Join consecutive outputs of one stream: the kernel splits a print at arbitrary points, by timing."""
    merged = []
    for output in outputs:
        previous = merged[-1] if merged else None
        if (previous is not None and output.get("output_type") == "stream"
                and previous.get("output_type") == "stream" and previous.get("name") == output.get("name")):
            text = "".join(previous["text"]) + "".join(output["text"])
            previous["text"] = text.splitlines(keepends=True)
        else:
            merged.append(output)
    return merged


PARAMETERS = "parameters"


def set_parameters(source: Path, target: Path, values: dict[str, str]) -> None:
    """Copy ``source`` to ``target`` with ``name = value`` lines of the parameters cell replaced."""
    import re

    notebook = json.loads(source.read_text(encoding="utf-8"))
    cells = [c for c in notebook["cells"] if PARAMETERS in c.get("metadata", {}).get("tags", [])]
    if len(cells) != 1:
        raise SystemExit(f"{source}: expected one cell tagged {PARAMETERS!r}, found {len(cells)}")
    text = "".join(cells[0]["source"])
    for name, value in values.items():
        text, count = re.subn(rf"^{re.escape(name)}\s*=\s*[^#\n]*?(\s*(#.*)?)$", f"{name} = {value}\\1", text,
                              count=1, flags=re.M)
        if count != 1:
            raise SystemExit(f"{source}: no parameter {name!r} in the parameters cell")
    cells[0]["source"] = text.splitlines(keepends=True)
    target.write_text(json.dumps(notebook, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")


KNOBS_LINE = "# make knobs:"


def knob_values(path: Path) -> dict[str, str]:
    """The ``name=value`` pairs of the parameters cell's ``# make knobs:`` line."""
    notebook = json.loads(path.read_text(encoding="utf-8"))
    for cell in notebook["cells"]:
        if PARAMETERS in cell.get("metadata", {}).get("tags", []):
            for line in "".join(cell["source"]).splitlines():
                if line.startswith(KNOBS_LINE):
                    return dict(item.split("=", 1) for item in line[len(KNOBS_LINE):].split())
    return {}


def run_knobs(paths: list[Path]) -> int:
    """Execute each notebook with its knobs turned; 0 if every one runs to the end."""
    import os
    import tempfile

    import nbformat
    from nbclient import NotebookClient

    failed = 0
    for path in paths:
        values = knob_values(path)
        if not values:
            print(f"{path}: no '{KNOBS_LINE}' line in its parameters cell, skipped")
            continue
        with tempfile.TemporaryDirectory() as folder:
            copy = Path(folder) / path.name
            set_parameters(path, copy, values)
            notebook = nbformat.read(copy, as_version=4)
            os.environ.pop("PDR_WRITE_FIGURES", None)  # a turned knob never writes the tracked figures
            try:
                NotebookClient(notebook, timeout=1800, kernel_name="python3",
                               extra_arguments=["--log-level=ERROR"],  # the kernel's TCP warning: localhost
                               resources={"metadata": {"path": str(path.parent)}}).execute()
            except Exception as error:  # noqa: BLE001 (report which notebook, keep going)
                failed += 1
                print(f"{path}: FAILED with {values}: {str(error).strip().splitlines()[-1]}")
                continue
            skipped = sum("".join(o.get("text", "")).count("not asserted") for c in notebook.cells
                          for o in c.get("outputs", []))
            print(f"{path}: ran to the end with {values} ({skipped} result cells reported, not asserted)")
    return 1 if failed else 0


def main(argv: list[str]) -> int:
    if argv and argv[0] == "knobs":
        return run_knobs([Path(p) for p in argv[1:]])
    if argv and argv[0] == "set" and len(argv) >= 3:
        values = dict(item.split("=", 1) for item in argv[3:])
        set_parameters(Path(argv[1]), Path(argv[2]), values)
        return 0
    if not argv or argv[0] != "strip":
        print("usage: python -m pdr_lib.notebook_tools strip NOTEBOOK.ipynb ...\n"
              "       python -m pdr_lib.notebook_tools set NOTEBOOK.ipynb OUT.ipynb name=value ...",
              file=sys.stderr)
        return 2
    for name in argv[1:]:
        strip(Path(name))
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
