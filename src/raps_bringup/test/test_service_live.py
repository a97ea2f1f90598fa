"""``raps run --live`` of service vehicles, decided and validated before anything starts (no ROS)."""
from __future__ import annotations

import pytest

from raps_bringup import CommandError
from raps_bringup.graph import service_live
from raps_bringup.run.options import RunOptions


def fleet(tmp_path, text: str) -> str:
    path = tmp_path / "fleet.yaml"
    path.write_text(text)
    return str(path)


def test_which_runs_are_of_service_vehicles(tmp_path):
    assert service_live.wanted(RunOptions(live=True, vehicle="service_van"))
    assert not service_live.wanted(RunOptions(live=True))
    both = fleet(tmp_path, "vehicles:\n  - {name: a, config: service_van}\n  - {name: b, config: service_truck_pto}\n")
    assert service_live.wanted(RunOptions(live=True, fleet=both))
    mixed = fleet(tmp_path, "vehicles:\n  - {name: a, config: service_van}\n  - {name: b}\n")
    with pytest.raises(CommandError, match="mixes the APLA100-E and seed-000 service vehicles"):
        service_live.wanted(RunOptions(live=True, fleet=mixed))


def test_a_fleet_of_service_vehicles_is_read_with_its_overrides(tmp_path):
    path = fleet(tmp_path, "vehicles:\n"
                           "  - {name: van, config: service_van, start_soc: 0.6, start_chainage_m: 300.0,\n"
                           "     set: {live_drive.accel_mps2: 1.0, day.driving_aux_power_w: 200.0}}\n"
                           "  - {name: truck, config: service_truck_pto}\n")
    van, truck = service_live.vehicles_of(RunOptions(live=True, fleet=path))
    assert van.namespace == "/van" and van.config.params["ees"].initial_soc == 0.6
    assert van.config.params["day"].driving_aux_power_w == 200.0
    assert van.live_drive == {"live_drive.accel_mps2": 1.0, "live_drive.initial_position_m": 300.0}
    assert truck.config.name == "service_truck_pto" and truck.live_drive == {}


@pytest.mark.parametrize("options, text", [
    (dict(composed="vehicle"), "--composed does not apply"),
    (dict(step_s=0.5), "--step-s does not apply"),
    (dict(set=("live_drive.accel_mps2=0",)), "live_drive.accel_mps2 = 0"),
    (dict(set=("day.work_sites=1.5",)), "day.work_sites"),
])
def test_bad_options_are_refused_naming_the_culprit(options, text):
    with pytest.raises(ValueError, match=text):
        service_live.vehicles_of(RunOptions(live=True, vehicle="service_van", **options))


def test_a_bad_fleet_entry_names_the_vehicle(tmp_path):
    path = fleet(tmp_path, "vehicles:\n  - {name: van, config: service_van, mission: x}\n")
    with pytest.raises(ValueError, match="vehicle van: unknown key.*mission"):
        service_live.vehicles_of(RunOptions(live=True, fleet=path))


def test_the_graph_config_gives_each_vehicle_its_files_task_server_and_robot_model(tmp_path):
    from raps_core import graph
    path = fleet(tmp_path, "vehicles:\n"
                           "  - name: van\n    config: service_van\n"
                           "    tasks: [{task_id: t, steps: [{kind: drive, target_chainage_m: 50.0}]}]\n"
                           "  - {name: truck, config: service_truck_pto, start_chainage_m: 10.0}\n")
    args = RunOptions(live=True, fleet=path, rate=5.0, vda5050="mqtt://127.0.0.1:1883")
    cfg = service_live.config_for(args, service_live.vehicles_of(args), tmp_path / "out")
    assert cfg.nodes == graph.SERVICE_LIVE.nodes and cfg.topics == graph.SERVICE_LIVE.topics
    assert cfg.live and cfg.realtime and not cfg.best_effort and cfg.rate == 5.0 and cfg.namespaces == ("/van", "/truck")
    van, truck = cfg.side_nodes
    assert van.parameters["vehicle_kind"] == "service_van" and truck.parameters["vehicle_kind"] == "service_truck_pto"
    assert van.parameters["vda5050.serial_number"] == "van" and "task_list" in van.parameters
    assert "t" in (tmp_path / "out" / "vehicles" / "van" / "tasks.yaml").read_text()
    assert [p.name for p in van.params_files] == ["parameters.yaml", "fleet.yaml", "service_fleet.yaml"]
    assert cfg.vehicle_overrides["/truck"]["live_vehicle"] == {"robot_model": "service_truck_pto",
                                                               "live_drive.initial_position_m": 10.0}
    assert truck.parameters["live_drive.initial_position_m"] == 10.0
    assert cfg.vehicle_params_files["/van"].is_file()
