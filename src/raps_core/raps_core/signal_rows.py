"""The signals as recorded rows: every numeric field as a little-endian float64, in the dataclass's order.

Both in-process engines record this way (raps_controller.inprocess_loop the APLA100-E's seven signals,
raps_service.day_loop the service day's), one byte buffer per signal, a row per step; the reader takes the
buffer as a (rows, fields) float64 array with the field names of ``dataclasses.fields``. Booleans and ints
go as 0/1 and their value, MissionPhase's two strings (``mission``, ``name``) are left to the caller.

Compiled with the signals (raps_core's mypyc group, src/mypyc_modules.py), so a model package's loop calls
these natively and each field is a struct read and ``librt.strings.write_f64_le`` a store: no float object
per value. Written out a field at a time: a loop over the field names would read each through a generic
attribute lookup and box it.
"""
from __future__ import annotations

from librt.strings import BytesWriter, write_f64_le

from raps_core.signals import ChopperState, DriveCommand, DriveState, MissionPhase, Odometry, PackState, PowerFlow


def f64_of_bool(value: bool) -> float:
    """A boolean field's recorded value: 1.0 or 0.0."""
    return 1.0 if value else 0.0


def write_drive_command(w: BytesWriter, s: DriveCommand) -> None:
    write_f64_le(w, s.torque_request_nm)
    write_f64_le(w, s.regen_power_limit_w)
    write_f64_le(w, float(s.direction))


def write_power_flow(w: BytesWriter, s: PowerFlow) -> None:
    write_f64_le(w, s.aux_power_w)
    write_f64_le(w, s.equipment_power_w)
    write_f64_le(w, s.genset_power_w)
    write_f64_le(w, s.genset_fuel_rate_kgps)
    write_f64_le(w, s.genset_efficiency)
    write_f64_le(w, f64_of_bool(s.genset_on))
    write_f64_le(w, f64_of_bool(s.regen_enabled))
    write_f64_le(w, f64_of_bool(s.chopper_enabled))
    write_f64_le(w, s.speed_reference_mps)
    write_f64_le(w, s.speed_error_mps)
    write_f64_le(w, s.soc_used)
    write_f64_le(w, s.charger_power_w)


def write_mission_phase(w: BytesWriter, s: MissionPhase) -> None:
    """The numeric fields only: the caller keeps ``mission`` and ``name``."""
    write_f64_le(w, float(s.index))
    write_f64_le(w, float(s.count))
    write_f64_le(w, float(s.kind))
    write_f64_le(w, s.elapsed_s)
    write_f64_le(w, s.duration_s)
    write_f64_le(w, s.target_distance_m)
    write_f64_le(w, s.target_speed_mps)
    write_f64_le(w, s.gradient_permille)
    write_f64_le(w, f64_of_bool(s.finished))


def write_drive_state(w: BytesWriter, s: DriveState) -> None:
    write_f64_le(w, float(s.mode))
    write_f64_le(w, s.torque_nm)
    write_f64_le(w, s.torque_limit_nm)
    write_f64_le(w, s.motor_speed_radps)
    write_f64_le(w, s.tractive_force_n)
    write_f64_le(w, s.friction_brake_force_n)
    write_f64_le(w, s.shaft_power_w)
    write_f64_le(w, s.dc_power_w)
    write_f64_le(w, s.motor_loss_w)
    write_f64_le(w, s.inverter_loss_w)
    write_f64_le(w, s.gearbox_loss_w)
    write_f64_le(w, s.efficiency)
    write_f64_le(w, float(s.direction))


def write_odometry(w: BytesWriter, s: Odometry) -> None:
    write_f64_le(w, s.position_m)
    write_f64_le(w, s.speed_mps)
    write_f64_le(w, s.gradient_permille)


def write_pack(w: BytesWriter, s: PackState) -> None:
    write_f64_le(w, s.voltage_v)
    write_f64_le(w, s.ocv_v)
    write_f64_le(w, s.current_a)
    write_f64_le(w, s.power_w)
    write_f64_le(w, s.bus_demand_w)
    write_f64_le(w, s.rejected_power_w)
    write_f64_le(w, s.unserved_power_w)
    write_f64_le(w, s.soc)
    write_f64_le(w, s.soc_estimated)
    write_f64_le(w, s.soc_error)
    write_f64_le(w, s.soc_estimate_std)
    write_f64_le(w, s.current_measured_a)
    write_f64_le(w, s.voltage_measured_v)
    write_f64_le(w, s.charge_power_limit_w)
    write_f64_le(w, s.discharge_power_limit_w)
    write_f64_le(w, s.loss_w)
    write_f64_le(w, s.energy_out_j)
    write_f64_le(w, s.energy_in_j)


def write_chopper(w: BytesWriter, s: ChopperState) -> None:
    write_f64_le(w, f64_of_bool(s.enabled))
    write_f64_le(w, f64_of_bool(s.active))
    write_f64_le(w, s.bus_voltage_v)
    write_f64_le(w, s.power_w)
    write_f64_le(w, s.current_a)
    write_f64_le(w, s.duty)
    write_f64_le(w, s.requested_power_w)
    write_f64_le(w, s.overflow_power_w)
    write_f64_le(w, s.resistor_temperature_k)
    write_f64_le(w, s.energy_j)
