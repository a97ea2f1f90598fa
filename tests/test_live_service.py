"""Live mode of the seed-000 service vehicles: commanded as the APLA100-E is.

``raps run --live --fleet F --rate R --vda5050 mqtt://...`` with a fleet file of the service van and the
service truck, on the raps_fleet tests' mosquitto: the real node graph of each (live vehicle, powertrain,
battery, live supervisor) and its task server. Through the ``task`` action the van drives 60 m at
10 m/s, works there with its work-site auxiliaries and an equipment load, and drives back to the depot
to charge (plug-in charging, seed 000 Fig. 3.1): completed; a task off the
route is refused with its reason. The truck gets a VDA 5050 order: to 40 m with a work action, back to
the depot node with a startCharging action; completed. SIGINT ends the run (130); the bag holds the
van's odometry, its charger power and both vehicles' node diagnostics; every MQTT message the truck's
bridge sent validates against the official schemas, and its factsheet states the truck.
"""
from __future__ import annotations

import signal

import pytest

import graph_testing as gt
from test_live import Master, fleet_fixtures, node_at, result_of, wait_for

rclpy = pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from raps_msgs.action import Task  # noqa: E402
from raps_msgs.msg import PackState, TaskStep  # noqa: E402

from raps_bag import bag_reader  # noqa: E402
from raps_core import graph  # noqa: E402
from raps_fleet.spinning import PoolExecutor, SpinThread  # noqa: E402

mosquitto = fleet_fixtures.mosquitto
TEST_INDEX = 75
RATE = 20.0
CHARGE_SOC = 0.003          # ~12 Wh of the van's 3.84 kWh pack: a few seconds at the depot
FLEET = """\
vehicles:
  - name: van
    config: service_van
    start_soc: 0.7
  - name: truck
    config: service_truck_pto
    start_soc: 0.6
    set: {day.work_site_aux_power_w: 1200.0}
"""


