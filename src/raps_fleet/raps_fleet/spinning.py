"""Shutting a MultiThreadedExecutor down without losing or scattering its callbacks' errors.

rclpy 7.1 (Jazzy) ``Executor.shutdown()`` destroys the executor's guard condition without the wait
for running callbacks that its docstring promises (the wait sits under ``if not
self._is_shutdown`` right after the flag is set; ros2/rclpy#968, #1666), and MultiThreadedExecutor
never joins its thread pool. A callback still running then fails on the destroyed guard condition;
its handler task, never read because nothing spins any more, prints "The following exception was
never retrieved" whenever the garbage collector reaches it — in a test, into some later test's
stderr. ``shutdown_when_idle`` waits for the handlers first and raises a callback's own error;
``SpinThread`` spins an executor beside the caller (a fleet manager in one's own process, a test) and
stops it that way.
"""

from __future__ import annotations

import threading
import time

from rclpy.executors import Executor

POLL_S = 0.01


def shutdown_when_idle(executor: Executor, timeout_s: float = 5.0) -> None:
    """Wait up to ``timeout_s`` for the callbacks in flight, shut ``executor`` down, raise their error.

    Call it after the loop spinning ``executor`` has returned and before its nodes are destroyed.
    The handler tasks are MultiThreadedExecutor's ``_futures`` (no public accessor); any other
    executor runs its callbacks inside ``spin_once`` and has none in flight by then.
    """
    handlers = list(getattr(executor, "_futures", ()))
    deadline = time.monotonic() + timeout_s
    while any(not task.done() for task in handlers) and time.monotonic() < deadline:
        time.sleep(POLL_S)
    executor.shutdown(timeout_sec=0)
    errors = [task.exception() for task in handlers if task.done()]
    for error in errors:
        if error is not None:
            raise error


class SpinThread:
    """Spin ``executor`` in a daemon thread until :meth:`stop`."""

    def __init__(self, executor: Executor, period_s: float = 0.05) -> None:
        self.executor = executor
        self._period_s = period_s
        self._spinning = True
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while self._spinning:
            self.executor.spin_once(timeout_sec=self._period_s)

    def stop(self, timeout_s: float = 5.0) -> None:
        """End the spinning, then :func:`shutdown_when_idle`; before the executor's nodes are destroyed."""
        self._spinning = False
        self._thread.join(timeout=timeout_s)
        shutdown_when_idle(self.executor, timeout_s)
