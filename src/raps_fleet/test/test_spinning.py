"""SpinThread.stop (shutdown_when_idle): callbacks in flight finish before the executor goes, their errors surface."""
from __future__ import annotations

import gc
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.callback_groups import ReentrantCallbackGroup  # noqa: E402
from rclpy.executors import MultiThreadedExecutor  # noqa: E402

from raps_fleet.spinning import SpinThread  # noqa: E402


def _spin_timers(callback, spin_s: float, timers: int = 1):
    """A SpinThread of a node whose timers run ``callback`` on a two-thread executor, ``spin_s`` on.

    With more timers than threads (reentrant), handlers wait in the pool when the spinning stops.
    """
    context = rclpy.context.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("spinning_test", context=context)
    group = ReentrantCallbackGroup()
    for _ in range(timers):
        node.create_timer(0.02, callback, callback_group=group)
    executor = MultiThreadedExecutor(num_threads=2, context=context)
    executor.add_node(node)
    spin = SpinThread(executor)
    time.sleep(spin_s)
    return context, node, spin


def _close(context, node) -> None:
    node.destroy_node()
    context.try_shutdown()


def test_handlers_still_waiting_run_and_leave_nothing_behind(capsys):
    context, node, spin = _spin_timers(lambda: time.sleep(0.2), spin_s=0.1, timers=4)
    try:
        spin.stop()
    finally:
        _close(context, node)
    time.sleep(0.5)                            # what was left in the pool has run by now
    del spin
    gc.collect()
    assert capsys.readouterr().err == ""


def test_a_callbacks_error_is_raised_not_printed_later(capsys):
    def fails_after_the_spinning_stopped() -> None:
        time.sleep(0.3)
        raise ValueError("the callback's own error")

    context, node, spin = _spin_timers(fails_after_the_spinning_stopped, spin_s=0.1)
    try:
        with pytest.raises(ValueError, match="the callback's own error"):
            spin.stop()
    finally:
        _close(context, node)
    del spin
    gc.collect()
    assert "never retrieved" not in capsys.readouterr().err
