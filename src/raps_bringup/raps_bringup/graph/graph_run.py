"""One run of the node graph: start the five nodes per vehicle, step and record them, stop them.

Each node is started in its vehicle's namespace with the run's parameter file as ``--params-file``
(the validated configuration, :mod:`raps_bringup.graph.param_file`) and the run's values (step, QoS
choice, mission, gradient) as ``-p`` overrides, on the run's leased ROS domain
(:mod:`raps_bringup.dds.domain_lease`, :mod:`raps_bringup.dds.discovery`). The recorder node
(:mod:`raps_bringup.graph.recorder`) drives ``/clock`` and writes the bag until the run ends:

- ``finished``: the first step whose MissionPhase says ``finished``, per vehicle (the in-process
  engine ends at the same step); later steps, run ahead within the clock window, are not recorded.
- ``max_steps``: after ``GraphConfig.max_steps`` steps, the mission's step limit (exit status 3).
- ``node_exit``: a node exits or dies (exit status 1, "node <name> exited with code N").
- ``signal``: SIGINT or SIGTERM (exit status 128 + N).
- ``timeout``: no start within ``start_timeout_s`` or no step within ``stall_timeout_s`` (status 1).
- ``foreign``: another graph's ``/clock`` or nodes on the domain (status 2 before the start, 1 after).
- ``bag_error``: the bag cannot be written (a full disk; status 1).

In every case the nodes are stopped and reaped (:func:`raps_bringup.graph.processes.stop_processes`), the
bag is closed with every committed step in it (or removed when no step was committed, so it blocks
no later run in the same folder), and the Fast DDS shared-memory files the run left are removed
(:mod:`raps_bringup.dds.shm_cleanup`). After a signal the process exits within
``shutdown.SHUTDOWN_GRACE_S`` whatever DDS does (:mod:`raps_bringup.dds.shutdown`).
rclpy is imported only inside :func:`run_graph`.
"""
from __future__ import annotations

import math
import os
import signal
import sys
import time
from pathlib import Path
from typing import Any

from raps_bringup.dds import discovery
from raps_bringup.dds import domain_lease
from raps_bringup.graph import placement
from raps_bringup.dds import shm_cleanup
from raps_bringup.dds import shutdown
from raps_bringup.graph.graph_config import EXIT_BAG_ERROR, EXIT_SIGNAL_BASE, POLL_PERIOD_S, GraphConfig, RunResult
from raps_bringup.graph.graph_processes import composed_placement, node_processes, process_count
from raps_bringup.graph.processes import NodeProcess, stop_processes
from raps_core import graph

def run_graph(cfg: GraphConfig, lease: domain_lease.DomainLease | None = None) -> RunResult:
    """Start the graph, step it to the end of the mission (or a fault), record, stop; never raises
    on a node fault or signal (see :class:`RunResult`).

    ``lease``: the run's ROS domain, leased by the caller; without it the domain of
    ``cfg.domain_id`` is leased here (DomainInUseError when another run holds it). ValueError
    when the run needs more DDS participants than the domain holds.
    """
    if lease is not None:
        return _run_leased(cfg, lease)
    with domain_lease.lease(cfg.domain_id, "raps graph run") as own:
        return _run_leased(cfg, own)


