"""Emergency diesel generator: Willans-line engine, generator and AC/DC converter (seed 000 eq. 3-28..3-36).

Engine at constant speed ω_E (the generator feeds 380 VAC at fixed frequency, seed 002 §2).
Four-stroke normalised variables (N = 4 in the seed's N·π / V_d):
    p_me = 4π·T_E / V_d                     mean effective pressure         (eq. 3-29)
    p_mf = 4π·H_L·ṁ_F / (V_d·ω_E)           fuel mean effective pressure    (eq. 3-30)
    c_m  = S·ω_E / π                         mean piston speed               (eq. 3-31)
    η_E  = p_me / p_mf                                                       (eq. 3-32)
Willans line (eq. 3-33..3-35):
    p_me = e·p_mf − p_L,   p_L = p_LG + p_LF,   p_LF = k1·(k2 + k3·(S·ω_E)²)·Π_max·√(k4/B)
so η_E = e·p_me / (p_me + p_L), and the fuel mass flow is ṁ_F = ω_E·T_E / (H_L·η_E) (eq. 3-36).
Generator P_G = η_G·T_G·ω_G (seed 000 generator model, η_G constant here for want of a map),
then the AC/DC converter η_R to the DC bus. CO₂ = fuel burnt × the carbon-to-CO₂ mass factor.

The engine is sized from the rated bus power: V_d = 4π·P_E,rated / (p_me,max·ω_E), and the bore
from V_d, the cylinder count and the stroke/bore ratio. A plain class: the energy supervisor asks
it for the operating point of the bus power it wants; it has no topic of its own.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from raps_core import willans
from raps_core.parameters import param, validate


@dataclass(frozen=True)
class GensetParams:
    """Diesel generator parameters (see config/apla100e.yaml for each source)."""

    rated_power_w: float = param(11661.0, lo=0.0, lo_open=True, doc="rated DC-bus power [W]")
    engine_speed_radps: float = param(157.08, lo=0.0, lo_open=True, doc="engine speed omega_E [rad/s]")
    max_bmep_pa: float = param(7.0e5, lo=0.0, lo_open=True, doc="full-load mean effective pressure [Pa]")
    willans_e: float = param(0.42, lo=0.0, hi=1.0, lo_open=True, doc="Willans indicated efficiency e [-]")
    gas_exchange_loss_pa: float = param(1.0e4, lo=0.0, doc="pumping loss p_LG [Pa]")
    friction_k1_pa: float = willans.friction_k1_field()
    friction_k2: float = willans.friction_k2_field()
    friction_k3_s2pm2: float = willans.friction_k3_field()
    friction_k4_m: float = willans.friction_k4_field()
    boost_pressure_ratio: float = willans.boost_pressure_ratio_field()
    cylinders: int = param(3, lo=1, hi=16, doc="number of cylinders [-]")
    stroke_bore_ratio: float = param(1.1, lo=0.5, hi=2.0, doc="stroke / bore [-]")
    generator_efficiency: float = param(0.92, lo=0.0, hi=1.0, lo_open=True, doc="eta_G [-]")
    rectifier_efficiency: float = param(0.96, lo=0.0, hi=1.0, lo_open=True, doc="AC/DC efficiency [-]")
    lower_heating_value_jpkg: float = param(42.5e6, lo=1e6, hi=1e8, doc="diesel H_L [J/kg]")
    co2_per_fuel_kgpkg: float = param(3.16, lo=0.0, lo_open=True, hi=5.0, doc="CO2 per kg of diesel [kg/kg]")

    displacement_m3: float = field(init=False, repr=False)
    bore_m: float = field(init=False, repr=False)
    stroke_m: float = field(init=False, repr=False)
    loss_pressure_pa: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        validate(self, "genset.")
        if isinstance(self.cylinders, bool) or not isinstance(self.cylinders, int):
            raise ValueError(f"genset.cylinders = {self.cylinders!r} must be an integer in [1, 16]")
        engine_power = self.rated_power_w / (self.generator_efficiency * self.rectifier_efficiency)
        displacement = 4.0 * math.pi * engine_power / (self.max_bmep_pa * self.engine_speed_radps)
        bore = (4.0 * displacement / (self.cylinders * math.pi * self.stroke_bore_ratio)) ** (1.0 / 3.0)
        stroke = self.stroke_bore_ratio * bore
        loss = willans.loss_pressure_pa(self.gas_exchange_loss_pa, self.friction_k1_pa, self.friction_k2,
                                        self.friction_k3_s2pm2, self.friction_k4_m, self.boost_pressure_ratio,
                                        stroke, bore, self.engine_speed_radps)                 # eq. 3-34, 3-35
        object.__setattr__(self, "displacement_m3", displacement)
        object.__setattr__(self, "bore_m", bore)
        object.__setattr__(self, "stroke_m", stroke)
        object.__setattr__(self, "loss_pressure_pa", loss)


@dataclass(frozen=True)
class GensetOperatingPoint:
    """The engine, generator and fuel figures for one DC-bus power."""

    bus_power_w: float
    engine_power_w: float
    engine_torque_nm: float
    engine_speed_radps: float
    bmep_pa: float
    fuel_mep_pa: float
    engine_efficiency: float      # η_E (eq. 3-32), what the supervisor's ≥ 30 % rule looks at
    overall_efficiency: float     # bus power / fuel power
    fuel_rate_kgps: float
    co2_rate_kgps: float


class DieselGenerator:
    """Willans-line diesel + generator + AC/DC (seed 000 eq. 3-28..3-36)."""

    def __init__(self, params: GensetParams) -> None:
        self.params = params

    @property
    def max_power_w(self) -> float:
        return self.params.rated_power_w

    def operating_point(self, power_w: float) -> GensetOperatingPoint:
        """Operating point delivering ``power_w`` to the DC bus (0 = running unloaded)."""
        p = self.params
        if not 0.0 <= power_w <= p.rated_power_w * (1.0 + 1e-9):
            raise ValueError(f"genset power_w = {power_w} is outside [0, rated_power_w = {p.rated_power_w}]")
        engine_power = power_w / (p.generator_efficiency * p.rectifier_efficiency)
        torque = engine_power / p.engine_speed_radps
        bmep = 4.0 * math.pi * torque / p.displacement_m3                        # eq. 3-29
        fuel_mep = (bmep + p.loss_pressure_pa) / p.willans_e                     # eq. 3-33
        efficiency = bmep / fuel_mep                                             # eq. 3-32
        # eq. 3-30 solved for the fuel flow; equals ω_E·T_E/(H_L·η_E) (eq. 3-36) when loaded and
        # keeps the unloaded (idle) consumption where η_E = 0.
        fuel = fuel_mep * p.displacement_m3 * p.engine_speed_radps / (4.0 * math.pi * p.lower_heating_value_jpkg)
        overall = power_w / (fuel * p.lower_heating_value_jpkg)
        return GensetOperatingPoint(
            bus_power_w=power_w, engine_power_w=engine_power, engine_torque_nm=torque,
            engine_speed_radps=p.engine_speed_radps, bmep_pa=bmep, fuel_mep_pa=fuel_mep,
            engine_efficiency=efficiency, overall_efficiency=overall, fuel_rate_kgps=fuel,
            co2_rate_kgps=fuel * p.co2_per_fuel_kgpkg)

    def efficiency_at(self, power_w: float) -> float:
        """Engine efficiency η_E at a DC-bus power (eq. 3-32)."""
        return self.operating_point(power_w).engine_efficiency

    def fuel_rate_kgps(self, power_w: float) -> float:
        """Fuel mass flow at a DC-bus power [kg/s] (eq. 3-36)."""
        return self.operating_point(power_w).fuel_rate_kgps

    def co2_rate_kgps(self, power_w: float) -> float:
        """CO₂ mass flow at a DC-bus power [kg/s]."""
        return self.operating_point(power_w).co2_rate_kgps


def rated_power_for_co2_rate(co2_rate_kgps: float, params: GensetParams) -> float:
    """Rated bus power whose full-load CO₂ rate is ``co2_rate_kgps``, all else as in ``params``.

    The full-load efficiency depends on the rated power only through the bore in p_LF, so a
    fixed-point iteration on P = ṁ_F·H_L·η_E(P)·η_G·η_R converges in a few steps.
    """
    fuel = co2_rate_kgps / params.co2_per_fuel_kgpkg
    power = params.rated_power_w
    for _ in range(50):
        trial = dataclasses.replace(params, rated_power_w=power)
        overall = DieselGenerator(trial).operating_point(power).overall_efficiency
        new_power = fuel * params.lower_heating_value_jpkg * overall
        if abs(new_power - power) < 1e-9 * power:
            return new_power
        power = new_power
    return power
