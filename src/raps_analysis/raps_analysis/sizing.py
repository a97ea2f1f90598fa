"""Sizing of motor, inverter, battery and braking chopper from the worst case (seed 002 eq. 14-25).

The vehicle and its drive are the plant's own parameter sets (``VehicleParams``, ``DriveParams``,
read from the vehicle configuration with their ranges) and the resistance and adhesion limit are
the plant's equations (``VehicleDynamics``, seed 002 eq. 2 and §4.1), so the sizing and the
simulation cannot disagree about the vehicle. The installed component ratings the design rules
check are read from the same configuration (:func:`read_config`); the worst case and the
chopper's braking inputs are a :class:`WorstCase` whose defaults are seed 002's. Each figure
follows its equation; where seed 002 prints a figure its own equation does not give,
:func:`seed_discrepancies` says which and why, and :func:`design_rule_warnings` says where an
installed component falls short of the sizing.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from raps_bms.battery_pack import BatteryParams
from raps_core.parameters import from_mapping, load_parameter_file, param, validate
from raps_plant.braking_chopper import ChopperParams
from raps_plant.traction_drive import DriveParams
from raps_plant.vehicle_dynamics import TrackParams, VehicleDynamics, VehicleParams

RPM_PER_RADPS = 60.0 / (2.0 * math.pi)


@dataclass(frozen=True)
class WorstCase:
    """Worst-case sizing inputs of seed 002 §4 (gradient, speed, acceleration, range, DOD, braking)."""

    max_gradient_permille: float = param(35.0, lo=0.0, hi=200.0,
                                         doc="steepest track gradient [‰]; seed 002 §3.1 (35, written %)")
    max_speed_mps: float = param(2.5, lo=0.0, lo_open=True, doc="max working speed [m/s]; seed 002 Table 1, 9 km/h")
    acceleration_target_mps2: float = param(2.5 / 9.0, lo=0.0, lo_open=True,
                                            doc="0 to 9 km/h in 9 s [m/s²]; seed 002 §4.1 (printed 0.27)")
    motor_efficiency: float = param(0.96, lo=0.0, hi=1.0, lo_open=True,
                                    doc="motor efficiency at 9 km/h on the max grade [-]; seed 002 §4.2, Fig. 8")
    inverter_efficiency: float = param(0.98, lo=0.0, hi=1.0, lo_open=True,
                                       doc="inverter efficiency at that point [-]; seed 002 §4.2")
    range_s: float = param(7200.0, lo=0.0, lo_open=True, doc="required range [s]; seed 002 §4.2, 2 h work cycle")
    dod: float = param(0.8, lo=0.0, hi=1.0, lo_open=True, doc="depth of discharge allowed [-]; seed 002 §4.2")
    braking_energy_j: float = param(1.38e6, lo=0.0, lo_open=True,
                                    doc="braking energy per cycle at -35 ‰ [J]; seed 002 Table 5 (simulation result)")
    braking_peak_power_w: float = param(60e3, lo=0.0, lo_open=True,
                                        doc="peak braking power when stopping [W]; seed 002 §4.3 and Table 5")
    # Seed 002 never states T_cycle; eq. 22 with Table 5's 14.4 kW rated power is the only place it
    # is fixed, so it is an input here and the rated power is a consistency check, not a result.
    cycle_time_s: float = param(1.38e6 / 14.4e3, lo=0.0, lo_open=True,
                                doc="work-cycle time of eq. 21-22 [s]; derived: 1380 kJ / 14.4 kW of Table 5")

    def __post_init__(self) -> None:
        validate(self, "sizing.")


@dataclass(frozen=True)
class Ratings:
    """Installed component ratings the design rules check (seed 002 Tables 3, 4, 6 and §4.1)."""

    motor_rated_power_w: float
    motor_max_torque_nm: float
    motor_max_speed_radps: float
    inverter_continuous_power_w: float
    inverter_peak_power_w: float
    inverter_max_voltage_v: float
    inverter_full_torque_max_voltage_v: float
    battery_nominal_voltage_v: float
    battery_capacity_ah: float
    battery_max_voltage_v: float
    battery_min_voltage_v: float
    battery_nominal_current_a: float
    battery_peak_current_a: float
    chopper_threshold_voltage_v: float
    chopper_peak_current_a: float
    chopper_nominal_current_a: float
    chopper_max_voltage_v: float
    chopper_resistance_ohm: float


# The one place that knows where the installed ratings live: field -> (config section, parameter).
RATING_KEYS: dict[str, tuple[str, str]] = {
    "motor_rated_power_w": ("drive", "motor_rated_power_w"),
    **{name: ("drive", name) for name in (
        "motor_max_torque_nm", "motor_max_speed_radps", "inverter_continuous_power_w", "inverter_peak_power_w",
        "inverter_max_voltage_v", "inverter_full_torque_max_voltage_v")},
    **{f"battery_{name}": ("battery", name) for name in (
        "nominal_voltage_v", "capacity_ah", "max_voltage_v", "min_voltage_v", "nominal_current_a",
        "peak_current_a")},
    **{f"chopper_{name}": ("chopper", name) for name in (
        "threshold_voltage_v", "peak_current_a", "nominal_current_a", "max_voltage_v", "resistance_ohm")},
}
# Configuration sections the sizing reads, each built with the plant's parameter class.
SECTIONS: dict[str, type] = {"vehicle": VehicleParams, "drive": DriveParams, "battery": BatteryParams,
                             "chopper": ChopperParams}


def read_config(config: Mapping[str, Any],
                source: str = "configuration") -> tuple[VehicleParams, DriveParams, Ratings]:
    """The vehicle, its drive and the installed :class:`Ratings` from a configuration; names what
    is missing."""
    sections: dict[str, Any] = {}
    for section, cls in SECTIONS.items():
        if section not in config:
            raise ValueError(f"{source}: sizing needs the '{section}' section, not found")
        sections[section] = from_mapping(cls, config[section], prefix=section + ".")

    def value(where: tuple[str, str]) -> Any:
        section, name = where
        if not hasattr(sections[section], name):
            raise ValueError(f"{source}: sizing needs parameter {section}.{name}, not found")
        return getattr(sections[section], name)

    ratings = Ratings(**{f: value(w) for f, w in RATING_KEYS.items()})
    return sections["vehicle"], sections["drive"], ratings


@dataclass(frozen=True)
class ChopperCase:
    """Braking chopper and resistor for one DC-bus voltage (seed 002 eq. 20-25, Table 5)."""

    name: str
    bus_voltage_v: float
    energy_j: float
    peak_power_w: float
    braking_time_s: float          # eq. 20: t_br = E_tot / P_peak
    braking_ratio: float           # eq. 21
    nominal_power_w: float         # eq. 22, right-hand form E_tot / T_cycle
    nominal_power_left_form_w: float  # eq. 22, left-hand form P_peak t_br / (2 T_cycle)
    average_current_a: float       # eq. 23
    peak_current_a: float          # eq. 24
    resistance_ohm: float          # eq. 25


def chopper_case(name: str, bus_voltage_v: float, case: WorstCase) -> ChopperCase:
    """One column of Table 5 from eq. 20-25."""
    braking_time_s = case.braking_energy_j / case.braking_peak_power_w
    peak_current_a = case.braking_peak_power_w / bus_voltage_v
    return ChopperCase(
        name=name,
        bus_voltage_v=bus_voltage_v,
        energy_j=case.braking_energy_j,
        peak_power_w=case.braking_peak_power_w,
        braking_time_s=braking_time_s,
        braking_ratio=braking_time_s / case.cycle_time_s,
        nominal_power_w=case.braking_energy_j / case.cycle_time_s,
        nominal_power_left_form_w=case.braking_peak_power_w * braking_time_s / (2.0 * case.cycle_time_s),
        average_current_a=case.braking_energy_j / (braking_time_s * bus_voltage_v),
        peak_current_a=peak_current_a,
        resistance_ohm=bus_voltage_v / peak_current_a,
    )


@dataclass(frozen=True)
class Sizing:
    """The sized figures (SI units); ``chopper`` holds the two Table 5 cases."""

    resistance_n: float              # R_tot at max grade and max speed, eq. 2
    adhesion_force_n: float          # F_max, adhesion limit
    power_wheel_w: float             # eq. 14
    power_motor_w: float             # eq. 15
    torque_max_nm: float             # eq. 16
    speed_motor_rpm: float           # eq. 17
    power_inverter_w: float          # eq. 18
    power_battery_w: float           # eq. 19
    energy_battery_wh: float         # P_battery x range
    capacity_battery_wh: float       # energy / DOD
    accel_force_n: float             # M a + R_tot at max grade, §4.1
    accel_torque_nm: float           # motor torque for the acceleration target, §4.1
    accel_power_electrical_w: float  # battery power for it at max speed, §4.1
    downhill_braking_power_w: float  # battery-side power braking at max speed down the max grade, §4.3
    chopper: tuple[ChopperCase, ...]


def size(vehicle: VehicleParams, drive: DriveParams, case: WorstCase,
         chopper_voltages_v: tuple[tuple[str, float], ...]) -> Sizing:
    """Seed 002 eq. 14-25 for ``vehicle`` and its ``drive`` in ``case``; one chopper case per
    (name, bus voltage).

    R_tot (eq. 2) and the adhesion limit are the plant's (:class:`VehicleDynamics`); the gearbox
    ratio τ, its efficiency η_t and the wheel radius r are the drive's.
    """
    plant = VehicleDynamics(vehicle, TrackParams())
    v = case.max_speed_mps
    r, tau, eta_t = drive.wheel_radius_m, drive.gear_ratio, drive.gearbox_efficiency
    drive_eta = case.motor_efficiency * case.inverter_efficiency
    r_tot = plant.resistance_n(v, case.max_gradient_permille).total_n
    # On the level, as seed 002 §4.1 states 38 808 N; on 35 ‰ it is cos θ smaller (0.06 %).
    f_max = plant.adhesion_limit_n(0.0)
    p_wheel = r_tot * v
    p_motor = p_wheel / eta_t
    p_battery = p_motor / drive_eta
    energy_wh = p_battery * case.range_s / 3600.0
    accel_force = vehicle.equivalent_mass_kg * case.acceleration_target_mps2 + r_tot
    downhill_n = -plant.resistance_n(v, -case.max_gradient_permille).total_n
    return Sizing(
        resistance_n=r_tot,
        adhesion_force_n=f_max,
        power_wheel_w=p_wheel,
        power_motor_w=p_motor,
        torque_max_nm=f_max * r / (eta_t * tau),
        speed_motor_rpm=v / r * tau * RPM_PER_RADPS,
        power_inverter_w=p_motor / case.motor_efficiency,
        power_battery_w=p_battery,
        energy_battery_wh=energy_wh,
        capacity_battery_wh=energy_wh / case.dod,
        accel_force_n=accel_force,
        accel_torque_nm=accel_force * r / (eta_t * tau),
        accel_power_electrical_w=accel_force * v / (eta_t * drive_eta),
        downhill_braking_power_w=downhill_n * v * eta_t * drive_eta,
        chopper=tuple(chopper_case(name, volts, case) for name, volts in chopper_voltages_v),
    )


def chopper_voltages(ratings: Ratings) -> tuple[tuple[str, float], ...]:
    """Table 5's two bus voltages: the chopper threshold (pack full) and the pack minimum (pack empty)."""
    return (("case 1: chopper threshold", ratings.chopper_threshold_voltage_v),
            ("case 2: pack at minimum voltage", ratings.battery_min_voltage_v))


