"""A service vehicle's conventional fuel economy on the bare drive cycle, to check against a published figure.

The vehicle without RAPS (the baseline of service_engine.py) drives one UDDS with no work sites and no auxiliary
load beyond what its engine's idle figure already includes (EPA's city test runs with the accessories
off), warm (the model has no cold start). Published figures to compare with (README):
- service_van, the 2010 Ford Transit Connect: EPA 22 mpg city (Ford, 24 Feb 2009). The label is the 2008
  method's; 40 CFR 600.210-08 (71 FR 77872, 2006) derives it from the unadjusted FTP figure as
  city = 1/(0.003259 + 1.1805/FTP), so FTP = 1.1805/(1/22 − 0.003259) = 28.0 mpg = 8.41 l/100 km.
- service_truck_pto, an F-550 class 5 chassis: no EPA test (GVWR > 8 500 lb); DOE Fact #626 (2010,
  after the National Academy of Sciences) gives 6-12 mpg for class 5 (city and parcel delivery,
  bucket trucks) = 19.6-39.2 l/100 km in service.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from raps_service.service_config import ServiceConfig, load_config
from raps_service.day_sim import simulate
from raps_service.service_day import build_day

L_PER_100KM_PER_MPG = 235.215   # 100 km x 3.785 l / 1.609 km
PUBLISHED = {
    "service_van": {"l_per_100km": 235.215 / (1.1805 / (1.0 / 22.0 - 0.003259)), "range": None,
                    "source": "EPA 22 mpg city (2010 Transit Connect), unadjusted FTP by 40 CFR 600.210-08"},
    "service_truck_pto": {"l_per_100km": None, "range": (235.215 / 12.0, 235.215 / 6.0),
                          "source": "DOE Fact #626 (NAS 2010): class 5 trucks 6-12 mpg"},
}


def conventional_l_per_100km(cfg: ServiceConfig | str) -> float:
    """Fuel of the vehicle without RAPS over one warm UDDS, no work site, no added auxiliary load."""
    cfg = load_config(cfg) if isinstance(cfg, str) else cfg
    day_params = dataclasses.replace(cfg.params["day"], work_sites=0, cycles_per_leg=1, driving_aux_power_w=0.0)
    day = build_day(day_params, cfg.step_s)
    series = simulate(cfg, baseline=True, day=day, record=True)
    fuel_l = float(np.sum(series["powertrain.fuel_rate_kgps"][1:]) * cfg.step_s) / cfg.params["engine"].fuel_density_kgpl
    return 100.0 * fuel_l / (day.distance_m() / 1000.0)
