"""Several lockstep nodes in one process on one executor, the way a ROS 2 component container runs them.

A process per node costs 50–80 MB of resident memory (Python, rclpy, a DDS participant each); in a
container the nodes of one or several vehicles share one interpreter, one DDS participant and one
EventsExecutor. Each node keeps its own name, namespace and parameters (its own ``--ros-args``, as
``ros2 run`` would get them), and computes exactly what it computes alone: a step's outputs depend
on its stamped inputs only, not on the executor or on what runs beside it.

Command line (console script ``raps_container``, installed to ``lib/raps_lockstep``)::

    raps_container [--ros-args GLOBAL...] \\
        --node energy_supervisor --ros-args -r __ns:=/v1 --params-file run.yaml -p sim.step_s:=0.1 \\
        --node battery --ros-args -r __ns:=/v1 --params-file run.yaml ...

Each ``--node NAME`` (a node of ``raps_core.graph.NODE``) takes the ROS arguments up to the next
``--node`` as its own; ``--ros-args`` before the first ``--node`` apply to the process (logging, say).
A bad parameter of any node stops the container with exit status 2 before it spins, naming the node.
"""
from __future__ import annotations

import functools
import importlib
import inspect
import sys
from typing import Any, Callable, Sequence

from raps_core import graph

NODE_FLAG = "--node"
EXIT_BAD_PARAMETER = 2
EXIT_USAGE = 64   # sysexits EX_USAGE
PROFILE_ENV = "RAPS_CPROFILE_DIR"


class UsageError(ValueError):
    """The command line names no node, or a node that is not one of raps_core.graph.NODE."""


def parse(argv: Sequence[str]) -> tuple[list[str], list[tuple[str, list[str]]]]:
    """(the process's own arguments, [(node name, its ROS arguments)]) of a container command line."""
    argv = list(argv)
    if NODE_FLAG not in argv:
        raise UsageError(f"no node given: {NODE_FLAG} NAME [--ros-args ...] for each node, NAME one "
                         f"of {', '.join(sorted(graph.NODE))}")
    first = argv.index(NODE_FLAG)
    own, rest = argv[:first], argv[first:]
    groups: list[tuple[str, list[str]]] = []
    for token in rest:
        if token == NODE_FLAG:
            groups.append(("", []))
        elif not groups[-1][0]:
            if token not in graph.NODE:
                raise UsageError(f"{NODE_FLAG} {token!r} is not a node: one of "
                                 f"{', '.join(sorted(graph.NODE))}")
            groups[-1] = (token, [])
        else:
            groups[-1][1].append(token)
    if any(not name for name, _ in groups):
        raise UsageError(f"{NODE_FLAG} without a node name")
    return own, groups


def node_class(name: str) -> type:
    """The LockstepNode subclass of node ``name``: the one its module (``graph.NODE[name].module``) defines."""
    from raps_lockstep.node import LockstepNode
    module = importlib.import_module(graph.NODE[name].module)
    found = [cls for cls in vars(module).values()
             if inspect.isclass(cls) and issubclass(cls, LockstepNode) and cls.__module__ == module.__name__]
    if len(found) != 1:
        raise UsageError(f"module {module.__name__} defines {len(found)} lockstep nodes, not one")
    return found[0]


def namespace_of(ros_args: Sequence[str]) -> str:
    """The namespace a node's ROS arguments give it (``-r __ns:=/v1``), "/" if none."""
    namespace = "/"
    for token in ros_args:
        if token.startswith("__ns:="):
            namespace = "/" + token[len("__ns:="):].strip("/")
    return namespace


def node_factories(groups: Sequence[tuple[str, list[str]]]) -> list[tuple[str, Callable[[], Any]]]:
    """(label "<namespace>/<name>", factory) per node: each node made with its own arguments only
    (``use_global_arguments=False``: the process's arguments are not the nodes')."""
    factories: list[tuple[str, Callable[[], Any]]] = []
    for name, args in groups:
        cli_args = args if not args or args[0] == "--ros-args" else ["--ros-args", *args]
        label = f"{namespace_of(cli_args).rstrip('/')}/{name}"
        factories.append((label, functools.partial(node_class(name), cli_args=cli_args,
                                                   use_global_arguments=False)))
    return factories


def profiled(function: Callable[..., int], *args: Any) -> int:
    """``function(*args)``, under cProfile when ``PROFILE_ENV`` names a folder: the statistics go to
    ``<folder>/raps_container_<pid>.prof`` (where a container's CPU goes: ``python -m pstats FILE``).
    The clock is the spinning thread's CPU time: a wait (the executor idle, a blocked write) costs nothing."""
    import os
    import time
    folder = os.environ.get(PROFILE_ENV, "")
    if not folder:
        return function(*args)
    import cProfile
    profile = cProfile.Profile(time.thread_time)
    try:
        return profile.runcall(function, *args)
    finally:
        profile.dump_stats(os.path.join(folder, f"raps_container_{os.getpid()}.prof"))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the nodes of the command line in this process until SIGINT/SIGTERM (or the parent's death)."""
    import rclpy

    from raps_lockstep.node import ParameterError
    from raps_lockstep.node_main import spin
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        own, groups = parse(argv)
        factories = node_factories(groups)
    except UsageError as err:
        print(f"raps_container: {err}", file=sys.stderr)
        return EXIT_USAGE
    rclpy.init(args=["raps_container", *own])
    nodes: list[Any] = []
    try:
        for label, make in factories:
            try:
                nodes.append(make())
            except ParameterError as err:
                rclpy.logging.get_logger("raps_container").fatal(f"bad parameter of {label}: {err}")
                return EXIT_BAD_PARAMETER
        names = [node.get_fully_qualified_name() for node in nodes]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            rclpy.logging.get_logger("raps_container").fatal(f"node(s) {', '.join(twice)} given twice")
            return EXIT_USAGE
        rclpy.logging.get_logger("raps_container").info(
            f"{len(nodes)} node(s) on one executor: {', '.join(names)}")
        return profiled(spin, *nodes)
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    raise SystemExit(main())
