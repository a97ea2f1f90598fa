"""During ``raps run`` flat out, a subscription with rclpy's default QoS (reliable, volatile,
depth 10) started before the run receives every step of the outputs a ROS user looks at."""
from __future__ import annotations

import threading
import time

import yaml

import graph_testing as gt
import ros_helpers

TOPICS = ("odom", "battery/state", "chopper/state", "mission/phase", "drive/state")
MATCH_S = 60.0


def _bag_counts(bag_dir) -> dict[str, int]:
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}


def test_a_default_subscriber_started_before_the_run_hears_every_step(tmp_path):
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import Odometry
    from raps_msgs.msg import ChopperState, DriveState, MissionPhase
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import BatteryState

    from raps_core import cdr

    types = {"odom": Odometry, "battery/state": BatteryState, "chopper/state": ChopperState,
             "mission/phase": MissionPhase, "drive/state": DriveState}
    env = gt.environment(23)
    # raps run's own wait before the first clock (tests set 0): the time in which DDS discovery matches a
    # subscriber that was there before the run; with none, the first steps would go out before.
    env[ros_helpers.FOREIGN_DISCOVERY_ENV] = "4"
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
    node = Node("ros_user", context=context)
    stamps: dict[str, set[int]] = {topic: set() for topic in TOPICS}
    received: dict[str, int] = {topic: 0 for topic in TOPICS}
    diagnostics = [0]

    def heard(topic: str, data: bytes) -> None:
        received[topic] += 1
        stamps[topic].add(cdr.cdr_stamp_ns(data))

    for topic in TOPICS:
        # The default QoS (depth 10); raw only so that this process keeps up on a loaded machine.
        node.create_subscription(types[topic], topic, lambda data, t=topic: heard(t, data), 10, raw=True)
    node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diagnostics.__setitem__(
        0, diagnostics[0] + 1), 10)
    executor = EventsExecutor(context=context)
    executor.add_node(node)
    stop = threading.Event()

    def spin() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    mission = gt.write_mission(tmp_path)
    out = tmp_path / "run"
    process = gt.popen(gt.raps_run_command("--mission", str(mission), "--out", str(out), "--json"), env=env)
    try:
        stdout, stderr = process.communicate(timeout=240.0)
        assert process.returncode == 0, stderr
        # What was sent before the run ended may still be on its way.
        deadline = time.monotonic() + 10.0
        counts = _bag_counts(out / "bag")
        while time.monotonic() < deadline and any(len(stamps[t]) < counts[f"/{t}"] for t in TOPICS):
            time.sleep(0.1)
    finally:
        if process.poll() is None:
            process.kill()
        stop.set()
        spinner.join()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    dt_ns = 100_000_000   # the configuration's sim.step_s
    for topic in TOPICS:
        # Every recorded step (the nodes may run a few steps past the end, which the bag leaves out).
        assert counts[f"/{topic}"] > 300, topic
        assert received[topic] == len(stamps[topic]), topic
        assert {k * dt_ns for k in range(counts[f"/{topic}"])} <= stamps[topic], topic
    assert diagnostics[0] >= counts["/diagnostics"]
