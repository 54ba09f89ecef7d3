"""The Kalman filter of chapter 3.2: closed form = recursive form; covariance matches the error."""

import numpy as np
import pytest

from pdr_lib.kalman import KalmanFilter, fuse, fuse_recursive, wrap_angle_residual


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


def test_covariance_matches_empirical_error_constant_velocity():
    dt, steps, seeds = 0.1, 60, 400
    F = np.array([[1, dt], [0, 1]])
    q = 0.5
    Q = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    H = np.array([[1.0, 0.0]])
    R = np.array([[0.3**2]])
    errors = []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        x = np.array([0.0, 1.0])
        kf = KalmanFilter(x0=[0.0, 1.0], P0=np.zeros((2, 2)), F=F, Q=Q, H=H, R=R)
        for _ in range(steps):
            x = F @ x + rng.multivariate_normal([0, 0], Q)
            z = H @ x + rng.normal(0, 0.3, 1)
            kf.predict()
            kf.update(z)
        errors.append(x - kf.x)
        P = kf.P
    empirical = np.cov(np.array(errors).T)
    # 400 draws: each variance is within ~±15 % of the true one with high probability.
    assert np.allclose(np.diag(empirical), np.diag(P), rtol=0.2)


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
