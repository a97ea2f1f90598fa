"""The container's command line: each ``--node NAME`` with its own ROS arguments (raps_lockstep.container)."""
from __future__ import annotations

import pytest

from raps_lockstep.container import UsageError, namespace_of, node_class, parse


def test_each_node_takes_the_ros_arguments_up_to_the_next_node():
    own, groups = parse(["--ros-args", "--log-level", "warn",
                         "--node", "battery", "--ros-args", "-r", "__ns:=/v1", "-p", "sim.step_s:=0.1",
                         "--node", "braking_chopper", "--ros-args", "-r", "__ns:=/v2",
                         "--node", "vehicle_dynamics"])
    assert own == ["--ros-args", "--log-level", "warn"]
    assert groups == [("battery", ["--ros-args", "-r", "__ns:=/v1", "-p", "sim.step_s:=0.1"]),
                      ("braking_chopper", ["--ros-args", "-r", "__ns:=/v2"]),
                      ("vehicle_dynamics", [])]
    assert [namespace_of(args) for _, args in groups] == ["/v1", "/v2", "/"]


@pytest.mark.parametrize("argv, match", [
    ([], "no node given"),
    (["--node", "batery"], "'batery' is not a node: one of battery, braking_chopper"),
    (["--node", "battery", "--node"], "--node without a node name"),
])
def test_a_wrong_command_line_names_what_is_wrong(argv, match):
    with pytest.raises(UsageError, match=match):
        parse(argv)


def test_a_node_name_finds_its_lockstep_node_class():
    assert node_class("battery").__name__ == "BatteryNode"
    assert node_class("energy_supervisor").__name__ == "EnergySupervisorNode"
