"""PNG plots of a run of the kinds seed 002 shows (Figs. 11, 12, 13, 14, 16, 17), matplotlib Agg.

Each function takes the series (and the analysis where it needs one), writes one PNG and returns
its path; :func:`plot_all` writes every plot the series allows and returns {name: path}. The plots
over time shade every other mission phase (``mission_phase.index``), so a reader sees where each
phase starts; the SOC plot draws the BMS estimate with its ±2σ band (``pack.soc_estimate_std``), the
energy plot the cumulative energy of every flow of the audit (kpi.py), and the efficiency plot names
its two figures as the KPIs do: the steady-speed efficiency and the transient (best-interval) peak.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen before pyplot loads)
import numpy as np  # noqa: E402

from raps_analysis import fig14, kpi  # noqa: E402
from raps_analysis.analysis import REQUIRED, SeriesError, traces  # noqa: E402

# Above this many samples a trace is thinned for drawing only (a 2-h run at 0.1 s has 72 000);
# every n-th point of a 0.1-s trace still resolves each start and stop of the work cycle.
MAX_POINTS = 12000
DPI = 110


def _thin(n: int) -> slice:
    return slice(None, None, max(1, n // MAX_POINTS))


def _minutes(time_s: np.ndarray) -> np.ndarray:
    return np.asarray(time_s, dtype=float) / 60.0


def shade_phases(ax: Any, series: Mapping[str, np.ndarray]) -> int:
    """Shade every other mission phase on a time axis [min]; the number of phases (0: no phase series)."""
    index = series.get("mission_phase.index")
    if index is None or len(index) < 2:
        return 0
    t = _minutes(series["time_s"])
    index = np.asarray(index)
    starts = np.flatnonzero(np.diff(index) != 0) + 1
    bounds = [0, *starts.tolist(), len(index) - 1]
    for n, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
        if n % 2:
            ax.axvspan(t[a], t[b], color="0.85", alpha=0.5, lw=0, zorder=0)
    return len(bounds) - 1


def energy_flows_kwh(series: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Cumulative energy of each flow of the audit (kpi.py semantics) [kWh] at every sample."""
    t = np.asarray(series["time_s"], dtype=float)
    dt = np.diff(t, prepend=t[0])
    flows = {
        "traction (drive DC, motoring)": np.maximum(series["drive_state.dc_power_w"], 0.0),
        "auxiliaries + equipment": series["power_flow.aux_power_w"] + series["power_flow.equipment_power_w"],
        "regeneration (drive returned)": np.maximum(-np.asarray(series["drive_state.dc_power_w"]), 0.0),
        "braking chopper": series["chopper.power_w"],
        "genset to bus": series["power_flow.genset_power_w"],
        "charger to bus": kpi.charger_power_w(series),
    }
    return {name: np.cumsum(np.asarray(p, dtype=float) * dt) / 3.6e6 for name, p in flows.items()}


def save(fig: plt.Figure, path: Path) -> Path:
    """Lay out, write at DPI and close ``fig`` (every RAPS plot: analysis, service days, studies)."""
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def speed_torque_power(series: Mapping[str, np.ndarray], path: Path) -> Path:
    """Speed, motor torque and DC power over time (seed 002 Fig. 11)."""
    t = _minutes(series["time_s"])
    s = _thin(t.size)
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
    axes[0].plot(t[s], 3.6 * np.asarray(series["odometry.speed_mps"])[s], lw=0.8)
    axes[0].set_ylabel("speed [km/h]")
    axes[1].plot(t[s], np.asarray(series["drive_state.torque_nm"])[s], lw=0.8, color="tab:orange")
    axes[1].set_ylabel("motor torque [Nm]")
    axes[2].plot(t[s], np.asarray(series["drive_state.dc_power_w"])[s] / 1e3, lw=0.8, label="drive DC")
    axes[2].plot(t[s], np.asarray(series["pack.power_w"])[s] / 1e3, lw=0.8, label="pack")
    axes[2].set_ylabel("power [kW]")
    axes[2].set_xlabel("time [min]")
    axes[2].legend(loc="upper right")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        shade_phases(ax, series)
    fig.suptitle("Speed, torque and power, mission phases shaded (cf. seed 002 Fig. 11)")
    return save(fig, path)


def cumulative_energy(series: Mapping[str, np.ndarray], path: Path,
                      reference: Mapping[str, np.ndarray] | None = None) -> Path:
    """Cumulative pack energy over time, with a reference's energy_kwh if given (seed 002 Fig. 12), and
    the cumulative energy of each flow: traction, auxiliaries, regeneration, chopper, genset, charger."""
    t = np.asarray(series["time_s"], dtype=float)
    energy = traces(series)["energy_kwh"]
    s = _thin(t.size)
    fig, ax = plt.subplots(figsize=(9, 5))
    ax.plot(t[s] / 60.0, energy[s], lw=2.0, color="k", label="pack, net (simulated)")
    for name, flow in energy_flows_kwh(series).items():
        if flow[-1] > 0.0:
            ax.plot(t[s] / 60.0, flow[s], lw=1.0, label=name)
    if reference is not None and "energy_kwh" in reference:
        ax.plot(_minutes(reference["time_s"]), reference["energy_kwh"], "--", label="reference")
    shade_phases(ax, series)
    ax.set_xlabel("time [min]")
    ax.set_ylabel("cumulative energy [kWh]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small", loc="upper left")
    ax.set_title("Cumulative energy by flow, mission phases shaded (cf. seed 002 Fig. 12)")
    return save(fig, path)


