"""The Table 3-1 packs on one service day: for each unit and a few pack sizes, the day's fuel, the life
cycles per day, the 5-year verdict and the 5-year cost against the fuel saved (seed 000's design question,
"the number of parallel rows ... as the optimization variable", answered by enumeration, not optimised).

Under ``dod_sources`` (default both, raps_service.ees: Table 3-1's or the text's acceptable DOD) the lithium
units are run once per source (the dry cells' limit is the same in both); :func:`optimum` is the row with
the highest net 5-year saving among those that last 5 years within their DOD, for each source.

Pack sizes are chosen by nominal energy (``energies_kwh``, rounded up to whole units), so every chemistry is
compared at the same stored energy; the baseline does not depend on the pack and is run once.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

from raps_analysis.packs import load_packs
from raps_service import service_kpi
from raps_service.service_config import ServiceConfig, load_config
from raps_service.ees import DOD_SOURCES, TEXT_DOD, EesParams
from raps_service.day_sim import simulate
from raps_service.service_day import build_day

ENERGIES_KWH = (1.5, 3.0, 4.5, 6.0)


def rows_for(unit_kwh: float, energy_kwh: float) -> int:
    return max(1, math.ceil(energy_kwh / unit_kwh - 1e-9))


def study(vehicle: str | ServiceConfig = "service_van", energies_kwh: Sequence[float] = ENERGIES_KWH,
          dod_sources: Sequence[str] = DOD_SOURCES) -> list[dict[str, Any]]:
    """One row per (unit, size, DOD source): the KPIs that decide between the Table 3-1 packs."""
    cfg = vehicle if isinstance(vehicle, ServiceConfig) else load_config(vehicle)
    day = build_day(cfg.params["day"], cfg.step_s)
    base = simulate(cfg, baseline=True, day=day)
    rows = []
    for unit in load_packs():
        sizes = sorted({rows_for(unit.capacity_kwh, e) for e in energies_kwh})
        sources = [src for src in dod_sources if src == dod_sources[0] or TEXT_DOD[unit.chemistry] != unit.dod_max]
        for n, source in ((n, src) for n in sizes for src in sources):
            ees = EesParams(pack=unit.name, parallel_rows=n,
                            electrical_parts_mass_kg=cfg.params["ees"].electrical_parts_mass_kg,
                            initial_soc=cfg.params["ees"].initial_soc, dod_limit_source=source)
            trial = cfg.replace(ees=ees)
            series = simulate(trial, day=day)
            k = service_kpi.compute(series, base, trial, day)
            five = k["five_year"]
            rows.append({"pack": unit.name, "chemistry": unit.chemistry, "parallel_rows": n, "dod_limit_source": source,
                         "energy_kwh": five["pack_energy_kwh"], "mass_kg": five["pack_mass_kg"],
                         "price_usd": five["pack_price_usd"], "fuel_kg": k["fuel_kg"],
                         "fuel_saved_kg": k["fuel_saved_kg"], "energy_genset_kwh": k["energy_genset_kwh"],
                         "soc_min": k["soc_min"], "dod_reached": five["dod_reached"], "dod_limit": five["dod_limit"],
                         "life_cycles_per_day": k["life_cycles_per_day"], "life_years": five["life_years"],
                         "five_year_ok": five["five_year_ok"], "packs_needed_5y": five["packs_needed_5y"],
                         "pack_cost_5y_usd": five["pack_cost_5y_usd"], "fuel_saved_5y_usd": five["fuel_saved_5y_usd"],
                         "net_saving_5y_usd": five["net_saving_5y_usd"],
                         "energy_balance_error_kwh": k["energy_balance_error_kwh"]})
    return rows


def optimum(rows: Sequence[Mapping[str, Any]], source: str) -> Mapping[str, Any] | None:
    """The highest net 5-year saving among the rows valid under ``source`` that last 5 years within DOD."""
    valid = [r for r in rows if r["five_year_ok"] and r["dod_reached"] <= r["dod_limit"] + 1e-12
             and (r["dod_limit_source"] == source or r["chemistry"] != "lithium")]
    return max(valid, key=lambda r: r["net_saving_5y_usd"], default=None)


def optimum_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    lines = []
    for source in sorted({r["dod_limit_source"] for r in rows}):
        best = optimum(rows, source)
        what = "none lasts 5 years" if best is None else (
            f"{best['parallel_rows']} x {best['pack']}, DOD {best['dod_reached']:.3f} of {best['dod_limit']:.2f}, "
            f"net {best['net_saving_5y_usd']:.0f} USD over 5 years")
        lines.append(f"- optimum with the acceptable DOD of seed 000's {source}: {what}")
    return lines


def table_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The study as a markdown table."""
    def f(value: Any, fmt: str) -> str:
        return "n/a" if value is None or (isinstance(value, float) and not math.isfinite(value)) else fmt.format(value)
    lines = ["| unit | N | DOD source | kWh | kg | fuel saved kg/day | engine charging kWh | SOC min | DOD / limit | "
             "cycles/day | life years | 5 years? | pack cost 5 y USD | net 5 y USD |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| {r['pack']} | {r['parallel_rows']} | {r['dod_limit_source']} | {r['energy_kwh']:.2f} | {r['mass_kg']:.1f} | "
            f"{r['fuel_saved_kg']:.3f} | {r['energy_genset_kwh']:.3f} | {r['soc_min']:.3f} | "
            f"{r['dod_reached']:.3f} / {r['dod_limit']:.2f} | {r['life_cycles_per_day']:.3f} | "
            f"{f(r['life_years'], '{:.1f}')} | {'yes' if r['five_year_ok'] else 'no'} | "
            f"{f(r['pack_cost_5y_usd'], '{:.0f}')} | {f(r['net_saving_5y_usd'], '{:.0f}')} |")
    return lines + [""] + optimum_lines(rows)
