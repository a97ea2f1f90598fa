"""The processes of a graph run: a process per node, or composed (one ``raps_container`` per vehicle,
one for all, or N containers with the vehicles dealt out among them), and the side nodes of live mode (each vehicle's task server).

Every lockstep node gets its vehicle's parameter file (``GraphConfig.params_file``, or the vehicle's own
in ``GraphConfig.vehicle_params_files``) and ``-p`` overrides: the run's values (step, QoS choice),
``GraphConfig.overrides`` for the node, then the vehicle's own (``GraphConfig.vehicle_overrides``), a
later one winning. A side node is not a lockstep node: it takes no part in the start gate or the step
protocol, but it is started, supervised (its exit ends the run) and stopped with the graph.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from raps_bringup.graph.processes import (CONTAINER, NodeProcess, container_arguments, node_command, ros_arguments,
                                    ros_value)
from raps_core.graph import NodeSpec

from raps_bringup.graph.graph_config import GraphConfig, SideNode, composed_containers


def process_count(n_vehicles: int, n_nodes: int, composed: str | None, n_side: int = 0) -> int:
    """How many node processes (DDS participants) a run starts, by ``composed`` mode (with N containers,
    the side nodes share one task_server_host per container)."""
    containers = composed_containers(composed)
    if containers is not None and n_side:
        n_side = min(containers, max(n_vehicles, 1))
    if composed == "vehicle":
        lockstep = n_vehicles
    elif containers is not None:
        lockstep = min(containers, max(n_vehicles, 1))
    elif composed == "all":
        lockstep = 1
    else:
        lockstep = n_vehicles * n_nodes
    return lockstep + n_side


def node_parameters(cfg: GraphConfig, spec: NodeSpec, namespace: str = "") -> dict[str, Any]:
    """The ``-p`` overrides of one node of vehicle ``namespace`` (on top of its parameter file)."""
    # sim.any_clock false: only this run's clock may step the nodes, not one another process publishes.
    # vehicle "": the parameter file is complete, no shipped configuration fills in (raps_lockstep).
    return {"use_sim_time": True, "vehicle": "", "sim.step_s": float(cfg.step_s),
            "sim.best_effort": cfg.best_effort, "sim.batched_inputs": cfg.best_effort,
            "sim.any_clock": False, **cfg.overrides.get(spec.name, {}),
            **cfg.vehicle_overrides.get(namespace, {}).get(spec.name, {})}


def params_file_of(cfg: GraphConfig, namespace: str) -> Path:
    """The parameter file of vehicle ``namespace``: its own, else the run's."""
    return cfg.vehicle_params_files.get(namespace, cfg.params_file)


def log_name(namespace: str) -> str:
    return namespace.strip('/').replace('/', '_') or 'root'


def node_processes(cfg: GraphConfig, env: dict[str, str] | None = None) -> list[NodeProcess]:
    """The node processes of a run, by vehicle, then node (not started), then the side nodes; ``env``
    is their environment. Composed: one raps_container per vehicle, or one for all, with each node's
    own arguments."""
    if cfg.composed is not None:
        processes = _container_processes(cfg, env)
    else:
        processes = []
        for ns in cfg.namespaces:
            for spec in cfg.nodes:
                log = cfg.log_dir / f"{log_name(ns)}_{spec.name}.log"
                processes.append(NodeProcess(spec, ns, node_command(spec) + ros_arguments(
                    ns, params_file_of(cfg, ns), node_parameters(cfg, spec, ns)), log, env=env))
    return processes + side_processes(cfg, env)


def vehicle_groups(namespaces: Sequence[str], containers: int) -> list[tuple[str, ...]]:
    """The vehicles of each of ``containers`` containers: consecutive runs, sizes differing by one at most
    (no container left empty)."""
    count = max(1, min(containers, len(namespaces)))
    size, extra = divmod(len(namespaces), count)
    groups, start = [], 0
    for i in range(count):
        end = start + size + (1 if i < extra else 0)
        groups.append(tuple(namespaces[start:end]))
        start = end
    return groups


