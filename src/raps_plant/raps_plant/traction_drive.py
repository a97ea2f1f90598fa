"""Traction drive of the APLA100-E: IPM motor, inverter and gearbox in the lockstep (seed 002 eq. 4-5, 15-17).

The machine itself (loss chain, torque envelope, inverter voltage derating, power-limited torque) is
:mod:`raps_plant.drive_machine`, its parameters :mod:`raps_plant.drive_params`. This module is the
component: it turns the supervisor's torque request into the force the vehicle applies and books
the DC power of each interval. The inverter limits the DC power to its peak rating (to its
continuous rating while its filtered load exceeds that).

Conventions: torques, speeds and forces are signed + forward. In forward gear (``DriveCommand.direction``
+1) a positive torque request drives forward and a negative one is a braking request; in reverse (-1)
everything is the mirror image: a negative request drives backwards, a positive one brakes a backward
motion. The step works in the gear's frame (speed and request times the gear s = ±1, so the logic below
is the forward one) and maps torque and force back with s; the friction force is a magnitude. The
gear travels on with the force as ``DriveState.direction`` (vehicle_dynamics.py mirrors the same way).
Braking the drive cannot deliver electrically (envelope, regen power limit, standstill) is handed
to the friction brakes as ``friction_brake_force_n`` at the wheel. The drive never pushes against its
gear. At zero torque the inverter is gated off: no losses are drawn from the bus.
``DriveState.efficiency`` is the propulsion efficiency between wheel and DC bus, gearbox included,
in the direction of the power flow; NaN when idle. Seed 002 eq. 26 as its test measured it (motor
torque and speed, no wheel sensor) is shaft_power_w / dc_power_w (raps_analysis.fig14).
The drive does not apply the pack's discharge limit: the supervisor commands within it.
It caps its force at the adhesion limit μ·share·M·g·cos θ (``adhesion_force_limit_n``, the vehicle's
figure), so the vehicle never has to cap it.

Timing (docs/DESIGN.md, Jacobi lockstep). The DriveState stamped t_k carries two things:
  * the command for the coming interval (t_k, t_{k+1}], over which the vehicle applies it:
    ``torque_nm``, ``torque_limit_nm``, ``tractive_force_n``, ``friction_brake_force_n``, from the
    DriveCommand and Odometry stamped t_{k-1}; ``motor_speed_radps`` is ω(v_{k-1}), the speed the
    envelope and the power limits were evaluated at;
  * the energy account of the interval (t_{k-2}, t_{k-1}], the latest the drive has seen end: the
    vehicle applied over it the force F_{k-2} published at t_{k-2} and moved Δx = x_{k-1} − x_{k-2}
    (Odometry(t_{k-1}) and the position the drive kept from Odometry(t_{k-2})). Its work at the wheel
    is W = F_{k-2}·Δx (F_{k-2}·max(Δx, 0) in the gear's frame for the electric brake, which acts
    against motion in the gear's sense only, vehicle_dynamics.py), the mean speed v̄ = Δx/dt sets the
    motor speed of the loss maps, and
    P_DC = W/(dt·η_t) + L_EM(T_{k-2}, ω̄) + L_inv motoring, W·η_t/dt + L_EM + L_inv generating.
    ``shaft_power_w``, ``dc_power_w``, the three losses, ``efficiency`` and ``mode`` refer to it.
So Σ dc_power_w·dt is the vehicle's tractive work plus the gearbox, motor and inverter losses by
construction, at any step: the electric account lags the command by two steps and no energy is
priced at a speed the force was not applied at. The first two outputs account for no interval (idle).
The power limits are evaluated at ω(v_{k-1}); the interval's actual power differs by the speed change.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from raps_core import signals
from raps_plant.drive_machine import DriveMachine, efficiency_ratio
from raps_plant.drive_params import DriveParams

# Motor speed below which the vehicle is taken as standing [rad/s] (≈ 0.01 km/h at the wheel).
STANDSTILL_SPEED_RADPS = 0.25


@dataclass
class DriveModelState:
    """Caller-owned state: the inverter load filter and what the energy account needs (see module doc).

    At the start of step k: ``acting_*`` were published at t_{k-1} (the vehicle applies them over
    (t_{k-1}, t_k]), ``settling_*`` at t_{k-2} (applied over (t_{k-2}, t_{k-1}], accounted now);
    ``start_position_m`` and ``start_adhesion_n`` are the odometry position at t_{k-2} (NaN before the
    first step) and the vehicle's adhesion cap there, the one it applied the settling force under.
    Torques and forces are + forward; ``*_direction`` is the gear each was commanded in (±1.0).
    """

    inverter_load_w: float = 0.0
    acting_torque_nm: float = 0.0
    acting_force_n: float = 0.0
    settling_torque_nm: float = 0.0
    settling_force_n: float = 0.0
    start_position_m: float = math.nan
    start_adhesion_n: float = math.inf
    acting_direction: float = 1.0
    settling_direction: float = 1.0

    # Written out (not generated) so that mypyc compiles it: see signals.py.
    def __init__(self, inverter_load_w: float = 0.0, acting_torque_nm: float = 0.0,
                 acting_force_n: float = 0.0, settling_torque_nm: float = 0.0,
                 settling_force_n: float = 0.0, start_position_m: float = math.nan,
                 start_adhesion_n: float = math.inf, acting_direction: float = 1.0,
                 settling_direction: float = 1.0) -> None:
        self.inverter_load_w = inverter_load_w
        self.acting_torque_nm = acting_torque_nm
        self.acting_force_n = acting_force_n
        self.settling_torque_nm = settling_torque_nm
        self.settling_force_n = settling_force_n
        self.start_position_m = start_position_m
        self.start_adhesion_n = start_adhesion_n
        self.acting_direction = acting_direction
        self.settling_direction = settling_direction


class TractionDrive(DriveMachine):
    """IPM motor + inverter + gearbox (seed 002 eq. 4-5, 15-17), torque in, force and DC power out."""

    # -- component interface -------------------------------------------------------------------

    def initial_state(self) -> DriveModelState:
        return DriveModelState()

    def initial_output(self, state: DriveModelState) -> signals.DriveState:
        """Parked: the friction brakes hold with the force of a full braking request until the first step."""
        p = self.params
        return signals.DriveState(
            torque_limit_nm=p.motor_max_torque_nm,
            friction_brake_force_n=p.motor_max_torque_nm * p.generating_force_per_nm)

    def step(self, state: DriveModelState, *, drive_command: signals.DriveCommand,
             odometry: signals.Odometry, pack: signals.PackState,
             dt_s: float) -> tuple[DriveModelState, signals.DriveState]:
        """Account the interval just ended and command the next (inputs stamped t_{k-1}, module doc)."""
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s}")
        p = self.params
        mode, shaft_w, wheel_w, dc_w, motor_loss_w, inverter_loss_w = self._interval_account(
            state, odometry.position_m, dt_s)

        # The gear's frame (module doc): every factor s is exactly 1.0 forward.
        gear = -1 if drive_command.direction < 0 else 1
        s = -1.0 if gear < 0 else 1.0
        omega_real = odometry.speed_mps * p.radps_per_mps
        omega = s * omega_real
        request = s * drive_command.torque_request_nm
        power_limit = (p.inverter_peak_power_w if state.inverter_load_w <= p.inverter_continuous_power_w
                       else p.inverter_continuous_power_w)
        envelope = self.envelope_torque_nm(omega) * self.voltage_factor(pack.voltage_v)
        slope = odometry.gradient_permille * 1e-3
        adhesion = p.adhesion_force_limit_n / math.sqrt(1.0 + slope * slope)   # cos(atan(slope))
        moving = abs(omega) > STANDSTILL_SPEED_RADPS
        generating = moving and request * omega < 0.0
        braking_request = request < 0.0

        if generating:
            envelope = min(envelope, adhesion / p.generating_force_per_nm)
            limit = self.generating_limit_nm(envelope, omega,
                                           min(drive_command.regen_power_limit_w, power_limit))
            torque = math.copysign(min(abs(request), limit), request)
        elif braking_request:
            # Standing or rolling back: nothing to regenerate, the friction brakes take it all.
            limit = 0.0
            torque = 0.0
        else:
            # Creeping back below the standstill speed, a forward torque already generates.
            per_nm = p.generating_force_per_nm if omega < 0.0 else p.motoring_force_per_nm
            envelope = min(envelope, adhesion / per_nm)
            limit = self.motoring_limit_nm(envelope, omega, power_limit)
            torque = min(request, limit)

        # The gearbox ratio in the direction the power will flow (wheel -> motor when T·ω < 0).
        if torque * omega < 0.0:
            force = torque * p.generating_force_per_nm
        else:
            force = torque * p.motoring_force_per_nm
        if braking_request:
            friction = max((abs(request) - abs(torque)) * p.generating_force_per_nm, 0.0)
        else:
            friction = 0.0

        torque *= s
        force *= s
        alpha = dt_s / (p.inverter_thermal_time_constant_s + dt_s)
        new_state = DriveModelState(
            inverter_load_w=state.inverter_load_w + alpha * (abs(dc_w) - state.inverter_load_w),
            acting_torque_nm=torque, acting_force_n=force,
            settling_torque_nm=state.acting_torque_nm, settling_force_n=state.acting_force_n,
            start_position_m=odometry.position_m, start_adhesion_n=adhesion,
            acting_direction=s, settling_direction=state.acting_direction)
        output = signals.DriveState(
            mode=mode, torque_nm=torque, torque_limit_nm=limit, motor_speed_radps=omega_real,
            tractive_force_n=force, friction_brake_force_n=friction, shaft_power_w=shaft_w,
            dc_power_w=dc_w, motor_loss_w=motor_loss_w, inverter_loss_w=inverter_loss_w,
            gearbox_loss_w=shaft_w - wheel_w,
            efficiency=math.nan if mode == signals.DriveState.MODE_IDLE else efficiency_ratio(wheel_w, dc_w),
            direction=gear)
        return new_state, output

    # -- internals -------------------------------------------------------------------------------

    def _interval_account(self, state: DriveModelState, position_m: float,
                          dt_s: float) -> tuple[int, float, float, float, float, float]:
        """(mode, shaft, wheel, DC, motor loss, inverter loss) [W] of the interval ending at t_{k-1}."""
        torque = state.settling_torque_nm
        if torque == 0.0 or math.isnan(state.start_position_m):
            return signals.DriveState.MODE_IDLE, 0.0, 0.0, 0.0, 0.0, 0.0
        p = self.params
        # In the gear the settling force was commanded in (module doc).
        s = state.settling_direction
        torque *= s
        dx = s * (position_m - state.start_position_m)
        published = s * state.settling_force_n
        # The force the vehicle applied: its own adhesion cap, at the position the interval started.
        force = min(max(published, -state.start_adhesion_n), state.start_adhesion_n)
        if force != published:
            torque *= force / published
        # The electric brake works against motion in the gear's sense only (vehicle_dynamics.py).
        wheel_w = force * (dx if force > 0.0 or dx > 0.0 else 0.0) / dt_s
        if wheel_w > 0.0:
            shaft_w = wheel_w / p.gearbox_efficiency
        else:
            shaft_w = wheel_w * p.gearbox_efficiency
        if shaft_w > 0.0 or (shaft_w == 0.0 and torque > 0.0):
            mode = signals.DriveState.MODE_MOTORING
        else:
            mode = signals.DriveState.MODE_GENERATING
        motor_loss_w = p.motor_losses.loss_w(torque, dx / dt_s * p.radps_per_mps)
        # The inverter's throughput is its AC (motor) side in both directions.
        inverter_loss_w = p.inverter_losses.loss_w(shaft_w + motor_loss_w)
        return mode, shaft_w, wheel_w, shaft_w + motor_loss_w + inverter_loss_w, motor_loss_w, inverter_loss_w
