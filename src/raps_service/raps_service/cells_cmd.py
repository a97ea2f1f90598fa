"""``raps cells``: seed 000's battery-model comparison (Rint, Thevenin, dual polarisation) on a reference cell.

    raps cells [--json]                  the reference LiFePO4 cell (raps_bms.cell_reference): fit on its
                                         HPPC test, each model's max and mean voltage error on the HPPC and
                                         on the service van's UDDS profile, beside the seed's figures
    raps cells --hppc FILE.csv [--udds FILE.csv]   the same for a user's own cell test(s)
    raps cells --regenerate              rerun PyBaMM and rewrite the cached reference profiles

JSON: ``hppc.<rint|thevenin|dual_polarization>.max_error_mv`` / ``.mean_error_mv``, the same under ``udds``
(absent without a UDDS profile), ``parameters.<model>``, ``seed`` (the bounds) and ``checks``.
Exit 0 whatever the comparison finds (it is a measurement); 2 for a bad file or option.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from raps_bms import cell_reference, hppc_fit
from raps_bms.equivalent_circuit import MODELS, CellModel, errors_mv

# Seed 000, after its ref. [46] (HPPC, a 3.2 V cell) and [52], [55] (UDDS).
SEED_HPPC_MAX_MV = {"rint": 180.0, "thevenin": 40.0, "dual_polarization": 40.0}
SEED_MEAN_MV = 10.0
SEED_UDDS_RINT_VS_THEVENIN = 0.05
USAGE_ERROR = 2
# Why the reference cell misses the seed's RC bounds (README, "Seed 000's battery models").
REFERENCE_WHY_NOT = ("the RC models' HPPC maxima sit at the 1C pulses, where the DFN cell's charge-transfer "
                     "response is non-linear in the current (its 1 s resistance at SOC 0.6 falls from 33 mOhm at "
                     "0.7C to 23 mOhm at 2C) and its diffusion slower than one or two fixed time constants; the "
                     "seed's [46] fitted a measured cell")


def udds_current_a(capacity_ah: float | None = None) -> tuple[np.ndarray, float]:
    """The service van's pack current over its first UDDS leg, scaled to the cell, and the initial SOC."""
    from raps_service import service_engine
    from raps_service.service_day import KIND_WORK_SITE
    capacity_ah = cell_reference.CAPACITY_AH if capacity_ah is None else capacity_ah
    series, _ = service_engine.run("service_van")
    kind = series["day.kind"]
    first_site = int(np.argmax(kind == KIND_WORK_SITE))
    pack_a = series["pack.current_a"][1:first_site]
    # pack.current_a is positive on discharge (raps_core.signals.PackState), as the cell profiles are.
    return pack_a * capacity_ah / cell_reference.PACK_CAPACITY_AH, float(series["pack.soc"][0])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--hppc", metavar="FILE.csv", default=None,
                        help="HPPC test to identify the models from (default: the reference cell's)")
    parser.add_argument("--udds", metavar="FILE.csv", default=None,
                        help="a drive-cycle test to validate them on (default with the reference cell: its UDDS)")
    parser.add_argument("--json", action="store_true", help="print the comparison as one JSON document")
    parser.add_argument("--regenerate", action="store_true",
                        help="simulate the reference cell again with PyBaMM and rewrite its cached profiles")


def parameters(model: CellModel) -> dict[str, Any]:
    return {"resistance_soc": list(model.resistance_soc), "r1_ohm": list(model.series_resistance_ohm),
            "rc": [{"r_ohm": list(r), "tau_s": tau, "c_f": [tau / x if x > 0 else None for x in r]}
                   for r, tau in model.rc],
            "ocv_soc": list(model.ocv_soc), "ocv_v": list(model.ocv_v)}


