"""Decode many CDR messages of one type column-wise with numpy, from the .msg field layout.

Every field is gathered for all messages at once from its per-message CDR offset (XCDR1 little
endian, each primitive aligned to its size counted from the end of the 4-byte encapsulation
header); the layout is the one the bag recorded (``msg_definitions.recorded_layouts``) where
given, else the installed one (``msg_definitions.fields``). Types with sequences are not handled
(``decode_numpy`` raises ValueError); ``decode_rclpy`` gives the same arrays one
``rclpy.serialization.deserialize_message`` at a time, for those and as the reference the numpy
decoder is tested against. rclpy is imported only when ``decode_rclpy`` is called.

Every length read from a payload is bounded by the bytes the payload has: a field or a string
that would run past the end of its message is :class:`CorruptPayload` (a ValueError), before
anything of that size is allocated.
"""
from __future__ import annotations

import importlib
from typing import Callable, Iterable

import numpy as np

from raps_bag import msg_definitions


class _Unsupported(Exception):
    """The numpy decoder does not handle this message layout."""


class CorruptPayload(ValueError):
    """A payload does not hold the message its type says (too short, a length past its end, bad text)."""


class _Columns:
    """Concatenated payloads of one topic with per-message start offsets."""

    def __init__(self, payloads: list[bytes]):
        lengths = np.fromiter((len(p) for p in payloads), dtype=np.int64, count=len(payloads))
        self.count = len(payloads)
        self.buf = np.frombuffer(b"".join(payloads), dtype=np.uint8)
        self.starts = np.zeros(self.count, dtype=np.int64)
        np.cumsum(lengths[:-1], out=self.starts[1:])
        self.ends = self.starts + lengths
        self.origin = self.starts + 4  # CDR alignment counts from after the encapsulation header
        width = int(lengths[0]) if self.count else 0
        self.rows = (self.buf.reshape(self.count, width)
                     if self.count and np.all(lengths == width) else None)

    def gather(self, pos: np.ndarray, size: int) -> np.ndarray:
        """(count, size) bytes starting at ``pos`` in each message."""
        if np.any(pos + size > self.ends):
            raise CorruptPayload("a field runs past the end of its message")
        if self.rows is not None:
            rel = pos - self.starts
            first = int(rel[0])
            if np.all(rel == first):
                return self.rows[:, first:first + size]
        return self.buf[pos[:, None] + np.arange(size)]


def _align(pos: np.ndarray, origin: np.ndarray, size: int) -> np.ndarray:
    return origin + (pos - origin + (size - 1)) // size * size


