"""A service-vehicle configuration (raps_bringup/config/service_van.yaml, service_truck_pto.yaml) read into
the models' parameter sets, one per section, and the components built from them.

Same file format and rules as the APLA100-E's (a ROS 2 parameter file, one section per parameter
dataclass, strict names, every value validated with its range); ``sim.step_s`` is the step.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

from raps_core.parameters import BACKWARD_STEP_S_RANGE, from_mapping, load_parameter_file, refusal
from raps_core.share import vehicle_config
from raps_service.connection import Connection, ConnectionParams
from raps_service.driveline import FinalDrive, FinalDriveParams, Transmission, TransmissionParams
from raps_service.ees import EesParams, PackBuild, bms_template, build_pack
from raps_service.five_year import EconomicsParams
from raps_service.generator import Generator, GeneratorParams, PowerElectronicsParams
from raps_service.powertrain import Powertrain
from raps_service.service_day import DayParams
from raps_service.service_supervisor import SupervisorParams
from raps_service.vehicle_body import VehicleBody, VehicleParams
from raps_service.willans_engine import EngineParams, WillansEngine

VEHICLES = ("service_van", "service_truck_pto")
SECTIONS = {"vehicle": VehicleParams, "final_drive": FinalDriveParams, "transmission": TransmissionParams,
            "engine": EngineParams, "connection": ConnectionParams, "generator": GeneratorParams,
            "power_electronics": PowerElectronicsParams, "ees": EesParams, "supervisor": SupervisorParams,
            "day": DayParams, "economics": EconomicsParams}


@dataclasses.dataclass(frozen=True)
class ServiceConfig:
    """The parameter sets of one service-vehicle configuration, the pack built from them, and the step."""

    name: str
    params: Mapping[str, Any]
    pack: PackBuild
    step_s: float

    def replace(self, **sections: Any) -> "ServiceConfig":
        """A copy with whole sections replaced (``ees=EesParams(...)``); the pack is rebuilt."""
        params = {**self.params, **sections}
        return dataclasses.replace(self, params=params, pack=build_pack(params["ees"], params["bms"]))


def config_path(vehicle: str) -> Path:
    """The installed configuration of a service vehicle by name."""
    if vehicle not in VEHICLES:
        raise ValueError(f"vehicle {vehicle!r} is not a service vehicle: one of {', '.join(VEHICLES)}")
    return vehicle_config(vehicle)


def load_config(source: str | Path = "service_van",
                overrides: Mapping[str, Mapping[str, Any]] | None = None,
                origins: Mapping[tuple[str, str], str] | None = None,
                override_label: str | None = None) -> ServiceConfig:
    """Read a configuration by vehicle name or file path; ``overrides`` is ``{section: {name: value}}``.
    ValueError naming the culprit and where its value came from: the file, or for an overridden value
    its ``origins`` entry or ``override_label`` (as :func:`raps_core.parameters.refusal`)."""
    text = str(source)
    # A bare name is a vehicle; anything with a folder or a suffix is a file.
    path = config_path(text) if ("/" not in text and not text.endswith((".yaml", ".yml"))) else Path(source)
    raw = load_parameter_file(path)
    unknown = sorted(set(raw) - set(SECTIONS) - {"bms", "sim"})
    if unknown:
        raise ValueError(f"{path}: unknown section(s) {', '.join(unknown)}")
    overrides = overrides or {}
    bad = sorted(set(overrides) - set(SECTIONS) - {"bms", "sim"})
    if bad:
        raise ValueError(f"overrides name unknown section(s) {', '.join(bad)}")
    params: dict[str, Any] = {}
    for section, cls in SECTIONS.items():
        if section not in raw:
            raise ValueError(f"{path}: section '{section}' is missing")
        try:
            params[section] = from_mapping(cls, {**raw[section], **overrides.get(section, {})},
                                           prefix=section + ".")
        except ValueError as err:
            raise refusal(err, section, overrides, str(path), origins, override_label) from None
    try:
        params["bms"] = bms_template({**raw.get("bms", {}), **overrides.get("bms", {})})
    except ValueError as err:
        raise refusal(err, "bms", overrides, str(path), origins, override_label) from None
    sim = {**raw.get("sim", {}), **overrides.get("sim", {})}
    if "step_s" not in sim:
        raise ValueError(f"{path}: sim.step_s is missing")
    step = sim["step_s"]
    lo, hi = BACKWARD_STEP_S_RANGE
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not lo <= step <= hi:
        raise ValueError(f"{path}: sim.step_s = {step!r} is outside the allowed range [{lo:g}, {hi:g}] "
                         "(simulation step [s]; the drive cycle is sampled at 1 s)")
    step = float(step)
    return ServiceConfig(name=path.stem, params=params, pack=build_pack(params["ees"], params["bms"]), step_s=step)


def build_body(cfg: ServiceConfig, *, baseline: bool = False) -> VehicleBody:
    """The vehicle body with M_EES of the pack (none for the baseline vehicle without RAPS)."""
    return VehicleBody(cfg.params["vehicle"], ees_mass_kg=0.0 if baseline else cfg.pack.mass_kg)


def build_powertrain(cfg: ServiceConfig, *, baseline: bool = False) -> Powertrain:
    """The powertrain; the baseline's generator feeds its loads without the RAPS power electronics."""
    return powertrain_from_sections(cfg.params, baseline=baseline)


# The sections the powertrain is built from (its graph node declares these).
POWERTRAIN_SECTIONS = {name: SECTIONS[name] for name in
                       ("final_drive", "transmission", "engine", "connection", "generator", "power_electronics")}


def powertrain_from_sections(params: Mapping[str, Any], *, baseline: bool = False) -> Powertrain:
    """The powertrain from its parameter sections (POWERTRAIN_SECTIONS), as :func:`build_powertrain`."""
    p = params
    return Powertrain(final_drive=FinalDrive(p["final_drive"]), transmission=Transmission(p["transmission"]),
                      engine=WillansEngine(p["engine"]), connection=Connection(p["connection"]),
                      generator=Generator(p["generator"]),
                      power_electronics_efficiency=1.0 if baseline else p["power_electronics"].efficiency)
