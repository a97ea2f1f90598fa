"""The supervisor following TaskCommands: drive to a chainage either way, hold, work, charge, cancel.

Closed loop with the real traction drive and vehicle dynamics, stepped in Jacobi lockstep as the
engine does, against a fixed PackState (charging: against the real battery). Backwards the supervisor
commands reverse gear (DriveCommand.direction -1), which the drive passes on to the vehicle
(DriveState.direction).
"""
import dataclasses
import inspect
import math

import pytest

from raps_controller.loads import LoadParams, Loads
from raps_controller.mission import KIND_EQUIPMENT, Mission, Phase
from raps_controller.supervisor import EnergySupervisor, SupervisorParams, SupervisorState
from raps_controller.task_follower import TASK_ARRIVAL_M, TaskFollowState
from raps_core import signals
from raps_plant.braking_chopper import BrakingChopper, ChopperParams
from raps_plant.diesel_generator import DieselGenerator, GensetParams
from raps_plant.traction_drive import DriveParams, TractionDrive
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams, VehicleState

DT = 0.1
LOADS = LoadParams(aux_power_w=1000.0, equipment_movement_power_w=5000.0)
TaskCommand = signals.TaskCommand
# The fleet's arrival tolerance (raps_fleet TaskParams.arrival_tolerance_m).
FLEET_ARRIVAL_M = 0.5


def make(params=SupervisorParams()):
    mission = Mission("t", (Phase(KIND_EQUIPMENT, "stand", duration_s=1e6),), 0.0)
    return EnergySupervisor(params, mission=mission, loads=Loads(LOADS), vehicle=VehicleParams(),
                            drive=DriveParams(), genset=DieselGenerator(GensetParams()),
                            chopper=BrakingChopper(ChopperParams()))


def pack(soc=0.8, charge_limit=50e3, voltage=700.0):
    return signals.PackState(voltage_v=voltage, soc=soc, soc_estimated=soc, charge_power_limit_w=charge_limit,
                             discharge_power_limit_w=80e3)


def drive_to(target_m, speed_mps=2.5, task_id="t1"):
    return TaskCommand(TaskCommand.MODE_DRIVE, task_id, 0, target_m, 1, speed_mps)


def run(tasks, *, gradient=0.0, start_m=0.0, vehicle=VehicleParams(), pk=None, drive_states=None):
    """Step supervisor, drive and vehicle ``len(tasks)`` times; per step (position, speed, command, flow,
    supervisor state). ``drive_states``: a list that gets the drive's outputs."""
    sup = make()
    drv = TractionDrive(DriveParams())
    veh = VehicleDynamics(vehicle, TrackParams(gradient_permille=gradient))
    pk = pack() if pk is None else pk
    s_sup, s_drv, s_veh = sup.initial_state(), drv.initial_state(), VehicleState(position_m=start_m)
    cmd, _, _ = sup.initial_output(s_sup)
    drive_state = drv.initial_output(s_drv)
    odom = veh.initial_output(s_veh)
    rows = []
    for task in tasks:
        s_sup, (cmd_n, flow, _) = sup.step(s_sup, odometry=odom, pack=pk, dt_s=DT, task=task)
        assert cmd_n.direction == sup.drive_direction(s_sup)
        assert flow.charger_power_w == sup.charger_power_w(s_sup)
        s_drv, drive_n = drv.step(s_drv, drive_command=cmd, odometry=odom, pack=pk, dt_s=DT)
        s_veh, odom_n = veh.step(s_veh, drive_state=drive_state, dt_s=DT)
        cmd, drive_state, odom = cmd_n, drive_n, odom_n
        if drive_states is not None:
            drive_states.append(drive_state)
        rows.append((odom.position_m, odom.speed_mps, cmd, flow, s_sup))
    return sup, rows


def steps(task, seconds):
    return [task] * int(round(seconds / DT))


