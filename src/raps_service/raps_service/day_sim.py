"""One service day of the in-process engine, stepped in Jacobi lockstep (see raps_service.service_engine for the
scheme): :func:`simulate` and the ``day.*`` columns both engines' series carry (:func:`day_columns`).

Its own module so that the KPIs (raps_service.saving_causes: the day without regeneration) can simulate a
day without importing the engine that imports them.
"""
from __future__ import annotations

import math
import operator
from dataclasses import fields
from typing import Any

import numpy as np

from raps_bms.bms import Bms
from raps_core import signals as core_signals
from raps_service.service_config import ServiceConfig, build_body, build_powertrain
from raps_service.cycle_vehicle import CycleVehicle
from raps_service.service_day import DaySchedule, build_day
from raps_service.service_signals import PowertrainState, RapsCommand, WheelDemand
from raps_service.service_supervisor import Supervisor


class _Columns:
    """Rows of one signal's numeric fields, turned into ``"<prefix>.<field>"`` arrays at the end."""

    def __init__(self, prefix: str, names: tuple[str, ...]) -> None:
        self.prefix, self.names = prefix, names
        self.get = operator.attrgetter(*names)
        self.rows: list[tuple] = []

    def append(self, obj: Any) -> None:
        self.rows.append(self.get(obj))

    def arrays(self) -> dict[str, np.ndarray]:
        table = np.array(self.rows, dtype=float).reshape(len(self.rows), len(self.names)).T
        return {f"{self.prefix}.{n}": table[j].copy() for j, n in enumerate(self.names)}


WHEEL_FIELDS = tuple(f.name for f in fields(WheelDemand))
POWERTRAIN_FIELDS = tuple(f.name for f in fields(PowertrainState))
COMMAND_FIELDS = tuple(f.name for f in fields(RapsCommand))
PACK_FIELDS = ("voltage_v", "ocv_v", "current_a", "power_w", "bus_demand_w", "rejected_power_w",
               "unserved_power_w", "soc", "soc_estimated", "soc_error", "charge_power_limit_w",
               "discharge_power_limit_w", "loss_w")


def _no_pack() -> core_signals.PackState:
    """What the baseline's supervisor is handed for a pack it does not have."""
    return core_signals.PackState(soc=math.nan, soc_estimated=math.nan)


def simulate(cfg: ServiceConfig, *, baseline: bool = False, day: DaySchedule | None = None,
             record: bool = True) -> dict[str, np.ndarray]:
    """Run the service day; returns the series (``record=False``: only the first and last samples)."""
    dt = cfg.step_s
    day = build_day(cfg.params["day"], dt) if day is None else day
    body = build_body(cfg, baseline=baseline)
    veh = CycleVehicle(body, day)
    pt = build_powertrain(cfg, baseline=baseline)
    sup = Supervisor(cfg.params["supervisor"], day=day, body=body, soc_floor=cfg.pack.soc_floor, baseline=baseline)
    bms = None if baseline else Bms(cfg.pack.battery, cfg.pack.bms)
    n_steps = day.steps

    s_veh, s_pt, s_sup = veh.initial_state(), pt.initial_state(), sup.initial_state()
    wheel = veh.initial_output(s_veh)
    pt_out, drive_state = pt.initial_output(s_pt)
    command, flow = sup.initial_output(s_sup)
    s_bms = None if bms is None else bms.initial_state()
    pack = _no_pack() if bms is None or s_bms is None else bms.initial_output(s_bms)

    cols = {name: _Columns(name, names) for name, names in
            (("wheel", WHEEL_FIELDS), ("powertrain", POWERTRAIN_FIELDS), ("command", COMMAND_FIELDS),
             ("pack", PACK_FIELDS))}
    flows: list[float] = []
    c_wheel, c_pt, c_cmd, c_pack = (cols[n].append for n in ("wheel", "powertrain", "command", "pack"))

    def put() -> None:
        c_wheel(wheel), c_pt(pt_out), c_cmd(command), c_pack(pack)
        flows.append(flow.aux_power_w)

    put()
    veh_step, pt_step, sup_step = veh.step, pt.step, sup.step
    bms_step = None if bms is None else bms.step
    for k in range(1, n_steps + 1):
        # Jacobi: every output at t_k from the others' outputs at t_k-1.
        s_veh, wheel_n = veh_step(s_veh, dt_s=dt)
        s_pt, (pt_n, drive_n) = pt_step(s_pt, wheel_demand=wheel, raps_command=command, dt_s=dt)
        if bms_step is not None and s_bms is not None:
            s_bms, pack_n = bms_step(s_bms, drive_state=drive_state, power_flow=flow, dt_s=dt)
        else:
            pack_n = pack
        s_sup, (command_n, flow_n) = sup_step(s_sup, pack=pack, powertrain_state=pt_out, dt_s=dt)
        wheel, pt_out, drive_state, pack, command, flow = wheel_n, pt_n, drive_n, pack_n, command_n, flow_n
        if record or k == n_steps:
            put()
    series = {key: value for c in cols.values() for key, value in c.arrays().items()}
    series["power_flow.aux_power_w"] = np.array(flows)
    sample_steps = np.arange(n_steps + 1) if record else np.array([0, n_steps])
    series["time_s"] = sample_steps * dt
    series.update(day_columns(day, sample_steps))
    return series


def day_columns(day: DaySchedule, sample_steps: np.ndarray) -> dict[str, np.ndarray]:
    """The ``day.*`` series at samples ``sample_steps`` (the graph's series get the same from here)."""
    # The day's schedule at each powertrain sample k >= 1 (interval k-1); sample 0 repeats interval 0.
    intervals = np.maximum(sample_steps - 1, 0)
    return {"day.kind": day.kind[intervals].astype(float), "day.site": day.site[intervals].astype(float),
            "day.speed_mps": day.speed_mps[sample_steps]}
