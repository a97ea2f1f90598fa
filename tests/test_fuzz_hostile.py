"""Hostile input never costs memory, time or a result. The cases, as a hostile user tried them
(each re-run here through the installed CLI, in its own process, with its CPU time and peak memory
measured: a refusal is one line with exit 2, a bomb ends within 10 s and 600 MB, never a traceback):

1. YAML alias bombs ("billion laughs", 9 levels x 10 aliases) in a mission (``phases: *a9``), a bag's
   metadata.yaml (``relative_file_paths: *a8``), a study (``description: *a8``, ``name: *a8``) and a
   fleet file;
2. a mission's ``track:`` that is /dev/zero or a FIFO, directly and through a fleet entry's mission;
3. a study's variant count: a Latin hypercube of ``n: 100000000``, a 6-axis x 20-value grid (64 M
   variants) — refused with the count and the limit; ``--limit`` runs a part of the grid;
4. an MCAP decompression bomb: 12 zstd chunks of one 200 MB message of zeros each, ~80 KB on disk;
5. a traction target behind the vehicle: ``to_chainage_m: -500`` is driven to in reverse, in both
   engines; ``example_line`` from ``vehicle.initial_position_m=5000`` drives back to its sites;
6. ``--initial-soc 0`` (also ``-0``, ``1e-300``, ``--set battery.initial_soc=0.0``) on the APLA100-E:
   refused with the range it needs; the fuzzer's three model edges compute or are refused
   (tests/test_fuzz.py ``MODEL_EDGES``);
7. a damaged study folder (results.parquet of random bytes, a line ``42`` or bytes ``\\xff\\xfe`` in
   rows.jsonl): named with what to do, ``--resume`` rebuilds results.parquet
   (src/raps_study/test/test_journal.py);
8. a torn last journal line: repaired before the next row is appended (test_journal.py);
9. a full disk while the plots and the report are written (a tmpfs of a few hundred kB): every file
   not written named in one line, the KPIs printed, exit 1 (both engines);
10. ``raps study FILE --scheduler garbage://x``: exit 2, one line; an unreachable scheduler within
    seconds (test_journal.py);
11. smaller: ``1e6`` in a study file is a number; duplicate YAML keys, ``0x10`` and ``1_0`` refused;
    duplicate ``task_id`` s in a fleet file refused; phases shorter than a step refused; SIGTERM
    during a study writes results.parquet and the manifest's status (test_journal.py); ``raps analyze``
    of a folder without a bag exits 2.
"""
from __future__ import annotations

import importlib.util
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import ros_helpers

# Every test runs the CLI in a child process (~1 s each; tests/tiers.py sees no ros_helpers call).
pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parent.parent
TIME_S = 10.0
MEMORY_MB = 600.0


