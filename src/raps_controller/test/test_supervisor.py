"""Energy supervisor: speed-loop tuning, reference, anti-windup, the seed 000 rules, phase sequencing."""
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from raps_controller.loads import LoadParams, Loads
from raps_controller.mission import KIND_EQUIPMENT, KIND_TRACTION, Mission, Phase, traction_profile_s
from raps_controller.supervisor import ABORTED, EnergySupervisor, SupervisorParams, SupervisorState
from raps_core import signals
from raps_plant.braking_chopper import BrakingChopper, ChopperParams
from raps_plant.diesel_generator import DieselGenerator, GensetParams
from raps_plant.traction_drive import DriveParams
from raps_plant.vehicle_dynamics import VehicleParams

DT = 0.1
RUN = Phase(KIND_TRACTION, "run", speed_mps=2.5, distance_m=132.2)
LIFT = Phase(KIND_EQUIPMENT, "lift", duration_s=4.0)
LOADS = LoadParams(aux_power_w=1000.0, equipment_movement_power_w=5000.0)


def make(params=SupervisorParams(), phases=(RUN, LIFT), gradient=0.0):
    return EnergySupervisor(params, mission=Mission("t", tuple(phases), gradient), loads=Loads(LOADS),
                            vehicle=VehicleParams(), drive=DriveParams(),
                            genset=DieselGenerator(GensetParams()), chopper=BrakingChopper(ChopperParams()))


def pack(soc=0.9, charge_limit=50e3, voltage=700.0):
    return signals.PackState(voltage_v=voltage, soc=soc, soc_estimated=soc, charge_power_limit_w=charge_limit,
                             discharge_power_limit_w=80e3)


def braking_state(sup, reference_mps=2.35):
    """State in the braking ramp whose reference at the odometry's stamp is ``reference_mps``."""
    t_stop = traction_profile_s(RUN, sup.params.accel_mps2, sup.params.decel_mps2)[2]
    return SupervisorState(phase_index=0, elapsed_s=t_stop - reference_mps / sup.params.decel_mps2)


def test_gains_place_the_closed_loop_poles():
    sup = make()
    v, d = VehicleParams(), DriveParams()
    b = d.gear_ratio * d.gearbox_efficiency / (d.wheel_radius_m * v.equivalent_mass_kg)  # dv/dt per Nm
    poles = np.roots([1.0, b * sup.kp_nm_per_mps, b * sup.ki_nm_per_m])
    np.testing.assert_allclose(poles, [-0.3, -0.3], rtol=1e-6, atol=1e-6)


def test_feedforward_alone_tracks_the_acceleration_and_holds_the_grade():
    # On the reference (zero error, empty integrator) the request is the feed-forward alone.
    sup = make(gradient=35.0)
    _, (cmd, _, _) = sup.step(SupervisorState(0, 1.0), odometry=signals.Odometry(speed_mps=0.27 * 1.0,
                                                                               gradient_permille=35.0),
                              pack=pack(), dt_s=DT)
    v, d = VehicleParams(), DriveParams()
    theta = math.atan(0.035)
    force = v.mass_kg * 0.27 + v.mass_kg * v.gravity_mps2 * (v.rolling_resistance_coeff * math.cos(theta)
                                                            + math.sin(theta))
    expected = force * d.wheel_radius_m / (d.gear_ratio * d.gearbox_efficiency)
    assert cmd.torque_request_nm == pytest.approx(expected, rel=1e-6)


def test_anti_windup_freezes_the_integrator_at_the_torque_limit():
    sup = make()
    state = SupervisorState(0, 20.0)
    odometry = signals.Odometry(speed_mps=-5.0)  # absurd error: the request saturates at T_max
    for _ in range(50):
        state, (cmd, _, _) = sup.step(state, odometry=odometry, pack=pack(), dt_s=DT)
    assert cmd.torque_request_nm == pytest.approx(DriveParams().motor_max_torque_nm)
    assert state.integral_nm == 0.0


def test_regen_when_braking_with_chopper_capacity_added():
    sup = make()
    _, (cmd, flow, _) = sup.step(braking_state(sup), odometry=signals.Odometry(speed_mps=2.4), pack=pack(),
                                 dt_s=DT)
    assert cmd.torque_request_nm < 0.0 and flow.regen_enabled
    chopper = min(700.0 ** 2 / 8.83, 700.0 * 100.0)
    assert cmd.regen_power_limit_w == pytest.approx(50e3 + chopper)
    assert not flow.genset_on


