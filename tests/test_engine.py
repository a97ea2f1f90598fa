"""In-process engine: Jacobi lockstep wiring, end of run, CLI output, determinism, step-size convergence;
the vehicle configuration it loads."""
import dataclasses
import inspect
import json

import numpy as np
import pytest

from raps_bms.battery_pack import PackModelState
from raps_bms.bms import BmsState
from raps_bms.soc_estimator import EstimatorState
from raps_controller import inprocess_loop
from raps_controller.mission import KIND_EQUIPMENT, KIND_TRACTION, KIND_WORK_STOP, Mission, Phase
from raps_controller.supervisor import SupervisorState
from raps_controller.task_follower import TaskFollowState
from raps_core import signals
from raps_plant.braking_chopper import ChopperModelState
from raps_plant.traction_drive import DriveModelState
from raps_plant.vehicle_dynamics import VehicleState
from raps_service import service_signals
from raps_service.service_supervisor import SupervisorState as ServiceSupervisorState
from raps_bringup.run import inprocess_engine
from raps_bringup.run.run_config import load_config
from raps_bringup.run.options import RunOptions
from raps_core.share import vehicle_config

SHORT = Mission("short", (Phase(KIND_TRACTION, "run", speed_mps=2.5, distance_m=30.0),
                          Phase(KIND_EQUIPMENT, "lift", duration_s=5.0),
                          Phase(KIND_WORK_STOP, "work", duration_s=3.0)), 10.0)


@pytest.fixture(scope="module")
def config():
    return load_config()


@pytest.fixture(scope="module")
def short_run(config):
    return inprocess_engine.run(SHORT, step_s=0.1, config=config)


def test_series_has_every_signal_field(short_run):
    series, _ = short_run
    n = len(series["time_s"])
    for name, cls in inprocess_engine.SIGNALS.items():
        for field in cls.__dataclass_fields__:
            assert len(series[f"{name}.{field}"]) == n, f"{name}.{field}"
    np.testing.assert_allclose(np.diff(series["time_s"]), 0.1, rtol=1e-9)


def test_run_ends_at_the_first_finished_step(short_run):
    series, _ = short_run
    finished = series["mission_phase.finished"]
    assert finished[-1] == 1.0 and not finished[:-1].any()
    assert series["mission_phase.kind"][-1] == signals.MissionPhase.KIND_DONE


def test_jacobi_pairing_pack_serves_the_previous_samples(config, short_run):
    s, _ = short_run
    demand_prev = (s["drive_state.dc_power_w"][:-1] + s["power_flow.aux_power_w"][:-1]
                   + s["power_flow.equipment_power_w"][:-1] - s["power_flow.genset_power_w"][:-1]
                   - s["power_flow.charger_power_w"][:-1])
    np.testing.assert_allclose(s["pack.bus_demand_w"][1:], demand_prev, rtol=1e-12, atol=1e-9)
    # the drive at k used the command of k-1 and the speed of k-1
    drive = inprocess_engine.Components(config, SHORT).drive
    omega_prev = [drive.motor_speed_radps(v) for v in s["odometry.speed_mps"][:-1]]
    np.testing.assert_allclose(s["drive_state.motor_speed_radps"][1:], omega_prev, rtol=1e-12, atol=1e-12)


def test_short_mission_covers_its_distance_and_the_timed_phases(short_run):
    s, k = short_run
    assert s["odometry.position_m"][-1] == pytest.approx(30.0, abs=0.5)
    kind = s["mission_phase.kind"]
    assert np.sum(kind == signals.MissionPhase.KIND_EQUIPMENT) == 50
    assert np.sum(kind == signals.MissionPhase.KIND_WORK_STOP) == 30
    assert abs(k["energy_balance_error_kwh"]) <= 1e-3 * k["energy_throughput_kwh"]


def test_runs_are_deterministic(config, short_run):
    again, _ = inprocess_engine.run(SHORT, step_s=0.1, config=config)
    for key, values in short_run[0].items():
        if values.dtype == object:
            assert list(values) == list(again[key])
        else:
            np.testing.assert_array_equal(values, again[key], err_msg=key)


def test_gradient_override_reaches_the_vehicle(config):
    series, _ = inprocess_engine.run(SHORT, gradient_permille=-35.0, step_s=0.2, config=config)
    assert np.all(series["odometry.gradient_permille"] == -35.0)
    assert np.all(series["mission_phase.gradient_permille"] == -35.0)


