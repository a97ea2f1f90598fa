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
against the 95 % band 0.48-1.71; carried as a mixture from the wake-up, 1.15.

The mixture: components j at SOC s_j with weight w_j and means y_j of [b, d, ΔR, κ]; all share one
covariance P over [δs, b, d, ΔR, κ] (δs: a component's own SOC spread; the estimator's layout, _IDX).
Prediction (coulomb counting, linear and the same for every component): s_j -= (i_m - b_j) dt/Q and
P = F P Fᵀ + Q, applied at the next update from the sums since (b_j does not change in between;
:func:`prior_covariance`), so a step between two voltage readings costs the mixture nothing.
Update: each component's Kalman update with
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

# Components laid out from a wake-up posterior or a Gaussian. Time-mean NEES of the tests' 20 packs near
# full / mid-range (share of the mid-range samples inside the band): 12 components 1.33 / 0.66 (92 %),
# 16 1.15 / 0.69 (93 %), 20 1.21 / 0.67 (93 %); the cost is about proportional.
MIXTURE_POINTS: Final = 16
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
    """Components (SOC, log weight, means [b, d, ΔR, κ] four per component, flat) and their shared
    covariance over [δs, b, d, ΔR, κ] (upper triangle) as of the last update, with the estimate's
    covariance and coulomb count then (:func:`prior_covariance`: the steps since, applied at the next)."""

    socs: list[float]
    log_weights: list[float]
    means: list[float]
    covariance: tuple[float, ...]
    summary_covariance: tuple[float, ...]
    coulomb_soc: float

    def __init__(self, socs: list[float], log_weights: list[float], means: list[float],
                 covariance: tuple[float, ...], summary_covariance: tuple[float, ...], coulomb_soc: float) -> None:
        self.socs = socs
        self.log_weights = log_weights
        self.means = means
        self.covariance = covariance
        self.summary_covariance = summary_covariance
        self.coulomb_soc = coulomb_soc


def expand(soc: float, y: list[float], covariance: tuple[float, ...], n: int, coulomb_soc: float) -> SocMixture:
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
    return SocMixture(socs, log_weights, means, tuple(cov), covariance, coulomb_soc)


def from_rest_reading(ocv: Callable[[float], float], rest_voltage_v: float, socs: list[float],
                      residuals: list[float], var_d: float, var_v: float,
                      other_variances: tuple[float, float, float], summary_covariance: tuple[float, ...],
                      coulomb_soc: float) -> SocMixture:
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
                      [v for r in point_residuals for v in (0.0, share * r, 0.0, 0.0)], tuple(cov),
                      summary_covariance, coulomb_soc)


def prior_covariance(mixture: SocMixture, summary_covariance: tuple[float, ...], bias_soc_per_a: float) -> tuple[float, ...]:
    """The shared covariance after the steps since the last update, from the estimate's covariance then
    and now (``summary_covariance``, propagated step by step by the Gaussian prediction): coulomb
    counting is one linear map F for the whole mixture (F = I + ``bias_soc_per_a`` e_SOC e_bᵀ, the sum
    of dt/Q) plus noise, so P_now - F P_then Fᵀ is the noise, the same for the shared part."""
    zero = (0.0, 0.0, 0.0, 0.0, 0.0)
    shared = propagate(mixture.covariance, bias_soc_per_a, zero)
    then = propagate(mixture.summary_covariance, bias_soc_per_a, zero)
    return tuple(shared[i] + summary_covariance[i] - then[i] for i in range(len(shared)))


