"""``DIR/report.md``: the optimum with the figures behind it, the ranking, the Pareto front, heat
maps, distributions and every failed variant, with the plots as PNG next to it."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping, Sequence

from raps_study import ranking
from raps_study.results import is_number
from raps_study.study import Study

REPORT = "report.md"
TEXT_CELL = 160


def fmt(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "n/a" if math.isnan(value) else f"{value:.4g}"
    text = str(value).replace("|", "\\|").replace("\n", " ")
    return text if len(text) <= TEXT_CELL else text[:TEXT_CELL - 1] + "…"


def table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return lines + [""]


def inputs_text(row: Mapping[str, Any], columns: Sequence[str]) -> str:
    return ", ".join(f"{c} = {fmt(row.get(c))}" for c in columns)


def counts(rows: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    out = {"ok": 0, "error": 0, "lost": 0}
    for r in rows:
        out[str(r.get("status"))] = out.get(str(r.get("status")), 0) + 1
    return out


def design_inputs(study: Study, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The input columns that tell the designs apart (all design inputs when none varies)."""
    return ranking.varying(study, rows, designs=True) or [c for c in study.display_columns if c not in study.scenarios]


def design_text(study: Study, c: ranking.Candidate, rows: Sequence[Mapping[str, Any]]) -> str:
    """A design by its inputs (those that vary between designs), and its variants."""
    inputs = design_inputs(study, rows)
    numbers = ", ".join(str(r["variant"]) for r in c.rows)
    return inputs_text(c.decisive, inputs) + (f" (variants {numbers})" if len(c.rows) > 1 else
                                              f" (variant {c.variant})")


def summary_text(study: Study, rows: Sequence[Mapping[str, Any]], resumed: int = 0) -> str:
    """A few lines for the terminal: counts, the optimum, each failed variant."""
    n = counts(rows)
    lines = [f"{len(rows)} variants: {n['ok']} ok, {n['error']} error, {n['lost']} lost"
             + (f" ({resumed} resumed)" if resumed else "")]
    best = ranking.optimum(study, rows)
    obj = study.objective
    if obj is None:
        pass
    elif best is None:
        lines.append(f"no design meets every constraint ({obj.sense} {obj.kpi})")
    else:
        worst = " (worst scenario)" if study.scenarios else ""
        lines.append(f"optimum: {design_text(study, best, rows)}: {obj.kpi} = {fmt(best.objective)}{worst}")
    for r in rows:
        if r.get("status") != "ok":
            lines.append(f"  variant {r['variant']} {r['status']}: {r.get('error')}")
    return "\n".join(lines)


def _header(study: Study, rows: Sequence[Mapping[str, Any]], manifest: Mapping[str, Any]) -> list[str]:
    c = counts(rows)
    project = manifest.get("project", {})
    variants = manifest.get("variants", {})
    facts = [
        ("study file", f"{study.path} (sha256 {study.sha256[:16]}…)"),
        ("vehicle", study.vehicle),
        ("mission", study.mission if isinstance(study.mission, str) else "inline"),
        ("variants", f"{len(rows)} of {len(study.variants)}: {c['ok']} ok, {c['error']} error, {c['lost']} lost"
                     + (f"; {variants.get('resumed')} resumed from an earlier run" if variants.get("resumed") else "")),
        ("engine", manifest.get("engine", "")),
        ("cluster", manifest.get("cluster", "")),
        ("wall time", f"{manifest.get('wall_time_s', float('nan')):.1f} s"),
        ("project commit", f"{project.get('commit')}" + (" (uncommitted changes)" if project.get("dirty") else "")),
    ]
    lines = [f"# Study {study.name}", ""]
    if study.description:
        lines += [study.description, ""]
    return lines + table(("", ""), facts)


def _kpi_columns(study: Study) -> list[str]:
    obj = study.objective.kpi if study.objective else None
    return ([obj] if obj else []) + [k for k in study.columns if k != obj] + \
        [c.kpi for c in study.constraints if c.kpi not in study.columns and c.kpi != obj]


