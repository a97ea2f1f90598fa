"""The grid update (raps_bms.soc_grid) against the Kalman update where the model is linear, and its
posterior bounded by the knee where it is not."""
import numpy as np
import pytest

from raps_bms.soc_estimator import _IDX, N_STATES
from raps_bms.soc_grid import grid_update


def packed(matrix):
    return [float(matrix[i][j]) for i in range(N_STATES) for j in range(i, N_STATES)]


def prior():
    """A correlated covariance with the estimator's scales (σ 3 % SOC, 1 A, 0.5 V, 0.01 ohm, 0.1)."""
    a = np.random.default_rng(3).normal(size=(N_STATES, N_STATES))
    c = a @ a.T + np.eye(N_STATES)
    std = np.array([0.03, 1.0, 0.5, 0.01, 0.1]) / np.sqrt(np.diag(c))
    return c * np.outer(std, std)


def test_grid_update_is_the_kalman_update_for_a_linear_model():
    """h = 660 + 18 (s - 0.5) - 0.2 b + d - ΔR i - 1.5 κ: every grid point's update is exact and the
    mixture of Gaussians with a linear mean is the Kalman posterior (to the grid's quadrature)."""
    p = prior()
    mean = np.array([0.5, 1.0, 0.1, 0.0, 0.0])
    current = 40.0

    def point(s):
        return 660.0 + 18.0 * (s - 0.5) - 0.2 * mean[1], 18.0, -0.2, 1.5

    h = np.array([18.0, -0.2, 1.0, -current, -1.5])
    r = 0.3
    v = 661.0
    predicted = 660.0 - 0.2 * mean[1] + mean[2] - mean[3] * current
    s = h @ p @ h + r
    k = p @ h / s
    kalman_mean = mean + k * (v - predicted)
    kalman_cov = p - np.outer(k, k) * s
    soc, y, cov = grid_update(point, lambda s: 18.0 * s, 0.5, packed(p), _IDX, list(mean[1:]), current, v, r)
    grid_cov = np.array([[cov[_IDX[i][j]] for j in range(N_STATES)] for i in range(N_STATES)])
    assert np.all(np.abs(np.concatenate([[soc], y]) - kalman_mean) <= 1e-3 * np.sqrt(np.diag(p)))
    assert np.sqrt(np.diag(grid_cov)) == pytest.approx(np.sqrt(np.diag(kalman_cov)), rel=0.01)


def test_grid_posterior_is_bounded_by_the_knee():
    """A reading that fits the plateau and not the knee (h flat below 0.97, 250 V per unit above):
    the posterior lies below the knee and keeps the plateau's width instead of the knee's."""
    p = np.diag([0.05 ** 2, 1e-6, 0.25, 1e-8, 1e-8])

    def point(s):
        return 690.0 + 6.0 * (s - 0.9) + 250.0 * max(s - 0.97, 0.0), 6.0 + (250.0 if s > 0.97 else 0.0), 0.2, 0.0

    soc, _, cov = grid_update(point, lambda s: point(s)[0], 0.97, packed(p), _IDX, [0.0, 0.0, 0.0, 0.0], 40.0, 690.0 + 6.0 * 0.02, 0.3)
    assert soc < 0.95
    assert 0.02 < np.sqrt(cov[0]) < 0.05
