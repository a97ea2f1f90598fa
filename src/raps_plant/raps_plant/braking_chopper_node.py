"""Braking chopper node: PowerFlow (t_{k-1}), PackState (t_k) → ChopperState (t_k), seed 002 eq. 20-25.

A leaf (``raps_core.graph.NODES``): nothing waits for its output, so it follows the battery within
the step and dissipates what the pack rejected at that step's bus voltage, and under ``raps run``
takes its inputs in batches from the peers' recording tap (docs/DESIGN.md).

Parameters: ``chopper.*`` and ``sim.step_s`` from the vehicle YAML, and for its status
``diagnostics.braking_chopper.*`` (:class:`ChopperStatusParams`). Runs alone against hand-published
inputs and /clock.

Status (:class:`ChopperMonitor`): WARN while the resistor is at or above its temperature limit,
ERROR when rejected power exceeded what the chopper can take (overflow: friction brakes, counted as
a loss) since the last report; dissipating is said at level OK.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from raps_msgs.msg import ChopperState, PackState, PowerFlow

from raps_core import signals
from raps_core.parameters import param, validate
from raps_lockstep import diagnostics
from raps_lockstep.diagnostics import ERROR, OK, WARN, count_text
from raps_lockstep.node import LockstepNode, signal_input, signal_output
from raps_lockstep.node_main import main_of
from raps_plant.braking_chopper import BrakingChopper, ChopperParams
from raps_core.units import J_PER_KWH

STATUS_SECTION = "diagnostics.braking_chopper"


@dataclass(frozen=True)
class ChopperStatusParams:
    """Thresholds of the chopper's status (not of its model: the model does not derate with heat)."""

    # assumption: seed 002 gives no resistor temperature limit; 400 °C, below the several hundred °C
    # steel grid elements are built for, so the warning comes before a real resistor's limit. The
    # model's lumped 20 kJ/K, 0.01 K/W resistor (config/apla100e.yaml) settles at 442 K on the 14.4 kW
    # nominal power of seed 002 Table 5, at 518 K on its 22 kW of continuous braking at -35 per mille.
    resistor_temperature_limit_k: float = param(673.15, lo=200.0, hi=2000.0,
                                                doc="resistor temperature at which the status warns [K]")

    def __post_init__(self) -> None:
        validate(self, STATUS_SECTION + ".")


class ChopperMonitor(diagnostics.Monitor):
    """The resistor's temperature against its limit, and overflow since the last report."""

    ok_message = "OK"

    def __init__(self, limit_k: float, dt_s: float) -> None:
        self.limit_k = limit_k
        self.dt_s = dt_s
        self.overflow_steps = 0
        self.overflow_energy_j = 0.0

    def observe(self, results: tuple, inputs: Mapping[str, Any] | None) -> None:
        overflow = results[0].overflow_power_w
        if overflow > 0.0:
            self.overflow_steps += 1
            self.overflow_energy_j += overflow * self.dt_s

    def report(self, status: diagnostics.Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        chopper = results[0]
        temperature = chopper.resistor_temperature_k
        if temperature >= self.limit_k:
            status.flag(WARN, f"resistor at {temperature:.1f} K, at or above its limit {self.limit_k:g} K")
        if self.overflow_steps:
            status.flag(ERROR, f"rejected power beyond the chopper's rating for "
                               f"{count_text(self.overflow_steps, self.dt_s)}")
        if chopper.active:
            status.flag(OK, f"dissipating {chopper.power_w:.0f} W")
        status.value("resistor_temperature_k", temperature)
        status.value("resistor_temperature_limit_k", self.limit_k)
        status.fields(chopper, "enabled", "active", "power_w", "bus_voltage_v")
        status.value("overflow_steps", self.overflow_steps)
        status.value("overflow_energy_kwh", self.overflow_energy_j / J_PER_KWH)
        status.value("energy_kwh", chopper.energy_j / J_PER_KWH)
        self.overflow_steps = 0


class BrakingChopperNode(LockstepNode):
    """Thin wrapper around :class:`raps_plant.braking_chopper.BrakingChopper`."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "braking_chopper", sections={"chopper": ChopperParams, STATUS_SECTION: ChopperStatusParams},
            inputs=[signal_input("power_flow", "power_flow", PowerFlow, signals.PowerFlow),
                    signal_input("pack", "battery/pack", PackState, signals.PackState,
                                 same_step=True)],
            outputs=[signal_output("chopper/state", ChopperState, signals.ChopperState)],
            **node_kwargs)

    def make_component(self, params: Mapping[str, Any]) -> BrakingChopper:
        return BrakingChopper(params["chopper"])

    def make_monitor(self, params: Mapping[str, Any]) -> ChopperMonitor:
        return ChopperMonitor(params[STATUS_SECTION].resistor_temperature_limit_k, self.dt_s)


main = main_of(BrakingChopperNode)


if __name__ == "__main__":
    raise SystemExit(main())
