"""Smooth loss models standing in for the iso-efficiency maps of seed 002 (Fig. 6 and Fig. 8).

The seed gives the maps only as figures; what it prints is one operating point of each (η_EM = 0.96
at 2 094 rpm and 21.57 kW shaft power, eq. 18; η_inv = 0.98, eq. 19) and the shape of the inverter
curve (Fig. 6: low at light load, flat near rated). Each model here is a sum of physical loss terms
whose coefficients are set from that one point and an assumed split of the loss between the terms,
so the calibration point is met exactly and the rest of the map follows the physics of each term.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class MotorLossModel:
    """P_loss = k_cu·T² + k_fe·|ω|^n + k_m·|ω| + P_0 (copper, iron, friction/windage, constant)."""

    copper_w_per_nm2: float
    iron_w: float          # coefficient of |ω|^iron_exponent
    iron_exponent: float
    mechanical_w_per_radps: float
    constant_w: float

    @classmethod
    def calibrated(cls, *, torque_nm: float, speed_radps: float, efficiency: float,
                   copper_share: float, iron_share: float, mechanical_share: float,
                   iron_exponent: float) -> "MotorLossModel":
        """Coefficients such that the motor efficiency at (torque, speed) is ``efficiency``.

        The loss there, P·(1/η − 1), is split copper/iron/mechanical/constant by the shares
        (the constant takes the rest).
        """
        loss = torque_nm * speed_radps * (1.0 / efficiency - 1.0)
        constant_share = 1.0 - copper_share - iron_share - mechanical_share
        return cls(copper_w_per_nm2=copper_share * loss / torque_nm ** 2,
                   iron_w=iron_share * loss / speed_radps ** iron_exponent,
                   iron_exponent=iron_exponent,
                   mechanical_w_per_radps=mechanical_share * loss / speed_radps,
                   constant_w=constant_share * loss)

    def loss_w(self, torque_nm: float, speed_radps: float) -> float:
        w = abs(speed_radps)
        return (self.copper_w_per_nm2 * torque_nm * torque_nm + self.iron_w * w ** self.iron_exponent
                + self.mechanical_w_per_radps * w + self.constant_w)


@dataclass(frozen=True)
class ConverterLossModel:
    """P_loss = P_0 + k_1·|P| + k_2·P² of the throughput P (switching, conduction, resistive)."""

    constant_w: float
    linear: float
    quadratic_per_w: float

    @classmethod
    def calibrated(cls, *, power_w: float, efficiency: float, constant_share: float,
                   linear_share: float) -> "ConverterLossModel":
        """Coefficients such that the efficiency at throughput ``power_w`` is ``efficiency``."""
        loss = power_w * (1.0 / efficiency - 1.0)
        quadratic_share = 1.0 - constant_share - linear_share
        return cls(constant_w=constant_share * loss, linear=linear_share * loss / power_w,
                   quadratic_per_w=quadratic_share * loss / power_w ** 2)

    def loss_w(self, power_w: float) -> float:
        p = abs(power_w)
        return self.constant_w + self.linear * p + self.quadratic_per_w * p * p
