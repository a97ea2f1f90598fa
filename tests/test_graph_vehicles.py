"""`raps run --vehicles 3` records three namespaced vehicles, each equal to a single run; a fleet
vehicle starts at its own chainage."""
from __future__ import annotations

import numpy as np
import pytest

import graph_testing as gt
import ros_helpers
from raps_bag import bag_reader
from raps_bringup.run import inprocess_engine
from raps_bringup.run.run_config import load_config

NAMESPACES = ["/fleet/vehicle_1", "/fleet/vehicle_2", "/fleet/vehicle_3"]
START_M = 250.0


def test_three_vehicles_each_equal_a_single_vehicle_run(tmp_path):
    mission = gt.write_mission(tmp_path)
    out = tmp_path / "run"
    completed = gt.run_raps(["--mission", str(mission), "--vehicles", "3", "--namespace", "fleet",
                             "--out", str(out), "--json"], test_index=20, timeout_s=300.0)
    assert completed.returncode == 0, completed.stderr
    document = gt.last_json(completed.stdout)
    assert sorted(document["vehicles"]) == NAMESPACES
    assert bag_reader.list_namespaces(out / "bag") == NAMESPACES
    _, single = inprocess_engine.run(str(mission))
    for ns in NAMESPACES:
        kpis = document["vehicles"][ns]
        for key in ("energy_consumed_kwh", "energy_traction_kwh", "energy_regen_kwh", "soc_end",
                    "soc_estimated_end", "sim_time_s", "peak_propulsion_efficiency"):
            assert kpis[key] == pytest.approx(single[key], rel=1e-9, abs=1e-12), (ns, key)
    # Analysed without --namespace, the bag names the namespaces it holds.
    analysed = ros_helpers.run(["python", "-m", "raps_bringup.cli", "analyze", str(out / "bag")], 120.0,
                               env=gt.environment())
    assert analysed.returncode == 2
    assert ("the bag holds: /fleet/vehicle_1, /fleet/vehicle_2, /fleet/vehicle_3 (choose one with "
            "--namespace)") in analysed.stderr


def test_a_fleet_vehicle_starts_at_its_own_chainage_in_both_engines(tmp_path):
    mission = gt.write_mission(tmp_path)
    fleet = tmp_path / "fleet.yaml"
    fleet.write_text(f"vehicles:\n  - name: a\n  - name: b\n    start_chainage_m: {START_M}\n")
    out = tmp_path / "run"
    completed = gt.run_raps(["--fleet", str(fleet), "--mission", str(mission), "--out", str(out), "--json"],
                            test_index=21, timeout_s=300.0)
    assert completed.returncode == 0, completed.stderr
    document = gt.last_json(completed.stdout)
    a, _ = bag_reader.read_series(out / "bag", "/a")
    b, _ = bag_reader.read_series(out / "bag", "/b")
    assert a["odometry.position_m"][0] == 0.0 and b["odometry.position_m"][0] == START_M
    np.testing.assert_allclose(b["odometry.position_m"] - START_M, a["odometry.position_m"], atol=1e-9)
    series, inprocess = inprocess_engine.run(str(mission), config=load_config(
        overrides={"vehicle": {"initial_position_m": START_M}}))
    assert series["odometry.position_m"][0] == START_M
    for key in ("energy_consumed_kwh", "energy_traction_kwh", "soc_end", "sim_time_s"):
        assert document["vehicles"]["/b"][key] == pytest.approx(inprocess[key], rel=1e-9, abs=1e-12), key
