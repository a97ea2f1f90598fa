"""``raps analyze BAG --vehicle service_van|service_truck_pto``: a service day's bag, its KPIs and report.

The bag is read back as the graph run reads it (:mod:`raps_bringup.graph.service_series`), the idling
baseline is the same day simulated in-process (it has no pack, so no graph), and the KPIs are
``raps_service.service_kpi``'s, those ``raps run --vehicle ...`` prints. Exit status 3 when the
recording ends before the day does (the KPIs then cover the part recorded).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from raps_bringup import CommandError
from raps_bringup.run import overrides
from raps_core.parameters import COMMAND_LINE
from raps_bringup.graph import service_series

EXIT_DAY_INCOMPLETE = 3


def main(args: argparse.Namespace) -> int:
    from raps_analysis.kpi import json_ready
    from raps_service import service_engine, service_kpi
    from raps_service.service_config import load_config
    from raps_service.service_day import build_day
    try:
        cfg = load_config(args.config or args.vehicle,
                          overrides.of(args.set, initial_soc=overrides.SERVICE_INITIAL_SOC),
                          override_label=COMMAND_LINE)
    except ValueError as err:
        raise CommandError(str(err)) from None
    day = build_day(cfg.params["day"], cfg.step_s)
    try:
        series, _meta = service_series.read(args.bag, args.namespace, day)
    except ValueError as err:
        raise CommandError(str(err)) from None
    recorded = len(series["time_s"])
    complete = recorded == day.steps + 1
    base = service_engine.simulate(cfg, baseline=True, day=day)
    if not complete:
        # The baseline over the same part of the day, so that savings compare like with like.
        base = {key: value[:recorded] if np.ndim(value) == 1 and len(value) == day.steps + 1 else value
                for key, value in base.items()}
    kpis = service_kpi.compute(series, base, cfg, day)
    kpis["mission_completed"] = complete
    if args.report or args.plots:
        from raps_service.service_report import write_report
        folder = Path(args.report).parent if args.report else Path(args.plots)
        print(f"report: {write_report(folder, {**series, **{f'baseline.{k}': v for k, v in base.items()}}, kpis, cfg)}")
    if args.json:
        print(json.dumps(json_ready(kpis), sort_keys=True))
    else:
        service_kpi.print_summary(kpis)
    if not complete:
        print(f"raps analyze: the recording ends at {float(series['time_s'][-1]):g} s, before the day's "
              f"{day.duration_s:g} s: the KPIs cover the part recorded (mission_completed false)", file=sys.stderr)
        return EXIT_DAY_INCOMPLETE
    return 0
