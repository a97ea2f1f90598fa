"""The mixture along SOC (raps_bms.soc_mixture) against the Kalman update where the model is linear, its
posterior bounded by the knee where it is not, and its wake-up form against the Gaussian wake-up."""
import numpy as np
import pytest

from raps_bms import soc_mixture
from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import Bms, BmsParams
from raps_bms.soc_estimator import _IDX, N_STATES


def packed(matrix):
    return tuple(float(matrix[i][j]) for i in range(N_STATES) for j in range(i, N_STATES))


def unpacked(cov):
    return np.array([[cov[_IDX[i][j]] for j in range(N_STATES)] for i in range(N_STATES)])


def prior():
    """A correlated covariance with the estimator's scales (σ 3 % SOC, 1 A, 0.5 V, 0.01 ohm, 0.1)."""
    a = np.random.default_rng(3).normal(size=(N_STATES, N_STATES))
    c = a @ a.T + np.eye(N_STATES)
    std = np.array([0.03, 1.0, 0.5, 0.01, 0.1]) / np.sqrt(np.diag(c))
    return c * np.outer(std, std)


def test_mixture_update_is_the_kalman_update_for_a_linear_model():
    """h = 660 + 18 (s - 0.5) - 0.2 b + d - ΔR i - 1.5 κ: a Gaussian laid out as a mixture and updated
    component by component is the Kalman posterior, predicted first (to the layout's quadrature: 20
    components over ±4 σ, the mean within 0.01 σ)."""
    p = prior()
    mean = np.array([0.5, 1.0, 0.1, 0.0, 0.0])
    current, r, v, k_q = 40.0, 0.3, 661.0, 1e-4
    noise = (1e-8, 1e-4, 1e-4, 1e-8, 1e-6)

    def point(s, b):
        return 660.0 + 18.0 * (s - 0.5) - 0.2 * b, 18.0, -0.2, 1.5

    mixture = soc_mixture.expand(0.5, list(mean[1:]), packed(p), 20, 0.5)
    # The prediction as the estimator makes it: the summary propagated step by step, the mixture's
    # SOCs and shared covariance moved at the update (soc_mixture.prior_covariance).
    f = np.eye(N_STATES)
    f[0, 1] = k_q
    p_pred = f @ p @ f.T + np.diag(noise)
    shared = soc_mixture.prior_covariance(mixture, packed(p_pred), k_q)
    mixture, soc_k = soc_mixture.update(mixture, shared, current * k_q, k_q, None, point, current, 0.0, 0.0, v, r,
                                        0.5 - current * k_q)
    cov_k = mixture.summary_covariance
    # The Kalman filter: F = I + k_q e_SOC e_bᵀ, SOC -= (i - b) k_q, then the update.
    x = mean.copy()
    x[0] -= (current - x[1]) * k_q
    p = p_pred
    h = np.array([18.0, -0.2, 1.0, -current, -1.5])
    predicted = 660.0 + 18.0 * (x[0] - 0.5) - 0.2 * x[1] + x[2] - x[3] * current - 1.5 * x[4]
    s = h @ p @ h + r
    k = p @ h / s
    kalman_mean = x + k * (v - predicted)
    kalman_cov = p - np.outer(k, k) * s
    assert np.all(np.abs(np.array(soc_k) - kalman_mean) <= 0.01 * np.sqrt(np.diag(p)))
    assert np.sqrt(np.diag(unpacked(cov_k))) == pytest.approx(np.sqrt(np.diag(kalman_cov)), rel=0.01)


def test_mixture_posterior_is_bounded_by_the_knee():
    """A reading that fits the plateau and not the knee (h flat below 0.97, 250 V per unit above): the
    posterior lies below the knee and keeps the plateau's width instead of the knee's."""
    p = np.diag([0.05 ** 2, 1e-6, 0.25, 1e-8, 1e-8])

    def point(s, b):
        return 690.0 + 6.0 * (s - 0.9) + 250.0 * max(s - 0.97, 0.0), 6.0 + (250.0 if s > 0.97 else 0.0), 0.2, 0.0

    mixture = soc_mixture.expand(0.97, [0.0, 0.0, 0.0, 0.0], packed(p), 20, 0.97)
    mixture, soc = soc_mixture.update(mixture, mixture.covariance, 0.0, 0.0, None, point, 40.0, 0.0, 0.0,
                                      690.0 + 6.0 * 0.02, 0.3, 0.97)
    cov = mixture.summary_covariance
    assert soc[0] < 0.95
    assert 0.02 < np.sqrt(cov[0]) < 0.05


@pytest.mark.parametrize("soc", [0.5, 0.95, 0.99])
def test_wake_up_mixture_has_the_wake_up_posterior_moments(soc):
    """From the rest reading the mixture is the posterior the Gaussian wake-up estimate summarises: the
    same mean (to a tenth of its σ) and σ (to 10 %), and the negative SOC-offset covariance."""
    bms = Bms(BatteryParams(initial_soc=soc), BmsParams())
    est = bms.estimator
    state = est.initial_state_from_rest(bms.rest_voltage_reading_v(bms.pack.initial_state()))
    mean, cov = soc_mixture.summary(state.mixture)
    assert mean[0] == pytest.approx(state.soc, abs=0.1 * state.soc_std)
    assert np.sqrt(cov[0]) == pytest.approx(state.soc_std, rel=0.1)
    assert cov[_IDX[0][2]] < 0.0