def _bomb(levels: int) -> str:
    """Anchors a0..a{levels}: each a list of ten aliases of the one before (10**levels strings)."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, levels + 1)]
    return "\n".join(lines) + "\n"


def _nested(key: str, levels: int, body: str) -> str:
    """A document whose ``key`` (under a top-level mapping) is *a{levels}: the bomb's anchors first,
    in a key of their own, so that the document is one mapping."""
    bomb = "\n".join("  " + line for line in _bomb(levels).splitlines())
    return f"bombs:\n{bomb}\n{body.replace('@', f'*a{levels}')}"


# Runs the command as its child and writes that child's resource use: the peak resident memory of a
# process includes what it inherited at fork (Linux keeps the high-water mark across exec), so the
# command is started from this small process, not from the test process that may hold a 200 MB bomb.
_LAUNCHER = """
import json, resource, subprocess, sys
code = subprocess.call(sys.argv[2:])
use = resource.getrusage(resource.RUSAGE_CHILDREN)
open(sys.argv[1], "w").write(json.dumps([use.ru_maxrss, use.ru_utime + use.ru_stime]))
sys.exit(code)
"""


def measured(argv: list[str], timeout_s: float = 120.0) -> dict:
    """Run the CLI (``python -m raps_bringup.cli ARGV``) to its end: exit status, output, CPU and wall
    time, and the peak resident memory of the process and its children."""
    out = Path(subprocess.run(["mktemp", "-d"], capture_output=True, text=True, check=True).stdout.strip())
    start = time.monotonic()
    with open(out / "stdout", "w") as stdout, open(out / "stderr", "w") as stderr:
        process = subprocess.Popen([sys.executable, "-c", _LAUNCHER, str(out / "usage"), sys.executable, "-m",
                                    "raps_bringup.cli", *argv], cwd=ROOT, env=ros_helpers.built_environment(),
                                   stdin=subprocess.DEVNULL, stdout=stdout, stderr=stderr, start_new_session=True)
        try:
            process.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, 9)
            process.wait()
    rss_kb, cpu_s = json.loads((out / "usage").read_text()) if (out / "usage").exists() else (math.inf, math.inf)
    return {"code": process.returncode, "stdout": (out / "stdout").read_text(), "stderr": (out / "stderr").read_text(),
            "wall_s": time.monotonic() - start, "cpu_s": cpu_s, "rss_mb": rss_kb / 1024.0}


def refused(result: dict, *words: str) -> str:
    """A one-line refusal, exit 2, no traceback, within the budgets; the line."""
    stderr = result["stderr"].strip()
    assert result["code"] == 2, result
    assert "Traceback" not in stderr and len(stderr.splitlines()) == 1, stderr
    for word in words:
        assert word in stderr, stderr
    bounded(result)
    return stderr


def bounded(result: dict) -> None:
    """No traceback; at most TIME_S of CPU (the process's own time: on a machine shared by several
    sessions the wall time is the load's) and a generous wall time; at most MEMORY_MB resident."""
    assert "Traceback" not in result["stderr"], result["stderr"]
    assert result["cpu_s"] < TIME_S and result["wall_s"] < 6 * TIME_S, result
    assert result["rss_mb"] < MEMORY_MB, result


def _mission(tmp_path: Path, phases: str = "[{kind: traction, speed_mps: 2.0, distance_m: 10}]",
             extra: str = "", name: str = "m.yaml") -> Path:
    path = tmp_path / name
    path.write_text(f"mission:\n  name: m\n{extra}  phases: {phases}\n")
    return path


# -- 1. alias bombs ---------------------------------------------------------------------------------

def test_alias_bomb_in_a_mission(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(_nested("mission", 9, "mission:\n  name: m\n  phases: @\n"))
    refused(measured(["run", "--engine", "inprocess", "--mission", str(path)]), "expands to more than")


def test_alias_bomb_in_a_study(tmp_path):
    for key in ("description", "name"):
        path = tmp_path / f"{key}.yaml"
        path.write_text(_nested("study", 8, f"study:\n  {key}: @\n  vehicle: apla100e\n"
                                             "  variants: {grid: {mission.gradient_permille: [0]}}\n"))
        refused(measured(["study", str(path), "--out", str(tmp_path / key)]), "expands to more than")


def test_alias_bomb_in_a_fleet_file(tmp_path):
    path = tmp_path / "fleet.yaml"
    path.write_text(_nested("vehicles", 9, "vehicles: @\n"))
    refused(measured(["run", "--fleet", str(path)]), "expands to more than")


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    spec = importlib.util.spec_from_file_location("raps_bag_test_fixtures",
                                                  ROOT / "src" / "raps_bag" / "test" / "conftest.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    bag = tmp_path_factory.mktemp("bags") / "bag"
    module.write_raps_bag(bag)
    return bag


def test_alias_bomb_in_a_bags_metadata(small_bag, tmp_path):
    import shutil
    bag = tmp_path / "bag"
    shutil.copytree(small_bag, bag)
    (bag / "metadata.yaml").write_text(_nested("x", 8, "rosbag2_bagfile_information:\n  relative_file_paths: @\n"))
    result = measured(["analyze", str(bag)])
    # The MCAP files there are read by listing; the metadata is named as damaged.
    assert result["code"] in (1, 2, 3), result
    assert "metadata.yaml" in result["stderr"] and "expands to more than" in result["stderr"]
    bounded(result)


# -- 2. a track that is not a file -------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["zero", "fifo"])
def test_a_track_that_is_a_device_or_a_fifo(tmp_path, kind):
    track = Path("/dev/zero") if kind == "zero" else tmp_path / "pipe.track.yaml"
    if kind == "fifo":
        os.mkfifo(track)
    mission = _mission(tmp_path, extra=f"  track: {track}\n")
    refused(measured(["run", "--engine", "inprocess", "--mission", str(mission)]), "not a regular file")
    fleet = tmp_path / "fleet.yaml"
    fleet.write_text(f"vehicles:\n  - {{name: v1, mission: {mission}}}\n")
    refused(measured(["run", "--fleet", str(fleet)]), "not a regular file")


# -- 3. variants per study ----------------------------------------------------------------------------

def _study(tmp_path: Path, variants: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text("study:\n  name: s\n  vehicle: apla100e\n  description: 1e6 is a number here\n"
                    "  mission: {name: m, phases: [{kind: traction, speed_mps: 2.0, distance_m: 10}]}\n"
                    f"  variants: {variants}\n")
    return path


def test_a_latin_hypercube_of_a_hundred_million_points(tmp_path):
    path = _study(tmp_path, "{sample: {method: latin_hypercube, n: 100000000, seed: 1, "
                            "parameters: {battery.initial_soc: {uniform: [0.5, 0.9]}}}}")
    refused(measured(["study", str(path), "--out", str(tmp_path / "o")]), "n = 100000000", "10000]")


def test_a_grid_of_64_million_variants_and_a_part_of_it(tmp_path):
    axes = {"battery.initial_soc": (0.5, 0.01), "mission.gradient_permille": (-10.0, 1.0),
            "loads.aux_power_w": (1000.0, 50.0), "battery.capacity_deviation": (-0.1, 0.01),
            "battery.ocv_offset_v": (-1.0, 0.1), "battery.resistance_deviation": (0.0, 0.01)}
    grid = ", ".join(f"{a}: [{', '.join(f'{lo + i * step:g}' for i in range(20))}]" for a, (lo, step) in axes.items())
    path = _study(tmp_path, f"{{grid: {{{grid}}}}}")
    refused(measured(["study", str(path), "--out", str(tmp_path / "o")]), "64000000 variants", "--limit")
    # --limit takes a part, counted without building the rest.
    part = measured(["study", str(path), "--out", str(tmp_path / "o"), "--limit", "2", "--no-progress",
                     "--workers", "1"], 180.0)
    assert part["code"] == 0 and "2 variants: 2 ok" in part["stdout"], part
    assert part["rss_mb"] < MEMORY_MB


# -- 4. MCAP decompression bomb -------------------------------------------------------------------------

def test_a_decompression_bomb_bag(tmp_path):
    spec = importlib.util.spec_from_file_location("raps_bag_hostile",
                                                  ROOT / "src" / "raps_bag" / "test" / "test_bag_hostile.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    bag = module.write_zstd_bomb(tmp_path / "bomb")
    result = measured(["analyze", str(bag)])
    assert result["code"] in (1, 2), result
    assert "decompression bomb" in result["stderr"]
    bounded(result)


# -- 5. a target behind the vehicle -----------------------------------------------------------------------

@pytest.mark.graph
@pytest.mark.parametrize("engine", ["inprocess", "graph"])
def test_a_target_behind_the_vehicle_is_driven_to(tmp_path, engine):
    mission = _mission(tmp_path, "[{kind: traction, speed_mps: 2.0, to_chainage_m: -500}]")
    argv = ["run", "--engine", engine, "--mission", str(mission), "--json"]
    graph = ["--out", str(tmp_path / "run"), "--domain-id", "auto"] if engine == "graph" else []
    result = measured(argv + graph, 300.0)
    assert result["code"] == 0, result
    kpis = json.loads(result["stdout"].strip().splitlines()[-1])
    assert kpis["mission_completed"] is True and kpis["distance_shortfall_m"] <= 2.0
    assert kpis["sim_time_s"] > 250.0        # 500 m at 2 m/s, not one step


def test_a_start_past_the_sites_drives_back_to_them():
    result = measured(["run", "--engine", "inprocess", "--mission", "example_line",
                       "--set", "vehicle.initial_position_m=5000", "--json"], 300.0)
    kpis = json.loads(result["stdout"].strip().splitlines()[-1])
    assert result["code"] == 0 and kpis["mission_completed"] is True, result["stderr"]
    assert kpis["distance_shortfall_m"] <= 2.0 * 8


# -- 6. SOC 0 ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv", [["--initial-soc", "0"], ["--initial-soc=-0"], ["--initial-soc", "1e-300"],
                                  ["--set", "battery.initial_soc=0.0"]])
def test_an_empty_pack_is_refused_with_the_range_it_needs(argv):
    refused(measured(["run", "--engine", "inprocess", *argv]), "battery.initial_soc", "the range [0.035")


@pytest.mark.parametrize("vehicle", ["service_van", "service_truck_pto"])
def test_the_service_vehicles_still_start_from_an_empty_pack(vehicle):
    result = measured(["run", "--vehicle", vehicle, "--engine", "inprocess", "--initial-soc", "0"], 300.0)
    assert result["code"] in (0, 3) and "Traceback" not in result["stderr"], result


# -- 9. a full disk ------------------------------------------------------------------------------------------

@pytest.fixture
def tiny_disk(tmp_path):
    """mount(size_kb): a tmpfs of that size (the test makes it, you are root), unmounted after."""
    mounts = []

    def mount(size_kb: int) -> Path:
        target = tmp_path / f"full{len(mounts)}"
        target.mkdir()
        if subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_kb}k", "tmpfs", str(target)],
                          capture_output=True).returncode != 0:
            pytest.skip("cannot mount a tmpfs here (not root)")
        mounts.append(target)
        return target

    try:
        yield mount
    finally:
        for target in mounts:
            subprocess.run(["umount", "-l", str(target)], check=False)


def _kb_without_outputs(out: Path) -> int:
    """The tmpfs pages (kB) of a run folder's files but its plots and report."""
    pages = sum(-(-p.stat().st_size // 4096) for p in out.rglob("*") if p.is_file()
                and p.parent.name != "plots" and p.name != "report.md")
    return 4 * pages


@pytest.mark.graph
@pytest.mark.parametrize("engine", ["inprocess", "graph"])
def test_a_full_disk_names_each_unwritten_file_and_still_prints_the_kpis(tmp_path, tiny_disk, engine):
    mission = _mission(tmp_path, "[{kind: traction, speed_mps: 2.0, distance_m: 40}, "
                                 "{kind: work_stop, duration_s: 20}]")
    argv = ["run", "--engine", engine, "--mission", str(mission)] + (["--domain-id", "auto"] if engine == "graph" else [])
    # Room for what the run writes before its plots (the graph's bag, logs, parameters), plus 100 kB:
    # less than the plots (~240 kB) and the report need.
    needed_kb = 0
    if engine == "graph":
        reference = measured(argv + ["--out", str(tmp_path / "reference")], 300.0)
        assert reference["code"] == 0, reference
        needed_kb = _kb_without_outputs(tmp_path / "reference")
    disk = tiny_disk(needed_kb + 100)
    result = measured(argv + ["--out", str(disk / "run")], 300.0)
    assert result["code"] == 1, result
    lines = [line for line in result["stderr"].strip().splitlines() if "ROS domain" not in line]
    assert lines and all(line.startswith("raps run: cannot write ") and "No space left on device" in line
                         for line in lines), lines
    assert "Traceback" not in result["stderr"]
    assert "energy consumed" in result["stdout"]


# -- 11. smaller ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("text, words", [("a: 1\na: 2\n", "is given twice"), ("a: 0x10\n", "'0x10'"),
                                         ("a: 1_0\n", "'1_0'")])
