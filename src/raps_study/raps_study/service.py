"""The service vehicles of seed 000 in a study: ``raps_service.service_engine`` runs the day with the RAPS and
its idling baseline.

The day is the configuration's ``day`` section (drive cycle, work sites, stop length, loads): a study
varies ``day.*`` parameters, not a mission. ``sim.step_s`` is a configuration value here. Besides the
engine's KPIs (``five_year`` flattened to ``five_year.<key>`` columns), a variant reports what the pack
optimisation of seed 000 weighs:

- ``raps_cost_5y_usd``: what the RAPS costs over the 5 years, the packs it needs plus the overnight
  plug-in energy (``pack_cost_5y_usd`` + ``five_year.plug_in_cost_5y_usd``); None when the pack's
  life is unknown (beyond the DOD rule with no cycle-life figure);
- ``cost_5y_usd``: that cost less the fuel it saves against the idling baseline
  (= −``net_saving_5y_usd``; negative: the RAPS pays for itself);
- ``dod_ok``: the deepest discharge of the day within the unit's acceptable DOD (seed 000 Table 3-1).
"""
from __future__ import annotations

import hashlib
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any, Mapping

from raps_study.vehicles import MISSION_GRADIENT, MISSION_NAME, RunSpec, VehicleAdapter, raw_config

SECTIONS_BESIDES = ("bms", "sim")
# The sections only the RAPS reads: the baseline vehicle has no pack (no EES mass, no BMS) and its
# supervisor leaves the engine on (raps_service.service_engine, "baseline"), and the prices enter the KPIs only.
# The supervisor's section stays in the hash: the baseline's supervisor is built from it.
RAPS_ONLY_SECTIONS = ("ees", "bms", "economics")
# Baselines kept per process (a study has one or a few; ~10 MB each for a UDDS day at 1 s).
BASELINES_KEPT = 4


def baseline_hash(cfg: Any) -> str:
    """SHA-256 of what the idling baseline of a ``ServiceConfig`` depends on: every parameter section
    but RAPS_ONLY_SECTIONS, and the step (the day is built from its section and the step)."""
    text = repr(sorted((name, repr(section)) for name, section in cfg.params.items()
                       if name not in RAPS_ONLY_SECTIONS)) + repr(cfg.step_s)
    return hashlib.sha256(text.encode()).hexdigest()


