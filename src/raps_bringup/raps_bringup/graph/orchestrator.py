"""`raps run` with the node graph: the command line to a :class:`~raps_bringup.graph.graph_run.GraphConfig`,
the run, the summary printed and the reports written.

Before any node starts, everything is validated (:func:`plan_from_args`: the whole configuration,
the mission, the step, the namespaces, the number of DDS participants), the ROS domain is leased
(``--domain-id N|auto`` or ``ROS_DOMAIN_ID``; refused with its holder named while another run has
it) and the output folder is created; the nodes then get the validated values in a parameter file
and a mission file written into it (:mod:`raps_bringup.graph.param_file`).

Exit status: 0 when the mission finished; 3 when it did not within its step limit (the KPIs of
what ran, ``mission_completed: false``); 2 for an input refused before anything starts; otherwise
the run's (1 on a fault, a timeout, a bag that cannot be written or results that fail their
checks, 128 + N on signal N), with the reason and where the bag and the node logs are on stderr.
Importing this module does not import rclpy: only the run does (``raps run --engine inprocess``
never loads it).
"""
from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from raps_bringup import CommandError
from raps_bringup.dds import discovery
from raps_bringup.dds import domain_lease
from raps_bringup.graph import param_file
from raps_bringup.run import run_checks
from raps_bringup.run import run_inputs
from raps_bringup.graph import run_report
from raps_bringup.run.run_config import Config
from raps_bringup.run.inprocess_engine import (EXIT_MISSION_INCOMPLETE, check_components, default_max_steps,
                                               incomplete_message)
from raps_bringup.graph import graph_processes
from raps_bringup.dds import shutdown
from raps_bringup.graph.graph_config import DEFAULT_WINDOW, GraphConfig
from raps_bringup.graph.graph_run import run_graph
from raps_bringup.graph import progress
from raps_controller import mission_file
from raps_controller.mission import Mission
from raps_core import graph
from raps_bringup.run.options import RunOptions

MISSION_FILE = "mission.yaml"


@dataclass(frozen=True)
class RunPlan:
    """A ``raps run`` command line validated: nothing has started, nothing is written."""

    config: Config
    config_path: Path
    resolved: mission_file.ResolvedMission
    mission: Mission                   # with the run's gradient
    step_s: float
    namespaces: tuple[str, ...]
    max_steps: int


def plan_from_args(args: RunOptions, max_steps: int | None = None) -> RunPlan:
    """Validate the whole run up front; ValueError naming the culprit."""
    inputs = run_inputs.from_args(args)
    config, config_path, resolved = inputs.config, inputs.config_path, inputs.resolved
    mission, step_s = inputs.mission, inputs.step_s
    # The checks across parameters the models make when built: before the nodes build them.
    check_components(config, mission)
    run_checks.check_namespace(args.namespace)
    namespaces = args.namespaces
    discovery.needs_profile(graph_processes.process_count(len(namespaces), len(graph.NODES),
                                                    args.composed) + 1)
    limit = default_max_steps(mission, step_s) if max_steps is None else max_steps
    return RunPlan(config, config_path, resolved, mission, step_s, namespaces, limit)


def config_from_args(args: RunOptions, out_dir: Path, *, window: int = DEFAULT_WINDOW,
                     max_steps: int | None = None, plan: RunPlan | None = None) -> tuple[GraphConfig, Mission]:
    """The GraphConfig and the mission of a ``raps run`` command line; writes the nodes' parameter
    file and mission file into ``out_dir``."""
    plan = plan_from_args(args, max_steps) if plan is None else plan
    out_dir.mkdir(parents=True, exist_ok=True)
    params_file = param_file.write(plan.config, out_dir).resolve()
    mission_yaml = (out_dir / MISSION_FILE).resolve()
    mission_yaml.write_text(mission_file.normalized_mission_text(plan.resolved), encoding="utf-8")
    gradient = float(plan.mission.gradient_permille)
    overrides: dict[str, dict[str, Any]] = {
        "energy_supervisor": {"mission.name": str(mission_yaml), "mission.gradient_permille": gradient},
        # The mission's gradient is the track's, as in the in-process engine (engine.Components).
        "vehicle_dynamics": {"track.gradient_permille": gradient},
    }
    cfg = GraphConfig(params_file=params_file, step_s=float(plan.step_s), namespaces=plan.namespaces,
                      bag_dir=out_dir / "bag", log_dir=out_dir / "logs", overrides=overrides,
                      window=1 if args.realtime else window, realtime=bool(args.realtime),
                      best_effort=not (args.realtime or args.reliable),
                      max_steps=plan.max_steps, domain_id=args.domain_id,
                      composed=args.composed, bag_compression=args.bag_compression,
                      expected_sim_s=progress.nominal_duration_s(plan.mission))
    return cfg, plan.mission


def lease_domain(args: RunOptions) -> domain_lease.DomainLease:
    """The run's ROS domain (``--domain-id``, else ROS_DOMAIN_ID, else 0), leased; CommandError if not."""
    try:
        return domain_lease.lease(args.domain_id, "raps run")
    except domain_lease.DomainInUseError as err:
        raise CommandError(str(err)) from None
    except ValueError as err:
        raise CommandError(f"ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '')!r}: {err}") from None


