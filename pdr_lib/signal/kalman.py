"""The Kalman filter of chapter 3.2: Bayesian fusion of Gaussian measurements, grown into a linear filter.

Conventions: states and measurements are numpy arrays in SI units (whatever the caller's state
means); covariances are symmetric positive semi-definite matrices of the same units squared.

The chapter reads the filter as fusion of two measurements z1, z2 with variances σ1², σ2²:

    μ = σ2²/(σ1²+σ2²)·z1 + σ1²/(σ1²+σ2²)·z2,     1/σ² = 1/σ1² + 1/σ2²

and its recursive form x̂(t2) = x̂(t1) + K[z2 − x̂(t1)] with K = σ1²/(σ1²+σ2²). :func:`fuse` is the
closed form, :func:`fuse_recursive` the recursive one; :class:`KalmanFilter` is the general linear
filter (predict with F, Q; update with H, R) that the recursive form becomes once the state moves
between measurements. Chapter 4 (heading fusion) and the landmark fixes of chapter 6.4 use it; a
non-linear motion model is passed to :meth:`KalmanFilter.predict` as the predicted state and its
Jacobian (the extended filter), and an angle measurement as its own residual function.

For smoothing one signal, :class:`LocalLevelFilter` is the filter with a one-number state that
wanders as a random walk (variance ``q`` per sample) seen through noise of variance ``r``; it is
streaming (``update(chunk)``, the same bits for any chunking), starts like 3.2 (x̂ = z1, σ² = r) and
its gain settles at :func:`steady_state_gain` — an exponential average whose white-noise variance
and low-frequency delay match a moving average of n = 2/K − 1 samples. :func:`rts_smooth` is the
batch (two-pass) smoother, the Kalman counterpart of the centred moving average: no delay.
:func:`fuse_many` is the closed form for any number of measurements of one constant.

Why our own code and not *filterpy* (the well-known teaching library): it is not in the locked
environment, and ``predict`` and ``update`` (28 lines with their docstrings) are not worth a
dependency; the course should read them — the textbook's equations, one per line.

References: Maybeck, *Stochastic Models, Estimation and Control* vol. 1 (1979), ch. 1 — the
two-measurement derivation the thesis follows; Welch & Bishop, *An Introduction to the Kalman
Filter*, TR 95-041 (2006) — the predict/update equations used here.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np


def fuse(z1: float, var1: float, z2: float, var2: float) -> tuple[float, float]:
    """Closed form of 3.2: the mean and variance of two Gaussian measurements of one quantity."""
    if var1 < 0 or var2 < 0 or var1 + var2 == 0:
        raise ValueError("variances must be non-negative and not both zero")
    mean = var2 / (var1 + var2) * z1 + var1 / (var1 + var2) * z2
    variance = var1 * var2 / (var1 + var2)
    return mean, variance


def fuse_recursive(estimate: float, var: float, z: float, var_z: float) -> tuple[float, float, float]:
    """Recursive form of 3.2: x̂ ← x̂ + K (z − x̂), σ² ← (1 − K) σ²; returns (x̂, σ², K)."""
    gain = var / (var + var_z)
    return estimate + gain * (z - estimate), (1.0 - gain) * var, gain


def fuse_many(zs, variances) -> tuple[float, float]:
    """Closed form for n measurements of one constant: the inverse-variance weighted mean, 1/σ² = Σ 1/σi²."""
    zs = np.asarray(zs, dtype=float)
    weights = 1.0 / np.asarray(variances, dtype=float)
    return float(np.sum(weights * zs) / np.sum(weights)), float(1.0 / np.sum(weights))


class KalmanFilter:
    """Linear Kalman filter x_k = F x_{k−1} + B u + w (w ~ N(0, Q)), z_k = H x_k + v (v ~ N(0, R)).

    ``predict`` and ``update`` may be called in any order and number (no measurement at a step:
    predict only; two sensors at one time: two updates), which is what streaming use needs. Every
    matrix given to the constructor can be overridden per call (a time-varying model).
    The covariance update uses the Joseph form, which stays symmetric and positive semi-definite
    in floating point.
    """

    def __init__(self, x0, P0, F=None, Q=None, H=None, R=None):
        self.x = np.array(x0, dtype=float).reshape(-1)
        n = self.x.size
        self.P = np.array(P0, dtype=float).reshape(n, n)
        self.F = np.eye(n) if F is None else np.asarray(F, dtype=float)
        self.Q = np.zeros((n, n)) if Q is None else np.asarray(Q, dtype=float)
        self.H = None if H is None else np.atleast_2d(np.asarray(H, dtype=float))
        self.R = None if R is None else np.atleast_2d(np.asarray(R, dtype=float))
        #: The last update's innovation y = z − H x⁻ and its covariance S (for gating and tests).
        self.innovation = None
        self.innovation_cov = None

    def predict(self, F=None, Q=None, B=None, u=None, x_pred=None):
        """x ← F x (+ B u), P ← F P Fᵀ + Q. For a non-linear model pass ``x_pred`` = f(x) and F = ∂f/∂x."""
        F = self.F if F is None else np.asarray(F, dtype=float)
        Q = self.Q if Q is None else np.asarray(Q, dtype=float)
        if x_pred is not None:
            self.x = np.asarray(x_pred, dtype=float).reshape(-1).copy()
        else:
            self.x = F @ self.x
            if B is not None and u is not None:
                self.x = self.x + np.asarray(B, dtype=float) @ np.atleast_1d(u)
        self.P = F @ self.P @ F.T + Q
        return self.x

    def update(self, z, H=None, R=None, residual: Callable | None = None):
        """Fuse a measurement z = H x + v. ``residual(z, Hx)`` replaces z − Hx (e.g. wrap an angle)."""
        H = self.H if H is None else np.atleast_2d(np.asarray(H, dtype=float))
        R = self.R if R is None else np.atleast_2d(np.asarray(R, dtype=float))
        if H is None or R is None:
            raise ValueError("update needs H and R (given here or to the constructor)")
        z = np.atleast_1d(np.asarray(z, dtype=float))
        predicted = H @ self.x
        y = residual(z, predicted) if residual is not None else z - predicted
        S = H @ self.P @ H.T + R
        gain = np.linalg.solve(S.T, (self.P @ H.T).T).T  # K = P Hᵀ S⁻¹ without forming S⁻¹
        self.x = self.x + gain @ y
        identity_minus_KH = np.eye(self.x.size) - gain @ H
        self.P = identity_minus_KH @ self.P @ identity_minus_KH.T + gain @ R @ gain.T
        self.innovation, self.innovation_cov = y, S
        return self.x

    def mahalanobis2(self, z, H=None, R=None, residual: Callable | None = None) -> float:
        """Squared Mahalanobis distance of a measurement before it is used (χ² gating of outliers)."""
        H = self.H if H is None else np.atleast_2d(np.asarray(H, dtype=float))
        R = self.R if R is None else np.atleast_2d(np.asarray(R, dtype=float))
        z = np.atleast_1d(np.asarray(z, dtype=float))
        predicted = H @ self.x
        y = residual(z, predicted) if residual is not None else z - predicted
        S = H @ self.P @ H.T + R
        return float(y @ np.linalg.solve(S, y))

    def filter(self, measurements) -> tuple[np.ndarray, np.ndarray]:
        """Batch: predict then update for each row of ``measurements`` (NaN row: predict only).

        Returns the filtered states (N, n) and covariances (N, n, n); the same as calling
        ``predict``/``update`` in a loop, which is what the streaming use does.
        """
        if self.H is None:
            raise ValueError("filter needs H and R given to the constructor")
        measurements = np.asarray(measurements, dtype=float)
        measurements = measurements.reshape(len(measurements), self.H.shape[0])
        states = np.empty((len(measurements), self.x.size))
        covariances = np.empty((len(measurements), self.x.size, self.x.size))
        for k, z in enumerate(measurements):
            self.predict()
            if np.all(np.isfinite(z)):
                self.update(z)
            states[k], covariances[k] = self.x, self.P
        return states, covariances


def wrap_angle_residual(z, predicted):
    """Residual of angles in radians, wrapped to (−π, π]: 359° measured vs 1° predicted is −2°."""
    return np.angle(np.exp(1j * (np.asarray(z) - np.asarray(predicted))))


def rts_smooth(states, covariances, F, Q) -> tuple[np.ndarray, np.ndarray]:
    """Rauch–Tung–Striebel smoother over a filtered run (``KalmanFilter.filter`` output, fixed F, Q).

    Backwards: C = P_k Fᵀ (F P_k Fᵀ + Q)⁻¹, x̂ˢ_k = x̂_k + C (x̂ˢ_{k+1} − F x̂_k),
    Pˢ_k = P_k + C (Pˢ_{k+1} − F P_k Fᵀ − Q) Cᵀ. Uses every measurement, so it has no delay.
    """
    states = np.asarray(states, dtype=float)
    covariances = np.asarray(covariances, dtype=float)
    F, Q = np.atleast_2d(np.asarray(F, dtype=float)), np.atleast_2d(np.asarray(Q, dtype=float))
    smoothed, smoothed_cov = states.copy(), covariances.copy()
    for k in range(len(states) - 2, -1, -1):
        predicted_cov = F @ covariances[k] @ F.T + Q
        gain = np.linalg.solve(predicted_cov.T, (covariances[k] @ F.T).T).T
        smoothed[k] = states[k] + gain @ (smoothed[k + 1] - F @ states[k])
        smoothed_cov[k] = covariances[k] + gain @ (smoothed_cov[k + 1] - predicted_cov) @ gain.T
    return smoothed, smoothed_cov


def steady_state_covariance(F, Q, H, R) -> np.ndarray:
    """The covariance P a time-invariant filter settles at after its update (discrete Riccati equation).

    Started there, the filter is a fixed linear filter from its first sample (no start-up transient).
    """
    from scipy.linalg import solve_discrete_are

    F, Q = np.atleast_2d(np.asarray(F, dtype=float)), np.atleast_2d(np.asarray(Q, dtype=float))
    H, R = np.atleast_2d(np.asarray(H, dtype=float)), np.atleast_2d(np.asarray(R, dtype=float))
    predicted = solve_discrete_are(F.T, H.T, Q, R)
    gain = predicted @ H.T @ np.linalg.inv(H @ predicted @ H.T + R)
    return (np.eye(len(F)) - gain @ H) @ predicted


def steady_state_gain(q: float, r: float) -> float:
    """The local-level filter's limit gain K = M/(M + r), M = (q + √(q² + 4qr))/2 the predicted variance."""
    predicted = (q + np.sqrt(q * q + 4.0 * q * r)) / 2.0
    return float(predicted / (predicted + r))


