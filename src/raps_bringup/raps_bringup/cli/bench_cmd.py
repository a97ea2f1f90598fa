"""`raps bench`: the speed figures, printed, each with its reference run and goal beside it
(bench_goals.py), never asserted in tests.

- in-process engine: the 2-hour shift at 0.1 s (goal: < 1 s wall, >= 7 200 x real time);
- node graph: the same mission through five node processes (goal: >= 100 x real time);
- bag reading: read_series on a bag of the 2-hour size (goal: analysis < 10 s);
- service: the seed-000 service vehicle's backward-looking engine on its UDDS day (steps/s, × real time);
- study: a design study on 1 and 2 Dask workers against bare runs and a process pool;
- fleet: how many vehicles run at real time and their memory, one process per node and composed.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from raps_bringup import CommandError
from raps_bringup.run import overrides
from raps_bringup.graph.graph_config import DEFAULT_WINDOW
from raps_bringup.cli import bench_goals
from raps_bringup.cli.run_cmd import cpu_list, step_seconds
from raps_bringup.run.arguments import positive_int
from raps_bringup.run.options import RunOptions


# service: the backward-looking engine on a UDDS service day; study: Dask against a process pool;
# fleet: vehicles held at real time and memory per vehicle, per process mode.
PARTS = ("inprocess", "graph", "bag", "service", "study", "fleet")
FLEET_LAYOUTS = ("process", "composed", "one_process", "grouped", "live_grouped")


def _fleet_sizes(text: str) -> tuple[int, ...]:
    from raps_bringup.cli.fleet_bench import fleet_sizes
    return fleet_sizes(text)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mission", default="shift_2h", help="mission name or YAML file (default: shift_2h)")
    parser.add_argument("--step-s", type=step_seconds, default=0.1, help="simulation step [s] (default: 0.1)")
    parser.add_argument("--only", choices=PARTS, action="append",
                        help="run only these parts (repeatable; default: all)")
    parser.add_argument("--fleet-sizes", type=_fleet_sizes, default=None, metavar="N[,N...]",
                        help="the fleet part: just these sizes, a line per size and layout")
    parser.add_argument("--fleet-layout", choices=FLEET_LAYOUTS, action="append", default=None,
                        help="the fleet part: only this layout (repeatable; default: process and composed): a process "
                             "per node, per vehicle (--composed vehicle), one for all (--composed all), "
                             "--fleet-containers processes (--composed N), or those through raps run --live "
                             "with a task server and a VDA 5050 bridge per vehicle (live_grouped)")
    parser.add_argument("--fleet-containers", type=positive_int, default=2, metavar="N",
                        help="the grouped layouts: this many containers (default: %(default)s)")
    parser.add_argument("--fleet-step-s", type=step_seconds, default=None, metavar="DT",
                        help="the fleet part: this step [s] (default: the configuration's, 0.1)")
    parser.add_argument("--json", action="store_true", help="print the figures as one JSON line last")
    parser.add_argument("--cpus", type=cpu_list, default=None,
                        help="run on these CPUs only, e.g. 0 or 0,1, as with taskset; the graph is placed "
                             "on them (default: all)")
    overrides.add_arguments(parser)
    parser.add_argument("--vehicle", choices=("service_truck_pto", "service_van"), default="service_van",
                        help="the seed-000 service vehicle of the 'service' part (its --set and "
                             "--initial-soc apply there too) (default: %(default)s)")


def inprocess_figures(mission: str = "shift_2h", step_s: float = 0.1,
                      changes: dict | None = None) -> dict[str, Any]:
    """Wall (and CPU) time of one in-process run, recording included, and of one without recording
    (the configuration is loaded outside the timing); ``changes``: ``--set``/``--initial-soc``."""
    from raps_bringup.run import inprocess_engine
    from raps_bringup.run import run_inputs
    inputs = run_inputs.load(None, mission, step_s=step_s, cli=changes)
    cfg, m = inputs.config, inputs.mission
    start, cpu_start = time.perf_counter(), time.process_time()
    series, steps = inprocess_engine.simulate(cfg, m, step_s)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    sim = float(series["time_s"][-1])
    start = time.perf_counter()
    inprocess_engine.simulate(cfg, m, step_s, record=False)
    wall_bare = time.perf_counter() - start
    # CPU time too: on a shared machine the wall time also counts the other jobs' turns.
    return {"mission": m.name, "step_s": step_s, "steps": steps, "sim_time_s": sim, "wall_time_s": wall,
            "steps_per_s": steps / wall, "real_time_factor": sim / wall, "us_per_step": 1e6 * wall / steps,
            "cpu_time_s": cpu, "real_time_factor_cpu": sim / cpu,
            "wall_time_no_recording_s": wall_bare, "us_per_step_no_recording": 1e6 * wall_bare / steps}


def graph_figures(mission: str = "shift_2h", step_s: float = 0.1, *, window: int = DEFAULT_WINDOW,
                  out_dir: str | Path | None = None, changes: dict | None = None) -> dict[str, Any]:
    """The mission through the graph, recorded, timed; where the wall time goes, by phase."""
    from raps_bringup.graph import graph_run
    from raps_bringup.graph import orchestrator
    from raps_bringup.graph import run_report
    # On a domain of its own (auto): a benchmark must not hear, or be refused by, another run.
    args = RunOptions(mission=mission, step_s=step_s, domain_id=-1,
                      set=tuple(f"{section}.{name}={json.dumps(value)}"
                                for section, values in (changes or {}).items() for name, value in values.items()))
    with tempfile.TemporaryDirectory(prefix="raps-bench-") as tmp:
        cfg, m = orchestrator.config_from_args(args, Path(out_dir) if out_dir else Path(tmp), window=window)
        result = graph_run.run_graph(cfg)
        if result.status != "finished":
            raise RuntimeError(f"graph benchmark run failed: {result.message}")
        read_start = time.perf_counter()
        run_report.series_and_kpis(cfg, cfg.namespaces[0])
        read_s = time.perf_counter() - read_start
    steps = result.steps_committed - 1
    stepping = result.phases_s["stepping_s"]
    sim = steps * step_s
    return {"mission": m.name, "step_s": step_s, "window": window, "steps": steps, "sim_time_s": sim,
            "wall_time_s": result.wall_time_s,
            "steps_per_s": steps / stepping, "real_time_factor": sim / stepping,
            "real_time_factor_end_to_end": sim / result.wall_time_s,
            **result.phases_s, "read_back_and_kpis_s": read_s}


def _timed(label: str, func, *args) -> dict:
    print(f"[bench] {label} ...", file=sys.stderr, flush=True)
    start = time.perf_counter()
    figures = func(*args)
    figures.setdefault("wall_time_s", time.perf_counter() - start)
    return figures


def main(args: argparse.Namespace) -> int:
    parts = args.only or list(PARTS)
    from raps_controller import mission_file
    try:
        mission_file.resolve(args.mission)
        changes = overrides.of(args.set, args.initial_soc)
        service_changes = overrides.of(args.set, args.initial_soc, overrides.SERVICE_INITIAL_SOC)
        # --set names the parameters of the vehicle of the parts asked for: validated before any runs.
        if {"inprocess", "graph"} & set(parts):
            from raps_bringup.run import run_inputs
            run_inputs.load(None, args.mission, step_s=args.step_s, cli=changes)
        if "service" in parts:
            from raps_service.service_config import load_config as load_service_config
            load_service_config(args.vehicle, service_changes)
    except ValueError as err:
        raise CommandError(str(err)) from None
    results: dict[str, dict] = {}
    if args.cpus is not None:
        # The graph is then placed on these CPUs only (placement.cpu_placement; README "Speed").
        os.sched_setaffinity(0, args.cpus)
    cpus = sorted(os.sched_getaffinity(0))
    print(f"[bench] CPUs {cpus}", file=sys.stderr, flush=True)
    if "inprocess" in parts:
        results["inprocess"] = _timed("in-process engine", inprocess_figures, args.mission, args.step_s, changes)
    if "graph" in parts:
        results["graph"] = _timed("node graph", lambda: graph_figures(args.mission, args.step_s, changes=changes))
        results["graph"]["cpus"] = ",".join(map(str, cpus))
    if "bag" in parts:
        from raps_bag import benchmark
        n_steps = int(round(7200.0 / args.step_s))
        results["bag"] = _timed("bag read", benchmark.benchmark_read, n_steps)
    if "service" in parts:
        from raps_service import service_engine
        results["service"] = _timed("backward-looking engine, UDDS service day",
                                    lambda: service_engine.benchmark(args.vehicle, service_changes))
    if "study" in parts:
        # raps_study builds on raps_bringup, so it is imported only for its part.
        from raps_study import study_bench
        results["study"] = _timed("design study: 1 and 2 Dask workers, bare runs, a process pool",
                                  study_bench.benchmark)
    if "fleet" in parts:
        from raps_bringup.cli import fleet_bench
        groups = str(args.fleet_containers)
        modes = {"process": None, "composed": "vehicle", "one_process": "all", "grouped": groups,
                 "live_grouped": (groups, "live")}
        layouts = [modes[name] for name in (args.fleet_layout or ("process", "composed"))]
        sizes = {layout: args.fleet_sizes or fleet_bench.SIZES.get(layout, (1, 10, 25, 50)) for layout in layouts}
        results["fleet"] = _timed("fleet at real time: process per node and composed", lambda: fleet_bench.benchmark(
            sizes, every_size=args.fleet_sizes is not None, step_s=args.fleet_step_s))
    for part, figures in results.items():
        print(f"{part}:")
        for key, value in figures.items():
            text = f"{value:.4g}" if isinstance(value, float) else str(value)
            # The reference run's figure and the goal beside it (bench_goals.py), never a verdict.
            note = bench_goals.beside(part, key)
            print(f"  {key:28s} {text:>10s}  {note}".rstrip())
    if args.json:
        print(json.dumps(results, default=str))
    return 0
