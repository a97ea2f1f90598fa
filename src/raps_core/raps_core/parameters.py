"""Frozen-dataclass parameters with ranges, validated once, named as the ROS parameters are.

A model's parameter dataclass declares each field with :func:`param`, giving its allowed range
and a description with the unit. ``validate(self)`` in ``__post_init__`` raises a ``ValueError``
that names the field, its value and the range; nodes use the same metadata to build
``ParameterDescriptor`` ranges, so the in-process engine and the graph reject the same inputs.

Every number must be finite, at most :data:`MAX_MAGNITUDE` in magnitude and not subnormal, and a
value whose range excludes 0 from below (``lo=0, lo_open=True``: a mass, a capacity, a time
constant) at least :data:`MIN_POSITIVE`, whatever its written range: the models multiply and divide
parameters (a pack's energy is capacity × voltage × 3600, its SOC rate the current over it), and a
value near the float range overflows into inf or a ZeroDivisionError mid-run (and rcl's parameter
parser reads a subnormal number as a string).

The simulation step ``sim.step_s`` has its own range, :data:`STEP_S_RANGE` (:func:`check_step_s`).
"""
from __future__ import annotations

import dataclasses
import math
import re
import sys
from pathlib import Path
from typing import Any, Mapping, Sequence

from raps_core.yaml_reader import (MAX_FILE_BYTES, BoundedLoader, read_text_file,  # noqa: F401
                                  read_yaml)

_INF = math.inf
# assumption: no parameter of these models exceeds 1e12 in its SI unit (the largest in use: a fuel's
# heating value, 4.3e7 J/kg; 1e12 is a 1e8 kg vehicle or a 1 TW drive); products of a few such
# values stay far from the float limit (1.8e308). The smallest positive value in use is 1e-7.
MAX_MAGNITUDE = 1e12
MIN_POSITIVE = 1e-12
# The step [s] both engines accept: up to 0.25 s the energy consumed stays within 1.6 % of the
# 0.05 s result on the 40-minute cycle at every gradient measured (0, +-10, +-35 permille, steps of
# 0.01 s); at 0.3 s it is 3.2 % off at -35 permille, at 1 s 98 % off on the flat (the speed loop, a
# PI tuned at 0.1 s, goes unstable; measured, docs/PERFORMANCE.md "Step size"). Below 1 ms a 2-hour
# mission takes more than 7 million steps.
STEP_S_RANGE = (0.001, 0.25)
# The seed-000 service vehicles' backward-looking models have no speed loop; their step is the drive
# cycle's 1 s sampling (EPA UDDS), and the battery node they share with the APLA100-E takes it too.
BACKWARD_STEP_S_RANGE = (0.001, 1.0)
STEP_PARAMETER = "sim.step_s"


