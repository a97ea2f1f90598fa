"""A fuzz suite over configuration values, mission files, command-line values and bag
bytes. Every input runs correctly or is refused with a clear error (ValueError / exit status 2 before
anything runs, or a named failure), never a traceback, a hang or a silently wrong result.

Derandomized (root conftest) and bounded: few examples where each is a run, many where each is a
parse; no shrinking of the runs (CPU is scarce); the whole file takes ~20 s.
"""
from __future__ import annotations

import contextlib
import copy
import dataclasses
import io
import importlib.util
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import Phase as HypothesisPhase
from hypothesis import strategies as st

import ros_helpers
from raps_bag import bag_reader
from raps_bringup.cli import analyze_cmd
from raps_bringup.cli import main as cli
from raps_bringup.run import run_config
from raps_bringup.run import inprocess_engine
from raps_controller import mission_file
from raps_bringup.graph import param_file
from raps_bringup.run import run_checks
from raps_controller.mission import KIND_EQUIPMENT, KIND_TRACTION, KIND_WORK_STOP, Mission, Phase
from raps_core.parameters import MAX_MAGNITUDE, MIN_POSITIVE, NumberLoader, load_parameter_file
from raps_core.share import vehicle_config

ROOT = Path(__file__).resolve().parent.parent
PARSES = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
RUNS = settings(max_examples=80, deadline=None, phases=(HypothesisPhase.explicit, HypothesisPhase.generate),
                suppress_health_check=[HealthCheck.too_slow])
RAW = load_parameter_file(vehicle_config())
FIELDS = [(section, f) for section, cls in run_config.SECTIONS.items() for f in dataclasses.fields(cls) if f.init]
TINY = Mission("fuzz", (Phase(KIND_TRACTION, "run", speed_mps=2.0, distance_m=10.0),
                        Phase(KIND_EQUIPMENT, "lift", duration_s=3.0),
                        Phase(KIND_WORK_STOP, "work", duration_s=2.0)))

any_value = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30), st.booleans(),
    st.none(), st.text(max_size=12), st.sampled_from(["1.0e300", "2e4", ".inf", "0x10", "010", "1_000"]),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2))


def _raw_copy() -> dict:
    return copy.deepcopy(RAW)


@PARSES
@given(st.sampled_from(FIELDS), any_value, st.sampled_from(["set", "delete", "extra"]))
def test_any_configuration_value_is_validated_or_refused(field, value, how):
    section, f = field
    raw = _raw_copy()
    if how == "set":
        raw[section][f.name] = value
    elif how == "delete":
        raw[section].pop(f.name, None)
    else:
        raw[section][f.name + "_typo"] = value
    try:
        cfg = run_config.config_from_mapping(raw, "fuzz.yaml")
    except ValueError as err:
        assert "fuzz.yaml" in str(err)
        return
    # Accepted: every number finite and bounded, and the nodes' file reads back to the same values.
    for obj in cfg.params.values():
        for g in dataclasses.fields(obj):
            v = getattr(obj, g.name)
            for x in (v if isinstance(v, tuple) else (v,)):
                if isinstance(x, float):
                    assert math.isfinite(x) and abs(x) <= MAX_MAGNITUDE
    back = yaml.load(param_file.parameter_text(cfg), Loader=NumberLoader)["/**"]["ros__parameters"]
    assert run_config.config_from_mapping(back, "back").params == cfg.params


def _log_uniform(draw, lo: float, hi: float) -> float:
    lo = max(lo, -MAX_MAGNITUDE)
    hi = min(hi, MAX_MAGNITUDE)
    choice = draw(st.sampled_from(["lo", "hi", "mid", "log"]))
    if choice == "lo":
        return lo if lo != 0.0 else MIN_POSITIVE
    if choice == "hi":
        return hi
    if choice == "mid" or lo <= 0.0:
        return draw(st.floats(lo, hi, allow_nan=False, allow_infinity=False, allow_subnormal=False))
    return 10.0 ** draw(st.floats(math.log10(max(lo, MIN_POSITIVE)), math.log10(hi)))


