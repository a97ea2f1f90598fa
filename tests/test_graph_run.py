"""A graph run and an in-process run of the same mission agree (every KPI within 0.1 %)."""
from __future__ import annotations

import math

import pytest

import graph_testing as gt
import ros_helpers
from raps_bag import bag_reader
from raps_bringup.run import inprocess_engine

GRADIENT_PERMILLE = 10.0


@pytest.fixture(scope="module")
def graph_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("graph_run")
    mission = gt.write_mission(tmp)
    out = tmp / "run"
    completed = gt.run_raps(["--mission", str(mission), "--gradient-permille", str(GRADIENT_PERMILLE),
                             "--out", str(out), "--json"], test_index=0, plots=True)
    assert completed.returncode == 0, completed.stderr
    return mission, out, gt.last_json(completed.stdout)


def test_graph_kpis_equal_inprocess_kpis(graph_run):
    mission, _, graph = graph_run
    _, inprocess = inprocess_engine.run(str(mission), gradient_permille=GRADIENT_PERMILLE)
    for key, value in inprocess.items():
        if key == "wall_time_s":
            continue
        if value is None or (isinstance(value, float) and math.isnan(value)):
            assert graph[key] is None, key
        elif isinstance(value, (str, bool)):
            assert graph[key] == value, key
        else:
            assert graph[key] == pytest.approx(value, rel=1e-3, abs=1e-9), key


def test_graph_run_writes_bag_and_report(graph_run):
    _, out, graph = graph_run
    assert graph["bag"] == str(out / "bag")
    assert (out / "report.md").is_file()
    assert sorted(p.name for p in (out / "plots").glob("*.png")) and "](plots/" in (out / "report.md").read_text()
    series, meta = bag_reader.read_series(out / "bag")
    assert series["mission_phase.finished"][-1] == 1.0
    assert not series["mission_phase.finished"][:-1].any()
    # Every node's status at 1 Hz of sim time, from t = 0 to the last whole second.
    n_diagnostics = meta["message_counts"]["/diagnostics"]
    assert n_diagnostics == 5 * (int(series["time_s"][-1]) + 1)
    # /clock runs ahead of the recorded steps by a window (graph_config.DEFAULT_WINDOW) and advances
    # every window/2 steps; what lies beyond the last step is not recorded.
    assert 0 < meta["message_counts"]["/clock"] <= len(series["time_s"])


def test_battery_state_follows_ros_conventions(graph_run):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import BatteryState
    _, out, _ = graph_run
    messages = bag_reader.read_messages(out / "bag", ["/battery/state", "/battery/pack"])
    states = [deserialize_message(m.data, BatteryState) for m in messages if m.topic == "/battery/state"]
    series, _ = bag_reader.read_series(out / "bag")
    assert len(states) == len(series["time_s"])
    current = [s.current for s in states]
    assert current == pytest.approx([-c for c in series["pack.current_a"]])
    assert [s.percentage for s in states] == pytest.approx(list(series["pack.soc_estimated"]))
    assert all(s.power_supply_technology == BatteryState.POWER_SUPPLY_TECHNOLOGY_LIFE and s.present
               for s in states)


def _metadata_counts(bag_dir) -> dict[str, int]:
    import yaml
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}


def test_graph_bag_opens_with_rosbags_and_every_message_deserializes(graph_run):
    """An independent reader (rosbags, PyPI) opens the graph's bag; counts match metadata.yaml."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    _, out, _ = graph_run
    store = get_typestore(Stores.ROS2_JAZZY)
    counts: dict[str, int] = {}
    with Reader(out / "bag") as reader:
        for connection in reader.connections:
            if connection.msgtype.startswith("raps_msgs/"):
                store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        for connection, timestamp, raw in reader.messages():
            msg = store.deserialize_cdr(raw, connection.msgtype)
            if connection.msgtype == "std_msgs/msg/String":   # robot_description: latched, at t = 0
                stamp = type("T", (), {"sec": 0, "nanosec": 0})
            elif connection.msgtype == "tf2_msgs/msg/TFMessage":
                stamp = msg.transforms[0].header.stamp
            else:
                stamp = msg.clock if connection.msgtype == "rosgraph_msgs/msg/Clock" else msg.header.stamp
            assert stamp.sec * 1_000_000_000 + stamp.nanosec == timestamp, connection.topic
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    assert counts == _metadata_counts(out / "bag")
    assert {"/odom", "/battery/state", "/diagnostics", "/clock", "/drive/state", "/tf", "/tf_static",
            "/robot_description"} <= set(counts)


def test_graph_bag_decodes_with_mcap_ros2(graph_run):
    """The mcap-ros2-support decoder decodes every message of the graph's bag."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    _, out, _ = graph_run
    (mcap_file,) = (out / "bag").glob("*.mcap")
    counts: dict[str, int] = {}
    with open(mcap_file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        # rosbag2's MCAP default: zstd chunks
        assert {c.compression for c in reader.get_summary().chunk_indexes} == {"zstd"}
        for _, channel, message, decoded in reader.iter_decoded_messages():
            assert decoded is not None
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    assert counts == _metadata_counts(out / "bag")


def test_analyze_of_the_graph_bag_equals_the_run_summary(graph_run):
    """`raps analyze BAG --json`, from the recording alone, gives the run's KPIs (0.1 %)."""
    _, out, graph = graph_run
    completed = ros_helpers.run(["python", "-m", "raps_bringup.cli", "analyze", str(out / "bag"), "--json",
                                 "--plots", str(out / "analysis")], 120.0, env=gt.environment(1))
    assert completed.returncode == 0, completed.stderr
    analysed = gt.last_json(completed.stdout)
    for key, value in graph.items():
        if key in ("wall_time_s", "bag", "ros_domain_id"):   # facts of the run, not of the recording
            continue
        if value is None:
            assert analysed[key] is None, key
        elif isinstance(value, (str, bool)):
            assert analysed[key] == value, key
        else:
            assert analysed[key] == pytest.approx(value, rel=1e-3, abs=1e-9), key
    assert sorted(p.name for p in (out / "analysis").glob("*.png"))
