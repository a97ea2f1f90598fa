"""`raps study NAME|STUDY.yaml`: run a design study (parameter sweep, Monte Carlo, optimisation) on Dask.

The study is refused before any variant runs if any entry is bad. Results go to ``--out DIR``
(default ``runs/study_<name>``): ``results.parquet`` (a row per variant), ``rows.jsonl`` (the rows
as they arrived), ``manifest.json`` and ``report.md`` with its plots. Exit status: 0 when every
selected variant has a row (failed variants are rows too), 1 when variants were lost with their
workers, 2 for a usage error (a refused study), 130 on Ctrl-C and 143 on SIGTERM (the rows so far are kept in both; resume
with ``--resume``).
"""
from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path
from typing import Any

from raps_bringup import CommandError
from raps_bringup.run.arguments import positive_int

TERMINATED = 128 + signal.SIGTERM
INTERRUPTED = 128 + signal.SIGINT


def _index_list(text: str) -> list[int]:
    try:
        values = [int(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be variant numbers separated by commas, got {text!r}") from None
    if not values or min(values) < 0:
        raise argparse.ArgumentTypeError(f"must be variant numbers >= 0 separated by commas, got {text!r}")
    return values


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("study", nargs="?", metavar="NAME|STUDY.yaml",
                        help="a shipped study by name (see --list) or a study file")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output folder for results.parquet, manifest.json and report.md "
                             "(default: runs/study_<name>)")
    parser.add_argument("--scheduler", metavar="ADDRESS", default=None,
                        help="a running Dask scheduler, e.g. tcp://HOST:8786 (default: start a local "
                             "cluster with one worker process per core)")
    parser.add_argument("--workers", type=positive_int, default=None, metavar="N",
                        help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--resume", action="store_true",
                        help="keep the finished variants already in --out and run only the others")
    parser.add_argument("--limit", type=positive_int, default=None, metavar="N",
                        help="run only the first N variants (of those --variants selects), for a quick look; "
                             "a study of more than 10 000 variants runs only a part this way")
    parser.add_argument("--variants", type=_index_list, default=None, metavar="LIST",
                        help="run only these variant numbers, e.g. 0,4,7 (default: all)")
    parser.add_argument("--engine", choices=("inprocess", "graph"), default="inprocess",
                        help="inprocess: the engine in each worker; graph: each variant through the node graph "
                             "(`raps run`), on its own ROS_DOMAIN_ID with localhost discovery "
                             "(default: %(default)s)")
    parser.add_argument("--list", action="store_true", help="print the shipped studies and exit")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.add_argument("--vehicle", default=None, metavar="V",
                        help="`raps study sensitivity --vehicle V`: one at a time over V's assumptions "
                             "(raps_study.sensitivity)")


def _print_list() -> int:
    from raps_study import study as study_mod
    for name, description in study_mod.shipped():
        print(f"{name:24s} {description}")
    return 0


def main(args: argparse.Namespace) -> int:
    from raps_study import study_report, runner
    from raps_study import checks as study_checks
    from raps_study import study as study_mod
    if args.list:
        return _print_list()
    if not args.study:
        raise CommandError("name a study (NAME or STUDY.yaml); --list prints the shipped ones")
    if args.study == "sensitivity":
        from raps_study import sensitivity
        return sensitivity.main(args)
    if args.scheduler and args.workers is not None:
        raise CommandError("--workers sets the local cluster's size; a --scheduler cluster has its own workers")
    if args.scheduler:
        try:
            runner.scheduler_address(args.scheduler)
        except runner.RunnerError as err:
            raise CommandError(str(err)) from None
    try:
        study = study_checks.load(args.study, args.limit)
    except (study_mod.StudyError, OSError) as err:
        raise CommandError(str(err)) from None
    out_dir = Path(args.out) if args.out else Path("runs") / f"study_{study.name}"
    print(f"study {study.name}: {len(study.variants)} variants, vehicle {study.vehicle}, engine {args.engine}; "
          f"results in {out_dir}", flush=True)
    stop = runner.StopRequest()

    def on_signal(signum: int, frame: Any) -> None:
        # Only a request (runner.StopRequest says why); results.parquet and the manifest are written on
        # the way out. Meanwhile a second SIGTERM is ignored, so that writing is not cut short, and a
        # second Ctrl-C raises KeyboardInterrupt at once, as a user pressing it twice expects.
        if signum == signal.SIGINT:
            signal.signal(signal.SIGINT, signal.default_int_handler)
            stop.request(runner.STOP_CTRL_C)
        else:
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            stop.request(runner.STOP_SIGTERM)

    previous = {signum: signal.signal(signum, on_signal) for signum in (signal.SIGTERM, signal.SIGINT)}
    try:
        outcome = runner.run_study(study, out_dir, scheduler=args.scheduler, workers=args.workers,
                                   resume=args.resume, limit=args.limit, indices=args.variants,
                                   engine=args.engine, progress=not args.no_progress, argv=sys.argv,
                                   stop=stop)
    except runner.RunnerError as err:
        raise CommandError(str(err)) from None
    except (runner.Terminated, KeyboardInterrupt) as stopped:
        by_sigterm = isinstance(stopped, runner.Terminated) and stopped.reason == runner.STOP_SIGTERM
        print(f"raps study: {'terminated (SIGTERM)' if by_sigterm else 'interrupted (Ctrl-C)'}; the rows so far "
              f"are in {out_dir / 'results.parquet'}, resume with --resume", file=sys.stderr)
        return TERMINATED if by_sigterm else INTERRUPTED
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    path = study_report.write(study, outcome.rows, out_dir, outcome.manifest)
    print(study_report.summary_text(study, outcome.rows, outcome.resumed))
    print(f"results {out_dir / 'results.parquet'}; report {path}; {outcome.wall_time_s:.1f} s wall "
          f"({outcome.cluster})")
    return 1 if outcome.lost else 0
