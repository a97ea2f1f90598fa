"""KPIs and the energy audit of a service day, from the RAPS run's and the baseline's series.

Samples k = 0 .. N at t_k = k·dt; powertrain sample k >= 1 covers the interval (t_k-1, t_k]; pack sample k
served the generator power of powertrain sample k-1 and the loads of PowerFlow sample k-1 (service_engine.py).

Energy audit (FASTSim style, sources = sinks): over the day,
    Σ fuel + Σ pack source (ocv·I, + discharge) = Σ wheel + Σ powertrain losses + Σ pack R·I²
                                                  + Σ loads served + Σ rejected + generator power in flight
where the powertrain losses are the final drive, transmission, bell housing, engine, T_R, friction
brakes and engine drag, PTO, generator and power electronics (powertrain.LOSS_FIELDS), "loads served"
the auxiliary demand less what the pack could not deliver, "rejected" generated power the pack could not
take, "in flight" the last interval's generator output not yet in the pack. ``energy_balance_error_kwh``
is sources − sinks; ``energy_throughput_kwh`` is Σ fuel + Σ |pack source| + the braking energy the
wheels returned (Σ max(−wheel, 0)); the audit must close to 0.1 % of it (BALANCE_TOLERANCE).
"""
from __future__ import annotations

import logging
import math
from typing import Any, Mapping

import numpy as np

from raps_analysis.kpi import print_table
from raps_service.service_config import ServiceConfig
from raps_service.five_year import assess, plug_in_energy_kwh
from raps_service.powertrain import LOSS_FIELDS
from raps_service.saving_causes import breakdown
from raps_service.service_day import DaySchedule
from raps_service.service_signals import GEN_CHARGE, GEN_REGEN
from raps_core.units import J_PER_KWH

LOG = logging.getLogger("raps.service_kpi")
BALANCE_TOLERANCE = 1e-3

REQUIRED_KEYS = ("fuel_kg", "baseline_fuel_kg", "fuel_saved_kg", "fuel_saved_anti_idling_kg", "fuel_saved_regen_kg",
                 "fuel_saved_other_kg", "co2_kg", "co2_saved_kg", "idle_hours_avoided",
                 "energy_regen_kwh", "energy_genset_kwh", "life_cycles_per_day", "energy_balance_error_kwh",
                 "energy_throughput_kwh", "sim_time_s", "wall_time_s")


def _sum_kwh(series: Mapping[str, np.ndarray], key: str, dt: float, mask: np.ndarray | None = None) -> float:
    values = series[key][1:]
    if mask is not None:
        values = values[mask]
    return float(np.sum(values) * dt / J_PER_KWH)


def audit(series: Mapping[str, np.ndarray], dt: float, *, with_pack: bool) -> tuple[float, float]:
    """(balance error, throughput) [kWh] of one run, as the module docstring writes them."""
    s = series
    fuel = _sum_kwh(s, "powertrain.fuel_power_w", dt)
    wheel = _sum_kwh(s, "powertrain.wheel_power_w", dt)
    losses = sum(_sum_kwh(s, f"powertrain.{f}", dt) for f in LOSS_FIELDS)
    braking = float(np.sum(np.maximum(-s["powertrain.wheel_power_w"][1:], 0.0)) * dt / J_PER_KWH)
    if not with_pack:
        dc = _sum_kwh(s, "powertrain.dc_power_w", dt)
        return fuel - (wheel + losses + dc), fuel + braking
    source_w = s["pack.ocv_v"][1:] * s["pack.current_a"][1:]
    source = float(np.sum(source_w) * dt / J_PER_KWH)
    pack_loss = _sum_kwh(s, "pack.loss_w", dt)
    served = float(np.sum(s["power_flow.aux_power_w"][:-1] - s["pack.unserved_power_w"][1:]) * dt / J_PER_KWH)
    rejected = _sum_kwh(s, "pack.rejected_power_w", dt)
    in_flight = float(s["powertrain.dc_power_w"][-1]) * dt / J_PER_KWH
    error = fuel + source - (wheel + losses + pack_loss + served + rejected + in_flight)
    return error, fuel + float(np.sum(np.abs(source_w)) * dt / J_PER_KWH) + braking