def param(default: Any = dataclasses.MISSING, *, lo: float = -_INF, hi: float = _INF,
          lo_open: bool = False, hi_open: bool = False, doc: str = "",
          choices: Sequence[str] | None = None) -> Any:
    """A dataclass field with an allowed range (or set of choices) and a description with unit."""
    meta = {"lo": lo, "hi": hi, "lo_open": lo_open, "hi_open": hi_open, "doc": doc,
            "choices": tuple(choices) if choices is not None else None}
    if isinstance(default, list):
        # Frozen dataclasses must not share a mutable default between instances.
        frozen = tuple(default)
        return dataclasses.field(default_factory=lambda: frozen, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def range_text(meta: Mapping[str, Any]) -> str:
    """The allowed range of a field as people write it: ``(0, inf)``, ``[0, 1]``, ``{rint, shepherd}``."""
    if meta.get("choices"):
        return "{" + ", ".join(meta["choices"]) + "}"
    left = "(" if meta["lo_open"] else "["
    right = ")" if meta["hi_open"] else "]"
    return f"{left}{meta['lo']:g}, {meta['hi']:g}{right}"


def _in_range(value: float, meta: Mapping[str, Any]) -> bool:
    # Finite only: an infinite mass or capacity is not a vehicle the models can simulate, whatever
    # the written range (an open upper bound is written "inf").
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return False
    if abs(value) > MAX_MAGNITUDE or 0 < abs(value) < sys.float_info.min:
        return False
    if meta["lo_open"] and meta["lo"] == 0 and value < MIN_POSITIVE:
        return False
    lo_ok = value > meta["lo"] if meta["lo_open"] else value >= meta["lo"]
    hi_ok = value < meta["hi"] if meta["hi_open"] else value <= meta["hi"]
    return lo_ok and hi_ok


def validate(obj: Any, prefix: str = "") -> None:
    """Check every field of a parameter dataclass against its declared range or choices."""
    for f in dataclasses.fields(obj):
        if "lo" in f.metadata:
            _check(prefix + f.name, getattr(obj, f.name), f.metadata)


def _check(name: str, value: Any, meta: Mapping[str, Any]) -> None:
    if meta.get("choices"):
        if value not in meta["choices"]:
            raise ValueError(f"{name} = {value!r} is not one of {range_text(meta)}")
        return
    values = value if isinstance(value, (tuple, list)) else (value,)
    for v in values:
        if not _in_range(v, meta):
            raise ValueError(
                f"{name} = {value!r} is outside the allowed range {range_text(meta)}"
                + _why_out_of_range(v, meta)
                + (f" ({meta['doc']})" if meta["doc"] else ""))


def _why_out_of_range(value: Any, meta: Mapping[str, Any]) -> str:
    """The note that explains a refusal the written range does not show."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        if isinstance(value, str) and _NUMBER_TEXT.match(value.strip()):
            return " (a number written as text: quoted?)"
        return f" (a {type(value).__name__}, not a number)" if not isinstance(value, bool) else ""
    if isinstance(value, float) and math.isinf(value):
        return " (finite values only)"
    if isinstance(value, float) and math.isnan(value):
        return " (not a number)"
    if abs(value) > MAX_MAGNITUDE:
        return f" (magnitudes up to {MAX_MAGNITUDE:g} only)"
    if 0 < abs(value) < sys.float_info.min:
        return " (a subnormal number)"
    if meta["lo_open"] and meta["lo"] == 0 and 0 < value < MIN_POSITIVE:
        return f" (a positive quantity of at least {MIN_POSITIVE:g})"
    return ""


COMMAND_LINE = "the command line"


def refusal(err: ValueError, section: str, overrides: Mapping[str, Mapping[str, Any]] | None, source: str,
            origins: Mapping[tuple[str, str], str] | None = None, override_label: str | None = None) -> ValueError:
    """``err`` (a refusal of ``section``) prefixed with where the first ``section.name`` it names took
    its value from: ``source`` (the file) unless ``overrides`` set it, then its ``origins`` entry,
    else ``override_label`` (e.g. :data:`COMMAND_LINE`), else ``source``."""
    where = source
    named = re.search(rf"\b{re.escape(section)}\.(\w+)", str(err))
    if named and named.group(1) in (overrides or {}).get(section, {}):
        where = (origins or {}).get((section, named.group(1))) or override_label or source
    return ValueError(f"{where}: {err}")


def check_step_s(value: Any, name: str = STEP_PARAMETER) -> float:
    """``sim.step_s`` (or ``--step-s``) checked against :data:`STEP_S_RANGE`; the step as a float."""
    lo, hi = STEP_S_RANGE
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= value <= hi:
        raise ValueError(f"{name} = {value!r} is outside the allowed range [{lo:g}, {hi:g}] (simulation "
                         f"step [s]; above {hi:g} s the results do not converge, docs/PERFORMANCE.md)")
    return float(value)


def from_mapping(cls: type, mapping: Mapping[str, Any], prefix: str = "") -> Any:
    """Build parameter dataclass ``cls`` from a mapping, strictly: unknown or missing keys are errors.

    Lists become tuples so the result stays hashable and immutable.
    """
    names = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(mapping) - names)
    if unknown:
        raise ValueError(f"unknown parameter(s) {', '.join(prefix + u for u in unknown)}; "
                         f"known under '{prefix or '/'}': {', '.join(sorted(names))}")
    missing = sorted(n for n in names if n not in mapping and _has_no_default(cls, n))
    if missing:
        raise ValueError(f"missing parameter(s) {', '.join(prefix + m for m in missing)}")
    kwargs = {k: tuple(v) if isinstance(v, list) else v for k, v in mapping.items()}
    # The given values' ranges first, in field order, as validate() in __post_init__ checks them: the
    # classes compiled by mypyc (scripts/setup) check each value's type when they are built, before
    # __post_init__, and take a bool for a float field as 0.0 or 1.0.
    for f in dataclasses.fields(cls):
        if f.name in kwargs and "lo" in f.metadata:
            _check(prefix + f.name, kwargs[f.name], f.metadata)
    # Then the types, as the compiled classes would, so that the interpreted ones (tests) refuse the
    # same values with the same message.
    wrong = _mistyped(cls, kwargs)
    if wrong is not None:
        name, value, expected = wrong
        raise ValueError(f"{prefix}{name} = {value!r} must be {expected}")
    try:
        obj = cls(**kwargs)
    except ValueError as err:
        if prefix and not str(err).startswith(prefix):
            raise ValueError(prefix + str(err)) from None
        raise
    except TypeError as err:
        # Compiled only, for a type the check above does not know (an element of a tuple).
        raise ValueError(f"{prefix[:-1] or cls.__name__}: {err}") from None
    return obj


_TYPES: dict[str, tuple[tuple[type, ...], str]] = {
    "float": ((int, float), "a number"), "int": ((int,), "an integer"), "bool": ((bool,), "true or false"),
    "str": ((str,), "a string"), "tuple": ((tuple,), "a list")}


def _mistyped(cls: type, kwargs: Mapping[str, Any]) -> tuple[str, Any, str] | None:
    """The first (field, value, what it must be) of ``kwargs`` whose value is not of the field's
    annotated type (int for float is fine, bool for a number is not); None if all are."""
    for f in dataclasses.fields(cls):
        # A string under ``from __future__ import annotations``, the type itself once compiled.
        annotation = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", "")
        annotation = annotation.split("[", 1)[0]
        if f.name not in kwargs or annotation not in _TYPES:
            continue
        value = kwargs[f.name]
        expected, words = _TYPES[annotation]
        if not isinstance(value, expected) or (isinstance(value, bool) and annotation != "bool"):
            return f.name, value, words
    return None


def _has_no_default(cls: type, name: str) -> bool:
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    return f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING


_NUMBER_TEXT = re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$|^[-+]?\.?inf$|^\.?nan$",
                          re.IGNORECASE)
# The one YAML reader (bounded, duplicate keys refused, 1e3 a number), re-exported under the names the
# configuration code has always used.
NumberLoader = BoundedLoader


def load_parameter_file(path: str | Path) -> dict[str, Any]:
    """Read a ROS 2 parameter YAML (``/**: ros__parameters: {...}``) into its nested mapping.

    The vehicle configuration is kept in this format so the same file is handed to every node
    with ``--params-file`` and read here by the in-process engine.
    """
    path = Path(path)
    document = read_yaml(path, "parameter file")
    try:
        parameters = document["/**"]["ros__parameters"]
    except (TypeError, KeyError, IndexError):
        raise ValueError(f"{path}: expected a ROS 2 parameter file with '/**: ros__parameters:'") from None
    if not isinstance(parameters, dict):
        raise ValueError(f"{path}: '/**: ros__parameters:' must be a mapping of sections, got "
                         f"{type(parameters).__name__}")
    return parameters


def flatten(mapping: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested mapping to dotted names, as ROS 2 flattens a parameter YAML (``battery.capacity_ah``)."""
    flat: dict[str, Any] = {}
    for key, value in mapping.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, name + "."))
        else:
            flat[name] = value
    return flat
