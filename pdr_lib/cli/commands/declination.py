"""``pdr declination LAT LON DATE``: the magnetic declination of a place and date (thesis ch. 4.4).

Degrees, east positive (``true heading = magnetic + declination``), from IGRF-14
(:mod:`pdr_lib.heading.geomag`, 1900–2029). ``--json`` prints ``{"declination_deg": D, ...}``.
"""

from __future__ import annotations

from pdr_lib.cli.main import InputError, print_json
from pdr_lib.heading.geomag import GeomagError, field_at

NAME = "declination"
HELP = "Magnetic declination (east positive) of a place and date from IGRF, e.g. 40.71 -74.01 2008-10."


def add_arguments(parser):
    parser.add_argument("lat", help="latitude [deg], north positive")
    parser.add_argument("lon", help="longitude [deg], east positive")
    parser.add_argument("date", help="YYYY-MM-DD, YYYY-MM or YYYY (1900–2029)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def _number(text, name):
    try:
        return float(text)
    except ValueError:
        raise InputError(f"{name}: expected a number of degrees, got {text!r}") from None


def run(args) -> int:
    lat, lon = _number(args.lat, "latitude"), _number(args.lon, "longitude")
    try:
        field = field_at(lat, lon, args.date)
    except GeomagError as error:
        raise InputError(str(error)) from None
    d = field.declination_deg
    if args.json:
        print_json({"declination_deg": round(d, 4), "inclination_deg": round(field.inclination_deg, 4),
                    "intensity_uT": round(field.intensity_uT, 4), "model": "IGRF-14"})
        return 0
    degrees, minutes = divmod(round(abs(d) * 60), 60)
    print(f"declination {d:+.2f}° ({degrees}°{minutes:02d}′ {'E' if d >= 0 else 'W'}); "
          f"dip {field.inclination_deg:+.2f}°, field {field.intensity_uT:.2f} µT (IGRF-14)")
    return 0
