"""The node graph of each vehicle, written once: its nodes and the topics between them.

Every part that needs the wiring reads it from here: the nodes (which topic carries which signal),
the orchestrator (which nodes to start, which are leaves, which topics to record), the in-process
engine (the order of the signals in a recorded row) and the bag reader (which topic fills which
series). Topic names are relative (a vehicle's namespace is prepended), but for the absolute ``/tf``
that all vehicles share.

``NODES``/``TOPICS`` are the APLA100-E's (seed 002); ``GRAPHS`` holds every vehicle configuration's
:class:`VehicleGraph` by name, the service vehicles of seed 000 (raps_service) among them. ``NODE``
knows every node of every graph (a node name means one node everywhere).
"""
from __future__ import annotations

from dataclasses import dataclass

from raps_core import signals

TF_TOPIC = "/tf"


@dataclass(frozen=True)
class Topic:
    """A step topic: ``name`` (relative), ``msg_type`` (``pkg/msg/Type``), the signal class it carries
    (None for a topic no series is built from, and for a signal of a vehicle package, which raps_core
    does not import: its series fields are then the message's, equal to the signal's by the codec's
    rule), the node that publishes it, the nodes that read it, and ``series``, the key prefix of its
    run series (``<series>.<field>``, DESIGN.md "Time series")."""

    name: str
    msg_type: str
    signal: type | None
    publisher: str
    subscribers: tuple[str, ...]
    series: str | None


@dataclass(frozen=True)
class NodeSpec:
    """One node of a vehicle: its ROS node name, package, executable and Python module; a leaf is a
    node no other node reads within the step (the recorder alone waits for it)."""

    name: str
    package: str
    executable: str
    module: str
    leaf: bool = False


NODES: tuple[NodeSpec, ...] = (
    NodeSpec("energy_supervisor", "raps_controller", "energy_supervisor_node",
             "raps_controller.energy_supervisor_node"),
    NodeSpec("traction_drive", "raps_plant", "traction_drive_node", "raps_plant.traction_drive_node"),
    NodeSpec("vehicle_dynamics", "raps_plant", "vehicle_dynamics_node", "raps_plant.vehicle_dynamics_node"),
    NodeSpec("battery", "raps_bms", "battery_node", "raps_bms.battery_node"),
    NodeSpec("braking_chopper", "raps_plant", "braking_chopper_node", "raps_plant.braking_chopper_node",
             leaf=True),
)

# In the order of a recorded row of the in-process engine (the signals with a series).
TOPICS: tuple[Topic, ...] = (
    Topic("drive/command", "raps_msgs/msg/DriveCommand", signals.DriveCommand,
          "energy_supervisor", ("traction_drive",), "drive_command"),
    Topic("power_flow", "raps_msgs/msg/PowerFlow", signals.PowerFlow,
          "energy_supervisor", ("battery", "braking_chopper"), "power_flow"),
    Topic("mission/phase", "raps_msgs/msg/MissionPhase", signals.MissionPhase,
          "energy_supervisor", (), "mission_phase"),
    Topic("drive/state", "raps_msgs/msg/DriveState", signals.DriveState,
          "traction_drive", ("vehicle_dynamics", "battery"), "drive_state"),
    Topic("odom", "nav_msgs/msg/Odometry", signals.Odometry,
          "vehicle_dynamics", ("energy_supervisor", "traction_drive"), "odometry"),
    Topic("battery/pack", "raps_msgs/msg/PackState", signals.PackState,
          "battery", ("energy_supervisor", "traction_drive", "braking_chopper"), "pack"),
    Topic("battery/state", "sensor_msgs/msg/BatteryState", None, "battery", (), None),
    Topic("chopper/state", "raps_msgs/msg/ChopperState", signals.ChopperState,
          "braking_chopper", (), "chopper"),
    # Absolute: tf2 listens on /tf alone; each vehicle's frames carry its namespace (raps_lockstep.robot_model).
    Topic(TF_TOPIC, "tf2_msgs/msg/TFMessage", None, "vehicle_dynamics", (), None),
)

