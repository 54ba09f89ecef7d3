"""The data sets of the defaults table (:mod:`pdr_lib.studies.defaults`): every recording with the truth
it is scored against, each run as a file without a stated placement would be (D-0.8).

:func:`load_sets` builds them: ``data/`` (mobgap, oxford, gaitmap, ms-indoor), the simulator's thesis
walks, the Sensor Logger exports in ``app-exports/`` of :data:`pdr_lib.paths.SHARED_DATA` (no
licence: read in place, never copied; skipped with a line when absent) and the simulated stress sets
of the steps (:data:`STEP_STRESS`); more sets are added through :data:`EXTRA_SETS`. Units: s, m.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from pdr_lib.io.recording import Recording, ensure_uniform, read_recording
from pdr_lib.paths import DATA, SHARED_DATA

#: The shared folder of app exports (no licence: read in place, never copied into the project).
APP_EXPORTS = SHARED_DATA / "app-exports"


@dataclass
class Case:
    """One recording of a set and the truth it carries.

    ``true_steps``: the step count to score against (None: the recording's reference scope is used
    through :func:`pdr_lib.evaluation.accuracy.steps_accuracy`, or there is no count truth when it has none);
    ``distance``: ``(windows [(t0, t1), …], true metres)`` or None; ``checkpoints``: surveyed points
    for the heading, or None."""

    name: str
    recording: Recording
    true_steps: int | None = None
    distance: tuple | None = None
    checkpoints: list | None = None
    height_m: float | None = None

    def count_error_pct(self, times) -> float | None:
        times = np.asarray(times, float)
        if self.true_steps is not None:
            return 100.0 * (len(times) / self.true_steps - 1.0)
        if not self.recording.truth.get("step_times"):
            return None
        from pdr_lib.evaluation.accuracy import steps_accuracy

        return float(steps_accuracy(times, self.recording)["count_error_pct"])

    def distance_error_pct(self, t, lengths) -> float | None:
        if self.distance is None:
            return None
        windows, true_m = self.distance
        t = np.asarray(t, float)
        inside = np.zeros(len(t), bool)
        for t0, t1 in windows:
            inside |= (t > t0) & (t <= t1)
        return 100.0 * (float(np.sum(np.asarray(lengths, float)[inside])) / true_m - 1.0)


@dataclass
class StudySet:
    """A data set: its cases, the placement group its recordings belong to (for the step rows), and
    whether it is simulated (the simulator and its stress sets count as one source in a mean)."""

    name: str
    cases: list[Case] = field(default_factory=list)
    note: str = ""
    group: str = "waist"
    simulated: bool = False
    #: Its checkpoints are in a floor map's axes, not east/north (the position row turns each walk
    #: by the map's rotation from the set's other walks).
    map_frame: bool = False


def without_placement(recording: Recording) -> Recording:
    """The recording as a file without a stated placement (the sidecar's other fields kept)."""
    meta = {k: v for k, v in recording.meta.items() if k != "placement"}
    return replace(ensure_uniform(recording), meta=meta)


def _route_m(checkpoints) -> float:
    legs = zip(checkpoints[:-1], checkpoints[1:], strict=True)
    return float(sum(np.hypot(b["x"] - a["x"], b["y"] - a["y"]) for a, b in legs))


#: The placement group of each real set (the sidecars' placements, which the runs do not read).
SET_GROUPS = {"mobgap": "waist", "oxford": "phones", "gaitmap": "feet", "ms-indoor": "phones",
              "app-exports": "phones"}


def _data_set(name: str, folder: Path) -> StudySet:
    out = StudySet(name, group=SET_GROUPS[name])
    for path in sorted(folder.glob("*.csv")):
        rec = without_placement(read_recording(path))
        truth = rec.truth
        distance = checkpoints = None
        if "walking_bouts" in truth:
            distance = ([(b["start"], b["end"]) for b in truth["walking_bouts"]],
                        float(sum(b["length_m"] for b in truth["walking_bouts"])))
        if truth.get("checkpoints"):
            checkpoints = truth["checkpoints"]
            distance = ([(checkpoints[0]["t"], checkpoints[-1]["t"])], _route_m(checkpoints))
        from pdr_lib.track.defaults import height_of

        out.cases.append(Case(rec.name, rec, None, distance, checkpoints, height_of(rec.meta)[0]))
    return out


def simulated_case(name: str, route="thesis", user="B", pace="normal", rate_hz=20.0, seed=11) -> Case:
    from pdr_lib.simulate import simulate_walk
    from pdr_lib.track.defaults import height_of

    rec = without_placement(simulate_walk(route, user, pace, rate_hz, seed).recording)
    truth = rec.truth
    checkpoints = truth.get("checkpoints")
    return Case(name, rec, len(truth["step_times"]), ([(-np.inf, np.inf)], float(truth["distance_m"])),
                checkpoints, height_of(rec.meta)[0])


#: Seeds of the walks that end within seconds of a turn: a short walk has few steps, so one step is
#: 3 % of it and two seeds would be two steps of evidence.
TURN_SEEDS = (11, 12, 13, 14, 15, 16)
#: Simulated step stress sets: name → the simulator's arguments (each walked with seeds 11–12, or
#: the ``seeds`` given).
STEP_STRESS = {
    "stress: slow walker (A, slow)": {"user": "A", "pace": "slow", "rate_hz": 100.0},
    "stress: fast cadence (C, fast)": {"user": "C", "pace": "fast", "rate_hz": 100.0},
    "stress: 50 Hz": {"rate_hz": 50.0},
    "stress: 100 Hz": {"rate_hz": 100.0},
    "stress: 10 m, U-turn, 10 m": {"route": [(0.0, 0.0), (0.0, 10.0), (0.3, 10.0), (0.3, 0.0)],
                                   "rate_hz": 100.0, "seeds": TURN_SEEDS},
    "stress: 25 m, U-turn, 25 m at 50 Hz": {"route": [(0.0, 0.0), (0.0, 25.0), (0.3, 25.0), (0.3, 0.0)],
                                            "rate_hz": 50.0, "seeds": TURN_SEEDS},
}


def app_export_set(folder: Path = APP_EXPORTS, log=None) -> StudySet:
    """The Sensor Logger exports read in place (``inhand-<N>-steps-*.zip``: N true steps, whole file)."""
    from pdr_lib.io.importers import import_path

    out = StudySet("app-exports", group="phones")
    if not folder.is_dir():
        out.note = f"skipped: {folder} is absent"
        return out
    for path in sorted(folder.glob("*.zip")):
        match = re.search(r"-(\d+)-steps", path.name)
        if not match:
            continue
        try:
            rec = without_placement(import_path(path))
        except Exception as error:  # an export the importers refuse is reported, not fatal
            message = f"{path.name} skipped ({type(error).__name__}: {str(error).splitlines()[0][:120]})"
            out.note = "; ".join(filter(None, [out.note, message]))
            continue
        out.cases.append(Case(path.stem, rec, int(match.group(1))))
    return out


#: More sets, each built by a function ``(seeds, small) -> StudySet`` (e.g. heading stress sets):
#: registered here, they are columns of the next run's table.
EXTRA_SETS: list = []


def load_sets(data: Path = DATA, exports: Path = APP_EXPORTS, simulated_seeds=(11, 12),
              stress: dict | None = None, small: bool = False) -> list[StudySet]:
    """Every set the table runs on. ``small``: two recordings a set and one seed (for tests)."""
    sets = [_data_set(name, data / name) for name in ("mobgap", "oxford", "gaitmap", "ms-indoor")
            if (data / name).is_dir()]
    seeds = simulated_seeds[:1] if small else simulated_seeds
    sets.append(StudySet("simulator", [simulated_case(f"thesis route, seed {s}", seed=s) for s in seeds],
                         simulated=True))
    sets.append(app_export_set(exports))
    for name, options in (STEP_STRESS if stress is None else stress).items():
        options = dict(options)
        own = tuple(options.pop("seeds", simulated_seeds))
        own = own[:1] if small else own
        sets.append(StudySet(name, [simulated_case(f"seed {s}", seed=s, **options) for s in own],
                             simulated=True))
    sets.extend(build(seeds, small) for build in EXTRA_SETS)
    if small:
        for s in sets:
            s.cases = s.cases[:2]
    return sets
