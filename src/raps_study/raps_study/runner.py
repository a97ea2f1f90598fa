"""Run a study's variants on Dask distributed and keep every row that comes back.

By default a ``LocalCluster`` with one single-threaded worker process per core (the engine is
CPU-bound Python: threads would share one interpreter lock); ``scheduler="tcp://HOST:PORT"`` uses a
running cluster (``dask scheduler`` / ``dask worker``), so a study runs on a cluster unchanged.

Each variant is one task (:func:`raps_study.task.run_variant`). The client appends every row to
the journal as it arrives (:mod:`raps_study.results`). A worker that dies takes only the variants
it was running, and results it had not yet handed over: the scheduler re-runs them on the other
workers (up to ``distributed.scheduler.allowed-failures`` times, then the variant is reported as
"lost" with the scheduler's reason). With an external scheduler and no worker left for
``no_worker_timeout_s``, the remaining variants are reported as lost and the run ends.
"""
from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from raps_study import manifest as manifest_mod
from raps_study import plan, results, task, worker_check
from raps_study.study import Study
from raps_study.vehicles import RunSpec, adapter

POLL_S = 0.05
WORKER_CHECK_S = 2.0
LEADING = ("variant",)
TRAILING = ("status", "error", "wall_time_s", "cpu_time_s", "engine_wall_time_s", "config_hash", "engine", "worker")


class RunnerError(RuntimeError):
    """The study cannot start: an output folder in the way or damaged, no cluster to connect to."""


STOP_SIGTERM = "terminated (SIGTERM)"
STOP_CTRL_C = "interrupted"


class Terminated(BaseException):
    """The run was asked to stop (:class:`StopRequest`, as the CLI's signal handlers ask): it stops
    like Ctrl-C, writing results.parquet and the manifest's final status (``reason``) first."""

    def __init__(self, reason: str = STOP_SIGTERM) -> None:
        super().__init__(reason)
        self.reason = reason


class StopRequest:
    """A request to stop a run, made from a signal handler or another thread and acted on by the
    collecting loop in the main thread within one poll (a handler that raised instead could raise
    inside a finaliser, such as distributed's ``Future.__del__``, which prints the exception and
    drops it). The first reason asked for is kept."""

    def __init__(self) -> None:
        self._reason: str | None = None
        self._lock = threading.Lock()

    def request(self, reason: str = STOP_SIGTERM) -> None:
        with self._lock:
            if self._reason is None:
                self._reason = reason

    @property
    def reason(self) -> str | None:
        return self._reason


@dataclass
class Outcome:
    """What a run left: the rows of the selected variants in order, and how they came about."""

    out_dir: Path
    rows: list[dict[str, Any]]
    ran: int
    resumed: int
    wall_time_s: float
    cluster: str = ""
    manifest: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r.get("status") != task.STATUS_OK]

    @property
    def lost(self) -> list[dict[str, Any]]:
        return [r for r in self.rows if r.get("status") == task.STATUS_LOST]


def default_workers() -> int:
    return len(os.sched_getaffinity(0))


# How long a scheduler that does not answer may take to say so; a refused connection says at once.
CONNECT_TIMEOUT_S = 3.0


def scheduler_address(text: str) -> tuple[str, tuple[str, int] | None]:
    """(scheme, (host, port) for a network scheme) of a ``--scheduler`` address; RunnerError naming it
    when it is not one (``garbage://x``)."""
    from distributed.comm.addressing import parse_address, parse_host_port
    from distributed.comm.registry import get_backend
    try:
        scheme, location = parse_address(text)
        get_backend(scheme)
        if scheme in ("tcp", "tls", "ws", "wss"):
            host, port = parse_host_port(location)
            return scheme, (str(host), int(port))
    except (ValueError, TypeError) as err:
        raise RunnerError(f"--scheduler {text!r} is not a Dask scheduler address ({err}); write "
                          "tcp://HOST:PORT") from None
    return scheme, None


