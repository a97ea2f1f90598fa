"""Markdown report of a run: KPIs, energy split, SOC and life, reference errors, sizing, seed notes, plots.

``write_report(path, result, plots, sizing)`` writes one Markdown file; the PNGs are linked by
paths relative to it, so the report and its ``plots/`` directory move together with the bag.
``write_run_report(out_dir, series, ...)`` is the whole chain `raps run` needs after a run.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Mapping

from raps_analysis import kpi


class UnwrittenFiles(OSError):
    """Outputs that could not be written (a full disk), each with why; the others were written."""

    def __init__(self, failures: list[tuple[Path, str]], report: Path | None) -> None:
        super().__init__(f"{len(failures)} file(s) could not be written")
        self.failures = failures
        self.report = report

    def lines(self) -> list[str]:
        """One line a file: ``cannot write PATH: why``."""
        return [f"cannot write {path}: {why}" for path, why in self.failures]


PLOT_TITLES = {
    "speed_torque_power": "Speed, torque and power (seed 002 Fig. 11)",
    "cumulative_energy": "Cumulative energy (seed 002 Fig. 12)",
    "reference_errors": "Error against the reference (seed 002 Fig. 13)",
    "efficiency_speed": "Propulsion efficiency against speed (seed 002 Fig. 14)",
    "soc": "True and estimated SOC (seed 002 Fig. 16)",
    "voltage_current": "Pack voltage and current (seed 002 Fig. 17)",
}


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            return "n/a" if math.isnan(value) else "∞"
        return f"{value:.4g}"
    return "n/a" if value is None else str(value)


def _table(header: tuple[str, ...], rows: list[tuple[Any, ...]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_fmt(c) for c in row) + " |" for row in rows]
    return lines + [""]


# What a KPI is where its key does not say it (the efficiency headline was read as the seed's steady 86.7 %).
KPI_MEANING = {
    "peak_propulsion_efficiency": "wheel / DC power (gearbox, motor, inverter), transient peak: the best single "
                                  "motoring interval, accelerating ones included",
    "propulsion_efficiency_steady_peak": "wheel / DC power (gearbox, motor, inverter), steady-speed peak "
                                         "(dv/dt within ±0.01 m/s²)",
    "propulsion_efficiency_eq26_peak": "seed 002 eq. 26 as its test measured it: motor shaft / DC power (motor, "
                                       "inverter), best single motoring interval; the one to set against its "
                                       "86.7 % at 9 km/h, reached on a 20 m track at the end of an acceleration",
    "propulsion_efficiency_eq26_steady_peak": "seed 002 eq. 26: motor shaft / DC power, steady-speed peak "
                                              "(dv/dt within ±0.01 m/s², cruise)",
}


def kpi_section(result: Mapping[str, Any]) -> list[str]:
    kpis = result["kpis"]
    return ["## KPIs", ""] + _table(("KPI", "value", "unit", "what"),
                                    [(k, v, kpi.unit_of(k), KPI_MEANING.get(k, "")) for k, v in kpis.items()])


def energy_section(result: Mapping[str, Any]) -> list[str]:
    e, soc, life = result["energy"], result["soc"], result["life"]
    lines = ["## Energy, SOC and battery life", ""]
    lines += _table(("quantity", "value"), [
        ("energy consumed [kWh]", e["consumed_kwh"]),
        ("traction / auxiliary [kWh]", f"{_fmt(e['traction_kwh'])} / {_fmt(e['aux_kwh'])}"),
        ("recovered by braking [kWh]", e["regen_kwh"]),
        ("saving by braking recovery (regen / (consumed + regen))", e["regen_saving"]),
        ("dissipated in the chopper [kWh]", e["chopper_kwh"]),
        ("generator energy [kWh], fuel [kg], CO₂ [kg]",
         f"{_fmt(e['genset_kwh'])}, {_fmt(e['fuel_kg'])}, {_fmt(e['co2_kg'])}"),
        ("SOC start → end", f"{_fmt(soc['start'])} → {_fmt(soc['end'])}"),
        ("SOC window [min, max]", f"[{_fmt(soc['min'])}, {_fmt(soc['max'])}]"),
        ("depth of discharge reached", soc["depth_of_discharge"]),
        ("SOC estimation error RMS / max", f"{_fmt(soc['estimation_error_rms'])} / "
                                           f"{_fmt(soc['estimation_error_max'])}"),
        ("propulsion efficiency, best speed bin (energy-weighted, steady and transient)",
         result["efficiency_peak"]),
        (f"life cycles per day (seed 000; a duty day of {_fmt(life.get('runs_per_day', math.nan))} "
         "such runs, overnight charge)", life["cycles_per_day"]),
        (f"cycles in {life['years']:g} years of {life['days_per_year']:g} days", life["cycles_needed"]),
        ("rated life [equivalent full cycles]", life["cycles_rated_full"]),
        ("expected life [years]", life["life_years"]),
        (f"{life['years']:g}-year verdict", "passes" if life["ok"] else "FAILS"),
    ])
    lines += [f"Cycle life: {life['cycle_life_source']}. DOD reached {_fmt(life['dod_reached'])} "
              f"against the limit {_fmt(life['dod_limit'])}. Life counts {life.get('note', 'cycling only')}.", "",
              "Propulsion efficiency is wheel power over DC power while motoring; seed 002 eq. 26 prints "
              "the inverse (P_electrical / P_mechanical), which would exceed 1.", ""]
    return lines


def reference_section(result: Mapping[str, Any]) -> list[str]:
    if "reference" not in result:
        return []
    rows = [(name, m["mae"], m["mse"], m["rmse"], m["max_abs_error"], m["max_pct_error"], m["points"])
            for name, m in result["reference"].items()]
    return ["## Against the reference (seed 002 Tables 7-8)", ""] + _table(
        ("signal", "MAE", "MSE", "RMSE", "max |error|", "max % error", "points"), rows)


def sizing_section(sizing: Mapping[str, Any] | None) -> list[str]:
    if sizing is None:
        return []
    lines = ["## Sizing (seed 002 eq. 14-25)", ""]
    lines += _table(("figure", "value"), [
        ("resistance at max grade and speed [N]", sizing["resistance_n"]),
        ("P_d, wheel power (eq. 14) [kW]", sizing["power_wheel_w"] / 1e3),
        ("P_EM, motor power (eq. 15) [kW]", sizing["power_motor_w"] / 1e3),
        ("T_max (eq. 16) [Nm]", sizing["torque_max_nm"]),
        ("ω_EM at max speed (eq. 17) [rpm]", sizing["speed_motor_rpm"]),
        ("P_Inv (eq. 18) [kW]", sizing["power_inverter_w"] / 1e3),
        ("P_battery (eq. 19) [kW]", sizing["power_battery_w"] / 1e3),
        ("battery energy for the range [kWh]", sizing["energy_battery_wh"] / 1e3),
        ("battery capacity at the DOD [kWh]", sizing["capacity_battery_wh"] / 1e3),
    ])
    lines += _table(("chopper case", "V [V]", "E [kJ]", "P_peak [kW]", "P_nom [kW]", "I_peak [A]",
                     "I_avg [A]", "R [Ω]"),
                    [(c["name"], c["bus_voltage_v"], c["energy_j"] / 1e3, c["peak_power_w"] / 1e3,
                      c["nominal_power_w"] / 1e3, c["peak_current_a"], c["average_current_a"],
                      c["resistance_ohm"]) for c in sizing["chopper"]])
    if sizing["warnings"]:
        lines += ["Design-rule warnings:", ""] + [f"- {w}" for w in sizing["warnings"]] + [""]
    if sizing["notes"]:
        lines += ["Where seed 002 prints a figure its own equation does not give:", ""]
        lines += [f"- {n}" for n in sizing["notes"]] + [""]
    return lines


def plots_section(plots: Mapping[str, Path], report_dir: Path) -> list[str]:
    lines = ["## Plots", ""] if plots else []
    for name, path in plots.items():
        rel = Path(os.path.relpath(Path(path).resolve(), report_dir.resolve())).as_posix()
        title = PLOT_TITLES.get(name, name)
        lines += [f"### {title}", "", f"![{title}]({rel})", ""]
    return lines


def render(result: Mapping[str, Any], plots: Mapping[str, Path], report_dir: Path,
           sizing: Mapping[str, Any] | None = None, title: str = "RAPS run report",
           notes: list[str] | None = None) -> str:
    """The report as Markdown text."""
    lines = [f"# {title}", ""]
    if notes:
        lines += [f"> {n}" for n in notes] + [""]
    lines += [f"{result['samples']} samples at {_fmt(result['dt_s'])} s.", ""]
    lines += kpi_section(result) + energy_section(result) + reference_section(result)
    if "fig14" in result:
        from raps_analysis import fig14
        lines += fig14.report_lines(result["fig14"])
    lines += sizing_section(sizing) + plots_section(plots, report_dir)
    return "\n".join(lines)


def write_report(path: str | Path, result: Mapping[str, Any], plots: Mapping[str, Path],
                 sizing: Mapping[str, Any] | None = None, title: str = "RAPS run report",
                 notes: list[str] | None = None) -> Path:
    """Write the Markdown report to ``path``; returns it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render(result, plots, path.parent, sizing, title, notes))
    return path


