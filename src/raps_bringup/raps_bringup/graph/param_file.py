"""The parameter file the graph's nodes get: the validated configuration, written for rcl to read back.

The orchestrator parses the vehicle YAML once (PyYAML, :mod:`raps_bringup.run.run_config`), validates all
of it, and hands every node this file instead of the original, so the nodes' parser (rcl's YAML
parameter parser, which types a scalar by trying integer, then double, then string) and PyYAML can
never disagree: ``1.0e300`` is a string to PyYAML's YAML 1.1 and a double to rcl, ``010`` an octal 8
to PyYAML and a decimal 10 to rcl. Written here, every value is of its field's type: floats with a
point or an exponent (``repr``, exact), integers as digits, booleans ``true``/``false``, strings
quoted, lists of one element type. A field whose value is its default and cannot be written (an
empty list: rcl cannot type it) is left out, so the node takes the same default.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Mapping

from raps_bringup.run.run_config import Config

FILE_NAME = "parameters.yaml"


def _scalar(value: Any, as_float: bool) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        if as_float or isinstance(value, float):
            number = float(value)
            if not math.isfinite(number):
                raise ValueError(f"{number!r} cannot be handed to a node")
            text = repr(number)
            return text if any(c in text for c in ".e") else text + ".0"
        return str(int(value))
    if isinstance(value, str):
        return json.dumps(value)   # a double-quoted YAML scalar: a string to rcl, whatever it holds
    raise ValueError(f"{value!r} is not a parameter value")


def _is_float_field(field: dataclasses.Field) -> bool:
    annotation = field.type if isinstance(field.type, str) else getattr(field.type, "__name__", "")
    return annotation == "float" or annotation.startswith("tuple[float")


def _value(value: Any, field: dataclasses.Field | None) -> str | None:
    as_float = field is not None and _is_float_field(field)
    if isinstance(value, (tuple, list)):
        if not value:
            return None
        items = [_scalar(v, as_float or any(isinstance(x, float) for x in value)) for v in value]
        return "[" + ", ".join(items) + "]"
    return _scalar(value, as_float)


def section_lines(name: str, obj: Any) -> list[str]:
    """The YAML lines of one parameter dataclass (every init field, in field order)."""
    lines = [f"    {name}:"]
    for field in dataclasses.fields(obj):
        if not field.init:
            continue
        value = getattr(obj, field.name)
        text = _value(value, field)
        if text is None:
            if value != field.default and not (field.default_factory is not dataclasses.MISSING
                                               and value == field.default_factory()):
                raise ValueError(f"{name}.{field.name} = {value!r}: an empty list cannot be handed to "
                                 "a node unless it is the default")
            continue
        lines.append(f"      {field.name}: {text}")
    return lines


def parameter_text(config: Config, run: Mapping[str, Mapping[str, Any]] | None = None) -> str:
    """The whole file: every section of ``config``, then ``sim`` and ``mission`` (``run`` replaces the
    configuration's own run sections)."""
    lines = ["# Written by raps run from the validated vehicle configuration (raps_bringup.graph.param_file).",
             "/**:", "  ros__parameters:"]
    for name, obj in {**config.params, **dict(config.extra or {})}.items():
        lines += section_lines(name, obj)
    run_sections = {"sim": {"step_s": float(config.step_s)}, **dict(config.run or {}), **dict(run or {})}
    run_sections["sim"] = {**run_sections.get("sim", {}), "step_s": float(config.step_s)}
    for name, values in run_sections.items():
        lines.append(f"    {name}:")
        for key, value in values.items():
            text = _value(value, None)
            if text is not None:
                lines.append(f"      {key}: {text}")
    return "\n".join(lines) + "\n"


def write(config: Config, directory: Path, run: Mapping[str, Mapping[str, Any]] | None = None) -> Path:
    """Write :func:`parameter_text` to ``directory/parameters.yaml``; its path."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / FILE_NAME
    path.write_text(parameter_text(config, run), encoding="utf-8")
    return path
