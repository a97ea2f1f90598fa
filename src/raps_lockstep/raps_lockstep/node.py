"""The lockstep node: one component stepped in lockstep with ``/clock`` (docs/DESIGN.md, "Graph step protocol").

Every RAPS node is a :class:`LockstepNode` around one component. The node is the ROS side only: it
declares the component's parameters (:mod:`raps_lockstep.ros_parameters`), subscribes to its inputs
and ``/clock`` and feeds them to its :class:`~raps_lockstep.scheduler.StepScheduler`, which decides
when to step and when a recording-tap batch is due; the node carries that out: the component's step,
the publication of its outputs and diagnostics, the batch (:mod:`raps_lockstep.tap`). Until the first
clock it reports its links to the start gate (:mod:`raps_lockstep.links`).

Step topics travel as CDR bytes (raw publish and subscribe, :mod:`raps_core.cdr`), in one of two QoS
profiles by the parameter ``sim.best_effort`` (:mod:`raps_lockstep.qos`). With best effort, a step
output nobody subscribed to at the last diagnostics step is not published at all (the recorder gets
it through the tap). A leaf (``raps_core.graph.NODE[name].leaf``) with ``sim.batched_inputs`` takes its
inputs from its peers' ``record_tap`` batches instead of one subscription per input. Run alone, a node
steps on any ``/clock`` publisher (best effort or reliable, volatile or transient local; ``sim.any_clock``, off
under ``raps run``, whose nodes step on the orchestrator's clock only) and on inputs from publishers
with the default QoS; it logs what it steps on at start-up and, while it waits, what it waits for
(:mod:`raps_lockstep.waiting`).

Its status (:mod:`raps_lockstep.diagnostics`) comes from the node's :class:`~raps_lockstep.diagnostics.Monitor`
(:meth:`LockstepNode.make_monitor`). Several lockstep nodes can share one process and executor
(:func:`raps_lockstep.node_main.spin` takes them all; :mod:`raps_lockstep.container`).

A wrong parameter stops the node with exit status 2 before it spins (:mod:`raps_lockstep.node_main`).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Callable, Mapping, Sequence

from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.subscription import Subscription
from raps_msgs.msg import RecordBatch
from rosgraph_msgs.msg import Clock

from raps_core import cdr, graph
from raps_core.parameters import STEP_S_RANGE
from raps_lockstep import diagnostics, sim_time, vehicle_defaults
from raps_lockstep.links import LinkReports
# The QoS names stay importable from here for the tools and tests that take them from the node module.
from raps_lockstep.qos import (BEST_EFFORT_STEP_QOS, CLOCK_ANY_QOS, CLOCK_QOS,  # noqa: F401
                               DIAGNOSTICS_QOS, LINKS_QOS, LINKS_TOPIC, STEP_INPUT_QOS, STEP_QOS,
                               TAP_QOS, TAP_STEPS, describe, output_qos, tap_qos)
from raps_lockstep.ros_parameters import NodeParameters, ParameterError
from raps_lockstep.scheduler import Action, Step, StepScheduler
from raps_lockstep.robot_model import ROBOT_MODEL_PARAMETER
from raps_lockstep.tap import TapBuffer
from raps_lockstep.vehicle_defaults import DEFAULT_VEHICLE
from raps_lockstep.waiting import WaitReports, startup_text

NS_PER_S = cdr.NS_PER_S
DIAGNOSTICS_TOPIC = graph.DIAGNOSTICS_TOPIC
BEST_EFFORT_PARAMETER = "sim.best_effort"
BATCHED_INPUTS_PARAMETER = "sim.batched_inputs"
ANY_CLOCK_PARAMETER = "sim.any_clock"


@dataclass(frozen=True)
class Input:
    """One input topic: the ``step`` keyword it feeds and how its CDR bytes become the signal.

    Step k reads the message stamped t_{k-1}, or with ``same_step`` the one stamped t_k (a leaf
    following its publisher within the step: no loop may close through such an input).
    """

    keyword: str
    topic: str
    msg_type: type
    decode: Callable[[bytes], Any]
    same_step: bool = False


@dataclass(frozen=True)
class Output:
    """One output topic: CDR bytes from element ``pick`` of the component's (tuple of) outputs."""

    topic: str
    msg_type: type
    encode: Callable[[Any, int], bytes]
    pick: int = 0


