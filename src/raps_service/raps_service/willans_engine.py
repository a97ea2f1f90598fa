"""Vehicle engine: Willans line at any speed (seed 000 eq. 3-26 .. 3-36) and the idle torque T_R.

Four-stroke normalised variables (N = 4 in the seed's N·π / V_d), at engine speed ω_E:
    p_me = 4π·T_E / V_d                  (3-29)      p_mf = 4π·H_L·ṁ_F / (V_d·ω_E)    (3-30)
    c_m  = S·ω_E / π                     (3-31)      η_E  = p_me / p_mf               (3-32)
    p_me = e·p_mf − p_L                  (3-33)      p_L  = p_LG + p_LF               (3-34)
    p_LF = k1·(k2 + k3·(S·ω_E)²)·Π_max·√(k4/B)                                        (3-35)
    ṁ_F  = ω_E·T_E / (H_L·η_E)                                                         (3-36)
so ṁ_F = (p_me + p_L)·V_d·ω_E / (4π·e·H_L); at T_E = 0 it is the unloaded consumption where η_E = 0.

The engine of the genset (raps_plant.diesel_generator) runs these equations at one fixed speed with the
engine sized from its rating; a road vehicle's engine has a given displacement, bore and stroke and
runs at the speed the transmission sets, so p_LF depends on ω_E here.

Engine resistance T_R (seed 000, after eq. 3-21): "based on the fuel consumption rate during idling,
the engine idling torque is estimated and this value is considered to be the needed torque to overcome
the engine resistance forces (T_R)". Here that resistance has one account, at every speed:
    T_R(ω_E) = T_L(ω_E) + T_acc(ω_E),   T_L = p_L(ω_E)·V_d/(4π)  (eq. 3-34, 3-35: friction + pumping)
                                        T_acc = P_acc / ω_E       (the accessories: a constant power)
P_acc is what the measured idle fuel rate leaves after the Willans losses at idle speed:
    P_acc = e·H_L·ṁ_F,idle − p_L(ω_idle)·V_d·ω_idle/(4π)
so the idle rate is reproduced by construction, and at speed the friction grows with (S·ω)² while the
accessory torque falls as 1/ω (assumption: belt accessories, the base alternator load and, in Drive at
a stop, the converter's drag taken together as a constant power; the seed keeps T_R constant).
Departure from eq. 3-20 as printed: its T_R is split; the loss part T_L is inside the Willans fuel
equation (3-33), so the brake torque the engine delivers (``engine_torque_nm``, the T_E of eq. 3-29)
is T_acc + T_T + T_E,Charge, and ``resist_torque_nm`` is T_acc. Counting T_L again in T_E would count
the friction twice.

Overrun (deceleration fuel cut-off, an assumption: the seed does not say): while the crank is driven
the engine burns nothing as long as the wheels supply its whole resistance, brake torque T_E <= −T_L(ω);
between −T_L and 0 the Willans line still asks for fuel ((T_E + T_L)·ω/(e·H_L)). Fuel cut, the engine
absorbs T_L·ω (engine braking), the rest of the braking goes to the friction brakes.

Full-load torque: ``max_torque_nm`` times ``full_load_fraction`` over ``full_load_speed_rpm`` (linear
between points, flat beyond them); each vehicle's configuration states the shape's source.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

from raps_core import willans
from raps_core.parameters import param, validate

RPM = math.pi / 30.0
LITRE_M3 = 1e-3


@dataclass(frozen=True)
class EngineParams:
    """Willans-line engine (seed 000 eq. 3-29 .. 3-36); see the vehicle configuration for each source."""

    displacement_l: float = param(1.999, lo=0.05, hi=30.0, doc="V_d [l]")
    bore_m: float = param(0.0875, lo=0.03, hi=0.3, doc="B, cylinder bore [m]")
    stroke_m: float = param(0.0831, lo=0.03, hi=0.3, doc="S, stroke [m]")
    idle_speed_rpm: float = param(750.0, lo=300.0, hi=1500.0, doc="warm idle speed [rpm]")
    stationary_speed_rpm: float = param(750.0, lo=300.0, hi=3000.0,
                                        doc="engine speed when it drives the generator at standstill [rpm]")
    max_torque_nm: float = param(173.5, lo=1.0, hi=5000.0, doc="peak full-load torque [Nm]")
    full_load_speed_rpm: tuple = param([0.0, 10000.0], lo=0.0, hi=20000.0,
                                       doc="engine speeds of the full-load curve [rpm]")
    full_load_fraction: tuple = param([1.0, 1.0], lo=0.0, hi=1.0, doc="full-load torque / max_torque_nm [-]")
    max_speed_rpm: float = param(6500.0, lo=1000.0, hi=10000.0, doc="highest engine speed a kickdown may reach [rpm]")
    idle_fuel_rate_lph: float = param(0.606, lo=0.0, lo_open=True, hi=20.0, doc="measured idle fuel rate [l/h]")
    willans_e: float = param(0.40, lo=0.1, hi=0.6, doc="Willans indicated efficiency e [-]")
    gas_exchange_loss_pa: float = param(5.0e4, lo=0.0, hi=3e5, doc="pumping loss p_LG [Pa]")
    friction_k1_pa: float = willans.friction_k1_field()
    friction_k2: float = willans.friction_k2_field()
    friction_k3_s2pm2: float = willans.friction_k3_field()
    friction_k4_m: float = willans.friction_k4_field()
    boost_pressure_ratio: float = willans.boost_pressure_ratio_field()
    lower_heating_value_jpkg: float = param(43.0e6, lo=1e7, hi=6e7, doc="fuel H_L [J/kg]")
    fuel_density_kgpl: float = param(0.745, lo=0.5, hi=1.0, doc="fuel density [kg/l]")
    co2_per_fuel_kgpkg: float = param(3.15, lo=2.0, hi=4.0, doc="CO2 per kg of fuel burnt [kg/kg]")
    start_fuel_idle_s: float = param(10.0, lo=0.0, hi=120.0,
                                     doc="fuel of one engine start, in seconds of idling [s]")

    displacement_m3: float = field(init=False, repr=False)
    idle_speed_radps: float = field(init=False, repr=False)
    max_speed_radps: float = field(init=False, repr=False)
    stationary_speed_radps: float = field(init=False, repr=False)
    idle_fuel_rate_kgps: float = field(init=False, repr=False)
    idle_torque_nm: float = field(init=False, repr=False)
    accessory_power_w: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        validate(self, "engine.")
        speeds, fractions = self.full_load_speed_rpm, self.full_load_fraction
        if len(speeds) != len(fractions) or len(speeds) < 2:
            raise ValueError(f"engine.full_load_speed_rpm ({len(speeds)} values) and full_load_fraction "
                             f"({len(fractions)} values) must have the same length >= 2")
        if list(speeds) != sorted(speeds) or len(set(speeds)) != len(speeds):
            raise ValueError(f"engine.full_load_speed_rpm = {speeds!r} must increase")
        put = object.__setattr__
        put(self, "displacement_m3", self.displacement_l * LITRE_M3)
        put(self, "idle_speed_radps", self.idle_speed_rpm * RPM)
        put(self, "max_speed_radps", self.max_speed_rpm * RPM)
        put(self, "stationary_speed_radps", self.stationary_speed_rpm * RPM)
        put(self, "idle_fuel_rate_kgps", self.idle_fuel_rate_lph * self.fuel_density_kgpl / 3600.0)
        torque = idle_torque_nm(self)
        if torque < 0.0:
            p_l = loss_pressure_pa(self, self.idle_speed_radps)
            raise ValueError(
                f"engine.idle_fuel_rate_lph = {self.idle_fuel_rate_lph!r} is below what the Willans line burns "
                f"unloaded at {self.idle_speed_rpm:g} rpm (p_L = {p_l:.0f} Pa): T_R would be {torque:.2f} Nm < 0")
        put(self, "idle_torque_nm", torque)
        put(self, "accessory_power_w", torque * self.idle_speed_radps)


def friction_pressure_pa(p: EngineParams, speed_radps: float) -> float:
    """p_LF of seed 000 eq. 3-35 at ω_E."""
    return willans.friction_pressure_pa(p.friction_k1_pa, p.friction_k2, p.friction_k3_s2pm2, p.friction_k4_m,
                                        p.boost_pressure_ratio, p.stroke_m, p.bore_m, speed_radps)


def loss_pressure_pa(p: EngineParams, speed_radps: float) -> float:
    """p_L = p_LG + p_LF (3-34)."""
    return willans.loss_pressure_pa(p.gas_exchange_loss_pa, p.friction_k1_pa, p.friction_k2, p.friction_k3_s2pm2,
                                    p.friction_k4_m, p.boost_pressure_ratio, p.stroke_m, p.bore_m, speed_radps)


def loss_torque_nm(p: EngineParams, speed_radps: float) -> float:
    """T_L = p_L·V_d/(4π): the Willans losses as a torque at the crank (3-29 of p_L)."""
    return loss_pressure_pa(p, speed_radps) * p.displacement_m3 / (4.0 * math.pi)


def idle_torque_nm(p: EngineParams) -> float:
    """T_acc at idle: the brake torque at which eq. 3-36 burns the measured idle fuel rate at idle speed."""
    w = p.idle_speed_radps
    fuel_mep = 4.0 * math.pi * p.lower_heating_value_jpkg * p.idle_fuel_rate_kgps / (p.displacement_m3 * w)  # 3-30
    bmep = p.willans_e * fuel_mep - loss_pressure_pa(p, w)                                                   # 3-33
    return bmep * p.displacement_m3 / (4.0 * math.pi)                                                        # 3-29


@dataclass(frozen=True)
class EnginePoint:
    """Willans operating point at (T_E, ω_E)."""

    bmep_pa: float
    fuel_mep_pa: float
    efficiency: float      # η_E (3-32); 0 unloaded, NaN when the fuel is cut
    fuel_rate_kgps: float


class WillansEngine:
    """Seed 000 eq. 3-29 .. 3-36 at any speed, with the idle torque T_R from the idle fuel rate."""

    def __init__(self, params: EngineParams) -> None:
        self.params = params
        self._torque_to_bmep = 4.0 * math.pi / params.displacement_m3
        self._fuel_per_pa_radps = params.displacement_m3 / (4.0 * math.pi * params.willans_e
                                                            * params.lower_heating_value_jpkg)
        self._loss_memo = (math.nan, math.nan)
        self._full_w: list[float] = [float(n) * RPM for n in params.full_load_speed_rpm]
        self._full_t: list[float] = [float(f) * params.max_torque_nm for f in params.full_load_fraction]

    @property
    def idle_torque_nm(self) -> float:
        """T_acc at idle speed (the accessory torque the idle fuel rate leaves beyond the Willans losses)."""
        return self.params.idle_torque_nm

    def accessory_torque_nm(self, speed_radps: float) -> float:
        """T_acc(ω_E) = P_acc/ω_E (the module docstring); 0 with the engine stopped."""
        return self.params.accessory_power_w / speed_radps if speed_radps > 0.0 else 0.0

    def loss_torque_nm(self, speed_radps: float) -> float:
        """T_L(ω_E) = p_L(ω_E)·V_d/(4π), the friction and pumping of eq. 3-34, 3-35."""
        return self.loss_pressure_pa(speed_radps) / self._torque_to_bmep

    def resistance_torque_nm(self, speed_radps: float) -> float:
        """Seed 000's T_R at ω_E: T_L + T_acc, what turning the engine unfuelled takes."""
        return self.loss_torque_nm(speed_radps) + self.accessory_torque_nm(speed_radps)

    def full_load_torque_nm(self, speed_radps: float) -> float:
        """The full-load curve at ω_E [Nm], linear between its points and flat beyond them."""
        ws, ts = self._full_w, self._full_t
        i = bisect.bisect_right(ws, speed_radps)
        if i == 0:
            return ts[0]
        if i == len(ws):
            return ts[-1]
        w0, w1 = ws[i - 1], ws[i]
        return ts[i - 1] + (ts[i] - ts[i - 1]) * (speed_radps - w0) / (w1 - w0)

    @property
    def full_load_curve(self) -> tuple[list[float], list[float]]:
        """The full-load curve's points: (ω_E [rad/s], T_E [Nm])."""
        return self._full_w, self._full_t

    def loss_pressure_pa(self, speed_radps: float) -> float:
        memo_w, p_l = self._loss_memo
        if speed_radps != memo_w:
            p_l = loss_pressure_pa(self.params, speed_radps)
            self._loss_memo = (speed_radps, p_l)
        return p_l

    def point(self, torque_nm: float, speed_radps: float) -> EnginePoint:
        """Fuel and efficiency delivering T_E at ω_E; T_E <= −T_L(ω_E) is fuel cut-off (no fuel);
        η is NaN for T_E <= 0 (no brake output)."""
        if not speed_radps > 0.0:
            raise ValueError(f"engine speed {speed_radps!r} rad/s must be > 0 for a running engine")
        bmep = self._torque_to_bmep * torque_nm                                 # (3-29)
        p_l = self.loss_pressure_pa(speed_radps)
        if bmep + p_l <= 0.0:
            return EnginePoint(bmep_pa=bmep, fuel_mep_pa=0.0, efficiency=math.nan, fuel_rate_kgps=0.0)
        fuel_mep = (bmep + p_l) / self.params.willans_e                        # (3-33), (3-34)
        fuel = self._fuel_per_pa_radps * (bmep + p_l) * speed_radps            # (3-30) = (3-36)
        eta = bmep / fuel_mep if torque_nm > 0.0 else math.nan                 # (3-32)
        return EnginePoint(bmep_pa=bmep, fuel_mep_pa=fuel_mep, efficiency=eta, fuel_rate_kgps=fuel)

    def fuel_rate_kgps(self, torque_nm: float, speed_radps: float) -> float:
        """ṁ_F of eq. 3-36 (0 under fuel cut-off, T_E <= −T_L) without building an EnginePoint."""
        return self.fuel_rate_at(torque_nm, speed_radps, self.loss_pressure_pa(speed_radps))

    def fuel_rate_at(self, torque_nm: float, speed_radps: float, loss_pressure_pa: float) -> float:
        """:meth:`fuel_rate_kgps` with p_L(ω_E) given (the powertrain has it per interval)."""
        pressure = self._torque_to_bmep * torque_nm + loss_pressure_pa
        return self._fuel_per_pa_radps * pressure * speed_radps if pressure > 0.0 else 0.0

    def efficiency(self, torque_nm: float, speed_radps: float) -> float:
        """η_E of eq. 3-32 at (T_E, ω_E); NaN under fuel cut-off."""
        return self.efficiency_at(torque_nm, self.loss_pressure_pa(speed_radps)) if torque_nm > 0.0 else math.nan

    def efficiency_at(self, torque_nm: float, loss_pressure_pa: float) -> float:
        """:meth:`efficiency` with p_L(ω_E) given."""
        if torque_nm <= 0.0:
            return math.nan
        bmep = self._torque_to_bmep * torque_nm
        return self.params.willans_e * bmep / (bmep + loss_pressure_pa)

    def bmep_pa(self, torque_nm: float) -> float:
        """p_me of eq. 3-29 at T_E."""
        return self._torque_to_bmep * torque_nm

    @property
    def torque_to_bmep_per_m3(self) -> float:
        """4π/V_d of eq. 3-29 (p_me = 4π·T_E/V_d)."""
        return self._torque_to_bmep

    @property
    def start_fuel_kg(self) -> float:
        """Fuel of one engine start: ``start_fuel_idle_s`` of idling at the measured idle rate."""
        return self.params.start_fuel_idle_s * self.params.idle_fuel_rate_kgps
