"""The Task action server and the example fleet manager in one process, on stand-in vehicles.

Each vehicle is a task server and a stand-in node (raps_fleet.standin_node) in its namespace: the
server's task/command drives the stand-in, whose odom and battery/pack feed the server. The stand-ins
run 100 times faster than real time. The same server runs on the node graph in live mode (tested there).
"""
from __future__ import annotations

import time

import pytest

rclpy = pytest.importorskip("rclpy")
from rclpy.action import ActionClient  # noqa: E402
from rclpy.action.client import GoalStatus  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from raps_msgs.action import Task as TaskAction  # noqa: E402
from raps_msgs.msg import TaskCommand, TaskStep as TaskStepMsg  # noqa: E402

from raps_fleet.fleet_manager_node import FleetManagerNode  # noqa: E402
from raps_fleet.spinning import PoolExecutor, SpinThread  # noqa: E402
from raps_fleet.standin_node import StandinVehicleNode  # noqa: E402
from raps_fleet.task_server_node import COMMAND_QOS, TaskServerNode  # noqa: E402

RATE = 100.0
STEP_S = 1.0


class Graph:
    """A context, an executor spinning in a thread, and the nodes added to it."""

    def __init__(self) -> None:
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.executor = PoolExecutor(num_threads=6, context=self.context)
        self.nodes = []
        self.spin = SpinThread(self.executor)

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def vehicle(self, name: str, position_m: float = 0.0, soc: float = 0.8, standin: bool = True,
                **server_params) -> TaskServerNode:
        if standin:
            self.add(StandinVehicleNode(context=self.context, namespace=name, parameter_overrides=[
                Parameter("position_m", value=position_m), Parameter("soc", value=soc),
                Parameter("step_s", value=STEP_S), Parameter("rate", value=RATE)]))
        return self.add(TaskServerNode(context=self.context, namespace=name, parameter_overrides=[
            *(Parameter(k, value=v) for k, v in {"feedback_period_s": 0.05, **server_params}.items())]))

    def close(self) -> None:
        self.spin.stop()
        for node in reversed(self.nodes):
            node.destroy_node()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def graph():
    g = Graph()
    yield g
    g.close()


def wait(future, timeout_s=20.0):
    deadline = time.monotonic() + timeout_s
    while not future.done():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.01)
    return future.result()


def step(kind, **fields):
    return TaskStepMsg(kind=kind, **fields)


def send(client, steps, task_id="", feedback=None):
    handle = wait(client.send_goal_async(TaskAction.Goal(task_id=task_id, steps=steps),
                                         feedback_callback=feedback))
    assert handle.accepted
    return handle


def test_goals_complete_refuse_queue_and_cancel(graph):
    server = graph.vehicle("v1", position_m=10.0, soc=0.8)
    client_node = graph.add(rclpy.create_node("client", context=graph.context))
    commands = []
    client_node.create_subscription(TaskCommand, "/v1/task/command", commands.append, COMMAND_QOS)
    client = ActionClient(client_node, TaskAction, "/v1/task")
    assert client.wait_for_server(timeout_sec=10.0)
    deadline = time.monotonic() + 10.0
    while server.vehicle is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert server.vehicle is not None, "the stand-in's first odom and battery/pack never reached the task server"

    # drive, then work: feedback on the way, KPIs at the end
    feedback = []
    handle = send(client, [step(TaskStepMsg.KIND_DRIVE, target_chainage_m=150.0),
                           step(TaskStepMsg.KIND_WORK, duration_s=30.0, equipment_power_w=6000.0, name="grind")],
                  task_id="first", feedback=lambda f: feedback.append(f.feedback))
    second = send(client, [step(TaskStepMsg.KIND_DRIVE, target_chainage_m=100.0)], task_id="second",
                  feedback=lambda f: feedback.append(f.feedback))
    done = wait(handle.get_result_async())
    assert done.status == GoalStatus.STATUS_SUCCEEDED
    result = done.result
    assert (result.outcome, result.task_id, result.steps_completed, result.steps_total) == (
        TaskAction.Result.OUTCOME_COMPLETED, "first", 2, 2)
    assert result.distance_m == pytest.approx(140.0, abs=1.0) and result.energy_used_kwh > 0.05
    assert result.duration_s > 30.0 + 60.0 and result.soc_end < result.soc_start
    mine = [f for f in feedback if f.task_id == "first"]
    assert {f.phase for f in mine} >= {TaskAction.Feedback.PHASE_DRIVING, TaskAction.Feedback.PHASE_WORKING}
    assert mine[0].eta_s > mine[-1].eta_s and mine[0].energy_forecast_kwh > 0
    stamps = [f.stamp.sec + f.stamp.nanosec * 1e-9 for f in mine]
    assert stamps == sorted(stamps)
    assert any(f.task_id == "second" and f.phase == TaskAction.Feedback.PHASE_QUEUED and f.queue_position == 1
               for f in feedback)
    assert wait(second.get_result_async()).result.outcome == TaskAction.Result.OUTCOME_COMPLETED

    # refused: off the track, and a step the model rejects
    done = wait(send(client, [step(TaskStepMsg.KIND_DRIVE, target_chainage_m=5000.0)]).get_result_async())
    assert done.status == GoalStatus.STATUS_ABORTED
    assert done.result.outcome == TaskAction.Result.OUTCOME_REFUSED and "off the track" in done.result.reason
    done = wait(send(client, [step(TaskStepMsg.KIND_WORK, duration_s=0.0)]).get_result_async())
    assert done.result.outcome == TaskAction.Result.OUTCOME_REFUSED
    assert "duration_s = 0.0 must be > 0" in done.result.reason

    # cancelled on the way: the vehicle holds
    moving = []
    handle = send(client, [step(TaskStepMsg.KIND_DRIVE, target_chainage_m=1500.0)], task_id="far",
                  feedback=lambda f: moving.append(f.feedback.speed_mps))
    deadline = time.monotonic() + 10.0
    while not (moving and moving[-1] > 1.0) and time.monotonic() < deadline:
        time.sleep(0.01)
    wait(handle.cancel_goal_async())
    done = wait(handle.get_result_async())
    assert done.status == GoalStatus.STATUS_CANCELED
    assert done.result.outcome == TaskAction.Result.OUTCOME_CANCELLED and done.result.reason.startswith("cancelled")
    deadline = time.monotonic() + 5.0
    while commands[-1].mode != TaskCommand.MODE_HOLD and time.monotonic() < deadline:
        time.sleep(0.01)
    assert TaskCommand.MODE_HOLD in [c.mode for c in commands[-3:]]


