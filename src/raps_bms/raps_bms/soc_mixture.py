"""The SOC estimate where it is far from Gaussian: a Gaussian mixture along SOC, carried from update to
update (a Gaussian-sum filter), with one covariance shared by its components.

Why: near a full LiFePO4 pack the OCV climbs ~6 V over the last 3 % of SOC (the exponential zone,
eq. 9) and is flat below it (~6-8 V per unit SOC). A rest reading V = OCV(SOC) + d with the offset d
unknown (σ 0.5 V) fits every SOC from the plateau up to where the knee exceeds it: the posterior is
one-sided, cut by the knee above and wide below, and d given SOC follows the OCV curve. A Gaussian
summary of it cannot say so: it puts ~5 % of its mass above SOC 1 and regresses d on SOC with the
secant over its spread (1.3 times the OCV slope at its mean), and every update that lays it out again
(a grid update, or a linearised one) misfits the SOCs near the knee and applies the SOC 1 bound anew.
Measured on 20 packs drawn from the BMS's tolerances and started at 94-98 %
(src/raps_bms/test/near_full_diagnosis.py): the first grid updates at the first load moved the
estimate 0.4 σ away from the truth in 13 of 14 packs and cut σ by a quarter, time-mean NEES 2.9
against the 95 % band 0.48-1.71; carried as a mixture from the wake-up, 1.2.

The mixture: components j at SOC s_j with weight w_j and means y_j of [b, d, ΔR, κ]; all share one
covariance P over [δs, b, d, ΔR, κ] (δs: a component's own SOC spread; the estimator's layout, _IDX).
Prediction (coulomb counting, linear and the same for every component): s_j -= (i_m - b_j) dt/Q and
P = F P Fᵀ + Q (raps_bms.soc_covariance.propagate); the shifts are summed between two updates and
applied at the update (b_j does not change in between). Update: each component's Kalman update with
the measurement linearised at its own mean, its weight times its likelihood N(V; μ_j, S_j); the
components' updated covariances differ through their Jacobians and are averaged with the new weights
(assumption: one shared covariance, exact where the Jacobian is the same across the mixture, as the
offset, resistance and bias columns nearly are). Components whose weight falls below e^-PRUNE_LOG_WEIGHT
of the largest are dropped. The mixture's mean and covariance (its components' spread added to P)
are the estimate the BMS publishes.
"""
from __future__ import annotations

import math
from typing import Callable, Final

from raps_bms.battery_pack import BatteryParams
from raps_bms.soc_covariance import propagate
from raps_bms.soc_measurement import analytic_measurement

