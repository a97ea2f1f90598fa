"""`raps` command line (console script of raps_bringup): one argparse parser, a module per subcommand.

Each subcommand module provides ``add_arguments(parser)`` and ``main(args) -> int``; a
:class:`~raps_bringup.CommandError` it raises is printed on stderr with exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

from raps_bringup import CommandError

USAGE_ERROR = 2

# name -> (module, help). A module is imported only when its subcommand is the one run (or a parser of
# every subcommand is built): `raps run` does not pay for scipy (raps cells) or the study's imports.
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    'run': ('raps_bringup.cli.run_cmd', 'run a mission through the node graph (or in-process), record a bag, write its report'),
    'analyze': ('raps_bringup.cli.analyze_cmd', 'analyse a recorded bag: KPIs, energy balance, plots, comparison of runs'),
    'size': ('raps_bringup.cli.size_cmd', 'size motor, inverter, battery and braking chopper (seed 002 eq. 14-25)'),
    'study': ('raps_study.cli', 'run a design study (grid, list or sample of variants) on Dask: results.parquet and a report'),
    'bench': ('raps_bringup.cli.bench_cmd',
              'print timings of the models, the engines and the bag code (never asserted on)'),
    'cells': ('raps_service.cells_cmd', "seed 000's cell models (Rint, Thevenin, dual polarisation) fitted on an HPPC test, compared"),
    'worker': ('raps_bringup.cli.worker_cmd', 'start a Dask worker for `raps study --scheduler` in this environment: raps worker tcp://HOST:PORT'),
}
ALL = None


def subcommand_module(name: str) -> ModuleType:
    return importlib.import_module(SUBCOMMANDS[name][0])


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error: the culprit, and where the usage is (not the usage itself)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(USAGE_ERROR, f"{self.prog}: error: {message} (usage: {self.prog} --help)\n")

    def _get_values(self, action, arg_strings):  # type: ignore[no-untyped-def]
        # Python 3.11's argparse drops a value "--" (``--vehicles=--``) and hands the option an empty
        # list, past its type check.
        if action.nargs is None and action.option_strings and arg_strings == ["--"]:
            raise argparse.ArgumentError(action, "expected a value, got '--'")
        return super()._get_values(action, arg_strings)


def build_parser(only: str | None = ALL) -> argparse.ArgumentParser:
    """The parser of every subcommand, or with ``only`` the arguments of that one alone (the others
    are listed with their help, without their arguments)."""
    parser = _Parser(
        prog='raps',
        description='RAPS: simulate, record, analyse and size vehicles with a regenerative auxiliary '
                    'power system (ROS 2 Jazzy node graph or in-process engine).')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for name, (_, help_text) in SUBCOMMANDS.items():
        subparser = subparsers.add_parser(name, help=help_text, description=help_text)
        if only is ALL or name == only:
            subcommand_module(name).add_arguments(subparser)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    # The subcommand is the first word that is no option ('raps' itself takes none but --help).
    named = next((word for word in argv if not word.startswith('-')), '')
    args = build_parser(only=named if named in SUBCOMMANDS else '').parse_args(argv)
    module = subcommand_module(args.command)
    try:
        return int(module.main(args))
    except CommandError as error:
        print(f'raps {args.command}: error: {error}', file=sys.stderr)
        return USAGE_ERROR
    except KeyboardInterrupt:
        return 130
    except OSError as error:   # an output that could not be written (a full disk), past the checks
        where = f'{error.filename}: ' if error.filename else ''
        print(f'raps {args.command}: cannot write {where}{error.strerror or error}', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
