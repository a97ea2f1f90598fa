"""Reverse gear of the traction drive and the vehicle: the exact mirror image of forward.

A step in reverse (direction -1) with inputs (x, v, torque, force, gradient) gives bit for bit what
a forward step gives with the mirrored inputs (-x, -v, -torque, -force, -gradient), mirrored back;
the energy terms (DC power, losses, work) are equal. Closed loop, the DC energy is the vehicle's
tractive work plus the losses in reverse as forward.
"""
import dataclasses
import math

import pytest
from hypothesis import given, settings, strategies as st

from raps_core import signals
from raps_core.parameters import from_mapping, load_parameter_file
from raps_core.share import vehicle_config
from raps_plant.traction_drive import DriveParams, TractionDrive
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams, VehicleState

CFG = load_parameter_file(vehicle_config("apla100e"))
VEHICLE = from_mapping(VehicleParams, CFG["vehicle"], prefix="vehicle.")
DRIVE = from_mapping(DriveParams, CFG["drive"], prefix="drive.")
PACK = signals.PackState(voltage_v=665.6)
SETTINGS = settings(max_examples=150, deadline=None, derandomize=True)


def _same(a, b):
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


# -- vehicle ---------------------------------------------------------------------------------------

def _vehicle(gradient, protection):
    return VehicleDynamics(dataclasses.replace(VEHICLE, rollback_protection=protection),
                           TrackParams(gradient_permille=gradient))


@SETTINGS
@given(x0=st.floats(-500.0, 500.0), v0=st.sampled_from([0.0, 1e-7]) | st.floats(-3.0, 3.0),
       force=st.floats(-45e3, 45e3), brake=st.sampled_from([0.0]) | st.floats(0.0, 45e3),
       gradient=st.sampled_from([0.0, 35.0, -35.0, 100.0, -100.0]), protection=st.booleans(),
       dt_s=st.sampled_from([0.05, 0.1, 0.5]))
def test_vehicle_step_in_reverse_is_the_mirrored_forward_step(x0, v0, force, brake, gradient, protection, dt_s):
    back = _vehicle(gradient, protection)
    mirror = _vehicle(-gradient, protection)
    state_r, odo_r = back.step(VehicleState(position_m=x0, speed_mps=v0), dt_s=dt_s, drive_state=signals.DriveState(
        tractive_force_n=force, friction_brake_force_n=brake, direction=-1))
    state_f, odo_f = mirror.step(VehicleState(position_m=-x0, speed_mps=-v0), dt_s=dt_s, drive_state=signals.DriveState(
        tractive_force_n=-force, friction_brake_force_n=brake))
    assert (odo_r.position_m, odo_r.speed_mps) == (-odo_f.position_m, -odo_f.speed_mps)
    for name in ("tractive_work_j", "friction_brake_work_j", "rolling_work_j", "aero_work_j", "grade_work_j"):
        assert getattr(state_r, name) == getattr(state_f, name), name


def test_reverse_gear_drives_backwards_and_holds_a_forward_push():
    # Pushing backwards on the flat: the vehicle moves backwards.
    model = _vehicle(0.0, True)
    drive = signals.DriveState(mode=1, tractive_force_n=-12e3, direction=-1)
    state = VehicleState(position_m=50.0)
    for _ in range(20):
        state, odo = model.step(state, drive_state=drive, dt_s=0.1)
    assert odo.speed_mps < -0.5 and odo.position_m < 50.0
    # At rest in reverse on +35 permille (downhill backwards) gravity pushes it backwards, the brakes hold.
    model = _vehicle(35.0, True)
    held = signals.DriveState(friction_brake_force_n=12e3, direction=-1)
    state, odo = model.step(VehicleState(position_m=50.0), drive_state=held, dt_s=1.0)
    assert (odo.position_m, odo.speed_mps) == (50.0, 0.0)
    # On -35 permille (uphill backwards) the push is forward, against the gear: the rollback
    # protection holds it with released brakes, as it holds a backward push in forward gear.
    model = _vehicle(-35.0, True)
    state, odo = model.step(VehicleState(position_m=50.0), drive_state=signals.DriveState(direction=-1), dt_s=1.0)
    assert (odo.position_m, odo.speed_mps) == (50.0, 0.0)
    state, odo = model.step(VehicleState(position_m=50.0), drive_state=signals.DriveState(), dt_s=1.0)
    assert odo.speed_mps > 0.0             # in forward gear the same push is in the gear's sense: it rolls


def test_the_electric_brake_acts_against_backward_motion_in_reverse():
    model = _vehicle(0.0, True)
    regen = signals.DriveState(mode=2, tractive_force_n=8e3, direction=-1)   # + force: brakes a backward motion
    state, odo = model.step(VehicleState(speed_mps=-2.0), drive_state=regen, dt_s=0.1)
    assert -2.0 < odo.speed_mps < 0.0
    assert state.tractive_work_j < 0.0                        # the drive takes energy from the vehicle


# -- drive -----------------------------------------------------------------------------------------

