"""The function a worker runs for one variant: its KPIs, or the error that stopped it, as one row.

A failing variant (a bad parameter combination, an exception in a model, a mission that cannot
finish) is a row with ``status`` "error" and the error text; only the loss of the worker itself
makes the variant fail outside this function (the runner then reports it as "lost").
"""
from __future__ import annotations

import os
import socket
import time
from typing import Any

from raps_study.vehicles import RunSpec, adapter

STATUS_OK = "ok"
STATUS_ERROR = "error"
STATUS_LOST = "lost"


def worker_name() -> str:
    """host:pid of the process running a variant (a Dask worker or a pool process)."""
    return f"{socket.gethostname()}:{os.getpid()}"


def run_variant(spec: RunSpec) -> dict[str, Any]:
    """Run ``spec`` with its engine; never raises for a failure of the variant itself."""
    start, cpu = time.perf_counter(), time.thread_time()
    row: dict[str, Any] = {"variant": spec.index, "config_hash": spec.config_hash, "engine": spec.engine,
                           "worker": worker_name()}
    try:
        if spec.engine == "graph":
            from raps_study import graph_variant
            kpis = graph_variant.run(spec)
        else:
            kpis = adapter(spec.vehicle).run(spec)
        row.update(kpis)
        row["status"], row["error"] = STATUS_OK, ""
    except Exception as err:  # noqa: BLE001 - a variant's failure is a result of the study
        row["status"], row["error"] = STATUS_ERROR, f"{type(err).__name__}: {err}"
    row["wall_time_s"] = time.perf_counter() - start
    # CPU time of this thread: below the wall time when the worker shared its core with other work.
    row["cpu_time_s"] = time.thread_time() - cpu
    return row
