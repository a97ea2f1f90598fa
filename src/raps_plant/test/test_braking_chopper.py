"""BrakingChopper against seed 002 eq. 20-25 and Tables 5-6."""
import dataclasses
import math
from pathlib import Path

import pytest
from hypothesis import given, settings, strategies as st

from raps_core import signals
from raps_plant.braking_chopper import BrakingChopper, ChopperParams
from raps_core.parameters import from_mapping, load_parameter_file
from raps_core.share import vehicle_config

CONFIG = vehicle_config("apla100e")


@pytest.fixture(scope="module")
def params():
    return from_mapping(ChopperParams, load_parameter_file(CONFIG)["chopper"], prefix="chopper.")


@pytest.fixture(scope="module")
def chopper(params):
    return BrakingChopper(params)


def inputs(dc_power_w, voltage_v, charge_limit_w=0.0, enabled=True, aux_w=0.0):
    """The chopper's inputs for a bus demand; the pack's rejected power as the battery computes it."""
    flow = signals.PowerFlow(aux_power_w=aux_w, chopper_enabled=enabled)
    demand = signals.bus_demand_w(signals.DriveState(dc_power_w=dc_power_w), flow)
    return dict(power_flow=flow,
                pack=signals.PackState(voltage_v=voltage_v, charge_power_limit_w=charge_limit_w,
                                       rejected_power_w=max(0.0, -demand - charge_limit_w)))


def step(chopper, state=None, dt_s=0.1, **kw):
    state = chopper.initial_state() if state is None else state
    return chopper.step(state, dt_s=dt_s, **inputs(**kw))


@pytest.mark.parametrize("voltage_v, peak_current_a, printed_ohm", [(728.0, 82.417, 5.5), (572.0, 104.9, 8.83)])
def test_table5_follows_eq24_and_eq25(voltage_v, peak_current_a, printed_ohm):
    # eq. 24: I_peak = P_peak / V with P_peak = 60 kW
    assert 60e3 / voltage_v == pytest.approx(peak_current_a, rel=1e-3)
    # eq. 25: R = V / I_peak. It gives 8.83 ohm for case 1 (728 V) and 5.45 ohm for case 2 (572 V):
    # Table 5 prints the two resistances swapped. The config keeps the 8.83 ohm implemented.
    r_eq25 = voltage_v / peak_current_a
    assert r_eq25 == pytest.approx({728.0: 8.833, 572.0: 5.453}[voltage_v], rel=1e-3)
    assert r_eq25 != pytest.approx(printed_ohm, rel=0.05)


def test_table5_rated_power_follows_eq22():
    # eq. 22: P_nom = E_tot / T_cycle -> the 14.4 kW and 1 380 kJ of Table 5 imply a 95.8 s cycle.
    assert 1380e3 / 14.4e3 == pytest.approx(95.83, rel=1e-3)


def test_full_duty_at_the_threshold_dissipates_v2_over_r(chopper, params):
    _, out = step(chopper, dc_power_w=-100e3, voltage_v=728.0)
    assert out.power_w == pytest.approx(728.0 ** 2 / params.resistance_ohm, rel=1e-12)  # 60.0 kW
    assert out.duty == pytest.approx(1.0) and out.current_a == pytest.approx(728.0 / params.resistance_ohm)
    assert out.overflow_power_w == pytest.approx(100e3 - out.power_w)


def test_current_rating_limits_the_power_at_high_voltage(chopper, params):
    # 965 V / 8.83 ohm = 109 A > 100 A peak
    _, out = step(chopper, dc_power_w=-200e3, voltage_v=965.0)
    assert out.current_a == pytest.approx(params.peak_current_a)
    assert out.power_w == pytest.approx(965.0 * params.peak_current_a)
    assert out.duty < 1.0


def test_no_dissipation_above_the_maximum_voltage(chopper):
    _, out = step(chopper, dc_power_w=-50e3, voltage_v=970.0)
    assert out.power_w == 0.0 and out.overflow_power_w == pytest.approx(50e3)


def test_requested_power_is_the_pack_rejected_power(chopper):
    # bus demand = -30 kW + 2 kW aux = -28 kW surplus; the pack accepts 10 kW and rejects 18 kW.
    _, out = step(chopper, dc_power_w=-30e3, aux_w=2e3, voltage_v=700.0, charge_limit_w=10e3)
    assert out.requested_power_w == pytest.approx(18e3)
    assert out.power_w == pytest.approx(18e3) and out.overflow_power_w == pytest.approx(0.0, abs=1e-9)
    assert out.duty == pytest.approx(18e3 / (700.0 ** 2 / 8.83))


def test_disabled_below_the_threshold_dissipates_nothing(chopper):
    _, out = step(chopper, dc_power_w=-30e3, voltage_v=700.0, enabled=False)
    assert not out.enabled and out.power_w == 0.0 and out.overflow_power_w == pytest.approx(30e3)


