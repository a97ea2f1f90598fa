"""`raps size`: seed 002 eq. 14-25 sizing from the vehicle configuration, or `--packs`: Table 3-1 ranked.

Exit status: 0 sized (warnings are printed, not failures), 2 a configuration that cannot be sized.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from raps_bringup import CommandError
from raps_bringup.run import overrides
from raps_core.parameters import COMMAND_LINE
from raps_core.share import vehicle_config
from raps_analysis import packs as pack_catalogue
from raps_analysis import sizing

def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", metavar="FILE", default=None,
                        help="vehicle parameter file (default: raps_bringup/config/apla100e.yaml)")
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line of stdout")
    parser.add_argument("--packs", action="store_true",
                        help="rank the battery packs of seed 000 Table 3-1 for a mission instead")
    parser.add_argument("--rank", choices=pack_catalogue.RANK_KEYS, default="mass",
                        help="with --packs: rank by (default: %(default)s)")
    parser.add_argument("--mission-energy-kwh", type=float, default=None, metavar="E",
                        help="with --packs: energy a working day takes from the pack "
                             "(default: the sizing's battery energy for the 2-h range)")
    parser.add_argument("--bus-voltage-v", type=float, default=None, metavar="V",
                        help="with --packs: bus voltage the series strings reach "
                             "(default: the configured pack's nominal voltage)")
    overrides.add_arguments(parser, initial_soc=False)
    parser.add_argument("--vehicle", choices=("apla100e", "service_truck_pto", "service_van"), default="apla100e",
                        help="apla100e: seed 002 eq. 14-25; a seed-000 service vehicle: its RAPS pack, every "
                             "Table 3-1 unit in 1.5-6 kWh of parallel rows on its service day, with fuel "
                             "saved, life and 5-year cost (default: %(default)s)")


def size_config(config: str, changes: dict | None = None) -> tuple[dict, sizing.Ratings]:
    """:func:`sizing.size_file` with ``changes`` (``--set``) validated with the whole configuration
    first; a configuration that cannot be sized is a CommandError."""
    try:
        if changes:
            from raps_bringup.run.run_config import load_config
            load_config(config, overrides=changes, override_label=COMMAND_LINE)
        return sizing.size_file(config, overrides=changes)
    except ValueError as err:
        raise CommandError(str(err)) from None


def print_sizing(result: dict) -> None:
    rows = [
        ("resistance to motion, max grade and speed", result["resistance_n"], "N"),
        ("adhesion limit F_max", result["adhesion_force_n"], "N"),
        ("P_d wheel power (eq. 14)", result["power_wheel_w"] / 1e3, "kW"),
        ("P_EM motor power (eq. 15)", result["power_motor_w"] / 1e3, "kW"),
        ("T_max (eq. 16)", result["torque_max_nm"], "Nm"),
        ("motor speed at max speed (eq. 17)", result["speed_motor_rpm"], "rpm"),
        ("P_Inv (eq. 18)", result["power_inverter_w"] / 1e3, "kW"),
        ("P_battery (eq. 19)", result["power_battery_w"] / 1e3, "kW"),
        ("battery energy for the range", result["energy_battery_wh"] / 1e3, "kWh"),
        ("battery capacity at the DOD", result["capacity_battery_wh"] / 1e3, "kWh"),
        ("acceleration torque (0-9 km/h in 9 s, max grade)", result["accel_torque_nm"], "Nm"),
        ("acceleration electrical power", result["accel_power_electrical_w"] / 1e3, "kW"),
        ("braking power down the max grade", result["downhill_braking_power_w"] / 1e3, "kW"),
    ]
    print("Sizing (seed 002 eq. 14-25)")
    for label, value, unit in rows:
        print(f"  {label:<50} {value:>10.2f} {unit}")
    print("\nBraking chopper (eq. 20-25, Table 5)")
    print(f"  {'case':<34} {'V':>6} {'E kJ':>7} {'t_br s':>7} {'P_pk kW':>8} {'P_nom kW':>8} "
          f"{'I_pk A':>8} {'I_avg A':>8} {'R ohm':>7}")
    for c in result["chopper"]:
        print(f"  {c['name']:<34} {c['bus_voltage_v']:>6.0f} {c['energy_j'] / 1e3:>7.0f} {c['braking_time_s']:>7.1f} "
              f"{c['peak_power_w'] / 1e3:>8.1f} {c['nominal_power_w'] / 1e3:>8.2f} {c['peak_current_a']:>8.2f} "
              f"{c['average_current_a']:>8.2f} {c['resistance_ohm']:>7.3f}")
    for title, items in (("Design-rule warnings", result["warnings"]),
                         ("Seed 002 figures its own equations do not give", result["notes"])):
        if items:
            print(f"\n{title}:")
            for item in items:
                print(f"  - {item}")


def print_packs(options: list[pack_catalogue.PackOption], energy_kwh: float, bus_v: float, by: str,
                table_notes: list[str]) -> None:
    print(f"Battery packs of seed 000 Table 3-1 for {energy_kwh:.2f} kWh a day at {bus_v:.1f} V, ranked by {by}")
    print(f"  {'pack':<28} {'s x p':>9} {'mass kg':>9} {'price $':>10} {'kWh':>8} {'depth':>6} "
          f"{'life yr':>8} {'5-yr':>5}")
    for o in options:
        life = o.verdict["life_years"]
        life_text = "DOD rule" if life == float("inf") else f"{life:.1f}"
        print(f"  {o.pack.name:<28} {f'{o.series}x{o.parallel}':>9} {o.mass_kg:>9.0f} {o.price_usd:>10.0f} "
              f"{o.energy_kwh:>8.1f} {o.daily_depth:>6.2f} {life_text:>8} {'ok' if o.verdict['ok'] else 'NO':>5}")
    print("  life: LiFePO4 rows " + pack_catalogue.LIFEPO4_CYCLE_LIFE.source + "; dry cells: seed 000 DOD rule only")
    for note in table_notes:
        print(f"  note: {note}")


def size_service(args: argparse.Namespace) -> int:
    """``raps size --vehicle service_*``: the Table 3-1 packs on the vehicle's service day."""
    from raps_service.service_config import load_config
    from raps_service.pack_study import study, table_lines
    try:
        cfg = load_config(args.config or args.vehicle,
                          overrides.of(args.set, initial_soc=overrides.SERVICE_INITIAL_SOC),
                          override_label=COMMAND_LINE)
        rows = study(cfg)
    except ValueError as err:
        raise CommandError(str(err)) from None
    if args.json:
        print(json.dumps({"vehicle": cfg.name, "packs": rows}, default=lambda x: None))
    else:
        print(f"{cfg.name}: the Table 3-1 packs on its service day (seed 000)")
        print("\n".join(table_lines(rows)))
    return 0


