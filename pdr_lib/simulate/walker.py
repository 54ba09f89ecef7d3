"""The walker: a physical gait model of the body's motion at a waist-worn sensor.

Nothing here uses a step-length estimator. The vertical motion comes from the inverted pendulum
(Zijlstra & Hof 1997, *Gait Posture* 6:249; 2003, *Gait Posture* 18:1): during single support the
centre of mass (CoM) vaults over the stance foot on an arc of radius ``leg_m``; between two arcs
its vertical velocity is redirected upward in a step-to-step transition (push-off and collision,
Kuo, Donelan & Ruina 2005) centred on double support. So the vertical motion is set by step
length and leg length — the arc over a foot drops by ``l − sqrt(l² − (s/2)²)``; the transition
makes the real excursion smaller, which is why Zijlstra & Hof's step estimate ``2·sqrt(2lh − h²)``
needs their correction factor ≈ 1.25 — and the vertical acceleration by the speed and the
transition's duration: only approximately Weinberg's fourth root.

Other parts of the model, each a parameter of :class:`Walker`:

* paces by dynamic similarity (Alexander 1984, *Int J Robotics Res* 3(2):49): speed from a Froude
  number ``v²/(g l)`` per pace, stride length ``2.3 l Fr^0.3``;
* forward speed highest at double support and lowest at mid-stance (the pendulum's exchange of
  kinetic and potential energy), via the CoM speed at heel strike ``(1 + speed_swing)`` × mean;
* heel-strike transients: a damped oscillation at each initial contact; broadband trunk vibration;
* lateral sway of the CoM at stride frequency toward the stance foot, and the pelvis's rotation
  (yaw), obliquity (roll) and tilt (pitch) (amplitudes after Perry & Burnfield, *Gait Analysis*,
  2nd ed. 2010);
* step-to-step variability (lengths and durations, correlated: the thesis's ch. 5.5 reports a
  length–frequency correlation above 0.6) and a left/right length asymmetry (~5 cm, ch. 5.5);
* starting from and stopping to standing still (shorter first and last steps; the last foot lands
  with the CoM still moving and its collision brakes it to rest, D-S.10), and turns spread
  over several steps, the trunk turning ahead of the path, with shorter, slower steps at corners.

Units: m, s, m/s², degrees for angles. Map frame x east, y north; heading cw from north; the
sensor frame is FLU (:mod:`pdr_lib.conventions`). Randomness only from the caller's Generator.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from pdr_lib.conventions import STANDARD_GRAVITY
from pdr_lib.simulate.route import Polyline

#: Froude number v²/(g·leg) per pace: ~0.15 is comfortable walking for adults (Alexander 1984 gives
#: walking up to Fr ≈ 0.5; the three values here make 0.9 / 1.25 / 1.6 m/s for a 1.06 m leg).
PACE_FROUDE = {"slow": 0.08, "normal": 0.15, "fast": 0.25}
#: Double support as a fraction of a step's duration (each of the two per stride ~10 % of the gait
#: cycle at comfortable speed, longer when slow; Perry & Burnfield 2010, ch. 1).
DOUBLE_SUPPORT = {"slow": 0.26, "normal": 0.20, "fast": 0.16}
#: Greater-trochanter height / stature (Winter, *Biomechanics and Motor Control of Human
#: Movement*, 4th ed. 2009, table 4.1: 0.530).
LEG_PER_HEIGHT = 0.530


def smoothstep(x):
    """Quintic 0 → 1 on [0, 1] with zero first and second derivatives at both ends (C2 blends)."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (10.0 + x * (-15.0 + 6.0 * x))


def nominal_pace(leg_m: float, pace: str) -> tuple[float, float]:
    """(step length [m], cadence [steps/s]) of ``pace`` by Alexander's dynamic similarity."""
    if pace not in PACE_FROUDE:
        raise ValueError(f"unknown pace {pace!r}: use one of {', '.join(PACE_FROUDE)}")
    froude = PACE_FROUDE[pace]
    speed = np.sqrt(froude * STANDARD_GRAVITY * leg_m)
    step = 2.3 * leg_m * froude**0.3 / 2.0
    return float(step), float(speed / step)


