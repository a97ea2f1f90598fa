"""`raps analyze BAG`: KPIs, energy split, SOC, life, efficiency, reference errors, plots and report.

Exit status: 0 analysed; 3 the recording ends before the mission finished (an aborted run: the
KPIs cover the part recorded, ``mission_completed`` is false, no life verdict is given); 1 the bag
is truncated or corrupt (what could be read is still analysed and printed, the error goes to
stderr); 2 a usage error (no such bag, no such vehicle namespace in it, bad reference CSV).
With ``--json`` the last line of stdout is one JSON object whose top-level keys are the KPIs of
``raps run --json`` (with ``mission_completed``); the rest of the analysis is under ``"analysis"``.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from raps_bringup import CommandError
from raps_bringup.run import overrides
from raps_core.parameters import COMMAND_LINE, read_text_file
from raps_core.share import vehicle_config

EXIT_DAMAGED = 1
SERVICE_VEHICLES = ("service_truck_pto", "service_van")   # raps_service.service_config.VEHICLES
EXIT_MISSION_INCOMPLETE = 3
MAX_REFERENCE_BYTES = 256 * 1024 * 1024


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", metavar="BAG", help="rosbag2 directory recorded by `raps run`")
    parser.add_argument("--reference", metavar="CSV", default=None,
                        help="reference CSV: time_s plus any of energy_kwh, voltage_v, current_a, soc")
    parser.add_argument("--plots", metavar="DIR", default=None, help="write the PNG plots into DIR")
    parser.add_argument("--report", metavar="FILE", default=None,
                        help="write a Markdown report embedding the plots (plots go next to it "
                             "unless --plots is given)")
    parser.add_argument("--namespace", metavar="NS", default="", help="vehicle namespace in the bag")
    parser.add_argument("--config", metavar="FILE", default=None,
                        help="vehicle parameter file of the run: CO2 factor of the genset and the report's "
                             "sizing section (default: raps_bringup/config/apla100e.yaml)")
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line of stdout")
    overrides.add_arguments(parser, initial_soc=False)
    parser.add_argument("--vehicle", choices=("apla100e",) + SERVICE_VEHICLES, default="apla100e",
                        help="the vehicle the bag recorded: the APLA100-E (seed 002) or a seed-000 service "
                             "vehicle, whose KPIs are its service day's against the idling baseline "
                             "(default: %(default)s)")


def _read_reference(path: str | None) -> dict | None:
    """The reference CSV, checked: a text file of bounded size, every signal column with numbers."""
    if path is None:
        return None
    import csv

    from raps_analysis import metrics
    try:
        text = read_text_file(path, "reference CSV", MAX_REFERENCE_BYTES)
        if "\0" in text:
            raise ValueError(f"{path}: not a text CSV (it holds NUL bytes)")
        reference = metrics.read_reference_csv(path)
    except (ValueError, csv.Error) as err:
        raise CommandError(str(err)) from None
    for name, values in reference.items():
        if name != "time_s" and np.count_nonzero(np.isfinite(values)) < 2:
            raise CommandError(f"{path}: column {name} has fewer than 2 numbers (empty or NaN cells "
                               "only); nothing to compare the run with")
    return reference


def _read_bag(bag: str, namespace: str) -> tuple[dict | None, str | None, str | None]:
    """The series, for a damaged bag the error text (the series is then what could be read,
    None when that is less than two samples), and a note on fields the recording predates.
    CommandError when the bag holds no vehicle under ``namespace`` (naming the namespaces it
    does hold)."""
    from raps_bag.bag_reader import BagReadError, NotABag, list_namespaces, read_series
    try:
        series, meta = read_series(bag, namespace=namespace)
        return series, None, defaulted_note(meta.get("defaulted", {}))
    except NotABag as err:
        raise CommandError(f"{err}: not a bag") from None
    except BagReadError as err:
        partial = err.partial
        if not partial or len(partial.get("time_s", ())) < 2:
            if not partial:
                try:
                    held = list_namespaces(bag)
                except BagReadError:
                    held = []
                ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
                if held and ns not in held:
                    names = ", ".join(h or "(none: the root namespace)" for h in held)
                    raise CommandError(f"{bag}: no vehicle under namespace {ns or '(none)'!r}; the bag "
                                       f"holds: {names} (choose one with --namespace)") from None
            return None, f"{err} (nothing analysable could be read)", None
        return partial, str(err), None


def defaulted_note(defaulted: dict[str, list[str]]) -> str | None:
    """What an older recording lacks, analysed at the message definition's defaults."""
    if not defaulted:
        return None
    fields = "; ".join(f"{topic} {', '.join(names)}" for topic, names in sorted(defaulted.items()))
    return (f"the bag predates message fields it is analysed without, at their .msg defaults: {fields}")


