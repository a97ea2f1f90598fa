"""APLA100-E traction pack: Li-ion model of seed 002 eq. 6-13 and Rint model of seed 000 eq. 3-37..3-41.

Sign convention (the one of ``signals.PackState``): current + = discharge, terminal power + = delivered
to the DC bus. Seed 000 counts charging positive; :func:`rint_current_roots` keeps the seed's sign so its
equations can be checked as printed, everything else uses discharge-positive.

Li-ion ("shepherd") model, as in MATLAB's Li-ion battery block (Tremblay & Dessaint 2009), with
it = discharged capacity [Ah] and i* the low-pass filtered current [A]:

- discharge (i* >= 0, eq. 9): E = E0 - K Q/(Q - it) i* - K Q/(Q - it) it + A exp(-B it)
- charge (i* < 0, eq. 10):    E = E0 - K Q/(it + 0.1 Q) i* - K Q/(Q - it) it + A exp(-B it)
- terminal voltage V = E - R i (Fig. 7: controlled source E in series with R); SOC = 1 - it/Q (eq. 11).

Seed 002 prints the charge denominator of eq. 10 as (0.1 Q - it); that vanishes at it = 0.1 Q (SOC 0.9)
and changes sign below, so the charge polarisation would turn into a negative resistance over most of
the SOC range. The model follows Tremblay 2009 / MATLAB, (it + 0.1 Q), which is positive everywhere.

Energy bookkeeping: the stored energy change of a step is what leaves through the controlled source,
E I dt (E includes the filtered-current polarisation term, as in Fig. 7); the loss is the series
resistor's R I^2 dt; the terminal energy V I dt = E I dt - R I^2 dt holds to rounding by construction.

Parameter fit (standard Tremblay procedure, from datasheet-like points at a reference current i_ref):
A = V_full - V_exp (eq. 12), B = alpha / Q_exp (eq. 13, alpha = 3), and K, E0 from the two conditions
V(it = 0) = V_full, V(it = Q_nom) = V_nom at steady current i_ref (i* = i_ref) of eq. 9 itself:

    K  = (V_full - V_nom + A (exp(-B Q_nom) - 1)) (Q - Q_nom) / (Q_nom (Q + i_ref * 1 h))
    E0 = V_full + K i_ref + R i_ref - A

Tremblay's closed form K = (V_full - V_nom + A(exp(-B Q_nom) - 1))(Q - Q_nom)/Q_nom is exact for the
2007 model (polarisation *voltage* K Q/(Q - it), K in volts); eq. 9 writes K Q/(Q - it) (i* + it) with K
in ohm = V/Ah, and its exact K is that value divided by (Q + i_ref * 1 h) (= 4.46 V / 126 Ah here):
used in eq. 9 unchanged, the closed form would be ~126 times too large. Seed 002's eq. 8,
K = beta V_full - V_nom + A(exp(-B Q_nom) - 1)(Q_full - Q_nom)/Q_nom, closes the parenthesis after the
exponential term only and adds an undefined beta; with beta = 1 and the parenthesis around the whole
numerator it is Tremblay's form. We follow the exact solution of eq. 9 (the equation the model runs).

Datasheet and real pack. The fields above are the datasheet values (what the BMS is programmed with).
The real pack the plant simulates may deviate from them (:func:`true_pack_params`): its capacities
are (1 + ``capacity_deviation``) times the datasheet's, its series resistance (1 +
``resistance_deviation``) times, and its open-circuit voltage is ``ocv_offset_v`` higher at every SOC.
The fit points are shifted so that exactly these three things change: every fit voltage by
``ocv_offset_v`` minus the extra drop R·deviation·i_ref, which leaves A, and E0 but for the offset,
as they were (K follows the capacity through its (Q + i_ref) term, by 0.03 % per % here).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from raps_bms.table_lookup import table_value
from raps_core.parameters import param, validate

SECONDS_PER_HOUR = 3600.0
MODELS = ("shepherd", "rint")
# The Rint table's first SOC: eq. 9 diverges at SOC 0, so the table starts here (and holds below).
OCV_TABLE_FLOOR_SOC = 0.005


@dataclass(frozen=True)
class BatteryParams:
    """APLA100-E LiFePO4 pack (seed 002 Table 4) and its Li-ion model fit (seed 002 eq. 6-13)."""

    model: str = param("shepherd", choices=MODELS, doc="pack model: Li-ion eq. 6-13 or Rint eq. 3-37..3-41")
    capacity_ah: float = param(105.0, lo=0.0, lo_open=True, doc="maximum capacity Q [Ah], seed 002 Table 4")
    nominal_voltage_v: float = param(665.6, lo=0.0, lo_open=True, doc="nominal voltage [V], seed 002 Table 4")
    max_voltage_v: float = param(760.0, lo=0.0, lo_open=True, doc="maximum voltage [V], seed 002 Table 4")
    min_voltage_v: float = param(572.0, lo=0.0, lo_open=True, doc="minimum voltage [V], seed 002 Table 4")
    nominal_current_a: float = param(125.0, lo=0.0, lo_open=True, doc="continuous current [A], Table 4")
    peak_current_a: float = param(200.0, lo=0.0, lo_open=True, doc="peak current [A], seed 002 Table 4")
    peak_duration_s: float = param(60.0, lo=0.0, lo_open=True, doc="peak current duration [s], Table 4")
    full_voltage_v: float = param(696.0, lo=0.0, lo_open=True, doc="V_full at i_ref and SOC 1 [V]")
    exp_voltage_v: float = param(690.0, lo=0.0, lo_open=True, doc="V_exp, end of exponential zone [V]")
    exp_capacity_ah: float = param(3.0, lo=0.0, lo_open=True, doc="Q_exp, end of exponential zone [Ah]")
    nominal_capacity_ah: float = param(86.1, lo=0.0, lo_open=True, doc="Q_nom, where V = V_nom [Ah]")
    exp_alpha: float = param(3.0, lo=0.0, lo_open=True, doc="alpha of eq. 13 (B = alpha/Q_exp) [-]")
    reference_current_a: float = param(21.0, lo=0.0, doc="i_ref, current of the fit points [A]")
    internal_resistance_ohm: float = param(0.1585, lo=0.0, lo_open=True, doc="series resistance R [ohm]")
    filter_time_constant_s: float = param(30.0, lo=0.0, lo_open=True, doc="i* low-pass time constant [s]")
    initial_soc: float = param(0.95, lo=0.0, hi=1.0, doc="SOC at start [-], seed 000 overnight charge")
    capacity_deviation: float = param(0.0, lo=-0.5, hi=0.5,
                                      doc="real capacity / datasheet capacity - 1 [-] (the BMS does not know it)")
    resistance_deviation: float = param(0.0, lo=-0.5, hi=2.0,
                                        doc="real / datasheet series resistance - 1 [-] (the BMS does not know it)")
    ocv_offset_v: float = param(0.0, lo=-20.0, hi=20.0,
                                doc="real minus datasheet open-circuit voltage [V] (the BMS does not know it)")

    e0_v: float = field(init=False)
    k_ohm: float = field(init=False)
    a_v: float = field(init=False)
    b_per_ah: float = field(init=False)

    def __post_init__(self) -> None:
        validate(self, prefix="battery.")
        _require_order("battery.", ("min_voltage_v", "nominal_voltage_v", "max_voltage_v"), self)
        _require_order("battery.", ("exp_capacity_ah", "nominal_capacity_ah", "capacity_ah"), self)
        _require_order("battery.", ("nominal_voltage_v", "exp_voltage_v", "full_voltage_v"), self)
        _require_order("battery.", ("nominal_current_a", "peak_current_a"), self, strict=False)
        q, q_nom = self.capacity_ah, self.nominal_capacity_ah
        a_v = self.full_voltage_v - self.exp_voltage_v
        b_per_ah = self.exp_alpha / self.exp_capacity_ah
        i_ref = self.reference_current_a
        k_ohm = ((self.full_voltage_v - self.nominal_voltage_v + a_v * (math.exp(-b_per_ah * q_nom) - 1.0))
                 * (q - q_nom) / (q_nom * (q + i_ref)))
        if k_ohm <= 0.0:
            raise ValueError(
                f"battery fit points give K = {k_ohm:g} ohm, which must be > 0: full_voltage_v="
                f"{self.full_voltage_v}, exp_voltage_v={self.exp_voltage_v}, nominal_voltage_v="
                f"{self.nominal_voltage_v} leave no voltage for the polarisation term")
        object.__setattr__(self, "a_v", a_v)
        object.__setattr__(self, "b_per_ah", b_per_ah)
        object.__setattr__(self, "k_ohm", k_ohm)
        object.__setattr__(self, "e0_v",
                           self.full_voltage_v + k_ohm * i_ref + self.internal_resistance_ohm * i_ref - a_v)
        _check_initial_soc(self)

    @property
    def capacity_c(self) -> float:
        """Q in coulomb [A s]."""
        return self.capacity_ah * SECONDS_PER_HOUR


def true_pack_params(datasheet: BatteryParams) -> BatteryParams:
    """The real pack: the datasheet pack with its deviations applied (see the module docstring)."""
    p = datasheet
    if p.capacity_deviation == 0.0 and p.resistance_deviation == 0.0 and p.ocv_offset_v == 0.0:
        return p
    q = 1.0 + p.capacity_deviation
    shift = p.ocv_offset_v - p.internal_resistance_ohm * p.resistance_deviation * p.reference_current_a
    return dataclasses.replace(
        p, capacity_ah=p.capacity_ah * q, exp_capacity_ah=p.exp_capacity_ah * q,
        nominal_capacity_ah=p.nominal_capacity_ah * q,
        internal_resistance_ohm=p.internal_resistance_ohm * (1.0 + p.resistance_deviation),
        full_voltage_v=p.full_voltage_v + shift, exp_voltage_v=p.exp_voltage_v + shift,
        nominal_voltage_v=p.nominal_voltage_v + shift,
        capacity_deviation=0.0, resistance_deviation=0.0, ocv_offset_v=0.0)


def lowest_start_soc(p: BatteryParams) -> float:
    """The lowest SOC the pack may start from (:func:`_start_v` at least :func:`_start_floor_v`; inf if
    none): towards SOC 0 eq. 9's K Q/(Q - it) diverges (the voltage is negative at SOC 0.5 % here)."""
    lo, hi = 0.0, 1.0
    if not _start_v(p, hi) >= _start_floor_v(p):
        return math.inf
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _start_v(p, mid) >= _start_floor_v(p) else (mid, hi)
    return hi


