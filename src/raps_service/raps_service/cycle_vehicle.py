"""Vehicle in backward mode: the component the drive cycle drives (seed 000 Fig. 3-9, its first block).

Its output at t_k is the wheel demand of the interval (t_k, t_k+1] that the day's cycle asks for (V_Des, A_Des
through the vehicle body, eq. 3-1 .. 3-7); it has no inputs. The powertrain accounts that interval at t_k+1.
"""
from __future__ import annotations

from raps_service.service_day import DaySchedule
from raps_service.service_signals import WheelDemand
from raps_service.vehicle_body import VehicleBody


class CycleVehicle:
    """initial_state() -> k = 0; step(k, dt_s=) -> (k + 1, WheelDemand of interval k + 1)."""

    def __init__(self, body: VehicleBody, day: DaySchedule) -> None:
        self.body = body
        self.day = day

    def initial_state(self) -> int:
        return 0

    def initial_output(self, state: int) -> WheelDemand:
        return self.body.demand(*self.day.interval(state))

    def step(self, state: int, *, dt_s: float) -> tuple[int, WheelDemand]:
        if dt_s != self.day.dt_s:
            raise ValueError(f"dt_s = {dt_s!r} differs from the day's step {self.day.dt_s!r}")
        k = state + 1
        return k, self.body.demand(*self.day.interval(k))
