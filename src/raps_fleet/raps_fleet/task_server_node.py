"""ROS 2 task server of one vehicle: ``raps_msgs/action/Task`` served on the task model, VDA 5050 optional.

Names are relative, so a namespace moves them with the vehicle (``/v2/task``, ``/v2/odom``, ...):

- action ``task`` (raps_msgs/action/Task). With ``fleet_token`` set, a goal whose ``fleet_token`` differs
  is rejected (GoalResponse.REJECT, logged: the caller learns nothing). Every other goal is accepted; one
  that is wrong whatever the vehicle's state (a bad step, a drive target off the track, an unknown
  charger) is aborted at once with OUTCOME_REFUSED and the reason (a goal response carries no reason,
  a result does); the rest is submitted to the task manager:
  refused → aborted with OUTCOME_REFUSED and the reason (also when the vehicle did not come up, its
  first odom and battery/pack, within ``startup_wait_s`` of wall time); queued → feedback PHASE_QUEUED until it runs;
  a cancel request cancels it (the vehicle holds) → canceled with OUTCOME_CANCELLED; done →
  succeeded (COMPLETED) or aborted (FAILED), the result carrying the task's KPIs.
- subscribes ``odom`` (nav_msgs/Odometry: pose.x chainage, twist.x speed) and ``battery/pack``
  (raps_msgs/PackState), best effort (it matches the graph's best-effort and reliable step topics);
  each PackState with the latest odometry is one observation, stamped with the PackState's stamp.
- publishes ``task/command`` (raps_msgs/TaskCommand) on every change, RELIABLE + TRANSIENT_LOCAL depth 1,
  so a supervisor that starts later still gets the command in force.
- with ``vda5050.broker_url`` (``mqtt://HOST:PORT``) set, a VDA 5050 bridge for this vehicle
  (:mod:`raps_fleet.mqtt_bridge`), serial number ``vda5050.serial_number`` (default: the namespace).
- with ``task_list`` (a YAML file, :mod:`raps_fleet.task_list`) set, those tasks are submitted in
  order when the first observation comes, as if sent through the action; their results are logged.

Parameters: ``vehicle_kind`` (``apla100e``, or ``service_van``/``service_truck_pto``: the seed-000 service
vehicles, forecast by :mod:`raps_fleet.service_forecast`), the vehicle configuration's sections that
forecast needs (the APLA100-E's: vehicle, track, drive, battery, bms, loads, supervisor) and the fleet
sections track_map, chargers, tasks (``config/fleet.yaml``).
The task manager is shared by the action callbacks (threads of a :class:`raps_fleet.spinning.PoolExecutor`:
each running goal holds a pool thread for its whole task), the observation callback and the bridge's
timer; one lock serialises them.
"""
from __future__ import annotations

import hmac
import threading
import time
from datetime import datetime, timedelta
from typing import Any

import rclpy
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from raps_msgs.action import Task as TaskAction
from raps_msgs.msg import PackState, TaskCommand

from raps_lockstep.node_main import main_of
from raps_lockstep.ros_parameters import NodeParameters, ParameterError

from raps_fleet import forecast, service_forecast, vda5050
from raps_fleet.chargers import ChargerSet
from raps_fleet.interface import ManagedVehicle
from raps_fleet.task_list import load_task_list
from raps_fleet.task_manager import TaskManager
from raps_fleet.task_messages import command_to_msg, feedback_to_msg, result_to_msg, seconds, task_from_goal
from raps_fleet.tasks import (OUTCOME_CANCELLED, OUTCOME_COMPLETED, OUTCOME_REFUSED, Observation, TaskParams,
                              TaskResult)
from raps_fleet.spinning import PoolExecutor, no_default_events, shutdown_when_idle, spin_until_shutdown
from raps_fleet.track_map import TrackMap, TrackMapParams

OBSERVATION_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST, depth=10,
                             durability=DurabilityPolicy.VOLATILE)
COMMAND_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
CHARGER_KEYS = ("charger_id", "chainage_m", "ac_power_w", "efficiency")
# Wall-clock period of the goal loop (it looks for the result and publishes feedback) [s].
GOAL_POLL_S = 0.02