@pytest.mark.parametrize("speed, soc, chopper, expected", [
    (2.4, 0.9, False, 50e3),        # without the chopper only the pack's charge limit
    (0.2, 0.9, True, 0.0),          # below 1 km/h: friction brakes
    (2.4, 1.0, True, 0.0),          # pack full
])
def test_regen_limits(speed, soc, chopper, expected):
    sup = make(SupervisorParams(chopper_enabled=chopper))
    _, (cmd, flow, _) = sup.step(braking_state(sup, speed - 0.05), odometry=signals.Odometry(speed_mps=speed),
                                 pack=pack(soc=soc), dt_s=DT)
    assert cmd.torque_request_nm < 0.0
    assert cmd.regen_power_limit_w == pytest.approx(expected)
    assert flow.regen_enabled == (expected > 0.0)


# Seed 000's two thresholds apart (the APLA100-E closes the opportunistic band: soc_high = soc_low).
SEED000 = SupervisorParams(soc_high=0.5, soc_low=0.3, genset_stop_soc=0.55)


def standing(sup):
    """A state in the standing phase (LIFT) of ``make``'s mission."""
    return SupervisorState(1, 0.0, chopper=sup.initial_state().chopper)


@pytest.mark.parametrize("soc, min_eff, on", [
    (0.9, 0.30, False),      # above the high threshold
    (0.45, 0.30, True),      # below high, engine efficiency at its operating point 0.368 >= 30 %
    (0.45, 0.40, False),     # below high, engine not efficient enough
    (0.25, 0.40, True),      # below low: always
])
def test_genset_start_rules(soc, min_eff, on):
    sup = make(dataclasses.replace(SEED000, genset_min_efficiency=min_eff))
    _, (_, flow, _) = sup.step(standing(sup), odometry=signals.Odometry(), pack=pack(soc=soc), dt_s=DT)
    assert flow.genset_on == on
    if on:
        point = DieselGenerator(GensetParams()).operating_point(GensetParams().rated_power_w)
        assert flow.genset_power_w == pytest.approx(point.bus_power_w)
        assert flow.genset_fuel_rate_kgps == pytest.approx(point.fuel_rate_kgps)
        assert flow.genset_efficiency == pytest.approx(point.engine_efficiency)
    else:
        assert flow.genset_power_w == 0.0 and flow.genset_fuel_rate_kgps == 0.0
        assert math.isnan(flow.genset_efficiency)


def test_efficiency_criterion_is_taken_at_the_power_the_genset_would_run_at():
    # The pack takes only 500 W: the genset would run at 500 W + the 6 kW of loads, where its engine
    # efficiency is 33.5 % (Willans line, eq. 3-32); at full power it would be 36.8 %. A 35 % criterion
    # must refuse the first and accept the second.
    genset = DieselGenerator(GensetParams())
    op_w = 500.0 + 1000.0 + 5000.0
    assert genset.efficiency_at(op_w) < 0.35 < genset.efficiency_at(GensetParams().rated_power_w)
    sup = make(dataclasses.replace(SEED000, genset_min_efficiency=0.35))
    _, (_, flow, _) = sup.step(standing(sup), odometry=signals.Odometry(),
                               pack=pack(soc=0.45, charge_limit=500.0), dt_s=DT)
    assert not flow.genset_on
    _, (_, flow, _) = sup.step(standing(sup), odometry=signals.Odometry(), pack=pack(soc=0.45), dt_s=DT)
    assert flow.genset_on and flow.genset_efficiency >= 0.35


def test_genset_never_starts_while_braking_even_at_low_soc():
    sup = make()
    _, (cmd, flow, _) = sup.step(braking_state(sup), odometry=signals.Odometry(speed_mps=2.4),
                                 pack=pack(soc=0.1), dt_s=DT)
    assert cmd.torque_request_nm < 0.0 and not flow.genset_on


def test_a_running_genset_idles_while_braking():
    # Seed 000 rule 3: no charging from the engine while braking; it keeps running (minimum on time).
    sup = make()
    state = dataclasses.replace(braking_state(sup), genset_on=True, genset_switch_s=10.0, genset_latched=True)
    _, (cmd, flow, _) = sup.step(state, odometry=signals.Odometry(speed_mps=2.4), pack=pack(soc=0.25), dt_s=DT)
    idle = DieselGenerator(GensetParams()).operating_point(0.0)
    assert cmd.torque_request_nm < 0.0 and flow.genset_on and flow.genset_power_w == 0.0
    assert flow.genset_fuel_rate_kgps == pytest.approx(idle.fuel_rate_kgps) and idle.fuel_rate_kgps > 0.0


def run_standing(sup, socs, state=None):
    """Step the standing phase through a sequence of estimated SOCs; the genset_on flags."""
    state = standing(sup) if state is None else state
    flags = []
    for soc in socs:
        state, (_, flow, _) = sup.step(state, odometry=signals.Odometry(), pack=pack(soc=soc), dt_s=DT)
        flags.append(flow.genset_on)
    return state, flags


