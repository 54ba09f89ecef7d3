"""The Kalman filter of chapter 3.2: closed form = recursive form; covariance matches the error."""

import numpy as np
import pytest

from pdr_lib.signal.kalman import (
    ConstantVelocityFilter,
    KalmanFilter,
    LocalLevelFilter,
    density_summary,
    equivalent_window,
    fuse,
    fuse_many,
    fuse_recursive,
    grid_posterior,
    rts_smooth,
    steady_filter,
    steady_state_covariance,
    steady_state_gain,
    wrap_angle_residual,
)

EPS = np.finfo(float).eps


def test_recursive_form_equals_closed_form():
    rng = np.random.default_rng(0)
    for _ in range(200):
        z1, z2 = rng.normal(0, 10, 2)
        v1, v2 = rng.uniform(0.01, 5, 2)
        mean, var = fuse(z1, v1, z2, v2)
        est, var_r, gain = fuse_recursive(z1, v1, z2, v2)
        assert est == pytest.approx(mean, rel=1e-12, abs=1e-12)
        assert var_r == pytest.approx(var, rel=1e-12)
        assert gain == pytest.approx(v1 / (v1 + v2))


def test_filter_with_identity_model_is_repeated_fusion():
    kf = KalmanFilter(x0=[3.0], P0=[[2.0]], H=[[1.0]], R=[[0.5]])
    kf.update([4.0])
    mean, var = fuse(3.0, 2.0, 4.0, 0.5)
    assert kf.x[0] == pytest.approx(mean) and kf.P[0, 0] == pytest.approx(var)


def test_batch_equals_streaming_and_nan_skips_update():
    rng = np.random.default_rng(1)
    zs = rng.normal(0, 1, 50)
    zs[[5, 17]] = np.nan
    model = dict(x0=[0.0], P0=[[1.0]], F=[[1.0]], Q=[[0.01]], H=[[1.0]], R=[[1.0]])
    states, _ = KalmanFilter(**model).filter(zs)
    kf = KalmanFilter(**model)
    for k, z in enumerate(zs):
        kf.predict()
        if np.isfinite(z):
            kf.update([z])
        assert kf.x[0] == pytest.approx(states[k, 0], abs=1e-15)
    assert states[5, 0] == states[4, 0]


def test_angle_residual_wraps():
    assert wrap_angle_residual(np.radians(359), np.radians(1)) == pytest.approx(np.radians(-2))


def test_recursive_form_equals_closed_form_to_machine_precision():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        z1, z2 = rng.normal(0, 10, 2)
        v1, v2 = rng.uniform(0.01, 5, 2)
        mean, var = fuse(z1, v1, z2, v2)
        est, var_r, _ = fuse_recursive(z1, v1, z2, v2)
        # A few rounding steps apart at most: 8 ulp of the largest value involved.
        assert abs(est - mean) <= 8 * EPS * max(abs(z1), abs(z2))
        assert abs(var_r - var) <= 8 * EPS * max(v1, v2)  # (1 − K) cancels when K is near 1


def test_recursion_over_many_measurements_equals_the_weighted_mean():
    rng = np.random.default_rng(8)
    zs, variances = rng.normal(5, 2, 50), rng.uniform(0.1, 4, 50)
    estimate, var = zs[0], variances[0]
    for z, v in zip(zs[1:], variances[1:], strict=True):
        estimate, var, _ = fuse_recursive(estimate, var, z, v)
    mean, closed_var = fuse_many(zs, variances)
    assert abs(estimate - mean) <= 64 * EPS * np.max(np.abs(zs)) and abs(var - closed_var) <= 64 * EPS * var
    kf = KalmanFilter(x0=[zs[0]], P0=[[variances[0]]])  # F = I, Q = 0: the constant of 3.2
    for z, v in zip(zs[1:], variances[1:], strict=True):
        kf.update([z], H=[[1.0]], R=[[v]])
    assert kf.x[0] == pytest.approx(mean, rel=1e-12) and kf.P[0, 0] == pytest.approx(closed_var, rel=1e-12)


def _constant_velocity(dt=0.1, q=0.5, sigma=0.3):
    F = np.array([[1, dt], [0, 1]])
    Q = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    return F, Q, np.array([[1.0, 0.0]]), np.array([[sigma**2]])


