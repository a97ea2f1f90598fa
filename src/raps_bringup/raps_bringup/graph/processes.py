"""Node processes of a graph run: their command lines, starting them with a log file, stopping them.

Each node runs as its own process (the installed ``ros2 run`` executable, or ``python -m <module>``
in a source tree) in its own session, so a terminal's Ctrl-C reaches the orchestrator alone, which
then stops the nodes in order. Stopping escalates SIGINT, SIGTERM, SIGKILL, each after a grace
period, to the whole process group, and reaps every process.

A node dies with the orchestrator from its first instruction: it is started with
``PR_SET_PDEATHSIG`` = SIGKILL (Linux ``prctl``, set between fork and exec), so a ``kill -9`` of the
orchestrator at any moment leaves no node running; a child whose parent died before the ``prctl``
took effect sees a new parent and exits at once.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from raps_core.child_process import die_with_parent
from raps_core.graph import NodeSpec

STOP_GRACE_S = 2.0
LOG_TAIL_LINES = 6
# The composed mode's process: several lockstep nodes on one executor (raps_lockstep.container).
CONTAINER = NodeSpec("raps_container", "raps_lockstep", "raps_container", "raps_lockstep.container")


def node_command(spec: NodeSpec) -> list[str]:
    """The command that starts ``spec``: the installed executable if its package is installed.

    ``ros2 run`` layout: ``<prefix>/lib/<package>/<executable>``. In a source tree (no install) the
    module runs with this interpreter, which must then find the package on PYTHONPATH.
    """
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        installed = Path(get_package_prefix(spec.package)) / "lib" / spec.package / spec.executable
    except PackageNotFoundError:
        installed = None
    if installed is not None and os.access(installed, os.X_OK):
        return [str(installed)]
    return [sys.executable, "-m", spec.module]


def ros_value(value: Any) -> str:
    """A ``-p name:=value`` value that ROS parses back to the same Python value and type."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, int):
        return str(value)
    return json.dumps(str(value))


def ros_arguments(namespace: str, params_file: Path, parameters: Mapping[str, Any]) -> list[str]:
    """``--ros-args``: the namespace ("" = the root), the parameter file, then ``parameters`` as
    ``-p`` overrides in their order (a later one wins over the file)."""
    args = ["--ros-args"]
    if namespace:
        args += ["-r", f"__ns:={namespace}"]
    args += ["--params-file", str(params_file)]
    for name, value in parameters.items():
        args += ["-p", f"{name}:={ros_value(value)}"]
    return args


def container_arguments(nodes: Sequence[tuple[str, list[str]]]) -> list[str]:
    """The ``raps_container`` arguments of ``nodes``: ``--node NAME`` and its own ``--ros-args`` each."""
    args: list[str] = []
    for name, ros_args in nodes:
        args += ["--node", name, *ros_args]
    return args


class NodeProcess:
    """One node process with its log file; stopped by escalating signals to its process group."""

    def __init__(self, spec: NodeSpec, namespace: str, command: list[str], log_path: Path,
                 env: Mapping[str, str] | None = None) -> None:
        self.spec = spec
        self.namespace = namespace
        self.label = f"{namespace}/{spec.name}" if namespace else spec.name
        self.command = command
        self.log_path = log_path
        # The environment of the node (None: this process's); the run's ROS domain is in it.
        self.env = dict(env) if env is not None else None
        self.popen: subprocess.Popen | None = None
        self.cpu_s_at_stop = math.nan

    @property
    def pid(self) -> int | None:
        return None if self.popen is None else self.popen.pid

    def start(self) -> None:
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        with open(self.log_path, "wb") as log:
            # Own session: a terminal's Ctrl-C reaches the orchestrator only, which then stops
            # the nodes in order (and closes the bag) instead of racing them.
            self.popen = subprocess.Popen(self.command, stdin=subprocess.DEVNULL, stdout=log,
                                          stderr=subprocess.STDOUT, start_new_session=True,
                                          env=self.env, preexec_fn=die_with_parent(signal.SIGKILL))

    def poll(self) -> int | None:
        return None if self.popen is None else self.popen.poll()

    def signal(self, signum: int) -> None:
        if self.popen is not None and self.popen.poll() is None:
            try:
                os.killpg(self.popen.pid, signum)
            except ProcessLookupError:
                pass

    def _stat(self) -> list[str] | None:
        """The fields of /proc/<pid>/stat after the command name (state first); None if gone."""
        if self.popen is None:
            return None
        try:
            return Path(f"/proc/{self.popen.pid}/stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            return None

    def cpu_s(self) -> float:
        """User + system CPU seconds used so far (Linux /proc; NaN where unavailable)."""
        fields = self._stat()
        if fields is None:
            return math.nan
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def note_cpu(self) -> None:
        """Keep the CPU time used so far (the process is about to be stopped)."""
        self.cpu_s_at_stop = self.cpu_s()

    def state(self) -> str:
        """The kernel's process state letter (R running, S sleeping, T stopped, ...); "" if gone."""
        fields = self._stat()
        return fields[0] if fields else ""

    def log_tail(self, lines: int = LOG_TAIL_LINES) -> str:
        try:
            text = self.log_path.read_text(errors="replace").strip().splitlines()
        except OSError:
            return ""
        return "\n".join("    " + line for line in text[-lines:])


def describe_exit(code: int) -> str:
    """An exit code as ``raps run`` reports it: a negative one with the signal that killed it."""
    if code < 0:
        try:
            return f"{code} (killed by {signal.Signals(-code).name})"
        except ValueError:
            return str(code)
    return str(code)


def stop_processes(processes: Sequence[NodeProcess], grace_s: float = STOP_GRACE_S) -> None:
    """Stop every process: SIGINT, then SIGTERM, then SIGKILL, each after ``grace_s``; reap all."""
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        alive = [p for p in processes if p.poll() is None]
        if not alive:
            break
        for p in alive:
            p.signal(signum)
        deadline = time.monotonic() + grace_s
        while time.monotonic() < deadline and any(p.poll() is None for p in alive):
            time.sleep(0.02)
    for p in processes:
        if p.popen is not None:
            try:
                p.popen.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                pass