def test_genset_runs_its_minimum_on_time_and_stops_at_the_stop_threshold():
    p = dataclasses.replace(SEED000, genset_min_on_s=20.0, genset_min_off_s=10.0)
    sup = make(p, phases=(Phase(KIND_EQUIPMENT, "long", duration_s=1e4),))
    # Starts at 0.25 (rule 2), the SOC jumps above the stop threshold at once: it runs 20 s anyway.
    _, flags = run_standing(sup, [0.25] + [0.9] * 400)
    on_steps = sum(flags)
    assert flags[0] and on_steps == pytest.approx(20.0 / DT, abs=1)
    assert not any(flags[on_steps + 1:])
    # Latched by rule 2 it runs until genset_stop_soc, above soc_high.
    _, flags = run_standing(sup, [0.25] + [0.52] * 400)
    assert all(flags)


def test_genset_rests_its_minimum_off_time():
    p = dataclasses.replace(SEED000, genset_min_on_s=5.0, genset_min_off_s=30.0)
    sup = make(p, phases=(Phase(KIND_EQUIPMENT, "long", duration_s=1e4),))
    # On at 0.25, off once above the stop threshold after 5 s, then the SOC is low again at once.
    _, flags = run_standing(sup, [0.25] * 10 + [0.9] * 50 + [0.25] * 500)
    starts = [k for k in range(1, len(flags)) if flags[k] and not flags[k - 1]]
    stop = next(k for k in range(1, len(flags)) if flags[k - 1] and not flags[k])
    assert len(starts) >= 1 and starts[0] - stop == pytest.approx(30.0 / DT, abs=1)


@settings(max_examples=20, deadline=None)
@given(st.lists(st.tuples(st.floats(0.15, 0.7), st.integers(1, 150)), min_size=1, max_size=12),
       st.floats(0.0, 30.0).map(lambda t: round(t, 1)), st.floats(0.0, 30.0).map(lambda t: round(t, 1)))
def test_genset_starts_are_bounded_by_the_minimum_on_and_off_times(segments, min_on_s, min_off_s):
    """However the SOC moves, N starts need (N - 1) (min_on + min_off) seconds: N <= 1 + T / (on + off)."""
    p = dataclasses.replace(SEED000, genset_min_on_s=min_on_s, genset_min_off_s=min_off_s)
    sup = make(p, phases=(Phase(KIND_EQUIPMENT, "long", duration_s=1e5),))
    socs = [soc for soc, n in segments for _ in range(n)]
    _, flags = run_standing(sup, socs)
    starts = int(flags[0]) + sum(1 for a, b in zip(flags, flags[1:]) if b and not a)
    span_s = len(flags) * DT
    assert starts <= 1 + span_s / max(min_on_s + min_off_s, DT) + 1e-9


def test_dod_limit_withholds_traction_brakes_and_starts_the_genset_once_stopped():
    sup = make()
    state = SupervisorState(0, 1.0, chopper=sup.initial_state().chopper)
    state, (cmd, flow, _) = sup.step(state, odometry=signals.Odometry(speed_mps=0.27), pack=pack(soc=0.2),
                                     dt_s=DT)
    assert cmd.torque_request_nm == -sup.params.hold_torque_nm and not flow.genset_on   # braking
    _, (cmd, flow, _) = sup.step(state, odometry=signals.Odometry(speed_mps=0.0), pack=pack(soc=0.2), dt_s=DT)
    assert cmd.torque_request_nm == -sup.params.hold_torque_nm and flow.genset_on


def test_withheld_traction_resumes_only_at_soc_resume():
    sup = make(phases=(RUN,))
    state = sup.initial_state()
    socs = [0.25] * 5 + [0.215] * 5 + [0.225] * 5 + [0.235] * 5
    torques = []
    for soc in socs:
        state, (cmd, _, _) = sup.step(state, odometry=signals.Odometry(), pack=pack(soc=soc), dt_s=DT)
        torques.append(cmd.torque_request_nm)
    assert all(t > 0.0 for t in torques[:5])
    assert all(t == -sup.params.hold_torque_nm for t in torques[5:15])   # 0.225: still below soc_resume
    assert all(t > 0.0 for t in torques[15:])                            # a new leg from standstill


def test_no_discharge_power_withholds_traction():
    sup = make(phases=(RUN,))
    dead = signals.PackState(voltage_v=728.0, soc=0.8, soc_estimated=0.8)
    _, (cmd, _, _) = sup.step(sup.initial_state(), odometry=signals.Odometry(), pack=dead, dt_s=DT)
    assert cmd.torque_request_nm == -sup.params.hold_torque_nm


