"""Live mode: three differing vehicles from a fleet file, commanded while the graph runs.

``raps run --live --rate 10 --fleet F --composed --vda5050 mqtt://...`` on a real mosquitto broker (the
raps_fleet tests' fixture), the real node graph and its task servers. Through the ``task`` action: v1
drives to 40 m and works there (completed, feedback checked), v2 drives towards 400 m and is cancelled
under way (it stops and holds), v3 charges at the depot it stands at to half a point above its SOC
(completed: the charger's power reached the pack). Then an outside VDA 5050 master (vda5050-sdk's
MasterClient) checks v3's maps and sends it an order over MQTT, a drive to 30 m with a work action, and
sees it finished. Goals without the run's fleet token are rejected; the SROS2 policy grants every node
what it uses. SIGINT ends the run (exit status 130); the bag holds every vehicle's
steps, its task commands and the diagnostics, and every MQTT message the bridge sent validates
against the official schemas.
"""
from __future__ import annotations

import importlib.util
import json
import math
import signal
import sys
import threading
import time
from datetime import datetime
from pathlib import Path

import pytest

import graph_testing as gt
import ros_helpers

rclpy = pytest.importorskip("rclpy")
mqtt = pytest.importorskip("paho.mqtt.client")
from paho.mqtt.enums import CallbackAPIVersion  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from raps_msgs.action import Task  # noqa: E402
from raps_msgs.msg import PackState, TaskCommand, TaskStep  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402

from raps_bag import bag_reader  # noqa: E402
from raps_fleet import sros2_policy, vda5050  # noqa: E402
from raps_fleet.spinning import PoolExecutor, SpinThread  # noqa: E402

# The raps_fleet tests' broker fixture and schema validation, reused (not a package: loaded by path).
_spec = importlib.util.spec_from_file_location(
    "raps_fleet_test_conftest", gt.ROOT / "src" / "raps_fleet" / "test" / "conftest.py")
fleet_fixtures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fleet_fixtures)
mosquitto = fleet_fixtures.mosquitto
_spec = importlib.util.spec_from_file_location(
    "raps_fleet_outside_master", gt.ROOT / "src" / "raps_fleet" / "test" / "outside_master.py")
outside_master = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = outside_master          # dataclasses look their module up there
_spec.loader.exec_module(outside_master)

TEST_INDEX = 70
RATE = 10.0
# The fleet token of both runs: goals without it are rejected (raps_bringup.graph.fleet_token).
FLEET_TOKEN = "live-test-fleet-token"
# v3 charges this much above its SOC (BMS estimate) when the task is sent: ~0.35 kWh, ~20 s at the depot.
CHARGE_SOC = 0.005
FLEET = """\
vehicles:
  - name: v1
    start_soc: 0.9
  - name: v2
    start_soc: 0.7
    set: {loads.aux_power_w: 2500.0}
  - name: v3
    start_soc: 0.5
    set:
      loads: {aux_power_w: 1500.0}
"""


class Master:
    """A VDA 5050 master control: records what the bridge of ``serial`` sends, sends it orders."""

    def __init__(self, port: int, serial: str) -> None:
        self.prefix = f"uagv/v2/RAPS/{serial}/"
        self.received: list[tuple[str, dict]] = []
        self.arrived_s: list[float] = []               # wall clock (monotonic) of each received message
        self.lock = threading.Lock()
        self.headers = vda5050.Headers(vda5050.Identity("RAPS", serial))
        self.client = mqtt.Client(callback_api_version=CallbackAPIVersion.VERSION2, client_id="live-test-master")
        self.client.on_message = self._on_message
        subscribed = threading.Event()
        self.client.on_subscribe = lambda *args: subscribed.set()
        self.client.connect("127.0.0.1", port)
        self.client.loop_start()
        self.client.subscribe(self.prefix + "#", qos=1)
        assert subscribed.wait(5.0)

    def _on_message(self, client, userdata, message) -> None:
        name = message.topic[len(self.prefix):]
        if name in vda5050.OUTBOUND:
            with self.lock:
                self.received.append((name, json.loads(message.payload)))
                self.arrived_s.append(time.monotonic())

    def messages(self, name: str | None = None) -> list[tuple[str, dict]]:
        with self.lock:
            return [(t, m) for t, m in self.received if name is None or t == name]

    def send(self, name: str, body: dict) -> None:
        message = {**self.headers.header(name), **body}
        self.client.publish(self.prefix + name, json.dumps(message), qos=0).wait_for_publish(2.0)

    def close(self) -> None:
        self.client.loop_stop()
        self.client.disconnect()