@dataclass(frozen=True)
class Walker:
    """One person's gait parameters (lengths m, times s, angles deg)."""

    name: str
    leg_m: float
    height_m: float | None = None
    #: Override of :func:`nominal_pace`: {pace: (step length m, cadence steps/s)}.
    paces: dict = field(default_factory=dict)
    #: Left steps are this much longer than right ones (ch. 5.5: ~5 cm).
    asymmetry_m: float = 0.05
    #: Coefficients of variation, step to step (healthy adults 2–4 %: Hausdorff 2005, *J NeuroEng
    #: Rehabil* 2:19); and the correlation of length with cadence (ch. 5.5: > 0.6).
    length_cv: float = 0.03
    duration_cv: float = 0.025
    length_cadence_corr: float = 0.6
    #: Scale of the pendulum arc's horizontal argument: 1 is the plain compass-gait pendulum. Zijlstra &
    #: Hof's correction (real step / pendulum step ≈ 1.25) is not put in: it emerges from the
    #: transition (the simulated walk read back their way: D-S.4, evidence notebook 07 §2).
    pendulum_c: float = 1.0
    #: Duration of the step-to-step transition between pendulum arcs, as a fraction of a step:
    #: fitted so that the per-step peak-to-peak vertical acceleration matches the median of the
    #: straight mobgap walks (evidence notebook 07 §3); physically push-off plus double support.
    transition: float = 0.6
    #: Step-to-step spread of that duration (coefficient of variation).
    transition_cv: float = 0.15
    #: Stopping (D-S.10): the CoM moves this fraction of the last step's length after its heel
    #: strike, at half the speed it had before it (an assumption; with it the last step's collision
    #: peak is like that of mobgap's last steps, D-S.10).
    settle: float = 0.15
    #: The last step's length, the stop included, as a fraction of the nominal step.
    last_step: float = 0.85
    #: Broadband trunk and soft-tissue vibration while walking, 3–15 Hz, RMS [m/s²] (forward, left,
    #: up): sized on the healthy straight mobgap walks (evidence notebook 07 §3) — the vertical on its
    #: 6–12 Hz band, the horizontal axes on their power above 2.5 Hz.
    wobble_ms2: tuple = (0.6, 0.7, 0.6)
    #: CoM speed at heel strike relative to the step's mean speed, minus one.
    speed_swing: float = 0.12
    #: Heel-strike transient: vertical amplitude at 1.25 m/s [m/s²] (∝ speed²), frequency, decay.
    heel_strike_ms2: float = 1.0
    heel_strike_hz: float = 14.0
    heel_strike_tau_s: float = 0.025
    #: Pelvis and CoM oscillation amplitudes (Perry & Burnfield 2010: pelvic rotation ±4°,
    #: obliquity ±4°, tilt ±1–2°; lateral CoM excursion 4–7 cm in all, Orendurff et al. 2004,
    #: *J Rehabil Res Dev* 41:829 — ±3 cm here, checked on mobgap's lateral RMS, evidence notebook 07 §3).
    sway_m: float = 0.03
    pelvis_yaw_deg: float = 4.0
    pelvis_roll_deg: float = 4.0
    pelvis_pitch_deg: float = 1.5
    #: The swing side's pelvic drop peaks in loading response, this fraction of a step before the
    #: CoM's sideways extreme at mid-stance (Perry & Burnfield 2010).
    pelvis_roll_lead: float = 0.3
    #: A 90° turn takes this many steps; the trunk starts turning this fraction of it early.
    turn_steps: float = 3.0
    turn_lead: float = 0.25
    #: At a 90° corner the nearby steps are this much shorter (and slower by half as much).
    turn_shortening: float = 0.2

    @property
    def height(self) -> float:
        return self.height_m if self.height_m is not None else self.leg_m / LEG_PER_HEIGHT

    def pace(self, pace: str) -> tuple[float, float]:
        if pace in self.paces:
            return tuple(self.paces[pace])
        return nominal_pace(self.leg_m, pace)


#: The three users of Table 5.2.1 (leg lengths 0.94, 1.06, 1.08 m).
USERS = {"A": Walker("A", 0.94), "B": Walker("B", 1.06), "C": Walker("C", 1.08)}


@dataclass
class StepPlan:
    """Knots of the walk: ``times[0]`` = start of motion, ``times[j]`` = heel strike j (j ≥ 1).

    The walker comes to rest ``settle_s`` after the last heel strike, at ``positions[-1]`` (the
    route's end), having moved ``settle_m`` since that heel strike: the CoM is still moving when
    the last foot lands, and that foot's collision brakes it (D-S.10). So ``lengths[-1]``, the last
    step, runs from the heel strike before it to where the walker stands."""

    times: np.ndarray      # (n+1,) s
    positions: np.ndarray  # (n+1,) m along the route, CoM at each knot (the last: at rest)
    feet: list             # (n,) "L"/"R": the foot striking at times[j]
    double_support: np.ndarray  # (n+1,) s, after each knot (0 at the start)
    transition_scale: np.ndarray  # (n-1,) relative duration of each step-to-step transition
    settle_s: float = 0.0  # s from the last heel strike to rest
    settle_m: float = 0.0  # m the CoM moves in that time

    @property
    def lengths(self) -> np.ndarray:
        return np.diff(self.positions)

    @property
    def end(self) -> float:
        """Time the walker comes to rest [s]."""
        return float(self.times[-1] + self.settle_s)

    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        """(times, CoM positions) of the motion: start, every heel strike, rest (n + 2 of each)."""
        times = np.append(self.times, self.end)
        positions = np.append(self.positions, self.positions[-1])
        positions[-2] -= self.settle_m
        return times, positions


