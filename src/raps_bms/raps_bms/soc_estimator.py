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


@dataclass
class EstimatorState:
    """EKF estimate, its covariance (p_ss, p_sb, p_bb), its i* copy, and the plain coulomb count."""

    soc: float
    bias_a: float
    p_ss: float
    p_sb: float
    p_bb: float
    filtered_current_a: float
    coulomb_soc: float

    # Written out (not generated) so that mypyc compiles it: see signals.py.
    def __init__(self, soc: float, bias_a: float, p_ss: float, p_sb: float, p_bb: float,
                 filtered_current_a: float, coulomb_soc: float) -> None:
        self.soc = soc
        self.bias_a = bias_a
        self.p_ss = p_ss
        self.p_sb = p_sb
        self.p_bb = p_bb
        self.filtered_current_a = filtered_current_a
        self.coulomb_soc = coulomb_soc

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
        self._params = pack.params
        # Current noise reaches the voltage through R; the model-error term keeps the filter from
        # believing a sensor more than the model the measurement is read through.
        self._r_meas = (voltage_noise_std_v ** 2 + voltage_model_std_v ** 2
                        + (pack.params.internal_resistance_ohm * current_noise_std_a) ** 2)
        self._analytic_model = pack.params.model == "shepherd"
        self._step_memo = (math.nan, math.nan, math.nan, math.nan)

    def initial_state(self, soc_estimate: float) -> EstimatorState:
        soc = min(max(soc_estimate, 0.0), 1.0)
        return EstimatorState(soc=soc, bias_a=0.0, p_ss=self.initial_soc_std ** 2, p_sb=0.0,
                              p_bb=self.initial_bias_std_a ** 2, filtered_current_a=0.0, coulomb_soc=soc)

    def _measurement_difference(self, soc: float, bias_a: float, current_measured_a: float,
                                filtered_prev_a: float, dt_s: float) -> tuple[float, float, float]:
        """Central differences of the pack's own terminal voltage (Rint: its OCV is a table)."""
        h = self._voltage(soc, bias_a, current_measured_a, filtered_prev_a, dt_s)
        hi, lo = min(soc + SOC_PROBE, 1.0), max(soc - SOC_PROBE, 0.0)
        h_s = (self._voltage(hi, bias_a, current_measured_a, filtered_prev_a, dt_s)
               - self._voltage(lo, bias_a, current_measured_a, filtered_prev_a, dt_s)) / (hi - lo)
        h_b = (self._voltage(soc, bias_a + 0.5, current_measured_a, filtered_prev_a, dt_s)
               - self._voltage(soc, bias_a - 0.5, current_measured_a, filtered_prev_a, dt_s))
        return h, h_s, h_b

    def _measurement_analytic(self, soc: float, bias_a: float, current_measured_a: float,
                              filtered_prev_a: float, dt_s: float) -> tuple[float, float, float]:
        """:meth:`_analytic` with the filter gains of a step of ``dt_s``."""
        g, b = self.pack.filter_gains(dt_s)
        return self._analytic(soc, bias_a, current_measured_a, filtered_prev_a, g, b)

    def _analytic(self, soc: float, bias_a: float, current_measured_a: float, filtered_prev_a: float,
                  g: float, b: float) -> tuple[float, float, float]:
        """Eq. 9/10 minus R i at (soc, bias) and its exact partial derivatives by SOC and by bias.

        With it = Q (1 - SOC), i = i_m - b, i* = g i*_prev + (1 - g) i and c(it) the polarisation
        coefficient of the i* branch: V = E0 - K Q it/(Q - it) + A exp(-B it) - c(it) i* - R i, so
        dV/dit = -K Q^2/(Q - it)^2 - A B exp(-B it) - c'(it) i*, dV/dSOC = -Q dV/dit and
        dV/db = c(it) (1 - g) + R. SOC is clamped to [0.5 %, 1] as in BatteryPack.terminal_voltage_v.
        """
        p = self._params
        q = p.capacity_ah
        current = current_measured_a - bias_a
        filtered = g * filtered_prev_a + b * current
        # min(max(soc, 0.005), 1.0) without two builtin calls: this runs about twice a step.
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
        return h, h_s, c_pol * b + r

    def _voltage(self, soc: float, bias_a: float, current_measured_a: float, filtered_prev_a: float,
                 dt_s: float) -> float:
        current = current_measured_a - bias_a
        g, b = self.pack.filter_gains(dt_s)
        return self.pack.terminal_voltage_v(soc, current, g * filtered_prev_a + b * current)

    def step(self, state: EstimatorState, current_measured_a: float, voltage_measured_v: float,
             dt_s: float) -> EstimatorState:
        """Predict by coulomb counting with the bias-corrected current, correct with the voltage."""
        memo_dt, k_q, q_ss, q_bb = self._step_memo
        if dt_s != memo_dt:
            k_q = dt_s / self._capacity_c
            q_ss = (self.current_noise_std_a * k_q) ** 2
            q_bb = self.bias_walk_std_a_per_sqrt_s ** 2 * dt_s
            self._step_memo = (dt_s, k_q, q_ss, q_bb)
        bias = state.bias_a
        filtered_prev = state.filtered_current_a
        soc_pred = state.soc - (current_measured_a - bias) * k_q
        # F = [[1, k_q], [0, 1]]: SOC moves by +k_q per ampere of bias, since it is subtracted.
        p_sb0, p_bb0 = state.p_sb, state.p_bb
        p_ss = state.p_ss + 2.0 * k_q * p_sb0 + k_q * k_q * p_bb0 + q_ss
        p_sb = p_sb0 + k_q * p_bb0
        p_bb = p_bb0 + q_bb

        r_meas = self._r_meas
        g, b = self.pack.filter_gains(dt_s)
        analytic = self._analytic if self._analytic_model else None
        x_s, x_b = 0.0 if soc_pred < 0.0 else (1.0 if soc_pred > 1.0 else soc_pred), bias
        # Iterated EKF (Gauss-Newton on the measurement): the OCV slope changes a hundredfold between
        # the exponential zone near SOC 1 and the flat LiFePO4 plateau, so one linearisation at the
        # prediction can claim far more certainty than the measurement carries.
        for _ in range(self.ITERATIONS):
            if analytic is not None:
                h, h_s, h_b = analytic(x_s, x_b, current_measured_a, filtered_prev, g, b)
            else:
                h, h_s, h_b = self._measurement_difference(x_s, x_b, current_measured_a, filtered_prev, dt_s)
            s = h_s * h_s * p_ss + 2.0 * h_s * h_b * p_sb + h_b * h_b * p_bb + r_meas
            k_s = (p_ss * h_s + p_sb * h_b) / s
            k_b = (p_sb * h_s + p_bb * h_b) / s
            innovation = voltage_measured_v - h - h_s * (soc_pred - x_s) - h_b * (bias - x_b)
            new_s = soc_pred + k_s * innovation
            new_s = 0.0 if new_s < 0.0 else (1.0 if new_s > 1.0 else new_s)
            new_b = bias + k_b * innovation
            converged = abs(new_s - x_s) < 1e-6 and abs(new_b - x_b) < 1e-4
            x_s, x_b = new_s, new_b
            if converged:
                break
        a_ss = 1.0 - k_s * h_s
        return EstimatorState(
            soc=x_s, bias_a=x_b, p_ss=a_ss * p_ss - k_s * h_b * p_sb, p_sb=a_ss * p_sb - k_s * h_b * p_bb,
            p_bb=p_bb - k_b * (h_s * p_sb + h_b * p_bb),
            filtered_current_a=g * filtered_prev + b * (current_measured_a - x_b),
            coulomb_soc=state.coulomb_soc - current_measured_a * k_q)
