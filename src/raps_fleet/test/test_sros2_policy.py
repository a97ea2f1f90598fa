"""The shipped SROS2 policy (config/sros2_policy.xml) is generated from the wiring table and grants what
each node of the wiring table uses, the Task action to the fleet manager alone (a live graph against the
policy: tests/test_live.py). sros2 itself is not installable here: its permissions are not built."""
from __future__ import annotations

from pathlib import Path

from raps_core import graph
from raps_fleet import sros2_policy as sp

SHIPPED = Path(__file__).resolve().parents[1] / "config" / "sros2_policy.xml"


def test_the_shipped_policy_is_the_generated_one():
    assert SHIPPED.read_text(encoding="utf-8") == sp.policy_xml(), \
        "regenerate: python -m raps_fleet.sros2_policy > src/raps_fleet/config/sros2_policy.xml"


def test_every_wired_topic_is_granted_to_its_publisher_and_subscribers_only():
    xml = sp.policy_xml()
    for ns in ("", "/v7", "/site/v2"):
        for topic in graph.TOPICS:
            name = topic.name if topic.name.startswith("/") else f"{ns}/{topic.name}"
            assert sp.grants(xml, sp.VEHICLE_ENCLAVE, topic.publisher, "publish", name), (topic.publisher, name)
            for node in topic.subscribers:
                assert sp.grants(xml, sp.VEHICLE_ENCLAVE, node, "subscribe", name), (node, name)
            others = {n.name for n in graph.NODES} - {topic.publisher}
            assert not any(sp.grants(xml, sp.VEHICLE_ENCLAVE, n, "publish", name) for n in others), name


def test_only_the_fleet_manager_calls_the_task_action():
    xml = sp.policy_xml()
    assert sp.grants(xml, sp.FLEET_ENCLAVE, "fleet_manager", "call", "/v1/task")
    assert sp.grants(xml, sp.VEHICLE_ENCLAVE, "task_server", "execute", "/v1/task")
    vehicle_nodes = [p.node for p in sp.vehicle_profiles()]
    assert not any(sp.grants(xml, sp.VEHICLE_ENCLAVE, n, "call", "/v1/task") for n in vehicle_nodes)
    assert not sp.grants(xml, sp.FLEET_ENCLAVE, "fleet_manager", "publish", "/v1/task/command")