def signal_input(keyword: str, topic: str, msg_type: type, signal_cls: type, *,
                 same_step: bool = False) -> Input:
    """An input whose message fields equal the signal's (every raps_msgs type)."""
    return Input(keyword, topic, msg_type, cdr.SignalCodec(msg_type, signal_cls).decode,
                 same_step)


def signal_output(topic: str, msg_type: type, signal_cls: type, pick: int = 0) -> Output:
    """An output whose message fields equal the signal's (every raps_msgs type)."""
    return Output(topic, msg_type, cdr.SignalCodec(msg_type, signal_cls).encode, pick)


class LockstepNode(Node):
    """A node that steps one component in lockstep with ``/clock`` (see the module docstring).

    ``node_name`` is the node's name in ``raps_core.graph.NODES``. Subclasses pass their sections,
    inputs and outputs and implement :meth:`make_component`. ``STEP_S_RANGE``: the steps the node's
    component gives right results at (a node of the backward-looking service vehicles widens it).
    """

    STEP_S_RANGE: tuple[float, float] = STEP_S_RANGE
    # The vehicle whose configuration a node started bare takes (raps_lockstep.vehicle_defaults).
    DEFAULT_VEHICLE: str = DEFAULT_VEHICLE
    # What the node says in its status, built with the node's step (MONITOR(dt_s)) by the default
    # make_monitor; None: diagnostics.Monitor (OK "stepping").
    MONITOR: Callable[[float], diagnostics.Monitor] | None = None

    def __init__(self, node_name: str, *, sections: Mapping[str, type],
                 inputs: Sequence[Input], outputs: Sequence[Output], **node_kwargs: Any) -> None:
        if node_name not in graph.NODE:
            raise ValueError(f"{node_name!r} is not a node of raps_core.graph.NODES")
        try:
            super().__init__(node_name, automatically_declare_parameters_from_overrides=True,
                             **node_kwargs)
        except ValueError as err:
            # rclpy types each given parameter by its value; an empty list has none.
            raise ParameterError(f"a parameter is given without a value (an empty list?): {err}",
                                 logger=node_name) from None
        try:
            self._setup(node_name, sections, inputs, outputs)
        except ParameterError as err:
            # Said under the node's own (possibly remapped) name, as everything else it logs.
            err.logger = self.get_logger().name
            raise

    def _setup(self, node_name: str, sections: Mapping[str, type], inputs: Sequence[Input],
               outputs: Sequence[Output]) -> None:
        self._raps_parameters = parameters = NodeParameters(self, self.DEFAULT_VEHICLE)
        self.params = parameters.sections(sections)
        self.dt_s = parameters.step_s(self.STEP_S_RANGE)
        self.best_effort = parameters.flag(
            BEST_EFFORT_PARAMETER, "step topics BEST_EFFORT/VOLATILE (raps run) instead of "
                                   "RELIABLE/TRANSIENT_LOCAL")
        batched = parameters.flag(
            BATCHED_INPUTS_PARAMETER, "a leaf node takes its inputs from its peers' record_tap "
                                      "batches (raps run)") and graph.NODE[node_name].leaf
        # Off under raps run, where only the orchestrator's clock may drive the graph (a foreign clock
        # heard before the start gate opens would step the nodes behind its back); its default follows
        # sim.best_effort, which a node run alone leaves false.
        any_clock = parameters.flag(
            ANY_CLOCK_PARAMETER, "step on any /clock publisher (best effort too), not only on a "
                                 "RELIABLE/TRANSIENT_LOCAL one (raps run's)", default=not self.best_effort)
        input_qos = BEST_EFFORT_STEP_QOS if self.best_effort else STEP_INPUT_QOS
        self.dt_ns = int(round(self.dt_s * NS_PER_S))
        try:
            self.component = self.make_component(self.params)
        except ValueError as err:
            # Cross-parameter checks of the component (e.g. one limit below another).
            raise ParameterError(str(err)) from None
        self.state = self.component.initial_state()
        try:
            self.monitor = self.make_monitor(self.params)
        except ValueError as err:
            raise ParameterError(str(err)) from None
        # Most monitors look at reports only: no call per step for them.
        self._observe = (None if type(self.monitor).observe is diagnostics.Monitor.observe
                         else self.monitor.observe)
        self._name = self.get_fully_qualified_name()
        self._held: dict[str, Any] = {}
        self._step_inputs = tuple(inputs)
        self._step_outputs = tuple(outputs)
        self._scheduler = StepScheduler(self.dt_ns, self._step_inputs, stamp_of=cdr.cdr_stamp_ns,
                                        tap_steps=TAP_STEPS)
        self._tap = TapBuffer()
        self._step_pubs = tuple(self.create_publisher(out.msg_type, out.topic,
                                                      output_qos(out.topic, self.best_effort))
                                for out in self._step_outputs)
        # Per output: published on DDS (with best effort, only while someone subscribes) or only tapped.
        self._publishing = (True,) * len(self._step_pubs)
        self._diagnostics_pub = self.create_publisher(DiagnosticArray, diagnostics.TOPIC,
                                                      DIAGNOSTICS_QOS)
        self._tap_pub = self.create_publisher(RecordBatch, graph.RECORD_TAP_TOPIC,
                                              tap_qos(self.best_effort))
        self._step_subs: tuple[Subscription, ...]
        if batched:
            self._step_subs = (self.create_subscription(
                RecordBatch, graph.RECORD_TAP_TOPIC, self._on_tap, TAP_QOS, raw=True),)
        else:
            self._step_subs = tuple(
                self.create_subscription(inp.msg_type, inp.topic,
                                         functools.partial(self._on_input, index), input_qos, raw=True)
                for index, inp in enumerate(self._step_inputs))
        # One /clock subscription, which also sets the node's ROS time under use_sim_time.
        clock_qos = CLOCK_ANY_QOS if any_clock else CLOCK_QOS
        self._sim_time = sim_time.take_over(self)
        clock_sub = self.create_subscription(Clock, graph.CLOCK_TOPIC, self._on_clock, clock_qos)
        self._links: LinkReports | None = LinkReports(self, self._step_pubs + (self._tap_pub,),
                                                      self._step_subs)
        self._report_startup(clock_sub.topic_name, clock_qos, input_qos, batched)

    def _report_startup(self, clock_topic: str, clock_qos: Any, input_qos: Any, batched: bool) -> None:
        """Log what the node steps on, and from now on, every few seconds while it waits, for what."""
        qos = describe(input_qos)
        topics = {inp.keyword: f"{self.resolve_topic_name(inp.topic)} "
                               f"({_type_name(inp.msg_type)}, {qos})" for inp in self._step_inputs}
        batches = (f"{self.resolve_topic_name(graph.RECORD_TAP_TOPIC)} ({describe(TAP_QOS)})" if batched
                   else None)
        self.get_logger().info(startup_text(
            clock_topic, describe(clock_qos),
            [topics[inp.keyword] for inp in self._step_inputs], batches))
        self._waits = WaitReports(self, self._scheduler, clock_topic, topics)

    @property
    def frame_prefix(self) -> str:
        """The prefix of this node's frame ids: its namespace without the leading slash ("v1/"), so that
        each vehicle's frames are its own (REP-105, several robots); "" in the root namespace."""
        namespace = self.get_namespace().strip("/")
        return f"{namespace}/" if namespace else ""

    def robot_model_name(self) -> str:
        """``robot_model``: the vehicle whose URDF the node publishes (share/raps_description/urdf), by
        default the ``vehicle`` parameter's, else the node's own vehicle's."""
        default = self._raps_parameters.vehicle or self.DEFAULT_VEHICLE
        value = self._raps_parameters.declare_plain(ROBOT_MODEL_PARAMETER, default, ParameterDescriptor(
            description="vehicle whose URDF (raps_description) is robot_description and /tf_static",
            read_only=True, dynamic_typing=True))
        if value not in vehicle_defaults.vehicles():
            raise ParameterError(f"{ROBOT_MODEL_PARAMETER} = {value!r} is not allowed: one of "
                                 f"{', '.join(vehicle_defaults.vehicles())}", logger=self.get_logger().name)
        return value

    def vehicle_default(self, name: str, fallback: Any = None) -> Any:
        """What a parameter the node declares itself is declared with: the vehicle's value of ``name``
        when it was not given (a node started bare), else ``fallback``."""
        return self._raps_parameters.default(name, fallback)

    def make_component(self, params: Mapping[str, Any]) -> Any:
        """Build the component from the validated parameter dataclasses, keyed by section."""
        raise NotImplementedError

    def make_monitor(self, params: Mapping[str, Any]) -> diagnostics.Monitor:
        """What the node says in its status (:mod:`raps_lockstep.diagnostics`): ``MONITOR(dt_s)``, else OK
        "stepping"; a node whose monitor needs its parameters overrides this."""
        return diagnostics.Monitor() if self.MONITOR is None else self.MONITOR(self.dt_s)

    def hold_latest(self, keyword: str, msg_type: type, topic: str, qos: Any,
                    convert: Callable[[Any], Any], initial: Any) -> None:
        """An input that is not a step topic (live mode: the task server's ``task/command``): the latest
        message on ``topic``, converted, goes to every step as ``keyword`` (``initial`` until one came).
        It is not stamped, so what a step gets depends on when it arrived: a run with held inputs is
        not reproducible message for message (the recorder records the held topic itself)."""
        self._held[keyword] = initial

        def on_message(msg: Any) -> None:
            self._held[keyword] = convert(msg)

        self.create_subscription(msg_type, topic, on_message, qos)

    # --- what the scheduler is fed ------------------------------------------------------------

    def _on_clock(self, msg: Clock) -> None:
        if self._sim_time is not None:
            self._sim_time(msg)
        if self._links is not None:
            self._links.stop()
            self._links = None
        actions = self._scheduler.on_clock(msg.clock.sec * NS_PER_S + msg.clock.nanosec)
        if actions:
            self._execute(actions)

    def _on_input(self, index: int, data: bytes) -> None:
        actions = self._scheduler.on_message(index, data)
        if actions:  # most messages complete no step
            self._execute(actions)

    def _on_tap(self, data: bytes) -> None:
        """A peer's recording-tap batch (batched inputs)."""
        actions = self._scheduler.on_batch(cdr.decode_record_batch(data))
        if actions:
            self._execute(actions)

    # --- what it decides ----------------------------------------------------------------------

    def _execute(self, actions: list[Action]) -> None:
        for action in actions:
            if isinstance(action, Step):
                self._step(action)
            else:
                batch = self._tap.take_batch(action.t_ns)
                if batch is not None:
                    self._tap_pub.publish(batch)

    def _step(self, step: Step) -> None:
        """Step the component and publish its outputs (and the diagnostics when due), stamped t_k."""
        t_ns = step.t_ns
        if step.inputs is None:
            result = self.component.initial_output(self.state)
        else:
            inputs = {**step.inputs, **self._held} if self._held else step.inputs
            self.state, result = self.component.step(self.state, dt_s=self.dt_s, **inputs)
        tap = self._tap
        results = result if isinstance(result, tuple) else (result,)
        if self._observe is not None:
            self._observe(results, step.inputs)
        if step.diagnostics:
            status = diagnostics.Status()
            self.monitor.report(status, results, step.inputs, self.state)
            data = diagnostics.step_status(self._name, t_ns, step.k, self.dt_s, status.level,
                                           status.message(self.monitor.ok_message), status.values)
            self._diagnostics_pub.publish(data)
            tap.keep(DIAGNOSTICS_TOPIC, data)
            if self.best_effort:
                # Who listens is looked up once a diagnostics period, not every step: the start gate
                # has matched the graph's subscriptions before step 0, and a later listener (a user's
                # echo) is served from the next period on.
                self._publishing = tuple(pub.get_subscription_count() > 0 for pub in self._step_pubs)
        for out, pub, publishing in zip(self._step_outputs, self._step_pubs, self._publishing):
            data = out.encode(results[out.pick], t_ns)
            if publishing:
                pub.publish(data)
            tap.keep(out.topic, data)


def _type_name(msg_type: type) -> str:
    """``pkg/msg/Type`` of a generated message class."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"
