"""DIR/report.md of a study: success rates, failures, and each metric against each factor
(matplotlib, Agg canvas: no display needed), from the table's rows alone."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from arms_cell.study.results import PASSAGE_COLUMN

DPI = 90
#: Whole-run metrics plotted: (column, axis label).
RUN_METRICS = (("links_cut", "links cut"), ("muscle_damage", "damage events"),
               ("damage_max_depth_mm", "max damage depth (mm)"), ("force_steady_mean_n", "steady pull mean (N)"),
               ("force_steady_std_n", "steady pull std (N)"), ("sim_time_s", "sim time (s)"),
               ("wall_time_s", "wall time (s)"))
#: Per-passage metrics plotted, one line per passage: (column suffix, axis label).
PASSAGE_METRICS = (("rms_mm", "tracking RMS per passage (mm)"), ("max_mm", "tracking max per passage (mm)"))
MAX_LINED_LEVELS = 12  # a factor with more distinct values (sampled) is shown as points only
_PASSAGE_COLORS = matplotlib.colormaps["tab10"]


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _label(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def success_table(rows: list[dict[str, Any]], factor: str | None) -> str:
    """Markdown: runs, separated, not separated, failed and success rate, per level of ``factor``
    (None: all runs in one line)."""
    levels: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        levels.setdefault("all runs" if factor is None else _label(r.get(factor)), []).append(r)
    numeric = factor is not None and all(_is_number(r.get(factor)) for r in rows)
    order = sorted(levels, key=lambda level: levels[level][0][factor] if numeric else level)
    lines = [f"| {factor or 'study'} | runs | separated | not separated | failed | success rate |",
             "| --- | --- | --- | --- | --- | --- |"]
    for level in order:
        group = levels[level]
        separated = sum(1 for r in group if r["status"] == "separated")
        failed = sum(1 for r in group if r["failed"])
        lines.append(f"| {level} | {len(group)} | {separated} | {len(group) - separated - failed} | {failed} | "
                     f"{100.0 * separated / len(group):.0f} % |")
    return "\n".join(lines)


def _positions(values: Sequence[Any]) -> tuple[list[float], list[str] | None]:
    """x positions of a factor's values; categorical ones get 0, 1, ... and their labels."""
    if all(_is_number(v) for v in values):
        return [float(v) for v in values], None
    labels = sorted({_label(v) for v in values})
    return [float(labels.index(_label(v))) for v in values], labels


def factor_figure(rows: list[dict[str, Any]], factor: str, path: Path) -> Path | None:
    """Every metric against ``factor`` over the runs with a summary; None when there are none."""
    done = [r for r in rows if "outcome" in r]
    if not done:
        return None
    passages = sorted({int(m.group(1)) for r in done for c in r if (m := PASSAGE_COLUMN.match(c))})
    panels = len(RUN_METRICS) + len(PASSAGE_METRICS)
    columns = 3
    fig = Figure(figsize=(4.2 * columns, 3.0 * -(-panels // columns)), dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(-(-panels // columns), columns, squeeze=False).ravel()
    x, labels = _positions([r.get(factor) for r in done])
    lined = len(set(x)) <= MAX_LINED_LEVELS
    series = [(column, label, [(column, "black", None)]) for column, label in RUN_METRICS]
    series += [(suffix, label, [(f"p{k}_{suffix}", _PASSAGE_COLORS((k - 1) % 10), f"passage {k}") for k in passages])
               for suffix, label in PASSAGE_METRICS]
    for ax, (_, title, lines) in zip(axes, series):
        for column, color, name in lines:
            points = [(xi, r[column]) for xi, r in zip(x, done) if r.get(column) is not None]
            if not points:
                continue
            ax.plot(*zip(*points), "o", color=color, alpha=0.5, markersize=4, label=name)
            if lined:
                levels = sorted({p[0] for p in points})
                means = [sum(y for xi, y in points if xi == level) / sum(1 for xi, _ in points if xi == level)
                         for level in levels]
                ax.plot(levels, means, "-", color=color, linewidth=1.2)
        ax.set_ylabel(title, fontsize=8)
        ax.set_xlabel(factor, fontsize=8)
        ax.tick_params(labelsize=7)
        if labels is not None:
            ax.set_xticks(range(len(labels)), labels)
        if any(name for _, _, name in lines) and ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6)
    for ax in axes[len(series):]:
        ax.set_visible(False)
    fig.suptitle(f"metrics against {factor} (points: runs; lines: mean per level)", fontsize=10)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def _file_name(factor: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", factor) + ".png"


def write_report(rows: list[dict[str, Any]], factors: list[str], out: Path, heading: str,
                 notes: Sequence[str] = ()) -> Path:
    """``out``/report.md with its plots in ``out``/plots/; ``notes``: lines under the heading."""
    text = [f"# {heading}", "", *notes, "", "## Success rate", "", success_table(rows, None), ""]
    for factor in factors:
        text += [success_table(rows, factor), ""]
    failed = [r for r in rows if r["failed"]]
    if failed:
        text += ["## Failed runs", "", "| key | factors | status | error |", "| --- | --- | --- | --- |"]
        text += [f"| {r['key']} | {', '.join(f'{f}={_label(r.get(f))}' for f in factors)} | {r['status']} | "
                 f"{r['error'].replace('|', '/')} |" for r in failed]
        text.append("")
    text += ["## Metrics against each factor", ""]
    for factor in factors:
        figure = factor_figure(rows, factor, out / "plots" / _file_name(factor))
        if figure is not None:
            text += [f"### {factor}", "", f"![metrics against {factor}]({figure.relative_to(out)})", ""]
    path = out / "report.md"
    path.write_text("\n".join(text).rstrip() + "\n")
    return path
