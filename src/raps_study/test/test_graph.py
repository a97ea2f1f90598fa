"""`--engine graph`: a variant through the node graph (`raps run` on its own ROS domain) gives the
in-process engine's KPIs."""
from __future__ import annotations

import os
import signal

import pytest

import ros_helpers
from raps_study import plan, results
from raps_study import checks as study_checks
from raps_study.vehicles import adapter

KPIS = ("energy_consumed_kwh", "energy_traction_kwh", "energy_regen_kwh", "energy_chopper_kwh", "soc_end",
        "soc_estimated_end", "dod_reached", "energy_unabsorbed_kwh", "sizing_shortfalls")


def test_graph_variant_gives_the_inprocess_kpis(tmp_path, write_study, study_command):
    path = write_study(tmp_path / "graph.yaml", {"grid": {"mission.gradient_permille": [-35, 10]}})
    out = tmp_path / "out"
    done = ros_helpers.run(study_command(str(path), "--out", str(out), "--engine", "graph", "--variants", "0",
                                         "--workers", "1"), timeout_s=240)
    assert done.returncode == 0, done.stderr
    (row,) = results.read_parquet(out / results.RESULTS)
    assert row["status"] == "ok", row["error"]
    assert row["engine"] == "graph" and (tmp_path / "out" / "graph").is_dir()
    spec = plan.run_specs(study_checks.load(str(path)))[0]
    inprocess = adapter("apla100e").run(spec)
    for key in KPIS:
        assert row[key] == pytest.approx(inprocess[key], rel=1e-9, abs=1e-12), key


def test_a_stopped_graph_study_leaves_no_run_behind(tmp_path, write_study, study_command):
    # A terminal's Ctrl-C: the study stops its workers, and the `raps run` of the variant in flight (in a
    # session of its own, out of the terminal's reach) stops with its worker, its nodes with it.
    # Long enough (24 000 s simulated, a minute or more flat out) that a run left behind would still
    # be running at the check.
    mission = {"name": "long", "phases": [{"kind": "traction", "name": "run", "speed_mps": 2.5,
                                           "distance_m": 60000.0}]}
    path = write_study(tmp_path / "graph.yaml", {"grid": {"mission.gradient_permille": [0, 5]}}, mission=mission)
    out = tmp_path / "out"
    with ros_helpers.started(study_command(str(path), "--out", str(out), "--engine", "graph", "--workers", "1"),
                             env=ros_helpers.built_environment()) as study:
        ros_helpers.wait_until(lambda: len(list((out / "graph").glob("v*/run/bag/*.mcap"))) >= 1 and
                               bool(ros_helpers.processes_of(str(out / "graph"))), 180.0, "a graph run recording",
                               process=study)
        os.killpg(study.pid, signal.SIGINT)
        _, stderr = study.communicate(timeout=120.0)
    assert study.returncode == 130, stderr
    assert not ros_helpers.wait_gone(str(out), 30.0)
