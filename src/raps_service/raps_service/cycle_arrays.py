"""What a service day's drive cycle alone decides, for the whole day at once (numpy).

The backward-looking models take their demand from the cycle, which is known before the run: the wheel
demand of every interval (seed 000 eq. 3-1 .. 3-7), the driveline, gear and kickdown (eq. 3-9 .. 3-14), the
engine speed while moving and what depends on it (T_acc, p_L of eq. 3-34, 3-35, the full load), the
generator's envelope at the crank's and at the transmission's speed, and the supervisor's facts (moving,
braking, at a work site, the load). The in-process engine computes these here and leaves its step loop
(raps_service.day_loop) with what depends on the pack and the rules.

Each array is the scalar models' value bit for bit (the same operations in the same order;
test_cycle_arrays compares them interval by interval): the graph's nodes step the scalar models, and both
engines must give the same numbers. The one term not computed here is the generator's iron loss
k_fe·ω^n: numpy's vectorised power differs from the C library's pow in the last bit for some speeds, so
the loop takes it from the scalar model (Generator.speed_loss_w).
"""
from __future__ import annotations

import numpy as np

from raps_core import willans
from raps_service.powertrain import Powertrain
from raps_service.service_day import KIND_WORK_SITE, DaySchedule
from raps_service.vehicle_body import VehicleBody

# Interval k's columns: "moving" .. "regen_speed_radps"; booleans as 0/1.
DRIVELINE_COLUMNS = ("moving", "braking", "gear", "transmission_torque_nm", "transmission_speed_radps",
                     "wheel_power_w", "final_drive_loss_w", "transmission_loss_w", "braking_to_crank",
                     "pto_on_shaft", "idle_running", "engine_speed_radps", "accessory_torque_nm",
                     "loss_pressure_pa", "loss_torque_nm", "full_load_torque_nm", "generator_speed_radps",
                     "generator_max_power_w", "regen_speed_radps", "regen_max_power_w")


def wheel_arrays(body: VehicleBody, day: DaySchedule) -> dict[str, np.ndarray]:
    """WheelDemand's fields for intervals k = 0 .. N (k = N, past the day's end, standing): VehicleBody.demand
    of ServiceDay.interval(k)."""
    v_k = np.asarray(day.speed_mps, dtype=float)
    v0, v1 = v_k[:-1], v_k[1:]
    v = np.append(0.5 * (v0 + v1), 0.0)
    a = np.append((v1 - v0) / day.dt_s, 0.0)
    if np.any(v < 0.0):
        raise ValueError(f"V_Des = {float(np.min(v))!r} m/s: the drive cycle must not reverse")
    r = body.params.effective_tyre_radius_m
    drive = body.total_mass_kg * a                                                  # (3-4)
    drag = body.drag_n_per_mps2 * v * v                                             # (3-5)
    rolling = np.where(v > 0.0, body.rolling_n, 0.0)                                # (3-6)
    total = drive + drag + rolling                                                  # (3-3)
    return {"speed_mps": v, "accel_mps2": a, "wheel_speed_radps": v / r, "wheel_torque_nm": total * r,  # (3-1, 3-2)
            "drive_force_n": drive, "drag_force_n": drag, "rolling_force_n": rolling}


def _backward(torque: np.ndarray, ratio: np.ndarray | float, efficiency: float) -> np.ndarray:
    """driveline.driven_backward over arrays."""
    return np.where(torque >= 0.0, torque / (ratio * efficiency), torque * efficiency / ratio)


def _curve(ws: list[float], ys: list[float], w: np.ndarray) -> np.ndarray:
    """A bisect-and-interpolate curve (WillansEngine.full_load_torque_nm, Generator.max_power_w) over w."""
    xs, vs = np.asarray(ws), np.asarray(ys)
    i = np.searchsorted(xs, w, side="right")
    j = np.clip(i, 1, len(xs) - 1)
    w0, w1, y0, y1 = xs[j - 1], xs[j], vs[j - 1], vs[j]
    inner = y0 + (y1 - y0) * (w - w0) / (w1 - w0)
    return np.where(i == 0, vs[0], np.where(i == len(xs), vs[-1], inner))


