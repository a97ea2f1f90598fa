"""Parameters of the energy supervisor: its speed loop, traction legs and power-management rules.

What each rule does with them: :mod:`raps_controller.speed_loop` (speed PI and its tuning),
:mod:`raps_controller.mission_follower` (traction legs, standing, timeouts) and
:mod:`raps_controller.power_management` (seed 000 rules: regeneration, genset, DOD). Values with their
sources: config/apla100e.yaml.
"""
from __future__ import annotations

from dataclasses import dataclass

from raps_core.parameters import param, validate


@dataclass(frozen=True)
class SupervisorParams:
    """Speed loop and power-management rules (seed 002 §3, seed 000 rules; see config/apla100e.yaml)."""

    accel_mps2: float = param(0.27, lo=0.0, hi=2.0, lo_open=True,
                              doc="reference acceleration [m/s2] (seed 002: 0-9 km/h in 9 s)")
    decel_mps2: float = param(0.5, lo=0.0, hi=2.0, lo_open=True,
                              doc="reference service deceleration [m/s2] (assumed)")
    speed_loop_bandwidth_radps: float = param(0.3, lo=0.0, hi=10.0, lo_open=True,
                                              doc="closed-loop natural frequency of the speed PI [rad/s]")
    speed_loop_damping: float = param(1.0, lo=0.1, hi=5.0, doc="closed-loop damping ratio of the speed PI [-]")
    # Booleans carry no range, so they are plain fields, type-checked in __post_init__.
    feedforward: bool = True              # add the reference-acceleration and resistance feed-forward
    stop_speed_mps: float = param(0.05, lo=0.0, hi=1.0, lo_open=True,
                                  doc="speed under which a stopped traction phase ends [m/s]")
    stop_timeout_s: float = param(30.0, lo=0.0, lo_open=True,
                                  doc="longest wait for standstill after the reference reached 0 [s]")
    traction_timeout_s: float = param(480.0, lo=0.0, lo_open=True,
                                      doc="a traction phase not done this long after its first leg would "
                                          "have ended ends at the next standstill, short of its target [s]")
    hold_torque_nm: float = param(300.0, lo=0.0, doc="holding brake request at standstill [Nm]")
    regen_min_speed_mps: float = param(1.0 / 3.6, lo=0.0, hi=10.0,
                                       doc="no regeneration below this speed [m/s]")
    soc_full: float = param(1.0, lo=0.0, hi=1.0, doc="no regeneration at or above this SOC [-]")
    soc_high: float = param(0.3, lo=0.0, hi=1.0,
                            doc="high-level SOC threshold of seed 000 rule 1: start at good efficiency [-]")
    soc_low: float = param(0.3, lo=0.0, hi=1.0,
                           doc="low-level (critical) SOC threshold of seed 000 rule 2: start always [-]")
    genset_stop_soc: float = param(0.5, lo=0.0, hi=1.0, doc="SOC at which a running genset stops [-]")
    genset_min_on_s: float = param(600.0, lo=0.0, doc="shortest genset run [s]")
    genset_min_off_s: float = param(300.0, lo=0.0, doc="shortest genset rest between two runs [s]")
    soc_min: float = param(0.22, lo=0.0, hi=1.0, doc="SOC floor for traction [-] (DOD 80 % + margin)")
    soc_resume: float = param(0.23, lo=0.0, hi=1.0, doc="SOC at which withheld traction resumes [-]")
    stranded_timeout_s: float = param(60.0, lo=0.0,
                                      doc="traction withheld this long with nothing to recharge the pack "
                                          "aborts the mission [s]")
    genset_min_efficiency: float = param(0.30, lo=0.0, hi=1.0,
                                         doc="engine efficiency for opportunistic charging [-] (seed 000)")
    genset_power_w: float = param(11661.0, lo=0.0, doc="genset operating point when running [W], <= its rating")
    chopper_enabled: bool = True          # let the chopper take regenerated power the pack rejects

    def __post_init__(self) -> None:
        validate(self, "supervisor.")
        for name in ("feedforward", "chopper_enabled"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"supervisor.{name} = {getattr(self, name)!r} must be true or false")
        if not self.soc_min <= self.soc_low <= self.soc_high <= self.genset_stop_soc <= self.soc_full:
            raise ValueError(
                "supervisor SOC thresholds must satisfy soc_min <= soc_low <= soc_high <= genset_stop_soc "
                f"<= soc_full, got {self.soc_min}, {self.soc_low}, {self.soc_high}, {self.genset_stop_soc}, "
                f"{self.soc_full}")
        if not self.soc_min < self.soc_resume:
            raise ValueError(f"supervisor.soc_resume = {self.soc_resume} must be above supervisor.soc_min = "
                             f"{self.soc_min} (the hysteresis of withheld traction)")
