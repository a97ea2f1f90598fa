"""`raps` command line: one argparse parser, one lazily imported module per subcommand.

Each subcommand module provides ``add_arguments(parser)`` and ``main(args) -> int``. Modules are
imported only when their subcommand runs, so ``raps --help`` works however far the other modules
have got, and a missing module is a clear error (exit 2) instead of a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from dataclasses import dataclass

from raps_tools import CommandError

USAGE_ERROR = 2


@dataclass(frozen=True)
class Subcommand:
    name: str
    module: str
    help: str


SUBCOMMANDS = (
    Subcommand('run', 'raps_tools.run_cmd',
               'run a mission through the node graph (or in-process), record a bag, write its report'),
    Subcommand('analyze', 'raps_tools.analyze_cmd',
               'analyse a recorded bag: KPIs, energy balance, plots, comparison of runs'),
    Subcommand('size', 'raps_tools.size_cmd',
               'size motor, inverter, battery and braking chopper (seed 002 eq. 14-25)'),
    Subcommand('bench', 'raps_tools.bench',
               'print timings of the models, the engines and the bag code (never asserted on)'),
)


def load(subcommand: Subcommand):
    """Import the module behind ``subcommand``; a missing or incomplete module is a CommandError."""
    try:
        module = importlib.import_module(subcommand.module)
    except ModuleNotFoundError as error:
        # Only the subcommand's own module being absent is a "not available"; a missing dependency
        # inside it is a real bug and keeps its traceback.
        if error.name not in (subcommand.module, *_parents(subcommand.module)):
            raise
        raise CommandError(
            f"subcommand '{subcommand.name}' is not available: module {subcommand.module} "
            f"is not installed in this tree") from error
    for attribute in ('add_arguments', 'main'):
        if not callable(getattr(module, attribute, None)):
            raise CommandError(f"module {subcommand.module} has no {attribute}() for "
                               f"subcommand '{subcommand.name}'")
    return module


def _parents(dotted: str) -> tuple[str, ...]:
    parts = dotted.split('.')
    return tuple('.'.join(parts[:i]) for i in range(1, len(parts)))


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with a placeholder subparser per subcommand (filled in by ``main``)."""
    parser = argparse.ArgumentParser(
        prog='raps',
        description='RAPS: simulate, record, analyse and size the APLA100-E battery-electric '
                    'railway maintenance vehicle (ROS 2 Jazzy node graph).')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for subcommand in SUBCOMMANDS:
        subparsers.add_parser(subcommand.name, help=subcommand.help, description=subcommand.help,
                              add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    # First pass: which subcommand (argparse exits 2 with a message on an unknown one).
    known, _ = parser.parse_known_args(argv)
    subcommand = next(s for s in SUBCOMMANDS if s.name == known.command)
    try:
        module = load(subcommand)
    except CommandError as error:
        print(f'raps: error: {error}', file=sys.stderr)
        return USAGE_ERROR
    # Second pass: the full parser with this subcommand's own arguments.
    parser = argparse.ArgumentParser(prog='raps')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    sub = subparsers.add_parser(subcommand.name, help=subcommand.help, description=subcommand.help)
    module.add_arguments(sub)
    args = parser.parse_args(argv)
    try:
        return int(module.main(args))
    except CommandError as error:
        print(f'raps {subcommand.name}: error: {error}', file=sys.stderr)
        return USAGE_ERROR
    except KeyboardInterrupt:
        return 130


if __name__ == '__main__':
    sys.exit(main())