def design_rule_warnings(s: Sizing, r: Ratings, case: WorstCase) -> list[str]:
    """Each installed component against what the sizing requires; one line per shortfall."""
    checks: list[tuple[str, float, float, str]] = [
        ("motor rated power", r.motor_rated_power_w, s.power_motor_w, "W"),
        ("motor max speed", r.motor_max_speed_radps * RPM_PER_RADPS, s.speed_motor_rpm, "rpm"),
        ("motor max torque (adhesion limit, eq. 16)", r.motor_max_torque_nm, s.torque_max_nm, "Nm"),
        ("motor max torque (acceleration target)", r.motor_max_torque_nm, s.accel_torque_nm, "Nm"),
        ("inverter continuous power", r.inverter_continuous_power_w, s.power_battery_w, "W"),
        ("inverter peak power (acceleration)", r.inverter_peak_power_w, s.accel_power_electrical_w, "W"),
        ("inverter max DC voltage vs pack max voltage", r.inverter_max_voltage_v, r.battery_max_voltage_v, "V"),
        ("inverter full-torque voltage vs pack max voltage", r.inverter_full_torque_max_voltage_v,
         r.battery_max_voltage_v, "V"),
        ("battery energy (nominal V x Ah)", r.battery_nominal_voltage_v * r.battery_capacity_ah,
         s.capacity_battery_wh, "Wh"),
        ("battery nominal current at min voltage", r.battery_nominal_current_a,
         s.power_battery_w / r.battery_min_voltage_v, "A"),
        ("battery peak current at min voltage (acceleration)", r.battery_peak_current_a,
         s.accel_power_electrical_w / r.battery_min_voltage_v, "A"),
        ("chopper max voltage vs pack max voltage", r.chopper_max_voltage_v, r.battery_max_voltage_v, "V"),
    ]
    for c in s.chopper:
        checks += [
            (f"chopper peak current, {c.name} ({c.bus_voltage_v:g} V)", r.chopper_peak_current_a,
             c.peak_current_a, "A"),
            (f"chopper nominal current, {c.name} (eq. 22 power / V)", r.chopper_nominal_current_a,
             c.nominal_power_w / c.bus_voltage_v, "A"),
            (f"installed resistor's power V²/R, {c.name}", c.bus_voltage_v ** 2 / r.chopper_resistance_ohm,
             c.peak_power_w, "W"),
        ]
    return [f"{what}: installed {have:.4g} {unit} < required {need:.4g} {unit}"
                          for what, have, need, unit in checks if have < need * (1.0 - 1e-9)]


