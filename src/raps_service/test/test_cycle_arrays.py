"""The backward-looking engine's fast path: the cycle's part for the whole day (cycle_arrays) equals the scalar
models interval by interval, and the compiled step loop (day_loop) gives the numbers the same source gives
interpreted."""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import raps_service
from raps_service.service_config import build_body, build_powertrain, load_config
from raps_service.cycle_arrays import DRIVELINE_COLUMNS, driveline_arrays, wheel_arrays
from raps_service.day_sim import simulate
from raps_service.service_day import build_day

UDDS = {"day": {"work_sites": 0}}
CASES = {
    "van": ("service_van", UDDS),
    "truck": ("service_truck_pto", UDDS),
    # A small engine: the table's gear often exceeds the full load (34 kickdowns with the van's, 447 here).
    "van_kickdown": ("service_van", {**UDDS, "engine": {"max_torque_nm": 40.0}}),
    # A clutch: braking disconnects the engine, the PTO takes its share from the transmission.
    "truck_manual": ("service_truck_pto", {**UDDS, "transmission": {"bell_housing": "manual"}}),
}


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("baseline", [False, True], ids=["raps", "baseline"])
def test_the_day_s_arrays_are_the_scalar_models_values_bit_for_bit(case, baseline):
    vehicle, overrides = CASES[case]
    cfg = load_config(vehicle, overrides)
    day = build_day(cfg.params["day"], cfg.step_s)
    body, pt = build_body(cfg, baseline=baseline), build_powertrain(cfg, baseline=baseline)
    wheel = wheel_arrays(body, day)
    cols = driveline_arrays(pt, wheel)
    assert set(cols) == set(DRIVELINE_COLUMNS)
    for k in range(day.steps + 1):
        demand = body.demand(*day.interval(k))
        for name, values in wheel.items():
            assert _same(float(values[k]), getattr(demand, name)), (k, name)
        d = pt.driveline(demand)
        scalar = {"moving": d.moving, "braking": d.braking, "gear": d.gear,
                  "transmission_torque_nm": d.transmission_torque_nm,
                  "transmission_speed_radps": d.transmission_speed_radps, "wheel_power_w": d.wheel_power_w,
                  "final_drive_loss_w": d.final_drive_loss_w, "transmission_loss_w": d.transmission_loss_w,
                  "braking_to_crank": d.braking_to_crank, "pto_on_shaft": d.pto_on_shaft}
        if d.running is not None and d.regen is not None:
            e = d.running
            scalar.update({"idle_running": e is pt.idle_terms, "engine_speed_radps": e.speed_radps,
                           "accessory_torque_nm": e.accessory_torque_nm, "loss_pressure_pa": e.loss_pressure_pa,
                           "loss_torque_nm": e.loss_torque_nm, "full_load_torque_nm": e.full_load_torque_nm,
                           "generator_speed_radps": e.generator.speed_radps,
                           "generator_max_power_w": e.generator.max_power_w,
                           "regen_speed_radps": d.regen.speed_radps, "regen_max_power_w": d.regen.max_power_w})
        for name, value in scalar.items():
            assert _same(float(cols[name][k]), float(value)), (k, name)
    if case == "van_kickdown":
        table_gear = 1 + np.searchsorted(pt.transmission.params.upshift_speeds_mps, wheel["speed_mps"], side="right")
        assert np.count_nonzero((cols["gear"] > 0) & (cols["gear"] < table_gear)) > 100


# Run in a child with raps_service's sources first on the path: every module interpreted, the rest as built.
_CHILD = """
import json, sys
import numpy as np
import raps_service.day_loop as loop
from raps_service.service_config import load_config
from raps_service.day_sim import simulate
assert loop.__file__.endswith(".py"), loop.__file__
cfg = load_config(sys.argv[1], json.loads(sys.argv[2]))
series = simulate(cfg, baseline=sys.argv[3] == "1")
np.savez(sys.argv[4], **series)
"""
SHORT_DAY = {"day": {"work_sites": 1, "stop_duration_s": 300.0}}


@pytest.mark.parametrize("vehicle,baseline", [("service_van", False), ("service_truck_pto", True)])
def test_the_compiled_loop_gives_the_numbers_of_the_interpreted_source(vehicle, baseline, tmp_path):
    package = Path(raps_service.__file__).parent
    source = tmp_path / "src" / "raps_service"
    source.mkdir(parents=True)
    for path in package.glob("*.py"):
        shutil.copy(path, source / path.name)
    out = tmp_path / "series.npz"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path / "src"), os.environ.get("PYTHONPATH", "")])}
    child = subprocess.run([sys.executable, "-c", _CHILD, vehicle, json.dumps(SHORT_DAY), "1" if baseline else "0",
                            str(out)], env=env, capture_output=True, text=True, timeout=120)
    assert child.returncode == 0, child.stderr[-2000:]
    compiled = simulate(load_config(vehicle, SHORT_DAY), baseline=baseline)
    interpreted = np.load(out)
    assert set(interpreted.files) == set(compiled)
    for key, values in compiled.items():
        np.testing.assert_array_equal(interpreted[key], values, err_msg=key)
