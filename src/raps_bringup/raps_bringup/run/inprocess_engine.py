"""In-process engine: the five components of docs/DESIGN.md stepped in Jacobi lockstep in one process.

Step k (t_k = k·dt) computes every component's output from its own state and the *other* components'
outputs at t_{k-1}, exactly as the node graph does with its lockstep clock, so the two engines give
the same numbers:

    supervisor  (odometry, pack)              -> drive_command, power_flow, mission_phase
    drive       (drive_command, odometry, pack) -> drive_state
    vehicle     (drive_state)                 -> odometry
    bms         (drive_state, power_flow)     -> pack
    chopper     (power_flow, pack at t_k)     -> chopper   (a leaf: follows the battery)

Sample 0 holds the initial outputs. The run ends at the first step whose MissionPhase.finished is
true (that sample is recorded and is the last); the graph orchestrator ends at the same step.
``max_steps`` (default :func:`default_max_steps`: 4 × the mission's timed duration plus 600 s per
traction phase, in steps; the graph stops at the same limit) guards against a mission that cannot
finish (e.g. a pack at its DOD limit without a genset): :class:`MissionIncomplete` carries what was
simulated, and ``raps run`` reports it with ``mission_completed: false`` and exit status 3.
"""
from __future__ import annotations

import dataclasses
import gc
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from raps_analysis import kpi
from raps_analysis.run_kpis import run_kpis as all_kpis
from raps_bms.bms import Bms
from raps_bringup import CommandError
from raps_bringup.run import run_checks
from raps_bringup.run import run_inputs
# load_config and Config are part of this module's interface: callers run what they load.
from raps_bringup.run.run_config import Config, load_config
from raps_controller.inprocess_loop import Lockstep, Rows
from raps_controller import mission_file
from raps_controller.loads import Loads
from raps_controller.mission import KIND_TRACTION, Mission
from raps_controller.supervisor import EnergySupervisor
from raps_core import graph
from raps_core.parameters import check_step_s
from raps_bringup.run.options import RunOptions
from raps_plant.braking_chopper import BrakingChopper
from raps_plant.diesel_generator import DieselGenerator
from raps_plant.traction_drive import TractionDrive
from raps_plant.vehicle_dynamics import VehicleDynamics

# The signals of a recorded row, in row order (see simulate): the graph's series signals.
SIGNALS = graph.SERIES_SIGNALS


class Components:
    """The five components built from one configuration and one mission."""

    def __init__(self, config: Config, mission: Mission) -> None:
        p = config.params
        # The mission's track: its gradient and, with a track file, the profile along the chainage.
        track = dataclasses.replace(p["track"], **mission.track_parameters())
        self.mission = mission
        self.genset = DieselGenerator(p["genset"])
        self.chopper = BrakingChopper(p["chopper"])
        self.drive = TractionDrive(p["drive"])
        self.vehicle = VehicleDynamics(p["vehicle"], track)
        self.bms = Bms(p["battery"], p["bms"])
        self.supervisor = EnergySupervisor(p["supervisor"], mission=mission, loads=Loads(p["loads"]),
                                           vehicle=p["vehicle"], drive=p["drive"], genset=self.genset,
                                           chopper=self.chopper)


EXIT_MISSION_INCOMPLETE = 3


class SimulationFailed(RuntimeError):
    """A model raised an arithmetic error mid-run (a parameter at the edge of its range)."""


class MissionIncomplete(RuntimeError):
    """The mission did not finish within the step limit; ``series`` and ``steps`` hold what ran."""

    def __init__(self, message: str, series: dict[str, np.ndarray], steps: int) -> None:
        super().__init__(message)
        self.series = series
        self.steps = steps


def check_components(config: Config, mission: Mission) -> None:
    """Build the components once, for the checks across parameters that only the models make (a
    genset power above its rating); ValueError naming them, before anything runs."""
    Components(config, mission)


def default_max_steps(mission: Mission, dt_s: float) -> int:
    """The step limit of a mission in both engines: 4 × its timed duration plus 600 s per traction
    phase and 60 s, in steps of ``dt_s``."""
    traction = sum(1 for ph in mission.phases if ph.kind == KIND_TRACTION)
    return int(math.ceil((4.0 * mission.timed_duration_s() + 600.0 * traction + 60.0) / dt_s))


