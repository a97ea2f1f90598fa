"""The study's judgement of its rows: feasibility, designs over scenarios, the Pareto front, the
report and the results file."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from raps_study import ranking, study_report, results
from raps_study import checks as study_checks
from raps_study import study as study_mod

STUDY = """
study:
  name: judged
  vehicle: apla100e
  variants:
    grid:
      chopper.resistance_ohm: [5.45, 8.83]
      mission.gradient_permille: [-35, 35]
  scenarios: [mission.gradient_permille]
  objective: {kpi: energy_consumed_kwh, sense: min}
  constraints:
    - {kpi: dod_reached, max: 0.5}
  report:
    pareto: {x: energy_consumed_kwh, x_sense: min, y: soc_min, y_sense: max}
    heatmaps: [{x: chopper.resistance_ohm, y: mission.gradient_permille, kpi: energy_consumed_kwh}]
    distributions: [energy_consumed_kwh]
"""


@pytest.fixture
def judged(tmp_path) -> study_mod.Study:
    path = tmp_path / "judged.yaml"
    path.write_text(STUDY)
    return study_checks.load(str(path))


def row(variant: int, r: float, g: float, energy: float, dod: float, status: str = "ok") -> dict:
    return {"variant": variant, "chopper.resistance_ohm": r, "mission.gradient_permille": g, "status": status,
            "error": "" if status == "ok" else "boom", "energy_consumed_kwh": energy, "dod_reached": dod,
            "soc_min": 1.0 - dod}


def test_pareto_front_is_the_set_of_non_dominated_points():
    points = [(1.0, 1.0), (2.0, 3.0), (3.0, 2.0), (4.0, 4.0), (2.0, 1.0), (5.0, 4.0)]
    # min x, max y: (1,1) cheapest, (2,3) better y, (4,4) best y; (3,2), (2,1), (5,4) are dominated.
    assert ranking.pareto_front(points, "min", "max") == [0, 1, 3]
    assert ranking.pareto_front(points, "max", "max") == [5]
    assert ranking.pareto_front(points, "min", "min") == [0]


def test_a_design_is_judged_by_its_worst_scenario(judged):
    rows = [row(0, 5.45, -35, 1.0, 0.1), row(1, 5.45, 35, 9.0, 0.4),
            row(2, 8.83, -35, 0.5, 0.1), row(3, 8.83, 35, 8.0, 0.6)]
    designs = ranking.candidates(judged, rows)
    assert [[r["variant"] for r in c.rows] for c in designs] == [[0, 1], [2, 3]]
    assert [c.objective for c in designs] == [9.0, 8.0]
    # The cheaper design violates the DOD limit at +35: the optimum is the other one.
    assert not designs[1].feasible and "mission.gradient_permille = 35" in designs[1].violations[0]
    best = ranking.optimum(judged, rows)
    assert best is not None and best.variant == 1 and best.objective == 9.0
    rows[1] = row(1, 5.45, 35, math.nan, 0.4, status="error")
    assert ranking.optimum(judged, rows) is None


def test_report_names_the_optimum_the_figures_and_every_failure(judged, tmp_path):
    rows = [row(0, 5.45, -35, 1.0, 0.1), row(1, 5.45, 35, 9.0, 0.4),
            row(2, 8.83, -35, 0.5, 0.1, status="lost")]
    path = study_report.write(judged, rows, tmp_path, {"engine": "inprocess", "cluster": "test", "wall_time_s": 1.0})
    text = path.read_text()
    assert "**chopper.resistance_ohm = 5.45 (variants 0, 1)**" in text
    assert "| 35 | 9 | 0.4 |" in text                      # the deciding scenario's figures
    assert "| 2 | chopper.resistance_ohm = 8.83, mission.gradient_permille = -35 | lost | boom |" in text
    for png in ("pareto.png", "heatmap_0_energy_consumed_kwh.png", "distribution_energy_consumed_kwh.png"):
        assert (tmp_path / png).stat().st_size > 0
    summary = study_report.summary_text(judged, rows)
    assert "3 variants: 2 ok, 0 error, 1 lost" in summary and "variant 2 lost: boom" in summary


def test_results_keep_mixed_columns_nulls_and_metadata(tmp_path):
    rows = [{"variant": 0, "a": 1, "b": True, "c": "x", "d": 1.5, "e": 1},
            {"variant": 1, "a": 2, "b": None, "c": None, "d": math.nan, "e": "two"}]
    path = results.write_parquet(rows, tmp_path / "r.parquet", ["variant", "a", "b", "c", "d", "e"],
                                 metadata={"study": "t"})
    back = results.read_parquet(path)
    assert back[0] == {"variant": 0, "a": 1, "b": True, "c": "x", "d": 1.5, "e": "1"}
    assert back[1]["b"] is None and back[1]["c"] is None and math.isnan(back[1]["d"]) and back[1]["e"] == '"two"'
    import pyarrow.parquet as pq
    assert pq.read_schema(path).metadata[b"study"] == b"t"


def test_journal_skips_a_line_cut_short(tmp_path):
    journal = results.Journal(tmp_path / "rows.jsonl")
    journal.append({"variant": 0, "status": "ok", "config_hash": "h0", "engine": "inprocess", "x": math.nan})
    journal.close()
    with (tmp_path / "rows.jsonl").open("a") as f:
        f.write('{"variant": 1, "x"')
    rows = results.read_journal(tmp_path / "rows.jsonl")
    assert len(rows) == 1 and rows[0]["variant"] == 0 and math.isnan(rows[0]["x"])


def test_service_costs_and_dod_verdict_from_the_engine_kpis():
    from raps_study.service import derived
    kpis = {"vehicle": "service_van", "wall_time_s": 4.0, "pack_cost_5y_usd": 1110.0, "fuel_saved_5y_usd": 4778.0,
            "five_year": {"plug_in_cost_5y_usd": 199.0, "dod_reached": 0.75, "dod_limit": 0.8}}
    out = derived(kpis)
    assert out["raps_cost_5y_usd"] == pytest.approx(1309.0)
    assert out["cost_5y_usd"] == pytest.approx(1309.0 - 4778.0)
    assert out["dod_ok"] is True and "vehicle" not in out and out["engine_wall_time_s"] == 4.0
    unknown_life = derived(dict(kpis, pack_cost_5y_usd=None))
    assert unknown_life["raps_cost_5y_usd"] is None and unknown_life["cost_5y_usd"] is None
