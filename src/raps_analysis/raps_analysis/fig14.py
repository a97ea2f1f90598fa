"""Seed 002 Fig. 14 (propulsion efficiency against speed on the prototype) against a run, point by point.

What the seed gives. Fig. 14 is an image, captioned "Profile of speed, torque, and power acquired during
experimental tests"; no value of its curve is printed beside it. Its text (§4, eq. 26) gives one point
and a trend: "the highest value was 86.7 %, and it was reached at the maximum speed of 9 Km/h, while
the lowest efficiencies were at the low speed values", and the conclusions repeat "86.7 % when the
vehicle reached its maximum design speed". So: one value read from the text (:data:`SEED_POINTS`),
the trend stated in it (:data:`SEED_TREND`), and no other point readable (the figure's axes and
curve are not in the seed as we have it, a text extraction). "Reached at the maximum speed" may be
cruise at 9 km/h or the end of the acceleration into it, so both of our figures are set against it:

- steady-speed: wheel / DC power over intervals whose speed changes by at most
  ``kpi.STEADY_ACCEL_MPS2``, energy-weighted in the speed bin of the seed's point, and its peak
  (``propulsion_efficiency_steady_peak``);
- transient: the best single interval, accelerating ones included (``peak_propulsion_efficiency``, the
  headline of earlier READMEs), and the bin over all motoring intervals (steady and transient).

Eq. 26 prints η = P_electrical / P_mechanical, above 1 when motoring; the 86.7 % is its inverse, used here.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from raps_analysis import kpi

KMH_PER_MPS = 3.6
SPEED_BIN_MPS = 0.25       # efficiency-vs-speed bins: 0.9 km/h, ten bins up to 9 km/h
# (speed [km/h], efficiency [-], where it is read): every value of Fig. 14 the seed lets us read.
SEED_POINTS = ((9.0, 0.867, "text, §4 after eq. 26 and the conclusions: the highest value, at 9 km/h"),)
SEED_TREND = "lowest efficiencies at the low speed values (text, §4 after eq. 26)"
NOT_READABLE = ("Fig. 14's curve itself: an image without printed values; no other point can be read "
                "from the seed's text")


def efficiency_vs_speed(speed_mps: np.ndarray, wheel_power_w: np.ndarray, dc_power_w: np.ndarray,
                        motoring: np.ndarray, bin_mps: float = SPEED_BIN_MPS) -> dict[str, list[float]]:
    """Propulsion efficiency (wheel power / DC power, motoring) per speed bin, energy-weighted.

    Seed 002 eq. 26 prints η = P_electrical / P_mechanical, which exceeds 1 when motoring; the
    efficiency it reports (86.7 %) is the inverse, mechanical over electrical, used here.
    """
    use = motoring & (dc_power_w > 0.0) & (wheel_power_w > 0.0) & np.isfinite(speed_mps)
    top = float(np.nanmax(speed_mps[use], initial=0.0))
    # One edge beyond the fastest sample, so a speed on an edge (cruise at exactly 2.5 m/s) is binned.
    edges = bin_mps * np.arange(0, np.floor(top / bin_mps) + 2)
    centres, eff, samples = [], [], []
    index = np.digitize(speed_mps[use], edges) - 1
    wheel, dc = wheel_power_w[use], dc_power_w[use]
    for b in range(edges.size - 1):
        sel = index == b
        if np.any(sel):
            centres.append(float(0.5 * (edges[b] + edges[b + 1])))
            eff.append(float(wheel[sel].sum() / dc[sel].sum()))
            samples.append(int(sel.sum()))
    return {"speed_mps": centres, "efficiency": eff, "samples": samples}


def _curve(speed_mps: np.ndarray, eff: np.ndarray, dc_w: np.ndarray, use: np.ndarray,
           bin_mps: float) -> dict[str, list[float]]:
    """Energy-weighted efficiency per speed bin over the samples ``use``."""
    return efficiency_vs_speed(np.where(use, speed_mps, np.nan), eff * dc_w, dc_w, use, bin_mps)


def _at(curve: Mapping[str, list[float]], speed_mps: float, bin_mps: float) -> float:
    """The curve's value in the bin holding ``speed_mps`` (a point on an edge: the bin below it)."""
    for centre, value in zip(curve["speed_mps"], curve["efficiency"]):
        if centre - 0.5 * bin_mps < speed_mps <= centre + 0.5 * bin_mps + 1e-9:
            return float(value)
    return math.nan


