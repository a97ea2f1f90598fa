"""The APLA100-E in a study: :mod:`raps_bringup.run.inprocess_engine` runs it, seed 002's sizing rules judge it.

A mission the supervisor aborts (no traction energy left, see raps_controller.supervisor) is a failed
variant (:class:`IncompleteMission`), as is one the engine stops at its step limit. Besides the
engine's KPIs (``raps_analysis.kpi``) a variant reports what a sizing study looks at:

- from the run: ``soc_min`` and ``dod_reached`` = 1 − min SOC; ``energy_unserved_kwh`` (demand the
  pack could not deliver), ``energy_unabsorbed_kwh`` (regenerated power neither the pack nor the
  resistor took, i.e. friction braking: Σ max(rejected − chopper, 0)·dt), ``chopper_peak_power_w``,
  ``pack_peak_current_a`` (largest |current|);
- from seed 002 eq. 14-25 applied to the variant's configuration (``raps_analysis.sizing``, worst
  case of seed 002 §4: 35 ‰, 9 km/h, 2 h, 80 % DOD): ``sizing_ok`` (no design rule falls short),
  ``sizing_<component>_ok`` for the motor, inverter, battery, chopper (current and voltage ratings)
  and resistor (V²/R against the braking peak power), ``sizing_shortfalls`` (how many fall short),
  ``sizing_warnings`` (their text, "; "-separated), ``battery_energy_installed_kwh`` (nominal V × Ah)
  and ``battery_capacity_required_kwh`` (eq. 19 × range / DOD). The sizing verdicts depend on the
  configuration only, not on the simulated gradient.
"""
from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from raps_core.units import J_PER_KWH
from raps_study.vehicles import MISSION_GRADIENT, STEP, RunSpec, VehicleAdapter, raw_config

# The design rules by the component they judge: the leading words of raps_analysis.sizing's warning
# lines. The resistor's rule (V²/R at the bus voltage against the braking peak) is apart from the
# chopper's current and voltage ratings, as a study varies the resistance.
RULE_GROUPS = {"motor": "motor", "inverter": "inverter", "battery": "battery", "chopper": "chopper",
               "resistor": "installed resistor"}
EXTRA_KPIS = ("soc_min", "dod_reached", "energy_unserved_kwh", "energy_unabsorbed_kwh", "chopper_peak_power_w",
              "pack_peak_current_a", "sizing_ok", *(f"sizing_{g}_ok" for g in RULE_GROUPS), "sizing_shortfalls",
              "sizing_warnings", "battery_energy_installed_kwh", "battery_capacity_required_kwh")
# The mission sets the track's gradient (inprocess_engine.Components): a study varies mission.gradient_permille.
NOT_SETTABLE = {"track.gradient_permille": MISSION_GRADIENT}


class IncompleteMission(RuntimeError):
    """The supervisor ended the mission before its phases were done (no traction energy left)."""


def check_completed(series: Mapping[str, np.ndarray]) -> None:
    """Raise :class:`IncompleteMission` when the run's last mission phase is the supervisor's abort."""
    from raps_controller import supervisor
    aborted = getattr(supervisor, "ABORTED", None)
    names = series.get("mission_phase.name")
    if aborted is None or names is None or len(names) == 0 or names[-1] != aborted:
        return
    mission = series["mission_phase.mission"][-1] if "mission_phase.mission" in series else "?"
    raise IncompleteMission(f"incomplete mission {mission!r}: {names[-1]} at t = {series['time_s'][-1]:.1f} s "
                            f"(SOC {series['pack.soc'][-1]:.3f})")


def run_kpis(series: Mapping[str, np.ndarray], dt_s: float) -> dict[str, Any]:
    """The run-derived extras of the module docstring, from a run's series."""
    soc = np.asarray(series["pack.soc"], dtype=float)
    chopper = np.asarray(series["chopper.power_w"], dtype=float)
    unabsorbed = np.maximum(np.asarray(series["pack.rejected_power_w"], dtype=float) - chopper, 0.0)
    return {
        "soc_min": float(np.min(soc)),
        "dod_reached": float(1.0 - np.min(soc)),
        "energy_unserved_kwh": float(np.sum(series["pack.unserved_power_w"][1:]) * dt_s / J_PER_KWH),
        "energy_unabsorbed_kwh": float(np.sum(unabsorbed[1:]) * dt_s / J_PER_KWH),
        "chopper_peak_power_w": float(np.max(chopper)),
        "pack_peak_current_a": float(np.max(np.abs(series["pack.current_a"]))),
    }


