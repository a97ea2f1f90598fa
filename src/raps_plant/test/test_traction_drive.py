"""TractionDrive against seed 002 eq. 4-5, 15-19 and the §4.1 figures (2 094 rpm, 0.96, 40 kW).

The DriveState at t_k carries the command for (t_k, t_{k+1}] and the energy account of
(t_{k-2}, t_{k-1}] (traction_drive.py): single steps check the command, ``hold`` (a constant
command at a constant speed) checks the power of the third output, the first accounted interval.
"""
import dataclasses
import math
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from raps_core import signals
from raps_core.parameters import from_mapping, load_parameter_file
from raps_plant.traction_drive import DriveParams, TractionDrive
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams
from raps_core.share import vehicle_config

CONFIG = vehicle_config("apla100e")
V_MAX_MPS = 9.0 / 3.6
RPM = 2 * math.pi / 60
NOMINAL_PACK = signals.PackState(voltage_v=665.6)


@pytest.fixture(scope="module")
def cfg():
    return load_parameter_file(CONFIG)


@pytest.fixture(scope="module")
def params(cfg):
    return from_mapping(DriveParams, cfg["drive"], prefix="drive.")


@pytest.fixture(scope="module")
def drive(params):
    return TractionDrive(params)


@pytest.fixture(scope="module")
def vehicle(cfg):
    return VehicleDynamics(from_mapping(VehicleParams, cfg["vehicle"], prefix="vehicle."), TrackParams())


def step(drive, torque_nm, speed_mps, regen_limit_w=0.0, voltage_v=665.6, state=None, dt_s=0.1):
    state = drive.initial_state() if state is None else state
    return drive.step(state, drive_command=signals.DriveCommand(torque_nm, regen_limit_w),
                      odometry=signals.Odometry(speed_mps=speed_mps),
                      pack=signals.PackState(voltage_v=voltage_v), dt_s=dt_s)


def hold(drive, torque_nm, speed_mps, regen_limit_w=0.0, voltage_v=665.6, steps=3, dt_s=0.1):
    """(state, output) after ``steps`` steps of one command at a constant speed (odometry x = v·t)."""
    state = drive.initial_state()
    command = signals.DriveCommand(torque_nm, regen_limit_w)
    pack = signals.PackState(voltage_v=voltage_v)
    for k in range(steps):
        state, out = drive.step(state, drive_command=command, odometry=signals.Odometry(
            position_m=k * speed_mps * dt_s, speed_mps=speed_mps), pack=pack, dt_s=dt_s)
    return state, out


def test_wheel_radius_is_derived_from_eq17(params):
    radius = V_MAX_MPS * params.gear_ratio / (2094 * RPM)
    assert params.wheel_radius_m == pytest.approx(radius, rel=1e-4)


def test_motor_speed_at_9_kmh_is_2094_rpm(drive):
    assert drive.motor_speed_radps(V_MAX_MPS) / RPM == pytest.approx(2094.0, rel=1e-3)


def test_eq16_max_torque_against_the_printed_473_nm(params, vehicle):
    # eq. 16 with the eq. 17 radius gives 465.7 Nm; the seed prints 473 Nm (1.6 % apart). The
    # config keeps 473 Nm as the motor's rating; the vehicle caps the force at adhesion anyway.
    t_eq16 = vehicle.adhesion_limit_n(0.0) * params.wheel_radius_m / (params.gearbox_efficiency * params.gear_ratio)
    assert t_eq16 == pytest.approx(465.7, rel=1e-3)
    assert abs(t_eq16 / 473.0 - 1.0) < 0.02


def test_motor_efficiency_at_the_calibration_point_is_0_96(drive, params):
    eff = drive.motor_efficiency(params.motor_calibration_torque_nm, params.motor_calibration_speed_radps)
    assert eff == pytest.approx(0.96, rel=1e-9)


@pytest.mark.parametrize("shaft_power_w", [21.57e3, 25e3])  # eq. 15 operating point; motor rating
def test_drive_efficiency_at_9_kmh_is_eta_em_times_eta_inv(drive, shaft_power_w):
    omega = drive.motor_speed_radps(V_MAX_MPS)
    assert drive.efficiency(shaft_power_w / omega, omega) == pytest.approx(0.96 * 0.98, rel=3e-3)


