"""The whole configuration and the mission validated up front, read by one
parser, handed to the nodes in a form rcl reads the same way (no ROS needed)."""
from __future__ import annotations

import math
import re

import pytest
import yaml

from raps_bringup.run import run_config
from raps_bringup.run import mission_check
from raps_bringup.graph import param_file
from raps_core.parameters import (MAX_MAGNITUDE, NumberLoader, check_step_s, load_parameter_file,
                                  read_yaml)
from raps_core.share import vehicle_config

SHORT = """mission:
  name: short
  phases:
    - {kind: traction, name: run, speed_mps: 2.5, distance_m: 30.0}
    - {kind: work_stop, name: work, duration_s: 10.0}
"""


def _raw() -> dict:
    return load_parameter_file(vehicle_config())


def _write(tmp_path, raw, name="cfg.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": raw}}))
    return path


def test_the_shipped_configuration_validates_whole():
    cfg = run_config.load_config()
    assert set(cfg.params) == set(run_config.SECTIONS) and cfg.step_s == 0.1


@pytest.mark.parametrize("change, message", [
    (lambda raw: raw.pop("battery"), "section 'battery' is missing"),
    (lambda raw: raw.update(vehicle=5), "section 'vehicle' must be a mapping of parameters, got 5"),
    (lambda raw: raw.update(batery={"capacity_ah": 1.0}), "unknown section(s) batery"),
    (lambda raw: raw["sim"].update(step="0.1"), "unknown parameter(s) sim.step"),
    (lambda raw: raw["vehicle"].update(mass_kg=math.inf), "vehicle.mass_kg = inf is outside the allowed "
                                                          "range (0, inf] (finite values only)"),
    (lambda raw: raw["vehicle"].update(mass_kg=1e300), "vehicle.mass_kg = 1e+300 is outside the allowed "
                                                       "range (0, inf] (magnitudes up to 1e+12 only)"),
    (lambda raw: raw["battery"].update(capacity_ah=1e-300), "battery.capacity_ah = 1e-300 is outside"),
    (lambda raw: raw["vehicle"].update(mass_kg="heavy"), "vehicle.mass_kg = 'heavy' is outside the "
                                                         "allowed range (0, inf] (a str, not a number)"),
    (lambda raw: raw["vehicle"].update(rollback_protection=1), "vehicle.rollback_protection = 1 must be "
                                                               "true or false"),
    (lambda raw: raw["sim"].update(step_s=1.0), "sim.step_s = 1.0 is outside the allowed range [0.001, 0.25]"),
    (lambda raw: raw["sim"].pop("step_s"), "sim.step_s is missing"),
])
def test_every_section_and_value_is_checked_before_anything_runs(tmp_path, change, message):
    raw = _raw()
    change(raw)
    path = _write(tmp_path, raw)
    with pytest.raises(ValueError) as info:
        run_config.load_config(path)
    assert str(path) in str(info.value) and message in str(info.value)


def test_numbers_with_an_exponent_are_numbers_to_the_one_parser():
    """PyYAML's YAML 1.1 reads 1.0e300 and 2e4 as text, rcl as numbers: read here as numbers."""
    assert yaml.safe_load("a: 1.0e300")["a"] == "1.0e300"
    assert yaml.load("a: 1.0e300\nb: 2e4\nc: '2e4'\nd: 1e\n", Loader=NumberLoader) == {
        "a": 1e300, "b": 20000.0, "c": "2e4", "d": "1e"}


def test_a_file_that_is_not_a_regular_file_or_too_big_is_refused(tmp_path):
    import os
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    for path, why in ((fifo, "not a regular file"), ("/dev/zero", "not a regular file"),
                      (tmp_path, "a directory"), (tmp_path / "absent.yaml", "No such file")):
        with pytest.raises(ValueError, match=why):
            read_yaml(path, "parameter file")
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match="not UTF-8 text"):
        run_config.load_config(binary)
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: " + "[" * 5000 + "]" * 5000)
    with pytest.raises(ValueError, match="nested too deeply|cannot read"):
        read_yaml(deep)


