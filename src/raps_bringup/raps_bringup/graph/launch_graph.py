"""The node graph of ``raps run`` as a ROS 2 launch description (``raps_bringup/launch/*.launch.py``).

A launch file builds its processes here, from the graph description the orchestrator starts: the same
GraphConfig (``orchestrator.config_from_args``, ``service_run.graph_config``, ``live.config_for`` for a
fleet file) and the same node processes (``graph_processes.node_processes``): the same executables,
namespaces, parameter files and ``-p`` values. What ``raps run`` itself does instead of a node — publish
``/clock`` and record through the nodes' recording taps — a launched graph leaves to the ROS stack around
it, so the launch configuration differs from a flat-out ``raps run`` in exactly these parameters:

- ``sim.best_effort`` and ``sim.batched_inputs`` false (``raps run --reliable``): no start gate holds the
  first step until every link is matched, so the step topics are reliable and transient local;
- ``sim.any_clock`` true: any ``/clock`` publisher drives the graph (``ros2 bag play --clock``, a
  simulator, ``ros2 topic pub /clock``), not only the orchestrator's latched one.

``use_sim_time`` is true for every node, as under ``raps run``; ``record:=true`` adds ``ros2 bag record``
(MCAP, zstd) of the graph's topics, ``/clock``, ``/diagnostics``, ``/tf_static`` and the robot models.

Pure Python up to :func:`launch_description`, which alone imports ``launch`` and ``launch_ros`` (not
installable in this environment: tests/test_launch.py checks the process list without them).
"""
from __future__ import annotations

import dataclasses
import tempfile
from pathlib import Path
from typing import Any

from raps_bringup.graph import graph_processes
from raps_bringup.graph.graph_config import GraphConfig, vehicle_topic
from raps_bringup.run.options import DEFAULT_MISSION, RunOptions
from raps_core import graph
from raps_core.graph import NodeSpec

FLEET = "fleet"
# What a launched graph runs with instead of raps run's flat-out values (module docstring).
LAUNCH_PARAMETERS = {"sim.any_clock": True}


@dataclasses.dataclass(frozen=True)
class LaunchNode:
    """One node of the launch description: what ``launch_ros.actions.Node`` gets."""

    spec: NodeSpec
    namespace: str
    params_file: str
    parameters: dict[str, Any]

    @property
    def package(self) -> str:
        return self.spec.package

    @property
    def executable(self) -> str:
        return self.spec.executable

    @property
    def name(self) -> str:
        return self.spec.name

    def command(self) -> list[str]:
        """The command line ``ros2 run`` would start it with (as the orchestrator does)."""
        from raps_bringup.graph.processes import node_command, ros_arguments
        return node_command(self.spec) + ros_arguments(self.namespace, Path(self.params_file), self.parameters)


def run_options(vehicle: str, out_dir: Path, *, mission: str | None = None, namespace: str | None = None,
                fleet_file: str | None = None) -> RunOptions:
    """The options of ``raps run --reliable`` of ``vehicle`` (the fleet file's vehicles for FLEET)."""
    return RunOptions(reliable=True, out=str(out_dir), mission=mission or DEFAULT_MISSION, namespace=namespace,
                      fleet=fleet_file if vehicle == FLEET else None,
                      vehicle=vehicle if vehicle in graph.GRAPHS else "apla100e")


def graph_config(vehicle: str, out_dir: Path, *, mission: str | None = None, namespace: str | None = None,
                 fleet_file: str | None = None) -> GraphConfig:
    """The GraphConfig of the launched graph: ``raps run --reliable`` of ``vehicle`` (or of the fleet file),
    with :data:`LAUNCH_PARAMETERS` for every node; writes the nodes' parameter and mission files into
    ``out_dir`` as raps run writes them into its output directory."""
    options = run_options(vehicle, out_dir, mission=mission, namespace=namespace, fleet_file=fleet_file)
    if vehicle == FLEET:
        if not fleet_file:
            raise ValueError("fleet_file:=FLEET.yaml is required: the fleet file names the vehicles")
        from raps_bringup.graph import live
        cfg = live.config_for(options, live.vehicles_of(options), out_dir)
    elif graph.GRAPHS.get(vehicle) is graph.SERVICE:
        from raps_bringup.graph import service_run
        from raps_service.service_config import load_config
        cfg = service_run.graph_config(load_config(vehicle), out_dir, reliable=True, namespaces=options.namespaces)
    elif vehicle in graph.GRAPHS:
        from raps_bringup.graph import orchestrator
        cfg, _ = orchestrator.config_from_args(options, out_dir)
    else:
        raise ValueError(f"vehicle {vehicle!r} is not one of {', '.join(graph.GRAPHS)} or {FLEET}")
    overrides = {spec.name: {**cfg.overrides.get(spec.name, {}), **LAUNCH_PARAMETERS} for spec in cfg.nodes}
    return dataclasses.replace(cfg, overrides=overrides, composed=None)


