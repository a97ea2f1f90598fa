"""Seed 002 Fig. 14 (propulsion efficiency against speed on the prototype) against a run, point by point.

What the seed gives. Fig. 14 is an image, captioned "Profile of speed, torque, and power acquired during
experimental tests"; no value of its curve is printed beside it. Its text (§5, eq. 26) gives one point
and a trend: "the highest value was 86.7 %, and it was reached at the maximum speed of 9 Km/h, while
the lowest efficiencies were at the low speed values", and the conclusions repeat "86.7 % when the
vehicle reached its maximum design speed". So: one value read from the text (:data:`SEED_POINTS`),
the trend stated in it (:data:`SEED_TREND`), and no other point readable (the figure's axes and
curve are not in the seed as we have it, a text extraction).

What eq. 26 measures (η_PROP = P_Electrical / P_Mechanical, printed inverted: above 1 when motoring;
the 86.7 % is mechanical over electrical). Its mechanical power is the motor's: the test acquired "the
drive torque developed by the electric motor" (Fig. 11) and speed from "a resolver mounted on the axis
of the electric motor" (§5), nothing at the wheel. Its electrical power is the DC side: "current and
voltage transducers" on the CAN bus, and the battery is the DC bus ("no interface DC/DC converter",
§2), so the battery's terminals are the inverter's input. §3.3 models exactly that ratio, "the overall
efficiency of the electric drive", η_EM·η_Inv (eq. 4-5; design values 0.96 × 0.98, eq. 18-19). Ours:
``drive_state.shaft_power_w / dc_power_w`` (KPIs ``propulsion_efficiency_eq26_*``). Beside it the
wheel / DC ratio (gearbox η_t included, ``peak_propulsion_efficiency``, ``propulsion_efficiency_steady_peak``)
and, in the loss table, shaft over the pack's power with the auxiliaries (if the transducers were the
pack's and the 24 V circuit and sockets ran, §2).

Where on the curve. The test ran "on the track at the Tesmec plant ... approximately 20 m" at 0 %
(§5, again in §6): 0 → 9 km/h at 0.27 m/s² takes 11.6 m, so with any brake rate the vehicle
reaches 9 km/h for at most a few metres before braking. The seed's point at 9 km/h is then the end
of an acceleration (torque ≈ 80 Nm), not a cruise (≈ 8 Nm on the flat). Both are set against it: the
steady-speed bin, and the accelerating intervals of the 9 km/h bin (mission ``seed002_test_track``
runs the 20 m track; ``work_cycle_40min``'s 132 m runs are mostly cruise).
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from raps_analysis import kpi

KMH_PER_MPS = 3.6
# Efficiency-vs-speed bins 0.9 km/h wide centred on multiples of 0.9 km/h, so 9 km/h (the seed's point)
# is a bin's centre: a cruise a little over 2.5 m/s and the last metres of the acceleration into it
# fall in the same bin (8.55-9.45 km/h).
SPEED_BIN_MPS = 0.25
# (speed [km/h], efficiency [-], where it is read): every value of Fig. 14 the seed lets us read.
SEED_POINTS = ((9.0, 0.867, "text, §5 after eq. 26 and the conclusions: the highest value, at 9 km/h"),)
SEED_TREND = "lowest efficiencies at the low speed values, the highest at the maximum speed (text, §5)"
NOT_READABLE = ("Fig. 14's curve itself: an image without printed values; no other point can be read "
                "from the seed's text")
# The two ratios, (key prefix, what it is).
QUANTITIES = (("eq26", "motor shaft / DC (eq. 26 as the test measured it: η_EM·η_inv)"),
              ("wheel", "wheel / DC (gearbox η_t included)"))
# Where the DC power goes: (label, drive_state field or derived key).
LOSS_TERMS = (("wheel (tractive work)", "wheel_w"), ("gearbox", "gearbox_loss_w"),
              ("motor", "motor_loss_w"), ("inverter", "inverter_loss_w"))


def efficiency_vs_speed(speed_mps: np.ndarray, wheel_power_w: np.ndarray, dc_power_w: np.ndarray,
                        motoring: np.ndarray, bin_mps: float = SPEED_BIN_MPS) -> dict[str, list[float]]:
    """Propulsion efficiency (output power / DC power, motoring) per speed bin, energy-weighted.

    ``wheel_power_w`` is the output side: wheel power for the wheel / DC curve, shaft power for eq. 26.
    """
    use = motoring & (dc_power_w > 0.0) & (wheel_power_w > 0.0) & np.isfinite(speed_mps)
    top = float(np.nanmax(speed_mps[use], initial=0.0))
    # Bin b holds [(b - 1/2)·bin, (b + 1/2)·bin); its centre is b·bin.
    centres_all = bin_mps * np.arange(0, np.floor(top / bin_mps + 0.5) + 1)
    centres, eff, samples = [], [], []
    index = np.floor(speed_mps[use] / bin_mps + 0.5).astype(int)
    wheel, dc = wheel_power_w[use], dc_power_w[use]
    for b in range(centres_all.size):
        sel = index == b
        if np.any(sel):
            centres.append(float(centres_all[b]))
            eff.append(float(wheel[sel].sum() / dc[sel].sum()))
            samples.append(int(sel.sum()))
    return {"speed_mps": centres, "efficiency": eff, "samples": samples}


def _curve(speed_mps: np.ndarray, eff: np.ndarray, dc_w: np.ndarray, use: np.ndarray,
           bin_mps: float) -> dict[str, list[float]]:
    """Energy-weighted efficiency per speed bin over the samples ``use``."""
    return efficiency_vs_speed(np.where(use, speed_mps, np.nan), eff * dc_w, dc_w, use, bin_mps)


def _at(curve: Mapping[str, list[float]], speed_mps: float, bin_mps: float) -> float:
    """The curve's value in the bin holding ``speed_mps``."""
    for centre, value in zip(curve["speed_mps"], curve["efficiency"]):
        if abs(centre - bin_mps * math.floor(speed_mps / bin_mps + 0.5)) < 1e-9:
            return float(value)
    return math.nan


