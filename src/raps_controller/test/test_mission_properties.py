"""Whole-vehicle properties over random missions, gradients or tracks, start SOCs and parameters (hypothesis).

The five components are stepped here in Jacobi lockstep exactly as raps_bringup's engine steps them
(docs/DESIGN.md), so these properties hold the models to account without the engine's machinery:
- the vehicle never moves against its commanded (forward) direction;
- the DC bus balances at every step (pack + genset = drive + loads + chopper + unabsorbed - unserved);
- SOC, true and estimated, stays in [0, 1];
- the bus voltage stays inside the pack's window, or at the chopper threshold with the pack cut off;
- the genset starts no more often than its minimum on and off times allow;
- every run ends its mission, completed or not, and says which (raps_analysis.mission_outcome).
"""
import dataclasses
import functools
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import Phase as HypothesisPhase
from hypothesis import strategies as st

from raps_analysis import mission_outcome
from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import Bms, BmsParams
from raps_controller.loads import LoadParams, Loads
from raps_controller.mission import (KIND_EQUIPMENT, KIND_TRACTION, KIND_WORK_STOP, Mission, Phase)
from raps_controller.supervisor import EnergySupervisor, SupervisorParams
from raps_controller.track import Track
from raps_core import signals
from raps_plant.braking_chopper import BrakingChopper, ChopperParams
from raps_plant.diesel_generator import DieselGenerator, GensetParams
from raps_plant.traction_drive import DriveParams, TractionDrive
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams

