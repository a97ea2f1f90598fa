"""PNG plots of a study (matplotlib Agg): the Pareto front, heat maps of a KPI over two inputs, and
the distribution of a KPI under Monte Carlo. Each function writes one file and returns its path."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen before pyplot loads)
import numpy as np  # noqa: E402

from raps_analysis.analysis_plots import save  # noqa: E402
from raps_study import ranking  # noqa: E402
from raps_study.study import Heatmap, Pareto, Study  # noqa: E402

# Cell values are printed into a heat map up to this many cells.
ANNOTATE_CELLS = 150


def _label(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def pareto(study: Study, rows: Sequence[Mapping[str, Any]], p: Pareto, path: Path) -> Path:
    """Every variant with both coordinates; the feasible ones' front joined by a line; the optimum starred."""
    everything, _ = ranking.pareto_rows(study, rows, p, feasible_only=False)
    pool, front = ranking.pareto_rows(study, rows, p)
    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    infeasible = [r for r in everything if r not in pool]
    if infeasible:
        ax.scatter([r[p.x] for r in infeasible], [r[p.y] for r in infeasible], s=14, c="0.75",
                   label="violates a constraint")
    ax.scatter([r[p.x] for r in pool], [r[p.y] for r in pool], s=16, c="tab:blue", label="feasible")
    if front:
        ax.plot([r[p.x] for r in front], [r[p.y] for r in front], "-o", c="tab:red", ms=5, label="Pareto front")
    best = ranking.optimum(study, rows) if study.objective else None
    if best is not None:
        mine = [r for r in best.rows if ranking.is_number(r.get(p.x)) and ranking.is_number(r.get(p.y))]
        if mine:
            numbers = ", ".join(str(r["variant"]) for r in mine)
            ax.scatter([r[p.x] for r in mine], [r[p.y] for r in mine], marker="*", s=220, c="gold",
                       edgecolors="k", zorder=5, label=f"optimum (variant {numbers})")
    ax.set_xlabel(f"{p.x} ({p.x_sense})")
    ax.set_ylabel(f"{p.y} ({p.y_sense})")
    ax.set_title(f"{study.name}: Pareto front")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return save(fig, path)


def heatmap(study: Study, rows: Sequence[Mapping[str, Any]], h: Heatmap, path: Path) -> Path:
    """The KPI over the (x, y) inputs as coloured cells, each cell's value written in it."""
    xs, ys, z = ranking.heatmap_grid(rows, h)
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * max(len(xs), 4), 1.2 + 0.6 * max(len(ys), 4)))
    if not xs or not ys:
        ax.text(0.5, 0.5, f"no variant with {h.kpi} at these inputs", ha="center", va="center")
        ax.set_axis_off()
        return save(fig, path)
    image = ax.imshow(np.ma.masked_invalid(z), origin="lower", aspect="auto", cmap="viridis")
    fig.colorbar(image, ax=ax, label=f"{h.kpi} ({h.aggregate})")
    ax.set_xticks(range(len(xs)), [_label(x) for x in xs], rotation=45 if len(xs) > 6 else 0)
    ax.set_yticks(range(len(ys)), [_label(y) for y in ys])
    ax.set_xlabel(h.x)
    ax.set_ylabel(h.y)
    if z.size <= ANNOTATE_CELLS:
        finite = z[np.isfinite(z)]
        mid = float(np.mean([finite.min(), finite.max()])) if finite.size else 0.0
        for j in range(len(ys)):
            for i in range(len(xs)):
                if np.isfinite(z[j, i]):
                    ax.text(i, j, f"{z[j, i]:.3g}", ha="center", va="center", fontsize=7,
                            color="w" if z[j, i] < mid else "k")
    where = ", ".join(f"{k} = {v}" for k, v in h.where.items())
    ax.set_title(f"{study.name}: {h.kpi}" + (f"\nat {where}" if where else ""), fontsize=9)
    return save(fig, path)


def distribution(study: Study, rows: Sequence[Mapping[str, Any]], kpi: str, path: Path) -> Path:
    """Histogram of the KPI over the variants that ran, with the 5th, 50th and 95th percentiles."""
    numbers = [float(r[kpi]) for r in ranking.ok_rows(rows) if ranking.is_number(r.get(kpi))]
    values = np.asarray(numbers, dtype=float)
    stats = ranking.statistics(numbers)
    fig, ax = plt.subplots(figsize=(7.0, 4.0))
    if values.size:
        ax.hist(values, bins=max(5, min(50, int(np.sqrt(values.size)) + 1)), color="tab:blue", alpha=0.8)
        for p in ranking.PERCENTILES:
            ax.axvline(stats[f"p{p:g}"], color="tab:red", ls="--" if p != 50 else "-", lw=1)
    ax.set_xlabel(kpi)
    ax.set_ylabel("variants")
    ax.set_title(f"{study.name}: {kpi} over {values.size} variants (lines: P5, P50, P95)", fontsize=10)
    ax.grid(True, alpha=0.3)
    return save(fig, path)
