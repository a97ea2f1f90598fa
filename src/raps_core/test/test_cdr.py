"""Signal ⇄ message mapping and the struct CDR codec, checked against rclpy's own serialization."""
from __future__ import annotations

import math

import pytest

from raps_core import cdr, msg_objects
from raps_core import signals

rclpy_serialization = pytest.importorskip("rclpy.serialization")
raps_msgs = pytest.importorskip("raps_msgs.msg")
from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import BatteryState  # noqa: E402
import std_msgs.msg as std_msgs  # noqa: E402

serialize, deserialize = rclpy_serialization.serialize_message, rclpy_serialization.deserialize_message
STAMP_NS = 1_234_567_890_123

CASES = [
    (raps_msgs.DriveCommand, signals.DriveCommand(torque_request_nm=-300.0, regen_power_limit_w=4e4)),
    (raps_msgs.DriveState, signals.DriveState(mode=2, torque_nm=-120.5, dc_power_w=-1.5e4)),
    (raps_msgs.PackState, signals.PackState(voltage_v=650.25, current_a=-12.0, soc=0.9, soc_estimated=0.85)),
    (raps_msgs.ChopperState, signals.ChopperState(enabled=True, active=True, power_w=2500.0)),
    (raps_msgs.PowerFlow, signals.PowerFlow(aux_power_w=1900.0, genset_on=True, chopper_enabled=False)),
    # The task interface's fields: the gear (int8, reverse), a charger feeding the bus.
    (raps_msgs.DriveCommand, signals.DriveCommand(torque_request_nm=-150.0, regen_power_limit_w=2e4, direction=-1)),
    (raps_msgs.DriveState, signals.DriveState(mode=1, torque_nm=-200.0, tractive_force_n=-8e3, direction=-1)),
    (raps_msgs.PowerFlow, signals.PowerFlow(aux_power_w=1000.0, genset_power_w=2e3, charger_power_w=20.2e3)),
    (raps_msgs.MissionPhase, signals.MissionPhase(mission="wörk", index=3, count=71, kind=2, name="deploy",
                                                  elapsed_s=1.5, duration_s=40.0, finished=True)),
]


@pytest.mark.parametrize("msg_cls, signal", CASES, ids=lambda c: getattr(c, "__name__", ""))
def test_to_msg_and_back(msg_cls, signal):
    msg = msg_objects.to_msg(signal, msg_cls(), STAMP_NS)
    assert msg_objects.stamp_ns(msg.header) == STAMP_NS
    assert repr(msg_objects.from_msg(msg, type(signal))) == repr(signal)  # repr: NaN fields compare equal


@pytest.mark.parametrize("msg_cls, signal", CASES, ids=lambda c: getattr(c, "__name__", ""))
def test_codec_matches_rclpy_serialization(msg_cls, signal):
    codec = cdr.SignalCodec(msg_cls, type(signal))
    ours = codec.encode(signal, STAMP_NS)
    theirs = serialize(msg_objects.to_msg(signal, msg_cls(), STAMP_NS))
    # Same length and the same values both ways (rclpy leaves its padding bytes undefined).
    assert len(ours) == len(theirs)
    assert repr(msg_objects.from_msg(deserialize(ours, msg_cls), type(signal))) == repr(signal)
    assert repr(codec.decode(theirs)) == repr(signal)
    assert cdr.cdr_stamp_ns(ours) == cdr.cdr_stamp_ns(theirs) == STAMP_NS


def test_new_fields_are_last_and_default_to_forward_and_no_charger():
    """Appended last, so every layout before them is unchanged; a message object made without them
    (a tool, a test) means what a signal made without them means."""
    assert list(raps_msgs.PowerFlow.get_fields_and_field_types())[-1] == "charger_power_w"
    assert raps_msgs.PowerFlow.get_fields_and_field_types()["charger_power_w"] == "double"
    for cls in (raps_msgs.DriveCommand, raps_msgs.DriveState):
        assert list(cls.get_fields_and_field_types())[-1] == "direction"
        assert cls.get_fields_and_field_types()["direction"] == "int8"
        assert cls().direction == 1
    assert raps_msgs.PowerFlow().charger_power_w == 0.0
    assert msg_objects.from_msg(raps_msgs.DriveCommand(), signals.DriveCommand).direction == signals.DriveCommand().direction
    assert msg_objects.from_msg(raps_msgs.DriveState(), signals.DriveState).direction == signals.DriveState().direction


def test_codec_decodes_a_non_empty_frame_id():
    msg = msg_objects.to_msg(CASES[1][1], raps_msgs.DriveState(), 7)
    msg.header.frame_id = "abcde"
    decoded = cdr.SignalCodec(raps_msgs.DriveState, signals.DriveState).decode(serialize(msg))
    assert repr(decoded) == repr(CASES[1][1])


@pytest.mark.parametrize("gradient_permille", [0.0, 35.0, -10.0])
def test_odometry_rep103_pitch_and_codec(gradient_permille):
    odom = signals.Odometry(position_m=132.2, speed_mps=2.5, gradient_permille=gradient_permille)
    msg = msg_objects.odometry_to_msg(odom, Odometry(), STAMP_NS)
    q = msg.pose.pose.orientation
    # Uphill is nose up: a negative rotation about y (REP-103).
    assert 2.0 * math.atan2(q.y, q.w) == pytest.approx(-math.atan(gradient_permille / 1000.0))
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    back = msg_objects.odometry_from_msg(deserialize(cdr.encode_odometry(odom, STAMP_NS), Odometry))
    assert back.position_m == odom.position_m and back.speed_mps == odom.speed_mps
    assert back.gradient_permille == pytest.approx(gradient_permille, abs=1e-12)
    assert cdr.decode_odometry(serialize(msg)) == back


