"""``raps bench --only fleet``: how many vehicles the graph holds at real time, and their memory, per process mode.

For each process mode (one process per node, and composed: one process per vehicle) and each fleet
size, a short mission runs through the graph paced to wall time (``--realtime``, reliable topics, the
pacing live mode uses). A size is held at real time when stepping took at most ``REAL_TIME_MARGIN``
× the simulated time. Memory is the proportional set size (PSS, shared pages split between the
processes that share them, so libraries are not counted once per process) of the node processes and
of this process, sampled while the vehicles step; per vehicle is the growth from the smallest fleet to
the largest, divided by the vehicles added.

Grouped (``composed`` a number N, the layout for a large fleet): N containers, each with its vehicles'
lockstep nodes on one executor. Live grouped: the same through ``raps run --live``'s configuration,
every vehicle with its task server and VDA 5050 bridge (N task_server_host processes beside the
containers, the bridges on a mosquitto the bench starts on a free localhost port), ``max_steps``
ending the run after the mission's duration.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import shutil
import socket
import subprocess
import tempfile
import threading
import time
from pathlib import Path
from typing import Any, Sequence

from raps_bringup.run.options import RunOptions

MISSION = """\
mission:
  name: fleet_bench
  description: "raps bench fleet: a short run and a work stop, paced to real time"
  gradient_permille: 0.0
  phases:
    - {kind: traction, name: run, speed_mps: 2.5, distance_m: 20.0}
    - {kind: work_stop, name: work, duration_s: 8.0}
"""
REAL_TIME_MARGIN = 1.05
# The start gate's wait per vehicle [s] (at least the run's own 60 s): 50 composed vehicles took 65 s to
# start on the busy 2-core machine.
START_S_PER_VEHICLE = 4.0
SAMPLE_PERIOD_S = 0.5
# The live layout's run [s simulated]: the mission's length, so both layouts pace the same stretch.
LIVE_SIM_S = 23.3


def pss_kib(pid: int) -> int:
    """The proportional set size of one process [KiB] (0 if it is gone)."""
    try:
        with open(f"/proc/{pid}/smaps_rollup", encoding="ascii") as f:
            for line in f:
                if line.startswith("Pss:"):
                    return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return 0


def descendants(pid: int) -> list[int]:
    """Every process below ``pid`` (from /proc)."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", encoding="ascii") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            children.setdefault(int(fields[1]), []).append(int(entry))
        except (OSError, IndexError, ValueError):
            continue
    out, todo = [], [pid]
    while todo:
        for child in children.get(todo.pop(), []):
            out.append(child)
            todo.append(child)
    return out


def cpu_s(pid: int) -> float:
    """User + system CPU time of one process so far [s] (0 if it is gone)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def process_kind(pid: int) -> str:
    """What a process of the run is, by its command line: raps_container, task_server_host, mosquitto, ..."""
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            argv = f.read().split(b"\0")
    except OSError:
        return "gone"
    for token in argv[:3]:
        name = os.path.basename(token.decode(errors="replace"))
        if name and not name.startswith("python") and name != "-m":
            return name.rsplit(".", 1)[-1]
    return os.path.basename(argv[2].decode(errors="replace")).rsplit(".", 1)[-1] if len(argv) > 2 else "python"


class PeakMemory:
    """Samples the PSS of this process and its descendants in a thread; ``peak_mib`` the largest sum,
    ``cpu_by_kind`` the CPU seconds each kind of process used (the last sample of each process)."""

    def __init__(self) -> None:
        self.peak_mib = 0.0
        self.processes = 0
        self._cpu: dict[int, tuple[str, float]] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="raps-bench-memory", daemon=True)

    def __enter__(self) -> "PeakMemory":
        self._thread.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self._stop.set()
        self._thread.join()

    def _run(self) -> None:
        me = os.getpid()
        while not self._stop.wait(SAMPLE_PERIOD_S):
            pids = [me, *descendants(me)]
            total = sum(pss_kib(p) for p in pids) / 1024.0
            if total > self.peak_mib:
                self.peak_mib, self.processes = total, len(pids)
            for p in pids:
                kind = self._cpu[p][0] if p in self._cpu else ("bench" if p == me else process_kind(p))
                self._cpu[p] = (kind, cpu_s(p) or self._cpu.get(p, ("", 0.0))[1])

    @property
    def cpu_by_kind(self) -> dict[str, float]:
        out: dict[str, float] = {}
        for kind, seconds in self._cpu.values():
            out[kind] = round(out.get(kind, 0.0) + seconds, 1)
        return out


class Broker:
    """An anonymous mosquitto on a free localhost port for the live layout's bridges (``url``)."""

    def __enter__(self) -> "Broker":
        binary = shutil.which("mosquitto") or "/usr/sbin/mosquitto"
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
        self.process = subprocess.Popen([binary, "-p", str(port)], stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL)
        self.url = f"mqtt://127.0.0.1:{port}"
        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
                return self
            except OSError:
                time.sleep(0.05)
        self.__exit__()
        raise RuntimeError(f"mosquitto ({binary}) did not listen on port {port} within 5 s")

    def __exit__(self, *exc: Any) -> None:
        self.process.terminate()
        self.process.wait(timeout=5.0)