def driveline_arrays(pt: Powertrain, wheel: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Powertrain.driveline of every interval of ``wheel`` (DRIVELINE_COLUMNS)."""
    eng, fd, tr = pt.engine, pt.final_drive, pt.transmission
    e = eng.params
    idle, w_max = e.idle_speed_radps, e.max_speed_radps
    v, torque, w_wheel = wheel["speed_mps"], wheel["wheel_torque_nm"], wheel["wheel_speed_radps"]
    moving = ~((v == 0.0) & (wheel["accel_mps2"] == 0.0))
    p_wheel = w_wheel * torque
    full_w, full_t = eng.full_load_curve

    t_dl = _backward(torque, fd.params.ratio, fd.params.efficiency)                # (3-10)
    w_dl = fd.params.ratio * w_wheel                                                # (3-9)
    ratios = np.asarray(tr.params.gear_ratios, dtype=float)
    gear = 1 + np.searchsorted(np.asarray(tr.params.upshift_speeds_mps, dtype=float), v, side="right")

    def backward(g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = ratios[g - 1]
        return _backward(t_dl, n, tr.params.efficiency), n * w_dl                   # (3-13, 3-14)

    t_t, w_t = backward(gear)
    active = moving.copy()
    for _ in range(len(ratios) - 1 if pt.kickdown else 0):
        if not active.any():
            break
        w_e = np.maximum(w_t, idle)
        over = eng.params.accessory_power_w / w_e + t_t > _curve(full_w, full_t, w_e)
        lower = np.maximum(gear - 1, 1)
        t_low, w_low = backward(lower)
        active = active & (gear > 1) & over & ~(w_low > w_max)
        gear = np.where(active, lower, gear)
        t_t, w_t = np.where(active, t_low, t_t), np.where(active, w_low, w_t)
    l_f = t_dl * w_dl - p_wheel
    l_t = t_t * w_t - t_dl * w_dl
    zero = 0.0
    gear, t_t, w_t = np.where(moving, gear, 0), np.where(moving, t_t, zero), np.where(moving, w_t, zero)
    l_f, l_t = np.where(moving, l_f, zero), np.where(moving, l_t, zero)
    braking = moving & (t_t < 0.0)
    coupled = moving & (w_t >= idle)
    to_crank = braking & coupled & (not pt.manual)
    on_shaft = braking & pt.manual & pt.connection.is_pto
    idle_running = braking & ~to_crank
    w_e = np.where(idle_running, idle, np.maximum(w_t, idle))
    p_l = willans.loss_pressure_pa(
        e.gas_exchange_loss_pa, e.friction_k1_pa, e.friction_k2, e.friction_k3_s2pm2, e.friction_k4_m,
        e.boost_pressure_ratio, e.stroke_m, e.bore_m, w_e)  # type: ignore[arg-type]  # the array passes through
    ratio = pt.connection.ratio
    gen_w, gen_p = pt.generator.envelope
    w_g, w_regen = ratio * w_e, ratio * w_t
    columns = {"moving": moving, "braking": braking, "gear": gear, "transmission_torque_nm": t_t,
               "transmission_speed_radps": w_t, "wheel_power_w": p_wheel, "final_drive_loss_w": l_f,
               "transmission_loss_w": l_t, "braking_to_crank": to_crank, "pto_on_shaft": on_shaft,
               "idle_running": idle_running, "engine_speed_radps": w_e,
               "accessory_torque_nm": e.accessory_power_w / w_e, "loss_pressure_pa": p_l,
               "loss_torque_nm": p_l / eng.torque_to_bmep_per_m3, "full_load_torque_nm": _curve(full_w, full_t, w_e),
               "generator_speed_radps": w_g, "generator_max_power_w": _curve(gen_w, gen_p, w_g),
               "regen_speed_radps": w_regen, "regen_max_power_w": _curve(gen_w, gen_p, w_regen)}
    return {name: np.asarray(columns[name], dtype=float) for name in DRIVELINE_COLUMNS}


def supervisor_facts(body: VehicleBody, day: DaySchedule
                     ) -> tuple[list[bool], list[bool], list[bool], list[float], list[float]]:
    """Supervisor.interval_facts of intervals 0 .. N-1 as lists (moving, braking, at a work site, load),
    and V_Des (ServiceDay.interval)."""
    wheel = wheel_arrays(body, day)
    n = day.steps
    v, a = wheel["speed_mps"][:n], wheel["accel_mps2"][:n]
    moving = ~((v == 0.0) & (a == 0.0))
    braking = moving & (wheel["wheel_torque_nm"][:n] < 0.0)
    work_site = np.asarray(day.kind)[:n] == KIND_WORK_SITE
    return (moving.tolist(), braking.tolist(), work_site.tolist(),
            np.asarray(day.aux_power_w, dtype=float)[:n].tolist(), v.tolist())