def _drive_run(commands, odometry, direction):
    drive = TractionDrive(DRIVE)
    state, outs = drive.initial_state(), []
    for (torque, regen), odo in zip(commands, odometry):
        state, out = drive.step(state, drive_command=signals.DriveCommand(torque, regen, direction),
                                odometry=odo, pack=PACK, dt_s=0.1)
        outs.append(out)
    return state, outs


@SETTINGS
@given(steps=st.lists(st.tuples(st.floats(-600.0, 600.0), st.sampled_from([0.0, 5e3, 30e3]),
                                st.floats(-3.0, 3.0) | st.sampled_from([0.0, 0.01])), min_size=3, max_size=8),
       gradient=st.sampled_from([0.0, 35.0, -35.0]))
def test_drive_step_in_reverse_is_the_mirrored_forward_step(steps, gradient):
    commands = [(t, r) for t, r, _ in steps]
    positions = [0.0]
    for _, _, v in steps[:-1]:
        positions.append(positions[-1] + 0.1 * v)
    odo_r = [signals.Odometry(x, v, gradient) for x, (_, _, v) in zip(positions, steps)]
    odo_f = [signals.Odometry(-x, -v, -gradient) for x, (_, _, v) in zip(positions, steps)]
    state_r, back = _drive_run(commands, odo_r, -1)
    state_f, ahead = _drive_run([(-t, r) for t, r in commands], odo_f, 1)
    for r, f in zip(back, ahead):
        assert r.direction == -1 and f.direction == 1
        assert (r.torque_nm, r.tractive_force_n, r.motor_speed_radps) == (-f.torque_nm, -f.tractive_force_n,
                                                                         -f.motor_speed_radps)
        for name in ("mode", "torque_limit_nm", "friction_brake_force_n", "shaft_power_w", "dc_power_w",
                     "motor_loss_w", "inverter_loss_w", "gearbox_loss_w", "efficiency"):
            assert _same(getattr(r, name), getattr(f, name)), name
    assert state_r.inverter_load_w == state_f.inverter_load_w


def test_a_reverse_request_motors_backwards_and_a_positive_one_brakes_by_friction_at_rest():
    drive = TractionDrive(DRIVE)
    _, out = drive.step(drive.initial_state(), drive_command=signals.DriveCommand(-200.0, 0.0, -1),
                        odometry=signals.Odometry(), pack=PACK, dt_s=0.1)
    assert out.torque_nm == -200.0 and out.tractive_force_n < 0.0 and out.friction_brake_force_n == 0.0
    assert out.direction == -1
    _, out = drive.step(drive.initial_state(), drive_command=signals.DriveCommand(300.0, 0.0, -1),
                        odometry=signals.Odometry(), pack=PACK, dt_s=0.1)
    assert out.torque_nm == 0.0 and out.tractive_force_n == 0.0
    assert out.friction_brake_force_n == pytest.approx(300.0 * DRIVE.generating_force_per_nm)
    # Forward gear: the same positive request motors forward (the gear is what tells the two apart).
    _, out = drive.step(drive.initial_state(), drive_command=signals.DriveCommand(300.0, 0.0),
                        odometry=signals.Odometry(), pack=PACK, dt_s=0.1)
    assert out.tractive_force_n > 0.0 and out.friction_brake_force_n == 0.0


@pytest.mark.parametrize("gradient_permille", [0.0, 35.0, -35.0])
def test_lockstep_dc_energy_in_reverse_is_the_vehicle_work_plus_the_losses(gradient_permille):
    """As the forward test of test_traction_drive.py, driving backwards: start, cruise, regenerative stop."""
    dt_s = 0.1
    drive = TractionDrive(DRIVE)
    vehicle = VehicleDynamics(VEHICLE, TrackParams(gradient_permille=gradient_permille))
    d_state, v_state = drive.initial_state(), VehicleState(position_m=500.0)
    out, odo = drive.initial_output(d_state), vehicle.initial_output(v_state)
    dc_j = loss_j = returned_j = 0.0
    t = 0.0
    while t < 60.0:
        torque = -473.0 if t < 9.0 else -98.4 if t < 30.0 else 473.0 if t < 58.0 else 0.0
        command = signals.DriveCommand(torque_request_nm=torque, regen_power_limit_w=30e3, direction=-1)
        d_state, new_out = drive.step(d_state, drive_command=command, odometry=odo, pack=PACK, dt_s=dt_s)
        v_state, odo = vehicle.step(v_state, drive_state=out, dt_s=dt_s)
        out = new_out
        dc_j += out.dc_power_w * dt_s
        loss_j += (out.motor_loss_w + out.inverter_loss_w + out.gearbox_loss_w) * dt_s
        returned_j += max(-out.dc_power_w, 0.0) * dt_s
        t += dt_s
    assert v_state.position_m < 500.0 - 50.0 and odo.speed_mps <= 0.0
    assert out.torque_nm == 0.0 and d_state.settling_torque_nm == 0.0
    assert dc_j - loss_j == pytest.approx(v_state.tractive_work_j, rel=1e-9, abs=1e-6)
    assert returned_j > 0.0