def test_battery_power_on_35_permille_at_9_kmh_matches_eq19(drive, vehicle, params):
    force = vehicle.resistance_n(V_MAX_MPS, 35.0).total_n
    torque = force * params.wheel_radius_m / (params.gear_ratio * params.gearbox_efficiency)
    # eq. 19: 21.57 kW / (0.96 * 0.98) = 22.93 kW ("23 kW")
    assert drive.dc_power_w(torque, drive.motor_speed_radps(V_MAX_MPS)) == pytest.approx(22.93e3, rel=3e-3)


def test_start_on_35_permille_needs_about_40_kw(drive, vehicle, params):
    # seed 002 §4.1: 0 -> 9 km/h in 9 s (0.27 m/s²) on the maximum gradient, 179 Nm and 40 kW.
    force = vehicle.vehicle.equivalent_mass_kg * 0.27 + vehicle.resistance_n(V_MAX_MPS, 35.0).total_n
    torque = force * params.wheel_radius_m / (params.gear_ratio * params.gearbox_efficiency)
    power = drive.dc_power_w(torque, drive.motor_speed_radps(V_MAX_MPS))
    assert power == pytest.approx(40e3, rel=0.02)
    # eq. 1 gives 169.6 Nm, not the printed 179 Nm: 40 kW at 0.94 needs 37.6 kW at the shaft, i.e.
    # 171 Nm at 2 094 rpm, so the printed 40 kW agrees with eq. 1 and the 179 Nm does not.
    assert torque == pytest.approx(169.6, rel=1e-3)


def test_envelope_is_constant_torque_then_constant_power(drive, params):
    base = params.base_speed_radps
    assert base == pytest.approx(params.motor_peak_power_w / params.motor_max_torque_nm)
    assert drive.envelope_torque_nm(0.5 * base) == params.motor_max_torque_nm
    assert drive.envelope_torque_nm(2 * base) * 2 * base == pytest.approx(params.motor_peak_power_w)
    assert drive.envelope_torque_nm(-2 * base) == drive.envelope_torque_nm(2 * base)
    assert drive.envelope_torque_nm(1.01 * params.motor_max_speed_radps) == 0.0


@pytest.mark.parametrize("voltage_v, factor", [(150.0, 0.0), (225.0, 0.5), (250.0, 1.0), (665.6, 1.0),
                                                (720.0, 1.0), (750.0, 0.5), (780.0, 0.0), (800.0, 0.0)])
def test_inverter_voltage_derating(drive, voltage_v, factor):
    assert drive.voltage_factor(voltage_v) == pytest.approx(factor)


@pytest.mark.parametrize("torque_nm", [120.0, -120.0])
def test_dc_power_follows_eq4_eq5_in_both_quadrants(drive, torque_nm):
    omega = drive.motor_speed_radps(V_MAX_MPS)
    split = drive.power_split(torque_nm, omega)
    eta_em = drive.motor_efficiency(torque_nm, omega)
    eta_inv = drive.inverter_efficiency(split.shaft_w + split.motor_loss_w)
    p_mech = torque_nm * omega
    expected = p_mech / (eta_em * eta_inv) if torque_nm > 0 else p_mech * eta_em * eta_inv
    assert drive.dc_power_w(torque_nm, omega) == pytest.approx(expected, rel=1e-12)


def test_inverter_efficiency_has_the_fig6_shape(drive, params):
    rated = params.inverter_continuous_power_w
    effs = [drive.inverter_efficiency(f * rated) for f in (0.05, 0.1, 0.25, 0.5, 1.0)]
    assert effs == sorted(effs)
    assert effs[0] < 0.9 and effs[-1] == pytest.approx(0.98, rel=1e-9)


def test_motoring_request_beyond_the_envelope_is_limited_to_the_peak_power(drive):
    _, out = hold(drive, 473.0, V_MAX_MPS)
    assert out.mode == signals.DriveState.MODE_MOTORING
    assert out.dc_power_w == pytest.approx(60e3, rel=1e-6)
    assert out.torque_nm == pytest.approx(out.torque_limit_nm)


def test_tractive_force_relations(drive, params):
    k = params.gear_ratio / params.wheel_radius_m
    _, motoring = step(drive, 100.0, V_MAX_MPS)
    assert motoring.tractive_force_n == pytest.approx(100.0 * k * params.gearbox_efficiency)
    _, generating = hold(drive, -100.0, V_MAX_MPS, regen_limit_w=1e6)
    assert generating.mode == signals.DriveState.MODE_GENERATING
    assert generating.tractive_force_n == pytest.approx(-100.0 * k / params.gearbox_efficiency)
    assert generating.friction_brake_force_n == 0.0


