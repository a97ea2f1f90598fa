"""raps_fleet.task_server_host: several vehicles' task servers in one process (its command line; the
process itself runs in ``raps bench --only fleet --fleet-layout live_grouped``)."""
from __future__ import annotations

import pytest

from raps_fleet import task_server_host


def test_each_vehicle_takes_the_arguments_up_to_the_next():
    argv = ["--vehicle", "--ros-args", "-r", "__ns:=/v1", "--vehicle", "-r", "__ns:=/v2", "-p", "a:=1"]
    assert task_server_host.parse(argv) == [["--ros-args", "-r", "__ns:=/v1"],
                                            ["--ros-args", "-r", "__ns:=/v2", "-p", "a:=1"]]
    for bad in ([], ["--ros-args", "-r", "__ns:=/v1"]):
        with pytest.raises(ValueError, match="usage"):
            task_server_host.parse(bad)
    assert task_server_host.main([]) == task_server_host.EXIT_USAGE
