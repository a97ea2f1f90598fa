"""CDR bytes ⇄ signal dataclasses without message objects: what the nodes and the recorder publish.

The lockstep nodes publish and receive serialized bytes (rclpy raw publish/subscribe), encoded and
decoded here with ``struct``: this skips building a Python message object per message, which is
most of a node's Python time per step. Layout: XCDR1 little endian (encapsulation 00 01 00 00),
each primitive aligned to its size relative to the end of the encapsulation header, strings as
uint32 length (with the NUL) + bytes + NUL, sequences as uint32 count + elements. Padding is written
as zero bytes (rclpy leaves whatever was in its buffer there), so equal values give equal bytes: two
runs record identical payloads. Pure Python; the message classes handed to :class:`SignalCodec`
only supply their field lists.
"""
from __future__ import annotations

import dataclasses
import math
import operator
import struct
from typing import Any, Sequence

from raps_core import signals

NS_PER_S = 1_000_000_000

# rosidl type names → the Python type the generated setters accept (they reject int for double).
COERCE = {
    "double": float, "float": float,
    "boolean": bool,
    "string": str,
    "octet": int, "char": int,
    "int8": int, "uint8": int, "int16": int, "uint16": int,
    "int32": int, "uint32": int, "int64": int, "uint64": int,
}
_COERCE = COERCE


def cdr_stamp_ns(data: bytes) -> int:
    """Stamp of a serialized message whose first member is a Time (any Header-first message, Clock).

    CDR: 4-byte encapsulation header (byte 1 = 0x01 little endian, 0x00 big endian), then
    ``int32 sec``, ``uint32 nanosec``. Lets the recorder route raw messages without deserializing.
    """
    order = "<" if data[1] == 1 else ">"
    sec, nanosec = struct.unpack_from(order + "iI", data, 4)
    return sec * NS_PER_S + nanosec


def pitch_rad(gradient_permille: float) -> float:
    """REP-103 pitch of a vehicle on a grade [rad]: uphill (+‰) is nose up, i.e. negative about y."""
    return -math.atan(gradient_permille / 1000.0)



_CDR_LE = b"\x00\x01\x00\x00"
_KIND = {"double": "d", "float": "f", "boolean": "?", "octet": "B", "uint8": "B", "int8": "b",
         "char": "B", "uint16": "H", "int16": "h", "uint32": "I", "int32": "i", "uint64": "Q",
         "int64": "q", "string": "s", "sequence<float>": "F", "double[36]": "36d"}
_SIZE = {"d": 8, "f": 4, "?": 1, "B": 1, "b": 1, "H": 2, "h": 2, "I": 4, "i": 4, "Q": 8, "q": 8}
_U32 = struct.Struct("<I")
_U8 = struct.Struct("<B")
_STAMP = struct.Struct("<iI")


def _cdr_string(text: str, pos: int) -> tuple[bytes, int]:
    """A CDR string at payload offset ``pos``: (bytes with the alignment padding, new offset)."""
    raw = text.encode()
    pad = -pos % 4
    return b"\x00" * pad + _U32.pack(len(raw) + 1) + raw + b"\x00", pos + pad + 5 + len(raw)


def _cdr_count(count: int, pos: int) -> tuple[bytes, int]:
    """A sequence length at payload offset ``pos``: (bytes with the alignment padding, new offset)."""
    pad = -pos % 4
    return b"\x00" * pad + _U32.pack(count), pos + pad + 4


