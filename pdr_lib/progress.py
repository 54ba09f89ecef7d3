"""Progress bars for work that can run longer than a few seconds (tqdm, on stderr).

Shown only when stderr is a terminal, so pipes, files, CI logs, tests and notebooks (whose stderr
is not a terminal) stay byte-stable and quiet; ``PDR_PROGRESS=0`` switches them off, ``=1`` forces
them on. The bar never writes to stdout, so ``--json`` output stays one clean object.
"""

from __future__ import annotations

import os
import sys

#: Environment variable: "0" never shows bars, "1" always does; unset: only on a terminal.
PROGRESS_ENV = "PDR_PROGRESS"


def enabled() -> bool:
    setting = os.environ.get(PROGRESS_ENV)
    if setting is not None:
        return setting not in ("", "0")
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


def bar(total: int | None = None, desc: str = "", unit: str = "it", iterable=None):
    """A tqdm bar on stderr (a silent one when :func:`enabled` is false); closes when left."""
    from tqdm import tqdm

    return tqdm(iterable, total=total, desc=desc, unit=unit, file=sys.stderr, disable=not enabled(),
                leave=False, dynamic_ncols=True, mininterval=0.5)