def main(args: argparse.Namespace) -> int:
    if args.vehicle != "apla100e":
        return size_service(args)
    try:
        changes = overrides.of(args.set)
    except ValueError as err:
        raise CommandError(str(err)) from None
    result, ratings = size_config(args.config or str(vehicle_config()), changes)
    if not args.packs:
        if args.json:
            print(json.dumps({k: v for k, v in result.items() if k != "discrepancies"}))
        else:
            print_sizing(result)
        return 0
    energy_kwh = result["energy_battery_wh"] / 1e3 if args.mission_energy_kwh is None else args.mission_energy_kwh
    bus_v = ratings.battery_nominal_voltage_v if args.bus_voltage_v is None else args.bus_voltage_v
    try:
        catalogue = pack_catalogue.load_packs()
        options = pack_catalogue.rank_packs(catalogue, energy_kwh, bus_v, args.rank)
    except ValueError as err:
        raise CommandError(str(err)) from None
    notes = pack_catalogue.table_discrepancies(catalogue)
    if args.json:
        print(json.dumps({"mission_energy_kwh": energy_kwh, "bus_voltage_v": bus_v, "rank": args.rank,
                          "packs": [pack_catalogue.option_to_dict(o) for o in options], "notes": notes},
                         default=lambda x: None))
    else:
        print_packs(options, energy_kwh, bus_v, args.rank, notes)
    return 0