def _reachable(text: str) -> None:
    """RunnerError within CONNECT_TIMEOUT_S when nothing answers at the scheduler's host and port."""
    import socket
    _, where = scheduler_address(text)
    if where is None:
        return
    try:
        socket.create_connection(where, timeout=CONNECT_TIMEOUT_S).close()
    except OSError as err:
        reason = "timed out" if isinstance(err, socket.timeout) else (err.strerror or str(err))
        raise RunnerError(f"cannot connect to the Dask scheduler at {text}: {reason} (within "
                          f"{CONNECT_TIMEOUT_S:g} s); is `dask scheduler` running there?") from None


def open_client(scheduler: str | None, workers: int | None) -> tuple[Any, Any, str]:
    """(client, local cluster or None, a description for the manifest)."""
    from distributed import Client, LocalCluster
    if scheduler:
        _reachable(scheduler)
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as err:
            raise RunnerError(f"cannot connect to the Dask scheduler at {scheduler}: {err}") from None
        except Exception as err:   # something answered there, not as a Dask scheduler does
            raise RunnerError(f"no Dask scheduler at {scheduler}: what answers there does not speak its protocol "
                              f"({type(err).__name__})") from None
        try:
            client.wait_for_workers(1, timeout=60)
        except TimeoutError:
            client.close()
            raise RunnerError(f"no worker connected to the Dask scheduler at {scheduler} within 60 s") from None
        lacking = worker_check.missing_environment(client, scheduler)
        if lacking:
            client.close()
            raise RunnerError(lacking)
        return client, None, f"scheduler {scheduler} ({len(client.nthreads())} workers at start)"
    n = default_workers() if workers is None else workers
    # The worker processes start with SIGINT ignored: Ctrl-C at a terminal reaches the whole process
    # group, and each worker would print its KeyboardInterrupt traceback; this process stops them.
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main_thread else None
    try:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
    finally:
        if main_thread:
            signal.signal(signal.SIGINT, previous)
    return Client(cluster), cluster, f"LocalCluster ({n} worker processes, 1 thread each)"


def select(specs: list[RunSpec], limit: int | None, indices: Sequence[int] | None) -> list[RunSpec]:
    """The variants to run: those numbered in ``indices`` (all if None), then the first ``limit``."""
    if indices is not None:
        known = {s.index for s in specs}
        unknown = sorted(set(indices) - known)
        if unknown:
            raise RunnerError(f"variant(s) {', '.join(map(str, unknown))} not in the study (0..{len(specs) - 1})")
        wanted = set(indices)
        specs = [s for s in specs if s.index in wanted]
    return specs if limit is None else specs[:limit]


def with_inputs(row: dict[str, Any], study: Study, index: int) -> dict[str, Any]:
    """A worker's row with the variant's number and inputs (as the study writes them) in front."""
    variant = study.variants[index]
    out: dict[str, Any] = {"variant": index}
    out.update({t: variant.tags.get(t) for t in study.tags})
    out.update({p: variant.inputs.get(p) for p in study.parameters})
    out.update({k: v for k, v in results.flat_row(row).items() if k not in out})
    out["variant"] = index
    return out


def lost_row(spec: RunSpec, reason: str) -> dict[str, Any]:
    return {"variant": spec.index, "config_hash": spec.config_hash, "engine": spec.engine, "worker": "",
            "status": task.STATUS_LOST, "error": reason, "wall_time_s": float("nan")}


def _previous_rows(out_dir: Path) -> dict[tuple[str, str], dict[str, Any]]:
    """Finished rows of an earlier run in ``out_dir``, keyed by (config hash, engine). The journal
    holds every row results.parquet does; a damaged results.parquet is left to be rebuilt from it."""
    rows: list[dict[str, Any]] = []
    if (out_dir / results.RESULTS).exists():
        try:
            rows += results.read_parquet(out_dir / results.RESULTS)
        except results.DamagedResults as err:
            print(f"raps study: note: {err}: rebuilding it", file=sys.stderr)
    try:
        rows += results.read_journal(out_dir / results.JOURNAL)
    except results.DamagedResults as err:
        raise RunnerError(str(err)) from None
    return {(r["config_hash"], r["engine"]): r for r in rows
            if r.get("status") == task.STATUS_OK and "config_hash" in r and "engine" in r}


