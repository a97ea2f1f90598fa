"""The task forecast and the VDA 5050 factsheet of a seed-000 service vehicle (service_van, service_truck_pto).

The same interface as :class:`raps_fleet.forecast.EnergyForecaster` (the task plan, the task manager and
the VDA 5050 agent use nothing else), on the service vehicle's own models:

- drive: the speed profile the live vehicle drives (:func:`raps_service.route_drive.profile_mps` within
  the engine's acceleration envelope, raps_service.traction_limit: the same steps, so the forecast time
  is the driven one); the engine drives the wheels, so the pack
  delivers only the driving auxiliary load ``day.driving_aux_power_w`` for that time. What the
  generator returns (regeneration, engine charging by seed 000's rules) is not counted: the forecast
  errs towards refusing a task, as the APLA100-E's does.
- work: standing at a work site, the work site's auxiliaries ``day.work_site_aux_power_w`` (seed 000)
  plus the step's equipment load; the engine off (unless the low-SOC rule starts it: not counted).
- charge: seed 000 Fig. 3.1's plug-in charging: the charger's DC power within the pack's rated charge
  power (nominal current × nominal voltage of the Table 3-1 pack), less the stand-by load
  (the driving auxiliaries, raps_service.live_supervisor).
- SOC <-> energy: the pack's OCV curve, as for the APLA100-E; the floor a task plans down to is the
  pack's SOC floor (1 − the Table 3-1 acceptable DOD), the low alarm the supervisor's low-level
  threshold (floor + ``supervisor.soc_low_above_floor``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import BmsParams
from raps_core.parameters import from_mapping
from raps_service.service_config import POWERTRAIN_SECTIONS, SECTIONS as SERVICE_SECTIONS, powertrain_from_sections
from raps_service.ees import build_pack
from raps_service.route_drive import LiveDriveParams, profile_mps
from raps_service.traction_limit import AccelerationEnvelope
from raps_service.vehicle_body import VehicleBody

from raps_fleet import vda5050
from raps_fleet.forecast import EnergyForecaster, Leg
from raps_fleet.tasks import TaskParams

# The parameter sections of a service vehicle's node parameter file the forecast reads.
SECTIONS: dict[str, type] = {"vehicle": SERVICE_SECTIONS["vehicle"], "ees": SERVICE_SECTIONS["ees"], "bms": BmsParams,
                             "supervisor": SERVICE_SECTIONS["supervisor"], "day": SERVICE_SECTIONS["day"],
                             **POWERTRAIN_SECTIONS, "live_drive": LiveDriveParams}
# The service configurations step at the UDDS's own 1 s (sim.step_s); the profile is forecast at it.
STEP_S = 1.0

# What the factsheet states of each vehicle: (series name, description, length, width, height [m], the
# largest total mass [kg]) from its configuration and its URDF (raps_description/urdf/<name>.urdf).
SERIES = {
    "service_van": ("Service van (RAPS, seed 000)",
                    "2010 Ford Transit Connect Cargo XL class van with a 12 V RAPS pack charged by a belt "
                    "generator (seed 000 Figs 3.2-3.3)", 4.587, 1.80, 2.02,
                    # [Autowire] curb 1 574 kg + Ford's quoted 1 600 lb (726 kg) payload
                    1574.0 + 726.0),
    "service_truck_pto": ("Service truck (RAPS, seed 000)",
                          "F-550 class chassis cab with a service body and a 12 V RAPS pack charged by a "
                          "Transmission Aperture PTO generator (seed 000 Figs 3.4-3.7)", 5.51, 2.40, 2.40,
                          # [F550axle] GVWR 19 500 lb
                          8845.0),
}


@dataclass(frozen=True)
class FleetLimits:
    """What the task manager and the VDA 5050 agent read as ``model.supervisor`` of any vehicle."""

    soc_min: float                  # the floor tasks plan down to, batteryEmpty at or below [-]
    soc_low: float                  # batteryLow below [-]
    stop_speed_mps: float
    accel_mps2: float
    decel_mps2: float


@dataclass(frozen=True)
class ServiceVehicleModel:
    """The parameter sets of one service vehicle that the forecast and the factsheet need."""

    name: str
    vehicle: Any
    ees: Any
    bms_template: BmsParams
    rules: Any                       # raps_service SupervisorParams (the node file's ``supervisor``)
    day: Any
    live_drive: LiveDriveParams = field(default_factory=LiveDriveParams)
    powertrain_sections: Mapping[str, Any] | None = None    # POWERTRAIN_SECTIONS: the acceleration envelope
    step_s: float = STEP_S
    battery: BatteryParams = field(init=False)
    bms: BmsParams = field(init=False)
    supervisor: FleetLimits = field(init=False)
    pack_mass_kg: float = field(init=False)

    def __post_init__(self) -> None:
        if self.name not in SERIES:
            raise ValueError(f"vehicle_kind = {self.name!r} is not a service vehicle: one of {', '.join(SERIES)}")
        pack = build_pack(self.ees, self.bms_template)
        d = self.live_drive
        object.__setattr__(self, "battery", pack.battery)
        object.__setattr__(self, "bms", pack.bms)
        object.__setattr__(self, "pack_mass_kg", pack.mass_kg)
        object.__setattr__(self, "supervisor", FleetLimits(
            soc_min=pack.soc_floor, soc_low=self.rules.thresholds(pack.soc_floor)[0],
            stop_speed_mps=d.stop_speed_mps, accel_mps2=d.accel_mps2, decel_mps2=d.decel_mps2))

    @classmethod
    def from_params(cls, name: str, params: Mapping[str, Any]) -> "ServiceVehicleModel":
        """From parameter objects (or raw mappings) by section name (:data:`SECTIONS`)."""
        built = {s: params[s] if isinstance(params[s], kind) else from_mapping(kind, params[s], prefix=s + ".")
                 for s, kind in SECTIONS.items() if s in params}
        powertrain = {k: built[k] for k in POWERTRAIN_SECTIONS} if all(k in built for k in POWERTRAIN_SECTIONS) else None
        return cls(name, built["vehicle"], built["ees"], built["bms"], built["supervisor"], built["day"],
                   built.get("live_drive", LiveDriveParams()), powertrain)

    def factsheet(self, headers: vda5050.Headers, *, params: TaskParams, **limits: Any) -> dict[str, Any]:
        """Topic factsheet (§6.15) of this vehicle: the APLA100-E's with what this vehicle really has."""
        message = vda5050.factsheet(headers, model=_AplaShape(self), params=params, **limits)
        series, description, length, width, height, gross_kg = SERIES[self.name]
        b = self.battery
        pack_kwh = b.capacity_ah * b.nominal_voltage_v / 1000.0
        pack = (f"RAPS pack {self.ees.pack} x {self.ees.parallel_rows} rows, {b.capacity_ah:g} Ah, "
                f"{b.nominal_voltage_v:g} V nominal ({pack_kwh:.2f} kWh; seed 000 Table 3-1), plug-in charging "
                "(seed 000 Fig. 3.1)")
        d = self.live_drive
        laden_kg = self.vehicle.vehicle_mass_kg + self.vehicle.cargo_mass_kg + self.pack_mass_kg
        message["typeSpecification"] = {
            "seriesName": series,
            "seriesDescription": f"{description}, simulated by RAPS (backward-looking, seed 000); a road vehicle "
                                 "driven along its route either way (it turns round to go back; agvKinematic "
                                 "has no steered-axle value: THREEWHEEL, the nearest); " + pack
                                 + f"; orders driven at most at speedMax {params.max_speed_mps:g} m/s",
            "agvKinematic": "THREEWHEEL", "agvClass": "CARRIER",
            "maxLoadMass": max(gross_kg - laden_kg, 0.0),
            # assumption: satellite positioning along a surveyed route, nearest to natural-feature localisation
            "localizationTypes": ["NATURAL"],
            "navigationTypes": ["VIRTUAL_LINE_GUIDED"],
        }
        message["physicalParameters"] = {
            "speedMin": d.stop_speed_mps, "speedMax": params.max_speed_mps,
            "accelerationMax": d.accel_mps2, "decelerationMax": d.decel_mps2,
            "heightMax": height, "width": width, "length": length,
        }
        message["agvGeometry"] = {"envelopes2d": [{
            "set": "mechanical", "description": f"raps_description/urdf/{self.name}.urdf: {length:g} m x {width:g} m",
            "polygonPoints": [{"x": sx * length / 2.0, "y": sy * width / 2.0}
                              for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]}]}
        message["vehicleConfig"] = {"versions": [{"key": "vda5050", "value": vda5050.VERSION},
                                                 {"key": "raps_fleet", "value": "0.1.0"},
                                                 {"key": "vehicle", "value": self.name},
                                                 {"key": "battery", "value": pack}]}
        return message


