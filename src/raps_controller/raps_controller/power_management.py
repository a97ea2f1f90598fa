"""Power management of the energy supervisor: seed 000's "Braking" and "Vehicle Movement / Stops" rules.

The rules act on the BMS estimated SOC (what a real controller sees):

- regeneration allowed when braking (T < 0 while moving forward; T > 0 while moving backwards), above
  ``regen_min_speed_mps`` and at SOC < ``soc_full``. Seed 000 suggests 16 km/h for road vehicles; the
  APLA100-E runs at 9 km/h at most, so 16 km/h would forbid all regeneration: 1 km/h is used, below
  which the last 0.08 m of a 0.5 m/s² stop is left to the friction brakes (and the motor's low-speed
  efficiency is poor). The regen power limit is the pack's charge limit plus, with the chopper
  enabled, what the chopper takes at the bus voltage within its current rating as derated at that
  moment: the supervisor keeps a copy of the chopper's state (:class:`raps_plant.braking_chopper.
  ChopperModelState`) and steps it with the chopper's own :meth:`~raps_plant.braking_chopper.
  BrakingChopper.step` on the PackState it receives (the chopper's input; the chopper's other input,
  ``chopper_enabled``, is the supervisor's own constant), so the copy is the chopper's state exactly,
  one step behind, and its rating filter and derating rule exist once, in the chopper model.
- genset (seed 000 rules 1-3; a state machine with minimum on and off times): it starts below
  ``soc_low`` whatever its efficiency (rule 2), or below ``soc_high`` when the engine efficiency at
  the operating point it would run at, η_E(min(P_set, P_charge + P_loads)) (seed 000 eq. 3-32), is
  at least ``genset_min_efficiency`` (rule 1, 30 %); never starts while braking and delivers no power
  while braking (rule 3: it idles); once on it runs until the SOC reaches ``genset_stop_soc`` (or, on
  rule 1, the efficiency criterion fails) and has run ``genset_min_on_s``; once off it stays off for
  ``genset_min_off_s``. So a run of T seconds has at most 1 + T / (min_on + min_off) starts.
- DOD: at SOC ≤ ``soc_min`` (seed 002 §4.2 DOD 80 % plus a margin for the estimate's error), or with
  no discharge power from the pack (contactor open), traction is withheld until the SOC is back at
  ``soc_resume`` (braking stays allowed); the genset's rule 2 recharges. Withheld with nothing to
  recharge the pack (no genset, or the pack disconnected) for ``stranded_timeout_s``, the mission is
  aborted (:mod:`raps_controller.supervisor`).
"""
from __future__ import annotations

import math
from typing import Any

from raps_core import signals

from raps_controller.supervisor_params import SupervisorParams


