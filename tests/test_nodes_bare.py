"""Every node executable runs bare, as ``ros2 run <package> <executable>`` starts it.

With no argument at all each of the 10 lockstep node executables starts with its vehicle's parameters
(raps_lockstep.vehicle_defaults), logs under its own name, and waits for a clock; driven by an ordinary
reliable ``/clock`` publisher, subscriptions with rclpy's default QoS (reliable, volatile, depth 10)
hear its outputs and its status, and neither side warns of an incompatible QoS. ``--help`` prints the
usage and exits 0; a bad parameter names itself, its range and how to give a vehicle's parameters.
"""
from __future__ import annotations

import contextlib
import re
import threading
import time

import pytest

import ros_helpers

# (package, executable, node name, an output topic only it publishes in the root namespace)
EXECUTABLES = (
    ("raps_controller", "energy_supervisor_node", "energy_supervisor", "drive/command"),
    ("raps_plant", "traction_drive_node", "traction_drive", None),   # drive/state: the powertrain's too
    ("raps_plant", "vehicle_dynamics_node", "vehicle_dynamics", "odom"),
    ("raps_bms", "battery_node", "battery", "battery/state"),
    ("raps_plant", "braking_chopper_node", "braking_chopper", "chopper/state"),
    ("raps_service", "cycle_vehicle_node", "cycle_vehicle", "wheel/demand"),
    ("raps_service", "powertrain_node", "powertrain", "powertrain/state"),
    ("raps_service", "service_supervisor_node", "service_supervisor", "raps/command"),
    # live mode of the service vehicles (raps_core.graph.SERVICE_LIVE)
    ("raps_service", "live_vehicle_node", "live_vehicle", "wheel/next"),
    ("raps_service", "live_supervisor_node", "live_supervisor", None),   # raps/command: the day's too
)
UP_S = 5.0
DEADLINE_S = 90.0   # start-up of 10 interpreters on a loaded machine; each wait ends at its event


def _command(package: str, executable: str, *args: str) -> list[str]:
    return [str(ros_helpers.installed_executable(package, executable)), *args]


def test_the_setup_entry_points_are_the_lockstep_nodes():
    from raps_core import graph
    assert sorted((n.package, n.executable, n.name) for n in graph.NODE.values()) == \
        sorted(e[:3] for e in EXECUTABLES)


def _message_class(type_name: str) -> type:
    import importlib
    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _collect(stream, lines: list[str]) -> None:
    for line in stream:
        lines.append(line)