def simulate(config: Config, mission: Mission, dt_s: float, *, max_steps: int | None = None,
             record: bool = True) -> tuple[dict[str, np.ndarray], int]:
    """Run ``mission`` at step ``dt_s``; returns (series, steps). ``record=False`` keeps only the last sample.

    Raises ValueError for a step outside ``STEP_S_RANGE`` and :class:`MissionIncomplete` when the
    mission has not finished after ``max_steps`` steps.
    """
    dt_s = check_step_s(dt_s, "step_s")
    c = Components(config, mission)
    limit = default_max_steps(mission, dt_s) if max_steps is None else max_steps
    try:
        loop = Lockstep(c.supervisor, c.drive, c.vehicle, c.bms, c.chopper)
    except ArithmeticError as err:
        raise SimulationFailed(_failure("at the start", err)) from err
    # The loop and the recording are compiled with the supervisor (raps_controller.inprocess_loop).
    rows = Rows()
    loop.record(rows)
    # The loop allocates only acyclic objects, which reference counting frees; the cyclic collector
    # would run every few hundred allocations for nothing.
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        finished = loop.run(dt_s, limit, rows if record else None)
    except ArithmeticError as err:
        phase = loop.phase
        raise SimulationFailed(_failure(f"at t = {loop.steps * dt_s:g} s (phase {phase.index} {phase.name!r})",
                                        err)) from err
    finally:
        if gc_was_enabled:
            gc.enable()
    steps, phase, pack = loop.steps, loop.phase, loop.pack
    if not record:
        loop.record(rows)
    series = rows_series(rows, dt_s, last_step=steps)
    if not finished:
        raise MissionIncomplete(incomplete_message(mission.name, limit, dt_s, phase.index, phase.name,
                                                   pack.soc), series, steps)
    return series, steps


def _failure(where: str, err: ArithmeticError) -> str:
    return (f"the simulation failed {where}: {type(err).__name__}: {err}: a parameter is beyond what "
            "the models can simulate (please report it with the configuration)")


def incomplete_message(mission: str, limit: int, dt_s: float, phase_index: int, phase_name: str,
                       soc: float) -> str:
    """Why a run ended at its step limit, and where it was (the same words in both engines)."""
    return (f"mission {mission!r} did not finish within its limit of {limit} steps of {dt_s:g} s "
            f"({limit * dt_s:g} s of simulated time; at the end in phase {phase_index} {phase_name!r}, "
            f"SOC {soc:.3f})")


def rows_series(rows: Rows, dt_s: float, last_step: int) -> dict[str, np.ndarray]:
    """The recorded rows as ``"<signal>.<field>"`` arrays plus ``time_s``; ``last_step`` is the step
    number of the last row (rows of every step, or of the first and the last)."""
    series: dict[str, np.ndarray] = {}
    n = rows.count
    text = {"mission_phase.mission": rows.mission, "mission_phase.name": rows.name}
    for (name, signal), flat in zip(SIGNALS.items(), rows.numeric()):
        fields = [f"{name}.{f.name}" for f in dataclasses.fields(signal)]
        numeric = [f for f in fields if f not in text]
        table = np.frombuffer(flat, dtype="<f8").reshape(n, len(numeric)).T
        for j, field in enumerate(numeric):
            series[field] = table[j].copy()
        for field in fields:
            if field in text:
                series[field] = np.array(text[field], dtype=object)
    steps = np.arange(n, dtype=float) if n == last_step + 1 else np.array([0.0, float(last_step)])
    series["time_s"] = steps * dt_s
    return series


