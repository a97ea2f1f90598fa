"""The run time series of docs/DESIGN.md, assembled per vehicle namespace from a bag.

``read_series(bag_dir, namespace, topics)`` returns ``({"time_s": ..., "<signal>.<field>": ...}, meta)``.
The signals and their topics are those of a vehicle's wiring table (``topics``, by default the
APLA100-E's ``raps_core.graph.TOPICS``, the ones with a series prefix); a topic whose signal raps_core
does not know (a vehicle package's) has the message's fields. The time axis is the header stamp (sim time), which both our writer and a real
``ros2 bag record`` keep in the message, whatever log time the recorder used. A topic is decoded
by ``cdr_columns.decode_numpy`` with the layout the bag recorded, or by ``decode_rclpy`` when its
layout has sequences. A field the recording's layout does not have yet (a bag from before a field
was added) takes the field's default from the installed definition, and ``meta["defaulted"]`` names it.
"""
from __future__ import annotations

from dataclasses import fields as dataclass_fields
from pathlib import Path

import numpy as np

from raps_core import graph
from raps_bag import msg_definitions
from raps_bag.bag_directory import BagReadError, scan_bag, topic_names
from raps_bag.cdr_columns import CorruptPayload, decode_numpy, decode_rclpy
from raps_bag.mcap_walk import McapScan, merge_scans

# series prefix -> (topic relative to the vehicle namespace, signals dataclass), from the wiring table.
SIGNAL_TOPICS = {t.series: (t.name, t.signal) for t in graph.TOPICS if t.series is not None}

__all__ = ["SIGNAL_TOPICS", "BagReadError", "read_series", "list_namespaces"]


def _normalize_namespace(namespace: str) -> str:
    ns = namespace.strip("/")
    return f"/{ns}" if ns else ""


def _signal_paths(signal: str, topic: graph.Topic) -> list[str]:
    if signal == "odometry":
        return ["pose.pose.position.x", "twist.twist.linear.x", "pose.pose.orientation.x",
                "pose.pose.orientation.y", "pose.pose.orientation.z", "pose.pose.orientation.w"]
    if topic.signal is None:
        return [f.name for f in msg_definitions.fields(topic.msg_type) if f.name != "header"]
    return [f.name for f in dataclass_fields(topic.signal)]


def _decode_topic(type_name: str, payloads: list[bytes], paths: list[str],
                  definition: str | None = None) -> tuple[dict, str, list[str]]:
    """The wanted columns of one topic, the decoder, and the fields given their default.

    CorruptPayload when its messages are not of its type.
    """
    wanted = ["header.stamp.sec", "header.stamp.nanosec"] + paths
    try:
        decoded = decode_numpy(type_name, payloads, definition)
    except CorruptPayload:
        raise
    except (ValueError, KeyError):
        # A layout the numpy decoder does not take (sequences, big endian): rclpy's, one by one.
        return decode_rclpy(type_name, payloads, wanted), "rclpy", []
    defaulted = []
    if definition is not None:
        recorded = {f.name for f in msg_definitions.recorded_layouts(type_name, definition)[
            msg_definitions.full_type_name(type_name)]}
        for f in msg_definitions.fields(type_name):
            if f.name in wanted and f.name not in recorded and f.name not in decoded:
                try:
                    decoded[f.name] = np.full(len(payloads), f.default_value())
                except ValueError:              # not a scalar: no default to give
                    continue
                defaulted.append(f.name)
    missing = [p for p in wanted if p not in decoded]
    if missing:
        raise CorruptPayload(f"{type_name} has no field {', '.join(missing)}")
    return {p: decoded[p] for p in wanted}, "numpy", defaulted


def _signal_columns(signal: str, decoded: dict, paths: list[str]) -> dict[str, np.ndarray]:
    if signal != "odometry":
        return {p: decoded[p] for p in paths}
    qx, qy, qz, qw = (decoded[f"pose.pose.orientation.{c}"].astype(float) for c in "xyzw")
    # Pitch about y (REP-103); the vehicle node writes pitch = -atan(gradient / 1000).
    pitch = np.arcsin(np.clip(2.0 * (qw * qy - qz * qx), -1.0, 1.0))
    return {"position_m": decoded["pose.pose.position.x"].astype(float),
            "speed_mps": decoded["twist.twist.linear.x"].astype(float),
            "gradient_permille": -1000.0 * np.tan(pitch)}


