"""Seed 000 eq. 3-34, 3-35, the Willans line's losses: the one implementation both engines use.

    p_L  = p_LG + p_LF                                  (3-34)
    p_LF = k1·(k2 + k3·(S·ω_E)²)·Π_max·√(k4/B)          (3-35)

and in the Willans line p_me = e·p_mf − p_L (3-33). raps_service.willans_engine (the service vehicles' engine
at any speed) and raps_plant.diesel_generator (the genset at its one speed) both take p_L from here, and
declare the friction coefficients of eq. 3-35 with the fields below (one range and description each). Here
because the genset may not import raps_service (tests/test_layout.py: dependencies point one way). Plain
arithmetic: an array of speeds passes through (raps_service.cycle_arrays).
"""
from __future__ import annotations

import math
from typing import Any

from raps_core.parameters import param


def friction_pressure_pa(k1_pa: float, k2: float, k3_s2pm2: float, k4_m: float, boost_pressure_ratio: float,
                         stroke_m: float, bore_m: float, speed_radps: float) -> float:
    """p_LF [Pa] of eq. 3-35 at engine speed ω_E, stroke S and bore B."""
    s_w = stroke_m * speed_radps
    return k1_pa * (k2 + k3_s2pm2 * s_w * s_w) * boost_pressure_ratio * math.sqrt(k4_m / bore_m)


def loss_pressure_pa(gas_exchange_loss_pa: float, k1_pa: float, k2: float, k3_s2pm2: float, k4_m: float,
                     boost_pressure_ratio: float, stroke_m: float, bore_m: float, speed_radps: float) -> float:
    """p_L = p_LG + p_LF [Pa] of eq. 3-34 at ω_E."""
    return gas_exchange_loss_pa + friction_pressure_pa(k1_pa, k2, k3_s2pm2, k4_m, boost_pressure_ratio, stroke_m,
                                                       bore_m, speed_radps)


# The coefficients of eq. 3-35 (the seed's values as defaults), for an engine's parameter dataclass.
def friction_k1_field() -> Any:
    return param(1.44e5, lo=0.0, doc="friction coefficient k1 of eq. 3-35 [Pa]")


def friction_k2_field() -> Any:
    return param(0.46, lo=0.0, doc="friction coefficient k2 of eq. 3-35 [-]")


def friction_k3_field() -> Any:
    return param(9.1e-4, lo=0.0, doc="friction coefficient k3 of eq. 3-35 [s2/m2]")


def friction_k4_field() -> Any:
    return param(0.075, lo=0.0, doc="friction coefficient k4 of eq. 3-35 [m]")


def boost_pressure_ratio_field() -> Any:
    return param(1.0, lo=1.0, hi=5.0, doc="maximum boost pressure ratio Pi_max of eq. 3-35 [-]")
