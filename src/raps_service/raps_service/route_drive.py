"""The drive cycle of live mode: the speed a service vehicle is asked to drive along its route, step by step.

Seed 000's vehicle is backward-looking (Fig. 3-9): a desired speed drives it, and the body, the driveline,
the engine and the generator follow exactly (eq. 3-1 .. 3-36). In a service day that speed is the UDDS;
in live mode (``raps run --live --vehicle service_van``) it is made here from a command, "drive to this
position at this speed": a discrete speed profile sampled at t_k = k·dt, with the body's convention for
interval k (service_day: V_Des the mean of its end speeds, A_Des their difference over dt), so that the
interval covers 0.5·(v_k + v_k+1)·dt along the route.

Each step takes the largest next speed u that

- keeps to the commanded speed and to ``max_speed_mps``, and accelerates by at most ``accel_mps2``·dt
  and by what the engine gives at that speed (raps_service.traction_limit),
- still lets the vehicle stop at the target: the distance left after the interval is at least the
  shortest stop from u braking at ``decel_mps2`` (:func:`stopping_distance_m`).

The shortest stop from u brakes u, u − b·dt, u − 2b·dt, ... and ends at rest within the step after
the last whole decrement; once it binds, the profile follows it and stands exactly at the target
(a stop shorter than it can always be stretched by driving slower). Braking never asks more than
``decel_mps2`` except when a new target lies closer than the stop from the present speed: then the
vehicle brakes at ``decel_mps2`` past it and comes back (:class:`raps_service.live_vehicle.LiveVehicle`).

The limits are the vehicle's own driving as seed 000 models it: the UDDS (data/udds.csv), the cycle
the service vehicle's day is made of, accelerates and brakes at up to 1.475 m/s² and peaks at
25.35 m/s; at speed the van's engine gives less, and the profile keeps to that (a demand beyond the
full-load torque would be flagged by the powertrain, PowertrainState.full_load_exceeded).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from raps_core.parameters import param, validate

# Bisection steps for the next speed: the interval [0, cap] halved 50 times is below 1e-13 m/s.
_BISECTIONS = 50
# Distances and speeds below these are rounding: the target is reached, the vehicle stands [m, m/s].
ARRIVED_M = 1e-6
_SPEED_EPS_MPS = 1e-9


@dataclass(frozen=True)
class LiveDriveParams:
    """How the service vehicle drives in live mode (section ``live_drive``)."""

    accel_mps2: float = param(1.475, lo=0.0, lo_open=True, hi=5.0,
                              doc="largest acceleration [m/s2]; derived: the UDDS's largest, 3.3 mph/s")
    decel_mps2: float = param(1.475, lo=0.0, lo_open=True, hi=10.0,
                              doc="largest service deceleration [m/s2]; derived: the UDDS's largest, 3.3 mph/s")
    max_speed_mps: float = param(25.35, lo=0.0, lo_open=True, hi=60.0,
                                 doc="top speed a command may ask [m/s]; derived: the UDDS's top speed, 56.7 mph")
    stop_speed_mps: float = param(0.05, lo=0.0, lo_open=True, hi=1.0,
                                  doc="at or below this speed the vehicle stands [m/s]; as the APLA100-E's "
                                      "supervisor.stop_speed_mps")
    initial_position_m: float = param(0.0, lo=-1e7, hi=1e7,
                                      doc="where the vehicle stands along its route at the start [m]")

    def __post_init__(self) -> None:
        validate(self, "live_drive.")


def stopping_distance_m(speed_mps: float, decel_mps2: float, dt_s: float) -> float:
    """The shortest distance in which a profile at ``speed_mps`` at t_k comes to rest, braking by at most
    ``decel_mps2``·dt a step: samples u, u − b·dt, ..., u − m·b·dt (the last one still > 0), then 0, each
    interval covering the mean of its end speeds times dt [m]."""
    if speed_mps <= 0.0:
        return 0.0
    drop = decel_mps2 * dt_s
    m = max(math.ceil(speed_mps / drop - 1e-12) - 1, 0)
    inner = m * speed_mps - drop * m * (m + 1) / 2.0          # the samples after u, before 0
    return dt_s * (0.5 * speed_mps + inner)


AccelLimit = Callable[[float], float]


def next_speed_mps(speed_mps: float, remaining_m: float, cruise_mps: float, params: LiveDriveParams,
                   dt_s: float, accel_limit: AccelLimit | None = None) -> float:
    """The speed at t_k+1 of a vehicle at ``speed_mps`` at t_k with ``remaining_m`` (>= 0) to go to its
    stop, cruising at up to ``cruise_mps`` (see the module docstring). ``accel_limit(V)``: the most the
    engine gives at the interval's mean speed V [m/s2] (raps_service.traction_limit), if less."""
    if remaining_m < 0.0:
        raise ValueError(f"remaining_m = {remaining_m!r} must be >= 0")
    v, b = max(speed_mps, 0.0), params.decel_mps2
    a = params.accel_mps2
    if accel_limit is not None:
        a = min(a, accel_limit(v))
        a = min(a, accel_limit(v + 0.5 * a * dt_s))          # at the interval's mean speed
    cap = max(min(cruise_mps, params.max_speed_mps, v + a * dt_s), 0.0)

    def fits(u: float) -> bool:
        return remaining_m - 0.5 * (v + u) * dt_s >= stopping_distance_m(u, b, dt_s) - 1e-9

    if remaining_m <= ARRIVED_M and v <= b * dt_s:
        return 0.0
    if fits(cap):
        return cap
    floor_mps = max(v - b * dt_s, 0.0)
    if not fits(floor_mps):
        return floor_mps                       # closer than the shortest stop: brake at the limit
    lo, hi = floor_mps, cap
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if fits(mid):
            lo = mid
        else:
            hi = mid
    return lo if lo > _SPEED_EPS_MPS else 0.0


def profile_mps(distance_m: float, cruise_mps: float, params: LiveDriveParams, dt_s: float,
                accel_limit: AccelLimit | None = None, max_steps: int = 1_000_000) -> list[float]:
    """The speeds v_0 = 0, v_1, ..., v_n = 0 of a drive from rest over ``distance_m`` (>= 0) to rest."""
    if not cruise_mps > 0.0:
        raise ValueError(f"cruise_mps = {cruise_mps!r} must be > 0")
    speeds, covered = [0.0], 0.0
    for _ in range(max_steps):
        v = speeds[-1]
        left = max(distance_m - covered, 0.0)
        if left <= ARRIVED_M and v == 0.0:
            return speeds
        u = next_speed_mps(v, left, cruise_mps, params, dt_s, accel_limit)
        if u == 0.0 and v == 0.0:
            return speeds                      # nothing left a step can cover
        covered += 0.5 * (v + u) * dt_s
        speeds.append(u)
    raise ValueError(f"a drive of {distance_m:g} m did not end within {max_steps} steps")
