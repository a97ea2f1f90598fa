"""Braking chopper and resistor of the APLA100-E (seed 002 eq. 20-25, Tables 5-6).

The chopper switches the resistor R across the DC bus with duty d, so it dissipates
    P = d · V² / R,   I = d · V / R    (Ohm's law, eq. 25 read the other way)
with d ≤ 1 and the current limited by the chopper rating: the peak current I_peak while the
rating allows it, the nominal current once a first-order estimate of the
recent load (time constant = the 60 s of the peak rating) exceeds the nominal current.
The supervisor's regen limit uses that rating as derated at that moment: it keeps a copy of the
chopper's state and steps it with :meth:`BrakingChopper.step` (raps_controller.power_management).

What it is asked to dissipate is the power the pack rejected in the same step, read from the
battery's PackState stamped t_k (docs/DESIGN.md: the chopper, a leaf, follows the battery):
    rejected = pack.rejected_power_w = max(0, −bus_demand − charge_power_limit)
at the bus voltage of that step, and it is switched on either by the supervisor
(``power_flow.chopper_enabled``, stamped t_{k-1}) or, on its own, by the bus voltage reaching its
threshold (seed 002 §4.3: 728 V; with the pack contactor open the BMS reports the DC link there). The overvoltage switch-on does
not add power of its own: what brings the bus voltage back is the pack's falling charge
acceptance near its maximum voltage, whose rejected remainder the chopper then takes. A clamp
dissipating more than the rejected power would take energy the battery also counts as charge.
Rejected power the chopper does not dissipate (switched off, or beyond its rating) is
``overflow_power_w`` (friction brakes / loss), so rejected = power + overflow always.

Resistor temperature: C_th · dθ/dt = P − (θ − θ_amb) / R_th, integrated exactly over the step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from raps_core import signals
from raps_core.parameters import param, validate


@dataclass(frozen=True)
class ChopperParams:
    """Braking chopper and resistor parameters (seed 002 Tables 5-6; thermal values assumed)."""

    resistance_ohm: float = param(8.83, lo=0.0, lo_open=True, doc="braking resistor R [ohm] (Table 5)")
    peak_current_a: float = param(100.0, lo=0.0, lo_open=True, doc="peak current [A] (Table 6)")
    nominal_current_a: float = param(50.0, lo=0.0, lo_open=True, doc="nominal current [A] (Table 6)")
    peak_time_constant_s: float = param(60.0, lo=0.0, lo_open=True,
                                        doc="time constant of the current-rating filter [s]")
    max_voltage_v: float = param(965.0, lo=0.0, lo_open=True, doc="maximum bus voltage [V] (Table 6)")
    threshold_voltage_v: float = param(728.0, lo=0.0, lo_open=True,
                                       doc="bus voltage that switches the chopper on [V] (seed 002 §4.3)")
    thermal_capacity_jpk: float = param(20e3, lo=0.0, lo_open=True, doc="resistor heat capacity [J/K]")
    thermal_resistance_kpw: float = param(0.01, lo=0.0, lo_open=True,
                                          doc="resistor-to-ambient thermal resistance [K/W]")
    ambient_temperature_k: float = param(298.15, lo=200.0, hi=350.0, doc="ambient temperature [K]")

    def __post_init__(self) -> None:
        validate(self, "chopper.")
        if self.nominal_current_a > self.peak_current_a:
            raise ValueError(f"chopper.nominal_current_a = {self.nominal_current_a} exceeds "
                             f"chopper.peak_current_a = {self.peak_current_a}")
        if self.threshold_voltage_v >= self.max_voltage_v:
            raise ValueError(f"chopper.threshold_voltage_v = {self.threshold_voltage_v} must be below "
                             f"chopper.max_voltage_v = {self.max_voltage_v}")


@dataclass
class ChopperModelState:
    """Caller-owned state."""

    resistor_temperature_k: float
    filtered_current_a: float = 0.0
    energy_j: float = 0.0

    # Written out (not generated) so that mypyc compiles it: see signals.py.
    def __init__(self, resistor_temperature_k: float, filtered_current_a: float = 0.0,
                 energy_j: float = 0.0) -> None:
        self.resistor_temperature_k = resistor_temperature_k
        self.filtered_current_a = filtered_current_a
        self.energy_j = energy_j


class BrakingChopper:
    """Chopper + resistor: P = d·V²/R within the current rating (seed 002 eq. 20-25)."""

    def __init__(self, params: ChopperParams) -> None:
        self.params = params
        self._decay_dt_s = math.nan
        self._decay_values = (1.0, 1.0)

    def current_limit_a(self, state: ChopperModelState) -> float:
        """Peak current while the filtered current is within the nominal rating, else nominal."""
        p = self.params
        return p.peak_current_a if state.filtered_current_a <= p.nominal_current_a else p.nominal_current_a

    def max_power_w(self, voltage_v: float, current_limit_a: float) -> float:
        """Most the resistor can take at a bus voltage: min(V²/R, V·I_limit); 0 outside (0, V_max]."""
        p = self.params
        if voltage_v <= 0.0 or voltage_v > p.max_voltage_v:
            return 0.0
        return min(voltage_v * voltage_v / p.resistance_ohm, voltage_v * current_limit_a)

    def at_rest(self, state: ChopperModelState) -> bool:
        """Rating filter empty and resistor at ambient: a step with nothing rejected leaves such a state
        exactly as it is (so a copy of the state, as the supervisor keeps, need not be stepped)."""
        return state.filtered_current_a == 0.0 and state.resistor_temperature_k == self.params.ambient_temperature_k

    def switched_on(self, power_flow: signals.PowerFlow, pack: signals.PackState) -> bool:
        """Enabled by the supervisor, or by the bus voltage at or above the threshold (where the chopper
        holds the DC link when the pack is cut off)."""
        return power_flow.chopper_enabled or pack.voltage_v >= self.params.threshold_voltage_v

    def initial_state(self) -> ChopperModelState:
        return ChopperModelState(resistor_temperature_k=self.params.ambient_temperature_k)

    def initial_output(self, state: ChopperModelState) -> signals.ChopperState:
        return signals.ChopperState(resistor_temperature_k=state.resistor_temperature_k,
                                    energy_j=state.energy_j)

    def step(self, state: ChopperModelState, *, power_flow: signals.PowerFlow, pack: signals.PackState,
             dt_s: float) -> tuple[ChopperModelState, signals.ChopperState]:
        """Dissipate what the pack rejected within the rating; ``pack`` stamped t_k, ``power_flow`` t_{k-1}."""
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s}")
        p = self.params
        voltage = pack.voltage_v
        rejected = pack.rejected_power_w
        enabled = self.switched_on(power_flow, pack)
        requested = rejected if enabled else 0.0
        if requested > 0.0 and 0.0 < voltage <= p.max_voltage_v:
            full_duty = voltage * voltage / p.resistance_ohm
            power = min(requested, full_duty, voltage * self.current_limit_a(state))
            duty = power / full_duty if full_duty > 0.0 else 0.0   # V² can underflow
            current = power / voltage if power > 0.0 else 0.0
        else:
            power = duty = current = 0.0

        # Exact first-order responses over the step with the power held (zero-order hold).
        thermal_decay, rating_decay = self._decays(dt_s)
        theta_inf = p.ambient_temperature_k + power * p.thermal_resistance_kpw
        temperature = theta_inf + (state.resistor_temperature_k - theta_inf) * thermal_decay
        filtered = current + (state.filtered_current_a - current) * rating_decay

        energy = state.energy_j + power * dt_s
        new_state = ChopperModelState(resistor_temperature_k=temperature, filtered_current_a=filtered,
                                      energy_j=energy)
        return new_state, signals.ChopperState(
            enabled=enabled, active=power > 0.0, bus_voltage_v=voltage,
            power_w=power, current_a=current, duty=duty, requested_power_w=requested,
            overflow_power_w=rejected - power, resistor_temperature_k=temperature,
            energy_j=energy)

    def _decays(self, dt_s: float) -> tuple[float, float]:
        """exp(−dt/τ) of the thermal and the rating filter; cached per step size (a run uses one)."""
        if dt_s != self._decay_dt_s:
            p = self.params
            self._decay_values = (math.exp(-dt_s / (p.thermal_capacity_jpk * p.thermal_resistance_kpw)),
                                  math.exp(-dt_s / p.peak_time_constant_s))
            self._decay_dt_s = dt_s
        return self._decay_values
