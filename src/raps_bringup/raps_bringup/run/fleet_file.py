"""A fleet file (``raps run --fleet FLEET.yaml``): vehicles that differ, each with its own configuration,
mission or task list, start SOC and parameter overrides.

The form::

    vehicles:
      - name: v1                   # the vehicle's namespace (/v1): letters, digits, _ (required, unique)
        config: apla100e.yaml      # vehicle configuration file (relative to the fleet file), or a name
                                   # of raps_bringup/config (apla100e); default: the command line's
        mission: work_cycle_40min  # mission name or file; default: the command line's
        start_soc: 0.6             # the pack's start SOC (battery.initial_soc)
        start_chainage_m: 400.0    # where it stands at the start (vehicle.initial_position_m)
        set:                       # parameter overrides, as --set: section.field: value
          genset.rated_power_w: 0.0
        tasks:                     # live mode: tasks its task server queues at start (raps_fleet.task_list)
          - task_id: survey
            steps: [{kind: drive, target_chainage_m: 600.0}, {kind: work, duration_s: 120}]

Precedence (one rule): a fleet entry wins over the command line. For each vehicle, lowest first: the
configuration file (the entry's ``config``, else ``--config``, else apla100e.yaml), the mission's own
overrides and track (the entry's ``mission``, else ``--mission``), the command line's ``--set`` and
``--initial-soc``, the entry's ``set``, the entry's ``start_soc`` and ``start_chainage_m``. The step is the run's (the
vehicles share one clock): ``--step-s``, else the configurations' ``sim.step_s``, which must then agree.

Everything is validated before any node starts; a wrong entry names the file, the vehicle and the culprit.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from raps_bringup.run import overrides
from raps_bringup.run import run_inputs
from raps_core.yaml_reader import read_yaml
from raps_core.share import vehicle_config
from raps_bringup.run.options import RunOptions

VEHICLE_KEYS = ("name", "config", "mission", "start_soc", "start_chainage_m", "set", "tasks")
START_CHAINAGE = ("vehicle", "initial_position_m")
MAX_VEHICLES = 100
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class FleetVehicle:
    namespace: str                     # "/v1"
    inputs: run_inputs.RunInputs       # configuration (with every override), mission, step
    tasks: tuple[Any, ...]             # raps_fleet.tasks.Task, queued at start in live mode


def _config_path(value: Any, base: Path, where: str) -> str:
    if not isinstance(value, str) or not value:
        raise ValueError(f"{where}: config = {value!r} must be a file or a configuration name")
    if "/" not in value and not value.endswith((".yaml", ".yml")):
        return str(vehicle_config(value))
    path = Path(value)
    return str(path if path.is_absolute() else base / path)


def _entry_overrides(entry: Mapping[str, Any], where: str) -> overrides.Overrides:
    out: overrides.Overrides = {}
    given = entry.get("set") or {}
    if not isinstance(given, dict):
        raise ValueError(f"{where}: set must be a mapping of section.field: value, got {given!r}")
    for name, value in given.items():
        if isinstance(value, dict):              # nested: section: {field: value}
            for field, item in value.items():
                out.setdefault(str(name), {})[str(field)] = item
            continue
        section, dot, field = str(name).partition(".")
        if not dot or not section or not field or "." in field:
            raise ValueError(f"{where}: set {name!r}: write it section.field, e.g. genset.rated_power_w")
        out.setdefault(section, {})[field] = value
    soc = entry.get("start_soc")
    if soc is not None:
        if isinstance(soc, bool) or not isinstance(soc, (int, float)) or not 0.0 <= soc <= 1.0:
            raise ValueError(f"{where}: start_soc = {soc!r} must be a number in [0, 1]")
        out.setdefault(overrides.INITIAL_SOC[0], {})[overrides.INITIAL_SOC[1]] = float(soc)
    chainage = entry.get("start_chainage_m")
    if chainage is not None:
        if isinstance(chainage, bool) or not isinstance(chainage, (int, float)):
            raise ValueError(f"{where}: start_chainage_m = {chainage!r} must be a number [m]")
        out.setdefault(START_CHAINAGE[0], {})[START_CHAINAGE[1]] = float(chainage)
    return out


def entries(path: Path, keys: tuple[str, ...]) -> list[tuple[str, str, dict[str, Any]]]:
    """The vehicle entries of fleet file ``path``, each as (name, where, entry): one key ``vehicles``
    listing 1 to :data:`MAX_VEHICLES` mappings, each with a name that can be a namespace, given once, and
    no key outside ``keys``. ``where`` names the file and the vehicle for the caller's messages. ValueError
    naming the file, the vehicle and the culprit."""
    document = read_yaml(path, "fleet file")
    if not isinstance(document, dict) or set(document) != {"vehicles"}:
        raise ValueError(f"fleet file {path}: one key, vehicles (a list of vehicles)")
    listed = document["vehicles"]
    if not isinstance(listed, list) or not 1 <= len(listed) <= MAX_VEHICLES:
        raise ValueError(f"fleet file {path}: vehicles must list 1 to {MAX_VEHICLES} vehicles")
    out: list[tuple[str, str, dict[str, Any]]] = []
    for i, entry in enumerate(listed):
        where = f"fleet file {path}: vehicles[{i}]"
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: a vehicle is a mapping with {', '.join(keys[:3])}, ...")
        name = entry.get("name")
        if not isinstance(name, str) or not _NAME.match(name):
            raise ValueError(f"{where}: name = {name!r} must be letters, digits and '_', not starting "
                             "with a digit (it becomes the namespace)")
        where = f"fleet file {path}: vehicle {name}"
        unknown = sorted(str(k) for k in entry if k not in keys)
        if unknown:
            raise ValueError(f"{where}: unknown key(s) {', '.join(unknown)}; a vehicle has {', '.join(keys)}")
        if any(name == seen for seen, _, _ in out):
            raise ValueError(f"{where}: the name is given twice")
        out.append((name, where, entry))
    return out


def check_one_clock(path: Path, steps_s: Mapping[str, float], remedy: str) -> None:
    """ValueError unless the vehicles' steps (by namespace) agree: they share one clock."""
    if len(set(steps_s.values())) > 1:
        listed = ", ".join(f"{namespace} {step:g} s" for namespace, step in steps_s.items())
        raise ValueError(f"fleet file {path}: the vehicles share one clock, but their steps differ ({listed}); "
                         f"{remedy}")


