"""Longitudinal vehicle dynamics of the APLA100-E: one degree of freedom (seed 002 eq. 1-3).

    M_eq · dv/dt = F - (R_r + R_a + R_g)                                    (eq. 1, 2)

with the tractive effort F capped by adhesion, R_r = C_rr·M·g·cos θ, R_a = ½·ρ·C_d·A·v|v|,
R_g = M·g·sin θ and θ = atan(gradient / 1000). Seed 002 writes its gradients as "%", but only per
mille reproduces its 8 197 N resistance at the maximum gradient and 9 km/h (35 % would give ~72 kN),
so gradients are per mille here.

Sign conventions: position, speed and forces positive forward; a positive gradient is uphill forward.
Reverse gear (``DriveState.direction`` -1): the step is the mirror image of the forward one. It runs
the forward equations on the speed, the tractive force and the grade force times the gear s = ±1
(rolling resistance, brakes and adhesion are magnitudes) and maps speed and distance back with s, so
"forward" below reads "in the gear's sense". Every factor s is exactly 1.0 in forward gear.
Forces are split in two kinds:
  * active forces (motoring tractive effort, gravity) can start the vehicle and reverse it;
  * passive forces (rolling resistance, aerodynamic drag, friction brakes and the electric brake,
    i.e. a tractive force against the gear: the drive never pushes against its gear, such a torque
    is always a braking request) always oppose the motion and can bring the vehicle to rest but never
    reverse it. A tractive force in the gear's sense is active even while the vehicle rolls against
    the gear (the drive is then generating, but it pushes in its gear and can restart the vehicle).
At rest the rolling resistance and the friction brakes hold the vehicle up to their sum (static
holding), so a braked vehicle stands on a grade; gravity rolls it back only when the active forces
exceed that holding limit (e.g. released brakes on a grade).

Rollback protection (``rollback_protection``, on for the APLA100-E): the vehicle is only ever
commanded in its gear's sense (a mission never reverses; a task reverses with the gear), so at rest a
push against the gear is held by the holding brake as well, up to the adhesion limit
μ·share·M·g·cos θ (a braked wheel transmits no more), the hill-hold a traction controller applies
before the vehicle can roll against the commanded direction (e.g. traction withheld at the SOC floor
on a grade). It does no work: the vehicle stands. A push against the gear beyond rolling resistance
plus adhesion (a gradient steeper than the adhesion coefficient) still slides the vehicle back,
against the braked wheels' adhesion force.

The electric brake is a drive torque against forward motion (the drive brakes only while moving
forward and never motors backwards): it acts while the vehicle moves forward and, at rest, holds it
against a forward push only; it does nothing while the vehicle rolls back. The vehicle does not
reverse inside a step: brought to rest inside a step, it restarts within the step only in its former
direction; a reversal starts from rest at the next step (a delay below one step). So the drive's force
F does the work F·Δx over a step (F·max(Δx, 0) for the electric brake, in the gear's frame), which
the traction drive books from the odometry alone (traction_drive.py, energy account).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

from raps_core import signals
from raps_core.parameters import param, validate

# Speed below which the vehicle is taken as standing [m/s]; far below any speed the
# supervisor commands, far above the round-off of the integration.
STANDSTILL_SPEED_MPS = 1e-6


@dataclass(frozen=True)
class VehicleParams:
    """Vehicle body parameters (seed 002 Table 1 and §4.1; values derived in config/apla100e.yaml)."""

    mass_kg: float = param(21977.6, lo=0.0, lo_open=True,
                           doc="vehicle mass M [kg]; derived from 38 808 N = 0.18*M*9.81 (seed 002 §4.1)")
    rotating_mass_factor: float = param(1.0, lo=1.0, hi=1.5,
                                        doc="M_eq / M [-]; 1.0: seed 002 eq. 1 gives no rotating-mass allowance")
    rolling_resistance_coeff: float = param(0.0029, lo=0.0, hi=0.05,
                                            doc="C_rr [-]; derived from 8 197 N at 35 permille, 9 km/h")
    drag_coeff: float = param(0.8, lo=0.0, hi=3.0, doc="aerodynamic drag coefficient C_d [-]")
    frontal_area_m2: float = param(10.35, lo=0.0, hi=20.0,
                                   doc="frontal area A [m2]; 3.00 m x 3.45 m upper bound (seed 002 Table 1)")
    air_density_kgpm3: float = param(1.225, lo=0.5, hi=1.5, doc="air density rho [kg/m3]")
    adhesion_coeff: float = param(0.18, lo=0.0, hi=0.5, lo_open=True,
                                  doc="wheel-rail adhesion coefficient mu [-] (seed 002 §4.1)")
    adhesive_weight_share: float = param(1.0, lo=0.0, hi=1.0, lo_open=True,
                                         doc="share of the weight on the driven wheels [-]")
    gravity_mps2: float = param(9.81, lo=9.7, hi=9.9, doc="gravitational acceleration g [m/s2]")
    initial_position_m: float = param(0.0, lo=-1e7, hi=1e7,
                                      doc="chainage the vehicle stands at when the run starts [m]")
    # Booleans carry no range, so they are plain fields, type-checked in __post_init__.
    rollback_protection: bool = True      # at rest, hold a backward push up to the adhesion limit

    equivalent_mass_kg: float = field(init=False, repr=False)
    weight_n: float = field(init=False, repr=False)
    adhesive_weight_n: float = field(init=False, repr=False)   # mu · share · M · g, on the level
    aero_coeff_n_per_mps2: float = field(init=False, repr=False)  # ½ rho C_d A

    def __post_init__(self) -> None:
        validate(self, "vehicle.")
        if not isinstance(self.rollback_protection, bool):
            raise ValueError(f"vehicle.rollback_protection = {self.rollback_protection!r} must be true or false")
        object.__setattr__(self, "equivalent_mass_kg", self.mass_kg * self.rotating_mass_factor)
        object.__setattr__(self, "weight_n", self.mass_kg * self.gravity_mps2)
        object.__setattr__(self, "adhesive_weight_n",
                           self.adhesion_coeff * self.adhesive_weight_share * self.mass_kg * self.gravity_mps2)
        object.__setattr__(self, "aero_coeff_n_per_mps2",
                           0.5 * self.air_density_kgpm3 * self.drag_coeff * self.frontal_area_m2)


@dataclass(frozen=True)
class TrackParams:
    """Track gradient: a constant, optionally overridden by a piecewise-constant profile.

    From ``profile_position_m[i]`` on, the gradient is ``profile_gradient_permille[i]``; before the
    first profile position (and without a profile) it is ``gradient_permille``.
    """

    gradient_permille: float = param(0.0, lo=-100.0, hi=100.0,
                                     doc="constant track gradient [permille], + uphill forward")
    profile_position_m: tuple = param([], lo=-1e7, hi=1e7,
                                      doc="start positions of the gradient profile segments [m], increasing")
    profile_gradient_permille: tuple = param([], lo=-100.0, hi=100.0,
                                             doc="gradient of each profile segment [permille]")

    def __post_init__(self) -> None:
        validate(self, "track.")
        if len(self.profile_position_m) != len(self.profile_gradient_permille):
            raise ValueError(
                f"track.profile_position_m has {len(self.profile_position_m)} entries but "
                f"track.profile_gradient_permille has {len(self.profile_gradient_permille)}; "
                "they must have the same length")
        positions = list(self.profile_position_m)
        if any(b <= a for a, b in zip(positions, positions[1:])):
            raise ValueError(f"track.profile_position_m = {self.profile_position_m!r} "
                             "must be strictly increasing")

    def gradient_at(self, position_m: float) -> float:
        """Gradient [permille] at a position along the track."""
        i = bisect.bisect_right(self.profile_position_m, position_m) - 1
        return self.gradient_permille if i < 0 else self.profile_gradient_permille[i]


@dataclass(frozen=True)
class Resistance:
    """The parts of the resistance to motion (seed 002 eq. 2), each positive against forward motion."""

    rolling_n: float
    aero_n: float
    grade_n: float

    @property
    def total_n(self) -> float:
        return self.rolling_n + self.aero_n + self.grade_n


@dataclass
class VehicleState:
    """Caller-owned state; the work terms let a run audit its mechanical energy."""

    position_m: float = 0.0
    speed_mps: float = 0.0
    tractive_work_j: float = 0.0          # work of the drive's force on the vehicle (+ motoring)
    friction_brake_work_j: float = 0.0    # heat in the friction brakes (>= 0)
    rolling_work_j: float = 0.0           # >= 0
    aero_work_j: float = 0.0              # >= 0
    grade_work_j: float = 0.0             # potential energy gained (+ climbing)

    # Written out (not generated) so that mypyc compiles it: see signals.py.
    def __init__(self, position_m: float = 0.0, speed_mps: float = 0.0, tractive_work_j: float = 0.0,
                 friction_brake_work_j: float = 0.0, rolling_work_j: float = 0.0,
                 aero_work_j: float = 0.0, grade_work_j: float = 0.0) -> None:
        self.position_m = position_m
        self.speed_mps = speed_mps
        self.tractive_work_j = tractive_work_j
        self.friction_brake_work_j = friction_brake_work_j
        self.rolling_work_j = rolling_work_j
        self.aero_work_j = aero_work_j
        self.grade_work_j = grade_work_j


class VehicleDynamics:
    """1-DOF train model, F - R_tot = M_eq·a (seed 002 eq. 1-3), adhesion-capped tractive effort."""

    def __init__(self, vehicle: VehicleParams, track: TrackParams) -> None:
        self.vehicle = vehicle
        self.track = track
        # (rolling, grade, adhesion) [N] of every gradient the track has: the hot loop needs no trig.
        gradients = {track.gradient_permille, *track.profile_gradient_permille}
        self._terms = {g: self._gradient_terms(g) for g in gradients}
        self._profiled = bool(track.profile_position_m)
        self._rollback_protection = vehicle.rollback_protection

    # -- helpers used by the drive, the supervisor and the sizing ------------------------------

    def resistance_n(self, speed_mps: float, gradient_permille: float) -> Resistance:
        """Resistance to motion at a speed, as if moving forward (seed 002 eq. 2)."""
        p = self.vehicle
        theta = math.atan(gradient_permille / 1000.0)
        return Resistance(
            rolling_n=p.rolling_resistance_coeff * p.weight_n * math.cos(theta),
            aero_n=p.aero_coeff_n_per_mps2 * speed_mps * abs(speed_mps),
            grade_n=p.weight_n * math.sin(theta))

    def adhesion_limit_n(self, gradient_permille: float = 0.0) -> float:
        """Largest force the driven wheels transmit, mu · adhesive weight (seed 002 §4.1)."""
        return self.vehicle.adhesive_weight_n * math.cos(math.atan(gradient_permille / 1000.0))

    def _gradient_terms(self, gradient_permille: float) -> tuple[float, float, float]:
        res = self.resistance_n(0.0, gradient_permille)
        return res.rolling_n, res.grade_n, self.adhesion_limit_n(gradient_permille)

    # -- component interface -------------------------------------------------------------------

    def initial_state(self) -> VehicleState:
        return VehicleState(position_m=self.vehicle.initial_position_m)

    def initial_output(self, state: VehicleState) -> signals.Odometry:
        return signals.Odometry(position_m=state.position_m, speed_mps=state.speed_mps,
                                gradient_permille=self._gradient_at(state.position_m))

    def step(self, state: VehicleState, *, drive_state: signals.DriveState,
             dt_s: float) -> tuple[VehicleState, signals.Odometry]:
        """Advance by dt_s with the drive's forces held over the step (zero-order hold)."""
        if not dt_s > 0.0:
            raise ValueError(f"dt_s must be > 0, got {dt_s}")
        x0 = state.position_m
        rolling, grade, adhesion = self._terms[self._gradient_at(x0)]
        # The gear's frame (module doc): speed, tractive and grade force times s; mapped back below.
        s = -1.0 if drive_state.direction < 0 else 1.0
        v0 = s * state.speed_mps
        grade = s * grade
        tractive = s * min(max(drive_state.tractive_force_n, -adhesion), adhesion)
        brake = min(max(drive_state.friction_brake_force_n, 0.0), adhesion)
        electric = -tractive if tractive < 0.0 else 0.0
        active = tractive - grade if tractive > 0.0 else -grade
        mass = self.vehicle.equivalent_mass_kg
        # The electric brake holds at rest against a forward push only, the rollback protection
        # against a backward one (see the module docstring).
        if active > 0.0:
            holding = rolling + brake + electric
        elif self._rollback_protection:
            holding = rolling + adhesion
        else:
            holding = rolling + brake

        if abs(v0) <= STANDSTILL_SPEED_MPS:
            v1, dist = _from_rest(active, holding, mass, dt_s)
        else:
            # Drag uses the speed at the start of the step (semi-implicit; a few N at 2.5 m/s).
            if v0 > 0.0:
                accel = (active - rolling - brake - electric - self.vehicle.aero_coeff_n_per_mps2 * v0 * v0) / mass
            else:
                # Rolling back (only past the holding limit): a protected vehicle's braked wheels slide.
                back = adhesion if self._rollback_protection else brake
                accel = (active + rolling + back + self.vehicle.aero_coeff_n_per_mps2 * v0 * v0) / mass
            v1 = v0 + accel * dt_s
            if v1 * v0 > 0.0:
                dist = 0.5 * (v0 + v1) * dt_s
            else:
                # Passive forces stop the vehicle inside the step: stop exactly, then restart from
                # rest only if the active forces beat the holding and push the former way.
                t_stop = -v0 / accel
                dist = 0.5 * v0 * t_stop
                if active * v0 > 0.0:
                    v1, dist_rest = _from_rest(active, holding, mass, dt_s - t_stop)
                    dist += dist_rest
                else:
                    v1 = 0.0

        # No reversal inside a step: |dist| is the path travelled. The work terms are frame-independent
        # (products of two mirrored values), the electric brake's in the gear's sense.
        path = abs(dist)
        forward = dist if dist > 0.0 else 0.0
        tractive_work = tractive * forward if electric else tractive * dist
        grade_work = grade * dist
        v1 = s * v1
        dist = s * dist
        x1 = x0 + dist
        new_state = VehicleState(
            position_m=x1, speed_mps=v1,
            tractive_work_j=state.tractive_work_j + tractive_work,
            friction_brake_work_j=state.friction_brake_work_j + brake * path,
            rolling_work_j=state.rolling_work_j + rolling * path,
            # drag ∝ v²: the mean of v0² and v1² over the path
            aero_work_j=state.aero_work_j + self.vehicle.aero_coeff_n_per_mps2 * 0.5 * (v0 * v0 + v1 * v1) * path,
            grade_work_j=state.grade_work_j + grade_work)
        return new_state, signals.Odometry(position_m=x1, speed_mps=v1, gradient_permille=self._gradient_at(x1))

    # -- internals -------------------------------------------------------------------------------

    def _gradient_at(self, position_m: float) -> float:
        return self.track.gradient_at(position_m) if self._profiled else self.track.gradient_permille

    def kinetic_energy_j(self, state: VehicleState) -> float:
        """Kinetic energy including the rotating-mass allowance [J]."""
        return 0.5 * self.vehicle.equivalent_mass_kg * state.speed_mps ** 2


def _from_rest(active_n: float, holding_n: float, mass_kg: float, dt_s: float) -> tuple[float, float]:
    """(speed, distance) after dt_s starting at rest; held while |active| <= holding."""
    if abs(active_n) <= holding_n or dt_s <= 0.0:
        return 0.0, 0.0
    accel = (active_n - math.copysign(holding_n, active_n)) / mass_kg
    return accel * dt_s, 0.5 * accel * dt_s * dt_s
