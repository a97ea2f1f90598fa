"""Plots of a service day (matplotlib, Agg): speed trace, engine points on the Willans map, generator,
SOC, cumulative fuel against the idling baseline, and the generator's efficiency map."""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from raps_analysis.analysis_plots import save  # noqa: E402
from raps_service.service_config import ServiceConfig, build_powertrain  # noqa: E402
from raps_service.service_signals import GEN_CHARGE, GEN_REGEN  # noqa: E402
from raps_service.willans_engine import RPM  # noqa: E402



def _hours(series: Mapping[str, np.ndarray]) -> np.ndarray:
    return series["time_s"] / 3600.0


def _shade_sites(ax: plt.Axes, series: Mapping[str, np.ndarray]) -> None:
    """Grey bands over the work-site stops."""
    t, site = _hours(series), series["day.kind"] > 0.5
    edges = np.flatnonzero(np.diff(site.astype(int)))
    starts = [t[i + 1] for i in edges if not site[i]]
    ends = [t[i + 1] for i in edges if site[i]]
    for a, b in zip(starts, ends):
        ax.axvspan(a, b, color="0.9", zorder=0)


def speed_trace(series: Mapping[str, np.ndarray], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(10, 3.2))
    _shade_sites(ax, series)
    ax.plot(_hours(series), series["day.speed_mps"] * 3.6, lw=0.6)
    ax.set(xlabel="time [h]", ylabel="speed [km/h]", title="Service day: UDDS legs, work-site stops shaded")
    return save(fig, path)


def engine_map(series: Mapping[str, np.ndarray], cfg: ServiceConfig, path: Path) -> Path:
    """Operating points of the RAPS run (and the baseline's) on the Willans efficiency map (eq. 3-32)."""
    eng = build_powertrain(cfg).engine
    p = cfg.params["engine"]
    rpm = np.linspace(p.idle_speed_rpm * 0.9, p.max_speed_rpm, 80)
    torque = np.linspace(1.0, p.max_torque_nm, 80)
    eta = np.array([[eng.efficiency(t, n * RPM) for n in rpm] for t in torque])
    fig, ax = plt.subplots(figsize=(7.5, 5))
    cs = ax.contour(rpm, torque, eta, levels=[0.10, 0.15, 0.20, 0.25, 0.28, 0.30, 0.32, 0.34, 0.36, 0.38],
                    colors="0.5", linewidths=0.7)
    ax.clabel(cs, fmt="%.2f", fontsize=7)
    for key, label, color, alpha in (("baseline.powertrain", "baseline", "tab:orange", 0.15),
                                     ("powertrain", "RAPS", "tab:blue", 0.25)):
        on = (series[f"{key}.engine_on"][1:] > 0.5) & (series[f"{key}.engine_torque_nm"][1:] > 0.0)
        ax.scatter(series[f"{key}.engine_speed_radps"][1:][on] / RPM, series[f"{key}.engine_torque_nm"][1:][on],
                   label=label, s=2, c=color, alpha=alpha)
    charge = series["powertrain.generator_mode"][1:] == GEN_CHARGE
    ax.scatter(series["powertrain.engine_speed_radps"][1:][charge] / RPM,
               series["powertrain.engine_torque_nm"][1:][charge], s=4, c="tab:green", label="RAPS, engine charging")
    ax.axhline(p.max_torque_nm, color="k", lw=0.8, ls="--", label="full load")
    ax.set(xlabel="engine speed [rpm]", ylabel="engine torque T_E [Nm]",
           title="Engine operating points on the Willans efficiency map (seed 000 eq. 3-32)")
    ax.legend(loc="upper right", markerscale=4, fontsize=8)
    return save(fig, path)


def generator(series: Mapping[str, np.ndarray], path: Path) -> Path:
    t = _hours(series)
    mode = series["powertrain.generator_mode"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(10, 5), sharex=True)
    for axis in (ax1, ax2):
        _shade_sites(axis, series)
    ax1.plot(t, series["powertrain.generator_power_w"] / 1000.0, lw=0.5, label="P_G (eq. 3-15)")
    ax1.plot(t, series["powertrain.dc_power_w"] / 1000.0, lw=0.5, label="into the DC bus")
    ax1.set(ylabel="power [kW]", title="Generator: regenerating (blue dots) and engine charging (green dots)")
    ax1.legend(fontsize=8)
    ax2.plot(t, series["powertrain.generator_torque_nm"], lw=0.5, color="0.4")
    for m, color in ((GEN_REGEN, "tab:blue"), (GEN_CHARGE, "tab:green")):
        sel = mode == m
        ax2.scatter(t[sel], series["powertrain.generator_torque_nm"][sel], s=2, c=color)
    ax2.set(xlabel="time [h]", ylabel="T_G [Nm]")
    return save(fig, path)


