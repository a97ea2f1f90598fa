"""A study of a service vehicle simulates the idling baseline once per baseline configuration, and its
variants' KPIs are those of ``raps_service.service_engine.run``, which simulates it every time."""
import math

from raps_service import service_engine
from raps_study.service import ServiceVehicleAdapter, derived
from raps_study.vehicles import RunSpec

SHORT = {"day": {"work_sites": 1, "stop_duration_s": 900.0}}
VARIANTS = (
    {**SHORT, "ees": {"pack": "EV12_Li GBS_100Ah", "parallel_rows": 2}},
    {**SHORT, "ees": {"pack": "EV12_180X DiscoverDryCell", "parallel_rows": 3}},
    {**SHORT, "economics": {"fuel_price_usd_per_l": 1.5}},
    {**SHORT, "supervisor": {"soc_low_above_floor": 0.05, "soc_high_above_floor": 0.2}},
)


def spec(index, overrides):
    return RunSpec(index=index, vehicle="service_van", config_path=None, overrides=overrides, mission=None,
                   mission_ref="", gradient_permille=None, step_s=None, engine="inprocess", config_hash="")


def same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def test_the_baseline_is_simulated_once_per_baseline_configuration(monkeypatch):
    calls = []
    simulate = service_engine.simulate

    def counting(cfg, *, baseline=False, **kwargs):
        calls.append(baseline)
        return simulate(cfg, baseline=baseline, **kwargs)

    adapter = ServiceVehicleAdapter("service_van")
    monkeypatch.setattr(adapter, "engine", lambda: type("E", (), {"simulate": staticmethod(counting)}))
    rows = [adapter.run(spec(i, overrides)) for i, overrides in enumerate(VARIANTS)]
    # the pack and the prices leave the baseline as it was; the supervisor's section is hashed
    assert calls.count(True) == 2 and calls.count(False) == len(VARIANTS)
    for row, overrides in zip(rows, VARIANTS):
        _, kpis = service_engine.run(vehicle="service_van", overrides=overrides)
        expected = derived(kpis)
        for key in ("engine_wall_time_s",):
            row.pop(key), expected.pop(key)
        assert same(row, expected), overrides