def plan_steps(walker: Walker, pace: str, route: Polyline, t_start: float, rng) -> StepPlan:
    """Heel-strike times and CoM positions along ``route`` that add up to its exact length."""
    step, cadence = walker.pace(pace)
    duration = 1.0 / cadence
    n = max(2, int(round(route.length / step)))
    first_foot = "R" if rng.random() < 0.5 else "L"
    feet = [first_foot if j % 2 == 0 else ("L" if first_foot == "R" else "R") for j in range(n)]
    common = rng.standard_normal(n)
    rho = walker.length_cadence_corr
    own_l, own_t = rng.standard_normal(n), rng.standard_normal(n)
    # Longer steps are also quicker ones (positive length–cadence correlation).
    length_factor = 1 + walker.length_cv * (rho * common + np.sqrt(1 - rho**2) * own_l)
    time_factor = 1 - walker.duration_cv * (rho * common + np.sqrt(1 - rho**2) * own_t)
    lengths = step * length_factor + np.where(np.array(feet) == "L", 0.5, -0.5) * walker.asymmetry_m
    times = duration * time_factor
    # Gait initiation and termination: the first and last two steps are shorter and slower.
    ramp = np.ones(n)
    ramp[[0, -1]] = 0.6
    if n > 3:
        ramp[[1, -2]] = 0.85
    lengths *= ramp
    times *= np.where(ramp < 1, 1.1, 1.0)
    # Shorter, slower steps near corners (within a step of the corner, by the turn's size).
    centres = np.cumsum(lengths) - lengths / 2
    centres *= route.length / centres[-1]
    for where, angle in route.turns:
        # only the steps within 1.5 steps of the corner change (elsewhere the factor is 0): linear work
        first, last = np.searchsorted(centres, [where - 1.5 * step, where + 1.5 * step])
        first, last = max(first - 1, 0), last + 1
        near = np.clip(1.0 - np.abs(centres[first:last] - where) / (1.5 * step), 0.0, 1.0)
        factor = walker.turn_shortening * min(abs(angle), 180.0) / 90.0 * near
        lengths[first:last] *= 1.0 - factor
        times[first:last] *= 1.0 - factor / 2
    # Stopping: the last step runs to where the walker stands, its stop included, and is as long as
    # the one before it (85 %); its foot lands with the CoM still moving, ``settle`` of that length
    # short of the end, which the CoM covers after the heel strike at half its speed before it.
    lengths[-1] *= walker.last_step / ramp[-1]
    lengths *= route.length / lengths.sum()
    positions = np.concatenate([[0.0], np.cumsum(lengths)])
    positions[-1] = route.length
    settle_m = walker.settle * lengths[-1]
    settle_s = 2.0 * walker.settle / (1.0 - walker.settle) * times[-1]
    knots = t_start + np.concatenate([[0.0], np.cumsum(times)])
    support = np.concatenate([[0.0], DOUBLE_SUPPORT.get(pace, 0.2) * times])
    scale = np.clip(1 + walker.transition_cv * rng.standard_normal(max(n - 1, 0)), 0.5, 1.5)
    return StepPlan(knots, positions, feet, support, scale, float(settle_s), float(settle_m))


def _hermite5(tau, h, p0, p1, v0, v1):
    """Quintic Hermite position on [0, 1] with end velocities (zero end accelerations)."""
    t2, t3 = tau * tau, tau * tau * tau
    t4, t5 = t3 * tau, t3 * t2
    h0 = 1 - 10 * t3 + 15 * t4 - 6 * t5
    h1 = tau - 6 * t3 + 8 * t4 - 3 * t5
    h4 = -4 * t3 + 7 * t4 - 3 * t5
    return h0 * p0 + (1 - h0) * p1 + h * (h1 * v0 + h4 * v1)