def compare(hppc: hppc_fit.CellTest, udds: hppc_fit.CellTest | None) -> dict[str, Any]:
    """Fit the three models on ``hppc``; their errors on it and on ``udds``; the seed's bounds checked."""
    models = hppc_fit.fit_all(hppc)
    doc: dict[str, Any] = {"hppc": {n: errors_mv(m, hppc.current_a, hppc.voltage_v, hppc.initial_soc, hppc.dt_s)
                                    for n, m in models.items()},
                           "parameters": {n: parameters(m) for n, m in models.items()},
                           "seed": {"hppc_max_error_mv_below": SEED_HPPC_MAX_MV, "mean_error_mv_below": SEED_MEAN_MV,
                                    "udds_rint_vs_thevenin_within": SEED_UDDS_RINT_VS_THEVENIN}}
    checks = {f"hppc.{n}.max_error_mv < {SEED_HPPC_MAX_MV[n]:g}": doc["hppc"][n]["max_error_mv"] < SEED_HPPC_MAX_MV[n]
              for n in MODELS}
    checks.update({f"hppc.{n}.mean_error_mv < {SEED_MEAN_MV:g}": doc["hppc"][n]["mean_error_mv"] < SEED_MEAN_MV
                   for n in MODELS})
    checks["hppc ordering: rint max > thevenin, dual_polarization max"] = (
        doc["hppc"]["rint"]["max_error_mv"] > max(doc["hppc"][n]["max_error_mv"] for n in MODELS[1:]))
    if udds is not None:
        doc["udds"] = {n: errors_mv(m, udds.current_a, udds.voltage_v, udds.initial_soc, udds.dt_s)
                       for n, m in models.items()}
        rint = models["rint"].voltage_v(udds.current_a, udds.initial_soc, udds.dt_s)
        thev = models["thevenin"].voltage_v(udds.current_a, udds.initial_soc, udds.dt_s)
        # Seed 000 / [52]: "Rint has a performance error around 5 % compared to Thevenin": the relative
        # difference of their voltage deviations from the OCV (the part a model has to predict).
        ocv = models["thevenin"].ocv(models["thevenin"].soc(udds.current_a, udds.initial_soc, udds.dt_s))
        dev = float(sum(abs(a - b) for a, b in zip(rint, thev)))
        ref = float(sum(abs(b - o) for b, o in zip(thev, ocv)))
        doc["udds"]["rint_vs_thevenin"] = dev / ref if ref > 0 else 0.0
        doc["udds"]["rint_vs_thevenin_mean_mv"] = 1e3 * dev / len(rint)
        checks.update({f"udds.{n}.mean_error_mv < {SEED_MEAN_MV:g}": doc["udds"][n]["mean_error_mv"] < SEED_MEAN_MV
                       for n in MODELS})
    doc["checks"] = checks
    return doc


def print_table(doc: dict[str, Any], source: str) -> None:
    print(f"cell-model comparison (seed 000, battery models): {source}")
    print(f"  {'model':<18} {'HPPC max':>9} {'seed':>7} {'HPPC mean':>10} {'seed':>6}"
          + (f" {'UDDS max':>9} {'UDDS mean':>10}" if "udds" in doc else "") + "  [mV]")
    for n in MODELS:
        h = doc["hppc"][n]
        line = (f"  {n:<18} {h['max_error_mv']:9.1f} {'<' + format(SEED_HPPC_MAX_MV[n], 'g'):>7} "
                f"{h['mean_error_mv']:10.2f} {'<' + format(SEED_MEAN_MV, 'g'):>6}")
        if "udds" in doc:
            u = doc["udds"][n]
            line += f" {u['max_error_mv']:9.1f} {u['mean_error_mv']:10.2f}"
        print(line)
    if "udds" in doc:
        print(f"  UDDS: Rint against Thevenin {100 * doc['udds']['rint_vs_thevenin']:.1f} % of Thevenin's deviation "
              f"from the OCV (seed: ~{100 * SEED_UDDS_RINT_VS_THEVENIN:g} %)")
    for name, ok in doc["checks"].items():
        print(f"  {'ok  ' if ok else 'FAIL'} {name}")
    if "why_not" in doc:
        print(f"  why not: {doc['why_not']}")


def main(args: argparse.Namespace) -> int:
    try:
        if args.regenerate:
            for name, path in cell_reference.regenerate(udds_current_a()).items():
                print(f"{name}: {path}", file=sys.stderr if args.json else sys.stdout)
        if args.hppc:
            hppc = hppc_fit.read_test(args.hppc)
            udds = hppc_fit.read_test(args.udds) if args.udds else None
            source = f"HPPC {args.hppc}" + (f", UDDS {args.udds}" if args.udds else "")
        else:
            hppc = hppc_fit.read_test(cell_reference.reference_path("hppc"))
            udds = hppc_fit.read_test(args.udds or cell_reference.reference_path("udds"))
            source = (f"reference cell: PyBaMM DFN, {cell_reference.PARAMETER_SET} LiFePO4 "
                      f"{cell_reference.CAPACITY_AH:g} Ah (raps_bms.cell_reference)")
        doc = compare(hppc, udds)
        if not args.hppc and not all(doc["checks"].values()):
            doc["why_not"] = REFERENCE_WHY_NOT
    except ValueError as err:
        print(f"raps cells: error: {err}", file=sys.stderr)
        return USAGE_ERROR
    except ImportError as err:
        print(f"raps cells: error: --regenerate needs PyBaMM ({err.name} is not installed: scripts/setup installs it)",
              file=sys.stderr)
        return USAGE_ERROR
    if args.json:
        print(json.dumps(dict(doc, source=source), sort_keys=True))
    else:
        print_table(doc, source)
    return 0


def cli(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="raps cells", description=__doc__.splitlines()[0])
    add_arguments(parser)
    return main(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli())