def main(args: RunOptions) -> int:
    """``raps run`` with the graph engine; returns the exit status (see the module docstring)."""
    try:
        plan = plan_from_args(args)
    except ValueError as err:
        raise CommandError(str(err)) from None
    info = sys.stderr if args.json else sys.stdout
    if plan.resolved.note:
        print(f"raps run: {plan.resolved.note}", file=sys.stderr)
    with lease_domain(args) as lease:
        try:
            out_dir = run_checks.prepare_out_dir(Path(args.out)) if args.out else run_checks.default_out_dir()
            cfg, mission = config_from_args(args, out_dir, plan=plan)
        except (ValueError, OSError) as err:
            raise CommandError(str(err)) from None
        print(f"mission {mission.name} at {mission.gradient_permille:g} permille, step {cfg.step_s:g} s, "
              f"{len(cfg.namespaces)} vehicle(s), node graph{' (real time)' if cfg.realtime else ''}, "
              f"ROS domain {lease.domain_id}", file=info, flush=True)
        result = run_graph(cfg, lease=lease)
    status = _report(args, cfg, plan, result, out_dir)
    return shutdown.leave(status, result.teardown_finished)


def _report(args: RunOptions, cfg: GraphConfig, plan: RunPlan, result: Any, out_dir: Path) -> int:
    from raps_analysis import kpi
    if result.status not in ("finished", "max_steps"):
        print(f"raps run: {result.message}", file=sys.stderr)
        where = (f"bag with {result.steps_committed} complete step(s) closed at {cfg.bag_dir}"
                 if result.steps_committed > 0 else "no step was recorded (no bag kept)")
        if result.status == "bag_error" and result.steps_committed > 0:
            where = (f"bag with {result.steps_committed} complete step(s) at {cfg.bag_dir}, cut where the "
                     "writing failed (raps analyze reads what it holds)")
        print(f"raps run: {where}; node logs in {cfg.log_dir}", file=sys.stderr)
        return result.exit_code
    completed = result.status == "finished"
    status = 0 if completed else EXIT_MISSION_INCOMPLETE
    all_kpis = {}
    reports: dict[str, Path] = {}
    notes = [f"ROS domain {result.domain_id}"] + ([] if completed else ["the mission did not finish "
                                                                         "within its step limit"])
    day = plan.config.extra.get("duty_day")
    for ns in cfg.namespaces:
        series, kpis = run_report.series_and_kpis(cfg, ns, mission=plan.mission, day=day,
                                                  within_limit=completed)
        kpis["wall_time_s"] = result.wall_time_s
        kpis["ros_domain_id"] = result.domain_id
        if completed and not kpis["mission_completed"]:
            print(f"raps run: {ns + ': ' if ns else ''}{kpis['mission_outcome']}", file=sys.stderr)
            status = status or EXIT_MISSION_INCOMPLETE
            notes_ns = notes + [kpis["mission_outcome"]]
        else:
            notes_ns = notes
        if not completed:
            message = incomplete_message(plan.mission.name, plan.max_steps, plan.step_s,
                                         int(series["mission_phase.index"][-1]),
                                         str(series["mission_phase.name"][-1]), float(series["pack.soc"][-1]))
            print(f"raps run: {ns + ': ' if ns else ''}{message}; the KPIs are of the part that ran",
                  file=sys.stderr)
        try:
            reports[ns] = run_report.write_report(out_dir, cfg, ns, series, plan.mission.name, notes=notes_ns,
                                                  day=day, plots=args.plots)
        except run_report.analysis_report.UnwrittenFiles as unwritten:   # a full disk: the KPIs are still printed
            for line in unwritten.lines():
                print(f"raps run: {line}", file=sys.stderr)
            status = status or run_checks.EXIT_RESULT_CHECK
        all_kpis[ns] = kpis
        problem = run_checks.result_problem(kpis)
        if problem:
            print(f"raps run: {ns + ': ' if ns else ''}{problem}", file=sys.stderr)
            status = status or run_checks.EXIT_RESULT_CHECK
    first = all_kpis[cfg.namespaces[0]]
    if len(cfg.namespaces) > 1:
        for ns, kpis in all_kpis.items():
            print(f"vehicle {ns}:")
            kpi.print_summary(kpis, False)
    else:
        kpi.print_summary(first, False)
    steps = result.steps_committed - 1
    first_step_s = result.phases_s.get("command_to_first_step_s", float("nan"))
    print(f"{steps} steps in {result.wall_time_s:.2f} s wall (step 0 {first_step_s:.2f} s after the command "
          f"began); bag {cfg.bag_dir}; ROS domain {result.domain_id}")
    for ns, path in reports.items():
        print(f"{ns + ': ' if ns else ''}report {path}; "
              + (f"plots in {path.parent / 'plots'}" if args.plots else "no plots (--no-plots)"))
    if args.json:
        document = dict(first, bag=str(cfg.bag_dir))
        if len(cfg.namespaces) > 1:
            document["vehicles"] = {ns: dict(k) for ns, k in all_kpis.items()}
        print(json.dumps(kpi.json_ready(document), sort_keys=True))
    return status