@st.composite
def valid_changes(draw):
    numeric = [(s, f) for s, f in FIELDS if "lo" in f.metadata and not f.metadata.get("choices")
               and isinstance(RAW[s].get(f.name), float)]
    picks = draw(st.lists(st.sampled_from(numeric), min_size=1, max_size=3, unique=True))
    return [(s, f.name, _log_uniform(draw, f.metadata["lo"], f.metadata["hi"])) for s, f in picks]


# Found by this fuzz: arithmetic errors that ended as a SimulationFailed after the start. Now the
# motoring limit without copper loss computes, and a start SOC or capacity whose rested voltage is
# below min_voltage_v (SOC 0 divided by zero in eq. 9) is refused by the parameter validation.
MODEL_EDGES = [[("drive", "motor_copper_loss_share", 0.0)], [("battery", "initial_soc", 0.0)],
               [("battery", "capacity_ah", 1e12)], [("battery", "initial_soc", 1e-300)],
               [("battery", "model", "rint"), ("battery", "initial_soc", 0.0)]]


def _run_case(changes) -> str:
    raw = _raw_copy()
    for section, name, value in changes:
        raw[section][name] = value
    try:
        cfg = run_config.config_from_mapping(raw, "fuzz.yaml")
        inprocess_engine.check_components(cfg, TINY)
    except ValueError:
        return "refused"
    try:
        series, kpis = inprocess_engine.run(TINY, step_s=0.25, config=cfg)
    except inprocess_engine.MissionIncomplete:
        return "incomplete"
    except inprocess_engine.SimulationFailed:
        return "failed, named"
    problem = run_checks.result_problem(kpis)
    if problem is None:
        # A result printed as good: the pack's SOC stayed physical and the time is the mission's.
        assert np.all((series["pack.soc"] >= -1e-9) & (series["pack.soc"] <= 1.0 + 1e-9))
        assert kpis["sim_time_s"] > 0.0
        if not kpis["mission_completed"]:
            # Ran to its end short of a target (e.g. a drive too weak to move): it says so.
            assert "mission incomplete" in kpis["mission_outcome"]
            return "incomplete"
    return "ok" if problem is None else "flagged"


@pytest.mark.parametrize("changes", MODEL_EDGES)
def test_known_model_edges_compute_or_are_refused_up_front(changes):
    assert _run_case(changes) in ("refused", "ok", "flagged", "incomplete")


@RUNS
@given(valid_changes())
def test_any_valid_configuration_runs_or_fails_by_name(changes):
    assert _run_case(changes) in ("refused", "incomplete", "failed, named", "ok", "flagged")


phase_value = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 10**12),
                        st.text(max_size=4), st.none(), st.booleans())


@st.composite
def phase_lists(draw, depth: int = 0):
    items = []
    for _ in range(draw(st.integers(0, 4))):
        if depth < 10 and draw(st.integers(0, 4)) == 0:
            items.append({"repeat": draw(st.one_of(st.integers(-2, 10**10), st.floats(), st.text(max_size=3))),
                          "phases": draw(phase_lists(depth + 1))})
        else:
            kind = draw(st.sampled_from([KIND_TRACTION, KIND_EQUIPMENT, KIND_WORK_STOP, "fly", None]))
            fields = draw(st.dictionaries(st.sampled_from(["speed_mps", "distance_m", "duration_s",
                                                           "equipment_power_w", "to_chainage_m", "x"]),
                                          phase_value, max_size=3))
            items.append({"kind": kind, **fields})
    return items


@PARSES
@given(phase_lists(), st.one_of(st.floats(-200, 200), st.text(max_size=3)))
def test_any_mission_file_is_bounded_or_refused(tmp_path_factory, phases, gradient):
    path = tmp_path_factory.mktemp("missions") / "m.yaml"
    path.write_text(yaml.safe_dump({"mission": {"name": "fuzz", "phases": phases, "gradient_permille": gradient}}))
    try:
        mission = mission_file.resolve(str(path)).mission
    except ValueError:
        return
    assert 0 < len(mission.phases) <= mission_file.MAX_PHASES
    limit = inprocess_engine.default_max_steps(mission, 0.1)
    assert limit * 0.1 <= 4.0 * mission_file.MAX_MISSION_S + 600.0 * len(mission.phases) + 60.0