def write_run_report(out_dir: str | Path, series: Mapping[str, Any], *, co2_kg_per_kg_fuel: float,
                     config: str | Path, title: str = "RAPS run report",
                     notes: list[str] | None = None, day: Any = None, plots: bool = True) -> Path:
    """Analyse ``series``, plot into ``out_dir/plots`` (unless not ``plots``) and write
    ``out_dir/report.md`` with the sizing.

    ``day``: the duty day (raps_analysis.duty_day.DutyDay) the battery life is counted for; default the
    ``duty_day`` section of ``config``."""
    from raps_analysis import analysis, duty_day, sizing
    out_dir = Path(out_dir)
    if day is None:
        try:
            day = duty_day.duty_day_from_config(config)
        except (OSError, ValueError):
            day = None
    result = analysis.analyze(series, co2_kg_per_kg_fuel=co2_kg_per_kg_fuel, day=day)
    failures: list[tuple[Path, str]] = []
    pngs: dict[str, Path] = {}
    if plots:
        from raps_analysis import analysis_plots          # matplotlib: a third of a second to import
        pngs = analysis_plots.plot_all(series, result, out_dir / "plots", failures=failures)
    try:
        sized = sizing.size_from_file(config)
        extra: list[str] = []
    except ValueError as err:
        sized, extra = None, [f"sizing left out: {err}"]
    path: Path | None = out_dir / "report.md"
    try:
        write_report(out_dir / "report.md", result, pngs, sized, title, (notes or []) + extra)
    except OSError as err:
        failures.append((out_dir / "report.md", err.strerror or str(err)))
        path = None
    if failures:
        raise UnwrittenFiles(failures, path)
    return out_dir / "report.md"