@pytest.mark.parametrize("gradient", [0.0, 35.0, -35.0])
def test_drives_forward_to_the_chainage_and_stops_there_held(gradient):
    _, rows = run(steps(drive_to(150.0), 150.0), gradient=gradient)
    position, speed, cmd, _, state = rows[-1]
    assert abs(position - 150.0) <= FLEET_ARRIVAL_M
    assert max(s for _, s, *_ in rows) == pytest.approx(2.5, abs=0.1)
    # Held for the last 20 s: standing, the holding brake requested, not a centimetre of creep.
    tail = rows[-200:]
    assert all(abs(s) < 1e-6 for _, s, *_ in tail)
    assert tail[-1][0] - tail[0][0] == pytest.approx(0.0, abs=1e-6)
    assert cmd.torque_request_nm == -make().params.hold_torque_nm
    assert state.task.leg_profile is None and state.task.gear == 1.0


@pytest.mark.parametrize("gradient", [0.0, 35.0, -35.0])
def test_drives_backwards_to_the_chainage_with_negative_reference_and_torque(gradient):
    drive_states = []
    _, rows = run(steps(drive_to(20.0), 150.0), gradient=gradient, start_m=100.0, drive_states=drive_states)
    position, speed, cmd, _, state = rows[-1]
    assert abs(position - 20.0) <= FLEET_ARRIVAL_M
    assert min(s for _, s, *_ in rows) == pytest.approx(-2.5, abs=0.1)
    # Never forward: not a positive speed, not a step ahead.
    assert all(s <= 0.0 for _, s, *_ in rows)
    positions = [100.0] + [p for p, *_ in rows]
    assert all(b <= a for a, b in zip(positions, positions[1:]))
    refs = [flow.speed_reference_mps for *_, flow, _ in rows]
    assert min(refs) == pytest.approx(-2.5) and max(refs) == 0.0
    # Accelerating backwards the request is negative, but downhill backwards (+35 permille) gravity
    # accelerates more than 0.27 m/s2 and the request brakes (positive); held at the end in reverse,
    # with a positive brake.
    assert (rows[50][2].torque_request_nm < 0.0) == (gradient <= 0.0)
    assert state.task.gear == -1.0 and cmd.torque_request_nm == make().params.hold_torque_nm
    assert cmd.direction == -1
    assert all(abs(s) < 1e-6 for _, s, *_ in rows[-200:])
    # The drive is in reverse from the first leg command on and passes the gear to the vehicle.
    assert drive_states[0].direction == 1 and all(d.direction == -1 for d in drive_states[2:])
    if gradient <= 0.0:
        assert drive_states[50].tractive_force_n < 0.0                 # pushing backwards


def test_brakes_backwards_with_regeneration():
    # Braking while moving backwards: a positive request, regeneration allowed, within the limit.
    drive_states = []
    _, rows = run(steps(drive_to(20.0), 80.0), start_m=100.0, drive_states=drive_states)
    braking = [(s, cmd, flow) for _, s, cmd, flow, _ in rows if cmd.torque_request_nm > 0.0 and s < -0.5]
    assert braking and all(flow.regen_enabled and cmd.regen_power_limit_w > 0.0 for _, cmd, flow in braking)
    assert min(d.dc_power_w for d in drive_states) < -5e3              # returned to the bus


@pytest.mark.parametrize("gradient", [0.0, 35.0])
def test_backwards_then_forward_changes_gear_at_standstill(gradient):
    tasks = steps(drive_to(20.0), 80.0) + steps(drive_to(60.0, task_id="t2"), 60.0)
    drive_states = []
    _, rows = run(tasks, gradient=gradient, start_m=100.0, drive_states=drive_states)
    assert abs(rows[799][0] - 20.0) <= FLEET_ARRIVAL_M and abs(rows[-1][0] - 60.0) <= FLEET_ARRIVAL_M
    assert rows[-1][4].task.gear == 1.0 and rows[-1][2].direction == 1
    # The gear changes only while the vehicle stands.
    for k in range(1, len(drive_states)):
        if drive_states[k].direction != drive_states[k - 1].direction:
            assert abs(rows[k - 1][1]) < 1e-6, k


