"""TF and a robot model. Each vehicle's URDF (raps_description) from its dimensions, the standard
tf2_msgs/msg/TFMessage (same type hash as ROS's), and in the bags of ``raps run`` and ``raps run --vehicle
service_van``: /tf (odom -> base_link at the odometry's pose), /tf_static and robot_description under their
standard types, read by rosbags and mcap_ros2; the van's bag holds its nav_msgs/Odometry."""
from __future__ import annotations

import math

import pytest

import graph_testing as gt
from raps_core import graph
from raps_lockstep import robot_model

# The type hash of tf2_msgs/msg/TFMessage in ROS 2 Jazzy, as `ros2 topic info -v /tf` shows it for
# robot_state_publisher (quoted in public repositories found with the project's search tool).
JAZZY_TFMESSAGE_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"


def test_tf2_msgs_is_the_standard_interface():
    from raps_bag import msg_definitions
    assert msg_definitions.type_hash("tf2_msgs/msg/TFMessage") == JAZZY_TFMESSAGE_HASH
    assert msg_definitions.definition_text("tf2_msgs/msg/TFMessage").startswith(
        "geometry_msgs/TransformStamped[] transforms\n")


@pytest.mark.parametrize("vehicle", sorted(graph.GRAPHS))
def test_every_vehicle_has_a_urdf_whose_fixed_joints_are_its_static_frames(vehicle):
    transforms = robot_model.fixed_joints(robot_model.urdf_text(vehicle), "v1/")
    assert {t.parent for t in transforms} == {"v1/base_link"}
    axles = {t.child: t.xyz for t in transforms if t.child.endswith("_axle")}
    wheelbase = axles["v1/front_axle"][0] - axles["v1/rear_axle"][0]
    assert wheelbase == pytest.approx({"apla100e": 6.0, "service_van": 2.912, "service_truck_pto": 3.597}[vehicle])


def test_the_apla100e_urdf_has_the_dimensions_of_seed_002_table_1():
    import xml.etree.ElementTree as ElementTree
    robot = ElementTree.fromstring(robot_model.urdf_text("apla100e"))
    body = robot.find("./link[@name='body']/visual/geometry/box").get("size").split()
    assert [float(v) for v in body][:2] == [9.00, 3.00]        # length between headstocks, max width
    origin = robot.find("./joint[@name='body_joint']/origin").get("xyz").split()
    assert float(origin[2]) + float(body[2]) == pytest.approx(3.45)   # max height over the rail
    axle = robot.find("./link[@name='front_axle']/visual/geometry/cylinder")
    assert float(axle.get("length")) == 1.435                  # track gauge


def test_tf_message_cdr_deserializes_as_the_ros_message():
    from rclpy.serialization import deserialize_message
    from tf2_msgs.msg import TFMessage
    transform = robot_model.odometry_transform("v1/odom", "v1/base_link", 12.5, -0.035)
    msg = deserialize_message(robot_model.encode_tf_message(1_500_000_000, [transform, transform]), TFMessage)
    assert len(msg.transforms) == 2
    t = msg.transforms[1]
    assert (t.header.stamp.sec, t.header.stamp.nanosec, t.header.frame_id, t.child_frame_id) == \
        (1, 500_000_000, "v1/odom", "v1/base_link")
    assert (t.transform.translation.x, t.transform.rotation.y) == (12.5, math.sin(-0.0175))
    assert robot_model.tf_stamp_ns(robot_model.encode_tf_message(7, [transform])) == 7


def _bag_messages(bag_dir):
    """{topic: [(log time, message)]} of a bag, read by rosbags (Jazzy type store + its own schemas)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    out: dict[str, list] = {}
    with Reader(bag_dir) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for connection in reader.connections:
            if connection.msgtype.startswith("raps_msgs/"):
                store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        for connection, timestamp, raw in reader.messages():
            out.setdefault(connection.topic, []).append((timestamp, store.deserialize_cdr(raw, connection.msgtype)))
    return types, out


def _mcap_topics(bag_dir) -> dict[str, str]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    (path,) = bag_dir.glob("*.mcap")
    topics = {}
    with open(path, "rb") as f:
        for schema, channel, _, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            assert decoded is not None
            topics[channel.topic] = schema.name
    return topics


def _check_model_topics(bag_dir, vehicle: str) -> dict[str, list]:
    types, messages = _bag_messages(bag_dir)
    assert types["/tf"] == types["/tf_static"] == "tf2_msgs/msg/TFMessage"
    assert types["/robot_description"] == "std_msgs/msg/String"
    assert types["/odom"] == "nav_msgs/msg/Odometry"
    assert _mcap_topics(bag_dir)["/tf"] == "tf2_msgs/msg/TFMessage"
    (_, description), = messages["/robot_description"]
    assert description.data == robot_model.urdf_text(vehicle)
    (_, static), = messages["/tf_static"]
    assert {t.child_frame_id for t in static.transforms} >= {"front_axle", "rear_axle"}
    odom = {t: m for t, m in messages["/odom"]}
    assert len(messages["/tf"]) == len(odom) > 10
    for stamp, tf in messages["/tf"]:
        (t,) = tf.transforms
        assert (t.header.frame_id, t.child_frame_id) == ("odom", "base_link")
        assert t.transform.translation.x == odom[stamp].pose.pose.position.x
        assert t.transform.rotation.y == odom[stamp].pose.pose.orientation.y
    return messages


def test_the_apla100e_bag_holds_tf_tf_static_and_robot_description(tmp_path):
    mission = gt.write_mission(tmp_path)
    done = gt.run_raps(["--mission", str(mission), "--gradient-permille", "10", "--out", str(tmp_path / "run")],
                       test_index=24, plots=True)
    assert done.returncode == 0, done.stderr
    # raps run says where the report and the plots are (and, not on a terminal, no progress line)
    assert f"report {tmp_path / 'run' / 'report.md'}; plots in {tmp_path / 'run' / 'plots'}" in done.stdout
    assert "x real time" not in done.stderr
    messages = _check_model_topics(tmp_path / "run" / "bag", "apla100e")
    assert messages["/tf"][-1][1].transforms[0].transform.translation.x > 25.0   # the 30 m run


def test_the_service_van_bag_holds_odometry_tf_and_its_model(tmp_path):
    # A day of one leg (one UDDS cycle, 1 369 steps; the default day is 25 783): what the bag holds does
    # not depend on the day's length.
    done = gt.run_raps(["--vehicle", "service_van", "--set", "day.work_sites=0", "--out", str(tmp_path / "run")],
                       test_index=25, timeout_s=120.0)
    assert done.returncode == 0, done.stderr
    # --no-plots (graph_testing's default): the report without its plots
    assert (tmp_path / "run" / "report.md").is_file() and not (tmp_path / "run" / "plots").exists()
    messages = _check_model_topics(tmp_path / "run" / "bag", "service_van")
    odom = [m for _, m in messages["/odom"]]
    assert odom[-1].pose.pose.position.x > 1000.0          # a UDDS leg drives 12 km
    assert max(m.twist.twist.linear.x for m in odom) > 5.0
