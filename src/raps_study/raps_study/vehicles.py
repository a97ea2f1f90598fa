"""Which engine runs a study's vehicle, and the one picklable description of a variant run.

A study names its vehicle (``vehicle: apla100e``); :func:`adapter` gives the :class:`VehicleAdapter`
that knows the vehicle's configuration sections, how a variant's parameters are validated (the
parameter dataclasses' own ranges, through the engine's ``load_config``), how its mission is
resolved, and how a variant runs on a worker. The adapters of the vehicles:

- ``apla100e``: :mod:`raps_study.railway`, engine :mod:`raps_bringup.run.inprocess_engine`;
- ``service_van``, ``service_truck_pto``: :mod:`raps_study.service`, engine ``raps_service.service_engine``.

Parameter names are the configuration's ``section.field`` (as ``--set`` takes them) plus a few that
are not configuration values: ``vehicle``, ``mission.name`` (a mission name or file),
``mission.gradient_permille`` and ``sim.step_s``.
"""
from __future__ import annotations

import functools
import hashlib
import importlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from raps_core.parameters import load_parameter_file

MISSION_NAME = "mission.name"
MISSION_GRADIENT = "mission.gradient_permille"
STEP = "sim.step_s"
VEHICLE = "vehicle"
RUN_INPUTS = (VEHICLE, MISSION_NAME, MISSION_GRADIENT, STEP)
ENGINES = ("inprocess", "graph")


@dataclass(frozen=True)
class RunSpec:
    """Everything a worker needs to run one variant: plain data, small when pickled.

    ``config_path`` None is the vehicle's shipped configuration as installed on the worker; a custom
    configuration file must be readable on every worker (a shared file system). ``mission`` is what
    the vehicle's engine takes: for the APLA100-E the parsed mission document itself, so workers
    need no mission files.
    """

    index: int
    vehicle: str
    config_path: str | None
    overrides: Mapping[str, Mapping[str, Any]]
    mission: Any
    mission_ref: str
    gradient_permille: float | None
    step_s: float | None
    engine: str
    config_hash: str
    work_dir: str | None = None


def canonical_json(value: Any) -> str:
    """The text hashed for a configuration: sorted keys, no whitespace, tuples as lists."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=str, allow_nan=True)


def config_hash(document: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of a variant's full configuration (see :meth:`VehicleAdapter.full_configuration`)."""
    return hashlib.sha256(canonical_json(document).encode()).hexdigest()


@functools.lru_cache(maxsize=16)
def _raw_config(path: str, mtime_ns: int) -> dict[str, Any]:
    return load_parameter_file(path)


def raw_config(path: Path) -> Mapping[str, Any]:
    """The parsed parameter file, read once per file version (a study checks thousands of variants).

    Shared between callers: read it, never change it (:func:`with_overrides` makes a new mapping).
    """
    return _raw_config(str(path), path.stat().st_mtime_ns)


def with_overrides(raw: Mapping[str, Any], overrides: Mapping[str, Mapping[str, Any]]) -> dict[str, Any]:
    """A new configuration mapping with ``{section: {field: value}}`` replaced; ``raw`` is left as it is."""
    merged = dict(raw)
    for section, values in overrides.items():
        merged[section] = {**raw.get(section, {}), **values}
    return merged


def split_inputs(inputs: Mapping[str, Any], run_inputs: tuple[str, ...] = RUN_INPUTS
                 ) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """A variant's inputs as ``({section: {field: value}}, {run input: value})``."""
    overrides: dict[str, dict[str, Any]] = {}
    run: dict[str, Any] = {}
    for name, value in inputs.items():
        if name in run_inputs:
            run[name] = value
        else:
            section, fld = name.split(".", 1)
            overrides.setdefault(section, {})[fld] = value
    return overrides, run