def equivalent_window(gain: float) -> float:
    """The moving-average length n with the same white-noise variance as gain K: K/(2 − K) = 1/n."""
    return 2.0 / gain - 1.0


class LocalLevelFilter:
    """Streaming 1-D Kalman filter: x_k = x_{k−1} + w (var ``q``), z_k = x_k + v (var ``r``).

    Per sample: predict P⁻ = P + q; K = P⁻/(P⁻ + r); x̂ ← x̂ + K (z − x̂); P = (1 − K) P⁻ — the
    recursive form of 3.2 with the state allowed to move. The first sample starts it as 3.2 does
    (x̂ = z1, P = r), or with ``steady_start`` at the variance it settles at (P = K r), so that it is
    the same fixed exponential average from the first sample. Works on 1-D chunks; any chunking
    gives the same bits (plain float recursion).
    """

    def __init__(self, q: float, r: float, steady_start: bool = False):
        if q < 0 or r <= 0:
            raise ValueError(f"need q >= 0 and r > 0, got q={q!r}, r={r!r}")
        self.q, self.r, self.steady_start = float(q), float(r), bool(steady_start)
        self.reset()

    def reset(self) -> None:
        self.x = None
        self.P = None

    def update(self, chunk) -> np.ndarray:
        z = np.asarray(chunk, dtype=float).reshape(-1)
        out = np.empty(len(z))
        x, P, q, r = self.x, self.P, self.q, self.r
        for k, value in enumerate(z.tolist()):
            if x is None:
                x, P = value, (steady_state_gain(q, r) * r if self.steady_start else r)
            else:
                predicted = P + q
                gain = predicted / (predicted + r)
                x = x + gain * (value - x)
                P = (1.0 - gain) * predicted
            out[k] = x
        self.x, self.P = x, P
        return out