# Components laid out from a wake-up posterior or a Gaussian. With 20 the time-mean NEES of the tests'
# 20 packs is 1.21 near full and 0.67 mid-range; 12, 16 and 30 gave 1.19-1.37 and 0.60-0.78 (16: 87 %
# of the mid-range samples inside the band, where the test asks 90 %).
MIXTURE_POINTS: Final = 20
# A Gaussian is laid out over ±EXPAND_SIGMAS σ, a wake-up posterior between its SUPPORT_TAIL and
# 1 - SUPPORT_TAIL quantiles (a Gaussian's ±3.7 σ: its long tail down the plateau holds no components).
EXPAND_SIGMAS: Final = 4.0
SUPPORT_TAIL: Final = 1e-4
PRUNE_LOG_WEIGHT: Final = 25.0
N_STATES: Final = 5
_IDX: Final = tuple(tuple(min(i, j) * N_STATES - min(i, j) * (min(i, j) - 1) // 2 + abs(j - i) for j in range(N_STATES))
             for i in range(N_STATES))

# point(soc, bias) -> (h, ∂h/∂SOC, ∂h/∂b, c i*): the terminal voltage model at one component's SOC and
# offset, without d, ΔR i and κ's share (added here).
PointModel = Callable[[float, float], tuple[float, float, float, float]]


class SocMixture:
    """Components (SOC, log weight, means [b, d, ΔR, κ] four per component, flat), the shared covariance
    over [δs, b, d, ΔR, κ] (upper triangle), and the coulomb count not yet applied to the SOCs."""

    socs: list[float]
    log_weights: list[float]
    means: list[float]
    covariance: tuple[float, ...]
    counted_soc: float        # sum of i_m dt/Q since the SOCs were last moved
    bias_soc_per_a: float     # sum of dt/Q over the same steps (an offset b moves SOC by b times it)

    def __init__(self, socs: list[float], log_weights: list[float], means: list[float],
                 covariance: tuple[float, ...], counted_soc: float = 0.0, bias_soc_per_a: float = 0.0) -> None:
        self.socs = socs
        self.log_weights = log_weights
        self.means = means
        self.covariance = covariance
        self.counted_soc = counted_soc
        self.bias_soc_per_a = bias_soc_per_a


def expand(soc: float, y: list[float], covariance: tuple[float, ...], n: int) -> SocMixture:
    """A Gaussian (mean ``soc``, ``y``; covariance over [SOC, b, d, ΔR, κ]) laid on ``n`` SOCs over
    ±EXPAND_SIGMAS σ inside [0, 1], the other states' means its conditional ones, P their conditional
    covariance and the SOC cells' own width."""
    p_ss = covariance[0]
    std = math.sqrt(p_ss)
    lo, hi = max(soc - EXPAND_SIGMAS * std, 0.0), min(soc + EXPAND_SIGMAS * std, 1.0)
    step = (hi - lo) / (n - 1)
    socs = [lo + step * k for k in range(n)]
    gain = [covariance[_IDX[0][j + 1]] / p_ss for j in range(4)]
    log_weights = [-0.5 * (s - soc) * (s - soc) / p_ss for s in socs]
    means = [0.0] * (4 * n)
    for k in range(n):
        for j in range(4):
            means[4 * k + j] = y[j] + gain[j] * (socs[k] - soc)
    cov = [0.0] * len(covariance)
    cov[0] = step * step / 12.0
    for i in range(1, N_STATES):
        for j in range(i, N_STATES):
            cov[_IDX[i][j]] = covariance[_IDX[i][j]] - covariance[_IDX[0][i]] * covariance[_IDX[0][j]] / p_ss
    return SocMixture(socs, log_weights, means, tuple(cov))


def from_rest_reading(ocv: Callable[[float], float], rest_voltage_v: float, socs: list[float],
                      residuals: list[float], var_d: float, var_v: float,
                      other_variances: tuple[float, float, float]) -> SocMixture:
    """The wake-up posterior of a rest reading V = OCV(SOC) + d + noise (raps_bms.soc_estimator's
    initial_state_from_rest: d ~ N(0, ``var_d``), the reading's noise variance ``var_v``), laid on
    MIXTURE_POINTS SOCs between its SUPPORT_TAIL quantiles on the grid ``socs`` (``residuals`` = V - OCV
    there): d given SOC on the OCV curve (its share of the residual),
    its spread given SOC the reading's; ``other_variances`` those of b, ΔR and κ."""
    var = max(var_d + var_v, 1e-12)
    best = min(r * r for r in residuals)
    weights = [math.exp(-(r * r - best) / (2.0 * var)) for r in residuals]
    total = sum(weights)
    lo, hi, cumulative = socs[0], socs[-1], 0.0
    for x, w in zip(socs, weights):
        if cumulative <= SUPPORT_TAIL * total:
            lo = x
        cumulative += w
        if cumulative < (1.0 - SUPPORT_TAIL) * total:
            hi = x
    hi = max(hi, lo) + 1.0 / len(socs)
    n = MIXTURE_POINTS
    points = [lo + (hi - lo) * k / (n - 1) for k in range(n)]
    point_residuals = [rest_voltage_v - ocv(x) for x in points]
    share = var_d / var
    cov = [0.0] * (N_STATES * (N_STATES + 1) // 2)
    step = (hi - lo) / (n - 1)
    diagonal = (step * step / 12.0, other_variances[0], var_d * var_v / var, other_variances[1], other_variances[2])
    for i in range(N_STATES):
        cov[_IDX[i][i]] = diagonal[i]
    return SocMixture(points, [-(r * r - best) / (2.0 * var) for r in point_residuals],
                      [v for r in point_residuals for v in (0.0, share * r, 0.0, 0.0)], tuple(cov))


def predict(mixture: SocMixture, current_measured_a: float, k_q: float, noise: tuple[float, ...]) -> SocMixture:
    """Coulomb counting over one step (``k_q`` = dt/Q), the SOCs' shift summed until the next update."""
    return SocMixture(mixture.socs, mixture.log_weights, mixture.means, propagate(mixture.covariance, k_q, noise),
                      mixture.counted_soc + current_measured_a * k_q, mixture.bias_soc_per_a + k_q)


def update(mixture: SocMixture, params: BatteryParams | None, point: PointModel | None, current_measured_a: float,
           filtered_measured_a: float, bias_weight: float, voltage_measured_v: float,
           r_meas: float) -> SocMixture:
    """Every component's Kalman update with the reading, its weight times its likelihood (module
    docstring). The model: the Li-ion one of ``params`` (raps_bms.soc_measurement), else ``point``."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14 = mixture.covariance
    counted, per_a = mixture.counted_soc, mixture.bias_soc_per_a
    n = len(mixture.socs)
    socs = [0.0] * n
    log_weights = [0.0] * n
    means = [0.0] * (4 * n)
    gains = [0.0] * (6 * n)          # u = P Jᵀ (5) and S, per component
    resistance = 0.0
    if params is not None:
        resistance = params.internal_resistance_ohm
    for k in range(n):
        b = mixture.means[4 * k]
        d = mixture.means[4 * k + 1]
        r_err = mixture.means[4 * k + 2]
        kappa = mixture.means[4 * k + 3]
        s = mixture.socs[k] - counted + b * per_a
        clamped = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
        if params is not None:
            h, h_s, h_b, pol = analytic_measurement(params, clamped, b, current_measured_a, filtered_measured_a,
                                                    bias_weight)
            h_b += kappa * (h_b - resistance)
        else:
            assert point is not None
            h, h_s, h_b, pol = point(clamped, b)
        current = current_measured_a - b
        mu = h - kappa * pol + d - r_err * current
        # Beyond SOC 1 (or 0) the model is held at the bound: flat in SOC.
        j0 = h_s if s == clamped else 0.0
        j1 = h_b + r_err
        j3 = -current
        j4 = -pol
        u0 = c0 * j0 + c1 * j1 + c2 + c3 * j3 + c4 * j4
        u1 = c1 * j0 + c5 * j1 + c6 + c7 * j3 + c8 * j4
        u2 = c2 * j0 + c6 * j1 + c9 + c10 * j3 + c11 * j4
        u3 = c3 * j0 + c7 * j1 + c10 + c12 * j3 + c13 * j4
        u4 = c4 * j0 + c8 * j1 + c11 + c13 * j3 + c14 * j4
        s_var = r_meas + j0 * u0 + j1 * u1 + u2 + j3 * u3 + j4 * u4
        innovation = voltage_measured_v - mu
        g = innovation / s_var
        log_weights[k] = mixture.log_weights[k] - 0.5 * math.log(s_var) - 0.5 * innovation * g
        socs[k] = s + u0 * g
        means[4 * k] = b + u1 * g
        means[4 * k + 1] = d + u2 * g
        means[4 * k + 2] = r_err + u3 * g
        means[4 * k + 3] = kappa + u4 * g
        gains[6 * k] = u0
        gains[6 * k + 1] = u1
        gains[6 * k + 2] = u2
        gains[6 * k + 3] = u3
        gains[6 * k + 4] = u4
        gains[6 * k + 5] = s_var
    top = max(log_weights)
    keep = [k for k in range(n) if log_weights[k] > top - PRUNE_LOG_WEIGHT]
    weights = [math.exp(log_weights[k] - top) for k in keep]
    total = sum(weights)
    # The components' updated covariances P - u uᵀ/S, averaged with the new weights.
    shared = [c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14]
    for w, k in zip(weights, keep):
        f = w / (total * gains[6 * k + 5])
        u = gains[6 * k:6 * k + 5]
        for i in range(N_STATES):
            fu = f * u[i]
            for j in range(i, N_STATES):
                shared[_IDX[i][j]] -= fu * u[j]
    return SocMixture([socs[k] for k in keep], [log_weights[k] - top for k in keep],
                      [means[4 * k + j] for k in keep for j in range(4)], tuple(shared))


def summary(mixture: SocMixture) -> tuple[list[float], tuple[float, ...]]:
    """The mixture's mean [SOC, b, d, ΔR, κ] and covariance (upper triangle), the coulomb count applied."""
    n = len(mixture.socs)
    top = max(mixture.log_weights)
    weights = [math.exp(x - top) for x in mixture.log_weights]
    total = sum(weights)
    points: list[list[float]] = []
    for k in range(n):
        b = mixture.means[4 * k]
        points.append([mixture.socs[k] - mixture.counted_soc + b * mixture.bias_soc_per_a, b,
                       mixture.means[4 * k + 1], mixture.means[4 * k + 2], mixture.means[4 * k + 3]])
    mean = [0.0] * N_STATES
    for k in range(n):
        w = weights[k] / total
        for i in range(N_STATES):
            mean[i] += w * points[k][i]
    cov = list(mixture.covariance)
    for k in range(n):
        w = weights[k] / total
        x = points[k]
        for i in range(N_STATES):
            di = x[i] - mean[i]
            for j in range(i, N_STATES):
                cov[_IDX[i][j]] += w * di * (x[j] - mean[j])
    return mean, tuple(cov)
