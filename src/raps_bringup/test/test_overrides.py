"""Command-line parameter overrides (``--set section.field=VALUE``, ``--initial-soc``) and the run
inputs both engines take from them (raps_bringup.run.overrides, raps_bringup.run.run_inputs)."""
from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from raps_bringup.cli import main as cli
from raps_bringup.run import inprocess_engine
from raps_bringup.run import overrides
from raps_bringup.run import run_inputs
from raps_core.share import vehicle_config


def status(argv: list[str]) -> int:
    """``raps`` as the console script ends: argparse's own refusals exit with 2 (SystemExit)."""
    try:
        return cli.main(argv)
    except SystemExit as exit_:
        return int(exit_.code)


def parsed(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    overrides.add_arguments(parser)
    return parser.parse_args(list(argv))


@pytest.mark.parametrize("text, expected", [
    ("battery.initial_soc=0.5", ("battery", "initial_soc", 0.5)),
    ("genset.rated_power_w=1e3", ("genset", "rated_power_w", 1000.0)),   # the vehicle files' number rule
    ("supervisor.genset_power_w = 0", ("supervisor", "genset_power_w", 0)),
    ("track.profile_position_m=[0, 100.5]", ("track", "profile_position_m", [0, 100.5])),
    ("chopper.enabled=false", ("chopper", "enabled", False)),
])
def test_an_assignment_is_read_as_the_vehicle_files_read_a_value(text, expected):
    assert overrides.parse_assignment(text) == expected


@pytest.mark.parametrize("text, words", [
    ("initial_soc=0.5", "section.field=VALUE"), ("battery.initial_soc", "section.field=VALUE"),
    ("battery.initial_soc=", "no value"), ("a.b.c=1", "section.field=VALUE"),
    ("battery.initial_soc={x: 1}", "must be a number"), ("battery.initial_soc=[[1]]", "list value"),
])
def test_a_malformed_assignment_says_what_is_wrong(text, words):
    with pytest.raises(ValueError, match=words):
        overrides.parse_assignment(text)


def test_a_later_set_wins_and_initial_soc_wins_over_set():
    args = parsed("--set", "battery.initial_soc=0.4", "--set", "battery.initial_soc=0.6",
                  "--set", "genset.rated_power_w=5000", "--initial-soc", "0.7")
    assert overrides.of(args.set, args.initial_soc) == {"battery": {"initial_soc": 0.7}, "genset": {"rated_power_w": 5000}}
    assert overrides.merge({"a": {"x": 1, "y": 2}}, None, {"a": {"x": 3}}) == {"a": {"x": 3, "y": 2}}


def test_the_command_line_wins_over_the_mission_which_wins_over_the_file():
    # low_soc_uphill sets battery.initial_soc 0.235 and supervisor.genset_power_w 0 itself.
    inputs = run_inputs.load(None, "low_soc_uphill", cli={"battery": {"initial_soc": 0.3}})
    assert inputs.config.params["battery"].initial_soc == 0.3
    assert inputs.config.params["supervisor"].genset_power_w == 0.0
    assert run_inputs.load(None, "work_cycle_40min").config.params["battery"].initial_soc == 0.95


def test_a_track_mission_brings_its_gradient_profile_into_the_configuration():
    inputs = run_inputs.load(None, "example_line")
    track = inputs.config.params["track"]
    assert len(track.profile_position_m) > 2
    assert track.profile_gradient_permille == tuple(inputs.mission.track.gradient_permille)


@pytest.mark.parametrize("argv, words", [
    (["--set", "battery.capacity_ah=-5"], "the command line: battery.capacity_ah = -5 is outside the allowed range"),
    (["--set", "battery.capacity_ahh=5"], "the command line: unknown parameter"),
    (["--set", "batery.capacity_ah=5"], "unknown section"),
    (["--set", "battery.capacity_ah=.inf"], "battery.capacity_ah"),
    (["--initial-soc", "1.5"], "initial_soc must be in"),
])
def test_a_bad_override_is_refused_naming_it_with_exit_status_2(argv, words, capsys):
    assert status(["run", "--engine", "inprocess", *argv]) == 2
    assert words in capsys.readouterr().err


def test_a_bad_value_is_refused_naming_where_it_came_from(tmp_path):
    mission = tmp_path / "bad.yaml"
    mission.write_text("mission:\n  name: bad\n  overrides:\n    battery.initial_soc: 1.5\n"
                       "  phases:\n    - {kind: traction, name: run, speed_mps: 2.5, distance_m: 30.0}\n")
    with pytest.raises(ValueError, match=f"^mission {mission}: battery.initial_soc = 1.5 is outside"):
        run_inputs.load(None, str(mission))
    # The command line wins over the mission, and is named for its own bad value.
    assert run_inputs.load(None, str(mission), cli={"battery": {"initial_soc": 0.5}}).config.params[
        "battery"].initial_soc == 0.5
    with pytest.raises(ValueError, match="^the command line: battery.capacity_ah = -5 is outside"):
        run_inputs.load(None, str(mission), cli={"battery": {"initial_soc": 0.5, "capacity_ah": -5}})
    bad_file = tmp_path / "vehicle.yaml"
    bad_file.write_text(vehicle_config().read_text().replace("capacity_ah: ", "capacity_ah: -", 1))
    with pytest.raises(ValueError, match=f"^{bad_file}: battery.capacity_ah = -"):
        run_inputs.load(str(bad_file), None, cli={"battery": {"initial_soc": 0.5}})


def test_a_service_vehicles_bad_value_names_where_it_came_from():
    from raps_service.service_config import config_path, load_config
    with pytest.raises(ValueError, match="^the command line: ees.initial_soc = 2 is outside"):
        load_config("service_van", {"ees": {"initial_soc": 2}}, override_label="the command line")
    with pytest.raises(ValueError, match=f"^{config_path('service_van')}: ees.initial_soc = 2 is outside"):
        load_config("service_van", {"ees": {"initial_soc": 2}})     # no label: the file, as before


def test_case_1_held_on_the_grade_mission_incomplete_exit_3(capsys):
    # Start SOC 0.235, no genset, the 40-minute cycle at +35 permille.
    argv = ["run", "--engine", "inprocess", "--gradient-permille", "35", "--initial-soc", "0.235",
            "--set", "supervisor.genset_power_w=0", "--json"]
    assert cli.main(argv) == 3
    out = capsys.readouterr()
    kpis = json.loads(out.out.strip().splitlines()[-1])
    assert kpis["mission_completed"] is False
    assert kpis["distance_shortfall_m"] > 100.0
    assert "mission incomplete" in kpis["mission_outcome"] and "mission incomplete" in out.err
    inputs = run_inputs.load(None, "work_cycle_40min", gradient_permille=35.0,
                             cli={"battery": {"initial_soc": 0.235}, "supervisor": {"genset_power_w": 0}})
    try:
        series, _ = inprocess_engine.simulate(inputs.config, inputs.mission, inputs.step_s)
    except inprocess_engine.MissionIncomplete as incomplete:
        series = incomplete.series
    assert float(np.min(series["odometry.speed_mps"])) >= -0.01


def test_size_takes_set_and_refuses_a_bad_one(capsys):
    assert cli.main(["size", "--json"]) == 0
    base = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert cli.main(["size", "--json", "--set", "vehicle.mass_kg=30000"]) == 0
    heavier = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert heavier != base
    assert cli.main(["size", "--set", "vehicle.mass_kg=-1"]) == 2
    assert "vehicle.mass_kg" in capsys.readouterr().err
