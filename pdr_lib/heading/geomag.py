"""The geomagnetic field of a place and date from IGRF (thesis ch. 4.4): declination, dip, intensity.

Conventions: latitude and longitude in degrees (north and east positive), altitude in m above the
reference sphere is ignored below 1 km (0 is used); field in µT; declination in degrees **east
positive** (``true heading = magnetic heading + declination``); inclination (dip) in degrees,
positive when the field points down (northern hemisphere).

The model is IGRF-14 via ``ppigrf`` (pure Python, coefficients 1900–2030). Ch. 4.4 cites NOAA for
New York in October 2008: 13°7′ W; IGRF gives 13.15° W (13°09′) on 2008-10-15 (``tests/test_geomag.py``).

References: Alken et al., "International Geomagnetic Reference Field: the thirteenth generation",
Earth Planets Space 73, 49 (2021) and the IGRF-14 release (IAGA 2024); ppigrf by K. Laundal.
"""

from __future__ import annotations

import datetime as dt
import math
import warnings
from dataclasses import dataclass

import numpy as np

#: The model's validity (the coefficient file's span).
FIRST_DATE = dt.date(1900, 1, 1)
LAST_DATE = dt.date(2030, 1, 1)


class GeomagError(ValueError):
    """A place or date the model cannot take (the message names the field)."""


@dataclass(frozen=True)
class Field:
    """The main field at a place and date: declination and dip [deg], intensity and horizontal [µT]."""

    declination_deg: float
    inclination_deg: float
    intensity_uT: float
    horizontal_uT: float


def parse_date(text) -> dt.date:
    """``YYYY-MM-DD``, ``YYYY-MM`` (the 15th) or ``YYYY`` (1 July), or a date; checked against the model."""
    if isinstance(text, dt.datetime):
        date = text.date()
    elif isinstance(text, dt.date):
        date = text
    else:
        s = str(text).strip()
        parts = s.split("-")
        try:
            if len(parts) == 3:
                date = dt.date(int(parts[0]), int(parts[1]), int(parts[2]))
            elif len(parts) == 2:
                date = dt.date(int(parts[0]), int(parts[1]), 15)
            elif len(parts) == 1 and parts[0]:
                date = dt.date(int(parts[0]), 7, 1)
            else:
                raise ValueError
        except ValueError:
            raise GeomagError(f"date: expected YYYY-MM-DD, YYYY-MM or YYYY, got {s!r}") from None
    if not (FIRST_DATE <= date < LAST_DATE):
        raise GeomagError(f"date: {date.isoformat()} is outside the model's {FIRST_DATE.year}–"
                          f"{LAST_DATE.year - 1} span")
    return date


def check_place(lat: float, lon: float) -> tuple[float, float]:
    lat, lon = float(lat), float(lon)
    if not (math.isfinite(lat) and -90.0 <= lat <= 90.0):
        raise GeomagError(f"latitude: expected a number of degrees in [-90, 90], got {lat}")
    if abs(lat) == 90.0:  # no north or east there (IGRF: NaN at 90°, an arbitrary angle at −90°)
        raise GeomagError(f"latitude: {lat:g} is a geographic pole, where the declination is undefined "
                          "(give a latitude inside (-90, 90))")
    if not (math.isfinite(lon) and -180.0 <= lon <= 360.0):
        raise GeomagError(f"longitude: expected a number of degrees in [-180, 360], got {lon}")
    return lat, lon


def field_at(lat: float, lon: float, date) -> Field:
    """IGRF main field at sea level at (``lat``, ``lon``) [deg] on ``date``."""
    import ppigrf  # imported here: it reads its coefficient file on import

    lat, lon = check_place(lat, lon)
    when = parse_date(date)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pandas/ppigrf deprecation chatter; dates are checked above
        east, north, up = (float(np.ravel(v)[0]) for v in
                           ppigrf.igrf(lon, lat, 0.0, dt.datetime(when.year, when.month, when.day)))
    east, north, up = east / 1000.0, north / 1000.0, up / 1000.0  # nT → µT
    if not all(math.isfinite(v) for v in (east, north, up)):  # never a NaN declination downstream
        raise GeomagError(f"the model gives no field at latitude {lat:g}, longitude {lon:g} on {when}")
    horizontal = math.hypot(east, north)
    return Field(declination_deg=math.degrees(math.atan2(east, north)),
                 inclination_deg=math.degrees(math.atan2(-up, horizontal)),
                 intensity_uT=math.sqrt(horizontal ** 2 + up ** 2), horizontal_uT=horizontal)


def declination(lat: float, lon: float, date) -> float:
    """Declination [deg, east positive] at (``lat``, ``lon``) on ``date``."""
    return field_at(lat, lon, date).declination_deg


def place_of(meta: dict) -> tuple[float, float, str] | None:
    """(lat, lon, date) from a sidecar's ``place``/``date`` (or ``lat``/``lon``/``date``), if present."""
    place = meta.get("place") if isinstance(meta.get("place"), dict) else meta
    lat, lon, date = place.get("lat"), place.get("lon"), place.get("date", meta.get("date"))
    if lat is None or lon is None or date is None:
        return None
    return float(lat), float(lon), str(date)