def test_battery_state_conventions_and_codec():
    pack = signals.PackState(voltage_v=660.0, current_a=20.0, soc=0.9, soc_estimated=0.88)
    kwargs = dict(ros_current_a=-20.0, capacity_ah=105.0, design_capacity_ah=105.0)
    msg = msg_objects.battery_state_from_pack(pack, BatteryState(), STAMP_NS, **kwargs)
    assert msg.current == -20.0 and msg.percentage == pytest.approx(0.88)
    assert msg.charge == pytest.approx(0.88 * 105.0)
    assert msg.power_supply_status == BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
    assert msg.power_supply_technology == BatteryState.POWER_SUPPLY_TECHNOLOGY_LIFE and msg.present
    decoded = deserialize(cdr.encode_battery_state(pack, STAMP_NS, **kwargs), BatteryState)
    msg = deserialize(serialize(msg), BatteryState)  # float32 fields rounded alike
    for field in ("voltage", "current", "charge", "capacity", "design_capacity", "percentage",
                  "power_supply_status", "power_supply_health", "power_supply_technology", "present"):
        assert getattr(decoded, field) == getattr(msg, field), field
    assert math.isnan(decoded.temperature)


def test_codec_rejects_a_signal_that_does_not_match_the_message():
    with pytest.raises(ValueError, match="differ from"):
        cdr.SignalCodec(raps_msgs.DriveState, signals.PackState)


@pytest.mark.parametrize("topics", [[], ["odom"], ["drive/state", "odom", "battery/pack", "diagnostics"]])
def test_record_batch_codec_matches_rclpy(topics):
    messages = [bytes(range(i * 7 % 256)) * (i + 1) for i in range(len(topics))]
    data = cdr.encode_record_batch(1_234_500_000_000, topics, messages)
    msg = deserialize(data, raps_msgs.RecordBatch)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (1234, 500_000_000)
    assert list(msg.topics) == topics and list(msg.sizes) == [len(m) for m in messages]
    assert bytes(msg.data) == b"".join(messages)
    assert cdr.decode_record_batch(serialize(msg)) == list(zip(topics, messages))


def test_record_batch_rejects_inconsistent_sizes():
    data = bytearray(cdr.encode_record_batch(0, ["a"], [b"1234"]))
    data[-8] = 9   # the size of the one message, now beyond the data
    with pytest.raises(ValueError, match="inconsistent RecordBatch"):
        cdr.decode_record_batch(bytes(data))


def _encode_array(msg) -> bytes:
    """A DiagnosticArray message object through the tuple encoder the nodes use."""
    stamp = msg.header.stamp
    return cdr.encode_status_array(
        stamp.sec * cdr.NS_PER_S + stamp.nanosec,
        [(s.level[0] if isinstance(s.level, (bytes, bytearray)) else s.level, s.name, s.message, s.hardware_id,
          [(pair.key, pair.value) for pair in s.values]) for s in msg.status], msg.header.frame_id)


def test_diagnostic_array_codec_matches_rclpy_with_zero_padding():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    array = DiagnosticArray()
    array.header.stamp.sec, array.header.frame_id = 3, "base"
    for i in range(3):
        status = DiagnosticStatus(level=DiagnosticStatus.WARN if i else DiagnosticStatus.OK,
                                  name="/n" * i, message="m" * (i + 2), hardware_id="hw")
        status.values = [KeyValue(key="k" * j, value="v" * (i + j)) for j in range(i + 1)]
        array.status.append(status)
    for msg in (array, DiagnosticArray()):
        data = _encode_array(msg)
        assert len(data) == len(serialize(msg))
        assert deserialize(data, DiagnosticArray) == msg
    assert _encode_array(array) == _encode_array(deserialize(_encode_array(array), DiagnosticArray))


@pytest.mark.parametrize("msg_cls, signal", CASES, ids=lambda c: getattr(c, "__name__", ""))
def test_whole_message_struct_equals_the_general_codec(msg_cls, signal):
    codec = cdr.SignalCodec(msg_cls, type(signal))
    general = codec.codec.encode([1234, 567_890_123, ""] + [c(getattr(signal, n))
                                                            for n, c in zip(codec.names, codec._coerce)])
    assert codec.encode(signal, STAMP_NS) == general
    assert repr(codec.decode(general)) == repr(signal)
    assert repr(codec.decode(general + b"\x00\x00\x00")) == repr(signal)   # as Fast DDS pads it
    with_frame = serialize(msg_objects.to_msg(signal, msg_cls(header=std_msgs.Header(frame_id="base_link")), STAMP_NS))
    assert repr(codec.decode(with_frame)) == repr(signal)                   # another frame: general path


def test_whole_message_struct_coerces_a_value_of_another_type():
    import types
    codec = cdr.SignalCodec(raps_msgs.DriveState, signals.DriveState)
    good = signals.DriveState(mode=2, torque_nm=3.0)
    # duck-typed: a compiled DriveState itself refuses 2.0 for its int field
    odd = types.SimpleNamespace(**{name: getattr(good, name) for name in codec.names})
    odd.mode, odd.torque_nm = 2.0, 3
    assert codec.encode(odd, STAMP_NS) == codec.encode(good, STAMP_NS)
