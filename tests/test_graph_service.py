"""The seed-000 service van's day through its node graph gives the in-process engine's numbers.

A short day (two UDDS legs around one 5-minute work site, ~3 000 steps) through the graph
(raps_core.graph.SERVICE: cycle vehicle, powertrain, raps_bms battery, supervisor), recorded to a bag,
read back: the KPIs equal the in-process engine's (the issue asks 0.1 %; they are the same numbers, as
the series are), and the energy balance closes. ``raps run --vehicle service_van --config <short day>``.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

import graph_testing as gt
from raps_analysis.kpi import json_ready
from raps_bag import bag_reader
from raps_bringup.graph.graph_config import vehicle_topic
from raps_core import graph

from raps_service import service_engine, service_kpi
from raps_service.service_config import config_path, load_config
from raps_service.service_day import build_day

SHORT_DAY = {"work_sites": 1, "stop_duration_s": 300.0}


@pytest.fixture(scope="module")
def van_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("service_graph")
    document = yaml.safe_load(config_path("service_van").read_text())
    document["/**"]["ros__parameters"]["day"].update(SHORT_DAY)
    config = tmp / "service_van_short.yaml"
    config.write_text(yaml.safe_dump(document, sort_keys=False))
    out = tmp / "run"
    completed = gt.run_raps(["--vehicle", "service_van", "--config", str(config), "--out", str(out),
                             "--json"], test_index=50, timeout_s=120.0)
    assert completed.returncode == 0, completed.stderr[-3000:]
    return config, out, gt.last_json(completed.stdout)


def test_graph_kpis_equal_inprocess_kpis(van_run):
    config, _, kpis = van_run
    _, inprocess = service_engine.run(config=load_config(config))
    assert set(service_kpi.REQUIRED_KEYS) <= set(kpis)
    for key, value in inprocess.items():
        if key == "wall_time_s" or isinstance(value, dict):
            continue
        if isinstance(value, float) and math.isnan(value):
            assert kpis[key] is None, key
        elif isinstance(value, str):
            assert kpis[key] == value, key
        else:
            assert kpis[key] == pytest.approx(value, rel=1e-3, abs=1e-9), key
            assert kpis[key] == value, key          # not just close: the same numbers
    assert kpis["five_year"] == json_ready(inprocess["five_year"])
    assert abs(kpis["energy_balance_error_kwh"]) <= service_kpi.BALANCE_TOLERANCE * kpis["energy_throughput_kwh"]
    assert kpis["fuel_kg"] < kpis["baseline_fuel_kg"] and kpis["idle_hours_avoided"] == pytest.approx(300.0 / 3600)


def test_the_bag_holds_the_day_and_its_series_are_the_engine_s(van_run):
    from raps_bringup.graph import service_series
    config, out, kpis = van_run
    cfg = load_config(config)
    day = build_day(cfg.params["day"], cfg.step_s)
    assert kpis["bag"] == str(out / "bag") and (out / "report.md").is_file()
    assert (out / "parameters.yaml").is_file()
    series, meta = service_series.read(out / "bag", "", day)
    counts = meta["message_counts"]
    for topic in graph.SERVICE.topics:
        assert counts[vehicle_topic("", topic.name)] == day.steps + 1, topic.name
    assert counts["/diagnostics"] == 4 * (int(day.duration_s) + 1)     # four nodes at 1 Hz of sim time
    phases = bag_reader.read_messages(out / "bag", ["/mission/phase"])
    assert len(phases) == day.steps + 1
    reference = service_engine.simulate(cfg, day=day)
    for key, values in reference.items():
        np.testing.assert_array_equal(series[key], values, err_msg=key)


def test_analyze_of_the_service_bag_gives_the_run_s_kpis(van_run, tmp_path, capsys):
    from raps_bringup.cli import main as cli
    config, out, kpis = van_run
    status = cli.main(["analyze", str(out / "bag"), "--vehicle", "service_van", "--config", str(config),
                       "--report", str(tmp_path / "report.md"), "--json"])
    assert status == 0
    analysed = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (tmp_path / "report.md").is_file()
    for key, value in kpis.items():
        if key in ("wall_time_s", "bag"):
            continue
        assert analysed[key] == value, key
    assert analysed["mission_completed"] is True


def test_size_and_run_of_a_service_vehicle_take_set(capsys, monkeypatch):
    """`raps size --vehicle` prints the pack table and takes --set. One pack unit at one size shows the
    table (every unit and size takes the same code path; all of them cost a minute of service days)."""
    import functools
    from raps_bringup.cli import main as cli
    from raps_service import pack_study
    every_pack = pack_study.load_packs
    monkeypatch.setattr(pack_study, "load_packs", lambda: every_pack()[:1])
    monkeypatch.setattr(pack_study, "study", functools.partial(pack_study.study, energies_kwh=(1.5,)))
    assert cli.main(["size", "--vehicle", "service_van", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out.strip().splitlines()[-1])["packs"]
    assert [row["pack"] for row in rows] == [every_pack()[0].name]
    assert all(row["parallel_rows"] >= 1 and abs(row["energy_balance_error_kwh"]) < 1e-6 for row in rows), rows
    assert cli.main(["size", "--vehicle", "service_van", "--set", "ees.parallel_rows=0"]) == 2
    assert "ees.parallel_rows = 0" in capsys.readouterr().err