def _container_processes(cfg: GraphConfig, env: dict[str, str] | None) -> list[NodeProcess]:
    containers = composed_containers(cfg.composed)
    if cfg.composed == "vehicle":
        groups = [(ns, (ns,)) for ns in cfg.namespaces]
    elif containers is not None:
        groups = [(f"group{i}", g) for i, g in enumerate(vehicle_groups(cfg.namespaces, containers))]
    else:
        groups = [("", tuple(cfg.namespaces))]
    processes = []
    for label_ns, namespaces in groups:
        nodes = [(ns, spec) for ns in namespaces for spec in cfg.nodes]
        command = node_command(CONTAINER) + container_arguments(
            [(spec.name, ros_arguments(ns, params_file_of(cfg, ns), node_parameters(cfg, spec, ns)))
             for ns, spec in nodes])
        name = "all" if cfg.composed == "all" else log_name(label_ns)
        processes.append(NodeProcess(CONTAINER, label_ns, command,
                                     cfg.log_dir / f"{name}_{CONTAINER.name}.log", env=env))
    return processes


def side_arguments(side: SideNode) -> list[str]:
    """``--ros-args`` of a side node: namespace, every parameter file in order, then ``-p`` values."""
    args = ["--ros-args"]
    if side.namespace:
        args += ["-r", f"__ns:={side.namespace}"]
    for path in side.params_files:
        args += ["--params-file", str(path)]
    for name, value in side.parameters.items():
        args += ["-p", f"{name}:={ros_value(value)}"]
    return args


# The process that holds several vehicles' task servers (raps_fleet.task_server_host).
TASK_SERVER_HOST = NodeSpec("task_server_host", "raps_fleet", "task_server_host", "raps_fleet.task_server_host")


def side_processes(cfg: GraphConfig, env: dict[str, str] | None = None) -> list[NodeProcess]:
    """A process per side node; with N containers (``composed`` a number) the task servers of each
    container's vehicles share one task_server_host beside it."""
    containers = composed_containers(cfg.composed)
    hosted = [side for side in cfg.side_nodes if side.spec.name == "task_server"] if containers else []
    alone = [side for side in cfg.side_nodes if side not in hosted]
    processes = [NodeProcess(side.spec, side.namespace, node_command(side.spec) + side_arguments(side),
                             cfg.log_dir / f"{log_name(side.namespace)}_{side.spec.name}.log", env=env)
                 for side in alone]
    if hosted:
        by_namespace = {side.namespace: side for side in hosted}
        for i, group in enumerate(vehicle_groups(cfg.namespaces, containers or 1)):
            sides = [by_namespace[ns] for ns in group if ns in by_namespace]
            if not sides:
                continue
            command = node_command(TASK_SERVER_HOST) + [a for side in sides
                                                        for a in ("--vehicle", *side_arguments(side))]
            processes.append(NodeProcess(TASK_SERVER_HOST, f"group{i}", command,
                                         cfg.log_dir / f"group{i}_{TASK_SERVER_HOST.name}.log", env=env))
    return processes


def composed_placement(n_vehicles: int, cpus: Sequence[int], composed: str
                       ) -> tuple[list[list[set[int]]], set[int]]:
    """CPUs of each container and of the recorder, for a composed run flat out: a container is one
    thread, so a vehicle's container runs on its loop's CPU (as placement.cpu_placement places a
    vehicle's step loop), one container for all on every CPU but the recorder's."""
    cpus = sorted(cpus)
    recorder, loops = ({cpus[-1]}, cpus[:-1]) if len(cpus) >= 2 else (set(cpus), cpus)
    containers = composed_containers(composed)
    if composed == "vehicle":
        return [[{loops[v % len(loops)]}] for v in range(n_vehicles)], recorder
    if containers is not None:
        return [[{loops[c % len(loops)]}] for c in range(min(containers, max(n_vehicles, 1)))], recorder
    return [[set(loops)]], recorder
