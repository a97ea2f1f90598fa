"""The values exchanged between components each step, one dataclass per topic.

Field names equal the ``raps_msgs`` field names (header aside), so a node converts between a
message and its signal by name, and the in-process engine passes the same dataclasses directly:
the graph and the in-process run cannot wire a value differently.

Step semantics (both engines): the output stamped t_k of every component is computed from the
outputs stamped t_{k-1} of the components it listens to, so the five components advance in
parallel and in lockstep (see docs/DESIGN.md).

Speed: scripts/setup compiles the model modules with mypyc (each package's setup.py). mypyc compiles
the methods a class spells out but leaves those @dataclass generates interpreted, and a generated
frozen __init__ costs ~0.1 us per field, about 14 objects of up to 18 fields a step. So these
classes and the components' per-step state classes are plain (not frozen) dataclasses with their
__init__ written out: ~30 ns an object compiled. Treat them as immutable all the same: nothing
assigns to a field after __init__ (tests/test_engine.py checks each written-out __init__ against
the fields). A call from another compiled package into one of these classes (raps_bms, raps_controller)
passes positional arguments: mypyc matches keywords at run time there (~1.3 us for PackState).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

NAN = math.nan


@dataclass
class DriveCommand:
    """Energy supervisor → traction drive (raps_msgs/DriveCommand).

    ``direction`` is the gear, +1 forward, -1 reverse; the torque is signed + forward in either gear.
    """

    torque_request_nm: float = 0.0
    regen_power_limit_w: float = 0.0
    direction: int = 1

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, torque_request_nm: float = 0.0, regen_power_limit_w: float = 0.0,
                 direction: int = 1) -> None:
        self.torque_request_nm = torque_request_nm
        self.regen_power_limit_w = regen_power_limit_w
        self.direction = direction


class _DriveModes:
    """The codes of ``DriveState.mode``.

    In a base class rather than the dataclass body: mypyc takes a ``ClassVar`` in a dataclass body for
    a field (mypyc/mypyc#1122).
    """

    MODE_IDLE: Final = 0
    MODE_MOTORING: Final = 1
    MODE_GENERATING: Final = 2


@dataclass
class DriveState(_DriveModes):
    """Traction drive → vehicle dynamics, battery, chopper (raps_msgs/DriveState)."""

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
    direction: int = 1                    # the gear tractive_force_n was commanded in (DriveCommand)

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, mode: int = 0, torque_nm: float = 0.0, torque_limit_nm: float = 0.0,
                 motor_speed_radps: float = 0.0, tractive_force_n: float = 0.0,
                 friction_brake_force_n: float = 0.0, shaft_power_w: float = 0.0,
                 dc_power_w: float = 0.0, motor_loss_w: float = 0.0, inverter_loss_w: float = 0.0,
                 gearbox_loss_w: float = 0.0, efficiency: float = NAN, direction: int = 1) -> None:
        self.mode = mode
        self.torque_nm = torque_nm
        self.torque_limit_nm = torque_limit_nm
        self.motor_speed_radps = motor_speed_radps
        self.tractive_force_n = tractive_force_n
        self.friction_brake_force_n = friction_brake_force_n
        self.shaft_power_w = shaft_power_w
        self.dc_power_w = dc_power_w
        self.motor_loss_w = motor_loss_w
        self.inverter_loss_w = inverter_loss_w
        self.gearbox_loss_w = gearbox_loss_w
        self.efficiency = efficiency
        self.direction = direction


@dataclass
class Odometry:
    """Vehicle dynamics → everyone (nav_msgs/Odometry: pose x, twist x, pitch from the gradient)."""

    position_m: float = 0.0
    speed_mps: float = 0.0
    gradient_permille: float = 0.0

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, position_m: float = 0.0, speed_mps: float = 0.0,
                 gradient_permille: float = 0.0) -> None:
        self.position_m = position_m
        self.speed_mps = speed_mps
        self.gradient_permille = gradient_permille


@dataclass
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

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, voltage_v: float = 0.0, ocv_v: float = 0.0, current_a: float = 0.0,
                 power_w: float = 0.0, bus_demand_w: float = 0.0, rejected_power_w: float = 0.0,
                 unserved_power_w: float = 0.0, soc: float = 0.0, soc_estimated: float = 0.0,
                 soc_error: float = 0.0, soc_estimate_std: float = 0.0, current_measured_a: float = 0.0,
                 voltage_measured_v: float = 0.0, charge_power_limit_w: float = 0.0,
                 discharge_power_limit_w: float = 0.0, loss_w: float = 0.0, energy_out_j: float = 0.0,
                 energy_in_j: float = 0.0) -> None:
        self.voltage_v = voltage_v
        self.ocv_v = ocv_v
        self.current_a = current_a
        self.power_w = power_w
        self.bus_demand_w = bus_demand_w
        self.rejected_power_w = rejected_power_w
        self.unserved_power_w = unserved_power_w
        self.soc = soc
        self.soc_estimated = soc_estimated
        self.soc_error = soc_error
        self.soc_estimate_std = soc_estimate_std
        self.current_measured_a = current_measured_a
        self.voltage_measured_v = voltage_measured_v
        self.charge_power_limit_w = charge_power_limit_w
        self.discharge_power_limit_w = discharge_power_limit_w
        self.loss_w = loss_w
        self.energy_out_j = energy_out_j
        self.energy_in_j = energy_in_j


@dataclass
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

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, enabled: bool = False, active: bool = False, bus_voltage_v: float = 0.0,
                 power_w: float = 0.0, current_a: float = 0.0, duty: float = 0.0,
                 requested_power_w: float = 0.0, overflow_power_w: float = 0.0,
                 resistor_temperature_k: float = 0.0, energy_j: float = 0.0) -> None:
        self.enabled = enabled
        self.active = active
        self.bus_voltage_v = bus_voltage_v
        self.power_w = power_w
        self.current_a = current_a
        self.duty = duty
        self.requested_power_w = requested_power_w
        self.overflow_power_w = overflow_power_w
        self.resistor_temperature_k = resistor_temperature_k
        self.energy_j = energy_j


@dataclass
class PowerFlow:
    """Energy supervisor → battery, chopper (raps_msgs/PowerFlow). Bus sources: the genset and a charger."""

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
    charger_power_w: float = 0.0

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, aux_power_w: float = 0.0, equipment_power_w: float = 0.0, genset_power_w: float = 0.0,
                 genset_fuel_rate_kgps: float = 0.0, genset_efficiency: float = NAN,
                 genset_on: bool = False, regen_enabled: bool = False, chopper_enabled: bool = True,
                 speed_reference_mps: float = 0.0, speed_error_mps: float = 0.0,
                 soc_used: float = 0.0, charger_power_w: float = 0.0) -> None:
        self.aux_power_w = aux_power_w
        self.equipment_power_w = equipment_power_w
        self.genset_power_w = genset_power_w
        self.genset_fuel_rate_kgps = genset_fuel_rate_kgps
        self.genset_efficiency = genset_efficiency
        self.genset_on = genset_on
        self.regen_enabled = regen_enabled
        self.chopper_enabled = chopper_enabled
        self.speed_reference_mps = speed_reference_mps
        self.speed_error_mps = speed_error_mps
        self.soc_used = soc_used
        self.charger_power_w = charger_power_w


class _PhaseKinds:
    """The codes of ``MissionPhase.kind`` (a base class for the reason given at _DriveModes)."""

    KIND_IDLE: Final = 0
    KIND_TRACTION: Final = 1
    KIND_EQUIPMENT: Final = 2
    KIND_WORK_STOP: Final = 3
    KIND_DONE: Final = 4


@dataclass
class MissionPhase(_PhaseKinds):
    """Energy supervisor → recorder (raps_msgs/MissionPhase)."""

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

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, mission: str = '', index: int = 0, count: int = 0, kind: int = 0, name: str = '',
                 elapsed_s: float = 0.0, duration_s: float = NAN, target_distance_m: float = NAN,
                 target_speed_mps: float = NAN, gradient_permille: float = 0.0,
                 finished: bool = False) -> None:
        self.mission = mission
        self.index = index
        self.count = count
        self.kind = kind
        self.name = name
        self.elapsed_s = elapsed_s
        self.duration_s = duration_s
        self.target_distance_m = target_distance_m
        self.target_speed_mps = target_speed_mps
        self.gradient_permille = gradient_permille
        self.finished = finished


class _TaskModes:
    """The codes of ``TaskCommand.mode`` (a base class for the reason given at _DriveModes)."""

    MODE_IDLE: Final = 0
    MODE_DRIVE: Final = 1
    MODE_WORK: Final = 2
    MODE_CHARGE: Final = 3
    MODE_HOLD: Final = 4


@dataclass
class TaskCommand(_TaskModes):
    """Task server → energy supervisor (raps_msgs/TaskCommand): what the vehicle should do now."""

    mode: int = 0
    task_id: str = ""
    step_index: int = 0
    target_chainage_m: float = NAN
    direction: int = 0
    speed_mps: float = 0.0
    equipment_power_w: float = 0.0
    charger_id: str = ""
    charge_power_w: float = 0.0

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, mode: int = 0, task_id: str = '', step_index: int = 0, target_chainage_m: float = NAN,
                 direction: int = 0, speed_mps: float = 0.0, equipment_power_w: float = 0.0,
                 charger_id: str = '', charge_power_w: float = 0.0) -> None:
        self.mode = mode
        self.task_id = task_id
        self.step_index = step_index
        self.target_chainage_m = target_chainage_m
        self.direction = direction
        self.speed_mps = speed_mps
        self.equipment_power_w = equipment_power_w
        self.charger_id = charger_id
        self.charge_power_w = charge_power_w


def bus_demand_w(drive: DriveState, flow: PowerFlow) -> float:
    """Net power the DC bus asks of the pack [W], + discharge (no DC/DC: the pack is the bus).

    The battery and the chopper both split the same demand with it, from the same inputs, so the
    power the pack rejects is exactly the power the chopper is asked to dissipate. The genset and a
    charger are bus sources.
    """
    return (drive.dc_power_w + flow.aux_power_w + flow.equipment_power_w - flow.genset_power_w
            - flow.charger_power_w)
