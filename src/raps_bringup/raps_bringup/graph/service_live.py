"""``raps run --live --vehicle service_van|service_truck_pto`` (and ``--live --fleet F`` of service vehicles):
seed 000's service vehicles kept up in real time for a fleet stack, as ``raps_bringup.graph.live`` keeps
the APLA100-E.

The graph is ``raps_core.graph.SERVICE_LIVE`` per vehicle: the live vehicle (the drive cycle replaced by
the task server's command, raps_service.live_vehicle), the powertrain and the battery unchanged, and the
live supervisor (seed 000's rules on the commanded interval, raps_service.live_supervisor). Beside it,
each vehicle's task server (``raps_fleet``'s ``task_server_node``, ``vehicle_kind`` the vehicle's
configuration, so it forecasts with the service vehicle's models: raps_fleet.service_forecast) serves the
``task`` action and, with ``--vda5050``, the VDA 5050 bridge; its parameter files are the vehicle's
node parameter file, ``fleet.yaml`` (site map, chargers) and ``service_fleet.yaml`` (a road vehicle's
task speeds). Clock, QoS, bag and exit status are live mode's (raps_bringup.graph.live).

Vehicles: ``--vehicle`` (``--vehicles N``/``--namespace`` alike), or a fleet file whose vehicles are
all service vehicles (``config: service_van`` or ``service_truck_pto``, or such a file): ``name``,
``config``, ``start_soc`` (ees.initial_soc), ``start_chainage_m`` (live_drive.initial_position_m),
``set`` (overrides; ``live_drive.*`` goes to the live vehicle and the task server), ``tasks``. A fleet
file that mixes them with the APLA100-E is refused: one run holds one kind of node graph.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from raps_bringup import CommandError
from raps_bringup.dds import discovery, shutdown
from raps_bringup.graph import fleet_token, graph_processes, live
from raps_bringup.graph.graph_config import GraphConfig
from raps_bringup.run import fleet_file, overrides, run_checks
from raps_bringup.run.options import RunOptions
from raps_core import graph
from raps_core.parameters import COMMAND_LINE, load_parameter_file
from raps_core.yaml_reader import read_yaml

LIVE_DRIVE = "live_drive"
ENTRY_KEYS = ("name", "config", "start_soc", "start_chainage_m", "set", "tasks")


@dataclass(frozen=True)
class ServiceVehicle:
    namespace: str
    config: Any                          # raps_service.service_config.ServiceConfig, every override applied
    live_drive: Mapping[str, Any]        # live_drive.* node parameters
    tasks: tuple[Any, ...]               # raps_fleet.tasks.Task, queued at start


def _service_names() -> tuple[str, ...]:
    from raps_service.service_config import VEHICLES
    return VEHICLES


def is_service(config: str | None) -> bool:
    """A configuration name or file of a seed-000 service vehicle (it has a day and an engine)."""
    if not config:
        return False
    if "/" not in config and not config.endswith((".yaml", ".yml")):
        return config in _service_names()
    try:
        return {"day", "engine"} <= set(load_parameter_file(Path(config)))
    except (OSError, ValueError):
        return False


def wanted(args: RunOptions) -> bool:
    """Is this live or fleet run one of service vehicles? CommandError for a fleet file that mixes."""
    if args.vehicle != "apla100e":
        return True
    if not args.fleet:
        return is_service(args.config)
    try:
        document = read_yaml(Path(args.fleet), "fleet file")
        entries = document["vehicles"] if isinstance(document, dict) else []
        kinds = {is_service(_entry_config(e, Path(args.fleet).parent) if isinstance(e, dict) and "config" in e
                            else args.config) for e in entries if isinstance(e, dict)}
    except (ValueError, KeyError, TypeError):
        return False                   # the APLA100-E's fleet loader says what is wrong
    if kinds == {True, False}:
        raise CommandError(f"fleet file {args.fleet}: it mixes the APLA100-E and seed-000 service vehicles; one "
                           "run holds one kind of node graph: run them as two fleets on two ROS domains")
    return kinds == {True}


def _entry_config(entry: Mapping[str, Any], base: Path) -> str:
    value = str(entry["config"])
    if "/" not in value and not value.endswith((".yaml", ".yml")):
        return value
    path = Path(value)
    return str(path if path.is_absolute() else base / path)


def _split_set(given: Any, where: str) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """A fleet entry's ``set`` as (configuration overrides, live_drive node parameters)."""
    if given is None:
        return {}, {}
    if not isinstance(given, dict):
        raise ValueError(f"{where}: set must be a mapping of section.field: value, got {given!r}")
    config: dict[str, dict[str, Any]] = {}
    drive: dict[str, Any] = {}
    for name, value in given.items():
        items = ([(str(name), str(k), v) for k, v in value.items()] if isinstance(value, dict)
                 else [(*str(name).partition(".")[::2], value)])
        for section, field, item in items:
            if not section or not field:
                raise ValueError(f"{where}: set {name!r}: write it section.field, e.g. day.work_site_aux_power_w")
            if section == LIVE_DRIVE:
                drive[f"{LIVE_DRIVE}.{field}"] = item
            else:
                config.setdefault(section, {})[field] = item
    return config, drive


def _check_drive(values: Mapping[str, Any], where: str) -> dict[str, Any]:
    from raps_core.parameters import from_mapping
    from raps_service.route_drive import LiveDriveParams
    plain = {k.split(".", 1)[1]: v for k, v in values.items()}
    try:
        from_mapping(LiveDriveParams, plain, prefix=LIVE_DRIVE + ".")
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None
    return dict(values)


