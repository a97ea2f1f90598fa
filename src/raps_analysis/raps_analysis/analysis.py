"""Analysis of one run's time series: KPIs, energy split, SOC window, estimation error, efficiency, life.

Works on the series dict of docs/DESIGN.md (``"<signal>.<field>"`` arrays plus ``"time_s"``), as
built by the in-process engine or by ``raps_bag.bag_reader`` from a bag, so a run and the analysis
of its bag go through the same :func:`raps_analysis.kpi.compute`; everything else is derived from
the same series with kpi's conventions (the sample at t_k covers (t_{k-1}, t_k]; the drive's sample
at t_k pairs with the odometry at t_{k-1}).
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from raps_analysis import fig14, kpi, metrics
from raps_analysis.fig14 import efficiency_vs_speed
from raps_analysis.cycle_life import LIFEPO4_CYCLE_LIFE, CycleLife, depth_of_discharge, five_year_verdict
from raps_analysis.duty_day import CALENDAR_AGEING_NOTE, DutyDay
from raps_analysis.run_kpis import run_kpis

# Seed 002 §4.2: the pack is kept above 20 % SOC (80 % DOD), the limit the 5-year check uses.
DEFAULT_DOD_LIMIT = 0.8


class SeriesError(ValueError):
    """A series that cannot be analysed (too short, or without a signal a result needs)."""


# Every signal the KPIs and this analysis read, checked up front so a bag that lacks one is
# named in one error rather than failing on the first KeyError.
REQUIRED = ("time_s", "odometry.speed_mps", "drive_state.mode", "drive_state.dc_power_w",
            "drive_state.efficiency", "power_flow.aux_power_w", "power_flow.equipment_power_w",
            "power_flow.genset_power_w", "power_flow.genset_fuel_rate_kgps", "pack.power_w",
            "pack.rejected_power_w", "pack.unserved_power_w", "pack.energy_out_j", "pack.energy_in_j",
            "pack.soc", "pack.soc_estimated", "pack.voltage_v", "pack.current_a", "chopper.power_w")


def _need(series: Mapping[str, np.ndarray], *keys: str) -> list[np.ndarray]:
    missing = [k for k in keys if k not in series]
    if missing:
        raise SeriesError(f"series has no {', '.join(missing)}")
    return [np.asarray(series[k], dtype=float) for k in keys]


def step_s(time_s: np.ndarray) -> float:
    """The run's step: the median spacing of its time stamps."""
    if time_s.size < 2:
        raise SeriesError(f"series has {time_s.size} sample(s); at least 2 are needed")
    return float(np.median(np.diff(time_s)))


