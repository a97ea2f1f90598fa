"""Fleet files and the live run's configuration (raps_bringup.run.fleet_file, raps_bringup.graph.live): no ROS started.

One precedence rule: a fleet entry wins over the command line (which wins over the configuration file
and the mission's own overrides). Everything is validated before anything starts; a wrong entry names
the file, the vehicle and the culprit.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from raps_bringup.cli import main as cli
from raps_bringup.cli import run_cmd
from raps_bringup.run import fleet_file
from raps_bringup.graph import graph_processes
from raps_bringup.graph import live
from raps_bringup.graph.graph_config import GraphConfig

FLEET = """\
vehicles:
  - name: v1
  - name: v2
    mission: shift_2h
    start_soc: 0.6
    set: {loads.aux_power_w: 2500.0}
    tasks:
      - task_id: out
        steps: [{kind: drive, target_chainage_m: 50.0}, {kind: work, duration_s: 20}]
  - name: v3
    start_chainage_m: 400.0
    set:
      battery: {initial_soc: 0.4}
"""


def args_of(*argv: str):
    return run_cmd.options_from(cli.build_parser().parse_args(["run", *argv]))


def write(tmp_path: Path, text: str = FLEET) -> Path:
    path = tmp_path / "fleet.yaml"
    path.write_text(text)
    return path


def test_a_fleet_entry_wins_over_the_command_line(tmp_path):
    args = args_of("--fleet", str(write(tmp_path)), "--initial-soc", "0.8", "--set", "loads.aux_power_w=2000",
                   "--mission", "work_cycle_40min")
    v1, v2, v3 = fleet_file.load(args.fleet, args)
    assert [v.namespace for v in (v1, v2, v3)] == ["/v1", "/v2", "/v3"]
    soc = [v.inputs.config.params["battery"].initial_soc for v in (v1, v2, v3)]
    aux = [v.inputs.config.params["loads"].aux_power_w for v in (v1, v2, v3)]
    assert soc == [0.8, 0.6, 0.4] and aux == [2000.0, 2500.0, 2000.0]
    assert [v.inputs.config.params["vehicle"].initial_position_m for v in (v1, v2, v3)] == [0.0, 0.0, 400.0]
    assert [v.inputs.mission.name for v in (v1, v2, v3)] == ["work_cycle_40min", "shift_2h", "work_cycle_40min"]
    assert [len(v.tasks) for v in (v1, v2, v3)] == [0, 1, 0] and v2.tasks[0].task_id == "out"


@pytest.mark.parametrize("text, match", [
    ("vehicles: []\n", "vehicles must list 1 to 100 vehicles"),
    ("cars: [{name: a}]\n", "one key, vehicles"),
    ("vehicles: [{name: 1v}]\n", r"vehicles\[0\]: name = '1v' must be letters"),
    ("vehicles: [{name: a}, {name: a}]\n", "vehicle a: the name is given twice"),
    ("vehicles: [{name: a, soc: 0.5}]\n", r"vehicle a: unknown key\(s\) soc; a vehicle has name, config"),
    ("vehicles: [{name: a, start_soc: 1.5}]\n", r"vehicle a: start_soc = 1.5 must be a number in \[0, 1\]"),
    ("vehicles: [{name: a, start_chainage_m: east}]\n", "vehicle a: start_chainage_m = 'east' must be a number"),
    ("vehicles: [{name: a, start_chainage_m: 1.0e+9}]\n",
     r"vehicle a: its entry: vehicle.initial_position_m = 1000000000.0 is outside"),
    ("vehicles: [{name: a, set: {loads.aux_power_w: -1.0}}]\n", "vehicle a: its entry: loads.aux_power_w = -1.0"),
    ("vehicles: [{name: a, set: {aux: 1}}]\n", "^fleet file [^:]*: vehicle a: set 'aux': write it section.field"),
    ("vehicles: [{name: a, mission: nowhere}]\n", "vehicle a: .*nowhere"),
    ("vehicles: [{name: a, tasks: [{steps: [{kind: drive}]}]}]\n", r"vehicle a: tasks\[0\].steps\[0\]: .*target_chainage_m"),
    ("vehicles: [{name: a, config: missing.yaml}]\n", "vehicle a: .*missing.yaml"),
])
def test_a_wrong_fleet_file_names_the_vehicle_and_the_culprit(tmp_path, text, match):
    path = write(tmp_path, text)
    with pytest.raises(ValueError, match=match) as err:
        fleet_file.load(path, args_of("--fleet", str(path)))
    assert str(path) in str(err.value)


def test_the_vehicles_share_one_step(tmp_path):
    other = tmp_path / "slow.yaml"
    config = Path(fleet_file.vehicle_config()).read_text().replace("step_s: 0.1", "step_s: 0.05")
    assert "step_s: 0.05" in config
    other.write_text(config)
    path = write(tmp_path, f"vehicles: [{{name: a}}, {{name: b, config: {other}}}]\n")
    with pytest.raises(ValueError, match=r"share one clock, but their steps differ \(/a 0.1 s, /b 0.05 s\)"):
        fleet_file.load(path, args_of("--fleet", str(path)))
    (a, b) = fleet_file.load(path, args_of("--fleet", str(path), "--step-s", "0.1"))
    assert a.inputs.step_s == b.inputs.step_s == 0.1


def test_a_live_run_gives_each_vehicle_its_files_and_a_task_server(tmp_path):
    args = args_of("--live", "--rate", "4", "--fleet", str(write(tmp_path)), "--vda5050", "mqtt://127.0.0.1:1884",
                   "--composed")
    vehicles = live.vehicles_of(args)
    cfg = live.config_for(args, vehicles, tmp_path / "out")
    assert isinstance(cfg, GraphConfig) and cfg.live and cfg.realtime and cfg.rate == 4.0 and cfg.window == 1
    assert not cfg.best_effort and cfg.max_steps is None and cfg.composed == "vehicle"
    assert cfg.vehicle_params_files["/v2"] == (tmp_path / "out/vehicles/v2/parameters.yaml").resolve()
    processes = graph_processes.node_processes(cfg)
    assert [p.label for p in processes] == ["/v1/raps_container", "/v2/raps_container", "/v3/raps_container",
                                            "/v1/task_server", "/v2/task_server", "/v3/task_server"]
    container = processes[1].command
    assert str(cfg.vehicle_params_files["/v2"]) in container and "sim.live:=true" in container
    assert f"mission.name:=\"{(tmp_path / 'out/vehicles/v2/mission.yaml').resolve()}\"" in container
    server = processes[4].command
    files = [server[i + 1] for i, a in enumerate(server) if a == "--params-file"]
    assert files[0] == str(cfg.vehicle_params_files["/v2"]) and files[1].endswith("raps_fleet/config/fleet.yaml")
    assert "vda5050.broker_url:=\"mqtt://127.0.0.1:1884\"" in server and "tasks.reverse:=false" not in server
    assert "vda5050.serial_number:=\"v2\"" in server
    assert f"task_list:=\"{(tmp_path / 'out/vehicles/v2/tasks.yaml').resolve()}\"" in server
    assert not any(a.startswith("task_list") for a in processes[3].command)     # v1 has no task list
    assert graph_processes.process_count(3, 5, "vehicle", 3) == 6


def test_a_fleet_run_without_live_goes_to_the_end_of_the_longest_mission(tmp_path):
    args = args_of("--fleet", str(write(tmp_path)))
    cfg = live.config_for(args, live.vehicles_of(args), tmp_path / "out")
    assert not cfg.live and not cfg.side_nodes and cfg.best_effort and cfg.max_steps > 72_000   # shift_2h


@pytest.mark.parametrize("argv, message", [
    (["--rate", "2"], "--rate, --vda5050 and --fleet-token-file belong to a live run: give --live too"),
    (["--vda5050", "mqtt://127.0.0.1:1883"], "--rate, --vda5050 and --fleet-token-file belong to a live run"),
    (["--fleet-token-file", "token"], "--fleet-token-file belong to a live run"),
    (["--live", "--fleet-token-file", "/nonexistent/token"], "--fleet-token-file /nonexistent/token: cannot be read"),
    (["--live", "--engine", "inprocess"], "--live and --fleet run the APLA100-E node graph"),
    (["--live", "--vda5050", "mqtt://127.0.0.1:1"], "cannot reach the broker"),
])
def test_live_options_that_do_not_go_together_are_refused(argv, message, capsys):
    assert cli.main(["run", *argv]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["--live", "--rate", "0"], "must be in (0, 1000]"),
    (["--live", "--vda5050", "http://host:1"], "must look like mqtt://HOST:PORT"),
])
def test_bad_live_values_are_usage_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["run", *argv])
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_a_live_committer_never_ends_a_vehicle_and_paces_the_clock_at_the_rate():
    import struct
    from raps_bringup.graph.step_commit import NS_PER_S, StepCommitter
    dt_ns = 100_000_000
    clocks, now = [], [0.0]

    def stamped(stamp_ns: int, tail: bytes = b"") -> bytes:
        return b"\x00\x01\x00\x00" + struct.pack("<iI", *divmod(stamp_ns, NS_PER_S)) + tail

    class Bag:
        def write(self, topic, data, log_time_ns):
            pass

    commit = StepCommitter([["/a/phase"]], 1, dt_ns, window=1, realtime=True, max_steps=None, writer=Bag(),
                           is_finished=lambda data: data.endswith(b"F"),
                           publish_clock=lambda stamp: clocks.append(stamp) or stamped(stamp),
                           now=lambda: now[0], live=True, rate=4.0)
    commit.start_clock()
    for k in range(1, 9):
        # Every phase says finished: a live vehicle steps on all the same.
        assert commit.on_step(0, "/a/phase", True, stamped((k - 1) * dt_ns, b"F")) is None
        now[0] = k * 0.1 / 4.0 - 1e-6
        commit.realtime_tick(0.1)
        assert clocks[-1] == (k - 1) * dt_ns          # not due yet at 4 x real time
        now[0] = k * 0.1 / 4.0
        commit.realtime_tick(0.1)
        assert clocks[-1] == k * dt_ns                # one step at a time, after the step before
    assert commit.active == {0} and commit.committed == 8
