"""The test tiers: which tests start a DDS graph, a broker or a cluster, and which are slow.

``scripts/test --unit`` runs the tests with none of the markers below (pytest.ini names them); the
root conftest.py applies them at collection (``mark(items)``):

- ``graph``: the test uses DDS. Found from the test module's source: the test function, or a fixture
  or helper of its module that it reaches (by name, transitively), refers to ``graph_testing``,
  ``rclpy.init`` / ``rclpy.create_node`` (a participant in this process) or ``ros_helpers.run`` /
  ``ros_helpers.started`` (a child in the built environment: nodes, ``raps run``, ``raps study``).
- ``broker``: the test takes the ``mosquitto`` fixture (raps_fleet/test/conftest.py).
- ``cluster``: the test takes the ``dask_cluster`` fixture (raps_study/test/conftest.py), or is in a
  module of ``PATH_TIERS``.
- ``slow``: listed in ``SLOW`` below (measured, ``scripts/test --unit --durations=40``) or in a module
  of ``PATH_TIERS`` marked slow, without any of the above.

``scripts/test`` runs the default set on parallel workers (pytest-xdist, ``--dist loadfile``) at the
lowest priority, beside them the ``serial`` tests at normal priority, then the ``alone`` tests by
themselves: ``mark`` adds ``serial`` to the tests of ``SERIAL`` and ``SERIAL_MODULES`` (what they assert
holds on a loaded machine but not beside another worker of the same priority on two cores: a real-time
rate, a deadline) and ``alone`` to those of ``ALONE`` (a subscriber keeping up with a flat-out graph).
"""
from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

TIERS = ("graph", "broker", "cluster", "slow")
# A unit test that takes longer than this hangs (pytest.ini's timeout covers the other tiers).
UNIT_TIMEOUT_S = 60.0
FIXTURE_TIERS = {"mosquitto": "broker", "broker_factory": "broker", "dask_cluster": "cluster"}
# (module, attribute) references that mean DDS; a bare module name means any attribute of it.
DDS_REFERENCES = {("graph_testing", None), ("rclpy", "init"), ("rclpy", "create_node"),
                  ("ros_helpers", "run"), ("ros_helpers", "started")}
# Test modules (file names) whose every test starts what the tier names, without a fixture that says so
# (raps_study's runner starts a local Dask cluster itself).
PATH_TIERS = {"test_cluster.py": "cluster", "test_two_hosts.py": "broker",
              # property-based fuzzers: hundreds of examples each (the graph one is graph by reference)
              "test_fuzz.py": "slow"}
# Test node ids (file name::function, parameters left off) over 3 s at load 8 on the 2-core machine
# that start none of the above: convergence ladders and whole service days
# (scripts/test --unit --durations=40, 2026-12-24).
SLOW = frozenset({
    "test_run_refusals.py::test_every_accepted_step_is_within_2_percent_of_the_smallest",
    "test_engine.py::test_work_cycle_consumption_converges_when_halving_the_step",
    "test_service_engine.py::test_the_energy_balance_closes_on_every_run",
    "test_graph_service.py::test_size_and_run_of_a_service_vehicle_take_set",
    # issue 25: several service days each (in-process), the sensitivity study's runs, the cell-model fits
    "test_saving_causes.py::test_more_regeneration_saves_no_less_and_the_causes_sum_to_the_saving",
    "test_sensitivity.py::test_a_sensitivity_report_with_tornado_plots",
    "test_cells_cmd.py::test_raps_cells_reproduces_the_seed_ordering_and_mean_bounds",
    "test_cell_models.py::test_the_fit_recovers_a_known_cell",
})

# Test node ids (file name::function) run beside the parallel workers in a pytest of their own at normal
# priority, the workers at the lowest (scripts/test): wall-clock assertions measured to fail beside another
# worker at the same priority (the bridge's state count in 4 s of wall time: 1 of 1 at load 20), on a
# real-time rate (live mode at 10 x) or a deadline (15 s to stop 35 nodes starting).
# Every test of the SERIAL_MODULES (file names) is serial: live mode's graphs step in real time.
SERIAL_MODULES = frozenset({"test_live.py", "test_live_service.py"})
SERIAL = frozenset({
    "test_mqtt_bridge.py::test_orders_and_instant_actions_over_mosquitto",
    "test_graph_reliability.py::test_sigterm_during_a_large_start_up_ends_within_15_s",
})
# ... and these after everything else, alone on the machine: a Python subscriber with the default QoS
# keeping up with a flat-out graph (missed steps beside lowest-priority workers too, 1 of 1).
ALONE = frozenset({
    "test_default_subscriber.py::test_a_default_subscriber_started_before_the_run_hears_every_step",
})