@pytest.mark.parametrize("mode", [TaskCommand.MODE_HOLD, TaskCommand.MODE_IDLE])
def test_holds_on_plus_35_permille_without_rolling(mode):
    # Without the vehicle's rollback protection: the supervisor's holding brake alone holds it.
    vehicle = VehicleParams(rollback_protection=False)
    _, rows = run(steps(TaskCommand(mode), 300.0), gradient=35.0, start_m=50.0, vehicle=vehicle)
    assert all(p == 50.0 and s == 0.0 for p, s, *_ in rows)
    assert all(cmd.torque_request_nm == -make().params.hold_torque_nm for _, _, cmd, _, _ in rows)


def test_cancel_mid_drive_stops_and_holds():
    tasks = steps(drive_to(500.0), 40.0) + steps(TaskCommand(TaskCommand.MODE_HOLD, "t1"), 60.0)
    _, rows = run(tasks, gradient=35.0)
    at_cancel = rows[399][0]
    assert rows[399][1] > 2.0                                          # cruising when cancelled
    assert all(abs(s) < 1e-6 for _, s, *_ in rows[-300:])
    assert rows[-1][0] - at_cancel < 2.5 ** 2 / (2 * 0.5) + 3.0         # a service-brake stop, then held
    assert rows[-1][0] == rows[-300][0]


def test_work_load_appears_on_the_bus():
    work = TaskCommand(TaskCommand.MODE_WORK, "w", 1, 42.0, 0, 0.0, 7000.0)
    _, rows = run(steps(work, 10.0), start_m=42.0)
    for position, speed, cmd, flow, _ in rows:
        assert flow.equipment_power_w == 7000.0 and flow.aux_power_w == 1000.0
        assert signals.bus_demand_w(signals.DriveState(), flow) == 8000.0
        assert cmd.torque_request_nm == -make().params.hold_torque_nm and position == 42.0
    _, rows = run(steps(TaskCommand(TaskCommand.MODE_HOLD), 1.0))
    assert rows[-1][3].equipment_power_w == 0.0


@pytest.mark.parametrize("charge_limit, expected", [
    (50e3, 20.2e3),            # the charger's rating
    (5e3, 5e3 + 1000.0),       # what the pack takes plus the aux load (raps_fleet.chargers.Charger)
    (0.0, 1000.0),
])
def test_charge_request_appears(charge_limit, expected):
    sup = make()
    charge = TaskCommand(TaskCommand.MODE_CHARGE, "c", 0, 0.0, 0, 0.0, 0.0, "depot", 20.2e3)
    state, (cmd, flow, phase) = sup.step(sup.initial_state(), odometry=signals.Odometry(),
                                         pack=pack(charge_limit=charge_limit), dt_s=DT, task=charge)
    assert sup.charger_power_w(state) == pytest.approx(expected)
    assert cmd.torque_request_nm == -sup.params.hold_torque_nm and flow.equipment_power_w == 0.0
    assert phase.kind == signals.MissionPhase.KIND_WORK_STOP and phase.name == "charge" and not phase.finished
    # Not while moving (the plug is in only at standstill), and nothing without a task.
    moving, _ = sup.step(sup.initial_state(), odometry=signals.Odometry(speed_mps=1.0), pack=pack(), dt_s=DT,
                         task=charge)
    assert sup.charger_power_w(moving) == 0.0
    idle, _ = sup.step(sup.initial_state(), odometry=signals.Odometry(), pack=pack(), dt_s=DT)
    assert sup.charger_power_w(idle) == 0.0 and idle.task is None