def _optimum(study: Study, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    obj = study.objective
    if obj is None:
        return []
    goal = f"Objective: {obj.sense} {obj.kpi}"
    if study.constraints:
        goal += ", subject to " + "; ".join(c.text() for c in study.constraints)
    if study.scenarios:
        goal += f"; a design must hold in every scenario ({', '.join(study.scenarios)}) and is judged by its worst"
    lines = ["## Optimum", "", goal + ".", ""]
    order = ranking.ranked(study, rows)
    if not order:
        lines += ["No design meets every constraint.", ""]
        tried = [c for c in ranking.candidates(study, rows) if not c.failed]
        closest = sorted(tried, key=lambda c: (len(c.violations), obj.key(c.objective)
                                               if is_number(c.objective) else math.inf))[:5]
        if closest:
            lines += ["Closest (fewest constraints violated):", ""]
            lines += table(("design", obj.kpi, "violated"),
                           [(design_text(study, c, rows), c.objective, "; ".join(c.violations)) for c in closest])
        return lines
    best = order[0]
    lines += [f"**{design_text(study, best, rows)}**", ""]
    lines += table(("input", "value"), [(c, best.decisive.get(c)) for c in study.input_columns
                                        if c not in study.scenarios])
    kpis = _kpi_columns(study)
    roles = {obj.kpi: f"objective ({obj.sense})", **{c.kpi: f"constraint {c.text()}" for c in study.constraints}}
    if study.scenarios:
        lines += ["Its scenarios (the objective is the worst of them):", ""]
        lines += table([*study.scenarios, *kpis], [[r.get(c) for c in study.scenarios] + [r.get(k) for k in kpis]
                                                   for r in best.rows])
    else:
        lines += table(("figure", "value", "role"), [(k, best.decisive.get(k), roles.get(k, "")) for k in kpis])
    if len(order) > 1:
        second = order[1]
        a, b = best.objective, second.objective
        margin = f" ({100.0 * (b - a) / abs(a):+.2f} %)" if a else ""
        lines += [f"Next best: {design_text(study, second, rows)}, {obj.kpi} = {fmt(b)}{margin}.", ""]
    return lines


def _ranking(study: Study, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    if study.objective is None:
        return []
    order = ranking.ranked(study, rows)
    inputs = design_inputs(study, rows)
    kpis = _kpi_columns(study)
    total = len(ranking.candidates(study, rows))
    what = "designs" if study.scenarios else "variants"
    lines = [f"## Ranking (best {min(study.top, len(order))} of {len(order)} feasible {what}, of {total})", ""]
    if study.scenarios:
        lines += [f"Per design: the objective and each constrained KPI at their worst over the scenarios, the "
                  f"other KPIs at the scenario of the worst objective ({', '.join(study.scenarios)} in the last "
                  "column).", ""]
    if not order:
        return lines + [f"No feasible {what[:-1]}.", ""]
    extra = ["worst scenario"] if study.scenarios else []
    return lines + table(["rank", "variant", *inputs, *kpis, *extra],
                         [[i + 1, c.variant, *(c.decisive.get(x) for x in inputs),
                           *(ranking.design_value(study, c, k) for k in kpis),
                           *([", ".join(f"{fmt(c.decisive.get(s))}" for s in study.scenarios)] if extra else [])]
                          for i, c in enumerate(order[:study.top])])


def _constraints(study: Study, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    if not study.constraints:
        return []
    ok = ranking.ok_rows(rows)
    body = [(c.text(), sum(1 for r in ok if not c.holds(r.get(c.kpi)))) for c in study.constraints]
    return ["## Constraints", "", f"Of {len(ok)} variants that ran:", ""] + \
        table(("constraint", "variants violating it"), body)


def _pareto(study: Study, rows: Sequence[Mapping[str, Any]], out_dir: Path) -> list[str]:
    from raps_study import study_plots
    p = study.pareto
    if p is None:
        return []
    pool, front = ranking.pareto_rows(study, rows, p)
    png = study_plots.pareto(study, rows, p, out_dir / "pareto.png")
    inputs = ranking.varying(study, rows) or list(study.display_columns)
    lines = ["## Pareto front", "", f"{p.x} ({p.x_sense}) against {p.y} ({p.y_sense}): {len(front)} of "
             f"{len(pool)} feasible variants are not dominated.", "", f"![Pareto front]({png.name})", ""]
    return lines + table(["variant", *inputs, p.x, p.y], [[r["variant"], *(r.get(c) for c in inputs), r[p.x], r[p.y]]
                                                          for r in front])


def _heatmaps(study: Study, rows: Sequence[Mapping[str, Any]], out_dir: Path) -> list[str]:
    from raps_study import study_plots
    if not study.heatmaps:
        return []
    lines = ["## Heat maps", ""]
    for i, h in enumerate(study.heatmaps):
        png = study_plots.heatmap(study, rows, h, out_dir / f"heatmap_{i}_{h.kpi}.png")
        where = ", ".join(f"{k} = {v}" for k, v in h.where.items())
        lines += [f"{h.kpi} ({h.aggregate} over the other inputs" + (f"; {where}" if where else "") + f") over "
                  f"{h.x} × {h.y}:", "", f"![{h.kpi}]({png.name})", ""]
    return lines


def _distributions(study: Study, rows: Sequence[Mapping[str, Any]], out_dir: Path) -> list[str]:
    from raps_study import study_plots
    if not study.distributions:
        return []
    keys = ["n", "mean", "std", "min", *(f"p{p:g}" for p in ranking.PERCENTILES), "max"]
    body = []
    pngs = []
    for kpi in study.distributions:
        stats = ranking.statistics([r.get(kpi) for r in ranking.ok_rows(rows)])
        body.append([kpi, *(stats.get(k) for k in keys)])
        pngs.append(study_plots.distribution(study, rows, kpi, out_dir / f"distribution_{kpi}.png"))
    lines = ["## Distributions", ""] + table(["KPI", *keys], body)
    return lines + [line for png in pngs for line in (f"![{png.stem}]({png.name})", "")]


def _failed(study: Study, rows: Sequence[Mapping[str, Any]]) -> list[str]:
    bad = [r for r in rows if r.get("status") != "ok"]
    if not bad:
        return ["## Failed variants", "", "None.", ""]
    return ["## Failed variants", "", f"{len(bad)} variant(s) have no KPIs:", ""] + table(
        ("variant", "inputs", "status", "error"),
        [(r["variant"], inputs_text(r, study.display_columns), r.get("status"), r.get("error")) for r in bad])


def write(study: Study, rows: Sequence[Mapping[str, Any]], out_dir: Path, manifest: Mapping[str, Any]) -> Path:
    """Write the report and its PNGs into ``out_dir``; returns the report's path."""
    lines = _header(study, rows, manifest) + _optimum(study, rows) + _ranking(study, rows) + \
        _constraints(study, rows) + _pareto(study, rows, out_dir) + _heatmaps(study, rows, out_dir) + \
        _distributions(study, rows, out_dir) + _failed(study, rows)
    lines += ["## Files", "", "`results.parquet` (a row per variant: inputs, KPIs, status, error, wall time, "
              "configuration hash), `rows.jsonl` (the rows in the order they arrived), `manifest.json` (study file "
              "and hash, project commit, package versions, seeds).", ""]
    path = out_dir / REPORT
    path.write_text("\n".join(lines))
    return path
