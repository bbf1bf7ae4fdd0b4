"""Markdown tables of run summaries (summary.json): the guide's, a study's and a scorecard's cells."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

MM = 1e3  # mm per m


def fmt(value: float | None, digits: int = 2, scale: float = 1.0) -> str:
    """``value * scale`` with ``digits`` decimals; a dash for none."""
    return "—" if value is None else f"{value * scale:.{digits}f}"


def per_passage(summary: dict, key: str, digits: int = 2, scale: float = 1.0) -> str:
    """One passage figure per passage, ``a/b/c``."""
    return "/".join(fmt(p[key], digits, scale) for p in summary["passages"])


def links_per_passage(summary: dict) -> str:
    """The links cut in each passage, ``16/16/16``."""
    return "/".join(str(p["links_cut"]) for p in summary["passages"])


def pull_range(summary: dict) -> str:
    """The passages' mean pulls (N), least to greatest, and their largest spread."""
    means = [p["pulling_force_mean_n"] for p in summary["passages"]]
    if not means:
        return "—"
    return f"{min(means):.1f}–{max(means):.1f} (σ ≤ {max(p['pulling_force_std_n'] for p in summary['passages']):.1f})"


def damage(summary: dict) -> str:
    """The knife's entries into a muscle and the deepest (mm)."""
    events = summary["muscle_damage"]
    return "0" if not events else f"{events} ({summary['muscle_damage_max_depth_m'] * MM:.1f} mm deep)"


def outcome(summary: dict) -> str:
    """The outcome and the passages run."""
    return f"{summary['outcome']} ({len(summary['passages'])} passages)"


def crossings(summary: dict) -> int:
    """Periods with a joint beyond its limit, both arms."""
    return sum(summary.get("joint_limit_crossings", {}).values())


def clamps(summary: dict) -> int:
    """Commands with a joint torque clamped to its limit, both arms."""
    return sum(summary.get("torque_clamps", {}).values())


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A Markdown table (``|`` in a cell escaped)."""
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |" for row in rows]
    return "\n".join(lines)