def mission_completed(series: dict) -> bool | None:
    """Did the recording reach the end of the mission (MissionPhase.finished at its last step)?
    None when the bag has no mission phase to tell."""
    finished = series.get("mission_phase.finished")
    if finished is None or len(finished) == 0:
        return None
    return bool(finished[-1])


def _config(args: argparse.Namespace):
    """The vehicle configuration of the run (``--config``) with ``--set``; CommandError naming the culprit."""
    from raps_bringup.run.run_config import load_config
    try:
        return load_config(args.config, overrides=overrides.of(args.set), override_label=COMMAND_LINE)
    except ValueError as err:
        raise CommandError(str(err)) from None


def _sizing_for_report(config: str | None) -> tuple[dict | None, list[str]]:
    from raps_bringup.cli import size_cmd
    try:
        result, _ = size_cmd.size_config(config or str(vehicle_config()))
        return result, []
    except CommandError as err:
        return None, [f"sizing left out: {err}"]


def print_summary(result: dict) -> None:
    k, e, soc, life = result["kpis"], result["energy"], result["soc"], result["life"]
    print(f"simulated time {k['sim_time_s']:.0f} s, {result['samples']} samples at {result['dt_s']:g} s")
    if "mission_outcome" in k:
        print(k["mission_outcome"])
    print(f"energy consumed {e['consumed_kwh']:.3f} kWh (traction {e['traction_kwh']:.3f}, aux {e['aux_kwh']:.3f})")
    print(f"recovered by braking {e['regen_kwh']:.3f} kWh (saving {100 * e['regen_saving']:.1f} %), "
          f"chopper {e['chopper_kwh']:.3f} kWh")
    print(f"generator {e['genset_kwh']:.3f} kWh, fuel {e['fuel_kg']:.3f} kg, CO2 {e['co2_kg']:.3f} kg")
    print(f"SOC {soc['start']:.3f} -> {soc['end']:.3f}, window [{soc['min']:.3f}, {soc['max']:.3f}], "
          f"DOD {soc['depth_of_discharge']:.3f}; estimation error RMS {soc['estimation_error_rms']:.4f}, "
          f"max {soc['estimation_error_max']:.4f}")
    print(f"propulsion efficiency, wheel/DC: best speed bin {result['efficiency_peak']:.3f} (energy-weighted), "
          f"peak {k['peak_propulsion_efficiency']} (transient), {k.get('propulsion_efficiency_steady_peak')} "
          f"(steady speed); seed 002 eq. 26, shaft/DC: peak {k.get('propulsion_efficiency_eq26_peak')} "
          f"(transient), {k.get('propulsion_efficiency_eq26_steady_peak')} (steady speed)")
    if result.get("recorded_to_end") is False:
        print("life verdict: none, the recording ends before the mission finished (a part of a day's "
              "mission says nothing about the pack's life)")
    else:
        print(f"life cycles per day {life['cycles_per_day']:.3f}; {life['years']:g}-year verdict "
              f"({life['days_per_year']:g} days/yr): {'passes' if life['ok'] else 'FAILS'}, "
              f"life {life['life_years']:.1f} years ({life['cycle_life_source']})")
    for name, m in result.get("reference", {}).items():
        print(f"vs reference {name}: MAE {m['mae']:.4g}, MSE {m['mse']:.4g}, RMSE {m['rmse']:.4g}, "
              f"max % error {m['max_pct_error']:.3g} ({m['points']} points)")


