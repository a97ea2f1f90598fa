"""The SOC estimator's measurement update where the voltage is far from linear in SOC over the estimate's
spread: a point-mass update along SOC, Gaussian in the four other states given SOC, moment-matched back
to one Gaussian (a Rao-Blackwellised grid filter for one step).

Why: near a full LiFePO4 pack the OCV climbs ~6 V over the last 3 % of SOC (the exponential zone, eq. 9)
and is flat below it (~8 V per unit SOC). With an unknown resistance error ΔR (σ 0.03 ohm = 2.6 V at
88 A) and OCV offset d, a reading fits every SOC from the plateau up to where the knee exceeds it: the
posterior is one-sided, bounded above by the knee and wide below. A Gaussian update linearised at the
estimate (or over three sigma points, :meth:`SocEstimator.update`) sees, once its estimate strays into
the knee, only the knee's steep slope; it takes the SOC as pinned (σ 6 % -> 0.4 %) and then follows the
gradient, further up the knee, as the true voltage fails to fall as fast as the knee would.

Here the prior of SOC is laid on a grid over ±GRID_SIGMAS σ inside [0, 1], fine enough for the prior
(σ / PRIOR_STEPS_PER_SIGMA) and for the likelihood (neighbouring voltages within VOLTAGE_STEP_SHARE of
the measurement σ). Given SOC s_j the other states y = [b, d, ΔR, κ] are Gaussian (the prior's
conditional: mean m_y + P_ys (s_j - m_s)/P_ss, covariance C = P_yy - P_ys P_sy/P_ss) and the voltage is
linear in them (Jacobian H_j at the prior mean, as the linear update takes it), so each point has its
exact Kalman update and its likelihood N(V; μ_j, H_j C H_jᵀ + R). The weights prior × cell × likelihood
give the mixture, whose mean and covariance are the new estimate (the cells' own width adds w²/12).

One departure from the Gaussian prior's conditional: the SOC-offset covariance comes from voltage
readings (OCV(SOC) + d was read), so d's conditional mean follows the OCV curve through the estimate,
d̄ + (P_sd/P_ss)(OCV(s_j) - OCV(m_s))/OCV'(m_s), instead of its tangent. Along the tangent, points a
few σ away on the curved plateau would fit the reading worse than they do and be weighed down: the
mission's estimate (from 95 %) then claimed σ 2.1 % at 7.5 % off instead of 3.7 % at 6 %.
"""
from __future__ import annotations

import math
from typing import Callable

GRID_SIGMAS = 4.0
PRIOR_STEPS_PER_SIGMA = 4.0
VOLTAGE_STEP_SHARE = 0.5
# A floor on the step, (range / MAX_POINTS): bounds the cost where the slope is steepest.
MAX_POINTS = 400
OCV_PROBE = 1e-4

# point(s) -> (h, ∂h/∂SOC, ∂h/∂b, c i*): the measurement model at SOC s and the prior means of the
# other states, without d and ΔR i (added here), κ's share already in h and ∂h/∂b.
PointModel = Callable[[float], tuple[float, float, float, float]]


def soc_points(point: PointModel, soc: float, soc_std: float, voltage_std_v: float) -> list[float]:
    """Grid of SOC, top down, over ±GRID_SIGMAS σ inside [0, 1] (module docstring for the spacing)."""
    hi = min(soc + GRID_SIGMAS * soc_std, 1.0)
    lo = max(soc - GRID_SIGMAS * soc_std, 0.0)
    prior_step = soc_std / PRIOR_STEPS_PER_SIGMA
    floor_step = (hi - lo) / MAX_POINTS
    voltage_step = VOLTAGE_STEP_SHARE * voltage_std_v
    points = [hi]
    s = hi
    while s > lo:
        step = min(prior_step, voltage_step / max(abs(point(s)[1]), 1e-9))
        # The slope at the step's far end too: below the plateau it steepens downwards.
        step = min(step, voltage_step / max(abs(point(max(s - step, lo))[1]), 1e-9))
        s = max(s - max(step, floor_step), lo)
        points.append(s)
    return points