wait_for = ros_helpers.wait_until


class Fleet:
    """Action clients of the three vehicles on one executor spinning in a thread."""

    def __init__(self, domain_id: int) -> None:
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node("live_test_fleet_manager", context=self.context)
        self.clients = {v: ActionClient(self.node, Task, f"/{v}/task") for v in ("v1", "v2", "v3")}
        self.packs: dict[str, PackState] = {}
        for v in ("v1", "v2", "v3"):
            self.node.create_subscription(PackState, f"/{v}/battery/pack",
                                          lambda msg, v=v: self.packs.__setitem__(v, msg), 10)
        self.executor = PoolExecutor(num_threads=4, context=self.context)
        self.executor.add_node(self.node)
        self.spin = SpinThread(self.executor)

    def send(self, vehicle: str, task_id: str, steps: list[TaskStep], token: str = FLEET_TOKEN,
             accepted: bool = True) -> tuple[object, list]:
        """(goal handle, feedback list) once the goal is answered, accepted (or, with ``accepted`` false,
        rejected)."""
        feedback: list = []
        client = self.clients[vehicle]
        assert client.wait_for_server(timeout_sec=30.0), f"no task action server of {vehicle}"
        future = client.send_goal_async(Task.Goal(task_id=task_id, steps=steps, fleet_token=token),
                                        feedback_callback=lambda msg: feedback.append(msg.feedback))
        handle = wait_for(lambda: future.done() and future.result(), 30.0, f"{vehicle} to answer {task_id}")
        assert handle.accepted is accepted, (task_id, token)
        return handle, feedback

    def close(self) -> None:
        self.spin.stop(timeout_s=10.0)
        for client in self.clients.values():
            client.destroy()
        self.node.destroy_node()
        self.context.try_shutdown()


def ungranted(node, policy: str) -> list[tuple[str, str, str]]:
    """(node, what, name) of every topic, service and action a node of the live graph uses that the
    SROS2 policy (raps_fleet.sros2_policy) does not grant its profile in the vehicle enclave."""
    missing = []
    for name, ns in node.get_node_names_and_namespaces():
        if name == node.get_name():
            continue
        uses = [("publish", t) for t, _ in node.get_publisher_names_and_types_by_node(name, ns)]
        uses += [("subscribe", t) for t, _ in node.get_subscriber_names_and_types_by_node(name, ns)]
        uses += [("reply", t) for t, _ in node.get_service_names_and_types_by_node(name, ns)]
        uses += [("request", t) for t, _ in node.get_client_names_and_types_by_node(name, ns)]
        for kind, topic in uses:
            if "/_action/" in topic:       # an action's topics and services: the action, served or called
                topic = topic.split("/_action/")[0]
                kind = "execute" if kind in ("publish", "reply") else "call"
            if not sros2_policy.grants(policy, sros2_policy.VEHICLE_ENCLAVE, name, kind, topic):
                missing.append((f"{ns.rstrip('/')}/{name}", kind, topic))
    return sorted(set(missing))


def result_of(handle, timeout_s: float):
    future = handle.get_result_async()
    wait_for(future.done, timeout_s, "the task's result")
    return future.result().result


def drive(target_m: float) -> TaskStep:
    return TaskStep(kind=TaskStep.KIND_DRIVE, target_chainage_m=target_m)


def node_at(node_id: str, sequence_id: int, chainage_m: float, actions=()) -> dict:
    return {"nodeId": node_id, "sequenceId": sequence_id, "released": True,
            "nodePosition": {"x": chainage_m, "y": 0.0, "mapId": "site"}, "actions": list(actions)}


