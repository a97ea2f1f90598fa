"""raps run's progress line, on a terminal only."""
from __future__ import annotations


def test_the_progress_line_is_for_a_terminal_only():
    import io
    from raps_bringup.graph.progress import ProgressLine

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    quiet, tty = io.StringIO(), Terminal()
    for stream in (quiet, tty):
        line = ProgressLine(600.0, stream)
        line.update(1.0, 1.0)           # a short run says nothing
        line.update(100.0, 4.0)
        line.finish()
    assert quiet.getvalue() == ""
    assert "t = 100 s simulated, 25 x real time, about 20 s left" in tty.getvalue()


def test_the_nominal_duration_counts_timed_phases_and_each_run_at_its_speed():
    from raps_bringup.graph.progress import nominal_duration_s
    from raps_controller.mission import mission_from_mapping
    mission = mission_from_mapping({"mission": {"name": "m", "phases": [
        {"kind": "traction", "name": "run", "speed_mps": 2.5, "distance_m": 30.0},
        {"kind": "work_stop", "name": "work", "duration_s": 10.0}]}})
    assert nominal_duration_s(mission) == 10.0 + 30.0 / 2.5
    assert nominal_duration_s(object()) is None