def grid_update(point: PointModel, ocv: Callable[[float], float], soc: float, cov: list[float],
                idx: tuple[tuple[int, ...], ...], y_mean: list[float], current_a: float,
                voltage_measured_v: float, r_meas: float) -> tuple[float, list[float], list[float]]:
    """(SOC, [b, d, ΔR, κ], covariance) after the reading ``voltage_measured_v`` (module docstring).

    ``cov`` is the prior covariance as the estimator keeps it (upper triangle, index ``idx``), ``soc`` and
    ``y_mean`` the prior means, ``current_a`` the offset-corrected current the ΔR term multiplies.
    """
    n = 4
    p_ss = cov[0]
    p_ys = [cov[idx[0][j + 1]] for j in range(n)]
    gain = [p_ys[j] / p_ss for j in range(n)]
    c = [[cov[idx[i + 1][j + 1]] - p_ys[i] * gain[j] for j in range(n)] for i in range(n)]
    offset, r_err = y_mean[1], y_mean[2]
    # d's conditional mean along the OCV curve, not its tangent (module docstring).
    lo, hi = max(soc - OCV_PROBE, 0.0), min(soc + OCV_PROBE, 1.0)
    ocv_mean = ocv(soc)
    ocv_slope = (ocv(hi) - ocv(lo)) / (hi - lo)
    # The voltage resolution: the measurement σ with the other states' share at the mean.
    _, _, h_b0, pol0 = point(soc)
    h0 = (h_b0 + r_err, 1.0, -current_a, -pol0)
    s0 = r_meas
    for i in range(n):
        for j in range(n):
            s0 += h0[i] * c[i][j] * h0[j]
    socs = soc_points(point, soc, math.sqrt(p_ss), math.sqrt(s0))
    m = len(socs)
    log_w = [0.0] * m
    posts: list[list[float]] = []
    us: list[list[float]] = []
    ss = [0.0] * m
    for k in range(m):
        s_k = socs[k]
        width = 0.5 * ((socs[k - 1] if k > 0 else s_k) - (socs[k + 1] if k + 1 < m else s_k))
        h, _, h_b, pol = point(s_k)
        jac = (h_b + r_err, 1.0, -current_a, -pol)
        ds = s_k - soc
        dy = [gain[j] * ds for j in range(n)]
        dy[1] = gain[1] * (ocv(s_k) - ocv_mean) / ocv_slope
        shift = 0.0
        for j in range(n):
            shift += jac[j] * dy[j]
        mu = h + offset - r_err * current_a + shift
        u = [0.0] * n
        s_var = r_meas
        for i in range(n):
            total = 0.0
            for j in range(n):
                total += c[i][j] * jac[j]
            u[i] = total
            s_var += jac[i] * total
        innovation = voltage_measured_v - mu
        log_w[k] = (-0.5 * ds * ds / p_ss + math.log(max(width, 1e-300)) - 0.5 * math.log(s_var)
                    - 0.5 * innovation * innovation / s_var)
        posts.append([y_mean[j] + dy[j] + u[j] * innovation / s_var for j in range(n)])
        us.append(u)
        ss[k] = s_var
    top = max(log_w)
    w = [math.exp(x - top) for x in log_w]
    total_w = sum(w)
    w = [x / total_w for x in w]
    soc_new = 0.0
    y_new = [0.0] * n
    for k in range(m):
        soc_new += w[k] * socs[k]
        for j in range(n):
            y_new[j] += w[k] * posts[k][j]
    full = [[0.0] * (n + 1) for _ in range(n + 1)]
    for i in range(n):
        for j in range(n):
            full[i + 1][j + 1] = c[i][j]
    for k in range(m):
        wk = w[k]
        ds = socs[k] - soc_new
        width = 0.5 * ((socs[k - 1] if k > 0 else socs[k]) - (socs[k + 1] if k + 1 < m else socs[k]))
        full[0][0] += wk * (ds * ds + width * width / 12.0)
        dy = [posts[k][j] - y_new[j] for j in range(n)]
        u = us[k]
        for i in range(n):
            full[0][i + 1] += wk * ds * dy[i]
            for j in range(i, n):
                full[i + 1][j + 1] += wk * (dy[i] * dy[j] - u[i] * u[j] / ss[k])
    out = [0.0] * len(cov)
    for i in range(n + 1):
        for j in range(i, n + 1):
            out[idx[i][j]] = full[i][j]
    return soc_new, y_new, out
