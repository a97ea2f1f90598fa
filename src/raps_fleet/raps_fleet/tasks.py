"""The task model: steps a vehicle is asked to do, and the plan that accepts or refuses them.

A task is a list of steps done in order (raps_msgs/action/Task is its ROS form):

- ``drive``: drive to a chainage, in either direction, and stop there;
- ``work``: stand where the vehicle is for a duration with an equipment load on the DC bus;
- ``charge``: drive to a charger (a given one or the nearest) and charge until the SOC reaches a target.

:func:`plan_task` forecasts each step from the vehicle's position and SOC with
:class:`raps_fleet.forecast.EnergyForecaster`, resolves the defaults (cruise speed, charger, target SOC)
and refuses a task that leaves the track, asks for more than the vehicle can, or needs more energy
than the pack holds above its floor before the next charge (the forecast with a margin:
``TaskParams.energy_margin``). :class:`raps_fleet.task_manager.TaskManager` runs accepted tasks.

SOC here is what the vehicle reports, the BMS estimate: a fleet stack sees nothing else.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from raps_core import signals
from raps_core.parameters import param, validate

from raps_fleet.chargers import ChargerSet
from raps_fleet.forecast import J_PER_KWH, EnergyForecaster
from raps_fleet.track_map import TrackMap

KIND_DRIVE = "drive"
KIND_WORK = "work"
KIND_CHARGE = "charge"
KINDS = (KIND_DRIVE, KIND_WORK, KIND_CHARGE)

# raps_msgs/TaskCommand.MODE_*
MODE_IDLE, MODE_DRIVE, MODE_WORK, MODE_CHARGE, MODE_HOLD = 0, 1, 2, 3, 4
# raps_msgs/action/Task result OUTCOME_*
OUTCOME_COMPLETED, OUTCOME_CANCELLED, OUTCOME_REFUSED, OUTCOME_FAILED = 0, 1, 2, 3
OUTCOME_NAMES = ("completed", "cancelled", "refused", "failed")
# raps_msgs/action/Task feedback PHASE_*
PHASE_QUEUED, PHASE_DRIVING, PHASE_WORKING, PHASE_CHARGING, PHASE_STOPPING, PHASE_PAUSED = 0, 1, 2, 3, 4, 5

NAN = math.nan


def _finite(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _defaulted(value: object) -> bool:
    """0 (the message default) or NaN: the field takes its default."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and (value == 0.0 or math.isnan(value)))