def _in_bin(speed_mps: np.ndarray, at_mps: float, bin_mps: float) -> np.ndarray:
    """The samples in the bin of :func:`efficiency_vs_speed` that holds ``at_mps``."""
    with np.errstate(invalid="ignore"):
        return np.floor(speed_mps / bin_mps + 0.5) == math.floor(at_mps / bin_mps + 0.5)


def _series(series: Mapping[str, np.ndarray], key: str, n: int) -> np.ndarray:
    value = series.get(key)
    return np.full(n, math.nan) if value is None else np.asarray(value, dtype=float)


def loss_breakdown(series: Mapping[str, np.ndarray], p: Mapping[str, np.ndarray], use: np.ndarray) -> dict[str, float]:
    """Mean powers [W] over the drive samples ``use`` (k = 2..N): DC, wheel, each loss, the auxiliaries
    on the bus over the same intervals (the aux sample at k−1 covers the drive's interval), and the
    three ratios. NaN where a field is not in the series or no sample is used."""
    n = len(series["time_s"])
    out: dict[str, float] = {"samples": float(np.sum(use))}
    dc = np.asarray(p["dc_power_w"], dtype=float)
    shaft = np.asarray(p["shaft_power_w"], dtype=float)
    gearbox = _series(series, "drive_state.gearbox_loss_w", n)[2:]
    aux = (_series(series, "power_flow.aux_power_w", n) + _series(series, "power_flow.equipment_power_w", n))[1:-1]
    fields = {"dc_power_w": dc, "shaft_w": shaft, "wheel_w": shaft - gearbox, "gearbox_loss_w": gearbox,
              "motor_loss_w": _series(series, "drive_state.motor_loss_w", n)[2:],
              "inverter_loss_w": _series(series, "drive_state.inverter_loss_w", n)[2:], "aux_w": aux}
    any_used = bool(np.any(use))
    for key, values in fields.items():
        out[key] = float(np.mean(values[use])) if any_used else math.nan
    d = out["dc_power_w"]
    out["eq26"] = out["shaft_w"] / d if any_used and d > 0.0 else math.nan
    out["wheel"] = out["wheel_w"] / d if any_used and d > 0.0 else math.nan
    out["shaft_over_pack_with_aux"] = out["shaft_w"] / (d + out["aux_w"]) if any_used and d > 0.0 else math.nan
    return out