def init_fields(obj: Any) -> dict[str, Any]:
    """A parameter dataclass back as the mapping it was built from (derived fields left out)."""
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj) if f.init}


def sizing_kpis(params: Mapping[str, Any]) -> dict[str, Any]:
    """Seed 002's sizing rules for the configuration ``params`` ({section: parameter dataclass})."""
    from raps_analysis import sizing
    config = {section: init_fields(obj) for section, obj in params.items()}
    vehicle, drive, ratings = sizing.read_config(config, "variant")
    case = sizing.WorstCase()
    sized = sizing.size(vehicle, drive, case, sizing.chopper_voltages(ratings))
    warnings = sizing.design_rule_warnings(sized, ratings, case)
    groups = {f"sizing_{group}_ok": not any(w.startswith(prefix) for w in warnings)
              for group, prefix in RULE_GROUPS.items()}
    return {
        "sizing_ok": not warnings,
        **groups,
        "sizing_shortfalls": len(warnings),
        "sizing_warnings": "; ".join(warnings),
        "battery_energy_installed_kwh": ratings.battery_nominal_voltage_v * ratings.battery_capacity_ah / 1000.0,
        "battery_capacity_required_kwh": sized.capacity_battery_wh / 1000.0,
    }


class Apla100eAdapter(VehicleAdapter):
    """The battery-electric railway vehicle of seed 002 and its in-process engine."""

    package = "raps_bringup"
    graph = True

    def __init__(self, name: str = "apla100e") -> None:
        self.name = name
        self._sections: dict[tuple[Any, ...], Any] = {}

    def engine(self) -> Any:
        from raps_bringup.run import inprocess_engine
        return inprocess_engine

    def config_module(self) -> Any:
        from raps_bringup.run import run_config
        return run_config

    def sections(self) -> tuple[str, ...]:
        return tuple(self.config_module().SECTIONS)

    def check_name(self, name: str) -> None:
        if name in NOT_SETTABLE:
            raise ValueError(f"{name} is set by the mission; vary {NOT_SETTABLE[name]} instead")
        super().check_name(name)

    def section(self, config_path: str | Path | None, section: str, values: Mapping[str, Any]) -> Any:
        """One section's parameter set with ``values`` replaced, built as ``config.load_config`` builds it
        (its dataclass, strictly, with its ranges) from the parameter file read once, and remembered:
        a study checks thousands of variants, and reading the file takes ~9 ms."""
        path = self.config_file(config_path)
        key = (str(path), path.stat().st_mtime_ns, section, tuple(sorted((k, repr(v)) for k, v in values.items())))
        if key not in self._sections:
            from raps_core.parameters import from_mapping
            raw = raw_config(path)
            if section not in raw:
                raise ValueError(f"{path}: section '{section}' is missing")
            self._sections[key] = from_mapping(self.config_module().SECTIONS[section], {**raw[section], **values},
                                               prefix=section + ".")
        return self._sections[key]

    def check_overrides(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]]) -> None:
        for section, values in overrides.items():
            self.section(config_path, section, values)

    def check_variant(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]],
                      mission: Any, gradient_permille: float | None, step_s: float | None) -> None:
        """Build the variant's components, as the run will: rules between sections (a genset set-point
        above its rating) are checked there."""
        from raps_controller.mission import mission_from_mapping
        engine, config = self.engine(), self.config_module()
        params = {s: self.section(config_path, s, overrides.get(s, {})) for s in config.SECTIONS}
        raw = raw_config(self.config_file(config_path))
        cfg = config.Config(params=params, step_s=float(raw["sim"]["step_s"]) if step_s is None else step_s)
        m = mission_from_mapping(mission, "mission")
        engine.Components(cfg, m if gradient_permille is None else m.with_gradient(gradient_permille))

    def check_run_inputs(self, run: Mapping[str, Any]) -> None:
        if MISSION_GRADIENT in run:
            gradient = run[MISSION_GRADIENT]
            if isinstance(gradient, bool) or not isinstance(gradient, (int, float)):
                raise ValueError(f"{MISSION_GRADIENT} = {gradient!r} must be a number")
            # The track's own range (raps_plant TrackParams), the one the engine applies it to.
            self.check_overrides(None, {"track": {"gradient_permille": gradient}})
        if STEP in run:
            step = run[STEP]
            if isinstance(step, bool) or not isinstance(step, (int, float)) or not 0.0 < step <= 10.0:
                raise ValueError(f"{STEP} = {step!r} is outside the allowed range (0, 10]")

    def mission(self, ref: Any, base_dir: Path) -> tuple[Any, str]:
        """A mission name, a file (relative to the study file), an inline ``{name:, phases:}`` mapping, or
        None for the default mission."""
        from raps_controller import mission_file
        from raps_controller.mission import DEFAULT_MISSION
        if ref is None:
            ref = DEFAULT_MISSION
        if isinstance(ref, Mapping):
            document = {"mission": dict(ref)}
            mission_file.from_document(document, "inline mission", base_dir)
            return document, str(ref.get("name", "inline"))
        if not isinstance(ref, str):
            raise ValueError(f"mission = {ref!r} must be a mission name, a file or a mapping")
        return mission_file.normalized_document(mission_file.resolve(ref, base_dir=base_dir)), ref

    def kpi_names(self) -> tuple[str, ...]:
        from raps_analysis import kpi
        diagnostics = ("energy_regen_generated_kwh", "propulsion_efficiency_steady_peak",
                       "energy_balance_relative_error", "energy_throughput_kwh")
        return (tuple(k for k in kpi.KPI_KEYS if k != "wall_time_s") + diagnostics + EXTRA_KPIS
                + ("mission_completed", "engine_wall_time_s"))

    def configuration(self, config_path: str | Path | None, overrides: Mapping[str, Mapping[str, Any]],
                      mission: Any, gradient_permille: float | None, step_s: float | None) -> dict[str, Any]:
        """As the base, with the gradient and step the run will use (the mission's, the file's)."""
        doc = super().configuration(config_path, overrides, mission, gradient_permille, step_s)
        if gradient_permille is None:
            doc["gradient_permille"] = float(mission["mission"].get("gradient_permille", 0.0))
        if step_s is None:
            doc["step_s"] = float(doc["config"]["sim"]["step_s"])
        return doc

    def run(self, spec: RunSpec) -> dict[str, Any]:
        from raps_controller.mission import mission_from_mapping
        engine = self.engine()
        cfg = self.config_module().load_config(spec.config_path, overrides=spec.overrides)
        mission = mission_from_mapping(spec.mission, spec.mission_ref)
        series, kpis = engine.run(mission, gradient_permille=spec.gradient_permille, step_s=spec.step_s, config=cfg)
        return self.finish(series, kpis, cfg.params, spec.step_s or cfg.step_s)

    def graph_args(self, spec: RunSpec, config: Path, mission: Path) -> list[str]:
        """`raps run` options for the variant's written parameter and mission files."""
        args = ["--config", str(config), "--mission", str(mission)]
        if spec.gradient_permille is not None:
            args += ["--gradient-permille", repr(spec.gradient_permille)]
        if spec.step_s is not None:
            args += ["--step-s", repr(spec.step_s)]
        return args

    def graph_kpis(self, spec: RunSpec, kpis: Mapping[str, Any], run_dir: Path, config: Path) -> dict[str, Any]:
        """The graph run's KPIs (JSON null back to NaN) and the extras, from its bag."""
        from raps_bag import bag_reader
        values = {k: (float("nan") if v is None else v) for k, v in kpis.items() if k != "bag"}
        series, _ = bag_reader.read_series(run_dir / "bag", "")
        cfg = self.config_module().load_config(config)
        out = self.finish(series, values, cfg.params, spec.step_s or cfg.step_s)
        out["graph_run_dir"] = str(run_dir)
        return out

    def finish(self, series: Mapping[str, np.ndarray], kpis: Mapping[str, Any], params: Mapping[str, Any],
               dt_s: float) -> dict[str, Any]:
        """The engine's KPIs plus the extras of the module docstring (the graph path uses it too)."""
        check_completed(series)
        out = dict(kpis)
        out["engine_wall_time_s"] = out.pop("wall_time_s", float("nan"))
        out.update(run_kpis(series, dt_s))
        out.update(sizing_kpis(params))
        return out
