"""`raps run`: run one mission with the node graph (default) or the in-process engine.

A thin dispatcher: it owns the command-line flags; ``raps_bringup.graph.orchestrator.main(args)`` (graph) and
``raps_bringup.run.inprocess_engine.main(args)`` (inprocess) do the work and return the exit status. Only the graph
run imports rclpy, so an in-process run never loads it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os

from raps_bringup import CommandError
from raps_bringup.dds import domain_lease
from raps_bringup.run import inprocess_engine
from raps_bringup.graph import orchestrator
from raps_bringup.run import overrides
from raps_bringup.run.arguments import positive_int
from raps_bringup.run.options import DEFAULT_MISSION, RunOptions
from raps_core import graph
from raps_core.parameters import STEP_S_RANGE

ENGINES = {
    'graph': orchestrator,
    'inprocess': inprocess_engine,
}


def step_seconds(text: str) -> float:
    """``--step-s``: a step in STEP_S_RANGE (beyond it the results do not converge or never end)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None
    lo, hi = STEP_S_RANGE
    if not lo <= value <= hi:
        why = (f"below {lo:g} s a mission takes millions of steps" if value < lo else
               f"above {hi:g} s the results do not converge (energy consumed off by more than 2 %; at 1 s "
               "the speed loop is unstable)" if value > hi else "not a number")
        raise argparse.ArgumentTypeError(f"must be in [{lo:g}, {hi:g}] s, got {text}: {why} "
                                         '(docs/PERFORMANCE.md, "Step size")')
    return value


def domain_id(text: str) -> int:
    """``--domain-id``: an ID 0..232, or ``auto`` (-1) for the lowest free one."""
    try:
        return domain_lease.parse_domain_id(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f'must be a finite number, got {text}')
    return value


def cpu_list(text: str) -> set[int]:
    """``--cpus``: comma-separated CPU numbers this process (and the nodes it starts) may run on."""
    try:
        cpus = {int(item) for item in text.split(",") if item.strip()}
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be CPU numbers separated by commas, got {text!r}") from None
    allowed = os.sched_getaffinity(0)
    if not cpus or not cpus <= allowed:
        raise argparse.ArgumentTypeError(f"must be a non-empty subset of the CPUs available "
                                         f"{sorted(allowed)}, got {text!r}")
    return cpus


