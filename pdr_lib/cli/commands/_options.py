"""Options that ``pdr track`` and ``pdr evaluate`` share: the step-length model, the heading source
and the direction.

One definition, so both commands size steps and turn headings the same way from the same words.
"""

from __future__ import annotations

from pdr_lib.heading.sources import SOURCES
from pdr_lib.io.option_types import option_in
from pdr_lib.length import models as length_models
from pdr_lib.length.models import UNITS
from pdr_lib.track.step_config import DETECTOR_NAMES


def add_direction_options(parser, offset_help: str) -> None:
    """``--heading-offset`` and ``--declination`` (degrees, finite)."""
    parser.add_argument("--heading-offset", type=option_in("heading_offset_deg"), default=0.0, metavar="DEG",
                        help=f"{offset_help}, in −360 … 360")
    parser.add_argument("--declination", type=option_in("declination_deg"), metavar="DEG",
                        help="magnetic declination, east positive (default: sidecar declination_deg, else 0)")


def add_step_length_options(parser) -> None:
    """``--model``, ``--height``, ``--detector``, ``--no-turn-shortening``, ``--K``, ``--K-units``."""
    parser.add_argument("--model", choices=length_models.MODELS,
                        help=f"step-length model, uncalibrated "
                             f"(default: {length_models.DEFAULT_MODEL}; --K: weinberg)")
    parser.add_argument("--height", type=option_in("height_m"), metavar="M",
                        help="the walker's height [m], sizing the uncalibrated model (default: the "
                             "sidecar's, else 1.70)")
    parser.add_argument("--detector", choices=DETECTOR_NAMES,
                        help="step detector (default: the profile's, else auto — by the placement, the "
                             "sidecar's or inferred: band-peaks at the waist, zero-crossing for a phone, "
                             "combined on a foot; as pdr steps)")
    parser.add_argument("--no-turn-shortening", action="store_true",
                        help="do not shorten steps by their heading change")
    parser.add_argument("--K", type=option_in("K"),
                        help="Weinberg constant: L = K·ΔA^¼ [m], in (0, 10] (the thesis's: 0.95 for g)")
    parser.add_argument("--K-units", choices=UNITS, default="g",
                        help="unit of ΔA that K belongs to (the thesis's 0.95 is for ΔA in g; in m/s² "
                             "the same constant is 0.537)")


def add_heading_options(parser) -> None:
    """``--heading``, ``--calibration``, ``--lat``, ``--lon``, ``--date``: the source and its corrections."""
    parser.add_argument("--heading", choices=("auto", *SOURCES), default="auto",
                        help="heading source of the corrected tracker (default auto: the best the "
                             "recording allows; compass column, fused gyro + magnetometer (causal, or "
                             "smoothed over the file), magnetometer)")
    parser.add_argument("--calibration", choices=("auto", "self", "profile", "none"), default="auto",
                        help="hard/soft iron: auto = the profile's compass section, else self-calibration "
                             "from the walk; self = fit the walk even when the sidecar says calibrated. "
                             "A self-calibration is kept only when it passes its test on the walk")
    parser.add_argument("--lat", type=float, help="latitude [deg] for the IGRF declination and field")
    parser.add_argument("--lon", type=float, help="longitude [deg] for the IGRF declination and field")
    parser.add_argument("--date", help="date YYYY-MM-DD of the walk, for IGRF")
