"""Speed of the study machinery (``raps bench``): printed, never asserted in tests.

The same variants (the 40-min work cycle at gradients spread over ±10 ‰) run four ways:

- bare: ``run_config.load_config`` + ``inprocess_engine.run`` in one loop in this process, nothing else;
- the study's task (:func:`raps_study.task.run_variant`) in the same loop: the per-variant machinery
  (mission document, extra KPIs, sizing verdicts, row) without any cluster, compared by CPU time;
- on a Dask ``LocalCluster`` of 1 and of 2 worker processes, submitted and collected as
  :mod:`raps_study.runner` does (rows appended to a journal), timed from the first submit to the last row;
- on a ``concurrent.futures.ProcessPoolExecutor`` of 1 and of 2 processes running the same task.

Each pool is warmed up first (every worker imports the engine and runs one variant), so start-up
is not counted. Goals of issue 14: ≥ 1.8× from 1 to 2 workers, the study's overhead ≤ 5 % against
the bare run, Dask ≤ 10 % against the process pool.
"""
from __future__ import annotations

import concurrent.futures
import logging
import multiprocessing
import os
import tempfile
import time
from pathlib import Path
from typing import Any, Sequence

from raps_study import plan, results, task
from raps_study import checks as study_checks
from raps_study.vehicles import RunSpec

STUDY = """study:
  name: bench
  vehicle: apla100e
  mission: {mission}
  variants:
    grid:
      mission.gradient_permille: {gradients}
"""


def bench_specs(n: int, mission: str) -> list[RunSpec]:
    gradients = [round(-10.0 + 20.0 * i / max(n - 1, 1), 3) for i in range(n)]
    with tempfile.TemporaryDirectory(prefix="raps-study-bench-") as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(STUDY.format(mission=mission, gradients=gradients))
        return plan.run_specs(study_checks.load(str(path)))


def bare(specs: Sequence[RunSpec]) -> tuple[float, float]:
    """(wall, CPU) time of the engine alone over ``specs`` (configuration built per variant, as a user would)."""
    from raps_bringup.run import inprocess_engine
    from raps_bringup.run.run_config import load_config
    from raps_controller.mission import mission_from_mapping
    missions = [mission_from_mapping(s.mission, s.mission_ref) for s in specs]
    start, cpu = time.perf_counter(), time.process_time()
    for spec, mission in zip(specs, missions):
        cfg = load_config(spec.config_path, overrides=spec.overrides)
        inprocess_engine.run(mission, gradient_permille=spec.gradient_permille, config=cfg)
    return time.perf_counter() - start, time.process_time() - cpu


def in_loop(specs: Sequence[RunSpec]) -> tuple[float, float]:
    """(wall, CPU) time of the study's task over ``specs`` in this process."""
    start, cpu = time.perf_counter(), time.process_time()
    for spec in specs:
        task.run_variant(spec)
    return time.perf_counter() - start, time.process_time() - cpu


def on_dask(specs: Sequence[RunSpec], workers: int, journal: results.Journal,
            repeats: int) -> tuple[float, list[dict[str, Any]]]:
    """Shortest of ``repeats`` passes, first submit to last row, on a warmed-up LocalCluster, and its rows."""
    from distributed import Client, LocalCluster, as_completed
    best: tuple[float, list[dict[str, Any]]] = (float("inf"), [])
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        client.run(task.run_variant, specs[0])   # on every worker: imports and one variant
        for _ in range(repeats):
            rows = []
            start = time.perf_counter()
            futures = [client.submit(task.run_variant, s, pure=False) for s in specs]
            for _, row in as_completed(futures, with_results=True):
                journal.append(row)
                rows.append(row)
            best = min(best, (time.perf_counter() - start, rows), key=lambda b: b[0])
    return best


def _warm(spec: RunSpec) -> int:
    task.run_variant(spec)
    return os.getpid()