def compare(series: Mapping[str, np.ndarray], bin_mps: float = SPEED_BIN_MPS) -> dict[str, Any]:
    """Our curves (steady-speed, all intervals), their values at each seed point and the trend check."""
    t = np.asarray(series["time_s"], dtype=float)
    dt_s = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    p = kpi.propulsion_samples(series)
    speed = np.asarray(p["speed_mps"], dtype=float)
    eff = np.nan_to_num(np.asarray(p["efficiency"], dtype=float), nan=0.0)
    dc = np.asarray(p["dc_power_w"], dtype=float)
    motoring = np.asarray(p["motoring"], dtype=bool) & (dc > 0.0) & (eff > 0.0)
    steady = motoring & (np.abs(np.asarray(p["speed_change_mps"], dtype=float)) <= kpi.STEADY_ACCEL_MPS2 * dt_s)
    curves = {"steady": _curve(speed, eff, dc, steady, bin_mps), "all": _curve(speed, eff, dc, motoring, bin_mps)}
    steady_peak = kpi._nanmax(kpi.propulsion_efficiency(series, dt_s, steady_only=True))
    transient_peak = kpi._nanmax(kpi.propulsion_efficiency(series, dt_s))
    rows = []
    for speed_kmh, seed_eff, source in SEED_POINTS:
        at = speed_kmh / KMH_PER_MPS
        rows.append({"speed_kmh": speed_kmh, "seed": seed_eff, "source": source,
                     "steady_bin": _at(curves["steady"], at, bin_mps), "all_bin": _at(curves["all"], at, bin_mps),
                     "steady_peak": steady_peak, "transient_peak": transient_peak})
    # The text's shape: the lowest bins at the low speeds (the lowest in the lower half of the speeds),
    # the highest at the maximum speed (the highest bin the top one).
    all_curve = curves["all"]
    lowest_kmh = highest_kmh = math.nan
    low_holds = high_holds = False
    if all_curve["efficiency"]:
        centres = all_curve["speed_mps"]
        k_lo, k_hi = int(np.argmin(all_curve["efficiency"])), int(np.argmax(all_curve["efficiency"]))
        lowest_kmh, highest_kmh = KMH_PER_MPS * centres[k_lo], KMH_PER_MPS * centres[k_hi]
        low_holds = centres[k_lo] <= 0.5 * max(centres)
        high_holds = k_hi == len(centres) - 1
    return {"rows": rows, "curves": curves, "trend": SEED_TREND, "trend_lowest_kmh": lowest_kmh,
            "trend_holds": low_holds, "highest_kmh": highest_kmh, "highest_at_top_speed": high_holds,
            "not_readable": NOT_READABLE}


def report_lines(cmp: Mapping[str, Any]) -> list[str]:
    """The report's "Seed 002 Fig. 14, point by point" section (Markdown lines)."""
    def pct(x: float) -> str:
        return "n/a" if not math.isfinite(x) else f"{100.0 * x:.1f} %"

    lines = ["## Seed 002 Fig. 14, point by point", "",
             "| speed | seed (where read) | ours, steady-speed bin | ours, steady-speed peak | "
             "ours, all intervals bin | ours, transient peak (best interval) |", "|---|---|---|---|---|---|"]
    for r in cmp["rows"]:
        lines.append(f"| {r['speed_kmh']:g} km/h | {pct(r['seed'])} ({r['source']}) | {pct(r['steady_bin'])} | "
                     f"{pct(r['steady_peak'])} | {pct(r['all_bin'])} | {pct(r['transient_peak'])} |")
    holds = "holds" if cmp["trend_holds"] else "does not hold"
    top = "holds" if cmp["highest_at_top_speed"] else "does not hold"
    lines += ["", f"Trend, {cmp['trend']}: {holds} here (our lowest bin at {cmp['trend_lowest_kmh']:.1f} km/h). "
                  f"The highest at the maximum speed: {top} here (our highest bin, all intervals, at "
                  f"{cmp['highest_kmh']:.1f} km/h). Not readable: {cmp['not_readable']}.",
              "The seed's 86.7 % is set against the steady-speed figure (cruise at 9 km/h); the transient "
              "peak is a single accelerating interval and not the same quantity.", ""]
    return lines
