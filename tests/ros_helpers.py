"""Run processes in the built RAPS environment from tests, and always get rid of them again.

``built_environment()`` is the environment of ``source scripts/env.sh`` (venv + ros2_ws overlay), so
these helpers work under ``scripts/test`` and under a bare ``pytest`` alike, as long as
``scripts/setup`` has built the workspace. ``started(...)`` is a context manager that stops the
process on exit with SIGINT, then SIGTERM, then SIGKILL (processes spinning an EventsExecutor were
seen surviving SIGTERM), and reaps it. Nothing here imports rclpy.
"""

from __future__ import annotations

import contextlib
import functools
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TypeVar

T = TypeVar('T')

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = ROOT / 'scripts'
INSTALL = ROOT / 'ros2_ws' / 'install'
ENV_SH = SCRIPTS / 'env.sh'

# raps_bringup.graph.graph_run.FOREIGN_DISCOVERY_ENV (this module imports no RAPS package).
FOREIGN_DISCOVERY_ENV = 'RAPS_FOREIGN_DISCOVERY_S'
# Seconds granted to each stop signal before escalating to the next.
STOP_GRACE_S = (5.0, 3.0, 3.0)


@functools.cache
def _sourced_environment() -> dict[str, str]:
    completed = subprocess.run(
        ['bash', '-c', 'source "$1" >&2 && env -0', 'env.sh', str(ENV_SH)],
        capture_output=True, check=False, env=os.environ.copy())
    if completed.returncode != 0:
        raise RuntimeError(f'source scripts/env.sh failed (run scripts/setup first): '
                           f'{completed.stderr.decode(errors="replace").strip()}')
    pairs = (item.split('=', 1) for item in completed.stdout.decode().split('\0') if '=' in item)
    return dict(pairs)


def built_environment(overrides: Mapping[str, str] | None = None) -> dict[str, str]:
    """A fresh copy of the built environment, with ``overrides`` applied.

    ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE come from this process's environment (set per
    test session by conftest.py) so that every child of one test run shares one isolated domain.
    """
    env = dict(_sourced_environment())
    for name in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE', 'RAPS_DOMAIN_LEASE_FD'):
        if name in os.environ:
            env[name] = os.environ[name]
    # Children print as they go, so a timeout still shows how far they got.
    env['PYTHONUNBUFFERED'] = '1'
    # A graph run waits (or, with localhost-only discovery, watches) this long for a foreign graph: only
    # the tests of the refusal and of outside subscribers need it (they remove or set the variable).
    env[FOREIGN_DISCOVERY_ENV] = '0'
    if overrides:
        env.update(overrides)
    return env


def installed_executable(package: str, executable: str) -> Path:
    """The `ros2 run <package> <executable>` file of the built workspace."""
    return INSTALL / package / 'lib' / package / executable


def python_command(code: str) -> list[str]:
    """A command running ``code`` with the venv's python (the one the built env puts first)."""
    return ['python', '-c', code]


def stop(process: subprocess.Popen, grace_s: Sequence[float] = STOP_GRACE_S) -> int:
    """Stop ``process`` (and its process group): SIGINT, SIGTERM, SIGKILL; return its exit code."""
    for sig, wait_s in zip((signal.SIGINT, signal.SIGTERM, signal.SIGKILL), grace_s):
        if process.poll() is not None:
            break
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, sig)
        with contextlib.suppress(subprocess.TimeoutExpired):
            process.wait(timeout=wait_s)
    return process.wait()


def inherited_fds(env: Mapping[str, str]) -> tuple[int, ...]:
    """The descriptors a child must inherit: the session's domain lease (tests/conftest.py), so that
    a `raps run` on the session's domain shares its lease instead of being refused."""
    text = env.get('RAPS_DOMAIN_LEASE_FD', '')
    return (int(text),) if text.isdigit() else ()


@contextlib.contextmanager
def started(command: Sequence[str], env: Mapping[str, str] | None = None,
            cwd: Path = ROOT) -> Iterator[subprocess.Popen]:
    """Start ``command`` in its own session (text pipes for stdout/stderr); stop and reap on exit."""
    env = dict(env) if env is not None else built_environment()
    process = subprocess.Popen(
        list(command), env=env, cwd=cwd,
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True, pass_fds=inherited_fds(env))
    try:
        yield process
    finally:
        stop(process)
        for stream in (process.stdout, process.stderr):
            if stream is not None:
                stream.close()


def read_until(process: subprocess.Popen, expected: str) -> list[str]:
    """Read ``process``'s stdout up to the line ``expected``; the lines before it, returned, are what
    the middleware logs there (Fast DDS writes its errors to stdout, e.g. a shared-memory port another
    participant holds, which it then works around). Fails naming them and stderr at end of file."""
    before: list[str] = []
    for line in iter(process.stdout.readline, ''):
        if line.strip() == expected:
            return before
        before.append(line)
    err = process.stderr.read() if process.stderr is not None else ''
    raise AssertionError(f'{process.args!r} ended (rc {process.wait()}) before printing {expected!r}; '
                         f'stdout: {"".join(before)[-2000:]} stderr: {err[-2000:]}')


def run(command: Sequence[str], timeout_s: float, env: Mapping[str, str] | None = None,
        cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """Run ``command`` to completion in the built environment; on timeout stop it and raise."""
    with started(command, env=env, cwd=cwd) as process:
        try:
            stdout, stderr = process.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            stop(process)
            stdout, stderr = process.communicate()
            sys.stderr.write(f'--- stdout of timed-out {command!r}\n{stdout}\n--- stderr\n{stderr}\n')
            raise
        return subprocess.CompletedProcess(list(command), process.returncode, stdout, stderr)


def wait_until(condition: Callable[[], T], timeout_s: float, what: str | Callable[[], str], *,
               process: subprocess.Popen | None = None, read_stderr: bool = True,
               poll: Callable[[], object] | None = None, poll_s: float = 0.05) -> T:
    """The first true value of ``condition()``, polled until ``timeout_s`` has passed.

    Between polls it calls ``poll`` (e.g. an executor's spin_once) or sleeps ``poll_s``. Fails
    (AssertionError naming ``what``, or what it returns when it is a callable) at the deadline, or as
    soon as ``process`` has exited, with the process's stderr unless ``read_stderr`` is false (a
    thread of the caller reads it).
    """
    deadline = time.monotonic() + timeout_s
    while True:
        value = condition()
        if value:
            return value
        if process is not None and process.poll() is not None:
            err = process.stderr.read() if read_stderr and process.stderr is not None else ''
            raise AssertionError(f'{process.args!r} exited with {process.returncode} before '
                                 f'{what() if callable(what) else what}: {err}')
        if time.monotonic() >= deadline:
            raise AssertionError(f'timed out after {timeout_s:g} s waiting for {what() if callable(what) else what}')
        if poll is not None:
            poll()
        else:
            time.sleep(poll_s)


def processes_of(marker: str) -> list[int]:
    """Live processes whose command line holds ``marker`` (a run's unique output folder)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().decode(errors="replace")
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if marker in cmdline and state != "Z":
            found.append(int(entry.name))
    return found


def wait_gone(marker: str, timeout_s: float) -> list[int]:
    """The processes of ``marker`` still there after ``timeout_s`` (none: all gone)."""
    deadline = time.monotonic() + timeout_s
    while (left := processes_of(marker)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return left