def test_regen_is_limited_by_the_commanded_power_and_the_rest_goes_to_friction(drive, params):
    _, out = hold(drive, -300.0, V_MAX_MPS, regen_limit_w=20e3)
    assert -out.dc_power_w == pytest.approx(20e3, rel=1e-6)
    requested_force = 300.0 * params.gear_ratio / (params.gearbox_efficiency * params.wheel_radius_m)
    assert -out.tractive_force_n + out.friction_brake_force_n == pytest.approx(requested_force)


def test_regen_disabled_brakes_by_friction_only(drive):
    _, out = hold(drive, -100.0, V_MAX_MPS, regen_limit_w=0.0)
    assert out.mode == signals.DriveState.MODE_IDLE and out.dc_power_w == 0.0
    assert out.friction_brake_force_n > 0.0


def test_braking_request_at_standstill_holds_with_the_friction_brakes(drive):
    _, out = hold(drive, -200.0, 0.0, regen_limit_w=50e3)
    assert out.torque_nm == 0.0 and out.dc_power_w == 0.0 and out.tractive_force_n == 0.0
    assert out.friction_brake_force_n > 0.0


def test_sustained_peak_load_falls_back_to_the_continuous_rating(drive):
    _, out = hold(drive, 473.0, V_MAX_MPS, steps=1500)  # 150 s at the peak limit
    assert out.dc_power_w == pytest.approx(35e3, rel=1e-6)


def test_idle_drive_draws_nothing(drive):
    _, out = hold(drive, 0.0, V_MAX_MPS)
    assert out.mode == signals.DriveState.MODE_IDLE and out.dc_power_w == 0.0 and math.isnan(out.efficiency)


@settings(max_examples=300, deadline=None)
@given(torque_fraction=st.floats(1e-3, 1.0), speed=st.floats(1.0, 628.0))
def test_motoring_efficiency_is_in_0_1_over_the_envelope(drive, torque_fraction, speed):
    torque = torque_fraction * drive.envelope_torque_nm(speed)
    assert 0.0 < drive.efficiency(torque, speed) <= 1.0
    assert 0.0 <= drive.efficiency(-torque, speed) < 1.0


@settings(max_examples=200, deadline=None)
# Speeds >= 0: the vehicle never reverses (vehicle_dynamics stops exactly within a step). Rolling
# backwards against a motoring torque (e.g. 33 Nm at -0.125 m/s) would feed power back to the bus
# past the regen limit, which this drive does not guard.
@given(request=st.floats(-473.0, 473.0), speed_mps=st.floats(0.0, 6.0), regen_w=st.floats(0.0, 80e3),
       voltage_v=st.floats(200.0, 800.0))
def test_steady_energy_flows_are_consistent(drive, params, request, speed_mps, regen_w, voltage_v):
    _, out = hold(drive, request, speed_mps, regen_limit_w=regen_w, voltage_v=voltage_v)
    assert out.dc_power_w == pytest.approx(out.shaft_power_w + out.motor_loss_w + out.inverter_loss_w, abs=1e-6)
    wheel_w = out.tractive_force_n * speed_mps * (1.0 if out.tractive_force_n > 0.0 or speed_mps > 0.0 else 0.0)
    assert wheel_w == pytest.approx(out.shaft_power_w - out.gearbox_loss_w, abs=1e-6)
    assert abs(out.torque_nm) <= abs(request) + 1e-9
    # at a constant speed the limits taken at the measured speed hold over the interval
    assert out.dc_power_w <= params.inverter_peak_power_w * (1 + 1e-9)
    assert -out.dc_power_w <= regen_w * (1 + 1e-9) + 1e-9
    assert out.friction_brake_force_n >= 0.0 and out.gearbox_loss_w >= -1e-9


@settings(max_examples=100, deadline=None)
@given(requests=st.lists(st.floats(-473.0, 473.0), min_size=4, max_size=8),
       positions=st.lists(st.floats(-0.5, 1.5), min_size=10, max_size=10))