def columns(study: Study, rows: Sequence[dict[str, Any]]) -> list[str]:
    return results.column_order(rows, LEADING + study.input_columns, TRAILING)


def run_study(study: Study, out_dir: Path, *, scheduler: str | None = None, workers: int | None = None,
              resume: bool = False, limit: int | None = None, indices: Sequence[int] | None = None,
              engine: str = "inprocess", progress: bool = True, argv: Sequence[str] = (),
              no_worker_timeout_s: float = 60.0, stop: StopRequest | None = None) -> Outcome:
    """Run the selected variants (see the module docstring); results, journal and manifest in ``out_dir``.

    ``stop``, once asked (from a signal handler or another thread), ends the run within one poll with
    :class:`Terminated`, the rows so far kept.

    Nothing is written before the cluster is up, so a cluster that cannot be reached leaves no files.
    """
    start = time.perf_counter()
    held = _held(out_dir)
    if held and not resume:
        raise RunnerError(f"{out_dir} already holds the results of a study ({', '.join(held)}); pass --resume to "
                          "continue it, or choose another --out")
    specs = select(plan.run_specs(study, engine, work_dir=str(out_dir.resolve())), limit, indices)
    if engine == "graph":
        no_graph = sorted({s.vehicle for s in specs if not adapter(s.vehicle).graph})
        if no_graph:
            raise RunnerError(f"--engine graph: vehicle(s) {', '.join(no_graph)} have no node graph to run; "
                              "use --engine inprocess")
    previous = _previous_rows(out_dir) if resume else {}
    rows: dict[int, dict[str, Any]] = {}
    for spec in specs:
        old = previous.get((spec.config_hash, spec.engine))
        if old is not None:
            rows[spec.index] = with_inputs(old, study, spec.index)
    resumed = len(rows)
    to_run = [s for s in specs if s.index not in rows]
    client = cluster = None
    cluster_text = "none (every variant resumed)"
    if to_run:
        client, cluster, cluster_text = open_client(scheduler, workers)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        manifest = manifest_mod.build(study, specs, engine=engine, cluster=cluster_text, argv=argv)
        manifest_mod.write(out_dir, manifest)
        journal = results.Journal(out_dir / results.JOURNAL)
    except BaseException:
        _close(client, cluster)
        raise

    def keep(row: dict[str, Any]) -> None:
        full = with_inputs(row, study, row["variant"])
        # In memory first: Ctrl-C raises between any two lines, and a row already journalled but not
        # kept here would be missing from results.parquet (the journal's last line, if cut, is mended).
        rows[full["variant"]] = full
        journal.append(full)

    status = "finished"
    try:
        if client is not None:
            _collect(client, to_run, keep, study.name, progress, external=cluster is None,
                     no_worker_timeout_s=no_worker_timeout_s, stop=stop or StopRequest())
    except KeyboardInterrupt:
        status = STOP_CTRL_C
        raise
    except Terminated as stopped:
        status = stopped.reason
        raise
    except BaseException as err:
        status = f"failed: {type(err).__name__}: {err}"
        raise
    finally:
        _close(client, cluster, early=status != "finished")
        journal.close()
        ordered = [rows[s.index] for s in specs if s.index in rows]
        results.write_parquet(ordered, out_dir / results.RESULTS, columns(study, ordered),
                              metadata={"study": study.name, "study_sha256": study.sha256})
        counts = {name: sum(1 for r in ordered if r.get("status") == name)
                  for name in (task.STATUS_OK, task.STATUS_ERROR, task.STATUS_LOST)}
        manifest.update({
            "finished": manifest_mod.now(), "status": status,
            "variants": {"study": len(study.variants), "selected": len(specs), "resumed": resumed,
                         "ran": len(ordered) - resumed, "missing": len(specs) - len(ordered), **counts},
            "failed": [{"variant": r["variant"], "status": r["status"], "error": r["error"]}
                       for r in ordered if r.get("status") != task.STATUS_OK],
            "wall_time_s": time.perf_counter() - start,
        })
        manifest_mod.write(out_dir, manifest)
    return Outcome(out_dir=out_dir, rows=ordered, ran=len(ordered) - resumed, resumed=resumed,
                   wall_time_s=time.perf_counter() - start, cluster=cluster_text, manifest=manifest)


