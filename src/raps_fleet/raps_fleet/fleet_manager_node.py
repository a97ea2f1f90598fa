"""The example fleet manager on ROS 2: :class:`raps_fleet.fleet_manager.Dispatcher` over Task actions.

One action client per vehicle (``/<vehicle>/task``) and a subscription to its ``/<vehicle>/battery/pack``
(the BMS estimate of the SOC). Every ``period_s`` each idle vehicle whose SOC is known gets its next
task; the results go back to the dispatcher; each dispatch and result is logged. The node ends its
spin (``done`` future) when the dispatcher is finished.
"""
from __future__ import annotations

from typing import Any

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.action import ActionClient
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.task import Future
from raps_msgs.action import Task as TaskAction
from raps_msgs.msg import PackState

from raps_lockstep.node_main import main_of

from raps_fleet.fleet_manager import Dispatcher, work_orders
from raps_fleet.spinning import no_default_events
from raps_fleet.task_server_node import OBSERVATION_QOS
from raps_fleet.tasks import OUTCOME_REFUSED, TaskResult
from raps_fleet.task_messages import goal_from_task


def _result(msg: TaskAction.Result) -> TaskResult:
    return TaskResult(task_id=msg.task_id, outcome=msg.outcome, reason=msg.reason,
                      steps_completed=msg.steps_completed, steps_total=msg.steps_total,
                      energy_used_kwh=msg.energy_used_kwh, energy_charged_kwh=msg.energy_charged_kwh,
                      distance_m=msg.distance_m, duration_s=msg.duration_s, soc_start=msg.soc_start,
                      soc_end=msg.soc_end)


class FleetManagerNode(Node):
    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("fleet_manager", **node_kwargs)

        def declare(name: str, default: Any, description: str) -> Any:
            return self.declare_parameter(name, default, ParameterDescriptor(description=description,
                                                                             read_only=True)).value

        vehicles = list(declare("vehicles", ["v1", "v2", "v3"], "namespaces of the vehicles"))
        orders = work_orders(declare("work_chainage_m", [200.0, 600.0, 900.0, 300.0], "work order chainages [m]"),
                             declare("work_duration_s", [120.0, 120.0, 120.0, 120.0], "work order durations [s]"),
                             declare("work_equipment_power_w", [6000.0, 6000.0, 6000.0, 6000.0],
                                     "work order equipment loads [W]"))
        self.dispatcher = Dispatcher(vehicles, orders, charge_below_soc=declare("charge_below_soc", 0.35,
                                                                                 "charge below this SOC [-]"),
                                     charge_to_soc=declare("charge_to_soc", 0.95, "charge up to this SOC [-]"))
        # A shared secret of the fleet: give it in a parameter file only the fleet's processes can read (any
        # node on the domain can read parameters: SROS2, README, keeps other nodes off the domain).
        self.fleet_token = str(declare("fleet_token", "", "the token the vehicles' task servers expect in each goal"))
        self.done = Future()
        self.task_clients = {v: ActionClient(self, TaskAction, f"/{v}/task") for v in vehicles}
        for v in vehicles:
            self.create_subscription(PackState, f"/{v}/battery/pack", self._soc_listener(v), OBSERVATION_QOS,
                                     event_callbacks=no_default_events())
        self.create_timer(declare("period_s", 0.1, "dispatch period [s], wall clock"), self._dispatch)

    def _soc_listener(self, vehicle: str):
        def listen(msg: PackState) -> None:
            self.dispatcher.observe_soc(vehicle, msg.soc_estimated)
        return listen

    def _dispatch(self) -> None:
        for vehicle, client in self.task_clients.items():
            if not client.server_is_ready():
                continue
            task = self.dispatcher.next_task(vehicle)
            if task is None:
                continue
            event = self.dispatcher.log[-1]
            self.get_logger().info(f"{vehicle}: {event.what} ({task.task_id}) at SOC {event.soc:.3f}")
            sent = client.send_goal_async(goal_from_task(task, self.fleet_token))
            sent.add_done_callback(lambda f, v=vehicle, t=task.task_id: self._accepted(v, t, f))
        if self.dispatcher.finished and not self.done.done():
            self.done.set_result(True)

    def _accepted(self, vehicle: str, task_id: str, future) -> None:
        handle = future.result()
        if not handle.accepted:                      # the RAPS server accepts all; another may not
            self.dispatcher.ended(vehicle, TaskResult(task_id, OUTCOME_REFUSED, "goal rejected by the server"))
            return
        handle.get_result_async().add_done_callback(lambda f, v=vehicle: self._ended(v, f))

    def _ended(self, vehicle: str, future) -> None:
        result = _result(future.result().result)
        self.dispatcher.ended(vehicle, result)
        self.get_logger().info(f"{vehicle}: {result.task_id} {result.outcome_name}"
                               f"{': ' + result.reason if result.reason else ''} (SOC {result.soc_end:.3f}, "
                               f"{result.energy_used_kwh:.2f} kWh used, {result.distance_m:.0f} m)")


def spin_until_done(node: FleetManagerNode) -> int:
    """Until every task has ended (``node.done``) or SIGINT/SIGTERM."""
    try:
        rclpy.spin_until_future_complete(node, node.done)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    return 0


main = main_of(FleetManagerNode, spin_node=spin_until_done, lockstep=False)
