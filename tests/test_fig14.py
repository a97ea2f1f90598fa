"""Seed 002 Fig. 14 against the APLA100-E's 40-minute cycle (in process, ~0.3 s): every value the seed
lets us read (one, from its text) compared, the trend it states checked, and the headline named."""
import math

import pytest

from raps_analysis import analysis_report, fig14


@pytest.fixture(scope="module")
def compared():
    from raps_bringup.run import inprocess_engine, run_inputs
    inputs = run_inputs.load(None, None)
    series, _ = inprocess_engine.simulate(inputs.config, inputs.mission, inputs.step_s)
    return fig14.compare(series)


def test_every_readable_point_is_compared(compared):
    """One point: 86.7 % at 9 km/h (text). Ours at 9 km/h: 64.4 % at steady speed (bin and peak 64.5 %),
    67.6 % over all intervals of the bin, 88.8 % for the best single (accelerating) interval."""
    (row,) = compared["rows"]
    assert (row["speed_kmh"], row["seed"]) == (9.0, 0.867) and row["source"].startswith("text")
    assert row["steady_bin"] == pytest.approx(0.644, abs=0.005)
    assert row["steady_peak"] == pytest.approx(0.645, abs=0.005)
    assert row["all_bin"] == pytest.approx(0.676, abs=0.005)
    assert row["transient_peak"] == pytest.approx(0.888, abs=0.005)
    # The steady-speed curve is what the seed's cruise figure is set against: 22 points below it.
    assert row["seed"] - row["steady_bin"] > 0.2


def test_the_text_s_trend_is_checked(compared):
    """Lowest at low speed: holds (0.5 km/h). Highest at the maximum speed: does not (ours at 7.7 km/h,
    accelerating; at 9 km/h cruise the wheel takes ~1.7 kW and the drive's fixed losses weigh)."""
    assert compared["trend_holds"] and compared["trend_lowest_kmh"] < 1.0
    assert not compared["highest_at_top_speed"] and 7.0 < compared["highest_kmh"] < 8.5


def test_the_report_names_both_peaks_and_what_cannot_be_read(compared):
    text = "\n".join(fig14.report_lines(compared))
    assert "86.7 %" in text and "64.4 %" in text and "88.8 %" in text and "Not readable" in text
    assert "transient" in analysis_report.KPI_MEANING["peak_propulsion_efficiency"]
    assert "steady-speed" in analysis_report.KPI_MEANING["propulsion_efficiency_steady_peak"]
    assert all(math.isfinite(v) for v in compared["curves"]["steady"]["efficiency"])
