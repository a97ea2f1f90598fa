"""Speed control of the energy supervisor: a PI with feed-forward (forward model, seed 002 §3), and its tuning.

A traction leg gives a trapezoidal speed reference (accelerate at ``accel_mps2`` to the leg speed,
cruise, brake at ``decel_mps2`` to stop at the leg's end; :func:`raps_controller.mission.leg_profile_s`).
The torque request is

    T = T_ff + K_p e + K_i ∫ e dt,   e = v_ref(t_{k-1}) - v(t_{k-1}),
    T_ff = (M_eq a_ref + M g (C_rr cos θ + sin θ)) · r / (τ η_t)

a PI (seed 002 §3, "integral proportional speed control") around a feed-forward of the reference
acceleration and of the grade and rolling resistance at the measured gradient (Odometry carries it);
a_ref is taken 1.5 steps ahead, where the torque will act (the Jacobi dead time is previewed).
Tuning: with the feed-forward the PI only corrects model error, so it is placed by pole placement
on the plant dv/dt = T τ η_t / (r M_eq): K_p = 2 ζ ω M_eq r/(τ η_t), K_i = ω² M_eq r/(τ η_t), with
ω = ``speed_loop_bandwidth_radps`` and ζ = ``speed_loop_damping``. In the Jacobi lockstep the speed
measured at t_{k-1} is answered by a force acting over (t_{k+1}, t_{k+2}], a dead time of 2.5 steps.
ω = 0.3 rad/s, ζ = 1: crossover 0.62 rad/s, PI phase margin 76° without dead time, 67° at dt = 0.1 s
and 32° at dt = 0.5 s (lag 0.62 rad/s · 2.5 dt); 0.4 rad/s would leave 17° at 0.5 s (6 % overshoot).
Anti-windup: the integrator is frozen while the request is clipped at ±T_max and the error would
drive it further into the limit (conditional integration).

Driving backwards (direction −1) is the mirror image: the reference, its acceleration and the
request are negated, and the rolling resistance, which opposes the motion, changes sign in T_ff
(M g (−C_rr cos θ + sin θ)); gravity keeps its sign (uphill forward pulls backwards either way).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from raps_controller.mission import accel_reference_mps2, speed_reference_mps
from raps_controller.supervisor_params import SupervisorParams


@dataclass(frozen=True)
class PlantConstants:
    """Vehicle and drive values the speed loop needs, computed once from their parameter sets."""

    equivalent_mass_kg: float
    weight_n: float
    rolling_coeff: float
    newton_to_nm: float       # r / (τ η_t): wheel force -> motor torque, motoring direction
    max_torque_nm: float

    @classmethod
    def from_params(cls, vehicle: Any, drive: Any) -> "PlantConstants":
        """``vehicle``, ``drive``: VehicleParams, DriveParams."""
        return cls(equivalent_mass_kg=vehicle.equivalent_mass_kg, weight_n=vehicle.weight_n,
                   rolling_coeff=vehicle.rolling_resistance_coeff,
                   newton_to_nm=drive.wheel_radius_m / (drive.gear_ratio * drive.gearbox_efficiency),
                   max_torque_nm=drive.motor_max_torque_nm)


class SpeedLoop:
    """The speed PI with feed-forward along a leg's trapezoid (module doc)."""

    def __init__(self, params: SupervisorParams, plant: PlantConstants) -> None:
        self.plant = plant
        self.accel_mps2 = params.accel_mps2
        self.decel_mps2 = params.decel_mps2
        k = plant.equivalent_mass_kg * plant.newton_to_nm
        w, z = params.speed_loop_bandwidth_radps, params.speed_loop_damping
        self.kp_nm_per_mps = 2.0 * z * w * k
        self.ki_nm_per_m = w * w * k
        self._ff_accel_nm_per_mps2 = k if params.feedforward else 0.0
        self._ff_resist = 1.0 if params.feedforward else 0.0
        # Grade and rolling resistance as motor torque for the last (gradient, direction) seen.
        self._resist_memo = (math.nan, 0.0, 0.0)

    def resist_nm(self, gradient_permille: float, direction: float = 1.0) -> float:
        """Feed-forward motor torque of grade and rolling resistance at ``gradient_permille``, driving
        in ``direction`` (+1 forward, −1 backward)."""
        memo_gradient, memo_direction, torque = self._resist_memo
        if gradient_permille != memo_gradient or direction != memo_direction:
            c = self.plant
            theta = math.atan(gradient_permille * 1e-3)
            resist_n = c.weight_n * (direction * c.rolling_coeff * math.cos(theta) + math.sin(theta))
            torque = self._ff_resist * resist_n * c.newton_to_nm
            self._resist_memo = (gradient_permille, direction, torque)
        return torque

    def reference_mps(self, leg: tuple[float, float, float, float], t_leg: float) -> float:
        """Speed reference magnitude ``t_leg`` into ``leg``."""
        return speed_reference_mps(t_leg, leg, self.accel_mps2, self.decel_mps2)

    def torque(self, leg: tuple[float, float, float, float], t_leg: float, dt_s: float, speed_mps: float,
               gradient_permille: float, integral_nm: float,
               direction: float = 1.0) -> tuple[float, float, float, float]:
        """(torque request, integrator, speed reference, speed error) ``t_leg`` into ``leg``, for the
        odometry stamped one step earlier."""
        a, d = self.accel_mps2, self.decel_mps2
        c = self.plant
        v_ref = direction * speed_reference_mps(t_leg, leg, a, d)
        # Compare like with like: the measured speed is stamped t_{k-1}. The torque sent now acts
        # on the vehicle over (t_{k+1}, t_{k+2}] (drive, then vehicle), so the feed-forward
        # takes the reference acceleration of that interval.
        error = direction * speed_reference_mps(t_leg - dt_s, leg, a, d) - speed_mps
        a_ref = direction * accel_reference_mps2(t_leg + 1.5 * dt_s, leg, a, d)
        feedforward = (self._ff_accel_nm_per_mps2 * a_ref + self.resist_nm(gradient_permille, direction))
        step_integral = self.ki_nm_per_m * error * dt_s
        unclipped = feedforward + self.kp_nm_per_mps * error + integral_nm + step_integral
        torque = min(max(unclipped, -c.max_torque_nm), c.max_torque_nm)
        integral = integral_nm
        if torque == unclipped or (unclipped > 0.0) != (error > 0.0):
            integral += step_integral
        return torque, integral, v_ref, error