class CdrCodec:
    """Encode/decode one message layout, given as a flat list of field kinds (``struct`` codes,
    ``"s"`` string, ``"F"`` sequence of float32, ``"36d"`` a double[36] array)."""

    def __init__(self, kinds: list[str]) -> None:
        # (kind, struct codes, number of values): the count is fixed per segment, so encode needs
        # no per-message count.
        self._segments: list[tuple[str, tuple[str, ...], int]] = []
        run: list[str] = []
        for kind in kinds:
            if kind in ("s", "F"):
                if run:
                    self._segments.append(_fixed_segment(run))
                    run = []
                self._segments.append((kind, (), 1))
            else:
                run.append(kind)
        if run:
            self._segments.append(_fixed_segment(run))
        self._structs: dict[tuple[int, int], tuple[struct.Struct, int]] = {}

    def _fixed(self, index: int, pos: int) -> tuple[struct.Struct, int]:
        """The struct of fixed segment ``index`` starting at ``pos``, with its alignment padding;
        one per (segment, pos mod 8), built on first use."""
        key = (index, pos & 7)
        cached = self._structs.get(key)
        if cached is not None:
            return cached
        fmt, p = "<", pos & 7
        for code in self._segments[index][1]:
            count, base = (36, "d") if code == "36d" else (1, code)
            pad = -p % _SIZE[base]
            fmt += "x" * pad + (f"{count}{base}" if count > 1 else base)
            p += pad + count * _SIZE[base]
        compiled = struct.Struct(fmt)
        self._structs[key] = result = (compiled, compiled.size)
        return result

    def encode(self, values: list[Any]) -> bytes:
        parts = [_CDR_LE]
        pos = 0
        i = 0
        for index, (kind, _codes, n) in enumerate(self._segments):
            if kind == "fixed":
                compiled, size = self._fixed(index, pos)
                parts.append(compiled.pack(*values[i:i + n]))
                pos += size
                i += n
                continue
            if kind == "s":
                chunk, pos = _cdr_string(values[i], pos)
                parts.append(chunk)
            else:
                seq = values[i]
                chunk, pos = _cdr_count(len(seq), pos)
                parts.append(chunk + struct.pack(f"<{len(seq)}f", *seq))
                pos += 4 * len(seq)
            i += 1
        return b"".join(parts)

    def decode(self, data: bytes) -> list[Any]:
        if data[1] != 1:
            raise ValueError("only little-endian CDR is supported")
        values: list[Any] = []
        pos = 0
        for index, (kind, _codes, _n) in enumerate(self._segments):
            if kind == "fixed":
                compiled, size = self._fixed(index, pos)
                values.extend(compiled.unpack_from(data, 4 + pos))
                pos += size
                continue
            pos += -pos % 4
            (n,) = _U32.unpack_from(data, 4 + pos)
            pos += 4
            if kind == "s":
                values.append(data[4 + pos:4 + pos + n - 1].decode())
                pos += n
            else:
                values.append(list(struct.unpack_from(f"<{n}f", data, 4 + pos)))
                pos += 4 * n
        return values


def _fixed_segment(codes: list[str]) -> tuple[str, tuple[str, ...], int]:
    return "fixed", tuple(codes), sum(36 if c == "36d" else 1 for c in codes)


def _kinds_of(msg_cls: type) -> list[str]:
    """Flat field kinds of a Header-first message whose other fields are primitives/strings."""
    kinds = ["i", "I", "s"]
    for name, type_name in msg_cls.get_fields_and_field_types().items():
        if name == "header":
            continue
        kinds.append(_KIND[type_name])
    return kinds


class SignalCodec:
    """A raps_msgs message ⇄ its signal dataclass, straight to and from CDR bytes."""

    def __init__(self, msg_cls: type, signal_cls: type, frame_id: str = "") -> None:
        fields = msg_cls.get_fields_and_field_types()
        self.names = tuple(name for name in fields if name != "header")
        expected = tuple(f.name for f in dataclasses.fields(signal_cls))
        if self.names != expected:
            raise ValueError(f"{msg_cls.__name__} fields {self.names} differ from "
                             f"{signal_cls.__name__} fields {expected}")
        self._coerce = tuple(_COERCE[fields[name]] for name in self.names)
        self.signal_cls = signal_cls
        self.frame_id = frame_id
        kinds = _kinds_of(msg_cls)
        self.codec = CdrCodec(kinds)
        # Every field after the header fixed in size (all raps_msgs types but MissionPhase): with the
        # frame_id fixed too, the whole message is one struct, packed and unpacked in one call (a node
        # codes ~18 messages a step). Anything else takes the general path.
        self._whole: struct.Struct | None = None
        if len(self.names) > 1 and not any(kind in ("s", "F") for kind in kinds[3:]):
            frame = frame_id.encode()
            self._frame = (len(frame) + 1, frame + b"\x00")
            tail, _ = self.codec._fixed(2, 8 + 4 + len(frame) + 1)
            self._whole = struct.Struct(f"<iII{len(frame) + 1}s" + tail.format[1:])
            self._values = operator.attrgetter(*self.names)

    def encode(self, signal: Any, stamp_ns: int) -> bytes:
        sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
        if self._whole is not None:
            try:
                return _CDR_LE + self._whole.pack(sec, nanosec, *self._frame, *self._values(signal))
            except struct.error:
                pass  # a value of another type than its field (e.g. 1.0 for an int): coerce below
        values = [sec, nanosec, self.frame_id]
        values.extend(coerce(getattr(signal, name)) for name, coerce in zip(self.names, self._coerce))
        return self.codec.encode(values)

    def decode(self, data: bytes) -> Any:
        whole = self._whole
        if whole is not None and data[1] == 1 and len(data) >= 4 + whole.size:
            values = whole.unpack_from(data, 4)
            if values[2] == self._frame[0] and values[3] == self._frame[1]:
                return self.signal_cls(*values[4:])
        return self.signal_cls(*self.codec.decode(data)[3:])