def test_each_output_accounts_the_force_published_two_steps_before_over_the_distance_covered(
        drive, params, requests, positions):
    """Whatever the odometry: W = F_{k-2}·Δx (·max(Δx, 0) braking) = shaft − gearbox loss, and DC = shaft + losses."""
    dt = 0.2
    state, x = drive.initial_state(), [0.0]
    for dx in positions:
        x.append(x[-1] + dx)
    published = []
    for k, request in enumerate(requests + [0.0, 0.0]):
        odo = signals.Odometry(position_m=x[k], speed_mps=(x[k] - x[k - 1]) / dt if k else 0.0)
        state, out = drive.step(state, drive_command=signals.DriveCommand(request, 80e3), odometry=odo,
                                pack=NOMINAL_PACK, dt_s=dt)
        published.append(out)
        if k >= 2:
            force, dx = published[k - 2].tractive_force_n, x[k] - x[k - 1]
            work_j = force * (dx if force > 0.0 or dx > 0.0 else 0.0)
            assert (out.shaft_power_w - out.gearbox_loss_w) * dt == pytest.approx(work_j, rel=1e-12, abs=1e-9)
            assert out.dc_power_w == pytest.approx(out.shaft_power_w + out.motor_loss_w + out.inverter_loss_w,
                                                   rel=1e-12, abs=1e-9)
            assert out.gearbox_loss_w >= 0.0
            if published[k - 2].torque_nm == 0.0:
                assert out.mode == signals.DriveState.MODE_IDLE and out.dc_power_w == 0.0
        else:
            assert out.mode == signals.DriveState.MODE_IDLE and out.dc_power_w == 0.0


def test_stalled_motor_draws_its_copper_and_inverter_losses(drive, params):
    _, out = hold(drive, 200.0, 0.0)
    assert out.mode == signals.DriveState.MODE_MOTORING and out.shaft_power_w == 0.0
    assert out.dc_power_w == pytest.approx(drive.dc_power_w(200.0, 0.0), rel=1e-12)
    assert out.dc_power_w > 0.0 and out.efficiency == 0.0


@pytest.mark.parametrize("speed_mps", [1.5, 2.5, 4.0, 6.0])
@pytest.mark.parametrize("power_limit_w", [35e3, 60e3, 20e3])
def test_closed_form_motoring_limit_meets_the_power_limit(drive, params, speed_mps, power_limit_w):
    omega = drive.motor_speed_radps(speed_mps)
    envelope = drive.envelope_torque_nm(omega)
    limit = drive.motoring_limit_nm(envelope, omega, power_limit_w)
    if drive.dc_power_w(envelope, omega) <= power_limit_w:
        assert limit == envelope
    else:
        assert drive.dc_power_w(limit, omega) == pytest.approx(power_limit_w, rel=1e-12)


@pytest.mark.parametrize("request_nm, speed_mps", [(473.0, 0.5), (-473.0, 0.5)])
def test_force_is_capped_at_the_vehicle_adhesion_limit(drive, vehicle, request_nm, speed_mps):
    _, out = step(drive, request_nm, speed_mps, regen_limit_w=1e6)
    assert abs(out.tractive_force_n) == pytest.approx(vehicle.adhesion_limit_n(0.0), rel=1e-5)
    assert abs(out.tractive_force_n) <= vehicle.adhesion_limit_n(0.0)
    # the brake the drive cannot deliver electrically goes to the friction brakes
    if request_nm < 0.0:
        assert out.friction_brake_force_n > 0.0


def test_config_adhesion_limit_is_the_vehicle_figure(params, vehicle):
    # at or just below the vehicle's: the vehicle must never cap the force the drive accounts for
    assert params.adhesion_force_limit_n == pytest.approx(vehicle.adhesion_limit_n(0.0), rel=1e-5)
    assert params.adhesion_force_limit_n <= vehicle.adhesion_limit_n(0.0)


@pytest.mark.parametrize("field, value", [("gear_ratio", 0.0), ("gearbox_efficiency", 0.0),
                                          ("motor_calibration_efficiency", 1.0), ("wheel_radius_m", 2.0)])
def test_bad_drive_parameter_names_field_value_and_range(params, field, value):
    with pytest.raises(ValueError, match=rf"drive\.{field} = {value!r} is outside the allowed range"):
        dataclasses.replace(params, **{field: value})


def test_inconsistent_drive_parameters_are_rejected(params):
    with pytest.raises(ValueError, match="drive voltages must increase"):
        dataclasses.replace(params, inverter_full_torque_max_voltage_v=800.0)
    with pytest.raises(ValueError, match="loss_share sum"):
        dataclasses.replace(params, motor_copper_loss_share=0.9)
    with pytest.raises(ValueError, match="inverter_continuous_power_w"):
        dataclasses.replace(params, inverter_continuous_power_w=70e3)


