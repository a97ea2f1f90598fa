"""report.md of a service day: KPIs against the idling baseline, the energy audit, the 5-year view, the
configuration's main figures, where the seed disagrees with itself, and the plots."""
from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from raps_analysis.packs import load_packs, table_discrepancies
from raps_analysis.kpi import json_ready
from raps_service import service_kpi
from raps_service.service_config import ServiceConfig
from raps_service.service_engine import run
from raps_service.pack_study import study, table_lines
from raps_service.powertrain import LOSS_FIELDS
from raps_service.service_kpi import J_PER_KWH

SEED_NOTES = (
    "Seed 000 prints eq. 3-24 (the PTO's generator torque when the engine charges) with alpha_Reg * T_T, the "
    "braking input, and does not print eq. 3-22; both follow from its eq. 3-11 with the PTO's input torque "
    "(alpha_Reg * T_T braking, T_E_Charge charging, as the belt's eq. 3-18), which the model uses.",
    "Seed 000 writes the final drive and transmission in the motoring form T/(N eta) only; driven back from the "
    "wheels (braking) the model uses T eta / N so that the losses take from the power reaching the engine.",
    "Seed 000's vehicle body has no grade force; the grade angle enters F_RR through cos(alpha) only, as printed.",
    "Seed 000's speed-indexed gear table is extended by a kickdown (the next lower gear while the table's gear "
    "would exceed the engine's full-load torque), as an automatic does.",
)


def _fmt(value: Any, fmt: str = "{:.3f}") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    return fmt.format(value)


def kpi_lines(k: Mapping[str, Any]) -> list[str]:
    rows = (("fuel", "fuel_kg", "baseline_fuel_kg", "kg", "{:.3f}"),
            ("fuel", "fuel_l_per_100km", "baseline_fuel_l_per_100km", "l/100 km", "{:.2f}"),
            ("CO2", "co2_kg", "baseline_co2_kg", "kg", "{:.2f}"),
            ("engine running at a standstill", "engine_standing_hours", "baseline_idle_hours", "h", "{:.2f}"))
    lines = ["| | RAPS | idling baseline | unit |", "|---|---|---|---|"]
    lines += [f"| {label} | {_fmt(k[a], fmt)} | {_fmt(k[b], fmt)} | {unit} |" for label, a, b, unit, fmt in rows]
    lines += ["", "| KPI | value | unit |", "|---|---|---|"]
    for key, unit, fmt in (("fuel_saved_kg", "kg", "{:.3f}"), ("fuel_saved_anti_idling_kg", "kg", "{:.3f}"),
                           ("fuel_saved_regen_kg", "kg", "{:.3f}"), ("fuel_saved_other_kg", "kg", "{:.3f}"),
                           ("fuel_engine_charging_kg", "kg", "{:.3f}"), ("co2_saved_kg", "kg", "{:.2f}"),
                           ("idle_hours_avoided", "h", "{:.2f}"), ("distance_km", "km", "{:.2f}"),
                           ("energy_regen_kwh", "kWh", "{:.3f}"), ("energy_genset_kwh", "kWh", "{:.3f}"),
                           ("energy_braking_wheels_kwh", "kWh", "{:.3f}"), ("energy_aux_kwh", "kWh", "{:.3f}"),
                           ("energy_aux_unserved_kwh", "kWh", "{:.3f}"), ("energy_rejected_kwh", "kWh", "{:.3f}"),
                           ("energy_plug_in_kwh", "kWh", "{:.3f}"), ("soc_end", "-", "{:.4f}"),
                           ("soc_min", "-", "{:.4f}"), ("soc_estimated_end", "-", "{:.4f}"),
                           ("life_cycles_per_day", "-", "{:.4f}"), ("engine_starts", "-", "{:d}"),
                           ("full_load_exceeded_steps", "-", "{:d}"), ("energy_balance_error_kwh", "kWh", "{:.3e}"),
                           ("energy_throughput_kwh", "kWh", "{:.3f}"), ("sim_time_s", "s", "{:.0f}"),
                           ("wall_time_s", "s", "{:.2f}")):
        lines.append(f"| {key} | {_fmt(k.get(key), fmt)} | {unit} |")
    return lines


