"""The fleet interface of a seed-000 service vehicle without ROS: its task forecast against the live
vehicle it forecasts, refusals, the factsheet, and a VDA 5050 order driven by the live vehicle's model
(drive, work, charge), every message schema-valid (tests/test_live_service.py runs the node graph)."""
from __future__ import annotations

import pytest

from raps_core import signals
from raps_core.parameters import from_mapping
from raps_service import components, node_parameters
from raps_service.service_config import load_config

from raps_fleet import vda5050
from raps_fleet.fleet_config import default_fleet_file, load_fleet_setup, service_fleet_file
from raps_fleet.interface import ManagedVehicle
from raps_fleet.service_forecast import SECTIONS, ServiceForecaster, ServiceVehicleModel
from raps_fleet.task_manager import TaskManager
from raps_fleet.tasks import MODE_CHARGE, Observation, TaskStep, plan_task
from raps_fleet.vda5050_agent import Vda5050Agent

VEHICLES = ["service_van", "service_truck_pto"]


def sections_of(vehicle: str) -> dict:
    raw = node_parameters.sections(load_config(vehicle))
    return {k: from_mapping(c, raw[k], prefix=k + ".") if k in raw else c()
            for k, c in {**SECTIONS, **components.LIVE_VEHICLE_SECTIONS}.items()}


@pytest.fixture(scope="module", params=VEHICLES)
def vehicle(request):
    params = sections_of(request.param)
    model = ServiceVehicleModel.from_params(request.param, params)
    return request.param, params, ServiceForecaster(model)


def fleet():
    setup = load_fleet_setup(default_fleet_file())
    tasks = load_fleet_setup(service_fleet_file()).params
    return setup.track, setup.chargers, tasks


def test_a_forecast_drive_takes_the_steps_the_live_vehicle_drives(vehicle):
    name, params, forecaster = vehicle
    live = components.live_vehicle(params, 1.0)
    command = signals.TaskCommand(mode=signals.TaskCommand.MODE_DRIVE, task_id="t", target_chainage_m=900.0,
                                  direction=1, speed_mps=25.0)
    state, moving = live.initial_state(), 0
    for _ in range(200):
        state, (now, _, odom) = live.step(state, task=command, dt_s=1.0)
        moving += now.speed_mps > 0.0
    leg = forecaster.drive(0.0, 900.0, 25.0)
    assert odom.position_m == pytest.approx(900.0, abs=1e-6) and leg.duration_s == moving
    # The engine drives the wheels; the pack runs the driving auxiliaries (seed 000's day loads).
    assert leg.energy_j == pytest.approx(params["day"].driving_aux_power_w * leg.duration_s)
    work = forecaster.stand(600.0, 1000.0)
    assert work.energy_j == pytest.approx((params["day"].work_site_aux_power_w + 1000.0) * 600.0)


def test_the_plan_refuses_what_the_pack_cannot_carry_and_charges_at_the_depot(vehicle):
    name, params, forecaster = vehicle
    track, chargers, tasks = fleet()
    kwargs = dict(forecaster=forecaster, chargers=chargers, track=track, params=tasks)
    plan = plan_task([TaskStep.drive(500.0, 12.0), TaskStep.work(600.0, 500.0), TaskStep.charge(0.9, "depot")],
                     start_m=0.0, start_soc=0.6, **kwargs)
    assert not plan.refusal and plan.soc_end == pytest.approx(0.9) and plan.end_m == 0.0
    heavy = plan_task([TaskStep.work(8 * 3600.0, 5000.0)], start_m=0.0, start_soc=0.6, **kwargs)
    assert "not enough energy" in heavy.refusal and f"SOC {forecaster.soc_floor:.2f}" in heavy.refusal
    fast = plan_task([TaskStep.drive(100.0, 29.0)], start_m=0.0, start_soc=0.6, **kwargs)
    assert "exceeds the vehicle's maximum 25.35 m/s" in fast.refusal


def test_the_factsheet_states_the_service_vehicle(vehicle, vda_validate):
    name, params, forecaster = vehicle
    _, _, tasks = fleet()
    headers = vda5050.Headers(vda5050.Identity("RAPS", name))
    message = forecaster.model.factsheet(headers, params=tasks, state_interval_s=1.0, visualization_interval_s=0.5)
    vda_validate("factsheet", message)
    assert message["typeSpecification"]["seriesName"].startswith("Service")
    assert message["physicalParameters"]["speedMax"] == 25.35
    assert any(v["value"] == name for v in message["vehicleConfig"]["versions"])
    assert "Table 3-1" in message["typeSpecification"]["seriesDescription"]


