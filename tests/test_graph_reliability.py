"""Runs that cannot corrupt each other, nodes that die with their
orchestrator, a shutdown that always ends, the step limit, a full disk, many vehicles.

Each test starts `raps run` processes of its own; those that need a domain of their own lease one
(``domain_lease``) and hand it over explicitly, the rest run on the session's domain (conftest.py).
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

import graph_testing as gt
import ros_helpers
from raps_bringup.dds import domain_lease
from raps_bringup.run import inprocess_engine
from raps_bringup.run.run_config import load_config
from raps_bringup.graph import graph_config
from raps_bringup.dds import shm_cleanup

NEVER_ENDS = """\
mission:
  name: never_ends
  description: "one traction phase far longer than its step limit (600 s + 60 s)"
  phases:
    - {kind: traction, name: far, speed_mps: 2.5, distance_m: 100000.0}
"""
ONE_SECOND = """\
mission:
  name: one_second
  phases:
    - {kind: work_stop, name: wait, duration_s: 1.0}
"""


def _free_domain() -> int:
    """A domain nobody holds now (leased and released: the runs of the test lease it themselves), the
    highest free one: ``auto`` leases (other tests on parallel workers, other runs) take the lowest."""
    for candidate in reversed(domain_lease.AUTO_RANGE):
        try:
            with domain_lease.lease(candidate, "test: picking a free domain") as probe:
                return probe.domain_id
        except domain_lease.DomainInUseError:
            continue
    raise AssertionError("no free ROS domain")


def _own_domain_env(domain: int) -> dict[str, str]:
    """The environment of runs that lease ``domain`` themselves (no lease handed down)."""
    env = ros_helpers.built_environment()
    env.pop(domain_lease.INHERITED_ENV, None)
    env.update(ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
    return env


CLOCK_PUBLISHER = """
import rclpy
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
rclpy.init()
node = Node("foreign_clock")
pub = node.create_publisher(Clock, "/clock", 10)
msg = Clock()
def tick():
    msg.clock.sec += 1
    pub.publish(msg)
node.create_timer(0.1, tick)
print("publishing", flush=True)
try:
    rclpy.spin(node)
except Exception:
    pass
