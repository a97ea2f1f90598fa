"""The power-management controller of live mode: seed 000's rules on the commanded interval.

The service day's supervisor (:class:`raps_service.service_supervisor.Supervisor`) takes each interval's facts
(moving, braking, at a work site, the auxiliary load) from the day's schedule. In live mode the day is
replaced by the task server's command (raps_msgs/TaskCommand) and the vehicle's committed interval
(``wheel/next``, :class:`raps_service.live_vehicle.LiveVehicle`), and the same rules
(:func:`raps_service.service_supervisor.decide_interval`) decide on them:

- moving (DRIVE, or braking to a stand): the driving auxiliary load ``day.driving_aux_power_w``;
  regeneration while braking above the threshold speed, engine charging by rules 1-3;
- standing at work (WORK): the vehicle at a work site as in the day, the engine off unless the
  low-SOC rule (rule 2) latches it, then at its stationary speed; the load is the work site's
  ``day.work_site_aux_power_w`` (seed 000's auxiliaries) plus the step's ``equipment_power_w``;
- standing plugged in (CHARGE): seed 000 Fig. 3.1's plug-in charging into the RAPS pack: the charger
  offers ``charge_power_w``; the bus takes min(that, P_charge_limit + P_loads) (as
  :class:`raps_fleet.chargers.Charger` delivers it, so nothing is refused by the pack); the engine
  stays off while plugged in (the charger charges), the stand-by load runs;
- standing otherwise (IDLE, HOLD): parked, the engine off (seed 000 "Vehicle Stops": the RAPS is
  there so that the vehicle does not idle) unless rule 2 latches it. The stand-by load is the driving
  one (beacons, radio, computer); assumption: seed 000 has no parked vehicle.

Its third output is the MissionPhase of the command (mission = task, index = step, never finished:
a live run ends on a signal). step(state, pack=, powertrain_state=, next_demand=, task=, dt_s=) ->
(state, (RapsCommand, PowerFlow, MissionPhase)).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from raps_core import signals
from raps_core.signals import MissionPhase
from raps_service.service_day import DayParams
from raps_service.service_signals import PowertrainState, RapsCommand, WheelDemand
from raps_service.service_supervisor import SupervisorParams, decide_interval

TaskCommand = signals.TaskCommand
MODE_NAMES = {TaskCommand.MODE_IDLE: "idle", TaskCommand.MODE_DRIVE: "drive", TaskCommand.MODE_WORK: "work",
              TaskCommand.MODE_CHARGE: "charge", TaskCommand.MODE_HOLD: "hold"}
_PHASE_KINDS = {TaskCommand.MODE_DRIVE: MissionPhase.KIND_TRACTION, TaskCommand.MODE_WORK: MissionPhase.KIND_EQUIPMENT,
                TaskCommand.MODE_CHARGE: MissionPhase.KIND_WORK_STOP}
LIVE_MISSION = "live"


@dataclass(frozen=True, slots=True)
class LiveSupervisorState:
    """Caller-owned state: the low-SOC latch, and the command followed and for how long [s]."""

    latched: bool = False
    command: tuple = ()
    elapsed_s: float = 0.0


@dataclass(frozen=True, slots=True)
class IntervalFacts:
    """What the rules need to know of one interval."""

    moving: bool
    braking: bool
    speed_mps: float
    aux_power_w: float
    equipment_power_w: float
    plugged_in: bool


class LiveSupervisor:
    """Seed 000's power management on commanded intervals (see the module docstring)."""

    def __init__(self, params: SupervisorParams, day: DayParams, *, soc_floor: float) -> None:
        self.params = params
        self.day = day
        self.soc_low, self.soc_high = params.thresholds(soc_floor)

    def initial_state(self) -> LiveSupervisorState:
        return LiveSupervisorState()

    def facts(self, demand: WheelDemand, task: TaskCommand) -> IntervalFacts:
        """The interval's facts from its committed wheel demand and the command in force."""
        moving = not demand.standing
        working = not moving and task.mode == TaskCommand.MODE_WORK
        plugged = not moving and task.mode == TaskCommand.MODE_CHARGE and task.charge_power_w > 0.0
        aux = self.day.work_site_aux_power_w if working else self.day.driving_aux_power_w
        equipment = max(task.equipment_power_w, 0.0) if working else 0.0
        return IntervalFacts(moving, moving and demand.braking, demand.speed_mps, aux, equipment, plugged)

    def initial_output(self, state: LiveSupervisorState) -> tuple[RapsCommand, signals.PowerFlow, MissionPhase]:
        aux = self.day.driving_aux_power_w
        return (RapsCommand(engine_on=False, stationary=True, max_dc_power_w=aux), signals.PowerFlow(aux),
                self.phase(TaskCommand(), 0.0))

    def step(self, state: LiveSupervisorState, *, pack: signals.PackState, powertrain_state: PowertrainState,
             next_demand: WheelDemand, task: TaskCommand, dt_s: float
             ) -> tuple[LiveSupervisorState, tuple[RapsCommand, signals.PowerFlow, MissionPhase]]:
        f = self.facts(next_demand, task)
        loads = f.aux_power_w + f.equipment_power_w
        latched, command = decide_interval(
            self.params, self.soc_low, self.soc_high, state.latched, pack=pack, powertrain=powertrain_state,
            moving=f.moving, braking=f.braking, speed_mps=f.speed_mps, work_site=not f.moving, aux_w=loads)
        charger = 0.0
        if f.plugged_in:
            # The charger follows the BMS's request: at most what the pack accepts plus the loads.
            charger = min(task.charge_power_w, max(pack.charge_power_limit_w, 0.0) + loads)
            command = RapsCommand(engine_on=False, stationary=True, max_dc_power_w=command.max_dc_power_w,
                                  soc_used=command.soc_used, charge_latched=latched)
        key = (task.mode, task.task_id, task.step_index)
        elapsed = state.elapsed_s + dt_s if key == state.command else 0.0
        flow = signals.PowerFlow(aux_power_w=f.aux_power_w, equipment_power_w=f.equipment_power_w,
                                 regen_enabled=command.regen_enabled, soc_used=pack.soc_estimated,
                                 charger_power_w=charger, speed_reference_mps=f.speed_mps)
        return LiveSupervisorState(latched, key, elapsed), (command, flow, self.phase(task, elapsed))

    @staticmethod
    def phase(task: TaskCommand, elapsed_s: float) -> MissionPhase:
        """The MissionPhase of a followed command: mission = the task, index = its step, never finished."""
        return MissionPhase(mission=task.task_id or LIVE_MISSION, index=task.step_index, count=0,
                            kind=_PHASE_KINDS.get(task.mode, MissionPhase.KIND_IDLE),
                            name=MODE_NAMES.get(task.mode, "idle"), elapsed_s=elapsed_s, duration_s=math.nan,
                            target_distance_m=math.nan, finished=False)
