"""How hard the service vehicle can accelerate at each speed: the live drive kept within the engine.

A backward-looking model follows any demanded speed (seed 000 Fig. 3-9): the powertrain computes the engine
torque T_E = T_R + T_T (eq. 3-20) the demand needs and flags it when it exceeds the full-load torque
(``PowertrainState.full_load_exceeded``), but cannot refuse it. The UDDS of a service day asks up to
1.475 m/s², which the van's engine delivers at low speed only. So live mode, which makes its own speed
profile (raps_service.route_drive), keeps each interval's acceleration within this envelope:

    a_max(V) = largest A <= live_drive.accel_mps2 with T_E(V, A) <= margin · T_full(ω_E)

found by bisection on the powertrain itself (its gear choice and kickdown included, the generator off)
on a grid of speeds, and interpolated between them. ``margin`` (0.95, assumption) leaves room for the
interpolation and for the accessory and generator torque a charging interval adds (the generator takes
only what the full load leaves, powertrain.py).
"""
from __future__ import annotations

import numpy as np

from raps_service.powertrain import Powertrain
from raps_service.service_signals import RapsCommand
from raps_service.vehicle_body import VehicleBody

MARGIN = 0.95
_SPEED_STEP_MPS = 0.5
_BISECTIONS = 30


class AccelerationEnvelope:
    """a_max(V) of one vehicle (see the module docstring); ``limit_mps2(speed_mps)``."""

    def __init__(self, body: VehicleBody, powertrain: Powertrain, *, accel_mps2: float, max_speed_mps: float,
                 margin: float = MARGIN) -> None:
        if not 0.0 < margin <= 1.0:
            raise ValueError(f"margin = {margin!r} must be in (0, 1]")
        self.body, self.powertrain, self.margin = body, powertrain, margin
        self.speeds_mps = np.arange(0.0, max_speed_mps + _SPEED_STEP_MPS, _SPEED_STEP_MPS)
        self.accels_mps2 = np.array([self._largest(float(v), accel_mps2) for v in self.speeds_mps])

    def _fits(self, speed_mps: float, accel_mps2: float) -> bool:
        engine = self.powertrain.engine
        out = self.powertrain.account(True, wheel=self.body.demand(speed_mps, accel_mps2),
                                      command=RapsCommand(engine_on=True), dt_s=1.0)
        return out.engine_torque_nm <= self.margin * engine.full_load_torque_nm(out.engine_speed_radps)

    def _largest(self, speed_mps: float, accel_mps2: float) -> float:
        if self._fits(speed_mps, accel_mps2):
            return accel_mps2
        lo, hi = 0.0, accel_mps2
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self._fits(speed_mps, mid) else (lo, mid)
        return lo

    def limit_mps2(self, speed_mps: float) -> float:
        return float(np.interp(speed_mps, self.speeds_mps, self.accels_mps2))
