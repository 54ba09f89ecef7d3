"""Where things live: every path the notebooks and scripts use, in one place."""

from __future__ import annotations

import os
from pathlib import Path

#: The repository (this package is installed editable from it).
REPO = Path(__file__).resolve().parent.parent
#: Converted public recordings, in the project format (tracked).
DATA = Path(os.environ.get("PDR_DATA", REPO / "data"))
#: Regenerated figures (PNG) and tables (CSV), named after the thesis numbers (tracked).
FIGURES = Path(os.environ.get("PDR_FIGURES", REPO / "figures"))
#: The original public data sets, beside the repository (only the converters read them).
SHARED_DATA = Path(os.environ.get("PDR_SHARED_DATA", REPO.parent / "shared" / "data"))


def figure_path(number: str, ext: str = "png") -> Path:
    """``figure_path("6.3.4")`` → figures/fig-6.3.4.png."""
    return FIGURES / f"fig-{number}.{ext}"


def table_path(number: str) -> Path:
    """``table_path("6.3.3")`` → figures/table-6.3.3.csv."""
    return FIGURES / f"table-{number}.csv"
