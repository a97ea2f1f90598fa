"""A vehicle's task list in YAML (raps_fleet.task_list), and a vehicle that cannot reverse (tasks.reverse)."""
from __future__ import annotations

import pytest

from raps_fleet.chargers import ChargerSet
from raps_fleet.forecast import EnergyForecaster
from raps_fleet.task_list import load_task_list, task_list_text, tasks_from_list
from raps_fleet.tasks import KIND_CHARGE, KIND_DRIVE, KIND_WORK, TaskParams, TaskStep, plan_task
from raps_fleet.track_map import TrackMap

LIST = [{"task_id": "survey", "steps": [{"kind": "drive", "target_chainage_m": 800, "speed_mps": 2.0},
                                        {"kind": "work", "duration_s": 600, "equipment_power_w": 6000},
                                        {"kind": "charge", "charger_id": "depot", "target_soc": 0.9}]},
        {"steps": [{"kind": "drive", "target_chainage_m": 10.5, "name": "back"}]}]


def test_a_task_list_reads_into_tasks_and_back(tmp_path):
    tasks = tasks_from_list(LIST)
    assert [t.task_id for t in tasks] == ["survey", ""]
    assert [s.kind for s in tasks[0].steps] == [KIND_DRIVE, KIND_WORK, KIND_CHARGE]
    assert tasks[0].steps[0].target_chainage_m == 800.0 and tasks[0].steps[2].target_soc == 0.9
    path = tmp_path / "tasks.yaml"
    path.write_text(task_list_text(tasks))
    assert load_task_list(path) == tasks
    assert tasks_from_list(None) == []


@pytest.mark.parametrize("value, match", [
    ({"task_id": "x"}, r"tasks: a list of tasks"),
    ([{"steps": []}], r"tasks\[0\]: steps must be a non-empty list"),
    ([{"task": "a", "steps": [{"kind": "work"}]}], r"tasks\[0\]: unknown key\(s\) task"),
    ([{"steps": [{"kind": "fly"}]}], r"tasks\[0\].steps\[0\]: fly step: kind = 'fly' is not one of"),
    ([{"steps": [{"kind": "drive", "target": 3}]}], r"steps\[0\]: unknown key\(s\) target"),
    ([{"steps": [{"kind": "work", "duration_s": "long"}]}], r"steps\[0\]: duration_s = 'long' must be a number"),
    ([{"steps": [{"target_chainage_m": 3}]}], r"steps\[0\]: no kind"),
])
def test_a_wrong_task_list_names_the_task_the_step_and_the_culprit(value, match):
    with pytest.raises(ValueError, match=match):
        tasks_from_list(value)


def test_a_vehicle_that_cannot_reverse_refuses_a_leg_backwards_saying_so():
    forecaster = EnergyForecaster()
    def plan(steps, params):
        return plan_task(tuple(steps), start_m=100.0, start_soc=0.8, forecaster=forecaster,
                         chargers=ChargerSet(), track=TrackMap(), params=params)
    forward_only = TaskParams(reverse=False)
    assert not plan([TaskStep.drive(300.0), TaskStep.work(60.0)], forward_only).refusal
    assert not plan([TaskStep.drive(99.8)], forward_only).refusal          # within the arrival tolerance
    refused = plan([TaskStep.drive(300.0), TaskStep.drive(50.0)], forward_only).refusal
    assert "step 2 (drive to 50 m): the leg from 300 m to 50 m runs backwards" in refused
    assert "cannot reverse (tasks.reverse false)" in refused
    assert "runs backwards" in plan([TaskStep.charge(charger_id="depot")], forward_only).refusal
    assert not plan([TaskStep.drive(50.0)], TaskParams()).refusal