def _standing_engine_hours(series: Mapping[str, np.ndarray], dt: float) -> float:
    standing = series["powertrain.gear"][1:] == 0
    on = series["powertrain.engine_on"][1:] > 0.5
    return float(np.count_nonzero(standing & on)) * dt / 3600.0


def compute(series: Mapping[str, np.ndarray], baseline: Mapping[str, np.ndarray], cfg: ServiceConfig,
            day: DaySchedule, no_regen: Mapping[str, np.ndarray] | None = None) -> dict[str, Any]:
    """The KPI dict of `raps run --json` for a service vehicle (REQUIRED_KEYS and more).

    The saving by cause (raps_service.saving_causes) needs the day without regeneration: given as
    ``no_regen`` (its series), or simulated here in-process."""
    dt = cfg.step_s
    engine = cfg.params["engine"]
    fuel = float(np.sum(series["powertrain.fuel_rate_kgps"][1:]) * dt)
    base_fuel = float(np.sum(baseline["powertrain.fuel_rate_kgps"][1:]) * dt)
    distance_km = day.distance_m() / 1000.0
    litres, base_litres = fuel / engine.fuel_density_kgpl, base_fuel / engine.fuel_density_kgpl
    mode = series["powertrain.generator_mode"][1:]
    error, throughput = audit(series, dt, with_pack=True)
    base_error, base_throughput = audit(baseline, dt, with_pack=False)
    for name, err, thr in (("RAPS", error, throughput), ("baseline", base_error, base_throughput)):
        if abs(err) > BALANCE_TOLERANCE * thr:
            LOG.warning("%s energy balance error %.3e kWh exceeds %.1e of the throughput %.3f kWh",
                        name, err, BALANCE_TOLERANCE, thr)
    soc = series["pack.soc"]
    pe = cfg.params["power_electronics"]
    econ = cfg.params["economics"]
    plug = plug_in_energy_kwh(cfg.pack, float(soc[-1]), econ.overnight_soc_target, pe.plug_in_efficiency)
    five = assess(cfg.pack, soc, econ, fuel_saved_l_per_day=base_litres - litres, plug_in_kwh_per_day=plug)
    base_aux_demand = float(np.sum(baseline["command.aux_follow_w"][:-1]) * dt / J_PER_KWH)
    base_aux_served = _sum_kwh(baseline, "powertrain.dc_power_w", dt)
    raps_idle, base_idle = _standing_engine_hours(series, dt), _standing_engine_hours(baseline, dt)
    kpis: dict[str, Any] = {
        "vehicle": cfg.name, "step_s": dt, "sim_time_s": day.duration_s, "distance_km": distance_km,
        "fuel_kg": fuel, "baseline_fuel_kg": base_fuel, "fuel_saved_kg": base_fuel - fuel,
        **breakdown(series, baseline, cfg, day, no_regen),
        "fuel_l": litres, "baseline_fuel_l": base_litres,
        "fuel_l_per_100km": 100.0 * litres / distance_km if distance_km > 0 else math.nan,
        "baseline_fuel_l_per_100km": 100.0 * base_litres / distance_km if distance_km > 0 else math.nan,
        "co2_kg": fuel * engine.co2_per_fuel_kgpkg, "baseline_co2_kg": base_fuel * engine.co2_per_fuel_kgpkg,
        "co2_saved_kg": (base_fuel - fuel) * engine.co2_per_fuel_kgpkg,
        "idle_hours_avoided": base_idle - raps_idle, "baseline_idle_hours": base_idle,
        "engine_standing_hours": raps_idle,
        "engine_starts": int(np.count_nonzero(series["powertrain.engine_started"][1:] > 0.5)),
        "energy_regen_kwh": _sum_kwh(series, "powertrain.dc_power_w", dt, mode == GEN_REGEN),
        "energy_genset_kwh": _sum_kwh(series, "powertrain.dc_power_w", dt, mode == GEN_CHARGE),
        "energy_braking_wheels_kwh": float(np.sum(np.maximum(-series["powertrain.wheel_power_w"][1:], 0.0))
                                           * dt / J_PER_KWH),
        "energy_aux_kwh": float(np.sum(series["power_flow.aux_power_w"][:-1]) * dt / J_PER_KWH),
        "energy_aux_unserved_kwh": _sum_kwh(series, "pack.unserved_power_w", dt),
        "energy_rejected_kwh": _sum_kwh(series, "pack.rejected_power_w", dt),
        "energy_plug_in_kwh": plug,
        "baseline_aux_unserved_kwh": base_aux_demand - base_aux_served,
        "soc_start": float(soc[0]), "soc_end": float(soc[-1]), "soc_min": float(np.min(soc)),
        "soc_estimated_end": float(series["pack.soc_estimated"][-1]),
        "life_cycles_per_day": five["life_cycles_per_day"],
        "five_year_ok": five["five_year_ok"], "five_year": five,
        "pack_cost_5y_usd": five["pack_cost_5y_usd"], "fuel_saved_5y_usd": five["fuel_saved_5y_usd"],
        "net_saving_5y_usd": five["net_saving_5y_usd"],
        "full_load_exceeded_steps": int(np.count_nonzero(series["powertrain.full_load_exceeded"][1:] > 0.5)),
        "energy_balance_error_kwh": error, "energy_throughput_kwh": throughput,
        "baseline_energy_balance_error_kwh": base_error, "baseline_energy_throughput_kwh": base_throughput,
    }
    return kpis