def test_main_prints_json_last(tmp_path, capsys):
    path = tmp_path / "m.yaml"
    path.write_text("mission:\n  name: tiny\n  phases:\n"
                    "    - {kind: traction, speed_mps: 2.0, distance_m: 10.0}\n"
                    "    - {kind: work_stop, duration_s: 2.0}\n")
    assert inprocess_engine.main(RunOptions(engine="inprocess", mission=str(path), gradient_permille=0.0,
                                            step_s=0.2, json=True)) == 0
    out = capsys.readouterr().out.strip().splitlines()
    kpis = json.loads(out[-1])
    for key in ("sim_time_s", "wall_time_s", "energy_consumed_kwh", "energy_traction_kwh", "energy_aux_kwh",
                "energy_regen_kwh", "energy_chopper_kwh", "energy_genset_kwh", "fuel_kg", "co2_kg",
                "soc_start", "soc_end", "soc_estimated_end", "peak_propulsion_efficiency",
                "energy_balance_error_kwh"):
        assert key in kpis
    assert "energy consumed" in "\n".join(out[:-1])


def test_config_errors_name_the_parameter(tmp_path):
    text = vehicle_config("apla100e").read_text().replace("aux_power_w: 1883.0", "aux_power_w: -1.0")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"loads.aux_power_w = -1.0 is outside"):
        load_config(path)


def test_work_cycle_consumption_converges_when_halving_the_step(config):
    """The 40-minute cycle at 0.1 s and 0.05 s: consumption within 0.5 % (two full runs, ~10 s)."""
    _, coarse = inprocess_engine.run("work_cycle_40min", step_s=0.1, config=config)
    _, fine = inprocess_engine.run("work_cycle_40min", step_s=0.05, config=config)
    change = abs(fine["energy_consumed_kwh"] - coarse["energy_consumed_kwh"]) / fine["energy_consumed_kwh"]
    assert change < 5e-3
    # and the calibration holds: ~3 kWh (seed 002 Fig. 12)
    assert coarse["energy_consumed_kwh"] == pytest.approx(3.0, rel=0.01)


def test_raps_run_inprocess_through_the_cli(tmp_path, capsys):
    from raps_bringup.cli import main as cli
    path = tmp_path / "m.yaml"
    path.write_text("mission:\n  name: tiny\n  gradient_permille: 10\n  phases:\n"
                    "    - {kind: traction, speed_mps: 2.0, distance_m: 8.0}\n")
    status = cli.main(["run", "--engine", "inprocess", "--mission", str(path), "--gradient-permille", "-35",
                       "--step-s", "0.2", "--json"])
    assert status == 0
    kpis = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    # at -35 permille gravity alone accelerates faster than the reference (0.34 > 0.27 m/s2): no traction;
    # at the file's +10 the run would draw ~0.02 kWh
    assert kpis["energy_traction_kwh"] < 2e-3 and kpis["energy_regen_kwh"] > 0.0


def test_no_plots_writes_the_report_without_them(tmp_path, capsys):
    from raps_bringup.cli import main as cli
    mission = tmp_path / "m.yaml"
    mission.write_text("mission:\n  name: tiny\n  phases:\n    - {kind: traction, speed_mps: 2.0, distance_m: 8.0}\n")
    for out, extra in ((tmp_path / "with", []), (tmp_path / "without", ["--no-plots"])):
        assert cli.main(["run", "--engine", "inprocess", "--mission", str(mission), "--out", str(out), *extra]) == 0
    assert "no plots (--no-plots)" in capsys.readouterr().out
    assert sorted(p.name for p in (tmp_path / "with" / "plots").glob("*.png"))
    assert not (tmp_path / "without" / "plots").exists()
    # the same report but for its plot section
    assert "](plots/" in (tmp_path / "with" / "report.md").read_text()
    assert "](plots/" not in (tmp_path / "without" / "report.md").read_text()


def test_raps_run_takes_the_step_from_the_configuration_unless_given(tmp_path, capsys):
    from raps_bringup.cli import main as cli
    mission = tmp_path / "m.yaml"
    mission.write_text("mission:\n  name: tiny\n  phases:\n    - {kind: work_stop, duration_s: 6.0}\n")
    config = tmp_path / "vehicle.yaml"
    config.write_text(vehicle_config("apla100e").read_text().replace("step_s: 0.1", "step_s: 0.25", 1))
    for extra, step in (([], 0.25), (["--step-s", "0.2"], 0.2)):
        assert cli.main(["run", "--engine", "inprocess", "--mission", str(mission), "--config", str(config),
                         *extra]) == 0
        # the 6 s stop, plus the step that reports the mission finished
        assert f"step {step:g} s ({round(6.0 / step) + 1} steps)" in capsys.readouterr().out


