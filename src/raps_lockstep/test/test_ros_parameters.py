"""A node's YAML sections as read-only ROS parameters, through the public rclpy API (ros_parameters)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pytest
import rclpy
from rclpy.parameter import Parameter

from raps_core.parameters import BACKWARD_STEP_S_RANGE, param, validate
from raps_lockstep.ros_parameters import NodeParameters, ParameterError


@dataclass(frozen=True)
class ToyParams:
    mass_kg: float = param(1000.0, lo=0.0, lo_open=True, doc="toy mass [kg]")
    gears: tuple = param([1.0, 2.0], lo=0.0, doc="toy ratios [-]")
    mode: str = param("a", choices=("a", "b"), doc="toy mode")

    def __post_init__(self) -> None:
        validate(self, "toy.")


@pytest.fixture
def make_node():
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes = []

    def make(**overrides):
        node = rclpy.create_node(
            "toy", context=context, start_parameter_services=False,
            automatically_declare_parameters_from_overrides=True,
            parameter_overrides=[Parameter(name, value=value) for name, value in overrides.items()])
        nodes.append(node)
        return node, NodeParameters(node)

    yield make
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown(context=context)


def test_given_values_build_the_dataclass_and_the_parameters_turn_read_only(make_node):
    node, parameters = make_node(**{"toy.mass_kg": 2.5, "other.x": 1, "sim.step_s": 0.2})
    toy = parameters.section("toy", ToyParams)
    assert toy == ToyParams(mass_kg=2.5)
    assert parameters.step_s() == 0.2
    mass = node.describe_parameter("toy.mass_kg")
    assert mass.read_only and mass.description == "toy mass [kg]"
    assert mass.additional_constraints == "allowed range (0, inf]"
    assert mass.floating_point_range[0].from_value == 0.0
    assert math.isinf(mass.floating_point_range[0].to_value)
    # A default is shown as the value in use; a parameter of a section the node does not read is
    # not declared on it.
    assert list(node.get_parameter("toy.gears").value) == [1.0, 2.0]
    assert node.describe_parameter("toy.mode").additional_constraints == "one of {a, b}"
    assert not node.has_parameter("other.x")
    assert not node.set_parameters([Parameter("toy.mass_kg", value=3.0)])[0].successful


@pytest.mark.parametrize("overrides, message", [
    ({"toy.mass_kgg": 1.0}, "unknown parameter(s) toy.mass_kgg; known under 'toy.': gears, mass_kg, mode"),
    ({"toy.mass_kg": -1.0}, "toy.mass_kg = -1.0 is outside the allowed range (0, inf] (toy mass [kg])"),
    ({"toy.mode": "c"}, "toy.mode = 'c' is not one of {a, b}"),
])
def test_a_wrong_section_parameter_names_itself(make_node, overrides, message):
    _, parameters = make_node(**overrides)
    with pytest.raises(ParameterError) as err:
        parameters.section("toy", ToyParams)
    assert str(err.value) == message


@pytest.mark.parametrize("value, message", [
    (0.0, "sim.step_s = 0.0 is outside the allowed range [0.001, 0.25] (simulation step [s])"),
    (True, "sim.step_s = True is outside the allowed range [0.001, 0.25]"),
    (1.0, "sim.step_s = 1.0 is outside the allowed range [0.001, 0.25]"),      # the loop is unstable
    (60.0, "sim.step_s = 60.0 is outside the allowed range [0.001, 0.25]"),
])
def test_the_step_must_be_in_range(make_node, value, message):
    _, parameters = make_node(**{"sim.step_s": value})
    with pytest.raises(ParameterError) as err:
        parameters.step_s()
    assert str(err.value).startswith(message)


def test_a_backward_looking_node_takes_its_drive_cycle_s_1_s(make_node):
    _, parameters = make_node(**{"sim.step_s": 1.0})
    assert parameters.step_s(BACKWARD_STEP_S_RANGE) == 1.0


def test_a_flag_is_a_bool_and_defaults_to_false(make_node):
    node, parameters = make_node(**{"sim.best_effort": True, "sim.batched_inputs": 1})
    assert parameters.flag("sim.best_effort", "d") is True
    assert node.describe_parameter("sim.best_effort").read_only
    assert parameters.flag("sim.other", "d") is False
    with pytest.raises(ParameterError, match="sim.batched_inputs = 1 is not allowed: one of true, false"):
        parameters.flag("sim.batched_inputs", "d")


def test_no_private_rclpy_attribute_is_read():
    source = (Path(__file__).resolve().parents[1] / "raps_lockstep").glob("*.py")
    assert not [p.name for p in source if "_parameter_overrides" in p.read_text()]
