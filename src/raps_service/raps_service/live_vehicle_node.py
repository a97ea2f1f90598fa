"""Live vehicle node: task/command (held) → WheelDemand (t_k), WheelDemand of the next interval, Odometry, /tf.

The service vehicle of ``raps run --live --vehicle service_van``: the drive cycle replaced by the task
server's command (raps_msgs/TaskCommand on ``task/command``, RELIABLE + TRANSIENT_LOCAL depth 1 as the
server publishes it; standing until the first one). Wraps :class:`raps_service.live_vehicle.LiveVehicle`:
``wheel/demand`` is interval k's demand for the powertrain, ``wheel/next`` interval k+1's, committed,
for the supervisor. Parameters: ``vehicle.*``, ``ees.*`` and ``bms.*`` (M_EES of the pack),
``live_drive.*`` (raps_service.route_drive.LiveDriveParams) and ``sim.step_s``.

To a fleet stack it is a vehicle as the APLA100-E is: ``odom`` (nav_msgs/Odometry: pose x the chainage
along the route, twist x the signed speed), ``/tf`` (odom -> base_link at that pose), ``robot_description``
and ``/tf_static`` of its URDF (parameter ``robot_model``). The command is not a step topic: what a
step gets depends on when it arrived (:meth:`raps_lockstep.node.LockstepNode.hold_latest`).

Status (:class:`LiveVehicleMonitor`): always OK, with the command followed, the position and speed.
"""
from __future__ import annotations

from typing import Any, Mapping

from nav_msgs.msg import Odometry
from raps_msgs.msg import TaskCommand as TaskCommandMsg, WheelDemand as WheelDemandMsg
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

from raps_core import cdr, signals
from raps_lockstep import diagnostics, robot_model
from raps_lockstep.node import LockstepNode, Output, signal_output
from raps_lockstep.node_main import main_of
from raps_service import components
from raps_service.live_vehicle import LiveVehicle
from raps_service.service_node import ServiceNode
from raps_service.service_signals import WheelDemand

TASK_COMMAND_TOPIC = "task/command"
# As the task server publishes it (raps_fleet.task_server_node.COMMAND_QOS).
TASK_COMMAND_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)


def task_command(msg: TaskCommandMsg) -> signals.TaskCommand:
    """The model's task input from a raps_msgs/TaskCommand."""
    return signals.TaskCommand(mode=int(msg.mode), task_id=msg.task_id, step_index=int(msg.step_index),
                               target_chainage_m=float(msg.target_chainage_m), direction=int(msg.direction),
                               speed_mps=float(msg.speed_mps), equipment_power_w=float(msg.equipment_power_w),
                               charger_id=msg.charger_id, charge_power_w=float(msg.charge_power_w))


def hold_task_command(node: LockstepNode) -> None:
    """Live mode's held input ``task`` (standing, MODE_IDLE, until the first command)."""
    node.hold_latest("task", TaskCommandMsg, TASK_COMMAND_TOPIC, TASK_COMMAND_QOS, task_command,
                     signals.TaskCommand())
    node.get_logger().info(f"live: following {node.resolve_topic_name(TASK_COMMAND_TOPIC)} "
                           "(standing until the first command)")


class LiveVehicleMonitor(diagnostics.Monitor):
    """Where the vehicle is and what it follows (outputs: WheelDemand now, WheelDemand next, Odometry)."""

    ok_message = "OK"

    def report(self, status: diagnostics.Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        demand, _, odometry = results
        status.value("position_m", odometry.position_m)
        status.value("speed_mps", odometry.speed_mps)
        status.value("wheel_power_w", demand.wheel_power_w)


class LiveVehicleNode(ServiceNode):
    """Thin wrapper around :class:`raps_service.live_vehicle.LiveVehicle`."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "live_vehicle", sections=components.LIVE_VEHICLE_SECTIONS, inputs=[],
            outputs=[signal_output("wheel/demand", WheelDemandMsg, WheelDemand, pick=0),
                     signal_output("wheel/next", WheelDemandMsg, WheelDemand, pick=1),
                     Output("odom", Odometry, self._encode_odometry, pick=2),
                     Output(robot_model.TF_TOPIC, TFMessage, self._encode_tf, pick=2)], **node_kwargs)
        self._model = robot_model.RobotModel(self, self.robot_model_name())
        hold_task_command(self)

    def _encode_odometry(self, odometry: signals.Odometry, stamp_ns: int) -> bytes:
        return cdr.encode_odometry(odometry, stamp_ns, self._model.odom_frame, self._model.base_frame)

    def _encode_tf(self, odometry: signals.Odometry, stamp_ns: int) -> bytes:
        return self._model.tf_cdr(odometry.position_m, 0.0, stamp_ns)

    def make_component(self, params: Mapping[str, Any]) -> LiveVehicle:
        return components.live_vehicle(params, self.dt_s)

    def make_monitor(self, params: Mapping[str, Any]) -> LiveVehicleMonitor:
        return LiveVehicleMonitor()


main = main_of(LiveVehicleNode)


if __name__ == "__main__":
    raise SystemExit(main())
