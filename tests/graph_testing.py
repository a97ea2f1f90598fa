"""Helpers shared by the node-graph tests (test_graph_*.py, test_nodes_standalone.py).

Each graph test runs ``raps run`` (``python -m raps_bringup.cli run``) as a child process in the built
environment (``ros_helpers.built_environment``) on a ROS domain of its own: ``environment(test_index)``
leases one per test index (``raps_bringup.dds.domain_lease``, held until the session ends) and hands it
to the children through an inherited descriptor, so tests never hear each other's graphs (or what
one of them left behind) and no other run on this machine hears them. ``RAPS_TEST_ENV=current``
runs the children in the calling environment instead (a development tree without a colcon build).
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Sequence

import ros_helpers
from raps_bringup.dds import domain_lease

ROOT = Path(__file__).resolve().parent.parent
SHORT_MISSION = """\
mission:
  name: short_test
  description: "graph tests: one short run, one equipment movement, one work stop (~40 s)"
  gradient_permille: 0.0
  phases:
    - {kind: traction, name: run, speed_mps: 2.5, distance_m: 30.0}
    - {kind: equipment, name: deploy, duration_s: 10.0}
    - {kind: work_stop, name: work, duration_s: 10.0}
"""
# Long enough to be killed or interrupted in the middle (minutes of wall time at full speed).
LONG_MISSION = "shift_2h"


_LEASES: dict[int, domain_lease.DomainLease] = {}


def environment(test_index: int = 0) -> dict[str, str]:
    """The children's environment: the domain leased for ``test_index`` and its inherited lease."""
    if os.environ.get("RAPS_TEST_ENV") == "current":
        env = dict(os.environ)
    else:
        env = ros_helpers.built_environment()
    if test_index not in _LEASES:
        _LEASES[test_index] = domain_lease.lease(-1, f"pytest graph test {test_index}")
    env.update(domain_lease.share_with_children(_LEASES[test_index]))
    env["PYTHONUNBUFFERED"] = "1"
    return env


def popen(command: list[str], env: dict[str, str], **kwargs) -> subprocess.Popen:
    """Start a child (own session, text pipes) that shares the session's domain lease."""
    return subprocess.Popen(command, env=env, cwd=ROOT, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            pass_fds=ros_helpers.inherited_fds(env), **kwargs)


def write_mission(directory: Path, text: str = SHORT_MISSION) -> Path:
    path = directory / "short_test.yaml"
    path.write_text(text)
    return path


def raps_run_command(*args: str, plots: bool = False) -> list[str]:
    """``raps run ARGS``; without its PNG plots (``--no-plots``, most of a second of CPU a run) unless
    ``plots``: the tests that look at a graph run's plots ask for them."""
    return ["python", "-m", "raps_bringup.cli", "run", *args, *(() if plots else ("--no-plots",))]


def run_raps(args: Sequence[str], test_index: int, timeout_s: float = 180.0, plots: bool = False
             ) -> subprocess.CompletedProcess:
    return ros_helpers.run(raps_run_command(*args, plots=plots), timeout_s, env=environment(test_index))


def last_json(stdout: str) -> dict:
    return json.loads(stdout.strip().splitlines()[-1])


def child_pids(pid: int) -> dict[int, str]:
    """Direct children of ``pid`` with their command lines (from /proc, no psutil)."""
    children = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                children[int(entry.name)] = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, ValueError, IndexError):
            continue
    return children


def wait_for_steps(bag_dir: Path, process: subprocess.Popen, min_bytes: int = 200_000,
                   timeout_s: float = 120.0) -> None:
    """Wait until the run has recorded a few thousand messages (the MCAP file grows on flushes)."""
    def recorded() -> bool:
        files = list(bag_dir.glob("*.mcap")) if bag_dir.exists() else []
        return bool(files) and files[0].stat().st_size >= min_bytes
    ros_helpers.wait_until(recorded, timeout_s, f"recording progress in {bag_dir}", process=process, poll_s=0.2)


def node_pid(orchestrator_pid: int, executable: str) -> int:
    for pid, command in child_pids(orchestrator_pid).items():
        if executable in command:
            return pid
    raise AssertionError(f"no child process running {executable} under {orchestrator_pid}")