TOPIC: dict[str, Topic] = {topic.name: topic for topic in TOPICS}
# The signals of a recorded row, by series prefix, in row order.
SERIES_SIGNALS: dict[str, type] = {t.series: t.signal for t in TOPICS if t.series is not None and t.signal}


@dataclass(frozen=True)
class VehicleGraph:
    """The node graph of one vehicle configuration: its nodes (in start order) and its step topics
    (in the order of a recorded row). The run ends at the first step whose ``PHASE_TOPIC`` message says
    ``finished``, so every graph has that topic."""

    name: str
    nodes: tuple[NodeSpec, ...]
    topics: tuple[Topic, ...]

    def __post_init__(self) -> None:
        names = {n.name for n in self.nodes}
        if len(names) != len(self.nodes):
            raise ValueError(f"graph {self.name}: two nodes share a name")
        leaves = {n.name for n in self.nodes if n.leaf}
        for t in self.topics:
            if t.publisher not in names or not set(t.subscribers) <= names:
                raise ValueError(f"graph {self.name}: topic {t.name} joins nodes outside the graph")
            if t.publisher in leaves and t.subscribers:
                raise ValueError(f"graph {self.name}: leaf {t.publisher} feeds {t.subscribers} on {t.name}")
        if PHASE_TOPIC not in {t.name for t in self.topics}:
            raise ValueError(f"graph {self.name}: no {PHASE_TOPIC} topic, so no run would end")

    @property
    def topic(self) -> dict[str, Topic]:
        return {t.name: t for t in self.topics}

    @property
    def node(self) -> dict[str, NodeSpec]:
        return {n.name: n for n in self.nodes}


# The service vehicles of seed 000 (raps_service), backward-looking (Fig. 3-9): the drive cycle drives the
# vehicle, which has no input; the powertrain (engine, transmission, belt or PTO, generator) hands the
# generator's DC power to the unchanged raps_bms battery as a DriveState; the supervisor applies seed
# 000's rules and ends the run with the day (MissionPhase). No chopper: the pack's limit is in the command.
SERVICE_NODES: tuple[NodeSpec, ...] = (
    NodeSpec("service_supervisor", "raps_service", "service_supervisor_node",
             "raps_service.service_supervisor_node"),
    NodeSpec("powertrain", "raps_service", "powertrain_node", "raps_service.powertrain_node"),
    NodeSpec("cycle_vehicle", "raps_service", "cycle_vehicle_node", "raps_service.cycle_vehicle_node"),
    next(n for n in NODES if n.name == "battery"),   # raps_bms's battery node, unchanged
)

# The signals of raps_service (WheelDemand, RapsCommand, PowertrainState) are not imported here.
SERVICE_TOPICS: tuple[Topic, ...] = (
    Topic("raps/command", "raps_msgs/msg/RapsCommand", None,
          "service_supervisor", ("powertrain",), "command"),
    Topic("power_flow", "raps_msgs/msg/PowerFlow", signals.PowerFlow,
          "service_supervisor", ("battery",), "power_flow"),
    Topic("mission/phase", "raps_msgs/msg/MissionPhase", signals.MissionPhase,
          "service_supervisor", (), None),
    Topic("wheel/demand", "raps_msgs/msg/WheelDemand", None, "cycle_vehicle", ("powertrain",), "wheel"),
    Topic("powertrain/state", "raps_msgs/msg/PowertrainState", None,
          "powertrain", ("service_supervisor",), "powertrain"),
    # Only dc_power_w (the generator's power returned to the bus, < 0) is set: the powertrain series has it.
    Topic("drive/state", "raps_msgs/msg/DriveState", signals.DriveState, "powertrain", ("battery",), None),
    Topic("battery/pack", "raps_msgs/msg/PackState", signals.PackState,
          "battery", ("service_supervisor",), "pack"),
    Topic("battery/state", "sensor_msgs/msg/BatteryState", None, "battery", (), None),
    # The vehicle to a fleet stack as the APLA100-E: odometry along the drive cycle and its /tf.
    Topic("odom", "nav_msgs/msg/Odometry", None, "cycle_vehicle", (), None),
    Topic(TF_TOPIC, "tf2_msgs/msg/TFMessage", None, "cycle_vehicle", (), None),
)