# nav_msgs/Odometry flattened: header, child_frame_id, pose (position xyz, orientation xyzw,
# covariance[36]), twist (linear xyz, angular xyz, covariance[36]).
_ODOMETRY_CODEC = CdrCodec(["i", "I", "s", "s"] + ["d"] * 7 + ["36d"] + ["d"] * 6 + ["36d"])
_ZERO_COVARIANCE = (0.0,) * 36


def encode_odometry(odometry: signals.Odometry, stamp_ns: int, frame_id: str = "odom",
                    child_frame_id: str = "base_link") -> bytes:
    """nav_msgs/Odometry CDR with the mapping of :func:`raps_core.msg_objects.odometry_to_msg`."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    half = 0.5 * pitch_rad(odometry.gradient_permille)
    return _ODOMETRY_CODEC.encode(
        [sec, nanosec, frame_id, child_frame_id, float(odometry.position_m), 0.0, 0.0,
         0.0, math.sin(half), 0.0, math.cos(half), *_ZERO_COVARIANCE,
         float(odometry.speed_mps), 0.0, 0.0, 0.0, 0.0, 0.0, *_ZERO_COVARIANCE])


def decode_odometry(data: bytes) -> signals.Odometry:
    """The inverse of :func:`encode_odometry` (same as :func:`odometry_from_msg`)."""
    v = _ODOMETRY_CODEC.decode(data)
    pitch = 2.0 * math.atan2(v[8], v[10])
    return signals.Odometry(position_m=v[4], speed_mps=v[47], gradient_permille=-1000.0 * math.tan(pitch))


# sensor_msgs/BatteryState: header, 7 float32, 3 uint8, bool, 2 sequence<float32>, 2 strings.
_BATTERY_CODEC = CdrCodec(["i", "I", "s"] + ["f"] * 7 + ["B"] * 3 + ["?", "F", "F", "s", "s"])
# sensor_msgs/BatteryState constants (the message module is not imported here).
_STATUS_CHARGING, _STATUS_DISCHARGING, _STATUS_NOT_CHARGING = 1, 2, 3
_HEALTH_UNKNOWN = 0
_TECHNOLOGY_LIFE = 4


def encode_battery_state(pack: signals.PackState, stamp_ns: int, *, ros_current_a: float,
                         capacity_ah: float, design_capacity_ah: float, frame_id: str = "") -> bytes:
    """sensor_msgs/BatteryState CDR with the mapping of :func:`battery_state_from_pack`."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    if ros_current_a < 0.0:
        status = _STATUS_DISCHARGING
    elif ros_current_a > 0.0:
        status = _STATUS_CHARGING
    else:
        status = _STATUS_NOT_CHARGING
    return _BATTERY_CODEC.encode(
        [sec, nanosec, frame_id, float(pack.voltage_v), math.nan, float(ros_current_a),
         float(pack.soc_estimated * capacity_ah), float(capacity_ah), float(design_capacity_ah),
         float(pack.soc_estimated), status, _HEALTH_UNKNOWN, _TECHNOLOGY_LIFE, True, [], [], "", ""])


