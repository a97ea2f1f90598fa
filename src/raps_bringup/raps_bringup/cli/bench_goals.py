"""The reference run and the goal of each `raps bench` figure, printed beside it (never asserted).

A reference is the figure of the run the bench figure is compared against, measured side by side on
the project's 2-core VM (date; commands and ranges in docs/PERFORMANCE.md); a goal is README's speed
table's. Shared machine: compare a figure with its reference only
when both were measured in one session.
"""
from __future__ import annotations

# FASTSim 3.1.0, its 2022 Renault Zoe ZE50 (battery-electric) on the shift_2h speed trace at 0.1 s.
_FASTSIM_SHIFT = "FASTSim 3.1.0 Zoe BEV, same trace: 7 680-7 876 x wall, 6 823-6 944 x CPU (2026-12-24)"

# (part, figure) -> (reference, goal); either may be empty.
FIGURES: dict[tuple[str, str], tuple[str, str]] = {
    ("inprocess", "wall_time_s"): ("7441655 (the engine before mypyc) 1.02-1.56 s at load 18-24 (2026-12-24)", "< 1 s"),
    ("inprocess", "cpu_time_s"): ("7441655 (the engine before mypyc) 0.424-0.458 s (2026-12-24)", "< 1 s"),
    ("inprocess", "real_time_factor"): (_FASTSIM_SHIFT, ">= 3 x FASTSim (>= 23 600 x)"),
    ("inprocess", "real_time_factor_cpu"): (_FASTSIM_SHIFT, ">= 3 x FASTSim (>= 23 600 x)"),
    ("inprocess", "us_per_step"): ("FASTSim 3.1.0 Zoe BEV, same trace: 14 us (CPU, 2026-12-24)", "<= 4.6 us"),
    ("graph", "real_time_factor"): ("f219bcc 161-171 x (2026-12-22)", ">= 100 x real time"),
    ("graph", "wall_time_s"): ("", "<= 72 s"),
    ("graph", "launch_and_discovery_s"): ("2c691b1 (4 s foreign-graph wait) 4.03-4.52 s; with localhost-only discovery "
                                          "now 1.14-1.60 s at load 8-13 (2026-12-24)", "<= 1.5 s"),
    ("bag", "read_s"): ("1.6 s (2026-12-13)", "analysis < 10 s"),
    ("service", "cpu_time_s"): ("bfedaf5 (uncompiled backward-looking engine): 0.70 s (2026-12-24)", ""),
    ("service", "steps_per_s_cpu"): ("bfedaf5 (uncompiled backward-looking engine): ~37 000 (2026-12-24)", ""),
    ("service", "udds_steps_per_s_cpu"): ("fastsim_udds_steps_per_s_cpu below (this run); bfedaf5 (uncompiled): "
                                          "~33 000 (2026-12-24)", ">= FASTSim's conventional vehicle"),
    ("service", "fastsim_udds_steps_per_s_cpu"): ("FASTSim 3.1.0 2012 Ford Fusion on its udds.csv, this run "
                                                  "(/tmp/fastsim-venv)", ""),
    ("service", "udds_vs_fastsim_cpu"): ("", ">= 1"),
    ("study", "dask_speedup_1_to_2"): ("pool 1.38-1.64 x (2026-12-15)", ">= 1.8 x"),
    ("study", "dask_vs_pool_2_pct"): ("+12 to +32 % (2026-12-15)", "<= 10 %"),
    ("study", "task_overhead_cpu_pct"): ("+0 to 2 % (2026-12-15)", "<= 5 %"),
    ("fleet", "composed_memory_per_vehicle_mib"): ("72 MiB (README)", "50 vehicles < 4 GB"),
    ("fleet", "live_grouped_2_vehicles_held_at_real_time"): ("100 at 0.25 s, quiet machine (2026-12-24)",
                                                             "100, each with task server and VDA 5050 bridge"),
    ("fleet", "live_grouped_2_memory_per_vehicle_mib"): ("16 MiB, 1.8 GB at 100 (2026-12-24)", "100 vehicles < 4 GB"),
}


def beside(part: str, figure: str) -> str:
    """``reference ...; goal ...`` for a figure, or ``""`` when it has neither."""
    reference, goal = FIGURES.get((part, figure), ("", ""))
    return "; ".join(text for text in (f"reference {reference}" if reference else "",
                                       f"goal {goal}" if goal else "") if text)
