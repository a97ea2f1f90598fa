"""BMS SOC estimation: coulomb counting (seed 002 eq. 11) corrected by a Kalman filter on the BMS's own
pack model.

The BMS knows the pack only by its datasheet model (the ``battery`` section, :mod:`raps_bms.battery_pack`);
the real pack may differ (capacity, resistance, open-circuit voltage) and its current sensor has an
offset. So the filter carries, besides the SOC, the four errors that matter for reading the voltage:

    x = [SOC, b, d, ΔR, κ]   b: current-sensor offset [A], d: OCV offset [V], ΔR: series resistance
                             error [ohm], κ: relative error of the polarisation term c(SOC) i*

Prediction (coulomb counting with the offset-corrected current i = i_m - b, eq. 11):
    SOC_k = SOC_{k-1} - (i_m - b) dt / Q,   b, d, ΔR, κ random walks (slow drifts).
Measurement: the terminal voltage through the model,
    V = E(SOC, i*) - R i + d - ΔR i - κ c(SOC) i*      (eq. 9/10 with the filter's copy of i*, c the
                                                        polarisation coefficient K Q/(Q - it); Rint:
                                                        OCV table, no polarisation term)
with the Jacobian [∂V/∂SOC, R + ΔR + (1 + κ) c w, 1, -i, -c i*] (i* = F - w b: F the low-passed
measured current, w the low-passed unit step). The model errors being states,
the white measurement noise is the sensor's (plus the current noise through R and a small residual),
so the filter does not average a systematic model error down as if it were noise. The κ state matters
most: c ∝ 1/SOC on discharge, so without it the polarisation voltage under load would "measure" the
SOC, and a polarisation a few per cent off the model (a pack of another capacity, temperature) would
walk the estimate along the plateau while its σ shrank. LiFePO4's flat OCV (~6-10 V per unit SOC
between 95 % and 80 %, 17 V from 90 % to 20 %) makes the voltage a weak SOC sensor mid-range, weaker
still with an unknown offset d: the filter then mostly counts coulombs and says so in its σ.
Consistency (src/raps_bms/test/test_soc_estimator.py): over 20 real packs drawn from the σs the BMS
states, its NEES stays in the 95 % χ² band, mid-range and near full. Near the knee (SOC above ~97 %)
the posterior is one-sided (cut by the knee): a linearised update takes the steep slope for certainty
(σ 6 % -> 0.4 % at 4.6 % off), a Gaussian laid out again at every update misfits it (the measured
cause: :mod:`raps_bms.soc_mixture`). So where the model is not linear over ±4 σ (EXPAND_SIGMAS; from
the wake-up on) the estimate is a mixture along SOC carried between updates, the Gaussian filter after.

Initial estimate (as a BMS does at wake-up): the rest voltage, averaged over ``rest_samples``
readings, read through the model's OCV curve: the mean and covariance of (SOC, d) given that reading
(:meth:`SocEstimator.initial_state_from_rest`). On the plateau a reading fits a wide SOC range (an
offset d of 0.5 V is 6 % of SOC at 95 %), near the knee a narrow one; a real OCV higher by d reads as
a higher SOC, hence their negative covariance.

A plain coulomb counter from the same measured current and the same initial estimate is carried along,
to show what the EKF corrects.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

from raps_bms.battery_pack import BatteryPack
from raps_bms.soc_covariance import kalman_gain, propagate
from raps_bms.soc_measurement import analytic_measurement, curvature_variance
from raps_bms import soc_mixture
from raps_bms.soc_mixture import EXPAND_SIGMAS, MIXTURE_POINTS, SocMixture

SOC_PROBE: Final = 1e-4
# The wake-up estimate weighs SOCs on a grid of OCV_GRID_POINTS over [OCV_SOC_MIN, 1] (eq. 9 diverges
# at SOC 0); 0.05 % apart, finer than the narrowest posterior (the knee, ~250 V per unit SOC).
OCV_SOC_MIN: Final = 0.005
OCV_GRID_POINTS: Final = 2000
# σ of an initial estimate is capped here: beyond, the voltage says nothing and SOC is clipped to [0, 1].
MAX_INITIAL_SOC_STD: Final = 0.5
# The unscented transform of one Gaussian variable: points at ±√3 σ, weights 1/6 each and 2/3 at the mean
# (they match its moments up to the fourth).
_SIGMA_POINT: Final = math.sqrt(3.0)
_W1: Final = 1.0 / 6.0
_W0 = 2.0 / 3.0
# Where the curvature spread of h over ±EXPAND_SIGMAS σ exceeds this share of the measurement variance,
# the Gaussian update's linearisation no longer holds over the estimate's spread: a mixture along SOC
# (raps_bms.soc_mixture) carries the estimate until it holds again.
NONLINEAR_SHARE = 0.05


# The covariance is kept as its upper triangle, row by row: index of (i, j), i <= j, in [SOC, b, d, ΔR, κ].
# Final: mypyc keeps these constants in C statics (a plain module global is a dict look-up per use).
N_STATES: Final = 5
_IDX: Final = tuple(tuple(min(i, j) * N_STATES - min(i, j) * (min(i, j) - 1) // 2 + abs(j - i) for j in range(N_STATES))
             for i in range(N_STATES))


@dataclass
class EstimatorState:
    """Estimate [SOC, b, d, ΔR, κ], its covariance (upper triangle, :data:`_IDX`), the i* copy, the count;
    with ``mixture`` the mixture's mean and covariance."""

    soc: float
    bias_a: float
    ocv_offset_v: float
    resistance_error_ohm: float
    polarisation_error: float
    covariance: tuple[float, ...]
    filtered_measured_a: float     # the i* low pass applied to the measured current
    bias_weight: float             # the i* low pass applied to a unit step since the start
    coulomb_soc: float
    mixture: SocMixture | None = None   # the estimate as a mixture along SOC, where it is not Gaussian
    mixture_elapsed_s: float = 0.0      # time since the mixture's last update

    # Written out (not generated) so that mypyc compiles it: see signals.py.
    def __init__(self, soc: float, bias_a: float, ocv_offset_v: float, resistance_error_ohm: float,
                 polarisation_error: float, covariance: tuple[float, ...], filtered_measured_a: float,
                 bias_weight: float, coulomb_soc: float, mixture: SocMixture | None = None,
                 mixture_elapsed_s: float = 0.0) -> None:
        self.soc = soc
        self.bias_a = bias_a
        self.ocv_offset_v = ocv_offset_v
        self.resistance_error_ohm = resistance_error_ohm
        self.polarisation_error = polarisation_error
        self.covariance = covariance
        self.filtered_measured_a = filtered_measured_a
        self.bias_weight = bias_weight
        self.coulomb_soc = coulomb_soc
        self.mixture = mixture
        self.mixture_elapsed_s = mixture_elapsed_s

    def variance(self, i: int, j: int) -> float:
        """Covariance of states ``i`` and ``j`` (0 SOC, 1 b, 2 d, 3 ΔR, 4 κ)."""
        return self.covariance[_IDX[i][j]]

    @property
    def filtered_current_a(self) -> float:
        """The filter's i*: the low-passed measured current less the offset estimate's share."""
        return self.filtered_measured_a - self.bias_weight * self.bias_a

    @property
    def p_ss(self) -> float:
        return self.covariance[0]

    @property
    def soc_std(self) -> float:
        return math.sqrt(max(self.covariance[0], 0.0))

    def matrix(self) -> list[list[float]]:
        """The full covariance matrix."""
        return [[self.covariance[_IDX[i][j]] for j in range(N_STATES)] for i in range(N_STATES)]