def main(args: argparse.Namespace) -> int:
    if args.vehicle != "apla100e":
        if not Path(args.bag).exists():
            raise CommandError(f"{args.bag}: no such bag")
        from raps_bringup.cli import service_analyze
        return service_analyze.main(args)
    from raps_analysis import analysis
    reference = _read_reference(args.reference)
    if not Path(args.bag).exists():
        raise CommandError(f"{args.bag}: no such bag")
    config = _config(args)
    co2 = config.params["genset"].co2_per_fuel_kgpkg
    series, damage, predates = _read_bag(args.bag, args.namespace)
    if series is None:
        print(f"raps analyze: error: {damage}", file=sys.stderr)
        return EXIT_DAMAGED
    try:
        result = analysis.analyze(series, reference=reference, reference_source=str(args.reference),
                                  co2_kg_per_kg_fuel=co2, day=config.extra.get("duty_day"))
    except analysis.SeriesError as err:
        raise CommandError(f"{args.bag}: {err}") from None
    except ValueError as err:
        # Not the bag's: the reference and the run have no point to compare (metrics).
        from raps_analysis.metrics import ReferenceCsvError
        if isinstance(err, ReferenceCsvError) or reference is None:
            raise CommandError(str(err) if reference is not None else f"{args.bag}: {err}") from None
        raise CommandError(f"{args.reference}: against the run: {err}") from None
    recorded_to_end = mission_completed(series)
    # Recorded to its end, a mission may still be incomplete (aborted, short of a target).
    completed = None if recorded_to_end is None else recorded_to_end and bool(result["kpis"]["mission_completed"])
    result["mission_completed"] = completed
    result["recorded_to_end"] = recorded_to_end
    result["kpis"]["mission_completed"] = completed
    notes = [f"bag damaged, analysed up to the damage: {damage}"] if damage else []
    if predates:
        notes.append(predates)
        print(f"raps analyze: note: {predates}", file=sys.stderr)
    if recorded_to_end is False:
        notes.append(incomplete_note(series))
    elif completed is False:
        notes.append(result["kpis"]["mission_outcome"])
    unwritten: list[tuple[Path, str]] = []
    if args.plots or args.report:
        from raps_analysis import analysis_plots, analysis_report
        plot_dir = Path(args.plots) if args.plots else Path(args.report).parent / "plots"
        pngs = analysis_plots.plot_all(series, result, plot_dir, reference, failures=unwritten)
        if args.report:
            sizing_result, sizing_notes = _sizing_for_report(args.config)
            try:
                analysis_report.write_report(args.report, result, pngs, sizing_result,
                                             title=f"RAPS analysis of {args.bag}", notes=notes + sizing_notes)
            except OSError as err:
                unwritten.append((Path(args.report), err.strerror or str(err)))
    if args.json:
        print(json.dumps(analysis.summary_json(result)))
    else:
        print_summary(result)
    for path, why in unwritten:   # a full disk: named after the KPIs
        print(f"raps analyze: cannot write {path}: {why}", file=sys.stderr)
    if damage or unwritten:
        if damage:
            print(f"raps analyze: error: {damage}", file=sys.stderr)
        return EXIT_DAMAGED
    if completed is False:
        print(f"raps analyze: {incomplete_note(series) if recorded_to_end is False else result['kpis']['mission_outcome']}",
              file=sys.stderr)
        return EXIT_MISSION_INCOMPLETE
    return 0


def incomplete_note(series: dict) -> str:
    """Where an aborted recording ends."""
    end = float(series["time_s"][-1])
    phase = series.get("mission_phase.index")
    count = series.get("mission_phase.count")
    where = (f", in phase {int(phase[-1])} of {int(count[-1])}"
             if phase is not None and count is not None and len(phase) else "")
    return (f"the recording ends at {end:g} s{where}, before the mission finished: the KPIs cover the "
            "part recorded (mission_completed false); no life verdict")