cli_text = st.one_of(st.sampled_from(["0", "-1", "1e300", "1e-9", "nan", "inf", "abc", "", "0.5", "auto",
                                      "999", "a/b", "1bad", "//", "fleet"]),
                     st.text(alphabet="0123456789.e-+/abc_", max_size=8))


@PARSES
@given(st.sampled_from(["--step-s", "--gradient-permille", "--vehicles", "--namespace", "--domain-id",
                        "--mission", "--cpus"]), cli_text)
def test_any_command_line_value_is_accepted_or_one_line(option, text):
    """In this process, on the graph engine: an accepted value would start nodes, so the run stops
    at its plan (refusals come before anything starts)."""
    from raps_bringup.cli import run_cmd
    from raps_bringup.graph import orchestrator
    parser = cli.build_parser()
    stderr = io.StringIO()
    try:
        with contextlib.redirect_stderr(stderr):
            args = parser.parse_args(["run", f"{option}={text}"])
    except SystemExit as exit_:
        assert exit_.code == 2
        lines = stderr.getvalue().strip().splitlines()
        assert len(lines) == 1 and "error:" in lines[0], lines
        return
    try:
        orchestrator.plan_from_args(run_cmd.options_from(args))
    except ValueError as err:
        assert "\n" not in str(err)


def _cli_subprocess(argv):
    return ros_helpers.run([sys.executable, "-m", "raps_bringup.cli", *argv], 120.0,
                           env=ros_helpers.built_environment())


@pytest.mark.parametrize("argv, codes", [
    (["run", "--engine", "inprocess", "--step-s", "0.25", "--mission", "{mission}", "--json"], (0,)),
    (["run", "--engine", "inprocess", "--step-s", "7", "--mission", "{mission}"], (2,)),
    (["run", "--engine", "inprocess", "--gradient-permille", "1e308", "--mission", "{mission}"], (2,)),
    (["run", "--engine", "inprocess", "--config", "/dev/zero"], (2,)),
])
def test_a_few_command_lines_through_the_installed_cli(tmp_path, argv, codes):
    mission = tmp_path / "m.yaml"
    mission.write_text(yaml.safe_dump({"mission": {"name": "m", "phases": [
        {"kind": "traction", "speed_mps": 2.0, "distance_m": 10.0}, {"kind": "work_stop", "duration_s": 2.0}]}}))
    completed = _cli_subprocess([a.replace("{mission}", str(mission)) for a in argv])
    assert completed.returncode in codes, completed.stderr
    assert "Traceback" not in completed.stderr
    if completed.returncode == 2:
        assert len(completed.stderr.strip().splitlines()) == 1
    else:
        assert json.loads(completed.stdout.strip().splitlines()[-1])["mission_completed"] is True


def _bag_writer():
    spec = importlib.util.spec_from_file_location("raps_bag_test_fixtures",
                                                  ROOT / "src" / "raps_bag" / "test" / "conftest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.write_raps_bag


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    bag = tmp_path_factory.mktemp("fuzz_bag") / "bag"
    _bag_writer()(bag, n_steps=12)
    return bag


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), min_size=1, max_size=6),
       st.one_of(st.none(), st.integers(0, 10**6)), st.sampled_from(["mcap", "metadata"]))
def test_any_bag_bytes_are_read_or_named(small_bag, tmp_path_factory, edits, cut, target):
    copy_dir = tmp_path_factory.mktemp("mutant") / "bag"
    shutil.copytree(small_bag, copy_dir)
    path = next(copy_dir.glob("*.mcap")) if target == "mcap" else copy_dir / "metadata.yaml"
    data = bytearray(path.read_bytes())
    for offset, byte in edits:
        data[offset % len(data)] = byte
    if cut is not None:
        data = data[:cut % (len(data) + 1)]
    path.write_bytes(bytes(data))
    try:
        series, _ = bag_reader.read_series(copy_dir)
        assert len(series["time_s"]) >= 1
    except bag_reader.BagReadError:
        pass
    parser = cli.build_parser()
    args = parser.parse_args(["analyze", str(copy_dir), "--json"])
    try:
        code = analyze_cmd.main(args)
    except analyze_cmd.CommandError:
        code = 2
    assert code in (0, 1, 2, 3)
