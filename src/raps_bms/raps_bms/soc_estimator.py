"""BMS SOC estimation: coulomb counting (seed 002 eq. 11) corrected by an EKF on the pack model.

State x = [SOC, b]: b is the current-sensor bias [A], so the filter integrates the corrected current
i_m - b and learns b from the voltage residual. Measurement: terminal voltage through the pack's own
model (eq. 9/10 with the filter's copy of i*, minus R i; Rint: OCV table minus R i). LiFePO4's flat OCV
(~17 V at rest from 90 % to 20 % SOC) makes the voltage a weak SOC sensor mid-range, so the filter leans on the model
for the i* polarisation; a model that ignored it would be off by K Q/(Q - it) i*, several volts.

A plain coulomb counter from the same measured current and the same initial estimate is carried along,
to show what the EKF corrects.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from raps_bms.battery_pack import BatteryPack

SOC_PROBE = 1e-4


@dataclass(frozen=True)
class EstimatorState:
    """EKF estimate, its covariance (p_ss, p_sb, p_bb), its i* copy, and the plain coulomb count."""

    soc: float
    bias_a: float
    p_ss: float
    p_sb: float
    p_bb: float
    filtered_current_a: float
    coulomb_soc: float

    @property
    def soc_std(self) -> float:
        return math.sqrt(max(self.p_ss, 0.0))


class SocEstimator:
    """Coulomb counting (eq. 11) + EKF on the pack model, from measured current and voltage."""

    ITERATIONS = 4

    def __init__(self, pack: BatteryPack, *, current_noise_std_a: float, voltage_noise_std_v: float,
                 initial_soc_std: float, initial_bias_std_a: float, bias_walk_std_a_per_sqrt_s: float,
                 voltage_model_std_v: float) -> None:
        self.pack = pack
        self.current_noise_std_a = current_noise_std_a
        self.voltage_noise_std_v = voltage_noise_std_v
        self.initial_soc_std = initial_soc_std
        self.initial_bias_std_a = initial_bias_std_a
        self.bias_walk_std_a_per_sqrt_s = bias_walk_std_a_per_sqrt_s
        self.voltage_model_std_v = voltage_model_std_v
        self._capacity_c = pack.params.capacity_c

    def initial_state(self, soc_estimate: float) -> EstimatorState:
        soc = min(max(soc_estimate, 0.0), 1.0)
        return EstimatorState(soc=soc, bias_a=0.0, p_ss=self.initial_soc_std ** 2, p_sb=0.0,
                              p_bb=self.initial_bias_std_a ** 2, filtered_current_a=0.0, coulomb_soc=soc)

    def _measurement(self, soc: float, bias_a: float, current_measured_a: float, filtered_prev_a: float,
                     dt_s: float) -> tuple[float, float, float]:
        """Predicted terminal voltage and its derivatives by SOC and by bias (central differences)."""
        h = self._voltage(soc, bias_a, current_measured_a, filtered_prev_a, dt_s)
        hi, lo = min(soc + SOC_PROBE, 1.0), max(soc - SOC_PROBE, 0.0)
        h_s = (self._voltage(hi, bias_a, current_measured_a, filtered_prev_a, dt_s)
               - self._voltage(lo, bias_a, current_measured_a, filtered_prev_a, dt_s)) / (hi - lo)
        h_b = (self._voltage(soc, bias_a + 0.5, current_measured_a, filtered_prev_a, dt_s)
               - self._voltage(soc, bias_a - 0.5, current_measured_a, filtered_prev_a, dt_s))
        return h, h_s, h_b

    def _voltage(self, soc: float, bias_a: float, current_measured_a: float, filtered_prev_a: float,
                 dt_s: float) -> float:
        current = current_measured_a - bias_a
        g, b = self.pack.filter_gains(dt_s)
        return self.pack.terminal_voltage_v(soc, current, g * filtered_prev_a + b * current)

    def step(self, state: EstimatorState, current_measured_a: float, voltage_measured_v: float,
             dt_s: float) -> EstimatorState:
        """Predict by coulomb counting with the bias-corrected current, correct with the voltage."""
        k_q = dt_s / self._capacity_c
        corrected = current_measured_a - state.bias_a
        soc_pred = state.soc - corrected * k_q
        # F = [[1, k_q], [0, 1]]: SOC moves by +k_q per ampere of bias, since it is subtracted.
        q_ss = (self.current_noise_std_a * k_q) ** 2
        q_bb = self.bias_walk_std_a_per_sqrt_s ** 2 * dt_s
        p_ss = state.p_ss + 2.0 * k_q * state.p_sb + k_q * k_q * state.p_bb + q_ss
        p_sb = state.p_sb + k_q * state.p_bb
        p_bb = state.p_bb + q_bb

        # Current noise reaches the voltage through R; the model-error term keeps the filter from
        # believing a sensor more than the model the measurement is read through.
        r_meas = (self.voltage_noise_std_v ** 2 + self.voltage_model_std_v ** 2
                  + (self.pack.params.internal_resistance_ohm * self.current_noise_std_a) ** 2)
        x_s, x_b = min(max(soc_pred, 0.0), 1.0), state.bias_a
        # Iterated EKF (Gauss-Newton on the measurement): the OCV slope changes a hundredfold between
        # the exponential zone near SOC 1 and the flat LiFePO4 plateau, so one linearisation at the
        # prediction can claim far more certainty than the measurement carries.
        for _ in range(self.ITERATIONS):
            h, h_s, h_b = self._measurement(x_s, x_b, current_measured_a, state.filtered_current_a, dt_s)
            s = h_s * h_s * p_ss + 2.0 * h_s * h_b * p_sb + h_b * h_b * p_bb + r_meas
            k_s = (p_ss * h_s + p_sb * h_b) / s
            k_b = (p_sb * h_s + p_bb * h_b) / s
            innovation = voltage_measured_v - h - h_s * (soc_pred - x_s) - h_b * (state.bias_a - x_b)
            new_s = min(max(soc_pred + k_s * innovation, 0.0), 1.0)
            new_b = state.bias_a + k_b * innovation
            converged = abs(new_s - x_s) < 1e-6 and abs(new_b - x_b) < 1e-4
            x_s, x_b = new_s, new_b
            if converged:
                break
        soc_new, bias_new = x_s, x_b
        a_ss = 1.0 - k_s * h_s
        p_ss_new = a_ss * p_ss - k_s * h_b * p_sb
        p_sb_new = a_ss * p_sb - k_s * h_b * p_bb
        p_bb_new = p_bb - k_b * (h_s * p_sb + h_b * p_bb)

        g, b = self.pack.filter_gains(dt_s)
        corrected_new = current_measured_a - bias_new
        return EstimatorState(
            soc=soc_new, bias_a=bias_new, p_ss=p_ss_new, p_sb=p_sb_new, p_bb=p_bb_new,
            filtered_current_a=g * state.filtered_current_a + b * corrected_new,
            coulomb_soc=state.coulomb_soc - current_measured_a * k_q)

