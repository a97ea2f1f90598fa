"""The launch files start the processes ``raps run`` starts, with the same parameters.

``launch`` is not installable here, so each installed ``raps_bringup/launch/<vehicle>.launch.py`` is
imported without it (only its ``generate_launch_description`` needs it) and its process list compared with
the orchestrator's for ``raps run --reliable`` of the same vehicle: the same executables, namespaces,
parameter files and ``-p`` values, but for ``sim.any_clock`` (true: a launched graph steps on the ROS
stack's clock; raps_bringup.graph.launch_graph).
"""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

import graph_testing as gt
from raps_core.share import share_file

FLEET_FILE = """\
vehicles:
  - name: v1
    mission: work_cycle_40min
  - name: v2
    mission: shift_2h
"""


def _launch_module(name: str):
    path = share_file("raps_bringup", "launch", f"{name}.launch.py")
    spec = importlib.util.spec_from_file_location(f"launch_file_{name}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _expected_commands(argv: list[str], out: Path) -> list[list[str]]:
    """What the orchestrator starts for ``raps run --reliable ARGV``, ``sim.any_clock`` made true."""
    import argparse
    from raps_bringup.cli import run_cmd
    from raps_bringup.graph import graph_processes, live, orchestrator, service_run
    parser = argparse.ArgumentParser()
    run_cmd.add_arguments(parser)
    args = run_cmd.options_from(parser.parse_args(["--reliable", "--out", str(out), *argv]))
    if args.fleet:
        cfg = live.config_for(args, live.vehicles_of(args), out)
    elif args.vehicle != "apla100e":
        from raps_service.service_config import load_config
        cfg = service_run.graph_config(load_config(args.vehicle), out, reliable=True)
    else:
        cfg, _ = orchestrator.config_from_args(args, out)
    return [[("sim.any_clock:=true" if token == "sim.any_clock:=false" else token) for token in p.command]
            for p in graph_processes.node_processes(cfg)]


@pytest.mark.parametrize("name, argv", [("apla100e", []), ("service_van", ["--vehicle", "service_van"]),
                                        ("service_truck_pto", ["--vehicle", "service_truck_pto"])])
def test_a_vehicle_launch_file_starts_what_raps_run_starts(tmp_path, name, argv):
    module = _launch_module(name)
    assert "launch" not in sys.modules   # the process list needs no launch
    nodes = module.processes(tmp_path / "launch")
    expected = _expected_commands(argv, tmp_path / "run")
    got = [n.command() for n in nodes]
    # The files are written per output directory: compare with the launch's own path.
    assert [[t.replace(str(tmp_path / "launch"), str(tmp_path / "run")) for t in c] for c in got] == expected
    for n in nodes:
        assert n.parameters["use_sim_time"] is True and n.parameters["sim.any_clock"] is True
        assert n.parameters["sim.best_effort"] is False
    assert (tmp_path / "launch" / ("parameters.yaml" if name == "apla100e" else "nodes.yaml")).exists() or \
        list((tmp_path / "launch").glob("*.yaml"))


def test_the_fleet_launch_file_starts_every_vehicle_of_the_fleet_file(tmp_path):
    fleet = tmp_path / "fleet.yaml"
    fleet.write_text(FLEET_FILE)
    module = _launch_module("fleet")
    nodes = module.processes(tmp_path / "launch", fleet_file=str(fleet))
    expected = _expected_commands(["--fleet", str(fleet)], tmp_path / "run")
    got = [[t.replace(str(tmp_path / "launch"), str(tmp_path / "run")) for t in n.command()] for n in nodes]
    assert got == expected
    assert sorted({n.namespace for n in nodes}) == ["/v1", "/v2"]


def test_record_records_what_a_raps_run_bag_holds(tmp_path):
    from raps_bringup.graph import launch_graph
    cfg = launch_graph.graph_config("apla100e", tmp_path)
    command = launch_graph.record_command(cfg, tmp_path / "bag")
    assert command[:3] == ["ros2", "bag", "record"] and "mcap" in command
    mission = gt.write_mission(tmp_path)
    done = gt.run_raps(["--mission", str(mission), "--out", str(tmp_path / "run")], test_index=26)
    assert done.returncode == 0, done.stderr
    import yaml
    info = yaml.safe_load((tmp_path / "run" / "bag" / "metadata.yaml").read_text())
    recorded = {t["topic_metadata"]["name"] for t in info["rosbag2_bagfile_information"]["topics_with_message_count"]}
    assert set(launch_graph.recorded_topics(cfg)) == recorded
