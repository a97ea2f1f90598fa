"""Traction drive node: DriveCommand, Odometry, PackState (t_{k-1}) → DriveState (t_k), seed 002 eq. 4-5.

Parameters: ``drive.*`` and ``sim.step_s`` from the vehicle YAML. Runs alone against hand-published
inputs and /clock.

Status (:class:`DriveMonitor`): WARN when a motoring torque request was cut to the drive's limit
(envelope at the bus voltage, power rating, adhesion) since the last report; regenerative braking cut
to its limit (the friction brakes take the rest, as designed) is said at level OK.
"""
from __future__ import annotations

from typing import Any, Mapping

from nav_msgs.msg import Odometry
from raps_msgs.msg import DriveCommand, DriveState, PackState

from raps_core import cdr, signals
from raps_lockstep import diagnostics
from raps_lockstep.diagnostics import OK, WARN, count_text
from raps_lockstep.node import Input, LockstepNode, signal_input, signal_output
from raps_lockstep.node_main import main_of
from raps_plant.traction_drive import DriveParams, TractionDrive

_MODE_NAMES = {signals.DriveState.MODE_IDLE: "idle", signals.DriveState.MODE_MOTORING: "motoring",
               signals.DriveState.MODE_GENERATING: "generating"}
# A torque this much below the request is cut (not rounding) [Nm].
TORQUE_TOLERANCE_NM = 1e-6


class DriveMonitor(diagnostics.Monitor):
    """Torque requests cut to the drive's limit since the last report."""

    ok_message = "OK"

    def __init__(self, dt_s: float) -> None:
        self.dt_s = dt_s
        self.motoring_limited_steps = 0
        self.regen_limited_steps = 0
        self.request_nm = 0.0

    def observe(self, results: tuple, inputs: Mapping[str, Any] | None) -> None:
        if inputs is None:
            return
        request = inputs["drive_command"].torque_request_nm
        torque = results[0].torque_nm
        self.request_nm = request
        if request > 0.0 and torque < request - TORQUE_TOLERANCE_NM:
            self.motoring_limited_steps += 1
        elif request < 0.0 and torque < 0.0 and torque > request + TORQUE_TOLERANCE_NM:
            self.regen_limited_steps += 1

    def report(self, status: diagnostics.Status, results: tuple, inputs: Mapping[str, Any] | None,
               state: Any) -> None:
        drive = results[0]
        if self.motoring_limited_steps:
            status.flag(WARN, f"torque limited: motoring request cut to the drive's limit for "
                              f"{count_text(self.motoring_limited_steps, self.dt_s)}")
        if self.regen_limited_steps:
            status.flag(OK, f"regenerative braking at its limit for "
                            f"{count_text(self.regen_limited_steps, self.dt_s)} (friction brakes the rest)")
        status.value("mode", _MODE_NAMES.get(drive.mode, str(drive.mode)))
        status.value("torque_request_nm", self.request_nm)
        status.fields(drive, "torque_nm", "torque_limit_nm", "motor_speed_radps", "dc_power_w", "friction_brake_force_n")
        status.value("torque_limited_steps", self.motoring_limited_steps)
        status.value("regen_limited_steps", self.regen_limited_steps)
        self.motoring_limited_steps = self.regen_limited_steps = 0


class TractionDriveNode(LockstepNode):
    """Thin wrapper around :class:`raps_plant.traction_drive.TractionDrive`."""

    MONITOR = DriveMonitor

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "traction_drive", sections={"drive": DriveParams},
            inputs=[signal_input("drive_command", "drive/command", DriveCommand, signals.DriveCommand),
                    Input("odometry", "odom", Odometry, cdr.decode_odometry),
                    signal_input("pack", "battery/pack", PackState, signals.PackState)],
            outputs=[signal_output("drive/state", DriveState, signals.DriveState)],
            **node_kwargs)

    def make_component(self, params: Mapping[str, Any]) -> TractionDrive:
        return TractionDrive(params["drive"])


main = main_of(TractionDriveNode)


if __name__ == "__main__":
    raise SystemExit(main())