def reference_errors(compared: Mapping[str, Mapping[str, Any]], path: Path) -> Path:
    """Absolute and relative error over time against the reference, per signal (seed 002 Fig. 13)."""
    fig, axes = plt.subplots(len(compared), 2, figsize=(10, 2.8 * len(compared)), squeeze=False)
    for row, (name, c) in enumerate(compared.items()):
        t = _minutes(c["time_s"])
        axes[row, 0].plot(t, c["abs_error"], lw=0.8)
        axes[row, 0].set_ylabel(f"|error| {name}")
        axes[row, 1].plot(t, c["rel_error"], lw=0.8, color="tab:red")
        axes[row, 1].set_ylabel(f"relative error {name}")
        for ax in axes[row]:
            ax.grid(True, alpha=0.3)
            ax.set_xlabel("time [min]")
    fig.suptitle("Error against the reference (cf. seed 002 Fig. 13)")
    return save(fig, path)


def efficiency_speed(series: Mapping[str, np.ndarray], result: Mapping[str, Any], path: Path) -> Path:
    """Propulsion efficiency against speed, samples and energy-weighted bins (seed 002 Fig. 14)."""
    # The samples the binned curve is made of (kpi.propulsion_samples): the drive's own efficiency
    # of the interval it accounts, at that interval's mean speed.
    p = kpi.propulsion_samples(series)
    speed, eff = p["speed_mps"], np.nan_to_num(p["efficiency"], nan=0.0)
    use = p["motoring"] & (p["dc_power_w"] > 0.0) & (eff > 0.0) & np.isfinite(speed)
    s = _thin(int(use.sum()))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(3.6 * speed[use][s], 100.0 * eff[use][s], ".", ms=2, alpha=0.3, label="samples (motoring)")
    curve = result["efficiency_vs_speed"]
    ax.plot(3.6 * np.asarray(curve["speed_mps"]), 100.0 * np.asarray(curve["efficiency"]), "o-",
            color="tab:red", label="wheel/DC, energy-weighted per speed bin (steady and transient)")
    curves = result["fig14"]["curves"] if "fig14" in result else {}
    for key, style, color, what in (("steady", "s--", "tab:green", "wheel/DC per speed bin, steady speed only"),
                                    ("eq26_all", "^-", "tab:blue", "eq. 26, shaft/DC per speed bin (all)")):
        c = curves.get(key)
        if c and c["speed_mps"]:
            ax.plot(3.6 * np.asarray(c["speed_mps"]), 100.0 * np.asarray(c["efficiency"]), style,
                    color=color, ms=4, label=what)
    for speed_kmh, seed_eff, _ in fig14.SEED_POINTS:
        ax.plot(speed_kmh, 100.0 * seed_eff, "D", ms=9, color="black",
                label=f"seed 002: {100.0 * seed_eff:.1f} % at {speed_kmh:g} km/h (its text; Fig. 14 unreadable)")
    peaks = efficiency_peaks(series)
    title = "Propulsion efficiency against speed (cf. seed 002 Fig. 14)"
    for key, marker, color, what in (("steady", "s", "tab:green", "wheel/DC steady-speed peak"),
                                     ("transient", "*", "tab:purple", "wheel/DC transient peak (any interval)")):
        eff_peak, speed_peak = peaks[key]
        if np.isfinite(eff_peak):
            ax.plot(3.6 * speed_peak, 100.0 * eff_peak, marker, ms=11, color=color,
                    label=f"{what}: {eff_peak:.3f} at {3.6 * speed_peak:.1f} km/h")
    if np.isfinite(peaks["transient"][0]):
        title += (f"\nwheel/DC: transient peak {peaks['transient'][0]:.3f}, steady-speed peak "
                  f"{peaks['steady'][0]:.3f}")
    row = result["fig14"]["rows"][0] if "fig14" in result and result["fig14"]["rows"] else None
    if row is not None and np.isfinite(row["eq26_peak"]):
        title += f"; eq. 26 shaft/DC: {row['eq26_peak']:.3f}, {row['eq26_steady_peak']:.3f}"
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("propulsion efficiency [%]")
    ax.set_ylim(0, 100)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right", fontsize="small")
    ax.set_title(title, fontsize="medium")
    return save(fig, path)


