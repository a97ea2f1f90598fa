"""Braking chopper node: DriveState, PowerFlow, PackState (t_{k-1}) → ChopperState (t_k), seed 002 eq. 20-25.

Parameters: ``chopper.*`` and ``sim.step_s`` from the vehicle YAML. Runs alone against hand-published
inputs and /clock.
"""
from __future__ import annotations

from typing import Any, Mapping

from raps_msgs.msg import ChopperState, DriveState, PackState, PowerFlow

from raps_plant import lockstep, signals
from raps_plant.braking_chopper import BrakingChopper, ChopperParams


class BrakingChopperNode(lockstep.LockstepNode):
    """Thin wrapper around :class:`raps_plant.braking_chopper.BrakingChopper`."""

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(
            "braking_chopper", sections={"chopper": ChopperParams},
            inputs=[lockstep.signal_input("drive_state", "drive/state", DriveState, signals.DriveState),
                    lockstep.signal_input("power_flow", "power_flow", PowerFlow, signals.PowerFlow),
                    lockstep.signal_input("pack", "battery/pack", PackState, signals.PackState)],
            outputs=[lockstep.signal_output("chopper/state", ChopperState, signals.ChopperState)],
            **node_kwargs)

    def make_component(self, params: Mapping[str, Any]) -> BrakingChopper:
        return BrakingChopper(params["chopper"])


def main(args=None) -> int:
    return lockstep.main(BrakingChopperNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
