"""The status a lockstep node publishes on the diagnostics topic (1 Hz of sim time, scheduler.Step.diagnostics).

Each node has a :class:`Monitor`: it sees every step's outputs and inputs (:meth:`Monitor.observe`,
for what happens between two reports, e.g. a limit hit for one step) and writes the status at each
report (:meth:`Monitor.report`): a level (OK, WARN, ERROR), a message saying why, and key/values.
They are published on the absolute :data:`TOPIC` (``/diagnostics``), where diagnostic aggregators
listen, whatever the node's namespace; a recording-tap batch carries them under the graph's name
``raps_core.graph.DIAGNOSTICS_TOPIC``.
The node's status then carries the step, the sim time and the step size first, then the monitor's
values. ``name`` and ``hardware_id`` are the node's fully qualified name (``/v1/battery``), so the
statuses of several vehicles on one ``/diagnostics`` stay apart.

Deterministic values only (sim time, model outputs, counters over steps), so two runs of the same
mission record identical payloads. No rclpy here but the message classes.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from raps_core import cdr, graph
from raps_core.units import J_PER_KWH

NS_PER_S = 1_000_000_000
# Absolute: every vehicle's nodes report on one /diagnostics, told apart by name and hardware_id.
TOPIC = "/" + graph.DIAGNOSTICS_TOPIC.lstrip("/")
OK, WARN, ERROR = 0, 1, 2


def text(value: Any) -> str:
    """A value as a KeyValue holds it: 6 significant digits, ``true``/``false``, ``nan``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.6g}"
    return str(value)


class Status:
    """A node's status being written: the worst level flagged, the reasons, the values in order."""

    def __init__(self) -> None:
        self.level = OK
        self.reasons: list[tuple[int, str]] = []
        self.values: list[tuple[str, str]] = []

    def flag(self, level: int, reason: str) -> None:
        """Raise the level to ``level`` (never lowers it), saying why."""
        self.level = max(self.level, level)
        self.reasons.append((level, reason))

    def value(self, key: str, value: Any) -> None:
        self.values.append((key, text(value)))

    def fields(self, signal: Any, *names: str) -> None:
        """The fields ``names`` of ``signal`` (an output or an input), each a value under its name."""
        for name in names:
            self.values.append((name, text(getattr(signal, name))))

    def message(self, ok_message: str) -> str:
        """The reasons, worst first ("; "-joined), or ``ok_message`` when nothing was flagged."""
        if not self.reasons:
            return ok_message
        return "; ".join(reason for _, reason in sorted(self.reasons, key=lambda r: -r[0]))


class Monitor:
    """What a node reports: by default OK, "stepping", no values of its own.

    ``results`` is the tuple of the component's outputs of the step, ``inputs`` the step's inputs by
    keyword (None at step 0), ``state`` the component's state after the step.
    """

    ok_message = "stepping"

    def observe(self, results: tuple, inputs: Mapping[str, Any] | None) -> None:
        """Every step, before a report that falls on it."""

    def report(self, status: Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        """Write the status of this report (and start counting anew)."""


class OutputFields(Monitor):
    """Always OK: the fields ``names`` of the node's first output, each a value under its name (a node
    whose model cannot fail reports where it is)."""

    ok_message = "OK"

    def __init__(self, *names: str) -> None:
        self.names = names

    def report(self, status: Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        status.fields(results[0], *self.names)


def step_status(name: str, t_ns: int, k: int, dt_s: float, level: int, message: str,
                values: Sequence[tuple[str, str]] = ()) -> bytes:
    """The DiagnosticArray CDR of node ``name`` (fully qualified, also its hardware_id) at step ``k``,
    ``t_ns``: one status, the step, sim time and step first, then ``values``."""
    pairs = [("step", str(k)), ("sim_time_s", f"{t_ns / NS_PER_S:.3f}"), ("step_s", f"{dt_s:g}"), *values]
    return cdr.encode_status_array(t_ns, [(level, name, message, name, pairs)])


def count_text(count: int, dt_s: float) -> str:
    """``count`` steps as a duration, for a reason: "3 steps (0.3 s)"."""
    return f"{count} step{'s' if count != 1 else ''} ({count * dt_s:g} s)"


class UnservedPower:
    """The demand a supervisor's pack left unserved (its PackState input, one step behind): steps and
    peak since the last report, energy since the start; for the supervisors' monitors."""

    def __init__(self, dt_s: float) -> None:
        self.dt_s = dt_s
        self.steps = 0          # since the last report
        self.peak_w = 0.0
        self.energy_j = 0.0     # since the start

    def observe(self, inputs: Mapping[str, Any] | None) -> None:
        if inputs is not None:
            unserved = inputs["pack"].unserved_power_w
            if unserved > 0.0:
                self.steps += 1
                self.peak_w = max(self.peak_w, unserved)
                self.energy_j += unserved * self.dt_s

    def flag(self, status: "Status") -> None:
        """ERROR when a demand went unserved since the last report."""
        if self.steps:
            status.flag(ERROR, f"unserved power for {count_text(self.steps, self.dt_s)}, "
                               f"peak {self.peak_w:.0f} W")

    def values(self, status: "Status", inputs: Mapping[str, Any] | None) -> None:
        status.value("unserved_power_w", inputs["pack"].unserved_power_w if inputs is not None else 0.0)
        status.value("unserved_steps", self.steps)
        status.value("unserved_energy_kwh", self.energy_j / J_PER_KWH)

    def reported(self) -> None:
        """A report went out: the steps and the peak count from here."""
        self.steps = 0
        self.peak_w = 0.0
