"""Backward-looking vehicle body of seed 000 (eq. 3-1 .. 3-8): demanded speed and acceleration to wheel torque.

    ω_Wheel = V_Des / R_Eff                                   (3-1)
    T_Wheel = F_Total · R_Eff                                 (3-2)
    F_Total = F_Drive + F_Drag + F_RR                         (3-3)
    F_Drive = M_Total · A_Des                                 (3-4)
    F_Drag  = ½ · C_D · ρ · V_Des² · A                        (3-5)
    F_RR    = C_RR · M_Total · g · cos α                      (3-6)
    M_Total = M_Veh + M_EES + M_Cargo                         (3-7)
    P_Drive = ω_Wheel · T_Wheel + P_Lost                      (3-8, P_Lost is the driveline's, see powertrain)

The seed's body has no grade force in F_Total (only cos α in F_RR); the grade angle is kept as the seed
writes it, so on a grade only the rolling resistance changes. No rotating-mass allowance: the seed's
F_Drive is M_Total·A_Des. A negative T_Wheel is braking: the driver's brake pedal in the seed's rules.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from raps_core.parameters import param, validate
from raps_service.service_signals import WheelDemand


@dataclass(frozen=True)
class VehicleParams:
    """Vehicle body of seed 000 eq. 3-1 .. 3-7 (see the vehicle configuration for each source)."""

    vehicle_mass_kg: float = param(1574.0, lo=0.0, lo_open=True, doc="M_Veh, curb mass before the EES [kg]")
    cargo_mass_kg: float = param(200.0, lo=0.0, doc="M_Cargo, tools and stock carried [kg]")
    drag_coeff: float = param(0.40, lo=0.0, hi=2.0, lo_open=True, doc="C_D [-]")
    frontal_area_m2: float = param(3.2, lo=0.0, hi=20.0, lo_open=True, doc="A [m2]")
    air_density_kgpm3: float = param(1.2, lo=0.5, hi=1.5, doc="rho [kg/m3]")
    rolling_resistance_coeff: float = param(0.010, lo=0.0, hi=0.05, doc="C_RR [-]")
    effective_tyre_radius_m: float = param(0.32, lo=0.1, hi=1.0, doc="R_Eff [m]")
    gravity_mps2: float = param(9.81, lo=9.7, hi=9.9, doc="g [m/s2]")
    road_grade_rad: float = param(0.0, lo=-0.2, hi=0.2, doc="alpha, road grade angle [rad]")


class VehicleBody:
    """Seed 000 eq. 3-1 .. 3-7 for a given EES mass (M_EES of eq. 3-7, 0 for the vehicle without RAPS)."""

    def __init__(self, params: VehicleParams, ees_mass_kg: float = 0.0) -> None:
        if not ees_mass_kg >= 0.0:
            raise ValueError(f"ees_mass_kg = {ees_mass_kg!r} must be >= 0 (M_EES of seed 000 eq. 3-7)")
        validate(params, "vehicle.")
        self.params = params
        self.ees_mass_kg = ees_mass_kg
        p = params
        self.total_mass_kg = p.vehicle_mass_kg + ees_mass_kg + p.cargo_mass_kg                    # (3-7)
        self.drag_n_per_mps2 = 0.5 * p.drag_coeff * p.air_density_kgpm3 * p.frontal_area_m2
        self.rolling_n = p.rolling_resistance_coeff * self.total_mass_kg * p.gravity_mps2 * math.cos(p.road_grade_rad)

    def demand(self, speed_mps: float, accel_mps2: float) -> WheelDemand:
        """Wheel torque and speed for V_Des = ``speed_mps`` and A_Des = ``accel_mps2``."""
        if speed_mps < 0.0:
            raise ValueError(f"V_Des = {speed_mps!r} m/s: the drive cycle must not reverse")
        r = self.params.effective_tyre_radius_m
        drive = self.total_mass_kg * accel_mps2                                 # (3-4)
        drag = self.drag_n_per_mps2 * speed_mps * speed_mps                    # (3-5)
        # (3-6): a tyre at rest has no rolling resistance to overcome.
        rolling = self.rolling_n if speed_mps > 0.0 else 0.0
        total = drive + drag + rolling                                          # (3-3)
        return WheelDemand(speed_mps=speed_mps, accel_mps2=accel_mps2, wheel_speed_radps=speed_mps / r,  # (3-1)
                           wheel_torque_nm=total * r,                           # (3-2)
                           drive_force_n=drive, drag_force_n=drag, rolling_force_n=rolling)