def _held(out_dir: Path) -> list[str]:
    """The result files in ``out_dir`` that hold at least one row (a damaged one counts)."""
    held = []
    journal = out_dir / results.JOURNAL
    if journal.exists() and journal.stat().st_size > 0:
        held.append(results.JOURNAL)
    if (out_dir / results.RESULTS).exists():
        try:
            rows = results.read_parquet(out_dir / results.RESULTS)
        except results.DamagedResults:
            rows = [{}]
        if rows:
            held.append(results.RESULTS)
    return held


def _close(client: Any, cluster: Any, *, early: bool = False) -> None:
    """Close the client and the cluster; ``early``: the study stops with variants still in flight.

    Then the client's gathers in flight fail as their connections close, and distributed logs each
    with its traceback (CommClosedError, through distributed's and tornado's loggers) although nothing
    is lost: the journal holds every finished row and the caller names the stop in one line. Those
    logs are silenced first.
    """
    if early:
        for name in [n for n in (*logging.root.manager.loggerDict, "distributed", "tornado")
                     if n.split(".")[0] in ("distributed", "tornado")]:
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()


def _collect(client: Any, to_run: Sequence[RunSpec], keep: Callable[[dict[str, Any]], None], name: str,
             progress: bool, *, external: bool, no_worker_timeout_s: float, stop: StopRequest) -> None:
    """Submit every variant, hand each row to ``keep`` as it arrives, with a progress bar and ETA."""
    from distributed import as_completed
    from tqdm import tqdm
    pending: dict[str, tuple[Any, RunSpec]] = {}
    for spec in to_run:
        future = client.submit(task.run_variant, spec, key=f"raps-study-{spec.index}-{spec.config_hash[:12]}",
                               pure=False)
        pending[future.key] = (future, spec)
    done = as_completed([f for f, _ in pending.values()], with_results=True, raise_errors=False)
    errors = 0
    last_check = time.monotonic()
    workerless_since: float | None = None
    with tqdm(total=len(to_run), unit="variant", desc=name, file=sys.stderr, disable=not progress,
              dynamic_ncols=True, smoothing=0.05) as bar:
        while pending:
            if stop.reason is not None:
                raise Terminated(stop.reason)
            batch = done.next_batch(block=False) if done.has_ready() else []
            for future, result in batch:
                _, spec = pending.pop(future.key)
                if future.status == "finished" and isinstance(result, dict):
                    row = result
                else:
                    row = lost_row(spec, f"{type(result).__name__}: {result}")
                errors += row["status"] != task.STATUS_OK
                keep(row)
                bar.update(1)
                if errors:
                    bar.set_postfix(failed=errors, refresh=False)
            if batch:
                continue
            time.sleep(POLL_S)
            if external and time.monotonic() - last_check >= WORKER_CHECK_S:
                last_check = time.monotonic()
                if client.nthreads():
                    workerless_since = None
                elif workerless_since is None:
                    workerless_since = last_check
                elif last_check - workerless_since >= no_worker_timeout_s:
                    reason = f"no worker connected to the scheduler for {no_worker_timeout_s:g} s"
                    client.cancel([f for f, _ in pending.values()])
                    for _, spec in sorted(pending.values(), key=lambda p: p[1].index):
                        keep(lost_row(spec, reason))
                        bar.update(1)
                    pending.clear()
