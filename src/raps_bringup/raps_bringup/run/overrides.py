"""Parameter overrides of the command line, as ROS's ``-p``: ``--set section.field=VALUE`` and ``--initial-soc``.

A value is read as a YAML scalar or flow list with the parser of the vehicle files
(:func:`raps_core.yaml_reader.parse_yaml`: ``1e3`` is a number, ``[1, 2]`` a list, ``true`` a
boolean), then validated with the whole configuration exactly as if the file held it, so a wrong
value names the parameter, the value and its range (exit status 2 at the command line).

Precedence, lowest first: the vehicle configuration file, the mission's own ``overrides`` (what its
scenario needs), ``--set`` in the order given (a later one wins), ``--initial-soc``.
"""
from __future__ import annotations

import argparse
from typing import Any, Iterable, Mapping

from raps_core.yaml_reader import parse_yaml

INITIAL_SOC = ("battery", "initial_soc")
SERVICE_INITIAL_SOC = ("ees", "initial_soc")     # the seed-000 service vehicles' RAPS pack

Overrides = dict[str, dict[str, Any]]


def parse_assignment(text: str) -> tuple[str, str, Any]:
    """``section.field=VALUE`` -> (section, field, value); ValueError saying what is wrong."""
    name, sep, raw = text.partition("=")
    name = name.strip()
    section, dot, field = name.partition(".")
    if not sep or not dot or not section or not field or "." in field:
        raise ValueError(f"--set {text!r}: write it section.field=VALUE, e.g. --set battery.initial_soc=0.5")
    if not raw.strip():
        raise ValueError(f"--set {text!r}: no value after '='")
    value = parse_yaml(raw, f"--set {text!r}")
    if isinstance(value, list):
        if not all(isinstance(v, (int, float, bool, str)) for v in value):
            raise ValueError(f"--set {text!r}: a list value may hold numbers, booleans or strings only")
    elif not isinstance(value, (int, float, bool, str)):
        raise ValueError(f"--set {text!r}: the value must be a number, true/false, a string or a list")
    return section, field, value


def merge(*layers: Mapping[str, Mapping[str, Any]] | None) -> Overrides:
    """Overrides layered in order: a later layer's value wins."""
    out: Overrides = {}
    for layer in layers:
        for section, values in (layer or {}).items():
            out.setdefault(section, {}).update(values)
    return out


def labelled(layer: Mapping[str, Mapping[str, Any]] | None, label: str) -> dict[tuple[str, str], str]:
    """Every (section, field) of ``layer`` -> ``label``: where a refused value came from
    (``load_config(origins=...)``)."""
    return {(section, field): label for section, values in (layer or {}).items() for field in values}


def from_assignments(assignments: Iterable[str]) -> Overrides:
    """The ``--set`` values in their order (a later one wins)."""
    out: Overrides = {}
    for text in assignments:
        section, field, value = parse_assignment(text)
        out.setdefault(section, {})[field] = value
    return out


def of(assignments: Iterable[str], soc: float | None = None, initial_soc: tuple[str, str] = INITIAL_SOC
       ) -> Overrides:
    """``--set`` (``assignments``) and ``--initial-soc`` (``soc``, None: not given) of a command line;
    ``initial_soc``: the parameter ``--initial-soc`` sets (the service vehicles': ``ees.initial_soc``)."""
    out = from_assignments(assignments)
    if soc is not None:
        out.setdefault(initial_soc[0], {})[initial_soc[1]] = soc
    return out


def _soc(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number in [0, 1], got {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"battery.initial_soc must be in [0, 1], got {text}")
    return value


def add_arguments(parser: argparse.ArgumentParser, *, initial_soc: bool = True) -> None:
    """Add ``--set`` (repeatable) and, with ``initial_soc``, ``--initial-soc`` to ``parser``."""
    parser.add_argument("--set", action="append", default=[], metavar="SECTION.FIELD=VALUE",
                        help="override one parameter of the vehicle configuration, e.g. "
                             "--set genset.rated_power_w=0 (repeatable; validated like the file; a "
                             "later --set wins, and every --set wins over the mission's own overrides)")
    if initial_soc:
        parser.add_argument("--initial-soc", type=_soc, default=None, metavar="X",
                            help="the pack's start SOC in [0, 1]: shorthand for --set "
                                 "battery.initial_soc=X (wins over --set)")