class ConstantVelocityFilter:
    """Streaming 2-state Kalman filter of one signal and its rate: the general filter, written out.

    State (s, ṡ); F = [[1, dt], [0, 1]]; white-noise acceleration of the state, spectral density
    ``q``: Q = q [[dt³/3, dt²/2], [dt²/2, dt]]; measurement z = s + v, var ``r``. Unlike the local
    level it expects the signal to keep moving the way it moves, so it follows an oscillation
    with less loss. Scalar arithmetic (the 2×2 matrices of :class:`KalmanFilter`, expanded): the
    same output to 1e-13 (``tests/test_kalman.py``) and much faster (timings: DEVIATIONS D-3.6).
    The first sample starts it at (z1, 0) with P = diag(r, ``rate_var``), or
    with ``steady_start`` at the covariance it settles at (:func:`steady_state_covariance`).
    Returns the filtered signal s; any chunking gives the same bits.
    """

    def __init__(self, q: float, r: float, dt: float, rate_var: float = 1e6, steady_start: bool = False):
        if q <= 0 or r <= 0 or dt <= 0:
            raise ValueError(f"need q > 0, r > 0 and dt > 0, got q={q!r}, r={r!r}, dt={dt!r}")
        self.q, self.r, self.dt, self.rate_var = float(q), float(r), float(dt), float(rate_var)
        self.steady_start = bool(steady_start)
        self.reset()

    def reset(self) -> None:
        self.state = None  # (s, ṡ, P00, P01, P11)

    def model(self) -> dict:
        """F, Q, H, R as matrices, for :class:`KalmanFilter` (the same filter, general form)."""
        dt, q = self.dt, self.q
        return {"F": [[1.0, dt], [0.0, 1.0]], "Q": q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]]),
                "H": [[1.0, 0.0]], "R": [[self.r]]}

    def update(self, chunk) -> np.ndarray:
        z = np.asarray(chunk, dtype=float).reshape(-1)
        out = np.empty(len(z))
        dt, r = self.dt, self.r
        q00, q01, q11 = self.q * dt**3 / 3, self.q * dt**2 / 2, self.q * dt
        state = self.state
        for k, value in enumerate(z.tolist()):
            if state is None:
                if self.steady_start:
                    state = (value, 0.0, *_constant_velocity_steady(self.q, self.r, self.dt))
                else:
                    state = (value, 0.0, r, 0.0, self.rate_var)
                out[k] = value
                continue
            s, rate, p00, p01, p11 = state
            # Predict: x ← F x, P ← F P Fᵀ + Q.
            s = s + dt * rate
            p00 = p00 + dt * (2.0 * p01 + dt * p11) + q00
            p01 = p01 + dt * p11 + q01
            p11 = p11 + q11
            # Update with z = s + v: K = P Hᵀ / (H P Hᵀ + r), x ← x + K (z − s), P ← (I − K H) P.
            innovation_var = p00 + r
            k0, k1 = p00 / innovation_var, p01 / innovation_var
            residual = value - s
            s, rate = s + k0 * residual, rate + k1 * residual
            p00, p01, p11 = (1.0 - k0) * p00, (1.0 - k0) * p01, p11 - k1 * p01
            state = (s, rate, p00, p01, p11)
            out[k] = s
        self.state = state
        return out