def _run_leased(cfg: GraphConfig, lease: domain_lease.DomainLease) -> RunResult:
    wall_start = time.perf_counter()
    cpu_start = time.process_time()
    participants = process_count(len(cfg.namespaces), len(cfg.nodes), cfg.composed, len(cfg.side_nodes)) + 1
    dds_env = discovery.run_environment(lease.domain_id, participants, cfg.log_dir)
    saved_env = {name: os.environ.get(name) for name in dds_env}
    os.environ.update(dds_env)
    processes = node_processes(cfg, env=dict(os.environ))
    shm_cleanup.clean_stale(lease.domain_id)
    shm = shm_cleanup.RunShm(lease.domain_id)
    run = _Run(cfg, processes, shm)
    previous_handlers = {}
    for signum in (signal.SIGINT, signal.SIGTERM):
        previous_handlers[signum] = signal.signal(signum, run.on_signal)
    try:
        run.execute()
    finally:
        for signum, handler in previous_handlers.items():
            signal.signal(signum, handler)
        for name, value in saved_env.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value
    signum = run.signum or signal.SIGINT
    status, code, message = run.outcome or ("signal", EXIT_SIGNAL_BASE + signum,
                                            f"{signal.Signals(signum).name} received: stopping the graph")
    commit = run.recorder.commit if run.recorder is not None else None
    committed = commit.committed if commit is not None else 0
    cpu = {f"cpu_s[{p.label}]": p.cpu_s_at_stop for p in processes}
    cpu["cpu_s[orchestrator]"] = time.process_time() - cpu_start
    phases = {"stop_nodes_s": run.stop_s, **cpu}
    # From the first node's start (before the recorder: _Run.execute) to step 0 committed.
    startup_s = commit.first_commit_at - run.launch_started_at if commit is not None else math.nan
    if commit is not None:
        phases = {"launch_and_discovery_s": startup_s,
                  "command_to_first_step_s": process_age_s() - (time.monotonic() - commit.first_commit_at),
                  "stepping_s": commit.last_commit_at - commit.first_commit_at,
                  "recorder_bag_write_s": commit.write_s, **phases}
    return RunResult(
        status=status, exit_code=code, message=message, steps_committed=committed,
        end_ns={cfg.namespaces[v]: stamp for v, stamp in (commit.end_ns.items() if commit else ())},
        wall_time_s=time.perf_counter() - wall_start,
        startup_s=startup_s,
        phases_s=phases, domain_id=lease.domain_id, teardown_finished=run.teardown_finished,
        shm_removed=run.shm_removed)


