"""Two graph runs of the same mission record identical message payloads."""
from __future__ import annotations

from collections import defaultdict

import graph_testing as gt
import ros_helpers
from raps_bag import bag_reader


def _payloads(bag_dir):
    by_topic = defaultdict(list)
    for message in bag_reader.read_messages(bag_dir):
        by_topic[message.topic].append((message.log_time_ns, message.data))
    return {topic: sorted(items) for topic, items in by_topic.items()}


def test_two_graph_runs_record_identical_payloads(tmp_path):
    """The two runs at the same time, each on its own domain: what they record cannot depend on the
    timing either."""
    mission = gt.write_mission(tmp_path)
    outs = [tmp_path / f"run{i}" for i in range(2)]
    processes = [gt.popen(gt.raps_run_command("--mission", str(mission), "--out", str(out)), gt.environment(10 + i))
                 for i, out in enumerate(outs)]
    try:
        results = [p.communicate(timeout=180.0) for p in processes]
    finally:
        for p in processes:
            ros_helpers.stop(p)
    for p, (_, stderr) in zip(processes, results):
        assert p.returncode == 0, stderr
    first, second = (_payloads(out / "bag") for out in outs)
    assert sorted(first) == sorted(second)
    for topic in first:
        assert first[topic] == second[topic], f"{topic} differs between two runs"