def compare(series: Mapping[str, np.ndarray], bin_mps: float = SPEED_BIN_MPS) -> dict[str, Any]:
    """Our curves (steady-speed, accelerating, all intervals; eq. 26 and wheel / DC), their values at each
    seed point, where the DC power goes there, and the trend check (on the eq. 26 curve)."""
    t = np.asarray(series["time_s"], dtype=float)
    dt_s = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    p = kpi.propulsion_samples(series)
    speed = np.asarray(p["speed_mps"], dtype=float)
    dc = np.asarray(p["dc_power_w"], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = {"wheel": np.nan_to_num(np.asarray(p["efficiency"], dtype=float), nan=0.0),
                  "eq26": np.nan_to_num(np.asarray(p["shaft_power_w"], dtype=float) / dc, nan=0.0,
                                        posinf=0.0, neginf=0.0)}
    motoring = np.asarray(p["motoring"], dtype=bool) & (dc > 0.0) & (ratios["wheel"] > 0.0)
    change = np.asarray(p["speed_change_mps"], dtype=float)
    steady = motoring & (np.abs(change) <= kpi.STEADY_ACCEL_MPS2 * dt_s)
    accelerating = motoring & (change > kpi.STEADY_ACCEL_MPS2 * dt_s)
    # Flat keys ("steady", "eq26_all", ...): the wheel / DC curves keep their earlier names.
    curves: dict[str, dict[str, list[float]]] = {}
    for q, _ in QUANTITIES:
        prefix = "" if q == "wheel" else f"{q}_"
        use_eff = ratios[q] if q == "wheel" else np.where(ratios[q] > 0.0, ratios[q], 0.0)
        for name, use in (("steady", steady), ("accelerating", accelerating), ("all", motoring)):
            curves[prefix + name] = _curve(speed, use_eff, dc, use & (use_eff > 0.0), bin_mps)
    peaks = {"steady_peak": kpi._nanmax(kpi.propulsion_efficiency(series, dt_s, steady_only=True)),
             "transient_peak": kpi._nanmax(kpi.propulsion_efficiency(series, dt_s)),
             "eq26_steady_peak": kpi._nanmax(kpi.propulsion_efficiency(series, dt_s, steady_only=True, eq26=True)),
             "eq26_peak": kpi._nanmax(kpi.propulsion_efficiency(series, dt_s, eq26=True))}
    rows = []
    for speed_kmh, seed_eff, source in SEED_POINTS:
        at = speed_kmh / KMH_PER_MPS
        row: dict[str, Any] = {"speed_kmh": speed_kmh, "seed": seed_eff, "source": source, **peaks}
        for q, _ in QUANTITIES:
            prefix = "" if q == "wheel" else f"{q}_"
            for name in ("steady", "accelerating", "all"):
                row[f"{prefix}{name}_bin"] = _at(curves[prefix + name], at, bin_mps)
        in_bin = _in_bin(speed, at, bin_mps)
        row["losses"] = {"steady": loss_breakdown(series, p, steady & in_bin),
                         "accelerating": loss_breakdown(series, p, accelerating & in_bin)}
        rows.append(row)
    # The text's shape, on the seed's quantity: the lowest bin (all intervals) at the low speeds (in the
    # lower half of the speeds); "the highest value ... reached at the maximum speed": the best single
    # interval in the top speed bin.
    eq26 = any(math.isfinite(peaks[k]) for k in ("eq26_peak", "eq26_steady_peak"))
    trend_curve = curves["eq26_all"] if eq26 else curves["all"]
    best = kpi.propulsion_efficiency(series, dt_s, eq26=eq26)
    lowest_kmh = highest_kmh = math.nan
    low_holds = high_holds = False
    if trend_curve["efficiency"]:
        centres = trend_curve["speed_mps"]
        k_lo = int(np.argmin(trend_curve["efficiency"]))
        lowest_kmh = KMH_PER_MPS * centres[k_lo]
        low_holds = centres[k_lo] <= 0.5 * max(centres)
    if np.any(np.isfinite(best)):
        v_best = float(speed[int(np.nanargmax(best))])
        highest_kmh = KMH_PER_MPS * v_best
        top = float(np.max(speed[motoring | np.isfinite(best)]))
        high_holds = math.floor(v_best / bin_mps + 0.5) == math.floor(top / bin_mps + 0.5)
    return {"rows": rows, "curves": curves, "trend": SEED_TREND, "trend_lowest_kmh": lowest_kmh,
            "trend_holds": low_holds, "highest_kmh": highest_kmh, "highest_at_top_speed": high_holds,
            "not_readable": NOT_READABLE}


def _pct(x: float) -> str:
    return "n/a" if not math.isfinite(x) else f"{100.0 * x:.1f} %"


def _loss_lines(losses: Mapping[str, Mapping[str, float]]) -> list[str]:
    """Where the DC power goes in the 9 km/h bin, steady and accelerating (mean W and share of DC)."""
    lines = ["| mean over the bin's intervals | steady speed | accelerating |", "|---|---|---|"]

    def cell(case: str, key: str) -> str:
        b = losses[case]
        v, d = b.get(key, math.nan), b.get("dc_power_w", math.nan)
        if not math.isfinite(v):
            return "n/a"
        return f"{v:.0f} W ({100.0 * v / d:.1f} %)" if math.isfinite(d) and d > 0.0 else f"{v:.0f} W"

    lines.append(f"| DC power into the inverter (100 %) | {cell('steady', 'dc_power_w')} | "
                 f"{cell('accelerating', 'dc_power_w')} |")
    for label, key in LOSS_TERMS:
        lines.append(f"| {label} | {cell('steady', key)} | {cell('accelerating', key)} |")
    lines.append(f"| auxiliaries on the bus (not in DC) | {cell('steady', 'aux_w')} | "
                 f"{cell('accelerating', 'aux_w')} |")
    for key, label in (("eq26", "shaft / DC (eq. 26)"), ("wheel", "wheel / DC"),
                       ("shaft_over_pack_with_aux", "shaft / (DC + aux): the pack's power")):
        lines.append(f"| {label} | {_pct(losses['steady'][key])} | {_pct(losses['accelerating'][key])} |")
    return lines + [""]


def report_lines(cmp: Mapping[str, Any]) -> list[str]:
    """The report's "Seed 002 Fig. 14, point by point" section (Markdown lines)."""
    lines = ["## Seed 002 Fig. 14, point by point", "",
             "Eq. 26 (inverted) as the seed's test measured it: motor shaft power (the motor's torque × the "
             "resolver's speed) over the DC power into the inverter (the pack's terminals, no DC/DC), "
             "η_EM·η_inv; KPIs `propulsion_efficiency_eq26_peak` and `_steady_peak`. Wheel / DC also "
             "counts the gearbox (η_t); KPIs `peak_propulsion_efficiency` and "
             "`propulsion_efficiency_steady_peak`.", "",
             "| speed | seed (where read) | ours | steady-speed bin | steady-speed peak | accelerating bin | "
             "all intervals bin | best interval |", "|---|---|---|---|---|---|---|---|"]
    for r in cmp["rows"]:
        for q, what in QUANTITIES:
            prefix = "" if q == "wheel" else f"{q}_"
            peak = r["eq26_peak"] if q == "eq26" else r["transient_peak"]
            lines.append(f"| {r['speed_kmh']:g} km/h | {_pct(r['seed'])} ({r['source']}) | {what} | "
                         f"{_pct(r[prefix + 'steady_bin'])} | {_pct(r[prefix + 'steady_peak'])} | "
                         f"{_pct(r[prefix + 'accelerating_bin'])} | {_pct(r[prefix + 'all_bin'])} | {_pct(peak)} |")
        lines += ["", f"Where the DC power goes at {r['speed_kmh']:g} km/h (the bin's motoring intervals):", ""]
        lines += _loss_lines(r["losses"])
    holds = "holds" if cmp["trend_holds"] else "does not hold"
    top = "holds" if cmp["highest_at_top_speed"] else "does not hold"
    lines += [f"Trend, {cmp['trend']}, on eq. 26: lowest at low speed {holds} here (our lowest bin, all "
              f"intervals, at {cmp['trend_lowest_kmh']:.1f} km/h); the highest at the maximum speed {top} "
              f"here (our best interval at {cmp['highest_kmh']:.1f} km/h). "
              f"Not readable: {cmp['not_readable']}.",
              "The seed's test ran on a 20 m track (§5): at 9 km/h it was ending an acceleration, so its "
              "86.7 % is set against the accelerating bin and the best interval first; a cruise (steady "
              "bin) at 9 km/h on the flat loads the 25 kW drive to ~7 % and its speed-dependent losses "
              "dominate. Mission `seed002_test_track` runs that track.", ""]
    return lines
