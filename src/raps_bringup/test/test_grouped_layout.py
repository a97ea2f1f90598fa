"""``--composed N``: N raps_containers with the vehicles dealt out among them and, in live mode, their
task servers in N raps_fleet.task_server_host processes (the layout of a large fleet; its figures:
``raps bench --only fleet --fleet-layout live_grouped``)."""
from __future__ import annotations

import argparse

import pytest

from raps_bringup.cli import run_cmd
from raps_bringup.graph import graph_processes, live
from raps_bringup.graph.graph_config import composed_containers
from raps_bringup.run.options import RunOptions


def test_vehicles_are_dealt_out_in_runs_that_differ_by_one_at_most():
    names = tuple(f"/v{i}" for i in range(1, 11))
    groups = graph_processes.vehicle_groups(names, 3)
    assert [len(g) for g in groups] == [4, 3, 3] and sum(groups, ()) == names
    assert graph_processes.vehicle_groups(names[:2], 5) == [("/v1",), ("/v2",)]     # no empty container
    assert graph_processes.process_count(100, 5, "4", 100) == 8
    assert graph_processes.process_count(3, 5, "4", 0) == 3


def test_the_count_is_checked_where_it_is_given():
    assert composed_containers("vehicle") is None and composed_containers("7") == 7
    for bad in ("0", "65", "two"):
        with pytest.raises(ValueError, match="composed"):
            composed_containers(bad)
        with pytest.raises(argparse.ArgumentTypeError):
            run_cmd.composed_mode(bad)


def test_a_live_grouped_run_starts_two_containers_and_two_task_server_hosts(tmp_path):
    args = RunOptions(live=True, vehicles=5, composed="2")
    cfg = live.config_for(args, live.vehicles_of(args), tmp_path)
    processes = graph_processes.node_processes(cfg)
    assert [p.spec.name for p in processes] == ["raps_container"] * 2 + ["task_server_host"] * 2
    nodes = [p.command.count("--node") for p in processes[:2]]
    hosted = [p.command.count("--vehicle") for p in processes[2:]]
    assert nodes == [15, 10] and hosted == [3, 2]
    assert "__ns:=/vehicle_5" in processes[1].command and "__ns:=/vehicle_5" in processes[3].command
