"""Task following: the energy supervisor doing what a TaskCommand asks, instead of its scripted mission.

In live mode the fleet's task server (:mod:`raps_fleet.task_manager`) publishes on ``task/command``
what the vehicle should do now (raps_msgs/TaskCommand, :class:`raps_core.signals.TaskCommand`). Given
one, the supervisor follows it and leaves its mission where it is:

- DRIVE: a leg (the trapezoid of :mod:`raps_controller.speed_loop`, from standstill, at up to
  ``speed_mps`` and the track's lowest speed limit on the way) towards ``target_chainage_m``, forward
  or backward as the target lies; once a leg has stopped, a new one covers what is left if that is
  more than ``TASK_ARRIVAL_M``; then the vehicle is held there. Direction 0 (the task server's "you
  are there") holds.
- WORK: held, with ``equipment_power_w`` on the bus.
- CHARGE: held; at standstill the supervisor asks the charger for its DC power within what the bus
  takes, min(``charge_power_w``, P_charge_limit + P_loads) (as :class:`raps_fleet.chargers.Charger`
  delivers it), reported as :attr:`TaskFollowState.charger_power_w`; a running genset covers only
  what the charger leaves.
- HOLD (also what a cancel sends) and IDLE: held.

A new command (mode, task, step, target or direction changed) drops the leg under way: the vehicle
brakes to a stop, and the new leg starts from standstill. Traction withheld (the DOD rule of
:mod:`raps_controller.power_management`) drops the leg too; a new one follows once traction is back.

Backwards the drive is in reverse (``gear`` −1) and every request is the mirror image of the forward
one: the speed reference and the driving torque are negative, braking and holding torques positive
(against backward motion), regeneration is braking while moving backwards. The gear is the last
leg's direction, so a vehicle held after a reverse leg holds in reverse.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from raps_core import signals

from raps_controller.mission_follower import TIME_EPS, MissionFollower
from raps_controller.supervisor_params import SupervisorParams

# A drive task with less than this left to its target needs no further leg: half the fleet's arrival
# tolerance (raps_fleet tasks.arrival_tolerance_m, 0.5 m), so a stop the supervisor takes for arrived
# is one for the fleet too. A leg stops up to ~0.3 m short of its end on the flat at 9 km/h (dt 0.1 s).
TASK_ARRIVAL_M = 0.25

_MODE_NAMES = {signals.TaskCommand.MODE_IDLE: "idle", signals.TaskCommand.MODE_DRIVE: "drive",
               signals.TaskCommand.MODE_WORK: "work", signals.TaskCommand.MODE_CHARGE: "charge",
               signals.TaskCommand.MODE_HOLD: "hold"}
_PHASE_KINDS = {signals.TaskCommand.MODE_DRIVE: signals.MissionPhase.KIND_TRACTION,
                signals.TaskCommand.MODE_WORK: signals.MissionPhase.KIND_EQUIPMENT,
                signals.TaskCommand.MODE_CHARGE: signals.MissionPhase.KIND_WORK_STOP}


@dataclass
class TaskFollowState:
    """Caller-owned state of the command being followed (inside SupervisorState.task)."""

    mode: int = 0
    task_id: str = ""
    step_index: int = 0
    target_m: float = math.nan
    direction: int = 0
    elapsed_s: float = 0.0                # time since this command arrived
    leg_profile: tuple[float, float, float, float] | None = None   # None: no leg under way
    leg_start_s: float = 0.0              # command time at which the leg began
    start_m: float = math.nan             # where the command found the vehicle
    gear: float = 1.0                     # +1 forward, -1 reverse: the sense of the torque request
    charger_power_w: float = 0.0          # DC power asked of the charger (CHARGE at standstill)

    # Written out (not generated) so that mypyc compiles it: see signals.py.
    def __init__(self, mode: int = 0, task_id: str = "", step_index: int = 0, target_m: float = math.nan,
                 direction: int = 0, elapsed_s: float = 0.0,
                 leg_profile: tuple[float, float, float, float] | None = None, leg_start_s: float = 0.0,
                 start_m: float = math.nan, gear: float = 1.0, charger_power_w: float = 0.0) -> None:
        self.mode = mode
        self.task_id = task_id
        self.step_index = step_index
        self.target_m = target_m
        self.direction = direction
        self.elapsed_s = elapsed_s
        self.leg_profile = leg_profile
        self.leg_start_s = leg_start_s
        self.start_m = start_m
        self.gear = gear
        self.charger_power_w = charger_power_w


def _same(a: float, b: float) -> bool:
    return a == b or (a != a and b != b)


class TaskFollower:
    """Legs, holding, equipment and charger requests for one TaskCommand after another (module doc)."""

    def __init__(self, params: SupervisorParams, follower: MissionFollower) -> None:
        self.params = params
        self._follower = follower     # for the legs: the mission's track and its speed limits

    def advance(self, prev: TaskFollowState | None, task: signals.TaskCommand, position_m: float,
                speed_mps: float, withheld: bool, charge_limit_w: float, aux_w: float,
                dt_s: float) -> TaskFollowState:
        """The command's state one step on (its clock advanced), for the Odometry stamped t_{k-1}."""
        p = self.params
        if (prev is None or task.mode != prev.mode or task.task_id != prev.task_id
                or task.step_index != prev.step_index or not _same(task.target_chainage_m, prev.target_m)
                or task.direction != prev.direction):
            elapsed, leg, leg_start, start_m = 0.0, None, 0.0, position_m
            gear = 1.0 if prev is None else prev.gear
        else:
            elapsed, leg, leg_start, start_m = prev.elapsed_s, prev.leg_profile, prev.leg_start_s, prev.start_m
            gear = prev.gear
        stopped = abs(speed_mps) <= p.stop_speed_mps
        if leg is not None:
            t_leg = elapsed - leg_start
            if withheld or (t_leg >= leg[2] * (1.0 - TIME_EPS) and (stopped or t_leg >= leg[2] + p.stop_timeout_s)):
                leg = None
        gap = task.target_chainage_m - position_m
        if (leg is None and stopped and not withheld and task.mode == signals.TaskCommand.MODE_DRIVE
                and task.direction != 0 and task.speed_mps > 0.0 and abs(gap) > TASK_ARRIVAL_M):
            gear = 1.0 if gap > 0.0 else -1.0
            leg = self._follower.leg_at(task.speed_mps, position_m, abs(gap), gear)
            leg_start = elapsed
        charger_w = 0.0
        if task.mode == signals.TaskCommand.MODE_CHARGE and stopped and task.charge_power_w > 0.0:
            charger_w = min(task.charge_power_w, max(charge_limit_w, 0.0) + aux_w)
        return TaskFollowState(task.mode, task.task_id, task.step_index, task.target_chainage_m, task.direction,
                               elapsed + dt_s, leg, leg_start, start_m, gear, charger_w)

    @staticmethod
    def equipment_power_w(task: signals.TaskCommand) -> float:
        return task.equipment_power_w if task.mode == signals.TaskCommand.MODE_WORK else 0.0

    @staticmethod
    def phase_signal(task: signals.TaskCommand, follow: TaskFollowState,
                     gradient_permille: float) -> signals.MissionPhase:
        """The MissionPhase of a followed command: mission = the task, index = its step, never finished."""
        kind = _PHASE_KINDS.get(task.mode, signals.MissionPhase.KIND_IDLE)
        drive = task.mode == signals.TaskCommand.MODE_DRIVE
        return signals.MissionPhase(task.task_id, task.step_index, 0, kind, _MODE_NAMES.get(task.mode, "idle"),
                                    follow.elapsed_s, math.nan,
                                    abs(task.target_chainage_m - follow.start_m) if drive else math.nan,
                                    task.speed_mps if drive else math.nan, gradient_permille, False)

