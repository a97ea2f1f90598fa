"""Plots (seed 002 Figs. 11-17 kinds) and the Markdown report that embeds them."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from raps_analysis import analysis, analysis_plots, analysis_report, sizing
from raps_core.share import vehicle_config

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
CONFIG = vehicle_config("apla100e")


@pytest.fixture(scope="module")
def run(synthetic_run):
    series = synthetic_run.series()
    t = np.arange(0.0, 199.0, 1.0)
    energy = np.interp(t, series["time_s"], analysis.traces(series)["energy_kwh"])
    reference = {"time_s": t, "energy_kwh": 1.02 * energy, "voltage_v": np.full(t.size, 655.0)}
    return series, reference, analysis.analyze(series, reference=reference)


@pytest.fixture(scope="module")
def written(run, tmp_path_factory):
    series, reference, result = run
    out = tmp_path_factory.mktemp("run")
    pngs = analysis_plots.plot_all(series, result, out / "plots", reference)
    path = analysis_report.write_report(out / "report.md", result, pngs, sizing.size_from_file(CONFIG))
    return pngs, path


def test_every_plot_is_a_png(written):
    pngs, _ = written
    assert set(pngs) == {"speed_torque_power", "cumulative_energy", "reference_errors", "efficiency_speed",
                         "soc", "voltage_current"}
    for path in pngs.values():
        assert path.read_bytes()[:8] == PNG_MAGIC


def test_no_error_plot_without_reference(run, tmp_path):
    series, _, _ = run
    pngs = analysis_plots.plot_all(series, analysis.analyze(series), tmp_path)
    assert "reference_errors" not in pngs


def test_report_embeds_the_plots_by_relative_path(written):
    pngs, path = written
    text = path.read_text()
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert sorted(links) == sorted(f"plots/{p.name}" for p in pngs.values())
    for link in links:
        assert (path.parent / link).is_file()


def test_report_holds_kpis_errors_sizing_and_seed_notes(written):
    text = written[1].read_text()
    assert "| energy_consumed_kwh |" in text
    assert "## Against the reference (seed 002 Tables 7-8)" in text
    assert "| energy_kwh |" in text and "| voltage_v |" in text
    assert "P_EM, motor power (eq. 15) [kW] | 21.57" in text
    assert "swaps the two resistances" in text
    assert "5-year verdict | passes" in text


def test_write_run_report_is_the_whole_chain(tmp_path, synthetic_run):
    path = analysis_report.write_run_report(tmp_path, synthetic_run.series(), co2_kg_per_kg_fuel=3.16, config=CONFIG)
    assert path == tmp_path / "report.md"
    assert (tmp_path / "plots" / "speed_torque_power.png").is_file()
    assert "## Sizing (seed 002 eq. 14-25)" in path.read_text()


def test_plots_name_a_missing_signal(tmp_path, synthetic_run):
    series = {k: v for k, v in synthetic_run.series().items() if k != "drive_state.torque_nm"}
    with pytest.raises(analysis.SeriesError, match="drive_state.torque_nm"):
        analysis_plots.plot_all(series, analysis.analyze(series), tmp_path)


def test_the_energy_flows_end_at_the_kpis_of_the_audit(run):
    """The cumulative energy plot's flows are the KPIs' (kpi.py), sample for sample summed."""
    from raps_analysis import kpi
    series, _, _ = run
    k = kpi.compute(series, analysis.step_s(series["time_s"]))
    flows = {name: values[-1] for name, values in analysis_plots.energy_flows_kwh(series).items()}
    assert flows["traction (drive DC, motoring)"] == pytest.approx(k["energy_traction_kwh"])
    assert flows["auxiliaries + equipment"] == pytest.approx(k["energy_aux_kwh"])
    assert flows["regeneration (drive returned)"] == pytest.approx(k["energy_regen_generated_kwh"])
    assert flows["braking chopper"] == pytest.approx(k["energy_chopper_kwh"])
    assert flows["genset to bus"] == pytest.approx(k["energy_genset_kwh"])
    assert flows["charger to bus"] == pytest.approx(k["energy_charger_kwh"])


def test_the_efficiency_plot_marks_the_kpis_two_peaks(run):
    """The plot's transient and steady-speed peaks are the KPIs' (plot and headline agree)."""
    from raps_analysis import kpi
    series, _, _ = run
    k = kpi.compute(series, analysis.step_s(series["time_s"]))
    peaks = analysis_plots.efficiency_peaks(series)
    assert peaks["transient"][0] == k["peak_propulsion_efficiency"]
    assert np.isnan(k["propulsion_efficiency_steady_peak"]) or \
        peaks["steady"][0] == k["propulsion_efficiency_steady_peak"]


def test_phases_are_shaded_one_band_every_other_phase(run):
    import matplotlib.pyplot as plt
    series, _, _ = run
    phased = dict(series, **{"mission_phase.index": (np.asarray(series["time_s"]) // 50.0).astype(int)})
    fig, ax = plt.subplots()
    n = analysis_plots.shade_phases(ax, phased)
    assert n == len(np.unique(phased["mission_phase.index"])) >= 3
    assert len(ax.patches) == n // 2
    plt.close(fig)