class LiveRig:
    """The live vehicle's model under a task manager: the task server's loop without ROS (the SOC from
    the forecaster's energy, the charger's net power in while plugged in)."""

    def __init__(self, name, params, forecaster, soc=0.7):
        track, chargers, tasks = fleet()
        self.manager = TaskManager(forecaster, chargers, track, tasks)
        self.live = components.live_vehicle(params, 1.0)
        self.state = self.live.initial_state()
        self.forecaster, self.soc, self.t = forecaster, soc, 0.0
        self.vehicle = ManagedVehicle(self.manager, self.observation(0.0))
        self.agent = Vda5050Agent(self.vehicle, vda5050.Identity("RAPS", name), track=track, chargers=chargers,
                                  model=forecaster.model, params=tasks)

    def observation(self, speed):
        return Observation(self.t, self.state.position_m, speed, self.soc)

    def step(self):
        command = signals.TaskCommand(**vars(self.vehicle.command))
        self.state, (_, _, odom) = self.live.step(self.state, task=command, dt_s=1.0)
        charge = (self.forecaster.charge_power_w(self.manager.chargers.get(command.charger_id))
                  if command.mode == MODE_CHARGE else -self.forecaster.aux_power_w)
        self.soc = self.forecaster.soc_after(self.soc, -charge * 1.0)
        self.t += 1.0
        self.vehicle.observe(self.observation(odom.speed_mps))


def test_a_vda5050_order_drives_works_and_charges_the_live_vehicle(vehicle, vda_validate):
    name, params, forecaster = vehicle
    rig = LiveRig(name, params, forecaster)
    track = rig.agent.track

    def node(node_id, chainage_m, sequence_id, actions=()):
        pose = track.pose_at(chainage_m)
        return {"nodeId": node_id, "sequenceId": sequence_id, "released": True,
                "nodePosition": {"x": pose.x_m, "y": pose.y_m, "mapId": track.map_id}, "actions": list(actions)}
    header = {"headerId": 0, "timestamp": "2026-12-24T10:00:00.00Z", "version": "2.1.0", "manufacturer": "RAPS",
              "serialNumber": name}
    work = {"actionId": "w", "actionType": "work", "blockingType": "HARD",
            "actionParameters": [{"key": "duration", "value": 30.0}, {"key": "equipmentPower", "value": 500.0}]}
    charge = {"actionId": "c", "actionType": "startCharging", "blockingType": "HARD",
              "actionParameters": [{"key": "targetBatteryCharge", "value": 75.0}]}
    rig.agent.handle("order", {**header, "orderId": "o", "orderUpdateId": 0,
                               "nodes": [node("n0", 0.0, 0), node("n1", 300.0, 2, [work]), node("n2", 0.0, 4, [charge])],
                               "edges": [{"edgeId": "a", "sequenceId": 1, "released": True, "startNodeId": "n0",
                                          "endNodeId": "n1", "maxSpeed": 15.0, "actions": []},
                                         {"edgeId": "b", "sequenceId": 3, "released": True, "startNodeId": "n1",
                                          "endNodeId": "n2", "actions": []}]})
    states = []
    for i in range(600):
        rig.step()
        rig.agent.sync()
        states.append(rig.agent.state_message())
        if not states[-1]["nodeStates"] and {a["actionStatus"] for a in states[-1]["actionStates"]} == {"FINISHED"}:
            break
    final = states[-1]
    for state in states[::25] + [final]:
        vda_validate("state", state)
    assert not final["errors"] and final["lastNodeId"] == "n2" and final["batteryState"]["batteryCharge"] >= 75.0
    assert any(s["batteryState"]["charging"] for s in states) and max(s["velocity"]["vx"] for s in states) <= 15.0
    assert max(s["agvPosition"]["x"] for s in states) == pytest.approx(300.0, abs=0.01)



def test_instant_charging_at_the_depot_and_an_order_to_charge_where_no_charger_is(vehicle, vda_validate):
    name, params, forecaster = vehicle
    rig = LiveRig(name, params, forecaster, soc=0.5)
    header = {"headerId": 1, "timestamp": "2026-12-24T10:00:00.00Z", "version": "2.1.0", "manufacturer": "RAPS",
              "serialNumber": name}
    rig.agent.handle("instantActions", {**header, "actions": [
        {"actionId": "i1", "actionType": "startCharging", "blockingType": "HARD",
         "actionParameters": [{"key": "targetBatteryCharge", "value": 52.0}]}]})
    for _ in range(5):
        rig.step()
        rig.agent.sync()
    state = rig.agent.state_message()
    vda_validate("state", state)
    assert state["batteryState"]["charging"] and {a["actionId"]: a["actionStatus"] for a in state["actionStates"]} \
        == {"i1": "FINISHED"}
    # No charger 2 m from a node at 500 m: the order is refused with an orderError saying so.
    pose = rig.agent.track.pose_at(500.0)
    charge = {"actionId": "c", "actionType": "startCharging", "blockingType": "HARD", "actionParameters": []}
    nodes = [{"nodeId": "a", "sequenceId": 0, "released": True, "actions": [],
              "nodePosition": {"x": 0.0, "y": 0.0, "mapId": rig.agent.track.map_id}},
             {"nodeId": "b", "sequenceId": 2, "released": True, "actions": [charge],
              "nodePosition": {"x": pose.x_m, "y": pose.y_m, "mapId": rig.agent.track.map_id}}]
    rig.agent.handle("order", {**header, "headerId": 2, "orderId": "far", "orderUpdateId": 0, "nodes": nodes,
                               "edges": [{"edgeId": "ab", "sequenceId": 1, "released": True, "startNodeId": "a",
                                          "endNodeId": "b", "actions": []}]})
    state = rig.agent.state_message()
    vda_validate("state", state)
    errors = [e for e in state["errors"] if e["errorType"] == "orderError"]
    assert errors and "charger" in errors[0]["errorDescription"]
