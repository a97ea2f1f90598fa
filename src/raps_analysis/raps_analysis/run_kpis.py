"""All KPIs of one run: energy and fuel (:mod:`kpi`), mission outcome and genset use
(:mod:`mission_outcome`), SOC estimation (:mod:`estimation`) and the battery life of the duty day
(:mod:`duty_day`). One function for both engines, the recorded bag and ``raps analyze``.
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from raps_analysis import estimation, kpi, mission_outcome
from raps_analysis.duty_day import DutyDay, duty_day_life

STEP_LIMIT_REASON = "did not finish within its step limit"


def run_kpis(series: Mapping[str, np.ndarray], dt_s: float, *,
             co2_kg_per_kg_fuel: float = kpi.DIESEL_CO2_KG_PER_KG, mission: Any = None,
             day: DutyDay | None = None, within_limit: bool = True) -> dict[str, Any]:
    """The KPI dict of a run. ``mission`` (a raps_controller Mission) counts the phases it never reached;
    ``day`` is what one working day is (default :class:`DutyDay`'s: 2 h of duty, seed 002 §3);
    ``within_limit`` False: the run was stopped at its step limit, so the mission is not completed."""
    kpis = kpi.compute(series, dt_s, co2_kg_per_kg_fuel=co2_kg_per_kg_fuel)
    outcome = mission_outcome.outcome(series, dt_s, mission)
    if not within_limit:
        # Stopped at the limit, the last phase never reports finished: say why it did not.
        outcome["mission_completed"] = False
        message = outcome["mission_outcome"]
        if "did not finish" in message:
            message = message.replace("did not finish", STEP_LIMIT_REASON, 1)
        elif message.startswith("mission completed"):
            message = message.replace("mission completed", f"mission incomplete: {STEP_LIMIT_REASON}", 1)
        outcome["mission_outcome"] = message
    kpis.update(outcome)
    kpis.update(estimation.estimation_kpis(series))
    if kpis["sim_time_s"] > 0.0:
        kpis.update(duty_day_life(series, day or DutyDay()))
    return kpis