def _aliases(tree: ast.AST) -> tuple[dict[str, str], set[str]]:
    """{local name: module} of ``import m as n``, and the names imported from a DDS reference."""
    modules = {module: module for module, _ in DDS_REFERENCES}   # bound by any means (importorskip)
    dds_names: set[str] = set()
    modules_of_interest = {module for module, _ in DDS_REFERENCES}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                # ``import rclpy.context`` binds ``rclpy``; ``import a.b as c`` binds ``c`` to a.b.
                module = alias.name if alias.asname else alias.name.split(".")[0]
                if module in modules_of_interest:
                    modules[alias.asname or module] = module
        elif isinstance(node, ast.ImportFrom) and node.module in modules_of_interest:
            for alias in node.names:
                if (node.module, None) in DDS_REFERENCES or (node.module, alias.name) in DDS_REFERENCES:
                    dds_names.add(alias.asname or alias.name)
    return modules, dds_names


def _referenced(node: ast.AST, modules: dict[str, str], dds_names: set[str]) -> tuple[set[str], bool]:
    """Names ``node`` refers to, and whether it refers to DDS directly."""
    names: set[str] = set()
    dds = False
    for sub in ast.walk(node):
        if isinstance(sub, ast.Name):
            names.add(sub.id)
            dds = dds or sub.id in dds_names or (modules.get(sub.id), None) in DDS_REFERENCES
        elif isinstance(sub, ast.Attribute) and isinstance(sub.value, ast.Name):
            dds = dds or (modules.get(sub.value.id), sub.attr) in DDS_REFERENCES
    return names, dds


@functools.cache
def dds_functions(path: Path) -> frozenset[str]:
    """Top-level functions of the module at ``path`` that reach DDS (directly or through another)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    modules, dds_names = _aliases(tree)
    refs: dict[str, set[str]] = {}
    uses: set[str] = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            refs[node.name], direct = _referenced(node, modules, dds_names)
            if direct:
                uses.add(node.name)
    changed = True
    while changed:
        grown = {name for name, called in refs.items() if called & uses}
        changed = not grown <= uses
        uses |= grown
    return frozenset(uses)


def _conftests(path: Path) -> tuple[Path, ...]:
    """The conftest.py files whose fixtures a test at ``path`` may take (its folder and above)."""
    return tuple(folder / "conftest.py" for folder in path.parents if (folder / "conftest.py").is_file())


def _tiers_of(item: pytest.Item) -> set[str]:
    fixtures = set(getattr(item, "fixturenames", ()))
    found = {tier for fixture, tier in FIXTURE_TIERS.items() if fixture in fixtures}
    path_tier = PATH_TIERS.get(item.path.name)
    if path_tier is not None and path_tier != "slow":
        found.add(path_tier)
    function = getattr(item, "originalname", item.name)
    cls = getattr(item, "cls", None)
    own = dds_functions(item.path)
    if function in own or (cls is not None and cls.__name__ in own) or fixtures & own \
            or any(fixtures & dds_functions(conftest) for conftest in _conftests(item.path)):
        found.add("graph")
    if not found and (f"{item.path.name}::{function}" in SLOW or path_tier == "slow"):
        found.add("slow")
    return found


def mark(items: list[pytest.Item]) -> None:
    """Add the tier and serial markers to the collected ``items`` (pytest_collection_modifyitems)."""
    for item in items:
        if item.path.suffix != ".py":
            continue
        present = {m.name for m in item.iter_markers()}
        tiers = _tiers_of(item) | (present & set(TIERS))
        for tier in tiers - present:
            item.add_marker(getattr(pytest.mark, tier))
        if not tiers and "timeout" not in present:
            item.add_marker(pytest.mark.timeout(UNIT_TIMEOUT_S))
        node = f"{item.path.name}::{getattr(item, 'originalname', item.name)}"
        if node in ALONE and "alone" not in present:
            item.add_marker(pytest.mark.alone)
        elif (item.path.name in SERIAL_MODULES or node in SERIAL) and "serial" not in present:
            item.add_marker(pytest.mark.serial)


def files_of(nodes: frozenset[str], modules: frozenset[str], paths: list[str]) -> list[str]:
    """The test files under ``paths`` (folders or files) that hold any of ``nodes`` (file::function) or
    are among ``modules``: what scripts/test collects for its serial and alone runs."""
    names = modules | {node.split("::")[0] for node in nodes}
    found: list[str] = []
    for path in map(Path, paths):
        candidates = [path] if path.is_file() else sorted(path.rglob("test_*.py"))
        found += [str(c) for c in candidates if c.name in names]
    return found


if __name__ == "__main__":
    import sys
    runs = {"--serial-files": (SERIAL, SERIAL_MODULES), "--alone-files": (ALONE, frozenset())}
    if len(sys.argv) < 2 or sys.argv[1] not in runs:
        sys.exit("usage: tiers.py --serial-files|--alone-files PATH...")
    sys.stdout.write("".join(f"{path}\n" for path in files_of(*runs[sys.argv[1]], sys.argv[2:])))