def on_pool(specs: Sequence[RunSpec], workers: int, journal: results.Journal,
            repeats: int) -> tuple[float, list[dict[str, Any]]]:
    """The same through a plain process pool of ``workers`` processes."""
    context = multiprocessing.get_context("spawn")
    best: tuple[float, list[dict[str, Any]]] = (float("inf"), [])
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        warmed: set[int] = set()
        for _ in range(10):
            warmed |= set(pool.map(_warm, [specs[0]] * workers))
            if len(warmed) >= workers:
                break
        for _ in range(repeats):
            rows = []
            start = time.perf_counter()
            futures = [pool.submit(task.run_variant, s) for s in specs]
            for future in concurrent.futures.as_completed(futures):
                rows.append(future.result())
                journal.append(rows[-1])
            best = min(best, (time.perf_counter() - start, rows), key=lambda b: b[0])
    return best


def benchmark(variants: int = 12, mission: str = "work_cycle_40min", repeats: int = 3) -> dict[str, Any]:
    """The figures of the module docstring, as one flat dict (times in s, rates per minute).

    Each wall time is the shortest of ``repeats`` passes: on a machine shared with other work the
    shortest pass is the one least disturbed by it. Other work inflates wall times but not CPU times,
    so the overheads are also given in CPU time and as the share of the workers' time spent outside
    the variants (``*_idle_pct``: k workers × pass time − Σ variant wall time, over k × pass time).
    """
    specs = bench_specs(variants, mission)
    n = len(specs)
    out: dict[str, Any] = {"mission": mission, "variants": n, "repeats": repeats}
    with tempfile.TemporaryDirectory(prefix="raps-study-bench-") as tmp:
        bare(specs[:1])      # imports and first-call costs out of the timing
        in_loop(specs[:1])
        t_bare = t_task = c_bare = c_task = float("inf")
        for _ in range(repeats):
            wall, cpu = bare(specs)
            t_bare, c_bare = min(t_bare, wall), min(c_bare, cpu)
            wall, cpu = in_loop(specs)
            t_task, c_task = min(t_task, wall), min(c_task, cpu)
        journal = results.Journal(Path(tmp) / results.JOURNAL)
        passes = {f"dask_{k}": on_dask(specs, k, journal, repeats) for k in (1, 2)}
        passes.update({f"pool_{k}": on_pool(specs, k, journal, repeats) for k in (1, 2)})
        journal.close()
    out.update({"bare_s": t_bare, "bare_cpu_s": c_bare, "bare_cpu_per_variant_s": c_bare / n,
                "task_in_loop_s": t_task, "task_in_loop_cpu_s": c_task,
                # CPU time: the one figure of a single process that other work on the machine does not inflate.
                "task_overhead_cpu_pct": 100.0 * (c_task - c_bare) / c_bare})
    for name, (t, rows) in passes.items():
        k = int(name.rsplit("_", 1)[1])
        out[f"{name}_s"] = t
        out[f"{name}_variants_per_min"] = 60.0 * n / t
        out[f"{name}_cpu_per_variant_s"] = sum(r["cpu_time_s"] for r in rows) / n
        out[f"{name}_idle_pct"] = 100.0 * (k * t - sum(r["wall_time_s"] for r in rows)) / (k * t)
    times = {name: t for name, (t, _) in passes.items()}
    out["dask_speedup_1_to_2"] = times["dask_1"] / times["dask_2"]
    out["pool_speedup_1_to_2"] = times["pool_1"] / times["pool_2"]
    out["dask_1_overhead_vs_bare_pct"] = 100.0 * (times["dask_1"] - t_bare) / t_bare
    out["dask_1_overhead_vs_bare_cpu_pct"] = 100.0 * (out["dask_1_cpu_per_variant_s"] * n - c_bare) / c_bare
    for k in (1, 2):
        out[f"dask_vs_pool_{k}_pct"] = 100.0 * (times[f"dask_{k}"] - times[f"pool_{k}"]) / times[f"pool_{k}"]
    return out


if __name__ == "__main__":
    for key, value in benchmark().items():
        print(f"  {key:34s} {value:.4g}" if isinstance(value, float) else f"  {key:34s} {value}")
