"""Missions: the built-in profiles against seed 002 Table 2, the reference generator, the YAML errors."""
import math

import numpy as np
import pytest
import yaml

from raps_controller.mission import (KIND_EQUIPMENT, KIND_TRACTION, KIND_WORK_STOP, Mission,
                                     Phase, accel_reference_mps2, builtin_names, builtin_track_names,
                                     mission_from_mapping, missions_dir, speed_reference_mps,
                                     traction_profile_s)
from raps_controller.mission_file import resolve
from raps_controller.track import Track, track_from_mapping

ACCEL, DECEL = 0.27, 0.5


def test_builtin_missions_are_shipped():
    assert {"work_cycle_40min", "shift_2h"} <= set(builtin_names())


def test_shift_2h_has_the_counts_and_durations_of_table_2():
    m = resolve("shift_2h").mission
    assert (m.count(KIND_TRACTION), m.count(KIND_EQUIPMENT), m.count(KIND_WORK_STOP)) == (30, 60, 25)
    equipment = sum(p.duration_s for p in m.phases if p.kind == KIND_EQUIPMENT)
    work = sum(p.duration_s for p in m.phases if p.kind == KIND_WORK_STOP)
    assert equipment == pytest.approx(40 * 60) and work == pytest.approx(50 * 60)
    traction = sum(traction_profile_s(p, ACCEL, DECEL)[2] for p in m.phases if p.kind == KIND_TRACTION)
    # 30 runs of 60 s each, start and stop included (30 min of Table 2), to the 0.1 m of the distance
    assert traction == pytest.approx(30 * 60, abs=30 * 0.1 / 2.5)


def test_work_cycle_is_one_third_of_the_shift():
    m = resolve("work_cycle_40min").mission
    assert (m.count(KIND_TRACTION), m.count(KIND_EQUIPMENT), m.count(KIND_WORK_STOP)) == (10, 20, 8)
    assert m.timed_duration_s() == pytest.approx((40 + 50) * 60 / 3)
    total = m.timed_duration_s() + sum(traction_profile_s(p, ACCEL, DECEL)[2]
                                       for p in m.phases if p.kind == KIND_TRACTION)
    assert total == pytest.approx(40 * 60, abs=1.0)


def test_interleaving_starts_with_a_run_and_spreads_the_work_stops():
    kinds = [p.kind for p in resolve("shift_2h").mission.phases]
    assert kinds[:4] == [KIND_TRACTION, KIND_EQUIPMENT, KIND_WORK_STOP, KIND_EQUIPMENT]
    runs = [i for i, k in enumerate(kinds) if k == KIND_TRACTION]
    with_stop = [KIND_WORK_STOP in kinds[i:j] for i, j in zip(runs, runs[1:] + [len(kinds)])]
    assert [n for n, s in enumerate(with_stop) if not s] == [5, 11, 17, 23, 29]


@pytest.mark.parametrize("speed, distance", [(2.5, 132.2), (2.5, 5.0), (1.0, 40.0)])
def test_reference_covers_the_distance_and_stops(speed, distance):
    phase = Phase(KIND_TRACTION, "run", speed_mps=speed, distance_m=distance)
    profile = traction_profile_s(phase, ACCEL, DECEL)
    t = np.linspace(0.0, profile[2], 200001)
    v = np.array([speed_reference_mps(x, profile, ACCEL, DECEL) for x in t])
    np.testing.assert_allclose(np.trapezoid(v, t), distance, rtol=1e-6)
    assert v.max() <= speed + 1e-12
    assert speed_reference_mps(profile[2] + 1.0, profile, ACCEL, DECEL) == 0.0
    assert np.all(np.abs(np.diff(v) / np.diff(t)) <= DECEL + 1e-6)


def test_short_run_is_a_triangle():
    phase = Phase(KIND_TRACTION, "short", speed_mps=2.5, distance_m=5.0)
    t_accel, t_cruise, _, v_peak = traction_profile_s(phase, ACCEL, DECEL)
    assert t_accel == pytest.approx(t_cruise)
    assert v_peak == pytest.approx(math.sqrt(2 * 5.0 * ACCEL * DECEL / (ACCEL + DECEL)))


def test_yaml_round_trip_with_repeat(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump({"mission": {"name": "x", "gradient_permille": -10, "phases": [
        {"repeat": 3, "phases": [{"kind": "traction", "speed_mps": 1.5, "distance_m": 20},
                                 {"kind": "work_stop", "duration_s": 5, "equipment_power_w": 0}]}]}}))
    m = resolve(str(path)).mission
    assert len(m.phases) == 6 and m.gradient_permille == -10.0
    assert m.phases[1].equipment_power_w == 0.0