@dataclass(frozen=True)
class TaskStep:
    """One step of a task (raps_msgs/TaskStep); fields a kind does not use are ignored."""

    kind: str
    name: str = ""
    target_chainage_m: float = NAN
    speed_mps: float = NAN          # 0 or NaN: TaskParams.default_speed_mps
    duration_s: float = NAN
    equipment_power_w: float = 0.0
    charger_id: str = ""            # empty: the nearest charger
    target_soc: float = NAN         # 0 or NaN: TaskParams.default_target_soc

    def __post_init__(self) -> None:
        where = f"step {self.name!r}" if self.name else f"{self.kind} step"
        if self.kind not in KINDS:
            raise ValueError(f"{where}: kind = {self.kind!r} is not one of {{{', '.join(KINDS)}}}")
        if not _defaulted(self.speed_mps) and not (_finite(self.speed_mps) and self.speed_mps > 0.0):
            raise ValueError(f"{where}: speed_mps = {self.speed_mps!r} must be > 0 [m/s] (0 or NaN: the default)")
        if self.kind == KIND_DRIVE and not _finite(self.target_chainage_m):
            raise ValueError(f"{where}: target_chainage_m = {self.target_chainage_m!r} must be a finite chainage [m]")
        if self.kind == KIND_WORK:
            if not (_finite(self.duration_s) and self.duration_s > 0.0):
                raise ValueError(f"{where}: duration_s = {self.duration_s!r} must be > 0 [s]")
            if not (_finite(self.equipment_power_w) and self.equipment_power_w >= 0.0):
                raise ValueError(f"{where}: equipment_power_w = {self.equipment_power_w!r} must be >= 0 [W]")
        if self.kind == KIND_CHARGE and not _defaulted(self.target_soc) and not (
                _finite(self.target_soc) and 0.0 < self.target_soc <= 1.0):
            raise ValueError(f"{where}: target_soc = {self.target_soc!r} must be in (0, 1] (0 or NaN: the default)")

    @classmethod
    def drive(cls, target_chainage_m: float, speed_mps: float = NAN, name: str = "") -> "TaskStep":
        return cls(KIND_DRIVE, name=name, target_chainage_m=target_chainage_m, speed_mps=speed_mps)

    @classmethod
    def work(cls, duration_s: float, equipment_power_w: float = 0.0, name: str = "") -> "TaskStep":
        return cls(KIND_WORK, name=name, duration_s=duration_s, equipment_power_w=equipment_power_w)

    @classmethod
    def charge(cls, target_soc: float = NAN, charger_id: str = "", speed_mps: float = NAN,
               name: str = "") -> "TaskStep":
        return cls(KIND_CHARGE, name=name, target_soc=target_soc, charger_id=charger_id, speed_mps=speed_mps)

    def describe(self) -> str:
        """'drive to 1200 m', 'work 600 s at 6.0 kW', 'charge at depot to SOC 0.95'."""
        if self.kind == KIND_DRIVE:
            return f"drive to {self.target_chainage_m:g} m"
        if self.kind == KIND_WORK:
            return f"work {self.duration_s:g} s at {self.equipment_power_w / 1000.0:.1f} kW"
        where = f"at {self.charger_id}" if self.charger_id else "at the nearest charger"
        target = "" if _defaulted(self.target_soc) else f" to SOC {self.target_soc:.2f}"
        return f"charge {where}{target}"


@dataclass(frozen=True)
class Task:
    """A named list of steps."""

    task_id: str
    steps: tuple[TaskStep, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.task_id, str):
            raise ValueError(f"task_id = {self.task_id!r} must be a string")
        if not self.steps:
            raise ValueError(f"task {self.task_id!r} has no steps")
        object.__setattr__(self, "steps", tuple(self.steps))


@dataclass(frozen=True)
class TaskParams:
    """How tasks are run (section ``tasks`` of a fleet configuration)."""

    default_speed_mps: float = param(2.5, lo=0.0, lo_open=True, hi=30.0,
                                     doc="cruise speed of a step that gives none [m/s]; seed 002 Table 1: "
                                         "9 km/h, the maximum in working mode")
    max_speed_mps: float = param(2.5, lo=0.0, lo_open=True, hi=30.0,
                                 doc="fastest cruise speed a step may ask for [m/s]; seed 002 Table 1 (9 km/h)")
    arrival_tolerance_m: float = param(0.5, lo=0.0, lo_open=True, hi=100.0,
                                       doc="a stop this close to the target counts as arrived [m]; assumption")
    charger_reach_m: float = param(2.0, lo=0.0, lo_open=True, hi=100.0,
                                   doc="how far from a charger the vehicle may stand to plug in [m]; assumption")
    default_target_soc: float = param(0.95, lo=0.0, lo_open=True, hi=1.0,
                                      doc="SOC a charge step charges to when it gives none [-]; seed 000: "
                                          "overnight charge to 95 %")
    stall_timeout_s: float = param(60.0, lo=0.0, lo_open=True,
                                   doc="a drive standing this long short of its target fails [s]; assumption")
    energy_margin: float = param(0.1, lo=0.0, hi=1.0,
                                 doc="share added to the forecast energy before comparing it with the energy "
                                     "above the floor [-]; assumption: the forecast ignores regeneration and "
                                     "pack losses, which partly cancel")
    max_queued_tasks: int = param(8, lo=0, hi=1000, doc="tasks that may wait behind the running one [-]; assumption")
    # False for a vehicle that cannot drive backwards: a step whose leg runs backwards is refused, saying so.
    reverse: bool = True

    def __post_init__(self) -> None:
        validate(self, "tasks.")
        if not isinstance(self.reverse, bool):
            raise ValueError(f"tasks.reverse = {self.reverse!r} is not allowed: one of true, false")
        if self.default_speed_mps > self.max_speed_mps:
            raise ValueError(f"tasks.default_speed_mps = {self.default_speed_mps} exceeds "
                             f"tasks.max_speed_mps = {self.max_speed_mps}")


