"""Analysis of a run's series dict, against hand computations on the synthetic run (conftest.py)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from raps_analysis import analysis, cycle_life, duty_day, kpi
from raps_analysis.run_kpis import run_kpis


@pytest.fixture(scope="module")
def series(synthetic_run):
    return synthetic_run.series()


@pytest.fixture(scope="module")
def result(series):
    return analysis.analyze(series)


def test_kpis_are_the_run_kpis_of_the_same_series(synthetic_run, series, result):
    # Those of both engines' runs (raps_analysis.run_kpis): kpi.compute's, plus outcome, estimation, day.
    assert result["kpis"] == run_kpis(series, synthetic_run.dt_s)
    assert kpi.compute(series, synthetic_run.dt_s).items() <= result["kpis"].items()
    assert result["dt_s"] == pytest.approx(synthetic_run.dt_s)


def test_energy_split_and_regen_saving(synthetic_run, result):
    e = result["energy"]
    assert e["traction_kwh"] == pytest.approx((10 * 20e3 + 130 * 5e3) / 3.6e6)
    assert e["aux_kwh"] == pytest.approx(199 * synthetic_run.aux_w / 3.6e6)
    # Braking returns 10 kW, the 2 kW aux takes its share, the pack accepts 8 kW for 10 s.
    assert e["regen_kwh"] == pytest.approx(10 * 8e3 / 3.6e6)
    assert e["regen_saving"] == pytest.approx(e["regen_kwh"] / (e["consumed_kwh"] + e["regen_kwh"]))
    assert result["cumulative_energy_kwh_end"] == pytest.approx(e["consumed_kwh"])


def test_soc_window_and_estimation_error(series, result):
    soc = result["soc"]
    assert soc["start"] == pytest.approx(0.95)
    assert soc["min"] == pytest.approx(np.min(series["pack.soc"]))
    assert soc["depth_of_discharge"] == pytest.approx(1.0 - soc["min"])
    assert soc["estimation_error_rms"] == pytest.approx(0.01)
    assert soc["estimation_error_max"] == pytest.approx(0.01)


def test_life_cycles_follow_seed_000_for_the_duty_day(series, result):
    # The day is the duty day's (2 h by default), the run repeated to fill it, not one run.
    duration = float(series["time_s"][-1] - series["time_s"][0])
    assert result["life"]["cycles_per_day"] == pytest.approx(
        duty_day.life_cycles_per_day(series["pack.soc"], duty_day.DutyDay(), duration))
    assert result["life"]["runs_per_day"] == pytest.approx(7200.0 / duration)
    assert result["life"]["ok"]
    short_day = analysis.analyze(series, day=duty_day.DutyDay(duty_hours=duration / 3600.0))
    assert short_day["life"]["cycles_per_day"] == pytest.approx(cycle_life.life_cycles_per_day(series["pack.soc"]))


def test_efficiency_vs_speed_recovers_the_wheel_over_dc_ratio(synthetic_run, result):
    curve = result["efficiency_vs_speed"]
    np.testing.assert_allclose(curve["efficiency"], synthetic_run.efficiency)
    assert curve["speed_mps"][-1] > 2.4
    assert result["efficiency_peak"] == pytest.approx(synthetic_run.efficiency)


def test_reference_metrics_time_aligned(series):
    ref_t = np.arange(0.5, 190.0, 2.0)
    reference = {"time_s": ref_t, "voltage_v": np.full(ref_t.size, 650.0)}
    out = analysis.analyze(series, reference=reference)
    m = out["reference"]["voltage_v"]
    assert m["mae"] == pytest.approx(10.0) and m["points"] == ref_t.size
    assert m["max_pct_error"] == pytest.approx(100.0 * 10.0 / 650.0)


def test_summary_json_has_the_kpi_keys_at_top_level(result):
    out = analysis.summary_json(result)
    assert set(kpi.KPI_KEYS) - {"wall_time_s"} <= set(out)
    json.dumps(out, allow_nan=False)


def test_summary_json_turns_a_nan_kpi_into_null(result):
    # A run with no qualifying motoring sample has a NaN efficiency KPI; JSON has no NaN.
    nan_kpis = {**result["kpis"], "peak_propulsion_efficiency": float("nan")}
    out = analysis.summary_json({**result, "kpis": nan_kpis})
    assert out["peak_propulsion_efficiency"] is None
    json.dumps(out, allow_nan=False)


def test_missing_signal_is_named(series):
    broken = {k: v for k, v in series.items() if k != "pack.soc_estimated"}
    with pytest.raises(analysis.SeriesError, match="series has no pack.soc_estimated"):
        analysis.analyze(broken)


def test_single_sample_is_an_error(series):
    with pytest.raises(analysis.SeriesError, match="1 sample"):
        analysis.analyze({k: v[:1] for k, v in series.items()})
