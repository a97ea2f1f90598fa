"""Each hostile message answered with a VDA 5050 error while the vehicle keeps running.

The payloads go in as bytes (as the broker hands them over) through ``Vda5050Agent.receive``; after
each one the state validates against the official schema, names the error, and a good order is still
accepted and driven to its end.
"""
from __future__ import annotations

import json

import pytest

from raps_fleet import vda5050
from raps_fleet.standin import StandinFleetVehicle
from raps_fleet.task_manager import TaskManager
from raps_fleet.vda5050_agent import Vda5050Agent
from raps_fleet.vda5050_inbound import Limits, nesting_depth

IDENTITY = vda5050.Identity("RAPS", "apla-1")
DT = 0.5


def header(n=0, manufacturer="RAPS", serial="apla-1"):
    return {"headerId": n, "timestamp": "2026-12-13T10:00:00.00Z", "version": "2.1.0",
            "manufacturer": manufacturer, "serialNumber": serial}


def node(node_id, x, sequence_id, actions=()):
    return {"nodeId": node_id, "sequenceId": sequence_id, "released": True, "actions": list(actions),
            "nodePosition": {"x": x, "y": 0.0, "mapId": "site"}}


def good_order(order_id="ok", x_m=120.0, n=1):
    return {**header(n), "orderId": order_id, "orderUpdateId": 0, "nodes": [node("a", 0.0, 0), node("b", x_m, 2)],
            "edges": [{"edgeId": "a-b", "sequenceId": 1, "released": True, "startNodeId": "a", "endNodeId": "b",
                       "actions": [], "maxSpeed": 5.0}]}


class Vehicle:
    def __init__(self, validate, limits=None):
        self.validate = validate
        manager = TaskManager()
        self.vehicle = StandinFleetVehicle(manager, position_m=0.0, soc=0.8)
        self.agent = Vda5050Agent(self.vehicle, IDENTITY, track=manager.track, chargers=manager.chargers,
                                  model=manager.forecaster.model, params=manager.params, limits=limits)

    def receive(self, topic_name, payload):
        self.agent.receive(topic_name, payload if isinstance(payload, bytes) else json.dumps(payload).encode())
        self.agent.sync()
        state = self.agent.state_message()
        self.validate("state", state)
        assert not self.agent.fault, self.agent.fault
        return state

    def still_runs(self, order_id="ok"):
        """A good order after the hostile one is accepted and finished."""
        state = self.receive("order", good_order(order_id))
        assert state["orderId"] == order_id, state["errors"]
        for _ in range(2000):
            self.vehicle.advance(DT)
            self.agent.sync()
            state = self.agent.state_message()
            if state["lastNodeId"] == "b" and not state["nodeStates"] and not state["driving"]:
                return state
        raise AssertionError(f"order {order_id} did not finish: {state}")


def only_error(state, error_type="validationError"):
    found = [e for e in state["errors"] if e["errorType"] == error_type]
    assert found, state["errors"]
    return found[-1]


def refs(error):
    return {r["referenceKey"]: r["referenceValue"] for r in error["errorReferences"]}


@pytest.mark.parametrize("max_speed", ["fast", None, [], {"v": 1}, True])
def test_max_speed_of_the_wrong_type(vda_validate, max_speed):
    v = Vehicle(vda_validate)
    message = good_order("bad")
    message["edges"][0]["maxSpeed"] = max_speed
    state = v.receive("order", message)
    error = only_error(state)
    assert state["orderId"] == "" and refs(error)["field"] == "edges/0/maxSpeed"
    assert refs(error)["topic"] == "order" and refs(error)["headerId"] == "1"
    v.still_runs()


@pytest.mark.parametrize("deviation", ["wide", None])
def test_allowed_deviation_of_the_wrong_type(vda_validate, deviation):
    v = Vehicle(vda_validate)
    message = good_order("bad")
    message["nodes"][0]["nodePosition"]["allowedDeviationXY"] = deviation
    error = only_error(v.receive("order", message))
    assert refs(error)["field"] == "nodes/0/nodePosition/allowedDeviationXY"
    v.still_runs()


