"""A mission means what it says and is bounded before it is built — a traction target behind
the vehicle is driven to in reverse (closed loop with the real drive and vehicle), phases and track
segments are counted before expansion, a timed phase shorter than the step is refused."""
import math

import pytest

from raps_controller import mission as missions
from raps_controller.loads import LoadParams, Loads
from raps_controller.mission import KIND_TRACTION, KIND_WORK_STOP, Mission, Phase
from raps_controller.supervisor import LEG_MIN_M, EnergySupervisor, SupervisorParams
from raps_controller.track import MAX_SEGMENTS, track_from_mapping
from raps_core import signals
from raps_plant.braking_chopper import BrakingChopper, ChopperParams
from raps_plant.diesel_generator import DieselGenerator, GensetParams
from raps_plant.traction_drive import DriveParams, TractionDrive
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams, VehicleState

DT = 0.1
PACK = signals.PackState(voltage_v=700.0, soc=0.8, soc_estimated=0.8, charge_power_limit_w=50e3,
                         discharge_power_limit_w=80e3)


def _run(mission: Mission, start_m: float = 0.0, steps: int = 4000):
    """The supervisor, drive and vehicle in Jacobi lockstep; (positions, directions, last phase)."""
    sup = EnergySupervisor(SupervisorParams(), mission=mission, loads=Loads(LoadParams()), vehicle=VehicleParams(),
                           drive=DriveParams(), genset=DieselGenerator(GensetParams()),
                           chopper=BrakingChopper(ChopperParams()))
    drv, veh = TractionDrive(DriveParams()), VehicleDynamics(VehicleParams(), TrackParams())
    s_sup, s_drv, s_veh = sup.initial_state(), drv.initial_state(), VehicleState(position_m=start_m)
    cmd, _, phase = sup.initial_output(s_sup)
    drive_state, odom = drv.initial_output(s_drv), veh.initial_output(s_veh)
    positions, directions = [], []
    for _ in range(steps):
        s_sup, (cmd_n, _, phase) = sup.step(s_sup, odometry=odom, pack=PACK, dt_s=DT)
        assert cmd_n.direction == sup.drive_direction(s_sup)
        s_drv, drive_n = drv.step(s_drv, drive_command=cmd, odometry=odom, pack=PACK, dt_s=DT)
        s_veh, odom_n = veh.step(s_veh, drive_state=drive_state, dt_s=DT)
        cmd, drive_state, odom = cmd_n, drive_n, odom_n
        positions.append(odom.position_m)
        directions.append(cmd.direction)
        if phase.finished:
            break
    return positions, directions, phase


@pytest.mark.parametrize("target_m, start_m", [(-50.0, 0.0), (100.0, 180.0)])
def test_a_target_behind_the_vehicle_is_driven_to_in_reverse(target_m, start_m):
    mission = Mission("back", (Phase(KIND_TRACTION, "back", speed_mps=2.0, to_chainage_m=target_m),
                               Phase(KIND_WORK_STOP, "work", duration_s=2.0)))
    positions, directions, phase = _run(mission, start_m)
    assert phase.finished and phase.name == "done"
    assert abs(positions[-1] - target_m) <= LEG_MIN_M
    assert -1 in directions and directions[-1] == 1            # reverse for the leg, forward standing
    assert min(positions) >= target_m - LEG_MIN_M             # it stops there, not past it


def test_a_forward_mission_stays_in_forward_gear():
    mission = Mission("fwd", (Phase(KIND_TRACTION, "run", speed_mps=2.0, distance_m=30.0),))
    positions, directions, phase = _run(mission)
    assert phase.finished and set(directions) == {1} and positions[-1] == pytest.approx(30.0, abs=LEG_MIN_M)


def test_repeat_blocks_are_counted_before_they_are_multiplied_out():
    inner = [{"kind": "work_stop", "duration_s": 1.0}] * 10
    document = {"mission": {"name": "big", "phases": [{"repeat": 10**9, "phases": inner}]}}
    with pytest.raises(ValueError, match=f"expands the mission to more than {missions.MAX_PHASES} phases"):
        missions.mission_from_mapping(document)


def test_a_track_of_too_many_segments_is_refused():
    segments = [{"chainage_m": float(i), "gradient_permille": 0.0, "speed_limit_kmh": 20.0}
                for i in range(MAX_SEGMENTS + 1)]
    with pytest.raises(ValueError, match=f"{MAX_SEGMENTS + 1} segments, more than the {MAX_SEGMENTS}"):
        track_from_mapping({"track": {"name": "long", "segments": segments}})


def test_the_segment_lookup_by_bisection_is_the_linear_scans():
    track = track_from_mapping({"track": {"name": "t", "segments": [
        {"chainage_m": c, "gradient_permille": 0.0, "speed_limit_kmh": 20.0} for c in (0.0, 10.0, 20.0)]}})
    for x, expected in ((-5.0, 0), (0.0, 0), (9.99, 0), (10.0, 1), (25.0, 2), (math.nan, 0)):
        assert track.segment_index(x) == expected


def test_a_timed_phase_shorter_than_the_step_is_refused():
    mission = Mission("m", (Phase(KIND_WORK_STOP, "blink", duration_s=0.05),))
    with pytest.raises(ValueError, match=r"phase 0 \('blink'\): duration_s = 0.05 is shorter than the step of 0.1 s"):
        missions.check_step(mission, 0.1)
    missions.check_step(mission, 0.05)
