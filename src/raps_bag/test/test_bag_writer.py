"""BagWriter writes what rosbag2 Jazzy writes: checked with rosbags, mcap-ros2 and raw records."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.serialization import serialize_message

from raps_bag import bag_reader, msg_definitions
from raps_bag.bag_writer import BagWriter, OfferedQos, dump_yaml

QOS = OfferedQos(depth=100)


@pytest.fixture(scope="module")
def bag(tmp_path_factory, make_raps_bag):
    bag_dir = tmp_path_factory.mktemp("bags") / "demo"
    writer, written, _ = make_raps_bag(bag_dir)
    return bag_dir, writer, written


def _metadata(bag_dir: Path) -> dict:
    return yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def test_layout_and_metadata_yaml(bag):
    bag_dir, _, written = bag
    assert sorted(p.name for p in bag_dir.iterdir()) == ["demo_0.mcap", "metadata.yaml"]
    info = _metadata(bag_dir)
    assert list(info) == ["version", "storage_identifier", "duration", "starting_time",
                          "message_count", "topics_with_message_count", "compression_format",
                          "compression_mode", "relative_file_paths", "files", "custom_data",
                          "ros_distro"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy" and info["custom_data"] is None
    assert info["compression_format"] == "" and info["compression_mode"] == ""
    assert info["relative_file_paths"] == ["demo_0.mcap"]
    n_total = sum(len(v) for v in written.values())
    first_ns, last_ns = written["/clock"][0][0], written["/clock"][-1][0]
    assert info["message_count"] == n_total
    assert info["starting_time"] == {"nanoseconds_since_epoch": first_ns}
    assert info["duration"] == {"nanoseconds": last_ns - first_ns}
    assert info["files"] == [{"path": "demo_0.mcap",
                              "starting_time": {"nanoseconds_since_epoch": first_ns},
                              "duration": {"nanoseconds": last_ns - first_ns}, "message_count": n_total}]
    for entry in info["topics_with_message_count"]:
        topic = entry["topic_metadata"]
        assert list(topic) == ["name", "type", "serialization_format", "offered_qos_profiles",
                               "type_description_hash"]
        assert entry["message_count"] == len(written[topic["name"]])
        assert topic["serialization_format"] == "cdr"
        assert topic["type_description_hash"] == msg_definitions.type_hash(topic["type"])
        assert topic["type_description_hash"].startswith("RIHS01_")
        (qos,) = topic["offered_qos_profiles"]
        assert qos["history"] == "keep_last" and qos["reliability"] == "reliable"
        assert qos["durability"] == "volatile" and qos["liveliness"] == "automatic"
        assert qos["deadline"] == {"sec": 0, "nsec": 0}
        assert qos["depth"] == (10 if topic["name"] == "/clock" else 100)


def test_mcap_records(bag):
    bag_dir, _, written = bag
    with open(bag_dir / "demo_0.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert summary.statistics.message_count == sum(len(v) for v in written.values())
    assert summary.chunk_indexes and summary.statistics.chunk_count > 1
    schemas = {s.name: s for s in summary.schemas.values()}
    assert len(schemas) == len(summary.schemas)  # one schema per type
    for channel in summary.channels.values():
        schema = summary.schemas[channel.schema_id]
        assert channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
        assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        assert channel.metadata["topic_type_hash"] == msg_definitions.type_hash(schema.name)
        (qos,) = yaml.safe_load(channel.metadata["offered_qos_profiles"])
        assert qos["reliability"] == "reliable" and qos["history"] == "keep_last"
        assert summary.statistics.channel_message_counts[channel.id] == len(
            written[channel.topic])
    serialized = yaml.safe_load(metadata["rosbag2"]["serialized_metadata"])
    assert serialized == _metadata(bag_dir)


def test_schema_text_layout():
    text = msg_definitions.definition_text("nav_msgs/msg/Odometry")
    parts = text.split("\n" + "=" * 80 + "\n")
    assert parts[0] == msg_definitions.msg_text("nav_msgs/msg/Odometry")
    names = [p.split("\n", 1)[0] for p in parts[1:]]
    # rosbag2 walks dependencies depth first, each definition's dependencies sorted.
    assert names == ["MSG: geometry_msgs/PoseWithCovariance", "MSG: geometry_msgs/Pose",
                     "MSG: geometry_msgs/Point", "MSG: geometry_msgs/Quaternion",
                     "MSG: geometry_msgs/TwistWithCovariance", "MSG: geometry_msgs/Twist",
                     "MSG: geometry_msgs/Vector3", "MSG: std_msgs/Header",
                     "MSG: builtin_interfaces/Time"]
    for part in parts[1:]:
        header, body = part.split("\n", 1)
        assert body == msg_definitions.msg_text(header[len("MSG: "):])
    custom = msg_definitions.definition_text("raps_msgs/msg/PackState").split(
        "\n" + "=" * 80 + "\n")
    assert [p.split("\n", 1)[0] for p in custom[1:]] == ["MSG: std_msgs/Header",
                                                         "MSG: builtin_interfaces/Time"]


def test_rosbags_reads_every_message(bag):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    bag_dir, _, written = bag
    store = get_typestore(Stores.ROS2_JAZZY)
    counts: dict[str, int] = {}
    with Reader(bag_dir) as reader:
        assert reader.message_count == sum(len(v) for v in written.values())
        for connection in reader.connections:
            if connection.msgtype.startswith("raps_msgs/"):
                store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        for connection, timestamp, raw in reader.messages():
            msg = store.deserialize_cdr(raw, connection.msgtype)
            t_ns, original = written[connection.topic][counts.get(connection.topic, 0)]
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
            assert timestamp == t_ns
            if hasattr(original, "header"):
                assert msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec == t_ns
    assert counts == {topic: len(v) for topic, v in written.items()}
    mission = store.deserialize_cdr(
        serialize_message(written["/mission/phase"][5][1]), "raps_msgs/msg/MissionPhase")
    assert mission.name == "run to site" and mission.mission == "Table 2"


def test_mcap_ros2_decoder_reads_every_message(bag):
    bag_dir, _, written = bag
    counts: dict[str, int] = {}
    with open(bag_dir / "demo_0.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            assert message.log_time == message.publish_time
            if channel.topic == "/drive/state":
                original = written["/drive/state"][counts["/drive/state"] - 1][1]
                assert decoded.torque_nm == original.torque_nm
    assert counts == {topic: len(v) for topic, v in written.items()}


def test_refuses_non_empty_bag_dir(bag):
    bag_dir, _, _ = bag
    with pytest.raises(FileExistsError, match="not empty"):
        BagWriter(bag_dir)


def test_empty_dir_is_accepted_and_metadata_written_at_open(tmp_path):
    bag_dir = tmp_path / "fresh"
    bag_dir.mkdir()
    writer = BagWriter(bag_dir)
    writer.add_topic("/odom", "nav_msgs/Odometry", [QOS])
    info = _metadata(bag_dir)
    assert info["message_count"] == 0
    assert info["topics_with_message_count"][0]["topic_metadata"]["type"] == (
        "nav_msgs/msg/Odometry")
    writer.close()
    with pytest.raises(RuntimeError, match="closed"):
        writer.write("/odom", b"", 0)


def test_unknown_topic_and_bad_names(tmp_path):
    with BagWriter(tmp_path / "b") as writer:
        with pytest.raises(KeyError, match="/nope"):
            writer.write("/nope", b"\x00\x01\x00\x00", 0)
        with pytest.raises(ValueError, match="absolute"):
            writer.add_topic("odom", "nav_msgs/msg/Odometry", [QOS])
        with pytest.raises(msg_definitions.DefinitionNotFoundError, match="no_such_pkg"):
            writer.add_topic("/x", "no_such_pkg/msg/Thing", [QOS])


def test_truncated_mcap_gives_error_naming_file_and_partial(bag, tmp_path):
    bag_dir, _, written = bag
    cut = tmp_path / "cut"
    shutil.copytree(bag_dir, cut)
    mcap_path = cut / "demo_0.mcap"
    data = mcap_path.read_bytes()
    mcap_path.write_bytes(data[: len(data) * 6 // 10])
    with pytest.raises(bag_reader.BagReadError, match=r"demo_0\.mcap.*truncated") as info:
        bag_reader.read_series(cut)
    partial = info.value.partial
    assert 0 < len(partial["time_s"]) < len(written["/drive/state"])
    np.testing.assert_allclose(partial["time_s"], np.arange(len(partial["time_s"])) * 0.1)


def test_killed_writer_leaves_readable_prefix(tmp_path, make_raps_bag):
    # No close(): as after SIGKILL, only flushed chunks are on disk, and no summary.
    writer, written, _ = make_raps_bag(tmp_path / "killed", n_steps=40, close=False)
    with pytest.raises(bag_reader.BagReadError, match="killed_0.mcap") as info:
        bag_reader.read_series(tmp_path / "killed")
    assert 0 < len(info.value.partial["time_s"]) <= 40
    writer.close()
    series, meta = bag_reader.read_series(tmp_path / "killed")
    assert len(series["time_s"]) == 40


def test_dump_yaml_matches_yaml_cpp_block_style():
    text = dump_yaml({"a": {"b": [{"c": 1, "d": ""}], "e": {}}, "f": ["x"], "g": True})
    assert text == 'a:\n  b:\n    - c: 1\n      d: ""\n  e: ~\nf:\n  - x\ng: true\n'
    assert yaml.safe_load(text) == {"a": {"b": [{"c": 1, "d": ""}], "e": None}, "f": ["x"],
                                    "g": True}


@pytest.mark.parametrize("compression", ["none", "lz4", "zstd"])
def test_every_chunk_compression_reads_back_in_rosbags_and_mcap_ros2(tmp_path, make_raps_bag, compression):
    """The MCAP chunks compressed as rosbag2's MCAP storage does (zstd by default, lz4, none);
    metadata.yaml's rosbag2 compression fields stay empty (the compression is the storage's own)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.rosbag2 import Reader
    bag_dir = tmp_path / compression
    make_raps_bag(bag_dir, compression=compression, chunk_size_bytes=768 * 1024)
    info = _metadata(bag_dir)
    assert (info["compression_format"], info["compression_mode"]) == ("", "")
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    with open(bag_dir / f"{compression}_0.mcap", "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert {c.compression for c in reader.get_summary().chunk_indexes} == \
            {"" if compression == "none" else compression}
        decoded: dict[str, int] = {}
        for _, channel, _, message in reader.iter_decoded_messages():
            assert message is not None
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
    assert decoded == counts
    with Reader(bag_dir) as bag:
        assert {c.topic: c.msgcount for c in bag.connections} == counts


def test_the_default_is_rosbag2s_zstd(tmp_path):
    from mcap.reader import make_reader
    with BagWriter(tmp_path / "z") as writer:
        writer.add_topic("/t", "std_msgs/msg/String", [OfferedQos()])
        writer.write("/t", b"\x00\x01\x00\x00\x02\x00\x00\x00a\x00\x00\x00", 0)
    with open(tmp_path / "z" / "z_0.mcap", "rb") as f:
        assert {c.compression for c in make_reader(f).get_summary().chunk_indexes} == {"zstd"}
