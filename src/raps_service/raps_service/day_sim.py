"""One service day of the in-process engine, stepped in Jacobi lockstep (see raps_service.service_engine for the
scheme): :func:`simulate` and the ``day.*`` columns both engines' series carry (:func:`day_columns`).

Its own module so that the KPIs (raps_service.saving_causes: the day without regeneration) can simulate a
day without importing the engine that imports them.
"""
from __future__ import annotations

from dataclasses import fields

import numpy as np

from raps_bms.bms import Bms, BmsState
from raps_core.signals import PackState
from raps_service.service_config import ServiceConfig, build_body, build_powertrain
from raps_service.cycle_arrays import DRIVELINE_COLUMNS, driveline_arrays, wheel_arrays
from raps_service.day_loop import DayRows, run_day
from raps_service.service_day import DaySchedule, build_day
from raps_service.service_signals import PowertrainState, RapsCommand, WheelDemand
from raps_service.service_supervisor import Supervisor


WHEEL_FIELDS = tuple(f.name for f in fields(WheelDemand))
POWERTRAIN_FIELDS = tuple(f.name for f in fields(PowertrainState))
COMMAND_FIELDS = tuple(f.name for f in fields(RapsCommand))
PACK_FIELDS = tuple(f.name for f in fields(PackState))


# The BMS of the last packs and its wake-up state (~1 ms: the rest-voltage estimate on a 2 000-point SOC
# grid, and the first block of sensor noise): functions of the pack's and the BMS's parameters alone, the
# same for a day, its alpha_Reg = 0 twin (saving_causes) and a study's repeats. A Bms holds no run state
# (the caller owns it; its memos are pure) and a state is never changed after it is made.
_BMS: dict[tuple[object, object], tuple[Bms, BmsState]] = {}
BMS_KEPT = 8


def _bms(cfg: ServiceConfig) -> tuple[Bms, BmsState]:
    key = (cfg.pack.battery, cfg.pack.bms)
    if key not in _BMS:
        while len(_BMS) >= BMS_KEPT:
            del _BMS[next(iter(_BMS))]
        bms = Bms(cfg.pack.battery, cfg.pack.bms)
        _BMS[key] = (bms, bms.initial_state())
    return _BMS[key]


def forget_bms() -> None:
    """Drop the kept BMSs (a benchmark times the first day of a pack, wake-up estimate included)."""
    _BMS.clear()


def simulate(cfg: ServiceConfig, *, baseline: bool = False, day: DaySchedule | None = None,
             record: bool = True) -> dict[str, np.ndarray]:
    """Run the service day; returns the series (``record=False``: only the first and last samples)."""
    dt = cfg.step_s
    day = build_day(cfg.params["day"], dt) if day is None else day
    body = build_body(cfg, baseline=baseline)
    pt = build_powertrain(cfg, baseline=baseline)
    sup = Supervisor(cfg.params["supervisor"], day=day, body=body, soc_floor=cfg.pack.soc_floor, baseline=baseline)
    bms, bms_start = (None, None) if baseline else _bms(cfg)
    n_steps = day.steps
    # The cycle's part of every interval, for the whole day at once (cycle_arrays).
    wheel = wheel_arrays(body, day)
    columns = driveline_arrays(pt, wheel)
    table = np.ascontiguousarray(np.column_stack([columns[c] for c in DRIVELINE_COLUMNS]), dtype="<f8")
    rows = DayRows()
    run_day(pt, sup, bms, bms_start, table.tobytes(), n_steps, dt, record, rows)

    sample_steps = np.arange(n_steps + 1) if record else np.array([0, n_steps])
    # The vehicle's output at t_k is the demand of interval k (k = N: past the end, standing).
    series = {f"wheel.{name}": wheel[name] if record else wheel[name][sample_steps] for name in WHEEL_FIELDS}
    for (prefix, names), flat in zip((("powertrain", POWERTRAIN_FIELDS), ("command", COMMAND_FIELDS),
                                      ("pack", PACK_FIELDS), ("power_flow", ("aux_power_w",))), rows.numeric()):
        # One transposing copy; each series is a row of it.
        table_k = np.frombuffer(flat, dtype="<f8").reshape(rows.count, len(names)).T.copy()
        series.update({f"{prefix}.{name}": table_k[j] for j, name in enumerate(names)})
    series["time_s"] = sample_steps * dt
    series.update(day_columns(day, sample_steps))
    return series


def day_columns(day: DaySchedule, sample_steps: np.ndarray) -> dict[str, np.ndarray]:
    """The ``day.*`` series at samples ``sample_steps`` (the graph's series get the same from here)."""
    # The day's schedule at each powertrain sample k >= 1 (interval k-1); sample 0 repeats interval 0.
    intervals = np.maximum(sample_steps - 1, 0)
    return {"day.kind": day.kind[intervals].astype(float), "day.site": day.site[intervals].astype(float),
            "day.speed_mps": day.speed_mps[sample_steps]}