def load(path: str | Path, args: RunOptions) -> tuple[FleetVehicle, ...]:
    """The vehicles of fleet file ``path`` with the command line ``args`` beneath; ValueError naming
    the file, the vehicle and the culprit."""
    from raps_fleet.task_list import tasks_from_list
    path = Path(path)
    cli = overrides.of(args.set, args.initial_soc)
    vehicles: list[FleetVehicle] = []
    for name, where, entry in entries(path, VEHICLE_KEYS):
        config = (_config_path(entry["config"], path.parent, where) if "config" in entry
                  else args.config)
        mission = entry.get("mission", args.mission)
        if mission is not None and not isinstance(mission, str):
            raise ValueError(f"{where}: mission = {mission!r} must be a mission name or file")
        if isinstance(mission, str) and ("/" in mission or mission.endswith((".yaml", ".yml"))) \
                and "mission" in entry and not Path(mission).is_absolute():
            mission = str(path.parent / mission)
        own = _entry_overrides(entry, where)
        try:
            inputs = run_inputs.load(config, mission, gradient_permille=args.gradient_permille,
                                     step_s=args.step_s, cli=overrides.merge(cli, own),
                                     cli_origins=overrides.labelled(own, "its entry"))
            tasks = tuple(tasks_from_list(entry.get("tasks"), "tasks"))
        except ValueError as err:
            raise ValueError(f"{where}: {err}") from None
        vehicles.append(FleetVehicle(f"/{name}", inputs, tasks))
    check_one_clock(path, {v.namespace: v.inputs.step_s for v in vehicles}, "give --step-s or make sim.step_s agree")
    return tuple(vehicles)