def test_each_phase_is_fed_back_even_when_shorter_than_the_feedback_period(graph):
    server = graph.vehicle("v1", position_m=10.0, soc=0.8, feedback_period_s=60.0)
    client_node = graph.add(rclpy.create_node("client", context=graph.context))
    client = ActionClient(client_node, TaskAction, "/v1/task")
    assert client.wait_for_server(timeout_sec=10.0)
    deadline = time.monotonic() + 10.0
    while server.vehicle is None and time.monotonic() < deadline:
        time.sleep(0.01)
    feedback = []
    handle = send(client, [step(TaskStepMsg.KIND_DRIVE, target_chainage_m=30.0),
                           step(TaskStepMsg.KIND_WORK, duration_s=20.0, equipment_power_w=3000.0)],
                  task_id="short", feedback=lambda f: feedback.append(f.feedback))
    assert wait(handle.get_result_async()).result.outcome == TaskAction.Result.OUTCOME_COMPLETED
    # Taken (queued until the vehicle's next step), driving, working (20 s at RATE 100: 0.2 s of wall
    # time): one feedback each, the first at once, none from the 60 s period.
    phases = [f.phase for f in feedback]
    assert phases[0] in (TaskAction.Feedback.PHASE_QUEUED, TaskAction.Feedback.PHASE_DRIVING), phases
    assert phases[-2:] == [TaskAction.Feedback.PHASE_DRIVING, TaskAction.Feedback.PHASE_WORKING], phases
    assert [f.current_step for f in feedback] == sorted(f.current_step for f in feedback)
    assert len(feedback) <= 3, phases


def test_example_fleet_manager_dispatches_and_charges(graph):
    # three differing vehicles: one full, one half, one below the charge threshold near the depot
    for name, position, soc in (("a", 0.0, 0.9), ("b", 400.0, 0.6), ("c", 120.0, 0.345)):
        graph.vehicle(name, position_m=position, soc=soc)
    manager = graph.add(FleetManagerNode(context=graph.context, parameter_overrides=[
        Parameter("vehicles", value=["a", "b", "c"]),
        Parameter("work_chainage_m", value=[100.0, 450.0, 200.0, 300.0]),
        Parameter("work_duration_s", value=[30.0, 30.0, 30.0, 30.0]),
        Parameter("work_equipment_power_w", value=[6000.0, 6000.0, 6000.0, 6000.0]),
        Parameter("charge_below_soc", value=0.35), Parameter("charge_to_soc", value=0.355)]))
    wait(manager.done, timeout_s=40.0)
    d = manager.dispatcher
    assert sorted(d.completed) == ["w1", "w2", "w3", "w4"]
    first = {}
    for event in d.log:
        first.setdefault(event.vehicle, event)
    assert first["c"].what == "charge" and first["a"].what.startswith("work")
    charged = [e for e in d.log if e.vehicle == "c" and e.what == "charge" and e.outcome]
    assert charged and charged[0].outcome == "completed" and charged[0].soc >= 0.355
    assert all(e.outcome in ("", "completed") for e in d.log)


def test_goals_only_with_the_fleet_token_and_static_refusals_at_once(graph):
    graph.vehicle("v7", standin=False, fleet_token="s3cret-fleet")       # never comes up: no odom
    client_node = graph.add(rclpy.create_node("client7", context=graph.context))
    client = ActionClient(client_node, TaskAction, "/v7/task")
    assert client.wait_for_server(timeout_sec=10.0)
    drive = [step(TaskStepMsg.KIND_DRIVE, target_chainage_m=100.0)]
    for token in ("", "guess"):
        handle = wait(client.send_goal_async(TaskAction.Goal(task_id="intruder", steps=drive, fleet_token=token)))
        assert not handle.accepted
    # with the token: refused at once (not after startup_wait_s) when off the track or at an unknown charger
    for steps, why in (([step(TaskStepMsg.KIND_DRIVE, target_chainage_m=5000.0)], "5000 m is off the track"),
                       ([step(TaskStepMsg.KIND_CHARGE, charger_id="nowhere")], "no charger 'nowhere'")):
        start = time.monotonic()
        handle = wait(client.send_goal_async(TaskAction.Goal(task_id="t", steps=steps, fleet_token="s3cret-fleet")))
        assert handle.accepted
        done = wait(handle.get_result_async())
        assert time.monotonic() - start < 5.0
        assert done.status == GoalStatus.STATUS_ABORTED and done.result.outcome == TaskAction.Result.OUTCOME_REFUSED
        assert why in done.result.reason, done.result.reason
