"""The base of the service vehicles' lockstep nodes (cycle vehicle, powertrain, supervisors), and what the
two supervisor nodes (the service day's, live mode's) share: their ports and the core of their status."""
from __future__ import annotations

from typing import Any, Mapping

from raps_msgs.msg import MissionPhase, PackState, PowerFlow
from raps_msgs.msg import PowertrainState as PowertrainStateMsg, RapsCommand as RapsCommandMsg

from raps_core import signals
from raps_core.parameters import BACKWARD_STEP_S_RANGE
from raps_lockstep import diagnostics
from raps_lockstep.diagnostics import OK
from raps_lockstep.node import Input, LockstepNode, Output, signal_input, signal_output
from raps_service.service_signals import PowertrainState, RapsCommand


class ServiceNode(LockstepNode):
    """A lockstep node of a backward-looking service vehicle: steps in the backward models' step range
    (the drive cycle's 1 s) and, started bare, takes the service van's parameters."""

    STEP_S_RANGE = BACKWARD_STEP_S_RANGE
    DEFAULT_VEHICLE = "service_van"


def supervisor_inputs(*extra: Input) -> list[Input]:
    """A supervisor's inputs: the pack and the powertrain's report (t_{k-1}), then ``extra``."""
    return [signal_input("pack", "battery/pack", PackState, signals.PackState),
            signal_input("powertrain_state", "powertrain/state", PowertrainStateMsg, PowertrainState), *extra]


def supervisor_outputs() -> list[Output]:
    """A supervisor's outputs: (RapsCommand, PowerFlow, MissionPhase)."""
    return [signal_output("raps/command", RapsCommandMsg, RapsCommand, pick=0),
            signal_output("power_flow", PowerFlow, signals.PowerFlow, pick=1),
            signal_output("mission/phase", MissionPhase, signals.MissionPhase, pick=2)]


class SupervisorMonitor(diagnostics.Monitor):
    """A supervisor's status: ERROR when a demand went unserved since the last report (its PackState, one
    step behind), engine charging at low SOC at level OK, the unserved power's values; between them what
    :meth:`describe` adds of the supervisor's own."""

    ok_message = "OK"

    def __init__(self, dt_s: float) -> None:
        self.unserved = diagnostics.UnservedPower(dt_s)

    def observe(self, results: tuple, inputs: Mapping[str, Any] | None) -> None:
        self.unserved.observe(inputs)

    def report(self, status: diagnostics.Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        command, flow, phase = results
        self.unserved.flag(status)
        if command.charge_latched:
            status.flag(OK, "engine charging at low SOC (latched until the high threshold)")
        self.describe(status, command, flow, phase)
        self.unserved.values(status, inputs)
        self.unserved.reported()

    def describe(self, status: diagnostics.Status, command: RapsCommand, flow: signals.PowerFlow,
                 phase: signals.MissionPhase) -> None:
        """The supervisor's own flags and values."""
