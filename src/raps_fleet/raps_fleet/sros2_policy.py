"""The SROS2 access-control policy of a fleet stack, generated from the wiring table (``config/sros2_policy.xml``).

Every node gets a profile of exactly what it publishes, subscribes, serves and calls:

- the lockstep nodes of a vehicle: their step topics from ``raps_core.graph.TOPICS`` (publisher and
  subscribers), and the step protocol's own topics beside them (``PROTOCOL``: /clock, the recording tap,
  the start gate's links, /diagnostics; the robot model of vehicle_dynamics; the live-mode task command
  of the energy supervisor), and their parameter services;
- the task server (``task`` action served; odom and battery/pack read; task/command written), the run's
  orchestrator (the clock out; the taps, links, robot model and task commands in), both in the enclave
  ``/raps/vehicle``;
- the fleet manager, alone in ``/raps/fleet_manager``: it calls every vehicle's ``task`` action and
  reads their battery/pack and odom. No profile of ``/raps/vehicle`` calls ``task``.

A vehicle's names carry its namespace; the policy writes each relative name twice, ``/NAME`` (a vehicle
in the root namespace) and ``/*/NAME`` (under any namespace: DDS permissions match fnmatch patterns).
``python -m raps_fleet.sros2_policy > config/sros2_policy.xml`` writes the shipped file;
``tests``: the shipped file is this output, and it grants every topic, service and action a live graph
uses (tests/test_live.py).
"""
from __future__ import annotations

import fnmatch
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field

from raps_core import graph

VEHICLE_ENCLAVE = "/raps/vehicle"
FLEET_ENCLAVE = "/raps/fleet_manager"
PARAMETER_SERVICES = ("describe_parameters", "get_parameter_types", "get_parameters", "list_parameters",
                      "set_parameters", "set_parameters_atomically", "get_type_description")
EVERY_NODE_PUBLISHES = ("/rosout", "/parameter_events")
TASK_ACTION = "task"
TASK_COMMAND = "task/command"
# The step protocol's topics (raps_lockstep, raps_bringup.graph.recorder), not the wiring table's
# signals: (node, published, subscribed).
LOCKSTEP_PUBLISHES = (graph.RECORD_TAP_TOPIC, "lockstep/links", "/" + graph.DIAGNOSTICS_TOPIC)
PROTOCOL: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "vehicle_dynamics": (("/tf_static", "robot_description"), ()),     # raps_lockstep.robot_model
    "energy_supervisor": ((), (TASK_COMMAND,)),                         # live mode (sim.live)
}
ORCHESTRATOR = "raps_orchestrator"


@dataclass
class Profile:
    """What one node may do (names as the node uses them: relative = under its vehicle's namespace)."""

    node: str
    publish: list[str] = field(default_factory=list)
    subscribe: list[str] = field(default_factory=list)
    reply: list[str] = field(default_factory=list)          # services it serves
    request: list[str] = field(default_factory=list)        # services it calls
    execute: list[str] = field(default_factory=list)        # actions it serves
    call: list[str] = field(default_factory=list)           # actions it calls


def _own_services(node: str) -> list[str]:
    return [f"{node}/{s}" for s in PARAMETER_SERVICES]


def vehicle_profiles(nodes: tuple[graph.NodeSpec, ...] = graph.NODES,
                     topics: tuple[graph.Topic, ...] = graph.TOPICS) -> list[Profile]:
    """The profiles of the enclave /raps/vehicle: every lockstep node, the task server, the orchestrator."""
    profiles = []
    for spec in nodes:
        extra_pub, extra_sub = PROTOCOL.get(spec.name, ((), ()))
        profiles.append(Profile(
            spec.name,
            publish=[t.name for t in topics if t.publisher == spec.name] + list(LOCKSTEP_PUBLISHES) + list(extra_pub),
            subscribe=[t.name for t in topics if spec.name in t.subscribers] + [graph.CLOCK_TOPIC] + list(extra_sub),
            reply=_own_services(spec.name)))
    profiles.append(Profile("task_server", publish=[TASK_COMMAND], subscribe=["odom", "battery/pack"],
                            reply=_own_services("task_server"), execute=[TASK_ACTION]))
    profiles.append(Profile(ORCHESTRATOR, publish=[graph.CLOCK_TOPIC],
                            subscribe=[graph.RECORD_TAP_TOPIC, "lockstep/links", "robot_description", TASK_COMMAND,
                                       "/tf_static"],
                            reply=[f"{ORCHESTRATOR}/get_type_description"]))
    return profiles


