"""The node parameter file of a service-vehicle graph run, written from a loaded configuration.

The graph's nodes read ROS 2 parameters (``--params-file``), one section per parameter dataclass. A
service configuration (service_van.yaml) has no ``battery`` section and only the sensor and filter part
of ``bms``: the pack's raps_bms parameters are derived from ``ees`` and the Table 3-1 unit (ees.py). So the
file the nodes get is written from the configuration as loaded (overrides applied): every section of
it, ``battery`` and the full ``bms`` of the built pack (what raps_bms's battery node, unchanged, needs),
and ``sim.step_s``. The values are the dataclasses' own, so every node builds exactly the parameter set
the in-process engine uses (:func:`sections` round-trips through ``from_mapping``).
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

from raps_service.service_config import SECTIONS, ServiceConfig, load_config


def values(params: Any) -> dict[str, Any]:
    """The init fields of a parameter dataclass as ROS parameter values.

    A float field is written as a float (an integer in YAML would make it a ROS integer), a tuple as a
    list of floats (a ROS array has one element type); an empty list has no ROS type, so it is refused.
    """
    out: dict[str, Any] = {}
    for f in dataclasses.fields(params):
        if not f.init:
            continue
        value = getattr(params, f.name)
        if isinstance(value, tuple):
            if not value:
                raise ValueError(f"{type(params).__name__}.{f.name}: an empty list cannot be a ROS parameter")
            value = [float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v for v in value]
        elif f.type in ("float", float) and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        out[f.name] = value
    return out


def sections(cfg: ServiceConfig) -> dict[str, dict[str, Any]]:
    """Every section a service node reads, by name (see the module docstring)."""
    out = {name: values(cfg.params[name]) for name in SECTIONS}
    out["battery"] = values(cfg.pack.battery)
    out["bms"] = values(cfg.pack.bms)
    out["sim"] = {"step_s": float(cfg.step_s)}
    return out


def vehicle_sections(vehicle: str) -> dict[str, dict[str, Any]]:
    """The node parameters of the shipped service vehicle ``vehicle``: what a node started bare takes
    (entry point ``raps.node_parameters``, raps_lockstep.vehicle_defaults)."""
    return sections(load_config(vehicle))


def _scalar(value: Any) -> str:
    """A value as rcl's YAML parser reads it back with its type (it tries integer, double, string, in order,
    where PyYAML's YAML 1.1 differs: ``1e5`` is a string to PyYAML)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{value!r} cannot be a ROS parameter")
        text = repr(value)
        return text if any(c in text for c in ".e") else text + ".0"
    if isinstance(value, str):
        return json.dumps(value)   # double-quoted: a string to rcl, whatever it holds
    raise ValueError(f"{value!r} is not a parameter value")


def write(cfg: ServiceConfig, path: str | Path, source: str = "") -> Path:
    """Write the node parameter file of ``cfg`` to ``path`` (``/**: ros__parameters:``); its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"# Node parameters of a {cfg.name} graph run, written by raps_service.node_parameters"
             + (f" from {source}" if source else "") + ".",
             "# battery and bms: derived from ees and the Table 3-1 unit (raps_service.ees.build_pack); the",
             "# sources of every value are in the configuration.", "/**:", "  ros__parameters:"]
    for section, mapping in sections(cfg).items():
        lines.append(f"    {section}:")
        for name, value in mapping.items():
            text = "[" + ", ".join(_scalar(v) for v in value) + "]" if isinstance(value, list) else _scalar(value)
            lines.append(f"      {name}: {text}")
    path.write_text("\n".join(lines) + "\n")
    return path