def test_live_service_vehicles_drive_work_and_charge_through_the_action_and_vda5050(tmp_path, mosquitto):
    fleet_file = tmp_path / "fleet.yaml"
    fleet_file.write_text(FLEET)
    out = tmp_path / "live"
    env = gt.environment(TEST_INDEX)
    run = gt.popen(gt.raps_run_command("--live", "--fleet", str(fleet_file), "--rate", str(RATE), "--vda5050",
                                       f"mqtt://127.0.0.1:{mosquitto}", "--out", str(out)), env)
    master = Master(mosquitto, "truck")
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    node = rclpy.create_node("service_live_test", context=context)
    packs: list[PackState] = []
    node.create_subscription(PackState, "/van/battery/pack", packs.append, 10)
    client = ActionClient(node, Task, "/van/task")
    executor = PoolExecutor(num_threads=4, context=context)
    executor.add_node(node)
    spin = SpinThread(executor)

    def send(task_id: str, steps: list[TaskStep]):
        feedback: list = []
        assert client.wait_for_server(timeout_sec=30.0), "no task action server of the van"
        future = client.send_goal_async(Task.Goal(task_id=task_id, steps=steps),
                                        feedback_callback=lambda msg: feedback.append(msg.feedback))
        handle = wait_for(lambda: future.done() and future.result(), 30.0, f"the van to take {task_id}")
        return result_of(handle, 90.0), feedback

    try:
        soc = wait_for(lambda: packs and packs[-1], 30.0, "the van's battery/pack").soc_estimated
        result, feedback = send("round", [
            TaskStep(kind=TaskStep.KIND_DRIVE, target_chainage_m=60.0, speed_mps=10.0),
            TaskStep(kind=TaskStep.KIND_WORK, duration_s=30.0, equipment_power_w=400.0),
            TaskStep(kind=TaskStep.KIND_CHARGE, charger_id="depot", target_soc=soc + CHARGE_SOC)])
        refused, _ = send("off", [TaskStep(kind=TaskStep.KIND_DRIVE, target_chainage_m=5000.0)])

        # VDA 5050 to the truck: to 40 m and work, back to the depot node and charge 0.3 points.
        _, state = wait_for(lambda: master.messages("state"), 10.0, "the truck's VDA 5050 state")[-1]
        charge_to = round(state["batteryState"]["batteryCharge"] + 0.3, 2)
        work = {"actionId": "w1", "actionType": "work", "blockingType": "HARD",
                "actionParameters": [{"key": "duration", "value": 5.0}, {"key": "equipmentPower", "value": 300.0}]}
        charge = {"actionId": "c1", "actionType": "startCharging", "blockingType": "HARD",
                  "actionParameters": [{"key": "targetBatteryCharge", "value": charge_to}]}
        edge = {"released": True, "actions": []}
        master.send("order", {"orderId": "o1", "orderUpdateId": 0,
                              "nodes": [node_at("n0", 0, 0.0), node_at("n1", 2, 40.0, [work]),
                                        node_at("n2", 4, 0.0, [charge])],
                              "edges": [{**edge, "edgeId": "e01", "sequenceId": 1, "startNodeId": "n0",
                                         "endNodeId": "n1", "maxSpeed": 12.0},
                                        {**edge, "edgeId": "e12", "sequenceId": 3, "startNodeId": "n1",
                                         "endNodeId": "n2"}]})

        def order_done():
            for _, state in reversed(master.messages("state")):
                if state["orderId"] == "o1":
                    actions = {a["actionId"]: a["actionStatus"] for a in state["actionStates"]}
                    done = not state["nodeStates"] and actions == {"w1": "FINISHED", "c1": "FINISHED"}
                    return state if done else None
            return None
        final = wait_for(order_done, 60.0, "the truck to finish the VDA 5050 order")
    finally:
        spin.stop(timeout_s=10.0)
        client.destroy()
        node.destroy_node()
        context.try_shutdown()
        master.close()
        if run.poll() is None:
            run.send_signal(signal.SIGINT)
        stdout, stderr = run.communicate(timeout=60)
    assert run.returncode == 128 + signal.SIGINT, stderr[-3000:]

    assert result.outcome == Task.Result.OUTCOME_COMPLETED, result.reason
    assert (result.steps_completed, result.steps_total) == (3, 3)
    # 60 m out and back to the depot, exactly (the backward-looking van follows its profile).
    assert result.distance_m == pytest.approx(120.0, abs=0.5) and result.energy_charged_kwh > 0.0
    assert result.soc_end >= soc + CHARGE_SOC - 1e-9
    # Feedback comes every 0.5 s of wall time (10 s simulated at RATE): the short charge shows in the bag.
    phases = {f.phase for f in feedback}
    assert {Task.Feedback.PHASE_DRIVING, Task.Feedback.PHASE_WORKING} <= phases
    assert max(f.speed_mps for f in feedback) <= 10.0 + 1e-6
    assert refused.outcome == Task.Result.OUTCOME_REFUSED and "off the track" in refused.reason
    assert final["lastNodeId"] == "n2" and not final["driving"] and final["batteryState"]["batteryCharge"] >= charge_to

    bag = out / "bag"
    odometry = [deserialize_message(bytes(m.data), Odometry) for m in bag_reader.read_messages(bag, ["/van/odom"])]
    positions = [o.pose.pose.position.x for o in odometry]
    assert max(positions) == pytest.approx(60.0, abs=0.01) and positions[-1] == pytest.approx(0.0, abs=0.01)
    series, _ = bag_reader.read_series(bag, "/van", topics=graph.SERVICE_LIVE.topics)
    assert series["power_flow.charger_power_w"].max() > 1000.0
    assert series["power_flow.equipment_power_w"].max() == pytest.approx(400.0)
    assert series["pack.unserved_power_w"].max() == 0.0
    names = set()
    for m in bag_reader.read_messages(bag, ["/diagnostics"]):
        names.update(s.name for s in deserialize_message(bytes(m.data), DiagnosticArray).status)
    assert names == {f"/{v}/{n.name}" for v in ("van", "truck") for n in graph.SERVICE_LIVE.nodes}
    truck, _ = bag_reader.read_series(bag, "/truck", topics=graph.SERVICE_LIVE.topics)
    assert truck["power_flow.aux_power_w"].max() == pytest.approx(1200.0)      # its own work site

    sent = master.messages()
    assert {name for name, _ in sent} >= {"connection", "state", "factsheet", "visualization"}
    for name, message in sent:
        fleet_fixtures.validate_vda(name, message)
    factsheet = [m for name, m in sent if name == "factsheet"][-1]
    assert factsheet["typeSpecification"]["seriesName"].startswith("Service truck")
    assert factsheet["physicalParameters"]["length"] == pytest.approx(5.51)
