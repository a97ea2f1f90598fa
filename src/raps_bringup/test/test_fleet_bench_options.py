"""`raps bench --only fleet --fleet-sizes N[,N...] [--fleet-layout ...]`: the options and the printed line
(the runs themselves are a benchmark, not a test)."""
from __future__ import annotations

import argparse

import pytest

from raps_bringup.cli import bench_cmd, fleet_bench


def test_fleet_sizes_and_layouts_parse():
    parser = argparse.ArgumentParser()
    bench_cmd.add_arguments(parser)
    args = parser.parse_args(["--only", "fleet", "--fleet-sizes", "1,50,100", "--fleet-layout", "composed"])
    assert args.fleet_sizes == (1, 50, 100) and args.fleet_layout == ["composed"]
    for bad in ("0", "1,x", "2000", ""):
        with pytest.raises(argparse.ArgumentTypeError):
            fleet_bench.fleet_sizes(bad)


def test_a_line_per_size_and_layout():
    run = {"vehicles": 25, "step_s": 0.1, "held": True, "real_time_factor": 0.99838, "peak_pss_mib": 1567.05, "startup_s": 16.89}
    line = fleet_bench.row("composed", run)
    assert line.split() == ["fleet", "composed", "step_s", "0.1", "vehicles", "25", "held", "True", "real_time_factor", "0.998",
                            "peak_pss_mib", "1567", "startup_s", "16.9"]


def test_grouped_layouts_parse_and_name():
    parser = argparse.ArgumentParser()
    bench_cmd.add_arguments(parser)
    args = parser.parse_args(["--only", "fleet", "--fleet-layout", "live_grouped", "--fleet-containers", "4",
                              "--fleet-step-s", "0.25"])
    assert (args.fleet_layout, args.fleet_containers, args.fleet_step_s) == (["live_grouped"], 4, 0.25)
    assert fleet_bench.layout_name("4", live=True) == "live_grouped_4"
    assert fleet_bench.layout_name("vehicle") == "composed"
