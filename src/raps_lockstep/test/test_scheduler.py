"""The stepping state machine of a lockstep node, without rclpy (raps_lockstep.scheduler).

Messages here are (stamp [ns], value) pairs: ``stamp_of`` takes the first, ``decode`` the second.
"""
from __future__ import annotations

import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import pytest
from hypothesis import given, strategies as st

from raps_core import cdr
from raps_lockstep.scheduler import Step, StepScheduler, TapBatch, Waiting
from raps_lockstep.tap import TapBuffer, wire_bytes

DT = 100_000_000  # 0.1 s
S = 1_000_000_000


def value_of(message: tuple[int, Any]) -> Any:
    return message[1]


@dataclass(frozen=True)
class In:
    keyword: str
    topic: str
    same_step: bool = False
    decode: Callable[[Any], Any] = value_of


def scheduler(*inputs: In, tap_steps: int = 16, dt_ns: int = DT) -> StepScheduler:
    return StepScheduler(dt_ns, inputs or (In("a", "topic/a"), In("b", "topic/b")),
                         stamp_of=lambda message: message[0], tap_steps=tap_steps)


def steps(actions) -> list[tuple[int, dict | None]]:
    return [(a.k, a.inputs) for a in actions if isinstance(a, Step)]


def feed(s: StepScheduler, k: int, value: str = "") -> list:
    """Both inputs of step k (stamped t_{k-1})."""
    return s.on_message(0, ((k - 1) * DT, f"a{k}{value}")) + s.on_message(1, ((k - 1) * DT, f"b{k}{value}"))


def test_step_0_takes_no_input_and_any_clock_allows_it():
    s = scheduler()
    assert s.on_message(0, (0, "a1")) == []          # no clock yet: nothing allowed
    actions = s.on_clock(0)
    assert actions == [Step(0, 0, None, True), TapBatch(0)]  # the clock stops it at step 1: batch
    assert s.next_k == 1


def test_step_k_waits_for_the_clock_and_every_input_of_the_step_before():
    s = scheduler()
    s.on_clock(0)
    assert feed(s, 1) == []                           # inputs held, clock at t_0
    assert steps(s.on_clock(DT)) == [(1, {"a": "a1", "b": "b1"})]
    assert s.on_clock(2 * DT) == []                   # clock ahead, inputs missing: no step, no batch
    assert s.on_message(0, (DT, "a2")) == []          # one of two inputs
    assert steps(s.on_message(1, (DT, "b2"))) == [(2, {"a": "a2", "b": "b2"})]


def test_a_node_without_inputs_steps_on_the_clock_alone():
    # The service vehicle's drive cycle: nothing feeds it, the clock paces it.
    s = StepScheduler(DT, (), stamp_of=lambda message: message[0], tap_steps=16)
    actions = s.on_clock(3 * DT)
    assert steps(actions) == [(0, None), (1, {}), (2, {}), (3, {})]
    assert actions[-1] == TapBatch(3 * DT)
    assert s.on_clock(3 * DT) == []
    assert s.waiting_for() == Waiting(4, 4 * DT, True, ())


def test_what_the_next_step_waits_for():
    s = scheduler()
    assert s.waiting_for() == Waiting(0, 0, True, ())            # no clock yet
    s.on_clock(0)
    assert s.waiting_for() == Waiting(1, DT, True, ())           # step 0 taken, the clock stopped it
    s.on_clock(5 * DT)
    assert s.waiting_for() == Waiting(1, DT, False, ("a", "b"))  # clock ahead: both inputs missing
    s.on_message(1, (0, "b1"))
    assert s.waiting_for() == Waiting(1, DT, False, ("a",))
    s.on_message(0, (0, "a1"))
    assert s.waiting_for() == Waiting(2, 2 * DT, False, ("a", "b"))


def test_a_clock_allows_every_step_up_to_it_and_no_further():
    s = scheduler()
    for k in range(1, 6):
        feed(s, k)
    actions = s.on_clock(3 * DT)
    assert [k for k, _ in steps(actions)] == [0, 1, 2, 3]
    assert s.pending_steps() == [4 * DT, 5 * DT]
    assert s.on_clock(3 * DT) == [] and s.on_clock(2 * DT) == []   # not later: nothing new
    assert [k for k, _ in steps(s.on_clock(10 * DT))] == [4, 5]


@given(st.permutations([(k, i) for k in range(1, 9) for i in (0, 1)]), st.integers(1, 8))
def test_arrival_order_does_not_change_what_is_stepped(order, window):
    """Messages of steps 1-8 in any order, the clock `window` steps ahead of the last step taken."""
    s = scheduler()

    def clock() -> list:
        # As the orchestrator does: the clock follows the steps taken, until none is.
        taken = []
        while new := steps(s.on_clock((s.next_k - 1 + window) * DT)):
            taken += new
        return taken

    taken = clock()
    for k, i in order:
        taken += steps(s.on_message(i, ((k - 1) * DT, f"{'ab'[i]}{k}"))) + clock()
    assert taken == [(0, None)] + [(k, {"a": f"a{k}", "b": f"b{k}"}) for k in range(1, 9)]


