"""``raps run --live`` and ``raps run --fleet FLEET.yaml``: a graph of vehicles that may differ, kept up in
real time for a fleet stack to command.

- Vehicles: a fleet file's (:mod:`raps_bringup.run.fleet_file`: each its configuration, mission, start SOC,
  overrides, task list; a fleet entry wins over the command line), else ``--vehicles``/``--namespace``
  of the command line, all alike. Each gets its own parameter file and mission file in the run folder.
- ``--live``: the clock at ``--rate`` times real time (default 1), advanced one step at a time once the
  step before is recorded (``/clock`` follows the data), step topics RELIABLE (any subscriber matches
  them), no mission end and no step limit: the run goes on until SIGINT or SIGTERM, the bag records
  throughout and is closed with every complete step (exit status 128 + the signal's number, as for
  any run a signal ends). Each vehicle gets a task server beside its graph (``raps_fleet``'s
  ``task_server_node`` in its namespace: the ``task`` action, ``task/command`` to the energy supervisor,
  which follows it) with the vehicle's parameter file and the fleet sections (``raps_fleet``'s
  config/fleet.yaml: track map, chargers, task parameters); ``task/command`` is recorded.
  ``--vda5050 mqtt://HOST:PORT``: each task server runs the VDA 5050 bridge on that broker, serial
  number the vehicle's name. ``--fleet-token-file`` (or RAPS_FLEET_TOKEN): goals must carry that token
  (:mod:`raps_bringup.graph.fleet_token`).
- Without ``--live`` a fleet run goes flat out to the end of every vehicle's mission, like ``--vehicles``,
  and reports each vehicle against its own mission.
"""
from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from typing import Any, Callable, TypeVar

from raps_bringup import CommandError
from raps_bringup.dds import discovery
from raps_bringup.run import fleet_file
from raps_bringup.graph import fleet_token, graph_processes
from raps_bringup.graph import param_file
from raps_bringup.run import run_checks
from raps_bringup.run import run_inputs
from raps_bringup.graph import run_report
from raps_bringup.dds import shutdown
from raps_bringup.run.inprocess_engine import EXIT_MISSION_INCOMPLETE, check_components, default_max_steps
from raps_bringup.run.fleet_file import FleetVehicle
from raps_bringup.graph.graph_config import DEFAULT_WINDOW, GraphConfig, SideNode, composed_containers
from raps_bringup.graph.graph_run import run_graph
from raps_core import graph
from raps_core.graph import NodeSpec
from raps_bringup.run.options import RunOptions
from raps_controller import mission_file

TASK_SERVER = NodeSpec("task_server", "raps_fleet", "task_server_node", "raps_fleet.task_server_node")
LIVE_PARAMETER = "sim.live"
# The bridges' poll period in the large-fleet layout (--composed N) [s]: a poll (the agent's sync and
# events) costs the same whether anything arrived or not; 100 bridges at the default 20 Hz are 2 000
# Python callbacks a second on the task-server hosts. A state still goes out within 0.2 s of a change.
LARGE_FLEET_POLL_S = 0.2


def vehicles_of(args: RunOptions) -> tuple[FleetVehicle, ...]:
    """The run's vehicles, validated (nothing started, nothing written); ValueError naming the culprit."""
    if args.fleet:
        if args.namespace or args.vehicles != 1:
            raise ValueError("--fleet names the vehicles: leave out --namespace and --vehicles")
        vehicles = fleet_file.load(args.fleet, args)
    else:
        run_checks.check_namespace(args.namespace)
        inputs = run_inputs.from_args(args)
        vehicles = tuple(FleetVehicle(ns, inputs, ()) for ns in args.namespaces)
    for v in vehicles:
        try:
            check_components(v.inputs.config, v.inputs.mission)
        except ValueError as err:
            raise ValueError(f"{v.namespace or 'the vehicle'}: {err}") from None
    live = bool(args.live)
    discovery.needs_profile(graph_processes.process_count(
        len(vehicles), len(graph.NODES), args.composed, len(vehicles) if live else 0) + 1)
    return vehicles


def _vehicle_dir(out_dir: Path, namespace: str) -> Path:
    return out_dir / "vehicles" / graph_processes.log_name(namespace)


