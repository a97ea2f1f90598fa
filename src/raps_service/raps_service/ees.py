"""The RAPS electrical energy storage: a ~12 V pack of a Table 3-1 unit with N parallel rows (seed 000).

Seed 000: the first four rows of Table 3-1 are prepackaged 12 V batteries, the others four cells in
series; Table 3-1 lists each of them as one ~12 V unit, so a pack is N units in parallel and "the
number of parallel rows of battery cells" is the design variable. The pack runs the Rint model of seed
000 eq. 3-37 .. 3-41 (raps_bms.battery_pack, model "rint", its OCV table from the unit's rest-voltage
points) inside raps_bms.bms.Bms, which estimates the SOC and sets the charge and discharge limits; the
BMS's SOC floor is the acceptable DOD of Table 3-1.

The acceptable DOD has two sources in seed 000 that disagree for lithium: Table 3-1 prints "DOD < 80%",
the text before it "less than 30% and 70 %" for dry-cell and lithium packs. ``ees.dod_limit_source``
chooses: ``table`` (default: the table is the per-unit figure the design method reads) or ``text``
(lithium 0.70, dry cells 0.30 as in the table).

Scaling N units in parallel: capacity and currents × N, internal resistance / N, voltages unchanged;
mass M_EES (seed 000 eq. 3-7) = N × unit mass + the other RAPS parts; price N × $/unit.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from raps_analysis.packs import Pack, load_packs
from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import BmsParams
from raps_core.parameters import from_mapping, param, validate
from raps_core.share import share_file
from raps_core.yaml_reader import read_yaml

DOD_SOURCES = ("table", "text")
# Seed 000, before Table 3-1: "for dry-cell and lithium-based battery packs to last at least 5 years, the
# value of the DOD should be less than 30% and 70 %, respectively".
TEXT_DOD = {"dry_cell": 0.30, "lithium": 0.70}

UNIT_FIELDS = ("full_voltage_v", "exp_voltage_v", "exp_capacity_fraction", "fit_voltage_v",
               "fit_capacity_fraction", "min_voltage_v", "max_voltage_v", "charge_voltage_limit_v",
               "internal_resistance_ohm", "nominal_current_a", "peak_current_a")


@dataclass(frozen=True)
class EesParams:
    """Which Table 3-1 unit, how many in parallel, and the mass of the other RAPS parts."""

    # A Table 3-1 name: checked against the table when the pack is built (a string carries no range).
    pack: str = "EV12_Li GBS_100Ah"
    parallel_rows: int = param(3, lo=1, hi=500, doc="N, units in parallel [-]")
    electrical_parts_mass_kg: float = param(25.0, lo=0.0, hi=2000.0,
                                            doc="generator, power electronics, wiring, rack [kg]")
    initial_soc: float = param(0.95, lo=0.0, hi=1.0, doc="SOC at the start of the day (overnight charge) [-]")
    dod_limit_source: str = param("table", choices=DOD_SOURCES,
                                  doc="acceptable DOD from seed 000's Table 3-1 or from its text")

    def __post_init__(self) -> None:
        validate(self, "ees.")
        if isinstance(self.parallel_rows, bool) or not isinstance(self.parallel_rows, int):
            raise ValueError(f"ees.parallel_rows = {self.parallel_rows!r} must be an integer in [1, 500]")


@dataclass(frozen=True)
class UnitElectrical:
    """Electrical figures of one Table 3-1 unit (data/table_3_1_electrical.yaml)."""

    full_voltage_v: float
    exp_voltage_v: float
    exp_capacity_fraction: float
    fit_voltage_v: float
    fit_capacity_fraction: float
    min_voltage_v: float
    max_voltage_v: float
    charge_voltage_limit_v: float
    internal_resistance_ohm: float
    nominal_current_a: float
    peak_current_a: float


def electrical_table_path() -> Path:
    """The installed unit figures (share/raps_service/data/table_3_1_electrical.yaml)."""
    return share_file("raps_service", "data", "table_3_1_electrical.yaml")


def load_units(path: str | Path | None = None) -> dict[str, UnitElectrical]:
    """Read the unit figures; a missing or unknown field is an error naming the unit."""
    path = electrical_table_path() if path is None else Path(path)
    document = read_yaml(path, "unit table")
    units = document.get("units") if isinstance(document, dict) else None
    if not isinstance(units, dict):
        raise ValueError(f"cannot read the unit table {path}: no 'units:' mapping")
    table = {}
    for name, values in units.items():
        missing = sorted(set(UNIT_FIELDS) - set(values))
        unknown = sorted(set(values) - set(UNIT_FIELDS))
        if missing or unknown:
            raise ValueError(f"{path}, unit {name!r}: missing {missing}, unknown {unknown}")
        table[name] = UnitElectrical(**{k: float(values[k]) for k in UNIT_FIELDS})
    return table


@dataclass(frozen=True)
class PackBuild:
    """A pack of N units: its Table 3-1 row, the raps_bms parameters and its mass and price."""

    unit: Pack
    parallel_rows: int
    battery: BatteryParams
    bms: BmsParams
    mass_kg: float            # M_EES of eq. 3-7: units plus the other RAPS parts
    price_usd: float          # units × $/unit of Table 3-1

    @property
    def energy_kwh(self) -> float:
        """Printed capacity of Table 3-1 × N."""
        return self.unit.capacity_kwh * self.parallel_rows

    @property
    def soc_floor(self) -> float:
        """Lowest SOC the pack may reach: 1 − the acceptable DOD of Table 3-1."""
        return 1.0 - self.unit.dod_max


_TABLES: list[tuple[list[Pack], dict[str, UnitElectrical]]] = []


def _installed_tables() -> tuple[list[Pack], dict[str, UnitElectrical]]:
    """Table 3-1 and the unit figures as installed, read once per process (~5 ms of CSV, YAML and ament
    index look-ups a read; a study builds a pack per variant). Shared: read-only."""
    if not _TABLES:
        _TABLES.append((load_packs(), load_units()))
    return _TABLES[0]


def build_pack(ees: EesParams, bms_template: BmsParams, *, packs: list[Pack] | None = None,
               units: Mapping[str, UnitElectrical] | None = None) -> PackBuild:
    """raps_bms parameters of ``ees.parallel_rows`` units of ``ees.pack`` in parallel.

    ``bms_template`` gives the sensor and filter figures; its SOC window and charge-voltage ceiling are
    replaced by the unit's (DOD of Table 3-1, unit table).
    """
    if packs is None or units is None:
        default_packs, default_units = _installed_tables()
        packs = default_packs if packs is None else packs
        units = default_units if units is None else units
    by_name = {p.name: p for p in packs}
    if ees.pack not in by_name:
        raise ValueError(f"ees.pack = {ees.pack!r} is not a Table 3-1 unit: one of {sorted(by_name)}")
    if ees.pack not in units:
        raise ValueError(f"ees.pack = {ees.pack!r} has no electrical figures in the unit table")
    unit, e = by_name[ees.pack], units[ees.pack]
    if ees.dod_limit_source == "text":
        unit = dataclasses.replace(unit, dod_max=TEXT_DOD[unit.chemistry])
    n = ees.parallel_rows
    capacity = unit.capacity_ah * n
    battery = BatteryParams(
        model="rint", capacity_ah=capacity, nominal_voltage_v=e.fit_voltage_v, max_voltage_v=e.max_voltage_v,
        min_voltage_v=e.min_voltage_v, nominal_current_a=e.nominal_current_a * n,
        peak_current_a=e.peak_current_a * n, peak_duration_s=60.0, full_voltage_v=e.full_voltage_v,
        exp_voltage_v=e.exp_voltage_v, exp_capacity_ah=e.exp_capacity_fraction * capacity,
        nominal_capacity_ah=e.fit_capacity_fraction * capacity, exp_alpha=3.0, reference_current_a=0.0,
        internal_resistance_ohm=e.internal_resistance_ohm / n, filter_time_constant_s=30.0,
        initial_soc=ees.initial_soc)
    bms = dataclasses.replace(bms_template, soc_min=1.0 - unit.dod_max, soc_max=1.0,
                              charge_voltage_limit_v=e.charge_voltage_limit_v)
    return PackBuild(unit=unit, parallel_rows=n, battery=battery, bms=bms,
                     mass_kg=n * unit.mass_kg + ees.electrical_parts_mass_kg, price_usd=n * unit.price_usd)


def bms_template(mapping: Mapping[str, Any]) -> BmsParams:
    """BmsParams from the configuration's ``bms`` section (sensors, EKF); the SOC window comes from the pack."""
    fixed = {"soc_min": 0.0, "soc_max": 1.0, "charge_voltage_limit_v": 1e9}
    overlap = sorted(set(fixed) & set(mapping))
    if overlap:
        raise ValueError(f"bms.{', bms.'.join(overlap)}: set by the pack (Table 3-1 DOD, unit table), not here")
    return from_mapping(BmsParams, {**fixed, **mapping}, prefix="bms.")
