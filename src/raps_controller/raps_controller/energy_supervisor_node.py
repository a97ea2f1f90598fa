"""Energy supervisor node: Odometry, PackState (t_{k-1}) → DriveCommand, PowerFlow, MissionPhase (t_k).

PI speed control (seed 002 §3), seed 000 power management and the mission, wrapped by
:class:`raps_controller.supervisor.EnergySupervisor`. Parameters: ``supervisor.*``, ``loads.*``,
``vehicle.*``, ``drive.*``, ``genset.*``, ``chopper.*`` (the last four for the feed-forward, the
generator's operating point and the chopper capacity), ``mission.name`` (a built-in name or a
mission YAML path), ``mission.gradient_permille`` and ``sim.step_s``.

Status (:class:`SupervisorMonitor`): the mission (phase, outcome), the genset, traction withheld, and
the power the pack left unserved (its PackState, one step behind). ERROR when the mission was aborted
or a demand went unserved since the last report, WARN while traction is withheld at the SOC floor;
a running genset and a completed mission are said at level OK.

Live mode (``sim.live`` true, set by ``raps run --live``): the node also subscribes ``task/command``
(raps_msgs/TaskCommand from the vehicle's task server, RELIABLE + TRANSIENT_LOCAL depth 1 as the server
publishes it) and hands the latest one to the supervisor, which follows it instead of the mission
(MODE_IDLE until the first command: the vehicle stands). The command is not a step topic: what a step
gets depends on when it arrived (:meth:`raps_lockstep.node.LockstepNode.hold_latest`).
"""
from __future__ import annotations

from typing import Any, Mapping

from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from raps_msgs.msg import DriveCommand, MissionPhase, PackState, PowerFlow, TaskCommand
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from raps_controller.loads import LoadParams, Loads
from raps_controller import mission_file
from raps_controller.mission import DEFAULT_MISSION
from raps_controller.supervisor import ABORTED, EnergySupervisor, SupervisorParams
from raps_core import cdr, signals
from raps_lockstep import diagnostics
from raps_lockstep.diagnostics import ERROR, OK, WARN
from raps_lockstep.node import Input, LockstepNode, ParameterError, signal_input, signal_output
from raps_lockstep.node_main import main_of
from raps_plant.braking_chopper import BrakingChopper, ChopperParams
from raps_plant.diesel_generator import DieselGenerator, GensetParams
from raps_plant.traction_drive import DriveParams
from raps_plant.vehicle_dynamics import VehicleParams


LIVE_PARAMETER = "sim.live"
TASK_COMMAND_TOPIC = "task/command"
# As the task server publishes it (raps_fleet.task_server_node.COMMAND_QOS): the command in force
# reaches a supervisor that matched after it was sent.
TASK_COMMAND_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
_TASK_MODE_NAMES = {signals.TaskCommand.MODE_IDLE: "idle", signals.TaskCommand.MODE_DRIVE: "drive",
                    signals.TaskCommand.MODE_WORK: "work", signals.TaskCommand.MODE_CHARGE: "charge",
                    signals.TaskCommand.MODE_HOLD: "hold"}
_KIND_NAMES = {signals.MissionPhase.KIND_IDLE: "idle", signals.MissionPhase.KIND_TRACTION: "traction",
               signals.MissionPhase.KIND_EQUIPMENT: "equipment", signals.MissionPhase.KIND_WORK_STOP: "work_stop",
               signals.MissionPhase.KIND_DONE: "done"}


def task_command(msg: TaskCommand) -> signals.TaskCommand:
    """The supervisor's task input from a raps_msgs/TaskCommand."""
    return signals.TaskCommand(mode=int(msg.mode), task_id=msg.task_id, step_index=int(msg.step_index),
                               target_chainage_m=float(msg.target_chainage_m), direction=int(msg.direction),
                               speed_mps=float(msg.speed_mps), equipment_power_w=float(msg.equipment_power_w),
                               charger_id=msg.charger_id, charge_power_w=float(msg.charge_power_w))


def mission_outcome(phase: signals.MissionPhase) -> str:
    """"under way", "completed" or "aborted" (the supervisor's ABORTED phase)."""
    if not phase.finished:
        return "under way"
    return "aborted" if phase.name == ABORTED else "completed"