class _Run:
    """The steps of one run, so that a signal at any moment finds what to stop (see run_graph)."""

    def __init__(self, cfg: GraphConfig, processes: list[NodeProcess], shm: shm_cleanup.RunShm) -> None:
        self.cfg = cfg
        self.processes = processes
        self.shm = shm
        self.recorder: Any = None
        self.writer: Any = None
        self.signum = 0
        self.outcome: tuple[str, int, str] | None = None
        self.stop_s = 0.0
        self.teardown_finished = True
        self.shm_removed = 0
        self.watchdog = shutdown.Watchdog(emergency=self._emergency)
        self.launch_started_at = math.nan   # time.monotonic() when the first node was started

    def on_signal(self, signum: int, _frame: Any) -> None:
        self.signum = self.signum or signum
        if self.recorder is not None:
            self.recorder.interrupted = self.signum
        self.watchdog.arm(shutdown.SHUTDOWN_GRACE_S, EXIT_SIGNAL_BASE + signum,
                          f"{signal.Signals(signum).name} received")

    def _emergency(self) -> None:
        """At the watchdog's deadline: no node left, the bag closed, the shared memory cleaned."""
        for p in self.processes:
            p.signal(signal.SIGKILL)
        if self.writer is not None:
            try:
                self.writer.close()
            except Exception:  # the bag as far as it got; the exit must not wait for it
                pass
        self.shm.clean(own_files_too=True)

    def execute(self) -> None:
        cfg = self.cfg
        policy = None if cfg.realtime else placement.batch_scheduling()
        own_cpus = os.sched_getaffinity(0)
        if cfg.realtime:
            cpus = None
        elif cfg.composed is not None:
            cpus = composed_placement(len(cfg.namespaces), sorted(own_cpus), cfg.composed)
        else:
            cpus = placement.cpu_placement(len(cfg.namespaces), cfg.nodes, sorted(own_cpus))

        def start_nodes() -> None:
            self.launch_started_at = time.monotonic()
            if self.signum:
                return
            if cpus is None:
                for p in self.processes:
                    if self.signum:
                        break
                    p.start()
            else:
                placement.start_placed(self.processes, *cpus, stop=lambda: bool(self.signum))

        # Without the foreign-graph wait, the nodes first: their start-up (a Python process each, its
        # imports, its DDS participant) is the longest part of the launch, and this process's own
        # (rclpy, the bag, the recorder) overlaps it; the start gate waits for every link, whoever joined
        # the domain first. With the wait, which counts from the recorder's joining, the recorder first.
        waits = cfg.foreign_wait_blocks and cfg.foreign_discovery_s > 0
        if not waits:
            start_nodes()
        context: Any = None
        try:
            import rclpy
            from rclpy.experimental import EventsExecutor
            from rclpy.signals import SignalHandlerOptions
            from raps_bag.bag_writer import BagWriter
            from raps_bringup.graph.recorder import Recorder

            # A context of its own: destroyed at the end, so the participant (and the shared-memory
            # files Fast DDS keeps for it) is gone before the cleaning, and a process may run graphs
            # in turn.
            context = rclpy.Context()
            rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
            try:
                self.writer = BagWriter(cfg.bag_dir, compression=cfg.bag_compression)
            except OSError as err:
                self.outcome = ("bag_error", EXIT_BAG_ERROR, f"cannot write the bag at {cfg.bag_dir}: "
                                f"{err.strerror or err}")
                return
            self.recorder = recorder = Recorder(cfg, self.writer, self.processes,
                                                on_clock_start=self._observe_shm,
                                                domain_id=self.shm.domain_id, context=context)
            recorder.interrupted = self.signum
            if waits:
                start_nodes()
            executor = EventsExecutor(context=context)
            executor.add_node(recorder)
            # Always with a timeout: without one the EventsExecutor busy-waits in this rclpy build
            # (raps_lockstep.node_main.spin).
            while not recorder.done.done():
                executor.spin_until_future_complete(recorder.done, timeout_sec=POLL_PERIOD_S)
            executor.shutdown()
            self.outcome = recorder.outcome
        finally:
            self._observe_shm()
            for p in self.processes:
                p.note_cpu()
            # The bag first (nothing more is written once the loop has ended), then this process's DDS
            # participant, then the nodes: torn down after the nodes, the participant can block for good
            # in rcl_publisher_fini on a shared-memory port lock that a node SIGKILLed by the stop
            # escalation left (seen with 20 vehicles on two cores: the teardown held the GIL > 18 s).
            self._close_bag()
            recorder = self.recorder

            def teardown() -> None:
                if recorder is not None:
                    recorder.destroy_node()
                if context is not None:
                    context.try_shutdown()
                    context.destroy()

            timeout_s = shutdown.teardown_timeout_s(len(self.processes) + 1)
            self.teardown_finished = shutdown.bounded(teardown, timeout_s)
            if not self.teardown_finished:
                print(f"raps run: warning: the DDS teardown did not return within "
                      f"{timeout_s:g} s; leaving without it", file=sys.stderr)
            stop_start = time.perf_counter()
            stop_processes(self.processes)
            self.stop_s = time.perf_counter() - stop_start
            placement.restore_scheduling(policy, own_cpus)
            self.shm_removed = len(self.shm.clean(own_files_too=not self.teardown_finished))
            self.watchdog.disarm()

    def _observe_shm(self) -> None:
        self.shm.observe([p.pid for p in self.processes if p.poll() is None] + [os.getpid()])

    def _close_bag(self) -> None:
        if self.writer is None:
            return
        try:
            self.writer.close()
        except OSError as err:
            message = f"cannot finish the bag at {self.cfg.bag_dir}: {err.strerror or err}"
            if self.outcome is None or self.outcome[0] in ("finished", "max_steps"):
                self.outcome = ("bag_error", EXIT_BAG_ERROR, message)
            else:
                print(f"raps run: {message}", file=sys.stderr)
        committed = self.recorder.commit.committed if self.recorder is not None else 0
        if committed == 0:
            remove_empty_bag(self.cfg.bag_dir)


def process_age_s() -> float:
    """Seconds since this process was started (Linux /proc; NaN elsewhere): through ``scripts/raps``,
    which execs the console script in its own process, since the command was given."""
    try:
        ticks = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
        uptime_s = float(Path("/proc/uptime").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return math.nan
    return uptime_s - ticks / os.sysconf("SC_CLK_TCK")


def remove_empty_bag(bag_dir: Path) -> None:
    """Remove a bag that holds no step (its files, then the folder): it would block the next run."""
    for name in ("metadata.yaml", "metadata.yaml.tmp", f"{bag_dir.name}_0.mcap"):
        try:
            (bag_dir / name).unlink()
        except OSError:
            pass
    try:
        bag_dir.rmdir()
    except OSError:
        pass
