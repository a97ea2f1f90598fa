"""The vehicle side of VDA 5050 v2.1.0: takes orders and instant actions, tracks them, builds the state.

Transport-free: :mod:`raps_fleet.mqtt_bridge` hands it the payloads (:meth:`Vda5050Agent.receive`: checked by
:mod:`raps_fleet.vda5050_inbound` first; nothing raises out of it) and publishes what it builds. The state
stays within :class:`raps_fleet.vda5050_inbound.Limits` (actionStates, errors). It drives a
:class:`raps_fleet.interface.TaskInterface`:

- ``order`` (§6.6): a new order (new ``orderId``) is taken when the vehicle has none running (no
  nodeStates, every action FINISHED or FAILED) and its first node is within reach; it becomes one task
  (:mod:`raps_fleet.vda5050_orders`). An update (same ``orderId``, higher ``orderUpdateId``) whose first
  node is the last base node (the stitching node, §6.6.2) extends the running task, or becomes a new task
  if the previous base is done. Same update id again: ignored; lower: ``orderUpdateError``. A task the
  vehicle refuses (e.g. not enough energy) rejects the order with an ``orderError`` saying why.
- progress: a node is traversed (removed from nodeStates, ``lastNodeId`` set) when the drive step to it
  ends; a node action is RUNNING while its step runs, FINISHED after it, FAILED if the task ends first.
- ``instantActions`` (§6.9, §6.8): :mod:`raps_fleet.vda5050_instant`.
- errors: order errors stay until a new order is accepted (§6.6.4); the vehicle's alarms (low SOC)
  while they hold.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

from raps_fleet import vda5050
from raps_fleet.chargers import ChargerSet
from raps_fleet.forecast import VehicleModel
from raps_fleet.interface import TaskInterface
from raps_fleet.tasks import OUTCOME_CANCELLED, OUTCOME_COMPLETED, OUTCOME_FAILED, Task, TaskParams
from raps_fleet.track_map import TrackMap
from raps_fleet import vda5050_inbound as inbound
from raps_fleet.vda5050_inbound import echo
from raps_fleet.vda5050_instant import DONE, FAILED, FINISHED, RUNNING, WAITING, Instant, InstantActions
from raps_fleet.vda5050_orders import OrderPlan, OrderRejected, StepLink, check_header, parse_order



@dataclass
class _Segment:
    """One task of the order (the first base, or a base added after the previous one was done)."""

    task_id: str
    links: list[StepLink]


@dataclass
class _Order:
    order_id: str = ""
    update_id: int = 0
    last_node_id: str = ""
    last_node_sequence_id: int = 0
    last_node_chainage_m: float | None = None
    nodes: list = field(default_factory=list)          # OrderNode not yet traversed (base and horizon)
    edges: list = field(default_factory=list)          # OrderEdge not yet left
    segments: list = field(default_factory=list)
    finish_on_traversal: dict = field(default_factory=dict)
    cancelled: bool = False


class Vda5050Agent(InstantActions):
    """Orders and instant actions in, state/visualization/factsheet out, for one vehicle."""

    def __init__(self, vehicle: TaskInterface, identity: vda5050.Identity, *, track: TrackMap, chargers: ChargerSet,
                 model: VehicleModel, params: TaskParams, headers: vda5050.Headers | None = None,
                 state_interval_s: float = 1.0, visualization_interval_s: float = 0.5,
                 limits: inbound.Limits | None = None) -> None:
        self.vehicle, self.identity = vehicle, identity
        self.limits = inbound.Limits() if limits is None else limits
        self.fault = ""                                  # the last fault of this code a message caused
        self.track, self.chargers, self.model, self.params = track, chargers, model, params
        self.headers = vda5050.Headers(identity) if headers is None else headers
        self.state_interval_s, self.visualization_interval_s = state_interval_s, visualization_interval_s
        self.order = _Order()
        self.action_states: OrderedDict[str, dict[str, Any]] = OrderedDict()
        self._instants: dict[str, Instant] = {}
        self._order_action_ids: set[str] = set()
        self.errors: list[dict[str, Any]] = []
        self.state_requested = self.factsheet_requested = False
        self._tasks = 0
        self._status = vehicle.status()

    # -- incoming ----------------------------------------------------------------------------------

    def receive(self, topic_name: str, payload: bytes) -> None:
        """A payload from the broker: checked (:mod:`raps_fleet.vda5050_inbound`), then handled."""
        try:
            message = inbound.parse(topic_name, payload, self.limits)
        except OrderRejected as rejected:
            self.state_requested = True
            self._error(rejected.error())
            self._bound()
            return
        self.handle(topic_name, message)

    def handle(self, topic_name: str, message: Any) -> None:
        """A decoded message from ``order`` or ``instantActions``; every outcome shows in the next state.

        Nothing raises out of here: what the checks refuse is a validationError, what the vehicle
        cannot do an orderError, and a fault of this code an ``internalError`` (also in ``fault``).
        """
        self.state_requested = True
        try:
            self._status = self.vehicle.status()
            inbound.check(topic_name, message, self.identity, self.limits)
            if topic_name == vda5050.ORDER:
                self._on_order(message)
            else:
                self._on_instant_actions(message)
        except OrderRejected as rejected:
            references = dict(rejected.references)
            references.setdefault("topic", topic_name)
            if isinstance(message, dict) and isinstance(message.get("headerId"), int):
                references.setdefault("headerId", message["headerId"])
            self._error(OrderRejected(rejected.error_type, rejected.description, references).error())
        except Exception as err:  # noqa: BLE001 - a message must not end the vehicle; the fault is reported
            self.fault = f"{topic_name}: {type(err).__name__}: {echo(str(err))}"
            self._error(OrderRejected("internalError", f"the vehicle failed on this message ({self.fault})",
                                      {"topic": topic_name}).error("FATAL"))
        self._bound()

    def malformed(self, topic_name: str, description: str) -> None:
        """A message that could not be decoded at all (§6.6.4.1: a validationError)."""
        self.state_requested = True
        self._error(OrderRejected("validationError", echo(description), {"topic": topic_name}).error())
        self._bound()

    def _error(self, error: dict[str, Any]) -> None:
        """Add an error; one of the same type and text replaces the older (references may differ)."""
        limits = self.limits
        error["errorDescription"] = echo(error["errorDescription"], 4 * inbound.ECHO_CHARS)
        error["errorReferences"] = [{"referenceKey": r["referenceKey"], "referenceValue": echo(r["referenceValue"])}
                                    for r in error.get("errorReferences", [])[:limits.max_error_references]]
        key = (error["errorType"], error["errorDescription"])
        self.errors = [e for e in self.errors if (e["errorType"], e["errorDescription"]) != key] + [error]

    def _bound(self) -> None:
        """Keep the state within the factsheet's maxArrayLens: the oldest finished actions not of the order
        being run go first (then its own finished ones), with the errors that referred to them; then the
        oldest errors."""
        limits = self.limits
        excess = len(self.action_states) - limits.max_action_states
        if excess > 0:
            done = [k for k, v in self.action_states.items() if v["actionStatus"] in DONE and k not in self._instants]
            drop = ([k for k in done if k not in self._order_action_ids] + [k for k in done if k in self._order_action_ids])
            dropped = set(drop[:excess])
            for k in dropped:
                del self.action_states[k]
            self.errors = [e for e in self.errors if not any(r["referenceKey"] == "actionId" and r["referenceValue"]
                                                             in dropped for r in e["errorReferences"])]
        del self.errors[:max(len(self.errors) - limits.max_errors, 0)]

    def _has_order(self) -> bool:
        """§6.6.2 step 3: nodeStates left, or an order action neither FINISHED nor FAILED."""
        return bool(self.order.nodes) or any(self.action_states[a]["actionStatus"] not in DONE
                                             for a in self._order_action_ids if a in self.action_states)

    def _new_task_id(self, order_id: str) -> str:
        self._tasks += 1
        return f"{order_id}#{self._tasks}"

    def _on_order(self, message: Any) -> None:
        check_header(message, "order")
        order_id, update_id = message.get("orderId"), message.get("orderUpdateId")
        current = self.order
        if isinstance(order_id, str) and order_id == current.order_id and not current.cancelled:
            if update_id == current.update_id:
                return                                      # §6.6.4.3: the same update again is ignored
            if isinstance(update_id, int) and update_id < current.update_id:
                raise OrderRejected("orderUpdateError", f"order {order_id}: update {update_id} is older than "
                                                        f"{current.update_id}", {"orderId": order_id,
                                                                                  "orderUpdateId": update_id})
            self._on_update(message)
            return
        if self._has_order():
            raise OrderRejected("orderError", f"still executing order {current.order_id}: cancel it first",
                                {"orderId": order_id})
        plan = parse_order(message, track=self.track, chargers=self.chargers, params=self.params)
        first = plan.nodes[0]
        reach = max(first.deviation_m, self.params.arrival_tolerance_m)
        if abs(first.chainage_m - self._status.position_m) > reach:
            raise OrderRejected("orderError", f"first node {first.node_id} ({first.chainage_m:.1f} m) is not where "
                                              f"the vehicle stands ({self._status.position_m:.1f} m, reach {reach:g} m)",
                                {"orderId": order_id, "nodeId": first.node_id})
        task_id = self._submit(plan, order_id)
        # Accepted: a new order clears the errors and the action states, except running instant actions.
        self.errors = []
        self.action_states = OrderedDict((k, v) for k, v in self.action_states.items()
                                         if k in self._instants and v["actionStatus"] not in DONE)
        self._order_action_ids = set()
        self.order = _Order(order_id=order_id, update_id=plan.order_update_id)
        self._adopt(plan, task_id, first_traversed=True)

    def _submit(self, plan: OrderPlan, order_id: str) -> str:
        """Submit the plan's steps as a task; '' if there are none. Raises on refusal."""
        if not plan.steps:
            return ""
        task_id = self._new_task_id(order_id)
        answer = self.vehicle.submit(Task(task_id, tuple(plan.steps)))
        if not answer.accepted:
            raise OrderRejected("orderError", f"order {order_id} refused: {answer.reason}",
                                {"orderId": order_id, "orderUpdateId": plan.order_update_id})
        return answer.task_id

    def _adopt(self, plan: OrderPlan, task_id: str, *, first_traversed: bool) -> None:
        """Take the plan's nodes, edges and actions into the order being tracked."""
        order = self.order
        order.update_id = plan.order_update_id
        # An update replaces the horizon: keep the base still to go, before the update's first new node.
        bound = plan.nodes[0].sequence_id if plan.nodes else float("inf")
        order.nodes = [n for n in order.nodes if n.released and n.sequence_id < bound]
        order.edges = [e for e in order.edges if e.released and e.sequence_id < bound]
        order.nodes += plan.nodes
        order.edges += plan.edges
        for sequence, ids in plan.finish_on_traversal.items():
            order.finish_on_traversal.setdefault(sequence, []).extend(ids)
        for action in plan.actions:
            state = {**action, "actionStatus": WAITING}
            if not state["actionDescription"]:
                del state["actionDescription"]
            self.action_states[action["actionId"]] = state
            self._order_action_ids.add(action["actionId"])
        if task_id:
            if order.segments and order.segments[-1].task_id == task_id:
                order.segments[-1].links.extend(plan.links)
            else:
                order.segments.append(_Segment(task_id, list(plan.links)))
        if first_traversed and plan.nodes:
            self._traverse(plan.nodes[0].sequence_id)

    def _on_update(self, message: Any) -> None:
        order = self.order
        plan = parse_order(message, track=self.track, chargers=self.chargers, params=self.params, stitching=True)
        first = plan.nodes[0]
        decision = [n for n in order.nodes if n.released]
        stitch = (decision[-1].node_id, decision[-1].sequence_id) if decision else (
            order.last_node_id, order.last_node_sequence_id)
        refs = {"orderId": plan.order_id, "orderUpdateId": plan.order_update_id, "nodeId": first.node_id}
        if (first.node_id, first.sequence_id) != stitch:
            raise OrderRejected("orderUpdateError", f"update {plan.order_update_id} starts at {first.node_id}/"
                                                    f"{first.sequence_id}, not at the last base node "
                                                    f"{stitch[0]}/{stitch[1]}", refs)
        still_open = sum(1 for a in self._order_action_ids if self.action_states.get(a, {}).get("actionStatus")
                         not in (*DONE, None))
        if still_open + len(plan.actions) > self.limits.max_order_actions:
            raise OrderRejected("orderUpdateError", f"update {plan.order_update_id}: {len(plan.actions)} more actions "
                                                    f"than the {self.limits.max_order_actions - still_open} the vehicle "
                                                    "can still track", refs)
        running = self._status.task_id
        segment = order.segments[-1] if order.segments else None
        if plan.steps and segment is not None and segment.task_id in (running, *self._status.queued):
            answer = self.vehicle.extend(segment.task_id, plan.steps)
            if not answer.accepted:
                raise OrderRejected("orderUpdateError", f"update {plan.order_update_id} refused: {answer.reason}", refs)
            task_id = segment.task_id
        else:
            task_id = self._submit(plan, plan.order_id)
        plan.nodes = plan.nodes[1:]           # the stitching node is known already
        self._adopt(plan, task_id, first_traversed=False)

    # -- progress ----------------------------------------------------------------------------------

    def _traverse(self, sequence_id: int) -> None:
        order = self.order
        for node in [n for n in order.nodes if n.sequence_id <= sequence_id]:
            order.last_node_id, order.last_node_sequence_id = node.node_id, node.sequence_id
            order.last_node_chainage_m = node.chainage_m
            for action_id in order.finish_on_traversal.pop(node.sequence_id, []):
                self._set(action_id, "", FINISHED)
        order.nodes = [n for n in order.nodes if n.sequence_id > sequence_id]
        order.edges = [e for e in order.edges if e.sequence_id > sequence_id]

    def sync(self) -> None:
        """Read the vehicle's status and move the order's nodes and actions on."""
        status = self._status = self.vehicle.status()
        order = self.order
        for segment in order.segments:
            ended = status.results.get(segment.task_id)
            if ended is not None:
                done, running = ended.steps_completed, -1
            elif segment.task_id == status.task_id:
                done, running = status.step_index, status.step_index
            else:
                done, running = 0, -1
            for i, link in enumerate(segment.links):
                if i < done:
                    if link.action_id:
                        self._set(link.action_id, "", FINISHED)
                    elif not order.cancelled:
                        self._traverse(link.node_sequence_id)
                elif i == running and link.action_id:
                    self._set(link.action_id, "", RUNNING)
                elif ended is not None and link.action_id:
                    self._set(link.action_id, "", FAILED, ended.reason)
            if ended is not None and ended.outcome not in (OUTCOME_COMPLETED, OUTCOME_CANCELLED):
                kind = "taskFailed" if ended.outcome == OUTCOME_FAILED else "orderError"
                self._error({"errorType": kind, "errorLevel": "WARNING",
                             "errorDescription": f"order {order.order_id}: {ended.reason}",
                             "errorReferences": [{"referenceKey": "orderId", "referenceValue": order.order_id}]})
                order.nodes, order.edges = [], []
        order.segments = [s for s in order.segments if s.task_id not in status.results]
        for action_id, instant in list(self._instants.items()):
            # cancelOrder: FINISHED once the vehicle stands and the order's tasks have ended (§6.6.3)
            finished = {"cancelOrder": not status.driving and all(t in status.results for t in instant.cancelled),
                        "stopCharging": not status.charging,
                        "startCharging": status.charging}[instant.action_type]
            ended = status.results.get(instant.task_id) if instant.task_id else None
            if finished:
                self._set(action_id, instant.action_type, FINISHED)
            elif ended is not None:
                self._set(action_id, instant.action_type, FINISHED if ended.outcome == OUTCOME_COMPLETED else FAILED,
                          ended.reason or "charge target reached before charging began")
            else:
                continue
            del self._instants[action_id]
        self._bound()

    # -- outgoing ----------------------------------------------------------------------------------

    def errors_now(self) -> list[dict[str, Any]]:
        alarms = [{"errorType": a.code, "errorLevel": a.level, "errorDescription": a.text}
                  for a in self._status.alarms]
        room = max(self.limits.max_errors - len(alarms), 0)
        return [*self.errors[len(self.errors) - room:], *alarms] if room else alarms[:self.limits.max_errors]

    def state_message(self) -> dict[str, Any]:
        order, status = self.order, self._status
        since = (abs(status.position_m - order.last_node_chainage_m)
                 if order.last_node_chainage_m is not None else None)
        return vda5050.state(
            self.headers, track=self.track, status=status, order_id=order.order_id,
            order_update_id=order.update_id, last_node_id=order.last_node_id,
            last_node_sequence_id=order.last_node_sequence_id, distance_since_last_node_m=since,
            node_states=[n.state() for n in order.nodes], edge_states=[e.state() for e in order.edges],
            action_states=[dict(a) for a in self.action_states.values()], errors=self.errors_now())

    def events(self) -> tuple:
        """What, when it changes, makes a state worth sending at once (§6.10: the event list)."""
        order, status = self.order, self._status
        return (order.order_id, order.update_id, order.last_node_sequence_id, len(order.nodes), len(order.edges),
                tuple((k, v["actionStatus"]) for k, v in self.action_states.items()), status.driving,
                status.paused, status.charging, tuple(e["errorType"] for e in self.errors_now()))

    def visualization_message(self) -> dict[str, Any]:
        return vda5050.visualization(self.headers, self.track, self._status)

    def factsheet_message(self) -> dict[str, Any]:
        # A vehicle model may state itself (raps_fleet.service_forecast); else the APLA100-E's factsheet.
        build = getattr(self.model, "factsheet", None)
        if build is None:
            return vda5050.factsheet(self.headers, model=self.model, params=self.params,
                                     state_interval_s=self.state_interval_s,
                                     visualization_interval_s=self.visualization_interval_s,
                                     max_string_lens=self.limits.string_lens(), max_array_lens=self.limits.array_lens())
        return build(self.headers, params=self.params, state_interval_s=self.state_interval_s,
                     visualization_interval_s=self.visualization_interval_s,
                     max_string_lens=self.limits.string_lens(), max_array_lens=self.limits.array_lens())

    def connection_message(self, state: str) -> dict[str, Any]:
        return vda5050.connection(self.headers, state)
