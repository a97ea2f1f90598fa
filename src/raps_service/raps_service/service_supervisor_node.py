"""Service supervisor node: PackState, PowertrainState (t_{k-1}) → RapsCommand, PowerFlow, MissionPhase (t_k).

Seed 000's power-management rules for the service vehicle (regeneration, engine charging, anti-idling),
wrapped by :class:`raps_service.day_phase.PhasedSupervisor`: the decision for interval k, the auxiliary
load the battery serves (PowerFlow.aux_power_w) and the day's phase, ``finished`` at the end of the day.
Parameters: ``supervisor.*``, ``vehicle.*``, ``ees.*``, ``bms.*``, ``day.*`` and ``sim.step_s``.

Status (:class:`ServiceSupervisorMonitor`): the day (phase, outcome), the engine and the low-SOC
charging latch, and the power the pack left unserved (its PackState, one step behind). ERROR when a
demand went unserved since the last report; engine charging at low SOC and the completed day are said
at level OK.
"""
from __future__ import annotations

from typing import Any, Mapping

from raps_core import signals
from raps_lockstep import diagnostics
from raps_lockstep.diagnostics import OK
from raps_lockstep.node_main import main_of
from raps_service import components
from raps_service.day_phase import PhasedSupervisor
from raps_service.service_node import ServiceNode, SupervisorMonitor, supervisor_inputs, supervisor_outputs
from raps_service.service_signals import RapsCommand


class ServiceSupervisorMonitor(SupervisorMonitor):
    """The day (phase, outcome), the engine (SupervisorMonitor: unserved power, the latch)."""

    def describe(self, status: diagnostics.Status, command: RapsCommand, flow: signals.PowerFlow,
                 phase: signals.MissionPhase) -> None:
        if phase.finished:
            status.flag(OK, "day completed")
        status.value("mission", phase.mission)
        status.value("phase", phase.name)
        status.value("phase_index", phase.index)
        status.value("phase_count", phase.count)
        status.value("mission_outcome", "completed" if phase.finished else "under way")
        status.fields(command, "engine_on", "regen_enabled", "charge_enabled", "charge_latched", "soc_used")
        status.fields(flow, "aux_power_w")


class ServiceSupervisorNode(ServiceNode):
    """Thin wrapper around :class:`raps_service.day_phase.PhasedSupervisor`."""

    MONITOR = ServiceSupervisorMonitor

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("service_supervisor", sections=components.SUPERVISOR_SECTIONS, inputs=supervisor_inputs(),
                         outputs=supervisor_outputs(), **node_kwargs)

    def make_component(self, params: Mapping[str, Any]) -> PhasedSupervisor:
        return components.supervisor(params, self.dt_s)


main = main_of(ServiceSupervisorNode)


if __name__ == "__main__":
    raise SystemExit(main())
