"""When a lockstep node steps: its inputs filed by stamp, the clock's horizon, its tap batches.

A plain state machine, no rclpy: the node feeds it every clock value and input message it receives
and carries out the actions it returns, in order (docs/DESIGN.md, "Graph step protocol").

- A clock value ``t`` allows every step stamped ``<= t``.
- Step 0 (``t_0 = 0``) takes no input: the component's initial output.
- Step ``k >= 1`` (``t_k = k·dt``) is taken once the clock allows it and the scheduler holds, for
  every input, the message stamped ``t_{k-1}`` (``t_k`` for a same-step input); a node without inputs
  (the service vehicle's cycle-driven vehicle) steps on the clock alone. Messages are filed
  by the step they feed, so neither arrival order nor the node's own clock changes what is computed.
  A message for step 0 or for a step already taken is dropped; a second message for the same step
  and input replaces the first.
- Diagnostics are due at step 0 and then at the first step at or after each whole period.
- A recording-tap batch is due after every ``tap_steps`` steps, and whenever the clock stops the node
  with steps not yet batched, so that a batch never waits for a clock that waits for it.
- What the next step waits for (:meth:`StepScheduler.waiting_for`: the clock, or which inputs) is
  what a node reports while it waits.
- A leaf with batched inputs hands over its peers' tap batches whole (:meth:`StepScheduler.on_batch`):
  the messages of its input topics are filed as if they had arrived one by one, the rest ignored.
"""
from __future__ import annotations

from typing import Any, Callable, Iterable, NamedTuple, Protocol, Sequence, Union

NS_PER_S = 1_000_000_000


class StepInput(Protocol):
    """What the scheduler needs of one input: its ``step`` keyword, its topic (to pick it out of a tap
    batch), whether step k reads it at t_k instead of t_{k-1}, and how a message becomes the value."""

    @property
    def keyword(self) -> str: ...

    @property
    def topic(self) -> str: ...

    @property
    def same_step(self) -> bool: ...

    @property
    def decode(self) -> Callable[[Any], Any]: ...


class Step(NamedTuple):
    """Take step ``k`` at ``t_ns`` with ``inputs`` by keyword (None at step 0: publish the initial
    output); with ``diagnostics``, publish the node's status at ``t_ns`` too."""

    k: int
    t_ns: int
    inputs: dict[str, Any] | None
    diagnostics: bool


class TapBatch(NamedTuple):
    """Send the messages kept since the last batch to the recorder, stamped ``t_ns`` (the last step)."""

    t_ns: int


Action = Union[Step, TapBatch]


class Waiting(NamedTuple):
    """What step ``k`` (stamped ``t_ns``) waits for: a clock value ``>= t_ns`` (``clock``), or the
    inputs of ``inputs`` (their keywords)."""

    k: int
    t_ns: int
    clock: bool
    inputs: tuple[str, ...]


