"""Former home of the streaming moving sum; it now lives in :mod:`pdr_lib.filters` (one moving window).

Kept so that ``from pdr_lib.streaming import MovingSum, samples_for`` keeps working; new code
imports from :mod:`pdr_lib.filters`.
"""

from .filters import MovingSum, samples_for

__all__ = ["MovingSum", "samples_for"]