def five_year_lines(k: Mapping[str, Any]) -> list[str]:
    f = k["five_year"]
    verdict = "lasts" if f["five_year_ok"] else "does not last"
    return [f"{f['parallel_rows']} x {f['pack']} ({f['pack_energy_kwh']:.2f} kWh, {f['pack_mass_kg']:.1f} kg with the "
            f"other RAPS parts, {f['pack_price_usd']:.0f} USD) {verdict} 5 years: {f['life_cycles_per_day']:.3f} life "
            f"cycles per day, DOD {f['dod_reached']:.3f} of the {f['dod_limit']:.2f} allowed, life "
            f"{_fmt(f['life_years'], '{:.1f}')} years ({f['cycle_life_source']}).", "",
            "| 5 years | USD |", "|---|---|",
            f"| packs needed x price | {_fmt(f['pack_cost_5y_usd'], '{:.0f}')} |",
            f"| fuel saved | {_fmt(f['fuel_saved_5y_usd'], '{:.0f}')} |",
            f"| overnight plug-in energy | {_fmt(f['plug_in_cost_5y_usd'], '{:.0f}')} |",
            f"| net saving | {_fmt(f['net_saving_5y_usd'], '{:.0f}')} |"]


def audit_lines(series: Mapping[str, np.ndarray], k: Mapping[str, Any]) -> list[str]:
    dt = float(k["step_s"])

    def e(key: str, sign: float = 1.0) -> float:
        return sign * float(np.sum(series[key][1:]) * dt / J_PER_KWH)
    source = float(np.sum(series["pack.ocv_v"][1:] * series["pack.current_a"][1:]) * dt / J_PER_KWH)
    served = float(np.sum(series["power_flow.aux_power_w"][:-1] - series["pack.unserved_power_w"][1:]) * dt / J_PER_KWH)
    rows = [("fuel (source)", e("powertrain.fuel_power_w")), ("pack, net discharge (source)", source),
            ("wheels (net: drag, rolling, kinetic)", e("powertrain.wheel_power_w"))]
    rows += [(name.replace("_w", "").replace("_", " "), e(f"powertrain.{name}")) for name in LOSS_FIELDS]
    rows += [("pack R I^2", e("pack.loss_w")), ("auxiliary loads served", served),
             ("rejected by the pack", e("pack.rejected_power_w")),
             ("generator power in flight at the end", float(series["powertrain.dc_power_w"][-1]) * dt / J_PER_KWH)]
    lines = ["| term | kWh |", "|---|---|"] + [f"| {name} | {value:.4f} |" for name, value in rows]
    lines.append(f"| **sources - sinks** | **{k['energy_balance_error_kwh']:.3e}** (throughput "
                 f"{k['energy_throughput_kwh']:.3f}) |")
    return lines


def config_lines(cfg: ServiceConfig) -> list[str]:
    p = cfg.params
    v, eng, conn, gen = p["vehicle"], p["engine"], p["connection"], p["generator"]
    tr, day = p["transmission"], p["day"]
    where = (f"serpentine belt, N_G = {conn.belt_ratio:g}" if conn.kind == "belt" else
             f"Transmission Aperture PTO, N_PTO = {conn.pto_ratio:g}, eta_PTO = {conn.pto_efficiency:g}")
    return [f"- vehicle: {v.vehicle_mass_kg:g} kg + cargo {v.cargo_mass_kg:g} kg + EES {cfg.pack.mass_kg:.1f} kg, "
            f"C_D {v.drag_coeff:g}, A {v.frontal_area_m2:g} m2, C_RR {v.rolling_resistance_coeff:g}, "
            f"R_eff {v.effective_tyre_radius_m:g} m",
            f"- driveline: final drive {p['final_drive'].ratio:g} ({p['final_drive'].efficiency:g}), gears "
            f"{', '.join(f'{g:g}' for g in tr.gear_ratios)} ({tr.efficiency:g}, {tr.bell_housing})",
            f"- engine: {eng.displacement_l:g} l, bore {eng.bore_m * 1e3:g} mm, stroke {eng.stroke_m * 1e3:g} mm, idle "
            f"{eng.idle_speed_rpm:g} rpm at {eng.idle_fuel_rate_lph:g} l/h -> T_R = {eng.idle_torque_nm:.2f} Nm",
            f"- generator: {where}, alpha_Reg {conn.regen_coefficient:g}, {gen.rated_power_w:g} W rated, "
            f"eta_G {gen.calibration_efficiency:g} at {gen.calibration_power_w:g} W and {gen.calibration_speed_rpm:g} rpm",
            f"- day: {day.work_sites} work sites of {day.stop_duration_s / 60:g} min ({day.work_site_aux_power_w:g} W), "
            f"{day.work_sites + 1} legs of {day.cycles_per_leg} UDDS ({day.driving_aux_power_w:g} W), step "
            f"{cfg.step_s:g} s"]