SETTINGS = settings(max_examples=12, deadline=None, derandomize=True, database=None,
                    phases=(HypothesisPhase.explicit, HypothesisPhase.generate),
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
ROW = (("drive_command", signals.DriveCommand), ("power_flow", signals.PowerFlow),
       ("mission_phase", signals.MissionPhase), ("drive_state", signals.DriveState),
       ("odometry", signals.Odometry), ("pack", signals.PackState), ("chopper", signals.ChopperState))


def simulate(mission, *, dt_s, battery, bms, supervisor, max_steps=20000):
    """The engine's loop (raps_bringup.run.inprocess_engine.simulate): series of "<signal>.<field>" arrays."""
    track = TrackParams(**{k: tuple(v) if isinstance(v, (list, tuple)) else v
                           for k, v in mission.track_parameters().items()})
    genset, chopper_model = DieselGenerator(GensetParams()), BrakingChopper(ChopperParams())
    sup = EnergySupervisor(supervisor, mission=mission, loads=Loads(LoadParams(aux_power_w=1883.0)),
                           vehicle=VehicleParams(), drive=DriveParams(), genset=genset, chopper=chopper_model)
    drv, veh, bat, chp = TractionDrive(DriveParams()), VehicleDynamics(VehicleParams(), track), Bms(battery, bms), \
        chopper_model
    s_sup, s_drv, s_veh, s_bat, s_chp = (sup.initial_state(), drv.initial_state(), veh.initial_state(),
                                         bat.initial_state(), chp.initial_state())
    cmd, flow, phase = sup.initial_output(s_sup)
    drive, odom, pack, chop = (drv.initial_output(s_drv), veh.initial_output(s_veh), bat.initial_output(s_bat),
                               chp.initial_output(s_chp))
    rows = [(cmd, flow, phase, drive, odom, pack, chop)]
    while not phase.finished and len(rows) <= max_steps:
        s_sup, (cmd_n, flow_n, phase) = sup.step(s_sup, odometry=odom, pack=pack, dt_s=dt_s)
        s_drv, drive_n = drv.step(s_drv, drive_command=cmd, odometry=odom, pack=pack, dt_s=dt_s)
        s_veh, odom_n = veh.step(s_veh, drive_state=drive, dt_s=dt_s)
        s_bat, pack_n = bat.step(s_bat, drive_state=drive, power_flow=flow, dt_s=dt_s)
        s_chp, chop = chp.step(s_chp, power_flow=flow, pack=pack_n, dt_s=dt_s)
        cmd, flow, drive, odom, pack = cmd_n, flow_n, drive_n, odom_n, pack_n
        rows.append((cmd, flow, phase, drive, odom, pack, chop))
    series = {}
    for (name, cls), column in zip(ROW, zip(*rows)):
        for f in dataclasses.fields(cls):
            values = [getattr(obj, f.name) for obj in column]
            series[f"{name}.{f.name}"] = (np.array(values, dtype=object) if isinstance(values[0], str)
                                          else np.array(values, dtype=float))
    series["time_s"] = np.arange(len(rows)) * dt_s
    return series


@dataclasses.dataclass(frozen=True)
class Case:
    runs: tuple                  # (speed_mps, distance_m) of each traction phase
    stand_s: float               # a standing phase after each run
    gradients: tuple             # one: constant; more: a track, segments of 40 m
    dt_s: float
    initial_soc: float
    genset: bool
    bias_a: float
    contactor_open_s: float      # negative: never

    def mission(self):
        phases = []
        for n, (speed, distance) in enumerate(self.runs):
            phases.append(Phase(KIND_TRACTION, f"run {n}", speed_mps=speed, distance_m=distance))
            phases.append(Phase(KIND_EQUIPMENT if n % 2 else KIND_WORK_STOP, f"stand {n}", duration_s=self.stand_s))
        if len(self.gradients) == 1:
            return Mission("prop", tuple(phases), self.gradients[0])
        track = Track("prop", tuple(40.0 * i for i in range(len(self.gradients))), self.gradients,
                      tuple(10.0 / 3.6 for _ in self.gradients))
        return Mission("prop", tuple(phases), self.gradients[0], track=track)


cases = st.builds(
    Case,
    runs=st.lists(st.tuples(st.sampled_from([0.8, 1.5, 2.5]), st.floats(5.0, 60.0).map(lambda d: round(d, 2))),
                  min_size=1, max_size=3).map(tuple),
    stand_s=st.sampled_from([2.0, 15.0]),
    gradients=st.lists(st.sampled_from([-60.0, -35.0, -10.0, 0.0, 10.0, 35.0, 60.0]), min_size=1,
                       max_size=4).map(tuple),
    dt_s=st.sampled_from([0.1, 0.5]),
    initial_soc=st.sampled_from([0.205, 0.215, 0.225, 0.5, 0.95, 1.0]),
    genset=st.booleans(),
    bias_a=st.sampled_from([-5.0, 0.0, 5.0]),
    contactor_open_s=st.sampled_from([-1.0, -1.0, 20.0]))

SUPERVISOR = SupervisorParams(genset_min_on_s=20.0, genset_min_off_s=10.0, stranded_timeout_s=10.0,
                              traction_timeout_s=60.0)


@functools.lru_cache(maxsize=64)
def run(case):
    supervisor = SUPERVISOR if case.genset else dataclasses.replace(SUPERVISOR, genset_power_w=0.0)
    mission = case.mission()
    series = simulate(mission, dt_s=case.dt_s, battery=BatteryParams(initial_soc=case.initial_soc),
                      bms=BmsParams(current_bias_a=case.bias_a, contactor_open_time_s=case.contactor_open_s),
                      supervisor=supervisor)
    return mission, series


@SETTINGS
@given(cases)
def test_the_vehicle_never_moves_against_its_commanded_direction(case):
    _, s = run(case)
    assert np.min(s["odometry.speed_mps"]) >= -0.01
    assert np.min(np.diff(s["odometry.position_m"])) >= -0.01 * case.dt_s


@SETTINGS
@given(cases)
def test_the_bus_balances_at_every_step(case):
    _, s = run(case)
    unabsorbed = np.maximum(s["pack.rejected_power_w"] - s["chopper.power_w"], 0.0)
    lhs = s["pack.power_w"][1:] + s["power_flow.genset_power_w"][:-1]
    rhs = (s["drive_state.dc_power_w"][:-1] + s["power_flow.aux_power_w"][:-1] + s["power_flow.equipment_power_w"][:-1]
           + s["chopper.power_w"][1:] + unabsorbed[1:] - s["pack.unserved_power_w"][1:])
    assert np.all(np.abs(lhs - rhs) <= 1e-6 * (np.abs(lhs) + np.abs(rhs)) + 1e-6)


@SETTINGS
@given(cases)
def test_soc_true_and_estimated_stay_in_0_1(case):
    _, s = run(case)
    for key in ("pack.soc", "pack.soc_estimated"):
        assert np.all((s[key] >= 0.0) & (s[key] <= 1.0))
    assert np.min(s["pack.soc"]) >= BmsParams().soc_min - 1e-9 or case.initial_soc < BmsParams().soc_min


@SETTINGS
@given(cases)
def test_the_bus_voltage_stays_in_the_pack_window_or_at_the_chopper_threshold(case):
    _, s = run(case)
    v = s["pack.voltage_v"]
    cut_off = (s["pack.discharge_power_limit_w"] == 0.0) & (s["pack.charge_power_limit_w"] == 0.0) & (v == 728.0)
    in_window = (v >= BatteryParams().min_voltage_v - 0.5) & (v <= BmsParams().charge_voltage_limit_v + 0.5)
    assert np.all(in_window | cut_off)


@SETTINGS
@given(cases)
def test_genset_starts_are_bounded_by_its_minimum_times(case):
    _, s = run(case)
    span_s = s["time_s"][-1]
    bound = 1 + span_s / (SUPERVISOR.genset_min_on_s + SUPERVISOR.genset_min_off_s)
    assert mission_outcome.genset_starts(s) <= bound
    if not case.genset:
        assert mission_outcome.genset_starts(s) == 0


@SETTINGS
@given(cases)
def test_every_run_ends_its_mission_and_says_whether_it_was_completed(case):
    mission, s = run(case)
    assert s["mission_phase.finished"][-1] == 1.0
    out = mission_outcome.outcome(s, case.dt_s, mission)
    assert out["mission_completed"] == (out["mission_outcome"] == "mission completed"
                                        or out["mission_outcome"].startswith("mission completed;"))
    if out["mission_completed"]:
        planned = sum(d for _, d in case.runs)
        assert s["odometry.position_m"][-1] >= planned - mission_outcome.COMPLETION_TOLERANCE_M * len(case.runs)
    else:
        assert out["distance_shortfall_m"] > 0.0 or mission_outcome.aborted(s)
    assert math.isfinite(out["unserved_energy_kwh"]) and out["unserved_energy_kwh"] >= 0.0


def test_a_run_withheld_at_the_soc_floor_resumes_after_the_recharge_and_reaches_its_target():
    """At 22.2 % the first run takes the estimate under the 22 % floor: the vehicle is braked and held
    on the +35 permille grade, the genset recharges it to soc_resume, a new leg covers the rest."""
    mission = Mission("floor", (Phase(KIND_TRACTION, "run", speed_mps=2.5, distance_m=120.0),
                                Phase(KIND_WORK_STOP, "stand", duration_s=5.0)), 35.0)
    s = simulate(mission, dt_s=0.1, battery=BatteryParams(initial_soc=0.2215), bms=BmsParams(current_bias_a=0.0),
                 supervisor=SupervisorParams())
    withheld = s["pack.soc_estimated"] <= SupervisorParams().soc_min
    assert np.any(withheld) and np.min(s["odometry.speed_mps"]) >= -1e-9
    stops = np.flatnonzero((s["odometry.speed_mps"][1:] == 0.0) & (s["odometry.speed_mps"][:-1] > 0.0))
    assert len(stops) >= 2          # held on the way, then stopped at the end
    out = mission_outcome.outcome(s, 0.1, mission)
    assert out["mission_completed"] and out["genset_starts"] == 1
    assert abs(s["odometry.position_m"][-1] - 120.0) < mission_outcome.COMPLETION_TOLERANCE_M


def test_a_track_gives_the_gradient_at_the_position_and_caps_the_speed_at_its_limits():
    """Flat then +30 permille from 50 m, 5 km/h on the first 30 m; a run to chainage 120 m: the
    gradient the vehicle reports follows its position, the leg runs at the lowest limit on the way."""
    track = Track("t", (0.0, 30.0, 50.0), (0.0, 0.0, 30.0), (5.0 / 3.6, 20.0 / 3.6, 20.0 / 3.6))
    mission = Mission("t", (Phase(KIND_TRACTION, "run", speed_mps=2.5, to_chainage_m=120.0),), 0.0, track=track)
    s = simulate(mission, dt_s=0.1, battery=BatteryParams(), bms=BmsParams(), supervisor=SupervisorParams())
    x, g = s["odometry.position_m"], s["odometry.gradient_permille"]
    assert np.all(g[x < 50.0] == 0.0) and np.all(g[x >= 50.0] == 30.0)
    assert np.max(s["power_flow.speed_reference_mps"]) == np.float64(5.0 / 3.6)
    assert np.max(s["odometry.speed_mps"]) <= 5.0 / 3.6 * 1.05
    assert abs(x[-1] - 120.0) < mission_outcome.COMPLETION_TOLERANCE_M
    assert s["mission_phase.target_distance_m"][-2] == np.float64(120.0)
