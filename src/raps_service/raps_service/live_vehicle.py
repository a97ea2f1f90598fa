"""The service vehicle of live mode: the drive cycle replaced by a command (seed 000 Fig. 3-9, first block).

In a service day :class:`raps_service.cycle_vehicle.CycleVehicle` outputs the wheel demand the UDDS asks
for; here the task server's command (raps_msgs/TaskCommand, :class:`raps_core.signals.TaskCommand`) makes
the desired speed (:mod:`raps_service.route_drive`): DRIVE to ``target_chainage_m`` along the route at up
to ``speed_mps``; every other mode (IDLE, HOLD, WORK, CHARGE) stands, braking first at the service
deceleration if it moves. The body turns V_Des and A_Des into the wheel demand (eq. 3-1 .. 3-7), and
the backward-looking powertrain follows it exactly, so the position is the integral of the profile.

The route is driven either way: a road vehicle turns round to go back (the turn itself is not
modelled); the wheels see the speed along the road. What the vehicle reports is in the route's frame,
as the APLA100-E's is in its track's: the odometry's pose x is the chainage, its twist x the speed along
increasing chainage (negative going back), and the heading stays the route's (not flipped by the turn).

One interval ahead: the supervisor decides for interval k at t_k from what it knows at t_k-1 (every
step input of the graph is one step old), so at t_k this vehicle outputs the demand of interval k,
committed one step before, and commits the demand of interval k+1 (``wheel/next``), which the
supervisor reads at t_k+1. A new command therefore takes effect one step after it is seen.

step(state, task=, dt_s=) -> (state, (WheelDemand of interval k, WheelDemand of interval k+1, Odometry at t_k)).
"""
from __future__ import annotations

from dataclasses import dataclass

from raps_core import signals
from raps_service.route_drive import AccelLimit, LiveDriveParams, next_speed_mps
from raps_service.service_signals import WheelDemand
from raps_service.vehicle_body import VehicleBody

MODE_DRIVE = signals.TaskCommand.MODE_DRIVE


@dataclass(frozen=True, slots=True)
class LiveVehicleState:
    """Caller-owned state: the position and speed at t_k, and the two intervals committed (k and k+1),
    each as its end speed and its direction along the route (+1 increasing chainage, -1 back)."""

    position_m: float
    speed_mps: float = 0.0
    now_end_mps: float = 0.0        # v_k+1: interval k runs from speed_mps to it
    now_direction: int = 1
    next_end_mps: float = 0.0       # v_k+2: interval k+1 runs from now_end_mps to it
    next_direction: int = 1


class LiveVehicle:
    """The live service vehicle (see the module docstring)."""

    def __init__(self, body: VehicleBody, params: LiveDriveParams, dt_s: float,
                 accel_limit: AccelLimit | None = None) -> None:
        if not dt_s > 0.0:
            raise ValueError(f"sim.step_s = {dt_s!r} must be > 0")
        self.body = body
        self.params = params
        self.dt_s = dt_s
        self.accel_limit = accel_limit      # the engine's (raps_service.traction_limit)

    def initial_state(self) -> LiveVehicleState:
        return LiveVehicleState(position_m=self.params.initial_position_m)

    def initial_output(self, state: LiveVehicleState) -> tuple[WheelDemand, WheelDemand, signals.Odometry]:
        return self._outputs(state)

    def step(self, state: LiveVehicleState, *, task: signals.TaskCommand,
             dt_s: float) -> tuple[LiveVehicleState, tuple[WheelDemand, WheelDemand, signals.Odometry]]:
        if dt_s != self.dt_s:
            raise ValueError(f"dt_s = {dt_s!r} differs from the vehicle's step {self.dt_s!r}")
        # t_k: interval k-1 (speed_mps -> now_end_mps) is behind; interval k is the committed next one.
        position = state.position_m + state.now_direction * 0.5 * (state.speed_mps + state.now_end_mps) * dt_s
        start_m = position + state.next_direction * 0.5 * (state.now_end_mps + state.next_end_mps) * dt_s
        end_mps, direction = self.plan(start_m, state.next_end_mps, state.next_direction, task)
        state = LiveVehicleState(position, state.now_end_mps, state.next_end_mps, state.next_direction,
                                 end_mps, direction)
        return state, self._outputs(state)

    def plan(self, position_m: float, speed_mps: float, direction: int,
             task: signals.TaskCommand) -> tuple[float, int]:
        """(end speed, direction) of the interval that starts at ``position_m`` at ``speed_mps``."""
        p, dt = self.params, self.dt_s
        brake = max(speed_mps - p.decel_mps2 * dt, 0.0)
        if task.mode != MODE_DRIVE or task.direction == 0 or not task.speed_mps > 0.0 \
                or task.target_chainage_m != task.target_chainage_m:
            return brake, direction
        gap = task.target_chainage_m - position_m
        ahead = 1 if gap >= 0.0 else -1
        if speed_mps > 0.0 and ahead != direction:
            return brake, direction              # the target is behind: stop first, then turn round
        direction = ahead if speed_mps == 0.0 else direction
        return next_speed_mps(speed_mps, abs(gap), min(task.speed_mps, p.max_speed_mps), p, dt,
                              self.accel_limit), direction

    def _outputs(self, state: LiveVehicleState) -> tuple[WheelDemand, WheelDemand, signals.Odometry]:
        dt = self.dt_s
        now = self.body.demand(0.5 * (state.speed_mps + state.now_end_mps),
                               (state.now_end_mps - state.speed_mps) / dt)                       # (3-1 .. 3-7)
        after = self.body.demand(0.5 * (state.now_end_mps + state.next_end_mps),
                                 (state.next_end_mps - state.now_end_mps) / dt)
        odometry = signals.Odometry(position_m=state.position_m,
                                    speed_mps=state.now_direction * state.speed_mps + 0.0,   # no -0.0
                                    gradient_permille=0.0)
        return now, after, odometry
