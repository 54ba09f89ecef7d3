"""Checkpoint files: where a walker passed known points, and when (thesis ch. 6.3, for your own walk).

A whole walk is scored at checkpoints — points of the floor whose coordinates you know (measured on
a plan, or tape-measured) and the times you passed them. The format is described for students in
``docs/checkpoints.md``; in short, one of:

* a CSV with a header ``name,x,y,t`` (``name`` optional; one row per passing, in time order);
* a JSON list ``[{"name": "door", "x": 0, "y": 0, "t": 0.0}, …]``, or an object with that list
  under ``"checkpoints"``;
* a *route* (the same, without ``t``: each named point once) plus *taps* — the times you tapped
  as you passed the points, in route order, or as ``name,t`` rows when you revisit points: given
  as ``--taps FILE`` (a CSV/text file, one ``t`` or ``name,t`` per line, or a JSON list), or inside
  a JSON route file as ``{"route": [...], "taps": [...]}``.

Units: t in s on the recording's clock, x and y in m, map frame x east, y north (any fixed floor
frame works when the heading offset to it is given). Every problem raises :class:`CheckpointError`
with one line naming the file, the line (CSV, 1 = header) or entry (JSON, from 1) and the field.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

from pdr_lib.io.files import UnreadableFile, read_limited
from pdr_lib.io.json_files import located, parse_json
from pdr_lib.io.validate import (
    MAX_COORDINATE_M,
    ValidationError,
    check_passings,
    check_places,
    parses_as_number,
)


class CheckpointError(ValueError):
    """A checkpoint, route or taps file that cannot be used; the message names file, line and field."""


def _number(value, where: str, key: str) -> float:
    if isinstance(value, bool):
        raise CheckpointError(f"{where}: field '{key}' must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise CheckpointError(f"{where}: field '{key}' must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise CheckpointError(f"{where}: field '{key}' must be finite, got {value!r}")
    return number


def _read_text(path: Path, what: str = "checkpoints file") -> str:
    try:
        return read_limited(path, what=what).decode("utf-8-sig")
    except UnreadableFile as error:
        raise CheckpointError(str(error)) from None
    except FileNotFoundError:
        raise CheckpointError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise CheckpointError(f"{path}: is a directory, not a file") from None
    except UnicodeDecodeError:
        raise CheckpointError(f"{path}: not a UTF-8 text file") from None


def _load_json(path: Path, text: str):
    try:
        return parse_json(text)
    except ValidationError as error:
        raise CheckpointError(located(path, error)) from None


def _points_from_rows(rows, path: Path, need_t: bool, first_line: int | None) -> list[dict]:
    """Validate rows (dicts) into points ``{name, x, y[, t]}``; ``first_line`` None means JSON entries."""
    points = []
    for i, row in enumerate(rows):
        where = f"{path}: line {first_line + i}" if first_line is not None else f"{path}: entry {i + 1}"
        if not isinstance(row, dict):
            raise CheckpointError(f"{where}: expected an object with x, y{', t' if need_t else ''},"
                                  f" got {row!r}")
        point = {"name": str(row.get("name") or f"P{i + 1}").strip()}
        for key in ("x", "y") + (("t",) if need_t else ()):
            if row.get(key) in (None, ""):
                raise CheckpointError(f"{where}: field '{key}' is missing")
            point[key] = _number(row[key], where, key)
            if key != "t" and abs(point[key]) > MAX_COORDINATE_M:
                raise CheckpointError(f"{where}: field '{key}' must be a coordinate within "
                                      f"±{MAX_COORDINATE_M:g} m, got {row[key]!r}")
        points.append(point)
    return points


def _csv_rows(path: Path, text: str) -> tuple[list[dict], list[str]]:
    reader = csv.DictReader(io.StringIO(text))
    header = [h.strip() for h in (reader.fieldnames or [])]
    reader.fieldnames = header
    rows = [row for row in reader if any((v or "").strip() for k, v in row.items() if k is not None)]
    return rows, header


def _check_order(points: list[dict], path: Path, unit: str, first: int = 1) -> None:
    for i in range(1, len(points)):
        if points[i]["t"] < points[i - 1]["t"]:
            raise CheckpointError(f"{path}: {unit} {i + first}: field 't' = {points[i]['t']} is before the"
                                  f" previous one ({points[i - 1]['t']}): passings must be in time order")
        if points[i]["t"] == points[i - 1]["t"]:  # two places at once
            raise CheckpointError(f"{path}: {unit} {i + first}: field 't' = {points[i]['t']} is the previous"
                                  " one's time: passings must be in time order, each at its own time")


def read_taps(path, route: list[dict]) -> list[dict]:
    """Passings from a taps file and a route: times in route order, or ``name,t`` rows."""
    path = Path(path)
    text = _read_text(path, "taps file")
    if path.suffix.lower() == ".json":
        data = _load_json(path, text)
        if not isinstance(data, list):
            raise CheckpointError(f"{path}: expected a JSON list of times or of {{\"name\", \"t\"}}")
        entries = [(f"{path}: entry {i + 1}", item) for i, item in enumerate(data)]
    else:
        lines = [(n, line.strip()) for n, line in enumerate(text.splitlines(), start=1) if line.strip()]
        if lines and not parses_as_number(lines[0][1].split(",")[-1]):
            lines = lines[1:]  # a header such as "t" or "name,t"
        entries = []
        for n, line in lines:
            cells = [c.strip() for c in line.split(",")]
            item = {"t": cells[0]} if len(cells) == 1 else {"name": cells[0], "t": cells[1]}
            entries.append((f"{path}: line {n}", item))
    return combine_route_and_taps(route, entries, path)


def combine_route_and_taps(route: list[dict], entries, path) -> list[dict]:
    """Passings ``{name, x, y, t}`` from a route and tap entries ``(where, t | {name?, t})``."""
    by_name = {p["name"]: p for p in route}
    if len(by_name) != len(route):
        raise CheckpointError(f"{path}: the route names a point twice: names must be unique")
    points = []
    for k, (where, item) in enumerate(entries):
        if not isinstance(item, dict):
            item = {"t": item}
        t = _number(item.get("t"), where, "t")
        name = item.get("name")
        if name is None or str(name).strip() == "":
            if k >= len(route):
                raise CheckpointError(f"{where}: tap {k + 1} but the route has {len(route)} points:"
                                      " name the point of each tap (name,t) when you revisit points")
            point = route[k]
        else:
            point = by_name.get(str(name).strip())
            if point is None:
                raise CheckpointError(f"{where}: field 'name' = {name!r} is not a point of the route"
                                      f" ({', '.join(by_name)})")
        points.append({"name": point["name"], "x": point["x"], "y": point["y"], "t": t})
    _check_order(points, Path(str(path)), "tap")
    return points


def read_checkpoints(path, taps=None) -> list[dict]:
    """Checkpoints ``[{name, x, y, t}, …]`` in time order from a file (and a taps file for a route)."""
    path = Path(path)
    text = _read_text(path)
    if path.suffix.lower() == ".json":
        data = _load_json(path, text)
        inline_taps = None
        if isinstance(data, dict):
            if "route" in data:
                inline_taps = data.get("taps")
                data = data["route"]
            elif "checkpoints" in data:
                data = data["checkpoints"]
            else:
                raise CheckpointError(f"{path}: expected a list of checkpoints, or an object with"
                                      " 'checkpoints' or 'route' (and 'taps')")
        if not isinstance(data, list):
            raise CheckpointError(f"{path}: expected a JSON list of {{\"name\", \"x\", \"y\", \"t\"}}")
        timed = inline_taps is None and taps is None and all(isinstance(r, dict) and "t" in r for r in data)
        points = _points_from_rows(data, path, need_t=timed, first_line=None)
        if not timed and inline_taps is not None:
            if not isinstance(inline_taps, list):
                raise CheckpointError(f"{path}: field 'taps' must be a list of times or of"
                                      " {\"name\", \"t\"} objects")
            points = combine_route_and_taps(
                points, [(f"{path}: taps entry {i + 1}", item) for i, item in enumerate(inline_taps)], path)
    else:
        rows, header = _csv_rows(path, text)
        for key in ("x", "y"):
            if key not in header:
                raise CheckpointError(f"{path}: line 1: no column '{key}' (header must have x,y and t,"
                                      " or x,y for a route with --taps)")
        timed = "t" in header and taps is None
        points = _points_from_rows(rows, path, need_t=timed, first_line=2)
    if not timed:
        if taps is None and not all("t" in p for p in points):
            raise CheckpointError(f"{path}: a route without times: give the passing times with --taps FILE"
                                  " (or a 't' column)")
        if taps is not None:
            points = read_taps(taps, points)
    else:
        csv_file = path.suffix.lower() != ".json"
        _check_order(points, path, "line" if csv_file else "entry", first=2 if csv_file else 1)
    if len(points) < 2:
        raise CheckpointError(f"{path}: {len(points)} checkpoint(s): need at least 2"
                              " (a start and one to score)")
    try:
        check_places(points, "x, y")
    except ValidationError as error:
        raise CheckpointError(f"{path}: fields 'x', 'y': {error}") from None
    return points


def check_within(points: list[dict], t_start: float, t_end: float, where: str, slack_s: float = 1.0) -> None:
    """Every passing within the recording (± ``slack_s``) and in time order,
    each at its own time — the check the sidecar's ``truth.checkpoints`` get at reading
    (:func:`pdr_lib.io.validate.check_passings`); else it cannot be scored."""
    try:
        check_passings([p["t"] for p in points], t_start, t_end, "checkpoints", slack_s=slack_s)
    except ValidationError as error:
        point = points[error.line - 1]
        raise CheckpointError(f"{where}: checkpoint {error.line} ({point['name']}): field 't' ="
                              f" {point['t']} s {error.reason}") from None


def from_sidecar(truth: dict) -> list[dict]:
    """The recording sidecar's ``truth.checkpoints`` in the same form (names P1, P2, … when absent)."""
    return [{"name": str(c.get("name") or f"P{i + 1}"), "x": float(c["x"]), "y": float(c["y"]),
             "t": float(c["t"])} for i, c in enumerate(truth.get("checkpoints", []))]
