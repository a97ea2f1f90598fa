"""What a graph run leaves besides its bag: each vehicle's series read back and its KPIs, the report.

The series are read from the bag (the code path ``raps analyze`` takes), so the KPIs printed are
the recording's; the report is raps_analysis.analysis_report's, one per vehicle.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

from raps_analysis import analysis_report
from raps_analysis.run_kpis import run_kpis
from raps_bag import bag_reader
from raps_bringup.run.run_config import load_config
from raps_bringup.graph.graph_config import GraphConfig


def co2_factor(params_file: Path) -> float:
    """The genset's CO2 per kg of fuel of a parameter file."""
    return load_config(params_file).params["genset"].co2_per_fuel_kgpkg


def series_and_kpis(cfg: GraphConfig, namespace: str, *, mission: Any = None, day: Any = None,
                    within_limit: bool = True) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read one vehicle's series back from the bag and compute its KPIs (those of the in-process
    engine: :func:`raps_analysis.run_kpis.run_kpis`)."""
    series, _meta = bag_reader.read_series(cfg.bag_dir, namespace)
    return series, run_kpis(series, cfg.step_s, co2_kg_per_kg_fuel=co2_factor(cfg.params_file),
                            mission=mission, day=day, within_limit=within_limit)


def report_dir(out_dir: Path, cfg: GraphConfig, namespace: str) -> Path:
    """Where a vehicle's report goes: ``out_dir`` for a single vehicle, a folder per namespace else."""
    return out_dir if len(cfg.namespaces) == 1 else out_dir / namespace.strip("/").replace("/", "_")


def write_report(out_dir: Path, cfg: GraphConfig, namespace: str, series: dict[str, Any],
                 mission_name: str, notes: list[str] | None = None, day: Any = None,
                 plots: bool = True) -> Path:
    """The run report of one vehicle (Markdown, with plots unless not ``plots``); its path. ``notes``
    go into it (the ROS domain, a mission that did not finish)."""
    title = f"RAPS run report: {mission_name} (node graph{', ' + namespace if namespace else ''})"
    return analysis_report.write_run_report(report_dir(out_dir, cfg, namespace), series,
                                            co2_kg_per_kg_fuel=co2_factor(cfg.params_file),
                                            config=cfg.params_file, title=title, notes=notes, day=day,
                                            plots=plots)
