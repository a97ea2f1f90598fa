"""Battery/BMS component: demand split, limits (DOD, voltage, 60 s peak), energy bookkeeping."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import Bms, BmsParams, battery_state_current_a
from raps_core import signals

MODELS = ["shepherd", "rint"]
FLOW = signals.PowerFlow()


def make(model="shepherd", soc=0.95, **bms):
    return Bms(BatteryParams(model=model, initial_soc=soc), BmsParams(**bms))


def demand(power_w):
    return signals.DriveState(dc_power_w=power_w)


def run(bms, state, powers, dt_s=1.0):
    outs = []
    for p in powers:
        state, out = bms.step(state, drive_state=demand(p), power_flow=FLOW, dt_s=dt_s)
        outs.append(out)
    return state, outs


def test_battery_state_current_is_negative_when_discharging():
    assert battery_state_current_a(50.0) == -50.0
    assert battery_state_current_a(-20.0) == 20.0


@pytest.mark.parametrize("model", MODELS)
def test_initial_output_at_rest(model):
    bms = make(model)
    out = bms.initial_output(bms.initial_state())
    assert out.current_a == 0.0 and out.power_w == 0.0
    assert out.soc == pytest.approx(0.95)
    assert out.voltage_v == pytest.approx(bms.pack.ocv_v(0.95), abs=1e-6)
    assert out.charge_power_limit_w > 0.0 and out.discharge_power_limit_w > 0.0


def test_demand_uses_bus_demand_of_drive_and_flow():
    bms = make()
    flow = signals.PowerFlow(aux_power_w=3e3, equipment_power_w=2e3, genset_power_w=1e3)
    _, out = bms.step(bms.initial_state(), drive_state=demand(10e3), power_flow=flow, dt_s=0.1)
    assert out.bus_demand_w == pytest.approx(14e3)
    assert out.power_w == pytest.approx(14e3, rel=1e-9)


@pytest.mark.parametrize("model", MODELS)
def test_discharge_beyond_previous_limit_is_unserved(model):
    bms = make(model)
    state = bms.initial_state()
    limit = state.discharge_power_limit_w
    state2, out = bms.step(state, drive_state=demand(limit + 50e3), power_flow=FLOW, dt_s=1.0)
    assert out.power_w == pytest.approx(limit, rel=1e-9)
    assert out.unserved_power_w == pytest.approx(50e3, rel=1e-9)
    assert out.rejected_power_w == 0.0


@pytest.mark.parametrize("model", MODELS)
def test_surplus_beyond_previous_charge_limit_is_rejected(model):
    bms = make(model)
    state = bms.initial_state()
    limit = state.charge_power_limit_w
    _, out = bms.step(state, drive_state=demand(-(limit + 30e3)), power_flow=FLOW, dt_s=1.0)
    # Exactly the number the chopper read from PackState(t_{k-1}): the split must match to rounding.
    assert -out.power_w == pytest.approx(limit, rel=1e-12)
    assert out.rejected_power_w == pytest.approx(30e3, rel=1e-9)
    assert out.unserved_power_w == 0.0


@pytest.mark.parametrize("model", MODELS)
def test_dod_limit_never_discharged_below_soc_min(model):
    bms = make(model, soc=0.23)
    state, outs = run(bms, bms.initial_state(), [80e3] * 900, dt_s=1.0)
    assert min(o.soc for o in outs) >= 0.20 - 1e-9
    assert outs[-1].soc == pytest.approx(0.20, abs=1e-3)
    assert outs[-1].discharge_power_limit_w < 1e3
    assert outs[-1].unserved_power_w > 79e3


@pytest.mark.parametrize("model", MODELS)
def test_charge_limit_zero_at_full_and_voltage_below_chopper_threshold(model):
    bms = make(model, soc=0.97)
    state, outs = run(bms, bms.initial_state(), [-150e3] * 1500, dt_s=1.0)
    assert max(o.soc for o in outs) <= 1.0 + 1e-12
    assert max(o.voltage_v for o in outs) <= 728.0 + 0.5
    assert outs[-1].charge_power_limit_w < 1e3


def test_voltage_window_kept_at_low_soc_and_high_power():
    bms = make("shepherd", soc=0.205)
    _, outs = run(bms, bms.initial_state(), [140e3] * 120, dt_s=0.5)
    assert min(o.voltage_v for o in outs) >= 572.0 - 0.5


def test_peak_current_for_60_s_then_nominal():
    bms = make("shepherd", soc=0.9)
    _, outs = run(bms, bms.initial_state(), [200e3] * 120, dt_s=1.0)
    currents = [o.current_a for o in outs]
    assert max(currents) <= 200.0 + 1e-6
    assert all(c == pytest.approx(200.0, rel=1e-6) for c in currents[:60])
    assert currents[60] == pytest.approx(125.0, rel=1e-6)
    # After the 60 s the budget refills at 60 s / 600 s: 6 more peak seconds in the next 60 s.
    assert sum(1 for c in currents if c > 125.0 + 1e-6) <= 60 + 6
    assert sum(1 for c in currents[60:] if c == pytest.approx(125.0, rel=1e-6)) >= 50


def test_peak_budget_refills_at_nominal_current():
    bms = make("shepherd", soc=0.9)
    state, _ = run(bms, bms.initial_state(), [200e3] * 60, dt_s=1.0)
    assert state.peak_budget_s == 0.0
    state, _ = run(bms, state, [0.0] * 300, dt_s=1.0)
    assert state.peak_budget_s == pytest.approx(30.0)


@pytest.mark.parametrize("model", MODELS)
def test_energy_bookkeeping_exact_per_step(model):
    bms = make(model, soc=0.6)
    state = bms.initial_state()
    for p in [40e3, -30e3, 0.0, 5e3, -80e3, 120e3]:
        new, out = bms.step(state, drive_state=demand(p), power_flow=FLOW, dt_s=0.1)
        terminal = (new.energy_out_j - state.energy_out_j) - (new.energy_in_j - state.energy_in_j)
        source = new.source_energy_out_j - state.source_energy_out_j
        loss = new.loss_energy_j - state.loss_energy_j
        assert terminal == pytest.approx(source - loss, rel=1e-9, abs=1e-6)
        assert out.power_w == pytest.approx(out.ocv_v * out.current_a - out.loss_w, rel=1e-12, abs=1e-9)
        assert out.loss_w == pytest.approx(0.1585 * out.current_a ** 2)
        state = new


def test_step_is_deterministic_from_a_state():
    bms = make()
    state = bms.initial_state()
    a = bms.step(state, drive_state=demand(30e3), power_flow=FLOW, dt_s=0.1)
    b = bms.step(state, drive_state=demand(30e3), power_flow=FLOW, dt_s=0.1)
    assert a == b


@settings(max_examples=25, deadline=None)
@given(model=st.sampled_from(MODELS),
       soc=st.floats(0.2, 1.0),
       dt_s=st.sampled_from([0.1, 1.0, 5.0]),
       powers=st.lists(st.floats(-250e3, 250e3), min_size=1, max_size=40))
def test_random_power_sequences_keep_soc_and_efficiency(model, soc, dt_s, powers):
    # limit_horizon_s = the engine step, as the engine configures it: the first limits then already
    # cover one full step.
    bms = make(model, soc=soc, limit_horizon_s=dt_s)
    state = bms.initial_state()
    for p in powers:
        new, out = bms.step(state, drive_state=demand(p), power_flow=FLOW, dt_s=dt_s)
        assert 0.0 <= out.soc <= 1.0
        assert out.soc >= min(soc, 0.2) - 1e-9
        # The first limits were computed for limit_horizon_s, not dt_s: allow that linearisation gap.
        assert abs(out.current_a) <= 200.0 * 1.001
        source = new.source_energy_out_j - state.source_energy_out_j
        terminal = out.power_w * dt_s
        # Efficiency <= 1 both ways: the terminal never gives more than the source loses, nor the
        # source gains more than the terminal puts in.
        assert terminal <= source + 1e-6
        assert out.unserved_power_w >= 0.0 and out.rejected_power_w >= 0.0
        assert out.power_w + out.unserved_power_w - out.rejected_power_w == pytest.approx(
            out.bus_demand_w, rel=1e-9, abs=1e-6)
        state = new


@pytest.mark.parametrize("changes, match", [
    ({"soc_min": 1.2}, r"bms.soc_min = 1.2 is outside the allowed range \[0, 1\]"),
    ({"soc_min": 0.5, "soc_max": 0.4}, r"bms.soc_min = 0.5 must be < bms.soc_max = 0.4"),
    ({"voltage_noise_std_v": -1.0}, r"bms.voltage_noise_std_v = -1.0 is outside the allowed range \[0, 100\]"),
    ({"charge_voltage_limit_v": 0.0}, r"bms.charge_voltage_limit_v = 0.0 is outside the allowed range"),
])
def test_bad_bms_params(changes, match):
    with pytest.raises(ValueError, match=match):
        BmsParams(**changes)


def test_charge_voltage_limit_must_exceed_min_voltage():
    with pytest.raises(ValueError, match=r"bms.charge_voltage_limit_v = 500.0 must be > battery.min_voltage_v"):
        Bms(BatteryParams(), BmsParams(charge_voltage_limit_v=500.0))


def test_nonpositive_dt_rejected():
    bms = make()
    with pytest.raises(ValueError, match=r"dt_s = 0.0 must be > 0"):
        bms.step(bms.initial_state(), drive_state=demand(0.0), power_flow=FLOW, dt_s=0.0)


def test_contactor_opening_cuts_the_pack_off_the_bus():
    """From contactor_open_time_s on: no current, limits 0, a surplus all rejected (the chopper's) at
    the chopper threshold, a demand all unserved; the pack rests and the estimator stands still."""
    bms = make(contactor_open_time_s=1.0)
    state, outs = run(bms, bms.initial_state(), [20e3] * 10, dt_s=0.1)
    assert outs[-1].current_a > 0.0 and outs[-1].discharge_power_limit_w > 0.0
    soc, estimate = outs[-1].soc, outs[-1].soc_estimated
    state, outs = run(bms, state, [20e3] * 5 + [-30e3] * 5, dt_s=0.1)
    for out in outs:
        assert out.current_a == 0.0 and out.power_w == 0.0
        assert out.charge_power_limit_w == 0.0 and out.discharge_power_limit_w == 0.0
        assert out.voltage_v == 728.0 and out.soc == soc and out.soc_estimated == estimate
    assert all(o.unserved_power_w == pytest.approx(20e3) for o in outs[:5])
    assert all(o.rejected_power_w == pytest.approx(30e3) for o in outs[5:])


def test_the_estimator_corrects_with_the_voltage_once_per_estimator_period():
    """Coulomb counting every step; the voltage correction once a second (10 steps of 0.1 s)."""
    bms = make(estimator_period_s=1.0)
    est = bms.estimator
    state = bms.initial_state()
    predicted = state.estimator
    for k in range(1, 21):
        state, out = bms.step(state, drive_state=demand(30e3), power_flow=FLOW, dt_s=0.1)
        predicted = est.predict(predicted, out.current_measured_a, 0.1)
        if k % 10 == 0:
            predicted = est.update(predicted, out.current_measured_a, out.voltage_measured_v)
        assert state.estimator.soc == predicted.soc and state.estimator.covariance == predicted.covariance


def test_the_real_pack_is_the_datasheet_with_its_deviations_the_estimator_the_datasheet():
    battery = BatteryParams(capacity_deviation=-0.1, resistance_deviation=0.5, ocv_offset_v=2.0)
    bms = Bms(battery, BmsParams())
    assert bms.battery_params.capacity_ah == pytest.approx(94.5)
    assert bms.battery_params.internal_resistance_ohm == pytest.approx(0.1585 * 1.5)
    assert bms.estimator.pack.params is battery
    state, outs = run(bms, bms.initial_state(), [50e3] * 3, dt_s=1.0)
    assert outs[-1].loss_w == pytest.approx(0.1585 * 1.5 * outs[-1].current_a ** 2)
    # The wake-up reading of a real OCV 2 V high reads higher than the datasheet pack's.
    assert bms.initial_state().estimator.soc > make().initial_state().estimator.soc