# Seed 002's printed sizing figures, kept only to compare with what the equations give; the text
# keeps the printed digits, whose last place sets the tolerance (one unit: Table 5 truncates,
# 82.417 A for 82.4176 A, where the text rounds).
PRINTED: tuple[tuple[str, str, float, str], ...] = (
    ("resistance_n", "8197", 1.0, "R_tot at 35 ‰, 9 km/h (§4.1)"),
    ("adhesion_force_n", "38808", 1.0, "adhesion limit F_max (§4.1)"),
    ("power_wheel_w", "20.49", 1e3, "P_d, eq. 14"),
    ("power_motor_w", "21.57", 1e3, "P_EM, eq. 15"),
    ("torque_max_nm", "473", 1.0, "T_max, eq. 16"),
    ("speed_motor_rpm", "2094", 1.0, "ω_EM, eq. 17"),
    ("power_inverter_w", "22.47", 1e3, "P_Inv, eq. 18"),
    ("power_battery_w", "23", 1e3, "P_battery, eq. 19"),
    ("energy_battery_wh", "46", 1e3, "battery energy for 2 h (§4.2)"),
    ("capacity_battery_wh", "57.5", 1e3, "battery capacity at 80 % DOD (§4.2)"),
    ("accel_torque_nm", "179", 1.0, "peak torque for 0-9 km/h in 9 s at max grade (§4.1)"),
    ("accel_power_electrical_w", "40", 1e3, "electrical power for that acceleration (§4.1)"),
    ("downhill_braking_power_w", "22", 1e3, "continuous braking power at -35 ‰, 9 km/h (§4.3)"),
)
PRINTED_TABLE_5: tuple[tuple[str, tuple[str, str], float, str], ...] = (
    ("nominal_power_w", ("14.4", "14.4"), 1e3, "Table 5 rated power"),
    ("peak_current_a", ("82.417", "104.9"), 1.0, "Table 5 peak current, eq. 24"),
    ("average_current_a", ("35.766", "45.52"), 1.0, "Table 5 average current, eq. 23"),
    ("resistance_ohm", ("5.5", "8.83"), 1.0, "Table 5 braking resistor, eq. 25"),
)