def render(series: Mapping[str, np.ndarray], k: Mapping[str, Any], cfg: ServiceConfig, plots: Mapping[str, Path],
           report_dir: Path, pack_rows: Sequence[Mapping[str, Any]] | None = None) -> str:
    lines = [f"# RAPS service day: {cfg.name}", "",
             "Backward-looking model of seed 000 (Fig. 3-9) on a UDDS service day; in-process engine.", ""]
    lines += ["## Configuration", ""] + config_lines(cfg) + [""]
    lines += ["## KPIs against the idling baseline", ""] + kpi_lines(k) + [""]
    lines += ["## Five years (seed 000: 260 days a year)", ""] + five_year_lines(k) + [""]
    if pack_rows:
        lines += ["## The Table 3-1 packs on this day", ""] + table_lines(pack_rows) + [""]
    lines += ["## Energy audit (RAPS run)", ""] + audit_lines(series, k) + [""]
    lines += ["## Where the seed disagrees with itself", ""] + [f"- {n}" for n in SEED_NOTES]
    lines += [f"- {n}" for n in table_discrepancies(load_packs())] + [""]
    lines += ["## Plots", ""]
    for title, path in plots.items():
        lines += [f"### {title}", "", f"![{title}]({os.path.relpath(path, report_dir)})", ""]
    return "\n".join(lines)


def write_report(out_dir: str | Path, series: Mapping[str, np.ndarray], kpis: Mapping[str, Any], cfg: ServiceConfig,
                 pack_rows: Sequence[Mapping[str, Any]] | None = None, plots: bool = True) -> Path:
    """Plots into ``out_dir/plots`` (unless not ``plots``) and ``out_dir/report.md``; returns the
    report's path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pngs: dict[str, Path] = {}
    if plots:
        from raps_service.service_plots import plot_all   # matplotlib: a third of a second to import
        pngs = plot_all(series, kpis, cfg, out / "plots")
    path = out / "report.md"
    path.write_text(render(series, kpis, cfg, pngs, out, pack_rows))
    return path


def run_and_report(cfg: ServiceConfig, out: str | Path | None = None, *, packs: bool = False,
                   as_json: bool = False, plots: bool = True) -> None:
    """A service day in-process, as ``raps run --vehicle ... --engine inprocess`` prints it: the summary
    table, the report in ``out`` (with the Table 3-1 pack study when ``packs``), the KPIs as one JSON
    line last when ``as_json``."""
    series, kpis = run(config=cfg)
    print(f"{kpis['vehicle']}: service day {kpis['sim_time_s'] / 3600.0:.2f} h, {kpis['distance_km']:.1f} km, "
          f"step {kpis['step_s']:g} s, in-process backward-looking engine")
    service_kpi.print_summary(kpis)
    if out:
        print(f"report: {write_report(out, series, kpis, cfg, study(cfg) if packs else None, plots=plots)}")
    if as_json:
        print(json.dumps(json_ready(kpis), sort_keys=True))
