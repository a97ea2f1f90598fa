"""``raps run --vehicle service_van|service_truck_pto``: a service day through the node graph (default) or
in-process (``--engine inprocess``: ``raps_service.service_report.run_and_report``).

The graph is ``raps_core.graph.SERVICE`` (cycle vehicle, powertrain, raps_bms battery, supervisor) on the
lockstep protocol of the APLA100-E's, started by :func:`raps_bringup.graph.graph_run.run_graph` with the node
parameter file of the configuration as loaded (``raps_service.node_parameters``, written to
``<out>/parameters.yaml``). The run ends at the day's end (the supervisor's MissionPhase). The series are
read back from the bag; the idling baseline the KPIs are judged against is the same day of the vehicle
without RAPS, which has no pack and so no graph of its own: it runs in-process, as for ``--engine
inprocess``, so both engines print the same KPIs. Importing this module does not import rclpy.
"""
from __future__ import annotations

import datetime
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from raps_bringup import CommandError
from raps_bringup.dds import domain_lease
from raps_bringup.run import overrides
from raps_bringup.graph import service_series
from raps_bringup.dds import shutdown
from raps_bringup.graph.graph_config import DEFAULT_WINDOW, GraphConfig, RunResult
from raps_bringup.graph.graph_run import run_graph
from raps_core import graph
from raps_core.parameters import COMMAND_LINE
from raps_bringup.run.options import RunOptions
from raps_analysis.kpi import json_ready
from raps_service import service_engine, node_parameters, service_kpi
from raps_service.service_config import ServiceConfig, load_config
from raps_service.service_day import build_day

PARAMETER_FILE = "parameters.yaml"


def graph_config(cfg: ServiceConfig, out_dir: Path, *, namespaces: tuple[str, ...] = ("",),
                 realtime: bool = False, reliable: bool = False, domain_id: int | None = None,
                 source: str = "", bag_compression: str = "zstd") -> GraphConfig:
    """The GraphConfig of a service day; writes the node parameter file into ``out_dir``.

    ``domain_id``: the ROS domain to lease (None: ROS_DOMAIN_ID; -1: the lowest free one)."""
    params_file = node_parameters.write(cfg, out_dir / PARAMETER_FILE, source or cfg.name).resolve()
    vehicle = graph.GRAPHS.get(cfg.name, graph.SERVICE)
    return GraphConfig(params_file=params_file, step_s=cfg.step_s, namespaces=namespaces,
                       bag_dir=out_dir / "bag", log_dir=out_dir / "logs", nodes=vehicle.nodes,
                       overrides={"cycle_vehicle": {"robot_model": cfg.name if cfg.name in graph.GRAPHS
                                                    else "service_van"}},   # its URDF
                       window=1 if realtime else DEFAULT_WINDOW, realtime=realtime,
                       best_effort=not (realtime or reliable), domain_id=domain_id,
                       topics=vehicle.topics, bag_compression=bag_compression)


def run_day(cfg: ServiceConfig, out_dir: Path, **options: Any
            ) -> tuple[RunResult, GraphConfig, dict[str, tuple[dict[str, np.ndarray], dict[str, Any]]]]:
    """Run the day through the graph: (result, its GraphConfig, namespace -> (series, KPIs)); the series
    hold the baseline's under ``baseline.``. No series when the run did not finish."""
    start = time.perf_counter()
    gcfg = graph_config(cfg, out_dir, **options)
    result = run_graph(gcfg)
    if result.status != "finished":
        return result, gcfg, {}
    day = build_day(cfg.params["day"], cfg.step_s)
    base = service_engine.simulate(cfg, baseline=True, day=day)
    runs = {}
    for ns in gcfg.namespaces:
        series, _meta = service_series.read(gcfg.bag_dir, ns, day)
        if len(series["time_s"]) != day.steps + 1:
            raise ValueError(f"{gcfg.bag_dir}: {len(series['time_s'])} steps recorded for {ns or '/'}, "
                             f"the day has {day.steps + 1}")
        kpis = service_kpi.compute(series, base, cfg, day)
        series.update({f"baseline.{k}": v for k, v in base.items()})
        runs[ns] = (series, kpis)
    wall = time.perf_counter() - start
    for _, kpis in runs.values():
        kpis["wall_time_s"] = wall
    return result, gcfg, runs


