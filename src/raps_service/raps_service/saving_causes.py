"""The fuel a service day saves, by cause: anti-idling, regeneration, and the rest (engine charging, mass).

    fuel_saved = anti_idling + regen + other                      (exactly, by construction)

The causes are taken in order, each on the day without the ones after it (a sequential attribution):
- regen: the run's saving less that of the same day with α_Reg = 0 (``connection.regen_coefficient`` 0,
  all else the same, simulated in-process for both engines as the baseline is): what regeneration adds,
  chiefly through the engine charging it displaces. Non-negative since the generator takes only braking.
- anti_idling: on the day without regeneration, over the intervals the vehicle stands (the work sites
  and the cycle's own stops), the baseline's fuel less the RAPS day's, its engine-charging fuel there
  excepted: Σ_standing (b_k − r_k + c_k). A restart's fuel counts against it: it is its cost.
- other: the rest of the day without regeneration: its engine charging (−Σ c_k), the heavier vehicle
  (EES mass), the baseline's alternator feeding the driving loads (which the pack serves in the RAPS).
``fuel_engine_charging_kg`` is Σ c_k of the run itself.

c_k, the fuel of the charging torque, is the Willans line's marginal fuel T_E,Charge·ω_E/(e·H_L) (seed 000
eq. 3-33, 3-36: the fuel is affine in the brake torque while the engine is fuelled, which it is while it
charges: T_E − T_E,Charge = T_acc + T_T > 0 when not braking).
"""
from __future__ import annotations

import dataclasses
from typing import Mapping

import numpy as np

from raps_service.day_sim import simulate
from raps_service.service_signals import GEN_CHARGE

KEYS = ("fuel_saved_anti_idling_kg", "fuel_saved_regen_kg", "fuel_saved_other_kg")


def charging_fuel_kg(series: Mapping[str, np.ndarray], engine_params, dt_s: float) -> np.ndarray:
    """c_k of every interval (samples 1..): the marginal fuel of the engine's charging torque [kg]."""
    mode = series["powertrain.generator_mode"][1:]
    torque = series["powertrain.charge_torque_nm"][1:]
    speed = series["powertrain.engine_speed_radps"][1:]
    per_joule = 1.0 / (engine_params.willans_e * engine_params.lower_heating_value_jpkg)
    return np.where(mode == GEN_CHARGE, torque * speed * per_joule * dt_s, 0.0)


def no_regen_series(cfg, day) -> dict[str, np.ndarray]:
    """The RAPS day with α_Reg = 0, simulated in-process."""
    conn = dataclasses.replace(cfg.params["connection"], regen_coefficient=0.0)
    return simulate(cfg.replace(connection=conn), day=day)


def breakdown(series: Mapping[str, np.ndarray], baseline: Mapping[str, np.ndarray], cfg, day,
              no_regen: Mapping[str, np.ndarray] | None = None) -> dict[str, float]:
    """The KPIs of the module docstring (``no_regen``: the α_Reg = 0 day's series, simulated if None)."""
    dt = cfg.step_s
    n = len(series["time_s"])
    engine = cfg.params["engine"]
    if no_regen is None:
        no_regen = series if cfg.params["connection"].regen_coefficient == 0.0 else no_regen_series(cfg, day)
    base = baseline["powertrain.fuel_rate_kgps"][1:n] * dt
    fuel = series["powertrain.fuel_rate_kgps"][1:] * dt
    fuel_0 = no_regen["powertrain.fuel_rate_kgps"][1:n] * dt
    charge_0 = charging_fuel_kg({k: v[:n] for k, v in no_regen.items()}, engine, dt)
    standing = no_regen["powertrain.gear"][1:n] == 0
    saved = float(np.sum(base) - np.sum(fuel))
    saved_0 = float(np.sum(base) - np.sum(fuel_0))
    anti_idling = float(np.sum((base - fuel_0 + charge_0)[standing]))
    return {"fuel_saved_anti_idling_kg": anti_idling, "fuel_saved_regen_kg": saved - saved_0,
            "fuel_saved_other_kg": saved_0 - anti_idling,
            "fuel_engine_charging_kg": float(np.sum(charging_fuel_kg(series, engine, dt)))}
