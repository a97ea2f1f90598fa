"""Energy and time of the moves a task is made of, forecast from the vehicle's own parameters.

Drive from x0 to x1 at cruise speed v: the trapezoidal speed profile the supervisor follows (accelerate
at ``supervisor.accel_mps2``, cruise, brake at ``supervisor.decel_mps2``; a move too short to reach v
peaks at v_p = sqrt(2·D·a·b / (a + b))). The wheel force in the direction of travel is

    F = M_eq·dv/dt + R_r + R_a(|v|) + s·R_g(x)          (seed 002 eq. 1-2; s = +1 forward, -1 backward)

with the resistances of :meth:`raps_plant.vehicle_dynamics.VehicleDynamics.resistance_n` and the track's
gradient profile. While F > 0 the drive draws P_dc(T, ω) of :meth:`raps_plant.traction_drive.TractionDrive.dc_power_w`
(motor and inverter losses, seed 002 eq. 4-5 and 19) at T = F·r/(τ·η_t), ω = |v|·τ/r (eq. 15, 17).
While F <= 0 (braking, rolling downhill) nothing is drawn and nothing is credited: the forecast counts
no regenerated energy, which a full pack rejects, so it errs towards refusing a task. The aux base load
and the equipment's running load (``loads.aux_power_w``, ``loads.traction_equipment_power_w``) run all
the while. Standing (work, charging): aux base load plus the step's equipment load.

Energy and SOC: the energy the pack holds between two SOCs at rest is Q·∫OCV(s) ds over them, with the
OCV curve of :class:`raps_bms.battery_pack.BatteryPack` (eq. 9 at i* = 0); its internal loss R·I² (under
1 % at the currents of these moves) is left out. Energies are at the pack terminals, in joules.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from raps_bms.battery_pack import SECONDS_PER_HOUR, BatteryPack, BatteryParams
from raps_bms.bms import BmsParams
from raps_controller.loads import LoadParams
from raps_controller.supervisor import SupervisorParams
from raps_core.parameters import from_mapping
from raps_plant.traction_drive import DriveParams, TractionDrive
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams

from raps_fleet.chargers import Charger
from raps_core.units import J_PER_KWH

# Samples of the acceleration and braking phases (midpoint rule in time); the force varies smoothly
# there, 24 points integrate it to well under 0.1 % of the phase's energy.
_RAMP_SAMPLES = 24
_SOC_GRID_POINTS = 1001

SECTIONS = {"vehicle": VehicleParams, "track": TrackParams, "drive": DriveParams, "battery": BatteryParams,
            "bms": BmsParams, "loads": LoadParams, "supervisor": SupervisorParams}


@dataclass(frozen=True)
class VehicleModel:
    """The parameter sets of one vehicle that a forecast needs (sections of its configuration)."""

    vehicle: VehicleParams = dataclasses.field(default_factory=VehicleParams)
    track: TrackParams = dataclasses.field(default_factory=TrackParams)
    drive: DriveParams = dataclasses.field(default_factory=DriveParams)
    battery: BatteryParams = dataclasses.field(default_factory=BatteryParams)
    bms: BmsParams = dataclasses.field(default_factory=BmsParams)
    loads: LoadParams = dataclasses.field(default_factory=LoadParams)
    supervisor: SupervisorParams = dataclasses.field(default_factory=SupervisorParams)

    @classmethod
    def from_params(cls, params: Mapping[str, Any]) -> "VehicleModel":
        """From parameter objects by section name (``raps_bringup.run.run_config.Config.params``) or
        raw mappings."""
        built: dict[str, Any] = {}
        for section, kind in SECTIONS.items():
            value = params[section]
            built[section] = value if isinstance(value, kind) else from_mapping(kind, value, prefix=section + ".")
        return cls(**built)


@dataclass(frozen=True)
class Leg:
    """Forecast of one move or stand: how long, how far, what it draws from the pack."""

    duration_s: float
    distance_m: float
    energy_j: float             # drawn from the pack at its terminals (traction + loads), >= 0
    traction_energy_j: float = 0.0


class EnergyForecaster:
    """Time and energy of drives and stands, and the SOC they leave, for one vehicle."""

    def __init__(self, model: VehicleModel | None = None) -> None:
        self.model = VehicleModel() if model is None else model
        m = self.model
        self.dynamics = VehicleDynamics(m.vehicle, m.track)
        self.traction = TractionDrive(m.drive)
        self.accel_mps2 = m.supervisor.accel_mps2
        self.decel_mps2 = m.supervisor.decel_mps2
        self.moving_load_w = m.loads.aux_power_w + m.loads.traction_equipment_power_w
        self.aux_power_w = m.loads.aux_power_w
        self.work_load_w = m.loads.aux_power_w
        self._take_pack(m.battery)

    # -- the pack ------------------------------------------------------------------------------

    def _take_pack(self, battery: BatteryParams) -> None:
        """The pack's model, and its stored energy from SOC 0 up to each grid SOC [J]: Q·∫OCV ds (trapezoid
        on a fine grid)."""
        self.pack = BatteryPack(battery)
        soc = np.linspace(0.0, 1.0, _SOC_GRID_POINTS)
        ocv = np.array([self.pack.ocv_v(float(s)) for s in soc])
        steps = 0.5 * (ocv[1:] + ocv[:-1]) * np.diff(soc) * battery.capacity_ah * SECONDS_PER_HOUR
        self._soc_grid = soc
        self._energy_grid = np.concatenate(([0.0], np.cumsum(steps)))

    @property
    def soc_floor(self) -> float:
        """Lowest SOC a task may plan down to: the supervisor's traction floor (DOD 80 % + margin)."""
        return self.model.supervisor.soc_min

    def stored_energy_j(self, soc: float) -> float:
        """Energy the pack holds at rest above SOC 0 [J]."""
        return float(np.interp(min(max(soc, 0.0), 1.0), self._soc_grid, self._energy_grid))

    def available_energy_j(self, soc: float) -> float:
        """Energy above the floor (:attr:`soc_floor`) at ``soc`` [J], >= 0."""
        return max(self.stored_energy_j(soc) - self.stored_energy_j(self.soc_floor), 0.0)

    def soc_after(self, soc: float, energy_out_j: float) -> float:
        """SOC after the pack delivered ``energy_out_j`` (negative: accepted) from ``soc``, in [0, 1]."""
        target = self.stored_energy_j(soc) - energy_out_j
        return float(np.interp(target, self._energy_grid, self._soc_grid))

    # -- moves ---------------------------------------------------------------------------------

    def traction_power_w(self, speed_mps: float, accel_mps2: float, gradient_permille: float,
                         direction: int) -> float:
        """DC power the drive draws at a speed and acceleration along the direction of travel [W], >= 0."""
        res = self.dynamics.resistance_n(abs(speed_mps), gradient_permille)
        force = (self.model.vehicle.equivalent_mass_kg * accel_mps2 + res.rolling_n + res.aero_n
                 + direction * res.grade_n)
        if force <= 0.0 or speed_mps == 0.0:
            return 0.0
        d = self.model.drive
        torque = force / d.motoring_force_per_nm
        return max(self.traction.dc_power_w(torque, abs(speed_mps) * d.radps_per_mps), 0.0)

    def drive(self, from_m: float, to_m: float, speed_mps: float) -> Leg:
        """Forecast of a drive from rest at ``from_m`` to rest at ``to_m`` cruising at ``speed_mps``."""
        if not speed_mps > 0.0:
            raise ValueError(f"speed_mps = {speed_mps!r} must be > 0")
        distance = abs(to_m - from_m)
        if distance == 0.0:
            return Leg(duration_s=0.0, distance_m=0.0, energy_j=0.0)
        return self._move(from_m, to_m, distance, speed_mps)

    def _move(self, from_m: float, to_m: float, distance: float, speed_mps: float) -> Leg:
        """:meth:`drive` over a distance > 0: the trapezoidal profile (see the module docstring)."""
        s = 1 if to_m > from_m else -1
        a, b = self.accel_mps2, self.decel_mps2
        v = min(speed_mps, math.sqrt(2.0 * distance * a * b / (a + b)))
        d_acc, d_dec = v * v / (2.0 * a), v * v / (2.0 * b)
        d_cruise = max(distance - d_acc - d_dec, 0.0)
        t_acc, t_dec, t_cruise = v / a, v / b, d_cruise / v

        traction = 0.0
        dt = t_acc / _RAMP_SAMPLES
        for i in range(_RAMP_SAMPLES):
            t = (i + 0.5) * dt
            x = from_m + s * 0.5 * a * t * t
            traction += self.traction_power_w(a * t, a, self._gradient(x), s) * dt
        x_start = from_m + s * d_acc
        for lo, hi in self._pieces(x_start, x_start + s * d_cruise):
            traction += self.traction_power_w(v, 0.0, self._gradient(0.5 * (lo + hi)), s) * abs(hi - lo) / v
        dt = t_dec / _RAMP_SAMPLES
        x_brake = x_start + s * d_cruise
        for i in range(_RAMP_SAMPLES):
            t = (i + 0.5) * dt
            x = x_brake + s * (v * t - 0.5 * b * t * t)
            traction += self.traction_power_w(v - b * t, -b, self._gradient(x), s) * dt
        duration = t_acc + t_cruise + t_dec
        return Leg(duration_s=duration, distance_m=distance, energy_j=traction + self.moving_load_w * duration,
                   traction_energy_j=traction)

    def stand(self, duration_s: float, equipment_power_w: float = 0.0) -> Leg:
        """Forecast of standing at work for ``duration_s`` with an equipment load on the bus."""
        return Leg(duration_s=duration_s, distance_m=0.0,
                   energy_j=(self.work_load_w + equipment_power_w) * duration_s)

    def charge_power_w(self, charger: Charger) -> float:
        """Net power into the pack at a charger [W] (+ charging): its DC power, less the loads standing.

        The BMS's charge limit (125 A continuous, ~85 kW) does not bind for chargers below it; the taper
        at the voltage ceiling near full is not forecast.
        """
        limit = self.model.battery.nominal_current_a * self.model.battery.nominal_voltage_v
        return min(charger.dc_power_w, limit + self.aux_power_w) - self.aux_power_w

    def charge_time_s(self, charger: Charger, soc_from: float, soc_to: float) -> float:
        """Time to charge from ``soc_from`` to ``soc_to`` at a charger [s]; inf if it cannot gain charge."""
        needed = self.stored_energy_j(soc_to) - self.stored_energy_j(soc_from)
        if needed <= 0.0:
            return 0.0
        net = self.charge_power_w(charger)
        return needed / net if net > 0.0 else math.inf

    def reach_m(self, soc: float, speed_mps: float) -> float:
        """Distance the energy above the floor carries the vehicle cruising on the level at ``speed_mps`` [m]."""
        per_m = (self.traction_power_w(speed_mps, 0.0, 0.0, 1) + self.moving_load_w) / speed_mps
        return self.available_energy_j(soc) / per_m

    # -- internals -----------------------------------------------------------------------------

    def _gradient(self, x_m: float) -> float:
        return self.model.track.gradient_at(x_m)

    def _pieces(self, x0: float, x1: float) -> list[tuple[float, float]]:
        """[x0, x1] cut at the gradient profile's breakpoints, in the direction of travel."""
        lo, hi = min(x0, x1), max(x0, x1)
        cuts = [p for p in self.model.track.profile_position_m if lo < p < hi]
        points = [x0, *(cuts if x1 >= x0 else reversed(cuts)), x1]
        return [(p, q) for p, q in zip(points, points[1:]) if q != p]
