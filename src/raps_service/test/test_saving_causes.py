"""The saving by cause (raps_service.saving_causes) and regeneration that never costs fuel."""
from __future__ import annotations

import pytest

from raps_service import service_engine, saving_causes

SHORT = {"day": {"work_sites": 2, "stop_duration_s": 1200.0}}


@pytest.mark.parametrize("vehicle", ["service_van", "service_truck_pto"])
def test_more_regeneration_saves_no_less_and_the_causes_sum_to_the_saving(vehicle):
    saved = []
    for alpha in (0.0, 0.5, 1.0):
        _, k = service_engine.run(vehicle, overrides={**SHORT, "connection": {"regen_coefficient": alpha}})
        parts = sum(k[key] for key in saving_causes.KEYS)
        assert parts == pytest.approx(k["fuel_saved_kg"], rel=0.01)
        assert k["fuel_saved_regen_kg"] >= -1e-12
        if alpha == 0.0:
            assert k["fuel_saved_regen_kg"] == 0.0
        assert k["fuel_saved_anti_idling_kg"] > 0.0
        saved.append(k["fuel_saved_kg"])
    assert saved[0] <= saved[1] + 1e-12 <= saved[2] + 2e-12


def test_the_anti_idling_part_is_the_idle_fuel_of_the_stops_without_charging():
    """With the engine never charging (thresholds at the floor, pack full) the anti-idling part is the
    baseline's standing fuel less the restarts' fuel (and the RAPS run stops its engine at the work sites)."""
    import numpy as np
    over = {**SHORT, "supervisor": {"soc_low_above_floor": 0.0, "soc_high_above_floor": 0.0,
                                    "charge_min_engine_efficiency": 1.0}, "connection": {"regen_coefficient": 0.0}}
    series, k = service_engine.run("service_van", overrides=over)
    assert k["fuel_engine_charging_kg"] == 0.0
    standing = series["powertrain.gear"][1:] == 0
    base = series["baseline.powertrain.fuel_rate_kgps"][1:]
    raps = series["powertrain.fuel_rate_kgps"][1:]
    assert k["fuel_saved_anti_idling_kg"] == pytest.approx(float(np.sum((base - raps)[standing])))
