"""The SOC estimator's measurement model of the Li-ion pack: the terminal voltage the BMS's datasheet model
(raps_bms.battery_pack, eq. 9/10) predicts at a SOC and current-sensor offset, with its exact partial
derivatives; shared by the Gaussian update (raps_bms.soc_estimator) and the mixture's
(raps_bms.soc_mixture), which evaluates it once per component.
"""
from __future__ import annotations

import math

from raps_bms.battery_pack import BatteryParams


def analytic_measurement(p: BatteryParams, soc: float, bias_a: float, current_measured_a: float,
                         filtered_measured_a: float, bias_weight: float) -> tuple[float, float, float, float]:
    """Eq. 9/10 minus R i at (soc, bias), its exact partial derivatives by SOC and by bias, and the
    polarisation voltage c(it) i* (the term κ scales).

    With it = Q (1 - SOC), i = i_m - b, i* = F - w b (F the low-passed measured current, w the
    low-passed unit step: exact for an offset constant since the start) and c(it) the polarisation
    coefficient of the i* branch: V = E0 - K Q it/(Q - it) + A exp(-B it) - c(it) i* - R i, so
    dV/dit = -K Q^2/(Q - it)^2 - A B exp(-B it) - c'(it) i*, dV/dSOC = -Q dV/dit and
    dV/db = c(it) w + R. SOC is clamped to [0.5 %, 1] as in BatteryPack.terminal_voltage_v.
    """
    q = p.capacity_ah
    current = current_measured_a - bias_a
    filtered = filtered_measured_a - bias_weight * bias_a
    # min(max(soc, 0.005), 1.0) without two builtin calls: this runs several times an update.
    soc_c = 0.005 if soc < 0.005 else (1.0 if soc > 1.0 else soc)
    it = q * (1.0 - soc_c)
    q_left = q - it
    c_discharge = p.k_ohm * q / q_left
    exp_term = p.a_v * math.exp(-p.b_per_ah * it)
    if filtered >= 0.0:
        c_pol = c_discharge
        dc_dit = c_discharge / q_left
    else:
        q_charge = it + 0.1 * q
        c_pol = p.k_ohm * q / q_charge
        dc_dit = -c_pol / q_charge
    r = p.internal_resistance_ohm
    h = p.e0_v - c_discharge * it + exp_term - c_pol * filtered - r * current
    dh_dit = -c_discharge * q / q_left - p.b_per_ah * exp_term - dc_dit * filtered
    # Below the 0.5 % clamp the model is flat in SOC, as the central difference saw it.
    h_s = -q * dh_dit if soc >= 0.005 else 0.0
    return h, h_s, c_pol * bias_weight + r, c_pol * filtered


def curvature_variance(x: float, lo: float, hi: float, h0: float, h_lo: float, h_hi: float) -> float:
    """The spread of h about its secant over three points x, lo < x < hi, with the unscented weights
    (2/3 at x, 1/6 at each end): what a linearised update over that span leaves out."""
    slope = (h_hi - h_lo) / (hi - lo)
    mean = 2.0 / 3.0 * h0 + (h_hi + h_lo) / 6.0
    e0, e_hi, e_lo = h0 - mean, h_hi - mean - slope * (hi - x), h_lo - mean - slope * (lo - x)
    return 2.0 / 3.0 * e0 * e0 + (e_hi * e_hi + e_lo * e_lo) / 6.0
