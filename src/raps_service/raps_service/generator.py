"""RAPS generator (seed 000 eq. 3-15) with its efficiency over torque and speed, and the power electronics.

    P_G = I_G·V_G = η_G(T_G, ω_G)·T_G·ω_G                       (3-15)

Seed 000 reads η_G "from the lookup tables indexed by the input torque and angular velocity to the
generator" and prints no table. Here η_G(T_G, ω_G) comes from a loss model whose terms are those of a
12 V machine with a regulated output voltage, so that the current is proportional to the output power:

    T_G·ω_G = P_G + P_loss,   P_loss = k_0 + k_1·P_G + k_2·P_G² + k_fe·ω_G^n + k_m·ω_G

(field, rectifier diodes, stator copper: raps_plant.efficiency_maps.ConverterLossModel of the output;
iron, friction and fan: MotorLossModel with no copper term). The coefficients make η_G equal a published
efficiency at one operating point, the loss there split between the terms by assumed shares. So the
torque for an output is explicit, T_G = (P_G + P_loss)/ω_G, and the output of a torque is the positive
root of k_2·P² + (1 + k_1)·P + (k_0 + P_fe,m(ω) − T·ω) = 0 (0 when T·ω does not cover the no-load loss).
:meth:`Generator.efficiency_table` tabulates η_G over T × ω: the seed's look-up table.

The output envelope (the most the machine delivers at each speed, e.g. an alternator's current-speed
curve) is ``rated_power_w`` times ``output_curve_fraction`` over ``output_curve_speed_rpm``.

Power electronics (seed 000 Fig. 3.1): P_DC = η_PE·P_G into the pack and its loads.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from raps_core.parameters import param, validate
from raps_plant.efficiency_maps import ConverterLossModel, MotorLossModel

RPM = math.pi / 30.0


@dataclass(frozen=True)
class GeneratorParams:
    """Generator rating, output envelope and the calibration point of its loss model."""

    rated_power_w: float = param(3080.0, lo=0.0, lo_open=True, hi=1e6, doc="electrical output at full field [W]")
    output_curve_speed_rpm: tuple = param([0.0, 1000.0, 1500.0, 2000.0, 3000.0, 4000.0, 6000.0, 18000.0],
                                          lo=0.0, hi=30000.0, doc="generator speeds of the output envelope [rpm]")
    output_curve_fraction: tuple = param([0.0, 0.0, 0.35, 0.60, 0.85, 0.93, 1.0, 1.0], lo=0.0, hi=1.0,
                                         doc="envelope as a fraction of rated_power_w [-]")
    calibration_power_w: float = param(1573.0, lo=0.0, lo_open=True, doc="electrical output of the point [W]")
    calibration_speed_rpm: float = param(3000.0, lo=0.0, lo_open=True, doc="generator speed of the point [rpm]")
    calibration_efficiency: float = param(0.67, lo=0.1, hi=0.99, doc="eta_G at the point [-]")
    copper_share: float = param(0.35, lo=0.0, hi=1.0, doc="share of the point's loss in k_2 P^2 [-]")
    diode_share: float = param(0.25, lo=0.0, hi=1.0, doc="share in k_1 P [-]")
    field_share: float = param(0.10, lo=0.0, hi=1.0, doc="share in k_0 [-]")
    iron_share: float = param(0.15, lo=0.0, hi=1.0, doc="share in k_fe w^n; the rest is friction and fan [-]")
    iron_exponent: float = param(1.5, lo=1.0, hi=2.0, doc="n of the iron loss [-]")

    electrical_loss: ConverterLossModel = field(init=False, repr=False)
    speed_loss: MotorLossModel = field(init=False, repr=False)

    def __post_init__(self) -> None:
        validate(self, "generator.")
        speeds, fractions = self.output_curve_speed_rpm, self.output_curve_fraction
        if len(speeds) != len(fractions) or len(speeds) < 2:
            raise ValueError(f"generator.output_curve_speed_rpm ({len(speeds)} values) and output_curve_fraction "
                             f"({len(fractions)} values) must have the same length >= 2")
        if list(speeds) != sorted(speeds) or len(set(speeds)) != len(speeds):
            raise ValueError(f"generator.output_curve_speed_rpm = {speeds!r} must increase")
        shares = self.copper_share + self.diode_share + self.field_share + self.iron_share
        if shares > 1.0:
            raise ValueError(f"generator loss shares copper + diode + field + iron = {shares:g} must be <= 1")
        w, p = self.calibration_speed_rpm * RPM, self.calibration_power_w
        loss_w = p * (1.0 / self.calibration_efficiency - 1.0)
        electrical = ConverterLossModel(constant_w=self.field_share * loss_w, linear=self.diode_share * loss_w / p,
                                        quadratic_per_w=self.copper_share * loss_w / p ** 2)
        speed = MotorLossModel(copper_w_per_nm2=0.0, iron_w=self.iron_share * loss_w / w ** self.iron_exponent,
                               iron_exponent=self.iron_exponent,
                               mechanical_w_per_radps=(1.0 - shares) * loss_w / w, constant_w=0.0)
        object.__setattr__(self, "electrical_loss", electrical)
        object.__setattr__(self, "speed_loss", speed)


@dataclass(frozen=True)
class PowerElectronicsParams:
    """Power electronics between generator and pack, and the overnight plug-in charger (seed 000 Fig. 3.1)."""

    efficiency: float = param(0.95, lo=0.5, hi=1.0, doc="eta_PE, generator to DC bus [-]")
    plug_in_efficiency: float = param(0.90, lo=0.5, hi=1.0, doc="grid to pack, overnight charger [-]")


class Generator:
    """Seed 000 eq. 3-15 with η_G(T_G, ω_G) from the calibrated loss model and the output envelope."""

    def __init__(self, params: GeneratorParams) -> None:
        self.params = params
        e = params.electrical_loss
        self._electrical_loss = e
        self._k1, self._k2 = e.linear, e.quadratic_per_w
        self._speed_loss = params.speed_loss
        self._curve_w: list[float] = [float(n) * RPM for n in params.output_curve_speed_rpm]
        self._curve_p: list[float] = [float(f) * params.rated_power_w for f in params.output_curve_fraction]

    def speed_loss_w(self, speed_radps: float) -> float:
        """The part of P_loss that depends on ω_G alone: iron, friction and fan."""
        return self._speed_loss.loss_w(0.0, speed_radps)

    def no_load_loss_w(self, speed_radps: float) -> float:
        """P_loss at P_G = 0: field, iron, friction and fan."""
        return self._electrical_loss.loss_w(0.0) + self.speed_loss_w(speed_radps)

    def loss_w(self, power_w: float, speed_radps: float) -> float:
        """P_loss at output ``power_w`` and ω_G."""
        return self._electrical_loss.loss_w(power_w) + self.speed_loss_w(speed_radps)

    def max_power_w(self, speed_radps: float) -> float:
        """The output envelope at ω_G [W], linear between its points and flat beyond them."""
        ws, ps = self._curve_w, self._curve_p
        i = bisect.bisect_right(ws, speed_radps)
        if i == 0:
            return ps[0]
        if i == len(ws):
            return ps[-1]
        w0, w1 = ws[i - 1], ws[i]
        return ps[i - 1] + (ps[i] - ps[i - 1]) * (speed_radps - w0) / (w1 - w0)

    def electrical_power_w(self, torque_nm: float, speed_radps: float) -> float:
        """P_G of eq. 3-15 for input T_G, ω_G (0 when the torque does not cover the no-load loss)."""
        if torque_nm <= 0.0 or speed_radps <= 0.0:
            return 0.0
        return self.electrical_power_at(torque_nm, speed_radps, self.speed_loss_w(speed_radps))

    def electrical_power_at(self, torque_nm: float, speed_radps: float, speed_loss_w: float) -> float:
        """:meth:`electrical_power_w` with the speed part of the loss at ω_G given (:meth:`speed_loss_w`)."""
        if torque_nm <= 0.0 or speed_radps <= 0.0:
            return 0.0
        c = self._electrical_loss.loss_w(0.0) + speed_loss_w - torque_nm * speed_radps
        if c >= 0.0:
            return 0.0
        b = 1.0 + self._k1
        return -2.0 * c / (b + math.sqrt(b * b - 4.0 * self._k2 * c))

    def efficiency(self, torque_nm: float, speed_radps: float) -> float:
        """η_G(T_G, ω_G) = P_G / (T_G·ω_G); NaN without input power."""
        if torque_nm <= 0.0 or speed_radps <= 0.0:
            return math.nan
        return self.electrical_power_w(torque_nm, speed_radps) / (torque_nm * speed_radps)

    def torque_for_power(self, power_w: float, speed_radps: float) -> float:
        """T_G that makes P_G = ``power_w`` at ω_G (0 for no output or no speed)."""
        if power_w <= 0.0 or speed_radps <= 0.0:
            return 0.0
        return self.torque_for_power_at(power_w, speed_radps, self.speed_loss_w(speed_radps))

    def torque_for_power_at(self, power_w: float, speed_radps: float, speed_loss_w: float) -> float:
        """:meth:`torque_for_power` with the speed part of the loss at ω_G given."""
        if power_w <= 0.0 or speed_radps <= 0.0:
            return 0.0
        return (power_w + (self._electrical_loss.loss_w(power_w) + speed_loss_w)) / speed_radps

    def max_torque_nm(self, speed_radps: float, power_cap_w: float = math.inf) -> float:
        """Largest useful T_G at ω_G: the envelope, or ``power_cap_w`` of output if lower."""
        return self.torque_for_power(min(self.max_power_w(speed_radps), power_cap_w), speed_radps)

    def max_torque_at(self, speed_radps: float, max_power_w: float, speed_loss_w: float,
                      power_cap_w: float = math.inf) -> float:
        """:meth:`max_torque_nm` with the envelope and the speed part of the loss at ω_G given."""
        return self.torque_for_power_at(min(max_power_w, power_cap_w), speed_radps, speed_loss_w)

    @property
    def envelope(self) -> tuple[list[float], list[float]]:
        """The output envelope's points: (ω_G [rad/s], P_G,max [W])."""
        return self._curve_w, self._curve_p

    def efficiency_table(self, torque_nm: np.ndarray, speed_radps: np.ndarray) -> np.ndarray:
        """η_G over the grid torque × speed (rows: speeds), NaN outside the output envelope."""
        table = np.full((len(speed_radps), len(torque_nm)), np.nan)
        for i, w in enumerate(speed_radps):
            t_max = self.max_torque_nm(float(w))
            for j, t in enumerate(torque_nm):
                if 0.0 < t <= t_max * (1.0 + 1e-9):
                    table[i, j] = self.efficiency(float(t), float(w))
        return table