@pytest.mark.parametrize("constant", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_numbers_that_are_not_finite(vda_validate, constant):
    v = Vehicle(vda_validate)
    text = json.dumps(good_order("bad")).replace('"x": 120.0', f'"x": {constant}')
    text = text.replace('"y": 0.0, "mapId"', f'"y": 0.0, "allowedDeviationXY": {constant}, "mapId"', 1)
    assert constant in text
    error = only_error(v.receive("order", text.encode()))
    assert "not JSON" in error["errorDescription"] and "finite" in error["errorDescription"]
    v.still_runs()


@pytest.mark.parametrize("size", [400_000, 100_000, 13])
def test_nested_brackets(vda_validate, size):
    v = Vehicle(vda_validate)
    payload = b"[" * (size // 2) + b"]" * (size // 2)
    error = only_error(v.receive("order", payload))
    if size > Limits().max_message_bytes:
        assert "bytes, more than" in error["errorDescription"]
    elif size // 2 > Limits().max_depth:
        assert "levels deep" in error["errorDescription"]
    else:
        assert "not a JSON object" in error["errorDescription"]
    v.still_runs()


def test_depth_is_counted_outside_strings():
    assert nesting_depth(b'{"a": "[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\\"[[[[", "b": [[1]]}') == 3
    assert nesting_depth(json.dumps(good_order()).encode()) == 4


@pytest.mark.parametrize("manufacturer,serial", [("RAPS", "apla-2"), ("Other", "apla-1")])
def test_a_message_for_another_vehicle_is_not_executed(vda_validate, manufacturer, serial):
    v = Vehicle(vda_validate)
    message = {**good_order("theirs"), **header(3, manufacturer, serial)}
    error = only_error(v.receive("order", message))
    assert "not to this vehicle RAPS/apla-1" in error["errorDescription"]
    assert refs(error)["serialNumber"] == serial and refs(error)["headerId"] == "3"
    state = v.receive("instantActions", {**header(4, manufacturer, serial),
                                         "actions": [{"actionId": "p", "actionType": "startPause",
                                                      "blockingType": "HARD"}]})
    assert not state["paused"] and state["actionStates"] == []
    v.still_runs()


def test_three_thousand_instant_actions_keep_the_state_bounded(vda_validate):
    v = Vehicle(vda_validate)
    limits = v.agent.limits
    kinds = ("stateRequest", "dance", "cancelOrder", "stopPause", "stopCharging")
    for i in range(3000):
        action = {"actionId": f"i{i}", "actionType": kinds[i % len(kinds)], "blockingType": "NONE"}
        v.agent.receive("instantActions", json.dumps({**header(i), "actions": [action]}).encode())
        if i % 500 == 0:
            v.agent.sync()
            vda_validate("state", v.agent.state_message())
    state = v.receive("instantActions", {**header(3000), "actions": [
        {"actionId": "i0", "actionType": "stateRequest", "blockingType": "NONE"}] * 2})
    assert len(state["actionStates"]) <= limits.max_action_states
    assert len(state["errors"]) <= limits.max_errors
    # duplicates merged: 3 000 'dance' actions are one actionNotSupported error, not 600
    assert sum(e["errorType"] == "actionNotSupported" for e in state["errors"]) <= limits.max_errors
    assert len(json.dumps(state)) < 40_000
    assert [a["actionId"] for a in state["actionStates"]][-1] == "i0"
    state = v.receive("instantActions", {**header(3001), "actions": [
        {"actionId": f"m{i}", "actionType": "stateRequest", "blockingType": "NONE"} for i in range(33)]})
    assert "33 instant actions; at most 32" in only_error(state)["errorDescription"]
    v.still_runs()


def test_orders_past_the_limits(vda_validate):
    v = Vehicle(vda_validate, Limits(max_nodes=3, max_id_chars=8))
    message = good_order("too-many")
    message["nodes"] += [node("c", 130.0, 4), node("d", 140.0, 6)]
    message["edges"] += [{"edgeId": f"e{i}", "sequenceId": s, "released": True, "startNodeId": a, "endNodeId": b,
                          "actions": []} for i, (s, a, b) in enumerate(((3, "b", "c"), (5, "c", "d")))]
    assert "at most 3 of each" in only_error(v.receive("order", message))["errorDescription"]
    long_id = good_order("o" * 9)
    assert "at most 8" in only_error(v.receive("order", long_id))["errorDescription"]
    v.still_runs()


def test_the_factsheet_states_the_limits(vda_validate):
    v = Vehicle(vda_validate)
    sheet = v.agent.factsheet_message()
    vda_validate("factsheet", sheet)
    limits = sheet["protocolLimits"]
    assert limits["maxStringLens"]["msgLen"] == Limits().max_message_bytes
    assert limits["maxArrayLens"]["order.nodes"] == Limits().max_nodes
    assert limits["maxArrayLens"]["state.actionStates"] == Limits().max_action_states
    # what the vehicle really has: its pack, its speeds, its actions with their parameters
    assert "105 Ah, 665.6 V nominal (69.9 kWh)" in sheet["typeSpecification"]["seriesDescription"]
    assert sheet["physicalParameters"]["speedMax"] == 2.5 and "top speed 7.2 m/s" in sheet["typeSpecification"][
        "seriesDescription"]
    work = next(a for a in sheet["protocolFeatures"]["agvActions"] if a["actionType"] == "work")
    assert [p["key"] for p in work["actionParameters"]] == ["duration", "equipmentPower"]
