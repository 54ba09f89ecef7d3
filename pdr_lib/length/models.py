"""Step length (thesis ch. 5): five models behind one interface, each fitted from walks of known length.

Every model maps per-step *features* to a length [m]:

    StepFeatures: delta_a   vertical-acceleration range over the step, A_max − A_min [m/s²]
                  duration  time since the previous step [s] (frequency = 1 / duration)
                  variance  variance of the vertical acceleration over the step [(m/s²)²]
                  excursion vertical excursion of the sensor over the step [m] (acceleration
                            integrated twice, drift removed per step)

    model.lengths(features) -> array [m]        model.params() -> dict (for a profile)

The models (thesis section → class):

* 5.1 :class:`ConstantLength` — ``L = L0`` (the thesis's example 0.5 m).
* 5.2 :class:`Weinberg` — ``L = K · ΔA^¼``. K is *dimensioned*: its value depends on the unit ΔA is
  expressed in, so it travels with its unit, ``"m/s2"`` or ``"g"``: ``K_(m/s²) = K_g / g^¼``
  (g^¼ = 1.7696). It also depends on the sample rate and filter ΔA is read after (notebook 05).
* 5.3 :class:`Frequency` — ``L = a + b · f``, f = 1/duration (faster steps are longer).
* 5.5 :class:`Ladetto` — ``L = A + B · f + C · var``.
* modern reference :class:`ZijlstraHof` — the inverted pendulum: a sensor at height ``l`` on the
  trunk rising and falling by ``h`` over a step has moved ``2·sqrt(2lh − h²)``; ``L = c ·`` that.
* :class:`HeightFrequency` — ``L = H · (a + b · f)``: 5.3 scaled by the person's height H.

Uncalibrated parameters (:func:`default_model`): 5.1 and 5.2 the thesis's (0.5 m; K = 0.95 for ΔA
in g); 5.3, 5.5 and the height model, which the thesis gives no numbers for, fitted once on the
simulated users A–C at three paces (75 m, 20 Hz, seed 1; notebook 05 refits them) and, for 5.3
and 5.5, scaled by height / 1.70 m.

The default (:data:`DEFAULT_MODEL`, no calibration needed) is Zijlstra & Hof's with their published
c = 1.25 and the sensor height taken as 0.60 × the person's height (``--height``; 1.70 m when
unknown), chosen by measurement on the mobgap walks (D-5.3, D-5.6; notebook 05).

Every model is linear in its parameters, so a walk of known length is summarised by the per-walk sum
of each basis term (:meth:`StepLengthModel.walk_sums`), and fitting is least squares on those sums
(:func:`fit_model`): a walk of known distance constrains ``Σ L_i = D``; a step of known length is a
walk of one step. With fewer than three walks per parameter only the model's overall scale is
fitted (its shape kept from the uncalibrated model), so one calibration walk is enough for every
model.

Turning and stopping steps are shorter (ch. 5.4 "adapt the step length to the state"):
:func:`turn_factor` shortens a step by its heading change (the tracker applies it when it has a
heading source); the first step after a pause has no duration and takes the model's typical length.

Units: s, m, m/s²; heading changes in degrees. References: H. Weinberg, Analog Devices AN-602 (2002);
Q. Ladetto, ION GPS 2000; W. Zijlstra & A. L. Hof, Gait & Posture 18:1 (2003); Lee & Mase (2001).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from pdr_lib.conventions import STANDARD_GRAVITY

UNITS = ("m/s2", "g")
#: The constant the thesis's code uses (appendix P2) and its table's typical value (ch. 5.2).
K_CODE = 0.95
K_TABLE = 0.55
#: Height assumed when the person's is not given [m] (a mid adult height).
STANDARD_HEIGHT_M = 1.70
#: Trunk sensor (waist belt, lower back) height as a fraction of body height: read off the mobgap
#: participants' measured sensor heights (D-5.3).
SENSOR_HEIGHT_PER_HEIGHT = 0.60
#: A step with no known duration (the first after a pause) is taken at this frequency [Hz].
TYPICAL_STEP_HZ = 1.8
#: Steps slower than this (longer than 1/this s) are clipped to it when computing a frequency.
MIN_STEP_HZ = 0.5
#: ... and faster than this to it (shuffles and double detections are not 4 Hz steps).
MAX_STEP_HZ = 3.0


def _check_units(units: str) -> None:
    if units not in UNITS:
        raise ValueError(f"K units must be one of {UNITS}, got {units!r}")


def convert_K(K: float, from_units: str, to_units: str) -> float:
    """The same Weinberg constant for ΔA expressed in another unit."""
    _check_units(from_units)
    _check_units(to_units)
    if from_units == to_units:
        return float(K)
    factor = STANDARD_GRAVITY ** 0.25
    return float(K / factor) if from_units == "g" else float(K * factor)


def weinberg(delta_a, K: float = K_CODE, units: str = "g"):
    """Step length [m] from the vertical acceleration range ``delta_a`` [m/s²] of each step.

    ``units`` says which unit ``K`` belongs to; ``delta_a`` is always given in m/s².
    """
    _check_units(units)
    delta = np.maximum(np.asarray(delta_a, dtype=float), 0.0)
    if units == "g":
        delta = delta / STANDARD_GRAVITY
    return K * np.power(delta, 0.25)


def fit_weinberg_K(delta_a, distance_m: float, units: str = "g", turn_deg=None,
                   turn_half_deg: float | None = None) -> float:
    """Weinberg's K (for ΔA in ``units``) that makes a walk's steps add up to ``distance_m`` [m]:
    ``K = D / Σ ΔA_i^¼`` (each term shortened by :func:`turn_factor` of ``turn_deg`` when
    ``turn_half_deg`` is set) — the calibration of ch. 5.2/5.4, which is :func:`fit_model_from_sums`
    on a :class:`Weinberg` model and one walk. ``delta_a`` [m/s²] per step (:func:`weinberg`)."""
    delta = np.asarray(delta_a, dtype=float)
    model = Weinberg(1.0, units)
    nan = np.full(delta.shape, np.nan)
    sums = model.walk_sums(StepFeatures(delta, nan, nan, nan), turn_deg, turn_half_deg)
    return float(fit_model_from_sums(model, [sums], [float(distance_m)]).K)


def constant(n_steps: int, length_m: float = 0.5) -> np.ndarray:
    """Ch. 5.1: every step the same length (the thesis's example 0.5 m)."""
    return np.full(int(n_steps), float(length_m))


# ----------------------------------------------------------------------------------------------
# Per-step features


@dataclass(frozen=True)
class StepFeatures:
    """Per-step inputs of the models (arrays of equal length; see the module docstring for units)."""

    delta_a: np.ndarray
    duration: np.ndarray
    variance: np.ndarray
    excursion: np.ndarray

    def __len__(self) -> int:
        return len(self.delta_a)

    @property
    def frequency(self) -> np.ndarray:
        """Step frequency [Hz]; a step without a duration (NaN) is taken at :data:`TYPICAL_STEP_HZ`."""
        d = np.asarray(self.duration, dtype=float)
        f = np.where(np.isfinite(d) & (d > 0), 1.0 / np.where(d > 0, d, 1.0), TYPICAL_STEP_HZ)
        return np.clip(f, MIN_STEP_HZ, MAX_STEP_HZ)

    @classmethod
    def concat(cls, parts) -> StepFeatures:
        parts = list(parts)
        return cls(*(np.concatenate([np.asarray(getattr(p, f.name), float) for p in parts])
                     if parts else np.empty(0) for f in fields(cls)))

    def select(self, mask) -> StepFeatures:
        return StepFeatures(*(np.asarray(getattr(self, f.name))[mask] for f in fields(self)))


def step_excursion(segment, fs: float) -> float:
    """Vertical excursion [m] over one step from its vertical acceleration ``segment`` [m/s²].

    Integrate twice; after each integration remove the straight line through the ends' means (the
    step starts and ends at the same phase, so velocity and height return to where they were): what
    is left is the step's rise and fall, and its range is h.
    """
    a = np.asarray(segment, dtype=float)
    return float(step_excursions(a.reshape(1, -1), fs)[0])


def step_excursions(segments, fs: float) -> np.ndarray:
    """:func:`step_excursion` of each row of ``segments`` (k steps × n samples, all of one length).

    Row-wise numpy reductions give the same floats as the one-step form (same summation order), so a
    step's excursion does not depend on which other steps it was computed with.
    """
    a = np.asarray(segments, dtype=float)
    if a.shape[1] < 4:
        return np.zeros(len(a))
    a = a - a.mean(axis=1, keepdims=True)  # gravity and bias: over a whole step the mean is ~0
    ramp = np.arange(a.shape[1]) / (a.shape[1] - 1)
    v = np.cumsum(a, axis=1) / fs
    v = v - (v[:, :1] + (v[:, -1:] - v[:, :1]) * ramp)
    v = v - v.mean(axis=1, keepdims=True)
    z = np.cumsum(v, axis=1) / fs
    z = z - (z[:, :1] + (z[:, -1:] - z[:, :1]) * ramp)
    return z.max(axis=1) - z.min(axis=1)


def features_of_segment(segment, fs: float, duration: float) -> tuple[float, float, float, float]:
    """``(delta_a, duration, variance, excursion)`` of one step's vertical-acceleration segment."""
    a = np.asarray(segment, dtype=float)
    if a.size == 0:
        return 0.0, duration, 0.0, 0.0
    return float(np.ptp(a)), float(duration), float(a.var()), step_excursion(a, fs)


def features_of_segments(signal, begin, end, fs: float, excursion: bool = True):
    """``(delta_a, variance, excursion)`` arrays of the steps ``signal[begin[k]:end[k]]``, all at once.

    Equal to :func:`features_of_segment` step by step, bit for bit: the steps are grouped by length
    and each group is one (k, n) array reduced along its rows. ``excursion=False`` leaves it NaN.
    An empty segment gives 0 for all three.
    """
    signal = np.asarray(signal, dtype=float)
    begin = np.asarray(begin, dtype=np.int64)
    end = np.minimum(np.asarray(end, dtype=np.int64), len(signal))  # as slicing would
    size = np.maximum(end - begin, 0)
    delta_a, variance = np.zeros(len(size)), np.zeros(len(size))
    excursions = np.zeros(len(size)) if excursion else np.full(len(size), np.nan)
    for n in np.unique(size[size > 0]).tolist():
        rows = np.flatnonzero(size == n)
        block = signal[begin[rows, None] + np.arange(n)]
        delta_a[rows] = block.max(axis=1) - block.min(axis=1)
        variance[rows] = block.var(axis=1)
        if excursion:
            excursions[rows] = step_excursions(block, fs)
    return delta_a, variance, excursions


def features_from_signal(vertical, fs: float, index, max_step_s: float = 2.0) -> StepFeatures:
    """Features of steps at sample ``index`` of a vertical-acceleration signal (batch helper).

    A step runs from the previous step's sample to its own; an isolated step (the first, or one after
    a pause longer than ``max_step_s``) looks back one typical step and has no duration (NaN).
    """
    vertical = np.asarray(vertical, dtype=float)
    index = np.asarray(index, dtype=np.int64).reshape(-1)
    previous = np.concatenate(([-1], index[:-1]))
    isolated = index - previous > int(max_step_s * fs)
    if len(index):
        isolated[0] = True
    begin = np.where(isolated, np.maximum(index - int(fs / TYPICAL_STEP_HZ), 0), previous)
    duration = np.where(isolated, np.nan, (index - previous) / fs)
    delta_a, variance, excursion = features_of_segments(vertical, begin, index + 1, fs)
    return StepFeatures(delta_a, duration, variance, excursion)


def _frequency(duration: float) -> float:
    """Scalar :attr:`StepFeatures.frequency`."""
    d = float(duration)
    f = 1.0 / d if np.isfinite(d) and d > 0 else TYPICAL_STEP_HZ
    return min(max(f, MIN_STEP_HZ), MAX_STEP_HZ)


def _frequencies(duration) -> np.ndarray:
    """:func:`_frequency` of each step (the same floats)."""
    d = np.asarray(duration, dtype=float)
    f = np.where(np.isfinite(d) & (d > 0), 1.0 / np.where(d > 0, d, 1.0), TYPICAL_STEP_HZ)
    return np.minimum(np.maximum(f, MIN_STEP_HZ), MAX_STEP_HZ)


def _python_power(values, exponent: float) -> np.ndarray:
    """``x ** exponent`` with Python's float power, element by element: the scalar ``length``'s own
    rounding (numpy's vectorised power can differ from it in the last bit: it depends on the SIMD
    code numpy picks for the CPU)."""
    values = np.asarray(values, dtype=float)
    return np.fromiter((x ** exponent for x in values.tolist()), dtype=float, count=values.size)


# ----------------------------------------------------------------------------------------------
# Models


@dataclass(frozen=True)
class StepLengthModel:
    """Base: ``L = Σ_j θ_j · basis_j(features)`` (linear in the parameters θ)."""

    name = "model"
    #: The parameter names, in the order of :meth:`basis`'s columns.
    param_names = ()
    #: The features the model reads (the streaming tracker computes only these, unless asked for all).
    features_used = frozenset({"delta_a", "duration", "variance", "excursion"})

    def basis(self, f: StepFeatures) -> np.ndarray:
        """(n_steps, n_params) matrix of the terms multiplying each parameter."""
        raise NotImplementedError

    def theta(self) -> np.ndarray:
        return np.array([getattr(self, name) for name in self.param_names], dtype=float)

    def lengths(self, f: StepFeatures) -> np.ndarray:
        """Step lengths [m], never negative."""
        if len(f) == 0:
            return np.empty(0)
        return np.maximum(self.basis(f) @ self.theta(), 0.0)

    def length(self, delta_a: float, duration: float, variance: float = 0.0, excursion: float = 0.0) -> float:
        """One step's length [m] (subclasses do it without arrays)."""
        one = StepFeatures(*(np.array([v], float) for v in (delta_a, duration, variance, excursion)))
        return float(self.lengths(one)[0])

    def lengths_of(self, delta_a, duration, variance, excursion) -> np.ndarray:
        """:meth:`length` of each step, as an array (the streaming tracker's call, once per chunk).

        The models below compute it with numpy and give the same floats as :meth:`length`; a model
        that defines only :meth:`length` is called step by step."""
        columns = [np.asarray(c, dtype=float) for c in (delta_a, duration, variance, excursion)]
        return np.array([self.length(*row) for row in zip(*(c.tolist() for c in columns))], dtype=float)

    def walk_sums(self, f: StepFeatures, turn_deg=None, turn_half_deg: float | None = None) -> np.ndarray:
        """Sum over a walk's steps of each basis term: the walk's length is ``walk_sums · θ``.

        With ``turn_half_deg`` set, each step's terms are first shortened by :func:`turn_factor` of
        its heading change ``turn_deg`` [deg], as the tracker shortens the step (ch. 5.4): the sums
        every calibration fits on (:func:`fit_model_from_sums`)."""
        if not len(f):
            return np.zeros(len(self.param_names))
        basis = self.basis(f)
        if turn_half_deg is not None:
            basis = basis * turn_factor(turn_deg, turn_half_deg)[:, None]
        return basis.sum(axis=0)

    def with_theta(self, theta) -> StepLengthModel:
        return replace(self, **{n: float(v) for n, v in zip(self.param_names, theta)})

    def params(self) -> dict:
        """Everything needed to rebuild the model (:func:`model_from_params`)."""
        return {k: (round(v, 6) if isinstance(v, float) else v) for k, v in asdict(self).items()}


@dataclass(frozen=True)
class ConstantLength(StepLengthModel):
    """Ch. 5.1: ``L = length_m``."""

    length_m: float = 0.5
    name = "constant"
    param_names = ("length_m",)
    features_used = frozenset()

    def length(self, delta_a, duration, variance=0.0, excursion=0.0) -> float:
        return max(self.length_m, 0.0)

    def lengths_of(self, delta_a, duration, variance, excursion) -> np.ndarray:
        return np.full(len(delta_a), max(self.length_m, 0.0))

    def basis(self, f):
        return np.ones((len(f), 1))


@dataclass(frozen=True)
class Weinberg(StepLengthModel):
    """Ch. 5.2: ``L = K · ΔA^¼`` with ΔA in ``units`` (the code's K = 0.95 is for g, D-5.1)."""

    K: float = K_CODE
    units: str = "g"
    name = "weinberg"
    param_names = ("K",)
    features_used = frozenset({"delta_a"})

    def __post_init__(self):
        _check_units(self.units)

    def length(self, delta_a, duration, variance=0.0, excursion=0.0) -> float:
        delta = max(float(delta_a), 0.0) / (STANDARD_GRAVITY if self.units == "g" else 1.0)
        return max(self.K * delta ** 0.25, 0.0)

    def lengths_of(self, delta_a, duration, variance, excursion) -> np.ndarray:
        unit = STANDARD_GRAVITY if self.units == "g" else 1.0
        delta = np.maximum(np.asarray(delta_a, dtype=float), 0.0) / unit
        return np.maximum(self.K * _python_power(delta, 0.25), 0.0)

    def basis(self, f):
        return weinberg(f.delta_a, 1.0, self.units).reshape(-1, 1)


@dataclass(frozen=True)
class Frequency(StepLengthModel):
    """Ch. 5.3: ``L = a + b · f`` [m], f = step frequency [Hz]."""

    a: float = -0.216
    b: float = 0.437
    name = "frequency"
    param_names = ("a", "b")
    features_used = frozenset({"duration"})

    def length(self, delta_a, duration, variance=0.0, excursion=0.0) -> float:
        return max(self.a + self.b * _frequency(duration), 0.0)

    def lengths_of(self, delta_a, duration, variance, excursion) -> np.ndarray:
        return np.maximum(self.a + self.b * _frequencies(duration), 0.0)

    def basis(self, f):
        return np.column_stack((np.ones(len(f)), f.frequency))


@dataclass(frozen=True)
class Ladetto(StepLengthModel):
    """Ch. 5.5: ``L = A + B · f + C · var`` (f in Hz, var in (m/s²)²)."""

    A: float = 0.145
    B: float = 0.205
    C: float = 0.0157
    name = "ladetto"
    param_names = ("A", "B", "C")
    features_used = frozenset({"duration", "variance"})

    def length(self, delta_a, duration, variance=0.0, excursion=0.0) -> float:
        return max(self.A + self.B * _frequency(duration) + self.C * variance, 0.0)

    def lengths_of(self, delta_a, duration, variance, excursion) -> np.ndarray:
        variance = np.asarray(variance, dtype=float)
        return np.maximum(self.A + self.B * _frequencies(duration) + self.C * variance, 0.0)

    def basis(self, f):
        return np.column_stack((np.ones(len(f)), f.frequency, f.variance))


@dataclass(frozen=True)
class ZijlstraHof(StepLengthModel):
    """Inverted pendulum: ``L = c · 2·sqrt(2lh − h²)``, l the sensor height [m], h the excursion [m]."""

    c: float = 1.25
    sensor_height_m: float = SENSOR_HEIGHT_PER_HEIGHT * STANDARD_HEIGHT_M
    name = "zijlstra-hof"
    param_names = ("c",)
    features_used = frozenset({"excursion"})

    def length(self, delta_a, duration, variance=0.0, excursion=0.0) -> float:
        h = min(max(float(excursion), 0.0), self.sensor_height_m)
        return max(self.c * 2.0 * (2.0 * self.sensor_height_m * h - h * h) ** 0.5, 0.0)

    def lengths_of(self, delta_a, duration, variance, excursion) -> np.ndarray:
        h = np.minimum(np.maximum(np.asarray(excursion, dtype=float), 0.0), self.sensor_height_m)
        return np.maximum(self.c * 2.0 * _python_power(2.0 * self.sensor_height_m * h - h * h, 0.5), 0.0)

    def basis(self, f):
        h = np.clip(np.asarray(f.excursion, float), 0.0, self.sensor_height_m)
        return (2.0 * np.sqrt(2.0 * self.sensor_height_m * h - h * h)).reshape(-1, 1)


@dataclass(frozen=True)
class HeightFrequency(StepLengthModel):
    """``L = H · (a + b · f)``, H the person's height [m], f [Hz]: ch. 5.3 scaled by stature.

    Step length scales with stature and rises with cadence; the uncalibrated ``a`` and ``b`` are
    fitted on the simulated users A–C at three paces (see the module docstring).
    """

    a: float = -0.127
    b: float = 0.257
    height_m: float = STANDARD_HEIGHT_M
    name = "height-frequency"
    param_names = ("a", "b")
    features_used = frozenset({"duration"})

    def length(self, delta_a, duration, variance=0.0, excursion=0.0) -> float:
        return max(self.height_m * (self.a + self.b * _frequency(duration)), 0.0)

    def lengths_of(self, delta_a, duration, variance, excursion) -> np.ndarray:
        return np.maximum(self.height_m * (self.a + self.b * _frequencies(duration)), 0.0)

    def basis(self, f):
        return self.height_m * np.column_stack((np.ones(len(f)), f.frequency))


#: Name → model class (the ``--model`` choices), thesis order then the references.
MODELS: dict[str, type[StepLengthModel]] = {
    "constant": ConstantLength, "weinberg": Weinberg, "frequency": Frequency, "ladetto": Ladetto,
    "zijlstra-hof": ZijlstraHof, "height-frequency": HeightFrequency,
}
#: The thesis section of each model.
SECTIONS = {"constant": "5.1", "weinberg": "5.2", "frequency": "5.3", "ladetto": "5.5",
            "zijlstra-hof": "ref.", "height-frequency": "5.3 × height"}
DEFAULT_MODEL = "zijlstra-hof"


def default_model(name: str = DEFAULT_MODEL, height_m: float | None = None) -> StepLengthModel:
    """The uncalibrated model ``name`` for a person of ``height_m`` (standard height when None)."""
    if name not in MODELS:
        raise ValueError(f"unknown step-length model {name!r}: use one of {', '.join(MODELS)}")
    height = STANDARD_HEIGHT_M if height_m is None else float(height_m)
    if not (np.isfinite(height) and 0.5 < height < 2.6):
        raise ValueError(f"height must be in metres, between 0.5 and 2.6, got {height_m}")
    model = MODELS[name]()
    if isinstance(model, HeightFrequency):
        return replace(model, height_m=height)
    if isinstance(model, ZijlstraHof):
        return replace(model, sensor_height_m=SENSOR_HEIGHT_PER_HEIGHT * height)
    if isinstance(model, (Frequency, Ladetto)):  # step length ∝ stature, from the standard person
        return model.with_theta(model.theta() * height / STANDARD_HEIGHT_M)
    return model  # 5.1 and 5.2 uncalibrated are the thesis's own constants (0.5 m, K 0.95 for g)


def model_from_params(name: str, params: dict) -> StepLengthModel:
    """Rebuild a model from :meth:`StepLengthModel.params` (raises ValueError on a bad field)."""
    if name not in MODELS:
        raise ValueError(f"unknown step-length model {name!r}: use one of {', '.join(MODELS)}")
    cls = MODELS[name]
    known = {f.name for f in fields(cls)}
    unknown = set(params) - known
    if unknown:
        raise ValueError(f"model {name!r} has no parameter {sorted(unknown)[0]!r}")
    from pdr_lib.io.validate import MAX_TYPICAL_STEP_M, PARAMETER_RANGES, ValidationError, check_parameter

    for key, value in params.items():
        if key != "units" and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                                   and np.isfinite(value)):
            raise ValueError(f"parameter {key!r} of model {name!r} must be a finite number, got {value!r}")
        if key in PARAMETER_RANGES:  # the same range as the option (--K, --height)
            try:
                check_parameter(key, value)
            except ValidationError as error:
                raise ValueError(f"parameter {key!r} of model {name!r} {error}") from None
    if "units" in params and params["units"] not in UNITS:
        raise ValueError(f"parameter 'units' of model {name!r} must be one of {', '.join(UNITS)}, "
                         f"got {params['units']!r}")
    model = cls(**params)
    with np.errstate(all="ignore"):  # a huge coefficient overflows: refused below, not warned about
        typical = model.basis(_TYPICAL) @ model.theta()
    if not (np.all(np.isfinite(typical)) and np.all(typical > 0) and np.all(typical <= MAX_TYPICAL_STEP_M)):
        shown = ", ".join(f"{v:.3g}" for v in typical)
        raise ValueError(f"model {name!r} with these parameters gives typical walking steps of {shown} m:"
                         f" a step must be longer than 0 and at most {MAX_TYPICAL_STEP_M:g} m")
    return model


