"""A study folder damaged or cut short is named, repaired or rebuilt,
never a traceback; a scheduler that is not one is said at once."""
from __future__ import annotations

import json
import math
import os
import signal
import time

import pytest

import ros_helpers
from raps_study import results

ROW = {"status": "ok", "config_hash": "h", "engine": "inprocess"}


def _row(i: int, **extra) -> dict:
    return {"variant": i, **ROW, "config_hash": f"h{i}", **extra}


def test_a_torn_last_line_is_cut_off_before_the_next_row_is_appended(tmp_path):
    path = tmp_path / results.JOURNAL
    journal = results.Journal(path)
    journal.append(_row(0, x=math.nan))
    journal.close()
    with path.open("a") as f:
        f.write('{"variant": 1, "status": "o')            # a kill mid-write
    journal = results.Journal(path)
    journal.append(_row(2))
    journal.close()
    assert [r["variant"] for r in results.read_journal(path)] == [0, 2]
    assert path.read_text().count("\n") == 2


def test_a_whole_last_row_without_its_newline_is_kept(tmp_path):
    path = tmp_path / results.JOURNAL
    path.write_text(json.dumps(_row(0)) + "\n" + json.dumps(_row(1)))
    assert [r["variant"] for r in results.read_journal(path)] == [0, 1]
    journal = results.Journal(path)
    journal.append(_row(2))
    journal.close()
    assert [r["variant"] for r in results.read_journal(path)] == [0, 1, 2]


@pytest.mark.parametrize("line, what", [(b"42", "a JSON int"), (b"\xff\xfe", "byte 0 is not UTF-8"),
                                        (b'{"variant": 3}', "a mapping without status"), (b"[1", "not JSON")])
def test_a_damaged_journal_line_is_named_with_what_to_do(tmp_path, line, what):
    path = tmp_path / results.JOURNAL
    path.write_bytes(json.dumps(_row(0)).encode() + b"\n" + line + b"\n" + json.dumps(_row(1)).encode() + b"\n")
    with pytest.raises(results.DamagedResults, match=f"line 2 is not a row of a study \\({what}"):
        results.read_journal(path)


def test_a_damaged_results_file_is_named(tmp_path):
    path = tmp_path / results.RESULTS
    path.write_bytes(os.urandom(3000))
    with pytest.raises(results.DamagedResults, match="not a readable results file.*--resume rebuilds it"):
        results.read_parquet(path)


def _study(tmp_path, write_study, distance_m=30.0, n=4):
    mission = {"name": "short", "phases": [{"kind": "traction", "name": "run", "speed_mps": 2.5,
                                            "distance_m": distance_m},
                                           {"kind": "equipment", "name": "deploy", "duration_s": 10.0}]}
    return write_study(tmp_path / "tiny.yaml", {"grid": {"mission.gradient_permille": list(range(n))}},
                       mission=mission)


def _one_line_exit_2(completed):
    assert completed.returncode == 2, completed.stderr
    assert "Traceback" not in completed.stderr
    assert len(completed.stderr.strip().splitlines()) == 1, completed.stderr
    return completed.stderr


@pytest.mark.cluster
def test_damaged_study_folders_are_named_and_resume_rebuilds_results(tmp_path, write_study, study_command):
    path = _study(tmp_path, write_study)
    out = tmp_path / "out"
    first = ros_helpers.run(study_command(str(path), "--out", str(out), "--workers", "1"), timeout_s=180.0)
    assert first.returncode == 0, first.stderr
    good = (out / results.JOURNAL).read_bytes()
    (out / results.RESULTS).write_bytes(os.urandom(3000))
    again = ros_helpers.run(study_command(str(path), "--out", str(out), "--workers", "1"), timeout_s=180.0)
    assert "pass --resume" in _one_line_exit_2(again)
    resumed = ros_helpers.run(study_command(str(path), "--out", str(out), "--workers", "1", "--resume"),
                              timeout_s=180.0)
    assert resumed.returncode == 0 and "Traceback" not in resumed.stderr, resumed.stderr
    assert "4 resumed" in resumed.stdout
    assert [r["variant"] for r in results.read_parquet(out / results.RESULTS)] == [0, 1, 2, 3]
    for damage in (b"42\n", b"\xff\xfe\n"):
        (out / results.JOURNAL).write_bytes(good + damage)
        damaged = ros_helpers.run(study_command(str(path), "--out", str(out), "--resume"), timeout_s=180.0)
        assert "rows.jsonl: line 5 is not a row" in _one_line_exit_2(damaged)


