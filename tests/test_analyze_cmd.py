"""`raps analyze` (raps_bringup.cli.analyze_cmd): JSON, damaged and unreadable bags, a bag of an older layout.

The series is a short in-process engine run, the bag reader replaced by one returning it; the
older bag is raps_bag's fixture, read for real.
"""
from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import pytest

from raps_analysis import kpi
from raps_bag import bag_reader
from raps_bringup.cli import analyze_cmd
from raps_bringup.run import inprocess_engine

STEP_S = 0.25
OLD_BAG = Path(__file__).resolve().parents[1] / "src" / "raps_bag" / "test" / "fixtures" / "bag_f219bcc"


@pytest.fixture(scope="module")
def series():
    run_series, _ = inprocess_engine.run("work_cycle_40min", step_s=STEP_S)
    return run_series


def _args(bag, **extra) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    analyze_cmd.add_arguments(parser)
    argv = [str(bag), "--json"] + [x for k, v in extra.items() for x in (f"--{k}", str(v))]
    return parser.parse_args(argv)


def test_analyze_cmd_json_last_line(monkeypatch, tmp_path, capsys, series):
    monkeypatch.setattr(bag_reader, "read_series", lambda bag, namespace="": (series, {}))
    assert analyze_cmd.main(_args(tmp_path)) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert json.loads(last)["energy_consumed_kwh"] == pytest.approx(kpi.compute(series, STEP_S)["energy_consumed_kwh"])


def test_damaged_bag_is_reported_and_what_was_read_is_analysed(monkeypatch, tmp_path, capsys, series):
    partial = {k: v[:120] for k, v in series.items()}

    def damaged(bag, namespace=""):
        raise bag_reader.BagReadError(f"{bag}/run_0.mcap: truncated after 120 steps", partial=partial)

    monkeypatch.setattr(bag_reader, "read_series", damaged)
    assert analyze_cmd.main(_args(tmp_path, report=tmp_path / "report.md")) == 1
    captured = capsys.readouterr()
    assert f"{tmp_path}/run_0.mcap: truncated" in captured.err
    assert json.loads(captured.out.strip().splitlines()[-1])["sim_time_s"] == pytest.approx(119 * STEP_S)
    assert "bag damaged, analysed up to the damage" in (tmp_path / "report.md").read_text()


def test_unreadable_bag_exits_1_naming_it(monkeypatch, tmp_path, capsys):
    def unreadable(bag, namespace=""):
        raise bag_reader.BagReadError(f"{bag}: no MCAP file", partial={})

    monkeypatch.setattr(bag_reader, "read_series", unreadable)
    assert analyze_cmd.main(_args(tmp_path)) == 1
    assert f"{tmp_path}: no MCAP file (nothing analysable could be read)" in capsys.readouterr().err


def test_missing_bag_and_bad_reference_are_command_errors(tmp_path):
    with pytest.raises(analyze_cmd.CommandError, match="no such bag"):
        analyze_cmd.main(_args(tmp_path / "absent"))
    bad = tmp_path / "ref.csv"
    bad.write_text("t,soc\n0,1\n1,1\n")
    with pytest.raises(analyze_cmd.CommandError, match="ref.csv: missing column time_s"):
        analyze_cmd.main(_args(tmp_path, reference=bad))


def test_a_recording_that_ends_before_the_mission_finished_is_said_so(monkeypatch, tmp_path, capsys, series):
    """An aborted run's bag is no longer a complete run: exit 3, mission_completed
    false, no life verdict from a part of the mission."""
    cut = {k: v[:914] for k, v in series.items()}
    monkeypatch.setattr(bag_reader, "read_series", lambda bag, namespace="": (cut, {}))
    assert analyze_cmd.main(_args(tmp_path)) == analyze_cmd.EXIT_MISSION_INCOMPLETE
    captured = capsys.readouterr()
    document = json.loads(captured.out.strip().splitlines()[-1])
    assert document["mission_completed"] is False
    assert "before the mission finished" in captured.err and "no life verdict" in captured.err
    args = _args(tmp_path)
    args.json = False
    assert analyze_cmd.main(args) == analyze_cmd.EXIT_MISSION_INCOMPLETE
    text = capsys.readouterr().out
    assert "life verdict: none" in text and "year verdict" not in text


