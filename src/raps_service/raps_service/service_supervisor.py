"""RAPS power-management controller: the rules of seed 000 for the service vehicle, and the idling baseline.

Seed 000, "Braking": regenerate when (1) the vehicle brakes, (2) it is faster than a threshold (16 km/h
suggested) and (3) the EES is not full. "Vehicle Movement": charge from the engine
  1. below the high-level SOC threshold, if the engine works at high efficiency (30 % or more);
  2. below the low-level ("critical") threshold, under any condition, idling included;
  3. never while braking.
"Vehicle Stops": the engine is not active while the vehicle stands, unless rule 2 makes it charge. Rule 2
is latched until the SOC is back at the high threshold (so the engine does not start and stop at the
threshold). The PTO is engaged (C_Act-PTO = 1) while regenerating or charging (seed 000, after eq. 3-12).

The thresholds sit above the pack's SOC floor (1 − the acceptable DOD of Table 3-1), so one setting
serves every Table 3-1 pack. The decision acts on the BMS's estimated SOC, what a controller sees.

The braking condition and the stop are the drive cycle's (the driver's pedal and the day's schedule), known
for the coming interval; the engine efficiency of rule 1 is the powertrain's report of the last interval
(``charge_efficiency``: η_E with the generator's full charging torque added), the seed's engine-model
output "sent to the controller".

Baseline (``baseline=True``): the conventional vehicle the RAPS is judged against: no pack, the engine
runs all day and idles at every stop, and the generator supplies the auxiliary loads directly.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from raps_core import signals as core_signals
from raps_core.parameters import param, validate
from raps_service.service_day import KIND_WORK_SITE, DaySchedule
from raps_service.service_signals import PowertrainState, RapsCommand
from raps_service.vehicle_body import VehicleBody


@dataclass(frozen=True)
class SupervisorParams:
    """Seed 000's power-management rules (see the vehicle configuration for each figure)."""

    regen_min_speed_mps: float = param(16.0 / 3.6, lo=0.0, hi=30.0, doc="no regeneration below [m/s], seed 000")
    soc_full: float = param(1.0, lo=0.0, hi=1.0, doc="no regeneration at or above this SOC [-], seed 000")
    soc_low_above_floor: float = param(0.10, lo=0.0, hi=1.0, doc="low-level threshold above the SOC floor [-]")
    soc_high_above_floor: float = param(0.30, lo=0.0, hi=1.0, doc="high-level threshold above the floor [-]")
    charge_min_engine_efficiency: float = param(0.30, lo=0.0, hi=1.0,
                                                doc="engine efficiency for charging below the high level [-]")
    # Booleans carry no range, so they are plain fields, type-checked in __post_init__.
    engine_off_at_traffic_stops: bool = False   # also stop the engine at the drive cycle's own stops

    def __post_init__(self) -> None:
        validate(self, "supervisor.")
        if not isinstance(self.engine_off_at_traffic_stops, bool):
            raise ValueError(f"supervisor.engine_off_at_traffic_stops = {self.engine_off_at_traffic_stops!r} "
                             "must be true or false")
        if self.soc_low_above_floor > self.soc_high_above_floor:
            raise ValueError(f"supervisor.soc_low_above_floor = {self.soc_low_above_floor!r} must be <= "
                             f"supervisor.soc_high_above_floor = {self.soc_high_above_floor!r}")

    def thresholds(self, soc_floor: float) -> tuple[float, float]:
        """The (low-level, high-level) SOC thresholds above the pack's SOC floor ``soc_floor``; ValueError
        unless floor <= low <= high <= soc_full."""
        low, high = soc_floor + self.soc_low_above_floor, soc_floor + self.soc_high_above_floor
        if not soc_floor <= low <= high <= self.soc_full:
            raise ValueError(f"SOC thresholds {low:g} (low) and {high:g} (high) above the pack's "
                             f"floor {soc_floor:g} must lie in [floor, soc_full = {self.soc_full:g}]")
        return low, high


@dataclass
class SupervisorState:
    """Caller-owned state: the interval the last decision was for, and the low-SOC latch."""

    interval: int = 0
    latched: bool = False

    # Written out (not generated) so that mypyc compiles it (raps_service.service_signals).
    def __init__(self, interval: int = 0, latched: bool = False) -> None:
        self.interval = interval
        self.latched = latched