def test_covariance_matches_empirical_error_at_every_step_and_nees_is_chi_square():
    F, Q, H, R = _constant_velocity()
    steps, seeds = 40, 1500
    P0 = np.diag([1.0, 0.5])
    root_P0, root_Q = np.linalg.cholesky(P0), np.linalg.cholesky(Q)
    errors = np.empty((seeds, steps, 2))
    for seed in range(seeds):
        rng = np.random.default_rng(1000 + seed)
        x = np.array([0.0, 1.0]) + root_P0 @ rng.standard_normal(2)  # the truth starts inside the prior
        kf = KalmanFilter(x0=[0.0, 1.0], P0=P0, F=F, Q=Q, H=H, R=R)
        for k in range(steps):
            x = F @ x + root_Q @ rng.standard_normal(2)
            kf.predict()
            kf.update(H @ x + rng.normal(0, np.sqrt(R[0, 0]), 1))
            errors[seed, k] = x - kf.x
    P = kf.P  # the same for every seed: P does not depend on the data
    for k in (0, 5, steps - 1):
        empirical = errors[:, k].T @ errors[:, k] / seeds
        assert np.abs(errors[:, k].mean(axis=0) / np.sqrt(np.diag(empirical))).max() < 0.1  # unbiased
    empirical = errors[:, -1].T @ errors[:, -1] / seeds
    # 1500 draws: each variance within ±3.7 % (one standard error) of the true one; ±15 % is four.
    assert np.allclose(np.diag(empirical), np.diag(P), rtol=0.15)
    correlation = empirical[0, 1] / np.sqrt(empirical[0, 0] * empirical[1, 1])
    assert correlation == pytest.approx(P[0, 1] / np.sqrt(P[0, 0] * P[1, 1]), abs=0.1)
    nees = np.einsum("si,ij,sj->s", errors[:, -1], np.linalg.inv(P), errors[:, -1])
    # Mean of 1500 χ²(2) draws: 2 ± 0.052 (one standard error); ±0.2 is four.
    assert abs(nees.mean() - 2.0) < 0.2


def test_filter_in_chunks_equals_one_call():
    rng = np.random.default_rng(9)
    zs = rng.normal(0, 1, 60)
    model = dict(x0=[0.0, 0.0], P0=np.eye(2), F=[[1, 0.05], [0, 1]], Q=np.diag([1e-4, 1e-2]),
                 H=[[1.0, 0.0]], R=[[0.2]])
    whole, whole_cov = KalmanFilter(**model).filter(zs)
    kf = KalmanFilter(**model)
    parts = [kf.filter(zs[i:i + 7]) for i in range(0, 60, 7)]
    assert np.array_equal(np.concatenate([p[0] for p in parts]), whole)
    assert np.array_equal(np.concatenate([p[1] for p in parts]), whole_cov)


def test_local_level_filter_is_the_general_filter_and_settles_at_the_closed_form_gain():
    q, r = 0.01, 0.5
    zs = np.random.default_rng(10).normal(0, 1, 300)
    ours = LocalLevelFilter(q, r).update(zs)
    general, covs = KalmanFilter(x0=[zs[0]], P0=[[r]], F=[[1.0]], Q=[[q]], H=[[1.0]], R=[[r]]).filter(zs[1:])
    assert np.allclose(ours[1:], general[:, 0], rtol=0, atol=1e-12) and ours[0] == zs[0]
    limit = steady_state_gain(q, r)
    assert (covs[-1, 0, 0] + 0 * q) / r == pytest.approx(limit, rel=1e-9)  # K = P/r at the limit
    assert equivalent_window(2 / 9) == pytest.approx(8.0)
    stream = LocalLevelFilter(q, r)
    chunked = np.concatenate([stream.update(zs[i:i + 11]) for i in range(0, 300, 11)])
    assert np.array_equal(chunked, ours)


def test_local_level_variance_matches_the_empirical_error_over_seeds():
    q, r, steps, seeds = 0.02, 0.3, 80, 600
    errors = np.empty(seeds)
    for seed in range(seeds):
        rng = np.random.default_rng(2000 + seed)
        truth = np.cumsum(rng.normal(0, np.sqrt(q), steps))
        z = truth + rng.normal(0, np.sqrt(r), steps)
        kf = LocalLevelFilter(q, r)
        # The first sample starts the filter at z1 with P = r: exactly the error it has then.
        errors[seed] = truth[-1] - kf.update(z)[-1]
    assert np.var(errors) == pytest.approx(kf.P, rel=0.15)  # 600 draws: ±6 % one standard error


def test_rts_smoother_has_smaller_variance_and_matches_its_error():
    F, Q, H, R = _constant_velocity()
    steps, seeds, middle = 40, 400, 20
    filtered_err, smoothed_err = np.empty((seeds, 2)), np.empty((seeds, 2))
    root_Q = np.linalg.cholesky(Q)
    for seed in range(seeds):
        rng = np.random.default_rng(3000 + seed)
        x, truth, zs = np.array([0.0, 1.0]), [], []
        for _ in range(steps):
            x = F @ x + root_Q @ rng.standard_normal(2)
            truth.append(x)
            zs.append(H @ x + rng.normal(0, np.sqrt(R[0, 0]), 1))
        states, covs = KalmanFilter(x0=[0.0, 1.0], P0=np.zeros((2, 2)), F=F, Q=Q, H=H, R=R).filter(zs)
        smooth, smooth_covs = rts_smooth(states, covs, F, Q)
        filtered_err[seed] = truth[middle] - states[middle]
        smoothed_err[seed] = truth[middle] - smooth[middle]
    assert np.all(np.diag(smooth_covs[middle]) < np.diag(covs[middle]))
    assert np.allclose(np.var(smoothed_err, axis=0), np.diag(smooth_covs[middle]), rtol=0.2)
    assert np.allclose(smooth[-1], states[-1])  # the last sample has no future to use