def _start_v(p: BatteryParams, soc: float) -> float:
    """The rested voltage the model starts from at ``soc``: eq. 9 at i* = 0, for Rint as its table has it
    (from OCV_TABLE_FLOOR_SOC up); -inf where Q - it rounds to 0 (SOC 0, or 1e-300)."""
    return _rested_v(p, max(soc, OCV_TABLE_FLOOR_SOC) if p.model == "rint" else soc)


def _start_floor_v(p: BatteryParams) -> float:
    """min_voltage_v (below it the pack is over-discharged, and the Li-ion curve soon diverges), but no
    floor for a Rint table positive at its first SOC: that one computes at any SOC (the service
    vehicles' packs start at SOC 0)."""
    if p.model == "rint" and _rested_v(p, OCV_TABLE_FLOOR_SOC) > 0.0:
        return -math.inf
    return p.min_voltage_v


def _rested_v(p: BatteryParams, soc: float) -> float:
    it = p.capacity_ah * (1.0 - soc)
    return zero_current_voltage_v(p, it) if p.capacity_ah - it > 0.0 else -math.inf


def _check_initial_soc(p: BatteryParams) -> None:
    """A start the models can simulate (:func:`lowest_start_soc`); ValueError with the range otherwise."""
    rested = _start_v(p, p.initial_soc)
    if rested >= _start_floor_v(p) and math.isfinite(rested):
        return
    lowest = lowest_start_soc(p)
    where = f"the range [{lowest:.6g}, 1] the pack can start from" if lowest <= 1.0 else "every SOC"
    voltage = f"is {rested:.4g} V there" if math.isfinite(rested) else "diverges there (Q - it = 0)"
    hint = (f" (capacity_ah = {p.capacity_ah:g} against nominal_capacity_ah = {p.nominal_capacity_ah:g} bends "
            "the fit)" if lowest > 0.5 else "")
    raise ValueError(f"battery.initial_soc = {p.initial_soc!r} is outside {where}: its rested voltage "
                     f"(seed 002 eq. 9 at i* = 0) {voltage}, below min_voltage_v = {p.min_voltage_v:g} V{hint}")


