"""The whole configuration validated up front, read by one parser, handed to the nodes in a form rcl
reads the same way (no ROS needed); the mission: raps_controller/test/test_mission_file.py."""
from __future__ import annotations

import math
import re

import pytest
import yaml

from raps_bringup.run import run_config
from raps_bringup.graph import param_file
from raps_core.parameters import (MAX_MAGNITUDE, NumberLoader, check_step_s, load_parameter_file,
                                  read_yaml)
from raps_core.share import vehicle_config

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
