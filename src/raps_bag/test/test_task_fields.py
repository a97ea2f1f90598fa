"""The task interface's message fields in bags: PowerFlow.charger_power_w, DriveCommand/DriveState.direction.

The schema a bag records is the installed .msg verbatim (msg_definitions.definition_text), so it is
the one of the source tree; the fields parse with their default value (``int8 direction 1``), and
every reader decodes them: ours column-wise, rclpy, rosbags and mcap-ros2.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message

from raps_bag import bag_reader, msg_definitions
from raps_bag.bag_writer import BagWriter, OfferedQos
from raps_bag.cdr_columns import decode_numpy, decode_rclpy
from raps_bag.msg_definitions import Field
from raps_msgs.msg import DriveCommand, DriveState, PowerFlow

SOURCE_MSGS = Path(__file__).resolve().parents[2] / "raps_msgs" / "msg"
TOPICS = {"power_flow": "raps_msgs/msg/PowerFlow", "drive/command": "raps_msgs/msg/DriveCommand",
          "drive/state": "raps_msgs/msg/DriveState"}
DT_NS = 100_000_000
N = 6


@pytest.mark.parametrize("type_name, last", [
    ("raps_msgs/msg/PowerFlow", Field("charger_power_w", "float64", None)),
    ("raps_msgs/msg/DriveCommand", Field("direction", "int8", None, default="1")),
    ("raps_msgs/msg/DriveState", Field("direction", "int8", None, default="1")),
])
def test_recorded_schema_is_the_source_msg_with_the_new_field_last(type_name, last):
    name = type_name.rsplit("/", 1)[1]
    source = (SOURCE_MSGS / f"{name}.msg").read_text(encoding="utf-8")
    assert msg_definitions.msg_text(type_name) == source, "the workspace is not built from this tree"
    text = msg_definitions.definition_text(type_name)
    assert text.startswith(source + "\n" + "=" * 80 + "\nMSG: std_msgs/Header\n")
    assert msg_definitions.fields(type_name)[-1] == last


def _messages(k):
    sign = -1 if k % 2 else 1
    return {"power_flow": PowerFlow(aux_power_w=1000.0, charger_power_w=2500.0 * k),
            "drive/command": DriveCommand(torque_request_nm=sign * 100.0, regen_power_limit_w=1e4, direction=sign),
            "drive/state": DriveState(mode=1, tractive_force_n=sign * 4e3, direction=sign)}


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    bag_dir = tmp_path_factory.mktemp("bags") / "task_fields"
    writer = BagWriter(bag_dir)
    for topic, type_name in TOPICS.items():
        writer.add_topic(f"/{topic}", type_name, [OfferedQos(depth=10)])
    written = {f"/{topic}": [] for topic in TOPICS}
    for k in range(N):
        for topic, msg in _messages(k).items():
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * DT_NS, 1_000_000_000)
            writer.write(f"/{topic}", serialize_message(msg), k * DT_NS)
            written[f"/{topic}"].append(msg)
    writer.close()
    return bag_dir, written


def test_our_decoders_read_the_charger_and_the_gear(bag):
    bag_dir, _ = bag
    payloads: dict[str, list[bytes]] = {}
    for raw in bag_reader.read_messages(bag_dir):
        payloads.setdefault(raw.topic, []).append(raw.data)
    flow = decode_numpy(TOPICS["power_flow"], payloads["/power_flow"])
    np.testing.assert_array_equal(flow["charger_power_w"], 2500.0 * np.arange(N))
    gears = [-1 if k % 2 else 1 for k in range(N)]
    for topic in ("/drive/command", "/drive/state"):
        fast = decode_numpy(TOPICS[topic[1:]], payloads[topic])
        assert fast["direction"].dtype == np.int8
        np.testing.assert_array_equal(fast["direction"], gears)
        slow = decode_rclpy(TOPICS[topic[1:]], payloads[topic], fast)
        for path, values in fast.items():
            np.testing.assert_array_equal(values, slow[path], err_msg=f"{topic} {path}")


def test_rosbags_reads_the_new_fields(bag):
    pytest.importorskip("rosbags.rosbag2")
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    bag_dir, written = bag
    store = get_typestore(Stores.ROS2_JAZZY)
    seen: dict[str, int] = {}
    with Reader(bag_dir) as reader:
        for connection in reader.connections:
            store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        for connection, _, raw in reader.messages():
            msg = store.deserialize_cdr(raw, connection.msgtype)
            original = written[connection.topic][seen.get(connection.topic, 0)]
            seen[connection.topic] = seen.get(connection.topic, 0) + 1
            field = "charger_power_w" if connection.topic == "/power_flow" else "direction"
            assert getattr(msg, field) == getattr(original, field)
    assert seen == {topic: N for topic in written}


def test_mcap_ros2_reads_the_new_fields(bag):
    bag_dir, written = bag
    (path,) = sorted(bag_dir.glob("*.mcap"))
    seen: dict[str, int] = {}
    with open(path, "rb") as stream:
        for _, channel, _, msg in make_reader(stream, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            original = written[channel.topic][seen.get(channel.topic, 0)]
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            field = "charger_power_w" if channel.topic == "/power_flow" else "direction"
            assert getattr(msg, field) == getattr(original, field)
    assert seen == {topic: N for topic in written}
