"""A MultiThreadedExecutor that does not busy-wait, and shutting one down without losing its callbacks' errors.

rclpy 7.1's ``Executor._wait_for_ready_callbacks`` offers again, on every pass and without waiting,
every task that is queued in the pool but not started yet, and ``MultiThreadedExecutor`` submits each
offer to its pool once more and appends it to ``_futures``. While one handler waits for a pool
thread, the spin thread therefore loops flat out holding the GIL, the pool starts handlers later
still, and the state locks in (a task server beside a 100 Hz stand-in: thousands of ``spin_once``
calls a second, ``_futures`` in the thousands for a handful of tasks, the stand-in ticking 4-5 times a
second). :class:`PoolExecutor` submits a task once and, when it is offered again while still queued,
waits (bounded) for a pool thread to start it. High-rate subscriptions on such an executor are also
created with :data:`NO_DEFAULT_EVENTS`: the incompatible-QoS/type handlers rclpy adds to every
subscription stay in the wait set while the subscription waits for its handler, and make ``rmw_wait``
return at once with nothing ready (cf. ros2/rmw_fastrtps#833).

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
from typing import Callable

from rclpy._rclpy_pybind11 import RCLError
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import (ConditionReachedException, Executor, ExternalShutdownException, MultiThreadedExecutor,
                             ShutdownException, TimeoutException)
from rclpy.task import Task

POLL_S = 0.01
# How long the spin thread waits for a pool thread to start a task it was offered again [s]; bounded
# so that a pool busy with long handlers (a goal runs for its whole task) does not stall the spinning.
QUEUED_WAIT_S = 0.05


def no_default_events() -> SubscriptionEventCallbacks:
    """Event callbacks for a subscription whose QoS events nothing reads: no handlers in the wait set.

    For best-effort, volatile subscriptions, which are compatible with every publisher's QoS, so the
    incompatible-QoS warning the default handler would log cannot occur.
    """
    return SubscriptionEventCallbacks(use_default_callbacks=False)


class PoolExecutor(MultiThreadedExecutor):
    """A MultiThreadedExecutor that hands each ready task to its thread pool once (see the module docstring)."""

    def __init__(self, num_threads: int | None = None, *, context=None) -> None:
        super().__init__(num_threads=num_threads, context=context)
        self._queued: dict[Task, threading.Event] = {}
        self._queued_lock = threading.Lock()

    def _run(self, task: Task, started: threading.Event) -> None:
        started.set()
        try:
            task()
        finally:
            with self._queued_lock:
                # A coroutine that awaits comes back not done: its next offer is submitted again.
                if self._queued.get(task) is started:
                    del self._queued[task]

    def _spin_once_impl(self, timeout_sec=None, wait_condition: Callable[[], bool] = lambda: False) -> None:
        try:
            handler, _entity, _node = self.wait_for_ready_callbacks(timeout_sec, None, wait_condition)
        except (ExternalShutdownException, ShutdownException, TimeoutException, ConditionReachedException):
            return
        with self._queued_lock:
            started = self._queued.get(handler)
            fresh = started is None
            if started is None:
                started = self._queued[handler] = threading.Event()
        if fresh:
            self._executor.submit(self._run, handler, started)
            self._futures.append(handler)
        else:
            started.wait(QUEUED_WAIT_S)          # queued already: let a pool thread take it
        for future in self._futures[:]:
            if future.done():
                self._futures.remove(future)
                future.result()                  # raise the callback's error here, as rclpy does


def spin_until_shutdown(executor: Executor, period_s: float = 0.25) -> None:
    """Spin ``executor`` until its context shuts down or SIGINT arrives (the caller then calls
    :func:`shutdown_when_idle`). SIGTERM shuts the context down under a waiting executor (rclpy's
    signal handler): the RCLError that raises then ends the loop like the shutdown it is."""
    try:
        while executor.context.ok():
            executor.spin_once(timeout_sec=period_s)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        if executor.context.ok():
            raise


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
