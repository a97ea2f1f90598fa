"""A child process that does not outlive the thread that started it (Linux ``PR_SET_PDEATHSIG``)."""
from __future__ import annotations

import ctypes
import os
import signal
from typing import Callable

PR_SET_PDEATHSIG = 1   # linux/prctl.h


def die_with_parent(signum: int = signal.SIGKILL) -> Callable[[], None] | None:
    """A ``preexec_fn`` that makes the child receive ``signum`` when the starting thread dies, or None
    where ``prctl`` is not available (not Linux).

    The libc function is looked up here, in the parent: the child, between fork and exec, only calls
    it (no import, no library loading) and compares its parent with the one it was forked from.
    """
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    prctl.argtypes = [ctypes.c_int, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong, ctypes.c_ulong]
    prctl.restype = ctypes.c_int
    parent = os.getpid()
    sent = int(signum)

    def preexec() -> None:
        prctl(PR_SET_PDEATHSIG, sent, 0, 0, 0)
        if os.getppid() != parent:   # the parent died before the prctl: nobody would stop us
            os._exit(1)

    return preexec
