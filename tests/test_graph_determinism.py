"""Two graph runs of the same mission record identical message payloads."""
from __future__ import annotations

from collections import defaultdict

import graph_testing as gt
from raps_bag import bag_reader


def _payloads(bag_dir):
    by_topic = defaultdict(list)
    for message in bag_reader.read_messages(bag_dir):
        by_topic[message.topic].append((message.log_time_ns, message.data))
    return {topic: sorted(items) for topic, items in by_topic.items()}


def test_two_graph_runs_record_identical_payloads(tmp_path):
    mission = gt.write_mission(tmp_path)
    bags = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        completed = gt.run_raps(["--mission", str(mission), "--out", str(out)], test_index=10 + i)
        assert completed.returncode == 0, completed.stderr
        bags.append(_payloads(out / "bag"))
    first, second = bags
    assert sorted(first) == sorted(second)
    for topic in first:
        assert first[topic] == second[topic], f"{topic} differs between two runs"
