"""A vehicle configuration file read into the models' parameter sets, one per section, validated whole.

The file is a ROS 2 parameter file (``raps_bringup/config/apla100e.yaml``): each section holds the
parameters of one model, named as the fields of its parameter dataclass, plus ``sim.step_s`` and the
default ``mission``. Both engines read it here, with one parser (PyYAML,
``raps_core.parameters.load_parameter_file``), and validate all of it before anything runs: every
section present and a mapping, no unknown section or name, every value of the right type, finite and
in its range (raps_core.parameters), the step in :data:`~raps_core.parameters.STEP_S_RANGE`. A wrong
value names its section, field, value and allowed range. Sections of the tools (``duty_day``,
raps_analysis) may be left out and are validated when present. The node graph then hands its nodes
the values read here (:mod:`raps_bringup.graph.param_file`), never the file itself.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

from raps_analysis.duty_day import DutyDay
from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import BmsParams
from raps_controller.loads import LoadParams
from raps_controller.supervisor import SupervisorParams
from raps_core.parameters import check_step_s, from_mapping, load_parameter_file, refusal
from raps_core.share import vehicle_config
from raps_plant.braking_chopper import ChopperParams
from raps_plant.diesel_generator import GensetParams
from raps_plant.traction_drive import DriveParams
from raps_plant.vehicle_dynamics import TrackParams, VehicleParams

SECTIONS = {"vehicle": VehicleParams, "track": TrackParams, "drive": DriveParams, "chopper": ChopperParams,
            "genset": GensetParams, "battery": BatteryParams, "bms": BmsParams, "loads": LoadParams,
            "supervisor": SupervisorParams}
# Sections a configuration may leave out (their dataclass's defaults apply), used by the tools.
OPTIONAL_SECTIONS = {"duty_day": DutyDay}
# The run sections besides the models': the step, and the default mission of the supervisor.
RUN_SECTIONS = {"sim": {"step_s"}, "mission": {"name", "gradient_permille"}}


@dataclasses.dataclass(frozen=True)
class Config:
    """The parameter sets of one vehicle configuration file, one per section, plus ``sim.step_s``."""

    params: Mapping[str, Any]
    step_s: float
    # The file's run sections as given (``sim``, ``mission``), for the graph's parameter file.
    run: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    # The optional sections the file has (OPTIONAL_SECTIONS), validated.
    extra: Mapping[str, Any] = dataclasses.field(default_factory=dict)


def load_config(path: str | Path | None = None, overrides: Mapping[str, Mapping[str, Any]] | None = None,
                origins: Mapping[tuple[str, str], str] | None = None, override_label: str | None = None) -> Config:
    """Read and validate the vehicle configuration; ``overrides`` replaces single values,
    ``{section: {name: value}}``. ValueError naming the culprit and where its value came from: the
    file, or for an overridden value its ``origins`` entry ((section, name) -> e.g. a mission file)
    or ``override_label`` (e.g. "the command line")."""
    path = vehicle_config() if path is None else Path(path)
    return config_from_mapping(load_parameter_file(path), str(path), overrides, origins, override_label)


def config_from_mapping(raw: Mapping[str, Any], source: str = "<configuration>",
                        overrides: Mapping[str, Mapping[str, Any]] | None = None,
                        origins: Mapping[tuple[str, str], str] | None = None,
                        override_label: str | None = None) -> Config:
    """:func:`load_config` for a parsed ``ros__parameters`` mapping."""
    known = set(SECTIONS) | set(OPTIONAL_SECTIONS) | set(RUN_SECTIONS)
    unknown = sorted(str(name) for name in raw if name not in known)
    if unknown:
        raise ValueError(f"{source}: unknown section(s) {', '.join(unknown)}; known: "
                         f"{', '.join(sorted(known))}")
    if overrides:
        unknown = sorted(set(overrides) - set(SECTIONS) - set(OPTIONAL_SECTIONS))
        if unknown:
            raise ValueError(f"override of unknown section(s) {', '.join(unknown)}; known: "
                             f"{', '.join(sorted(set(SECTIONS) | set(OPTIONAL_SECTIONS)))}")
    def built(section: str, cls: type, base: Mapping[str, Any]) -> Any:
        mapping = dict(base)
        if overrides and section in overrides:
            mapping.update(overrides[section])
        try:
            return from_mapping(cls, mapping, prefix=section + ".")
        except ValueError as err:
            raise refusal(err, section, overrides, source, origins, override_label) from None

    params = {section: built(section, cls, _section(raw, section, source)) for section, cls in SECTIONS.items()}
    extra = {section: built(section, cls, _section(raw, section, source) if section in raw else {})
             for section, cls in OPTIONAL_SECTIONS.items()
             if section in raw or (overrides and section in overrides)}
    run: dict[str, dict[str, Any]] = {}
    for section, names in RUN_SECTIONS.items():
        if section not in raw and section == "mission":
            continue
        mapping = _section(raw, section, source)
        unknown = sorted(str(name) for name in mapping if name not in names)
        if unknown:
            raise ValueError(f"{source}: unknown parameter(s) {', '.join(section + '.' + u for u in unknown)}; "
                             f"known under '{section}.': {', '.join(sorted(names))}")
        run[section] = dict(mapping)
    if "step_s" not in run["sim"]:
        raise ValueError(f"{source}: sim.step_s is missing")
    try:
        step_s = check_step_s(run["sim"]["step_s"])
    except ValueError as err:
        raise ValueError(f"{source}: {err}") from None
    return Config(params=params, step_s=step_s, run=run, extra=extra)


def _section(raw: Mapping[str, Any], section: str, source: str) -> Mapping[str, Any]:
    if section not in raw:
        raise ValueError(f"{source}: section '{section}' is missing")
    mapping = raw[section]
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{source}: section '{section}' must be a mapping of parameters, got "
                         f"{mapping!r}"[:300])
    return mapping