def _rate(text: str) -> float:
    """``--rate``: a multiple of real time in (0, 1000]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be a number, got {text!r}') from None
    if not (math.isfinite(value) and 0.0 < value <= 1000.0):
        raise argparse.ArgumentTypeError(f'must be in (0, 1000] (times real time), got {text}')
    return value


def composed_mode(text: str) -> str:
    """``--composed vehicle|all|N``."""
    from raps_bringup.graph.graph_config import composed_containers
    if text in ("vehicle", "all"):
        return text
    try:
        composed_containers(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"must be vehicle, all or a process count: {err}") from None
    return text


def _broker_url(text: str) -> str:
    """``--vda5050``: ``mqtt://HOST:PORT`` or ``mqtts://USER@HOST:PORT?password_file=...`` (raps_fleet.mqtt_settings)."""
    from raps_fleet.mqtt_settings import parse_broker_url
    try:
        return parse_broker_url(text).url
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--engine', choices=sorted(ENGINES), default='graph',
                        help='graph: the five nodes as separate processes, recorded to an MCAP bag; '
                             'inprocess: the same components stepped in one Python process '
                             '(default: %(default)s)')
    parser.add_argument('--mission', default=DEFAULT_MISSION, metavar='NAME|FILE',
                        help='a mission of raps_controller/config/missions by name, or a mission '
                             'YAML file (default: %(default)s)')
    parser.add_argument('--gradient-permille', type=_finite_float, default=None, metavar='X',
                        help='track gradient in per mille, positive uphill (default: the '
                             "mission's own, 0 for the built-in missions)")
    parser.add_argument('--step-s', type=step_seconds, default=None, metavar='DT',
                        help="simulation step in seconds, %g to %g (default: the configuration's "
                             "sim.step_s, 0.1 in apla100e.yaml)" % STEP_S_RANGE)
    parser.add_argument('--out', metavar='DIR', default=None,
                        help='output directory for the bag and the report (default for the graph: '
                             'a new runs/<time>; the in-process engine writes a report only with it)')
    parser.add_argument('--namespace', metavar='NS', default=None,
                        help='ROS namespace of the vehicle (default: none)')
    parser.add_argument('--vehicles', type=positive_int, default=1, metavar='N',
                        help='number of vehicles, each in its own namespace (default: %(default)s)')
    parser.add_argument('--realtime', action='store_true',
                        help='pace the simulation clock to wall time instead of running flat out')
    parser.add_argument('--reliable', action='store_true',
                        help='step topics RELIABLE and TRANSIENT_LOCAL, as with --realtime, so any '
                             'subscriber matches them (default without --realtime: BEST_EFFORT, '
                             'faster; README "Topics")')
    parser.add_argument('--cpus', type=cpu_list, default=None, metavar='LIST',
                        help='run on these CPUs only, e.g. 0 or 0,1, as with taskset; the graph is '
                             'placed on them (default: all the CPUs this process may use; '
                             'placement.cpu_placement)')
    parser.add_argument('--composed', nargs='?', const='vehicle', type=composed_mode, default=None,
                        help='run the nodes composed, several in one process on one executor (raps_container, '
                             'as a ROS 2 component container does): one process per vehicle (vehicle, the '
                             'default of the flag), one for all (all), or N processes with the vehicles dealt '
                             'out among them (a number); same results, a fraction of the memory '
                             '(default: one process per node)')
    parser.add_argument('--live', action='store_true',
                        help='keep the graph up in real time (times --rate) for a fleet stack: reliable '
                             'topics, /clock step by step, each vehicle with a task server (the '
                             'raps_msgs/action/Task action "task"), no mission end; runs until Ctrl-C '
                             '(SIGINT) or SIGTERM, the bag recording throughout (exit status 128 + the signal)')
    parser.add_argument('--rate', type=_rate, default=None, metavar='R',
                        help='with --live: run at R times real time, 0 < R <= 1000 (default: 1)')
    parser.add_argument('--fleet', metavar='FLEET.yaml', default=None,
                        help='the vehicles from a fleet file, each with its configuration, mission or '
                             'task list, start SOC and overrides; a fleet entry wins over the command '
                             'line (README "Fleet integration"; raps_bringup.run.fleet_file)')
    parser.add_argument('--vda5050', type=_broker_url, default=None, metavar='mqtt[s]://[USER@]HOST:PORT',
                        help='with --live: a VDA 5050 v2.1 bridge per vehicle on this MQTT broker; mqtts: TLS; '
                             '?password_file=F or ?password_env=V, &ca_certs=F&certfile=F&keyfile=F '
                             '(README "Who may command a vehicle")')
    parser.add_argument('--fleet-token-file', metavar='FILE', default=None,
                        help='with --live: every task server takes only Task goals carrying this token (the '
                             'file\'s first line; else the environment variable RAPS_FLEET_TOKEN, if set); '
                             'never given on the command line, where the process list shows it')
    parser.add_argument('--bag-compression', choices=('none', 'lz4', 'zstd'), default='zstd',
                        help="the bag's MCAP chunk compression (default: zstd, as rosbag2's MCAP storage)")
    parser.add_argument('--json', action='store_true',
                        help='print the KPIs as one JSON object on stdout')
    parser.add_argument('--no-plots', dest='plots', action='store_false',
                        help='write the report without its PNG plots (less than a second each run; '
                             '`raps analyze BAG --plots DIR` makes them later)')
    parser.add_argument('--packs', action='store_true',
                        help='a service vehicle: add the Table 3-1 pack study to its report (minutes)')
    overrides.add_arguments(parser)
    parser.add_argument('--vehicle', choices=sorted(graph.GRAPHS), default='apla100e',
                        help='vehicle configuration: the APLA100-E (seed 002) or a seed-000 service '
                             'vehicle, whose day is its configuration\'s (no --mission); with --live a '
                             'service vehicle drives, works and charges as its tasks say '
                             '(raps_bringup.graph.service_live) (default: %(default)s)')
    parser.add_argument('--config', metavar='FILE', default=None,
                        help='vehicle parameter file (default: raps_bringup/config/apla100e.yaml)')
    parser.add_argument('--domain-id', type=domain_id, default=None, metavar='N|auto',
                        help='ROS domain of the node graph: an ID 0..%d, leased for the run (refused '
                             'while another run holds it), or auto for the lowest free one of %d..%d; '
                             'the one used is printed and recorded as ros_domain_id (default: '
                             'ROS_DOMAIN_ID, else 0)' % (domain_lease.MAX_DOMAIN_ID,
                                                         domain_lease.AUTO_RANGE.start,
                                                         domain_lease.AUTO_RANGE.stop - 1))


def options_from(args: argparse.Namespace) -> RunOptions:
    """The frozen :class:`RunOptions` of a parsed `raps run` command line (built once, passed down)."""
    given = vars(args)
    values = {f.name: given[f.name] for f in dataclasses.fields(RunOptions) if f.name in given}
    values["set"] = tuple(values.get("set") or ())
    if values.get("cpus") is not None:
        values["cpus"] = frozenset(values["cpus"])
    return RunOptions(**values)


def main(namespace: argparse.Namespace) -> int:
    args = options_from(namespace)
    if args.cpus is not None:
        os.sched_setaffinity(0, args.cpus)
    if args.live or args.fleet is not None:
        from raps_bringup.graph import service_live
        if service_live.wanted(args):
            # Seed-000 service vehicles kept up for a fleet stack (raps_bringup.graph.service_live).
            return int(service_live.main(args))
        # Vehicles that may differ, kept up for a fleet stack (raps_bringup.graph.live).
        if args.engine != 'graph' or args.vehicle != 'apla100e':
            raise CommandError('--live and --fleet run the APLA100-E node graph: leave out --engine '
                               'inprocess (a fleet file names each vehicle\'s configuration)')
        from raps_bringup.graph import live
        return int(live.main(args))
    if args.rate is not None or args.vda5050 is not None or args.fleet_token_file is not None:
        raise CommandError('--rate, --vda5050 and --fleet-token-file belong to a live run: give --live too')
    if args.packs and args.vehicle == 'apla100e':
        raise CommandError('--packs belongs to a service vehicle (--vehicle service_van|service_truck_pto); '
                           'the APLA100-E ranks packs with raps size --packs')
    if args.vehicle != 'apla100e':
        # A seed-000 service vehicle (raps_service): its own day, graph and KPIs, both engines.
        from raps_bringup.graph import service_run
        return int(service_run.main(args))
    return int(ENGINES[args.engine].main(args))
