"""Physical invariants of whole in-process runs over random short missions (hypothesis).

Each property is checked against quantities the components compute independently (pack terminal
power from its own current and voltage, chopper power from its duty, drive DC power from its loss
maps, vehicle speed and position from its integration), so a wiring, pairing or sign error breaks
it; none of them holds by construction of the series.
"""
import functools
import math
from dataclasses import dataclass

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import Phase as Phase_
from hypothesis import strategies as st

from raps_controller.mission import KIND_EQUIPMENT, KIND_TRACTION, Mission, Phase
from raps_bringup.run import inprocess_engine
from raps_bringup.run.run_config import load_config
from raps_analysis import kpi

# Few examples, no shrinking: each example is a whole run and CPU is scarce. The cases are cached, so
# the four properties share the same runs.
SETTINGS = settings(max_examples=5, deadline=None, derandomize=True, database=None,
                    phases=(Phase_.explicit, Phase_.generate),
                    suppress_health_check=[HealthCheck.too_slow])


@dataclass(frozen=True)
class Case:
    speed_mps: float
    distance_m: float
    gradient_permille: float
    dt_s: float
    initial_soc: float
    lift_s: float


cases = st.builds(Case, speed_mps=st.floats(0.5, 2.5), distance_m=st.floats(5.0, 40.0),
                  gradient_permille=st.sampled_from([0.0, 10.0, -10.0, 35.0, -35.0])
                  | st.floats(-40.0, 40.0, allow_subnormal=False),
                  dt_s=st.sampled_from([0.1, 0.2, 0.25]), initial_soc=st.floats(0.21, 0.999),
                  lift_s=st.floats(1.0, 10.0))


# The corners the random draw may miss: steep descent on a full pack (the chopper takes the surplus),
# steep climb from just above the DOD limit (traction withheld, genset on).
CORNERS = (Case(2.5, 150.0, -35.0, 0.1, 0.9995, 2.0), Case(2.5, 30.0, 35.0, 0.1, 0.2005, 2.0))


def corners(test):
    for case in CORNERS:
        test = example(case)(test)
    return test


@functools.lru_cache(maxsize=32)
def simulate(case):
    """(series, kpis, config, dt) of a run out, lift, half-way back; cached: each property reuses it."""
    phases = (Phase(KIND_TRACTION, "run", speed_mps=case.speed_mps, distance_m=case.distance_m),
              Phase(KIND_EQUIPMENT, "lift", duration_s=case.lift_s),
              Phase(KIND_TRACTION, "on", speed_mps=case.speed_mps, distance_m=case.distance_m / 2))
    config = load_config(overrides={"battery": {"initial_soc": case.initial_soc}})
    series, kpis = inprocess_engine.run(Mission("prop", phases, case.gradient_permille), step_s=case.dt_s,
                                        config=config)
    return series, kpis, config, case.dt_s


@corners
@SETTINGS
@given(cases)
def test_energy_balance_closes_at_every_step(case):
    s, k, _, _ = simulate(case)
    residual = kpi.balance_residual_w(s)
    scale = (np.abs(s["pack.power_w"][1:]) + np.abs(s["drive_state.dc_power_w"][:-1])
             + s["power_flow.aux_power_w"][:-1] + s["power_flow.equipment_power_w"][:-1]
             + s["power_flow.genset_power_w"][:-1] + s["power_flow.charger_power_w"][:-1]
             + s["chopper.power_w"][1:])
    assert np.all(np.abs(residual) <= 1e-6 * scale + 1e-6)
    assert abs(k["energy_balance_error_kwh"]) < 1e-3 * k["energy_throughput_kwh"]
    # the pack's own energy counters agree with its terminal power
    consumed = np.sum(s["pack.power_w"][1:]) * _dt(s) / kpi.J_PER_KWH
    assert math.isclose(k["energy_consumed_kwh"], consumed, rel_tol=1e-9, abs_tol=1e-12)


@corners
@SETTINGS
@given(cases)
def test_efficiencies_are_at_most_one_and_losses_non_negative(case):
    s, k, _, dt = simulate(case)
    eta = s["drive_state.efficiency"]
    assert np.all(eta[~np.isnan(eta)] <= 1.0 + 1e-12) and np.all(eta[~np.isnan(eta)] >= 0.0)
    for loss in ("motor_loss_w", "inverter_loss_w", "gearbox_loss_w"):
        assert np.all(s[f"drive_state.{loss}"] >= -1e-9), loss
    genset = s["power_flow.genset_efficiency"]
    assert np.all(genset[~np.isnan(genset)] <= 1.0)
    prop = kpi.propulsion_efficiency(s, dt)
    assert np.all(prop[~np.isnan(prop)] <= 1.0 + 1e-9)
    assert math.isnan(k["peak_propulsion_efficiency"]) or k["peak_propulsion_efficiency"] <= 1.0


@corners
@SETTINGS
@given(cases)
def test_soc_stays_in_its_window(case):
    s, _, config, _ = simulate(case)
    bms = config.params["bms"]
    soc = s["pack.soc"]
    start = soc[0]
    assert np.all(soc >= min(bms.soc_min, start) - 1e-9) and np.all(soc <= bms.soc_max + 1e-9)


@corners
@SETTINGS
@given(cases.filter(lambda c: c.dt_s <= 0.1))
def test_regenerated_energy_never_exceeds_the_mechanical_energy_released(case):
    check_regen_bound(*simulate(case))


# Once failed (strict xfail, at 0.5 s): the drive priced its power at the speed of t_{k-1} while its force
# acted over (t_k, t_{k+1}]. The drive now books the work its force did over the interval the vehicle
# applied it (traction_drive.py, energy account), so the bound holds at any step; checked at the largest
# step the engine accepts (raps_core.parameters.STEP_S_RANGE).
def test_regen_bound_at_the_largest_step():
    check_regen_bound(*simulate(Case(speed_mps=1.0, distance_m=5.0, gradient_permille=0.0, dt_s=0.25,
                                     initial_soc=0.5, lift_s=1.0)))


def check_regen_bound(s, k, config, dt):
    vehicle = config.params["vehicle"]
    v = s["odometry.speed_mps"]
    theta = np.arctan(s["odometry.gradient_permille"] * 1e-3)
    height = s["odometry.position_m"] * np.sin(theta)
    mechanical = 0.5 * vehicle.equivalent_mass_kg * v ** 2 + vehicle.mass_kg * vehicle.gravity_mps2 * height
    released_j = np.sum(np.maximum(-np.diff(mechanical), 0.0))
    returned_j = np.sum(np.maximum(-s["drive_state.dc_power_w"][1:], 0.0)) * dt
    assert returned_j <= released_j + 1e-6
    assert k["energy_regen_kwh"] * kpi.J_PER_KWH <= returned_j + 1e-6


def _dt(series):
    return float(series["time_s"][1] - series["time_s"][0])