def config_for(args: RunOptions, vehicles: tuple[FleetVehicle, ...], out_dir: Path) -> GraphConfig:
    """The GraphConfig of a live or fleet run; writes each vehicle's parameter, mission and task files."""
    from raps_fleet.fleet_config import default_fleet_file
    live = bool(args.live)
    files: dict[str, Path] = {}
    per_vehicle: dict[str, dict[str, dict[str, Any]]] = {}
    sides = []
    token = fleet_token.token_of(args.fleet_token_file) if live else ""
    token_params = (fleet_token.write_params(token, out_dir),) if token else ()
    for v in vehicles:
        directory = _vehicle_dir(out_dir, v.namespace)
        params_file = param_file.write(v.inputs.config, directory).resolve()
        mission_yaml = (directory / "mission.yaml").resolve()
        mission_yaml.write_text(mission_file.normalized_mission_text(v.inputs.resolved), encoding="utf-8")
        gradient = float(v.inputs.mission.gradient_permille)
        files[v.namespace] = params_file
        supervisor = {"mission.name": str(mission_yaml), "mission.gradient_permille": gradient}
        if live:
            supervisor[LIVE_PARAMETER] = True
        per_vehicle[v.namespace] = {"energy_supervisor": supervisor,
                                    "vehicle_dynamics": {"track.gradient_permille": gradient}}
        if live:
            sides.append(task_server(args, v.namespace, directory, v.tasks,
                                     (params_file, default_fleet_file(), *token_params),
                                     {"vda5050.serial_number": graph_processes.log_name(v.namespace)}))
    step_s = vehicles[0].inputs.step_s
    max_steps = None if live else max(default_max_steps(v.inputs.mission, step_s) for v in vehicles)
    realtime = live or bool(args.realtime)
    return GraphConfig(
        params_file=files[vehicles[0].namespace], step_s=float(step_s),
        namespaces=tuple(v.namespace for v in vehicles), bag_dir=out_dir / "bag", log_dir=out_dir / "logs",
        overrides={}, window=1 if realtime else DEFAULT_WINDOW, realtime=realtime,
        best_effort=not (realtime or args.reliable), max_steps=max_steps,
        domain_id=args.domain_id, composed=args.composed,
        live=live, rate=float(args.rate or 1.0), vehicle_params_files=files,
        vehicle_overrides=per_vehicle, side_nodes=tuple(sides), bag_compression=args.bag_compression)


def task_server(args: RunOptions, namespace: str, directory: Path, tasks: tuple[Any, ...],
                parameter_files: tuple[Path, ...], parameters: dict[str, Any]) -> SideNode:
    """Vehicle ``namespace``'s task server: ``parameter_files`` (the run's fleet token file last) and
    ``parameters``, with its task list (written to ``directory``) and the broker of ``--vda5050``."""
    from raps_fleet.task_list import task_list_text
    parameters = dict(parameters)
    if tasks:
        task_file = (directory / "tasks.yaml").resolve()
        task_file.write_text(task_list_text(tasks), encoding="utf-8")
        parameters["task_list"] = str(task_file)
    if args.vda5050:
        parameters["vda5050.broker_url"] = args.vda5050
        if composed_containers(args.composed):
            parameters["vda5050.poll_period_s"] = LARGE_FLEET_POLL_S
    return SideNode(TASK_SERVER, namespace, parameter_files, parameters)


def check_broker(url: str, timeout_s: float = 3.0) -> None:
    """ValueError unless the MQTT broker of ``url`` takes a connection with its credentials and TLS
    (raps_fleet.mqtt_settings): a bridge that cannot connect would leave its vehicle without VDA 5050."""
    from raps_fleet.mqtt_settings import parse_broker_url, probe
    try:
        probe(parse_broker_url(url), timeout_s)
    except ValueError as err:
        raise ValueError(f"--vda5050: {err}") from None


def main(args: RunOptions) -> int:
    """A live or fleet run; the exit status (see the module docstring)."""
    if not args.live and (args.rate is not None
                                             or args.vda5050 or args.fleet_token_file):
        raise CommandError("--rate, --vda5050 and --fleet-token-file belong to a live run: give --live too")
    vehicles = checked_vehicles(args, vehicles_of)
    cfg, result, out_dir = run_vehicles(args, vehicles, config_for, _headline)
    status = _report(args, cfg, vehicles, result, out_dir)
    return shutdown.leave(status, result.teardown_finished)