@pytest.mark.parametrize("phase, match", [
    ({"kind": "traction", "speed_mps": 2.5}, r"phase 0: missing field\(s\) distance_m \(or to_chainage_m\)"),
    ({"kind": "traction", "speed_mps": 2.5, "distance_m": 5, "to_chainage_m": 9},
     r"needs exactly one of distance_m and to_chainage_m"),
    ({"kind": "traction", "name": "go", "speed_mps": 2.5, "distance_m": 10, "duration_s": 3},
     r"phase 0 \('go'\): unknown field\(s\) duration_s"),
    ({"kind": "fly", "duration_s": 3}, r"kind = 'fly' is not one of"),
    ({"kind": "equipment", "name": "lift", "duration_s": -1}, r"'lift'.*duration_s = -1.0 is outside"),
    ({"kind": "traction", "speed_mps": "fast", "distance_m": 1}, r"speed_mps = 'fast' must be a number"),
    ({"kind": "work_stop", "duration_s": 1, "equipment_power_w": -5}, r"equipment_power_w = -5.0"),
])
def test_yaml_errors_name_the_phase_and_field(phase, match):
    with pytest.raises(ValueError, match=match):
        mission_from_mapping({"mission": {"name": "bad", "phases": [phase]}})


@pytest.mark.parametrize("document, match", [
    ({"name": "x"}, r"expected a top-level 'mission:'"),
    ({"mission": {"phases": []}}, r"mission.name is required"),
    ({"mission": {"name": "x", "phases": []}}, r"has no phases"),
    ({"mission": {"name": "x", "phases": [{"repeat": 0, "phases": []}]}}, r"repeat = 0 must be"),
    ({"mission": {"name": "x", "speed": 1, "phases": []}}, r"unknown mission field\(s\) speed"),
])
def test_yaml_document_errors(document, match):
    with pytest.raises(ValueError, match=match):
        mission_from_mapping(document)


def test_unknown_mission_name_lists_the_builtins():
    with pytest.raises(ValueError, match=r"unknown mission 'nope'.*shift_2h"):
        resolve("nope").mission


def test_gradient_override_keeps_the_phases():
    m = resolve("work_cycle_40min").mission
    steep = m.with_gradient(35.0)
    assert steep.phases == m.phases and steep.gradient_permille == 35.0
    with pytest.raises(ValueError, match="gradient_permille"):
        Mission("x", m.phases, 150.0)


def _fake_install(prefix, missions):
    """An ament prefix as colcon installs raps_controller: resource marker + share/<pkg>/config/missions."""
    marker = prefix / "share" / "ament_index" / "resource_index" / "packages"
    marker.mkdir(parents=True)
    (marker / "raps_controller").write_text("")
    folder = prefix / "share" / "raps_controller" / "config" / "missions"
    folder.mkdir(parents=True)
    for name in missions:
        (folder / f"{name}.yaml").write_text(yaml.safe_dump({"mission": {"name": name, "phases": [
            {"kind": "work_stop", "duration_s": 5.0}]}}))
    return folder


def test_installed_missions_come_from_the_share_folder(tmp_path, monkeypatch):
    pytest.importorskip("ament_index_python")
    folder = _fake_install(tmp_path, ["installed_only"])
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    assert missions_dir() == folder
    assert builtin_names() == ["installed_only"]
    assert resolve("installed_only").mission.phases[0].duration_s == 5.0


def test_missions_need_the_installed_package(monkeypatch):
    """Missions come from the ament index only: without the package installed, a clear error."""
    monkeypatch.setenv("AMENT_PREFIX_PATH", "/nonexistent")
    with pytest.raises(FileNotFoundError, match="raps_controller"):
        missions_dir()


def test_accel_reference_is_the_slope_of_the_speed_reference():
    profile = traction_profile_s(Phase(KIND_TRACTION, "run", speed_mps=2.5, distance_m=132.2), ACCEL, DECEL)
    t = np.linspace(0.05, profile[2] + 2.0, 997)
    dt = 1e-6
    def v(x):
        return speed_reference_mps(x, profile, ACCEL, DECEL)

    slope = [(v(x + dt) - v(x - dt)) / (2 * dt) for x in t]
    accel = [accel_reference_mps2(x, profile, ACCEL, DECEL) for x in t]
    np.testing.assert_allclose(accel, slope, atol=1e-6)


TRACK = {"track": {"name": "line", "source": "test", "segments": [
    {"chainage_m": 0.0, "gradient_permille": 5.0, "speed_limit_kmh": 20.0},
    {"chainage_m": 100.0, "gradient_permille": -12.0, "speed_limit_kmh": 10.0},
    {"chainage_m": 250.0, "gradient_permille": 30.0, "speed_limit_kmh": 30.0}]}}