def task_commands(bag_dir: Path, vehicle: str) -> list[TaskCommand]:
    return [deserialize_message(bytes(m.data), TaskCommand)
            for m in bag_reader.read_messages(bag_dir, [f"/{vehicle}/task/command"])]


def test_live_fleet_takes_tasks_through_the_action_and_vda5050(tmp_path, mosquitto):
    fleet_file = tmp_path / "fleet.yaml"
    fleet_file.write_text(FLEET)
    out = tmp_path / "live"
    env = gt.environment(TEST_INDEX)
    env["RAPS_FLEET_TOKEN"] = FLEET_TOKEN          # raps_bringup.graph.fleet_token: the environment's
    run = gt.popen(gt.raps_run_command("--live", "--rate", str(RATE), "--fleet", str(fleet_file), "--composed",
                                       "--vda5050", f"mqtt://127.0.0.1:{mosquitto}", "--out", str(out)), env)
    master = Master(mosquitto, "v3")
    fleet = Fleet(int(env["ROS_DOMAIN_ID"]))
    try:
        # The SROS2 policy grants every node of the graph what it uses (the orchestrator, the lockstep
        # nodes, the task servers).
        wait_for(lambda: fleet.clients["v1"].wait_for_server(timeout_sec=1.0), 30.0, "v1's task server")
        assert ungranted(fleet.node, sros2_policy.policy_xml()) == []
        # Only goals with the run's fleet token are taken: none, or another one, is rejected.
        fleet.send("v1", "no-token", [drive(40.0)], token="", accepted=False)
        fleet.send("v1", "wrong-token", [drive(40.0)], token=FLEET_TOKEN + "x", accepted=False)
        # v1 drives out and works; v2 is cancelled under way; v3 starts charging at the depot.
        h1, fb1 = fleet.send("v1", "work-40", [drive(40.0), TaskStep(kind=TaskStep.KIND_WORK, duration_s=5.0,
                                                                     equipment_power_w=3000.0)])
        h2, fb2 = fleet.send("v2", "far", [drive(400.0)])
        soc3 = wait_for(lambda: fleet.packs.get("v3"), 30.0, "v3's battery/pack").soc_estimated
        h3, fb3 = fleet.send("v3", "charge", [TaskStep(kind=TaskStep.KIND_CHARGE, charger_id="depot",
                                                       target_soc=soc3 + CHARGE_SOC)])
        wait_for(lambda: any(f.phase == Task.Feedback.PHASE_DRIVING and f.speed_mps > 1.0 for f in fb2), 60.0,
                 "v2 under way")
        h2.cancel_goal_async()
        r1, r2, r3 = result_of(h1, 60.0), result_of(h2, 30.0), result_of(h3, 60.0)

        # v3: a VDA 5050 order to 30 m with a work action there, from a master nobody in this project
        # wrote (vda5050-sdk's MasterClient), which checks the vehicle's maps first (VDA 5050 §6.7.1):
        # it refuses to send an order on a map the vehicle lacks, then sends one on its ENABLED map.
        outcome = outside_master.dispatch_and_finish(f"mqtt://127.0.0.1:{mosquitto}", "v3", x_m=30.0,
                                                     duration_s=5.0, timeout_s=60.0)
    finally:
        fleet.close()
        master.close()
        if run.poll() is None:
            run.send_signal(signal.SIGINT)
        stdout, stderr = run.communicate(timeout=60)
    assert run.returncode == 128 + signal.SIGINT, stderr[-3000:]
    assert "SIGINT received" in stderr and "complete step(s) closed" in stderr

    # v1: completed, with feedback on the way.
    assert r1.outcome == Task.Result.OUTCOME_COMPLETED, r1.reason
    assert (r1.steps_completed, r1.steps_total) == (2, 2)
    assert r1.distance_m == pytest.approx(40.0, abs=0.6) and r1.duration_s > 20.0 and r1.energy_used_kwh > 0.0
    assert 0.0 < r1.soc_end <= 1.0 and 0.0 < r1.soc_start <= 1.0
    phases = [f.phase for f in fb1]
    assert Task.Feedback.PHASE_DRIVING in phases and Task.Feedback.PHASE_WORKING in phases
    driving = [f.position_m for f in fb1 if f.phase == Task.Feedback.PHASE_DRIVING]
    assert driving == sorted(driving) and all(0.0 < f.soc <= 1.0 and f.eta_s >= 0.0 for f in fb1)
    assert all(f.task_id == "work-40" and f.steps_total == 2 for f in fb1)
    # v2: cancelled under way; v3: charged.
    assert r2.outcome == Task.Result.OUTCOME_CANCELLED and 0.0 < r2.distance_m < 400.0
    assert r3.outcome == Task.Result.OUTCOME_COMPLETED, r3.reason
    # The charge ends on the published SOC, which takes the estimator's corrections at <= 0.5 % a minute
    # (raps_bms.bms, "Published SOC"): in process, over 20 noise seeds, the charge took 0.18 kWh at least
    # (median 0.28) of the 0.35 nominal; 0.08 (median 0.16) published as estimated, 0.083 in one run here.
    assert r3.energy_charged_kwh > 0.1 and r3.soc_end >= soc3 + CHARGE_SOC - 1e-9 and r3.distance_m < 0.5
    assert any(f.phase == Task.Feedback.PHASE_CHARGING for f in fb3)
    assert "no-such-map" in outcome.refused_unknown_map and outcome.maps == [("site", "ENABLED")]
    assert outcome.accepted and outcome.final.order_id == "sdk-1" and outcome.errors == [], outcome
    assert outcome.final.last_node_id == "station" and not outcome.final.node_states and not outcome.final.driving

    bag = out / "bag"
    series = {v: bag_reader.read_series(bag, f"/{v}")[0] for v in ("v1", "v2", "v3")}
    assert series["v1"]["odometry.position_m"][-1] == pytest.approx(40.0, abs=0.6)
    assert series["v2"]["odometry.speed_mps"][-1] == pytest.approx(0.0, abs=1e-3)
    assert 0.0 < series["v2"]["odometry.position_m"][-1] < 400.0
    assert series["v3"]["odometry.position_m"][-1] == pytest.approx(30.0, abs=0.6)
    # The vehicles differ: their start SOCs (the pack's true SOC at step 0).
    assert [round(float(series[v]["pack.soc"][0]), 3) for v in ("v1", "v2", "v3")] == [0.9, 0.7, 0.5]
    modes = {v: [c.mode for c in task_commands(bag, v)] for v in ("v1", "v2", "v3")}
    assert {TaskCommand.MODE_DRIVE, TaskCommand.MODE_WORK} <= set(modes["v1"])
    # Cancelled: it held until it stood, then idles (stands) where it stopped.
    drive_at = modes["v2"].index(TaskCommand.MODE_DRIVE)
    assert TaskCommand.MODE_HOLD in modes["v2"][drive_at:] and modes["v2"][-1] == TaskCommand.MODE_IDLE
    assert {TaskCommand.MODE_CHARGE, TaskCommand.MODE_DRIVE, TaskCommand.MODE_WORK} <= set(modes["v3"])
    # The depot charger fed v3's bus (PowerFlow) and its pack took the energy; every node reported.
    charger_w = series["v3"]["power_flow.charger_power_w"]
    assert charger_w.max() > 10e3 and series["v1"]["power_flow.charger_power_w"].max() == 0.0
    assert series["v3"]["pack.energy_in_j"][-1] > r3.energy_charged_kwh * 3.6e6 * 0.9
    names = set()
    for m in bag_reader.read_messages(bag, ["/diagnostics"]):
        names.update(s.name for s in deserialize_message(bytes(m.data), DiagnosticArray).status)
    assert names == {f"/{v}/{n}" for v in ("v1", "v2", "v3") for n in
                     ("energy_supervisor", "traction_drive", "vehicle_dynamics", "battery", "braking_chopper")}
    # Every MQTT message the bridge sent validates against the official schemas.
    sent = master.messages()
    assert {name for name, _ in sent} >= {"connection", "state", "factsheet", "visualization"}
    for name, message in sent:
        fleet_fixtures.validate_vda(name, message)
    assert all(math.isfinite(m["batteryState"]["batteryCharge"]) for n, m in sent if n == "state")
    # Header timestamps are the vehicle's time: they advance RATE times as fast as the wall clock.
    with master.lock:
        stamped = [(a, m["timestamp"]) for a, (n, m) in zip(master.arrived_s, master.received) if n == "state"]
    (wall0, first), (wall1, last) = stamped[len(stamped) // 4], stamped[-1]
    stamp_s = [datetime.fromisoformat(t.replace("Z", "+00:00")).timestamp() for t in (first, last)]
    ratio = (stamp_s[1] - stamp_s[0]) / (wall1 - wall0)      # wall clock stamps: 1; a run behind R: below R
    assert 0.5 * RATE < ratio < 1.1 * RATE, ratio


def test_the_example_fleet_manager_dispatches_work_and_charging_to_live_vehicles(tmp_path):
    """The README walk-through: raps_fleet's example_fleet_manager against a live fleet of three
    vehicles that differ; v3 starts below the charge threshold and charges first (at the depot it
    stands at), the work orders are done by whoever is free, and the manager ends once all are done."""
    fleet_file = tmp_path / "fleet.yaml"
    fleet_file.write_text(FLEET.replace("start_soc: 0.5", "start_soc: 0.33"))
    out = tmp_path / "live"
    env = gt.environment(TEST_INDEX)
    token_file = tmp_path / "fleet_token"
    token_file.write_text(FLEET_TOKEN + "\n")
    # The large-fleet layout (--composed 2): two containers, the task servers in two task_server_host processes.
    run = gt.popen(gt.raps_run_command("--live", "--rate", str(RATE), "--fleet", str(fleet_file), "--composed", "2",
                                       "--fleet-token-file", str(token_file), "--out", str(out)), env)
    manager_params = tmp_path / "manager.yaml"       # the manager's token, from a file as the vehicles'
    manager_params.write_text(f'/**:\n  ros__parameters:\n    fleet_token: "{FLEET_TOKEN}"\n')
    manager = [str(gt.ros_helpers.installed_executable("raps_fleet", "example_fleet_manager")), "--ros-args",
               "--params-file", str(manager_params),
               "-p", "vehicles:=[v1, v2, v3]", "-p", "work_chainage_m:=[60.0, 120.0, 180.0]",
               "-p", "work_duration_s:=[10.0, 10.0, 10.0]", "-p", "work_equipment_power_w:=[3000.0, 3000.0, 3000.0]",
               # v3 (estimate 0.332 at the start) charges 0.004: ~5 s at RATE, inside the work orders' time.
               "-p", "charge_below_soc:=0.335", "-p", "charge_to_soc:=0.336"]
    try:
        fm = gt.popen(manager, env)
        _, log = fm.communicate(timeout=90)   # rclpy logs on stderr
    finally:
        if run.poll() is None:
            run.send_signal(signal.SIGINT)
        stdout, stderr = run.communicate(timeout=60)
    assert fm.returncode == 0 and run.returncode == 128 + signal.SIGINT, stderr[-3000:]
    assert sorted(p.name for p in (out / "logs").iterdir()) == [
        "group0_raps_container.log", "group0_task_server_host.log", "group1_raps_container.log",
        "group1_task_server_host.log"]
    completed = [line for line in log.splitlines() if " completed " in line]
    assert sum(f"-w{i} completed" in line for line in completed for i in (1, 2, 3)) == 3, log
    assert any(line.split("]: ")[-1].startswith("v3: v3-charge") for line in completed), log
    charged = series_end(out / "bag", "v3")
    assert charged["power_flow.charger_power_w"].max() > 10e3


def series_end(bag: Path, vehicle: str) -> dict:
    return bag_reader.read_series(bag, f"/{vehicle}")[0]
