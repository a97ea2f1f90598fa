"""Battery/BMS component: pack model + SOC estimator + limits, stepped in Jacobi lockstep (DESIGN.md).

Per step (inputs stamped t_{k-1}): demand D = signals.bus_demand_w. D > 0: the pack delivers
min(D, discharge_power_limit_w published at t_{k-1}), the rest is unserved. D < 0: the pack accepts
min(-D, charge_power_limit_w published at t_{k-1}) -- the number the chopper reads from the same
PackState -- the rest is rejected (the chopper's job). The pack is advanced at that terminal power, then
measured (noise, bias), estimated, and the limits for the next step computed from the new state.

Limits hold the pack, over one step of length ``horizon`` (the last step's dt), inside: the current
limit (continuous, or peak while the 60 s budget lasts), the voltage window (572 V; charge up to the
chopper threshold 728 V), and the SOC window [soc_min, soc_max] (DOD 80 %, seed 002 §4.2). They act on
the real pack's state, as the BMS's cell-voltage and current supervision does (measured, not estimated).

Datasheet and real pack: the estimator runs the datasheet model (``battery.*``); the plant is the real
pack, the datasheet with ``battery.capacity_deviation``, ``resistance_deviation`` and ``ocv_offset_v``
applied (:func:`raps_bms.battery_pack.true_pack_params`), which the BMS does not know. Its estimate
starts from the rest voltage, as a BMS does at wake-up (:meth:`SocEstimator.initial_state_from_rest`).

Published SOC: the estimator corrects its coulomb count with every voltage reading, and when the
current steps (a charge starting) it may learn a few per cent at once: the step shows the series
resistance and the sensor offset, and near full the charge's polarisation K Q/(it + 0.1 Q) i* depends
steeply on SOC (at 87 % the estimate's σ falls from 6 % to 2 % in the first minute of a 20 kW charge).
A BMS shows that as a level that jumps, and a charge to a level within the correction ends at once.
With ``bms.soc_correction_rate_per_min`` > 0 the published SOC follows the coulomb count at once and
the corrections beyond it at most at that rate; its σ is the estimate's with the correction not yet
taken added in quadrature, so it still covers its error. 0 publishes the estimate as it is.

Pack contactor: from ``bms.contactor_open_time_s`` on (negative: never) the pack is cut off the bus: it
delivers and accepts nothing (limits 0, so the supervisor withholds traction), every surplus is rejected
to the chopper and every demand is unserved; the DC link then stands at ``charge_voltage_limit_v``, the
chopper threshold, where the regenerating drive and the chopper hold it. The estimator, knowing the
contactor open, stops (no current flows).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Final

import numpy as np

from raps_bms.battery_pack import BatteryPack, BatteryParams, PackModelState, true_pack_params
from raps_bms.soc_estimator import EstimatorState, SocEstimator
from raps_core import signals
from raps_core.parameters import param, validate


# Sensor-noise steps drawn per generator (see Bms.noise): 4096 steps = 6.8 min at 0.1 s.
NOISE_BLOCK_STEPS: Final = 4096


def battery_state_current_a(pack_current_a: float) -> float:
    """PackState current (+ discharge) to sensor_msgs/BatteryState current (negative when discharging)."""
    return -pack_current_a


@dataclass(frozen=True)
class BmsParams:
    """BMS limits, sensors and EKF tuning (seed 002 §4.2 DOD, Table 4 peak, §4.3 chopper threshold)."""

    soc_min: float = param(0.20, lo=0.0, hi=1.0, doc="lowest SOC discharged to [-], DOD 80 %, seed 002 §4.2")
    soc_max: float = param(1.0, lo=0.0, hi=1.0, doc="highest SOC charged to [-]")
    charge_voltage_limit_v: float = param(728.0, lo=0.0, lo_open=True,
                                          doc="terminal voltage ceiling on charge [V], chopper threshold")
    peak_recovery_s: float = param(600.0, lo=0.0, lo_open=True,
                                   doc="time to refill the empty 60 s peak budget at <= nominal current [s]")
    limit_horizon_s: float = param(1.0, lo=0.0, lo_open=True,
                                   doc="horizon of the first published limits, before any step [s]")
    seed: int = param(2026, lo=0, doc="seed of the sensor-noise generator [-]")
    # The noise and EKF prior bounds (assumption): far beyond any pack sensor or cell tolerance, a value
    # past them is a typo; the estimator's arithmetic stays finite inside them.
    current_noise_std_a: float = param(0.5, lo=0.0, hi=1000.0, doc="current sensor noise std [A]")
    current_bias_a: float = param(1.0, doc="current sensor offset [A], + reads more discharge")
    voltage_noise_std_v: float = param(0.5, lo=0.0, hi=100.0, doc="voltage sensor noise std [V]")
    estimator_period_s: float = param(1.0, lo=0.0, hi=60.0,
                                      doc="period of the estimator's voltage corrections [s]; 0: every step")
    rest_samples: int = param(100, lo=1, hi=100000,
                              doc="rest-voltage readings averaged for the wake-up SOC estimate [-]")
    initial_soc_error: float = param(0.0, lo=-1.0, hi=1.0,
                                     doc="error added on purpose to the wake-up estimate [-] (convergence tests)")
    ekf_initial_soc_std: float = param(0.0, lo=0.0, hi=1.0,
                                       doc="allowance added to the wake-up estimate's std [-]")
    ekf_initial_bias_std_a: float = param(3.0, lo=0.0, lo_open=True, hi=1000.0, doc="EKF initial bias std [A]")
    ekf_bias_walk_std_a_per_sqrt_s: float = param(1e-3, lo=0.0, hi=10.0, doc="EKF bias random walk [A/sqrt(s)]")
    ekf_initial_ocv_offset_std_v: float = param(0.5, lo=0.0, hi=100.0, doc="EKF initial OCV offset std [V]")
    ekf_ocv_offset_walk_std_v_per_sqrt_s: float = param(1e-3, lo=0.0, hi=1.0,
                                                        doc="EKF OCV offset random walk [V/sqrt(s)]")
    ekf_initial_resistance_std_ohm: float = param(0.03, lo=0.0, hi=10.0, doc="EKF initial resistance error std [ohm]")
    ekf_resistance_walk_std_ohm_per_sqrt_s: float = param(1e-5, lo=0.0, hi=1.0,
                                                          doc="EKF resistance error random walk [ohm/sqrt(s)]")
    ekf_initial_polarisation_std: float = param(0.1, lo=0.0, hi=10.0,
                                                doc="EKF initial relative polarisation error std [-]")
    ekf_polarisation_walk_std_per_sqrt_s: float = param(1e-4, lo=0.0, hi=1.0,
                                                        doc="EKF polarisation error random walk [1/sqrt(s)]")
    ekf_voltage_model_std_v: float = param(0.2, lo=0.0, hi=100.0, doc="EKF residual voltage model error std [V]")
    contactor_open_time_s: float = param(-1.0, lo=-1.0,
                                         doc="time at which the pack contactor opens [s]; negative: never")
    soc_correction_rate_per_min: float = param(
        0.0, lo=0.0, hi=60.0, doc="largest rate at which the published SOC takes the estimator's corrections "
                                  "beyond coulomb counting [1/min]; 0: the estimate as it is")

    def __post_init__(self) -> None:
        validate(self, prefix="bms.")
        for name in ("seed", "rest_samples"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise ValueError(f"bms.{name} = {value!r} must be an integer")
        if self.soc_min >= self.soc_max:
            raise ValueError(f"bms.soc_min = {self.soc_min!r} must be < bms.soc_max = {self.soc_max!r}")


@dataclass
class BmsState:
    """Caller-owned state of the battery/BMS component."""

    pack: PackModelState
    estimator: EstimatorState
    step_index: int
    peak_budget_s: float
    charge_power_limit_w: float
    discharge_power_limit_w: float
    energy_out_j: float = 0.0
    energy_in_j: float = 0.0
    source_energy_out_j: float = 0.0
    loss_energy_j: float = 0.0
    time_s: float = 0.0
    estimator_clock_s: float = 0.0       # time since the estimator's last voltage correction
    published_soc: float = 0.0           # the SOC the BMS publishes (module docstring, "Published SOC")

    # Written out (not generated) so that mypyc compiles it: see signals.py.
    def __init__(self, pack: PackModelState, estimator: EstimatorState, step_index: int, peak_budget_s: float,
                 charge_power_limit_w: float, discharge_power_limit_w: float, energy_out_j: float = 0.0,
                 energy_in_j: float = 0.0, source_energy_out_j: float = 0.0,
                 loss_energy_j: float = 0.0, time_s: float = 0.0, estimator_clock_s: float = 0.0,
                 published_soc: float = 0.0) -> None:
        self.pack = pack
        self.estimator = estimator
        self.step_index = step_index
        self.peak_budget_s = peak_budget_s
        self.charge_power_limit_w = charge_power_limit_w
        self.discharge_power_limit_w = discharge_power_limit_w
        self.energy_out_j = energy_out_j
        self.energy_in_j = energy_in_j
        self.source_energy_out_j = source_energy_out_j
        self.loss_energy_j = loss_energy_j
        self.time_s = time_s
        self.estimator_clock_s = estimator_clock_s
        self.published_soc = published_soc


class Bms:
    """Battery pack + SOC estimator + limits; step(state, drive_state=, power_flow=, dt_s) -> PackState."""

    def __init__(self, battery: BatteryParams, bms: BmsParams) -> None:
        if not battery.min_voltage_v < bms.charge_voltage_limit_v:
            raise ValueError(f"bms.charge_voltage_limit_v = {bms.charge_voltage_limit_v!r} must be > "
                             f"battery.min_voltage_v = {battery.min_voltage_v!r}")
        # The plant's real pack; the datasheet model is the BMS's (the estimator's) knowledge of it.
        self.battery_params = true_pack_params(battery)
        self.datasheet_params = battery
        self.params = bms
        self.pack = BatteryPack(self.battery_params)
        self.model_pack = self.pack if self.battery_params is battery else BatteryPack(battery)
        self.estimator = SocEstimator(
            self.model_pack, current_noise_std_a=bms.current_noise_std_a,
            voltage_noise_std_v=bms.voltage_noise_std_v, initial_soc_std=bms.ekf_initial_soc_std,
            initial_bias_std_a=bms.ekf_initial_bias_std_a,
            bias_walk_std_a_per_sqrt_s=bms.ekf_bias_walk_std_a_per_sqrt_s,
            voltage_model_std_v=bms.ekf_voltage_model_std_v,
            initial_ocv_offset_std_v=bms.ekf_initial_ocv_offset_std_v,
            ocv_offset_walk_std_v_per_sqrt_s=bms.ekf_ocv_offset_walk_std_v_per_sqrt_s,
            initial_resistance_std_ohm=bms.ekf_initial_resistance_std_ohm,
            resistance_walk_std_ohm_per_sqrt_s=bms.ekf_resistance_walk_std_ohm_per_sqrt_s,
            initial_polarisation_std=bms.ekf_initial_polarisation_std,
            polarisation_walk_std_per_sqrt_s=bms.ekf_polarisation_walk_std_per_sqrt_s,
            rest_samples=bms.rest_samples)
        self._opens_at_s = bms.contactor_open_time_s
        self._estimator_period_s = bms.estimator_period_s * (1.0 - 1e-9)
        self._charge_voltage_v = min(bms.charge_voltage_limit_v, battery.max_voltage_v)
        self._capacity_c = self.battery_params.capacity_c
        self._noise_block: tuple[int, list[float], list[float]] = (-1, [], [])
        self._correction_rate_per_s = bms.soc_correction_rate_per_min / 60.0

    # -- state and output -------------------------------------------------------------------------
    def initial_state(self) -> BmsState:
        pack = self.pack.initial_state()
        estimator = self.estimator.initial_state_from_rest(self.rest_voltage_reading_v(pack),
                                                           self.params.initial_soc_error)
        peak = self.battery_params.peak_duration_s
        charge, discharge = self.power_limits_w(pack, peak, self.params.limit_horizon_s)
        return BmsState(pack=pack, estimator=estimator, step_index=0, peak_budget_s=peak,
                        charge_power_limit_w=charge, discharge_power_limit_w=discharge,
                        published_soc=estimator.soc)

    def initial_output(self, state: BmsState) -> signals.PackState:
        voltage = self.pack.terminal_voltage_v(self.pack.soc(state.pack), 0.0, state.pack.filtered_current_a)
        current_m, voltage_m = self._measure(state.step_index, 0.0, voltage)
        return self._output(state, voltage=voltage, ocv=voltage, current=0.0, demand=0.0, rejected=0.0,
                            unserved=0.0, loss=0.0, current_m=current_m, voltage_m=voltage_m)

    def rest_voltage_reading_v(self, pack: PackModelState) -> float:
        """The wake-up reading: the real pack's rest voltage plus the mean noise of ``rest_samples``
        readings (step 0's voltage noise scaled by 1/sqrt(n): a function of the seed alone)."""
        m = self.params
        rest = self.pack.terminal_voltage_v(self.pack.soc(pack), 0.0, pack.filtered_current_a)
        return rest + m.voltage_noise_std_v * self.noise(0)[1] / m.rest_samples ** 0.5

    def step(self, state: BmsState, *, drive_state: signals.DriveState, power_flow: signals.PowerFlow,
             dt_s: float) -> tuple[BmsState, signals.PackState]:
        if not dt_s > 0.0:
            raise ValueError(f"dt_s = {dt_s!r} must be > 0")
        time_s = state.time_s + dt_s
        # Open for every step that begins at or after the opening time.
        if 0.0 <= self._opens_at_s <= state.time_s + 1e-9:
            return self._step_open(state, drive_state, power_flow, dt_s, time_s)
        demand = signals.bus_demand_w(drive_state, power_flow)
        rejected = unserved = 0.0
        if demand > 0.0:
            request = min(demand, state.discharge_power_limit_w)
            unserved = demand - request
        elif demand < 0.0:
            request = -min(-demand, state.charge_power_limit_w)
            rejected = -demand + request
        else:
            request = 0.0
        current, terminal, source, served = self.pack.solve_values(state.pack, request, dt_s)
        # Only a discharge can be unreachable (beyond E^2/(4R)); a charge always has a real root.
        unserved += request - served
        pack = self.pack.advance(state.pack, current, dt_s)

        loss = self.battery_params.internal_resistance_ohm * current ** 2
        step_index = state.step_index + 1
        current_m, voltage_m = self._measure(step_index, current, terminal)
        # Coulomb counting every step, a voltage correction every estimator_period_s: the model errors
        # the filter does not carry are correlated from one 0.1 s sample to the next, and a correction
        # every sample would count them as that many independent readings.
        estimator = self.estimator.predict(state.estimator, current_m, dt_s)
        published = self._published_soc(state, estimator.soc - state.estimator.soc)
        clock = state.estimator_clock_s + dt_s
        if clock >= self._estimator_period_s:
            estimator = self.estimator.update(estimator, current_m, voltage_m)
            clock = 0.0
        if self._correction_rate_per_s > 0.0:
            step = self._correction_rate_per_s * dt_s
            published = min(max(estimator.soc, published - step), published + step)
        else:
            published = estimator.soc
        peak_budget = self._peak_budget_s(state.peak_budget_s, current, dt_s)
        charge_limit, discharge_limit = self.power_limits_w(pack, peak_budget, dt_s)
        power = terminal * current
        new_state = BmsState(
            pack=pack, estimator=estimator, step_index=step_index, peak_budget_s=peak_budget,
            charge_power_limit_w=charge_limit, discharge_power_limit_w=discharge_limit,
            energy_out_j=state.energy_out_j + max(power, 0.0) * dt_s,
            energy_in_j=state.energy_in_j + max(-power, 0.0) * dt_s,
            source_energy_out_j=state.source_energy_out_j + source * current * dt_s,
            loss_energy_j=state.loss_energy_j + loss * dt_s, time_s=time_s, estimator_clock_s=clock,
            published_soc=published)
        return new_state, self._output(new_state, voltage=terminal, ocv=source, current=current, demand=demand,
                                       rejected=rejected, unserved=unserved, loss=loss, current_m=current_m,
                                       voltage_m=voltage_m)

    def _step_open(self, state: BmsState, drive_state: signals.DriveState, power_flow: signals.PowerFlow,
                   dt_s: float, time_s: float) -> tuple[BmsState, signals.PackState]:
        """A step with the contactor open: the pack rests, the bus is the chopper's (module docstring)."""
        demand = signals.bus_demand_w(drive_state, power_flow)
        _, _, source, _ = self.pack.solve_values(state.pack, 0.0, dt_s)
        pack = self.pack.advance(state.pack, 0.0, dt_s)
        bus_v = self._charge_voltage_v
        step_index = state.step_index + 1
        current_m, voltage_m = self._measure(step_index, 0.0, bus_v)
        peak_budget = self._peak_budget_s(state.peak_budget_s, 0.0, dt_s)
        new_state = BmsState(
            pack=pack, estimator=state.estimator, step_index=step_index, peak_budget_s=peak_budget,
            charge_power_limit_w=0.0, discharge_power_limit_w=0.0, energy_out_j=state.energy_out_j,
            energy_in_j=state.energy_in_j, source_energy_out_j=state.source_energy_out_j,
            loss_energy_j=state.loss_energy_j, time_s=time_s, published_soc=state.published_soc)
        return new_state, self._output(new_state, voltage=bus_v, ocv=source, current=0.0, demand=demand,
                                       rejected=max(-demand, 0.0), unserved=max(demand, 0.0), loss=0.0,
                                       current_m=current_m, voltage_m=voltage_m)

    @staticmethod
    def _published_soc(state: BmsState, counted: float) -> float:
        """The published SOC moved by the step's coulomb count (the prediction's change), in [0, 1]."""
        published = state.published_soc + counted
        return 0.0 if published < 0.0 else (1.0 if published > 1.0 else published)

    # -- limits -----------------------------------------------------------------------------------
    def current_limit_a(self, peak_budget_s: float, horizon_s: float) -> float:
        """Peak current while the 60 s budget covers the whole next step, nominal current otherwise."""
        b = self.battery_params
        # A budget shorter than a step grants nothing: a partial grant would be refilled and spent
        # again every other step, running above nominal for longer than the budget allows.
        return b.peak_current_a if peak_budget_s >= horizon_s * (1.0 - 1e-9) else b.nominal_current_a

    def _peak_budget_s(self, budget_s: float, current_a: float, dt_s: float) -> float:
        b = self.battery_params
        if abs(current_a) > b.nominal_current_a:
            return max(budget_s - dt_s, 0.0)
        return min(budget_s + dt_s * b.peak_duration_s / self.params.peak_recovery_s, b.peak_duration_s)

    def power_limits_w(self, pack: PackModelState, peak_budget_s: float, horizon_s: float) -> tuple[float, float]:
        """(charge, discharge) terminal power limits [W] for a step of ``horizon_s`` from ``pack``."""
        b, m = self.battery_params, self.params
        soc = self.pack.soc(pack)
        i_limit = self.current_limit_a(peak_budget_s, horizon_s)
        coulomb_per_step = horizon_s / self._capacity_c

        g, b_gain = self.pack.filter_gains(horizon_s)
        start = g * pack.filtered_current_a
        # (E_c, R_pol, R) of the eq. 10 (charge) and eq. 9 (discharge) branches, shared by both limits.
        branches = self.pack.linearised_branches(pack, horizon_s)
        discharge = self._limit_power_w(branches, start, b_gain, +1.0,
                                        min(i_limit, max(soc - m.soc_min, 0.0) / coulomb_per_step),
                                        b.min_voltage_v)
        charge = self._limit_power_w(branches, start, b_gain, -1.0,
                                     min(i_limit, max(m.soc_max - soc, 0.0) / coulomb_per_step),
                                     self._charge_voltage_v)
        return charge, discharge

    @staticmethod
    def _limit_power_w(branches: tuple[tuple[float, float, float], tuple[float, float, float]],
                       filtered_start_a: float, b_gain: float, sign: float, current_cap_a: float,
                       voltage_bound_v: float) -> float:
        """Largest terminal power magnitude in direction ``sign`` (+1 discharge) within the current cap.

        ``filtered_start_a`` is g i*_{k-1}: i* at the end of the step is that plus (1 - g) I.
        """
        # The eq. 9/10 branch of the coming step is the sign of i* at its end; try the direction's own
        # branch first and switch if the filtered current would not have crossed zero yet.
        discharging = sign > 0.0
        for _ in range(2):
            e_c, r_pol, r = branches[discharging]
            r_tot = r_pol + r
            cap = min(current_cap_a, max(sign * (e_c - voltage_bound_v), 0.0) / r_tot)
            if sign > 0.0:
                # On discharge, beyond E/(2R) more current gives less power (eq. 3-38 has no root past it).
                cap = min(cap, e_c / (2.0 * r_tot))
            current = sign * cap
            if (filtered_start_a + b_gain * current >= 0.0) == discharging:
                break
            discharging = not discharging
        return max(sign * (e_c * current - r_tot * current * current), 0.0)

    # -- sensors and output -----------------------------------------------------------------------
    def noise(self, step_index: int) -> tuple[float, float]:
        """Standard normal (current, voltage) sensor noise of step ``step_index``: a function of (seed, step).

        Drawn in blocks of NOISE_BLOCK_STEPS steps: block n is standard_normal((2, NOISE_BLOCK_STEPS))
        of SeedSequence((seed, n)), row 0 current, row 1 voltage. Any state replays the same noise (in
        process, in a node, after a restart), and a generator is built once per block instead of once
        per step (~20 us each).
        """
        block, offset = divmod(step_index, NOISE_BLOCK_STEPS)
        cached, current_noise, voltage_noise = self._noise_block
        if block != cached:
            rng = np.random.default_rng((self.params.seed, block))
            # Two flat lists: a float out of a list is the cheapest per-step read.
            current_noise, voltage_noise = rng.standard_normal((2, NOISE_BLOCK_STEPS)).tolist()
            self._noise_block = (block, current_noise, voltage_noise)
        return current_noise[offset], voltage_noise[offset]

    def _measure(self, step_index: int, current_a: float, voltage_v: float) -> tuple[float, float]:
        """Measured current and voltage from the true ones: offset plus the noise of ``step_index``."""
        n_i, n_v = self.noise(step_index)
        m = self.params
        return (current_a + m.current_bias_a + m.current_noise_std_a * n_i,
                voltage_v + m.voltage_noise_std_v * n_v)

    def _output(self, state: BmsState, *, voltage: float, ocv: float, current: float, demand: float,
                rejected: float, unserved: float, loss: float, current_m: float,
                voltage_m: float) -> signals.PackState:
        soc = self.pack.soc(state.pack)
        est = state.estimator
        published = state.published_soc
        lag = published - est.soc
        # The published SOC's σ: the estimate's and the correction not yet taken.
        std = est.soc_std if lag == 0.0 else (est.covariance[0] + lag * lag) ** 0.5
        # Positional, in the field order of PackState: compiled, a keyword call into another package's
        # class costs ~1.3 us (mypyc matches 18 keywords at run time), a positional one 0.15 us.
        return signals.PackState(
            voltage, ocv, current, voltage * current,                      # voltage_v .. power_w
            demand, rejected, unserved,                                    # bus_demand_w .. unserved_power_w
            soc, published, published - soc, std,                          # soc .. soc_estimate_std
            current_m, voltage_m,                                          # current_measured_a, voltage_measured_v
            state.charge_power_limit_w, state.discharge_power_limit_w,     # charge/discharge_power_limit_w
            loss, state.energy_out_j, state.energy_in_j)                   # loss_w, energy_out_j, energy_in_j