def test_a_mission_follows_a_track_file_beside_it_and_runs_to_chainages(tmp_path):
    (tmp_path / "line.track.yaml").write_text(yaml.safe_dump(TRACK))
    path = tmp_path / "m.yaml"
    path.write_text(yaml.safe_dump({"mission": {"name": "m", "track": "line.track.yaml", "phases": [
        {"kind": "traction", "speed_mps": 2.5, "to_chainage_m": 300.0},
        {"kind": "work_stop", "duration_s": 5.0}]}}))
    m = resolve(str(path)).mission
    assert m.track.chainage_m == (0.0, 100.0, 250.0) and m.track.speed_limit_mps[1] == pytest.approx(10 / 3.6)
    assert m.gradient_permille == 5.0 and m.phases[0].to_chainage_m == 300.0
    assert m.track_parameters() == {"gradient_permille": 5.0, "profile_position_m": (0.0, 100.0, 250.0),
                                    "profile_gradient_permille": (5.0, -12.0, 30.0)}
    assert m.track.lowest_speed_limit_mps(50.0, 120.0) == pytest.approx(10 / 3.6)
    assert m.track.lowest_speed_limit_mps(260.0, 400.0) == pytest.approx(30 / 3.6)
    with pytest.raises(ValueError, match=r"follows track 'line'.*cannot replace it"):
        m.with_gradient(10.0)


def test_a_constant_gradient_mission_has_no_profile():
    m = resolve("work_cycle_40min").mission
    assert m.track is None and m.track_parameters() == {"gradient_permille": 0.0}


@pytest.mark.parametrize("change, match", [
    (lambda t: t["track"]["segments"][1].update(chainage_m=0.0), r"segment 1: chainage_m = 0.0 must be greater"),
    (lambda t: t["track"]["segments"][0].update(chainage_m=5.0), r"first segment must start at chainage_m = 0"),
    (lambda t: t["track"]["segments"][2].update(gradient_permille=120.0), r"segment 2: gradient_permille = 120.0"),
    (lambda t: t["track"]["segments"][2].update(speed_limit_kmh=0.0), r"segment 2: speed_limit_mps = 0.0"),
    (lambda t: t["track"]["segments"][2].pop("speed_limit_kmh"), r"segment 2 must give exactly"),
    (lambda t: t["track"].update(curves=[]), r"unknown track field\(s\) curves"),
])
def test_track_errors_name_the_segment_and_field(change, match):
    document = yaml.safe_load(yaml.safe_dump(TRACK))
    change(document)
    with pytest.raises(ValueError, match=match):
        track_from_mapping(document, "t.yaml")


def test_a_mission_on_a_track_takes_no_gradient_of_its_own(tmp_path):
    (tmp_path / "line.track.yaml").write_text(yaml.safe_dump(TRACK))
    with pytest.raises(ValueError, match=r"takes its gradient from the track"):
        mission_from_mapping({"mission": {"name": "m", "track": "line.track.yaml", "gradient_permille": 3.0,
                                          "phases": [{"kind": "work_stop", "duration_s": 1.0}]}}, "m", tmp_path)


def test_mission_overrides_become_configuration_overrides():
    m = mission_from_mapping({"mission": {"name": "m", "overrides": {
        "battery.initial_soc": 0.3, "supervisor.genset_power_w": 0.0, "bms.contactor_open_time_s": 10.0},
        "phases": [{"kind": "work_stop", "duration_s": 1.0}]}})
    assert m.config_overrides() == {"battery": {"initial_soc": 0.3}, "bms": {"contactor_open_time_s": 10.0},
                                    "supervisor": {"genset_power_w": 0.0}}
    with pytest.raises(ValueError, match=r"override 'initial_soc' must be written section.field"):
        mission_from_mapping({"mission": {"name": "m", "overrides": {"initial_soc": 0.3},
                                          "phases": [{"kind": "work_stop", "duration_s": 1.0}]}})


def test_the_scenarios_and_the_example_line_are_shipped():
    assert {"emergency_genset_recharge", "full_pack_descent", "pack_contactor_opens", "low_soc_uphill",
            "example_line"} <= set(builtin_names())
    assert "example_line" in builtin_track_names() and not any(n.endswith(".track") for n in builtin_names())
    line = resolve("example_line").mission
    assert line.track.name == "example_line" and max(line.track.gradient_permille) == 35.0
    assert all(not math.isnan(p.to_chainage_m) for p in line.phases if p.kind == KIND_TRACTION)
    assert resolve("low_soc_uphill").mission.config_overrides() == {
        "battery": {"initial_soc": 0.235}, "supervisor": {"genset_power_w": 0.0}}