def _cycle(drive, vehicle, dt_s):
    """Drive and vehicle in Jacobi lockstep: start, cruise, regenerative stop; DC energy [J]."""
    d_state, v_state = drive.initial_state(), vehicle.initial_state()
    out, odo = drive.initial_output(d_state), vehicle.initial_output(v_state)
    energy, t = 0.0, 0.0
    while t < 60.0:
        torque = 170.0 if t < 9.0 else 98.4 if t < 30.0 else -150.0
        command = signals.DriveCommand(torque_request_nm=torque, regen_power_limit_w=30e3)
        d_state, new_out = drive.step(d_state, drive_command=command, odometry=odo, pack=NOMINAL_PACK, dt_s=dt_s)
        v_state, odo = vehicle.step(v_state, drive_state=out, dt_s=dt_s)
        out = new_out
        energy += out.dc_power_w * dt_s
        t += dt_s
    return energy, odo


def test_lockstep_start_on_35_permille_and_dt_halving(params, cfg):
    drive = TractionDrive(params)
    vehicle = VehicleDynamics(from_mapping(VehicleParams, cfg["vehicle"], prefix="vehicle."),
                              TrackParams(gradient_permille=35.0))
    coarse, odo_coarse = _cycle(drive, vehicle, 0.1)
    fine, odo_fine = _cycle(drive, vehicle, 0.05)
    assert odo_fine.speed_mps == 0.0 and odo_coarse.speed_mps == 0.0
    assert coarse == pytest.approx(fine, rel=5e-3)


@pytest.mark.parametrize("dt_s", [0.1, 0.5])
@pytest.mark.parametrize("gradient_permille", [0.0, 35.0, -35.0])
def test_lockstep_dc_energy_is_the_vehicle_work_plus_the_losses(params, cfg, dt_s, gradient_permille):
    drive = TractionDrive(params)
    vehicle = VehicleDynamics(from_mapping(VehicleParams, cfg["vehicle"], prefix="vehicle."),
                              TrackParams(gradient_permille=gradient_permille))
    d_state, v_state = drive.initial_state(), vehicle.initial_state()
    out, odo = drive.initial_output(d_state), vehicle.initial_output(v_state)
    dc_j = loss_j = returned_j = 0.0
    released_j, mechanical = 0.0, 0.0
    weight = vehicle.vehicle.mass_kg * vehicle.vehicle.gravity_mps2 * math.sin(math.atan(gradient_permille / 1000))
    t = 0.0
    while t < 60.0:
        torque = 473.0 if t < 9.0 else 98.4 if t < 30.0 else -473.0 if t < 58.0 else 0.0
        command = signals.DriveCommand(torque_request_nm=torque, regen_power_limit_w=30e3)
        d_state, new_out = drive.step(d_state, drive_command=command, odometry=odo, pack=NOMINAL_PACK, dt_s=dt_s)
        v_state, odo = vehicle.step(v_state, drive_state=out, dt_s=dt_s)
        out = new_out
        dc_j += out.dc_power_w * dt_s
        loss_j += (out.motor_loss_w + out.inverter_loss_w + out.gearbox_loss_w) * dt_s
        returned_j += max(-out.dc_power_w, 0.0) * dt_s
        now = vehicle.kinetic_energy_j(v_state) + weight * v_state.position_m
        released_j += max(mechanical - now, 0.0)
        mechanical = now
        t += dt_s
    assert out.torque_nm == 0.0 and d_state.settling_torque_nm == 0.0   # every interval accounted
    assert dc_j - loss_j == pytest.approx(v_state.tractive_work_j, rel=1e-9, abs=1e-6)
    assert returned_j <= released_j


def test_initial_output_holds_the_parked_vehicle_on_the_maximum_grade(drive, cfg):
    vehicle = VehicleDynamics(from_mapping(VehicleParams, cfg["vehicle"], prefix="vehicle."),
                              TrackParams(gradient_permille=-35.0))
    state, odo = vehicle.step(vehicle.initial_state(), drive_state=drive.initial_output(drive.initial_state()),
                              dt_s=1.0)
    assert odo.speed_mps == 0.0 and odo.position_m == 0.0
