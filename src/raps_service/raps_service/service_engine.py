"""In-process engine of the service vehicle: its four components stepped in Jacobi lockstep in one process.

Step k (t_k = k·dt) computes each component's output from its own state and the others' outputs at
t_k-1, as a lockstep node graph would, so a graph of these components gives the same numbers:

    vehicle     (the day's cycle)                       -> WheelDemand of interval k, (t_k, t_k+1]
    powertrain  (WheelDemand, RapsCommand at t_k-1)     -> PowertrainState of interval k-1, DriveState
    battery     (DriveState, PowerFlow at t_k-1)        -> PackState          (raps_bms.bms.Bms, unchanged)
    supervisor  (PackState, PowertrainState at t_k-1)   -> RapsCommand and PowerFlow of interval k

Sample 0 holds the initial outputs; the run ends at t_N, N = the day's steps, when the powertrain has
accounted the day's last interval. The battery takes the generator's DC power one step after the
powertrain made it (the Jacobi lag: pack sample k pairs with powertrain sample k-1, see service_kpi),
so the last interval's generator output is still "in flight" at t_N.

The baseline (``baseline=True``) is the same day for the same vehicle without the RAPS: no pack and no
EES mass, the engine idles at every stop and its generator feeds the loads.
"""
from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from raps_service import service_kpi
from raps_service.service_config import ServiceConfig, load_config
from raps_service.day_sim import simulate
from raps_service.service_day import DaySchedule, build_day

def run(vehicle: str = "service_van", day: DaySchedule | None = None, config: str | Path | ServiceConfig | None = None,
        overrides: Mapping[str, Mapping[str, Any]] | None = None) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """A service day with the RAPS and its idling baseline: (series, KPIs).

    ``config`` (a file or a loaded configuration) takes precedence over ``vehicle``; ``overrides`` is
    ``{section: {name: value}}``. The series are the RAPS run's plus the baseline's under ``baseline.``.
    """
    cfg = config if isinstance(config, ServiceConfig) else load_config(config or vehicle, overrides)
    if isinstance(config, ServiceConfig) and overrides:
        raise ValueError("overrides apply to a configuration read here, not to a loaded ServiceConfig")
    day = build_day(cfg.params["day"], cfg.step_s) if day is None else day
    start = time.perf_counter()
    series = simulate(cfg, day=day)
    base = simulate(cfg, baseline=True, day=day)
    wall = time.perf_counter() - start
    kpis = service_kpi.compute(series, base, cfg, day)
    kpis["wall_time_s"] = wall
    series.update({f"baseline.{k}": v for k, v in base.items()})
    return series, kpis


def benchmark(vehicle: str = "service_van",
              overrides: Mapping[str, Mapping[str, Any]] | None = None) -> dict[str, Any]:
    """Speed of the backward-looking engine on a UDDS service day (RAPS run, recording included)."""
    cfg = load_config(vehicle, overrides)
    day = build_day(cfg.params["day"], cfg.step_s)
    start = time.perf_counter()
    simulate(cfg, day=day)
    wall = time.perf_counter() - start
    start = time.perf_counter()
    simulate(cfg, baseline=True, day=day)
    wall_base = time.perf_counter() - start
    sim = day.duration_s
    return {"vehicle": cfg.name, "step_s": cfg.step_s, "steps": day.steps, "sim_time_s": sim, "wall_time_s": wall,
            "steps_per_s": day.steps / wall, "real_time_factor": sim / wall, "us_per_step": 1e6 * wall / day.steps,
            "baseline_wall_time_s": wall_base, "baseline_steps_per_s": day.steps / wall_base}