@pytest.mark.parametrize("voltage_v", [728.0, 740.0])
def test_bus_at_or_above_the_threshold_switches_it_on(chopper, voltage_v):
    # 728 V: the DC link the chopper holds with the pack contactor open (raps_bms.bms).
    _, out = step(chopper, dc_power_w=-30e3, voltage_v=voltage_v, enabled=False)
    assert out.enabled and out.power_w == pytest.approx(30e3)


def test_no_surplus_no_dissipation(chopper):
    _, out = step(chopper, dc_power_w=20e3, voltage_v=740.0)
    assert not out.active and out.power_w == 0.0 and out.requested_power_w == 0.0


def test_sustained_peak_current_falls_back_to_the_nominal_rating(chopper, params):
    state, out = step(chopper, dc_power_w=-200e3, voltage_v=900.0)
    for _ in range(600):  # 60 s at 100 A
        state, out = step(chopper, state=state, dc_power_w=-200e3, voltage_v=900.0)
    assert out.current_a == pytest.approx(params.nominal_current_a)


def test_resistor_temperature_is_first_order(chopper, params):
    state, out = step(chopper, dc_power_w=-20e3, voltage_v=700.0, dt_s=50.0)
    tau = params.thermal_capacity_jpk * params.thermal_resistance_kpw
    rise = 20e3 * params.thermal_resistance_kpw
    assert out.resistor_temperature_k == pytest.approx(params.ambient_temperature_k + rise * (1 - math.exp(-50.0 / tau)))
    for _ in range(100):
        state, out = step(chopper, state=state, dc_power_w=-20e3, voltage_v=700.0, dt_s=50.0)
    assert out.resistor_temperature_k == pytest.approx(params.ambient_temperature_k + rise, rel=1e-6)


def test_energy_accumulates(chopper):
    state, out = step(chopper, dc_power_w=-10e3, voltage_v=700.0, dt_s=0.5)
    state, out = step(chopper, state=state, dc_power_w=-10e3, voltage_v=700.0, dt_s=0.5)
    assert out.energy_j == pytest.approx(10e3) and state.energy_j == out.energy_j


@settings(max_examples=300, deadline=None)
@given(dc_w=st.floats(-300e3, 50e3), voltage_v=st.floats(0.0, 1000.0), limit_w=st.floats(0.0, 100e3),
       enabled=st.booleans(), aux_w=st.floats(0.0, 20e3))
def test_power_never_exceeds_v2_over_r_or_v_times_peak_current(chopper, params, dc_w, voltage_v, limit_w,
                                                               enabled, aux_w):
    _, out = step(chopper, dc_power_w=dc_w, voltage_v=voltage_v, charge_limit_w=limit_w, enabled=enabled,
                  aux_w=aux_w)
    assert 0.0 <= out.power_w <= voltage_v ** 2 / params.resistance_ohm * (1 + 1e-12)
    assert out.power_w <= voltage_v * params.peak_current_a * (1 + 1e-12)
    assert 0.0 <= out.duty <= 1.0 + 1e-12
    rejected = max(0.0, -(dc_w + aux_w) - limit_w)
    assert out.power_w + out.overflow_power_w == pytest.approx(rejected, abs=1e-6)


@pytest.mark.parametrize("field, value", [("resistance_ohm", 0.0), ("peak_current_a", -1.0),
                                          ("ambient_temperature_k", 10.0)])
def test_bad_chopper_parameter_names_field_value_and_range(params, field, value):
    with pytest.raises(ValueError, match=rf"chopper\.{field} = {value!r} is outside the allowed range"):
        dataclasses.replace(params, **{field: value})


def test_inconsistent_chopper_ratings_are_rejected(params):
    with pytest.raises(ValueError, match="nominal_current_a = 150"):
        dataclasses.replace(params, nominal_current_a=150.0)
    with pytest.raises(ValueError, match="threshold_voltage_v = 1000"):
        dataclasses.replace(params, threshold_voltage_v=1000.0)


@pytest.mark.parametrize("voltage_v, enabled", [(700.0, True), (700.0, False), (740.0, False)])
def test_a_chopper_at_rest_with_nothing_rejected_is_left_exactly_as_it_is(chopper, voltage_v, enabled):
    # What lets the supervisor skip stepping its copy of the chopper's state (power_management.py).
    rest = chopper.initial_state()
    assert chopper.at_rest(rest)
    pack = signals.PackState(voltage_v=voltage_v, rejected_power_w=0.0)
    state, out = chopper.step(rest, power_flow=signals.PowerFlow(chopper_enabled=enabled), pack=pack, dt_s=0.1)
    assert (state.resistor_temperature_k, state.filtered_current_a, state.energy_j) == \
        (rest.resistor_temperature_k, rest.filtered_current_a, rest.energy_j)
    assert chopper.at_rest(state) and out.power_w == 0.0


def test_a_chopper_that_dissipated_is_not_at_rest(chopper):
    pack = signals.PackState(voltage_v=700.0, rejected_power_w=10e3)
    state, _ = chopper.step(chopper.initial_state(), power_flow=signals.PowerFlow(), pack=pack, dt_s=0.1)
    assert not chopper.at_rest(state)