def efficiency_peaks(series: Mapping[str, np.ndarray]) -> dict[str, tuple[float, float]]:
    """(efficiency, speed [m/s]) of the KPIs' two peaks: ``transient`` = peak_propulsion_efficiency (the
    best interval, accelerating ones included), ``steady`` = propulsion_efficiency_steady_peak."""
    t = np.asarray(series["time_s"], dtype=float)
    dt_s = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    speed = kpi.propulsion_samples(series)["speed_mps"]
    out = {}
    for key, steady in (("transient", False), ("steady", True)):
        eff = kpi.propulsion_efficiency(series, dt_s, steady_only=steady)
        if np.any(np.isfinite(eff)):
            k = int(np.nanargmax(eff))
            out[key] = (float(eff[k]), float(speed[k]))
        else:
            out[key] = (float("nan"), float("nan"))
    return out


def soc_true_estimated(series: Mapping[str, np.ndarray], path: Path,
                       reference: Mapping[str, np.ndarray] | None = None) -> Path:
    """True and estimated SOC over time, the estimate's ±2σ band (seed 002 Fig. 16)."""
    t = _minutes(series["time_s"])
    s = _thin(t.size)
    fig, ax = plt.subplots(figsize=(9, 4.5))
    estimate = 100.0 * np.asarray(series["pack.soc_estimated"])
    sigma = series.get("pack.soc_estimate_std")
    if sigma is not None:
        band = 200.0 * np.asarray(sigma)
        ax.fill_between(t[s], (estimate - band)[s], (estimate + band)[s], color="tab:orange", alpha=0.25,
                        lw=0, label="estimate ± 2σ (BMS)")
    ax.plot(t[s], 100.0 * np.asarray(series["pack.soc"])[s], label="true (plant)")
    ax.plot(t[s], estimate[s], "--", color="tab:orange", label="estimated (BMS)")
    shade_phases(ax, series)
    if reference is not None and "soc" in reference:
        ax.plot(_minutes(reference["time_s"]), 100.0 * reference["soc"], ":", label="reference")
    ax.set_xlabel("time [min]")
    ax.set_ylabel("SOC [%]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    ax.set_title("State of charge, true and estimated (cf. seed 002 Fig. 16)")
    return save(fig, path)


def voltage_current(series: Mapping[str, np.ndarray], path: Path,
                    reference: Mapping[str, np.ndarray] | None = None) -> Path:
    """Pack voltage and current over time, with a reference's if given (seed 002 Fig. 17)."""
    t = _minutes(series["time_s"])
    s = _thin(t.size)
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for ax, key, ref_key, label in ((axes[0], "pack.voltage_v", "voltage_v", "voltage [V]"),
                                    (axes[1], "pack.current_a", "current_a", "current [A] (+ discharge)")):
        ax.plot(t[s], np.asarray(series[key])[s], lw=0.8, label="simulated")
        if reference is not None and ref_key in reference:
            ax.plot(_minutes(reference["time_s"]), reference[ref_key], lw=0.8, ls="--", label="reference")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right")
    axes[1].set_xlabel("time [min]")
    fig.suptitle("Pack voltage and current (cf. seed 002 Fig. 17)")
    return save(fig, path)


def plot_all(series: Mapping[str, np.ndarray], result: Mapping[str, Any], out_dir: str | Path,
             reference: Mapping[str, np.ndarray] | None = None,
             failures: list[tuple[Path, str]] | None = None) -> dict[str, Path]:
    """Every plot, as PNGs in ``out_dir``; the error plot only with a reference. With ``failures``, a
    plot that cannot be written (a full disk) is left out and (its path, why) appended there, so the
    others are still tried; without, the OSError is raised."""
    missing = [k for k in (*REQUIRED, "drive_state.torque_nm") if k not in series]
    if missing:
        raise SeriesError(f"series has no {', '.join(missing)}")
    out_dir = Path(out_dir)
    jobs: dict[str, tuple[Any, Path, tuple[Any, ...]]] = {
        "speed_torque_power": (speed_torque_power, out_dir / "speed_torque_power.png", (series,)),
        "cumulative_energy": (cumulative_energy, out_dir / "cumulative_energy.png", (series,)),
        "efficiency_speed": (efficiency_speed, out_dir / "efficiency_speed.png", (series, result)),
        "soc": (soc_true_estimated, out_dir / "soc_true_estimated.png", (series,)),
        "voltage_current": (voltage_current, out_dir / "voltage_current.png", (series,)),
    }
    with_reference = ("cumulative_energy", "soc", "voltage_current")
    if "_reference_traces" in result:
        jobs["reference_errors"] = (reference_errors, out_dir / "reference_errors.png",
                                    (result["_reference_traces"],))
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        if failures is None:
            raise
        failures.append((out_dir, err.strerror or str(err)))
        return {}
    paths = {}
    for name, (plot, path, args) in jobs.items():
        extra = (reference,) if name in with_reference else ()
        try:
            paths[name] = plot(*args, path, *extra)
        except OSError as err:
            plt.close("all")
            if failures is None:
                raise
            failures.append((path, err.strerror or str(err)))
    return paths