def traces(series: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The run's traces the reference signals compare with (names of :data:`metrics.REFERENCE_SIGNALS`).

    ``energy_kwh`` is the net energy out of the pack since the start, from the pack's own energy
    counters: the trace whose last value is the KPI ``energy_consumed_kwh``.
    """
    out_j, in_j, voltage, current, soc = _need(
        series, "pack.energy_out_j", "pack.energy_in_j", "pack.voltage_v", "pack.current_a", "pack.soc")
    net_j = out_j - in_j
    return {"energy_kwh": (net_j - net_j[0]) / kpi.J_PER_KWH, "voltage_v": voltage, "current_a": current, "soc": soc}


def analyze(series: Mapping[str, np.ndarray], reference: Mapping[str, np.ndarray] | None = None,
            dod_limit: float = DEFAULT_DOD_LIMIT, cycle_life: CycleLife | None = LIFEPO4_CYCLE_LIFE,
            reference_source: str = "reference", co2_kg_per_kg_fuel: float = kpi.DIESEL_CO2_KG_PER_KG,
            day: DutyDay | None = None) -> dict[str, Any]:
    """The full analysis of one run; ``reference`` as read by :func:`metrics.read_reference_csv`.

    ``co2_kg_per_kg_fuel`` must be the run's ``genset.co2_per_fuel_kgpkg`` for the CO₂ KPI to equal
    the run's own (its default is kpi's, which is also the genset's default). ``day``: what one working
    day is (:class:`raps_analysis.duty_day.DutyDay`, default its defaults: 2 h of duty, seed 002 §3);
    the life cycles per day and the verdict are those of that day.
    """
    time_s = _need(series, *REQUIRED)[0]
    dt_s = step_s(time_s)
    day = day or DutyDay()
    kpis = run_kpis(series, dt_s, co2_kg_per_kg_fuel=co2_kg_per_kg_fuel, day=day)
    out: dict[str, Any] = {"dt_s": dt_s, "samples": int(time_s.size), "kpis": kpis}

    consumed = kpis["energy_consumed_kwh"]
    regen = kpis["energy_regen_kwh"]
    # Saving = what braking returned, as a share of what the run would have drawn without it.
    without_regen = consumed + regen
    out["energy"] = {
        "consumed_kwh": consumed,
        "traction_kwh": kpis["energy_traction_kwh"],
        "aux_kwh": kpis["energy_aux_kwh"],
        "traction_share": kpis["energy_traction_kwh"] / consumed if consumed else float("nan"),
        "regen_kwh": regen,
        "regen_saving": regen / without_regen if without_regen > 0.0 else float("nan"),
        "chopper_kwh": kpis["energy_chopper_kwh"],
        "genset_kwh": kpis["energy_genset_kwh"],
        "fuel_kg": kpis["fuel_kg"],
        "co2_kg": kpis["co2_kg"],
    }

    soc, soc_est = _need(series, "pack.soc", "pack.soc_estimated")
    soc_err = soc_est - soc
    finite_err = soc_err[np.isfinite(soc_err)]
    out["soc"] = {
        "start": float(soc[0]), "end": float(soc[-1]),
        "min": float(np.nanmin(soc)), "max": float(np.nanmax(soc)),
        "depth_of_discharge": depth_of_discharge(soc),
        "window": float(np.nanmax(soc) - np.nanmin(soc)),
        "estimation_error_rms": float(np.sqrt(np.mean(finite_err ** 2))) if finite_err.size else float("nan"),
        "estimation_error_max": float(np.max(np.abs(finite_err))) if finite_err.size else float("nan"),
    }

    cycles = kpis["life_cycles_per_day"] if "life_cycles_per_day" in kpis else 0.0
    out["life"] = five_year_verdict(cycles, out["soc"]["depth_of_discharge"], dod_limit, cycle_life,
                                    days_per_year=day.working_days_per_year, years=day.service_years)
    out["life"]["runs_per_day"] = kpis.get("runs_per_day", float("nan"))
    out["life"]["note"] = CALENDAR_AGEING_NOTE

    # The drive's sample accounts the interval before the one it commands (kpi.propulsion_samples):
    # its efficiency and DC power belong to that interval's mean speed.
    p = kpi.propulsion_samples(series)
    efficiency = np.nan_to_num(p["efficiency"], nan=0.0)
    curve = efficiency_vs_speed(p["speed_mps"], efficiency * p["dc_power_w"], p["dc_power_w"], p["motoring"])
    out["efficiency_vs_speed"] = curve
    out["efficiency_peak"] = max(curve["efficiency"], default=float("nan"))
    out["fig14"] = fig14.compare(series)

    run_traces = traces(series)
    out["cumulative_energy_kwh_end"] = float(run_traces["energy_kwh"][-1])
    if reference is not None:
        compared = metrics.compare(reference, time_s, run_traces, reference_source)
        out["reference"] = {name: c["metrics"] for name, c in compared.items()}
        out["_reference_traces"] = compared
    return out


def summary_json(result: Mapping[str, Any]) -> dict[str, Any]:
    """The ``raps analyze --json`` object: the KPI keys at top level, the rest under ``analysis``."""
    extra = {k: v for k, v in result.items() if k not in ("kpis",) and not k.startswith("_")}
    return kpi.json_ready({**result["kpis"], "analysis": extra})