def test_a_complete_recording_says_so(monkeypatch, tmp_path, capsys, series):
    monkeypatch.setattr(bag_reader, "read_series", lambda bag, namespace="": (series, {}))
    assert analyze_cmd.main(_args(tmp_path)) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["mission_completed"] is True


def test_no_matching_namespace_lists_those_the_bag_holds(monkeypatch, tmp_path):
    """A namespaced bag analysed without --namespace names what it holds."""
    def none_here(bag, namespace=""):
        raise bag_reader.BagReadError(f"{bag}: no messages on /drive/state", partial={})

    monkeypatch.setattr(bag_reader, "read_series", none_here)
    monkeypatch.setattr(bag_reader, "list_namespaces", lambda bag: ["/fleet/vehicle_1", "/fleet/vehicle_2"])
    with pytest.raises(analyze_cmd.CommandError,
                       match=r"no vehicle under namespace '\(none\)'; the bag holds: /fleet/vehicle_1, "
                             r"/fleet/vehicle_2 \(choose one with --namespace\)"):
        analyze_cmd.main(_args(tmp_path))


@pytest.mark.parametrize("content, message", [
    ("time_s,soc\n0,\n1,nan\n2,\n", "ref.csv: column soc has fewer than 2 numbers"),
    (b"\x89PNG\r\n\x1a\n\x00\x00binary", "ref.csv: not UTF-8 text"),
    ("time_s,soc\n0,0.9\x00\n1,0.8\n", "ref.csv: not a text CSV (it holds NUL bytes)"),
    ("time_s,soc\n100000,0.9\n100001,0.8\n", "ref.csv: time_s [100000, 100001] s does not overlap the run"),
])
def test_reference_problems_name_the_reference_not_the_bag(monkeypatch, tmp_path, series, content, message):
    """A binary or all-NaN reference CSV is the CSV's fault, one clean error."""
    monkeypatch.setattr(bag_reader, "read_series", lambda bag, namespace="": (series, {}))
    ref = tmp_path / "ref.csv"
    if isinstance(content, bytes):
        ref.write_bytes(content)
    else:
        ref.write_text(content)
    with pytest.raises(analyze_cmd.CommandError) as info:
        analyze_cmd.main(_args(tmp_path, reference=ref))
    assert message in str(info.value)


def test_a_fifo_as_reference_or_config_does_not_block(tmp_path):
    import os
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for option in ("reference", "config"):
        with pytest.raises(analyze_cmd.CommandError, match="not a regular file"):
            analyze_cmd.main(_args(tmp_path, **{option: fifo}))


def test_a_bag_from_before_this_rounds_fields_gives_the_kpis_its_version_reported(tmp_path, capsys):
    assert analyze_cmd.main(_args(OLD_BAG / "bag", report=tmp_path / "report.md")) == 0
    captured = capsys.readouterr()
    now = json.loads(captured.out.strip().splitlines()[-1])
    rows = re.findall(r"^\| (\w+) \| ([-+0-9.e]+) \|", (OLD_BAG / "recorded_kpis.md").read_text(), re.M)
    assert len(rows) >= 15
    for name, value in rows:
        if name.startswith("energy_balance"):               # round-off, ~1e-19
            assert abs(now[name]) < 1e-12, name
        else:                                               # printed with 4 significant digits
            assert now[name] == pytest.approx(float(value), rel=6e-4, abs=1e-12), name
    note = ("the bag predates message fields it is analysed without, at their .msg defaults: "
            "/drive/command direction; /drive/state direction; /power_flow charger_power_w")
    assert captured.err.strip() == f"raps analyze: note: {note}"
    assert note in (tmp_path / "report.md").read_text()
