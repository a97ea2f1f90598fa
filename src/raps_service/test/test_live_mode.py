"""Live mode of the service vehicles without ROS: the commanded speed profile (route_drive), the live
vehicle that drives it (eq. 3-1 .. 3-7 of seed 000), the supervisor's rules on the commanded interval,
and the powertrain's energy balance on a live drive (tests/test_live_service.py runs the graph)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from raps_core import signals
from raps_core.parameters import from_mapping
from raps_service import components, node_parameters
from raps_service.service_config import load_config
from raps_service.live_supervisor import LiveSupervisor
from raps_service.live_vehicle import LiveVehicle
from raps_service.powertrain import balance_residual_w
from raps_service.route_drive import LiveDriveParams, next_speed_mps, profile_mps, stopping_distance_m
from raps_service.service_signals import PowertrainState

DT = 1.0
P = LiveDriveParams()
TaskCommand = signals.TaskCommand


def drive_to(target_m: float, speed_mps: float = 10.0) -> TaskCommand:
    return TaskCommand(mode=TaskCommand.MODE_DRIVE, task_id="t", target_chainage_m=target_m,
                       direction=1, speed_mps=speed_mps)


@pytest.mark.parametrize("distance_m", [0.2, 3.0, 40.0, 100.0, 777.7])
@pytest.mark.parametrize("cruise_mps", [2.5, 10.0, 30.0])
def test_a_profile_stops_exactly_at_its_target_within_the_limits(distance_m, cruise_mps):
    v = np.array(profile_mps(distance_m, cruise_mps, P, DT))
    covered = float(np.sum(0.5 * (v[1:] + v[:-1])) * DT)      # the body's interval convention
    assert covered == pytest.approx(distance_m, abs=1e-6)
    assert v[0] == 0.0 and v[-1] == 0.0 and v.max() <= min(cruise_mps, P.max_speed_mps) + 1e-9
    dv = np.diff(v) / DT
    assert dv.max() <= P.accel_mps2 + 1e-9 and dv.min() >= -P.decel_mps2 - 1e-9


def test_a_long_drive_takes_the_continuous_trapezoid_s_time_to_within_two_steps():
    distance, v = 2000.0, 20.0
    steps = len(profile_mps(distance, v, P, DT)) - 1
    continuous = distance / v + v / (2 * P.accel_mps2) + v / (2 * P.decel_mps2)
    assert abs(steps * DT - continuous) <= 2 * DT


@pytest.mark.parametrize("speed_mps", [0.3, 1.475, 2.0, 7.0, 25.0])
def test_the_shortest_stop_is_the_ramp_at_the_service_deceleration(speed_mps):
    ramp = [speed_mps]
    while ramp[-1] > P.decel_mps2 * DT + 1e-12:
        ramp.append(ramp[-1] - P.decel_mps2 * DT)
    ramp.append(0.0)
    brute = sum(0.5 * (a + b) * DT for a, b in zip(ramp, ramp[1:]))
    assert stopping_distance_m(speed_mps, P.decel_mps2, DT) == pytest.approx(brute, rel=1e-12)


def test_bad_input_names_the_parameter():
    with pytest.raises(ValueError, match=r"live_drive.accel_mps2 = 0"):
        LiveDriveParams(accel_mps2=0.0)
    with pytest.raises(ValueError, match="remaining_m"):
        next_speed_mps(1.0, -1.0, 5.0, P, DT)


@pytest.fixture(scope="module", params=["service_van", "service_truck_pto"])
def sections(request):
    cfg = load_config(request.param)
    raw = node_parameters.sections(cfg)

    def built(wanted):
        return {k: (from_mapping(c, raw[k], prefix=k + ".") if k in raw else c()) for k, c in wanted.items()}
    return built(components.LIVE_VEHICLE_SECTIONS), built(components.LIVE_SUPERVISOR_SECTIONS), \
        built(components.POWERTRAIN_SECTIONS)


def run_vehicle(vehicle: LiveVehicle, commands, steps: int):
    """(wheel/demand, wheel/next, odometry) at t_0 .. t_steps under commands(k)."""
    state = vehicle.initial_state()
    out = [vehicle.initial_output(state)]
    for k in range(1, steps + 1):
        state, result = vehicle.step(state, task=commands(k), dt_s=DT)
        out.append(result)
    return out


def test_the_live_vehicle_drives_its_profile_and_commits_each_interval_one_step_ahead(sections):
    vehicle = components.live_vehicle(sections[0], DT)
    out = run_vehicle(vehicle, lambda k: drive_to(100.0), 30)
    for (now, after, _), (later, _, _) in zip(out, out[1:]):
        assert later == after                                    # wheel/next at t_k is wheel/demand at t_k+1
    for now, _, odom in out:
        assert now == vehicle.body.demand(now.speed_mps, now.accel_mps2)    # eq. 3-1 .. 3-7
    positions = [o.position_m for *_, o in out]
    assert positions[-1] == pytest.approx(100.0, abs=1e-6) and positions == sorted(positions)
    # The odometry is the integral of the wheel demand: x_k+1 = x_k + V_Des(k)·dt.
    for (now, _, odom), (_, _, odom_next) in zip(out, out[1:]):
        assert odom_next.position_m == pytest.approx(odom.position_m + now.speed_mps * DT, abs=1e-9)


def test_it_turns_round_for_a_target_behind_it_and_holds_when_told(sections):
    vehicle = components.live_vehicle(sections[0], DT)
    # Out to 100 m; at step 8 (moving) the target becomes 20 m: it brakes, turns round and drives back.
    out = run_vehicle(vehicle, lambda k: drive_to(100.0) if k < 8 else drive_to(20.0), 60)
    speeds = [o.speed_mps for *_, o in out]
    assert min(speeds) < -1.0 and out[-1][2].position_m == pytest.approx(20.0, abs=1e-6)
    assert all(now.speed_mps >= 0.0 for now, *_ in out)            # the wheels see the road speed
    assert min(np.diff([now.speed_mps for now, *_ in out[8:20]])) >= -P.decel_mps2 * DT - 1e-9
    # HOLD at step 8: a stop at the service deceleration, then it stands.
    held = run_vehicle(vehicle, lambda k: drive_to(500.0) if k < 8 else TaskCommand(mode=TaskCommand.MODE_HOLD), 30)
    v = [o.speed_mps for *_, o in held]
    assert v[-1] == 0.0 and max(v) > 5.0 and min(np.diff(v)) >= -P.decel_mps2 * DT - 1e-9


def pack(soc: float, charge_limit_w: float = 2000.0) -> signals.PackState:
    return signals.PackState(soc=soc, soc_estimated=soc, charge_power_limit_w=charge_limit_w)


def test_the_supervisor_works_charges_parks_and_regenerates_by_seed_000_s_rules(sections):
    sup = components.live_supervisor(sections[1])
    day = sections[1]["day"]
    vehicle = components.live_vehicle(sections[0], DT)
    stand = vehicle.body.demand(0.0, 0.0)
    state = sup.initial_state()
    work = TaskCommand(mode=TaskCommand.MODE_WORK, task_id="w", equipment_power_w=700.0)
    state, (cmd, flow, phase) = sup.step(state, pack=pack(0.8), powertrain_state=PowertrainState(),
                                         next_demand=stand, task=work, dt_s=DT)
    assert (flow.aux_power_w, flow.equipment_power_w) == (day.work_site_aux_power_w, 700.0)
    assert not cmd.engine_on and cmd.stationary and phase.name == "work" and not phase.finished
    plug = TaskCommand(mode=TaskCommand.MODE_CHARGE, task_id="c", charger_id="depot", charge_power_w=20e3)
    state, (cmd, flow, _) = sup.step(state, pack=pack(0.8, 2000.0), powertrain_state=PowertrainState(),
                                     next_demand=stand, task=plug, dt_s=DT)
    assert flow.charger_power_w == pytest.approx(2000.0 + day.driving_aux_power_w) and not cmd.engine_on
    # Parked below the low-level threshold: rule 2 starts the engine to charge, at its stationary speed.
    state, (cmd, flow, _) = sup.step(state, pack=pack(sup.soc_low - 0.01), powertrain_state=PowertrainState(),
                                     next_demand=stand, task=TaskCommand(), dt_s=DT)
    assert cmd.engine_on and cmd.charge_enabled and cmd.charge_latched and flow.charger_power_w == 0.0
    # Braking from 20 m/s: regeneration (above 16 km/h, pack not full); the engine runs while moving.
    braking = vehicle.body.demand(20.0, -1.4)
    state, (cmd, flow, _) = sup.step(LiveSupervisor.initial_state(sup), pack=pack(0.8),
                                     powertrain_state=PowertrainState(), next_demand=braking,
                                     task=drive_to(500.0), dt_s=DT)
    assert cmd.regen_enabled and cmd.pto_active and cmd.engine_on and flow.aux_power_w == day.driving_aux_power_w


def test_the_powertrain_balances_every_interval_of_a_live_drive_within_its_full_load(sections):
    vehicle = components.live_vehicle(sections[0], DT)
    sup = components.live_supervisor(sections[1])
    powertrain = components.powertrain(sections[2])
    out = run_vehicle(vehicle, lambda k: drive_to(1500.0, 25.0), 120)
    engine_on, sup_state, soc = powertrain.initial_state(), sup.initial_state(), 0.6
    prev_state = PowertrainState()
    regen = 0.0
    for (now, after, _), (later, *_) in zip(out, out[1:]):
        # The command for interval k+1 from wheel/next at t_k, accounted with wheel/demand at t_k+1.
        sup_state, (cmd, _, _) = sup.step(sup_state, pack=pack(soc), powertrain_state=prev_state,
                                          next_demand=after, task=drive_to(1500.0, 25.0), dt_s=DT)
        engine_on, (prev_state, _) = powertrain.step(engine_on, wheel_demand=later, raps_command=cmd, dt_s=DT)
        assert abs(balance_residual_w(prev_state)) <= 1e-6 * max(prev_state.fuel_power_w, 1.0)
        assert not prev_state.full_load_exceeded
        regen += prev_state.dc_power_w * DT if prev_state.braking else 0.0
    assert regen > 0.0 and math.isclose(out[-1][2].position_m, 1500.0, abs_tol=1e-6)
