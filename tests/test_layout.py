"""The package layout holds: ROS-free packages import without rclpy, dependencies point one way,
no import cycle between modules or packages (imports inside functions included).

Direction (docs/DESIGN.md, "Where things live"): nodes → models → core, never back; the tools
(raps_bag, raps_analysis) build on core and models; raps_study on raps_bringup.run (what one run
is, ROS-free); raps_bringup's command line on everything, raps_study included.
"""
from __future__ import annotations

import ast
import functools
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

# A node module is one that wraps a model for ROS; everything else in a model package is a model.
NODE_SUFFIX = "_node"
MODEL_PACKAGES = ("raps_plant", "raps_bms", "raps_controller", "raps_fleet", "raps_service")
ROS_FREE_PACKAGES = ("raps_core", "raps_bag", "raps_analysis")
# Which RAPS packages each package may import (itself always).
ALLOWED = {
    "raps_core": set(),
    "raps_lockstep": {"raps_core", "raps_msgs"},
    "raps_plant": {"raps_core", "raps_lockstep", "raps_msgs"},
    "raps_bms": {"raps_core", "raps_lockstep", "raps_msgs"},
    # raps_bms: the in-process loop (inprocess_loop.py) steps the BMS.
    "raps_controller": {"raps_core", "raps_lockstep", "raps_msgs", "raps_plant", "raps_bms"},
    "raps_bag": {"raps_core"},
    "raps_analysis": {"raps_core", "raps_plant", "raps_bms", "raps_controller"},
    # raps_service: the task forecast of the seed-000 service vehicles (service_forecast.py).
    "raps_fleet": {"raps_core", "raps_lockstep", "raps_msgs", "raps_plant", "raps_bms", "raps_controller",
                   "raps_service"},
    "raps_service": {"raps_core", "raps_lockstep", "raps_msgs", "raps_plant", "raps_bms", "raps_analysis"},
    "raps_study": {"raps_core", "raps_plant", "raps_bms", "raps_controller", "raps_bag", "raps_analysis",
                   "raps_service", "raps_bringup"},
    "raps_bringup": {"raps_core", "raps_lockstep", "raps_msgs", "raps_plant", "raps_bms", "raps_controller",
                     "raps_fleet", "raps_bag", "raps_analysis", "raps_service", "raps_study"},
}
# What raps_study may take of raps_bringup: the ROS-free run (and the package's CommandError).
STUDY_USES_OF_BRINGUP = {"raps_bringup", "raps_bringup.run"}
# ROS-side modules of a package that is otherwise ROS-free (its nodes end in NODE_SUFFIX).
ROS_MODULES = {"raps_fleet": {"task_messages", "spinning"}}


@functools.cache
def parsed(path: Path) -> ast.Module:
    """The syntax tree of ``path``, parsed once a session (several tests walk every module)."""
    return ast.parse(path.read_text())


def modules_of(package: str) -> list[Path]:
    return sorted(p for p in (SRC / package / package).rglob("*.py"))


def ros_free_modules() -> list[str]:
    names = []
    for package in ROS_FREE_PACKAGES:
        names += [f"{package}.{p.stem}" for p in modules_of(package) if p.stem != "__init__"]
    for package in MODEL_PACKAGES:
        names += [f"{package}.{p.stem}" for p in modules_of(package)
                  if p.stem != "__init__" and not p.stem.endswith(NODE_SUFFIX)
                  and p.stem not in ROS_MODULES.get(package, ())]
    # What one run is (raps_bringup.run): the in-process engine and its inputs, no ROS.
    names += [f"raps_bringup.run.{p.stem}" for p in sorted((SRC / "raps_bringup" / "raps_bringup" / "run").glob("*.py"))]
    return names


BLOCKER = """
import importlib.abc, sys
BLOCKED = ("rclpy", "rosidl_runtime_py", "raps_msgs", "nav_msgs", "sensor_msgs", "std_msgs",
           "diagnostic_msgs", "rosgraph_msgs", "rcl_interfaces", "raps_lockstep")
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"blocked for this test: {name}")
        return None
sys.meta_path.insert(0, Block())
import importlib
for name in sys.argv[1:]:
    importlib.import_module(name)
print("ok", len(sys.argv) - 1)
"""