class ServiceVehicleAdapter(VehicleAdapter):
    """A service vehicle (``service_van``, ``service_truck_pto``) and its backward-looking engine."""

    package = "raps_service"
    run_inputs = ("vehicle",)

    def __init__(self, name: str) -> None:
        self.name = name
        self._base: dict[tuple[str, int], Any] = {}
        self._days: dict[tuple[str, float], Any] = {}
        self._baselines: OrderedDict[str, Mapping[str, Any]] = OrderedDict()
        try:
            import raps_service.service_config  # noqa: F401
        except ImportError as err:
            raise ValueError(f"vehicle {name} needs the package raps_service, which is not installed ({err})") from None

    def engine(self) -> Any:
        from raps_service import service_engine
        return service_engine

    def _config(self) -> Any:
        from raps_service import service_config
        return service_config

    def sections(self) -> tuple[str, ...]:
        return tuple(self._config().SECTIONS) + SECTIONS_BESIDES

    def check_name(self, name: str) -> None:
        if name in (MISSION_NAME, MISSION_GRADIENT):
            raise ValueError(f"{name}: the service vehicle's day is its configuration's day section; vary day.* "
                             "parameters instead")
        super().check_name(name)

    def configured(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]]) -> Any:
        """The variant's ``ServiceConfig`` as ``raps_service.service_config.load_config`` builds it.

        Reading a configuration takes ~0.1 s (the file, Table 3-1, the unit figures), so the file is
        read once and each variant's sections are built from it with their parameter classes and put
        in with ``ServiceConfig.replace`` (which builds the pack again); overrides of ``bms`` or ``sim``,
        which the file read shapes, take the full ``load_config``.
        """
        from raps_core.parameters import from_mapping
        config = self._config()
        path = self.config_file(config_path)
        if set(overrides) & set(SECTIONS_BESIDES):
            return config.load_config(path, overrides)
        key = (str(path), path.stat().st_mtime_ns)
        if key not in self._base:
            self._base[key] = config.load_config(path)
        raw = raw_config(path)
        unknown = sorted(set(overrides) - set(config.SECTIONS))
        if unknown:
            raise ValueError(f"overrides name unknown section(s) {', '.join(unknown)}")
        sections = {s: from_mapping(config.SECTIONS[s], {**raw[s], **values}, prefix=s + ".")
                    for s, values in overrides.items()}
        return self._base[key].replace(**sections) if sections else self._base[key]

    def check_overrides(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]]) -> None:
        self.configured(config_path, overrides)

    def check_variant(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]],
                      mission: Any, gradient_permille: float | None, step_s: float | None) -> None:
        """The whole configuration (the pack built from Table 3-1) and the supervisor of the RAPS run
        built on it, whose SOC thresholds must fit between the pack's floor and full."""
        from raps_service.service_config import build_body
        from raps_service.service_supervisor import Supervisor
        cfg = self.configured(config_path, overrides)
        Supervisor(cfg.params["supervisor"], day=self._day(cfg), body=build_body(cfg),
                   soc_floor=cfg.pack.soc_floor, baseline=False)

    def _day(self, cfg: Any) -> Any:
        """The day of ``cfg`` (its day section at its step), built once per process (the cycle file is
        read and resampled each time, ~7 ms); treat it as read-only."""
        from raps_service.service_day import build_day
        day_key = (repr(cfg.params["day"]), cfg.step_s)
        if day_key not in self._days:
            self._days[day_key] = build_day(cfg.params["day"], cfg.step_s)
        return self._days[day_key]

    def check_run_inputs(self, run: Mapping[str, Any]) -> None:
        return None

    def mission(self, ref: Any, base_dir: Path) -> tuple[Any, str]:
        if ref is not None:
            raise ValueError(f"mission = {ref!r}: the service vehicle's day is its configuration's day section; "
                             "leave mission out and vary day.* parameters")
        return None, "service day (the configuration's day section)"

    def run(self, spec: RunSpec) -> dict[str, Any]:
        """``raps_service.service_engine.run``'s KPIs, with the idling baseline simulated once per baseline
        configuration in this process (:meth:`baseline`): the variants of a pack study share it."""
        from raps_service import service_kpi
        engine = self.engine()
        cfg = self.configured(spec.config_path, spec.overrides)
        day = self._day(cfg)
        start = time.perf_counter()
        series = engine.simulate(cfg, day=day)
        base = self.baseline(cfg, day)
        kpis = service_kpi.compute(series, base, cfg, day)
        kpis["wall_time_s"] = time.perf_counter() - start
        return derived(kpis)

    def baseline(self, cfg: Any, day: Any) -> Mapping[str, Any]:
        """The idling baseline's series of ``cfg``'s vehicle on ``day``, cached by :func:`baseline_hash`
        (the last BASELINES_KEPT configurations; the arrays are shared, so treat them as read-only)."""
        key = baseline_hash(cfg)
        if key in self._baselines:
            self._baselines.move_to_end(key)
        else:
            self._baselines[key] = self.engine().simulate(cfg, baseline=True, day=day)
            while len(self._baselines) > BASELINES_KEPT:
                self._baselines.popitem(last=False)
        return self._baselines[key]


def derived(kpis: Mapping[str, Any]) -> dict[str, Any]:
    """The engine's KPIs plus the costs and the DOD verdict of the module docstring."""
    out = {k: v for k, v in kpis.items() if k != "vehicle"}
    out["engine_wall_time_s"] = out.pop("wall_time_s", float("nan"))
    five = kpis.get("five_year", {})
    pack, plug, saved = kpis.get("pack_cost_5y_usd"), five.get("plug_in_cost_5y_usd"), kpis.get("fuel_saved_5y_usd")
    raps = None if pack is None or plug is None else pack + plug
    out["raps_cost_5y_usd"] = raps
    out["cost_5y_usd"] = None if raps is None or saved is None else raps - saved
    dod, limit = five.get("dod_reached"), five.get("dod_limit")
    out["dod_ok"] = None if dod is None or limit is None else bool(dod <= limit)
    return out