class TaskServerNode(Node):
    """The task interface of one vehicle on ROS 2 (see the module docstring)."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__("task_server", automatically_declare_parameters_from_overrides=True, **node_kwargs)
        parameters = NodeParameters(self)
        kind = self._declare("vehicle_kind", "apla100e", "the vehicle whose models forecast its tasks: apla100e, "
                                                         "or a seed-000 service vehicle (raps_fleet.service_forecast)")
        model_sections = forecast.SECTIONS if kind == "apla100e" else service_forecast.SECTIONS
        built = parameters.sections({**model_sections, "track_map": TrackMapParams, "tasks": TaskParams})
        try:
            forecaster = (forecast.EnergyForecaster(forecast.VehicleModel(**{k: built[k] for k in model_sections}))
                          if kind == "apla100e" else
                          service_forecast.ServiceForecaster(service_forecast.ServiceVehicleModel.from_params(kind, built)))
        except ValueError as err:
            raise ParameterError(str(err)) from None
        self.manager = TaskManager(forecaster, self._chargers(parameters.given),
                                   TrackMap(built["track_map"]), built["tasks"])
        self.feedback_period_s = self._declare("feedback_period_s", 0.5, "wall-clock period of action feedback [s]")
        self.startup_wait_s = self._declare("startup_wait_s", 30.0, "wall-clock time a goal waits for the vehicle "
                                                                     "to come up (its first odom and battery/pack) [s]")
        self._broker = self._declare("vda5050.broker_url", "", "mqtt://HOST:PORT or mqtts://USER@HOST:PORT?password_file=...; "
                                                            "'' = off (raps_fleet.mqtt_settings)")
        if self._broker:
            from raps_fleet.mqtt_settings import parse_broker_url
            try:
                parse_broker_url(self._broker).password()   # a bad URL or a missing password: now, not at start
            except ValueError as err:
                raise ParameterError(f"vda5050.broker_url: {err}") from None
        self._poll_s = float(self._declare("vda5050.poll_period_s", 0.05, "wall-clock period of the bridge's poll "
                                                                          "(messages in, state out) [s], 0.01..1"))
        if not 0.01 <= self._poll_s <= 1.0:
            raise ParameterError(f"vda5050.poll_period_s = {self._poll_s!r} is outside the allowed range [0.01, 1] s")
        self._manufacturer = self._declare("vda5050.manufacturer", "RAPS", "VDA 5050 manufacturer (topic level)")
        default_serial = self.get_namespace().strip("/").replace("/", "_") or "apla100e"
        self._serial = self._declare("vda5050.serial_number", default_serial, "VDA 5050 serial number (topic level)")
        self._fleet_token = str(self._declare("fleet_token", "", "goals must carry this token (Task goal field "
                                                               "fleet_token); '' = goals from any node"))
        task_list = self._declare("task_list", "", "YAML file of tasks queued at start (raps_fleet.task_list); '' = none")
        try:
            self._initial_tasks = load_task_list(task_list) if task_list else []
        except ValueError as err:
            raise ParameterError(str(err)) from None
        self._initial_ids: list[str] = []
        self.lock = threading.Lock()
        self._closing = False
        self.vehicle: ManagedVehicle | None = None
        self.bridge: Any = None                       # raps_fleet.mqtt_bridge.MqttBridge once started
        self._bridge_fault = ""
        self._clock_anchor: tuple[datetime, float] | None = None      # (wall, simulated s) at the first header
        self._odom: Odometry | None = None
        self._last_command: TaskCommand | None = None
        observations = MutuallyExclusiveCallbackGroup()
        self.create_subscription(Odometry, "odom", self._on_odom, OBSERVATION_QOS, callback_group=observations,
                                 event_callbacks=no_default_events())
        self.create_subscription(PackState, "battery/pack", self._on_pack, OBSERVATION_QOS,
                                 callback_group=observations, event_callbacks=no_default_events())
        self.command_publisher = self.create_publisher(TaskCommand, "task/command", COMMAND_QOS)
        self.action_server = ActionServer(
            self, TaskAction, "task", execute_callback=self._execute, goal_callback=self._on_goal,
            cancel_callback=lambda goal: CancelResponse.ACCEPT, callback_group=ReentrantCallbackGroup())
        self.get_logger().info("task server ready: waiting for odom and battery/pack to accept tasks")

    def _declare(self, name: str, default: Any, description: str) -> Any:
        if self.has_parameter(name):                 # given, so declared from the overrides already
            return self.get_parameter(name).value
        return self.declare_parameter(name, default, ParameterDescriptor(description=description, read_only=True)).value

    def _chargers(self, given: frozenset[str]) -> ChargerSet:
        unknown = sorted(n for n in given if n.startswith("chargers.") and n.split(".", 1)[1] not in CHARGER_KEYS)
        if unknown:
            raise ParameterError(f"unknown parameter(s) {', '.join(unknown)}; known under 'chargers.': "
                                 f"{', '.join(CHARGER_KEYS)}")
        values = {k: self.declare_parameter(f"chargers.{k}", None, ParameterDescriptor(dynamic_typing=True)).value
                  for k in CHARGER_KEYS}
        if all(v is None for v in values.values()):
            return ChargerSet()
        try:
            return ChargerSet.from_mapping({k: v for k, v in values.items() if v is not None})
        except ValueError as err:
            raise ParameterError(str(err)) from None

    # -- observations ------------------------------------------------------------------------------

    def _on_odom(self, msg: Odometry) -> None:
        self._odom = msg

    def _on_pack(self, msg: PackState) -> None:
        odom = self._odom
        if odom is None:
            return
        obs = Observation(time_s=seconds(msg.header.stamp), position_m=odom.pose.pose.position.x,
                          speed_mps=odom.twist.twist.linear.x, soc=msg.soc_estimated, voltage_v=msg.voltage_v,
                          energy_out_j=msg.energy_out_j, energy_in_j=msg.energy_in_j)
        with self.lock:
            if self.vehicle is None:
                self.vehicle = ManagedVehicle(self.manager, obs)
                self._submit_initial_tasks()
                command = self.vehicle.command
                self._start_bridge()
            else:
                command = self.vehicle.observe(obs)
                if self._initial_ids:
                    self._log_initial_results()
        message = command_to_msg(command, obs.time_s)
        last = self._last_command
        if last is None or (message.mode, message.task_id, message.step_index, message.direction,
                            message.charger_id) != (last.mode, last.task_id, last.step_index, last.direction,
                                                    last.charger_id):
            self._last_command = message
            self.command_publisher.publish(message)

    def _submit_initial_tasks(self) -> None:
        assert self.vehicle is not None
        for task in self._initial_tasks:
            answer = self.vehicle.submit(task)
            if answer.accepted:
                self._initial_ids.append(answer.task_id)
                self.get_logger().info(f"task list: {answer.task_id} queued ({len(task.steps)} step(s))")
            else:
                self.get_logger().warn(f"task list: {task.task_id or 'a task'} refused: {answer.reason}")
        self._initial_tasks = []

    def _log_initial_results(self) -> None:
        assert self.vehicle is not None
        for task_id in list(self._initial_ids):
            result = self.vehicle.result(task_id)
            if result is not None:
                self._initial_ids.remove(task_id)
                self.get_logger().info(
                    f"task list: {task_id} {result.outcome_name}{': ' + result.reason if result.reason else ''}")

    def _start_bridge(self) -> None:
        if not self._broker or self.vehicle is None:
            return
        from raps_fleet.mqtt_bridge import MqttBridge, parse_broker_url
        from raps_fleet.vda5050_agent import Vda5050Agent
        settings = parse_broker_url(self._broker)
        m = self.manager
        identity = vda5050.Identity(self._manufacturer, self._serial)
        agent = Vda5050Agent(self.vehicle, identity, track=m.track, chargers=m.chargers, model=m.forecaster.model,
                             params=m.params, headers=vda5050.Headers(identity, clock=self._simulated_now))
        bridge = MqttBridge(agent, settings=settings, log=self.get_logger().error)
        try:
            bridge.start()
        except (ConnectionError, OSError, ValueError) as err:
            # The vehicle stays up on ROS 2 (in a container, other vehicles share the process); the run's
            # start checks the broker with these settings first (raps_bringup live.check_broker).
            self.get_logger().error(f"VDA 5050 bridge not started: {err}")
            return
        self.bridge = bridge
        self.create_timer(self._poll_s, self._poll_bridge, callback_group=MutuallyExclusiveCallbackGroup())
        self.get_logger().info(f"VDA 5050 bridge on {settings.url} as {vda5050.topic(agent.identity, '*')}")

    def _simulated_now(self) -> datetime:
        """Header timestamps in the vehicle's time (VDA 5050 durations then agree under --rate R): the wall
        clock at the first observation, plus the simulated time since."""
        vehicle = self.vehicle
        if vehicle is None:
            return vda5050.utc_now()
        time_s = vehicle.observation.time_s
        if self._clock_anchor is None:
            self._clock_anchor = (vda5050.utc_now(), time_s)
        wall, simulated_s = self._clock_anchor
        return wall + timedelta(seconds=time_s - simulated_s)

    def _poll_bridge(self) -> None:
        # The agent answers every message itself; this catches what is left (a fault of the bridge or the
        # vehicle's status), so that no message ends the task server: one line per distinct fault.
        try:
            with self.lock:
                self.bridge.poll()
        except Exception as err:  # noqa: BLE001
            line = f"VDA 5050 bridge: {type(err).__name__}: {err}"[:300]
            if line != self._bridge_fault:
                self._bridge_fault = line
                self.get_logger().error(line)

    # -- goals -------------------------------------------------------------------------------------

    def _on_goal(self, goal: TaskAction.Goal) -> GoalResponse:
        """Only goals with the fleet's token (when the vehicle was given one). A rejection carries no reason
        to the client (rclpy's GoalResponse has none), and an unknown caller should learn nothing: logged."""
        if self._fleet_token and not hmac.compare_digest(goal.fleet_token.encode(), self._fleet_token.encode()):
            self.get_logger().warn(f"goal {goal.task_id[:60]!r} rejected: its fleet_token is not this vehicle's fleet's")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _execute(self, goal_handle) -> TaskAction.Result:
        # What is wrong whatever the vehicle's state (a bad step, a target off the track, an unknown charger)
        # is refused at once, with its reason in the result: before any wait for the vehicle to come up.
        try:
            task = task_from_goal(goal_handle.request)
            refusal = self.manager.refusal(task.steps)
        except ValueError as err:
            task, refusal = None, str(err)
        if task is None or refusal:
            goal_handle.abort()
            return result_to_msg(TaskResult(goal_handle.request.task_id, OUTCOME_REFUSED, refusal,
                                            steps_total=len(goal_handle.request.steps)))
        # A goal sent while the vehicle is not up yet (the graph starts after its start gate) waits
        # for the first observation, up to startup_wait_s.
        deadline = time.monotonic() + self.startup_wait_s
        while self.vehicle is None and time.monotonic() < deadline and not self._closing and self.context.ok():
            time.sleep(GOAL_POLL_S)
        with self.lock:
            if self.vehicle is None:
                answer = None
            else:
                answer = self.vehicle.submit(task)
        if answer is None or not answer.accepted:
            reason = answer.reason if answer else "no odom and battery/pack received yet: the vehicle is not up"
            goal_handle.abort()
            return result_to_msg(TaskResult(task.task_id, OUTCOME_REFUSED, reason, steps_total=len(task.steps)))
        task_id = answer.task_id
        last_feedback = -float("inf")
        last_progress: tuple[str, int, int] | None = None
        cancelled = False
        while True:
            with self.lock:
                vehicle = self.vehicle
                assert vehicle is not None                # it took the task
                result = vehicle.result(task_id)
                if result is None and goal_handle.is_cancel_requested and not cancelled:
                    cancelled = vehicle.cancel(task_id)
                    result = vehicle.result(task_id)
                feedback = None
                # Feedback every feedback_period_s, and at once whenever a step or phase begins (a
                # phase may be shorter than the period at a high --rate: a fleet manager sees each).
                manager = vehicle.manager
                progress = (manager.active_task_id, manager.phase(), manager.current_step_index)
                if result is None and (progress != last_progress
                                       or time.monotonic() - last_feedback >= self.feedback_period_s):
                    feedback = manager.feedback(task_id, vehicle.observation)
                    last_progress = progress
            if result is not None:
                break
            if feedback is not None:
                last_feedback = time.monotonic()
                goal_handle.publish_feedback(feedback_to_msg(feedback))
            if self._closing or not self.context.ok():
                return result_to_msg(TaskResult(task_id, OUTCOME_CANCELLED, "the task server shut down"))
            time.sleep(GOAL_POLL_S)
        if result.outcome == OUTCOME_COMPLETED:
            goal_handle.succeed()
        elif result.outcome == OUTCOME_CANCELLED and goal_handle.is_cancel_requested:
            goal_handle.canceled()
        else:
            goal_handle.abort()
        return result_to_msg(result)

    def destroy_node(self) -> None:
        self._closing = True                          # running goal loops end before the handles go
        time.sleep(2 * GOAL_POLL_S)
        if self.bridge is not None:
            self.bridge.stop()
        self.action_server.destroy()
        super().destroy_node()


def spin_pool(node: Node) -> int:
    """The task server on a pool of threads (a goal runs while others are taken or cancelled)."""
    executor = PoolExecutor(num_threads=4)
    executor.add_node(node)
    try:
        spin_until_shutdown(executor)
    finally:
        shutdown_when_idle(executor)
    return 0


main = main_of(TaskServerNode, spin_node=spin_pool, lockstep=False)