def test_stranded_without_a_genset_the_mission_is_aborted():
    p = SupervisorParams(genset_power_w=0.0, stranded_timeout_s=2.0)
    sup = make(p, phases=(RUN, LIFT))
    state = sup.initial_state()
    phases = []
    for _ in range(40):
        state, (cmd, _, phase) = sup.step(state, odometry=signals.Odometry(), pack=pack(soc=0.21), dt_s=DT)
        phases.append(phase)
    done = next(k for k, ph in enumerate(phases) if ph.finished)
    assert done == pytest.approx(2.0 / DT, abs=1)
    assert phases[done].name == ABORTED and phases[done].kind == signals.MissionPhase.KIND_DONE
    assert cmd.torque_request_nm == -sup.params.hold_torque_nm


def test_genset_power_limited_to_what_the_pack_and_loads_take():
    sup = make()
    _, (_, flow, _) = sup.step(standing(sup), odometry=signals.Odometry(),
                               pack=pack(soc=0.25, charge_limit=2000.0), dt_s=DT)
    assert flow.genset_power_w == pytest.approx(2000.0 + 1000.0 + 5000.0)


def test_regen_limit_follows_the_chopper_rating_as_derated():
    # The pack rejects 60 kW for two minutes: the chopper's filtered current passes its 50 A rating and
    # it is derated to it; then nothing is rejected and the rating recovers. The supervisor's copy of
    # the chopper's state is stepped by the chopper's own step on the same PackState, so at every step
    # its regen limit is what the chopper itself would take at that moment, bit for bit.
    sup = make()
    chopper = BrakingChopper(ChopperParams())
    voltage = 700.0
    rejecting = pack(charge_limit=0.0, voltage=voltage)
    rejecting.rejected_power_w = 60e3
    quiet = pack(charge_limit=0.0, voltage=voltage)
    state, chopper_state = braking_state(sup), chopper.initial_state()
    state = dataclasses.replace(state, chopper=chopper_state)
    limits = []
    for k in range(3600):
        pk = rejecting if k < 1200 else quiet
        # The chopper steps on the PackState stamped t_k, the supervisor sees it one step later.
        state, (cmd, _, _) = sup.step(dataclasses.replace(state, phase_index=0,
                                                          elapsed_s=braking_state(sup).elapsed_s),
                                      odometry=signals.Odometry(speed_mps=2.4), pack=pk, dt_s=DT)
        chopper_state, _ = chopper.step(chopper_state, power_flow=signals.PowerFlow(), pack=pk, dt_s=DT)
        assert state.chopper.filtered_current_a == chopper_state.filtered_current_a
        assert cmd.regen_power_limit_w == chopper.max_power_w(voltage, chopper.current_limit_a(chopper_state))
        limits.append(cmd.regen_power_limit_w)
    peak, nominal = min(voltage ** 2 / 8.83, voltage * 100.0), voltage * 50.0
    assert limits[0] == pytest.approx(peak)
    derated = next(k for k, limit in enumerate(limits) if limit < peak)
    # Derated once the filtered current passes the nominal rating; it then hovers at that boundary (the
    # chopper's own rule), and the rating is back at its peak once the rejection has stopped.
    assert 0 < derated < 1200 and min(limits[:1200]) == pytest.approx(nominal)
    assert all(limit == pytest.approx(peak) for limit in limits[1300:])


def test_timed_phase_lasts_its_duration_and_the_mission_finishes():
    sup = make(phases=(LIFT, LIFT))
    state, (cmd, flow, phase) = sup.step(sup.initial_state(), odometry=signals.Odometry(), pack=pack(), dt_s=DT)
    indices = [phase.index]
    while not phase.finished:
        state, (cmd, flow, phase) = sup.step(state, odometry=signals.Odometry(), pack=pack(), dt_s=DT)
        indices.append(phase.index)
        assert cmd.torque_request_nm == -sup.params.hold_torque_nm
    assert indices.count(0) == 40 and indices.count(1) == 40 and indices[-1] == 2
    assert phase.kind == signals.MissionPhase.KIND_DONE and flow.equipment_power_w == 0.0


def test_phase_signal_fields():
    sup = make()
    ph = sup.phase_signal(0, 1.5)
    assert (ph.kind, ph.target_speed_mps, ph.target_distance_m, ph.count) == (1, 2.5, 132.2, 2)
    assert math.isnan(ph.duration_s)
    assert sup.phase_signal(1, 0.0).duration_s == 4.0


@pytest.mark.parametrize("change, match", [
    ({"soc_low": 0.6}, r"soc_min <= soc_low <= soc_high"),
    ({"accel_mps2": 0.0}, r"supervisor.accel_mps2 = 0.0 is outside"),
    ({"feedforward": 1}, r"supervisor.feedforward = 1 must be true or false"),
])
def test_parameter_errors(change, match):
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(SupervisorParams(), **change)


def test_genset_operating_point_must_be_within_its_rating():
    with pytest.raises(ValueError, match=r"genset_power_w = 50000.0 exceeds"):
        make(SupervisorParams(genset_power_w=50e3))