def test_ros_free_modules_import_without_rclpy():
    modules = ros_free_modules()
    assert len(modules) > 20
    path = [str(SRC / p) for p in (*ROS_FREE_PACKAGES, *MODEL_PACKAGES, "raps_bringup")]
    completed = subprocess.run(
        [sys.executable, "-c", f"import sys; sys.path[:0] = {path!r}\n" + BLOCKER, *modules],
        capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr[-3000:]
    assert completed.stdout.startswith("ok")


def raps_imports(path: Path) -> set[str]:
    tree = parsed(path)
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module.split(".")[0])
    return {name for name in found if name.startswith("raps_")}


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_dependencies_point_one_way(package):
    for path in modules_of(package):
        allowed = ALLOWED[package] | {package}
        if (package in MODEL_PACKAGES and not path.stem.endswith(NODE_SUFFIX) and path.stem != "__init__"
                and path.stem not in ROS_MODULES.get(package, ())):
            allowed = allowed - {"raps_lockstep", "raps_msgs"}   # a model never needs ROS
        wrong = raps_imports(path) - allowed
        assert not wrong, f"{path.relative_to(ROOT)} imports {sorted(wrong)}"


MAX_MODULE_LINES = 400


def test_no_module_is_a_grab_bag():
    """One job per file: no Python module of the packages over MAX_MODULE_LINES lines (tests aside)."""
    long = [(p.relative_to(ROOT), n) for p in SRC.rglob("*.py")
            if "/test/" not in p.as_posix() and (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]
    assert not long, long


# Import cycles, imports inside functions included. A unit of the package graph is a package, except
# raps_bringup, whose subpackages (cli, run, graph, dds) are units of their own: raps_study builds
# on raps_bringup.run, and the command line (raps_bringup.cli) on raps_study.
SPLIT_PACKAGES = ("raps_bringup",)


def module_files() -> dict[str, Path]:
    """{dotted module name: file} of every package under src/ (tests aside)."""
    found = {}
    for setup in sorted(SRC.glob("*/setup.py")):
        package_dir = setup.parent / setup.parent.name
        for path in sorted(package_dir.rglob("*.py")):
            parts = path.relative_to(setup.parent).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def module_imports(path: Path, name: str, known: dict[str, Path]) -> set[str]:
    """The RAPS modules ``name`` (at ``path``) imports, anywhere in it: ``from a import b`` is a.b
    when that is a module, else a."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(parsed(path)):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join([*package.split(".")[:len(package.split(".")) - node.level + 1], *filter(None, [base])])
            for alias in node.names:
                found.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base)
    return {m for m in found if m in known and m != name}


def unit_of(module: str) -> str:
    parts = module.split(".")
    return ".".join(parts[:2]) if parts[0] in SPLIT_PACKAGES and len(parts) > 1 else parts[0]


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


@functools.cache
def import_graph() -> dict[str, set[str]]:
    known = module_files()
    return {name: module_imports(path, name, known) for name, path in known.items()}


def test_no_import_cycle_between_modules():
    assert cycles(import_graph()) == []


def test_no_import_cycle_between_packages():
    units: dict[str, set[str]] = {}
    for module, imported in import_graph().items():
        units.setdefault(unit_of(module), set()).update(unit_of(m) for m in imported if unit_of(m) != unit_of(module))
    assert cycles(units) == []


def test_every_package_has_a_row():
    """Each Python package under src/ is in ALLOWED (raps_msgs is generated messages, no Python source)."""
    assert {setup.parent.name for setup in SRC.glob("*/setup.py")} == set(ALLOWED)


def test_raps_study_uses_only_the_run_of_raps_bringup():
    """A study runs variants without the command line: raps_bringup.run, not cli, graph or dds."""
    used = {unit_of(m) for name, imported in import_graph().items() if name.startswith("raps_study")
            for m in imported if m.startswith("raps_bringup")}
    assert used <= STUDY_USES_OF_BRINGUP, used


def test_no_module_outside_the_command_line_reads_a_parsed_namespace():
    """The command line builds one options value (raps_bringup.run.options.RunOptions) and passes it
    down: no getattr(args, ...) outside raps_bringup/cli (a misspelt name would pass silently)."""
    found = []
    for path in sorted(SRC.glob("*/*/**/*.py")):
        if "/test/" in path.as_posix() or "raps_bringup/raps_bringup/cli/" in path.as_posix():
            continue
        for node in ast.walk(parsed(path)):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "getattr"
                    and node.args and isinstance(node.args[0], ast.Name) and node.args[0].id == "args"):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not found, found


# Module files whose name is a role every package may have, not a job.
SHARED_BASENAMES = {"__init__", "__main__", "setup"}


def test_no_two_modules_share_a_name():
    """A module's name says its job: no two modules of the packages (tests aside) share a basename, so
    ``engine`` or ``report`` in a traceback, an import or a search names one file."""
    by_name: dict[str, list[str]] = {}
    for path in module_files().values():
        if path.stem not in SHARED_BASENAMES:
            by_name.setdefault(path.stem, []).append(path.relative_to(SRC).as_posix())
    assert {name: paths for name, paths in by_name.items() if len(paths) > 1} == {}
