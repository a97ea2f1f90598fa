"""KPIs on hand-made series: integrals, the Jacobi pairing of the audit, regen attribution, JSON output."""
import json
import logging
import math

import numpy as np
import pytest

from raps_analysis import kpi

DT = 0.5


def series(dc, aux, gen=None, chopper=None, fuel=None, speed=None, force=None, mode=None,
           efficiency=None, charge_limit=math.inf, discharge_limit=math.inf, charger=None):
    """A consistent run built the way the engine pairs it: pack at k serves the demand of k-1."""
    dc = np.asarray(dc, float)
    n = len(dc)
    aux = np.full(n, aux, float)
    gen = np.zeros(n) if gen is None else np.asarray(gen, float)
    charger = np.zeros(n) if charger is None else np.asarray(charger, float)
    demand = np.zeros(n)
    demand[1:] = dc[:-1] + aux[:-1] - gen[:-1] - charger[:-1]
    pack = np.clip(demand, -charge_limit, discharge_limit)
    rejected = np.maximum(pack - demand, 0.0)
    unserved = np.maximum(demand - pack, 0.0)
    chop = rejected.copy() if chopper is None else np.asarray(chopper, float)
    out = np.cumsum(np.maximum(pack, 0.0)) * DT
    inn = np.cumsum(np.maximum(-pack, 0.0)) * DT
    out -= out[0]
    inn -= inn[0]
    soc = np.linspace(0.9, 0.89, n)
    return {
        "time_s": np.arange(n) * DT,
        "drive_state.dc_power_w": dc,
        "drive_state.tractive_force_n": np.zeros(n) if force is None else np.asarray(force, float),
        "drive_state.efficiency": np.full(n, math.nan) if efficiency is None else np.asarray(efficiency, float),
        "drive_state.mode": np.where(dc > 0, 1.0, np.where(dc < 0, 2.0, 0.0)) if mode is None else np.asarray(mode, float),
        "odometry.speed_mps": np.zeros(n) if speed is None else np.asarray(speed, float),
        "power_flow.aux_power_w": aux * 0.25,
        "power_flow.equipment_power_w": aux * 0.75,
        "power_flow.genset_power_w": gen,
        "power_flow.charger_power_w": charger,
        "power_flow.genset_fuel_rate_kgps": np.zeros(n) if fuel is None else np.asarray(fuel, float),
        "pack.power_w": pack, "pack.bus_demand_w": demand, "pack.rejected_power_w": rejected,
        "pack.unserved_power_w": unserved, "pack.energy_out_j": out, "pack.energy_in_j": inn,
        "pack.soc": soc, "pack.soc_estimated": soc + 0.01,
        "chopper.power_w": chop,
    }


def test_integrals_use_samples_one_to_n():
    s = series(dc=[7.2e6, 3.6e6, -3.6e6, 0.0], aux=0.0)
    k = kpi.compute(s, DT)
    # sample 0 (7.2 MW) is before the first interval and does not count
    assert k["energy_traction_kwh"] == pytest.approx(3.6e6 * DT / 3.6e6)
    assert k["energy_regen_generated_kwh"] == pytest.approx(0.5)
    assert k["sim_time_s"] == pytest.approx(1.5)


def test_consumed_is_net_pack_energy_and_balance_closes():
    s = series(dc=[0, 20e3, 20e3, -30e3, -30e3, 0, 0], aux=4e3)
    k = kpi.compute(s, DT)
    expected = np.sum(s["pack.power_w"][1:]) * DT / 3.6e6
    assert k["energy_consumed_kwh"] == pytest.approx(expected)
    assert k["energy_aux_kwh"] == pytest.approx(4e3 * 6 * DT / 3.6e6)
    assert abs(k["energy_balance_error_kwh"]) < 1e-12


def test_regen_is_what_the_pack_accepted_of_the_returned_power_of_the_previous_sample():
    # -30 kW returned at samples 3 and 4 with 4 kW of loads: the pack takes 26 kW at samples 4 and 5
    # (one sample later), of which 10 kW fits its charge limit; the rest goes to the chopper.
    s = series(dc=[0, 0, 0, -30e3, -30e3, 0, 0], aux=4e3, charge_limit=10e3)
    k = kpi.compute(s, DT)
    assert k["energy_regen_kwh"] == pytest.approx(2 * 10e3 * DT / 3.6e6)
    assert k["energy_chopper_kwh"] == pytest.approx(2 * 16e3 * DT / 3.6e6)
    assert abs(k["energy_balance_error_kwh"]) < 1e-12


def test_genset_charging_is_not_counted_as_regen():
    s = series(dc=[0, -5e3, 0, 0], aux=1e3, gen=[0, 10e3, 10e3, 0])
    k = kpi.compute(s, DT)
    # sample 2: pack charged by 5 + 10 - 1 = 14 kW, of which 5 kW regen; sample 3: 9 kW genset only
    assert k["energy_regen_kwh"] == pytest.approx(5e3 * DT / 3.6e6)
    assert k["energy_genset_kwh"] == pytest.approx(20e3 * DT / 3.6e6)