# One diagnostic_msgs/DiagnosticStatus: level, name, message, hardware_id, [(key, value), ...].
StatusTuple = tuple[int, str, str, str, Sequence[tuple[str, str]]]


def encode_status_array(stamp_ns: int, statuses: Sequence[StatusTuple], frame_id: str = "") -> bytes:
    """diagnostic_msgs/DiagnosticArray CDR of ``statuses``, stamped ``stamp_ns``, padding zeroed, without
    message objects (a node's status, every diagnostics step).

    ``rclpy.serialization.serialize_message`` leaves stale bytes in the alignment padding of this
    string-heavy type, so two runs would record different bytes for the same values.
    """
    frame, pos = _cdr_string(frame_id, 8)
    count, pos = _cdr_count(len(statuses), pos)
    parts = [_CDR_LE, _STAMP.pack(*divmod(stamp_ns, NS_PER_S)), frame, count]
    for level, name, message, hardware_id, values in statuses:
        parts.append(_U8.pack(level))
        pos += 1
        for text in (name, message, hardware_id):
            chunk, pos = _cdr_string(text, pos)
            parts.append(chunk)
        chunk, pos = _cdr_count(len(values), pos)
        parts.append(chunk)
        for pair in values:
            for text in pair:
                chunk, pos = _cdr_string(text, pos)
                parts.append(chunk)
    return b"".join(parts)


# raps_msgs/RecordBatch (the recording tap of raps_lockstep, the orchestrator's recorder): header, string[] topics, uint32[] sizes,
# uint8[] data. Offsets are counted from the end of the 4-byte encapsulation header.


def encode_record_batch(stamp_ns: int, topics: list[str], messages: list[bytes]) -> bytes:
    """RecordBatch CDR of ``messages`` (CDR bytes each) published on ``topics``; header stamp ``stamp_ns``."""
    sec, nanosec = divmod(int(stamp_ns), NS_PER_S)
    frame, pos = _cdr_string("", 8)
    count, pos = _cdr_count(len(topics), pos)
    parts = [_CDR_LE, _STAMP.pack(sec, nanosec), frame, count]
    for topic in topics:
        chunk, pos = _cdr_string(topic, pos)
        parts.append(chunk)
    sizes = [len(m) for m in messages]
    count, pos = _cdr_count(len(sizes), pos)
    # uint32 sizes keep the offset 4-aligned, so the data count follows without padding.
    parts.append(count + struct.pack(f"<{len(sizes)}I", *sizes) + _U32.pack(sum(sizes)))
    parts.extend(messages)
    return b"".join(parts)


def decode_record_batch(data: bytes) -> list[tuple[str, bytes]]:
    """(topic, CDR bytes) of every message in a RecordBatch, in publication order."""
    if data[1] != 1:
        raise ValueError("only little-endian CDR is supported")
    pos = 8
    (frame_len,) = _U32.unpack_from(data, 4 + pos)
    pos += 4 + frame_len
    pos += -pos % 4
    (count,) = _U32.unpack_from(data, 4 + pos)
    pos += 4
    topics = []
    for _ in range(count):
        pos += -pos % 4
        (n,) = _U32.unpack_from(data, 4 + pos)
        topics.append(data[8 + pos:8 + pos + n - 1].decode())
        pos += 4 + n
    pos += -pos % 4
    (n_sizes,) = _U32.unpack_from(data, 4 + pos)
    sizes = struct.unpack_from(f"<{n_sizes}I", data, 8 + pos)
    pos += 4 + 4 * n_sizes
    (total,) = _U32.unpack_from(data, 4 + pos)
    start = 8 + pos
    if n_sizes != count or sum(sizes) != total or start + total > len(data):
        raise ValueError(f"inconsistent RecordBatch: {count} topics, {n_sizes} sizes, "
                         f"{total} data bytes of {len(data) - start}")
    messages = []
    for topic, size in zip(topics, sizes):
        messages.append((topic, data[start:start + size]))
        start += size
    return messages