class StepScheduler:
    """The stepping state machine of one lockstep node (see the module docstring).

    ``stamp_of(message)`` is a message's stamp [ns]; ``decode(message)`` of its input, the value the
    step receives. ``next_k`` is the step to take next, ``horizon_ns`` the latest clock value.
    """

    def __init__(self, dt_ns: int, inputs: Sequence[StepInput], *, stamp_of: Callable[[Any], int],
                 tap_steps: int, diagnostics_period_ns: int = NS_PER_S) -> None:
        if dt_ns <= 0:
            raise ValueError(f"dt_ns = {dt_ns} must be > 0")
        if tap_steps < 1:
            raise ValueError(f"tap_steps = {tap_steps} must be >= 1")
        for what in ("keyword", "topic"):
            names = [getattr(i, what) for i in inputs]
            if len(set(names)) != len(names):
                raise ValueError(f"two inputs share a {what}: {names}")
        self.dt_ns = dt_ns
        self.next_k = 0
        self.horizon_ns = -1
        self._stamp_of = stamp_of
        self._tap_steps = tap_steps
        self._period_ns = diagnostics_period_ns
        # (keyword, decode, lag): a message stamped s feeds the step stamped s + lag.
        self._filing = tuple((i.keyword, i.decode, 0 if i.same_step else dt_ns) for i in inputs)
        self._filing_by_topic = {i.topic: f for i, f in zip(inputs, self._filing)}
        self._n_inputs = len(self._filing)
        self._pending: dict[int, dict[str, Any]] = {}
        self._unbatched = 0
        self._next_diagnostics_ns = 0

    def on_clock(self, clock_ns: int) -> list[Action]:
        """A clock value: the steps it newly allows (none if it is not later than the last)."""
        if clock_ns <= self.horizon_ns:
            return []
        self.horizon_ns = clock_ns
        return self._advance()

    def on_message(self, index: int, message: Any) -> list[Action]:
        """A message of input ``index`` (position in ``inputs``)."""
        keyword, decode, lag_ns = self._filing[index]
        self._hold(keyword, decode, lag_ns, message)
        return self._advance()

    def on_batch(self, messages: Iterable[tuple[str, Any]]) -> list[Action]:
        """A peer's tap batch as (topic, message) pairs: the messages of this node's input topics."""
        filing = self._filing_by_topic
        for topic, message in messages:
            entry = filing.get(topic)
            if entry is not None:
                keyword, decode, lag_ns = entry
                self._hold(keyword, decode, lag_ns, message)
        return self._advance()

    def waiting_for(self) -> Waiting:
        """What step ``next_k`` waits for: the clock, or the keywords of the inputs not yet held
        (in the order of ``inputs``); neither once it can be taken (it never waits then)."""
        t_ns = self.next_k * self.dt_ns
        if t_ns > self.horizon_ns:
            return Waiting(self.next_k, t_ns, True, ())
        if not self.next_k:
            return Waiting(0, 0, False, ())
        held = self._pending.get(t_ns, {})
        return Waiting(self.next_k, t_ns, False,
                       tuple(keyword for keyword, _, _ in self._filing if keyword not in held))

    def pending_steps(self) -> list[int]:
        """Stamps [ns] of the steps some but not all of whose inputs are held."""
        return sorted(self._pending)

    def _hold(self, keyword: str, decode: Callable[[Any], Any], lag_ns: int, message: Any) -> None:
        feeds = self._stamp_of(message) + lag_ns
        if feeds == 0 or feeds < self.next_k * self.dt_ns:
            return  # step 0 takes no input; a step already taken (one publisher per topic: never)
        slot = self._pending.get(feeds)
        if slot is None:
            self._pending[feeds] = slot = {}
        slot[keyword] = decode(message)

    def _advance(self) -> list[Action]:
        """Every step the clock and the held inputs allow, each followed by the batch it completes."""
        actions: list[Action] = []
        while True:
            t_ns = self.next_k * self.dt_ns
            if t_ns > self.horizon_ns:
                if self._unbatched:
                    actions.append(TapBatch(t_ns - self.dt_ns))
                    self._unbatched = 0
                return actions
            inputs: dict[str, Any] | None = None
            if self.next_k and not self._n_inputs:
                inputs = {}  # a node without inputs (the service vehicle's drive cycle): the clock alone
            elif self.next_k:
                inputs = self._pending.get(t_ns)
                if inputs is None or len(inputs) < self._n_inputs:
                    return actions
                del self._pending[t_ns]
            diagnostics = t_ns >= self._next_diagnostics_ns
            if diagnostics:
                self._next_diagnostics_ns = (t_ns // self._period_ns + 1) * self._period_ns
            actions.append(Step(self.next_k, t_ns, inputs, diagnostics))
            self.next_k += 1
            self._unbatched += 1
            if self._unbatched >= self._tap_steps:
                actions.append(TapBatch(t_ns))
                self._unbatched = 0