class SupervisorMonitor(diagnostics.Monitor):
    """The mission, the genset and unserved power (outputs: DriveCommand, PowerFlow, MissionPhase)."""

    ok_message = "OK"

    def __init__(self, dt_s: float) -> None:
        self.dt_s = dt_s
        self.unserved = diagnostics.UnservedPower(dt_s)
        self.genset_starts = 0
        self._genset_on = False

    def observe(self, results: tuple, inputs: Mapping[str, Any] | None) -> None:
        genset_on = results[1].genset_on
        if genset_on and not self._genset_on:
            self.genset_starts += 1
        self._genset_on = genset_on
        self.unserved.observe(inputs)

    def report(self, status: diagnostics.Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        flow, phase = results[1], results[2]
        outcome = mission_outcome(phase)
        withheld = bool(getattr(state, "withheld", False))
        if outcome == "aborted":
            status.flag(ERROR, f"mission aborted: {phase.name}")
        self.unserved.flag(status)
        if withheld:
            status.flag(WARN, "traction withheld at the SOC floor (supervisor.soc_min)")
        if flow.genset_on:
            status.flag(OK, f"genset on, {flow.genset_power_w:.0f} W")
        if outcome == "completed":
            status.flag(OK, "mission completed")
        status.value("mission", phase.mission)
        status.value("phase", phase.name)
        status.value("phase_kind", _KIND_NAMES.get(phase.kind, str(phase.kind)))
        status.value("phase_index", phase.index)
        status.value("phase_count", phase.count)
        status.value("phase_elapsed_s", phase.elapsed_s)
        status.value("mission_outcome", outcome)
        status.fields(flow, "genset_on", "genset_power_w")
        status.value("genset_starts", self.genset_starts)
        status.value("traction_withheld", withheld)
        status.fields(flow, "speed_reference_mps", "soc_used")
        self.unserved.values(status, inputs)
        task = getattr(state, "task", None)
        if task is not None:
            # Following a task (live mode): what it asks, and the charger's power into the bus.
            status.value("task_mode", _TASK_MODE_NAMES.get(task.mode, str(task.mode)))
            status.value("task_id", task.task_id)
            status.value("task_step", task.step_index)
            status.value("charger_power_w", flow.charger_power_w)
        self.unserved.reported()


class EnergySupervisorNode(LockstepNode):
    """Thin wrapper around :class:`raps_controller.supervisor.EnergySupervisor`."""

    MONITOR = SupervisorMonitor

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "energy_supervisor",
            sections={"supervisor": SupervisorParams, "loads": LoadParams, "vehicle": VehicleParams,
                      "drive": DriveParams, "genset": GensetParams, "chopper": ChopperParams},
            inputs=[Input("odometry", "odom", Odometry, cdr.decode_odometry),
                    signal_input("pack", "battery/pack", PackState, signals.PackState)],
            outputs=[signal_output("drive/command", DriveCommand, signals.DriveCommand, pick=0),
                     signal_output("power_flow", PowerFlow, signals.PowerFlow, pick=1),
                     signal_output("mission/phase", MissionPhase, signals.MissionPhase, pick=2)],
            **node_kwargs)
        live = self.declare_parameter(LIVE_PARAMETER, False, ParameterDescriptor(
            description="live mode: follow the task server's task/command instead of the mission",
            read_only=True, dynamic_typing=True)).value
        if not isinstance(live, bool):
            raise ParameterError(f"{LIVE_PARAMETER} = {live!r} is not allowed: one of true, false")
        if live:
            self.hold_latest("task", TaskCommand, TASK_COMMAND_TOPIC, TASK_COMMAND_QOS, task_command,
                             signals.TaskCommand())
            self.get_logger().info(f"live: following {self.resolve_topic_name(TASK_COMMAND_TOPIC)} "
                                   "(standing until the first command)")

    def make_component(self, params: Mapping[str, Any]) -> EnergySupervisor:
        # Dynamic typing: a wrong type (an integer gradient, a numeric name) reaches the checks below
        # and exits with status 2 and the parameter's name, instead of rclpy's type exception.
        name = self.declare_parameter("mission.name", self.vehicle_default("mission.name", DEFAULT_MISSION),
                                      ParameterDescriptor(
            description="mission: a name of raps_controller/config/missions or a mission YAML path",
            read_only=True, dynamic_typing=True)).value
        gradient = self.declare_parameter("mission.gradient_permille",
                                          self.vehicle_default("mission.gradient_permille", 0.0),
                                          ParameterDescriptor(
            description="track gradient of the mission [‰], + uphill; allowed range [-100, 100]",
            read_only=True, dynamic_typing=True)).value
        if not isinstance(name, str):
            raise ParameterError(f"mission.name = {name!r} must be a mission name or a file path")
        if (isinstance(gradient, bool) or not isinstance(gradient, (int, float))
                or not -100.0 <= gradient <= 100.0):
            raise ParameterError(f"mission.gradient_permille = {gradient!r} is outside the "
                                 "allowed range [-100, 100]")
        try:
            mission = mission_file.resolve(name).mission
            # A mission on a track file takes its gradients from the track's profile.
            if mission.track is None:
                mission = mission.with_gradient(gradient)
        except ValueError as err:
            raise ParameterError(f"mission.name = {name!r}: {err}") from None
        return EnergySupervisor(params["supervisor"], mission=mission, loads=Loads(params["loads"]),
                                vehicle=params["vehicle"], drive=params["drive"],
                                genset=DieselGenerator(params["genset"]),
                                chopper=BrakingChopper(params["chopper"]))


main = main_of(EnergySupervisorNode)


if __name__ == "__main__":
    raise SystemExit(main())