@lru_cache(maxsize=256)
def _constant_velocity_steady(q: float, r: float, dt: float) -> tuple[float, float, float]:
    """(P00, P01, P11) the constant-velocity filter settles at; cached (one Riccati solve per q, r, dt)."""
    P = steady_state_covariance(**{k: v for k, v in ConstantVelocityFilter(q, r, dt).model().items()})
    return float(P[0, 0]), float(P[0, 1]), float(P[1, 1])


def steady_filter(family: str, q: float, r: float, dt: float, z) -> np.ndarray:
    """The steady-start local-level or constant-velocity filter as one fixed linear filter (fast batch form).

    Started at its steady-state covariance a Kalman filter has a constant gain K, so it *is* a
    linear time-invariant filter: s_k = A s_{k−1} + K z_k with A = (I − K H) F, output H s_k. That is
    run here by ``scipy.signal.lfilter`` (the zero-state part) plus the decay of the first state
    (z1, 0) (the zero-input part) — the same output as :class:`LocalLevelFilter` /
    :class:`ConstantVelocityFilter` with ``steady_start=True`` to rounding (tests), and faster
    (timings: DEVIATIONS D-3.6).
    ``family`` is ``"local level"`` or ``"constant velocity"``.
    """
    from scipy.signal import lfilter, ss2tf

    z = np.asarray(z, dtype=float).reshape(-1)
    if len(z) == 0:
        return z.copy()
    if family == "local level":
        F, H, P = np.eye(1), np.ones((1, 1)), np.array([[steady_state_gain(q, r) * r]])
        Q = np.array([[q]])
    elif family == "constant velocity":
        model = ConstantVelocityFilter(q, r, dt).model()
        F, Q, H = np.asarray(model["F"]), np.asarray(model["Q"]), np.asarray(model["H"])
        p00, p01, p11 = _constant_velocity_steady(q, r, dt)
        P = np.array([[p00, p01], [p01, p11]])
    else:
        raise ValueError(f"family must be 'local level' or 'constant velocity', got {family!r}")
    predicted = F @ P @ F.T + Q
    gain = predicted @ H.T / (float((H @ predicted @ H.T)[0, 0]) + r)
    A = (np.eye(len(F)) - gain @ H) @ F
    # With w_k = s_{k−1}: w_{k+1} = A w_k + K z_k, y_k = H A w_k + H K z_k.
    b, a = ss2tf(A, gain, H @ A, H @ gain)
    out = np.empty(len(z))
    out[0] = z[0]
    forced = lfilter(b[0], a, z[1:])
    first = np.zeros(len(F))
    first[0] = z[0]
    values, vectors = np.linalg.eig(A)
    weights = np.linalg.solve(vectors, first)  # the first state in A's eigenvectors
    # The decay H A^k s_0 is computed until it is below 1e-18 of s_0 (A is stable), zero after.
    slowest = float(np.max(np.abs(values)))
    length = len(z) - 1 if slowest <= 0 else min(len(z) - 1, int(np.ceil(np.log(1e-18) / np.log(slowest))))
    powers = values[None, :] ** np.arange(1, length + 1)[:, None]  # A^k for k = 1 … length
    out[1:] = forced
    out[1:length + 1] += np.real((powers * weights[None, :]) @ vectors.T) @ H[0]
    return out