class SocEstimator:
    """Coulomb counting (eq. 11) + a Kalman filter on the pack model, linearised by sigma points along
    SOC (:meth:`update`), from measured current and voltage."""

    def __init__(self, pack: BatteryPack, *, current_noise_std_a: float, voltage_noise_std_v: float,
                 initial_soc_std: float, initial_bias_std_a: float, bias_walk_std_a_per_sqrt_s: float,
                 voltage_model_std_v: float, initial_ocv_offset_std_v: float = 0.0,
                 ocv_offset_walk_std_v_per_sqrt_s: float = 0.0, initial_resistance_std_ohm: float = 0.0,
                 resistance_walk_std_ohm_per_sqrt_s: float = 0.0, initial_polarisation_std: float = 0.0,
                 polarisation_walk_std_per_sqrt_s: float = 0.0, rest_samples: int = 1) -> None:
        """``pack``: the BMS's model (datasheet values). ``initial_soc_std`` is an allowance added to the
        σ the OCV reading gives; the other σs are the BMS's knowledge of how far the real pack and its
        sensors may be from the datasheet."""
        self.pack = pack
        self.current_noise_std_a = current_noise_std_a
        self.voltage_noise_std_v = voltage_noise_std_v
        self.initial_soc_std = initial_soc_std
        self.initial_bias_std_a = initial_bias_std_a
        self.bias_walk_std_a_per_sqrt_s = bias_walk_std_a_per_sqrt_s
        self.voltage_model_std_v = voltage_model_std_v
        self.initial_ocv_offset_std_v = initial_ocv_offset_std_v
        self.ocv_offset_walk_std_v_per_sqrt_s = ocv_offset_walk_std_v_per_sqrt_s
        self.initial_resistance_std_ohm = initial_resistance_std_ohm
        self.resistance_walk_std_ohm_per_sqrt_s = resistance_walk_std_ohm_per_sqrt_s
        self.initial_polarisation_std = initial_polarisation_std
        self.polarisation_walk_std_per_sqrt_s = polarisation_walk_std_per_sqrt_s
        self.rest_samples = rest_samples
        self._capacity_c = pack.params.capacity_c
        self._params = pack.params
        # Current noise reaches the voltage through R; the residual term is what the four model-error
        # states leave of the model error.
        self._r_meas = (voltage_noise_std_v ** 2 + voltage_model_std_v ** 2
                        + (pack.params.internal_resistance_ohm * current_noise_std_a) ** 2)
        self._analytic_model = pack.params.model == "shepherd"
        self._step_memo: tuple[float, float, tuple[float, ...]] = (math.nan, math.nan, ())

    # -- initial estimate -------------------------------------------------------------------------

    def initial_state_from_rest(self, rest_voltage_v: float, soc_error: float = 0.0) -> EstimatorState:
        """The wake-up estimate from a rest voltage reading (averaged over ``rest_samples``).

        The posterior of (SOC, d) given the reading V = OCV(SOC) + d + noise, with a uniform prior on
        SOC and d ~ N(0, σ_d²), on a grid of SOC: its moments, and itself as a mixture (the estimate
        until the model is linear over it). Near the knee of the curve the reading pins the SOC down, on
        the plateau it does not, and the σ says which. ``soc_error`` is added on purpose (a convergence
        test), its size to be covered by ``initial_soc_std``; that start is the Gaussian declared.
        """
        var_d = self.initial_ocv_offset_std_v ** 2
        var_v = self.voltage_noise_std_v ** 2 / self.rest_samples
        var = max(var_d + var_v, 1e-12)
        n = OCV_GRID_POINTS
        socs = [OCV_SOC_MIN + (1.0 - OCV_SOC_MIN) * j / (n - 1) for j in range(n)]
        residuals = [rest_voltage_v - self.pack.ocv_v(x) for x in socs]
        best = min(r * r for r in residuals)
        weights = [math.exp(-(r * r - best) / (2.0 * var)) for r in residuals]
        total = sum(weights)
        weights = [w / total for w in weights]
        share = var_d / var          # E[d | SOC] = share * (V - OCV(SOC))
        soc = sum(w * x for w, x in zip(weights, socs))
        offset = share * sum(w * r for w, r in zip(weights, residuals))
        p_ss = sum(w * (x - soc) ** 2 for w, x in zip(weights, socs))
        p_sd = sum(w * (x - soc) * (share * r - offset) for w, x, r in zip(weights, socs, residuals))
        p_dd = var_d * var_v / var + sum(w * (share * r - offset) ** 2 for w, r in zip(weights, residuals))
        p_ss = min(p_ss, MAX_INITIAL_SOC_STD ** 2)
        state = self._state(min(max(soc + soc_error, 0.0), 1.0), p_ss + self.initial_soc_std ** 2, p_sd, offset,
                            p_dd)
        if soc_error != 0.0 or self.initial_soc_std > 0.0:
            # A start moved or widened on purpose is the Gaussian it is declared to be.
            mixture = soc_mixture.expand(state.soc, [0.0, offset, 0.0, 0.0], state.covariance, MIXTURE_POINTS,
                                         state.coulomb_soc)
        else:
            mixture = soc_mixture.from_rest_reading(
                self.pack.ocv_v, rest_voltage_v, socs, residuals, var_d, var_v,
                (self.initial_bias_std_a ** 2, self.initial_resistance_std_ohm ** 2, self.initial_polarisation_std ** 2),
                state.covariance, state.coulomb_soc)
        state.mixture = mixture
        return state

    def initial_state(self, soc_estimate: float) -> EstimatorState:
        """An estimate given outright, with σ = ``initial_soc_std`` and no correlation."""
        return self._state(min(max(soc_estimate, 0.0), 1.0), self.initial_soc_std ** 2, 0.0, 0.0,
                           self.initial_ocv_offset_std_v ** 2)

    def _state(self, soc: float, p_ss: float, p_sd: float, offset: float, p_dd: float) -> EstimatorState:
        diagonal = (p_ss, self.initial_bias_std_a ** 2, p_dd, self.initial_resistance_std_ohm ** 2,
                    self.initial_polarisation_std ** 2)
        cov = [0.0] * (N_STATES * (N_STATES + 1) // 2)
        for i in range(N_STATES):
            cov[_IDX[i][i]] = diagonal[i]
        cov[_IDX[0][2]] = p_sd
        return EstimatorState(soc=soc, bias_a=0.0, ocv_offset_v=offset, resistance_error_ohm=0.0,
                              polarisation_error=0.0, covariance=tuple(cov),
                              filtered_measured_a=0.0, bias_weight=0.0, coulomb_soc=soc)

    # -- measurement model ------------------------------------------------------------------------

    def _measurement_difference(self, soc: float, bias_a: float, current_measured_a: float,
                                filtered_measured_a: float, bias_weight: float) -> tuple[float, float, float]:
        """Central differences of the pack's own terminal voltage (Rint: its OCV is a table)."""
        h = self._voltage(soc, bias_a, current_measured_a, filtered_measured_a, bias_weight)
        hi, lo = min(soc + SOC_PROBE, 1.0), max(soc - SOC_PROBE, 0.0)
        h_s = (self._voltage(hi, bias_a, current_measured_a, filtered_measured_a, bias_weight)
               - self._voltage(lo, bias_a, current_measured_a, filtered_measured_a, bias_weight)) / (hi - lo)
        h_b = (self._voltage(soc, bias_a + 0.5, current_measured_a, filtered_measured_a, bias_weight)
               - self._voltage(soc, bias_a - 0.5, current_measured_a, filtered_measured_a, bias_weight))
        return h, h_s, h_b

    def _measurement_analytic(self, soc: float, bias_a: float, current_measured_a: float,
                              filtered_measured_a: float, bias_weight: float) -> tuple[float, float, float]:
        """(h, ∂h/∂SOC, ∂h/∂b) of :meth:`_analytic`."""
        return self._analytic(soc, bias_a, current_measured_a, filtered_measured_a, bias_weight)[:3]

    def _analytic(self, soc: float, bias_a: float, current_measured_a: float, filtered_measured_a: float,
                  bias_weight: float) -> tuple[float, float, float, float]:
        """(h, ∂h/∂SOC, ∂h/∂b, c i*): :func:`raps_bms.soc_measurement.analytic_measurement`."""
        return analytic_measurement(self._params, soc, bias_a, current_measured_a, filtered_measured_a, bias_weight)

    def _voltage(self, soc: float, bias_a: float, current_measured_a: float, filtered_measured_a: float,
                 bias_weight: float) -> float:
        return self.pack.terminal_voltage_v(soc, current_measured_a - bias_a,
                                            filtered_measured_a - bias_weight * bias_a)

    # -- step -------------------------------------------------------------------------------------

    def step(self, state: EstimatorState, current_measured_a: float, voltage_measured_v: float,
             dt_s: float) -> EstimatorState:
        """:meth:`predict` over ``dt_s``, then :meth:`update` with the voltage read at its end."""
        return self.update(self.predict(state, current_measured_a, dt_s), current_measured_a, voltage_measured_v)

    def predict(self, state: EstimatorState, current_measured_a: float, dt_s: float) -> EstimatorState:
        """Coulomb counting with the offset-corrected current over ``dt_s`` (the filter's i* copy too)."""
        memo_dt, k_q, noise = self._step_memo
        if dt_s != memo_dt:
            k_q = dt_s / self._capacity_c
            noise = ((self.current_noise_std_a * k_q) ** 2, self.bias_walk_std_a_per_sqrt_s ** 2 * dt_s,
                     self.ocv_offset_walk_std_v_per_sqrt_s ** 2 * dt_s,
                     self.resistance_walk_std_ohm_per_sqrt_s ** 2 * dt_s,
                     self.polarisation_walk_std_per_sqrt_s ** 2 * dt_s)
            self._step_memo = (dt_s, k_q, noise)
        g, b = self.pack.filter_gains(dt_s)
        # P = F P Fᵀ + Q with F = I + k_q e_SOC e_bᵀ: SOC moves by +k_q per ampere of bias, since it is
        # subtracted. Row SOC first (P_0j += k_q P_1j), then column SOC (P_00 += k_q P_01, updated).
        covariance = propagate(state.covariance, k_q, noise)
        soc = state.soc - (current_measured_a - state.bias_a) * k_q
        # The filter's i* from the measured current: F (low-passed i_m) minus w b, w the low-passed unit
        # step since the start, so that a change of the offset estimate moves all of i* it explains.
        return EstimatorState(
            soc=0.0 if soc < 0.0 else (1.0 if soc > 1.0 else soc), bias_a=state.bias_a,
            ocv_offset_v=state.ocv_offset_v, resistance_error_ohm=state.resistance_error_ohm,
            polarisation_error=state.polarisation_error, covariance=covariance,
            filtered_measured_a=g * state.filtered_measured_a + b * current_measured_a,
            bias_weight=g * state.bias_weight + b,
            coulomb_soc=state.coulomb_soc - current_measured_a * k_q,
            mixture=state.mixture, mixture_elapsed_s=0.0 if state.mixture is None else state.mixture_elapsed_s + dt_s)

    def update(self, state: EstimatorState, current_measured_a: float, voltage_measured_v: float) -> EstimatorState:
        """Correct a prediction with the terminal voltage measured at the same instant as the current."""
        if state.mixture is not None:
            return self._update_mixture(state, state.mixture, current_measured_a, voltage_measured_v)
        if self._nonlinear(state, current_measured_a, EXPAND_SIGMAS):
            mixture = soc_mixture.expand(state.soc, [state.bias_a, state.ocv_offset_v, state.resistance_error_ohm,
                                                     state.polarisation_error], state.covariance, MIXTURE_POINTS,
                                         state.coulomb_soc)
            return self._update_mixture(state, mixture, current_measured_a, voltage_measured_v)
        bias = state.bias_a
        offset = state.ocv_offset_v
        r_err = state.resistance_error_ohm
        kappa = state.polarisation_error
        filtered_measured = state.filtered_measured_a
        weight = state.bias_weight
        soc_pred = state.soc
        cov = list(state.covariance)
        p_ss = cov[0]

        current = current_measured_a - bias
        # Sigma points along SOC, the one direction h is strongly nonlinear in (the OCV slope changes
        # thirtyfold between the plateau and the knee near full): h at SOC and SOC ± √3 σ (clipped to
        # [0, 1]). The secant is the statistically linearised slope, the curvature's spread of h over
        # the points is added to the measurement noise, and h's mean over them is the prediction. A
        # slope taken at the estimate alone claims, near the knee, far more than the voltage carries.
        x_s = 0.0 if soc_pred < 0.0 else (1.0 if soc_pred > 1.0 else soc_pred)
        spread = _SIGMA_POINT * math.sqrt(p_ss if p_ss > 0.0 else 0.0)
        s_hi = x_s + spread if x_s + spread < 1.0 else 1.0
        s_lo = x_s - spread if x_s - spread > 0.0 else 0.0
        if self._analytic_model:
            h0, h_s, h_b, pol0 = self._analytic(x_s, bias, current_measured_a, filtered_measured, weight)
            h_hi, _, _, pol_hi = self._analytic(s_hi, bias, current_measured_a, filtered_measured, weight)
            h_lo, _, _, pol_lo = self._analytic(s_lo, bias, current_measured_a, filtered_measured, weight)
            # κ scales the polarisation term: h - κ c i* at every point.
            h0 -= kappa * pol0
            h_hi -= kappa * pol_hi
            h_lo -= kappa * pol_lo
            h_b += kappa * (h_b - self._params.internal_resistance_ohm)
            h_k = -pol0
        else:
            h0, h_s, h_b = self._measurement_difference(x_s, bias, current_measured_a, filtered_measured,
                                                        weight)
            h_hi = self._voltage(s_hi, bias, current_measured_a, filtered_measured, weight)
            h_lo = self._voltage(s_lo, bias, current_measured_a, filtered_measured, weight)
            h_k = 0.0
        r_meas = self._r_meas
        h_mean = h0
        if s_hi > s_lo:
            h_s = (h_hi - h_lo) / (s_hi - s_lo)
            h_mean = _W0 * h0 + _W1 * (h_hi + h_lo)
            e0 = h0 - h_mean
            e_hi = h_hi - h_mean - h_s * (s_hi - x_s)
            e_lo = h_lo - h_mean - h_s * (s_lo - x_s)
            r_meas += _W0 * e0 * e0 + _W1 * (e_hi * e_hi + e_lo * e_lo)
        jacobian = (h_s, h_b + r_err, 1.0, -current, h_k)
        u, s, covariance = kalman_gain(cov, jacobian, r_meas)
        innovation = (voltage_measured_v - (h_mean + offset - r_err * current)) / s
        new_soc = soc_pred + u[0] * innovation
        new_soc = 0.0 if new_soc < 0.0 else (1.0 if new_soc > 1.0 else new_soc)
        new_bias = bias + u[1] * innovation
        return EstimatorState(
            soc=new_soc, bias_a=new_bias, ocv_offset_v=offset + u[2] * innovation,
            resistance_error_ohm=r_err + u[3] * innovation, polarisation_error=kappa + u[4] * innovation,
            covariance=covariance, filtered_measured_a=filtered_measured, bias_weight=weight,
            coulomb_soc=state.coulomb_soc)

    def _point_voltage(self, soc: float, state: EstimatorState, current_measured_a: float) -> float:
        """h at ``soc`` and the other states' means (κ's share included)."""
        if self._analytic_model:
            h, _, _, pol = self._analytic(soc, state.bias_a, current_measured_a, state.filtered_measured_a,
                                          state.bias_weight)
            return h - state.polarisation_error * pol
        return self._voltage(soc, state.bias_a, current_measured_a, state.filtered_measured_a, state.bias_weight)

    def _nonlinear(self, state: EstimatorState, current_measured_a: float, sigmas: float) -> bool:
        """Whether h's curvature over SOC ± ``sigmas`` σ spreads it by more than NONLINEAR_SHARE of the
        measurement variance (:func:`raps_bms.soc_measurement.curvature_variance`)."""
        x = state.soc
        spread = sigmas * math.sqrt(state.covariance[0] if state.covariance[0] > 0.0 else 0.0)
        hi = x + spread if x + spread < 1.0 else 1.0
        lo = x - spread if x - spread > 0.0 else 0.0
        return hi > lo and curvature_variance(
            x, lo, hi, self._point_voltage(x, state, current_measured_a), self._point_voltage(lo, state, current_measured_a),
            self._point_voltage(hi, state, current_measured_a)) > NONLINEAR_SHARE * self._r_meas

    def _update_mixture(self, state: EstimatorState, mixture: SocMixture, current_measured_a: float,
                        voltage_measured_v: float) -> EstimatorState:
        """:meth:`update` of an estimate carried as a mixture along SOC (raps_bms.soc_mixture); the
        Gaussian filter takes over when h is linear over ±EXPAND_SIGMAS σ of the result."""
        filtered, weight = state.filtered_measured_a, state.bias_weight

        def point(soc: float, bias: float) -> tuple[float, float, float, float]:
            h, h_s, h_b = self._measurement_difference(soc, bias, current_measured_a, filtered, weight)
            return h, h_s, h_b, 0.0

        per_a = state.mixture_elapsed_s / self._capacity_c
        updated, mean = soc_mixture.update(
            mixture, soc_mixture.prior_covariance(mixture, state.covariance, per_a),
            mixture.coulomb_soc - state.coulomb_soc, per_a, self._params if self._analytic_model else None, point,
            current_measured_a, filtered, weight, voltage_measured_v, self._r_meas, state.coulomb_soc)
        soc = mean[0]
        result = EstimatorState(
            soc=0.0 if soc < 0.0 else (1.0 if soc > 1.0 else soc), bias_a=mean[1], ocv_offset_v=mean[2],
            resistance_error_ohm=mean[3], polarisation_error=mean[4], covariance=updated.summary_covariance,
            filtered_measured_a=filtered, bias_weight=weight, coulomb_soc=state.coulomb_soc, mixture=updated)
        if not self._nonlinear(result, current_measured_a, EXPAND_SIGMAS):
            result.mixture = None
        return result
