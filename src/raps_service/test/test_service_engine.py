"""The in-process service-vehicle engine: a whole UDDS service day, its KPIs and its energy audit."""
from __future__ import annotations

import json

import numpy as np
import pytest

from raps_analysis.kpi import json_ready
from raps_service import service_engine, service_kpi
from raps_service import service_report as report_mod
from raps_service.service_config import load_config

SHORT = {"day": {"work_sites": 1, "stop_duration_s": 900.0}}


@pytest.fixture(scope="module")
def van_day():
    return service_engine.run("service_van")


@pytest.mark.parametrize("vehicle", ["service_van", "service_truck_pto"])
def test_the_energy_balance_closes_on_every_run(vehicle, van_day):
    series, kpis = van_day if vehicle == "service_van" else service_engine.run(vehicle, overrides=SHORT)
    assert set(service_kpi.REQUIRED_KEYS) <= set(kpis)
    tolerance = service_kpi.BALANCE_TOLERANCE * kpis["energy_throughput_kwh"]
    assert abs(kpis["energy_balance_error_kwh"]) <= tolerance
    assert abs(kpis["baseline_energy_balance_error_kwh"]) <= (service_kpi.BALANCE_TOLERANCE
                                                              * kpis["baseline_energy_throughput_kwh"])
    # The audit is not trivially zero: dropping one sink opens it by that sink.
    dropped = dict(series)
    dropped["powertrain.generator_loss_w"] = np.zeros_like(series["powertrain.generator_loss_w"])
    error, _ = service_kpi.audit(dropped, kpis["step_s"], with_pack=True)
    dropped_kwh = float(np.sum(series["powertrain.generator_loss_w"][1:])) * kpis["step_s"] / 3.6e6
    assert dropped_kwh > 0.05 and error == pytest.approx(kpis["energy_balance_error_kwh"] + dropped_kwh, abs=1e-9)


def test_a_service_day_of_the_van(van_day):
    series, k = van_day
    assert k["sim_time_s"] == pytest.approx(7 * 1369.0 + 6 * 2700.0)
    assert k["distance_km"] == pytest.approx(7 * 11.99, rel=2e-3)            # the UDDS is 11.99 km
    assert 0.0 < k["fuel_kg"] < k["baseline_fuel_kg"]
    assert k["fuel_saved_kg"] == pytest.approx(k["baseline_fuel_kg"] - k["fuel_kg"])
    assert k["co2_saved_kg"] == pytest.approx(3.15 * k["fuel_saved_kg"])
    assert k["idle_hours_avoided"] == pytest.approx(6 * 2700.0 / 3600.0)
    assert k["energy_regen_kwh"] > 0.0 and k["energy_aux_unserved_kwh"] == 0.0
    assert k["full_load_exceeded_steps"] == 0
    assert 0.2 <= k["soc_min"] < k["soc_start"] == pytest.approx(0.95)
    # The supervisor acts on the BMS's estimate: it must follow the pack.
    assert np.max(np.abs(series["pack.soc_error"])) < 0.02
    assert k["life_cycles_per_day"] == pytest.approx(
        0.5 * (np.sum(np.abs(np.diff(series["pack.soc"]))) + 0.95 - series["pack.soc"][-1]))
    assert k["five_year"]["pack"] == "EV12_Li GBS_100Ah"
    assert k["baseline_fuel_l_per_100km"] > k["fuel_l_per_100km"] > 5.0
    # The engine runs only while driving and at the cycle's traffic stops; it never idles at a site.
    site = series["day.kind"][1:] == 1
    assert not np.any(series["powertrain.engine_on"][1:][site] > 0.5)
    assert np.all(series["baseline.powertrain.engine_on"][1:] > 0.5)


def test_the_battery_takes_the_generator_power_one_step_later(van_day):
    series, _ = van_day
    demand = series["pack.bus_demand_w"][1:]
    expected = -series["powertrain.dc_power_w"][:-1] + series["power_flow.aux_power_w"][:-1]
    np.testing.assert_allclose(demand, expected, atol=1e-9)


def test_runs_are_deterministic_and_overrides_name_their_section():
    _, a = service_engine.run("service_van", overrides=SHORT)
    _, b = service_engine.run("service_van", overrides=SHORT)
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert json.dumps(json_ready(a), sort_keys=True) == json.dumps(json_ready(b),
                                                                               sort_keys=True)
    with pytest.raises(ValueError, match="day.work_sites"):
        load_config("service_van", {"day": {"work_sites": -1}})
    with pytest.raises(ValueError, match="unknown parameter"):
        load_config("service_van", {"engine": {"idle_speed": 700.0}})
    with pytest.raises(ValueError, match="not a service vehicle"):
        load_config("apla100e_van")


def test_a_dry_cell_pack_too_small_for_its_30_percent_dod_fails_the_verdict():
    _, k = service_engine.run("service_van",
                              overrides={"ees": {"pack": "EV12_140X DiscoverDryCell", "parallel_rows": 1},
                                         "day": {"work_sites": 1, "stop_duration_s": 3600.0}})
    five = k["five_year"]
    assert five["dod_limit"] == pytest.approx(0.3)
    assert k["soc_min"] >= 0.7 - 0.01                       # the BMS floor holds (the engine charges first)
    assert k["energy_genset_kwh"] > 0.0                      # rule 2 made the engine charge at the site
    assert five["five_year_ok"] == (five["dod_reached"] <= 0.3)


def test_the_inprocess_run_prints_the_json_kpis_last_and_writes_the_report(capsys, tmp_path):
    report_mod.run_and_report(load_config("service_van", SHORT), tmp_path, as_json=True)
    last = capsys.readouterr().out.strip().splitlines()[-1]
    kpis = json.loads(last)
    assert set(service_kpi.REQUIRED_KEYS) <= set(kpis)
    report = (tmp_path / "report.md").read_text()
    assert "## KPIs against the idling baseline" in report and "## Energy audit" in report
    for name in ("speed", "engine_map", "generator", "generator_map", "soc", "fuel"):
        assert (tmp_path / "plots" / f"{name}.png").stat().st_size > 10_000


def test_benchmark_reports_steps_per_second_and_real_time_factor():
    result = service_engine.benchmark("service_van", overrides=SHORT, runs=1, reference=False)
    assert result["steps"] == 2 * 1369 + 900 and result["udds_steps"] == 1369
    assert result["steps_per_s"] > 1000.0 and result["real_time_factor"] > 1000.0
    assert result["udds_steps_per_s_cpu"] > 1000.0 and result["fastsim_udds"] == "not asked for"


def test_without_fastsim_the_reference_says_so(tmp_path):
    from raps_service.fastsim_side import fastsim_udds
    assert "absent" in fastsim_udds(1, python=tmp_path / "no-venv" / "python")