def vehicles_of(args: RunOptions) -> tuple[ServiceVehicle, ...]:
    """The run's service vehicles, validated (nothing started, nothing written); ValueError naming the culprit."""
    from raps_fleet.task_list import tasks_from_list
    from raps_service.service_config import load_config
    for option in args.given({"step_s": None, "gradient_permille": None}):
        raise ValueError(f"--{option.replace('_', '-')} does not apply to a service vehicle (its step is sim.step_s)")
    if args.composed is not None:
        raise ValueError("--composed does not apply to a service vehicle: its graph runs a process per node")
    cli = overrides.of(args.set, args.initial_soc, overrides.SERVICE_INITIAL_SOC)
    cli_drive = {f"{LIVE_DRIVE}.{k}": v for k, v in cli.pop(LIVE_DRIVE, {}).items()}
    vehicles: list[ServiceVehicle] = []
    if not args.fleet:
        run_checks.check_namespace(args.namespace)
        source = args.config or args.vehicle
        cfg = load_config(source, cli, override_label=COMMAND_LINE)
        drive = _check_drive(cli_drive, "--set")
        vehicles = [ServiceVehicle(ns, cfg, drive, ()) for ns in args.namespaces]
    else:
        if args.namespace or args.vehicles != 1:
            raise ValueError("--fleet names the vehicles: leave out --namespace and --vehicles")
        path = Path(args.fleet)
        for name, where, entry in fleet_file.entries(path, ENTRY_KEYS):
            own, own_drive = _split_set(entry.get("set"), where)
            soc = entry.get("start_soc")
            if soc is not None:
                own = overrides.merge(own, overrides.of((), soc, overrides.SERVICE_INITIAL_SOC))
            chainage = entry.get("start_chainage_m")
            if chainage is not None:
                own_drive[f"{LIVE_DRIVE}.initial_position_m"] = chainage
            source = _entry_config(entry, path.parent) if "config" in entry else (args.config or args.vehicle)
            try:
                cfg = load_config(source, overrides.merge(cli, own), override_label=COMMAND_LINE,
                                  origins=overrides.labelled(own, "its entry"))
                tasks = tuple(tasks_from_list(entry.get("tasks"), "tasks"))
            except ValueError as err:
                raise ValueError(f"{where}: {err}") from None
            vehicles.append(ServiceVehicle(f"/{name}", cfg, _check_drive({**cli_drive, **own_drive}, where), tasks))
        fleet_file.check_one_clock(path, {v.namespace: v.config.step_s for v in vehicles}, "make sim.step_s agree")
    discovery.needs_profile(graph_processes.process_count(
        len(vehicles), len(graph.SERVICE_LIVE.nodes), None, len(vehicles)) + 1)
    return tuple(vehicles)


def config_for(args: RunOptions, vehicles: tuple[ServiceVehicle, ...], out_dir: Path) -> GraphConfig:
    """The GraphConfig of the run; writes each vehicle's node parameter file and task list."""
    from raps_fleet.fleet_config import default_fleet_file, service_fleet_file
    from raps_service import node_parameters
    files: dict[str, Path] = {}
    per_vehicle: dict[str, dict[str, dict[str, Any]]] = {}
    sides = []
    token = fleet_token.token_of(args.fleet_token_file)
    token_params = (fleet_token.write_params(token, out_dir),) if token else ()
    for v in vehicles:
        directory = out_dir / "vehicles" / graph_processes.log_name(v.namespace)
        params_file = node_parameters.write(v.config, directory / "parameters.yaml", v.config.name).resolve()
        files[v.namespace] = params_file
        model = v.config.name if v.config.name in graph.GRAPHS else "service_van"
        per_vehicle[v.namespace] = {"live_vehicle": {"robot_model": model, **v.live_drive}}
        sides.append(live.task_server(
            args, v.namespace, directory, v.tasks,
            (params_file, default_fleet_file(), service_fleet_file(), *token_params),
            {"vehicle_kind": model, **v.live_drive,
             "vda5050.serial_number": graph_processes.log_name(v.namespace) if v.namespace else model}))
    first = vehicles[0]
    return GraphConfig(
        params_file=files[first.namespace], step_s=float(first.config.step_s),
        namespaces=tuple(v.namespace for v in vehicles), bag_dir=out_dir / "bag", log_dir=out_dir / "logs",
        overrides={}, nodes=graph.SERVICE_LIVE.nodes, topics=graph.SERVICE_LIVE.topics, window=1,
        realtime=True, best_effort=False, max_steps=None, domain_id=args.domain_id, live=True,
        rate=float(args.rate or 1.0), vehicle_params_files=files, vehicle_overrides=per_vehicle,
        side_nodes=tuple(sides), bag_compression=args.bag_compression)


def main(args: RunOptions) -> int:
    """A live run of service vehicles; the exit status (128 + the signal that ends it)."""
    if args.engine != "graph":
        raise CommandError("--live runs the node graph: leave out --engine inprocess")
    if not args.live:
        raise CommandError("--fleet of service vehicles runs live only: give --live (a service day of one "
                           "vehicle is raps run --vehicle service_van)")
    vehicles = live.checked_vehicles(args, vehicles_of)
    cfg, result, _ = live.run_vehicles(args, vehicles, config_for, _headline)
    return shutdown.leave(live.stopped(cfg, result), result.teardown_finished)


def _headline(cfg: GraphConfig, vehicles: tuple[ServiceVehicle, ...], domain_id: int) -> str:
    names = ", ".join(f"{v.namespace or '/'} ({v.config.name})" for v in vehicles)
    return (f"{len(vehicles)} service vehicle(s) {names}, step {cfg.step_s:g} s, node graph live at "
            f"{cfg.rate:g} x real time until Ctrl-C (SIGINT) or SIGTERM, ROS domain {domain_id}; bag {cfg.bag_dir}")