@dataclass(frozen=True)
class Observation:
    """What the vehicle reports at one instant (from Odometry and PackState)."""

    time_s: float
    position_m: float
    speed_mps: float
    soc: float                      # BMS estimate [0-1]
    voltage_v: float = NAN
    energy_out_j: float = 0.0       # pack counters (PackState.energy_out_j / energy_in_j)
    energy_in_j: float = 0.0

    @classmethod
    def from_signals(cls, time_s: float, odometry: signals.Odometry, pack: signals.PackState) -> "Observation":
        return cls(time_s=time_s, position_m=odometry.position_m, speed_mps=odometry.speed_mps,
                   soc=pack.soc_estimated, voltage_v=pack.voltage_v, energy_out_j=pack.energy_out_j,
                   energy_in_j=pack.energy_in_j)


@dataclass(frozen=True)
class VehicleCommand:
    """What the vehicle should do now (raps_msgs/TaskCommand)."""

    mode: int = MODE_IDLE
    task_id: str = ""
    step_index: int = 0
    target_chainage_m: float = NAN
    direction: int = 0
    speed_mps: float = 0.0
    equipment_power_w: float = 0.0
    charger_id: str = ""
    charge_power_w: float = 0.0


@dataclass(frozen=True)
class StepPlan:
    """A step with its defaults resolved and its forecast from where the previous step ends."""

    step: TaskStep
    start_m: float
    end_m: float                    # drive: the target; charge: the charger; work: where it stands
    speed_mps: float
    charger_id: str                 # charge steps
    target_soc: float               # charge steps
    duration_s: float               # driving + standing/charging
    energy_j: float                 # drawn from the pack (charging not subtracted)
    soc_end: float


@dataclass(frozen=True)
class Plan:
    """Forecast of a step list; ``refusal`` names the first reason it cannot be done ('' if none)."""

    steps: tuple[StepPlan, ...]
    duration_s: float
    energy_j: float
    soc_end: float
    end_m: float
    refusal: str = ""

    @property
    def energy_kwh(self) -> float:
        return self.energy_j / J_PER_KWH


@dataclass(frozen=True)
class Submission:
    """Answer to a submitted task: accepted (and where in the queue) or refused with a reason."""

    accepted: bool
    task_id: str
    reason: str = ""
    queue_position: int = 0         # 0: runs now
    plan: Plan | None = None


@dataclass(frozen=True)
class TaskResult:
    """How a task ended, and its KPIs (raps_msgs/action/Task result)."""

    task_id: str
    outcome: int
    reason: str = ""
    steps_completed: int = 0
    steps_total: int = 0
    energy_used_kwh: float = 0.0
    energy_charged_kwh: float = 0.0
    distance_m: float = 0.0
    duration_s: float = 0.0
    soc_start: float = NAN
    soc_end: float = NAN

    @property
    def outcome_name(self) -> str:
        return OUTCOME_NAMES[self.outcome]


@dataclass(frozen=True)
class TaskFeedback:
    """Progress of a task (raps_msgs/action/Task feedback)."""

    task_id: str
    phase: int
    time_s: float
    queue_position: int = 0
    current_step: int = 0
    steps_total: int = 0
    current_kind: str = ""
    current_step_name: str = ""
    position_m: float = NAN
    speed_mps: float = NAN
    soc: float = NAN
    step_eta_s: float = NAN
    eta_s: float = NAN
    energy_forecast_kwh: float = NAN
    soc_forecast_end: float = NAN


def _kwh(j: float) -> str:
    return f"{j / J_PER_KWH:.1f} kWh"


