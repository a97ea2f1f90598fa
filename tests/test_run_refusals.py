"""Every bad input of `raps run` is one line on stderr
naming the culprit, exit status 2, before anything starts (no node, no bag, no folder that blocks the
next run); the step ladder; the step limit of the in-process engine.

Both engines are run in this process (``cli.main``): a graph run refused up front never imports rclpy.
"""
from __future__ import annotations

import json
import os

import pytest
import yaml

from raps_bringup.cli import main as cli
from raps_bringup.run import inprocess_engine
from raps_bringup.run import run_checks
from raps_core.parameters import load_parameter_file
from raps_core.share import vehicle_config

SHORT = """mission:
  name: short
  phases:
    - {kind: traction, name: run, speed_mps: 2.5, distance_m: 30.0}
    - {kind: work_stop, name: work, duration_s: 10.0}
"""


def _raps(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = cli.main(list(argv))
    except SystemExit as exit_:   # argparse refuses an option value
        code = exit_.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _one_line_error(code: int, err: str, *parts: str) -> None:
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert "Traceback" not in err
    for part in parts:
        assert part in lines[0], (part, lines[0])


def _config(tmp_path, change) -> str:
    raw = load_parameter_file(vehicle_config())
    change(raw)
    path = tmp_path / "cfg.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": raw}}))
    return str(path)


def _mission(tmp_path, text: str = SHORT) -> str:
    path = tmp_path / "mission.yaml"
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("engine_name", ["graph", "inprocess"])
@pytest.mark.parametrize("args, parts", [
    (["--step-s", "1e300"], ["--step-s", "1e300", "[0.001, 0.25]"]),
    (["--step-s", "1e-9"], ["--step-s", "1e-9", "below 0.001 s"]),
    (["--step-s", "1e-10"], ["--step-s", "1e-10"]),
    (["--step-s", "0.3"], ["--step-s", "above 0.25 s the results do not converge"]),
    (["--step-s", "nan"], ["--step-s", "nan"]),
    (["--mission", "no_such_mission"], ["unknown mission 'no_such_mission'"]),
    (["--config", "/dev/zero"], ["/dev/zero", "not a regular file"]),
])
def test_bad_values_are_one_line_in_both_engines(capsys, tmp_path, engine_name, args, parts):
    code, out, err = _raps(capsys, "run", "--engine", engine_name, "--out", str(tmp_path / "run"), *args)
    _one_line_error(code, err, *parts)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("engine_name", ["graph", "inprocess"])