def test_the_nodes_get_every_value_in_a_form_rcl_types_as_its_field(tmp_path):
    cfg = run_config.load_config()
    text = param_file.parameter_text(cfg, {"mission": {"name": "m.yaml", "gradient_permille": 0.0}})
    # Read back (as a node's parser would, by value type): every value equal, floats as floats.
    back = yaml.load(text, Loader=NumberLoader)["/**"]["ros__parameters"]
    for section, obj in cfg.params.items():
        for name, value in back[section].items():
            expected = getattr(obj, name)
            expected = list(expected) if isinstance(expected, tuple) else expected
            assert value == expected and type(value) is type(expected) or (
                isinstance(expected, list) and all(isinstance(v, float) for v in value)), (section, name)
    assert back["sim"] == {"step_s": 0.1} and back["mission"]["name"] == "m.yaml"
    # The tools' sections travel too (the report reads duty_day from the nodes' file).
    assert set(cfg.extra) == {"duty_day"} and back["duty_day"]["duty_hours"] == cfg.extra["duty_day"].duty_hours
    # Float fields are written with a point or an exponent, so rcl never types them as integers.
    mass = re.search(r"^\s+mass_kg: (\S+)$", text, re.MULTILINE).group(1)
    assert mass == repr(cfg.params["vehicle"].mass_kg) and ("." in mass or "e" in mass)
    assert run_config.load_config(param_file.write(cfg, tmp_path)).params == cfg.params


def test_the_step_range_is_enforced_with_its_reason():
    for good in (0.001, 0.05, 0.1, 0.25):
        assert check_step_s(good) == good
    for bad in (0.0, 1e-10, 1e-9, 0.26, 0.5, 1.0, 60.0, 1e300, math.nan, math.inf, True, "0.1"):
        with pytest.raises(ValueError, match=r"sim\.step_s = .* is outside the allowed range \[0.001, 0.25\]"):
            check_step_s(bad)
    assert MAX_MAGNITUDE == 1e12


def _mission(tmp_path, text, name="m.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("phases, message", [
    ("[{repeat: 1000000000, phases: [{kind: work_stop, duration_s: 1.0}]}]", "expand to more than 100000 phases"),
    ("[{repeat: 100, phases: [{repeat: 100, phases: [{repeat: 100, phases: "
     "[{kind: work_stop, duration_s: 1.0}]}]}]}]", "expand to more than 100000 phases"),
    ("[" + "{repeat: 2, phases: [" * 12 + "{kind: work_stop, duration_s: 1.0}" + "]}" * 12 + "]",
     "repeat blocks nest more than 8 deep"),
    ("[{kind: work_stop, name: w, duration_s: .inf}]", "duration_s = inf must be finite"),
    ("[{kind: traction, name: t, speed_mps: 2.0, distance_m: .inf}]", "distance_m = inf must be finite"),
    ("[{kind: work_stop, name: w, duration_s: 1.0e300}]", "lasts more than 2.6784e+06 s"),
])
def test_missions_are_bounded_before_they_are_built(tmp_path, phases, message):
    path = _mission(tmp_path, f"mission:\n  name: m\n  phases: {phases}\n")
    with pytest.raises(ValueError, match=re.escape(message)):
        mission_check.resolve(path)


def test_an_alias_bomb_is_counted_not_expanded(tmp_path):
    """YAML aliases double the phases at every level: 2**40 phases in a few hundred bytes."""
    text = "x0: &l0 [{kind: work_stop, duration_s: 1.0}, {kind: work_stop, duration_s: 1.0}]\n"
    for i in range(1, 8):
        text += f"x{i}: &l{i} [{{repeat: 1000, phases: *l{i - 1}}}, {{repeat: 1000, phases: *l{i - 1}}}]\n"
    text += "mission:\n  name: bomb\n  phases: *l7\n"
    with pytest.raises(ValueError, match="expand to more than 100000 phases"):
        mission_check.resolve(_mission(tmp_path, text))


def test_a_builtin_name_is_never_shadowed_by_a_file_in_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "work_cycle_40min").write_text(SHORT)
    resolved = mission_check.resolve("work_cycle_40min")
    assert resolved.mission.name == "work_cycle_40min" and "./work_cycle_40min" in resolved.note
    assert mission_check.resolve("./work_cycle_40min").mission.name == "short"
    with pytest.raises(ValueError, match="unknown mission 'nope'"):
        mission_check.resolve("nope")


def test_the_node_gets_the_mission_as_validated(tmp_path):
    path = _mission(tmp_path, SHORT.replace("10.0", "1e1"))
    resolved = mission_check.resolve(path)
    text = mission_check.normalized_mission_text(resolved)
    # safe_load, the node's own parser, reads it as the validated mission.
    assert yaml.safe_load(text)["mission"]["phases"][1]["duration_s"] == 10.0