def plan_task(steps: tuple[TaskStep, ...] | list[TaskStep], *, start_m: float, start_soc: float,
              forecaster: EnergyForecaster, chargers: ChargerSet, track: TrackMap, params: TaskParams) -> Plan:
    """Forecast ``steps`` from a position and SOC; every step is forecast even after a refusal."""
    x, soc = start_m, start_soc
    available = forecaster.available_energy_j(soc)      # above the floor at the last charge (or now)
    since = 0.0                                          # forecast drawn since then
    margin = 1.0 + params.energy_margin
    refusal = ""
    plans: list[StepPlan] = []
    total_time = total_energy = 0.0
    soc_max = forecaster.model.bms.soc_max

    def refuse(text: str) -> None:
        nonlocal refusal
        refusal = refusal or text

    def draw(energy_j: float, what: str) -> None:
        nonlocal since, soc
        since += energy_j
        soc = forecaster.soc_after(soc, energy_j)
        if since * margin > available:
            refuse(f"not enough energy {what}: needs {_kwh(since * margin)}, {_kwh(available)} available "
                   f"above the DOD floor (SOC {forecaster.soc_floor:.2f})")

    def backwards(label: str, from_m: float, to_m: float) -> None:
        if not params.reverse and to_m < from_m - params.arrival_tolerance_m:
            refuse(f"{label}: the leg from {from_m:g} m to {to_m:g} m runs backwards, and this vehicle "
                   "cannot reverse (tasks.reverse false)")

    for i, step in enumerate(steps):
        label = f"step {i + 1} ({step.name + ': ' if step.name else ''}{step.describe()})"
        speed = params.default_speed_mps if _defaulted(step.speed_mps) else step.speed_mps
        if speed > params.max_speed_mps:
            refuse(f"{label}: speed_mps = {speed:g} exceeds the vehicle's maximum {params.max_speed_mps:g} m/s")
            speed = params.max_speed_mps
        start, charger_id, target_soc = x, "", NAN
        if step.kind == KIND_DRIVE:
            if not track.contains(step.target_chainage_m):
                refuse(f"{label}: {step.target_chainage_m:g} m is off the track "
                       f"[{track.start_m:g}, {track.end_m:g}] m")
            backwards(label, x, step.target_chainage_m)
            leg = forecaster.drive(x, step.target_chainage_m, speed)
            x = step.target_chainage_m
            draw(leg.energy_j, f"for {label}")
            duration, energy = leg.duration_s, leg.energy_j
        elif step.kind == KIND_WORK:
            leg = forecaster.stand(step.duration_s, step.equipment_power_w)
            draw(leg.energy_j, f"for {label}")
            duration, energy = leg.duration_s, leg.energy_j
        else:
            charger = chargers.get(step.charger_id) if step.charger_id else chargers.nearest(x)
            target_soc = params.default_target_soc if _defaulted(step.target_soc) else step.target_soc
            if charger is None:
                refuse(f"{label}: " + (f"no charger {step.charger_id!r} on this track ({chargers.describe()})"
                                       if step.charger_id else "there is no charger on this track"))
                plans.append(StepPlan(step, x, x, speed, step.charger_id, target_soc, 0.0, 0.0, soc))
                continue
            if target_soc > soc_max:
                refuse(f"{label}: target_soc = {target_soc:g} exceeds the BMS ceiling {soc_max:g}")
            charger_id = charger.charger_id
            backwards(label, x, charger.chainage_m)
            leg = forecaster.drive(x, charger.chainage_m, speed)
            x = charger.chainage_m
            draw(leg.energy_j, f"to reach the charger at {charger.chainage_m:g} m")
            charge_s = forecaster.charge_time_s(charger, soc, target_soc)
            if math.isinf(charge_s):
                refuse(f"{label}: charger {charger_id} delivers {charger.dc_power_w / 1000.0:.1f} kW, no more than "
                       f"the {forecaster.aux_power_w / 1000.0:.1f} kW the vehicle draws standing")
            elif soc < target_soc:
                soc = target_soc
                available, since = forecaster.available_energy_j(soc), 0.0
            duration, energy = leg.duration_s + charge_s, leg.energy_j
        total_time += duration
        total_energy += energy
        plans.append(StepPlan(step, start, x, speed, charger_id, target_soc, duration, energy, soc))
    return Plan(steps=tuple(plans), duration_s=total_time, energy_j=total_energy, soc_end=soc, end_m=x,
                refusal=refusal)
