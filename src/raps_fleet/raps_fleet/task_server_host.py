"""Several vehicles' task servers in one process on one executor (the task-server side of a large fleet).

A task server alone is a process of its own: Python, rclpy, paho-mqtt and jsonschema and a DDS
participant, ~40-60 MiB each, which 100 vehicles cannot afford on a 4 GB budget. Here each vehicle's
:class:`raps_fleet.task_server_node.TaskServerNode` keeps its own name, namespace, parameters (its own
``--ros-args``), action server, subscriptions and VDA 5050 bridge; they share the interpreter, one DDS
participant and one :class:`raps_fleet.spinning.PoolExecutor`, whose pool has a thread per vehicle
(a running goal holds one for its whole task) and a few for the callbacks.

Command line (``python -m raps_fleet.task_server_host``; ``raps run --live --composed N`` starts N)::

    task_server_host --vehicle --ros-args -r __ns:=/v1 --params-file v1.yaml -p ... \\
                     --vehicle --ros-args -r __ns:=/v2 --params-file v2.yaml -p ...

A bad parameter of any vehicle stops the host with exit status 2 before it spins, naming the vehicle.
"""
from __future__ import annotations

import sys
from typing import Any, Sequence

VEHICLE_FLAG = "--vehicle"
EXIT_BAD_PARAMETER = 2
EXIT_USAGE = 64
# Pool threads beside one per vehicle: the observation, bridge and goal-response callbacks.
SPARE_THREADS = 4


def parse(argv: Sequence[str]) -> list[list[str]]:
    """The ROS arguments of each vehicle (``--vehicle`` before each); ValueError if there is none."""
    argv = list(argv)
    if not argv or argv[0] != VEHICLE_FLAG:
        raise ValueError(f"usage: task_server_host {VEHICLE_FLAG} --ros-args ... [{VEHICLE_FLAG} --ros-args ...]")
    groups: list[list[str]] = []
    for token in argv:
        if token == VEHICLE_FLAG:
            groups.append([])
        else:
            groups[-1].append(token)
    return [g if g[:1] == ["--ros-args"] else ["--ros-args", *g] for g in groups]


def main(argv: Sequence[str] | None = None) -> int:
    import rclpy

    from raps_fleet.spinning import PoolExecutor, shutdown_when_idle, spin_until_shutdown
    from raps_fleet.task_server_node import ParameterError, TaskServerNode
    try:
        groups = parse(sys.argv[1:] if argv is None else argv)
    except ValueError as err:
        print(f"task_server_host: {err}", file=sys.stderr)
        return EXIT_USAGE
    rclpy.init(args=["task_server_host"])
    nodes: list[Any] = []
    executor = None
    try:
        for args in groups:
            try:
                nodes.append(TaskServerNode(cli_args=args, use_global_arguments=False))
            except ParameterError as err:
                where = next((a for a in args if a.startswith("__ns:=")), "__ns:=/")[len("__ns:="):]
                rclpy.logging.get_logger("task_server_host").fatal(f"bad parameter of {where}/task_server: {err}")
                return EXIT_BAD_PARAMETER
        executor = PoolExecutor(num_threads=len(nodes) + SPARE_THREADS)
        for node in nodes:
            executor.add_node(node)
        rclpy.logging.get_logger("task_server_host").info(f"{len(nodes)} task server(s) on one executor")
        spin_until_shutdown(executor)
        return 0
    finally:
        try:
            if executor is not None:
                shutdown_when_idle(executor)
        finally:
            for node in nodes:
                node.destroy_node()
            rclpy.try_shutdown()


if __name__ == "__main__":
    raise SystemExit(main())
