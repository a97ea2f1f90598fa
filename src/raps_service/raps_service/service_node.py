"""The base of the service vehicles' lockstep nodes (cycle vehicle, powertrain, supervisor)."""
from __future__ import annotations

from raps_core.parameters import BACKWARD_STEP_S_RANGE
from raps_lockstep.node import LockstepNode


class ServiceNode(LockstepNode):
    """A lockstep node of a backward-looking service vehicle: steps in the backward models' step range
    (the drive cycle's 1 s) and, started bare, takes the service van's parameters."""

    STEP_S_RANGE = BACKWARD_STEP_S_RANGE
    DEFAULT_VEHICLE = "service_van"
