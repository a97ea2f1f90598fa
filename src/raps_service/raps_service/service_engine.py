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
from raps_service.day_sim import forget_bms, simulate
from raps_service.fastsim_side import fastsim_udds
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


def benchmark(vehicle: str = "service_van", overrides: Mapping[str, Mapping[str, Any]] | None = None,
              runs: int = 5, reference: bool = True) -> dict[str, Any]:
    """Speed of the backward-looking engine (RAPS run, recording included): the UDDS service day, and the
    vehicle on one UDDS beside FASTSim's conventional vehicle on the same UDDS (fastsim_side), ``runs``
    times each, after one untimed run, every run from a fresh BMS (day_sim.forget_bms); CPU time is the
    figure to compare on a shared machine."""
    cfg = load_config(vehicle, overrides)
    day = build_day(cfg.params["day"], cfg.step_s)
    forget_bms()
    start, start_cpu = time.perf_counter(), time.process_time()
    simulate(cfg, day=day)
    wall, cpu_day = time.perf_counter() - start, time.process_time() - start_cpu
    start = time.perf_counter()
    simulate(cfg, baseline=True, day=day)
    wall_base = time.perf_counter() - start
    sim = day.duration_s
    figures: dict[str, Any] = {
        "vehicle": cfg.name, "step_s": cfg.step_s, "steps": day.steps, "sim_time_s": sim, "wall_time_s": wall,
        "cpu_time_s": cpu_day, "steps_per_s_cpu": day.steps / cpu_day, "steps_per_s": day.steps / wall,
        "real_time_factor": sim / wall, "us_per_step": 1e6 * wall / day.steps,
        "baseline_wall_time_s": wall_base, "baseline_steps_per_s": day.steps / wall_base}
    udds_cfg = load_config(vehicle, {**(overrides or {}), "day": {**(overrides or {}).get("day", {}), "work_sites": 0,
                                                                   "cycles_per_leg": 1}})
    udds = build_day(udds_cfg.params["day"], udds_cfg.step_s)
    cpu, walls = [], []
    for run in range(runs + 1):
        forget_bms()
        c0, w0 = time.process_time(), time.perf_counter()
        simulate(udds_cfg, day=udds)
        if run:
            cpu.append(time.process_time() - c0)
            walls.append(time.perf_counter() - w0)
    figures.update({"udds_steps": udds.steps, "udds_cpu_time_s": _median(cpu),
                    "udds_cpu_time_range_s": f"{min(cpu):.4f}-{max(cpu):.4f}",
                    "udds_steps_per_s_cpu": udds.steps / _median(cpu), "udds_steps_per_s": udds.steps / _median(walls)})
    fastsim = fastsim_udds(runs) if reference else {"absent": "not asked for"}
    if "absent" in fastsim:
        figures["fastsim_udds"] = fastsim["absent"]
        return figures
    f_cpu = fastsim["cpu_s"]
    figures.update({"fastsim_udds_cpu_time_s": _median(f_cpu),
                    "fastsim_udds_cpu_time_range_s": f"{min(f_cpu):.4f}-{max(f_cpu):.4f}",
                    "fastsim_udds_steps_per_s_cpu": fastsim["steps"] / _median(f_cpu),
                    "fastsim_udds_steps_per_s": fastsim["steps"] / _median(fastsim["wall_s"]),
                    "udds_vs_fastsim_cpu": (udds.steps / _median(cpu)) / (fastsim["steps"] / _median(f_cpu))})
    return figures


def _median(values: list[float]) -> float:
    return float(np.median(values))