def _require_order(prefix: str, names: tuple[str, ...], obj: object, strict: bool = True) -> None:
    values = [getattr(obj, n) for n in names]
    for (n1, v1), (n2, v2) in zip(zip(names, values), zip(names[1:], values[1:])):
        if v1 > v2 or (strict and v1 == v2):
            relation = "<" if strict else "<="
            raise ValueError(f"{prefix}{n1} = {v1!r} must be {relation} {prefix}{n2} = {v2!r}")


@dataclass
class PackModelState:
    """Charge state of the pack: discharged capacity it [Ah] (eq. 11) and filtered current i* [A]."""

    discharged_ah: float
    filtered_current_a: float = 0.0

    # Written out (not generated) so that mypyc compiles it: see signals.py.
    def __init__(self, discharged_ah: float, filtered_current_a: float = 0.0) -> None:
        self.discharged_ah = discharged_ah
        self.filtered_current_a = filtered_current_a


@dataclass(frozen=True)
class StepSolution:
    """One step at constant current: what the terminal and the source see."""

    current_a: float
    terminal_voltage_v: float
    source_voltage_v: float
    power_w: float
    unserved_power_w: float


def eq6_terminal_voltage_v(p: BatteryParams, discharged_ah: float, current_a: float) -> float:
    """Seed 002 eq. 6: V = E0 - K Q/(Q - it) i - R i (Shepherd form without the exponential zone)."""
    return eq7_open_circuit_voltage_v(p, discharged_ah, current_a) - p.internal_resistance_ohm * current_a