def _config(vehicles: int, composed: str | None, out_dir: Path, live: bool, step_s: float | None,
            broker_url: str) -> Any:
    from raps_bringup.graph import live as live_mode
    from raps_bringup.graph import orchestrator
    out_dir.mkdir(parents=True, exist_ok=True)
    mission = out_dir / "fleet_bench.yaml"
    mission.write_text(MISSION)
    run_dir = out_dir / f"run_{vehicles}_{composed or 'process'}{'_live' if live else ''}"
    args = RunOptions(mission=str(mission), vehicles=vehicles, realtime=True, reliable=True, domain_id=-1,
                      composed=composed, step_s=step_s, live=live, vda5050=broker_url or None)
    if not live:
        return orchestrator.config_from_args(args, run_dir)[0]
    run_dir.mkdir(parents=True)
    cfg = live_mode.config_for(args, live_mode.vehicles_of(args), run_dir)
    # A live run has no end of its own: it ends after the mission's steps, as the other layouts do.
    return dataclasses.replace(cfg, max_steps=int(round(LIVE_SIM_S / cfg.step_s)))


def one_fleet(vehicles: int, composed: str | None, out_dir: Path, *, live: bool = False,
              step_s: float | None = None, broker_url: str = "") -> dict[str, Any]:
    """One real-time run of ``vehicles`` vehicles; its pacing and peak memory."""
    from raps_bringup.graph import graph_run
    cfg = _config(vehicles, composed, out_dir, live, step_s, broker_url)
    # The start of a large fleet is its own figure (startup_s): the gate waits long enough to measure the pacing.
    cfg = dataclasses.replace(cfg, start_timeout_s=max(cfg.start_timeout_s, START_S_PER_VEHICLE * vehicles))
    with PeakMemory() as memory:
        result = graph_run.run_graph(cfg)
    steps = result.steps_committed - 1
    sim = steps * cfg.step_s
    stepping = result.phases_s.get("stepping_s", result.wall_time_s)
    ended = result.status in (("finished", "max_steps") if live else ("finished",))
    return {"vehicles": vehicles, "finished": ended, "status": result.status,
            "message": result.message[:300], "sim_time_s": sim,
            "stepping_s": stepping, "real_time_factor": sim / stepping if stepping > 0 else float("nan"),
            "held": ended and stepping <= REAL_TIME_MARGIN * sim, "step_s": cfg.step_s,
            "peak_pss_mib": memory.peak_mib, "processes": memory.processes,
            "startup_s": result.startup_s, "cpu_s_by_process": memory.cpu_by_kind}


# Fleet sizes per process mode (None: a process per node; "vehicle": composed, one process per vehicle),
# up to the first that does not hold real time: composed reaches the 50-vehicle fleet.
SIZES: dict[str | None, tuple[int, ...]] = {None: (1, 5, 10, 20), "vehicle": (1, 10, 25, 50)}


def fleet_sizes(text: str) -> tuple[int, ...]:
    """``--fleet-sizes N[,N...]``: fleet sizes, each 1..1000."""
    try:
        sizes = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be N[,N...] (vehicles per fleet), got {text!r}") from None
    if not sizes or any(not 1 <= n <= 1000 for n in sizes):
        raise argparse.ArgumentTypeError(f"every size must be in 1..1000, got {text!r}")
    return sizes


def row(layout: str, run: dict[str, Any]) -> str:
    """One printed line per size and layout (``raps bench --only fleet``)."""
    return (f"fleet {layout:18s} step_s {run['step_s']:g}  vehicles {run['vehicles']:4d}  held {str(run['held']):5s}  real_time_factor "
            f"{run['real_time_factor']:.3f}  peak_pss_mib {run['peak_pss_mib']:.0f}  startup_s {run['startup_s']:.1f}")


def layout_name(mode: str | None, live: bool = False) -> str:
    base = {None: "process_per_node", "vehicle": "composed", "all": "one_process"}.get(mode, f"grouped_{mode}")
    return f"live_{base}" if live else base


def benchmark(sizes: dict[Any, Sequence[int]] | None = None, *, every_size: bool = False,
              step_s: float | None = None) -> dict[str, Any]:
    """Per layout: the largest size held at real time, memory per vehicle, and every run's figures.

    A layout is a ``composed`` mode, or ``(mode, "live")`` to run it as ``raps run --live`` with task
    servers and VDA 5050 bridges. A layout stops at its first size not held, unless ``every_size``
    (sizes given on the command line)."""
    figures: dict[str, Any] = {}
    layouts = [(key if isinstance(key, tuple) else (key, ""), counts) for key, counts in (sizes or SIZES).items()]
    any_live = any(kind == "live" for (_, kind), _ in layouts)
    with tempfile.TemporaryDirectory(prefix="raps-bench-fleet-") as tmp, \
            (Broker() if any_live else contextlib.nullcontext()) as broker:
        for n_layout, ((mode, kind), counts) in enumerate(layouts):
            is_live = kind == "live"
            name = layout_name(mode, is_live)
            runs = []
            for n in counts:
                run = one_fleet(n, mode, Path(tmp) / str(n_layout), live=is_live, step_s=step_s,
                                broker_url=broker.url if is_live else "")
                runs.append(run)
                print(row(name, run), flush=True)
                print(f"      cpu_s by process, start to end: {run['cpu_s_by_process']}", flush=True)
                if not run["held"] and not every_size:
                    break
            held = [r["vehicles"] for r in runs if r["held"]]
            first, last = runs[0], runs[-1]
            # The slope between the smallest and the largest size (what one more vehicle costs); a
            # single size gives the mean (the shared part spread over its vehicles).
            per_vehicle = ((last["peak_pss_mib"] - first["peak_pss_mib"]) / (last["vehicles"] - first["vehicles"])
                           if last["vehicles"] > first["vehicles"] else first["peak_pss_mib"] / first["vehicles"])
            figures[f"{name}_vehicles_held_at_real_time"] = max(held, default=0)
            figures[f"{name}_memory_per_vehicle_mib"] = per_vehicle
            figures[f"{name}_peak_pss_mib_at_{last['vehicles']}"] = last["peak_pss_mib"]
            figures[f"{name}_runs"] = runs
    return figures