def grid_posterior(zs, q: float, r: float, grid, prior_mean: float, prior_var: float) -> np.ndarray:
    """Bayes' rule on a grid for the local-level model: f(x(i) | z(1) … z(i)), one row per i.

    Each step spreads the density by the random walk (a convolution with N(0, q)) and multiplies it
    by the likelihood N(z_i; x, r), then normalises — no Gaussian assumption on the result, so it
    checks the Kalman filter's mean and variance (which it must reproduce for this linear-Gaussian
    model) and shows the density itself (Fig 3.1).
    """
    grid = np.asarray(grid, dtype=float)
    dx = grid[1] - grid[0]
    density = np.exp(-0.5 * (grid - prior_mean) ** 2 / prior_var)
    density /= density.sum() * dx
    half = min((len(grid) - 1) // 2, int(np.ceil(8.0 * np.sqrt(q) / dx)))  # beyond 8σ the kernel is < 1e-14
    offsets = np.arange(-half, half + 1) * dx
    kernel = np.exp(-0.5 * offsets**2 / q) if q > 0 else (offsets == 0).astype(float)
    kernel /= kernel.sum()
    out = np.empty((len(zs), len(grid)))
    for i, z in enumerate(np.asarray(zs, dtype=float)):
        if i > 0 and q > 0:
            density = np.convolve(density, kernel, mode="same")
        density = density * np.exp(-0.5 * (z - grid) ** 2 / r)
        density /= density.sum() * dx
        out[i] = density
    return out


def density_summary(grid, density) -> dict:
    """Mean, mode, median and variance of a density on a grid (3.2: they coincide when Gaussian)."""
    grid, density = np.asarray(grid, dtype=float), np.asarray(density, dtype=float)
    weights = density / density.sum()
    mean = float(weights @ grid)
    cumulative = np.cumsum(weights) - weights / 2  # the mass below each grid point (midpoint rule)
    return {"mean": mean, "mode": float(grid[np.argmax(density)]),
            "median": float(np.interp(0.5, cumulative, grid)), "var": float(weights @ (grid - mean) ** 2)}


def rts_smooth_predicted(states, covariances, transitions, predicted_states, predicted_covariances,
                         singular: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Rauch–Tung–Striebel smoother over a run whose predictions the filter recorded (the extended
    filter's, a different F per row).

    Row k + 1 was predicted from row k's filtered state as ``predicted_states[k + 1]`` with covariance
    ``predicted_covariances[k + 1]``, through the transition (the motion model's Jacobian)
    ``transitions[k + 1]``; row 0's entries are not read. Backwards: C = P_k Fᵀ P⁻_{k+1}⁻¹,
    x̂ˢ_k = x̂_k + C (x̂ˢ_{k+1} − x̂⁻_{k+1}), Pˢ_k = P_k + C (Pˢ_{k+1} − P⁻_{k+1}) Cᵀ.

    How it differs from :func:`rts_smooth` (one fixed F and Q): there the prediction is recomputed,
    x̂⁻_{k+1} = F x̂_k and P⁻_{k+1} = F P_k Fᵀ + Q, which for a non-linear motion model is not what the
    filter predicted; here the filter's own predictions are used, so the smoother undoes exactly the
    filter it follows (the landmark fixes' extended filter, :mod:`pdr_lib.track.fixes`). With the
    linear predictions it is :func:`rts_smooth`, bit for bit (``tests/test_rts_predicted.py``).
    ``singular``: C by least squares instead of a solve, for predicted covariances that may be
    singular (directions no noise entered); the same C, to rounding, when they are not.
    """
    states = np.asarray(states, dtype=float)
    covariances = np.asarray(covariances, dtype=float)
    smoothed, smoothed_cov = states.copy(), covariances.copy()
    for k in range(len(states) - 2, -1, -1):
        F = np.atleast_2d(np.asarray(transitions[k + 1], dtype=float))
        predicted, predicted_cov = predicted_states[k + 1], predicted_covariances[k + 1]
        if singular:
            gain = np.linalg.lstsq(predicted_cov.T, (covariances[k] @ F.T).T, rcond=None)[0].T
        else:
            gain = np.linalg.solve(predicted_cov.T, (covariances[k] @ F.T).T).T
        smoothed[k] = states[k] + gain @ (smoothed[k + 1] - predicted)
        smoothed_cov[k] = covariances[k] + gain @ (smoothed_cov[k + 1] - predicted_cov) @ gain.T
    return smoothed, smoothed_cov