@pytest.mark.parametrize("voltage_limit_v, limited", [(728.0, False), (691.0, True)])
def test_charging_closed_loop_charges_the_real_pack_within_its_limit(voltage_limit_v, limited):
    """CHARGE with the real battery: PowerFlow.charger_power_w feeds the bus, the pack takes the rest; near
    its charge voltage ceiling (about 5 kW of charge at SOC 0.5 with a 691 V ceiling) the charger is held to it."""
    from raps_bms.battery_pack import BatteryParams
    from raps_bms.bms import Bms, BmsParams
    sup = make()
    bms = Bms(BatteryParams(initial_soc=0.5), BmsParams(charge_voltage_limit_v=voltage_limit_v))
    s_sup, s_bms = sup.initial_state(), bms.initial_state()
    pk = bms.initial_output(s_bms)
    _, flow, _ = sup.initial_output(s_sup)
    charge = TaskCommand(TaskCommand.MODE_CHARGE, "c", 0, 0.0, 0, 0.0, 0.0, "depot", 20.2e3)
    idle = signals.DriveState()
    flows, packs = [], []
    for _ in range(600):
        s_sup, (_, flow_n, _) = sup.step(s_sup, odometry=signals.Odometry(), pack=pk, dt_s=DT, task=charge)
        s_bms, pk = bms.step(s_bms, drive_state=idle, power_flow=flow, dt_s=DT)
        flow = flow_n
        flows.append(flow)
        packs.append(pk)
    assert flows[-1].charger_power_w == pytest.approx(min(20.2e3, packs[-2].charge_power_limit_w + 1000.0))
    assert (flows[-1].charger_power_w < 20.2e3) == limited
    assert packs[-1].soc > packs[0].soc
    # The pack at k serves the bus demand of k-1: loads minus the charger. The charger follows the limit
    # the pack published a step before the pack applies its own; while that limit falls (near the
    # voltage ceiling) the difference, under 0.5 %, is left for the chopper.
    for k in range(1, len(packs)):
        assert packs[k].bus_demand_w == pytest.approx(1000.0 - flows[k - 1].charger_power_w)
        assert packs[k].rejected_power_w <= (5e-3 if limited else 1e-9) * flows[k - 1].charger_power_w
        assert packs[k].unserved_power_w == 0.0


def test_a_running_genset_covers_only_what_the_charger_leaves():
    sup = make()
    charge = TaskCommand(TaskCommand.MODE_CHARGE, "c", 0, 0.0, 0, 0.0, 0.0, "plug_in", 3390.0)
    state, (_, flow, _) = sup.step(sup.initial_state(), odometry=signals.Odometry(),
                                   pack=pack(soc=0.25, charge_limit=8000.0), dt_s=DT, task=charge)
    assert flow.genset_on and sup.charger_power_w(state) == 3390.0
    assert flow.genset_power_w == pytest.approx(8000.0 + 1000.0 - 3390.0)


def test_withheld_traction_holds_a_drive_task():
    sup = make()
    _, (cmd, _, _) = sup.step(sup.initial_state(), odometry=signals.Odometry(), pack=pack(soc=0.2), dt_s=DT,
                              task=drive_to(100.0))
    assert cmd.torque_request_nm == -sup.params.hold_torque_nm


def test_a_target_within_the_arrival_distance_needs_no_leg():
    sup = make()
    state, (cmd, _, _) = sup.step(sup.initial_state(), odometry=signals.Odometry(position_m=10.0), pack=pack(),
                                  dt_s=DT, task=drive_to(10.0 + 0.9 * TASK_ARRIVAL_M))
    assert state.task.leg_profile is None and cmd.torque_request_nm == -sup.params.hold_torque_nm


def test_a_task_leaves_the_mission_where_it_is():
    sup = make()
    state = sup.initial_state()
    for _ in range(20):
        state, _ = sup.step(state, odometry=signals.Odometry(), pack=pack(), dt_s=DT,
                            task=TaskCommand(TaskCommand.MODE_HOLD))
    assert (state.phase_index, state.elapsed_s) == (0, 0.0)


@pytest.mark.parametrize("cls", [signals.TaskCommand, TaskFollowState, SupervisorState], ids=lambda c: c.__name__)
def test_written_out_init_is_the_one_dataclass_would_generate(cls):
    """As tests/test_engine.py checks the other per-step classes (on the source tree)."""
    if not hasattr(cls.__init__, "__code__"):
        pytest.skip("compiled by mypyc: its __init__ has no inspectable signature")
    fields = dataclasses.fields(cls)
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    assert [p.name for p in params] == [f.name for f in fields]
    for p, f in zip(params, fields):
        assert p.annotation == f.type, f.name
        default = f.default
        assert p.default == default or (isinstance(default, float) and math.isnan(default)
                                        and math.isnan(p.default)), f.name