def fit_model(model: StepLengthModel, walks) -> StepLengthModel:
    """``model`` with its parameters fitted to walks of known length.

    ``walks``: iterable of ``(StepFeatures, distance_m)``. Least squares on the walks' lengths. With
    fewer than three walks per parameter (or walks too alike to separate the parameters, or a fit
    giving negative lengths for typical steps) only the overall scale of ``model`` is fitted,
    keeping the ratios of its current parameters.
    """
    walks = list(walks)
    sums = np.array([model.walk_sums(f) for f, _ in walks]).reshape(len(walks), -1)
    return fit_model_from_sums(model, sums, np.array([d for _, d in walks], float))


def fit_model_from_sums(model: StepLengthModel, sums, distances) -> StepLengthModel:
    """:func:`fit_model` on per-walk basis sums (``walk_sums``) — what a profile stores per walk."""
    sums = np.atleast_2d(np.asarray(sums, float))
    distances = np.asarray(distances, float)
    if len(distances) == 0 or not np.all(np.isfinite(sums)):
        raise ValueError("no walks to fit the step length on")
    n_params = sums.shape[1]
    if len(distances) >= 3 * n_params and n_params > 1 and np.linalg.cond(sums) < 1e6:
        theta, *_ = np.linalg.lstsq(sums, distances, rcond=None)
        fitted = model.with_theta(theta)
        if np.all(fitted.basis(_TYPICAL) @ theta > 0):
            return fitted
    prior = sums @ model.theta()  # each walk's length under the current model
    if np.dot(prior, prior) <= 0:
        raise ValueError("the walks give no step length to scale (no steps, or all of zero size)")
    scale = float(np.dot(prior, distances) / np.dot(prior, prior))
    return model.with_theta(model.theta() * scale)


#: Typical steps (1.2–2.4 Hz, 1–10 m/s², 1–6 cm) a fitted model must give positive lengths for.
_TYPICAL = StepFeatures(np.array([1.0, 10.0]), np.array([1 / 1.2, 1 / 2.4]), np.array([0.2, 5.0]),
                        np.array([0.01, 0.06]))


#: Heading change over one step [deg] that halves its length: fitted on the mobgap reference
#: strides (``notebooks/evidence/05_step_length_models.ipynb`` §5,
#: :func:`pdr_lib.studies.step_length.fit_turn_half_deg`; the fit: D-5.4).
TURN_HALF_DEG = 31.0


def turn_factor(heading_change_deg, half_deg: float = TURN_HALF_DEG) -> np.ndarray:
    """Length factor of a step whose heading changes by ``heading_change_deg``: ``1 / (1 + |Δh|/half)``."""
    change = np.abs(np.asarray(heading_change_deg, dtype=float))
    return 1.0 / (1.0 + np.where(np.isfinite(change), change, 0.0) / float(half_deg))
