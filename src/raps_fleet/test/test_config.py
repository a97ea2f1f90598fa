"""config/fleet.yaml reads into valid fleet sections; messages convert to the model and back."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from raps_fleet.chargers import DEPOT, PLUG_IN
from raps_fleet.fleet_config import fleet_setup, load_fleet_setup
from raps_fleet.tasks import Task, TaskStep

FLEET_FILE = Path(__file__).resolve().parents[1] / "config" / "fleet.yaml"


def test_the_fleet_file_reads_into_its_sections():
    setup = load_fleet_setup(FLEET_FILE)
    assert setup.track.map_id == "site" and (setup.track.start_m, setup.track.end_m) == (0.0, 2000.0)
    depot, plug_in = setup.chargers.get("depot"), setup.chargers.get("plug_in")
    assert depot.dc_power_w == pytest.approx(DEPOT.dc_power_w, rel=1e-4)       # 21 062 W written rounded
    assert plug_in.dc_power_w == pytest.approx(PLUG_IN.dc_power_w)
    assert setup.params.default_target_soc == 0.95


def test_missing_sections_take_the_defaults_and_bad_values_name_themselves():
    setup = fleet_setup({})
    assert len(setup.chargers) == 2 and setup.params.max_speed_mps == 2.5
    with pytest.raises(ValueError, match=r"tasks.stall_timeout_s = -1 is outside the allowed range"):
        fleet_setup({"tasks": {"stall_timeout_s": -1}})


def test_task_messages_round_trip():
    messages = pytest.importorskip("raps_fleet.task_messages")
    task = Task("t", (TaskStep.drive(120.0, 1.5, "go"), TaskStep.work(60.0, 6000.0), TaskStep.charge(0.9, "depot")))
    back = messages.task_from_goal(messages.goal_from_task(task))
    assert back.task_id == "t" and [s.kind for s in back.steps] == ["drive", "work", "charge"]
    assert back.steps[0].target_chainage_m == 120.0 and back.steps[2].target_soc == 0.9
    assert back.steps[1].speed_mps == 0.0                          # NaN travels as 0: "the default"
    assert messages.seconds(messages.stamp(12.25)) == 12.25
    with pytest.raises(ValueError, match="step kind = 7"):
        messages.step_from_msg(messages.TaskStepMsg(kind=7))
    assert math.isnan(TaskStep.work(1.0).speed_mps)
