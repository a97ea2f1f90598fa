"""Test-session set-up for every test: tests/ and each package's src/<pkg>/test.

The rule: tests import Python from the working tree, node processes run the built workspace.

- This file prepends every Python package folder ``src/<pkg>`` (those with a ``setup.py``) and
  ``tests/`` (for ``ros_helpers``) to ``sys.path`` of the pytest process only. Pure-Python tests therefore exercise the files being edited, with or without a build.
- ``raps_msgs`` has no Python source in the tree: it is imported from ``ros2_ws/install`` (on the
  path through ``scripts/env.sh``, which ``scripts/test`` sources).
- Subprocesses (nodes, the orchestrator, ``scripts/raps``) do not inherit ``sys.path``: they get
  ``ros_helpers.built_environment()`` and run the executables under
  ``ros2_ws/install/<pkg>/lib/<pkg>/``. ``scripts/setup`` (run by ``scripts/test``) rebuilds the
  workspace whenever anything under ``src/`` changed, so both see the same code.
- Every test session gets its own ``ROS_DOMAIN_ID`` (unless one is set already) and keeps discovery
  on this host, so concurrent test runs on one machine do not hear each other; child processes
  inherit both through ``os.environ``.
"""

from __future__ import annotations

import os
import random
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
SOURCE_DIRS = (*sorted(p.parent for p in (ROOT / 'src').glob('*/setup.py')), ROOT / 'tests')

# Property tests draw the same examples on every run (a CI run must not fail by the luck of the
# draw); RAPS_HYPOTHESIS_EXPLORE=1 lets them explore new examples instead.
try:
    from hypothesis import settings as _hypothesis_settings
except ImportError:
    pass
else:
    _hypothesis_settings.register_profile('raps', derandomize=True, database=None)
    if os.environ.get('RAPS_HYPOTHESIS_EXPLORE') != '1':
        _hypothesis_settings.load_profile('raps')

for directory in reversed(SOURCE_DIRS):
    if str(directory) not in sys.path:
        sys.path.insert(0, str(directory))

# pytest keeps each test module with its assertions rewritten in __pycache__ (gitignored), unless
# bytecode writing is off: with PYTHONDONTWRITEBYTECODE set, every session rewrote the ~180 test
# modules again (3.3 s CPU of collection, 1.6 s with them kept). This process only: children keep the
# environment's setting.
sys.dont_write_bytecode = False

if 'ROS_DOMAIN_ID' not in os.environ:
    # 1..100 keeps every Fast DDS port of a domain inside the non-ephemeral port range.
    os.environ['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def pytest_collection_modifyitems(config, items) -> None:
    """The tier markers of pytest.ini (graph, broker, cluster, slow, serial, alone): tests/tiers.py."""
    import tiers
    tiers.mark(items)
