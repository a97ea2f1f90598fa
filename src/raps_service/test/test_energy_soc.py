"""Seed 000 eq. 3-41 (SOC from ∫V_OC·I dt) against the model's charge SOC on the service packs."""
from __future__ import annotations

import numpy as np
import pytest

from raps_bms.battery_pack import BatteryPack
from raps_bms.energy_soc import energy_soc, max_difference
from raps_service.service_config import load_config


def test_energy_soc_by_hand():
    # V_OC = 3 + s: E(s) = 3s + s²/2, E(1) = 3.5.
    assert energy_soc(np.array([0.0, 1.0]), np.array([3.0, 4.0]), 0.5) == pytest.approx((1.5 + 0.125) / 3.5, rel=1e-6)


@pytest.mark.parametrize("vehicle", ["service_van", "service_truck_pto"])
def test_the_energy_and_charge_socs_differ_little_on_the_service_packs(vehicle):
    cfg = load_config(vehicle)
    model = BatteryPack(cfg.pack.battery)
    floor = cfg.pack.soc_floor
    diff = max_difference(model.ocv_table_soc, model.ocv_table_v, floor, 1.0)
    assert diff < 0.02
    # The day's deepest discharge on either scale: same to within that difference.
    from raps_service import service_engine
    series, k = service_engine.run(vehicle, overrides={"day": {"work_sites": 2}})
    soc_min = float(np.min(series["pack.soc"]))
    soc_e_min = float(energy_soc(model.ocv_table_soc, model.ocv_table_v, soc_min))
    assert abs((1 - soc_e_min) - (1 - soc_min)) < 0.02