def eq7_open_circuit_voltage_v(p: BatteryParams, discharged_ah: float, current_a: float) -> float:
    """Seed 002 eq. 7: V_OC = E0 - K Q/(Q - it) i."""
    q = p.capacity_ah
    return p.e0_v - p.k_ohm * q / (q - discharged_ah) * current_a


def polarisation_coefficient_ohm(p: BatteryParams, discharged_ah: float, filtered_current_a: float) -> float:
    """K Q/(Q - it) on discharge (eq. 9), K Q/(it + 0.1 Q) on charge (eq. 10 as in Tremblay 2009)."""
    q = p.capacity_ah
    if filtered_current_a >= 0.0:
        return p.k_ohm * q / (q - discharged_ah)
    return p.k_ohm * q / (discharged_ah + 0.1 * q)


def zero_current_voltage_v(p: BatteryParams, discharged_ah: float) -> float:
    """Eq. 9 at i* = 0: E0 - K Q/(Q - it) it + A exp(-B it), the rested open-circuit voltage."""
    q = p.capacity_ah
    return (p.e0_v - p.k_ohm * q / (q - discharged_ah) * discharged_ah
            + p.a_v * math.exp(-p.b_per_ah * discharged_ah))


def source_voltage_v(p: BatteryParams, discharged_ah: float, filtered_current_a: float) -> float:
    """Controlled source of Fig. 7: eq. 9 (i* >= 0) or eq. 10 (i* < 0)."""
    return (zero_current_voltage_v(p, discharged_ah)
            - polarisation_coefficient_ohm(p, discharged_ah, filtered_current_a) * filtered_current_a)


def rint_current_roots(v_oc_v: float, r_in_ohm: float, p_desired_w: float) -> tuple[float, float]:
    """Seed 000 eq. 3-38 (charge +): I = (-V_oc +/- sqrt(V_oc^2 + 4 P R))/(2 R); (smaller, larger) |I|.

    The smaller-magnitude root is the physical one (eq. 3-39: the larger exceeds I_ideal = P/V_oc).
    Written in the cancellation-free form 2P/(V_oc + sqrt(...)) for the smaller root.
    """
    disc = v_oc_v * v_oc_v + 4.0 * p_desired_w * r_in_ohm
    if disc < 0.0:
        raise ValueError(f"no real current for P = {p_desired_w:g} W: discharge beyond V_oc^2/(4R) = "
                         f"{v_oc_v * v_oc_v / (4.0 * r_in_ohm):g} W")
    root = math.sqrt(disc)
    smaller = 2.0 * p_desired_w / (v_oc_v + root)
    larger = (-v_oc_v - root) / (2.0 * r_in_ohm)
    return smaller, larger


