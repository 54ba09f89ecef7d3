"""Converters from the original public data sets into the project's recording format (``data/``).

``python -m pdr_lib.datasets --source ../shared/data --out data`` (or ``make data``) reads the
original files, writes one CSV + JSON sidecar per recording, copies each licence and writes each
set's data card. The conversion is deterministic: rerunning it leaves ``git diff`` empty.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from pdr_lib.io.recording import Recording, write_recording

#: Precision kept in the shipped CSVs: 7 significant digits (the sensors resolve far less).
CONVERTERS = ("mobgap", "oxford", "gaitmap", "magcal", "ms_indoor")


def write_set(out_dir: Path, recordings: list[Recording], names: list[str], card: str,
              licence_files: list[Path]) -> list[Path]:
    """Write the recordings, the data card and the licence files of one set into ``out_dir``."""
    if out_dir.exists():
        shutil.rmtree(out_dir)  # a rerun must not leave files of an older conversion behind
    out_dir.mkdir(parents=True)
    written = [write_recording(rec, out_dir / f"{name}.csv") for rec, name in zip(recordings, names)]
    (out_dir / "DATACARD.md").write_text(card, encoding="utf-8")
    for licence in licence_files:
        shutil.copyfile(licence, out_dir / licence.name)
    return written
