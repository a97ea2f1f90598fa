"""Run KPIs and the energy audit, from a run's time series (one code path for engine, graph and bags).

``series`` is a dict of numpy arrays keyed ``"<signal>.<field>"`` plus ``"time_s"`` (docs/DESIGN.md),
samples k = 0..N at t_k = k·dt, sample 0 being the initial outputs.

Semantics
- Energy integrals: E = Σ_{k≥1} P(t_k)·dt (the sample at t_k covers (t_{k-1}, t_k]).
- ``energy_consumed_kwh``: net energy out of the pack terminals, pack.energy_out_j − energy_in_j at the
  end minus at the start.
- ``energy_traction_kwh``: drive DC power drawn while motoring, Σ max(drive_state.dc_power_w, 0)·dt.
- ``energy_aux_kwh``: auxiliary base load + equipment, Σ (aux_power_w + equipment_power_w)·dt.
- ``energy_regen_kwh``: regenerated energy actually accepted by the pack. In the Jacobi lockstep the
  pack sample at t_k served the bus demand of the drive and power-flow samples at t_{k-1}, so the
  pack's charging power at k, max(−pack.power_w[k], 0), is attributed to the drive's returned power
  at k−1, max(−drive_state.dc_power_w[k−1], 0), first, and only the rest to the genset and a charger.
  ``energy_regen_generated_kwh`` is what the drive returned to the bus (Σ_{k≥1} max(−dc, 0)·dt).
- ``energy_chopper_kwh``: Σ chopper.power_w·dt; ``energy_genset_kwh``: Σ genset_power_w·dt;
  ``energy_charger_kwh``: Σ charger_power_w·dt (a charger feeding the bus; a series without it, a bag
  recorded before the field existed, has had no charger);
  ``fuel_kg``: Σ genset_fuel_rate_kgps·dt; ``co2_kg`` = fuel × the genset's CO₂ factor.
- ``peak_propulsion_efficiency``: the largest mechanical-power-at-the-wheel / electrical-power-at-the-
  battery ratio over the samples where the drive is motoring with P_DC ≥ ``MIN_PROPULSION_POWER_W``.
  It is the drive's own ``efficiency`` of the interval its sample accounts ((t_{k-2}, t_{k-1}], the work
  its force did over the distance covered, docs/DESIGN.md), so wheel power and DC power belong to the
  same interval; no DC/DC: the drive's DC power is the battery's. Seed 002 eq. 26 prints
  η = P_electrical / P_mechanical, which exceeds 1 when motoring; the physically meaningful inverse is
  used. ``propulsion_efficiency_steady_peak`` is the same over steady-speed intervals only
  (|Δv|/dt ≤ ``STEADY_ACCEL_MPS2``). NaN when no sample qualifies. Both are wheel / DC: gearbox,
  motor and inverter losses.
- ``propulsion_efficiency_eq26_peak`` and ``propulsion_efficiency_eq26_steady_peak``: the same peaks of
  seed 002 eq. 26 as its test can have measured it (inverted as above): motor shaft power over the
  drive's DC power, ``drive_state.shaft_power_w / dc_power_w`` (motor and inverter losses, no gearbox).
  The seed's test measured the motor's torque and speed ("a resolver mounted on the axis of the
  electric motor", §5), not the wheel's; :mod:`raps_analysis.fig14` gives the reasoning. NaN for a
  series without ``drive_state.shaft_power_w``.
- Energy audit (FASTSim style, sources = sinks + losses): at every step k ≥ 1, with the pairing above,
      pack.power_w[k] + genset[k−1] + charger[k−1] = drive dc[k−1] + aux[k−1] + equipment[k−1]
                                      + chopper.power_w[k] + unabsorbed[k] − pack.unserved_power_w[k]
  where unabsorbed = max(pack.rejected_power_w − chopper.power_w, 0) is surplus neither the pack nor
  the resistor took (friction brakes). ``energy_balance_error_kwh`` is Σ(lhs − rhs)·dt; a
  warning is logged when |error| exceeds ``BALANCE_TOLERANCE`` of the throughput.
"""
from __future__ import annotations

