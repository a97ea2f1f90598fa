"""Where the service day stands, as the standard MissionPhase signal: what ends a node-graph run.

The day (service_day.py) is a sequence of phases, the runs of equal ``kind``: drive legs (KIND_TRACTION)
and work-site stops (KIND_WORK_STOP). The phase stamped t_k is that of interval k, the interval the
supervisor's decision stamped t_k is for; at t_N (N = the day's steps, when the powertrain has accounted
the last interval) the day is ``finished`` (KIND_DONE), so the graph's recorder ends the run at the step
the in-process engine ends at.

:class:`PhasedSupervisor` is the supervisor of the graph: the same decisions, plus the phase as a third
output (the in-process engine counts the steps itself and needs none).
"""
from __future__ import annotations

import bisect
import math

import numpy as np

from raps_core import signals as core_signals
from raps_core.signals import MissionPhase
from raps_service.service_day import KIND_WORK_SITE, DaySchedule
from raps_service.service_signals import PowertrainState, RapsCommand
from raps_service.service_supervisor import Supervisor, SupervisorState

MISSION_NAME = "service_day"
NAN = math.nan


class DayPhases:
    """The phases of a day: ``at(k)`` is the MissionPhase of interval k (finished from k = N on)."""

    def __init__(self, day: DaySchedule) -> None:
        self.day = day
        kind = np.asarray(day.kind)
        changes = np.flatnonzero(np.diff(kind)) + 1
        self._starts = [0, *(int(c) for c in changes)] if len(kind) else []
        ends = [*self._starts[1:], len(kind)]
        speeds = np.asarray(day.speed_mps, dtype=float)
        self._phases: list[tuple[int, int, bool, str, float]] = []
        legs = sites = 0
        for start, end in zip(self._starts, ends):
            stop = int(kind[start]) == KIND_WORK_SITE
            if stop:
                sites += 1
                name, distance = f"work site {sites}", NAN
            else:
                legs += 1
                # Σ V_Des·dt over the leg (service_day: V_Des is the mean of the interval's end speeds).
                v = speeds[start:end + 1]
                name, distance = f"leg {legs}", float(np.sum(0.5 * (v[1:] + v[:-1])) * day.dt_s)
            self._phases.append((start, end, stop, name, distance))

    @property
    def count(self) -> int:
        return len(self._phases)

    def at(self, k: int) -> MissionPhase:
        dt = self.day.dt_s
        if k >= self.day.steps:
            return MissionPhase(mission=MISSION_NAME, index=self.count, count=self.count,
                                kind=MissionPhase.KIND_DONE, name="done", finished=True)
        index = bisect.bisect_right(self._starts, k) - 1
        start, end, stop, name, distance = self._phases[index]
        return MissionPhase(
            mission=MISSION_NAME, index=index, count=self.count,
            kind=MissionPhase.KIND_WORK_STOP if stop else MissionPhase.KIND_TRACTION, name=name,
            elapsed_s=(k - start) * dt, duration_s=(end - start) * dt if stop else NAN,
            target_distance_m=distance, finished=False)


class PhasedSupervisor:
    """:class:`~raps_service.service_supervisor.Supervisor` with the day's phase added to its outputs.

    step(state, pack=, powertrain_state=, dt_s=) -> (state, (RapsCommand, PowerFlow, MissionPhase)).
    """

    def __init__(self, supervisor: Supervisor) -> None:
        self.supervisor = supervisor
        self.phases = DayPhases(supervisor.day)

    def initial_state(self) -> SupervisorState:
        return self.supervisor.initial_state()

    def initial_output(self, state: SupervisorState
                       ) -> tuple[RapsCommand, core_signals.PowerFlow, MissionPhase]:
        command, flow = self.supervisor.initial_output(state)
        return command, flow, self.phases.at(state.interval)

    def step(self, state: SupervisorState, *, pack: core_signals.PackState, powertrain_state: PowertrainState,
             dt_s: float) -> tuple[SupervisorState, tuple[RapsCommand, core_signals.PowerFlow, MissionPhase]]:
        state, (command, flow) = self.supervisor.step(state, pack=pack, powertrain_state=powertrain_state,
                                                      dt_s=dt_s)
        return state, (command, flow, self.phases.at(state.interval))
