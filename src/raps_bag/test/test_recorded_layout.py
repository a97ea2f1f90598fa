"""Bags are read with the message layout they recorded: a bag from before a field was added.

The fixture (fixtures/bag_f219bcc, its README says how it was made) was recorded by the first
round's graph, before DriveCommand.direction, DriveState.direction and PowerFlow.charger_power_w.
Its KPIs against those that version reported: tests/test_analyze_cmd.py.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from raps_bag import bag_reader, msg_definitions
from raps_bag.cdr_columns import decode_numpy

OLD = Path(__file__).parent / "fixtures" / "bag_f219bcc"


def test_an_older_bag_reads_with_its_recorded_layout_and_names_what_it_lacks():
    series, meta = bag_reader.read_series(OLD / "bag")
    assert meta["defaulted"] == {"/drive/command": ["direction"], "/drive/state": ["direction"],
                                 "/power_flow": ["charger_power_w"]}
    assert meta["steps"] == 20
    assert np.all(series["drive_command.direction"] == 1)       # the .msg default: forward
    assert np.all(series["power_flow.charger_power_w"] == 0.0)
    assert series["odometry.position_m"][-1] == pytest.approx(1.0, abs=0.2)


def test_a_bag_of_the_installed_layout_fills_nothing(tmp_path, make_raps_bag):
    make_raps_bag(tmp_path / "bag")
    _, meta = bag_reader.read_series(tmp_path / "bag")
    assert meta["defaulted"] == {}


def test_the_recorded_schema_is_split_per_type_like_rosbag2_writes_it():
    text = msg_definitions.definition_text("raps_msgs/msg/DriveCommand")
    layouts = msg_definitions.recorded_layouts("raps_msgs/DriveCommand", text)
    assert set(layouts) == {"raps_msgs/msg/DriveCommand", "std_msgs/msg/Header", "builtin_interfaces/msg/Time"}
    for name, fields in layouts.items():
        assert fields == msg_definitions.fields(name)
    direction = layouts["raps_msgs/msg/DriveCommand"][-1]
    assert (direction.name, direction.default, direction.default_value()) == ("direction", "1", 1)


def test_decoding_with_an_older_layout_reads_the_older_payloads():
    old_text = msg_definitions.definition_text("raps_msgs/msg/DriveCommand").replace(
        "int8 direction 1", "", 1)
    # header (stamp 1 s, frame_id "") and the two float64s: the layout before direction
    payload = (b"\x00\x01\x00\x00" + np.array([1, 0], "<i4").tobytes() + np.array([1], "<u4").tobytes()
               + b"\x00" + b"\x00" * 3 + np.array([12.5, 3000.0], "<f8").tobytes())
    decoded = decode_numpy("raps_msgs/msg/DriveCommand", [payload], old_text)
    assert decoded["torque_request_nm"][0] == 12.5 and decoded["regen_power_limit_w"][0] == 3000.0
    assert "direction" not in decoded
    with pytest.raises(ValueError):
        decode_numpy("raps_msgs/msg/DriveCommand", [payload])   # the installed layout wants one byte more


def test_a_recorded_schema_that_contains_itself_is_refused_not_recursed():
    looping = "std_msgs/Header header\nLoop next\n" + "\n" + "=" * 80 + "\nMSG: raps_msgs/Loop\nLoop next\n"
    payload = b"\x00\x01\x00\x00" + bytes(16)
    with pytest.raises(ValueError, match="nested more than"):
        decode_numpy("raps_msgs/msg/MissionPhase", [payload], looping)
