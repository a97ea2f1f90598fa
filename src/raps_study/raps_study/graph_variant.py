"""``--engine graph``: a variant through the node graph, as ``raps run --engine graph --json`` in a subprocess.

Each run is on a ROS_DOMAIN_ID of its own with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, so graphs
running at the same time on one host (one per worker) never hear each other: ``raps run --domain-id
auto`` leases the lowest free one itself (an exclusive lock per domain ID, freed by the kernel when
its holder dies).

The variant's configuration (the vehicle file with the variant's values) and its mission are
written into ``DIR/graph/v<NNNN>-<pid>-<time>/``, next to the run's bag, logs and report; the KPIs
are the run's JSON plus the extras of the vehicle's adapter, computed from the recorded bag.
"""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from raps_core.child_process import die_with_parent
from raps_study.vehicles import RunSpec, adapter, raw_config, with_overrides

TIMEOUT_S = 1800.0
STOP_GRACE_S = 15.0


def raps_command() -> list[str]:
    """The installed `raps` console script, or the same CLI through this Python."""
    found = shutil.which("raps")
    return [found] if found else [sys.executable, "-m", "raps_bringup.cli"]


def write_inputs(spec: RunSpec, run_dir: Path) -> tuple[Path, Path]:
    """The variant's parameter file and mission file, as `raps run` reads them."""
    a = adapter(spec.vehicle)
    merged = with_overrides(raw_config(a.config_file(spec.config_path)), spec.overrides)
    config = run_dir / "config.yaml"
    config.write_text(yaml.safe_dump({"/**": {"ros__parameters": merged}}, sort_keys=False))
    mission = run_dir / "mission.yaml"
    mission.write_text(yaml.safe_dump(spec.mission, sort_keys=False))
    return config, mission


def _last_json(stdout: str) -> dict[str, Any]:
    for line in reversed(stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    raise RuntimeError("raps run printed no JSON line")


def run(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` through the node graph; its KPIs (raises with the run's stderr on failure)."""
    if spec.work_dir is None:
        raise RuntimeError("a graph variant needs the study's output folder (RunSpec.work_dir)")
    run_dir = Path(spec.work_dir) / "graph" / f"v{spec.index:04d}-{os.getpid()}-{time.time_ns()}"
    run_dir.mkdir(parents=True)
    config, mission = write_inputs(spec, run_dir)
    a = adapter(spec.vehicle)
    command = raps_command() + ["run", "--engine", "graph", "--json", "--out", str(run_dir / "run"),
                                *a.graph_args(spec, config, mission)]
    command += ["--domain-id", "auto"]
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    # SIGINT when this worker thread dies (the study stopped, the worker killed or lost): `raps run`
    # then stops its nodes and closes its bag instead of running on unwatched.
    process = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True, preexec_fn=die_with_parent(signal.SIGINT))
    try:
        stdout, stderr = process.communicate(timeout=TIMEOUT_S)
    except BaseException:
        # A timeout, or the worker being stopped: SIGINT lets `raps run` stop its nodes; then SIGKILL.
        for sig in (signal.SIGINT, signal.SIGKILL):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.communicate(timeout=STOP_GRACE_S)
                break
        raise
    (run_dir / "raps_run.log").write_text(f"$ {' '.join(command)}\n--- stdout\n{stdout}\n--- stderr\n{stderr}\n")
    if process.returncode != 0:
        tail = " | ".join(stderr.strip().splitlines()[-3:])
        raise RuntimeError(f"raps run --engine graph exited with {process.returncode} ({run_dir}): {tail}")
    kpis = _last_json(stdout)
    return a.graph_kpis(spec, kpis, run_dir / "run", config)
