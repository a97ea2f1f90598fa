"""The recorder's tap (raps_msgs/RecordBatch on record_tap) records exactly what the nodes
publish: a separate subscriber on the topics themselves receives the same bytes the bag holds, with
the default best-effort step topics and with ``--reliable``."""
from __future__ import annotations

import time

import pytest

import graph_testing as gt
import ros_helpers
from raps_bag import bag_reader

LISTENER = """
import sys
import rclpy
from rclpy.node import Node
from nav_msgs.msg import Odometry
from raps_msgs.msg import MissionPhase, PackState
from raps_lockstep import node as lockstep
from raps_core.cdr import cdr_stamp_ns

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

rclpy.init()
node = Node("tap_check_listener")
out = open(sys.argv[1], "w")
def keep(topic, data):
    out.write(f"{topic} {cdr_stamp_ns(data)} {bytes(data).hex()}\\n")
    out.flush()
subs = [node.create_subscription(cls, topic, lambda data, topic=topic: keep(topic, data),
                                 getattr(lockstep, sys.argv[2]), raw=True)
        for topic, cls in (("/odom", Odometry), ("/battery/pack", PackState),
                           ("/mission/phase", MissionPhase))]
# Join the start gate: the first clock waits until these subscriptions are matched.
links = node.create_publisher(DiagnosticArray, lockstep.LINKS_TOPIC, lockstep.LINKS_QOS)
def report():
    links.publish(DiagnosticArray(status=[DiagnosticStatus(name=node.get_fully_qualified_name(), values=[
        KeyValue(key=f"subscription {s.topic_name}", value=str(s.get_publisher_count())) for s in subs])]))
node.create_timer(0.1, report)
print("listening", flush=True)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""


@pytest.mark.parametrize("options, listener_qos", [([], "BEST_EFFORT_STEP_QOS"),
                                                   (["--reliable"], "STEP_QOS")])
def test_bag_holds_the_bytes_published_on_the_topics(tmp_path, options, listener_qos):
    mission = gt.write_mission(tmp_path)
    heard = tmp_path / "heard.txt"
    env = gt.environment(test_index=40)
    # The gate counts this listener only once its links report has reached the orchestrator, and the
    # graph's publishers must have discovered it: the foreign-graph wait (asked for, since localhost-only
    # discovery runs without it) is what gives DDS the time to.
    env[ros_helpers.FOREIGN_DISCOVERY_ENV] = "4"
    with ros_helpers.started(ros_helpers.python_command(LISTENER) + [str(heard), listener_qos],
                             env=env) as listener:
        ros_helpers.read_until(listener, "listening")
        completed = ros_helpers.run(gt.raps_run_command("--mission", str(mission), "--out", str(tmp_path / "run"),
                                                        *options), 180.0, env=env)
        assert completed.returncode == 0, completed.stderr
        time.sleep(0.5)
    recorded = {(m.topic, m.log_time_ns): m.data
                for m in bag_reader.read_messages(tmp_path / "run" / "bag",
                                                  ["/odom", "/battery/pack", "/mission/phase"])}
    end_ns = max(stamp for _, stamp in recorded)
    by_topic: dict[str, int] = {}
    for line in heard.read_text().splitlines():
        topic, stamp, data = line.split()
        if int(stamp) > end_ns:
            continue  # run ahead of the last step within the clock window: published, not recorded
        assert recorded[(topic, int(stamp))].hex() == data, (topic, stamp)
        by_topic[topic] = by_topic.get(topic, 0) + 1
    # Matched before step 0 (it joined the start gate); a listener slower than the graph drops what its
    # KEEP_LAST history overflows with (about half seen on two loaded cores): it must hear a good part.
    assert set(by_topic) == {"/odom", "/battery/pack", "/mission/phase"}, by_topic
    assert min(by_topic.values()) > 0.1 * len(recorded) / 3