def _decode_strings(cols: _Columns, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pos = _align(pos, cols.origin, 4)
    lengths = np.ascontiguousarray(cols.gather(pos, 4)).view("<u4").ravel().astype(np.int64)
    pos = pos + 4
    if np.any(pos + lengths > cols.ends):
        raise CorruptPayload("a string's length runs past the end of its message")
    values = np.empty(cols.count, dtype=object)
    for length in np.unique(lengths):
        rows = np.nonzero(lengths == length)[0]
        if length == 0:
            values[rows] = ""  # a zero length is not what rmw writes, but means ""
            continue
        sub = cols.buf[pos[rows, None] + np.arange(length - 1)] if length > 1 else None
        if sub is None:
            values[rows] = ""
        else:
            raw = np.ascontiguousarray(sub).view(f"S{length - 1}").ravel()
            try:
                values[rows] = np.char.decode(raw, "utf-8")
            except UnicodeDecodeError:
                raise CorruptPayload("a string is not UTF-8") from None
    return values.astype(str), pos + lengths


Layout = Callable[[str], tuple[msg_definitions.Field, ...]]
# Deeper than any real message (Odometry is 4); a recorded schema that nests further loops on itself.
MAX_NESTING = 32


def _decode_fields(cols: _Columns, type_name: str, pos: np.ndarray, prefix: str,
                   out: dict, layout: Layout, depth: int = 0) -> np.ndarray:
    if depth > MAX_NESTING:
        raise _Unsupported(f"{type_name}: nested more than {MAX_NESTING} deep (a schema that contains itself)")
    for f in layout(type_name):
        path = prefix + f.name
        if f.array == -1 or (f.array is not None and f.type_name not in
                             msg_definitions.PRIMITIVE_SIZES):
            raise _Unsupported(f"{type_name}.{f.name}: sequences and arrays of non-primitives")
        if f.type_name in msg_definitions.PRIMITIVE_SIZES:
            size = msg_definitions.PRIMITIVE_SIZES[f.type_name]
            pos = _align(pos, cols.origin, size)
            if f.array is None:
                raw = np.ascontiguousarray(cols.gather(pos, size))
                out[path] = raw.view(msg_definitions.PRIMITIVE_DTYPES[f.type_name]).ravel()
                pos = pos + size
            else:
                pos = pos + size * f.array  # fixed arrays (covariances) are not needed
        elif f.type_name == "string":
            out[path], pos = _decode_strings(cols, pos)
        elif f.type_name == "wstring":
            raise _Unsupported(f"{type_name}.{f.name}: wstring")
        else:
            pos = _decode_fields(cols, f.type_name, pos, path + ".", out, layout, depth + 1)
    return pos


def layout_of(type_name: str, definition: str | None) -> Layout:
    """Fields per type: from the recorded ``ros2msg`` ``definition`` if any, else as installed."""
    if definition is None:
        return msg_definitions.fields
    recorded = msg_definitions.recorded_layouts(type_name, definition)
    return lambda name: recorded[name] if name in recorded else msg_definitions.fields(name)


def decode_numpy(type_name: str, payloads: list[bytes],
                 definition: str | None = None) -> dict[str, np.ndarray]:
    """Flat field arrays ("header.stamp.sec", "pose.pose.position.x", ...) of CDR messages.

    ``definition`` is the ``ros2msg`` schema the bag recorded for the type (the installed
    definition when None). Raises ValueError for a layout it cannot decode (sequences, big endian,
    trailing bytes).
    """
    cols = _Columns(payloads)
    out: dict[str, np.ndarray] = {}
    if cols.count == 0:
        return out
    if np.any(cols.ends - cols.starts < 4):
        raise CorruptPayload(f"{type_name}: a message shorter than its 4-byte CDR header")
    if np.any(cols.buf[cols.starts + 1] != 0x01):
        raise ValueError(f"{type_name}: not little-endian CDR")
    try:
        end = _decode_fields(cols, type_name, cols.origin.copy(), "", out, layout_of(type_name, definition))
    except (_Unsupported, msg_definitions.DefinitionNotFoundError) as err:
        raise ValueError(str(err)) from None
    except CorruptPayload as err:
        raise CorruptPayload(f"{type_name}: {err}") from None
    slack = cols.ends - end
    if np.any(slack < 0) or np.any(slack > 7):
        raise CorruptPayload(f"{type_name}: decoded size does not match the message size")
    return out


def message_class(type_name: str):
    """The generated Python class of a ROS message type (imports its package's ``msg`` module)."""
    package, namespace, name = msg_definitions.split_type_name(type_name)
    return getattr(importlib.import_module(f"{package}.{namespace}"), name)


def decode_rclpy(type_name: str, payloads: list[bytes], paths: Iterable[str]) -> dict:
    """The same arrays as ``decode_numpy`` for ``paths``, one rclpy deserialization per message."""
    from rclpy.serialization import deserialize_message
    try:
        cls = message_class(type_name)
    except (ImportError, AttributeError, ValueError) as err:
        raise CorruptPayload(f"cannot decode messages of type {type_name!r}: {err}") from None
    paths = list(paths)
    columns: dict[str, list] = {p: [] for p in paths}
    for index, payload in enumerate(payloads):
        try:
            msg = deserialize_message(payload, cls)
        except Exception as err:  # rclpy raises its own error types on a payload it cannot read
            raise CorruptPayload(f"{type_name}: message {index} does not deserialize "
                                 f"({type(err).__name__}: {err})"[:400]) from None
        for p in paths:
            value = msg
            for part in p.split("."):
                value = getattr(value, part)
            columns[p].append(value)
    return {p: np.asarray(v) for p, v in columns.items()}