import json
import logging
import math
from typing import Any, Mapping, Sequence

import numpy as np
from raps_core.units import J_PER_KWH

LOG = logging.getLogger("raps.kpi")

# 4 % of the 25 kW rated motor: steady 9 km/h on the flat needs only ~1.7 kW at the wheel (the
# seed's 86.7 % was measured there), so a 10 %-of-rated floor would exclude every steady sample.
MIN_PROPULSION_POWER_W = 1000.0
STEADY_ACCEL_MPS2 = 0.01
BALANCE_TOLERANCE = 1e-3
DIESEL_CO2_KG_PER_KG = 3.16   # carbon mass fraction ~0.862 × 44/12; the genset parameter is preferred

KPI_KEYS = ("sim_time_s", "wall_time_s", "energy_consumed_kwh", "energy_traction_kwh", "energy_aux_kwh",
            "energy_regen_kwh", "energy_chopper_kwh", "energy_genset_kwh", "fuel_kg", "co2_kg",
            "soc_start", "soc_end", "soc_estimated_end", "peak_propulsion_efficiency",
            "energy_balance_error_kwh")


def _kwh(power_w: np.ndarray, dt_s: float) -> float:
    return float(np.sum(power_w) * dt_s / J_PER_KWH)


def charger_power_w(series: Mapping[str, np.ndarray]) -> np.ndarray:
    """``power_flow.charger_power_w`` [W], zeros for a series recorded without the field."""
    charger = series.get("power_flow.charger_power_w")
    return np.zeros(len(series["power_flow.genset_power_w"])) if charger is None else charger


def balance_residual_w(series: Mapping[str, np.ndarray]) -> np.ndarray:
    """Per-step residual lhs − rhs of the bus balance [W] for k = 1..N (see module docstring)."""
    dc = series["drive_state.dc_power_w"]
    aux = series["power_flow.aux_power_w"] + series["power_flow.equipment_power_w"]
    gen = series["power_flow.genset_power_w"]
    charger = charger_power_w(series)
    pack = series["pack.power_w"]
    chopper = series["chopper.power_w"]
    unabsorbed = np.maximum(series["pack.rejected_power_w"] - chopper, 0.0)
    lhs = pack[1:] + gen[:-1] + charger[:-1]
    rhs = dc[:-1] + aux[:-1] + chopper[1:] + unabsorbed[1:] - series["pack.unserved_power_w"][1:]
    return lhs - rhs


