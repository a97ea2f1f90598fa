"""The service vehicle's graph components, each built from the parameter sections its node declares.

The same building blocks as the in-process engine (config.build_body, build_powertrain, the Supervisor
with the pack's SOC floor), so both engines step the same components. A node gets its sections from
the node parameter file (node_parameters.py), where ``bms`` is the pack's full BMS parameter set;
``build_pack`` takes it as its template and sets the same SOC window again.
"""
from __future__ import annotations

from typing import Any, Mapping

from raps_bms.bms import BmsParams
from raps_service.service_config import POWERTRAIN_SECTIONS, SECTIONS, powertrain_from_sections
from raps_service.cycle_vehicle import CycleVehicle
from raps_service.day_phase import PhasedSupervisor
from raps_service.ees import PackBuild, build_pack
from raps_service.live_supervisor import LiveSupervisor
from raps_service.live_vehicle import LiveVehicle
from raps_service.powertrain import Powertrain
from raps_service.route_drive import LiveDriveParams
from raps_service.service_day import build_day
from raps_service.service_supervisor import Supervisor
from raps_service.traction_limit import AccelerationEnvelope
from raps_service.vehicle_body import VehicleBody

_BODY_SECTIONS = {"vehicle": SECTIONS["vehicle"], "ees": SECTIONS["ees"], "bms": BmsParams}
CYCLE_VEHICLE_SECTIONS: dict[str, type] = {**_BODY_SECTIONS, "day": SECTIONS["day"]}
SUPERVISOR_SECTIONS: dict[str, type] = {"supervisor": SECTIONS["supervisor"], **CYCLE_VEHICLE_SECTIONS}
__all__ = ["CYCLE_VEHICLE_SECTIONS", "LIVE_SUPERVISOR_SECTIONS", "LIVE_VEHICLE_SECTIONS", "POWERTRAIN_SECTIONS",
           "SUPERVISOR_SECTIONS", "cycle_vehicle", "live_supervisor", "live_vehicle", "powertrain", "supervisor"]


def _body(params: Mapping[str, Any]) -> tuple[VehicleBody, PackBuild]:
    """The body with M_EES of the pack (eq. 3-7), and the pack."""
    pack = build_pack(params["ees"], params["bms"])
    return VehicleBody(params["vehicle"], ees_mass_kg=pack.mass_kg), pack


def cycle_vehicle(params: Mapping[str, Any], dt_s: float) -> CycleVehicle:
    """The vehicle in backward mode (CYCLE_VEHICLE_SECTIONS), driven by the day's cycle at step ``dt_s``."""
    body, _ = _body(params)
    return CycleVehicle(body, build_day(params["day"], dt_s))


def powertrain(params: Mapping[str, Any]) -> Powertrain:
    """The RAPS vehicle's powertrain (POWERTRAIN_SECTIONS)."""
    return powertrain_from_sections(params)


def supervisor(params: Mapping[str, Any], dt_s: float) -> PhasedSupervisor:
    """The RAPS supervisor (SUPERVISOR_SECTIONS) with the day's phase as its third output."""
    body, pack = _body(params)
    day = build_day(params["day"], dt_s)
    return PhasedSupervisor(Supervisor(params["supervisor"], day=day, body=body, soc_floor=pack.soc_floor))


# Live mode (raps run --live --vehicle service_van): the drive cycle replaced by the task server's command.
# The powertrain's sections too: the profile keeps within the engine's full load (traction_limit).
LIVE_VEHICLE_SECTIONS: dict[str, type] = {**_BODY_SECTIONS, **POWERTRAIN_SECTIONS, "live_drive": LiveDriveParams}
LIVE_SUPERVISOR_SECTIONS: dict[str, type] = {"supervisor": SECTIONS["supervisor"], "day": SECTIONS["day"],
                                             "ees": SECTIONS["ees"], "bms": BmsParams}


def live_vehicle(params: Mapping[str, Any], dt_s: float) -> LiveVehicle:
    """The live vehicle (LIVE_VEHICLE_SECTIONS): the body with M_EES of the pack, driven by commands within
    its engine's acceleration envelope."""
    body, _ = _body(params)
    drive = params["live_drive"]
    envelope = AccelerationEnvelope(body, powertrain_from_sections(params), accel_mps2=drive.accel_mps2,
                                    max_speed_mps=drive.max_speed_mps)
    return LiveVehicle(body, drive, dt_s, envelope.limit_mps2)


def live_supervisor(params: Mapping[str, Any]) -> LiveSupervisor:
    """The live supervisor (LIVE_SUPERVISOR_SECTIONS) with the pack's SOC floor."""
    pack = build_pack(params["ees"], params["bms"])
    return LiveSupervisor(params["supervisor"], params["day"], soc_floor=pack.soc_floor)