def run(mission: str | Mission | None = None, *, gradient_permille: float | None = None,
        step_s: float | None = None, config: str | Path | Config | None = None,
        max_steps: int | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Run a mission in process: (series, KPIs). ``gradient_permille`` None keeps the mission's own.

    Raises :class:`MissionIncomplete` (with the series so far) if it does not finish.
    """
    cfg = config if isinstance(config, Config) else load_config(config)
    if isinstance(mission, Mission):
        m = mission if gradient_permille is None else mission.with_gradient(gradient_permille)
    else:
        m = mission_file.resolve(mission, gradient_permille=gradient_permille).mission
    dt = cfg.step_s if step_s is None else step_s
    start = time.perf_counter()
    series, _ = simulate(cfg, m, dt, max_steps=max_steps)
    wall = time.perf_counter() - start
    return series, run_kpis(series, dt, cfg, wall, completed=True, mission=m)


def run_kpis(series: dict[str, np.ndarray], dt_s: float, cfg: Config, wall_s: float, *,
             completed: bool, mission: Mission | None = None) -> dict[str, Any]:
    """The KPIs of a run (:func:`raps_analysis.run_kpis.run_kpis`) with ``wall_time_s``;
    ``completed`` False: stopped at the step limit."""
    kpis = all_kpis(series, dt_s, co2_kg_per_kg_fuel=cfg.params["genset"].co2_per_fuel_kgpkg,
                    mission=mission, day=cfg.extra.get("duty_day"), within_limit=completed)
    kpis["wall_time_s"] = wall_s
    return kpis


def main(args: RunOptions) -> int:
    """``raps run --engine inprocess``: run, print the summary table (and one JSON line last with --json).

    Exit status 0, 3 when the mission did not finish within its step limit (KPIs of what ran,
    ``mission_completed: false``), 1 when the run's results fail their checks; a bad input is a
    CommandError (status 2) before anything runs.
    """
    run_checks.refuse_graph_only(args)
    try:
        inputs = run_inputs.from_args(args)
        cfg, resolved, mission, step_s = inputs.config, inputs.resolved, inputs.mission, inputs.step_s
        check_components(cfg, mission)
        out = run_checks.prepare_out_dir(Path(args.out)) if args.out else None
    except ValueError as err:
        raise CommandError(str(err)) from None
    if resolved.note:
        print(f"raps run: {resolved.note}", file=sys.stderr)
    start = time.perf_counter()
    status = 0
    try:
        series, steps = simulate(cfg, mission, step_s)
    except MissionIncomplete as incomplete:
        series, steps = incomplete.series, incomplete.steps
        print(f"raps run: {incomplete}; the KPIs are of the part that ran", file=sys.stderr)
        status = EXIT_MISSION_INCOMPLETE
    except SimulationFailed as failed:
        print(f"raps run: {failed}", file=sys.stderr)
        return run_checks.EXIT_RESULT_CHECK
    kpis = run_kpis(series, step_s, cfg, time.perf_counter() - start, completed=status == 0,
                    mission=mission)
    if not kpis["mission_completed"]:
        if status == 0:
            print(f"raps run: {kpis['mission_outcome']}", file=sys.stderr)
        status = EXIT_MISSION_INCOMPLETE
    print(f"mission {mission.name} at {mission.gradient_permille:g} permille, step {step_s:g} s "
          f"({steps} steps), in-process engine")
    problem = run_checks.result_problem(kpis)
    if problem:
        print(f"raps run: {problem}", file=sys.stderr)
        status = status or run_checks.EXIT_RESULT_CHECK
    if out is not None:
        from raps_analysis import analysis_report
        from raps_core.share import vehicle_config
        try:
            path = analysis_report.write_run_report(
                out, series, co2_kg_per_kg_fuel=cfg.params["genset"].co2_per_fuel_kgpkg,
                config=args.config or vehicle_config(), title=f"RAPS run report: {mission.name} (in-process)",
                notes=[] if kpis["mission_completed"] else [kpis["mission_outcome"]],
                day=cfg.extra.get("duty_day"), plots=args.plots)
            print(f"report {path}{'' if args.plots else '; no plots (--no-plots)'}")
        except analysis_report.UnwrittenFiles as unwritten:   # a full disk: the KPIs below are still printed
            for line in unwritten.lines():
                print(f"raps run: {line}", file=sys.stderr)
            status = status or run_checks.EXIT_RESULT_CHECK
    kpi.print_summary(kpis, args.json)
    return status
