"""Time ``read_series`` on a synthetic bag of a long run (`raps bench`; never asserted in a test).

Needs rclpy and the RAPS messages (the payloads are serialized by rclpy); importing this module
does not.
"""
from __future__ import annotations

import struct
import tempfile
import time
from pathlib import Path

from raps_core import graph
from raps_bag.cdr_columns import message_class
from raps_bag.series import read_series


def _template_messages(ns: str) -> dict[str, tuple[str, object]]:
    """One message per recorded topic of a vehicle (raps_core.graph) plus /clock."""
    templates = {f"{ns}/{relative}": (type_name, message_class(type_name)())
                 for relative, type_name in ((t.name, t.msg_type) for t in graph.TOPICS)}
    # Strings and sequences of the sizes a run records, so the payloads have realistic lengths.
    _, odom = templates[f"{ns}/odom"]
    odom.header.frame_id, odom.child_frame_id = "odom", "base_link"
    _, phase = templates[f"{ns}/mission/phase"]
    phase.mission, phase.name = "Table 2", "traction 1"
    _, battery = templates[f"{ns}/battery/state"]
    battery.cell_voltage = [3.6] * 4
    templates["/clock"] = ("rosgraph_msgs/msg/Clock", message_class("rosgraph_msgs/msg/Clock")())
    return templates


def benchmark_read(n_steps: int = 72_000, dt_s: float = 0.1) -> dict:
    """Write a synthetic bag of ``n_steps`` steps × 9 topics, time ``read_series`` on it.

    Payloads are serialized once per topic and restamped (sec/nanosec sit at CDR bytes 4..12 of
    every message with a header and of Clock; a message without a stamp is written as it is), so
    writing takes seconds, not minutes.
    """
    from rclpy.serialization import serialize_message
    from raps_bag.bag_writer import BagWriter, OfferedQos
    with tempfile.TemporaryDirectory() as tmp:
        bag_dir = Path(tmp) / "bench"
        t0 = time.perf_counter()
        with BagWriter(bag_dir) as bag:
            templates = {}
            stamped = set()
            for topic, (type_name, msg) in _template_messages("").items():
                bag.add_topic(topic, type_name, [OfferedQos(depth=100)])
                templates[topic] = bytearray(serialize_message(msg))
                if hasattr(msg, "header") or type_name == "rosgraph_msgs/msg/Clock":
                    stamped.add(topic)
            stamp = struct.Struct("<iI")
            for k in range(n_steps):
                t_ns = round(k * dt_s * 1e9)
                sec, nanosec = divmod(t_ns, 1_000_000_000)
                for topic, payload in templates.items():
                    if topic in stamped:
                        stamp.pack_into(payload, 4, sec, nanosec)
                    bag.write(topic, bytes(payload), t_ns)
        write_s = time.perf_counter() - t0
        size_mb = sum(p.stat().st_size for p in bag_dir.iterdir()) / 1e6
        t0 = time.perf_counter()
        series, meta = read_series(bag_dir)
        read_s = time.perf_counter() - t0
    return {"n_steps": n_steps, "messages": n_steps * len(templates), "bag_mb": size_mb,
            "write_s": write_s, "read_s": read_s,
            "decoders": sorted(set(meta["decoders"].values())),
            "series_keys": len(series), "steps_read": meta["steps"]}


if __name__ == "__main__":  # pragma: no cover - manual run
    import sys
    print(benchmark_read(int(sys.argv[1]) if len(sys.argv) > 1 else 72_000))
