"""The values exchanged between components each step, one dataclass per topic.

Field names equal the ``raps_msgs`` field names (header aside), so a node converts between a
message and its signal by name, and the in-process engine passes the same dataclasses directly:
the graph and the in-process run cannot wire a value differently.

Step semantics (both engines): the output stamped t_k of every component is computed from the
outputs stamped t_{k-1} of the components it listens to, so the five components advance in
parallel and in lockstep (see docs/DESIGN.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

NAN = math.nan


@dataclass(frozen=True)
class DriveCommand:
    """Energy supervisor → traction drive (raps_msgs/DriveCommand)."""

    torque_request_nm: float = 0.0
    regen_power_limit_w: float = 0.0


@dataclass(frozen=True)
class DriveState:
    """Traction drive → vehicle dynamics, battery, chopper (raps_msgs/DriveState)."""

    MODE_IDLE = 0
    MODE_MOTORING = 1
    MODE_GENERATING = 2

    mode: int = 0
    torque_nm: float = 0.0
    torque_limit_nm: float = 0.0
    motor_speed_radps: float = 0.0
    tractive_force_n: float = 0.0
    friction_brake_force_n: float = 0.0
    shaft_power_w: float = 0.0
    dc_power_w: float = 0.0
    motor_loss_w: float = 0.0
    inverter_loss_w: float = 0.0
    gearbox_loss_w: float = 0.0
    efficiency: float = NAN


@dataclass(frozen=True)
class Odometry:
    """Vehicle dynamics → everyone (nav_msgs/Odometry: pose x, twist x, pitch from the gradient)."""

    position_m: float = 0.0
    speed_mps: float = 0.0
    gradient_permille: float = 0.0


@dataclass(frozen=True)
class PackState:
    """Battery/BMS → supervisor, drive, chopper (raps_msgs/PackState). Current + = discharge."""

    voltage_v: float = 0.0
    ocv_v: float = 0.0
    current_a: float = 0.0
    power_w: float = 0.0
    bus_demand_w: float = 0.0
    rejected_power_w: float = 0.0
    unserved_power_w: float = 0.0
    soc: float = 0.0
    soc_estimated: float = 0.0
    soc_error: float = 0.0
    soc_estimate_std: float = 0.0
    current_measured_a: float = 0.0
    voltage_measured_v: float = 0.0
    charge_power_limit_w: float = 0.0
    discharge_power_limit_w: float = 0.0
    loss_w: float = 0.0
    energy_out_j: float = 0.0
    energy_in_j: float = 0.0


@dataclass(frozen=True)
class ChopperState:
    """Braking chopper → recorder (raps_msgs/ChopperState)."""

    enabled: bool = False
    active: bool = False
    bus_voltage_v: float = 0.0
    power_w: float = 0.0
    current_a: float = 0.0
    duty: float = 0.0
    requested_power_w: float = 0.0
    overflow_power_w: float = 0.0
    resistor_temperature_k: float = 0.0
    energy_j: float = 0.0


@dataclass(frozen=True)
class PowerFlow:
    """Energy supervisor → battery, chopper (raps_msgs/PowerFlow)."""

    aux_power_w: float = 0.0
    equipment_power_w: float = 0.0
    genset_power_w: float = 0.0
    genset_fuel_rate_kgps: float = 0.0
    genset_efficiency: float = NAN
    genset_on: bool = False
    regen_enabled: bool = False
    chopper_enabled: bool = True
    speed_reference_mps: float = 0.0
    speed_error_mps: float = 0.0
    soc_used: float = 0.0


@dataclass(frozen=True)
class MissionPhase:
    """Energy supervisor → recorder (raps_msgs/MissionPhase)."""

    KIND_IDLE = 0
    KIND_TRACTION = 1
    KIND_EQUIPMENT = 2
    KIND_WORK_STOP = 3
    KIND_DONE = 4

    mission: str = ""
    index: int = 0
    count: int = 0
    kind: int = 0
    name: str = ""
    elapsed_s: float = 0.0
    duration_s: float = NAN
    target_distance_m: float = NAN
    target_speed_mps: float = NAN
    gradient_permille: float = 0.0
    finished: bool = False


def bus_demand_w(drive: DriveState, flow: PowerFlow) -> float:
    """Net power the DC bus asks of the pack [W], + discharge (no DC/DC: the pack is the bus).

    The battery and the chopper both split the same demand with it, from the same inputs, so the
    power the pack rejects is exactly the power the chopper is asked to dissipate.
    """
    return drive.dc_power_w + flow.aux_power_w + flow.equipment_power_w - flow.genset_power_w