def test_a_charger_is_a_bus_source_and_not_regen():
    # Standing at a charger of 20 kW with 1 kW of loads and a pack that takes 12 kW: the chopper gets the
    # 7 kW the pack rejects; a regenerative sample in between is still regen.
    charger = [0, 20e3, 20e3, 20e3, 0, 0]
    s = series(dc=[0, 0, -5e3, 0, 0, 0], aux=1e3, charger=charger, charge_limit=12e3)
    k = kpi.compute(s, DT)
    assert k["energy_charger_kwh"] == pytest.approx(3 * 20e3 * DT / 3.6e6)
    assert k["energy_regen_kwh"] == pytest.approx(5e3 * DT / 3.6e6)
    # the pack serves 1 kW before and after the charger, and takes its 12 kW limit while it feeds
    assert k["energy_consumed_kwh"] == pytest.approx((2 * 1e3 - 3 * 12e3) * DT / 3.6e6)
    assert abs(k["energy_balance_error_kwh"]) < 1e-12
    assert np.abs(kpi.balance_residual_w(s)).max() < 1e-9
    assert k["energy_throughput_kwh"] == pytest.approx(
        k["energy_regen_generated_kwh"] + k["energy_aux_kwh"] + k["energy_chopper_kwh"] + k["energy_charger_kwh"])
    # Without the charger in the audit, its energy would appear as an error.
    missing = dict(s, **{"power_flow.charger_power_w": np.zeros(len(charger))})
    assert kpi.compute(missing, DT)["energy_balance_error_kwh"] == pytest.approx(-k["energy_charger_kwh"])


def test_a_series_without_the_charger_field_has_had_no_charger():
    s = series(dc=[0, 20e3, -10e3, 0], aux=2e3)
    k = kpi.compute(s, DT)
    del s["power_flow.charger_power_w"]
    old = kpi.compute(s, DT)
    assert old["energy_charger_kwh"] == 0.0 and old == k


def test_a_misplaced_sample_breaks_the_balance_and_warns(caplog):
    s = series(dc=[0, 20e3, 20e3, -30e3, 0, 0], aux=2e3)
    s["chopper.power_w"] = s["chopper.power_w"] + np.array([0, 0, 0, 0, 5e3, 0])  # from nowhere
    with caplog.at_level(logging.WARNING, logger="raps.kpi"):
        k = kpi.compute(s, DT)
    assert k["energy_balance_error_kwh"] == pytest.approx(-5e3 * DT / 3.6e6)
    assert "energy balance error" in caplog.text


def test_peak_propulsion_efficiency_is_the_drives_own_over_the_accounted_interval():
    dc = [0, 10e3, 10e3, 10e3, 500.0, 10e3, 10e3]
    eff = [math.nan, 0.80, 0.85, 0.88, 0.95, 0.91, 0.86]
    speed = [2.5, 2.5, 2.5, 2.6, 2.6, 2.6, 2.6]
    k = kpi.compute(series(dc=dc, aux=0.0, speed=speed, efficiency=eff), DT)
    # sample 0 and 1 account no complete interval; sample 4 is below the power floor
    assert k["peak_propulsion_efficiency"] == pytest.approx(0.91)
    # sample 3 accounts (t_1, t_2], steady; sample 5 accounts (t_3, t_4], steady too; sample 4's interval
    # (t_2, t_3] accelerates but is below the floor anyway: a 0.88 interval would count only if steady
    assert k["propulsion_efficiency_steady_peak"] == pytest.approx(0.91)
    eff[5] = 0.5
    k = kpi.compute(series(dc=dc, aux=0.0, speed=speed, efficiency=eff), DT)
    assert k["peak_propulsion_efficiency"] == pytest.approx(0.88)
    assert k["propulsion_efficiency_steady_peak"] == pytest.approx(0.88)
    speed[2] = 2.4  # now sample 3's interval (t_1, t_2] accelerates
    k = kpi.compute(series(dc=dc, aux=0.0, speed=speed, efficiency=eff), DT)
    assert k["peak_propulsion_efficiency"] == pytest.approx(0.88)
    assert k["propulsion_efficiency_steady_peak"] == pytest.approx(0.86)


def test_no_qualifying_sample_gives_nan_and_json_null(capsys):
    k = kpi.compute(series(dc=[0, 0, 0], aux=1e3), DT)
    assert math.isnan(k["peak_propulsion_efficiency"])
    k["wall_time_s"] = 0.01
    kpi.print_summary(k, as_json=True)
    last = capsys.readouterr().out.strip().splitlines()[-1]
    parsed = json.loads(last)
    assert parsed["peak_propulsion_efficiency"] is None
    assert set(kpi.KPI_KEYS) <= set(parsed)


def test_co2_from_fuel():
    k = kpi.compute(series(dc=[0, 0, 0], aux=0.0, fuel=[1.0, 1e-3, 1e-3]), DT, co2_kg_per_kg_fuel=3.0)
    assert k["fuel_kg"] == pytest.approx(1e-3) and k["co2_kg"] == pytest.approx(3e-3)


def test_too_short_a_run_is_an_error():
    with pytest.raises(ValueError, match="at least 2 samples"):
        kpi.compute(series(dc=[0.0], aux=0.0), DT)