class PowerManagement:
    """The seed 000 rules: regeneration and its limit, the genset's state machine, the DOD floor."""

    def __init__(self, params: SupervisorParams, *, genset: Any, chopper: Any) -> None:
        """``genset``: DieselGenerator; ``chopper``: BrakingChopper (its rating and its own step)."""
        self.params = params
        self.genset = genset
        self.chopper = chopper
        if params.genset_power_w > genset.max_power_w:
            raise ValueError(f"supervisor.genset_power_w = {params.genset_power_w} exceeds the genset rating "
                             f"genset.rated_power_w = {genset.max_power_w}")
        self.genset_op_w = params.genset_power_w
        # η_E ≥ genset_min_efficiency at the last operating power asked (the power rarely changes).
        self._efficiency_memo = (math.nan, False)
        # The chopper's other input: the supervisor's own (constant) enable flag.
        self._chopper_flow = signals.PowerFlow(chopper_enabled=params.chopper_enabled)
        self.chopper_rest = chopper.initial_state()

    # -- DOD -------------------------------------------------------------------------------------

    def traction_withheld(self, was_withheld: bool, soc: float, no_discharge: bool) -> bool:
        """Hysteresis: withheld at the floor (or without discharge power), back only at soc_resume."""
        p = self.params
        return no_discharge or (soc < p.soc_resume if was_withheld else soc <= p.soc_min)

    def nothing_recharges(self, pack: signals.PackState, no_discharge: bool) -> bool:
        """No genset, or the pack cut off (no discharge and no charge power): withheld traction never
        comes back."""
        return self.genset_op_w <= 0.0 or (no_discharge and pack.charge_power_limit_w <= 0.0)

    # -- braking ---------------------------------------------------------------------------------

    def braking(self, torque_nm: float, speed_mps: float, reverse: bool = False) -> bool:
        """A request against the motion while moving (seed 000 rule 3's "braking")."""
        against = torque_nm > 0.0 if reverse else torque_nm < 0.0
        return against and abs(speed_mps) > self.params.stop_speed_mps

    def regen_allowed(self, torque_nm: float, speed_mps: float, soc: float, reverse: bool = False) -> bool:
        p = self.params
        if reverse:
            return torque_nm > 0.0 and speed_mps < -p.regen_min_speed_mps and soc < p.soc_full
        return torque_nm < 0.0 and speed_mps > p.regen_min_speed_mps and soc < p.soc_full

    def regen_limit(self, chopper_state: Any, pack: signals.PackState, regen: bool,
                    dt_s: float) -> tuple[Any, float]:
        """(the chopper copy one step on, the regen power limit [W]) for the PackState stamped t_{k-1}."""
        chopper = self.chopper
        if chopper_state is None:
            chopper_state = self.chopper_rest
        # Stepped on what the chopper stepped on; a chopper at rest with nothing rejected stays exactly
        # so (the step would leave it unchanged).
        if pack.rejected_power_w > 0.0 or not chopper.at_rest(chopper_state):
            chopper_state, _ = chopper.step(chopper_state, power_flow=self._chopper_flow, pack=pack, dt_s=dt_s)
        if regen:
            limit = pack.charge_power_limit_w
            if self.params.chopper_enabled:
                limit += chopper.max_power_w(pack.voltage_v, chopper.current_limit_a(chopper_state))
        else:
            limit = 0.0
        return chopper_state, limit

    # -- genset ----------------------------------------------------------------------------------

    def _efficient(self, power_w: float) -> bool:
        """Seed 000 rule 1: η_E at the bus power the genset would deliver is ≥ genset_min_efficiency."""
        memo_power, ok = self._efficiency_memo
        if power_w != memo_power:
            ok = power_w > 0.0 and self.genset.efficiency_at(power_w) >= self.params.genset_min_efficiency
            self._efficiency_memo = (power_w, ok)
        return ok

    def genset_step(self, genset_on: bool, latched: bool, switch_s: float, soc: float, braking: bool,
                    charge_limit_w: float, aux_w: float, equipment_w: float, dt_s: float,
                    other_source_w: float = 0.0) -> tuple[bool, bool, float, float, float, float]:
        """The genset's state machine one step on: (on, latched by rule 2, time since it last started or
        stopped, bus power, fuel rate, engine efficiency). ``other_source_w``: what another source (a
        charger) already feeds the bus, which the genset need not cover."""
        p = self.params
        since = switch_s + dt_s
        forced = soc < p.soc_low or soc <= p.soc_min
        if genset_on or soc < p.soc_high or forced:
            # The bus power it would deliver: no more than the pack can absorb on top of the standing
            # loads (the rest would be burnt).
            op_w = max(0.0, min(self.genset_op_w, charge_limit_w + aux_w + equipment_w - other_source_w))
            if genset_on:
                latched = latched or forced
                keep = soc < p.genset_stop_soc and (latched or self._efficient(op_w))
                if not keep and since >= p.genset_min_on_s:
                    genset_on, latched, since = False, False, 0.0
            elif (self.genset_op_w > 0.0 and not braking and since >= p.genset_min_off_s
                  and (forced or self._efficient(op_w))):
                genset_on, latched, since = True, forced, 0.0
        else:
            op_w = 0.0
        if genset_on:
            # Seed 000 rule 3: no charging from the engine while braking; it idles.
            genset_w = 0.0 if braking else op_w
            point = self.genset.operating_point(genset_w)
            return genset_on, latched, since, genset_w, point.fuel_rate_kgps, point.engine_efficiency
        return genset_on, latched, since, 0.0, 0.0, math.nan
