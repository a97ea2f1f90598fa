"""A child started with ``die_with_parent`` gets its signal when the thread that started it ends."""
from __future__ import annotations

import signal
import subprocess
import sys
import threading

import pytest

from raps_core.child_process import die_with_parent

CHILD = ("import signal, sys, time\n"
         "signal.signal(signal.SIGINT, lambda *_: sys.exit(7))\n"
         "print('ready', flush=True)\n"
         "time.sleep(60)\n")


def test_the_child_gets_the_signal_when_its_starting_thread_ends():
    preexec = die_with_parent(signal.SIGINT)
    if preexec is None:
        pytest.skip("no prctl here (not Linux)")
    started: list[subprocess.Popen] = []

    def start() -> None:   # starts the child and ends at once, as a worker thread that died would
        child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True,
                                 preexec_fn=preexec)
        assert child.stdout.readline().strip() == "ready"
        started.append(child)

    thread = threading.Thread(target=start)
    thread.start()
    thread.join()
    (child,) = started
    assert child.wait(timeout=20.0) == 7


def test_without_it_the_child_runs_on():
    started: list[subprocess.Popen] = []

    def start() -> None:
        child = subprocess.Popen([sys.executable, "-c", CHILD], stdout=subprocess.PIPE, text=True)
        child.stdout.readline()
        started.append(child)

    thread = threading.Thread(target=start)
    thread.start()
    thread.join()
    (child,) = started
    try:
        with pytest.raises(subprocess.TimeoutExpired):
            child.wait(timeout=1.0)
    finally:
        child.kill()
        child.wait()