def test_yaml_oddities_are_refused_in_every_file(tmp_path, text, words):
    path = tmp_path / "odd.yaml"
    path.write_text("mission:\n  name: m\n  phases: [{kind: work_stop, duration_s: 2}]\n" + text)
    refused(measured(["run", "--engine", "inprocess", "--mission", str(path)]), words)


def test_an_exponent_is_a_number_in_a_study_file(tmp_path):
    from raps_study import study as study_mod
    path = tmp_path / "e.yaml"
    path.write_text("study:\n  name: e\n  vehicle: apla100e\n  variants: {list: [{loads.aux_power_w: 1e3}]}\n")
    (variant,) = study_mod.parse(path).variants
    assert variant.inputs["loads.aux_power_w"] == 1000.0


def test_duplicate_task_ids_in_a_fleet_file(tmp_path):
    fleet = tmp_path / "fleet.yaml"
    task = "{task_id: survey, steps: [{kind: work, duration_s: 10}]}"
    fleet.write_text(f"vehicles:\n  - {{name: v1, tasks: [{task}, {task}]}}\n")
    refused(measured(["run", "--fleet", str(fleet), "--live"]), "task_id 'survey' is already")


def test_phases_shorter_than_a_step(tmp_path):
    mission = _mission(tmp_path, "[" + ", ".join(["{kind: work_stop, duration_s: 0.001}"] * 3) + "]")
    refused(measured(["run", "--engine", "inprocess", "--mission", str(mission)]), "shorter than the step")


def test_analyze_of_a_folder_without_a_bag(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    refused(measured(["analyze", str(tmp_path)]), "not a bag")