def fleet_profiles() -> list[Profile]:
    return [Profile("fleet_manager", subscribe=["battery/pack", "odom"], reply=_own_services("fleet_manager"),
                    call=[TASK_ACTION])]


def patterns(name: str) -> list[str]:
    """The absolute patterns of a name: itself if absolute, else at the root and under any namespace."""
    return [name] if name.startswith("/") else [f"/{name}", f"/*/{name}"]


def _section(parent: ElementTree.Element, tag: str, item: str, mode: dict[str, str], names: list[str]) -> None:
    if not names:
        return
    section = ElementTree.SubElement(parent, tag, mode)
    for name in names:
        for pattern in patterns(name):
            ElementTree.SubElement(section, item).text = pattern


def policy_xml() -> str:
    """The policy, as ``ros2 security create_permission`` reads it."""
    root = ElementTree.Element("policy", {"version": "0.2.0"})
    enclaves = ElementTree.SubElement(root, "enclaves")
    for path, profiles in ((VEHICLE_ENCLAVE, vehicle_profiles()), (FLEET_ENCLAVE, fleet_profiles())):
        holder = ElementTree.SubElement(ElementTree.SubElement(enclaves, "enclave", {"path": path}), "profiles")
        for p in profiles:
            element = ElementTree.SubElement(holder, "profile", {"ns": "/", "node": p.node})
            _section(element, "topics", "topic", {"publish": "ALLOW"}, p.publish + list(EVERY_NODE_PUBLISHES))
            _section(element, "topics", "topic", {"subscribe": "ALLOW"}, p.subscribe)
            _section(element, "services", "service", {"reply": "ALLOW"}, p.reply)
            _section(element, "services", "service", {"request": "ALLOW"}, p.request)
            _section(element, "actions", "action", {"execute": "ALLOW"}, p.execute)
            _section(element, "actions", "action", {"call": "ALLOW"}, p.call)
    ElementTree.indent(root)
    header = ("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!-- Generated by `python -m raps_fleet.sros2_policy` from "
              "raps_core.graph (do not edit; README \"Who may command a vehicle\"). Enclaves: /raps/vehicle "
              "(the node graph, its task servers and the orchestrator: serving task, never calling it), "
              "/raps/fleet_manager (calling every vehicle's task). -->\n")
    return header + ElementTree.tostring(root, encoding="unicode") + "\n"


def grants(xml_text: str, enclave: str, node: str, kind: str, name: str) -> bool:
    """Whether the policy lets ``node`` (its base name) of ``enclave`` do ``kind`` (publish, subscribe,
    reply, request, execute, call) on the absolute ``name``."""
    tag = {"publish": "topic", "subscribe": "topic", "reply": "service", "request": "service",
           "execute": "action", "call": "action"}[kind]
    root = ElementTree.fromstring(xml_text)
    for element in root.iter("enclave"):
        if element.get("path") != enclave:
            continue
        for profile in element.iter("profile"):
            if profile.get("node") != node:
                continue
            for section in profile:
                if section.get(kind) == "ALLOW" and any(fnmatch.fnmatchcase(name, item.text or "")
                                                        for item in section.iter(tag)):
                    return True
    return False


if __name__ == "__main__":
    print(policy_xml(), end="")