def current_for_power(e_v: float, r_ohm: float, power_w: float) -> tuple[float, float]:
    """Current [A, + discharge] and served power for P = E I - R I^2; clipped at E^2/(4R) if unreachable."""
    p_max = e_v * e_v / (4.0 * r_ohm)
    served = min(power_w, p_max)
    # Seed 000 eq. 3-38 with its sign (charge +), smaller root: P_desired = -served, I = -I_seed.
    smaller, _ = rint_current_roots(e_v, r_ohm, -served) if served < p_max else (-e_v / (2.0 * r_ohm), 0.0)
    return -smaller, served


class BatteryPack:
    """Traction pack, Li-ion (seed 002 eq. 6-13) or Rint (seed 000 eq. 3-37..3-41), one step at a time."""

    OCV_TABLE_POINTS = 101

    def __init__(self, params: BatteryParams) -> None:
        self.params = params
        # Rint look-up table (seed 000: V_oc from a table over SOC) taken from the Li-ion curve at zero
        # current so both models share one OCV; SOC 0 is replaced by 0.5 % because eq. 9 diverges at it = Q.
        soc = np.linspace(0.0, 1.0, self.OCV_TABLE_POINTS)
        soc[0] = OCV_TABLE_FLOOR_SOC
        self.ocv_table_soc = soc
        self.ocv_table_v = np.array([zero_current_voltage_v(params, params.capacity_ah * (1.0 - s)) for s in soc])
        self._ocv_soc: list[float] = self.ocv_table_soc.tolist()
        self._ocv_v: list[float] = self.ocv_table_v.tolist()
        # Memo of the last step length's gains and of the last capacity's eq. 9/10 coefficients: the
        # hot loop asks for the same dt every step and for the same it_k in the limits of step k and
        # the solve of step k+1. Pure functions of their argument, so the state stays caller-owned.
        self._gains_memo = (math.nan, math.nan, math.nan)
        self._rint = params.model == "rint"
        self._coeff_memo = (math.nan, math.nan, math.nan, math.nan)

    def initial_state(self, soc: float | None = None) -> PackModelState:
        soc = self.params.initial_soc if soc is None else soc
        return PackModelState(discharged_ah=self.params.capacity_ah * (1.0 - soc), filtered_current_a=0.0)

    def soc(self, state: PackModelState) -> float:
        """Seed 002 eq. 11: SOC = 1 - (1/Q) * integral of i dt."""
        return 1.0 - state.discharged_ah / self.params.capacity_ah

    def ocv_v(self, soc: float) -> float:
        """Rested open-circuit voltage [V] at ``soc``: the table for Rint, eq. 9 at i* = 0 for Li-ion."""
        if self._rint:
            return table_value(soc, self._ocv_soc, self._ocv_v)
        return zero_current_voltage_v(self.params, self.params.capacity_ah * (1.0 - min(max(soc, 0.005), 1.0)))

    def filter_gains(self, dt_s: float) -> tuple[float, float]:
        """Exact zero-order-hold discretisation of the i* low pass: i*_k = g i*_{k-1} + (1 - g) i_k."""
        memo_dt, g, b = self._gains_memo
        if dt_s != memo_dt:
            g = math.exp(-dt_s / self.params.filter_time_constant_s)
            b = 1.0 - g
            self._gains_memo = (dt_s, g, b)
        return g, b

    def _coefficients(self, discharged_ah: float) -> tuple[float, float, float]:
        """(eq. 9 at i* = 0, K Q/(Q - it), K Q/(it + 0.1 Q)) at ``discharged_ah``; as the module functions."""
        memo_it, v0, c_discharge, c_charge = self._coeff_memo
        if discharged_ah != memo_it:
            p = self.params
            q = p.capacity_ah
            # Same operations in the same order as zero_current_voltage_v / polarisation_coefficient_ohm,
            # so the memo is bit-identical to them.
            c_discharge = p.k_ohm * q / (q - discharged_ah)
            c_charge = p.k_ohm * q / (discharged_ah + 0.1 * q)
            v0 = p.e0_v - c_discharge * discharged_ah + p.a_v * math.exp(-p.b_per_ah * discharged_ah)
            self._coeff_memo = (discharged_ah, v0, c_discharge, c_charge)
        return v0, c_discharge, c_charge

    def linearised_branches(self, state: PackModelState, dt_s: float) -> tuple[tuple[float, float, float],
                                                                               tuple[float, float, float]]:
        """(E_c, R_pol, R) of the charge (eq. 10) and the discharge (eq. 9) branch, in that order.

        Each gives V = E_c - (R_pol + R) I and the source E = E_c - R_pol I over this step, exact for a
        constant current because i* at the end of the step is linear in it; the branch that applies is
        the sign of i* at the end of the step.
        """
        p = self.params
        if self._rint:
            branch = (self.ocv_v(self.soc(state)), 0.0, p.internal_resistance_ohm)
            return branch, branch
        g, b = self.filter_gains(dt_s)
        v0, c_discharge, c_charge = self._coefficients(state.discharged_ah)
        f = state.filtered_current_a
        r = p.internal_resistance_ohm
        return (v0 - c_charge * g * f, c_charge * b, r), (v0 - c_discharge * g * f, c_discharge * b, r)

    def solve(self, state: PackModelState, power_w: float, dt_s: float) -> StepSolution:
        """Current that delivers terminal ``power_w`` [W, + discharge] for ``dt_s`` (eq. 3-38 smaller root).

        The voltage is taken at the step's start capacity it_{k-1} and its end filtered current i*_k:
        explicit in it (moves ~0.05 % SOC per second at 200 A), exact in i*, so P = V I is a quadratic.
        """
        current, terminal, source, served = self.solve_values(state, power_w, dt_s)
        return StepSolution(current_a=current, terminal_voltage_v=terminal, source_voltage_v=source,
                            power_w=terminal * current, unserved_power_w=power_w - served)

    def solve_values(self, state: PackModelState, power_w: float,
                     dt_s: float) -> tuple[float, float, float, float]:
        """:meth:`solve` as (current, terminal voltage, source voltage, served power): no object per step."""
        g, b = self.filter_gains(dt_s)
        start = g * state.filtered_current_a
        discharging = start + b * (power_w / self.params.nominal_voltage_v) >= 0.0
        branches = self.linearised_branches(state, dt_s)
        for _ in range(2):
            e_c, r_pol, r = branches[discharging]
            current, served = current_for_power(e_c, r_pol + r, power_w)
            # The branch follows the sign of i* at the end of the step; both branches meet at i* = 0,
            # so a flip at the boundary changes nothing but the side we evaluate on.
            if self._rint or (start + b * current >= 0.0) == discharging:
                break
            discharging = not discharging
        source = e_c - r_pol * current
        return current, source - r * current, source, served

    def advance(self, state: PackModelState, current_a: float, dt_s: float) -> PackModelState:
        """Integrate eq. 11 and the i* filter over ``dt_s`` at constant ``current_a``."""
        g, b = self.filter_gains(dt_s)
        return PackModelState(discharged_ah=state.discharged_ah + current_a * dt_s / SECONDS_PER_HOUR,
                              filtered_current_a=g * state.filtered_current_a + b * current_a)

    def terminal_voltage_v(self, soc: float, current_a: float, filtered_current_a: float) -> float:
        """Terminal voltage [V] at a SOC, current and filtered current (eq. 9/10 minus R i; Rint: V_oc - R i)."""
        p = self.params
        if self._rint:
            return self.ocv_v(soc) - p.internal_resistance_ohm * current_a
        # Eq. 9 diverges at it = Q; the estimator may probe SOC 0, so stay 0.5 % above it.
        it = p.capacity_ah * (1.0 - min(max(soc, 0.005), 1.0))
        return source_voltage_v(p, it, filtered_current_a) - p.internal_resistance_ohm * current_a
