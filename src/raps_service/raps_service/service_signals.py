"""Signals of the service-vehicle components (field names = the message fields a node graph would carry).

Besides these, the components use two signals of raps_core.signals unchanged, so raps_bms's battery runs
as it does for the APLA100-E: ``PowerFlow`` (supervisor → battery: ``aux_power_w``) and ``DriveState``
(powertrain → battery: ``dc_power_w`` < 0 is the generator's power returned to the DC bus).

Speed: scripts/setup compiles these with mypyc (raps_service's setup.py), so, as raps_core.signals explains,
they are plain (not frozen) dataclasses with their __init__ written out (mypyc leaves a generated one
interpreted, ~0.1 us a field when frozen); treat them as immutable all the same: nothing assigns to a field
after __init__ (tests/test_engine.py checks each written-out __init__ against the fields).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

NAN = math.nan

GEN_OFF = 0
GEN_REGEN = 1        # braking: 3-16/3-17 (belt) or 3-22/3-23 (PTO)
GEN_CHARGE = 2       # engine charging: 3-18/3-19 or 3-24/3-25
GEN_AUX = 3          # baseline: the generator feeds the auxiliary loads directly


@dataclass
class WheelDemand:
    """Vehicle → powertrain: what the drive cycle asks of the wheels over one interval (seed 000 eq. 3-1 .. 3-6)."""

    speed_mps: float           # V_Des, the interval's mean speed
    accel_mps2: float          # A_Des
    wheel_speed_radps: float   # ω_Wheel (3-1)
    wheel_torque_nm: float     # T_Wheel (3-2), < 0 braking
    drive_force_n: float       # F_Drive (3-4)
    drag_force_n: float        # F_Drag (3-5)
    rolling_force_n: float     # F_RR (3-6)

    @property
    def wheel_power_w(self) -> float:
        """ω_Wheel · T_Wheel = F_Total · V_Des: the first term of P_Drive (3-8)."""
        return self.wheel_speed_radps * self.wheel_torque_nm

    @property
    def braking(self) -> bool:
        """The brake pedal: the cycle decelerates the vehicle harder than its resistances do."""
        return self.wheel_torque_nm < 0.0

    @property
    def standing(self) -> bool:
        return self.speed_mps == 0.0 and self.accel_mps2 == 0.0

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, speed_mps: float, accel_mps2: float, wheel_speed_radps: float, wheel_torque_nm: float,
                 drive_force_n: float, drag_force_n: float, rolling_force_n: float) -> None:
        self.speed_mps = speed_mps
        self.accel_mps2 = accel_mps2
        self.wheel_speed_radps = wheel_speed_radps
        self.wheel_torque_nm = wheel_torque_nm
        self.drive_force_n = drive_force_n
        self.drag_force_n = drag_force_n
        self.rolling_force_n = rolling_force_n


@dataclass
class RapsCommand:
    """Supervisor → powertrain: the power-management decision for the coming interval."""

    engine_on: bool = True
    regen_enabled: bool = False
    charge_enabled: bool = False
    pto_active: bool = False          # C_Act-PTO of seed 000 eq. 3-11
    stationary: bool = False          # a work-site stop: the engine runs the generator at its stationary speed
    aux_follow_w: float = 0.0         # baseline only: electrical power the generator supplies to the loads
    max_dc_power_w: float = 0.0       # most the DC bus takes from the power electronics (pack limit + loads)
    soc_used: float = NAN             # the BMS estimate the decision was made on
    charge_latched: bool = False      # low-SOC rule latched until the high threshold

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, engine_on: bool = True, regen_enabled: bool = False, charge_enabled: bool = False,
                 pto_active: bool = False, stationary: bool = False, aux_follow_w: float = 0.0,
                 max_dc_power_w: float = 0.0, soc_used: float = NAN, charge_latched: bool = False) -> None:
        self.engine_on = engine_on
        self.regen_enabled = regen_enabled
        self.charge_enabled = charge_enabled
        self.pto_active = pto_active
        self.stationary = stationary
        self.aux_follow_w = aux_follow_w
        self.max_dc_power_w = max_dc_power_w
        self.soc_used = soc_used
        self.charge_latched = charge_latched


@dataclass
class PowertrainState:
    """Powertrain → supervisor (and the record): the interval it accounts, every power flow in it [W]."""

    gear: int = 0
    braking: bool = False
    engine_on: bool = False
    engine_started: bool = False
    engine_speed_radps: float = 0.0        # ω_E
    engine_torque_nm: float = 0.0          # T_E = T_R + T_T + T_E_Charge (3-20), generator torque included
    resist_torque_nm: float = 0.0          # T_R
    transmission_torque_nm: float = 0.0    # T_T (3-14)
    transmission_speed_radps: float = 0.0  # ω_T (3-13)
    charge_torque_nm: float = 0.0          # T_E_Charge
    engine_efficiency: float = NAN         # η_E (3-32), NaN when off or under fuel cut-off
    charge_efficiency: float = NAN         # η_E with the generator's full charging torque added
    bmep_pa: float = 0.0
    fuel_rate_kgps: float = 0.0            # ṁ_F (3-36), engine starts included
    generator_mode: int = GEN_OFF
    generator_torque_nm: float = 0.0       # T_G
    generator_speed_radps: float = 0.0     # ω_G
    generator_efficiency: float = NAN      # η_G
    generator_power_w: float = 0.0         # P_G (3-15)
    dc_power_w: float = 0.0                # η_PE · P_G into the DC bus
    fuel_power_w: float = 0.0              # ṁ_F · H_L
    wheel_power_w: float = 0.0             # ω_Wheel · T_Wheel (3-8), < 0 braking
    final_drive_loss_w: float = 0.0
    transmission_loss_w: float = 0.0
    bell_housing_loss_w: float = 0.0       # torque-converter / clutch slip below the coupling speed
    engine_loss_w: float = 0.0             # fuel power − brake power
    resist_power_w: float = 0.0            # T_R · ω_E
    brake_power_w: float = 0.0             # friction brakes and engine drag while braking
    connection_loss_w: float = 0.0         # PTO gear losses (belt: none, eq. 3-16)
    generator_loss_w: float = 0.0
    power_electronics_loss_w: float = 0.0
    full_load_exceeded: bool = False       # the cycle asked more than the engine's full-load torque

    # Written out (not generated) so that mypyc compiles it: see the module docstring.
    def __init__(self, gear: int = 0, braking: bool = False, engine_on: bool = False,
                 engine_started: bool = False, engine_speed_radps: float = 0.0, engine_torque_nm: float = 0.0,
                 resist_torque_nm: float = 0.0, transmission_torque_nm: float = 0.0,
                 transmission_speed_radps: float = 0.0, charge_torque_nm: float = 0.0,
                 engine_efficiency: float = NAN, charge_efficiency: float = NAN, bmep_pa: float = 0.0,
                 fuel_rate_kgps: float = 0.0, generator_mode: int = GEN_OFF, generator_torque_nm: float = 0.0,
                 generator_speed_radps: float = 0.0, generator_efficiency: float = NAN,
                 generator_power_w: float = 0.0, dc_power_w: float = 0.0, fuel_power_w: float = 0.0,
                 wheel_power_w: float = 0.0, final_drive_loss_w: float = 0.0, transmission_loss_w: float = 0.0,
                 bell_housing_loss_w: float = 0.0, engine_loss_w: float = 0.0, resist_power_w: float = 0.0,
                 brake_power_w: float = 0.0, connection_loss_w: float = 0.0, generator_loss_w: float = 0.0,
                 power_electronics_loss_w: float = 0.0, full_load_exceeded: bool = False) -> None:
        self.gear = gear
        self.braking = braking
        self.engine_on = engine_on
        self.engine_started = engine_started
        self.engine_speed_radps = engine_speed_radps
        self.engine_torque_nm = engine_torque_nm
        self.resist_torque_nm = resist_torque_nm
        self.transmission_torque_nm = transmission_torque_nm
        self.transmission_speed_radps = transmission_speed_radps
        self.charge_torque_nm = charge_torque_nm
        self.engine_efficiency = engine_efficiency
        self.charge_efficiency = charge_efficiency
        self.bmep_pa = bmep_pa
        self.fuel_rate_kgps = fuel_rate_kgps
        self.generator_mode = generator_mode
        self.generator_torque_nm = generator_torque_nm
        self.generator_speed_radps = generator_speed_radps
        self.generator_efficiency = generator_efficiency
        self.generator_power_w = generator_power_w
        self.dc_power_w = dc_power_w
        self.fuel_power_w = fuel_power_w
        self.wheel_power_w = wheel_power_w
        self.final_drive_loss_w = final_drive_loss_w
        self.transmission_loss_w = transmission_loss_w
        self.bell_housing_loss_w = bell_housing_loss_w
        self.engine_loss_w = engine_loss_w
        self.resist_power_w = resist_power_w
        self.brake_power_w = brake_power_w
        self.connection_loss_w = connection_loss_w
        self.generator_loss_w = generator_loss_w
        self.power_electronics_loss_w = power_electronics_loss_w
        self.full_load_exceeded = full_load_exceeded
