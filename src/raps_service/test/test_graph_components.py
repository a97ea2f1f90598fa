"""What the service graph's nodes build, checked without ROS: the node parameter file, the components
made from it, the day's phases, and the wiring table (tests/test_graph_service.py runs the graph)."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from raps_bms.battery_pack import BatteryParams
from raps_bms.bms import Bms, BmsParams
from raps_core import graph
from raps_core.parameters import from_mapping, load_parameter_file
from raps_core.signals import MissionPhase
from raps_service import components, service_engine, node_parameters
from raps_service.service_config import SECTIONS, load_config
from raps_service.day_phase import DayPhases
from raps_service.service_day import build_day
from raps_service.service_signals import PowertrainState, RapsCommand, WheelDemand

SHORT = {"day": {"work_sites": 2, "stop_duration_s": 120.0}}
NODE_SECTIONS = {"cycle_vehicle": components.CYCLE_VEHICLE_SECTIONS, "powertrain": components.POWERTRAIN_SECTIONS,
                 "service_supervisor": components.SUPERVISOR_SECTIONS,
                 "battery": {"battery": BatteryParams, "bms": BmsParams}}


@pytest.mark.parametrize("vehicle", ["service_van", "service_truck_pto"])
def test_the_node_parameter_file_gives_the_engine_s_parameter_sets(vehicle, tmp_path):
    cfg = load_config(vehicle, SHORT)
    raw = load_parameter_file(node_parameters.write(cfg, tmp_path / "parameters.yaml"))
    for name, cls in SECTIONS.items():
        assert from_mapping(cls, raw[name], prefix=name + ".") == cfg.params[name], name
    # The battery node's sections, which the configuration derives from ees and Table 3-1.
    assert from_mapping(BatteryParams, raw["battery"]) == cfg.pack.battery
    assert from_mapping(BmsParams, raw["bms"]) == cfg.pack.bms
    assert raw["sim"] == {"step_s": cfg.step_s}
    text = (tmp_path / "parameters.yaml").read_text()
    # Written for rcl's parser: strings quoted, every float with a point or an exponent.
    assert f'pack: "{cfg.params["ees"].pack}"' in text
    assert "stop_duration_s: 120.0" in text and "work_sites: 2" in text


def test_ros_values_keep_their_types():
    assert node_parameters._scalar(1e5) == "100000.0"
    assert node_parameters._scalar(1e-7) == "1e-07"
    assert node_parameters._scalar(3) == "3"
    assert node_parameters._scalar(True) == "true"
    assert node_parameters._scalar("1e5") == '"1e5"'
    with pytest.raises(ValueError):
        node_parameters._scalar(math.inf)

    @dataclasses.dataclass(frozen=True)
    class P:
        ratio: float = 2      # an integer given for a float field is written as a float
        table: tuple = (1, 2.5)

    assert node_parameters.values(P()) == {"ratio": 2.0, "table": [1.0, 2.5]}


def _lockstep(vehicle, cycle, powertrain, supervisor, bms, steps):
    """The four components as the graph steps them (Jacobi, raps_service.service_engine's order)."""
    s_v, s_p, s_s, s_b = (c.initial_state() for c in (vehicle, powertrain, supervisor, bms))
    wheel = vehicle.initial_output(s_v)
    pt, drive = powertrain.initial_output(s_p)
    command, flow, phase = supervisor.initial_output(s_s)
    pack = bms.initial_output(s_b)
    rows = [(pt, pack, command)]
    phases = [phase]
    for _ in range(steps):
        s_v, wheel_n = vehicle.step(s_v, dt_s=cycle)
        s_p, (pt_n, drive_n) = powertrain.step(s_p, wheel_demand=wheel, raps_command=command, dt_s=cycle)
        s_b, pack_n = bms.step(s_b, drive_state=drive, power_flow=flow, dt_s=cycle)
        s_s, (command_n, flow_n, phase) = supervisor.step(s_s, pack=pack, powertrain_state=pt, dt_s=cycle)
        wheel, pt, drive, pack, command, flow = wheel_n, pt_n, drive_n, pack_n, command_n, flow_n
        rows.append((pt, pack, command))
        phases.append(phase)
    return rows, phases


@pytest.mark.parametrize("vehicle", ["service_van", "service_truck_pto"])
def test_the_nodes_components_step_as_the_in_process_engine(vehicle, tmp_path):
    cfg = load_config(vehicle, SHORT)
    raw = load_parameter_file(node_parameters.write(cfg, tmp_path / "parameters.yaml"))
    every = {**SECTIONS, "battery": BatteryParams, "bms": BmsParams}
    params = {name: from_mapping(cls, raw[name], prefix=name + ".") for name, cls in every.items()}
    pick = {node: {s: params[s] for s in sections} for node, sections in NODE_SECTIONS.items()}
    dt = raw["sim"]["step_s"]
    day = build_day(cfg.params["day"], dt)
    rows, phases = _lockstep(components.cycle_vehicle(pick["cycle_vehicle"], dt), dt,
                             components.powertrain(pick["powertrain"]),
                             components.supervisor(pick["service_supervisor"], dt),
                             Bms(pick["battery"]["battery"], pick["battery"]["bms"]), day.steps)
    series = service_engine.simulate(cfg, day=day)
    for j, name in enumerate(("powertrain", "pack", "command")):
        for key in (k for k in series if k.startswith(name + ".")):
            got = np.array([float(getattr(row[j], key.split(".", 1)[1])) for row in rows])
            np.testing.assert_array_equal(got, series[key], err_msg=key)
    assert [p.finished for p in phases] == [False] * day.steps + [True]


def test_the_day_s_phases_end_the_run_with_the_day():
    cfg = load_config("service_van", SHORT)
    day = build_day(cfg.params["day"], cfg.step_s)
    phases = DayPhases(day)
    assert phases.count == 5                                 # leg, site, leg, site, leg
    leg = 1369                                               # UDDS steps of 1 s
    first, site, last = phases.at(0), phases.at(leg), phases.at(day.steps - 1)
    assert (first.kind, first.name, first.index, first.elapsed_s) == (MissionPhase.KIND_TRACTION, "leg 1", 0, 0.0)
    assert math.isnan(first.duration_s) and first.target_distance_m == pytest.approx(11990.0, rel=2e-3)
    assert (site.kind, site.name, site.duration_s) == (MissionPhase.KIND_WORK_STOP, "work site 1", 120.0)
    assert phases.at(leg + 119).elapsed_s == 119.0 and phases.at(leg + 120).name == "leg 2"
    assert (last.name, last.finished) == ("leg 3", False)
    done = phases.at(day.steps)
    assert done.finished and done.kind == MissionPhase.KIND_DONE and done.index == done.count == 5


def test_the_wiring_table_of_the_service_graph():
    service = graph.GRAPHS["service_van"]
    assert graph.GRAPHS["service_truck_pto"] is service and graph.GRAPHS["apla100e"].topics == graph.TOPICS
    assert {n.name for n in service.nodes} == set(NODE_SECTIONS)
    assert service.node["battery"] is graph.NODE["battery"]           # raps_bms's node, unchanged
    assert not any(n.leaf for n in service.nodes)
    inputs = {"cycle_vehicle": set(), "powertrain": {"wheel/demand", "raps/command"},
              "battery": {"drive/state", "power_flow"}, "service_supervisor": {"battery/pack", "powertrain/state"}}
    for node, topics in inputs.items():
        assert {t.name for t in service.topics if node in t.subscribers} == topics, node
    series = {t.series: t for t in service.topics if t.series}
    assert set(series) == {"command", "power_flow", "wheel", "powertrain", "pack"}
    # The engine's series prefixes and the table's agree: the bag is read back into the same keys.
    simulated = service_engine.simulate(load_config("service_van", SHORT), record=False)
    recorded = {k.split(".", 1)[0] for k in simulated if "." in k}
    assert recorded - {"day"} == set(series)
    for t, cls in ((series["wheel"], WheelDemand), (series["command"], RapsCommand),
                   (series["powertrain"], PowertrainState)):
        assert t.signal is None and t.msg_type == f"raps_msgs/msg/{cls.__name__}"
    with pytest.raises(ValueError, match="no mission/phase"):
        graph.VehicleGraph("broken", service.nodes, tuple(t for t in service.topics if t.name != "mission/phase"))