def distance_along(plan: StepPlan, t: np.ndarray, speed_swing: float) -> np.ndarray:
    """CoM distance along the route [m] at times ``t``: C2, through every knot, at rest at both ends."""
    knots, pos = plan.knots()
    mean_speed = np.diff(pos) / np.diff(knots)
    knot_speed = np.zeros(len(knots))
    knot_speed[1:-1] = (1 + speed_swing) * (mean_speed[:-1] + mean_speed[1:]) / 2
    j = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, len(knots) - 2)
    h = knots[j + 1] - knots[j]
    tau = np.clip((t - knots[j]) / h, 0.0, 1.0)
    return _hermite5(tau, h, pos[j], pos[j + 1], knot_speed[j], knot_speed[j + 1])


def step_phase(plan: StepPlan, t: np.ndarray) -> np.ndarray:
    """Continuous step count: 0 at the start of motion, j at heel strike j, held at both ends."""
    return np.interp(t, plan.times, np.arange(len(plan.times), dtype=float))


def com_vertical_velocity(walker: Walker, plan: StepPlan, t: np.ndarray, s: np.ndarray,
                          speed: np.ndarray) -> np.ndarray:
    """CoM vertical velocity [m/s]: pendulum arcs over each stance foot, blended step to step.

    On the arc over a foot at distance ``F`` the height is ``sqrt(l² − ((s − F)/c)²)``, so its rate
    is ``−(s − F) ṡ / (c² z)``. The transition from one arc to the next (push-off of the trailing
    leg, collision of the leading one: Kuo, Donelan & Ruina 2005, *Exerc Sport Sci Rev* 33:88) is
    centred on the middle of double support and lasts ``walker.transition`` of a step; velocities,
    not heights, are blended, so the redirection is one upward push per step. The last heel strike
    has its collision too (D-S.10): from the last arc to the arc over the feet the walker stops on,
    its duration by the same rule (of the shorter of the last step and the stop), its scale 1.
    """
    knots, _ = plan.knots()
    n = len(knots) - 1  # arcs: one per step, and the stop
    leg, c = walker.leg_m, walker.pendulum_c
    centres = knots[1:-1] + plan.double_support[1:] / 2  # a transition at every heel strike
    scale = np.append(plan.transition_scale, 1.0)
    widths = walker.transition * scale * np.minimum(np.diff(knots)[:-1], np.diff(knots)[1:])
    # Stance foot of step j lies under the CoM halfway between its two transitions.
    bounds = np.concatenate([[knots[0]], centres, [knots[-1]]])
    feet_at = np.interp((bounds[:-1] + bounds[1:]) / 2, t, s)
    # The last foot lands as far ahead of the CoM as the trailing one is behind it; the walker
    # stops before the CoM is over it (so it rises toward standing, slowing to rest).
    feet_at[-1] = 2.0 * np.interp(centres[-1], t, s) - feet_at[-2]

    def rate(k):
        u = s - feet_at[k]
        z = np.sqrt(np.maximum(leg * leg - (u / c) ** 2, 0.25 * leg * leg))
        return -u * speed / (c * c * z)

    k = np.searchsorted(centres, t, side="right")  # arc k holds between centres k-1 and k
    vz = rate(k)
    if n > 1:
        nxt = np.minimum(k, n - 2)
        w_next = np.where(k < n - 1, smoothstep((t - centres[nxt]) / widths[nxt] + 0.5), 0.0)
        prv = np.maximum(k - 1, 0)
        w_prev = np.where(k >= 1, smoothstep((t - centres[prv]) / widths[prv] + 0.5), 1.0)
        into = w_next > 0
        vz = np.where(into, (1 - w_next) * vz + w_next * rate(np.minimum(k + 1, n - 1)), vz)
        out_of = ~into & (w_prev < 1)
        vz = np.where(out_of, (1 - w_prev) * rate(prv) + w_prev * vz, vz)
    # Standing still before and after: no vertical motion (the speed is zero there as well).
    return np.where((t < knots[0]) | (t > knots[-1]), 0.0, vz)


def wobble(walker: Walker, plan: StepPlan, t: np.ndarray, rng) -> np.ndarray:
    """Broadband vibration (N, 3) [m/s², forward, left, up] while walking: band-passed white noise."""
    fs = 1.0 / (t[1] - t[0])
    sos = signal.butter(2, [3.0, 15.0], btype="band", fs=fs, output="sos")
    noise = signal.sosfilt(sos, rng.standard_normal((len(t), 3)), axis=0)
    noise /= np.std(noise, axis=0)
    p = step_phase(plan, t)
    envelope = smoothstep(p) * smoothstep(len(plan.times) - 1 - p)
    return noise * np.asarray(walker.wobble_ms2, dtype=float)[None, :] * envelope[:, None]
