"""A mission from its name or file to the checked mission of a run (raps_controller.mission_file):
bounded before it is built, a built-in name never shadowed, handed to the node as validated."""
from __future__ import annotations

import re

import pytest
import yaml

from raps_controller import mission_file

SHORT = """mission:
  name: short
  phases:
    - {kind: traction, name: run, speed_mps: 2.5, distance_m: 30.0}
    - {kind: work_stop, name: work, duration_s: 10.0}
"""


def _mission(tmp_path, text, name="m.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("phases, message", [
    ("[{repeat: 1000000000, phases: [{kind: work_stop, duration_s: 1.0}]}]", "expand to more than 100000 phases"),
    ("[{repeat: 100, phases: [{repeat: 100, phases: [{repeat: 100, phases: "
     "[{kind: work_stop, duration_s: 1.0}]}]}]}]", "expand to more than 100000 phases"),
    ("[" + "{repeat: 2, phases: [" * 12 + "{kind: work_stop, duration_s: 1.0}" + "]}" * 12 + "]",
     "repeat blocks nest more than 8 deep"),
    ("[{kind: work_stop, name: w, duration_s: .inf}]", "duration_s = inf must be finite"),
    ("[{kind: traction, name: t, speed_mps: 2.0, distance_m: .inf}]", "distance_m = inf must be finite"),
    ("[{kind: work_stop, name: w, duration_s: 1.0e300}]", "lasts more than 2.6784e+06 s"),
])
def test_missions_are_bounded_before_they_are_built(tmp_path, phases, message):
    path = _mission(tmp_path, f"mission:\n  name: m\n  phases: {phases}\n")
    with pytest.raises(ValueError, match=re.escape(message)):
        mission_file.resolve(path)


def test_an_alias_bomb_is_counted_not_expanded(tmp_path):
    """YAML aliases double the phases at every level: 2**40 phases in a few hundred bytes."""
    text = "x0: &l0 [{kind: work_stop, duration_s: 1.0}, {kind: work_stop, duration_s: 1.0}]\n"
    for i in range(1, 8):
        text += f"x{i}: &l{i} [{{repeat: 1000, phases: *l{i - 1}}}, {{repeat: 1000, phases: *l{i - 1}}}]\n"
    text += "mission:\n  name: bomb\n  phases: *l7\n"
    with pytest.raises(ValueError, match="expand to more than 100000 phases"):
        mission_file.resolve(_mission(tmp_path, text))


def test_a_builtin_name_is_never_shadowed_by_a_file_in_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "work_cycle_40min").write_text(SHORT)
    resolved = mission_file.resolve("work_cycle_40min")
    assert resolved.mission.name == "work_cycle_40min" and "./work_cycle_40min" in resolved.note
    assert mission_file.resolve("./work_cycle_40min").mission.name == "short"
    with pytest.raises(ValueError, match="unknown mission 'nope'"):
        mission_file.resolve("nope")


def test_the_node_gets_the_mission_as_validated(tmp_path):
    path = _mission(tmp_path, SHORT.replace("10.0", "1e1"))
    resolved = mission_file.resolve(path)
    text = mission_file.normalized_mission_text(resolved)
    # safe_load, the node's own parser, reads it as the validated mission.
    assert yaml.safe_load(text)["mission"]["phases"][1]["duration_s"] == 10.0
