"""The reference run of the van-on-UDDS figure: FASTSim 3's conventional 2012 Ford Fusion on the same UDDS.

FASTSim 3.1.0 (NREL) is not a RAPS dependency: it lives in a scratch venv of its own (docs/PERFORMANCE.md:
``python3.11 -m venv /tmp/fastsim-venv && /tmp/fastsim-venv/bin/pip install fastsim==3.1.0``), never in
.venv, and is run here as a child process. Its vehicle is the bundled ``2012_Ford_Fusion.yaml``
(conventional), its cycle the bundled ``udds.csv`` (1 s, 1 370 samples: the 1 369 steps of one UDDS,
the cycle RAPS's service day repeats); the timing is around ``SimDrive.walk()``, CPU and wall, after
one untimed walk. Absent the venv the figure says so and RAPS's is printed alone.
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

FASTSIM_PYTHON = Path(os.environ.get("RAPS_FASTSIM_PYTHON", "/tmp/fastsim-venv/bin/python"))
VEHICLE = "2012_Ford_Fusion.yaml"
CYCLE = "udds.csv"

_CHILD = """
import json, sys, time
import fastsim as fsim
veh = fsim.Vehicle.from_resource(sys.argv[1])
cyc = fsim.Cycle.from_resource(sys.argv[2])
steps = len(cyc.to_dict()["time_seconds"]) - 1
cpu, wall = [], []
for run in range(int(sys.argv[3]) + 1):
    sd = fsim.SimDrive(veh, cyc)
    c0, w0 = time.process_time(), time.perf_counter()
    sd.walk()
    if run:
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
print(json.dumps({"version": fsim.__version__, "steps": steps, "cpu_s": cpu, "wall_s": wall}))
"""


def fastsim_udds(runs: int = 5, python: Path = FASTSIM_PYTHON) -> dict[str, Any]:
    """FASTSim's conventional vehicle on its UDDS: ``runs`` timed walks (``cpu_s``, ``wall_s`` lists), or
    ``{"absent": reason}`` when its venv is missing or the child fails."""
    if not python.is_file():
        return {"absent": f"FASTSim not installed ({python} absent): RAPS's figure alone"}
    try:
        child = subprocess.run([str(python), "-c", _CHILD, VEHICLE, CYCLE, str(runs)], capture_output=True,
                               text=True, timeout=300)
    except (OSError, subprocess.TimeoutExpired) as err:
        return {"absent": f"FASTSim did not run ({err})"}
    if child.returncode != 0:
        return {"absent": f"FASTSim failed: {child.stderr.strip().splitlines()[-1:]}"}
    return json.loads(child.stdout.strip().splitlines()[-1])