def test_recording_equals_the_samples(config, monkeypatch):
    """The compiled loop's rows (interpreted here, same source) give the values the signals held."""
    rows = []
    original = inprocess_loop.Rows.append

    def keep(self, *row):
        rows.append(row)
        original(self, *row)

    monkeypatch.setattr(inprocess_loop.Rows, "append", keep)
    series, steps = inprocess_engine.simulate(config, SHORT, 0.1)
    assert len(rows) == steps + 1 == len(series["time_s"])
    for column, name in enumerate(inprocess_engine.SIGNALS):
        for field in inprocess_engine.SIGNALS[name].__dataclass_fields__:
            values = [getattr(row[column], field) for row in rows]
            if isinstance(values[0], str):
                assert list(series[f"{name}.{field}"]) == values
            else:
                np.testing.assert_allclose(series[f"{name}.{field}"], np.array(values, dtype=float),
                                           rtol=0.0, atol=0.0, err_msg=f"{name}.{field}")


def test_recording_writes_every_field_in_its_place():
    """Each signal's fields in the dataclass's order, told apart by a distinct value per field and row
    (row r sets the j-th boolean only if j % 3 == r, so no two booleans can swap unseen)."""
    rows = inprocess_loop.Rows()
    expected = {}
    for r in range(3):
        row = []
        for name, cls in inprocess_engine.SIGNALS.items():
            values = {}
            for j, f in enumerate(dataclasses.fields(cls)):
                kind = type(f.default)
                values[f.name] = (f"{f.name}{r}" if kind is str else j % 3 == r if kind is bool
                                  else int(10 * r + j) if kind is int else 10.0 * r + j + 0.5)
                expected.setdefault(f"{name}.{f.name}", []).append(values[f.name])
            row.append(cls(**values))
        rows.append(*row)
    series = inprocess_engine.rows_series(rows, 0.1, last_step=2)
    assert set(series) == set(expected) | {"time_s"}
    for key, values in expected.items():
        assert list(series[key]) == values, key


def test_record_false_keeps_the_first_and_last_sample(config):
    full, steps = inprocess_engine.simulate(config, SHORT, 0.1)
    bare, bare_steps = inprocess_engine.simulate(config, SHORT, 0.1, record=False)
    assert bare_steps == steps
    np.testing.assert_allclose(bare["time_s"], [0.0, steps * 0.1])
    for key in ("pack.soc", "odometry.position_m", "chopper.energy_j"):
        np.testing.assert_allclose(bare[key], full[key][[0, -1]], rtol=1e-12)


# The per-step dataclasses whose __init__ is written out for mypyc (see raps_core/signals.py).
WRITTEN_OUT_INITS = (signals.DriveCommand, signals.DriveState, signals.Odometry, signals.PackState,
                     signals.ChopperState, signals.PowerFlow, signals.MissionPhase, signals.TaskCommand,
                     SupervisorState, TaskFollowState,
                     DriveModelState, VehicleState, ChopperModelState, PackModelState, EstimatorState, BmsState,
                     service_signals.WheelDemand, service_signals.RapsCommand, service_signals.PowertrainState,
                     ServiceSupervisorState)


@pytest.mark.parametrize("cls", WRITTEN_OUT_INITS, ids=lambda cls: cls.__name__)
def test_written_out_init_is_the_one_dataclass_would_generate(cls):
    """Same parameters in the fields' order, same defaults, and every field set from its parameter."""
    fields = dataclasses.fields(cls)
    params = list(inspect.signature(cls.__init__).parameters.values())[1:]
    assert [p.name for p in params] == [f.name for f in fields]
    for p, f in zip(params, fields):
        assert p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD
        assert p.annotation == f.type, f.name
        assert p.default is (inspect.Parameter.empty if f.default is dataclasses.MISSING else f.default), f.name
    values = [object() for _ in fields]
    obj = cls(*values)
    assert all(getattr(obj, f.name) is v for f, v in zip(fields, values))
    assert obj == cls(*values)


def test_the_published_battery_level_never_rises_while_the_pack_discharges_beyond_its_sigma():
    # The BMS estimate (BatteryState.percentage, tests/test_graph_run.py) is what a fleet
    # manager reads; over the default mission the pack only discharges (SOC 0.95 -> 0.91).
    series, _ = inprocess_engine.run("work_cycle_40min")
    estimate = series["pack.soc_estimated"]
    sigma = series["pack.soc_estimate_std"]
    assert series["pack.soc"][-1] < series["pack.soc"][0]
    rise = estimate - np.minimum.accumulate(estimate)
    assert np.all(rise <= sigma), float(np.max(rise - sigma))
    assert estimate[-1] < estimate[0]
