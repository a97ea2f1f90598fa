"""Seed 002 Fig. 14 / eq. 26: every value the seed lets us read (one, from its text) compared with the
quantity its test measured (motor shaft / DC power) and with wheel / DC, where the DC power goes, the
trend it states checked, and the KPIs named. A synthetic series (exact ratios), the 40-minute cycle
and the seed's 20 m test track in process (~0.4 s together), no graph."""
import dataclasses
import math

import numpy as np
import pytest

from raps_analysis import analysis_report, fig14, kpi
from raps_plant.drive_params import DriveParams

SHAFT, WHEEL, MOTOR, INVERTER = 0.90, 0.85, 0.06, 0.04     # of the DC power, motoring (sum 1)


@pytest.fixture(scope="module")
def synthetic(synthetic_run):
    """conftest's start, cruise and stop with shaft power and losses: shaft/DC 0.90, wheel/DC 0.85."""
    s = synthetic_run.series()
    motoring = s["drive_state.mode"] == 1
    dc = s["drive_state.dc_power_w"]
    s["drive_state.shaft_power_w"] = np.where(motoring, SHAFT * dc, 0.0)
    s["drive_state.gearbox_loss_w"] = np.where(motoring, (SHAFT - WHEEL) * dc, 0.0)
    s["drive_state.motor_loss_w"] = np.where(motoring, MOTOR * dc, 0.0)
    s["drive_state.inverter_loss_w"] = np.where(motoring, INVERTER * dc, 0.0)
    return s


def _run(mission):
    from raps_bringup.run import inprocess_engine, run_inputs
    inputs = run_inputs.load(None, mission)
    series, _ = inprocess_engine.simulate(inputs.config, inputs.mission, inputs.step_s)
    return series, kpi.compute(series, inputs.step_s), fig14.compare(series)


@pytest.fixture(scope="module")
def cycle():
    return _run("work_cycle_40min")


@pytest.fixture(scope="module")
def track():
    return _run("seed002_test_track")


def test_eq26_is_shaft_over_dc_and_the_loss_table_splits_the_dc_power(synthetic, synthetic_run):
    k = kpi.compute(synthetic, synthetic_run.dt_s)
    assert k["propulsion_efficiency_eq26_peak"] == pytest.approx(SHAFT)
    assert k["propulsion_efficiency_eq26_steady_peak"] == pytest.approx(SHAFT)
    assert k["peak_propulsion_efficiency"] == pytest.approx(WHEEL)
    c = fig14.compare(synthetic)
    assert all(e == pytest.approx(SHAFT) for e in c["curves"]["eq26_all"]["efficiency"])
    assert all(e == pytest.approx(WHEEL) for e in c["curves"]["all"]["efficiency"])
    assert c["curves"]["eq26_all"]["speed_mps"][-1] == pytest.approx(2.5)     # 9 km/h is a bin's centre
    (row,) = c["rows"]
    cruise = row["losses"]["steady"]
    assert cruise["dc_power_w"] == pytest.approx(5e3) and cruise["aux_w"] == pytest.approx(synthetic_run.aux_w)
    assert [cruise[key] / 5e3 for _, key in fig14.LOSS_TERMS] == pytest.approx([WHEEL, SHAFT - WHEEL, MOTOR, INVERTER])
    assert cruise["shaft_over_pack_with_aux"] == pytest.approx(SHAFT * 5e3 / (5e3 + synthetic_run.aux_w))


def test_a_series_without_shaft_power_has_no_eq26_figure(synthetic_run):
    s = synthetic_run.series()
    del s["drive_state.shaft_power_w"]
    k = kpi.compute(s, synthetic_run.dt_s)
    assert math.isnan(k["propulsion_efficiency_eq26_peak"]) and k["peak_propulsion_efficiency"] == pytest.approx(0.85)
    assert "n/a" in "\n".join(fig14.report_lines(fig14.compare(s)))


def test_the_cycle_at_9_kmh_cruise_and_accelerating(cycle):
    """work_cycle_40min (132 m runs, mostly cruise): at 9 km/h cruise shaft/DC 67.6 % (wheel/DC 64.2 %);
    the accelerating intervals of the bin 93.4 % (88.8 %); the best interval 93.5 % (88.8 %)."""
    _, k, c = cycle
    (row,) = c["rows"]
    assert (row["speed_kmh"], row["seed"]) == (9.0, 0.867) and row["source"].startswith("text")
    assert row["eq26_steady_bin"] == pytest.approx(0.676, abs=0.005)
    assert row["steady_bin"] == pytest.approx(0.642, abs=0.005)
    assert row["eq26_accelerating_bin"] == pytest.approx(0.934, abs=0.005)
    assert row["accelerating_bin"] == pytest.approx(0.888, abs=0.005)
    assert k["propulsion_efficiency_eq26_steady_peak"] == pytest.approx(0.679, abs=0.005)
    assert k["propulsion_efficiency_eq26_peak"] == pytest.approx(0.935, abs=0.005)
    assert k["propulsion_efficiency_steady_peak"] == pytest.approx(0.645, abs=0.005)
    assert k["peak_propulsion_efficiency"] == pytest.approx(0.888, abs=0.005)