def main(args: RunOptions) -> int:
    """``raps run`` for a service vehicle; returns the exit status (the graph run's on a fault)."""
    for option in args.given({"step_s": None, "gradient_permille": None}):
        raise CommandError(f"--{option.replace('_', '-')} does not apply to a service vehicle: its day is the "
                           "configuration's day section at its sim.step_s (the drive cycle's own 1 s)")
    if args.composed is not None:
        raise CommandError("--composed does not apply to a service vehicle: its graph runs a process per "
                           "node (composed containers hold the APLA100-E's nodes)")
    source = args.config or args.vehicle or "service_van"
    try:
        cfg = load_config(source, overrides.of(args.set, args.initial_soc, overrides.SERVICE_INITIAL_SOC),
                          override_label=COMMAND_LINE)
    except ValueError as err:
        raise CommandError(str(err)) from None
    if args.engine == "inprocess":
        from raps_service.service_report import run_and_report
        run_and_report(cfg, args.out, packs=args.packs, as_json=args.json, plots=args.plots)
        return 0
    out_dir = Path(args.out) if args.out else \
        Path("runs") / datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    bag_dir = out_dir / "bag"
    if bag_dir.exists() and any(bag_dir.iterdir()):
        raise CommandError(f"{bag_dir} already holds a recording; choose another --out")
    as_json = bool(args.json)
    namespaces = args.namespaces
    print(f"{cfg.name}: service day, step {cfg.step_s:g} s, {len(namespaces)} vehicle(s), node graph"
          f"{' (real time)' if args.realtime else ''}",
          file=sys.stderr if as_json else sys.stdout, flush=True)
    try:
        result, gcfg, runs = run_day(cfg, out_dir, namespaces=namespaces,
                                     realtime=bool(args.realtime),
                                     reliable=bool(args.reliable),
                                     domain_id=args.domain_id, source=str(source),
                                     bag_compression=args.bag_compression)
    except domain_lease.DomainInUseError as err:
        raise CommandError(str(err)) from None
    except ValueError as err:
        # Too many DDS participants for the domain, or a bag that does not read back as the day.
        print(f"raps run: {err}", file=sys.stderr)
        return 1
    status = _report(args, result, gcfg, runs, cfg, out_dir)
    return shutdown.leave(status, result.teardown_finished)


def _report(args: RunOptions, result: RunResult, gcfg: GraphConfig,
            runs: dict[str, tuple[dict[str, np.ndarray], dict[str, Any]]], cfg: ServiceConfig, out_dir: Path) -> int:
    """Summary, reports and JSON of a finished run; the exit status."""
    as_json = bool(args.json)
    if result.status != "finished":
        print(f"raps run: {result.message}", file=sys.stderr)
        print(f"raps run: bag with {max(result.steps_committed, 0)} complete step(s) at {gcfg.bag_dir}; "
              f"node logs in {gcfg.log_dir}", file=sys.stderr)
        return result.exit_code
    from raps_service.pack_study import study
    from raps_service.service_report import write_report
    rows = study(cfg) if args.packs else None
    for ns, (series, kpis) in runs.items():
        if len(runs) > 1:
            print(f"vehicle {ns}:")
        service_kpi.print_summary(kpis)
        folder = out_dir if len(runs) == 1 else out_dir / ns.strip("/").replace("/", "_")
        print(f"report: {write_report(folder, series, kpis, cfg, rows, plots=args.plots)}")
    print(f"{result.steps_committed - 1} steps in {result.wall_time_s:.2f} s wall; bag {gcfg.bag_dir}")
    if as_json:
        first = runs[gcfg.namespaces[0]][1]
        document = dict(first, bag=str(gcfg.bag_dir))
        if len(runs) > 1:
            document["vehicles"] = {ns: k for ns, (_, k) in runs.items()}
        print(json.dumps(json_ready(document), sort_keys=True))
    return 0