def test_constant_velocity_filter_is_the_general_filter_written_out():
    z = np.random.default_rng(11).normal(size=400)
    fast = ConstantVelocityFilter(q=100.0, r=1.0, dt=0.05, rate_var=1e4)
    ours = fast.update(z)
    general, _ = KalmanFilter(x0=[z[0], 0.0], P0=np.diag([1.0, 1e4]), **fast.model()).filter(z[1:])
    assert ours[0] == z[0] and np.allclose(ours[1:], general[:, 0], rtol=0, atol=1e-12)
    stream = ConstantVelocityFilter(q=100.0, r=1.0, dt=0.05, rate_var=1e4)
    assert np.array_equal(np.concatenate([stream.update(z[i:i + 9]) for i in range(0, 400, 9)]), ours)
    # A ramp is followed without lag once the filter has settled (the local level lags it).
    ramp = 0.1 * np.arange(400.0)
    assert abs(ConstantVelocityFilter(1.0, 1.0, 0.05).update(ramp)[-1] - ramp[-1]) < 1e-3
    assert ramp[-1] - LocalLevelFilter(0.01, 1.0).update(ramp)[-1] > 0.5


def test_grid_bayes_reproduces_the_kalman_mean_and_variance():
    q, r = 0.05, 0.4
    rng = np.random.default_rng(12)
    truth = 3.0 + np.cumsum(rng.normal(0, np.sqrt(q), 10))
    zs = truth + rng.normal(0, np.sqrt(r), 10)
    grid = np.linspace(-5, 11, 4001)
    densities = grid_posterior(zs, q, r, grid, prior_mean=0.0, prior_var=1e4)  # an almost flat prior
    kf = LocalLevelFilter(q, r)  # starts at z1 with variance r: the flat-prior posterior
    estimates = kf.update(zs)
    summary = density_summary(grid, densities[-1])
    assert summary["mean"] == pytest.approx(estimates[-1], abs=1e-3)
    assert summary["var"] == pytest.approx(kf.P, rel=1e-3)
    # Linear-Gaussian: mean, mode and median coincide (to the grid's spacing, 0.004).
    assert abs(summary["mode"] - summary["mean"]) < 0.004 and abs(summary["median"] - summary["mean"]) < 0.004


def test_steady_start_makes_each_filter_one_fixed_linear_filter():
    from scipy.signal import lfilter

    q, r = 0.05, 1.0
    z = np.random.default_rng(13).normal(size=200)
    gain = steady_state_gain(q, r)
    level = LocalLevelFilter(q, r, steady_start=True).update(z)
    # x̂_k = x̂_{k−1} + K (z_k − x̂_{k−1}), started at z_0: an exponential average.
    expected, _ = lfilter([gain], [1.0, gain - 1.0], z[1:], zi=[(1.0 - gain) * z[0]])
    assert np.allclose(level[1:], expected, rtol=0, atol=1e-12)
    velocity = ConstantVelocityFilter(10.0, 1.0, 0.05, steady_start=True)
    velocity.update(z[:1])
    settled = velocity.state[2:]
    velocity.update(z[1:50])
    assert np.allclose(velocity.state[2:], settled, rtol=1e-9)  # P does not move: already settled
    model = velocity.model()
    riccati = steady_state_covariance(model["F"], model["Q"], model["H"], model["R"])
    assert np.allclose(riccati.ravel()[[0, 1, 3]], settled, rtol=1e-9)


@pytest.mark.parametrize("family,q", [("local level", 3.0), ("local level", 0.005),
                                      ("constant velocity", 3000.0), ("constant velocity", 0.3)])
def test_steady_filter_is_the_steady_start_filter(family, q):
    z = 2.0 + np.random.default_rng(14).normal(size=3000) + np.sin(np.arange(3000) / 3)
    if family == "local level":
        reference = LocalLevelFilter(q, 1.0, steady_start=True).update(z)
    else:
        reference = ConstantVelocityFilter(q, 1.0, 0.05, steady_start=True).update(z)
    assert np.allclose(steady_filter(family, q, 1.0, 0.05, z), reference, rtol=0, atol=1e-11)
    with pytest.raises(ValueError, match="family must be"):
        steady_filter("median", q, 1.0, 0.05, z)
