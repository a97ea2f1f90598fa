"""What one graph run is given and what it returns: :class:`GraphConfig`, :class:`RunResult`, the
exit statuses and the time limits, and :class:`SideNode` (a node beside a vehicle's graph).

Plain data: the processes (:mod:`raps_bringup.graph.graph_processes`), the recorder node
(:mod:`raps_bringup.graph.recorder`) and the run (:mod:`raps_bringup.graph.graph_run`) all read it.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from raps_bringup.dds import discovery
from raps_core import cdr, graph
from raps_core.graph import NodeSpec, Topic


@dataclass(frozen=True)
class SideNode:
    """A node beside a vehicle's graph, e.g. its task server: started with ``params_files`` in order (a
    later file wins) and ``parameters`` as ``-p`` overrides."""

    spec: NodeSpec
    namespace: str
    params_files: tuple[Path, ...]
    parameters: Mapping[str, Any] = field(default_factory=dict)


NS_PER_S = cdr.NS_PER_S
EXIT_NODE_FAILED = 1
EXIT_TIMEOUT = 1
EXIT_BAG_ERROR = 1
EXIT_FOREIGN_BEFORE_START = 2
EXIT_FOREIGN_DURING_RUN = 1
EXIT_SIGNAL_BASE = 128
POLL_PERIOD_S = 0.1
START_TIMEOUT_S = 60.0
# A foreign graph already on the domain (a /clock, nodes of our names) is seen through DDS discovery
# only, which has no deadline: a participant that missed the new one's initial announcements answers
# only with its periodic one (Fast DDS's announcement period, 3 s by default); then come the
# endpoints: 3 s left some unseen. Where discovery reaches other hosts, the first clock waits this
# long after the orchestrator joined the domain, so that such a graph is refused before the start.
# Where it stays on this host, the domain lease (dds.domain_lease) already excludes every other
# RAPS run on the domain: the first clock waits for the links only, and the recorder watches for a
# foreign graph during this time instead (stopping the run with EXIT_FOREIGN_DURING_RUN).
FOREIGN_DISCOVERY_S = 4.0
# The environment variable that sets it (seconds, 0 to MAX_FOREIGN_DISCOVERY_S); set, the first clock
# waits for it wherever discovery reaches (the tests of everything but the refusal run with 0,
# tests/ros_helpers.built_environment; a subscriber started before the run is matched in it).
FOREIGN_DISCOVERY_ENV = "RAPS_FOREIGN_DISCOVERY_S"
MAX_FOREIGN_DISCOVERY_S = 60.0
STALL_TIMEOUT_S = 20.0
DRAIN_TIMEOUT_S = 2.0
DEFAULT_WINDOW = 64
# None: a process per node; "vehicle": a raps_container per vehicle; "all": one for every node; or
# a number N (as text, "2".."MAX_CONTAINERS"): N raps_containers, the vehicles dealt out among them
# (graph_processes.vehicle_groups).
COMPOSED_MODES = (None, "vehicle", "all")
MAX_CONTAINERS = 64


def composed_containers(composed: str | None) -> int | None:
    """The container count of a numbered ``composed`` ("4" -> 4), else None; ValueError outside 1..MAX_CONTAINERS."""
    if composed is None or composed in COMPOSED_MODES:
        return None
    try:
        count = int(composed)
    except ValueError:
        raise ValueError(f"composed = {composed!r} is not one of {COMPOSED_MODES} nor a container count "
                         f"1..{MAX_CONTAINERS}") from None
    if not 1 <= count <= MAX_CONTAINERS:
        raise ValueError(f"composed = {composed!r}: a container count must be in 1..{MAX_CONTAINERS}")
    return count
MAX_WINDOW = graph.MAX_WINDOW
# The fastest multiple of real time a paced run may ask for (beyond it the clock just runs flat out).
MAX_RATE = 1000.0


def foreign_discovery_s_from(environ: Mapping[str, str]) -> float:
    """The foreign-graph wait: ``FOREIGN_DISCOVERY_ENV`` of ``environ``, else FOREIGN_DISCOVERY_S."""
    text = environ.get(FOREIGN_DISCOVERY_ENV, "").strip()
    if not text:
        return FOREIGN_DISCOVERY_S
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 <= value <= MAX_FOREIGN_DISCOVERY_S):
        raise ValueError(f"{FOREIGN_DISCOVERY_ENV} = {text!r} is outside the allowed range "
                         f"[0, {MAX_FOREIGN_DISCOVERY_S:g}] s")
    return value


def foreign_wait_blocks_from(environ: Mapping[str, str]) -> bool:
    """Must the first clock wait ``foreign_discovery_s`` (else the recorder only watches that long)?
    Yes where discovery may reach other hosts, whose runs no lease of this machine excludes, or where
    ``FOREIGN_DISCOVERY_ENV`` asks for the wait."""
    return bool(environ.get(FOREIGN_DISCOVERY_ENV, "").strip()) or not discovery.localhost_only(environ)


@dataclass(frozen=True)
class GraphConfig:
    """Everything one graph run needs; built by ``orchestrator.config_from_args`` or by tests."""

    params_file: Path
    step_s: float
    namespaces: tuple[str, ...]
    bag_dir: Path
    log_dir: Path
    # node name -> {parameter: value} passed as -p overrides (on top of the YAML).
    overrides: dict[str, dict[str, Any]]
    nodes: tuple[NodeSpec, ...] = graph.NODES
    # The vehicle's step topics (raps_core.graph.GRAPHS[vehicle].topics), recorded and waited for.
    topics: tuple[Topic, ...] = graph.TOPICS
    window: int = DEFAULT_WINDOW
    realtime: bool = False
    max_steps: int | None = None
    start_timeout_s: float = START_TIMEOUT_S
    stall_timeout_s: float = STALL_TIMEOUT_S
    best_effort: bool = True
    # The ROS domain to lease (None: ROS_DOMAIN_ID, else 0; -1: the lowest free one).
    domain_id: int | None = None
    # One of COMPOSED_MODES: how the nodes are grouped into processes.
    composed: str | None = None
    # Live mode (raps run --live): the clock at ``rate`` times real time, step by step; no mission end
    # (a vehicle whose mission is done keeps stepping) and no step limit: the run ends on a signal.
    live: bool = False
    rate: float = 1.0
    # Per vehicle (namespace): its own parameter file instead of params_file, and -p overrides by node
    # on top of ``overrides`` (graph_processes.node_parameters).
    vehicle_params_files: dict[str, Path] = field(default_factory=dict)
    vehicle_overrides: dict[str, dict[str, dict[str, Any]]] = field(default_factory=dict)
    # Nodes beside the graph (live mode: each vehicle's task server), supervised and stopped with it.
    side_nodes: tuple[SideNode, ...] = ()
    foreign_discovery_s: float = field(default_factory=lambda: foreign_discovery_s_from(os.environ))
    # True: the first clock waits foreign_discovery_s; False: the recorder watches for a foreign graph
    # during the first foreign_discovery_s instead (foreign_wait_blocks_from).
    foreign_wait_blocks: bool = field(default_factory=lambda: foreign_wait_blocks_from(os.environ))
    # The bag's MCAP chunk compression: raps_bag.bag_writer.COMPRESSIONS (not imported here: mcap is
    # slow to import), by default rosbag2's zstd.
    bag_compression: str = "zstd"
    # The run's nominal simulated duration [s], for the progress line's time left (None: not shown).
    expected_sim_s: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.foreign_discovery_s) and 0.0 <= self.foreign_discovery_s <= MAX_FOREIGN_DISCOVERY_S):
            raise ValueError(f"foreign_discovery_s = {self.foreign_discovery_s!r} is outside the allowed range "
                             f"[0, {MAX_FOREIGN_DISCOVERY_S:g}] s")
        if not 1 <= self.window <= MAX_WINDOW:
            # A leaf node (nobody waits for it but the recorder) may lag the others by the window
            # plus one unsent batch, and its input histories keep graph.STEP_HISTORY_DEPTH messages
            # (KEEP_LAST): a larger lag could overwrite a message before it was read.
            raise ValueError(f"window = {self.window} is outside the allowed range [1, {MAX_WINDOW}]")
        if len(set(self.namespaces)) != len(self.namespaces):
            raise ValueError(f"namespaces must be distinct, got {self.namespaces}")
        composed_containers(self.composed)
        if not (math.isfinite(self.rate) and 0.0 < self.rate <= MAX_RATE):
            raise ValueError(f"rate = {self.rate!r} is outside the allowed range (0, {MAX_RATE:g}]")
        if self.live and not self.realtime:
            raise ValueError("live mode runs in real time (realtime must be true)")

    @property
    def dt_ns(self) -> int:
        return int(round(self.step_s * NS_PER_S))


@dataclass
class RunResult:
    """How a graph run ended and what it recorded."""

    status: str                       # finished | max_steps | node_exit | signal | timeout | foreign | bag_error
    exit_code: int
    message: str
    steps_committed: int
    end_ns: dict[str, int]            # namespace -> stamp of its last recorded step
    wall_time_s: float
    startup_s: float
    phases_s: dict[str, float] = field(default_factory=dict)
    domain_id: int | None = None
    # False when the DDS teardown did not return in time: the caller must leave with os._exit.
    teardown_finished: bool = True
    shm_removed: int = 0


def vehicle_topic(namespace: str, topic: str) -> str:
    """The absolute name of a vehicle's relative topic or node ("" = the root namespace); an absolute
    topic (/tf) as it is."""
    if topic.startswith("/"):
        return topic
    return f"{namespace}/{topic}" if namespace else f"/{topic}"
