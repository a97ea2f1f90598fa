"""How a RAPS node process runs: ROS up, the node built, spun until SIGINT/SIGTERM (or the parent's
death), torn down, and its exit status. Every node module's console script is ``main = main_of(TheNode)``
(the fleet's nodes pass their own ``spin_node``: another executor, or until a future completes)."""
from __future__ import annotations

import os
import sys
from typing import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.task import Future

from raps_lockstep import usage, vehicle_defaults
from raps_lockstep.ros_parameters import ParameterError

EXIT_BAD_PARAMETER = 2
SPIN_TIMEOUT_S = 0.25


def spin(*nodes: Node, stop_with_parent: bool = True) -> int:
    """Spin ``nodes`` on one EventsExecutor until shutdown (SIGINT/SIGTERM) or the parent's death.

    Always with a timeout: in this rclpy build ``EventsExecutor.spin()`` (and
    ``spin_until_future_complete`` without timeout) busy-waits at 100 % CPU and never returns on
    SIGINT or SIGTERM; with a timeout it sleeps and rclpy's signal handler ends it. The loop also
    ends an orphan whose parent (the orchestrator) died without stopping it: a node started from a
    shell stops when that shell exits (``stop_with_parent=False`` keeps it).
    """
    from rclpy.experimental import EventsExecutor
    parent = os.getppid()
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    status = 0
    # Never completed: each call handles every event for SPIN_TIMEOUT_S, then returns so the loop
    # can look at the parent (cheaper than one spin_once round trip per event).
    forever = Future()
    try:
        while rclpy.ok():
            executor.spin_until_future_complete(forever, timeout_sec=SPIN_TIMEOUT_S)
            if stop_with_parent and os.getppid() != parent:
                nodes[0].get_logger().error("parent process died: stopping")
                status = 1
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
    return status


def run(node_factory: Callable[[], Node], args: Sequence[str] | None = None, *,
        spin_node: Callable[[Node], int] = spin, lockstep: bool = True) -> int:
    """Run one node until SIGINT/SIGTERM: ROS up, the node built, ``spin_node(node)`` (its exit status),
    the node destroyed, ROS down. A bad parameter is one fatal line and exit status 2, before spinning.
    ``lockstep``: a lockstep node, which answers ``--help`` and names the vehicle parameter files."""
    argv = sys.argv if args is None else list(args)
    if lockstep and usage.wants_help(argv):
        print(usage.usage_text(node_factory, argv))
        return 0
    rclpy.init(args=argv)
    try:
        node = node_factory()
    except ParameterError as err:
        hint = f"; {vehicle_defaults.parameter_file_hint()}" if lockstep else ""
        rclpy.logging.get_logger(err.logger or "raps").fatal(f"bad parameter: {err}{hint}")
        rclpy.try_shutdown()
        return EXIT_BAD_PARAMETER
    try:
        return spin_node(node)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def main_of(node_factory: Callable[[], Node], *, spin_node: Callable[[Node], int] = spin,
            lockstep: bool = True) -> Callable[..., int]:
    """The console-script ``main`` of a node module (``main = main_of(TheNode)``): :func:`run`."""
    def main(args: Sequence[str] | None = None) -> int:
        return run(node_factory, args, spin_node=spin_node, lockstep=lockstep)
    main.__doc__ = f"Run {getattr(node_factory, '__name__', 'the node')} until SIGINT/SIGTERM (exit status)."
    return main


def spin_until_shutdown(node: Node) -> int:
    """rclpy's default executor until SIGINT/SIGTERM: a node that is not stepped (the fleet's)."""
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    return 0
