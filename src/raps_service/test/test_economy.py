"""Each service vehicle's conventional fuel economy against a published figure for its class (README)."""
from __future__ import annotations

import pytest

from raps_service import economy
from raps_service.service_config import load_config
from raps_service.willans_engine import RPM, WillansEngine


def test_the_van_on_the_udds_is_within_5_percent_of_its_epa_city_figure():
    ours = economy.conventional_l_per_100km("service_van")
    published = economy.PUBLISHED["service_van"]["l_per_100km"]
    assert published == pytest.approx(8.41, abs=0.01)           # 22 mpg label -> 28.0 mpg FTP
    assert ours == pytest.approx(published, rel=0.05)


def test_the_truck_on_the_udds_is_inside_the_class_5_range():
    lo, hi = economy.PUBLISHED["service_truck_pto"]["range"]
    assert lo <= economy.conventional_l_per_100km("service_truck_pto") <= hi


@pytest.mark.parametrize("vehicle", ["service_van", "service_truck_pto"])
def test_the_idle_fuel_rate_is_the_published_one_and_t_r_falls_with_speed_at_low_load(vehicle):
    eng = load_config(vehicle).params["engine"]
    w = WillansEngine(eng)
    idle = w.fuel_rate_kgps(w.accessory_torque_nm(eng.idle_speed_radps), eng.idle_speed_radps)
    assert idle == pytest.approx(eng.idle_fuel_rate_kgps, rel=1e-12)          # [DOE861]
    # The accessory share of T_R is a constant power: at twice idle speed it is half the torque.
    assert w.accessory_torque_nm(2 * eng.idle_speed_radps) == pytest.approx(0.5 * w.idle_torque_nm)
    assert w.full_load_torque_nm(eng.idle_speed_radps) < eng.max_torque_nm
    assert w.full_load_torque_nm(2000 * RPM) <= eng.max_torque_nm