@pytest.mark.parametrize("case, parts", [
    ("fifo_config", ["fifo.yaml", "not a regular file"]),
    ("missing_section", ["section 'battery' is missing"]),
    ("not_a_mapping", ["section 'vehicle' must be a mapping of parameters, got 5"]),
    ("inf_mass", ["vehicle.mass_kg = inf", "(0, inf]", "finite values only"]),
    ("huge_mass", ["vehicle.mass_kg = 1e+300", "magnitudes up to 1e+12 only"]),
    ("infinite_capacity", ["battery.capacity_ah = inf"]),
    ("config_step", ["sim.step_s = 1.0", "[0.001, 0.25]"]),
    ("huge_repeat", ["expand to more than 100000 phases"]),
    ("deep_repeat", ["repeat blocks nest more than 8 deep"]),
    ("infinite_duration", ["duration_s = inf must be finite"]),
    ("binary_mission", ["mission.yaml", "not UTF-8 text"]),
])
def test_bad_files_are_refused_before_anything_runs(capsys, tmp_path, engine_name, case, parts):
    config, mission = None, _mission(tmp_path)
    if case == "fifo_config":
        config = str(tmp_path / "fifo.yaml")
        os.mkfifo(config)
    elif case == "missing_section":
        config = _config(tmp_path, lambda raw: raw.pop("battery"))
    elif case == "not_a_mapping":
        config = _config(tmp_path, lambda raw: raw.update(vehicle=5))
    elif case == "inf_mass":
        config = _config(tmp_path, lambda raw: raw["vehicle"].update(mass_kg=float("inf")))
    elif case == "huge_mass":
        config = _config(tmp_path, lambda raw: raw["vehicle"].update(mass_kg=1e300))
    elif case == "infinite_capacity":
        config = _config(tmp_path, lambda raw: raw["battery"].update(capacity_ah=float("inf")))
    elif case == "config_step":
        config = _config(tmp_path, lambda raw: raw["sim"].update(step_s=1.0))
    elif case == "huge_repeat":
        mission = _mission(tmp_path, "mission:\n  name: m\n  phases:\n    - {repeat: 1000000000, phases: "
                                     "[{kind: work_stop, duration_s: 1.0}]}\n")
    elif case == "deep_repeat":
        mission = _mission(tmp_path, "mission:\n  name: m\n  phases: " + "[{repeat: 1, phases: " * 20
                           + "[{kind: work_stop, duration_s: 1.0}]" + "}]" * 20 + "\n")
    elif case == "infinite_duration":
        mission = _mission(tmp_path, SHORT.replace("duration_s: 10.0", "duration_s: .inf"))
    elif case == "binary_mission":
        (tmp_path / "mission.yaml").write_bytes(b"\x80\x81 not yaml \xff")
    args = ["run", "--engine", engine_name, "--mission", mission, "--out", str(tmp_path / "run")]
    code, _, err = _raps(capsys, *args, *(["--config", config] if config else []))
    _one_line_error(code, err, *parts)
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("args, parts", [
    (["--namespace", "1bad"], ["--namespace '1bad' is not a ROS namespace"]),
    (["--namespace", "a b/c"], ["--namespace 'a b/c'"]),
    (["--vehicles", "0"], ["--vehicles", ">= 1"]),
    (["--vehicles", "24"], ["needs 121 DDS participants", "at most 23 vehicles"]),
    (["--domain-id", "999"], ["--domain-id", "outside the allowed range [0, 232]"]),
])
def test_bad_graph_options_are_one_line(capsys, tmp_path, args, parts):
    code, out, err = _raps(capsys, "run", "--mission", _mission(tmp_path), "--out", str(tmp_path / "run"), *args)
    _one_line_error(code, err, *parts)
    assert not (tmp_path / "run").exists() and out == ""


def test_a_bad_ros_domain_id_is_one_line_on_stderr(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "999")
    monkeypatch.delenv("RAPS_DOMAIN_LEASE_FD", raising=False)
    code, out, err = _raps(capsys, "run", "--mission", _mission(tmp_path), "--out", str(tmp_path / "run"))
    _one_line_error(code, err, "ROS_DOMAIN_ID='999'", "outside the allowed range [0, 232]")
    assert out == ""


@pytest.mark.parametrize("target, parts", [("file", ["it exists and is not a folder"]),
                                           ("loop", ["a loop of symbolic links"]),
                                           ("under_file", ["a part of it is a file"])])
@pytest.mark.parametrize("engine_name", ["graph", "inprocess"])
def test_an_unusable_out_is_one_line(capsys, tmp_path, target, parts, engine_name):
    (tmp_path / "file").write_text("x")
    (tmp_path / "loop_a").symlink_to(tmp_path / "loop_b")
    (tmp_path / "loop_b").symlink_to(tmp_path / "loop_a")
    out = {"file": tmp_path / "file", "loop": tmp_path / "loop_a" / "run",
           "under_file": tmp_path / "file" / "run"}[target]
    code, _, err = _raps(capsys, "run", "--engine", engine_name, "--mission", _mission(tmp_path), "--out", str(out))
    _one_line_error(code, err, f"--out {out}", *parts)


def test_graph_only_options_are_refused_by_the_inprocess_engine(capsys, tmp_path):
    code, _, err = _raps(capsys, "run", "--engine", "inprocess", "--mission", _mission(tmp_path),
                         "--vehicles", "2", "--reliable", "--domain-id", "auto")
    _one_line_error(code, err, "--vehicles, --reliable, --domain-id: node-graph option(s)")