@dataclass(frozen=True)
class _AplaShape:
    """The fields vda5050.factsheet reads of an APLA100-E model, from a service vehicle (then replaced)."""

    model: ServiceVehicleModel

    @property
    def battery(self) -> Any:
        return self.model.battery

    @property
    def supervisor(self) -> FleetLimits:
        return self.model.supervisor

    @property
    def drive(self) -> Any:
        top = self.model.live_drive.max_speed_mps
        return _Drive(motor_max_speed_radps=top, radps_per_mps=1.0)

    @property
    def vehicle(self) -> Any:
        return _Mass(self.model.vehicle.vehicle_mass_kg)


@dataclass(frozen=True)
class _Drive:
    motor_max_speed_radps: float
    radps_per_mps: float


@dataclass(frozen=True)
class _Mass:
    mass_kg: float


class ServiceForecaster(EnergyForecaster):
    """Time and energy of drives and stands of a service vehicle (see the module docstring)."""

    def __init__(self, model: ServiceVehicleModel) -> None:   # noqa: D107 - no APLA100-E plant models here
        self.model = model                                     # type: ignore[assignment]
        self.accel_mps2 = model.live_drive.accel_mps2
        self.decel_mps2 = model.live_drive.decel_mps2
        self.moving_load_w = model.day.driving_aux_power_w
        self.aux_power_w = model.day.driving_aux_power_w       # stand-by, standing plugged in or parked
        self.work_load_w = model.day.work_site_aux_power_w
        self._take_pack(model.battery)
        # The live vehicle's own acceleration envelope, so that a forecast drive takes the driven steps.
        self.accel_limit = None
        if model.powertrain_sections is not None:
            body = VehicleBody(model.vehicle, ees_mass_kg=model.pack_mass_kg)
            self.accel_limit = AccelerationEnvelope(body, powertrain_from_sections(model.powertrain_sections),
                                                    accel_mps2=model.live_drive.accel_mps2,
                                                    max_speed_mps=model.live_drive.max_speed_mps).limit_mps2

    def traction_power_w(self, speed_mps: float, accel_mps2: float, gradient_permille: float,
                         direction: int) -> float:
        """The engine drives the wheels: nothing from the pack [W]."""
        return 0.0

    def _move(self, from_m: float, to_m: float, distance: float, speed_mps: float) -> Leg:
        """The live vehicle's profile (raps_service.route_drive), the driving auxiliaries all the while."""
        speeds = profile_mps(distance, speed_mps, self.model.live_drive, self.model.step_s, self.accel_limit)
        duration = (len(speeds) - 1) * self.model.step_s
        return Leg(duration_s=duration, distance_m=distance, energy_j=self.moving_load_w * duration)

    def reach_m(self, soc: float, speed_mps: float) -> float:
        """Distance the energy above the floor runs the driving auxiliaries for, at ``speed_mps`` [m]."""
        per_m = self.moving_load_w / speed_mps if speed_mps > 0.0 else math.inf
        return self.available_energy_j(soc) / per_m if per_m > 0.0 else 0.0