"""


def test_runs_on_one_domain_never_corrupt_each_other(tmp_path):
    """A foreign /clock on the domain is refused before the start, leaving
    nothing that blocks the same --out; two runs started together on one domain: one refuses, naming
    the holder, the other gives the KPIs of a run alone."""
    mission = gt.write_mission(tmp_path)
    domain = _free_domain()
    env = _own_domain_env(domain)
    out = tmp_path / "first"
    real_wait = {k: v for k, v in env.items() if k != graph_config.FOREIGN_DISCOVERY_ENV}
    with ros_helpers.started(ros_helpers.python_command(CLOCK_PUBLISHER), env=env) as clock:
        ros_helpers.read_until(clock, "publishing")
        refused = ros_helpers.run(gt.raps_run_command("--mission", str(mission), "--out", str(out)),
                                  120.0, env=real_wait)
    assert f"another process publishes /clock on ROS domain {domain}" in refused.stderr
    if refused.returncode == graph_config.EXIT_FOREIGN_DURING_RUN:
        # DDS discovery has no deadline: seen only after the first clock, the run stops at once,
        # named, its bag kept; the run then goes to a directory of its own.
        # (the clock counted among the publishers, or the watch of graph_config.FOREIGN_DISCOVERY_S)
        assert "raps run: stopped, " in refused.stderr and " not be this run's own" in refused.stderr
        out = tmp_path / "first_after_a_late_discovery"
    else:
        assert refused.returncode == graph_config.EXIT_FOREIGN_BEFORE_START, refused.stderr
        assert "no bag kept" in refused.stderr
        assert not (out / "bag").exists()

    commands = [gt.raps_run_command("--mission", str(mission), "--out", str(target), "--json")
                for target in (out, tmp_path / "second")]
    processes = [subprocess.Popen(c, env=env, cwd=gt.ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True, start_new_session=True) for c in commands]
    try:
        results = [p.communicate(timeout=180) + (p.returncode,) for p in processes]
    finally:
        for p in processes:
            ros_helpers.stop(p)
    codes = sorted(code for _, _, code in results)
    assert codes == [0, 2], results
    (stdout, _, _), = [r for r in results if r[2] == 0]
    (_, stderr, _), = [r for r in results if r[2] == 2]
    assert f"ROS_DOMAIN_ID {domain} is in use by pid" in stderr and "--domain-id auto" in stderr
    graph = gt.last_json(stdout)
    assert graph["ros_domain_id"] == domain and graph["mission_completed"] is True
    _, alone = inprocess_engine.run(str(mission))
    for key in ("energy_consumed_kwh", "energy_traction_kwh", "sim_time_s", "soc_end"):
        assert graph[key] == pytest.approx(alone[key], rel=1e-9), key


@pytest.mark.parametrize("delay_s", [0.3, 1.0, 2.5, 5.0])
def test_no_node_outlives_a_killed_orchestrator(tmp_path, delay_s):
    """Kill -9 of the orchestrator at any moment of the start-up: no node survives 10 s."""
    out = tmp_path / "run"
    process = gt.popen(gt.raps_run_command("--mission", gt.LONG_MISSION, "--out", str(out)), gt.environment(50))
    try:
        time.sleep(delay_s)
        started = len(ros_helpers.processes_of(str(out)))
        process.kill()
        process.wait(timeout=10)
        left = ros_helpers.wait_gone(str(out), 10.0)
    finally:
        ros_helpers.stop(process)
    assert not left, f"{len(left)} of {started} node processes survived the orchestrator by 10 s"


def test_sigterm_during_a_large_start_up_ends_within_15_s(tmp_path):
    """SIGTERM while 7 vehicles (35 nodes, beyond LOCALHOST discovery's 32 participants) start: the
    orchestrator exits within 15 s, no node and no stub bag left."""
    out = tmp_path / "run"
    process = gt.popen(gt.raps_run_command("--mission", str(gt.write_mission(tmp_path)), "--out", str(out),
                                           "--vehicles", "7"), gt.environment(51))
    try:
        deadline = time.monotonic() + 60.0
        while len(ros_helpers.processes_of(str(out))) < 28 and time.monotonic() < deadline:
            time.sleep(0.2)
        signalled = time.monotonic()
        process.send_signal(signal.SIGTERM)
        _, stderr = process.communicate(timeout=30)
        elapsed = time.monotonic() - signalled
    finally:
        ros_helpers.stop(process)
    assert process.returncode == 128 + signal.SIGTERM, stderr
    assert elapsed < 15.0, elapsed
    assert "SIGTERM received" in stderr
    assert not ros_helpers.wait_gone(str(out), 5.0)
    assert not (out / "bag").exists() or (out / "bag" / "metadata.yaml").exists()


def test_a_fleet_beyond_localhost_discovery_starts_and_runs(tmp_path):
    """The start gate opens for 7 vehicles (36 processes; LOCALHOST discovery reaches 32 unless
    widened, raps_bringup.dds.discovery; above 32 the run leaves shared memory, whose deadlock was seen
    at ten): what 10 vehicles proved, at about half the CPU (discovery grows with the square)."""
    mission = tmp_path / "one_second.yaml"
    mission.write_text(ONE_SECOND)
    completed = gt.run_raps(["--mission", str(mission), "--vehicles", "7", "--out", str(tmp_path / "run"),
                             "--json"], 52, timeout_s=240.0)
    assert completed.returncode == 0, completed.stderr[-2000:]
    document = gt.last_json(completed.stdout)
    assert len(document["vehicles"]) == 7
    assert all(v["mission_completed"] for v in document["vehicles"].values())


def test_the_graph_stops_at_the_step_limit_of_the_inprocess_engine(tmp_path):
    """A mission that cannot finish stops at the in-process engine's limit, reported
    incomplete (exit status 3, mission_completed false) with the KPIs of the part that ran."""
    mission = tmp_path / "never_ends.yaml"
    mission.write_text(NEVER_ENDS)
    out = tmp_path / "run"
    completed = gt.run_raps(["--mission", str(mission), "--out", str(out), "--step-s", "0.25", "--json"], 53)
    assert completed.returncode == 3, completed.stderr
    assert "did not finish within its limit of 2640 steps of 0.25 s" in completed.stderr
    graph = gt.last_json(completed.stdout)
    assert graph["mission_completed"] is False and graph["sim_time_s"] == pytest.approx(660.0)
    with pytest.raises(inprocess_engine.MissionIncomplete) as info:
        inprocess_engine.run(str(mission), step_s=0.25)
    partial = inprocess_engine.run_kpis(info.value.series, 0.25, load_config(), 0.0, completed=False)
    for key in ("energy_consumed_kwh", "energy_traction_kwh", "soc_end"):
        assert graph[key] == pytest.approx(partial[key], rel=1e-9), key
    analysed = ros_helpers.run(["python", "-m", "raps_bringup.cli", "analyze", str(out / "bag"), "--json"],
                               120.0, env=gt.environment(53))
    assert analysed.returncode == 3 and gt.last_json(analysed.stdout)["mission_completed"] is False


def _unshare_available() -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True)
    return probe.returncode == 0


@pytest.mark.skipif(not _unshare_available(), reason="needs a private mount namespace (unshare -m)")
def test_a_full_disk_mid_run_ends_the_run_named_with_the_bag_kept(tmp_path):
    """--out on a file system that fills up during the run: one named error, exit 1, the
    bag up to the failure readable; and on a read-only one: refused before the start."""
    mount = tmp_path / "small"
    mount.mkdir()
    out = mount / "run"
    count = tmp_path / "count_steps.py"
    count.write_text("import sys\nfrom raps_bag import bag_reader\ntry:\n    bag_reader.read_series(sys.argv[1])\n"
                     "    print('steps complete')\nexcept bag_reader.BagReadError as err:\n"
                     "    print('steps', len(err.partial['time_s']))\n")
    run = " ".join(gt.raps_run_command("--mission", gt.LONG_MISSION, "--out", str(out)))
    run_ro = " ".join(gt.raps_run_command("--mission", gt.LONG_MISSION, "--out", str(mount / "ro")))
    script = tmp_path / "full_disk.sh"
    script.write_text(f"mount -t tmpfs -o size=3m tmpfs {mount} || exit 99\n{run}\ncode=$?\n"
                      f"python {count} {out}/bag\nmount -o remount,ro {mount}\n{run_ro}\n"
                      f"echo ro=$?\nexit $code\n")
    completed = ros_helpers.run(["unshare", "-m", "sh", str(script)], 180.0, env=gt.environment(54))
    assert completed.returncode == 1, completed.stderr
    assert f"cannot write the bag at {out}/bag: No space left on device" in completed.stderr
    assert "Traceback" not in completed.stderr
    steps = completed.stdout.split("steps ", 1)[1].split()[0]
    assert steps == "complete" or int(steps) > 100, completed.stdout
    assert "the file system is read-only" in completed.stderr and "ro=2" in completed.stdout


def _lock_files_of(pid: int) -> set[str]:
    """The Fast DDS lock files ``pid`` holds open: its own segment's and its listening ports'."""
    held = set()
    fd_dir = Path(f"/proc/{pid}/fd")
    for fd in os.listdir(fd_dir):
        try:
            target = os.readlink(fd_dir / fd)
        except OSError:
            continue
        name = target.rsplit("/", 1)[-1]
        if target.startswith("/dev/shm/fast") and name.endswith(("_el", "_sl")):
            held.add(name)
    return held


def test_the_files_a_killed_node_held_in_shared_memory_are_removed(tmp_path):
    """A node killed mid-run leaves its Fast DDS segment and ports; the run removes them."""
    out = tmp_path / "run"
    process = gt.popen(gt.raps_run_command("--mission", gt.LONG_MISSION, "--out", str(out)), gt.environment(55))
    try:
        gt.wait_for_steps(out / "bag", process)
        victim = gt.node_pid(process.pid, "battery_node")
        locks = _lock_files_of(victim)
        os.kill(victim, signal.SIGKILL)
        _, stderr = process.communicate(timeout=30)
    finally:
        ros_helpers.stop(process)
    assert "node battery exited with code -9" in stderr
    assert any(name.startswith("fastrtps_") and "port" not in name for name in locks), locks
    # Its own segment and the ports it listened on (shared ones still locked by a live peer aside).
    own = {name for lock in locks for name in (lock, lock[:-3])}
    left = [name for name in own & shm_cleanup.listing() if not _has_live_owner(name)]
    assert not left, sorted(left)


def _has_live_owner(name: str) -> bool:
    base = name.removesuffix("_el").removesuffix("_sl")
    return any(shm_cleanup.is_locked(shm_cleanup.SHM_DIR / (base + suffix)) for suffix in ("_el", "_sl"))


def test_the_domain_used_is_printed_and_recorded(tmp_path):
    """--domain-id auto picks a free domain, prints it and records it as ros_domain_id."""
    env = gt.environment(56)
    completed = gt.run_raps(["--mission", str(gt.write_mission(tmp_path)), "--out", str(tmp_path / "run"),
                             "--domain-id", "auto", "--json"], 56)
    assert completed.returncode == 0, completed.stderr
    document = gt.last_json(completed.stdout)
    session = int(env["ROS_DOMAIN_ID"])
    assert document["ros_domain_id"] != session and f"ROS domain {document['ros_domain_id']}" in completed.stderr
    assert f"ROS domain {document['ros_domain_id']}" in (tmp_path / "run" / "report.md").read_text()