def soc(series: Mapping[str, np.ndarray], kpis: Mapping, cfg: ServiceConfig, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(10, 3.4))
    _shade_sites(ax, series)
    t = _hours(series)
    ax.plot(t, series["pack.soc"], label="SOC (pack model)")
    ax.plot(t, series["pack.soc_estimated"], lw=0.8, ls="--", label="SOC estimated (BMS)")
    five = kpis["five_year"]
    floor, sup = 1.0 - five["dod_limit"], cfg.params["supervisor"]
    ax.axhline(floor, color="r", lw=0.8, label="floor: 1 - acceptable DOD (Table 3-1)")
    ax.axhline(floor + sup.soc_low_above_floor, color="r", lw=0.6, ls=":", label="low-level threshold")
    ax.axhline(floor + sup.soc_high_above_floor, color="g", lw=0.6, ls=":", label="high-level threshold")
    ax.set(xlabel="time [h]", ylabel="SOC [-]",
           title=f"SOC of {five['parallel_rows']} x {five['pack']} ({five['pack_energy_kwh']:.2f} kWh)")
    ax.legend(fontsize=8)
    return save(fig, path)


def cumulative_fuel(series: Mapping[str, np.ndarray], path: Path) -> Path:
    t = _hours(series)
    dt = float(series["time_s"][1] - series["time_s"][0])
    fig, ax = plt.subplots(figsize=(10, 3.4))
    _shade_sites(ax, series)
    for key, label in (("baseline.powertrain", "idling baseline"), ("powertrain", "RAPS")):
        ax.plot(t, np.concatenate([[0.0], np.cumsum(series[f"{key}.fuel_rate_kgps"][1:]) * dt]), label=label)
    ax.set(xlabel="time [h]", ylabel="fuel [kg]", title="Cumulative fuel: RAPS against the idling baseline")
    ax.legend(fontsize=8)
    return save(fig, path)


def generator_map(series: Mapping[str, np.ndarray], cfg: ServiceConfig, path: Path) -> Path:
    """η_G over T_G × ω_G (the seed's look-up table) with the day's generator operating points."""
    gen = build_powertrain(cfg).generator
    top = max(float(np.max(series["powertrain.generator_speed_radps"])), 1.0)
    speeds = np.linspace(0.05 * top, 1.05 * top, 70)
    t_top = max(gen.max_torque_nm(w) for w in speeds)
    torques = np.linspace(0.02 * t_top, t_top, 70)
    table = gen.efficiency_table(torques, speeds)
    fig, ax = plt.subplots(figsize=(7.5, 5))
    cs = ax.contourf(speeds / RPM, torques, table.T, levels=np.arange(0.0, 1.0001, 0.05), cmap="viridis")
    fig.colorbar(cs, ax=ax, label="eta_G [-]")
    on = series["powertrain.generator_torque_nm"] > 0.0
    ax.scatter(series["powertrain.generator_speed_radps"][on] / RPM, series["powertrain.generator_torque_nm"][on],
               s=2, c="w", alpha=0.4, label="operating points")
    ax.set(xlabel="generator speed [rpm]", ylabel="T_G [Nm]", title="Generator efficiency map (eq. 3-15)")
    ax.legend(fontsize=8)
    return save(fig, path)


def plot_all(series: Mapping[str, np.ndarray], kpis: Mapping, cfg: ServiceConfig,
             out_dir: str | Path) -> dict[str, Path]:
    """Every plot into ``out_dir``; returns {title: path}."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return {
        "Speed trace": speed_trace(series, out / "speed.png"),
        "Engine operating points on the Willans map": engine_map(series, cfg, out / "engine_map.png"),
        "Generator power and torque": generator(series, out / "generator.png"),
        "Generator efficiency map": generator_map(series, cfg, out / "generator_map.png"),
        "SOC": soc(series, kpis, cfg, out / "soc.png"),
        "Cumulative fuel against the baseline": cumulative_fuel(series, out / "fuel.png"),
    }