class VehicleAdapter:
    """A vehicle as a study sees it; subclasses bind it to an engine (see the module docstring)."""

    name: str = ""
    package: str = ""          # the package that must be installed for this vehicle
    # The names that are arguments of the run rather than configuration values (split_inputs).
    run_inputs: tuple[str, ...] = RUN_INPUTS
    # Whether `raps run --engine graph` runs this vehicle (graph_args, graph_kpis).
    graph: bool = False

    def engine(self) -> Any:
        raise NotImplementedError

    def config_file(self, config_path: str | Path | None) -> Path:
        """The parameter file a variant starts from."""
        from raps_core.share import vehicle_config
        return vehicle_config(self.name) if config_path is None else Path(config_path)

    def sections(self) -> tuple[str, ...]:
        """The configuration sections a variant may set."""
        raise NotImplementedError

    def check_name(self, name: str) -> None:
        """Refuse a parameter name this vehicle does not read (before any value is checked)."""
        if name in RUN_INPUTS:
            return
        section = name.split(".", 1)[0]
        if section not in self.sections():
            raise ValueError(f"unknown parameter {name}: section {section!r} is not one of the {self.name} "
                             f"configuration's {', '.join(self.sections())} (or {', '.join(RUN_INPUTS)})")

    def check_overrides(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]]) -> None:
        """Build the configuration with ``overrides``: the parameter classes raise on a bad value."""
        raise NotImplementedError

    def check_variant(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]],
                      mission: Any, gradient_permille: float | None, step_s: float | None) -> None:
        """Build the variant's whole configuration as its run will (default: the overridden sections)."""
        self.check_overrides(config_path, overrides)

    def check_run_inputs(self, run: Mapping[str, Any]) -> None:
        """Check ``mission.name``, ``mission.gradient_permille`` and ``sim.step_s`` of a variant."""
        raise NotImplementedError

    def mission(self, ref: Any, base_dir: Path) -> tuple[Any, str]:
        """(what the engine takes, a printable reference) for a study's or a variant's mission."""
        raise NotImplementedError

    def kpi_names(self) -> tuple[str, ...] | None:
        """The KPI keys a run returns, or None when the engine does not declare them."""
        return None

    def configuration(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]],
                      mission: Any, gradient_permille: float | None, step_s: float | None) -> dict[str, Any]:
        """What the configuration hash covers: vehicle, every parameter value, mission, gradient, step."""
        merged = with_overrides(raw_config(self.config_file(config_path)), overrides)
        return {"vehicle": self.name, "config": merged, "mission": mission,
                "gradient_permille": gradient_permille, "step_s": step_s}

    def run(self, spec: RunSpec) -> dict[str, Any]:
        """Run one variant in process on a worker: its KPI dict (raises on failure)."""
        raise NotImplementedError

    def graph_args(self, spec: RunSpec, config: Path, mission: Path) -> list[str]:
        """The `raps run --engine graph` options of a variant (its parameter and mission files written)."""
        raise NotImplementedError(f"--engine graph is not available for vehicle {self.name}")

    def graph_kpis(self, spec: RunSpec, kpis: Mapping[str, Any], run_dir: Path, config: Path) -> dict[str, Any]:
        """The KPIs of a graph run from its JSON and its recording in ``run_dir``."""
        raise NotImplementedError(f"--engine graph is not available for vehicle {self.name}")


# name -> (module, class): imported only when a study names the vehicle, so a study of the
# APLA100-E runs without the service vehicle's package and the other way round.
ADAPTERS: dict[str, tuple[str, str]] = {
    "apla100e": ("raps_study.railway", "Apla100eAdapter"),
    "service_van": ("raps_study.service", "ServiceVehicleAdapter"),
    "service_truck_pto": ("raps_study.service", "ServiceVehicleAdapter"),
}


@functools.lru_cache(maxsize=None)
def adapter(name: str) -> VehicleAdapter:
    """The adapter of a vehicle name; an unknown name lists the known ones."""
    if name not in ADAPTERS:
        raise ValueError(f"vehicle = {name!r} is not one of {{{', '.join(ADAPTERS)}}}")
    module, cls = ADAPTERS[name]
    return getattr(importlib.import_module(module), cls)(name)