def test_a_second_message_replaces_the_first_and_a_late_one_is_dropped():
    s = scheduler()
    s.on_clock(0)
    feed(s, 1, "-first")
    s.on_message(0, (0, "a1-second"))
    assert steps(s.on_clock(DT)) == [(1, {"a": "a1-second", "b": "b1-first"})]
    feed(s, 1, "-late")                               # for a step already taken
    assert s.pending_steps() == []


def test_a_same_step_input_feeds_the_step_of_its_own_stamp():
    s = scheduler(In("power_flow", "power_flow"), In("pack", "battery/pack", same_step=True))
    s.on_clock(5 * DT)
    assert s.on_message(1, (0, "pack0")) == []        # t_0 feeds step 0, which takes no input
    assert s.pending_steps() == []
    assert s.on_message(0, (0, "flow0")) == []        # step 1 still needs the pack stamped t_1
    assert steps(s.on_message(1, (DT, "pack1"))) == [(1, {"power_flow": "flow0", "pack": "pack1"})]


def test_a_tap_batch_every_tap_steps_steps_and_when_the_clock_stops_the_node():
    s = scheduler(tap_steps=4)
    for k in range(1, 11):
        feed(s, k)
    actions = s.on_clock(10 * DT)
    batches = [a.t_ns for a in actions if isinstance(a, TapBatch)]
    assert batches == [3 * DT, 7 * DT, 10 * DT]       # after steps 3 and 7; the clock stops step 11
    # Each batch follows the step it completes.
    assert [type(a).__name__[0] for a in actions] == list("SSSSTSSSSTSSST")
    # Clock ahead, inputs missing: the node waits for a peer, not for the clock, so no batch.
    assert s.on_clock(20 * DT) == []
    assert s.on_message(0, (10 * DT, "a11")) == []
    assert s.on_message(1, (10 * DT, "b11")) == [Step(11, 11 * DT, {"a": "a11", "b": "b11"}, False)]


def test_a_batch_is_sent_once_per_stop_of_the_clock():
    s = scheduler(tap_steps=4)
    feed(s, 1)
    assert s.on_clock(DT)[-1] == TapBatch(DT)
    assert feed(s, 2) == []                            # held for a clock that has not come yet
    assert s.on_message(0, (DT, "a2")) == []          # a duplicate while stopped: nothing to batch


def test_diagnostics_at_the_first_step_at_or_after_each_whole_second():
    s = scheduler(In("x", "x"), dt_ns=300_000_000)
    for k in range(1, 16):
        s.on_message(0, ((k - 1) * 300_000_000, k))
    due = [a.t_ns for a in s.on_clock(5 * S) if isinstance(a, Step) and a.diagnostics]
    assert due == [0, 1_200_000_000, 2_100_000_000, 3_000_000_000, 4_200_000_000]


def test_a_leaf_takes_its_inputs_out_of_its_peers_tap_batches():
    s = scheduler(In("power_flow", "power_flow"), In("pack", "battery/pack", same_step=True))
    assert steps(s.on_clock(10 * DT)) == [(0, None)]
    supervisor = [("drive/command", (k * DT, "cmd")) for k in range(3)] \
        + [("power_flow", (k * DT, f"flow{k}")) for k in range(3)] + [("diagnostics", (0, "status"))]
    battery = [(t, (k * DT, f"{t}{k}")) for k in range(4) for t in ("battery/pack", "battery/state")]
    assert s.on_batch(supervisor) == []               # the pack of t_1 is still missing
    assert steps(s.on_batch(battery)) == [
        (k, {"power_flow": f"flow{k - 1}", "pack": f"battery/pack{k}"}) for k in (1, 2, 3)]
    assert s.pending_steps() == []                    # other topics were not kept


@pytest.mark.parametrize("inputs, match", [
    ((In("a", "x"), In("a", "y")), "share a keyword"),
    ((In("a", "x"), In("b", "x")), "share a topic"),
])
def test_inputs_must_differ_in_keyword_and_topic(inputs, match):
    with pytest.raises(ValueError, match=match):
        scheduler(*inputs)


def test_the_tap_buffer_batches_what_was_kept_as_a_subscriber_receives_it():
    tap = TapBuffer()
    assert tap.take_batch(0) is None
    tap.keep("odom", b"\x00\x01\x00\x00abcde")
    tap.keep("diagnostics", b"\x00\x01\x00\x00wxyz")
    batch = tap.take_batch(7 * DT)
    assert len(tap) == 0 and tap.take_batch(8 * DT) is None
    assert cdr.cdr_stamp_ns(batch) == 7 * DT
    assert cdr.decode_record_batch(batch) == [("odom", b"\x00\x01\x00\x00abcde\x00\x00\x00"),
                                              ("diagnostics", b"\x00\x01\x00\x00wxyz")]
    assert wire_bytes(b"abc") == b"abc\x00" and wire_bytes(b"abcd") == b"abcd"


def test_scheduler_and_tap_import_without_rclpy():
    src = Path(__file__).resolve().parents[1]
    code = ("import sys; sys.modules.update(dict.fromkeys(['rclpy', 'raps_msgs', 'rcl_interfaces']))\n"
            "import raps_lockstep.scheduler, raps_lockstep.tap")
    completed = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                               env={"PYTHONPATH": f"{src}:{src.parent / 'raps_core'}"})
    assert completed.returncode == 0, completed.stderr