@pytest.mark.parametrize("address, words", [("garbage://x", "is not a Dask scheduler address"),
                                            ("tcp://127.0.0.1:1", "cannot connect to the Dask scheduler")])
def test_a_scheduler_that_is_not_there_is_said_at_once(tmp_path, write_study, study_command, address, words):
    path = _study(tmp_path, write_study)
    completed = ros_helpers.run(study_command(str(path), "--out", str(tmp_path / "o"), "--scheduler", address),
                                timeout_s=120.0)
    assert words in _one_line_exit_2(completed)
    assert not (tmp_path / "o").exists()


def test_connecting_gives_up_within_its_timeout():
    from raps_study import runner
    start = time.monotonic()
    with pytest.raises(runner.RunnerError, match="Connection refused"):
        runner.open_client("tcp://127.0.0.1:1", None)
    assert time.monotonic() - start < runner.CONNECT_TIMEOUT_S + 2.0   # not Client's own 20 s timeout


@pytest.mark.cluster
@pytest.mark.parametrize("signum, code, said, status", [
    (signal.SIGTERM, 128 + signal.SIGTERM, "terminated (SIGTERM)", "terminated (SIGTERM)"),
    (signal.SIGINT, 130, "interrupted (Ctrl-C)", "interrupted")])
def test_a_signal_writes_results_and_the_final_status(tmp_path, write_study, study_command, signum, code, said,
                                                      status):
    path = _study(tmp_path, write_study, distance_m=1200.0, n=8)
    out = tmp_path / "out"
    with ros_helpers.started(study_command(str(path), "--out", str(out), "--workers", "1"),
                             env=ros_helpers.built_environment()) as study:
        deadline = time.monotonic() + 180.0
        while not (out / results.JOURNAL).exists() or not (out / results.JOURNAL).read_text().strip():
            assert study.poll() is None, study.communicate()
            assert time.monotonic() < deadline, "no row within 180 s"
            time.sleep(0.1)
        # To the process group, as a terminal's Ctrl-C and most process managers do: the Dask worker
        # processes get it too.
        os.killpg(study.pid, signum)
        _, stderr = study.communicate(timeout=120.0)
    assert study.returncode == code, stderr
    assert "Traceback" not in stderr and f"{said}; the rows so far are in" in stderr and "--resume" in stderr
    rows = results.read_parquet(out / results.RESULTS)
    assert 1 <= len(rows) < 8
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == status and manifest["variants"]["ok"] == len(rows)
    assert all(r["status"] == "ok" for r in rows)


@pytest.mark.cluster
def test_a_termination_request_from_another_thread_stops_the_run_and_keeps_its_rows(tmp_path, write_study):
    import threading
    from raps_study import runner
    from raps_study import checks as study_checks
    study = study_checks.load(str(_study(tmp_path, write_study, distance_m=1200.0, n=8)))
    out = tmp_path / "out"

    stop = runner.StopRequest()

    def request_after_the_first_row():
        deadline = time.monotonic() + 180.0
        while time.monotonic() < deadline:
            if (out / results.JOURNAL).exists() and (out / results.JOURNAL).read_text().strip():
                stop.request(runner.STOP_CTRL_C)
                stop.request(runner.STOP_SIGTERM)      # the first reason is kept
                return
            time.sleep(0.05)

    watcher = threading.Thread(target=request_after_the_first_row, daemon=True)
    watcher.start()
    with pytest.raises(runner.Terminated, match="interrupted"):
        runner.run_study(study, out, workers=1, progress=False, stop=stop)
    watcher.join()
    rows = results.read_parquet(out / results.RESULTS)
    assert 1 <= len(rows) < 8 and all(r["status"] == "ok" for r in rows)
    assert json.loads((out / "manifest.json").read_text())["status"] == "interrupted"
