"""The fleet sections of a configuration: track map, chargers, task parameters (config/fleet.yaml).

Each section is optional; a missing one takes the defaults of its class (``TrackMapParams``, the built-in
chargers of :mod:`raps_fleet.chargers`, ``TaskParams``), which ``config/fleet.yaml`` writes out with
their sources. A wrong value names its section, field, value and range.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from raps_core.parameters import from_mapping, load_parameter_file
from raps_core.share import share_file

from raps_fleet.chargers import ChargerSet
from raps_fleet.tasks import TaskParams
from raps_fleet.track_map import TrackMap

SECTIONS = ("track_map", "chargers", "tasks")


@dataclass(frozen=True)
class FleetSetup:
    """What the task interface of one vehicle needs besides the vehicle's own parameters."""

    track: TrackMap
    chargers: ChargerSet
    params: TaskParams


def fleet_setup(mapping: Mapping[str, Any] | None = None) -> FleetSetup:
    """From the nested parameter mapping of a configuration file (sections absent: defaults)."""
    mapping = mapping or {}
    track = TrackMap.from_mapping(mapping["track_map"]) if "track_map" in mapping else TrackMap()
    chargers = ChargerSet.from_mapping(mapping["chargers"]) if "chargers" in mapping else ChargerSet()
    params = (from_mapping(TaskParams, mapping["tasks"], prefix="tasks.") if "tasks" in mapping
              else TaskParams())
    return FleetSetup(track=track, chargers=chargers, params=params)


def default_fleet_file() -> Path:
    """The installed ``share/raps_fleet/config/fleet.yaml``."""
    return share_file("raps_fleet", "config", "fleet.yaml")


def service_fleet_file() -> Path:
    """The installed ``share/raps_fleet/config/service_fleet.yaml``: a service vehicle's task speeds, given
    after :func:`default_fleet_file`."""
    return share_file("raps_fleet", "config", "service_fleet.yaml")


def load_fleet_setup(path: str | Path) -> FleetSetup:
    return fleet_setup(load_parameter_file(path))