def launch_nodes(cfg: GraphConfig) -> list[LaunchNode]:
    """The nodes of ``cfg``, by vehicle then node, as ``graph_processes.node_processes`` starts them."""
    return [LaunchNode(spec, ns,
                       str(graph_processes.params_file_of(cfg, ns)),
                       graph_processes.node_parameters(cfg, spec, ns))
            for ns in cfg.namespaces for spec in cfg.nodes]


def recorded_topics(cfg: GraphConfig) -> list[str]:
    """What ``record:=true`` records: what a ``raps run`` bag holds."""
    from raps_lockstep import robot_model
    topics = [graph.CLOCK_TOPIC, "/" + graph.DIAGNOSTICS_TOPIC, robot_model.TF_STATIC_TOPIC]
    for ns in cfg.namespaces:
        topics += [vehicle_topic(ns, t.name) for t in cfg.topics]
        topics.append(vehicle_topic(ns, robot_model.DESCRIPTION_TOPIC))
    return list(dict.fromkeys(topics))


def record_command(cfg: GraphConfig, bag_dir: Path) -> list[str]:
    """``ros2 bag record`` of :func:`recorded_topics` into ``bag_dir`` (MCAP, zstd chunks, sim time)."""
    return ["ros2", "bag", "record", "--storage", "mcap", "--storage-preset-profile", "zstd_fast",
            "--use-sim-time", "--output", str(bag_dir), *recorded_topics(cfg)]


def default_out_dir(vehicle: str) -> Path:
    return Path(tempfile.gettempdir()) / f"raps_launch_{vehicle}"


def launch_description(vehicle: str) -> Any:
    """The ``LaunchDescription`` of ``vehicle``'s graph (``FLEET``: of a fleet file); launch arguments
    ``out_dir``, ``mission``, ``namespace``, ``fleet_file``, ``record``."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction
    from launch.substitutions import LaunchConfiguration
    from launch_ros.actions import Node

    def nodes(context: Any) -> list[Any]:
        def arg(name: str) -> str:
            return LaunchConfiguration(name).perform(context)
        out_dir = Path(arg("out_dir")).resolve()
        cfg = graph_config(vehicle, out_dir, mission=arg("mission") or None,
                           namespace=arg("namespace") or None, fleet_file=arg("fleet_file") or None)
        actions: list[Any] = [
            Node(package=n.package, executable=n.executable, name=n.name, namespace=n.namespace or None,
                 parameters=[n.params_file, n.parameters], output="screen")
            for n in launch_nodes(cfg)]
        if arg("record").lower() in ("true", "1", "yes"):
            actions.append(ExecuteProcess(cmd=record_command(cfg, out_dir / "bag"), output="screen"))
        return actions

    return LaunchDescription([
        DeclareLaunchArgument("out_dir", default_value=str(default_out_dir(vehicle)),
                              description="where the nodes' parameter and mission files (and the bag) go"),
        DeclareLaunchArgument("mission", default_value="", description="mission name or file (APLA100-E)"),
        DeclareLaunchArgument("namespace", default_value="", description="the vehicle's namespace"),
        DeclareLaunchArgument("fleet_file", default_value="", description="fleet file (fleet.launch.py)"),
        DeclareLaunchArgument("record", default_value="false", description="ros2 bag record the graph"),
        OpaqueFunction(function=nodes),
    ])