WHY: dict[str, str] = {
    "resistance_n": "the configuration's rolling-resistance and drag figures are rounded derivations; "
                    "8197 N is met only with the unrounded derived values",
    "torque_max_nm": "473 Nm is the purchased motor's maximum torque (Fig. 8); eq. 16 with the wheel radius "
                     "that eq. 17 fixes (2094 rpm at 9 km/h) gives less; 473 Nm would need r = 0.475 m, "
                     "which would give 2062 rpm in eq. 17",
    "energy_battery_wh": "46 kWh is P_battery rounded to 23 kW times 2 h",
    "capacity_battery_wh": "57.5 kWh is 46 kWh / 0.8 with P_battery rounded to 23 kW; the unrounded eq. 19 "
                           "power gives less",
    "accel_torque_nm": "M·a + R_tot at 0.278 m/s² gives less torque; 179 Nm needs a rotating-mass factor "
                       "of about 1.1 or a = 0.31 m/s², which the seed does not state; the 40 kW electrical "
                       "figure next to it does follow from M·a + R_tot",
    "downhill_braking_power_w": "the battery-side power down -35 ‰ at 9 km/h with the same resistance and "
                                "efficiencies is lower; 22 kW is a simulation result of the seed that its "
                                "stated figures do not reproduce",
    "average_current_a": "eq. 23 with t_br from eq. 20 (E_tot / P_peak = 23 s) gives I_average = I_peak; "
                         "the printed values imply t_br = E_tot / (I_average V) = 53 s in both cases",
    "resistance_ohm": "eq. 25 gives V / I_peak = 8.83 Ω at 728 V and 5.45 Ω at 572 V: the printed table "
                      "swaps the two resistances (the text's 'about 105 A, thus 8.83 Ω' mixes the cases: "
                      "8.83 Ω carries 82 A at 728 V and only 65 A at 572 V)",
    "nominal_power_w": "eq. 22 right-hand form E_tot / T_cycle; T_cycle is derived from this figure",
    "eq22": "eq. 22's two forms disagree by a factor 2 once t_br is taken from eq. 20: "
            "P_peak t_br / (2 T_cycle) equals E_tot / (2 T_cycle), not E_tot / T_cycle (they agree only for a "
            "triangular braking-power pulse, E_tot = P_peak t_br / 2); Table 5's 14.4 kW uses E_tot / T_cycle",
}


