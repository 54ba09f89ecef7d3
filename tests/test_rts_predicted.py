"""The one RTS backward pass with the filter's own predictions (kalman.rts_smooth_predicted): it is
rts_smooth when the predictions are the linear ones, and its ``singular`` switch is a least-squares
gain for a predicted covariance without an inverse. The landmark fixes' smoother uses it."""

import numpy as np
import pytest

from pdr_lib.signal.kalman import KalmanFilter, rts_smooth, rts_smooth_predicted


def random_run(rng, n=60, dim=4, m=2):
    """A linear filter's run on random measurements: filtered states and covariances, F, Q."""
    F = np.eye(dim) + 0.1 * rng.normal(size=(dim, dim))
    A = rng.normal(size=(dim, dim))
    Q = 0.05 * A @ A.T + 1e-3 * np.eye(dim)
    H = rng.normal(size=(m, dim))
    kf = KalmanFilter(rng.normal(size=dim), np.eye(dim), H=H, R=0.2 * np.eye(m))
    states, covariances = [kf.x.copy()], [kf.P.copy()]
    for _ in range(n - 1):
        kf.predict(F=F, Q=Q)
        kf.update(rng.normal(size=m))
        states.append(kf.x.copy())
        covariances.append(kf.P.copy())
    return np.array(states), np.array(covariances), F, Q


def linear_predictions(states, covariances, F, Q):
    x_pred = [states[0]] + [F @ x for x in states[:-1]]
    P_pred = [covariances[0]] + [F @ P @ F.T + Q for P in covariances[:-1]]
    return [F] * len(states), np.array(x_pred), np.array(P_pred)


@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_with_the_linear_predictions_it_is_rts_smooth_bit_for_bit(seed):
    states, covariances, F, Q = random_run(np.random.default_rng(seed))
    expected = rts_smooth(states, covariances, F, Q)
    got = rts_smooth_predicted(states, covariances, *linear_predictions(states, covariances, F, Q))
    for a, b in zip(got, expected):
        np.testing.assert_array_equal(a, b)
    # the least-squares gain is the same gain, to rounding, when P⁻ has an inverse
    lstsq = rts_smooth_predicted(states, covariances, *linear_predictions(states, covariances, F, Q),
                                 singular=True)
    for a, b in zip(lstsq, expected):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    assert not np.allclose(expected[0], states)  # the smoother did change the run


def test_the_filters_own_predictions_are_not_the_recomputed_ones():
    # An extended filter predicts x⁻ by its non-linear model, not F x̂: rts_smooth (which recomputes
    # F x̂) then smooths towards a prediction the filter never made.
    rng = np.random.default_rng(9)
    states, covariances, F, Q = random_run(rng)
    transitions, x_pred, P_pred = linear_predictions(states, covariances, F, Q)
    x_pred[1:] += 0.3 * np.sin(states[:-1])  # a non-linear part of the motion model
    own = rts_smooth_predicted(states, covariances, transitions, x_pred, P_pred)[0]
    recomputed = rts_smooth(states, covariances, F, Q)[0]
    assert np.abs(own - recomputed).max() > 0.01
    np.testing.assert_array_equal(own[-1], states[-1])  # the last row is the filter's


def test_a_singular_predicted_covariance_needs_the_least_squares_gain():
    # A direction no noise entered (a state kept exactly): P⁻ is singular; solve refuses, lstsq does not.
    states = np.array([[0.0, 1.0], [0.5, 1.0], [1.0, 1.0]])
    covariances = np.array([np.diag([1.0, 0.0])] * 3)
    F = np.eye(2)
    transitions, x_pred, P_pred = linear_predictions(states, covariances, F, np.diag([0.1, 0.0]))
    with pytest.raises(np.linalg.LinAlgError):
        rts_smooth_predicted(states, covariances, transitions, x_pred, P_pred)
    smoothed, smoothed_cov = rts_smooth_predicted(states, covariances, transitions, x_pred, P_pred,
                                                  singular=True)
    assert np.isfinite(smoothed).all() and np.isfinite(smoothed_cov).all()
    np.testing.assert_array_equal(smoothed[:, 1], 1.0)  # the kept state stays