def test_where_the_dc_power_goes_at_9_kmh(cycle):
    """Cruise: 2.53 kW DC = wheel 1.62 kW (64 %) + motor 586 W (23 %, all but ~2 W speed-dependent) +
    inverter 234 W (9 %, 214 W standby) + gearbox 85 W (3 %). End of the acceleration: 18.1 kW DC,
    motor 4.3 %, inverter 2.3 %, gearbox 4.7 %."""
    _, _, c = cycle
    cruise, accel = c["rows"][0]["losses"]["steady"], c["rows"][0]["losses"]["accelerating"]
    assert cruise["dc_power_w"] == pytest.approx(2530, rel=0.02)
    assert cruise["motor_loss_w"] == pytest.approx(586, rel=0.02)
    assert cruise["inverter_loss_w"] == pytest.approx(234, rel=0.02)
    assert cruise["gearbox_loss_w"] == pytest.approx(85, rel=0.05)
    total = sum(cruise[key] for _, key in fig14.LOSS_TERMS)
    assert total == pytest.approx(cruise["dc_power_w"], rel=1e-9)           # the account closes
    assert accel["motor_loss_w"] / accel["dc_power_w"] == pytest.approx(0.043, abs=0.003)
    assert accel["shaft_over_pack_with_aux"] == pytest.approx(0.846, abs=0.005)


def test_on_the_seeds_20_m_track_the_text_s_trend_holds(track):
    """seed002_test_track: lowest at low speed, the best interval (93.5 %) at 9 km/h; the 9 km/h bin over
    all intervals 88.5 % (ending accelerations and ~2 m of cruise)."""
    series, k, c = track
    assert float(np.max(series["odometry.speed_mps"])) == pytest.approx(2.5, abs=0.03)
    assert c["trend_holds"] and c["trend_lowest_kmh"] < 1.0
    assert c["highest_at_top_speed"] and c["highest_kmh"] == pytest.approx(9.0, abs=0.5)
    (row,) = c["rows"]
    assert row["eq26_all_bin"] == pytest.approx(0.885, abs=0.005)
    assert k["propulsion_efficiency_eq26_peak"] == pytest.approx(0.935, abs=0.005)
    eq26 = c["curves"]["eq26_accelerating"]["efficiency"]
    assert eq26 == sorted(eq26)                                             # rises with speed throughout


def test_the_cruise_reading_would_need_a_drive_without_light_load_losses(cycle):
    """For 86.7 % shaft/DC at the cruise's ~1.71 kW shaft the motor and inverter may lose 262 W. Our motor
    alone loses (1 − copper share)·899 W at 2 094 rpm whatever the torque: under 262 W only with a copper
    share ≥ 0.71, and then with an inverter that has no standby loss (ours 214 W): no loss split of the
    seed's one design point (eq. 18) gives 86.7 % at cruise with a real inverter."""
    _, _, c = cycle
    cruise = c["rows"][0]["losses"]["steady"]
    allowed_w = cruise["shaft_w"] * (1.0 / 0.867 - 1.0)
    assert allowed_w == pytest.approx(262, rel=0.02)
    p = DriveParams()
    omega = p.motor_calibration_speed_radps
    for share in (0.35, 0.5, 0.7):
        q = dataclasses.replace(p, motor_copper_loss_share=share, motor_iron_loss_share=(1 - share) / 2,
                                motor_mechanical_loss_share=(1 - share) / 2)
        assert q.motor_losses.loss_w(0.0, omega) > allowed_w
    assert p.inverter_losses.loss_w(0.0) == pytest.approx(214, rel=0.01)


def test_the_report_names_each_ratio_and_what_cannot_be_read(cycle):
    _, _, c = cycle
    text = "\n".join(fig14.report_lines(c))
    for figure in ("86.7 %", "67.6 %", "93.4 %", "64.2 %", "88.8 %", "Not readable", "20 m", "seed002_test_track",
                   "propulsion_efficiency_eq26_peak"):
        assert figure in text, figure
    assert "shaft / DC" in analysis_report.KPI_MEANING["propulsion_efficiency_eq26_peak"]
    assert "wheel / DC" in analysis_report.KPI_MEANING["peak_propulsion_efficiency"]
    assert "steady-speed" in analysis_report.KPI_MEANING["propulsion_efficiency_steady_peak"]
    assert all(math.isfinite(v) for v in c["curves"]["eq26_steady"]["efficiency"])