def _tolerance(printed: str, scale: float) -> float:
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return 10.0 ** (-decimals) * scale


def seed_discrepancies(s: Sizing) -> list[dict[str, Any]]:
    """Printed seed 002 figures the equations do not give (beyond the printed rounding), with the reason."""
    rows: list[dict[str, Any]] = []

    def compare(key: str, printed: str, scale: float, where: str, computed: float) -> None:
        value = float(printed) * scale
        if abs(computed - value) > _tolerance(printed, scale) + 1e-9 * abs(value):
            rows.append({"figure": where, "key": key, "printed": value, "computed": computed,
                         "why": WHY.get(key, "not reproduced by the equation with this configuration")})

    for key, printed, scale, where in PRINTED:
        compare(key, printed, scale, where, getattr(s, key))
    for key, printed_cases, scale, where in PRINTED_TABLE_5:
        for c, printed in zip(s.chopper, printed_cases):
            compare(key, printed, scale, f"{where}, {c.name} ({c.bus_voltage_v:g} V)", getattr(c, key))
    for c in s.chopper[:1]:
        if not math.isclose(c.nominal_power_left_form_w, c.nominal_power_w, rel_tol=1e-6):
            rows.append({"figure": "eq. 22 (both forms)", "key": "eq22", "printed": c.nominal_power_w,
                         "computed": c.nominal_power_left_form_w, "why": WHY["eq22"]})
    return rows


def size_file(path: str | Path, case: WorstCase | None = None,
              overrides: Mapping[str, Mapping[str, Any]] | None = None) -> tuple[dict[str, Any], Ratings]:
    """Sizing, design-rule warnings and seed discrepancies for a vehicle configuration file, and its
    component ratings; ``overrides`` ({section: {field: value}}) replace single values of the file."""
    config = dict(load_parameter_file(path))
    for section, values in (overrides or {}).items():
        merged = dict(config.get(section) or {})
        merged.update(values)
        config[section] = merged
    case = WorstCase() if case is None else case
    vehicle, drive, ratings = read_config(config, str(path))
    sizing = size(vehicle, drive, case, chopper_voltages(ratings))
    return to_dict(sizing, design_rule_warnings(sizing, ratings, case), seed_discrepancies(sizing)), ratings


def size_from_file(path: str | Path, case: WorstCase | None = None) -> dict[str, Any]:
    """Sizing, design-rule warnings and seed discrepancies for a vehicle configuration file."""
    return size_file(path, case)[0]


def to_dict(s: Sizing, warnings: list[str], notes: list[dict[str, Any]]) -> dict[str, Any]:
    """The ``raps size --json`` object."""
    out = {f.name: getattr(s, f.name) for f in dataclasses.fields(s) if f.name != "chopper"}
    out["chopper"] = [dataclasses.asdict(c) for c in s.chopper]
    out["warnings"] = list(warnings)
    out["notes"] = [f"{n['figure']}: seed prints {n['printed']:.6g}, its equation gives {n['computed']:.6g} "
                    f"({n['why']})" for n in notes]
    out["discrepancies"] = notes
    return out