# Live mode of the service vehicles (raps run --live --vehicle service_van): the drive cycle replaced by the
# task server's command (held, not a step topic). The vehicle commits each interval one step ahead on
# wheel/next, so the supervisor decides for interval k at t_k knowing it (raps_service.live_vehicle).
LIVE_SERVICE_NODES: tuple[NodeSpec, ...] = (
    NodeSpec("live_supervisor", "raps_service", "live_supervisor_node", "raps_service.live_supervisor_node"),
    SERVICE_NODES[1],                                 # the powertrain, unchanged
    NodeSpec("live_vehicle", "raps_service", "live_vehicle_node", "raps_service.live_vehicle_node"),
    SERVICE_NODES[3],                                 # raps_bms's battery, unchanged
)
_LIVE_PUBLISHER = {"service_supervisor": "live_supervisor", "cycle_vehicle": "live_vehicle"}
LIVE_SERVICE_TOPICS: tuple[Topic, ...] = tuple(
    Topic(t.name, t.msg_type, t.signal, _LIVE_PUBLISHER.get(t.publisher, t.publisher),
          tuple(_LIVE_PUBLISHER.get(s, s) for s in t.subscribers), t.series) for t in SERVICE_TOPICS) + (
    Topic("wheel/next", "raps_msgs/msg/WheelDemand", None, "live_vehicle", ("live_supervisor",), "wheel_next"),)

PHASE_TOPIC = "mission/phase"
APLA100E = VehicleGraph("apla100e", NODES, TOPICS)
SERVICE = VehicleGraph("service", SERVICE_NODES, SERVICE_TOPICS)
SERVICE_LIVE = VehicleGraph("service_live", LIVE_SERVICE_NODES, LIVE_SERVICE_TOPICS)
# Vehicle configuration (raps_bringup/config/<name>.yaml) -> its graph.
GRAPHS: dict[str, VehicleGraph] = {"apla100e": APLA100E, "service_van": SERVICE, "service_truck_pto": SERVICE}
# ... and its graph in live mode, where it differs.
LIVE_GRAPHS: dict[str, VehicleGraph] = {"service_van": SERVICE_LIVE, "service_truck_pto": SERVICE_LIVE}


def _every_node() -> dict[str, NodeSpec]:
    found: dict[str, NodeSpec] = {}
    for g in (*GRAPHS.values(), *LIVE_GRAPHS.values()):
        for n in g.nodes:
            if found.setdefault(n.name, n) != n:
                raise ValueError(f"node name {n.name!r} means two different nodes")
    return found


# Every node of every graph by name (raps_lockstep checks a node's name and leaf flag here).
NODE: dict[str, NodeSpec] = _every_node()

# Protocol constants (docs/DESIGN.md, "Graph step protocol"): the history every step topic keeps,
# the steps per recording-tap batch, and so the largest clock window (history minus one batch).
# A leaf with batched inputs steps a batch's steps at once: TAP_STEPS at most the depth (10) of a
# default-QoS subscription, so that one hears each of those steps (tests/test_default_subscriber.py).
STEP_HISTORY_DEPTH = 100
TAP_STEPS = 8
MAX_WINDOW = STEP_HISTORY_DEPTH - TAP_STEPS

RECORD_TAP_TOPIC = "record_tap"
DIAGNOSTICS_TOPIC = "diagnostics"
CLOCK_TOPIC = "/clock"