def test_every_node_runs_bare_waits_for_a_clock_and_a_default_subscriber_hears_it():
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from raps_core import graph

    env = ros_helpers.built_environment()
    topic_types = {t.name: t.msg_type for g in (*graph.GRAPHS.values(), *graph.LIVE_GRAPHS.values())
                   for t in g.topics}
    with contextlib.ExitStack() as stack:
        processes = [stack.enter_context(ros_helpers.started(_command(package, exe), env=env))
                     for package, exe, *_ in EXECUTABLES]
        started_at = time.monotonic()
        logs: list[list[str]] = [[] for _ in processes]
        for process, log in zip(processes, logs):
            threading.Thread(target=_collect, args=(process.stderr, log), daemon=True).start()
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=int(env["ROS_DOMAIN_ID"]))
        node = Node("ros_user", context=context)
        try:
            heard: dict[str, int] = {}
            statuses: set[str] = set()
            for *_, topic in EXECUTABLES:
                if topic is not None:
                    node.create_subscription(_message_class(topic_types[topic]), topic,
                                             lambda m, t=topic: heard.__setitem__(t, heard.get(t, 0) + 1), 10)
            node.create_subscription(DiagnosticArray, "/diagnostics",
                                     lambda m: statuses.update(s.name for s in m.status), 10)
            clock = node.create_publisher(Clock, "/clock", 10)   # an ordinary publisher: reliable, volatile
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)

            def spin_until(done, what: str) -> None:
                deadline = time.monotonic() + DEADLINE_S
                while not done():
                    for (_, exe, *_), process, log in zip(EXECUTABLES, processes, logs):
                        assert process.poll() is None, f"{exe} exited: {''.join(log)}"
                    assert time.monotonic() < deadline, f"no {what} within {DEADLINE_S} s: {logs}"
                    executor.spin_once(timeout_sec=0.05)

            # Up after 5 s and saying under its own name that it waits for a clock.
            spin_until(lambda: time.monotonic() - started_at > UP_S and all(
                any(f"[{name}]: waiting for /clock: no clock received yet" in line for line in log)
                for (_, _, name, _), log in zip(EXECUTABLES, logs)), "waiting lines")
            spin_until(lambda: clock.get_subscription_count() >= len(EXECUTABLES), "clock match")
            tick = Clock()   # t = 0: every node takes step 0 (its initial output, no input needed)
            wanted = {topic for *_, topic in EXECUTABLES if topic is not None}
            names = {f"/{name}" for _, _, name, _ in EXECUTABLES}

            def ticked() -> bool:
                clock.publish(tick)   # a repeat of t = 0 steps nothing again
                return wanted <= set(heard) and names <= statuses
            spin_until(ticked, "outputs and statuses")
        finally:
            node.destroy_node()   # its /clock must not outlive the test on the session's domain
            rclpy.try_shutdown(context=context)
    for (_, exe, name, _), log in zip(EXECUTABLES, logs):
        text = "".join(log)
        assert "incompatible" not in text.lower(), f"{exe}: {text}"
        assert "[raps]" not in text
        assert f"[{name}]: stepping on /clock (any publisher: subscribed best-effort volatile" in text


@pytest.mark.parametrize("package, executable, name", [e[:3] for e in EXECUTABLES[3:6]])
def test_help_prints_the_usage_and_exits_0(package, executable, name):
    done = ros_helpers.run(_command(package, executable, "--help"), timeout_s=60.0)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith(f"usage: {executable} ")
    assert "vehicle:=NAME" in done.stdout and "--params-file" in done.stdout


def test_a_bad_parameter_names_itself_its_range_and_the_parameter_files():
    done = ros_helpers.run(_command("raps_bms", "battery_node", "--ros-args", "-p", "battery.capacity_ah:=-3.0"),
                           timeout_s=60.0)
    assert done.returncode == 2
    line = next(line for line in done.stderr.splitlines() if "bad parameter" in line)
    assert re.search(r"\[FATAL\] \[[0-9.]+\] \[battery\]: bad parameter: battery.capacity_ah = -3.0 is "
                     r"outside the allowed range \(0, inf\]", line), line
    assert "--params-file" in line and "share/raps_bringup/config" in line and "vehicle:=" in line
    done = ros_helpers.run(_command("raps_plant", "traction_drive_node", "--ros-args", "-p", "vehicle:=tram"),
                           timeout_s=60.0)
    assert done.returncode == 2
    assert "[traction_drive]: bad parameter: vehicle = 'tram' is not allowed: one of apla100e" in done.stderr


def test_a_service_node_bare_takes_the_service_vans_derived_parameters():
    """The battery node given only ``vehicle`` builds the van's pack (derived from ``ees``), as raps run's
    parameter file gives it."""
    from raps_service import node_parameters
    from raps_service.service_config import load_config
    expected = node_parameters.sections(load_config("service_van"))["battery"]["capacity_ah"]
    code = ("import rclpy, sys; from raps_bms.battery_node import BatteryNode; rclpy.init(); "
            "n = BatteryNode(cli_args=['--ros-args', '-p', 'vehicle:=service_van']); "
            "print(n.params['battery'].capacity_ah, n.dt_s)")
    done = ros_helpers.run(ros_helpers.python_command(code), timeout_s=60.0)
    assert done.returncode == 0, done.stderr
    capacity, step = done.stdout.split()
    assert float(capacity) == expected and float(step) == load_config("service_van").step_s