def _series_from_scan(scan: McapScan, namespace: str,
                      table: tuple[graph.Topic, ...]) -> tuple[dict, dict, dict, list[str]]:
    """(series, per-topic decoder used, per-topic fields given their default, problems) for one namespace."""
    ns = _normalize_namespace(namespace)
    topics = scan.by_topic()
    problems: list[str] = []
    per_signal: dict[str, tuple[np.ndarray, dict]] = {}
    decoders: dict[str, str] = {}
    defaulted: dict[str, list[str]] = {}
    for spec in (t for t in table if t.series is not None):
        signal, relative = spec.series, spec.name
        topic = f"{ns}/{relative}"
        channel = topics.get(topic)
        if channel is None or not channel.payloads:
            problems.append(f"no messages on {topic}")
            continue
        type_name = scan.type_of(channel)
        if type_name != spec.msg_type:
            problems.append(f"{topic} has type {type_name!r}, not {spec.msg_type}")
            continue
        try:
            paths = _signal_paths(signal, spec)
            decoded, decoders[topic], filled = _decode_topic(type_name, channel.payloads, paths,
                                                             scan.definition_of(channel))
        except CorruptPayload as err:
            problems.append(f"{topic}: corrupt messages ({err})")
            continue
        stamp_ns = (decoded["header.stamp.sec"].astype(np.int64) * 1_000_000_000
                    + decoded["header.stamp.nanosec"].astype(np.int64))
        if filled:
            defaulted[topic] = filled
        per_signal[signal] = (stamp_ns, _signal_columns(signal, decoded, paths))
    series: dict[str, np.ndarray] = {}
    if not per_signal:
        return series, decoders, defaulted, problems
    # Steps every present signal reached: a cut recording ends at a different step per topic.
    common = None
    for stamp_ns, _ in per_signal.values():
        common = np.unique(stamp_ns) if common is None else np.intersect1d(common, stamp_ns)
    series["time_s"] = common / 1e9
    for signal, (stamp_ns, columns) in per_signal.items():
        order = np.argsort(stamp_ns, kind="stable")
        index = order[np.searchsorted(stamp_ns[order], common)]
        for name, values in columns.items():
            series[f"{signal}.{name}"] = values[index]
    return series, decoders, defaulted, problems


def read_series(bag_dir, namespace: str = "",
                topics: tuple[graph.Topic, ...] = graph.TOPICS) -> tuple[dict, dict]:
    """The run time series of one vehicle namespace (its wiring table ``topics``), and facts about the bag.

    meta: ``metadata`` (metadata.yaml content), ``files``, ``topics`` (name -> type),
    ``message_counts`` (name -> messages read), ``decoders`` (topic -> "numpy" | "rclpy"),
    ``defaulted`` (topic -> fields its recording did not have, given their default),
    ``steps``, ``namespace``. On a damaged bag the BagReadError's ``partial`` is the series of the
    steps that could be read.
    """
    info, scans, problems = scan_bag(bag_dir)
    scan = merge_scans(scans)
    series, decoders, defaulted, series_problems = _series_from_scan(scan, namespace, topics)
    meta = {
        "metadata": info,
        "files": [str(s.path) for s in scans],
        "topics": {c.topic: scan.type_of(c) for c in scan.channels.values()},
        "message_counts": {c.topic: len(c.payloads) for c in scan.channels.values()},
        "decoders": decoders,
        "defaulted": defaulted,
        "steps": len(series.get("time_s", ())),
        "namespace": _normalize_namespace(namespace),
    }
    problems += series_problems
    if problems:
        raise BagReadError(f"{Path(bag_dir)}: " + "; ".join(problems), partial=series)
    return series, meta


def list_namespaces(bag_dir) -> list[str]:
    """Vehicle namespaces ("" for none) with a drive/state topic in the bag, sorted."""
    suffix = "/" + SIGNAL_TOPICS["drive_state"][0]
    return sorted(name[:-len(suffix)] for name in topic_names(bag_dir) if name.endswith(suffix))
