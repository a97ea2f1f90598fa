"""Powertrain node: WheelDemand, RapsCommand (t_{k-1}) → PowertrainState, DriveState (t_k).

Seed 000's backward-looking powertrain (engine, bell housing, transmission, final drive, belt or
Transmission Aperture PTO, generator, power electronics), wrapped by :class:`raps_service.powertrain.Powertrain`.
PowertrainState accounts the interval (t_{k-1}, t_k]; DriveState carries the generator's power into the
DC bus as ``dc_power_w`` < 0, the one field raps_bms's battery node reads. Parameters: ``final_drive.*``,
``transmission.*``, ``engine.*``, ``connection.*``, ``generator.*``, ``power_electronics.*`` and ``sim.step_s``.

Status (:class:`PowertrainMonitor`): WARN when the drive cycle asked more than the engine's full-load
torque since the last report (the cycle is not followed there); the engine running and the generator's
mode are said at level OK.
"""
from __future__ import annotations

from typing import Any, Mapping

from raps_msgs.msg import DriveState, PowertrainState as PowertrainStateMsg, RapsCommand as RapsCommandMsg
from raps_msgs.msg import WheelDemand as WheelDemandMsg

from raps_core import signals
from raps_lockstep import diagnostics
from raps_lockstep.diagnostics import OK, WARN, count_text
from raps_lockstep.node import signal_input, signal_output
from raps_lockstep.node_main import main_of
from raps_service import components
from raps_service.service_node import ServiceNode
from raps_service.powertrain import Powertrain
from raps_service.service_signals import (GEN_AUX, GEN_CHARGE, GEN_OFF, GEN_REGEN, PowertrainState, RapsCommand,
                                          WheelDemand)

_GENERATOR_MODES = {GEN_OFF: "off", GEN_REGEN: "regeneration", GEN_CHARGE: "engine charging",
                    GEN_AUX: "feeding the loads"}


class PowertrainMonitor(diagnostics.Monitor):
    """The engine and the generator (outputs: PowertrainState, DriveState); full load exceeded since
    the last report."""

    ok_message = "OK"

    def __init__(self, dt_s: float) -> None:
        self.dt_s = dt_s
        self.full_load_steps = 0
        self.engine_starts = 0

    def observe(self, results: tuple, inputs: Mapping[str, Any] | None) -> None:
        state = results[0]
        if state.full_load_exceeded:
            self.full_load_steps += 1
        if state.engine_started:
            self.engine_starts += 1

    def report(self, status: diagnostics.Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        powertrain = results[0]
        mode = _GENERATOR_MODES.get(powertrain.generator_mode, str(powertrain.generator_mode))
        if self.full_load_steps:
            status.flag(WARN, f"engine at full load: the cycle asked more torque for "
                              f"{count_text(self.full_load_steps, self.dt_s)}")
        if powertrain.engine_on:
            status.flag(OK, "engine on")
        if powertrain.generator_mode != GEN_OFF:
            status.flag(OK, f"generator {mode}, {powertrain.generator_power_w:.0f} W")
        status.fields(powertrain, "gear", "engine_on", "engine_speed_radps", "engine_torque_nm")
        status.value("engine_starts", self.engine_starts)
        status.fields(powertrain, "fuel_rate_kgps")
        status.value("generator_mode", mode)
        status.fields(powertrain, "generator_power_w", "dc_power_w")
        status.value("full_load_exceeded_steps", self.full_load_steps)
        self.full_load_steps = 0


class PowertrainNode(ServiceNode):
    """Thin wrapper around :class:`raps_service.powertrain.Powertrain`."""

    MONITOR = PowertrainMonitor

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "powertrain", sections=components.POWERTRAIN_SECTIONS,
            inputs=[signal_input("wheel_demand", "wheel/demand", WheelDemandMsg, WheelDemand),
                    signal_input("raps_command", "raps/command", RapsCommandMsg, RapsCommand)],
            outputs=[signal_output("powertrain/state", PowertrainStateMsg, PowertrainState, pick=0),
                     signal_output("drive/state", DriveState, signals.DriveState, pick=1)],
            **node_kwargs)

    def make_component(self, params: Mapping[str, Any]) -> Powertrain:
        return components.powertrain(params)


main = main_of(PowertrainNode)


if __name__ == "__main__":
    raise SystemExit(main())