# (KPI, label, format); the unit is raps_analysis.kpi.unit_of(KPI), as in the APLA100-E's summary.
_SUMMARY = (("fuel_kg", "fuel, RAPS", "{:.3f}"), ("baseline_fuel_kg", "fuel, idling baseline", "{:.3f}"),
            ("fuel_saved_kg", "fuel saved", "{:.3f}"), ("fuel_saved_anti_idling_kg", "  of it by anti-idling", "{:.3f}"),
            ("fuel_saved_regen_kg", "  of it by regeneration", "{:.3f}"),
            ("fuel_saved_other_kg", "  of it otherwise (charging, mass)", "{:.3f}"),
            ("fuel_l_per_100km", "fuel, RAPS", "{:.2f}"), ("baseline_fuel_l_per_100km", "fuel, baseline", "{:.2f}"),
            ("co2_kg", "CO2, RAPS", "{:.2f}"), ("baseline_co2_kg", "CO2, baseline", "{:.2f}"),
            ("co2_saved_kg", "CO2 saved", "{:.2f}"), ("idle_hours_avoided", "idle hours avoided", "{:.2f}"),
            ("energy_regen_kwh", "regenerated into the bus", "{:.3f}"),
            ("energy_genset_kwh", "engine charging into the bus", "{:.3f}"),
            ("energy_aux_kwh", "auxiliary loads", "{:.3f}"), ("energy_plug_in_kwh", "overnight plug-in (grid)", "{:.3f}"),
            ("soc_end", "SOC end", "{:.4f}"), ("soc_min", "SOC min", "{:.4f}"),
            ("life_cycles_per_day", "life cycles per day", "{:.4f}"),
            ("pack_cost_5y_usd", "pack cost over 5 years", "{:.0f}"),
            ("fuel_saved_5y_usd", "fuel saved over 5 years", "{:.0f}"),
            ("energy_balance_error_kwh", "energy balance error", "{:.3e}"),
            ("energy_throughput_kwh", "energy throughput", "{:.3f}"), ("wall_time_s", "wall time", "{:.2f}"))


def print_summary(kpis: Mapping[str, Any]) -> None:
    """A human table of the main KPIs, and the 5-year verdict."""
    print_table(kpis, _SUMMARY, skip_missing=False)
    five = kpis["five_year"]
    verdict = "lasts" if five["five_year_ok"] else "does not last"
    print(f"  5-year verdict: {five['parallel_rows']} x {five['pack']} {verdict} 5 years "
          f"(life {five['life_years']:.3g} years, DOD {five['dod_reached']:.3f} of {five['dod_limit']:.2f})")