def propulsion_samples(series: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per drive sample k = 2..N: the accounted interval's mean speed, efficiency, DC and shaft power,
    motoring flag."""
    speed = series["odometry.speed_mps"]
    shaft = series.get("drive_state.shaft_power_w")
    return {
        "speed_mps": 0.5 * (speed[:-2] + speed[1:-1]),
        "speed_change_mps": speed[1:-1] - speed[:-2],
        "efficiency": series["drive_state.efficiency"][2:],
        "dc_power_w": series["drive_state.dc_power_w"][2:],
        "shaft_power_w": np.full(max(len(speed) - 2, 0), math.nan) if shaft is None else shaft[2:],
        "motoring": series["drive_state.mode"][2:] == 1,
    }


def propulsion_efficiency(series: Mapping[str, np.ndarray], dt_s: float, *,
                          steady_only: bool = False, eq26: bool = False) -> np.ndarray:
    """Wheel / DC efficiency (``eq26``: shaft / DC) for k = 2..N where motoring with P_DC ≥ the floor;
    NaN elsewhere."""
    p = propulsion_samples(series)
    if eq26:
        with np.errstate(divide="ignore", invalid="ignore"):
            # A series whose shaft power stayed at its default 0 while motoring has not measured it.
            eff = np.where(p["shaft_power_w"] > 0.0, p["shaft_power_w"] / p["dc_power_w"], math.nan)
    else:
        eff = p["efficiency"]
    ok = p["motoring"] & (p["dc_power_w"] >= MIN_PROPULSION_POWER_W) & np.isfinite(eff)
    if steady_only:
        ok &= np.abs(p["speed_change_mps"]) <= STEADY_ACCEL_MPS2 * dt_s
    return np.where(ok, eff, math.nan)


def _nanmax(values: np.ndarray) -> float:
    return float(np.nanmax(values)) if np.any(~np.isnan(values)) else math.nan


def compute(series: Mapping[str, np.ndarray], dt_s: float, *,
            co2_kg_per_kg_fuel: float = DIESEL_CO2_KG_PER_KG) -> dict[str, Any]:
    """The KPI dict of a run (keys of ``KPI_KEYS`` but ``wall_time_s``, plus a few diagnostics)."""
    if not dt_s > 0.0:
        raise ValueError(f"dt_s must be > 0, got {dt_s}")
    n = len(series["time_s"])
    if n < 2:
        raise ValueError(f"a run needs at least 2 samples, got {n}")
    dc = series["drive_state.dc_power_w"]
    pack = series["pack.power_w"]
    gen = series["power_flow.genset_power_w"]
    aux = series["power_flow.aux_power_w"][1:] + series["power_flow.equipment_power_w"][1:]
    charge = np.maximum(-pack[1:], 0.0)
    returned_prev = np.maximum(-dc[:-1], 0.0)
    regen_accepted = np.minimum(charge, returned_prev)

    out_j = series["pack.energy_out_j"]
    in_j = series["pack.energy_in_j"]
    consumed = ((out_j[-1] - in_j[-1]) - (out_j[0] - in_j[0])) / J_PER_KWH
    fuel = float(np.sum(series["power_flow.genset_fuel_rate_kgps"][1:]) * dt_s)

    traction_kwh = _kwh(np.maximum(dc[1:], 0.0), dt_s)
    regen_generated_kwh = _kwh(np.maximum(-dc[1:], 0.0), dt_s)
    aux_kwh = _kwh(aux, dt_s)
    genset_kwh = _kwh(gen[1:], dt_s)
    charger_kwh = _kwh(charger_power_w(series)[1:], dt_s)
    chopper_kwh = _kwh(series["chopper.power_w"][1:], dt_s)

    residual = balance_residual_w(series)
    error_kwh = _kwh(residual, dt_s)
    throughput_kwh = traction_kwh + regen_generated_kwh + aux_kwh + genset_kwh + chopper_kwh + charger_kwh
    relative = abs(error_kwh) / throughput_kwh if throughput_kwh > 0.0 else 0.0
    if relative > BALANCE_TOLERANCE:
        LOG.warning("energy balance error %.6f kWh is %.3g %% of the %.3f kWh throughput (tolerance %.3g %%)",
                    error_kwh, 100 * relative, throughput_kwh, 100 * BALANCE_TOLERANCE)

    peak = _nanmax(propulsion_efficiency(series, dt_s))
    steady_peak = _nanmax(propulsion_efficiency(series, dt_s, steady_only=True))
    eq26_peak = _nanmax(propulsion_efficiency(series, dt_s, eq26=True))
    eq26_steady_peak = _nanmax(propulsion_efficiency(series, dt_s, steady_only=True, eq26=True))
    return {
        "sim_time_s": float(series["time_s"][-1] - series["time_s"][0]),
        "energy_consumed_kwh": float(consumed),
        "energy_traction_kwh": traction_kwh,
        "energy_aux_kwh": aux_kwh,
        "energy_regen_kwh": _kwh(regen_accepted, dt_s),
        "energy_regen_generated_kwh": regen_generated_kwh,
        "energy_chopper_kwh": chopper_kwh,
        "energy_genset_kwh": genset_kwh,
        "energy_charger_kwh": charger_kwh,
        "fuel_kg": fuel,
        "co2_kg": fuel * co2_kg_per_kg_fuel,
        "soc_start": float(series["pack.soc"][0]),
        "soc_end": float(series["pack.soc"][-1]),
        "soc_estimated_end": float(series["pack.soc_estimated"][-1]),
        "peak_propulsion_efficiency": peak,
        "propulsion_efficiency_steady_peak": steady_peak,
        "propulsion_efficiency_eq26_peak": eq26_peak,
        "propulsion_efficiency_eq26_steady_peak": eq26_steady_peak,
        "energy_balance_error_kwh": error_kwh,
        "energy_balance_relative_error": relative,
        "energy_throughput_kwh": throughput_kwh,
    }


# The unit of a KPI, read from its name (units are in the names): its suffix, else one of these.
_UNIT_SUFFIXES = (("_l_per_100km", "l/100 km"), ("_kwh", "kWh"), ("_kg", "kg"), ("_usd", "USD"), ("_s", "s"),
                  ("_w", "W"), ("_a", "A"), ("_m", "m"), ("_hours_avoided", "h"))
_DIMENSIONLESS = ("soc_", "efficiency", "relative_error", "per_day")

# The in-process engine's and the graph's summary: (KPI, label, format); the unit is unit_of(KPI).
RUN_SUMMARY = (("sim_time_s", "simulated time", "{:.1f}"), ("wall_time_s", "wall time", "{:.3f}"),
               ("energy_consumed_kwh", "energy consumed (pack, net)", "{:.4f}"),
               ("energy_traction_kwh", "traction (drive DC, motoring)", "{:.4f}"),
               ("energy_aux_kwh", "aux + equipment", "{:.4f}"),
               ("energy_regen_kwh", "regen accepted by the pack", "{:.4f}"),
               ("energy_chopper_kwh", "braking chopper", "{:.4f}"), ("energy_genset_kwh", "genset to bus", "{:.4f}"),
               ("energy_charger_kwh", "charger to bus", "{:.4f}"), ("fuel_kg", "fuel", "{:.4f}"),
               ("co2_kg", "CO2", "{:.4f}"), ("soc_start", "SOC start", "{:.4f}"), ("soc_end", "SOC end", "{:.4f}"),
               ("soc_estimated_end", "SOC estimated end", "{:.4f}"),
               ("peak_propulsion_efficiency", "peak propulsion efficiency, wheel/DC (transient)", "{:.4f}"),
               ("propulsion_efficiency_steady_peak", "peak propulsion efficiency, wheel/DC (steady speed)",
                "{:.4f}"),
               ("propulsion_efficiency_eq26_peak", "peak drive efficiency, shaft/DC (eq. 26, transient)",
                "{:.4f}"),
               ("propulsion_efficiency_eq26_steady_peak", "peak drive efficiency, shaft/DC (eq. 26, steady)",
                "{:.4f}"),
               ("energy_balance_error_kwh", "energy balance error", "{:.3e}"))


def unit_of(key: str) -> str:
    """The unit of the KPI ``key`` from its name: ``kWh`` for ``*_kwh``, ``-`` for a SOC, an efficiency,
    a ratio; ``""`` for a count, a flag or a text."""
    for suffix, unit in _UNIT_SUFFIXES:
        if key.endswith(suffix):
            return unit
    return "-" if any(part in key for part in _DIMENSIONLESS) else ""


def json_ready(value: Any) -> Any:
    """JSON-ready, recursively: numpy scalars and arrays to Python, non-finite floats to None (JSON
    has no NaN); the one conversion for `raps run --json` (both engines) and `raps analyze --json`."""
    if isinstance(value, Mapping):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return [json_ready(v) for v in value.tolist()]
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def print_table(kpis: Mapping[str, Any], rows: Sequence[tuple[str, str, str]], *,
                skip_missing: bool = True) -> None:
    """``rows`` of (key, label, format) as a human table of ``kpis``, each with :func:`unit_of` its key;
    a NaN or None is n/a, a key not in ``kpis`` is left out (``skip_missing``) or n/a."""
    width = max(len(label) for _, label, _ in rows)
    for key, label, fmt in rows:
        if key not in kpis and skip_missing:
            continue
        value = kpis.get(key)
        text = "n/a" if value is None or (isinstance(value, float) and math.isnan(value)) else fmt.format(value)
        print(f"  {label:<{width}}  {text:>12} {unit_of(key)}")


def print_summary(kpis: Mapping[str, Any], as_json: bool) -> None:
    """A human table; with ``as_json`` one JSON object as the last line of stdout (NaN → null)."""
    print_table(kpis, RUN_SUMMARY)
    if as_json:
        print(json.dumps(json_ready(kpis), sort_keys=True))