V = TypeVar("V")


def checked_vehicles(args: RunOptions, vehicles_of: Callable[[RunOptions], V]) -> V:
    """The run's vehicles (``vehicles_of``), its fleet token and its broker checked before anything
    starts; CommandError naming the culprit."""
    try:
        vehicles = vehicles_of(args)
        if args.live:
            fleet_token.token_of(args.fleet_token_file)
        if args.vda5050:
            check_broker(args.vda5050)
    except ValueError as err:
        raise CommandError(str(err)) from None
    return vehicles


def run_vehicles(args: RunOptions, vehicles: V, config_for: Callable[[RunOptions, V, Path], GraphConfig],
                 headline: Callable[[GraphConfig, V, int], str]) -> tuple[GraphConfig, Any, Path]:
    """Lease a ROS domain, make the run folder, write the run's files and configuration (``config_for``),
    say what runs (``headline``, with the domain) and run the graph: (configuration, result, run folder)."""
    from raps_bringup.graph.orchestrator import lease_domain
    info = sys.stderr if args.json else sys.stdout
    with lease_domain(args) as lease:
        try:
            out_dir = run_checks.prepare_out_dir(Path(args.out)) if args.out else run_checks.default_out_dir()
            cfg = config_for(args, vehicles, out_dir)
        except (ValueError, OSError) as err:
            raise CommandError(str(err)) from None
        print(headline(cfg, vehicles, lease.domain_id), file=info, flush=True)
        result = run_graph(cfg, lease=lease)
    return cfg, result, out_dir


def stopped(cfg: GraphConfig, result: Any) -> int:
    """Say why a run ended before its end (a live run always) and what it kept; its exit status."""
    print(f"raps run: {result.message}", file=sys.stderr)
    where = (f"bag with {result.steps_committed} complete step(s) closed at {cfg.bag_dir}"
             if result.steps_committed > 0 else "no step was recorded (no bag kept)")
    print(f"raps run: {where}; node logs in {cfg.log_dir}", file=sys.stderr)
    return int(result.exit_code)


def _headline(cfg: GraphConfig, vehicles: tuple[FleetVehicle, ...], domain_id: int) -> str:
    what = f"live at {cfg.rate:g} x real time until Ctrl-C (SIGINT) or SIGTERM" if cfg.live else "fleet run"
    names = ", ".join(v.namespace or "/" for v in vehicles)
    return (f"{len(vehicles)} vehicle(s) ({names}), step {cfg.step_s:g} s, node graph {what}, "
            f"ROS domain {domain_id}; bag {cfg.bag_dir}")


def _report(args: RunOptions, cfg: GraphConfig, vehicles: tuple[FleetVehicle, ...], result: Any,
            out_dir: Path) -> int:
    from raps_analysis import kpi
    if cfg.live or result.status not in ("finished", "max_steps"):
        return stopped(cfg, result)
    completed = result.status == "finished"
    status = 0 if completed else EXIT_MISSION_INCOMPLETE
    all_kpis = {}
    for v in vehicles:
        own = dataclasses.replace(cfg, params_file=cfg.vehicle_params_files[v.namespace])
        day = v.inputs.config.extra.get("duty_day")
        series, kpis = run_report.series_and_kpis(own, v.namespace, mission=v.inputs.mission, day=day,
                                                  within_limit=completed)
        kpis["wall_time_s"] = result.wall_time_s
        kpis["ros_domain_id"] = result.domain_id
        if not kpis.get("mission_completed", completed):
            status = status or EXIT_MISSION_INCOMPLETE
        run_report.write_report(out_dir, own, v.namespace, series, v.inputs.mission.name,
                                notes=[f"ROS domain {result.domain_id}"], day=day, plots=args.plots)
        all_kpis[v.namespace] = kpis
        print(f"vehicle {v.namespace}:")
        kpi.print_summary(kpis, False)
    print(f"{result.steps_committed - 1} steps in {result.wall_time_s:.2f} s wall; bag {cfg.bag_dir}; "
          f"ROS domain {result.domain_id}")
    if args.json:
        print(json.dumps(kpi.json_ready({"bag": str(cfg.bag_dir), "vehicles": all_kpis}), sort_keys=True))
    return status