class Supervisor:
    """step(state, pack=, powertrain_state=, dt_s=) -> (state, (RapsCommand, PowerFlow)) for the next interval."""

    def __init__(self, params: SupervisorParams, *, day: DaySchedule, body: VehicleBody, soc_floor: float,
                 baseline: bool = False) -> None:
        self.params = params
        self.day = day
        self.body = body
        self.baseline = baseline
        self.soc_low, self.soc_high = params.thresholds(soc_floor)
        # The cycle's facts of every interval, computed once (raps_service.cycle_arrays).
        from raps_service.cycle_arrays import supervisor_facts
        self._moving, self._braking, self._work_site, self._aux_w, self._speed_mps = supervisor_facts(body, day)
        self._steps = day.steps
        self._dt_s = day.dt_s

    def initial_state(self) -> SupervisorState:
        return SupervisorState()

    def initial_output(self, state: SupervisorState) -> tuple[RapsCommand, core_signals.PowerFlow]:
        """The decision for interval 0 from the day alone (no pack or powertrain output exists yet)."""
        moving, _, work_site, aux = self.interval_facts(state.interval)
        if self.baseline:
            return (RapsCommand(engine_on=True, stationary=work_site, aux_follow_w=aux, max_dc_power_w=aux),
                    core_signals.PowerFlow(0.0))
        standing_off = work_site or self.params.engine_off_at_traffic_stops
        return (RapsCommand(engine_on=moving or not standing_off, stationary=work_site, max_dc_power_w=aux),
                core_signals.PowerFlow(aux))

    def step(self, state: SupervisorState, *, pack: core_signals.PackState, powertrain_state: PowertrainState,
             dt_s: float) -> tuple[SupervisorState, tuple[RapsCommand, core_signals.PowerFlow]]:
        """The decision for the next interval from the pack and powertrain outputs of the last step."""
        if dt_s != self._dt_s:
            raise ValueError(f"dt_s = {dt_s!r} differs from the day's step {self._dt_s!r}")
        k = state.interval + 1
        latched, command, flow = self.decide(state.latched, pack=pack, powertrain=powertrain_state, k=k)
        return SupervisorState(k, latched), (command, flow)

    def interval_facts(self, k: int) -> tuple[bool, bool, bool, float]:
        """(moving, braking, at a work site, auxiliary load) of interval k, from the day and the cycle."""
        if k >= self._steps:
            return False, False, False, 0.0
        return self._moving[k], self._braking[k], self._work_site[k], self._aux_w[k]

    def decide(self, latched: bool, *, pack: core_signals.PackState, powertrain: PowertrainState,
               k: int) -> tuple[bool, RapsCommand, core_signals.PowerFlow]:
        """The decision for interval k (t_k, t_k+1] from the pack and powertrain outputs stamped t_k-1."""
        moving, braking, work_site, aux = self.interval_facts(k)
        if self.baseline:
            return False, RapsCommand(engine_on=True, stationary=work_site, aux_follow_w=aux,
                                      max_dc_power_w=aux), core_signals.PowerFlow(0.0)
        latched, command = decide_interval(self.params, self.soc_low, self.soc_high, latched, pack=pack,
                                           powertrain=powertrain, moving=moving, braking=braking,
                                           speed_mps=self._speed_mps[k] if k < self._steps else 0.0,
                                           work_site=work_site, aux_w=aux)
        return latched, command, core_signals.PowerFlow(aux)


def decide_interval(p: SupervisorParams, soc_low: float, soc_high: float, latched: bool, *,
                    pack: core_signals.PackState, powertrain: PowertrainState, moving: bool, braking: bool,
                    speed_mps: float, work_site: bool, aux_w: float) -> tuple[bool, RapsCommand]:
    """Seed 000's rules (module docstring) for one interval from its facts: (the latch, the command).
    The service day's supervisor takes the facts from the day; live mode's from the commanded interval
    (raps_service.live_supervisor)."""
    soc = pack.soc_estimated
    if soc < soc_low:
        latched = True
    elif soc >= soc_high:
        latched = False
    regen = braking and speed_mps > p.regen_min_speed_mps and soc < p.soc_full
    standing_engine_off = work_site or p.engine_off_at_traffic_stops
    engine_on = moving or latched or not standing_engine_off
    efficient = (not math.isnan(powertrain.charge_efficiency)
                 and powertrain.charge_efficiency >= p.charge_min_engine_efficiency)
    charge = engine_on and not braking and (latched or (soc < soc_high and efficient))
    return latched, RapsCommand(engine_on=engine_on, regen_enabled=regen, charge_enabled=charge,
                                pto_active=regen or charge, stationary=work_site, aux_follow_w=0.0,
                                max_dc_power_w=max(pack.charge_power_limit_w + aux_w, 0.0), soc_used=soc,
                                charge_latched=latched)