@pytest.mark.parametrize("args, parts", [
    (["--composed", "vehicle"], ["--composed does not apply to a service vehicle"]),
    (["--step-s", "0.1"], ["--step-s does not apply to a service vehicle"]),
])
def test_options_a_service_vehicle_cannot_take_are_one_line(capsys, tmp_path, args, parts):
    code, out, err = _raps(capsys, "run", "--vehicle", "service_van", "--out", str(tmp_path / "run"), *args)
    _one_line_error(code, err, *parts)
    assert not (tmp_path / "run").exists() and out == ""


def test_a_recording_in_out_is_never_overwritten(capsys, tmp_path):
    (tmp_path / "run" / "bag").mkdir(parents=True)
    (tmp_path / "run" / "bag" / "metadata.yaml").write_text("x")
    code, _, err = _raps(capsys, "run", "--mission", _mission(tmp_path), "--out", str(tmp_path / "run"))
    _one_line_error(code, err, "already holds a recording; choose another --out")


def test_two_runs_in_the_same_second_get_their_own_folder(tmp_path):
    folders = {run_checks.default_out_dir(tmp_path / "runs") for _ in range(3)}
    assert len(folders) == 3 and all(f.is_dir() for f in folders)


def test_the_inprocess_engine_writes_a_report_into_out(capsys, tmp_path):
    code, out, _ = _raps(capsys, "run", "--engine", "inprocess", "--mission", _mission(tmp_path),
                         "--out", str(tmp_path / "run"), "--json")
    assert code == 0 and (tmp_path / "run" / "report.md").is_file()
    assert json.loads(out.strip().splitlines()[-1])["mission_completed"] is True


def test_the_inprocess_engine_stops_at_the_step_limit_exit_3(capsys, tmp_path):
    """A mission that cannot finish is reported incomplete, exit 3, with the
    KPIs of the part that ran; not a traceback."""
    never = _mission(tmp_path, "mission:\n  name: never\n  phases:\n"
                               "    - {kind: traction, name: far, speed_mps: 2.5, distance_m: 100000.0}\n")
    code, out, err = _raps(capsys, "run", "--engine", "inprocess", "--mission", never, "--step-s", "0.25", "--json")
    assert code == inprocess_engine.EXIT_MISSION_INCOMPLETE, err
    assert "did not finish within its limit of 2640 steps of 0.25 s" in err and "Traceback" not in err
    kpis = json.loads(out.strip().splitlines()[-1])
    assert kpis["mission_completed"] is False and kpis["sim_time_s"] == pytest.approx(660.0)


# The step ladder (work_cycle_40min): 0.05 s is the reference; 0.25 s is the largest
# accepted step, checked on the flat and at -35 permille (the least energy, so the largest share).
LADDER_ACCEPTED = ((0.0, 0.1), (0.0, 0.2), (0.0, 0.25), (-35.0, 0.25))
LADDER_REFUSED = (0.5, 1.0, 2.0)


@pytest.fixture(scope="module")
def reference_kwh() -> dict:
    return {g: inprocess_engine.run("work_cycle_40min", gradient_permille=g, step_s=0.05)[1]["energy_consumed_kwh"]
            for g in (0.0, -35.0)}


@pytest.mark.parametrize("gradient, step_s", LADDER_ACCEPTED)
def test_every_accepted_step_is_within_2_percent_of_the_smallest(reference_kwh, gradient, step_s):
    _, kpis = inprocess_engine.run("work_cycle_40min", gradient_permille=gradient, step_s=step_s)
    assert kpis["energy_consumed_kwh"] == pytest.approx(reference_kwh[gradient], rel=0.02)


@pytest.mark.parametrize("step_s", LADDER_REFUSED)
def test_steps_beyond_the_converged_range_are_refused_in_both_engines(capsys, tmp_path, step_s):
    with pytest.raises(ValueError, match=r"step_s = .* is outside the allowed range \[0.001, 0.25\]"):
        inprocess_engine.run("work_cycle_40min", step_s=step_s)
    for engine_name in ("graph", "inprocess"):
        code, _, err = _raps(capsys, "run", "--engine", engine_name, "--step-s", str(step_s))
        _one_line_error(code, err, "--step-s")
