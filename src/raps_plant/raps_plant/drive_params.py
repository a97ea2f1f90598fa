"""Parameters of the APLA100-E traction drive: IPM motor, inverter and gearbox (seed 002 §4.1, Table 3).

Gearbox (ratio τ, efficiency η_t, both directions): ω = v·τ/r (seed 002 eq. 17);
    F = T·τ·η_t / r  motoring,   F = T·τ / (η_t·r)  generating   (eq. 15),
precomputed here with the base speed and the calibrated loss models of the motor and the inverter
(:mod:`raps_plant.efficiency_maps`). Values with their sources: config/apla100e.yaml.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from raps_core.parameters import param, validate
from raps_plant.efficiency_maps import ConverterLossModel, MotorLossModel


@dataclass(frozen=True)
class DriveParams:
    """Motor, inverter and gearbox parameters (seed 002 §4.1, Table 3; see config/apla100e.yaml)."""

    gear_ratio: float = param(41.0, lo=1.0, hi=200.0, doc="gearbox ratio tau [-] (seed 002 §4.1)")
    gearbox_efficiency: float = param(0.95, lo=0.5, hi=1.0, lo_open=True,
                                      doc="gearbox efficiency eta_t [-] (seed 002 eq. 15)")
    wheel_radius_m: float = param(0.4674, lo=0.1, hi=1.0, doc="wheel radius r [m], derived from eq. 17")
    motor_max_torque_nm: float = param(473.0, lo=0.0, lo_open=True, doc="T_max [Nm] (seed 002 eq. 16)")
    motor_rated_power_w: float = param(25e3, lo=0.0, lo_open=True,
                                       doc="continuous rating [W] (seed 002 §4.1); checked by the sizing")
    motor_peak_power_w: float = param(56e3, lo=0.0, lo_open=True,
                                      doc="shaft power of the constant-power region [W]")
    motor_max_speed_radps: float = param(628.3, lo=0.0, lo_open=True, doc="maximum motor speed [rad/s]")
    motor_calibration_speed_radps: float = param(219.28, lo=0.0, lo_open=True,
                                                 doc="speed of the motor efficiency point [rad/s]")
    motor_calibration_torque_nm: float = param(98.37, lo=0.0, lo_open=True,
                                               doc="torque of the motor efficiency point [Nm]")
    motor_calibration_efficiency: float = param(0.96, lo=0.5, hi=1.0, hi_open=True,
                                                doc="motor efficiency at the calibration point [-]")
    motor_copper_loss_share: float = param(0.35, lo=0.0, hi=1.0, doc="copper share of that loss [-]")
    motor_iron_loss_share: float = param(0.35, lo=0.0, hi=1.0, doc="iron share of that loss [-]")
    motor_mechanical_loss_share: float = param(0.2, lo=0.0, hi=1.0,
                                               doc="friction and windage share of that loss [-]")
    motor_iron_loss_exponent: float = param(1.5, lo=1.0, hi=2.0, doc="iron loss ∝ |omega|^n [-]")
    inverter_peak_power_w: float = param(60e3, lo=0.0, lo_open=True, doc="peak DC power [W] (Table 3)")
    inverter_continuous_power_w: float = param(35e3, lo=0.0, lo_open=True,
                                               doc="continuous power [W] (Table 3)")
    inverter_thermal_time_constant_s: float = param(60.0, lo=0.0, lo_open=True,
                                                    doc="time constant of the inverter load filter [s]")
    inverter_efficiency: float = param(0.98, lo=0.5, hi=1.0, hi_open=True,
                                       doc="inverter efficiency at the continuous power [-]")
    inverter_constant_loss_share: float = param(0.3, lo=0.0, hi=1.0,
                                                doc="switching/standby share of that loss [-]")
    inverter_linear_loss_share: float = param(0.4, lo=0.0, hi=1.0,
                                              doc="conduction (V_ce0) share of that loss [-]")
    inverter_min_voltage_v: float = param(200.0, lo=0.0, doc="DC voltage below which torque is zero [V]")
    inverter_full_torque_min_voltage_v: float = param(250.0, lo=0.0, doc="full torque from [V] (Table 3)")
    inverter_full_torque_max_voltage_v: float = param(720.0, lo=0.0, doc="full torque up to [V] (Table 3)")
    inverter_max_voltage_v: float = param(780.0, lo=0.0, doc="maximum DC voltage [V] (Table 3)")
    adhesion_force_limit_n: float = param(
        38808.0, lo=0.0, lo_open=True,
        doc="largest wheel force on the level [N]: the vehicle's mu·share·M·g = 0.18·1.0·21977.6·9.81 = "
            "38 808.05 N (seed 002 §4.1), rounded down so that the vehicle never caps the drive's force")

    base_speed_radps: float = field(init=False, repr=False)
    radps_per_mps: float = field(init=False, repr=False)             # tau / r (eq. 17)
    motoring_force_per_nm: float = field(init=False, repr=False)     # tau·eta_t / r
    generating_force_per_nm: float = field(init=False, repr=False)   # tau / (eta_t·r)
    motor_losses: MotorLossModel = field(init=False, repr=False)
    inverter_losses: ConverterLossModel = field(init=False, repr=False)

    def __post_init__(self) -> None:
        validate(self, "drive.")
        motor_shares = (self.motor_copper_loss_share + self.motor_iron_loss_share
                        + self.motor_mechanical_loss_share)
        if motor_shares > 1.0:
            raise ValueError(f"drive.motor_*_loss_share sum to {motor_shares:g}; must be <= 1")
        inverter_shares = self.inverter_constant_loss_share + self.inverter_linear_loss_share
        if inverter_shares > 1.0:
            raise ValueError(f"drive.inverter_*_loss_share sum to {inverter_shares:g}; must be <= 1")
        voltages = (self.inverter_min_voltage_v, self.inverter_full_torque_min_voltage_v,
                    self.inverter_full_torque_max_voltage_v, self.inverter_max_voltage_v)
        if not all(a < b for a, b in zip(voltages, voltages[1:])):
            raise ValueError(
                "drive voltages must increase: inverter_min_voltage_v < inverter_full_torque_min_voltage_v"
                f" < inverter_full_torque_max_voltage_v < inverter_max_voltage_v, got {voltages}")
        if self.inverter_continuous_power_w > self.inverter_peak_power_w:
            raise ValueError(f"drive.inverter_continuous_power_w = {self.inverter_continuous_power_w} "
                             f"exceeds drive.inverter_peak_power_w = {self.inverter_peak_power_w}")
        base = self.motor_peak_power_w / self.motor_max_torque_nm
        if base >= self.motor_max_speed_radps:
            raise ValueError(f"base speed motor_peak_power_w / motor_max_torque_nm = {base:g} rad/s "
                             f"must be below drive.motor_max_speed_radps = {self.motor_max_speed_radps}")
        object.__setattr__(self, "base_speed_radps", base)
        object.__setattr__(self, "radps_per_mps", self.gear_ratio / self.wheel_radius_m)
        object.__setattr__(self, "motoring_force_per_nm",
                           self.gear_ratio * self.gearbox_efficiency / self.wheel_radius_m)
        object.__setattr__(self, "generating_force_per_nm",
                           self.gear_ratio / (self.gearbox_efficiency * self.wheel_radius_m))
        object.__setattr__(self, "motor_losses", MotorLossModel.calibrated(
            torque_nm=self.motor_calibration_torque_nm, speed_radps=self.motor_calibration_speed_radps,
            efficiency=self.motor_calibration_efficiency, copper_share=self.motor_copper_loss_share,
            iron_share=self.motor_iron_loss_share, mechanical_share=self.motor_mechanical_loss_share,
            iron_exponent=self.motor_iron_loss_exponent))
        object.__setattr__(self, "inverter_losses", ConverterLossModel.calibrated(
            power_w=self.inverter_continuous_power_w, efficiency=self.inverter_efficiency,
            constant_share=self.inverter_constant_loss_share,
            linear_share=self.inverter_linear_loss_share))