def update(mixture: SocMixture, covariance: tuple[float, ...], counted_soc: float, bias_soc_per_a: float,
           params: BatteryParams | None, point: PointModel | None, current_measured_a: float,
           filtered_measured_a: float, bias_weight: float, voltage_measured_v: float, r_meas: float,
           coulomb_soc: float) -> tuple[SocMixture, list[float]]:
    """Every component's Kalman update with the reading, its weight times its likelihood (module
    docstring), after the steps since the last update (``counted_soc``: the sum of i_m dt/Q,
    ``bias_soc_per_a`` of dt/Q; ``covariance`` the shared one then, :func:`prior_covariance`). The
    model: the Li-ion one of ``params`` (raps_bms.soc_measurement), else ``point``. The new mixture and
    its mean (its covariance: ``summary_covariance``)."""
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14 = covariance
    counted, per_a = counted_soc, bias_soc_per_a
    n = len(mixture.socs)
    socs = [0.0] * n
    log_weights = [0.0] * n
    means = [0.0] * (4 * n)
    # The components' updated covariances P - u uᵀ/S averaged with the new weights, summed as they come:
    # a_ij = sum of exp(log w_k - top) u_i u_j / S_k, rescaled whenever the running top rises.
    top = -math.inf
    total = 0.0
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = a8 = a9 = a10 = a11 = a12 = a13 = a14 = 0.0
    r_floor = max(r_meas, 1e-12)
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
        if not s_var >= r_floor:       # at least R for a covariance; rounding of a wide prior aside
            s_var = r_floor
        innovation = voltage_measured_v - mu
        g = innovation / s_var
        log_weights[k] = mixture.log_weights[k] - 0.5 * math.log(s_var) - 0.5 * innovation * g
        socs[k] = s + u0 * g
        means[4 * k] = b + u1 * g
        means[4 * k + 1] = d + u2 * g
        means[4 * k + 2] = r_err + u3 * g
        means[4 * k + 3] = kappa + u4 * g
        lw = log_weights[k]
        if lw > top:
            scale = math.exp(top - lw) if top > -math.inf else 0.0
            total *= scale
            a0 *= scale; a1 *= scale; a2 *= scale; a3 *= scale; a4 *= scale
            a5 *= scale; a6 *= scale; a7 *= scale; a8 *= scale; a9 *= scale
            a10 *= scale; a11 *= scale; a12 *= scale; a13 *= scale; a14 *= scale
            top = lw
        w = math.exp(lw - top)
        total += w
        f = w / s_var
        a0 += f * u0 * u0; a1 += f * u0 * u1; a2 += f * u0 * u2; a3 += f * u0 * u3; a4 += f * u0 * u4
        a5 += f * u1 * u1; a6 += f * u1 * u2; a7 += f * u1 * u3; a8 += f * u1 * u4
        a9 += f * u2 * u2; a10 += f * u2 * u3; a11 += f * u2 * u4
        a12 += f * u3 * u3; a13 += f * u3 * u4
        a14 += f * u4 * u4
    keep = [k for k in range(n) if log_weights[k] > top - PRUNE_LOG_WEIGHT]
    shared = (c0 - a0 / total, c1 - a1 / total, c2 - a2 / total, c3 - a3 / total, c4 - a4 / total,
              c5 - a5 / total, c6 - a6 / total, c7 - a7 / total, c8 - a8 / total, c9 - a9 / total,
              c10 - a10 / total, c11 - a11 / total, c12 - a12 / total, c13 - a13 / total, c14 - a14 / total)
    result = SocMixture([socs[k] for k in keep], [log_weights[k] - top for k in keep],
                        [means[4 * k + j] for k in keep for j in range(4)], shared, shared, coulomb_soc)
    mean, result.summary_covariance = summary(result)
    return result, mean


def summary(mixture: SocMixture, counted: float = 0.0, per_a: float = 0.0) -> tuple[list[float], tuple[float, ...]]:
    """The mixture's mean [SOC, b, d, ΔR, κ] and covariance (upper triangle), the components' SOCs moved
    by ``counted`` - b ``per_a`` (as :func:`update` does)."""
    n = len(mixture.socs)
    top = max(mixture.log_weights)
    means = mixture.means
    weights = [math.exp(x - top) for x in mixture.log_weights]
    total = sum(weights)
    m0 = m1 = m2 = m3 = m4 = 0.0
    for k in range(n):
        w = weights[k] / total
        b = means[4 * k]
        m0 += w * (mixture.socs[k] - counted + b * per_a)
        m1 += w * b
        m2 += w * means[4 * k + 1]
        m3 += w * means[4 * k + 2]
        m4 += w * means[4 * k + 3]
    c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14 = mixture.covariance
    for k in range(n):
        w = weights[k] / total
        b = means[4 * k]
        x0 = mixture.socs[k] - counted + b * per_a - m0
        x1 = b - m1
        x2 = means[4 * k + 1] - m2
        x3 = means[4 * k + 2] - m3
        x4 = means[4 * k + 3] - m4
        c0 += w * x0 * x0; c1 += w * x0 * x1; c2 += w * x0 * x2; c3 += w * x0 * x3; c4 += w * x0 * x4
        c5 += w * x1 * x1; c6 += w * x1 * x2; c7 += w * x1 * x3; c8 += w * x1 * x4
        c9 += w * x2 * x2; c10 += w * x2 * x3; c11 += w * x2 * x4
        c12 += w * x3 * x3; c13 += w * x3 * x4
        c14 += w * x4 * x4
    return [m0, m1, m2, m3, m4], (c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12, c13, c14)
