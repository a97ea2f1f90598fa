"""Live supervisor node: PackState, PowertrainState, next WheelDemand (t_{k-1}), task/command (held) →
RapsCommand, PowerFlow, MissionPhase (t_k).

Seed 000's power-management rules on the commanded interval of ``raps run --live --vehicle service_van``,
wrapped by :class:`raps_service.live_supervisor.LiveSupervisor`: ``wheel/next`` stamped t_{k-1} is the
interval k the decision is for (raps_service.live_vehicle); the task server's command says whether the
vehicle works (the work site's auxiliaries and the step's equipment on the bus) or stands plugged in
(PowerFlow.charger_power_w: the charger into the bus, within what the pack takes). Parameters:
``supervisor.*``, ``day.*`` (the auxiliary loads), ``ees.*``, ``bms.*`` and ``sim.step_s``.

Status (:class:`LiveSupervisorMonitor`): the command (mode, task, step), the engine, the charger's power
and the power the pack left unserved (ERROR when a demand went unserved since the last report).
"""
from __future__ import annotations

from typing import Any, Mapping

from raps_msgs.msg import WheelDemand as WheelDemandMsg

from raps_core import signals
from raps_lockstep import diagnostics
from raps_lockstep.diagnostics import OK
from raps_lockstep.node import signal_input
from raps_lockstep.node_main import main_of
from raps_service import components
from raps_service.live_supervisor import LiveSupervisor
from raps_service.live_vehicle_node import hold_task_command
from raps_service.service_node import ServiceNode, SupervisorMonitor, supervisor_inputs, supervisor_outputs
from raps_service.service_signals import RapsCommand, WheelDemand


class LiveSupervisorMonitor(SupervisorMonitor):
    """The command (mode, task, step), the engine, the charger (SupervisorMonitor: unserved power, the latch)."""

    def describe(self, status: diagnostics.Status, command: RapsCommand, flow: signals.PowerFlow,
                 phase: signals.MissionPhase) -> None:
        if flow.charger_power_w > 0.0:
            status.flag(OK, f"plugged in, charger {flow.charger_power_w:.0f} W")
        status.value("task_mode", phase.name)
        status.value("task_id", phase.mission)
        status.value("task_step", phase.index)
        status.fields(command, "engine_on", "regen_enabled", "charge_enabled")
        status.fields(flow, "aux_power_w", "equipment_power_w", "charger_power_w")


class LiveSupervisorNode(ServiceNode):
    """Thin wrapper around :class:`raps_service.live_supervisor.LiveSupervisor`."""

    MONITOR = LiveSupervisorMonitor

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "live_supervisor", sections=components.LIVE_SUPERVISOR_SECTIONS,
            inputs=supervisor_inputs(signal_input("next_demand", "wheel/next", WheelDemandMsg, WheelDemand)),
            outputs=supervisor_outputs(), **node_kwargs)
        hold_task_command(self)

    def make_component(self, params: Mapping[str, Any]) -> LiveSupervisor:
        return components.live_supervisor(params)


main = main_of(LiveSupervisorNode)


if __name__ == "__main__":
    raise SystemExit(main())
